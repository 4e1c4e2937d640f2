"""Steps, wall time and liquid fraction of an ST quench to T0 = 0.8 every 0.1 time units,
with the engine on ``PYTHONPATH`` (compare two installs, as compare_engines.py).

    python engine/bench/quench_steps.py N NGB THREADS T_END [TILE]

TILE > 1 makes N from TILE³ copies of a relaxed glass of N / TILE³ (spinodal.bench).
"""

from __future__ import annotations

import json
import sys
import time

import numpy as np

from spinodal import _engine, bench


def main(n: int, n_ngb: int, threads: int, t_end: float, tile: int = 1) -> None:
    if tile > 1:
        ic = bench.tiled_glass(n, n_ngb, 1, threads, tile)
    else:
        ic = bench.bench_glass(n, n_ngb, 1, threads)
    p = _engine.Params()
    p.n_ngb, p.threads, p.T0, p.dt_max = n_ngb, threads, 0.8, 5e-3
    p.thermostat = _engine.ThermostatKind.scaling
    sim = _engine.Simulation(ic.pos, ic.vel, ic.mass, ic.u, ic.box, p)
    sim.set_temperature(0.8)
    start = time.perf_counter()
    for t in np.arange(0.1, t_end + 1e-9, 0.1):
        sim.advance_to(float(t))
        rho = np.asarray(sim.rho)
        row = {
            "t": round(float(t), 3),
            "steps": sim.step,
            "wall": round(time.perf_counter() - start, 2),
            "mu_l": round(float(np.mean(rho > 2.0 / 3.0)), 4),
            "limits": {k: round(float(v), 6) for k, v in sim.limits.items()},
        }
        print(json.dumps(row), flush=True)
    print(json.dumps({"timers": sim.timers, "engine": _engine.__file__}))


if __name__ == "__main__":
    main(*(int(a) for a in sys.argv[1:4]), float(sys.argv[4]), *(int(a) for a in sys.argv[5:]))
