"""Cost of the demixed bench state against the h solve's tolerance (Params.h_tolerance):
µs per particle-step, of which the density pass, and density evaluations per
particle-step, 8 steps after 2 warm-up steps, 1 thread.

    python engine/bench/h_tolerance.py 1e-4 1e-3 3e-3

Needs the state of ``spinodal bench --n 32768 --ngb 250 --state demixed``.
"""

import json
import sys
import time

from spinodal import _engine
from spinodal.io import read_initial_conditions

STATE = "results/bench/states/demixed_N32768_ngb250_seed1_glass.nc"


def main(tolerances: list[float]) -> None:
    ic = read_initial_conditions(STATE)
    for tol in tolerances:
        p = _engine.Params()
        p.n_ngb, p.threads, p.T0, p.dt_max, p.h_tolerance = 250, 1, 0.8, 5e-3, tol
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
    main([float(x) for x in sys.argv[1:]])
