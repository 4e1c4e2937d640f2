"""``spinodal bench mpi``: one run across R MPI ranks against one rank with 1 and R threads,
and what the machine's cores give independent work.

Every round runs, each in its own process and one after the other: the step case on one
rank with one thread (the reference), on R ranks with one thread each, on one rank with
R threads, and R copies of the reference at once (nothing shared, no communication). The
speed-ups are the reference's wall time per particle-step over each configuration's, in
the same round; the copies' slowdown is each copy's cost over the reference's. If the
copies run as fast as one alone, a parallel run's shortfall from R x is the code's, not
the machine's.
"""

from __future__ import annotations

import argparse
from typing import Any

from spinodal.benchmarks.cases import Case, Result, value_range
from spinodal.benchmarks.engines import find_engine, finish_case, run_case, start_case
from spinodal.benchmarks.states import bench_initial_conditions
from spinodal.benchmarks.step import add_arguments as add_step_arguments
from spinodal.benchmarks.step import argv_of, check_options

CONFIGURATIONS = ("ranks", "threads", "copies")


def add_arguments(parser: argparse.ArgumentParser) -> None:
    add_step_arguments(parser)
    parser.set_defaults(ranks=2, steps=10)
    parser.add_argument("--rounds", type=int, default=2, help="rounds (default 2)")
    parser.add_argument(
        "--configurations",
        default=",".join(CONFIGURATIONS),
        help="which of ranks, threads, copies to run besides the reference (default all)",
    )


def _argv(args: argparse.Namespace, ranks: int, threads: int) -> list[str]:
    words = argv_of(argparse.Namespace(**{**vars(args), "ranks": ranks, "threads": threads}))
    return ["step", *words]


def _round(args: argparse.Namespace, configurations: list[str]) -> dict[str, Any]:
    engine = find_engine("installed")
    r = args.ranks
    out: dict[str, Any] = {"reference": run_case(engine, _argv(args, 1, 1))}
    if "ranks" in configurations:
        out["ranks"] = run_case(engine, _argv(args, r, 1))
    if "threads" in configurations:
        out["threads"] = run_case(engine, _argv(args, 1, r))
    if "copies" in configurations:
        processes = [start_case(engine, _argv(args, 1, 1)) for _ in range(r)]
        out["copies"] = [finish_case(engine, p) for p in processes]
    return out


def run(args: argparse.Namespace) -> Result:
    configurations = [c.strip() for c in args.configurations.split(",") if c.strip()]
    if any(c not in CONFIGURATIONS for c in configurations):
        raise ValueError(f"configurations: each must be one of {CONFIGURATIONS}")
    if args.ranks < 2 or args.rounds < 1:
        raise ValueError("ranks >= 2 and rounds >= 1 are required")
    check_options(
        args.n,
        args.ngb,
        1,
        args.steps,
        args.physics,
        args.tile,
        args.state,
        args.dt_max,
        args.conduction,
    )
    # The cached particles first: the copies would otherwise race to write them.
    bench_initial_conditions(args.n, args.ngb, args.seed, 1, args.lattice, args.tile, args.state)
    rounds = [_round(args, configurations) for _ in range(args.rounds)]
    wall = "us_per_particle_step_wall"
    summary: dict[str, Any] = {
        "reference_us_per_particle_step": value_range([rd["reference"][wall] for rd in rounds])
    }
    for c in ("ranks", "threads"):
        if c in configurations:
            summary[f"speed_up_{c}"] = value_range(
                [round(rd["reference"][wall] / rd[c][wall], 3) for rd in rounds]
            )
    if "copies" in configurations:
        summary["copies_slowdown"] = value_range(
            [round(c[wall] / rd["reference"][wall], 3) for rd in rounds for c in rd["copies"]]
        )
    ranks_runs = [rd["ranks"] for rd in rounds if "ranks" in rd]
    if ranks_runs:
        summary["communication_fraction"] = value_range(
            [
                round(x["communication_s_max"] / x["wall_s"], 4) if x["wall_s"] else 0.0
                for x in ranks_runs
            ]
        )
        summary["halo_ghosts_per_particle"] = value_range(
            [x["halo_ghosts_per_particle"] for x in ranks_runs]
        )
    return {
        "N": rounds[0]["reference"]["N"],
        "N_ngb": args.ngb,
        "ranks": args.ranks,
        "steps": args.steps,
        "state": args.state,
        "conduction": args.conduction,
        "initial_conditions": rounds[0]["reference"]["initial_conditions"],
        "configurations": configurations,
        "summary": summary,
        "rounds": rounds,
    }


CASE = Case(
    name="mpi",
    help="R MPI ranks against 1 rank with 1 and R threads, and R independent copies",
    add_arguments=add_arguments,
    run=run,
    params=(
        "N",
        "N_ngb",
        "ranks",
        "steps",
        "state",
        "conduction",
        "initial_conditions",
        "configurations",
    ),
    columns=("summary",),
)
