"""One run of the default study, as the workflow runs it, timed over a stretch of
simulated time with two or more engines alternated (three rounds, each its own process).

    python engine/bench/study_run_ab.py RUN_CONFIG GLASS T_FROM T_TO PKG [PKG ...]

RUN_CONFIG and GLASS are a run's config.yaml and glass.nc from results/ (e.g.
results/runs/N~8192/ngb~64/dt~0.005/seed~1/T0~0.8/thermostat~timescale/tau~0.0001/
config.yaml and results/glass/N~8192/ngb~64/seed~1/glass.nc). Each PKG is a directory
holding a `spinodal` package (as for ab_engines.py). The run starts from its glass with
its own settings and noise, one thread, is advanced to T_FROM untimed, then timed to T_TO.
Prints per run: steps, µs per particle-step (wall) and the density and force passes'
share, and mu_l at T_TO (the engines must agree on it to about a particle).
"""

from __future__ import annotations

import sys

from ab_engines import run_in  # this directory (the script's) is on sys.path

CODE = """
import json, time
import numpy as np
from spinodal import engine
from spinodal.config import load_config
from spinodal.io import read_initial_conditions
from spinodal.noise import apply_noise
cfg = load_config({config!r})
ic, _ = apply_noise(read_initial_conditions({glass!r}), cfg)
params = engine.make_params(cfg)
params.threads = 1
sim = engine.make_simulation(ic, params)
sim.set_temperature(cfg.quench.T0)
sim.advance_to({t_from})
timers, step = dict(sim.timers), sim.step
start = time.perf_counter()
sim.advance_to({t_to})
wall = time.perf_counter() - start
per = (sim.step - step) * sim.n
mass = np.asarray(sim.mass)
print(json.dumps({{
    "steps": sim.step - step,
    "us_per_particle_step": round(wall / per * 1e6, 3),
    "density": round((sim.timers["density"] - timers["density"]) / per * 1e6, 3),
    "forces": round((sim.timers["forces"] - timers["forces"]) / per * 1e6, 3),
    "mu_l": float(mass[np.asarray(sim.rho) > 2.0 / 3.0].sum() / mass.sum()),
}}))
"""


def main(argv: list[str]) -> int:
    if len(argv) < 6:
        print(__doc__, file=sys.stderr)
        return 2
    config, glass, t_from, t_to = argv[1], argv[2], float(argv[3]), float(argv[4])
    code = CODE.format(config=config, glass=glass, t_from=t_from, t_to=t_to)
    for _ in range(3):
        for package_dir in argv[5:]:
            r = run_in(package_dir, code)
            print(f"{package_dir}: {r}", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
