"""Initial conditions: particles in a periodic box (the content of an IC file)."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

__all__ = ["InitialConditions"]


@dataclass(eq=False)
class InitialConditions:
    """Particles in a periodic box: the content of an initial-condition file.

    Arrays are float64: ``pos`` and ``vel`` of shape (N, 3), ``mass`` and ``u``
    (specific internal energy) of shape (N,), ``box`` = (Lx, Ly, Lz). ``attrs`` holds
    the file's other global attributes (not ``box_size``, ``Conventions`` and
    ``units_convention``, which the writer sets itself). ``wrapped`` counts the
    particles that were outside the box in the file and were wrapped into it on reading.
    """

    pos: np.ndarray
    vel: np.ndarray
    mass: np.ndarray
    u: np.ndarray
    box: np.ndarray
    attrs: dict[str, Any] = field(default_factory=dict)
    wrapped: int = 0

    @property
    def n(self) -> int:
        """Number of particles."""
        return int(self.mass.shape[0])

    @property
    def mean_density(self) -> float:
        """Total mass over box volume."""
        return float(self.mass.sum() / np.prod(self.box))
