"""The benchmarks' particles: relaxed glasses, demixed states, lattices and tiled copies.

Relaxing a glass or quenching it until half the mass is liquid costs more than most
measurements, so both are made once and cached in ``results/bench/`` (relative to the
working directory): repeated benchmarks measure the engine, not the glass maker. Two
states are measured:

- ``glass``: a relaxed glass right after the quench to T0 = 0.8 (a run's first steps);
- ``demixed``: the same quench run on (ST, T0 = 0.8) until half the mass is liquid, a
  state after the onset with liquid domains and dilute vapour, whose wide vapour kernels
  and Newton solves cost what the later part of a run costs.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from spinodal import _engine
from spinodal.engine.state import by_id
from spinodal.ic.conditions import InitialConditions
from spinodal.ic.files import read_initial_conditions, write_initial_conditions

GLASS_CACHE = Path("results/bench/glasses")
STATE_CACHE = Path("results/bench/states")
STATES = ("glass", "demixed")
# The quench of every benchmark: ST to T0 = 0.8 (the study's deepest quench at 0.8).
BENCH_T0 = 0.8


def bench_params(
    n_ngb: int, threads: int, thermostat: str = "scaling", dt_max: float = 5e-3
) -> _engine.Params:
    """The engine's parameters of every benchmark: the quench to T0 = 0.8 with the
    scaling thermostat (``thermostat="none"``: no bath), the engine's defaults otherwise."""
    params = _engine.Params()
    params.n_ngb = n_ngb
    params.threads = threads
    params.T0 = BENCH_T0
    params.dt_max = dt_max
    params.thermostat = getattr(_engine.ThermostatKind, thermostat)
    return params


def bench_glass(n: int, n_ngb: int, seed: int, threads: int) -> InitialConditions:
    """A relaxed glass for the benchmark (made once, then read from the cache)."""
    path = GLASS_CACHE / f"glass_N{n}_ngb{n_ngb}_seed{seed}.nc"
    if path.exists():
        return read_initial_conditions(path)
    from spinodal.ic.glass import make_glass  # scipy: only to make one

    ic = make_glass(n, seed, n_ngb=n_ngb, threads=threads, sph_rounds=15).ic
    path.parent.mkdir(parents=True, exist_ok=True)
    write_initial_conditions(path, ic)
    return ic


def demixed_state(ic: InitialConditions, n_ngb: int, threads: int, tag: str) -> InitialConditions:
    """The glass ``ic`` quenched (ST, T0 = 0.8, default step limits) until the liquid mass
    fraction reaches 0.5, as initial conditions with velocities and energies (cached)."""
    path = STATE_CACHE / f"demixed_{tag}.nc"
    if path.exists():
        return read_initial_conditions(path)
    params = bench_params(n_ngb, threads)
    sim = _engine.Simulation(ic.pos, ic.vel, ic.mass, ic.u, ic.box, params)
    sim.set_temperature(BENCH_T0)
    from spinodal.analysis.diagnostics import liquid_mass_fraction  # scipy: when needed

    mass = np.asarray(sim.mass)
    while sim.time < 5.0:
        sim.advance_to(sim.time + 0.05)
        if liquid_mass_fraction(mass, np.asarray(sim.rho)) >= 0.5:
            break
    else:
        raise RuntimeError(f"demixed state: the liquid fraction stayed below 0.5 to t = {sim.time}")
    state = InitialConditions(
        pos=by_id(sim, "pos"),
        vel=by_id(sim, "vel"),
        mass=by_id(sim, "mass"),
        u=by_id(sim, "u"),
        box=np.asarray(ic.box, dtype=float),
        attrs={"state": "demixed", "time": sim.time, "steps": sim.step},
    )
    path.parent.mkdir(parents=True, exist_ok=True)
    write_initial_conditions(path, state)
    return state


def lattice_ic(n: int, seed: int = 1, rho0: float = 0.5, jitter: float = 0.05) -> InitialConditions:
    """A jittered cubic lattice of about n particles (n is rounded to a cube), at rest.

    For benchmarks at sizes where relaxing a glass costs more than the measurement; the
    cost per particle-step depends on the neighbour number, not on the glass quality.
    """
    side = max(2, round(n ** (1.0 / 3.0)))
    g = (np.arange(side) + 0.5) / side
    pos = np.stack(np.meshgrid(g, g, g, indexing="ij"), axis=-1).reshape(-1, 3)
    rng = np.random.default_rng(seed)
    pos = np.mod(pos + rng.normal(0.0, jitter / side, pos.shape), 1.0)
    count = pos.shape[0]
    mass = np.full(count, rho0 / count)
    u = np.full(count, 1.5 - 2.0 * rho0)
    return InitialConditions(
        pos=pos, vel=np.zeros((count, 3)), mass=mass, u=u, box=np.ones(3), attrs={}
    )


def tiled_glass(n: int, n_ngb: int, seed: int, threads: int, tile: int) -> InitialConditions:
    """A relaxed glass of n particles made of tile³ copies of a cached glass of n / tile³.

    A periodic glass tiled periodically is still a relaxed glass (its density scatter is
    the small one's), so large-N benchmarks need not relax a glass of their own size.
    """
    base_n = n // tile**3
    if tile < 1 or base_n * tile**3 != n:
        raise ValueError(f"tile: n = {n} must be tile³ = {tile**3} times an integer")
    return tiled(bench_glass(base_n, n_ngb, seed, threads), tile)


def tiled(base: InitialConditions, tile: int) -> InitialConditions:
    """tile³ copies of ``base`` in its own box (positions and masses scaled down): the same
    density field at tile³ times the particles, periodic with period box / tile."""
    shifts = np.stack(np.meshgrid(*[np.arange(tile)] * 3, indexing="ij"), axis=-1).reshape(-1, 3)
    pos = ((base.pos[None, :, :] + shifts[:, None, :] * base.box) / tile).reshape(-1, 3)
    return InitialConditions(
        pos=pos,
        vel=np.tile(base.vel, (tile**3, 1)),
        mass=np.tile(base.mass, tile**3) / tile**3,
        u=np.tile(base.u, tile**3),
        box=np.asarray(base.box, dtype=float),
        attrs={},
    )


def bench_initial_conditions(
    n: int, n_ngb: int, seed: int, threads: int, lattice: bool, tile: int, state: str
) -> InitialConditions:
    """The benchmark's particles (glasses and demixed states made once, then cached)."""
    if lattice:
        ic = lattice_ic(n, seed)
    elif tile > 1 and state == "demixed":
        if n % tile**3:
            raise ValueError(f"tile: n = {n} must be tile³ = {tile**3} times an integer")
        # Copies of the cached demixed state of n / tile³: quenching the tiled glass itself
        # would cost minutes to an hour at N ~ 10⁶ before the first measured step.
        base = bench_initial_conditions(n // tile**3, n_ngb, seed, threads, False, 1, state)
        return tiled(base, tile)
    elif tile > 1:
        ic = tiled_glass(n, n_ngb, seed, threads, tile)
    else:
        ic = bench_glass(n, n_ngb, seed, threads)
    if state == "demixed":
        kind = "lattice" if lattice else f"tile{tile}" if tile > 1 else "glass"
        ic = demixed_state(ic, n_ngb, threads, f"N{ic.n}_ngb{n_ngb}_seed{seed}_{kind}")
    return ic
