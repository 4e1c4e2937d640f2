"""Cost of the demixed bench state against the h solve's tolerance (Params.h_tolerance):
µs per particle-step, of which the density pass, and density evaluations per
particle-step, 8 steps after 2 warm-up steps, 1 thread.

    python engine/bench/h_tolerance.py 1e-4 1e-3 3e-3
    python engine/bench/h_tolerance.py --n 8192 --ngb 64 1e-4 1.6e-2

Needs the state of ``spinodal bench --n N --ngb NGB --state demixed`` (default 32768, 250).
"""

import json
import sys
import time

from spinodal import _engine
from spinodal.io import read_initial_conditions

STATE = "results/bench/states/demixed_N{n}_ngb{ngb}_seed1_glass.nc"


def main(tolerances: list[float], n: int = 32768, ngb: int = 250) -> None:
    ic = read_initial_conditions(STATE.format(n=n, ngb=ngb))
    for tol in tolerances:
        p = _engine.Params()
        p.n_ngb, p.threads, p.T0, p.dt_max, p.h_tolerance = ngb, 1, 0.8, 5e-3, tol
        p.thermostat = _engine.ThermostatKind.scaling
        sim = _engine.Simulation(ic.pos, ic.vel, ic.mass, ic.u, ic.box, p)
        sim.advance(2)
        t0, n0 = dict(sim.timers), sim.newton_iterations
        start = time.perf_counter()
        sim.advance(8)
        wall = time.perf_counter() - start
        per = 8 * ic.n
        record = {
            "h_tolerance": tol,
            "us_per_particle_step": round(wall / per * 1e6, 2),
            "density": round((sim.timers["density"] - t0["density"]) / per * 1e6, 2),
            "density_evaluations_per_particle_step": round((sim.newton_iterations - n0) / per, 3),
        }
        print(json.dumps(record))


if __name__ == "__main__":
    args = sys.argv[1:]
    sizes = {"--n": 32768, "--ngb": 250}
    while args and args[0] in sizes:
        sizes[args[0]] = int(args[1])
        args = args[2:]
    main([float(x) for x in args], n=sizes["--n"], ngb=sizes["--ngb"])
