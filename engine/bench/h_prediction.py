"""How often a prediction of h misses the density pass's tolerance, step by step.

    python engine/bench/h_prediction.py N NGB STATE [STEPS]

Runs the bench state (glass or demixed, spinodal.bench's cache) with the installed engine,
one thread, and after each step compares two predictions of that step's h with the h the
density pass settled on: first order from continuity, ln h' = ln h - dt g / 3 with
g = (drho/dt)/rho, and second order, with the change of g over the step before. A
prediction misses when its residual |(4 pi/3) h'^3 rho(h') / (N_ngb m) - 1| exceeds the
tolerance; the residual at h' is that of the settled h plus (3/f) ln(h'/h), f the grad-h
factor (eq. 7). Each miss costs a Newton solve. (The second order here is unclamped;
the engine's, density.hpp's predicted_h, also bounds the correction.) "evals" is the
engine's own count of density evaluations per particle in that step (1 + the Newton
iterations).
"""

from __future__ import annotations

import sys

import numpy as np

from spinodal import _engine, bench


def misses(log_h: np.ndarray, after: dict, residual: np.ndarray, tol: float) -> float:
    """The fraction of particles whose residual at h' = exp(log_h) exceeds the tolerance."""
    at_prediction = residual + 3.0 / after["f"] * (log_h - np.log(after["h"]))
    return float(np.mean(np.abs(at_prediction) > tol))


def main(n: int, n_ngb: int, state: str, steps: int = 8) -> None:
    ic = bench.bench_initial_conditions(n, n_ngb, 1, 1, False, 1, state)
    p = _engine.Params()
    p.n_ngb, p.threads, p.T0, p.dt_max = n_ngb, 1, 0.8, 5e-3
    p.thermostat = _engine.ThermostatKind.scaling
    sim = _engine.Simulation(ic.pos, ic.vel, ic.mass, ic.u, ic.box, p)
    if state == "glass":
        sim.set_temperature(0.8)
    sim.advance(2)
    tol = p.h_tolerance

    def by_id() -> dict[str, np.ndarray]:
        order = np.argsort(np.asarray(sim.ids))
        return {k: np.asarray(getattr(sim, k))[order].copy() for k in ("h", "rho", "drho_dt", "f")}

    mass = np.asarray(sim.mass)[np.argsort(np.asarray(sim.ids))]
    g_prev, dt_prev = None, None
    for step in range(steps):
        dt = sim.dt
        before = by_id()
        g = before["drho_dt"] / before["rho"]
        evaluations = sim.newton_iterations
        sim.advance(1)
        evaluations = (sim.newton_iterations - evaluations) / n
        after = by_id()
        residual = (4 * np.pi / 3 * after["h"] ** 3 * after["rho"]) / (n_ngb * mass) - 1.0

        first = np.log(before["h"]) - dt * g / 3.0
        miss = misses(first, after, residual, tol)
        line = f"step {step}: dt {dt:.3e}, evals {evaluations:.3f}, first order misses {miss:.3f}"
        if g_prev is not None:
            second = np.log(before["h"]) - dt / 3.0 * (g + 0.5 * dt * (g - g_prev) / dt_prev)
            line += f", second order misses {misses(second, after, residual, tol):.3f}"
        print(line, flush=True)
        g_prev, dt_prev = g, dt


if __name__ == "__main__":
    main(int(sys.argv[1]), int(sys.argv[2]), sys.argv[3], *(int(a) for a in sys.argv[4:]))
