"""Regenerate the benchmark table of engine/bench/README.md.

    nice -n -19 python engine/bench/table.py [--repeats 3] [--quick]

Runs every command below ``repeats`` times (the machine is shared: the best of the
repeats is the engine's cost, the others measured somebody else's load too), appends the
JSON records to engine/bench/results.jsonl and prints the Markdown rows.
"""

from __future__ import annotations

import argparse
import json
import shlex
import subprocess
import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent

COMMANDS = [
    "--n 32768 --ngb 250 --threads 1",
    "--n 32768 --ngb 250 --threads 2",
    "--n 32768 --ngb 250 --threads 1 --physics no-conduction",
    "--n 32768 --ngb 250 --threads 1 --physics no-viscosity",
    "--n 32768 --ngb 250 --threads 1 --physics no-thermostat",
    "--n 32768 --ngb 250 --threads 1 --physics hydro-only",
    "--n 4096 --ngb 250 --threads 1",
    "--n 262144 --ngb 250 --threads 1 --tile 2 --steps 5",
    "--n 884736 --ngb 250 --threads 1 --tile 3 --steps 3",
    "--n 8192 --ngb 64 --threads 1",
    "--n 16384 --ngb 64 --threads 1",
]
QUICK = COMMANDS[:2]


def run(args: str) -> dict:
    cmd = [sys.executable, "-m", "spinodal.cli", "bench", *shlex.split(args)]
    out = subprocess.run(cmd, check=True, capture_output=True, text=True).stdout
    return json.loads(out.strip().splitlines()[-1])


def row(args: str, best: dict, costs: list[float]) -> str:
    split = best["split_us_per_particle_step_wall"]
    parts = " / ".join(
        f"{split[k]:.2f}" for k in ("neighbour_search", "density", "forces", "other")
    )
    repeats = ", ".join(f"{c:.2f}" for c in costs)
    return (
        f"| `spinodal bench {args}` | {best['us_per_particle_step_per_core']:.2f} "
        f"({repeats}) | {best['us_per_particle_step_wall']:.2f} | {parts} | "
        f"{best['engine_memory_bytes_per_particle']:.0f} |"
    )


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--quick", action="store_true", help="only the N = 32768 rows")
    args = parser.parse_args()
    rows = []
    with open(HERE / "results.jsonl", "a") as log:
        for a in QUICK if args.quick else COMMANDS:
            records = [run(a) for _ in range(args.repeats)]
            for r in records:
                log.write(json.dumps({"command": f"spinodal bench {a}", **r}) + "\n")
            best = min(records, key=lambda r: r["us_per_particle_step_per_core"])
            costs = [r["us_per_particle_step_per_core"] for r in records]
            rows.append(row(a, best, costs))
            print(rows[-1], flush=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
