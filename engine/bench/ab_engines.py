"""Two builds of the engine, alternated in one script: the only timing that holds on a
shared machine is a ratio measured minutes apart.

Each argument after the scene is a directory that holds a `spinodal` package (for the
installed one: a copy of site-packages/spinodal; for another commit: the same copy with
that commit's `_engine*.so`). Every round runs `spinodal.bench.bench` once per package,
each in its own process, so nothing is shared between the two engines:

    python engine/bench/ab_engines.py 32768 250 10 glass /tmp/pkg_old /tmp/pkg_new

Run it where the cached bench states are (results/bench/ of the working directory).
"""

from __future__ import annotations

import json
import os
import subprocess
import sys

CODE = (
    "import json\n"
    "from spinodal.bench import bench\n"
    "r = bench(n={n}, n_ngb={ngb}, threads=1, steps={steps}, state={state!r})\n"
    "print(json.dumps(r))\n"
)


def run_in(package_dir: str, code: str) -> dict:
    """Python `code` in its own process with the package of `package_dir`; the JSON record
    it prints last."""
    env = dict(os.environ, PYTHONPATH=package_dir, OPENBLAS_NUM_THREADS="1")
    done = subprocess.run(
        [sys.executable, "-c", code], env=env, capture_output=True, text=True, check=False
    )
    if done.returncode != 0:
        raise RuntimeError(f"{package_dir}: run failed:\n{done.stderr[-2000:]}")
    return json.loads(done.stdout.strip().splitlines()[-1])


def run_once(package_dir: str, n: int, ngb: int, steps: int, state: str) -> dict:
    return run_in(package_dir, CODE.format(n=n, ngb=ngb, steps=steps, state=state))


def main(argv: list[str]) -> int:
    if len(argv) < 6:
        print(__doc__, file=sys.stderr)
        return 2
    n, ngb, steps, state = int(argv[1]), int(argv[2]), int(argv[3]), argv[4]
    for _ in range(3):
        for package_dir in argv[5:]:
            r = run_once(package_dir, n, ngb, steps, state)
            split = r["split_us_per_particle_step_wall"]
            print(
                f"{package_dir}: {r['us_per_particle_step_per_core']} us/particle-step "
                f"(density {split['density']}, forces {split['forces']})",
                flush=True,
            )
    return 0


if __name__ == "__main__":
    raise SystemExit(main(sys.argv))
