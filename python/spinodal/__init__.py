"""Spinodal: SPH simulations of spinodal decomposition in a van der Waals fluid.

Reproduces and extends Pütz & Nielaba, Phys. Rev. E 94, 022616 (2016). The public API:

- :class:`Simulation`: one run configuration on the engine, advanced and read from Python;
- :func:`run`: one run to ``time.t_max``, written as a run file (``spinodal run``;
  :func:`spinodal.run.driver.run`);
- :func:`load_config` and :class:`RunConfig`: the run configuration (docs/config.md);
- :func:`open_run`: a run file as an xarray Dataset;
- :func:`open_study`: the study dataset (dims T0, tau, t);
- ``__version__``.

The names are imported on first use, so that the pure-Python parts (theory, analysis)
work without the compiled engine (:mod:`spinodal._engine`, private).
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING, Any

from spinodal._version import __version__

if TYPE_CHECKING:
    from spinodal.analysis.study import open_study
    from spinodal.config.model import RunConfig, load_config
    from spinodal.io.run_file import open_run
    from spinodal.run.simulation import Simulation

__all__ = ["RunConfig", "Simulation", "__version__", "load_config", "open_run", "open_study", "run"]

_PUBLIC = {
    "Simulation": "spinodal.run.simulation",
    "load_config": "spinodal.config.model",
    "RunConfig": "spinodal.config.model",
    "open_run": "spinodal.io.run_file",
    "open_study": "spinodal.analysis.study",
}


def __getattr__(name: str) -> Any:
    if name == "run":  # the package spinodal.run is callable (see its docstring)
        return importlib.import_module("spinodal.run")
    if name in _PUBLIC:
        return getattr(importlib.import_module(_PUBLIC[name]), name)
    raise AttributeError(f"module 'spinodal' has no attribute {name!r}")


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(_PUBLIC) | {"run"})
