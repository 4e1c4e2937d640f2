"""How many of the candidate pairs the pair-symmetric loops visit interact, from a run's
particle snapshots (Fig. 1's snapshots of the default study).

    python engine/bench/pair_fraction.py RUN_NC [CELL_PARTICLES]

For every snapshot: the interacting pairs per particle (r < max(h_i, h_j), each pair
counted for both of its particles) and the pair evaluations per particle of loops that
pair each particle with every buffered particle of its cell's buffer. The buffer is
modelled on the engine's (cell_grid.hpp, density.cpp, forces.cpp): the particles within
max(cell's largest h, their own h) of the cell's box, on a uniform grid of cells of about
CELL_PARTICLES (default 20, Params.cell_particles) particles. The engine's half shells
and ownership by the wider cell are approximated by halving the full shell's count.
"""

from __future__ import annotations

import sys

import numpy as np
import xarray as xr
from scipy.spatial import cKDTree


def interacting_pairs_per_particle(pos: np.ndarray, h: np.ndarray) -> float:
    tree = cKDTree(pos, boxsize=1.0)
    pairs = tree.query_pairs(float(h.max()), output_type="ndarray")
    d = pos[pairs[:, 0]] - pos[pairs[:, 1]]
    d -= np.round(d)
    r = np.sqrt((d**2).sum(axis=1))
    return 2.0 * float(np.sum(r < np.maximum(h[pairs[:, 0]], h[pairs[:, 1]]))) / len(h)


def evaluations_per_particle(pos: np.ndarray, h: np.ndarray, cell_particles: float) -> float:
    n = len(h)
    nc = max(1, int(np.floor(1.0 / np.cbrt(cell_particles / n))))
    a = 1.0 / nc
    ijk = np.minimum((pos / a).astype(int), nc - 1)
    cell = (ijk[:, 0] * nc + ijk[:, 1]) * nc + ijk[:, 2]
    hmax = np.zeros(nc**3)
    np.maximum.at(hmax, cell, h)
    counts = np.bincount(cell, minlength=nc**3)
    total = 0.0
    for c in np.nonzero(counts)[0]:
        centre = (np.array([c // (nc * nc), (c // nc) % nc, c % nc]) + 0.5) * a
        d = pos - centre
        d -= np.round(d)
        gap2 = (np.maximum(np.abs(d) - 0.5 * a, 0.0) ** 2).sum(axis=1)
        buffered = np.sum(gap2 < np.maximum(hmax[c], h) ** 2)
        total += counts[c] * buffered / 2.0  # each pair once (half shells)
    return 2.0 * total / n


def main(argv: list[str]) -> int:
    if len(argv) < 2:
        print(__doc__, file=sys.stderr)
        return 2
    cell_particles = float(argv[2]) if len(argv) > 2 else 20.0
    ds = xr.open_dataset(argv[1])
    box = np.asarray(ds.attrs["box_size"], dtype=float)
    if not np.allclose(box, box[0]):
        raise SystemExit("pair_fraction.py: a cubic box is assumed")
    for s, t in enumerate(ds.snapshot.values):
        pos = (np.asarray(ds.pos.values[s]) / box[0]) % 1.0  # in units of the box
        h = np.asarray(ds.h.values[s]) / box[0]
        pairs = interacting_pairs_per_particle(pos, h)
        evaluations = evaluations_per_particle(pos, h, cell_particles)
        print(
            f"t = {t:.1f}: {pairs:.1f} interacting pairs per particle, {evaluations:.0f} "
            f"evaluations ({pairs / evaluations:.0%} interact)",
            flush=True,
        )
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
