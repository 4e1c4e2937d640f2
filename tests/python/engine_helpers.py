"""Helpers of the engine's physics tests: parameters, lattices, arrays in id order."""

from __future__ import annotations

import numpy as np
import sph_reference as ref

from spinodal import _engine as E

THREADS = 2


def make_params(**kw: object) -> E.Params:
    """Engine parameters: the paper's defaults, 2 threads, overridden by ``kw``."""
    p = E.Params()
    p.threads = THREADS
    for key, value in kw.items():
        if not hasattr(p, key):
            raise AttributeError(key)
        setattr(p, key, value)
    return p


def by_id(sim: E.Simulation, view: np.ndarray) -> np.ndarray:
    """A copy of an engine view in initial-condition order."""
    out = np.empty_like(view)
    out[np.asarray(sim.ids)] = view
    return out


def jittered_lattice(n: int, box_length: float, jitter: float, seed: int) -> np.ndarray:
    """A cubic lattice of n^3 points with uniform random displacements of +-jitter spacings."""
    rng = np.random.default_rng(seed)
    d = box_length / n
    pos = ref.lattice((n, n, n), d) + rng.uniform(-jitter, jitter, (n**3, 3)) * d
    return np.mod(pos, box_length)


def total_energy(sim: E.Simulation) -> float:
    return sim.kinetic_energy() + sim.internal_energy()
