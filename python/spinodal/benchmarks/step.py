"""``spinodal bench`` (``spinodal bench step``): the engine's cost per particle-step.

It runs the real engine, every physics module on unless told otherwise, on the cached
glass or demixed state (:mod:`spinodal.benchmarks.states`): two warm-up steps, then the
measured steps. It reports the wall time split between neighbour search, density (with
the h solve and equation of state), forces, the conduction super-steps and the rest; the
simulated time per wall second (which counts the fewer steps of RKL2 conduction); the
density evaluations per particle-step (1.0 when the h predicted from continuity meets
the tolerance everywhere); the engine's memory per particle; the step limits; and the
build. With ``--ranks R`` it is one run across R MPI ranks
(:mod:`spinodal.benchmarks.ranks`).
"""

from __future__ import annotations

import argparse
import resource
import time
from pathlib import Path
from typing import Any

import numpy as np

from spinodal import _engine
from spinodal.benchmarks import ranks as mpi_job
from spinodal.benchmarks.cases import Case, Result
from spinodal.benchmarks.host import select_calibration
from spinodal.benchmarks.states import (
    BENCH_T0,
    STATES,
    bench_initial_conditions,
    bench_params,
)
from spinodal.engine import mpi
from spinodal.ic.conditions import InitialConditions

CONDUCTION_INTEGRATORS = {
    "automatic": _engine.ConductionIntegrator.automatic,
    "rkl2": _engine.ConductionIntegrator.rkl2,
    "explicit": _engine.ConductionIntegrator.in_force_pass,
}

PHYSICS_CHOICES: dict[str, dict[str, Any]] = {
    "all": {},
    "no-conduction": {"conduction": False},
    "no-viscosity": {"viscosity": False},
    "no-thermostat": {"thermostat": "none"},
    "hydro-only": {"conduction": False, "viscosity": False, "thermostat": "none"},
    # The artificial viscosity with the repulsive part's sound speed and no Balsara
    # switch: the density pass without the switch's velocity sums.
    "repulsive-viscosity": {"sound_speed": "repulsive", "balsara": False},
}

#: The fields of the result that say what was measured.
PARAMS = (
    "N",
    "N_ngb",
    "threads",
    "ranks",
    "steps",
    "physics",
    "state",
    "conduction",
    "dt_max",
    "h_tolerance",
    "cell_particles",
    "select_path",
    "sum_slots",
    "initial_conditions",
)


def _peak_rss_bytes() -> int:
    """Peak resident memory of this process (VmHWM), in bytes."""
    try:
        for line in Path("/proc/self/status").read_text().splitlines():
            if line.startswith("VmHWM:"):
                return int(line.split()[1]) * 1024
    except OSError:
        pass
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024


def check_options(
    n: int,
    n_ngb: int,
    threads: int,
    steps: int,
    physics: str,
    tile: int,
    state: str,
    dt_max: float,
    conduction: str,
) -> None:
    """A clear error for a bad option, before any particle is made."""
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


def step_params(
    n_ngb: int,
    threads: int,
    physics: str,
    dt_max: float,
    conduction: str,
    h_tolerance: float | None = None,
    cell_particles: float | None = None,
    select_path: str | None = None,
    sum_slots: int | None = None,
) -> _engine.Params:
    """The benchmark's engine parameters for ``physics`` (PHYSICS_CHOICES)."""
    choice = PHYSICS_CHOICES[physics]
    params = bench_params(n_ngb, threads, choice.get("thermostat", "scaling"), dt_max)
    params.conduction_integrator = CONDUCTION_INTEGRATORS[conduction]
    params.conduction = choice.get("conduction", True)
    params.viscosity = choice.get("viscosity", True)
    if "sound_speed" in choice:
        params.viscosity_sound_speed = getattr(_engine.ViscositySoundSpeed, choice["sound_speed"])
        params.balsara = choice["balsara"]
    if h_tolerance is not None:
        if not h_tolerance > 0:
            raise ValueError(f"h_tolerance: must be > 0 (got {h_tolerance})")
        params.h_tolerance = h_tolerance
    if cell_particles is not None:
        if not cell_particles > 0:
            raise ValueError(f"cell_particles: must be > 0 (got {cell_particles})")
        params.cell_particles = cell_particles
    if select_path is not None:
        params.select_path = select_path  # an unknown name: ValueError naming the choices
    if sum_slots is not None:
        if not hasattr(params, "sum_slots"):
            raise ValueError("sum_slots: this engine sums its pairs per thread, not in slots")
        if sum_slots < 1:
            raise ValueError(f"sum_slots: must be >= 1 (got {sum_slots})")
        params.sum_slots = sum_slots
    return params


