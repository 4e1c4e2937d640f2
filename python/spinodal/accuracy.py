"""Run time against error: work-precision studies (DESIGN.md section 5, issue 5).

Two kinds of problem, each swept over the resolution N, the neighbour number N_ngb and
the largest time step Δt_max, each run timed (wall and CPU seconds of that run alone,
one thread):

- the analytic problems of the test suite (``tests/python/test_engine_physics.py``):

  * ``sod``: Sod shock tube of the ideal gas γ = 2 (a = b = 0), volume-weighted L1
    errors of ρ, v_x and P at t = 0.1 against :func:`spinodal.riemann.exact_riemann`;
  * ``sound``: a travelling sound wave of relative amplitude 1e-3 in the supercritical
    fluid (T = 1.5, ρ = 0.5), relative error of the phase speed against
    c_s² = 2k_bT/(1 − bρ)² − 2aρ;
  * ``conduction``: a sinusoidal temperature mode on a frozen lattice, relative error of
    the fitted decay rate against κ0 k²/k_b;
  * ``thermostat``: the time-scale law T̄(t) = T0 + (T̄(0) − T0) e^(−t/τ) on a frozen
    lattice with conduction moving heat, and ST holding T̄ = T0 in a moving quench
    (largest relative deviations);

- the study's own observables (``study``): quenches of a glass to T0 = 0.8 for
  τ = 10⁻⁴, τ = 10¹ and PT up to ``t_max`` (3 for ``full``, 2 for ``small``), each
  setting compared with the reference setting (the highest resolution of the budget)
  by RMS differences over the common output times of ξ_l(t) (eq. 17, as the run files
  compute it), ξ_l on a common grid (see :func:`grid_domain_length`), μ_l(t), T̄(t) and
  ρ_l(t), and by the difference of the onset time (μ_l first reaching 0.1). Glass-seed
  replicas at a cheap setting give the statistical floor: the same metrics between runs
  that differ only in the glass seed.

Length scales: every box is the unit cube, so ξ_l is in the same physical units at any
N; but eq. 17 measures distances between particle centres, so a coarse run sees its
interfaces a fraction of its own particle spacing further away. The grid variant
classifies the points of a fixed 64³ grid by their nearest particle and applies eq. 17
to the grid points, which removes that N-dependent offset.

``python -m spinodal.accuracy --problems sod,sound,conduction,thermostat,study --out-dir
DIR [--budget small|full]`` writes ``DIR/work_precision_<problem>.csv`` (one row per run
and error kind), ``DIR/work_precision.csv`` (all of them), ``DIR/study_timeseries.csv``
and one figure per problem, ``DIR/work_precision_<problem>.pdf`` and ``.png``.
``small`` (reference N = 4096, N_ngb = 64, Δt_max = 10⁻³, t_max = 2) took 4 min 57 s on
two idle cores, glasses included; ``full`` (reference N = 32768, N_ngb = 64, t_max = 3)
took 26 min (``snakemake --cores 2 accuracy --config "accuracy={budget: full,
stability_budget: small}"``, 2026-12-13). ``--cost cpu_s`` plots CPU seconds, which a
machine shared with other work disturbs less than wall time.

What the full budget said (T0 = 0.8, t <= 3; docs/accuracy/ holds the numbers):
Δt_max from 5 × 10⁻⁴ to 5 × 10⁻³ changes no observable by more than the spread between
glass seeds (the RMS μ_l error against the reference is 0.332 to 0.334 at N = 4096 for
every Δt_max, 0.123 and 0.124 at N = 16384 for 10⁻³ and 5 × 10⁻³). The resolution moves
everything far beyond that spread: μ_l reaches 0.1 at t = 0.5 (reference 32768/64),
0.6-0.7 (16384/64), 0.8-0.9 (8192/64), 1.1-1.2 (4096/64), 1.3-1.4 (8192/128), 1.5
(4096/100) and not before t = 3 at 4096/250; the largest RMS μ_l error over the three
scenes falls 0.33 -> 0.23 -> 0.12 from N = 4096 to 16384 at N_ngb = 64, against 0.43 at
4096/100 and 0.70 at 4096/250 (seed spread 0.010). Fewer neighbours at the same cost
come closer still (0.13 at 2048/32, 0.11 at 4096/40), where the kernel's self term
(20.6 neighbour masses) biases the density; the reference itself is not converged.
"""

from __future__ import annotations

import argparse
import math
import multiprocessing as mp
import os
import sys
import time
from collections.abc import Callable, Iterable, Sequence
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
from scipy.spatial import cKDTree

from spinodal import _engine

__all__ = [
    "BUDGETS",
    "COLUMNS",
    "PROBLEMS",
    "SCENES",
    "Budget",
    "StudySetting",
    "conduction_case",
    "ensure_glass",
    "grid_domain_length",
    "main",
    "observable_errors",
    "onset_time",
    "plot_work_precision",
    "quench_series",
    "run_problems",
    "sod_case",
    "sound_case",
    "study_sweep",
    "sweep_analytic",
    "thermostat_case",
]

#: Columns every row of a work-precision table has (more may follow).
COLUMNS = ["problem", "N", "n_ngb", "dt_max", "wall_s", "error", "error_kind"]
PROBLEMS = ("sod", "sound", "conduction", "thermostat", "study")
#: dt_max large enough that the Courant, acceleration and conduction limits set the step.
COURANT_LIMITED = 1.0

#: The study's scenes: name -> (thermostat kind, tau).
SCENES: dict[str, tuple[str, float | None]] = {
    "tau=1e-4": ("timescale", 1e-4),
    "tau=1e1": ("timescale", 10.0),
    "PT": ("none", None),
}
#: Liquid mass fraction above which a run counts as separated (ξ and ρ_l windows).
SEPARATED_MU = 0.05
#: Liquid mass fraction that defines the onset time.
ONSET_MU = 0.1
#: Points per side of the common grid of :func:`grid_domain_length` (spacing 1/64).
GRID_POINTS = 64
#: Time between evaluations of the grid ξ (0.4 s each at 64³; the other observables are
#: computed at every output time).
GRID_INTERVAL = 0.5


