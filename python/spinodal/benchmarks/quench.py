"""``spinodal bench quench``: whole quenches, as a run goes: steps, mu_l(t) and the h solve's
work of the bench glasses quenched to T0 = 0.8.

Every seed's cached glass is quenched with the scaling thermostat (ST) and/or without a
bath (PT), the engine's defaults otherwise, and sampled every ``--interval``: the steps
taken, the liquid mass fraction mu_l (eq. 18), the wall time so far. It measures what a
step benchmark cannot: how many steps a run takes (the step limits change as the liquid
forms) and whether an engine changes the physics. With ``spinodal bench ab`` it compares
two engines: the largest |mu_l(B) - mu_l(A)| over the run, per seed, against how far the
glass seeds part (the seed spread), and the steps and density evaluations of each.
"""

from __future__ import annotations

import argparse
import time
from collections.abc import Sequence

import numpy as np

from spinodal import _engine
from spinodal.benchmarks.cases import Case, Result, value_range
from spinodal.benchmarks.states import BENCH_T0, bench_glass, bench_params, tiled_glass

#: The couplings to the bath: the scaling thermostat and none (the engine's names).
COUPLINGS = {"ST": "scaling", "PT": "none"}
#: What ``spinodal bench table quench`` shows of each run: its values at the end.
FINAL = ("seed", "coupling", "t", "steps", "mu_l", "wall_s")


def quench_run(
    n: int,
    n_ngb: int,
    seed: int,
    coupling: str,
    t_end: float,
    interval: float,
    threads: int = 1,
    tile: int = 1,
) -> Result:
    """One quench of the cached glass of ``seed``, sampled every ``interval`` to ``t_end``."""
    ic = tiled_glass(n, n_ngb, seed, threads, tile) if tile > 1 else None
    if ic is None:
        ic = bench_glass(n, n_ngb, seed, threads)
    params = bench_params(n_ngb, threads, COUPLINGS[coupling])
    sim = _engine.Simulation(ic.pos, ic.vel, ic.mass, ic.u, ic.box, params)
    sim.set_temperature(BENCH_T0)
    from spinodal.analysis.diagnostics import liquid_mass_fraction  # scipy: when needed

    mass = np.asarray(sim.mass)
    samples: dict[str, list[float]] = {"t": [], "steps": [], "mu_l": [], "wall_s": []}
    start = time.perf_counter()
    count = int(np.floor(t_end / interval + 1e-9))
    for k in range(1, count + 1):
        sim.advance_to(k * interval)
        samples["t"].append(round(k * interval, 9))
        samples["steps"].append(sim.step)
        samples["mu_l"].append(liquid_mass_fraction(mass, np.asarray(sim.rho)))
        samples["wall_s"].append(round(time.perf_counter() - start, 3))
    return {
        "seed": seed,
        "coupling": coupling,
        **samples,
        "density_evaluations_per_particle_step": round(sim.newton_iterations / (sim.step * n), 4),
        "limits": {k: float(v) for k, v in sim.limits.items()},
        "timers_s": {k: round(float(v), 3) for k, v in sim.timers.items()},
    }


def _list(text: str, kind: type) -> list:
    return [kind(x) for x in text.split(",") if x.strip()]


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--n", type=int, default=8192, help="particles (default 8192)")
    parser.add_argument("--ngb", type=int, default=64, help="neighbour number (default 64)")
    parser.add_argument("--seeds", default="1", help="glass seeds, comma-separated (default 1)")
    parser.add_argument(
        "--couplings", default="ST", help="ST and/or PT, comma-separated (default ST)"
    )
    parser.add_argument("--t-end", type=float, default=2.5, help="end time (default 2.5)")
    parser.add_argument(
        "--interval", type=float, default=0.05, help="sampling interval (default 0.05)"
    )
    parser.add_argument("--threads", type=int, default=1, help="OpenMP threads (default 1)")
    parser.add_argument(
        "--tile", type=int, default=1, help="tile³ copies of the glass of N / tile³ particles"
    )


def run(args: argparse.Namespace) -> Result:
    seeds = _list(args.seeds, int)
    couplings = _list(args.couplings, str)
    bad = [c for c in couplings if c not in COUPLINGS]
    if bad or not couplings:
        raise ValueError(f"couplings: each must be one of {sorted(COUPLINGS)} (got {bad})")
    if not seeds:
        raise ValueError("seeds: give at least one")
    if not (0 < args.interval <= args.t_end):
        raise ValueError(f"interval: must be in (0, t_end] (got {args.interval})")
    if args.n < 2 or args.ngb < 1 or args.threads < 1 or args.tile < 1:
        raise ValueError("n >= 2, ngb >= 1, threads >= 1 and tile >= 1 are required")
    runs = [
        quench_run(
            args.n, args.ngb, seed, coupling, args.t_end, args.interval, args.threads, args.tile
        )
        for coupling in couplings
        for seed in seeds
    ]
    return {
        "N": args.n,
        "N_ngb": args.ngb,
        "threads": args.threads,
        "tile": args.tile,
        "T0": BENCH_T0,
        "t_end": args.t_end,
        "interval": args.interval,
        "seeds": seeds,
        "couplings": couplings,
        "final": [
            {k: r[k] if k in ("seed", "coupling") else r[k][-1] for k in FINAL} for r in runs
        ],
        "runs": runs,
    }


def compare(results: Sequence[Sequence[Result]]) -> Result:
    """Engines against the first: mu_l shift per seed against the seed spread, the steps
    and density evaluations of each (their first round), the wall time per round."""
    first = [engine_runs[0] for engine_runs in results]
    summary: Result = {}
    by_run = [{(r["coupling"], r["seed"]): r for r in f["runs"]} for f in first]
    for coupling in first[0]["couplings"]:
        seeds = first[0]["seeds"]
        entry: Result = {}
        for e, runs in enumerate(by_run):
            mu = np.array([runs[(coupling, s)]["mu_l"] for s in seeds])
            entry[f"engine {e}"] = {
                "steps": value_range([runs[(coupling, s)]["steps"][-1] for s in seeds]),
                "density_evaluations_per_particle_step": value_range(
                    [runs[(coupling, s)]["density_evaluations_per_particle_step"] for s in seeds]
                ),
                "seed_spread_mu_l": float(np.max(mu.max(0) - mu.min(0))) if len(seeds) > 1 else 0,
            }
            if e > 0:
                mu0 = np.array([by_run[0][(coupling, s)]["mu_l"] for s in seeds])
                entry[f"engine {e}"]["max_mu_l_shift_per_seed"] = [
                    float(x) for x in np.max(np.abs(mu - mu0), axis=1)
                ]
        summary[coupling] = entry
    walls = [[sum(r["wall_s"][-1] for r in res["runs"]) for res in rs] for rs in results]
    summary["wall_ratio_to_engine_0"] = [
        value_range([w / w0 for w, w0 in zip(ws, walls[0], strict=True)]) for ws in walls[1:]
    ]
    return summary


CASE = Case(
    name="quench",
    help="whole quenches of the bench glasses: steps, mu_l(t), density evaluations",
    add_arguments=add_arguments,
    run=run,
    params=("N", "N_ngb", "threads", "tile", "T0", "t_end", "interval", "seeds", "couplings"),
    columns=("final",),
    compare=compare,
)
