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

The measured halo volumes (`measured_table`): ghost rows sent per rank and step, counted
by ``spinodal bench --ranks R`` (``halo_particles_sent_per_rank_mean``), give delta by a
least-squares fit over R of the same shell (a surface term (N/R)^(2/3) with its edges and
corners, which the halo outgrows once it is as thick as a domain). The time per rank and
step adds a latency per message to the terms above:

    T_R = W1 n (1 + X g) + C n g + lambda M k_R,   S_R = W1 N / T_R

with k_R the neighbour ranks of the halo's graph (counted up to the largest measured R,
beyond it the domains within the graph's reach 1.5 x 1.05 x h of a domain), M the
messages per neighbour and step (a count and a row message per neighbourhood exchange:
cell h, ghosts, density values, three RKL2 stages) and lambda an assumed latency per
message (LATENCY_US, not measured here: one host has no network).
"""

from __future__ import annotations

import json
import math
from pathlib import Path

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


def report(n_ngb: int = 250, volumes_from: list[Path] | None = None) -> str:
    """The tables as Markdown."""
    return "\n".join(
        [
            measured_table(n_ngb, volumes_from=volumes_from),
            "\nThe constant-thickness model (DELTA_OVER_H, no latency)\n",
            f"Strong scaling, N_ngb = {n_ngb}: ghosts per particle g, speed-up S (efficiency)\n",
            strong_table(n_ngb),
            f"\nWeak scaling, 1e5 particles per rank, N_ngb = {n_ngb}\n",
            weak_table(n_ngb=n_ngb),
            "\nThe paper's 40 runs (N = 1e5, t = 50, 12 core-hours each) on one 48-core node\n",
            node_table(),
        ]
    )


#: Counted by ``spinodal bench --n 100000 --ngb 250 --lattice --ranks R --threads 1
#: --steps 2`` (N = 97336): R -> (ghost rows sent per rank and step, halo bytes sent per
#: rank and step, neighbour ranks), means over the ranks.
MEASURED_N = 97336
MEASURED_VOLUMES: dict[int, tuple[float, float, float]] = {
    2: (16928.0, 2462208.0, 1.0),
    3: (27000.8, 3922888.0, 2.0),
    4: (19320.5, 2812872.0, 3.0),
    8: (16582.5, 2416936.0, 7.0),
    16: (12101.3, 1763970.0, 11.0),
}
LATENCY_US = 2.0  # assumed latency of one message between nodes (not measured)
MESSAGES_PER_NEIGHBOUR = 12  # 6 neighbourhood exchanges per step x (counts, rows)
GRAPH_REACH_OVER_H = 1.5 * 1.05  # the graph's slack times the halo margin


def read_volumes(paths: list[Path]) -> tuple[int, dict[int, tuple[float, float, float]]]:
    """(N, volumes) from the JSON lines ``spinodal bench --ranks R`` printed."""
    n, volumes = 0, {}
    for path in paths:
        for line in path.read_text().splitlines():
            if not line.startswith("{"):
                continue
            rec = json.loads(line)
            n = int(rec["N"])
            volumes[int(rec["ranks"])] = (
                float(rec["halo_particles_sent_per_rank_mean"]),
                float(rec["halo_bytes_sent_per_rank_mean"]),
                float(rec["halo_neighbours_mean"]),
            )
    return n, volumes


def shell_ghosts(delta: float, ranks: int) -> float:
    """Ghosts per particle of a shell of thickness delta (units of L) around the domains."""
    grown = 1.0
    for a in domain_sides(ranks):
        grown *= (a + 2.0 * delta) / a if a < 1.0 else 1.0
    return grown - 1.0


def fit_delta(n: int, volumes: dict[int, tuple[float, float, float]]) -> float:
    """delta (units of L) fitting the measured ghosts per particle, least squares in log g."""
    g_measured = {r: v[0] * r / n for r, v in volumes.items() if r > 1 and v[0] > 0}

    def cost(delta: float) -> float:
        return sum((math.log(shell_ghosts(delta, r) / g)) ** 2 for r, g in g_measured.items())

    lo, hi = 1e-6, 1.0
    for _ in range(200):  # golden section on a one-minimum cost
        m1, m2 = lo + 0.382 * (hi - lo), lo + 0.618 * (hi - lo)
        lo, hi = (lo, m2) if cost(m1) < cost(m2) else (m1, hi)
    return 0.5 * (lo + hi)


def neighbour_ranks(
    ranks: int, reach: float, volumes: dict[int, tuple[float, float, float]]
) -> float:
    """k_R: counted where measured, else the domains within `reach` of a domain."""
    if ranks in volumes:
        return volumes[ranks][2]
    per_axis = 1
    for a in domain_sides(ranks):
        domains = round(1.0 / a)
        per_axis *= min(domains, 1 + 2 * math.ceil(reach / a))
    return float(min(ranks - 1, per_axis - 1))


def measured_speed_up(
    n: float, n_ngb: int, ranks: int, delta: float, volumes: dict[int, tuple[float, float, float]]
) -> tuple[float, float, float]:
    """(g, k_R, S_R) of the model with the fitted halo and the latency term."""
    if ranks == 1:
        return 0.0, 0.0, 1.0
    g = shell_ghosts(delta, ranks)
    k = neighbour_ranks(ranks, GRAPH_REACH_OVER_H * mean_h(n, n_ngb), volumes)
    per_rank = n / ranks
    t = W1_US * per_rank * (1.0 + EXTRA_PER_GHOST * g) + COMM_US_PER_GHOST * per_rank * g
    t += LATENCY_US * MESSAGES_PER_NEIGHBOUR * k
    return g, k, W1_US * n / t


def measured_table(n_ngb: int = 250, n: float = 1e5, volumes_from: list[Path] | None = None) -> str:
    """The volumes counted, the fit, and the speed-up up to 256 ranks with where it stops."""
    n_measured, volumes = (
        read_volumes(volumes_from) if volumes_from else (MEASURED_N, MEASURED_VOLUMES)
    )
    delta = fit_delta(n_measured, volumes)
    rows = [
        f"Counted halo volumes at N = {n_measured} (per rank and step, mean over ranks)\n",
        "| R | ghosts sent | kB sent | neighbours | g measured | g fitted |",
        "|---|---|---|---|---|---|",
    ]
    for r in sorted(volumes):
        sent, sent_bytes, k = volumes[r]
        rows.append(
            f"| {r} | {sent:.0f} | {sent_bytes / 1e3:.0f} | {k:.1f} | "
            f"{sent * r / n_measured:.3f} | {shell_ghosts(delta, r):.3f} |"
        )
    h = mean_h(n_measured, n_ngb)
    rows.append(f"\nFitted halo thickness delta = {delta / h:.3f} h (mean h = {h:.4f} L)\n")
    rows.append(f"N = {n:.0e}, latency {LATENCY_US} us x {MESSAGES_PER_NEIGHBOUR} messages")
    rows += ["", "| R | g | neighbours | S_R | efficiency |", "|---|---|---|---|---|"]
    scale = mean_h(n, n_ngb) / h  # delta in units of h carried to N
    for r in [1, 2, 4, 8, 16, 32, 64, 128, 256]:
        g, k, s_r = measured_speed_up(n, n_ngb, r, delta * scale, volumes)
        rows.append(f"| {r} | {g:.2f} | {k:.0f} | {s_r:.1f} | {100 * s_r / r:.0f} % |")
    # Where it stops gaining: the largest S_R over R = 2^k, beyond the table if need be.
    grid = [2**k for k in range(17)]
    gains = [measured_speed_up(n, n_ngb, r, delta * scale, volumes)[2] for r in grid]
    best = max(range(len(grid)), key=lambda i: gains[i])
    rows.append(f"\nLargest speed-up over R = 2^k: {gains[best]:.1f} at R = {grid[best]}")
    doubling = next((grid[i] for i in range(1, len(grid)) if gains[i] < 1.1 * gains[i - 1]), None)
    if doubling is not None:
        rows.append(f"Doubling the ranks first gains less than 10 % at R = {doubling}")
    return "\n".join(rows)
