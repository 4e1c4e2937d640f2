"""The analytic problems of the work-precision study (spinodal.validation.work_precision),
each a function of (resolution, N_ngb, dt_max) that runs the engine once and returns its
errors as table rows: ``sod``, ``sound``, ``conduction`` and ``thermostat``, the problems
of the test suite (``tests/python/test_engine_physics.py``) at the resolutions a sweep
asks for."""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

from spinodal import _engine
from spinodal.validation.sweep_tools import (
    COURANT_LIMITED,
    Timer,
    by_id,
    cubic_lattice,
    engine_params,
    slab_width,
    table_rows,
)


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
    from spinodal.validation.riemann import sod_l1_errors

    if n_dense < 4 or n_dense % 2:
        raise ValueError(f"n_dense: must be even and >= 4 (got {n_dense})")
    h_light = (6.0 * n_ngb / math.pi) ** (1.0 / 3.0)  # in spacings d
    ny = max(8, 4 * math.ceil(2.04 * h_light / 4.0))
    d = 0.5 / n_dense
    dense = cubic_lattice((n_dense, ny, ny), d)
    dense[:, 0] += 0.25
    light = cubic_lattice((n_dense // 2, ny // 2, ny // 2), 2.0 * d)
    light[:, 0] = np.mod(light[:, 0] + 0.75, 1.0)
    pos = np.vstack([dense, light])
    u = np.r_[np.full(len(dense), 1.0), np.full(len(light), 0.1 / 0.125)]  # u = P/rho
    mass = np.full(len(pos), d**3)
    box = np.array([1.0, ny * d, ny * d])
    p = engine_params(
        threads, a=0.0, b=0.0, n_ngb=n_ngb, conduction=False, viscosity=True,
        thermostat=_engine.ThermostatKind.none, dt_max=dt_max,
    )  # fmt: skip
    t = 0.1
    with Timer() as timer:
        sim = _engine.Simulation(pos, np.zeros_like(pos), mass, u, box, p)
        sim.advance_to(t)
    rho = np.array(sim.rho)
    l1 = sod_l1_errors(sim.pos[:, 0], sim.vel[:, 0], rho, sim.P, np.asarray(sim.mass) / rho, t)
    errors = {f"L1_{name}": value for name, value in l1.items()}
    return table_rows("sod", len(pos), n_ngb, dt_max, timer, sim.step, errors, n_dense, threads)


def sound_case(
    nx: int, n_ngb: int = 100, dt_max: float = COURANT_LIMITED, threads: int = 1
) -> list[dict[str, Any]]:
    """Sound wave in the supercritical vdW fluid (T = 1.5, ρ = 0.5, a = 2, b = 0.5).

    Lattice nx x ny x ny of spacing 1/nx (ny from N_ngb, see :func:`slab_width`), a
    right-moving adiabatic wave of relative amplitude 1e-3 along x, conduction off,
    viscosity on, no thermostat, followed for one period. Row ``speed``: |ω/k − c_s|/c_s
    with c_s from the measured mean SPH density of the unperturbed lattice.
    """
    a, b, T0, rho0, eps = 2.0, 0.5, 1.5, 0.5, 1e-3
    ny = slab_width(n_ngb)
    d = 1.0 / nx
    lat = cubic_lattice((nx, ny, ny), d)
    box = np.array([nx, ny, ny]) * d
    k = 2.0 * np.pi / box[0]
    mass = np.full(len(lat), rho0 * box.prod() / len(lat))
    p = engine_params(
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
    with Timer() as timer:
        sim = _engine.Simulation(pos, vel, mass, u0, box, p)
        rho = by_id(sim, np.asarray(sim.rho))
        sim.set_temperature(T0 * (1.0 / rho_bar - b) / (1.0 / rho - b))
        for t in np.linspace(0.0, box[0] / cs, 21):
            sim.advance_to(float(t))
            x = np.asarray(sim.pos)[:, 0]
            mode = np.mean(np.asarray(sim.vel)[:, 0] * np.exp(-1j * k * x))
            times.append(sim.time)
            phases.append(np.angle(mode))
    omega = -np.polyfit(times, np.unwrap(phases), 1)[0]
    errors = {"speed": abs(omega / k / cs - 1.0)}
    return table_rows("sound", len(lat), n_ngb, dt_max, timer, sim.step, errors, nx, threads)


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
    ny = slab_width(n_ngb)
    d = 1.0 / nx
    pos = cubic_lattice((nx, ny, ny), d)
    box = np.array([nx, ny, ny]) * d
    k = 2.0 * np.pi / box[0]
    T = 1.5 + 0.1 * np.sin(k * pos[:, 0])
    mass = np.full(len(pos), 0.5 * box.prod() / len(pos))
    p = engine_params(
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
    with Timer() as timer:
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
    return table_rows("conduction", len(pos), n_ngb, dt_max, timer, sim.step, errors, nx, threads)


def _jittered_lattice(n: int, jitter: float, seed: int) -> np.ndarray:
    rng = np.random.default_rng(seed)
    d = 1.0 / n
    pos = cubic_lattice((n, n, n), d) + rng.uniform(-jitter, jitter, (n**3, 3)) * d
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
    p = engine_params(
        threads, n_ngb=n_ngb, momentum=False, conduction=True, dt_max=dt_max,
        thermostat=_engine.ThermostatKind.timescale, T0=T0, tau=tau,
    )  # fmt: skip
    worst = 0.0
    with Timer() as t1:
        sim = _engine.Simulation(pos, np.zeros_like(pos), mass, T_init - 2 * rho0, np.ones(3), p)
        sim.set_temperature(T_init)
        T_bar0 = sim.mean_temperature()
        for t in (0.011, 0.05, 0.1234, 0.2):
            sim.advance_to(t)
            expected = T0 + (T_bar0 - T0) * math.exp(-sim.time / tau)
            worst = max(worst, abs(sim.mean_temperature() / expected - 1.0))
    rows = table_rows(
        "thermostat", n**3, n_ngb, dt_max, t1, sim.step, {"timescale_law": worst}, n, threads
    )
    p = engine_params(
        threads, n_ngb=n_ngb, thermostat=_engine.ThermostatKind.scaling, T0=T0, dt_max=dt_max
    )
    pos = _jittered_lattice(n, 0.2, seed=7)
    worst = 0.0
    with Timer() as t2:
        sim = _engine.Simulation(pos, np.zeros_like(pos), mass, np.full(n**3, 0.5), np.ones(3), p)
        sim.set_temperature(T0)
        for _ in range(10):
            sim.advance(10)
            worst = max(worst, abs(sim.mean_temperature() / T0 - 1.0))
    rows += table_rows(
        "thermostat", n**3, n_ngb, dt_max, t2, sim.step, {"ST_hold": worst}, n, threads
    )
    return rows


CASES: dict[str, Callable[..., list[dict[str, Any]]]] = {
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
