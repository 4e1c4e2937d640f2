"""One cell of the stability map (stability.py) and the workers that run many at once.

A cell is a short quench of a small glass with one set of parameters; :func:`run_cell`
runs it through the Python API and returns one record with exactly one status (the list
is in stability.py's docstring). :func:`run_cells` runs cells in spawned worker
processes, one thread each, ``jobs`` side by side: a worker advances in chunks with
``advance_wall`` so that it stops itself at the soft budget, and the parent kills it at
the hard limit if it does not answer.
"""

from __future__ import annotations

import math
import multiprocessing as mp
import os
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from multiprocessing.connection import Connection, wait
from typing import Any

import numpy as np

__all__ = ["DEFAULT_LIMITS", "STATUSES", "Cell", "in_study_range", "run_cell", "run_cells"]

STATUSES = (
    "stable", "numerical_error", "value_error", "timeout", "nonfinite", "crashed", "error",
)  # fmt: skip
#: Arrays checked for finiteness at the end of a cell.
_FINITE_ARRAYS = ("pos", "vel", "u", "rho", "h", "f", "P", "T", "c", "acc", "dudt", "vsig")
#: Default factors of the engine's step limits (Courant, acceleration, conduction).
DEFAULT_LIMITS = {
    "courant": 0.3,
    "acceleration_factor": 0.3,
    "conduction_factor": 0.015,
    "temperature_factor": 0.3,
}


@dataclass(frozen=True)
class Cell:
    """One stability cell. ``limit_factor`` scales all three step limits of the engine."""

    T0: float
    thermostat: str  # "ST", "PT" or "timescale"
    tau: float | None
    dt_max: float
    n_ngb: int
    jitter: float
    n: int
    t_max: float
    limit_factor: float = 1.0
    seed: int = 1
    kappa0: float = 0.05
    alpha: float = 1.0
    ideal_gas: bool = False  # a = b = 0 (P = rho u, gamma = 2)
    sound_speed: str = "gadget2"  # sph.viscosity_sound_speed (the default)
    balsara: bool = True

    @property
    def model(self) -> str:
        """The viscosity options (sph.viscosity_sound_speed, sph.balsara) as a label."""
        return self.sound_speed + ("+balsara" if self.balsara else "")

    @property
    def coupling(self) -> str:
        if self.thermostat != "timescale":
            return self.thermostat
        return f"{self.tau:.0e}".replace("e-0", "e-").replace("e+0", "e")

    @property
    def step_setting(self) -> str:
        if self.dt_max >= 1.0:
            return f"lim×{self.limit_factor:g}"
        return f"{self.dt_max:g}"


def in_study_range(cell: Cell) -> bool:
    """Whether a cell lies inside the parameters the study uses (where failure is a bug).

    Every viscosity option (sound speed, Balsara switch) is inside: a user may pick any.
    """
    coupling_ok = cell.thermostat in ("ST", "PT") or (
        cell.tau is not None and 1e-4 * (1 - 1e-9) <= cell.tau <= 10.0 * (1 + 1e-9)
    )
    return (
        0.6 - 1e-9 <= cell.T0 <= 1.0 + 1e-9
        and coupling_ok
        and cell.dt_max <= 1e-3 * (1 + 1e-9)
        and cell.limit_factor <= 1.0
        and 64 <= cell.n_ngb <= 250
        and cell.jitter == 0.0
        and cell.kappa0 == 0.05
        and cell.alpha == 1.0
        and not cell.ideal_gas
    )


def _params(cell: Cell) -> Any:
    from spinodal import _engine

    p = _engine.Params()
    p.n_ngb = cell.n_ngb
    p.T0 = cell.T0
    p.kappa0 = cell.kappa0
    p.alpha_visc = cell.alpha
    if cell.ideal_gas:
        p.a, p.b = 0.0, 0.0
    p.viscosity_sound_speed = getattr(_engine.ViscositySoundSpeed, cell.sound_speed)
    p.balsara = cell.balsara
    p.dt_max = cell.dt_max
    p.threads = 1
    kinds = {
        "ST": _engine.ThermostatKind.scaling,
        "PT": _engine.ThermostatKind.none,
        "timescale": _engine.ThermostatKind.timescale,
    }
    p.thermostat = kinds[cell.thermostat]
    if cell.thermostat == "timescale":
        p.tau = float(cell.tau)  # type: ignore[arg-type]
    for name, value in DEFAULT_LIMITS.items():
        setattr(p, name, value * cell.limit_factor)
    return p


