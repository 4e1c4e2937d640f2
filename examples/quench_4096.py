"""A 4096-particle glass quenched to T0 = 0.8 with the scaling thermostat (ST), driven
from Python through the public API; it separates into liquid (rho > 2/3) and vapour.

    python examples/quench_4096.py [--n-ngb 64] [--threads 2] [--seed 1] [--t-max 2]

Makes the glass (the paper's sec. II D), then prints mu_l (eq. 18), the median phase
densities, xi_l (eq. 17) and the mean temperature every 0.1, and exits non-zero if the
liquid mass fraction at the end is not above 0.2 or a phase is missing.
"""

from __future__ import annotations

import argparse
import sys
import time

import numpy as np

import spinodal
from spinodal.ic.glass import make_glass


def main() -> int:
    parser = argparse.ArgumentParser()
    parser.add_argument("--n-ngb", type=int, default=64)
    parser.add_argument("--threads", type=int, default=2)
    parser.add_argument("--seed", type=int, default=1)
    parser.add_argument("--t-max", type=float, default=2.0)
    args = parser.parse_args()
    start = time.perf_counter()
    glass = make_glass(4096, seed=args.seed, n_ngb=args.n_ngb, threads=args.threads)
    print(f"glass: sigma_rho = {glass.sigma_rho:.2e}, {glass.wall_time_s:.1f} s", flush=True)
    config = {
        "sph": {"n_ngb": args.n_ngb},
        "thermostat": {"kind": "scaling", "T0": 0.8},  # ST
        "quench": {"T0": 0.8},  # every particle's T set to 0.8 at t = 0
        "time": {"dt_max": 5.0e-3, "t_max": args.t_max},
        "threads": args.threads,
    }
    sim = spinodal.Simulation(config, glass.ic)
    d: dict = {}
    for t in np.arange(0.1, args.t_max + 1e-9, 0.1):
        sim.advance(float(t))
        d = sim.diagnostics()
        print(
            f"t = {sim.time:.2f}  step {sim.step}  mu_l = {d['mu_l']:.3f}  "
            f"rho_l = {d['rho_l']:.3f}  rho_v = {d['rho_v']:.3f}  xi_l = {d['xi_l']:.4f}  "
            f"T_mean = {d['T_mean']:.4f}  wall {time.perf_counter() - start:.0f} s",
            flush=True,
        )
    ok = d["mu_l"] > 0.2 and d["N_l"] > 0 and d["N_v"] > 0
    print("separated" if ok else "NOT separated", flush=True)
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
