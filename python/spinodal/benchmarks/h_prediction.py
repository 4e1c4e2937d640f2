"""``spinodal bench h-prediction``: how often a prediction of h misses the h solve's
tolerance, step by step.

Runs a bench state (one thread) and after each step compares two predictions of that
step's h with the h the density pass settled on: first order from continuity,
ln h' = ln h - dt g / 3 with g = (drho/dt) / rho, and second order, with the change of g
over the step before, ln h' = ln h - (dt/3) [g + dt (g - g_prev) / (2 dt_prev)]. A
prediction misses when its residual |(4 pi/3) h'^3 rho(h') / (N_ngb m) - 1| exceeds the
tolerance; the residual at h' is that of the settled h plus (3/f) ln(h'/h), f the grad-h
factor (eq. 7). Each miss costs a Newton solve. (The second order here is unclamped; the
engine's, density.hpp's predicted_h, also bounds the correction.) ``density_evaluations``
is the engine's own count per particle in that step (1 + the Newton iterations).
"""

from __future__ import annotations

import argparse

import numpy as np

from spinodal import _engine
from spinodal.benchmarks.cases import Case, Result
from spinodal.benchmarks.states import BENCH_T0, STATES, bench_initial_conditions, bench_params
from spinodal.engine.state import by_id

_FIELDS = ("h", "rho", "drho_dt", "f")


def misses(
    log_h: np.ndarray, after: dict[str, np.ndarray], residual: np.ndarray, tol: float
) -> float:
    """The fraction of particles whose residual at h' = exp(log_h) exceeds ``tol``."""
    at_prediction = residual + 3.0 / after["f"] * (log_h - np.log(after["h"]))
    return float(np.mean(np.abs(at_prediction) > tol))


def h_prediction(n: int, n_ngb: int, state: str, steps: int, seed: int = 1) -> list[dict]:
    """Per step: its dt, the density evaluations and both predictions' share of misses."""
    ic = bench_initial_conditions(n, n_ngb, seed, 1, False, 1, state)
    params = bench_params(n_ngb, 1)
    sim = _engine.Simulation(ic.pos, ic.vel, ic.mass, ic.u, ic.box, params)
    if state == "glass":
        sim.set_temperature(BENCH_T0)
    sim.advance(2)
    tol = params.h_tolerance
    mass = by_id(sim, "mass")
    g_prev, dt_prev = None, None
    rows = []
    for _ in range(steps):
        dt = sim.dt
        before = {k: by_id(sim, k) for k in _FIELDS}
        g = before["drho_dt"] / before["rho"]
        evaluations = sim.newton_iterations
        sim.advance(1)
        after = {k: by_id(sim, k) for k in _FIELDS}
        residual = (4 * np.pi / 3 * after["h"] ** 3 * after["rho"]) / (n_ngb * mass) - 1.0
        row = {
            "dt": dt,
            "density_evaluations": round((sim.newton_iterations - evaluations) / ic.n, 4),
            "first_order_misses": misses(np.log(before["h"]) - dt * g / 3.0, after, residual, tol),
            "second_order_misses": None,
        }
        if g_prev is not None:
            second = np.log(before["h"]) - dt / 3.0 * (g + 0.5 * dt * (g - g_prev) / dt_prev)
            row["second_order_misses"] = misses(second, after, residual, tol)
        rows.append(row)
        g_prev, dt_prev = g, dt
    return rows


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--n", type=int, default=32768, help="particles (default 32768)")
    parser.add_argument("--ngb", type=int, default=250, help="neighbour number (default 250)")
    parser.add_argument("--seed", type=int, default=1, help="glass seed (default 1)")
    parser.add_argument("--state", default="demixed", choices=list(STATES), help="bench state")
    parser.add_argument("--steps", type=int, default=8, help="steps (default 8)")


def run(args: argparse.Namespace) -> Result:
    if args.steps < 2 or args.n < 2 or args.ngb < 1:
        raise ValueError("steps >= 2, n >= 2 and ngb >= 1 are required")
    rows = h_prediction(args.n, args.ngb, args.state, args.steps, args.seed)
    later = [r for r in rows if r["second_order_misses"] is not None]
    return {
        "N": args.n,
        "N_ngb": args.ngb,
        "seed": args.seed,
        "state": args.state,
        "steps": args.steps,
        "h_tolerance": float(bench_params(args.ngb, 1).h_tolerance),
        "mean_first_order_misses": round(
            float(np.mean([r["first_order_misses"] for r in later])), 4
        ),
        "mean_second_order_misses": round(
            float(np.mean([r["second_order_misses"] for r in later])), 4
        ),
        "mean_density_evaluations": round(
            float(np.mean([r["density_evaluations"] for r in rows])), 4
        ),
        "per_step": rows,
    }


CASE = Case(
    name="h-prediction",
    help="how often the first- and second-order predictions of h miss the tolerance",
    add_arguments=add_arguments,
    run=run,
    params=("N", "N_ngb", "seed", "state", "steps", "h_tolerance"),
    columns=("mean_first_order_misses", "mean_second_order_misses", "mean_density_evaluations"),
)