# Entries of Simulation.limits that are not step limits: the explicit conduction limit
# (RKL2 steps are limited by "conduction" instead), the RKL2 stage count and mode.
_NOT_STEP_LIMITS = {"dt", "conduction_explicit", "conduction_stages", "conduction_rkl2"}


def _dominant_limit(limits: dict[str, float], dt_max: float) -> str:
    named = {"dt_max": dt_max, **{k: v for k, v in limits.items() if k not in _NOT_STEP_LIMITS}}
    return min(named, key=lambda k: named[k])


def run_cell(
    cell: Cell, glass: str | os.PathLike[str], soft_wall_s: float = 60.0, chunk_s: float = 0.5
) -> dict[str, Any]:
    """Run one cell in this process; returns its record (never raises for the physics).

    The glass file is read, jittered (seeded by the cell's seed), quenched to T0 and
    advanced in chunks of at most ``chunk_s`` wall seconds until t_max or until
    ``soft_wall_s`` have passed.
    """
    from spinodal import _engine
    from spinodal.analysis import diagnostics as analysis
    from spinodal.ic.files import read_initial_conditions

    start = time.perf_counter()
    rec: dict[str, Any] = {
        "status": "stable", "quantity": "", "particle": -1, "value": math.nan,
        "fail_time": math.nan, "message": "", "t_reached": 0.0, "steps": 0,
        "dt_start": math.nan, "dt_end": math.nan, "dt_min": math.nan, "limit_start": "",
        "rho_max": math.nan, "T_min": math.nan, "T_max": math.nan, "mu_l": math.nan,
    }  # fmt: skip
    sim = None
    try:
        ic = read_initial_conditions(glass)
        pos = ic.pos
        if cell.jitter > 0:
            rng = np.random.default_rng(1000 + cell.seed)
            spacing = (np.prod(ic.box) / ic.n) ** (1.0 / 3.0)
            pos = np.mod(pos + rng.normal(0.0, cell.jitter * spacing, pos.shape), ic.box)
            pos[pos >= ic.box] = 0.0
        sim = _engine.Simulation(pos, ic.vel, ic.mass, ic.u, ic.box, _params(cell))
        sim.set_temperature(cell.T0)
        rec["dt_start"] = rec["dt_min"] = sim.dt
        rec["limit_start"] = _dominant_limit(dict(sim.limits), cell.dt_max)
        t_end = cell.t_max
        while sim.time < t_end - 1e-12 * max(1.0, t_end):
            if time.perf_counter() - start > soft_wall_s:
                rec["status"] = "timeout"
                rec["message"] = (
                    f"wall budget {soft_wall_s:g} s spent at t = {sim.time:.4g} (dt = {sim.dt:.3g})"
                )
                break
            sim.advance_wall(t_end, chunk_s)
            rec["dt_min"] = min(rec["dt_min"], sim.dt)
        if rec["status"] == "stable":
            bad = [k for k in _FINITE_ARRAYS if not np.all(np.isfinite(getattr(sim, k)))]
            if bad:
                rec["status"] = "nonfinite"
                rec["message"] = "non-finite values in " + ", ".join(bad)
    except _engine.NumericalError as err:
        rec.update(
            status="numerical_error", quantity=str(err.quantity), particle=int(err.particle),
            value=float(err.value), fail_time=float(err.time), message=str(err),
        )  # fmt: skip
    except ValueError as err:
        rec.update(status="value_error", message=str(err))
        if sim is not None:
            rec["fail_time"] = sim.time
    except Exception as err:  # anything else is reported, not hidden
        rec.update(status="error", message=f"{type(err).__name__}: {err}")
    if sim is not None:
        rec["t_reached"] = sim.time
        rec["steps"] = sim.step
        rec["dt_end"] = sim.dt
        rho, T = np.asarray(sim.rho), np.asarray(sim.T)
        if np.all(np.isfinite(rho)):
            rec["rho_max"] = float(rho.max())
            rec["mu_l"] = analysis.liquid_mass_fraction(sim.mass, rho)
        if np.all(np.isfinite(T)):
            rec["T_min"], rec["T_max"] = float(T.min()), float(T.max())
    rec["wall_s"] = time.perf_counter() - start
    return rec