def _params(threads: int = 1, **kw: Any) -> _engine.Params:
    """Engine parameters: the paper's defaults, overridden by ``kw``."""
    p = _engine.Params()
    p.threads = threads
    for key, value in kw.items():
        if not hasattr(p, key):
            raise AttributeError(f"Params has no {key!r}")
        setattr(p, key, value)
    return p


def _lattice(n: tuple[int, int, int], spacing: float) -> np.ndarray:
    """Simple cubic lattice of n[0] x n[1] x n[2] points at cell centres, shape (N, 3)."""
    axes = [(np.arange(nk) + 0.5) * spacing for nk in n]
    return np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1).reshape(-1, 3)


def _h_over_spacing(n_ngb: int) -> float:
    """Support radius in lattice spacings of a uniform lattice: (3 N_ngb / 4 pi)^(1/3)."""
    return (3.0 * n_ngb / (4.0 * math.pi)) ** (1.0 / 3.0)


def _slab_width(n_ngb: int) -> int:
    """Even cross-section (in spacings) of a slab box that keeps h below half its side."""
    return max(4, 2 * math.ceil(1.03 * _h_over_spacing(n_ngb)))


def _by_id(sim: _engine.Simulation, view: np.ndarray) -> np.ndarray:
    out = np.empty_like(view)
    out[np.asarray(sim.ids)] = view
    return out


class _Timer:
    """Wall and CPU seconds of a block (CPU: this process, all its threads)."""

    def __enter__(self) -> _Timer:
        self._wall, self._cpu = time.perf_counter(), time.process_time()
        return self

    def __exit__(self, *exc: object) -> None:
        self.wall = time.perf_counter() - self._wall
        self.cpu = time.process_time() - self._cpu


def _rows(
    problem: str,
    n: int,
    n_ngb: int,
    dt_max: float,
    timer: _Timer,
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
            "label": f"{resolution}/{n_ngb}/{_dt_text(dt_max)}",
        }
        for kind, err in errors.items()
    ]


def _dt_text(dt_max: float) -> str:
    return "lim" if dt_max >= COURANT_LIMITED else f"{dt_max:g}"


# ------------------------------------------------------------------ analytic problems


