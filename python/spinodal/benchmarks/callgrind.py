"""Floating-point operations counted from executed instructions (valgrind's callgrind).

``callgrind --dump-instr=yes`` gives the executed count of every instruction address of a
run; ``objdump -d`` of the object that holds the address gives its mnemonic and operands.
Each instruction is put in a class and weighted by its lanes:

- ``add`` (add, sub, addsub, hadd, hsub), ``mul``, ``div``, ``sqrt``: 1 per lane;
- ``fma`` (vfmadd, vfmsub, vfnmadd, vfnmsub, vfmaddsub, vfmsubadd): 2 per lane;
- ``minmax`` (min, max) and ``compare`` (cmp*, comis, ucomis): counted, but apart: they
  are not flops;
- lanes: a packed instruction has its widest register's bits over 64 (``pd``) or 32
  (``ps``) lanes, xmm 128, ymm 256, zmm 512; a scalar one (``sd``, ``ss``) has one.

flops = add + mul + div + sqrt + 2 fma lanes. Every executed lane counts, also the lanes of
a branch-free loop whose pair lies beyond the kernel: what the machine did, not what the
physics needed. Valgrind does not run AVX-512 code: on such a host the measured engine
must be built for x86-64-v3 (AVX2).

Costs are read per function (callgrind names a function by the object's symbol table: an
engine stripped of it has no names) and grouped into the engine's passes by name
(:data:`PASS_PATTERNS`).
"""

from __future__ import annotations

import re
import shutil
import subprocess
from collections import defaultdict
from collections.abc import Iterable, Iterator, Mapping
from dataclasses import dataclass, field
from pathlib import Path

#: The counted classes, and the flops each lane of them makes.
FLOP_WEIGHTS = {"add": 1, "mul": 1, "div": 1, "sqrt": 1, "fma": 2, "minmax": 0, "compare": 0}

_CLASSES = (
    ("fma", re.compile(r"v?f(n)?m(add|sub)(sub|add)?(132|213|231)(p|s)(d|s)$")),
    ("add", re.compile(r"v?(add|sub|addsub|hadd|hsub)(p|s)(d|s)$")),
    ("mul", re.compile(r"v?mul(p|s)(d|s)$")),
    ("div", re.compile(r"v?div(p|s)(d|s)$")),
    ("sqrt", re.compile(r"v?sqrt(p|s)(d|s)$")),
    ("minmax", re.compile(r"v?(min|max)(p|s)(d|s)$")),
    ("compare", re.compile(r"v?(cmp\w*(p|s)(d|s)|u?comis(d|s))$")),
)

#: Passes by the engine's function names (demangled), first match wins; the rest of the
#: engine is "other". The pair loops, the pair selection (pair_select.hpp) and the buffer
#: fills are inlined into the pass templates, so they count with their pass; the cell
#: grid's own functions (sorting, cell lists) are the neighbour search wherever called.
PASS_PATTERNS = (
    ("forces", re.compile(r"Force(Kernel|Pass)|force_loop|compute_forces|check_forces|append_row")),
    ("conduction", re.compile(r"Conduction|conduction|rkl2")),
    (
        "density",
        re.compile(
            r"Density(Kernel|Pass)|density|solve_particle|solve_smoothing|near_candidates"
            r"|distances_from_buffer|gather_candidates|fill_buffer|velocity_gradient"
        ),
    ),
    ("neighbour_search", re.compile(r"CellGrid|sort_into_cells|permute_particles|wrap_positions")),
)
PASSES = ("neighbour_search", "density", "forces", "conduction", "other")


def classify(mnemonic: str, operands: str) -> tuple[str, int] | None:
    """(class, lanes) of one instruction (AT&T syntax), None if it is not counted."""
    for name, pattern in _CLASSES:
        match = pattern.match(mnemonic)
        if match is None:
            continue
        if mnemonic[-2] == "s":  # scalar (sd, ss; comisd): one lane
            return name, 1
        bits = 512 if "%zmm" in operands else 256 if "%ymm" in operands else 128
        return name, bits // (64 if mnemonic.endswith("d") else 32)
    return None


def has_symbol_table(path: str | Path) -> bool:
    """Whether the ELF file ``path`` has a ``.symtab`` section (is not stripped)."""
    import struct

    data = Path(path).read_bytes()
    if data[:4] != b"\x7fELF" or data[4] != 2:  # 64-bit ELF only
        return False
    (shoff,) = struct.unpack_from("<Q", data, 0x28)
    shentsize, shnum, shstrndx = struct.unpack_from("<HHH", data, 0x3A)
    sections = [struct.unpack_from("<IIQQQQ", data, shoff + k * shentsize) for k in range(shnum)]
    names_at = sections[shstrndx][4]  # the section-name table's file offset
    for name, *_ in sections:
        end = data.index(b"\0", names_at + name)
        if data[names_at + name : end] == b".symtab":
            return True
    return False


_OBJDUMP_LINE = re.compile(r"^\s*([0-9a-f]+):\s+(\S+)\s*([^#<]*)")


def objdump_text(path: str | Path) -> str:
    objdump = shutil.which("objdump")
    if objdump is None:
        raise RuntimeError("objdump is not installed (binutils)")
    return subprocess.run(
        [objdump, "-d", "-w", "--no-show-raw-insn", str(path)],
        capture_output=True,
        text=True,
        check=True,
    ).stdout


def disassemble(path: str | Path, text: str | None = None) -> dict[int, tuple[str, int]]:
    """The counted instructions of an object file: address -> (class, lanes)."""
    text = objdump_text(path) if text is None else text
    table: dict[int, tuple[str, int]] = {}
    for line in text.splitlines():
        match = _OBJDUMP_LINE.match(line)
        if match is None:
            continue
        found = classify(match.group(2), match.group(3))
        if found is not None:
            table[int(match.group(1), 16)] = found
    return table


