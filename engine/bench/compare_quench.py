"""Two engines on the same quenches: mu_l(t), steps and density evaluations of each, and
how far the engines' mu_l(t) part against how far the glass seeds part.

    python engine/bench/compare_quench.py N NGB T_END SEEDS PKG_OLD PKG_NEW

SEEDS is a comma-separated list (e.g. 1,2,3); each PKG is a directory holding a
`spinodal` package (as for ab_engines.py). Every seed's glass (spinodal.bench's cache in
results/bench/glasses) is quenched to T0 = 0.8 with the scaling thermostat (ST) and
without a bath (PT), the engine defaults otherwise, one thread, mu_l every 0.05. Each run
is its own process. Prints one JSON line per run, then per coupling the largest
|mu_l(new) - mu_l(old)| over the run (per seed) and the seed spread (max - min over the
seeds of mu_l at a time, largest over the run) of each engine.
"""

from __future__ import annotations

import json
import sys

import numpy as np
from ab_engines import run_in  # this directory (the script's) is on sys.path

CODE = """
import json, time
import numpy as np
from spinodal import _engine, bench
from spinodal.analysis import liquid_mass_fraction
ic = bench.bench_glass({n}, {ngb}, {seed}, 1)
p = _engine.Params()
p.n_ngb, p.threads, p.T0, p.dt_max = {ngb}, 1, 0.8, 5e-3
p.thermostat = _engine.ThermostatKind.{kind}
sim = _engine.Simulation(ic.pos, ic.vel, ic.mass, ic.u, ic.box, p)
sim.set_temperature(0.8)
mass = np.asarray(sim.mass)
mu, start = [], time.perf_counter()
for t in np.arange(0.05, {t_end} + 1e-9, 0.05):
    sim.advance_to(float(t))
    mu.append(float(liquid_mass_fraction(mass, np.asarray(sim.rho))))
print(json.dumps({{"mu_l": mu, "steps": sim.step, "wall": time.perf_counter() - start,
                  "density_evaluations": sim.newton_iterations / (sim.step * {n})}}))
"""

KINDS = {"ST": "scaling", "PT": "none"}


def run(package: str, n: int, ngb: int, t_end: float, seed: int, coupling: str) -> dict:
    code = CODE.format(n=n, ngb=ngb, seed=seed, kind=KINDS[coupling], t_end=t_end)
    return run_in(package, code)


def main(argv: list[str]) -> int:
    if len(argv) != 7:
        print(__doc__, file=sys.stderr)
        return 2
    n, ngb, t_end = int(argv[1]), int(argv[2]), float(argv[3])
    seeds = [int(s) for s in argv[4].split(",")]
    packages = argv[5:]
    mu: dict[tuple[str, str, int], np.ndarray] = {}
    for coupling in KINDS:
        for seed in seeds:
            for package in packages:
                r = run(package, n, ngb, t_end, seed, coupling)
                mu[(package, coupling, seed)] = np.asarray(r["mu_l"])
                brief = {k: r[k] for k in ("steps", "wall", "density_evaluations")}
                print(json.dumps({"package": package, "coupling": coupling, "seed": seed, **brief}))
    old, new = packages
    for coupling in KINDS:
        shift = [
            float(np.max(np.abs(mu[(new, coupling, s)] - mu[(old, coupling, s)]))) for s in seeds
        ]
        summary = {"coupling": coupling, "max_engine_shift_per_seed": shift}
        if len(seeds) > 1:
            for label, package in (("old", old), ("new", new)):
                curves = np.array([mu[(package, coupling, s)] for s in seeds])
                summary[f"seed_spread_{label}"] = float(np.max(curves.max(0) - curves.min(0)))
        print(json.dumps(summary))
    return 0


if __name__ == "__main__":
    raise SystemExit(main(sys.argv))
