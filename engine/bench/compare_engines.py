"""Cost per particle-step and per unit of simulated time of the engine on ``PYTHONPATH``,
in the bench's glass or demixed state (made first by ``spinodal bench --state demixed``).

Run it alternately with two installs of the package (e.g. one of an older commit on
``PYTHONPATH``) in one script, so that the host's noise hits both alike:

    python engine/bench/compare_engines.py glass 1 5
    PYTHONPATH=/path/to/old/site-packages python engine/bench/compare_engines.py glass 1 5
"""

from __future__ import annotations

import json
import sys
import time

from spinodal import _engine
from spinodal.io import read_initial_conditions

STATES = {
    "glass": "results/bench/glasses/glass_N32768_ngb250_seed1.nc",
    "demixed": "results/bench/states/demixed_N32768_ngb250_seed1_glass.nc",
}


def main(state: str, threads: int, steps: int) -> None:
    ic = read_initial_conditions(STATES[state])
    p = _engine.Params()
    p.n_ngb, p.threads, p.T0, p.dt_max = 250, threads, 0.8, 5e-3
    p.thermostat = _engine.ThermostatKind.scaling
    sim = _engine.Simulation(ic.pos, ic.vel, ic.mass, ic.u, ic.box, p)
    if state == "glass":
        sim.set_temperature(0.8)  # the quench
    sim.advance(2)
    t0, timers0 = sim.time, dict(sim.timers)
    start = time.perf_counter()
    sim.advance(steps)
    wall = time.perf_counter() - start
    n = ic.n
    record = {
        "engine": _engine.__file__,
        "state": state,
        "threads": threads,
        "us_per_particle_step_per_core": round(wall * threads / (steps * n) * 1e6, 2),
        "us_per_particle_per_unit_time_per_core": round(
            wall * threads / (n * (sim.time - t0)) * 1e6
        ),
        "mean_dt": (sim.time - t0) / steps,
        "split": {k: round((v - timers0[k]) / (steps * n) * 1e6, 2) for k, v in sim.timers.items()},
    }
    print(json.dumps(record))


if __name__ == "__main__":
    main(sys.argv[1], int(sys.argv[2]), int(sys.argv[3]))
