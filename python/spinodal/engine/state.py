"""The engine's particle arrays and state: copies in particle-id order, save and restore.

The engine's particle arrays are zero-copy views in its internal (cell) order;
:func:`by_id` returns copies in the order of the initial conditions. :func:`save_state`
and :func:`load_state` hold everything needed to continue a run to the bit (checkpoints).
"""

from __future__ import annotations

import numpy as np

from spinodal import _engine

__all__ = ["STATE_ARRAYS", "by_id", "load_state", "save_state"]


def by_id(sim: _engine.Simulation, name: str) -> np.ndarray | None:
    """A copy of particle array ``name`` in the order of the initial conditions; across
    ranks gathered to rank 0 (None on the others; every rank must call it)."""
    if sim.distributed:
        return sim.gather(name)
    values = np.asarray(getattr(sim, name))
    out = np.empty_like(values)
    out[np.asarray(sim.ids)] = values
    return out


# Arrays that make up the engine's state, enough to continue a run to the bit: the fields
# the engine declares saved (engine/include/spinodal/particle_fields.hpp).
STATE_ARRAYS = tuple(f["name"] for f in _engine.particle_fields() if f["saved"])


def save_state(sim: _engine.Simulation) -> dict[str, np.ndarray | float | int]:
    """Every array of the engine's state (internal order), and its clock. Across ranks the
    arrays are gathered to rank 0 in id order (None on the other ranks)."""
    if sim.distributed:
        state: dict[str, np.ndarray | float | int] = {
            name: sim.gather(name) for name in STATE_ARRAYS
        }
        state["ids"] = np.arange(sim.n_global, dtype=np.int64)
    else:
        state = {name: np.array(getattr(sim, name)) for name in STATE_ARRAYS}
        state["ids"] = np.array(sim.ids)
    state["time"] = sim.time
    state["step"] = sim.step
    state["dt_next"] = sim.dt
    state["dt_prev"] = sim.dt_prev
    state["bath_energy"] = sim.bath_energy
    return state


def load_state(sim: _engine.Simulation, state: dict[str, np.ndarray]) -> None:
    """Write a saved state into ``sim`` (same particle count and parameters). A state
    saved on any number of ranks resumes on any other (the arrays are matched by id)."""
    if sim.distributed:
        ids = np.asarray(state["ids"])
        for name in STATE_ARRAYS:
            if name == "mass":  # fixed, and already the particles' own
                continue
            values = np.asarray(state[name])
            in_id_order = np.empty_like(values)
            in_id_order[ids] = values
            sim.set_by_id(name, in_id_order)
    else:
        for name in (*STATE_ARRAYS, "ids"):
            view = getattr(sim, name)
            view[...] = state[name]
    sim.restore(
        float(state["time"]),
        int(state["step"]),
        float(state["dt_next"]),
        float(state["bath_energy"]),
        float(state["dt_prev"]),
    )
