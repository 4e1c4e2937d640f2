"""``spinodal bench study-run``: one run of a study, as the workflow runs it, timed over a
stretch of simulated time.

The run starts from its initial conditions with its own configuration (its noise, its
thermostat, its h tolerance; one thread unless told), is advanced untimed to
``--t-from``, then timed to ``--t-to``. A run's later steps cost more than the bench
states suggest (the spread of h grows once the liquid forms), so this is the case that
measures what a study pays. It reports the steps, the cost per particle-step and the
density and force passes' shares, and mu_l at the end: two engines must agree on it to
about a particle.
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import numpy as np

from spinodal.benchmarks.cases import Case, Result


def study_run(config: Path, ic_path: Path, t_from: float, t_to: float, threads: int) -> Result:
    """Time the run of ``config`` from ``ic_path`` over [t_from, t_to]."""
    if not 0.0 <= t_from < t_to:
        raise ValueError(f"t_from, t_to: need 0 <= t_from < t_to (got {t_from}, {t_to})")
    # The configuration and analysis modules (pydantic, scipy) only when measuring: the
    # command line imports every case.
    from spinodal.analysis.diagnostics import liquid_mass_fraction
    from spinodal.config.model import load_config
    from spinodal.engine.params import make_params, make_simulation
    from spinodal.ic.files import read_initial_conditions
    from spinodal.ic.noise import apply_noise

    cfg = load_config(config)
    ic, _ = apply_noise(read_initial_conditions(ic_path), cfg)
    params = make_params(cfg)
    params.threads = threads
    sim = make_simulation(ic, params)
    sim.set_temperature(cfg.quench.T0)
    sim.advance_to(t_from)
    timers, step = dict(sim.timers), sim.step
    start = time.perf_counter()
    sim.advance_to(t_to)
    wall = time.perf_counter() - start
    steps = sim.step - step
    per = steps * sim.n
    return {
        "config": str(config),
        "initial_conditions": str(ic_path),
        "N": int(sim.n),
        "N_ngb": int(params.n_ngb),
        "threads": threads,
        "t_from": t_from,
        "t_to": t_to,
        "steps": steps,
        "wall_s": round(wall, 4),
        "us_per_particle_step_wall": round(wall / per * 1e6, 3),
        "split_us_per_particle_step_wall": {
            k: round((sim.timers[k] - timers[k]) / per * 1e6, 3)
            for k in ("neighbour_search", "density", "forces", "conduction", "other")
        },
        "mu_l": liquid_mass_fraction(np.asarray(sim.mass), np.asarray(sim.rho)),
    }


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--config", type=Path, required=True, help="the run's config.yaml")
    parser.add_argument("--ic", type=Path, required=True, help="its initial conditions (.nc)")
    parser.add_argument("--t-from", type=float, required=True, help="start of the timing")
    parser.add_argument("--t-to", type=float, required=True, help="end of the timing")
    parser.add_argument("--threads", type=int, default=1, help="OpenMP threads (default 1)")


def run(args: argparse.Namespace) -> Result:
    if args.threads < 1:
        raise ValueError(f"threads: must be >= 1 (got {args.threads})")
    return study_run(args.config, args.ic, args.t_from, args.t_to, args.threads)


CASE = Case(
    name="study-run",
    help="one study run from its config and IC, timed over a stretch of simulated time",
    add_arguments=add_arguments,
    run=run,
    params=("config", "initial_conditions", "N", "N_ngb", "threads", "t_from", "t_to"),
    columns=(
        "steps",
        "us_per_particle_step_wall",
        "split_us_per_particle_step_wall.density",
        "split_us_per_particle_step_wall.forces",
        "mu_l",
    ),
)
