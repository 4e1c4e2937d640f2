"""Provenance: the global attributes that record how a file was made (versions, git)."""

from __future__ import annotations

import datetime
import math
import socket
import subprocess
from collections.abc import Mapping
from pathlib import Path

from spinodal._version import __version__

__all__ = ["provenance"]


def provenance(
    config_yaml: str,
    engine_info: Mapping[str, str],
    wall_time_s: float,
    threads: int,
    ranks: int = 1,
    cpu_time_s: float = math.nan,
) -> dict[str, str | float | int]:
    """Global attributes recording how a run file was made.

    Keys: ``spinodal_version``, ``git_commit`` (commit of the source tree, with
    ``-dirty`` appended when tracked files are modified, or ``"unknown"``: the one the
    engine was built from when ``engine_info`` has it, see :mod:`spinodal.engine.identity`),
    ``engine_<key>`` for each item of ``engine_info`` (id, source_hash, compiler, ...),
    ``config_yaml``, ``wall_time_s``, ``cpu_time_s`` (the CPU time of the run's processes,
    every thread and rank; NaN when unknown), ``threads``, ``ranks``, ``hostname`` and
    ``created`` (ISO 8601, UTC).
    """
    info: dict[str, str | float | int] = {
        "spinodal_version": __version__,
        # An installed package lies outside the checkout; the engine knows its commit.
        "git_commit": str(engine_info.get("git_commit") or _git_commit()),
    }
    info.update({f"engine_{k}": str(v) for k, v in engine_info.items()})
    info.update(
        {
            "config_yaml": config_yaml,
            "wall_time_s": float(wall_time_s),
            "cpu_time_s": float(cpu_time_s),
            "threads": int(threads),
            "ranks": int(ranks),
            "hostname": socket.gethostname(),
            "created": datetime.datetime.now(datetime.UTC).strftime("%Y-%m-%dT%H:%M:%SZ"),
        }
    )
    return info


# The package's directory: with the editable install, python/spinodal of the checkout.
_PACKAGE = Path(__file__).resolve().parents[1]


def _git(*args: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run(  # noqa: S603 (fixed arguments)
        ["git", "-C", str(_PACKAGE), *args],  # noqa: S607
        capture_output=True,
        text=True,
        timeout=10,
        check=False,
    )


def _git_commit() -> str:
    """HEAD of the checkout that holds the package (one that tracks its ``__init__.py``, not
    any repository around an install), or "unknown"; never fails."""
    try:
        tracked = _git("ls-files", "--error-unmatch", "__init__.py")
        head = _git("rev-parse", "HEAD")
        if tracked.returncode != 0 or head.returncode != 0:
            return "unknown"
        commit = head.stdout.strip()
        status = _git("status", "--porcelain", "--untracked-files=no")
        if status.returncode == 0 and status.stdout.strip():
            commit += "-dirty"
        return commit
    except (OSError, subprocess.SubprocessError):
        return "unknown"
