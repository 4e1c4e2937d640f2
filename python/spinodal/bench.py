"""``spinodal bench``: the engine's cost per particle-step, as one JSON line.

It runs the real engine with every physics module on unless told otherwise, in one of
two states:

- ``glass``: a relaxed glass right after the quench to T0 = 0.8 (the study's first steps);
- ``demixed``: the same quench run on (ST, T0 = 0.8) until half the mass is liquid, a
  state after the onset with liquid domains and dilute vapour, whose wide vapour kernels
  and Newton solves cost what the later part of a run costs.

It reports the wall time split between neighbour search, density (with the h solve and
equation of state), forces, the conduction super-steps and the rest, the simulated time
per wall second (which counts the fewer steps of RKL2 conduction), the peak memory per
particle and the build's flags.

Glasses and demixed states are cached in ``results/bench/`` so that repeated benchmarks
measure the engine, not the glass maker.
"""

from __future__ import annotations

import resource
import time
from pathlib import Path
from typing import Any

import numpy as np

from spinodal import _engine, bench_mpi, mpi
from spinodal.io import InitialConditions, read_initial_conditions, write_initial_conditions

GLASS_CACHE = Path("results/bench/glasses")
STATE_CACHE = Path("results/bench/states")
STATES = ("glass", "demixed")
CONDUCTION_INTEGRATORS = {
    "automatic": _engine.ConductionIntegrator.automatic,
    "rkl2": _engine.ConductionIntegrator.rkl2,
    "explicit": _engine.ConductionIntegrator.in_force_pass,
}
# The quench of every benchmark: ST to T0 = 0.8 (the study's deepest quench at 0.8).
BENCH_T0 = 0.8

PHYSICS_CHOICES = {
    "all": {},
    "no-conduction": {"conduction": False},
    "no-viscosity": {"viscosity": False},
    "no-thermostat": {"thermostat": "none"},
    "hydro-only": {"conduction": False, "viscosity": False, "thermostat": "none"},
    # The viscosity before issue 9 (the default study's): no Balsara pass in the density.
    "repulsive-viscosity": {"sound_speed": "repulsive", "balsara": False},
}


def _peak_rss_bytes() -> int:
    """Peak resident memory of this process (VmHWM), in bytes."""
    try:
        for line in Path("/proc/self/status").read_text().splitlines():
            if line.startswith("VmHWM:"):
                return int(line.split()[1]) * 1024
    except OSError:
        pass
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024


def bench_glass(n: int, n_ngb: int, seed: int, threads: int) -> InitialConditions:
    """A relaxed glass for the benchmark (made once, then read from the cache)."""
    from spinodal.glass import make_glass

    path = GLASS_CACHE / f"glass_N{n}_ngb{n_ngb}_seed{seed}.nc"
    if path.exists():
        return read_initial_conditions(path)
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
    params = _engine.Params()
    params.n_ngb = n_ngb
    params.threads = threads
    params.thermostat = _engine.ThermostatKind.scaling
    params.T0 = BENCH_T0
    params.dt_max = 5e-3
    sim = _engine.Simulation(ic.pos, ic.vel, ic.mass, ic.u, ic.box, params)
    sim.set_temperature(BENCH_T0)
    mass = np.asarray(sim.mass)
    while sim.time < 5.0:
        sim.advance_to(sim.time + 0.05)
        if np.sum(mass[np.asarray(sim.rho) > 2.0 / 3.0]) >= 0.5 * np.sum(mass):
            break
    else:
        raise RuntimeError(f"demixed state: the liquid fraction stayed below 0.5 to t = {sim.time}")
    from spinodal.engine import by_id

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