def sod_case(
    n_dense: int, n_ngb: int = 100, dt_max: float = COURANT_LIMITED, threads: int = 1
) -> list[dict[str, Any]]:
    """Sod tube, ideal gas γ = 2 (a = b = 0, P = ρu), the set-up of the test suite.

    Periodic box 1 x Ly x Ly: ρ = 1, P = 1 in [0.25, 0.75) on a lattice of spacing
    d = 0.5/n_dense, ρ = 0.125, P = 0.1 outside (spacing 2d), equal masses; Ly = ny d
    with ny the smallest multiple of 4 (at least 8) that keeps h of the light gas below
    Ly/2. Conduction off, viscosity on, no thermostat. At t = 0.1 the two mirror-image
    problems have not met. Rows: volume-weighted L1 errors of ρ, v_x, P over the folded
    slab [0.5, 1) (``L1_rho``, ``L1_v``, ``L1_P``). ``N`` is the particle count.
    """
    from spinodal.riemann import sod_l1_errors

    if n_dense < 4 or n_dense % 2:
        raise ValueError(f"n_dense: must be even and >= 4 (got {n_dense})")
    h_light = (6.0 * n_ngb / math.pi) ** (1.0 / 3.0)  # in spacings d
    ny = max(8, 4 * math.ceil(2.04 * h_light / 4.0))
    d = 0.5 / n_dense
    dense = _lattice((n_dense, ny, ny), d)
    dense[:, 0] += 0.25
    light = _lattice((n_dense // 2, ny // 2, ny // 2), 2.0 * d)
    light[:, 0] = np.mod(light[:, 0] + 0.75, 1.0)
    pos = np.vstack([dense, light])
    u = np.r_[np.full(len(dense), 1.0), np.full(len(light), 0.1 / 0.125)]  # u = P/rho
    mass = np.full(len(pos), d**3)
    box = np.array([1.0, ny * d, ny * d])
    p = _params(
        threads, a=0.0, b=0.0, n_ngb=n_ngb, conduction=False, viscosity=True,
        thermostat=_engine.ThermostatKind.none, dt_max=dt_max,
    )  # fmt: skip
    t = 0.1
    with _Timer() as timer:
        sim = _engine.Simulation(pos, np.zeros_like(pos), mass, u, box, p)
        sim.advance_to(t)
    rho = np.array(sim.rho)
    l1 = sod_l1_errors(sim.pos[:, 0], sim.vel[:, 0], rho, sim.P, np.asarray(sim.mass) / rho, t)
    errors = {f"L1_{name}": value for name, value in l1.items()}
    return _rows("sod", len(pos), n_ngb, dt_max, timer, sim.step, errors, n_dense, threads)


def sound_case(
    nx: int, n_ngb: int = 100, dt_max: float = COURANT_LIMITED, threads: int = 1
) -> list[dict[str, Any]]:
    """Sound wave in the supercritical vdW fluid (T = 1.5, ρ = 0.5, a = 2, b = 0.5).

    Lattice nx x ny x ny of spacing 1/nx (ny from N_ngb, see :func:`_slab_width`), a
    right-moving adiabatic wave of relative amplitude 1e-3 along x, conduction off,
    viscosity on, no thermostat, followed for one period. Row ``speed``: |ω/k − c_s|/c_s
    with c_s from the measured mean SPH density of the unperturbed lattice.
    """
    a, b, T0, rho0, eps = 2.0, 0.5, 1.5, 0.5, 1e-3
    ny = _slab_width(n_ngb)
    d = 1.0 / nx
    lat = _lattice((nx, ny, ny), d)
    box = np.array([nx, ny, ny]) * d
    k = 2.0 * np.pi / box[0]
    mass = np.full(len(lat), rho0 * box.prod() / len(lat))
    p = _params(
        threads, n_ngb=n_ngb, conduction=False, thermostat=_engine.ThermostatKind.none,
        dt_max=dt_max,
    )  # fmt: skip
    u0 = np.full(len(lat), T0 - a * rho0)
    rest = _engine.Simulation(lat, np.zeros_like(lat), mass, u0, box, p)
    rho_bar = float(np.mean(rest.rho))
    del rest
    cs = math.sqrt(2.0 * T0 / (1.0 - b * rho_bar) ** 2 - 2.0 * a * rho_bar)
    pos = lat.copy()
    pos[:, 0] += eps / k * np.sin(k * lat[:, 0])
    vel = np.zeros_like(lat)
    vel[:, 0] = -cs * eps * np.cos(k * lat[:, 0])
    times, phases = [], []
    with _Timer() as timer:
        sim = _engine.Simulation(pos, vel, mass, u0, box, p)
        rho = _by_id(sim, np.asarray(sim.rho))
        sim.set_temperature(T0 * (1.0 / rho_bar - b) / (1.0 / rho - b))
        for t in np.linspace(0.0, box[0] / cs, 21):
            sim.advance_to(float(t))
            x = np.asarray(sim.pos)[:, 0]
            mode = np.mean(np.asarray(sim.vel)[:, 0] * np.exp(-1j * k * x))
            times.append(sim.time)
            phases.append(np.angle(mode))
    omega = -np.polyfit(times, np.unwrap(phases), 1)[0]
    errors = {"speed": abs(omega / k / cs - 1.0)}
    return _rows("sound", len(lat), n_ngb, dt_max, timer, sim.step, errors, nx, threads)


def conduction_case(
    nx: int, n_ngb: int = 100, dt_max: float = COURANT_LIMITED, threads: int = 1
) -> list[dict[str, Any]]:
    """Decay of T = 1.5 + 0.1 sin(2πx/Lx) on a frozen lattice nx x ny x ny (κ0 = 0.05).

    Spacing 1/nx, ρ0 = 0.5, the paper's vdW constants, momentum off (so only conduction
    changes u); the step is the engine's explicit conduction limit unless dt_max is
    smaller. The mode amplitude is fitted over half a decay time. Row ``rate``:
    |fitted rate / (κ0 k²/k_b) − 1|.

    This measures the SPH conduction operator, so it runs the explicit integrator: RKL2
    (the default) would take the half decay time in one or two super-steps here, where no
    other limit binds; its time error is tested on its own in
    tests/python/test_engine_physics.py (second order, 6e-4 of the amplitude at 40
    explicit steps).
    """
    kappa0 = 0.05
    ny = _slab_width(n_ngb)
    d = 1.0 / nx
    pos = _lattice((nx, ny, ny), d)
    box = np.array([nx, ny, ny]) * d
    k = 2.0 * np.pi / box[0]
    T = 1.5 + 0.1 * np.sin(k * pos[:, 0])
    mass = np.full(len(pos), 0.5 * box.prod() / len(pos))
    p = _params(
        threads,
        n_ngb=n_ngb,
        momentum=False,
        conduction=True,
        kappa0=kappa0,
        dt_max=dt_max,
        conduction_integrator=_engine.ConductionIntegrator.in_force_pass,
    )
    rate = kappa0 * k**2
    times, amps = [], []
    with _Timer() as timer:
        sim = _engine.Simulation(pos, np.zeros_like(pos), mass, T - 1.0, box, p)
        sim.set_temperature(T)
        sim.advance(1)
        for t in np.linspace(sim.time, 0.5 / rate, 6):
            sim.advance_to(float(t))
            x = np.asarray(sim.pos)[:, 0]
            Ti = np.asarray(sim.T)
            times.append(sim.time)
            amps.append(float(2.0 * np.mean((Ti - Ti.mean()) * np.sin(k * x))))
    fit_rate = -np.polyfit(times, np.log(amps), 1)[0]
    errors = {"rate": abs(fit_rate / rate - 1.0)}
    return _rows("conduction", len(pos), n_ngb, dt_max, timer, sim.step, errors, nx, threads)


def _jittered_lattice(n: int, jitter: float, seed: int) -> np.ndarray:
    rng = np.random.default_rng(seed)
    d = 1.0 / n
    pos = _lattice((n, n, n), d) + rng.uniform(-jitter, jitter, (n**3, 3)) * d
    return np.mod(pos, 1.0)


def thermostat_case(
    n: int, n_ngb: int = 40, dt_max: float = 1e-3, threads: int = 1
) -> list[dict[str, Any]]:
    """The two thermostat laws, on an n³ jittered lattice (ρ0 = 0.5).

    ``timescale_law``: frozen particles, T uniform in 1..2, conduction on (it moves heat
    but keeps T̄), τ = 0.05, T0 = 0.8; the largest relative deviation of T̄ from
    T0 + (T̄(0) − T0) e^(−t/τ) at four times off the step grid, up to t = 0.2.
    ``ST_hold``: a moving quench to T0 = 0.8 (inside the spinodal) with every module on
    and the scaling thermostat, 100 steps; the largest |T̄/T0 − 1|.
    Both are exact in the engine's splitting, so these errors are round-off.
    """
    rho0, T0, tau = 0.5, 0.8, 0.05
    pos = _jittered_lattice(n, 0.2, seed=5)
    mass = np.full(n**3, rho0 / n**3)
    T_init = np.random.default_rng(6).uniform(1.0, 2.0, n**3)
    p = _params(
        threads, n_ngb=n_ngb, momentum=False, conduction=True, dt_max=dt_max,
        thermostat=_engine.ThermostatKind.timescale, T0=T0, tau=tau,
    )  # fmt: skip
    worst = 0.0
    with _Timer() as t1:
        sim = _engine.Simulation(pos, np.zeros_like(pos), mass, T_init - 2 * rho0, np.ones(3), p)
        sim.set_temperature(T_init)
        T_bar0 = sim.mean_temperature()
        for t in (0.011, 0.05, 0.1234, 0.2):
            sim.advance_to(t)
            expected = T0 + (T_bar0 - T0) * math.exp(-sim.time / tau)
            worst = max(worst, abs(sim.mean_temperature() / expected - 1.0))
    rows = _rows(
        "thermostat", n**3, n_ngb, dt_max, t1, sim.step, {"timescale_law": worst}, n, threads
    )
    p = _params(
        threads, n_ngb=n_ngb, thermostat=_engine.ThermostatKind.scaling, T0=T0, dt_max=dt_max
    )
    pos = _jittered_lattice(n, 0.2, seed=7)
    worst = 0.0
    with _Timer() as t2:
        sim = _engine.Simulation(pos, np.zeros_like(pos), mass, np.full(n**3, 0.5), np.ones(3), p)
        sim.set_temperature(T0)
        for _ in range(10):
            sim.advance(10)
            worst = max(worst, abs(sim.mean_temperature() / T0 - 1.0))
    rows += _rows("thermostat", n**3, n_ngb, dt_max, t2, sim.step, {"ST_hold": worst}, n, threads)
    return rows


_CASES: dict[str, Callable[..., list[dict[str, Any]]]] = {
    "sod": sod_case,
    "sound": sound_case,
    "conduction": conduction_case,
    "thermostat": thermostat_case,
}


@dataclass(frozen=True)
class AnalyticSweep:
    """One-at-a-time sweeps around a base: resolutions at each of ``ngb_for_n``, then
    N_ngb and dt_max at the base resolution."""

    base: tuple[int, int, float]  # (resolution, n_ngb, dt_max)
    resolutions: tuple[int, ...]
    ngb: tuple[int, ...]
    dt_max: tuple[float, ...]
    ngb_for_n: tuple[int, ...] = ()

    def cases(self) -> list[tuple[int, int, float]]:
        res0, ngb0, dt0 = self.base
        out: list[tuple[int, int, float]] = []
        for k in self.ngb_for_n or (ngb0,):
            out += [(r, k, dt0) for r in self.resolutions]
        out += [(res0, k, dt0) for k in self.ngb]
        out += [(res0, ngb0, dt) for dt in self.dt_max]
        return list(dict.fromkeys(out))  # unique, in order


# ------------------------------------------------------------------ the study's observables


@dataclass(frozen=True)
class StudySetting:
    """One numerical setting of a quench: N, N_ngb, Δt_max and the glass seed."""

    n: int
    n_ngb: int
    dt_max: float
    seed: int = 1

    @property
    def label(self) -> str:
        s = f"{self.n}/{self.n_ngb}/{self.dt_max:g}"
        return s if self.seed == 1 else f"{s} s{self.seed}"

    def with_seed(self, seed: int) -> StudySetting:
        return StudySetting(self.n, self.n_ngb, self.dt_max, seed)


@dataclass(frozen=True)
class Budget:
    """Everything a budget sweeps."""

    name: str
    sweeps: dict[str, AnalyticSweep]
    t_max: float
    reference: StudySetting
    variants: tuple[StudySetting, ...]
    replica: StudySetting
    replica_seeds: tuple[int, ...]
    interval: float = 0.1
    T0: float = 0.8
    scenes: tuple[str, ...] = tuple(SCENES)


BUDGETS: dict[str, Budget] = {
    "small": Budget(
        name="small",
        sweeps={
            "sod": AnalyticSweep((32, 100, 1.0), (16, 32, 64), (50, 64, 200), (2e-3, 5e-4)),
            "sound": AnalyticSweep((48, 100, 1.0), (24, 48, 96), (50, 64, 200), (1e-3, 2.5e-4)),
            "conduction": AnalyticSweep(
                (48, 100, 1.0), (24, 48, 96), (50, 64, 200), (5e-4, 2.5e-4)
            ),
            "thermostat": AnalyticSweep((8, 40, 1e-3), (6, 8, 12), (64, 100), (4e-3, 2.5e-4)),
        },
        t_max=2.0,
        reference=StudySetting(4096, 64, 1e-3),
        variants=(
            StudySetting(2048, 64, 1e-3),
            StudySetting(2048, 32, 1e-3),
            StudySetting(4096, 64, 2e-3),
            StudySetting(4096, 64, 5e-3),
        ),
        replica=StudySetting(2048, 64, 1e-3),
        replica_seeds=(1, 2, 3),
    ),
    "full": Budget(
        name="full",
        sweeps={
            "sod": AnalyticSweep(
                (64, 100, 1.0), (16, 32, 64, 128), (50, 150, 250), (2e-3, 5e-4), (64, 100)
            ),
            "sound": AnalyticSweep(
                (96, 100, 1.0), (24, 48, 96, 192), (50, 150, 250), (1e-3, 2.5e-4), (64, 100)
            ),
            "conduction": AnalyticSweep(
                (96, 100, 1.0), (24, 48, 96, 192), (50, 150, 250), (2.5e-4, 1e-4), (64, 100)
            ),
            "thermostat": AnalyticSweep((8, 40, 1e-3), (6, 8, 12, 16), (64, 100), (4e-3, 2.5e-4)),
        },
        t_max=3.0,
        reference=StudySetting(32768, 64, 1e-3),
        variants=(
            StudySetting(16384, 64, 1e-3),
            StudySetting(16384, 64, 5e-3),
            StudySetting(8192, 64, 1e-3),
            StudySetting(8192, 128, 1e-3),
            StudySetting(4096, 64, 5e-4),
            StudySetting(4096, 64, 1e-3),
            StudySetting(4096, 64, 2e-3),
            StudySetting(4096, 64, 5e-3),
            StudySetting(4096, 100, 1e-3),
            StudySetting(4096, 250, 1e-3),
            StudySetting(4096, 40, 1e-3),
            StudySetting(2048, 32, 1e-3),
        ),
        replica=StudySetting(4096, 64, 1e-3),
        replica_seeds=(1, 2, 3),
    ),
}


def ensure_glass(n: int, n_ngb: int, seed: int, glass_dir: str | os.PathLike[str]) -> Path:
    """The glass of (N, N_ngb, seed), made once with the workflow's settings, then cached."""
    from spinodal.glass import make_glass
    from spinodal.io import write_initial_conditions

    path = Path(glass_dir) / f"glass_N{n}_ngb{n_ngb}_seed{seed}.nc"
    if not path.exists():
        path.parent.mkdir(parents=True, exist_ok=True)
        result = make_glass(n, seed, n_ngb=n_ngb, threads=1)
        write_initial_conditions(path, result.ic)
    return path


def grid_domain_length(
    pos: np.ndarray,
    rho: np.ndarray,
    box: np.ndarray,
    points: int = GRID_POINTS,
    rho_threshold: float = 2.0 / 3.0,
) -> float:
    """ξ_l (eq. 17) on a fixed grid: resolution-independent up to the grid spacing.

    Each of points³ cell centres takes the phase of its nearest particle; ξ is the mean,
    over liquid grid points, of the periodic distance to the nearest vapour grid point.
    NaN when either phase is empty on the grid.
    """
    from spinodal.analysis import wrap_positions

    box = np.asarray(box, dtype=np.float64)
    axes = [(np.arange(points) + 0.5) * (L / points) for L in box]
    grid = np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1).reshape(-1, 3)
    _, nearest = cKDTree(wrap_positions(pos, box), boxsize=box).query(grid, k=1, workers=1)
    liquid = np.asarray(rho)[nearest] > rho_threshold
    if liquid.all() or not liquid.any():
        return float("nan")
    dist, _ = cKDTree(grid[~liquid], boxsize=box).query(grid[liquid], k=1, workers=1)
    return float(np.mean(dist))


def quench_series(
    glass: str | os.PathLike[str],
    n_ngb: int,
    dt_max: float,
    scene: str,
    T0: float = 0.8,
    t_max: float = 3.0,
    interval: float = 0.1,
    threads: int = 1,
    grid_interval: float = GRID_INTERVAL,
) -> dict[str, Any]:
    """One quench of a glass file, as the run driver does it, with in-situ observables.

    The run configuration goes through :func:`spinodal.config.load_config` and
    :func:`spinodal.engine.make_params` (the study's defaults: κ0 = 0.05, Courant 0.3);
    the quench sets T = T0. Returns the times and ``xi_l``, ``mu_l``, ``T_mean``,
    ``rho_l`` there, ``xi_grid`` at multiples of ``grid_interval`` (NaN in between; 0
    while the grid holds no liquid), plus ``wall_s`` and ``cpu_s`` (the run with the
    in-situ observables of the run driver, the grid ξ excluded), ``engine_wall_s``,
    ``analysis_cpu_s`` (the grid ξ), ``steps`` and ``h_mean`` (at t = 0).
    """
    from spinodal import analysis, engine
    from spinodal.config import load_config
    from spinodal.io import read_initial_conditions

    kind, tau = SCENES[scene]
    thermostat: dict[str, Any] = {"kind": kind, "T0": T0}
    if tau is not None:
        thermostat["tau"] = tau
    cfg = load_config(
        {
            "sph": {"n_ngb": n_ngb},
            "thermostat": thermostat,
            "quench": {"T0": T0},
            "time": {"dt_max": dt_max, "t_max": t_max},
            "threads": threads,
        }
    )
    ic = read_initial_conditions(glass)
    times = interval * np.arange(int(round(t_max / interval)) + 1)
    grid_every = max(1, int(round(grid_interval / interval)))
    series: dict[str, list[float]] = {k: [] for k in ("xi_l", "xi_grid", "mu_l", "T_mean")}
    series["rho_l"] = []
    engine_wall = 0.0
    grid_wall = grid_cpu = 0.0
    with _Timer() as timer:
        sim = engine.make_simulation(ic, engine.make_params(cfg))
        sim.set_temperature(T0)
        h_mean = float(np.mean(sim.h))
        for k, t in enumerate(times):
            start = time.perf_counter()
            sim.advance_to(float(t))
            engine_wall += time.perf_counter() - start
            pos, rho, box = np.asarray(sim.pos), np.asarray(sim.rho), np.asarray(sim.box)
            mu_l = analysis.liquid_mass_fraction(sim.mass, rho)
            series["xi_l"].append(analysis.liquid_domain_length(pos, rho, box, workers=1))
            series["mu_l"].append(mu_l)
            series["T_mean"].append(float(np.mean(sim.T)))
            series["rho_l"].append(analysis.phase_tracks(rho, sim.T, sim.mass)["rho_l"])
            xi_grid = math.nan
            if k % grid_every == 0:
                with _Timer() as g:
                    xi_grid = grid_domain_length(pos, rho, box) if mu_l > 0 else 0.0
                grid_wall, grid_cpu = grid_wall + g.wall, grid_cpu + g.cpu
                xi_grid = 0.0 if math.isnan(xi_grid) and mu_l < 0.5 else xi_grid
            series["xi_grid"].append(xi_grid)
    out: dict[str, Any] = {k: np.asarray(v) for k, v in series.items()}
    out.update(
        t=times, wall_s=timer.wall - grid_wall, cpu_s=timer.cpu - grid_cpu,
        engine_wall_s=engine_wall, analysis_cpu_s=grid_cpu, steps=int(sim.step),
        h_mean=h_mean, n=int(ic.n),
    )  # fmt: skip
    return out


def onset_time(t: np.ndarray, mu_l: np.ndarray, level: float = ONSET_MU) -> float:
    """First time μ_l reaches ``level`` (linear interpolation); t[-1] if it never does."""
    above = np.flatnonzero(np.asarray(mu_l) >= level)
    if len(above) == 0:
        return float(t[-1])
    k = int(above[0])
    if k == 0:
        return float(t[0])
    m0, m1 = mu_l[k - 1], mu_l[k]
    return float(t[k - 1] + (t[k] - t[k - 1]) * (level - m0) / (m1 - m0))


def _on_grid(t_from: np.ndarray, values: np.ndarray, t_to: np.ndarray) -> np.ndarray:
    """Interpolate the finite samples of ``values`` onto ``t_to`` (NaN outside them)."""
    v = np.asarray(values, dtype=float)
    ok = np.isfinite(v)
    if not ok.any():
        return np.full(len(t_to), np.nan)
    tf = np.asarray(t_from)[ok]
    out = np.interp(t_to, tf, v[ok])
    # Keep only target times that coincide with a computed sample.
    near = np.min(np.abs(np.asarray(t_to)[:, None] - tf[None, :]), axis=1)
    return np.where(near < 1e-9 * max(1.0, float(tf.max())), out, np.nan)


def _rms(x: np.ndarray) -> float:
    return float(np.sqrt(np.mean(np.square(x)))) if len(x) else float("nan")


def observable_errors(run: dict[str, Any], ref: dict[str, Any]) -> dict[str, float]:
    """Errors of a quench series against a reference series (interpolated onto its times).

    - ``mu_l``, ``T_mean``: RMS difference over every output time after t = 0;
    - ``xi_l``, ``xi_grid``: RMS difference over the times where either run is separated
      (μ_l ≥ 0.05), ξ of a run without liquid counted as 0 (``xi_grid`` only at the
      times where both have it);
    - ``rho_l``: RMS difference over the times where both are separated;
    - ``t_onset``: |difference| of the times at which μ_l first reaches 0.1.
    """
    t = np.asarray(ref["t"])
    keep = t > 0
    t_run = np.asarray(run["t"])

    def on_ref(name: str) -> np.ndarray:
        return np.interp(t, t_run, np.asarray(run[name], dtype=float))

    mu_run, mu_ref = on_ref("mu_l"), np.asarray(ref["mu_l"])
    either = keep & ((mu_run >= SEPARATED_MU) | (mu_ref >= SEPARATED_MU))
    both = keep & (mu_run >= SEPARATED_MU) & (mu_ref >= SEPARATED_MU)
    out = {
        "mu_l": _rms((mu_run - mu_ref)[keep]),
        "T_mean": _rms((on_ref("T_mean") - np.asarray(ref["T_mean"]))[keep]),
    }
    a = np.nan_to_num(on_ref("xi_l"), nan=0.0)
    b = np.nan_to_num(np.asarray(ref["xi_l"], dtype=float), nan=0.0)
    out["xi_l"] = _rms((a - b)[either])
    # xi_grid is NaN where it was not computed (0 where there was no liquid).
    a, b = _on_grid(t_run, run["xi_grid"], t), np.asarray(ref["xi_grid"], dtype=float)
    out["xi_grid"] = _rms((a - b)[either & np.isfinite(a) & np.isfinite(b)])
    out["rho_l"] = _rms((on_ref("rho_l") - np.asarray(ref["rho_l"]))[both])
    out["t_onset"] = abs(onset_time(t_run, run["mu_l"]) - onset_time(t, ref["mu_l"]))
    return out


def _quench_task(args: tuple[str, StudySetting, str, float, float, float]) -> dict[str, Any]:
    glass, setting, scene, T0, t_max, interval = args
    res = quench_series(glass, setting.n_ngb, setting.dt_max, scene, T0, t_max, interval)
    res["setting"], res["scene"] = setting, scene
    return res


def _glass_task(args: tuple[int, int, int, str]) -> str:
    return str(ensure_glass(*args))


def _map(fn: Callable[[Any], Any], tasks: Sequence[Any], jobs: int) -> list[Any]:
    """``[fn(t) for t in tasks]``, in ``jobs`` spawned processes when jobs > 1."""
    if jobs <= 1 or len(tasks) <= 1:
        return [fn(t) for t in tasks]
    with ProcessPoolExecutor(max_workers=jobs, mp_context=mp.get_context("spawn")) as pool:
        return list(pool.map(fn, tasks))


def study_sweep(
    budget: Budget,
    glass_dir: str | os.PathLike[str],
    jobs: int = 2,
    log: Callable[[str], None] | None = None,
) -> tuple[pd.DataFrame, pd.DataFrame]:
    """Quenches of every scene at the reference, the variants and the seed replicas.

    Returns (errors, series): ``errors`` has the :data:`COLUMNS` plus ``scene``,
    ``seed``, ``role`` (``variant``, ``seed_spread`` or ``reference`` with error 0),
    ``label``, ``cpu_s``, ``steps``, ``t_max``; a ``seed_spread`` row compares two seeds
    of the replica setting (its wall_s is their mean). ``series`` holds every time series.
    """
    log = log or (lambda s: None)
    replicas = [budget.replica.with_seed(s) for s in budget.replica_seeds]
    settings = list(dict.fromkeys([budget.reference, *budget.variants, *replicas]))
    glass_keys = sorted({(s.n, s.n_ngb, s.seed) for s in settings}, key=lambda k: -k[0] * k[1])
    start = time.perf_counter()
    glasses = _map(_glass_task, [(*k, str(glass_dir)) for k in glass_keys], jobs)
    glass_of = dict(zip(glass_keys, glasses, strict=True))
    log(f"[accuracy] study: {len(glass_keys)} glasses ready ({time.perf_counter() - start:.0f} s)")

    def cost(s: StudySetting) -> float:
        return s.n * (s.n_ngb + 30) / s.dt_max

    tasks = [
        (glass_of[(s.n, s.n_ngb, s.seed)], s, scene, budget.T0, budget.t_max, budget.interval)
        for s in sorted(settings, key=cost, reverse=True)
        for scene in budget.scenes
    ]
    log(f"[accuracy] study: {len(tasks)} quenches to t = {budget.t_max:g}")
    results = _map(_quench_task, tasks, jobs)
    log(f"[accuracy] study: done ({time.perf_counter() - start:.0f} s)")
    by_key = {(r["scene"], r["setting"]): r for r in results}

    rows: list[dict[str, Any]] = []
    series_rows: list[pd.DataFrame] = []

    def add(scene: str, s: StudySetting, role: str, errs: dict[str, float], res: Any) -> None:
        for kind, err in errs.items():
            rows.append(
                {
                    "problem": "study", "N": s.n, "n_ngb": s.n_ngb, "dt_max": s.dt_max,
                    "wall_s": res["wall_s"], "error": err, "error_kind": kind,
                    "scene": scene, "seed": s.seed, "role": role, "label": res["label"],
                    "cpu_s": res["cpu_s"], "steps": res["steps"], "t_max": budget.t_max,
                    "h_mean": res["h_mean"],
                }
            )  # fmt: skip

    for scene in budget.scenes:
        ref = by_key[(scene, budget.reference)]
        for s in settings:
            r = by_key[(scene, s)]
            series = pd.DataFrame({k: r[k] for k in ("t", "xi_l", "xi_grid", "mu_l", "T_mean")})
            series["rho_l"] = r["rho_l"]
            series.insert(0, "label", s.label)
            series.insert(0, "scene", scene)
            series_rows.append(series)
            if s == budget.reference:
                zero = dict.fromkeys(observable_errors(ref, ref), 0.0)
                add(scene, s, "reference", zero, {**r, "label": s.label})
            elif s in budget.variants or s.seed == 1:
                add(scene, s, "variant", observable_errors(r, ref), {**r, "label": s.label})
        for i, a in enumerate(replicas):
            for b in replicas[i + 1 :]:
                ra, rb = by_key[(scene, a)], by_key[(scene, b)]
                pair = {
                    "wall_s": 0.5 * (ra["wall_s"] + rb["wall_s"]),
                    "cpu_s": 0.5 * (ra["cpu_s"] + rb["cpu_s"]),
                    "steps": ra["steps"],
                    "h_mean": ra["h_mean"],
                    "label": f"{budget.replica.label} seeds {a.seed}-{b.seed}",
                }
                add(scene, b, "seed_spread", observable_errors(rb, ra), pair)
    return pd.DataFrame(rows), pd.concat(series_rows, ignore_index=True)


# ------------------------------------------------------------------ sweeps and the CLI


def _analytic_task(args: tuple[str, int, int, float]) -> list[dict[str, Any]]:
    problem, res, ngb, dt = args
    return _CASES[problem](res, ngb, dt)


def sweep_analytic(
    problem: str, sweep: AnalyticSweep | Iterable[tuple[int, int, float]], jobs: int = 1
) -> pd.DataFrame:
    """Every case of ``sweep`` (an :class:`AnalyticSweep` or (resolution, N_ngb, dt_max)
    triples) of an analytic problem; one row per case and error kind."""
    if problem not in _CASES:
        raise ValueError(f"problem: one of {', '.join(_CASES)} (got {problem!r})")
    cases = sweep.cases() if isinstance(sweep, AnalyticSweep) else list(sweep)
    cases = sorted(cases, key=lambda c: -(c[0] ** 3) * c[1] / min(c[2], 1e-2))
    results = _map(_analytic_task, [(problem, *c) for c in cases], jobs)
    df = pd.DataFrame([row for rows in results for row in rows])
    return df.sort_values(["error_kind", "n_ngb", "dt_max", "N"], ignore_index=True)


@dataclass
class ProblemResults:
    tables: dict[str, pd.DataFrame] = field(default_factory=dict)
    series: pd.DataFrame | None = None


def run_problems(
    problems: Sequence[str],
    budget: str | Budget = "small",
    glass_dir: str | os.PathLike[str] = "results/accuracy/glasses",
    jobs: int = 2,
    log: Callable[[str], None] | None = None,
) -> ProblemResults:
    """Run the named problems at a budget; returns one table per problem."""
    b = BUDGETS[budget] if isinstance(budget, str) else budget
    log = log or (lambda s: None)
    out = ProblemResults()
    for problem in problems:
        if problem not in PROBLEMS:
            raise ValueError(f"problem: one of {', '.join(PROBLEMS)} (got {problem!r})")
        start = time.perf_counter()
        if problem == "study":
            out.tables[problem], out.series = study_sweep(b, glass_dir, jobs, log)
        else:
            out.tables[problem] = sweep_analytic(problem, b.sweeps[problem], jobs)
        log(f"[accuracy] {problem}: {time.perf_counter() - start:.1f} s")
    return out


def _draw_panel(ax: Any, df: pd.DataFrame, title: str, cost: str) -> None:
    """Error against cost, log-log: points labelled, lines over N at fixed N_ngb and dt.

    Errors that are exactly 0 (a setting identical to the reference in that observable)
    are drawn as open markers at a tenth of the panel's smallest positive error.
    """
    import matplotlib as mpl
    from matplotlib.ticker import FuncFormatter, LogLocator, NullFormatter

    colours = mpl.colormaps["viridis"]
    ngbs = sorted(df["n_ngb"].unique())
    colour = {k: colours(i / max(1, len(ngbs) - 1) * 0.85) for i, k in enumerate(ngbs)}
    markers = "osD^v<>p*h"
    dts = sorted(df["dt_max"].unique())
    marker = {dt: markers[i % len(markers)] for i, dt in enumerate(dts)}
    role = df["role"] if "role" in df else pd.Series("variant", index=df.index)
    spread = df[role == "seed_spread"]
    main = df[role == "variant"]
    positive = df["error"][(df["error"] > 0) & np.isfinite(df["error"])]
    floor = float(positive.min()) / 10.0 if len(positive) else 1e-16
    for (ngb, dt), g in main.groupby(["n_ngb", "dt_max"]):
        g = g.sort_values("N")
        err = np.where(g["error"] > 0, g["error"], floor)
        ax.plot(
            g[cost], err, marker=marker[dt], color=colour[ngb],
            linestyle="-" if len(g) > 1 else "none", label=f"N_ngb {ngb}, Δt {_dt_text(dt)}",
        )  # fmt: skip
        zero = (g["error"] <= 0).to_numpy()
        if zero.any():
            ax.plot(g[cost][zero], err[zero], marker=marker[dt], color="w", ls="none", ms=1.5)
        for (_, r), e in zip(g.iterrows(), err, strict=True):
            text = str(r["label"]) + (" (=0)" if r["error"] <= 0 else "")
            ax.annotate(text, (r[cost], e), fontsize=4, xytext=(2, 2), textcoords="offset points")
    if len(spread):
        lo, hi = float(spread["error"].min()), float(spread["error"].max())
        ax.axhspan(max(lo, floor), max(hi, floor), color="0.85", lw=0, zorder=0)
        ax.axhline(max(float(spread["error"].mean()), floor), color="0.5", lw=0.6, ls="--")
        ax.plot([], [], color="0.7", lw=3, label="seed spread, " + spread["label"].iloc[0])
    ref = df[role == "reference"]
    if len(ref):
        ax.axvline(float(ref[cost].iloc[0]), color="k", lw=0.5, ls=":")
        ax.plot([], [], color="k", lw=0.5, ls=":", label="reference " + ref["label"].iloc[0])
    ax.set_xscale("log")
    ax.set_yscale("log")
    for axis, lim in ((ax.xaxis, ax.get_xlim()), (ax.yaxis, ax.get_ylim())):
        decades = math.log10(max(lim) / min(lim)) if min(lim) > 0 else 10.0
        subs = (1.0, 2.0, 5.0) if decades < 1.2 else (1.0, 3.0) if decades < 2.5 else (1.0,)
        axis.set_major_locator(LogLocator(base=10.0, subs=subs, numticks=5))
        axis.set_major_formatter(FuncFormatter(lambda v, _: f"{v:.2g}"))
        axis.set_minor_locator(LogLocator(base=10.0, subs=tuple(range(2, 10)), numticks=15))
        axis.set_minor_formatter(NullFormatter())
    ax.set_title(title)
    ax.set_xlabel("wall time per run (s, 1 thread)" if cost == "wall_s" else "CPU s per run")
    ax.set_ylabel("error")


_KIND_TEXT = {
    "L1_rho": "L1 error of ρ",
    "L1_v": "L1 error of v_x",
    "L1_P": "L1 error of P",
    "speed": "|c/c_s − 1|",
    "rate": "|rate/(κ0k²) − 1|",
    "timescale_law": "time-scale law, max |T̄/T̄_law − 1|",
    "ST_hold": "ST, max |T̄/T0 − 1|",
    "xi_l": "RMS Δξ_l (eq. 17)",
    "xi_grid": "RMS Δξ_l (64³ grid)",
    "mu_l": "RMS Δμ_l",
    "T_mean": "RMS ΔT̄",
    "rho_l": "RMS Δρ_l",
    "t_onset": "|Δt_onset| (μ_l = 0.1)",
}


def plot_work_precision(
    df: pd.DataFrame, out_pdf: str | os.PathLike[str], cost: str = "wall_s"
) -> list[Path]:
    """One work-precision figure per problem of ``df`` (error against wall time, log-log).

    With one problem in ``df`` the figure goes to ``out_pdf`` (and a PNG beside it);
    with several, to ``<stem>_<problem>.pdf`` / ``.png`` next to ``out_pdf``. Panels:
    one per error kind (study: one row per scene). Points are labelled
    ``resolution/N_ngb/Δt_max`` (lim: the engine's step limits set Δt); lines join the
    resolutions at one N_ngb and Δt_max; for the study the grey band is the spread
    between glass seeds and
    the dotted line the reference's cost. ``cost`` is the x column (``wall_s`` or
    ``cpu_s``, the latter robust on a machine shared with other work). Returns the files
    written.
    """
    import matplotlib as mpl
    from matplotlib.figure import Figure

    from spinodal.figures import PAGE, PAPER_STYLE, save_figure

    out_pdf = Path(out_pdf)
    problems = list(dict.fromkeys(df["problem"]))
    written: list[Path] = []
    for problem in problems:
        sub = df[df["problem"] == problem]
        kinds = list(dict.fromkeys(sub["error_kind"]))
        scenes = list(dict.fromkeys(sub["scene"])) if "scene" in sub and problem == "study" else []
        nrows = max(1, len(scenes))
        ncols = len(kinds)
        with mpl.rc_context(PAPER_STYLE):
            fig = Figure(figsize=(max(PAGE / 2, 2.0 * ncols), 1.9 * nrows + 0.5))
            axes = fig.subplots(nrows, ncols, squeeze=False)
            for i in range(nrows):
                rows = sub[sub["scene"] == scenes[i]] if scenes else sub
                for j, kind in enumerate(kinds):
                    title = _KIND_TEXT.get(kind, kind)
                    if scenes:
                        title = f"{scenes[i]}: {title}"
                    _draw_panel(axes[i, j], rows[rows["error_kind"] == kind], title, cost)
            handles, labels = axes[0, 0].get_legend_handles_labels()
            for ax in axes.flat[1:]:
                for h, lab in zip(*ax.get_legend_handles_labels(), strict=True):
                    if lab not in labels:
                        handles.append(h)
                        labels.append(lab)
            fig.legend(handles, labels, loc="lower center", ncol=4, fontsize=5)
            t_note = ""
            if problem == "study" and "t_max" in sub:
                t_note = f", quench to T0 = 0.8 up to t = {float(sub['t_max'].iloc[0]):g}"
            fig.suptitle(f"work-precision: {problem}{t_note}", fontsize=8)
            fig.tight_layout(rect=(0, 0.04 + 0.06 / nrows, 1, 1))
        pdf = out_pdf if len(problems) == 1 else out_pdf.with_name(f"{out_pdf.stem}_{problem}.pdf")
        written += list(save_figure(fig, pdf))
    return written


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(
        prog="python -m spinodal.accuracy", description=__doc__.split("\n\n")[0]
    )
    parser.add_argument("--problems", default=",".join(PROBLEMS), help="comma-separated")
    parser.add_argument("--out-dir", required=True, type=Path)
    parser.add_argument("--budget", choices=sorted(BUDGETS), default="small")
    parser.add_argument("--jobs", type=int, default=2, help="runs side by side (1 thread each)")
    parser.add_argument(
        "--glass-dir", type=Path, default=None, help="glass cache (default OUT_DIR/glasses)"
    )
    parser.add_argument(
        "--cost", choices=("wall_s", "cpu_s"), default="wall_s", help="x axis of the figures"
    )
    args = parser.parse_args(argv)
    problems = [p.strip() for p in args.problems.split(",") if p.strip()]
    bad = [p for p in problems if p not in PROBLEMS]
    if bad or not problems:
        parser.error(f"--problems: each one of {', '.join(PROBLEMS)} (got {args.problems!r})")
    if args.jobs < 1:
        parser.error("--jobs: must be >= 1")
    from spinodal.io import atomic_output

    out_dir: Path = args.out_dir
    out_dir.mkdir(parents=True, exist_ok=True)
    glass_dir = args.glass_dir or out_dir / "glasses"

    def log(s: str) -> None:
        print(s, file=sys.stderr, flush=True)

    start = time.perf_counter()
    results = run_problems(problems, args.budget, glass_dir, args.jobs, log)
    tables = []
    for problem, df in results.tables.items():
        with atomic_output(out_dir / f"work_precision_{problem}.csv") as tmp:
            df.to_csv(tmp, index=False)
        plot_work_precision(df, out_dir / f"work_precision_{problem}.pdf", cost=args.cost)
        tables.append(df)
    with atomic_output(out_dir / "work_precision.csv") as tmp:
        pd.concat(tables, ignore_index=True).to_csv(tmp, index=False)
    if results.series is not None:
        with atomic_output(out_dir / "study_timeseries.csv") as tmp:
            results.series.to_csv(tmp, index=False)
    log(f"[accuracy] budget {args.budget}: {time.perf_counter() - start:.0f} s in all")
    return 0


if __name__ == "__main__":
    sys.exit(main())