def find_mnemonics(path: str | Path, names: Iterable[str], text: str | None = None) -> set[int]:
    """Addresses of the instructions of ``path`` whose mnemonic is one of ``names``."""
    wanted = set(names)
    text = objdump_text(path) if text is None else text
    out: set[int] = set()
    for line in text.splitlines():
        match = _OBJDUMP_LINE.match(line)
        if match is not None and match.group(2) in wanted:
            out.add(int(match.group(1), 16))
    return out


@dataclass
class Profile:
    """Executed instructions of one callgrind dump: per object and function, the count of
    every instruction address (``Ir``)."""

    counts: dict[tuple[str, str], dict[int, int]] = field(default_factory=dict)

    def objects(self) -> dict[str, int]:
        """Executed instructions per object."""
        out: dict[str, int] = defaultdict(int)
        for (obj, _), addresses in self.counts.items():
            out[obj] += sum(addresses.values())
        return dict(out)


def _names(line: str, table: dict[str, str]) -> str:
    """A compressed callgrind name ``(id) name`` or ``(id)``, resolved through ``table``."""
    value = line.split("=", 1)[1].strip()
    match = re.match(r"\((\d+)\)\s*(.*)$", value)
    if match is None:
        return value
    key, name = match.groups()
    if name:
        table[key] = name
    return table.get(key, "?")


def _position(word: str, last: int) -> int:
    if word == "*":
        return last
    if word[0] in "+-":
        return last + int(word, 0 if word[1:].startswith("0x") else 10)
    return int(word, 16) if word.startswith("0x") else int(word)


def read_profile(path: str | Path) -> Profile:
    """A callgrind output file (``--dump-instr=yes``; the ``Ir`` event)."""
    objs: dict[str, str] = {}
    fns: dict[str, str] = {}
    prof = Profile()
    obj = fn = ""
    addr = 0
    skip_next = False
    n_pos = 1
    with open(path) as handle:
        for line in handle:
            c = line[:1]
            if c.isdigit() or c in "+-*":
                words = line.split()
                addr = _position(words[0], addr)
                if skip_next:  # the inclusive cost of a call, not this function's own
                    skip_next = False
                    continue
                if len(words) > n_pos:
                    cell = prof.counts.setdefault((obj, fn), {})
                    cell[addr] = cell.get(addr, 0) + int(words[n_pos])
            elif line.startswith("ob="):
                obj = _names(line, objs)
            elif line.startswith("fn="):
                fn = _names(line, fns)
            elif line.startswith("cob="):
                _names(line, objs)
            elif line.startswith("cfn="):
                _names(line, fns)
            elif line.startswith("calls="):
                skip_next = True
            elif line.startswith("positions:"):
                n_pos = len(line.split()) - 1
                if "instr" not in line:
                    raise ValueError(f"{path}: made without --dump-instr=yes")
    return prof


def pass_of(function: str) -> str:
    """The engine pass a function belongs to (:data:`PASS_PATTERNS`)."""
    for name, pattern in PASS_PATTERNS:
        if pattern.search(function):
            return name
    return "other"


def _empty() -> dict[str, int]:
    return {"instructions": 0, "flops": 0, **{k: 0 for k in FLOP_WEIGHTS}}


def count_flops(
    prof: Profile, tables: Mapping[str, Mapping[int, tuple[str, int]]]
) -> dict[str, dict[str, int]]:
    """Per function (``object:function``): executed instructions, flops and the lanes of
    every class, for the objects of ``tables`` (:func:`disassemble` of each)."""
    out: dict[str, dict[str, int]] = {}
    for (obj, fn), addresses in prof.counts.items():
        if obj not in tables:
            continue
        table = tables[obj]
        row = _empty()
        for address, executed in addresses.items():
            row["instructions"] += executed
            found = table.get(address)
            if found is not None:
                kind, lanes = found
                row[kind] += executed * lanes
                row["flops"] += executed * lanes * FLOP_WEIGHTS[kind]
        out[f"{Path(obj).name}:{fn}"] = row
    return out


def by_pass(functions: Mapping[str, Mapping[str, int]]) -> dict[str, dict[str, int]]:
    """The per-function counts summed into :data:`PASSES`."""
    out = {name: _empty() for name in PASSES}
    for key, row in functions.items():
        target = out[pass_of(key.split(":", 1)[1])]
        for k, v in row.items():
            target[k] += v
    return out


def executed(prof: Profile, obj: str, addresses: Iterable[int], pattern: str) -> int:
    """Executions of the instructions at ``addresses`` of ``obj`` within the functions whose
    name matches ``pattern``."""
    wanted = set(addresses)
    regex = re.compile(pattern)
    return sum(
        n
        for (o, fn), counts in prof.counts.items()
        if o == obj and regex.search(fn)
        for a, n in counts.items()
        if a in wanted
    )


def dump_parts(prefix: Path) -> Iterator[Path]:
    """The dump files of one callgrind run (``PREFIX.1``, ``PREFIX.2``, ...), in order."""
    parts = [p for p in prefix.parent.glob(prefix.name + ".*") if p.suffix[1:].isdigit()]
    yield from sorted(parts, key=lambda p: int(p.suffix[1:]))


if __name__ == "__main__":  # python -m spinodal.benchmarks.callgrind --has-symbols FILE
    import sys

    if len(sys.argv) != 3 or sys.argv[1] != "--has-symbols":
        sys.exit("usage: python -m spinodal.benchmarks.callgrind --has-symbols FILE")
    sys.exit(0 if has_symbol_table(sys.argv[2]) else 1)