def bench(
    n: int = 32768,
    n_ngb: int = 250,
    threads: int = 1,
    steps: int = 20,
    physics: str = "all",
    seed: int = 1,
    ic: InitialConditions | None = None,
    lattice: bool = False,
    tile: int = 1,
    state: str = "glass",
    dt_max: float = 5e-3,
    conduction: str = "automatic",
    ranks: int = 1,
) -> dict[str, Any] | None:
    """Measure the engine; returns the JSON-ready record.

    ``ranks`` > 1: this process is one rank of an MPI job of that size (spinodal.bench_mpi
    starts it); the record, with the communication, halo and imbalance figures, is
    returned on rank 0 (None on the others)."""
    if physics not in PHYSICS_CHOICES:
        raise ValueError(f"physics: must be one of {sorted(PHYSICS_CHOICES)} (got {physics!r})")
    if state not in STATES:
        raise ValueError(f"state: must be one of {STATES} (got {state!r})")
    if conduction not in CONDUCTION_INTEGRATORS:
        raise ValueError(
            f"conduction: must be one of {sorted(CONDUCTION_INTEGRATORS)} (got {conduction!r})"
        )
    if not dt_max > 0:
        raise ValueError(f"dt_max: must be > 0 (got {dt_max})")
    if n < 2 or n_ngb < 1 or threads < 1 or steps < 1 or tile < 1:
        raise ValueError("n >= 2, ngb >= 1, threads >= 1, steps >= 1 and tile >= 1 are required")
    if ranks > 1 and mpi.world_size() != ranks:
        raise ValueError(f"ranks: {ranks} needs an MPI job of that size (spinodal bench --ranks)")
    if ic is None:
        ic = bench_initial_conditions(n, n_ngb, seed, threads, lattice, tile, state)
    choice = PHYSICS_CHOICES[physics]
    params = _engine.Params()
    params.n_ngb = n_ngb
    params.threads = threads
    params.T0 = BENCH_T0
    params.dt_max = dt_max
    params.conduction_integrator = CONDUCTION_INTEGRATORS[conduction]
    params.thermostat = (
        _engine.ThermostatKind.none
        if choice.get("thermostat") == "none"
        else _engine.ThermostatKind.scaling
    )
    params.conduction = choice.get("conduction", True)
    params.viscosity = choice.get("viscosity", True)
    if "sound_speed" in choice:
        params.viscosity_sound_speed = getattr(_engine.ViscositySoundSpeed, choice["sound_speed"])
        params.balsara = choice["balsara"]
    rss_before = _peak_rss_bytes()
    sim = _engine.Simulation(ic.pos, ic.vel, ic.mass, ic.u, ic.box, params, ranks > 1)
    if state == "glass":
        sim.set_temperature(BENCH_T0)  # the quench
    sim.advance(2)  # warm up: first steps after the quench, caches, thread pool
    sim.any_rank(False)  # across ranks: start together (a barrier)
    t0 = dict(sim.timers)
    stats0 = sim.mpi_stats
    newton0, wide0 = sim.newton_iterations, sim.wide_searches
    sim_t0 = sim.time
    start = time.perf_counter()
    cpu_start = time.process_time()
    sim.advance(steps)
    split = {k: (v - t0[k]) for k, v in sim.timers.items()}
    sim.any_rank(False)  # the slowest rank's end
    wall = time.perf_counter() - start
    cpu = time.process_time() - cpu_start
    if ranks == 1:
        del split["communication"]  # none in a serial run
    cpu_split = split.pop("compute_cpu")  # CPU seconds, not a part of the wall time
    per = steps * ic.n
    across_ranks = bench_mpi.rank_figures(sim, split, cpu_split, stats0, steps) if ranks > 1 else {}
    if sim.rank != 0:
        return None
    cores = threads * ranks
    simulated = sim.time - sim_t0
    # The h solve's work (density.hpp), counted on this rank: 1.0 when the h predicted
    # from continuity meets the tolerance everywhere.
    h_solve = {
        "density_evaluations_per_particle_step": round((sim.newton_iterations - newton0) / per, 3),
        "wide_searches_per_step": (sim.wide_searches - wide0) / steps,
    }
    info = _engine.build_info()
    return {
        "N": int(ic.n),
        "N_ngb": n_ngb,
        "threads": threads,
        "ranks": ranks,
        "steps": steps,
        "physics": physics,
        "state": state,
        "conduction": conduction,
        "dt_max": dt_max,
        "initial_conditions": (
            "jittered lattice" if lattice else f"glass tiled {tile}³" if tile > 1 else "glass"
        ),
        "wall_s": round(wall, 4),
        "cpu_s": round(cpu, 4),
        "us_per_particle_step_per_core": round(wall * cores / per * 1e6, 3),
        "us_per_particle_step_wall": round(wall / per * 1e6, 3),
        "split_us_per_particle_step_wall": {k: round(v / per * 1e6, 3) for k, v in split.items()},
        "engine_memory_bytes_per_particle": round(sim.memory_bytes() / ic.n, 1),
        "peak_rss_growth_bytes_per_particle": round(
            max(_peak_rss_bytes() - rss_before, 0) / ic.n, 1
        ),
        # Wall seconds per particle per unit of simulated time: what a run costs, fewer
        # steps counted (RKL2 conduction takes longer steps at a higher cost per step).
        "us_per_particle_per_unit_time_per_core": round(wall * cores / (ic.n * simulated) * 1e6, 1),
        "mean_dt": simulated / steps,
        "limits": {k: float(v) for k, v in sim.limits.items()},
        "dt": sim.dt,
        "mean_h": float(np.mean(sim.h)),
        **(h_solve if ranks == 1 else {}),
        "compiler": info["compiler"],
        "flags": info["flags"],
        **across_ranks,
    }