def _worker(conn: Connection, soft_wall_s: float) -> None:
    """Worker loop: receive (key, cell, glass), send (key, record); None stops it."""
    while True:
        msg = conn.recv()
        if msg is None:
            return
        key, cell, glass = msg
        conn.send((key, run_cell(cell, glass, soft_wall_s)))


class _Slot:
    """A worker process, its pipe and the cell it runs."""

    def __init__(self, ctx: Any, soft_wall_s: float) -> None:
        self.conn, child = ctx.Pipe()
        self.proc = ctx.Process(target=_worker, args=(child, soft_wall_s), daemon=True)
        self.proc.start()
        child.close()
        self.task: tuple[int, Cell, str] | None = None
        self.started = 0.0

    def submit(self, task: tuple[int, Cell, str]) -> None:
        self.task, self.started = task, time.perf_counter()
        self.conn.send(task)

    def stop(self, kill: bool = False) -> None:
        if kill:
            self.proc.kill()
        else:
            try:
                self.conn.send(None)
            except OSError:
                pass
        self.proc.join(timeout=5)
        if self.proc.is_alive():
            self.proc.kill()
            self.proc.join()
        self.conn.close()


def run_cells(
    cells: Sequence[Cell],
    glasses: dict[tuple[int, int, int], str],
    jobs: int = 2,
    soft_wall_s: float = 60.0,
    hard_wall_s: float = 90.0,
    log: Callable[[str], None] | None = None,
) -> list[dict[str, Any]]:
    """Run cells in ``jobs`` worker processes; returns their records in input order.

    ``glasses`` maps (N, N_ngb, seed) to a glass file. A worker silent for longer than
    ``hard_wall_s`` on one cell is killed (status ``timeout``) and replaced; a worker
    that dies gives ``crashed``.
    """
    log = log or (lambda s: None)
    ctx = mp.get_context("spawn")
    pending = list(range(len(cells)))[::-1]
    results: dict[int, dict[str, Any]] = {}
    slots = [_Slot(ctx, soft_wall_s) for _ in range(max(1, min(jobs, len(cells))))]

    def next_task(slot: _Slot) -> None:
        if pending:
            k = pending.pop()
            c = cells[k]
            slot.submit((k, c, glasses[(c.n, c.n_ngb, c.seed)]))

    def lost(slot: _Slot, status: str, message: str) -> dict[str, Any]:
        return {
            "status": status, "message": message, "quantity": "", "particle": -1,
            "value": math.nan, "fail_time": math.nan, "t_reached": math.nan, "steps": -1,
            "wall_s": time.perf_counter() - slot.started,
        }  # fmt: skip

    try:
        for slot in slots:
            next_task(slot)
        while any(s.task is not None for s in slots):
            busy = [s for s in slots if s.task is not None]
            ready = wait([s.conn for s in busy], timeout=0.5)
            for i, s in enumerate(slots):
                if s.task is None:
                    continue
                key = s.task[0]
                if s.conn in ready:
                    try:
                        _, rec = s.conn.recv()
                    except (EOFError, OSError):
                        s.proc.join(timeout=5)
                        rec = lost(s, "crashed", f"worker died (exit code {s.proc.exitcode})")
                        s.stop(kill=True)
                        slots[i] = s = _Slot(ctx, soft_wall_s)
                    else:
                        s.task = None
                elif time.perf_counter() - s.started > hard_wall_s:
                    rec = lost(s, "timeout", f"no answer after {hard_wall_s:g} s: killed")
                    s.stop(kill=True)
                    slots[i] = s = _Slot(ctx, soft_wall_s)
                else:
                    continue
                results[key] = rec
                c = cells[key]
                log(
                    f"[stability] {len(results)}/{len(cells)} T0={c.T0:g} {c.coupling} "
                    f"dt={c.step_setting} ngb={c.n_ngb} jitter={c.jitter:g}: {rec['status']} "
                    f"{rec.get('quantity', '')} ({rec['wall_s']:.1f} s)"
                )
                next_task(s)
    finally:
        for s in slots:
            s.stop(kill=s.task is not None)
    return [results[k] for k in range(len(cells))]
