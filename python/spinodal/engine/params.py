"""The bridge between configuration and the compiled engine.

:func:`make_params` turns a :class:`~spinodal.config.RunConfig` into engine parameters;
:func:`make_simulation` builds a :class:`spinodal._engine.Simulation` from initial
conditions. The engine's particle arrays are zero-copy views in its internal (cell)
order; :func:`by_id` returns copies in the order of the initial conditions.
"""

from __future__ import annotations

import numpy as np

from spinodal import _engine
from spinodal.config import RunConfig
from spinodal.io import InitialConditions

NumericalError = _engine.NumericalError
Simulation = _engine.Simulation

_KINDS = {
    "none": _engine.ThermostatKind.none,
    "scaling": _engine.ThermostatKind.scaling,
    "timescale": _engine.ThermostatKind.timescale,
}

_SOUND_SPEEDS = {
    "repulsive": _engine.ViscositySoundSpeed.repulsive,
    "adiabatic": _engine.ViscositySoundSpeed.adiabatic,
    "gadget2": _engine.ViscositySoundSpeed.gadget2,
}


_CONDUCTION_INTEGRATORS = {
    "automatic": _engine.ConductionIntegrator.automatic,
    "rkl2": _engine.ConductionIntegrator.rkl2,
    "explicit": _engine.ConductionIntegrator.in_force_pass,
}


def make_params(config: RunConfig) -> _engine.Params:
    """Engine parameters from a validated run configuration."""
    p = _engine.Params()
    p.a, p.b, p.k_b = config.eos.a, config.eos.b, config.eos.k_b
    p.n_ngb = config.sph.n_ngb
    p.alpha_visc = config.sph.alpha_visc
    p.h_tolerance = config.sph.h_tolerance
    p.viscosity_sound_speed = _SOUND_SPEEDS[config.sph.viscosity_sound_speed]
    p.gadget_gamma = config.sph.gadget_gamma
    p.balsara = config.sph.balsara
    p.kappa0 = config.conduction.kappa0
    p.conduction_integrator = _CONDUCTION_INTEGRATORS[config.conduction.integrator]
    p.conduction_max_stages = config.conduction.max_stages
    p.conduction_rkl2_ratio = config.conduction.rkl2_ratio
    p.thermostat = _KINDS[config.thermostat.kind]
    p.T0 = config.thermostat.T0
    if config.thermostat.kind == "timescale":
        p.tau = config.thermostat.tau
    p.dt_max = config.time.dt_max
    p.courant = config.time.courant
    p.temperature_factor = config.time.temperature_factor
    p.momentum = config.physics.momentum
    p.viscosity = config.physics.viscosity
    p.conduction = config.physics.conduction
    p.threads = config.threads
    return p


def make_simulation(
    ic: InitialConditions, params: _engine.Params, distributed: bool = False
) -> _engine.Simulation:
    """A simulation of the particles of ``ic`` (densities and forces computed); with
    ``distributed``, one run across the MPI ranks (every rank passes all particles)."""
    return _engine.Simulation(ic.pos, ic.vel, ic.mass, ic.u, ic.box, params, distributed)


def by_id(sim: _engine.Simulation, name: str) -> np.ndarray | None:
    """A copy of particle array ``name`` in the order of the initial conditions; across
    ranks gathered to rank 0 (None on the others; every rank must call it)."""
    if sim.distributed:
        return sim.gather(name)
    values = np.asarray(getattr(sim, name))
    out = np.empty_like(values)
    out[np.asarray(sim.ids)] = values
    return out


# Arrays that make up the engine's state, enough to continue a run to the bit.
STATE_ARRAYS = (
    "pos", "vel", "u", "mass", "h", "rho", "f", "P", "T", "c", "acc", "dudt", "vsig", "drho_dt",
    "rho_rate_prev",
)  # fmt: skip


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
