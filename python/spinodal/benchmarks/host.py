"""What a measurement ran on: the CPU, the vector instructions the engine was built for,
the compiler and flags, the engine's commit and identity.

Every benchmark result carries these fields, and the records are keyed by ``commit`` and
``cpu``: a cost per particle-step means nothing without the machine and the build. The
vector width is the engine's own (``_engine.build_info()`` ``isa`` / ``vector_bits``)
when the bindings report it; otherwise it is inferred from the build flags and the CPU:
``-march=native`` compiles for the CPU's widest set, and GCC uses 256-bit vectors on
AVX-512 unless ``-mprefer-vector-width=512`` asks for more (``isa_source`` says which).
"""

from __future__ import annotations

import datetime
import os
import platform
import re
import shutil
import subprocess
from collections.abc import Mapping
from pathlib import Path
from typing import Any

#: Instruction sets from widest to narrowest: (name, /proc/cpuinfo flag, widest vector bits).
_ISAS = (("avx512", "avx512f", 512), ("avx2", "avx2", 256), ("avx", "avx", 256))
_ISA_FLAGS = {"avx512": "-mavx512f", "avx2": "-mavx2", "avx": "-mavx"}

#: The fields of every record that describe the machine and the build.
HOST_FIELDS = (
    "commit",
    "engine_id",
    "date",
    "cpu",
    "cores",
    "isa",
    "vector_bits",
    "isa_source",
    "compiler",
    "flags",
)


def _cpuinfo() -> dict[str, str]:
    """The first processor's entries of /proc/cpuinfo (empty where there is none)."""
    try:
        text = Path("/proc/cpuinfo").read_text()
    except OSError:
        return {}
    info: dict[str, str] = {}
    for line in text.split("\n\n")[0].splitlines():
        key, sep, value = line.partition(":")
        if sep:
            info[key.strip()] = value.strip()
    return info


def _lscpu_model() -> str:
    lscpu = shutil.which("lscpu")
    if lscpu is None:
        return ""
    out = subprocess.run([lscpu], capture_output=True, text=True, check=False).stdout
    match = re.search(r"^Model name:\s*(.+)$", out, re.MULTILINE)
    return match.group(1).strip() if match else ""


def cpu_model() -> str:
    """The CPU's model name (/proc/cpuinfo, else lscpu, else the platform's)."""
    return (
        _cpuinfo().get("model name") or _lscpu_model() or platform.processor() or "unknown"
    ).strip()


def cpu_isa(flags: str | None = None) -> tuple[str, int]:
    """The widest vector instruction set the CPU has (from its /proc/cpuinfo flags)."""
    have = set((flags if flags is not None else _cpuinfo().get("flags", "")).split())
    for name, flag, bits in _ISAS:
        if flag in have:
            return name, bits
    return "sse2", 128


def build_isa(build_flags: str, cpu: tuple[str, int]) -> tuple[str, int]:
    """The vector set and width a build with ``build_flags`` uses on a CPU with ``cpu``."""
    words = build_flags.split()
    if any(w == "-march=native" for w in words):
        name, bits = cpu
    else:
        name, bits = "sse2", 128
        for isa, flag in _ISA_FLAGS.items():
            if flag in words:
                name, bits = isa, 512 if isa == "avx512" else 256
                break
    prefer = [w.split("=", 1)[1] for w in words if w.startswith("-mprefer-vector-width=")]
    if name == "avx512" and not (prefer and prefer[-1] == "512"):
        bits = 256  # GCC's default on AVX-512 hosts
    if prefer and prefer[-1].isdigit():
        bits = min(bits, int(prefer[-1]))
    return name, bits


def select_calibration() -> dict[str, Any]:
    """The pair selection's forms as the installed engine timed them at start-up (ns per
    candidate, None where the CPU cannot run one) and the fastest, which runs take; an
    engine without the choice reports its build's own form."""
    from spinodal import _engine

    if not hasattr(_engine, "select_calibration"):
        return {"fastest": "compiled", "ns_per_candidate": {}}
    cal = _engine.select_calibration()
    ns = {k: (None if t is None else round(t, 3)) for k, t in cal["ns_per_candidate"].items()}
    return {"fastest": cal["fastest"], "ns_per_candidate": ns}


def host_fields(info: Mapping[str, Any] | None = None) -> dict[str, Any]:
    """The record's machine and build fields for the installed engine (or ``info``, a
    ``build_info()`` dictionary)."""
    if info is None:
        from spinodal import _engine

        info = _engine.build_info()
    from spinodal.engine.identity import engine_id

    flags = str(info.get("flags", "")).strip()
    if "isa" in info and "vector_bits" in info:
        isa, bits, source = str(info["isa"]), int(info["vector_bits"]), "engine"
    else:
        isa, bits = build_isa(flags, cpu_isa())
        source = "build flags and CPU"
    commit = str(info.get("git_commit", "unknown"))
    # Short hashes, as git prints them; "-dirty": built from a checkout with changes.
    full = re.fullmatch(r"([0-9a-f]{40})(-dirty)?", commit)
    return {
        "commit": full.group(1)[:7] + (full.group(2) or "") if full else commit,
        "engine_id": engine_id({k: str(v) for k, v in info.items()}),
        "date": datetime.datetime.now(datetime.UTC).strftime("%Y-%m-%dT%H:%M:%SZ"),
        "cpu": cpu_model(),
        "cores": os.cpu_count() or 1,
        "isa": isa,
        "vector_bits": bits,
        "isa_source": source,
        "compiler": str(info.get("compiler", "unknown")),
        "flags": flags,
    }
