"""Another build of the engine under this checkout's benchmarks: where its module is, and a
process that runs a case with it.

An engine is named by a path: its ``_engine*.so`` file, a directory holding one (or a
``spinodal/`` package with one, as a ``site-packages`` does), or a virtual environment
(``.venv`` of another checkout, e.g. a ``git worktree`` of an older commit after its
``scripts/bootstrap.sh``); ``installed`` is the engine installed with this package.
``LABEL=PATH`` gives it a name for the output. The benchmark code is always this
checkout's, so two engines run exactly the same measurement; an engine whose bindings
lack something a case uses fails with the engine's own error.
"""

from __future__ import annotations

import os
import subprocess
import sys
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from spinodal.benchmarks.ranks import last_json_line

INSTALLED = "installed"

# Run in a fresh interpreter: the other engine's module becomes spinodal._engine before
# the package is imported, so every module of the package binds to it.
_CHILD = """
import importlib.util, sys
so, argv = sys.argv[1], sys.argv[2:]
if so != {installed!r}:
    spec = importlib.util.spec_from_file_location("spinodal._engine", so)
    module = importlib.util.module_from_spec(spec)
    sys.modules["spinodal._engine"] = module
    spec.loader.exec_module(module)
    import spinodal
    spinodal._engine = module
from spinodal.cli.main import main
sys.exit(main(["bench", *argv]))
"""


@dataclass(frozen=True)
class Engine:
    label: str
    module: str  # path of the _engine*.so, or INSTALLED


def _modules_in(directory: Path) -> list[Path]:
    patterns = (
        "_engine*.so",
        "spinodal/_engine*.so",
        "lib/python*/site-packages/spinodal/_engine*.so",
    )
    return sorted(p for pattern in patterns for p in directory.glob(pattern))


def find_engine(spec: str) -> Engine:
    """The engine a ``--engine`` word names (``[LABEL=]PATH`` or ``installed``)."""
    label, sep, where = spec.partition("=")
    if not sep:
        label, where = "", spec
    if where == INSTALLED:
        return Engine(label or INSTALLED, INSTALLED)
    path = Path(where).expanduser()
    if path.is_file() and path.name.startswith("_engine") and path.suffix == ".so":
        return Engine(label or str(path), str(path.resolve()))
    if not path.is_dir():
        raise ValueError(f"engine: {where} is neither an engine module nor a directory")
    found = _modules_in(path)
    if not found:
        raise ValueError(
            f"engine: no _engine*.so in {where} (give a venv, a site-packages, a spinodal "
            "package or the module itself)"
        )
    if len(found) > 1:
        raise ValueError(f"engine: {where} holds several engine modules: {found}")
    return Engine(label or str(path), str(found[0].resolve()))


def start_case(engine: Engine, argv: list[str]) -> subprocess.Popen[str]:
    """Start ``spinodal bench ARGV`` in its own process with ``engine``."""
    env = dict(os.environ, OPENBLAS_NUM_THREADS="1")
    code = _CHILD.format(installed=INSTALLED)
    return subprocess.Popen(
        [sys.executable, "-c", code, engine.module, *argv],
        env=env,
        stdout=subprocess.PIPE,
        text=True,
    )


def finish_case(engine: Engine, process: subprocess.Popen[str]) -> dict[str, Any]:
    """The result a process of :func:`start_case` prints (an error if it failed)."""
    stdout, _ = process.communicate()
    return last_json_line(stdout, process.returncode, f"{engine.label}: spinodal bench")


def run_case(engine: Engine, argv: list[str]) -> dict[str, Any]:
    """``spinodal bench ARGV`` in its own process with ``engine``; the result it prints."""
    return finish_case(engine, start_case(engine, argv))
