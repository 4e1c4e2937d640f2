"""``spinodal bench model``: the scaling model of one run across MPI ranks.

Per step, a rank with n = N / R particles and g ghosts per particle spends

    compute      W1 n (1 + X g)     every pair with a ghost is also computed by its owner
    halo         C  n g             selection, packing, exchange and waiting, per ghost

so the speed-up over one rank is S_R = R / (1 + (X + C / W1) g). The constants are the
measurements of benchmarks/records/mpi.jsonl (N = 97336 on a jittered lattice,
N_ngb = 250, 2 ranks on one 2-core host, shared memory): W1 the serial cost per
particle-step, X the extra work per ghost (0.32 at 2, 3 and 4 ranks), C the
communication time per ghost and step on rank 0 (0.33 us per particle-step at 0.35
ghosts per particle). A network between nodes adds latency that these do not hold.

Ghosts: a layer of thickness delta = 1.02 h around each domain (fit at 2 ranks, checked
at 4). Domains are taken as the boxes Morton order makes for R a power of two (slabs,
columns, then cubes), and as cubes of volume L^3 / R otherwise: a lower bound on g for
the irregular domains of an equal-count cut of the curve.
"""

from __future__ import annotations

import math

W1_US = 5.4  # serial us per particle-step (5.26 s / (10 steps x 97336))
EXTRA_PER_GHOST = 0.32  # extra compute per ghost, in units of one particle's work
COMM_US_PER_GHOST = 0.33 / 0.35  # us per ghost and step (0.33 us per particle-step / g)
DELTA_OVER_H = 1.02  # halo thickness in units of the mean h


def mean_h(n: float, n_ngb: int) -> float:
    """Mean smoothing length in units of L at mean density: (4 pi/3) h^3 N = N_ngb."""
    return (3.0 * n_ngb / (4.0 * math.pi * n)) ** (1.0 / 3.0)


def domain_sides(ranks: int) -> tuple[float, float, float]:
    """Sides (units of L) of the domains: Morton halves for powers of two, else cubes."""
    if ranks & (ranks - 1) == 0:
        sides = [1.0, 1.0, 1.0]
        for k in range(int(math.log2(ranks))):
            sides[k % 3] /= 2.0
        return (sides[0], sides[1], sides[2])
    a = ranks ** (-1.0 / 3.0)
    return (a, a, a)


def ghosts_per_particle(n: float, n_ngb: int, ranks: int) -> float:
    """g = prod(a'_d) / prod(a_d) - 1, a'_d = a_d + 2 delta (a side spanning L has none)."""
    if ranks == 1:
        return 0.0
    delta = DELTA_OVER_H * mean_h(n, n_ngb)
    grown = 1.0
    for a in domain_sides(ranks):
        grown *= (a + 2.0 * delta) / a if a < 1.0 else 1.0
    return grown - 1.0


def speed_up(n: float, n_ngb: int, ranks: int) -> tuple[float, float]:
    """(g, S_R) of the model above."""
    g = ghosts_per_particle(n, n_ngb, ranks)
    return g, ranks / (1.0 + (EXTRA_PER_GHOST + COMM_US_PER_GHOST / W1_US) * g)


def strong_table(n_ngb: int = 250) -> str:
    ranks = [2, 4, 8, 48, 64, 256]
    rows = ["| N | " + " | ".join(f"R = {r}" for r in ranks) + " |"]
    rows.append("|---|" + "---|" * len(ranks))
    for n in (1e5, 1e6):
        cells = []
        for r in ranks:
            g, s = speed_up(n, n_ngb, r)
            cells.append(f"g {g:.2f}, S {s:.1f} ({100 * s / r:.0f} %)")
        rows.append(f"| {n:.0e} | " + " | ".join(cells) + " |")
    return "\n".join(rows)


def weak_table(per_rank: float = 1e5, n_ngb: int = 250) -> str:
    """Constant particles per rank: cube domains of per_rank particles (R = 8^k)."""
    rows = ["| R | N | g | efficiency S_R / R |", "|---|---|---|---|"]
    for r in (8, 64, 512):
        g, s = speed_up(per_rank * r, n_ngb, r)
        rows.append(f"| {r} | {per_rank * r:.1e} | {g:.2f} | {100 * s / r:.0f} % |")
    return "\n".join(rows)


def node_table(core_hours_per_run: float = 12.0, runs: int = 40, cores: int = 48) -> str:
    """The paper's 40 runs on one node: R ranks per run, cores // R runs at a time."""
    rows = ["| ranks per run | runs at a time | batches | wall per run (h) | all runs (h) |"]
    rows.append("|---|---|---|---|---|")
    for r in (1, 2, 4, 8, 16, 48):
        at_once = cores // r
        batches = math.ceil(runs / at_once)
        per_run = core_hours_per_run / speed_up(1e5, 250, r)[1]
        rows.append(f"| {r} | {at_once} | {batches} | {per_run:.1f} | {batches * per_run:.0f} |")
    return "\n".join(rows)


def report(n_ngb: int = 250) -> str:
    """The three tables as Markdown."""
    return "\n".join(
        [
            f"Strong scaling, N_ngb = {n_ngb}: ghosts per particle g, speed-up S (efficiency)\n",
            strong_table(n_ngb),
            f"\nWeak scaling, 1e5 particles per rank, N_ngb = {n_ngb}\n",
            weak_table(n_ngb=n_ngb),
            "\nThe paper's 40 runs (N = 1e5, t = 50, 12 core-hours each) on one 48-core node\n",
            node_table(),
        ]
    )
