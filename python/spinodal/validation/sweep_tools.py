"""What the work-precision sweeps and the stability map share: engine parameters, lattices,
a timer, the rows of a work-precision table and a process pool (spinodal.validation)."""

from __future__ import annotations

import math
import multiprocessing as mp
import time
from collections.abc import Callable, Sequence
from concurrent.futures import ProcessPoolExecutor
from typing import Any

import numpy as np

from spinodal import _engine

#: Columns every row of a work-precision table has (more may follow).
COLUMNS = ["problem", "N", "n_ngb", "dt_max", "wall_s", "error", "error_kind"]
#: dt_max large enough that the Courant, acceleration and conduction limits set the step.
COURANT_LIMITED = 1.0


def engine_params(threads: int = 1, **kw: Any) -> _engine.Params:
    """Engine parameters: the paper's defaults, overridden by ``kw``."""
    p = _engine.Params()
    p.threads = threads
    for key, value in kw.items():
        if not hasattr(p, key):
            raise AttributeError(f"Params has no {key!r}")
        setattr(p, key, value)
    return p


def cubic_lattice(n: tuple[int, int, int], spacing: float) -> np.ndarray:
    """Simple cubic lattice of n[0] x n[1] x n[2] points at cell centres, shape (N, 3)."""
    axes = [(np.arange(nk) + 0.5) * spacing for nk in n]
    return np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1).reshape(-1, 3)


def h_over_spacing(n_ngb: int) -> float:
    """Support radius in lattice spacings of a uniform lattice: (3 N_ngb / 4 pi)^(1/3)."""
    return (3.0 * n_ngb / (4.0 * math.pi)) ** (1.0 / 3.0)


def slab_width(n_ngb: int) -> int:
    """Even cross-section (in spacings) of a slab box that keeps h below half its side."""
    return max(4, 2 * math.ceil(1.03 * h_over_spacing(n_ngb)))


def by_id(sim: _engine.Simulation, view: np.ndarray) -> np.ndarray:
    out = np.empty_like(view)
    out[np.asarray(sim.ids)] = view
    return out


class Timer:
    """Wall and CPU seconds of a block (CPU: this process, all its threads)."""

    def __enter__(self) -> Timer:
        self._wall, self._cpu = time.perf_counter(), time.process_time()
        return self

    def __exit__(self, *exc: object) -> None:
        self.wall = time.perf_counter() - self._wall
        self.cpu = time.process_time() - self._cpu


def table_rows(
    problem: str,
    n: int,
    n_ngb: int,
    dt_max: float,
    timer: Timer,
    steps: int,
    errors: dict[str, float],
    resolution: int,
    threads: int,
) -> list[dict[str, Any]]:
    return [
        {
            "problem": problem,
            "N": n,
            "n_ngb": n_ngb,
            "dt_max": dt_max,
            "wall_s": timer.wall,
            "error": float(err),
            "error_kind": kind,
            "cpu_s": timer.cpu,
            "steps": steps,
            "resolution": resolution,
            "threads": threads,
            "label": f"{resolution}/{n_ngb}/{dt_text(dt_max)}",
        }
        for kind, err in errors.items()
    ]


def dt_text(dt_max: float) -> str:
    return "lim" if dt_max >= COURANT_LIMITED else f"{dt_max:g}"


def map_tasks(fn: Callable[[Any], Any], tasks: Sequence[Any], jobs: int) -> list[Any]:
    """``[fn(t) for t in tasks]``, in ``jobs`` spawned processes when jobs > 1."""
    if jobs <= 1 or len(tasks) <= 1:
        return [fn(t) for t in tasks]
    with ProcessPoolExecutor(max_workers=jobs, mp_context=mp.get_context("spawn")) as pool:
        return list(pool.map(fn, tasks))
