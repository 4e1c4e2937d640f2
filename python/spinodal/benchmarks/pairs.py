"""``spinodal bench pairs``: how many of the candidate pairs the pair loops visit interact.

For a run's particle snapshots (``--run``) or a bench state: the interacting pairs per
particle (r < max(h_i, h_j), each pair counted for both of its particles) and the pair
evaluations per particle of loops that pair each particle with every particle of its
cell's buffer. The buffer is modelled on the engine's (cell_grid.hpp, density.cpp,
forces.cpp): the particles within max(cell's largest h, their own h) of the cell's box,
on a uniform grid of cells of about ``--cell-particles`` particles. The engine's half
shells and ownership by the wider cell are approximated by halving the full shell's
count. The share that interacts is what selecting the pairs before the physics
(pair_select.hpp) saves the branch-free loops, which cost as much on a candidate out of
range as on a pair.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from spinodal import _engine
from spinodal.benchmarks.cases import Case, Result
from spinodal.benchmarks.states import STATES, bench_initial_conditions, bench_params
from spinodal.engine.state import by_id


def interacting_pairs_per_particle(pos: np.ndarray, h: np.ndarray) -> float:
    """Pairs with r < max(h_i, h_j) per particle (positions in units of a unit box)."""
    from scipy.spatial import cKDTree  # when needed: the command line imports this module

    tree = cKDTree(pos, boxsize=1.0)
    pairs = tree.query_pairs(float(h.max()), output_type="ndarray")
    d = pos[pairs[:, 0]] - pos[pairs[:, 1]]
    d -= np.round(d)
    r = np.sqrt((d**2).sum(axis=1))
    return 2.0 * float(np.sum(r < np.maximum(h[pairs[:, 0]], h[pairs[:, 1]]))) / len(h)


def evaluations_per_particle(pos: np.ndarray, h: np.ndarray, cell_particles: float) -> float:
    """Pair evaluations per particle of loops over the cells' buffers (see above)."""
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


def count(t: float, pos: np.ndarray, h: np.ndarray, cell_particles: float) -> dict[str, float]:
    pairs = interacting_pairs_per_particle(pos, h)
    evaluations = evaluations_per_particle(pos, h, cell_particles)
    return {
        "t": round(float(t), 6),
        "interacting_pairs_per_particle": round(pairs, 2),
        "evaluations_per_particle": round(evaluations, 1),
        "share_interacting": round(pairs / evaluations, 4),
    }


def run_snapshots(path: Path, cell_particles: float) -> list[dict[str, float]]:
    """The counts of every particle snapshot of the run file ``path``."""
    import xarray as xr

    with xr.open_dataset(path) as ds:
        box = np.asarray(ds.attrs["box_size"], dtype=float)
        if not np.allclose(box, box[0]):
            raise ValueError(f"run: {path} has a box of unequal sides; a cubic box is assumed")
        return [
            count(
                t,
                (np.asarray(ds.pos.values[s]) / box[0]) % 1.0,
                np.asarray(ds.h.values[s]) / box[0],
                cell_particles,
            )
            for s, t in enumerate(ds.snapshot.values)
        ]


def state_snapshot(args: argparse.Namespace) -> list[dict[str, float]]:
    """The counts of a bench state, its h from the engine's density pass."""
    ic = bench_initial_conditions(args.n, args.ngb, args.seed, 1, False, 1, args.state)
    box = np.asarray(ic.box, dtype=float)
    if not np.allclose(box, box[0]):
        raise ValueError("state: a cubic box is assumed")
    sim = _engine.Simulation(ic.pos, ic.vel, ic.mass, ic.u, ic.box, bench_params(args.ngb, 1))
    return [
        count(
            0.0, (by_id(sim, "pos") / box[0]) % 1.0, by_id(sim, "h") / box[0], args.cell_particles
        )
    ]


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--run", type=Path, default=None, help="a run file with snapshots")
    parser.add_argument("--n", type=int, default=8192, help="bench state: particles (8192)")
    parser.add_argument("--ngb", type=int, default=64, help="bench state: neighbour number (64)")
    parser.add_argument("--seed", type=int, default=1, help="bench state: glass seed (1)")
    parser.add_argument("--state", default="demixed", choices=list(STATES), help="bench state")
    parser.add_argument(
        "--cell-particles", type=float, default=20.0, help="particles per cell (default 20)"
    )


def run(args: argparse.Namespace) -> Result:
    if not args.cell_particles > 0:
        raise ValueError(f"cell_particles: must be > 0 (got {args.cell_particles})")
    if args.run is not None:
        if not args.run.is_file():
            raise ValueError(f"run: {args.run} is not a file")
        source, snapshots = str(args.run), run_snapshots(args.run, args.cell_particles)
    else:
        source = f"{args.state} N={args.n} N_ngb={args.ngb} seed={args.seed}"
        snapshots = state_snapshot(args)
    return {"source": source, "cell_particles": args.cell_particles, "snapshots": snapshots}


CASE = Case(
    name="pairs",
    help="interacting pairs against the pair evaluations of the cells' buffers",
    add_arguments=add_arguments,
    run=run,
    params=("source", "cell_particles"),
    columns=("snapshots",),
)