def _timed_steps(sim: _engine.Simulation, steps: int) -> dict[str, Any]:
    """Advance ``steps`` steps; the wall and CPU time and the engine's counters' growth."""
    sim.any_rank(False)  # across ranks: start together (a barrier)
    t0 = dict(sim.timers)
    before = {
        "stats": sim.mpi_stats,
        "newton": sim.newton_iterations,
        "wide": sim.wide_searches,
        "time": sim.time,
    }
    start = time.perf_counter()
    cpu_start = time.process_time()
    sim.advance(steps)
    split = {k: (v - t0[k]) for k, v in sim.timers.items()}
    sim.any_rank(False)  # the slowest rank's end
    return {
        "wall": time.perf_counter() - start,
        "cpu": time.process_time() - cpu_start,
        "split": split,
        "simulated": sim.time - before["time"],
        "newton": sim.newton_iterations - before["newton"],
        "wide": sim.wide_searches - before["wide"],
        "stats0": before["stats"],
    }


def _numerics(sim: _engine.Simulation, params: _engine.Params) -> dict[str, Any]:
    """The numerical settings a result names: h tolerance, cell size, the pair selection's
    form and calibration, the sum slots (engines without a setting report a stand-in)."""
    return {
        "h_tolerance": float(params.h_tolerance),
        "cell_particles": float(params.cell_particles),
        "select_path": getattr(sim, "select_path", "compiled"),  # engines without the choice
        "select_calibration": select_calibration(),
        # None: an engine that sums per thread (before the slots).
        "sum_slots": getattr(params, "sum_slots", None),
    }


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
    h_tolerance: float | None = None,
    cell_particles: float | None = None,
    select_path: str | None = None,
    sum_slots: int | None = None,
) -> Result | None:
    """Measure the engine; returns the JSON-ready result.

    ``ranks`` > 1: this process is one rank of an MPI job of that size
    (:func:`spinodal.benchmarks.ranks.launch` starts it); the result, with the
    communication, halo and imbalance figures, is returned on rank 0 (None on the others).
    """
    check_options(n, n_ngb, threads, steps, physics, tile, state, dt_max, conduction)
    if ranks > 1 and mpi.world_size() != ranks:
        raise ValueError(f"ranks: {ranks} needs an MPI job of that size (spinodal bench --ranks)")
    numerics = (h_tolerance, cell_particles, select_path, sum_slots)
    params = step_params(n_ngb, threads, physics, dt_max, conduction, *numerics)
    if ic is None:
        ic = bench_initial_conditions(n, n_ngb, seed, threads, lattice, tile, state)
    rss_before = _peak_rss_bytes()
    sim = _engine.Simulation(ic.pos, ic.vel, ic.mass, ic.u, ic.box, params, ranks > 1)
    if state == "glass":
        sim.set_temperature(BENCH_T0)  # the quench
    sim.advance(2)  # warm up: first steps after the quench, caches, thread pool
    timed = _timed_steps(sim, steps)
    split = timed["split"]
    if ranks == 1:
        del split["communication"]  # none in a serial run
    cpu_split = split.pop("compute_cpu")  # CPU seconds, not a part of the wall time
    across_ranks = (
        mpi_job.rank_figures(sim, split, cpu_split, timed["stats0"], steps) if ranks > 1 else {}
    )
    if sim.rank != 0:
        return None
    wall, per, cores = timed["wall"], steps * ic.n, threads * ranks
    # The h solve's work (density.hpp), counted on this rank: 1.0 when the h predicted
    # from continuity meets the tolerance everywhere.
    h_solve = {
        "density_evaluations_per_particle_step": round(timed["newton"] / per, 3),
        "wide_searches_per_step": timed["wide"] / steps,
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
        **_numerics(sim, params),
        "initial_conditions": (
            "jittered lattice" if lattice else f"glass tiled {tile}³" if tile > 1 else "glass"
        ),
        "wall_s": round(wall, 4),
        "cpu_s": round(timed["cpu"], 4),
        "us_per_particle_step_per_core": round(wall * cores / per * 1e6, 3),
        "us_per_particle_step_wall": round(wall / per * 1e6, 3),
        "split_us_per_particle_step_wall": {k: round(v / per * 1e6, 3) for k, v in split.items()},
        "engine_memory_bytes_per_particle": round(sim.memory_bytes() / ic.n, 1),
        "peak_rss_growth_bytes_per_particle": round(
            max(_peak_rss_bytes() - rss_before, 0) / ic.n, 1
        ),
        # Wall seconds per particle per unit of simulated time: what a run costs, fewer
        # steps counted (RKL2 conduction takes longer steps at a higher cost per step).
        "us_per_particle_per_unit_time_per_core": round(
            wall * cores / (ic.n * timed["simulated"]) * 1e6, 1
        ),
        "mean_dt": timed["simulated"] / steps,
        "limits": {k: float(v) for k, v in sim.limits.items()},
        "dt": sim.dt,
        "mean_h": float(np.mean(sim.h)),
        **(h_solve if ranks == 1 else {}),
        "compiler": info["compiler"],
        "flags": info["flags"],
        **across_ranks,
    }


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """The step case's options (also those of a bare ``spinodal bench``)."""
    parser.add_argument("--n", type=int, default=32768, help="particles (default 32768)")
    parser.add_argument("--ngb", type=int, default=250, help="neighbour number (default 250)")
    parser.add_argument("--threads", type=int, default=1, help="OpenMP threads (default 1)")
    parser.add_argument("--steps", type=int, default=20, help="measured steps (default 20)")
    parser.add_argument(
        "--ranks",
        type=int,
        default=1,
        help="MPI ranks of one run (started with mpirun; docs/mpi.md): adds communication, "
        "halo volume and imbalance to the result",
    )
    parser.add_argument("--seed", type=int, default=1, help="glass seed (default 1)")
    parser.add_argument(
        "--lattice", action="store_true", help="jittered lattice instead of a glass (large N)"
    )
    parser.add_argument(
        "--tile",
        type=int,
        default=1,
        help="large N: tile³ copies of the cached glass (or, with --state demixed, of the "
        "cached demixed state) of N / tile³ particles",
    )
    parser.add_argument(
        "--state",
        default="glass",
        choices=list(STATES),
        help="glass: right after the quench; demixed: the quench run on to half the mass "
        "liquid (made once, cached in results/bench/states)",
    )
    parser.add_argument(
        "--dt-max", type=float, default=5e-3, help="largest step (default 5e-3, the study's)"
    )
    parser.add_argument(
        "--conduction",
        default="automatic",
        choices=list(CONDUCTION_INTEGRATORS),
        help="conduction integrator (default automatic: RKL2 where explicit conduction "
        "would limit the step)",
    )
    parser.add_argument(
        "--physics",
        default="all",
        choices=list(PHYSICS_CHOICES),
        help="which modules are on (default all)",
    )
    parser.add_argument(
        "--h-tolerance", type=float, default=None, help="the h solve's tolerance (engine default)"
    )
    parser.add_argument(
        "--cell-particles",
        type=float,
        default=None,
        help="particles per cell of the neighbour grid (engine default)",
    )
    parser.add_argument(
        "--select-path",
        default=None,
        help="the pair selection's form: auto (default: the fastest measured on this CPU), "
        "scalar, avx2, avx512-compress-store or avx512-register",
    )
    parser.add_argument(
        "--sum-slots", type=int, default=None, help="slots of the pair sums (engine default)"
    )


