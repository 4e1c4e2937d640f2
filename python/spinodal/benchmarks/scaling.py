"""``spinodal bench scaling``: the cost per particle-step against N.

The step case at every size of ``--sizes`` and every state of ``--states``, for
``--rounds`` rounds (sizes and states alternated within a round). A size ``NxK`` is K³
copies of the cached glass (or demixed state) of N / K³ particles, so large N need not
relax a glass of its own; the number of steps keeps the particle-steps per measurement
near ``--particle-steps`` (at least 3, at most 20). Linear scaling is a growth near 1:
the best cost at the largest N over the best at the smallest, per state.
"""

from __future__ import annotations

import argparse
from typing import Any

from spinodal.benchmarks.cases import Case, Result
from spinodal.benchmarks.states import STATES
from spinodal.benchmarks.step import bench

#: The sizes measured unless told: 4096 to 884736 at N_ngb = 250.
DEFAULT_SIZES = "4096,32768,262144x2,884736x3"


def parse_sizes(text: str) -> list[tuple[int, int]]:
    """``"4096,262144x2"`` -> [(4096, 1), (262144, 2)]."""
    sizes = []
    for word in text.split(","):
        n, _, tile = word.strip().partition("x")
        try:
            size = (int(n), int(tile) if tile else 1)
        except ValueError:
            raise ValueError(f"sizes: {word!r} is not N or NxTILE") from None
        if size[0] < 2 or size[1] < 1 or size[0] % size[1] ** 3:
            raise ValueError(f"sizes: {word!r}: N must be a multiple of TILE³ and >= 2")
        sizes.append(size)
    return sizes


def steps_for(n: int, particle_steps: float) -> int:
    return int(min(20, max(3, round(particle_steps / n))))


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "--sizes", default=DEFAULT_SIZES, help=f"N or NxTILE, comma-separated ({DEFAULT_SIZES})"
    )
    parser.add_argument("--states", default="glass,demixed", help="glass and/or demixed")
    parser.add_argument("--ngb", type=int, default=250, help="neighbour number (default 250)")
    parser.add_argument("--threads", type=int, default=1, help="OpenMP threads (default 1)")
    parser.add_argument(
        "--particle-steps",
        type=float,
        default=327680,
        help="particle-steps per measurement (default 327680: 10 steps at N = 32768)",
    )
    parser.add_argument("--rounds", type=int, default=2, help="rounds (default 2)")


def run(args: argparse.Namespace) -> Result:
    sizes = parse_sizes(args.sizes)
    states = [s.strip() for s in args.states.split(",") if s.strip()]
    if not states or any(s not in STATES for s in states):
        raise ValueError(f"states: each must be one of {STATES} (got {args.states!r})")
    if args.rounds < 1 or args.particle_steps <= 0:
        raise ValueError("rounds >= 1 and particle_steps > 0 are required")
    rows: list[dict[str, Any]] = []
    for _ in range(args.rounds):
        for state in states:
            for n, tile in sizes:
                r = bench(
                    n=n,
                    n_ngb=args.ngb,
                    threads=args.threads,
                    steps=steps_for(n, args.particle_steps),
                    tile=tile,
                    state=state,
                )
                assert r is not None  # a serial benchmark
                rows.append(
                    {
                        "N": r["N"],
                        "tile": tile,
                        "state": state,
                        "steps": r["steps"],
                        "us_per_particle_step_per_core": r["us_per_particle_step_per_core"],
                        "split_us_per_particle_step_wall": r["split_us_per_particle_step_wall"],
                        "engine_memory_bytes_per_particle": r["engine_memory_bytes_per_particle"],
                        "density_evaluations_per_particle_step": r[
                            "density_evaluations_per_particle_step"
                        ],
                    }
                )
    growth = {}
    for state in states:
        best = {
            n: min(
                row["us_per_particle_step_per_core"]
                for row in rows
                if row["state"] == state and row["N"] == n
            )
            for n, _ in sizes
        }
        growth[state] = round(best[max(best)] / best[min(best)], 3)
    return {
        "N_ngb": args.ngb,
        "threads": args.threads,
        "sizes": args.sizes,
        "states": states,
        "rounds": args.rounds,
        "rows": rows,
        "growth_largest_over_smallest": growth,
    }


CASE = Case(
    name="scaling",
    help="cost per particle-step against N (glass and demixed state)",
    add_arguments=add_arguments,
    run=run,
    params=("N_ngb", "threads", "sizes", "states", "rounds"),
    columns=("growth_largest_over_smallest",),
)