def argv_of(args: argparse.Namespace) -> list[str]:
    """The step options of ``args`` as command-line words (for mpirun and subprocesses)."""
    words = [
        *("--n", str(args.n), "--ngb", str(args.ngb), "--threads", str(args.threads)),
        *("--steps", str(args.steps), "--ranks", str(args.ranks), "--seed", str(args.seed)),
        *("--tile", str(args.tile), "--state", args.state, "--dt-max", repr(args.dt_max)),
        *("--conduction", args.conduction, "--physics", args.physics),
    ]
    if args.lattice:
        words.append("--lattice")
    if args.h_tolerance is not None:
        words += ["--h-tolerance", repr(args.h_tolerance)]
    if args.cell_particles is not None:
        words += ["--cell-particles", repr(args.cell_particles)]
    if args.select_path is not None:
        words += ["--select-path", args.select_path]
    if args.sum_slots is not None:
        words += ["--sum-slots", str(args.sum_slots)]
    return words


def run(args: argparse.Namespace) -> Result | None:
    if args.ranks < 1:
        raise ValueError(f"ranks: must be >= 1 (got {args.ranks})")
    check_options(
        args.n,
        args.ngb,
        args.threads,
        args.steps,
        args.physics,
        args.tile,
        args.state,
        args.dt_max,
        args.conduction,
    )
    if args.ranks > 1 and not mpi.distributed():
        # The cached particles first (one writer), then the MPI job, whose rank 0 prints.
        bench_initial_conditions(
            args.n, args.ngb, args.seed, args.threads, args.lattice, args.tile, args.state
        )
        return mpi_job.launch(args.ranks, args.threads, ["step", *argv_of(args)])
    return bench(
        n=args.n,
        n_ngb=args.ngb,
        threads=args.threads,
        steps=args.steps,
        physics=args.physics,
        seed=args.seed,
        lattice=args.lattice,
        tile=args.tile,
        state=args.state,
        dt_max=args.dt_max,
        conduction=args.conduction,
        ranks=args.ranks,
        h_tolerance=args.h_tolerance,
        cell_particles=args.cell_particles,
        select_path=args.select_path,
        sum_slots=args.sum_slots,
    )


CASE = Case(
    name="step",
    help="cost per particle-step of the engine (the default case)",
    add_arguments=add_arguments,
    run=run,
    params=PARAMS,
    columns=(
        "us_per_particle_step_per_core",
        "us_per_particle_step_wall",
        "split_us_per_particle_step_wall.density",
        "split_us_per_particle_step_wall.forces",
        "density_evaluations_per_particle_step",
        "engine_memory_bytes_per_particle",
    ),
)
