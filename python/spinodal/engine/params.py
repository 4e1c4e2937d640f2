"""The bridge between configuration and the compiled engine.

:func:`make_params` turns a :class:`~spinodal.config.model.RunConfig` into engine parameters;
:func:`make_simulation` builds a :class:`spinodal._engine.Simulation` from initial
conditions. Reading and restoring its arrays is :mod:`spinodal.engine.state`.
"""

from __future__ import annotations

from spinodal import _engine
from spinodal.config.model import RunConfig
from spinodal.ic.conditions import InitialConditions

NumericalError = _engine.NumericalError
Simulation = _engine.Simulation

__all__ = [
    "NumericalError",
    "Simulation",
    "abort_mpi",
    "make_params",
    "make_simulation",
    "max_threads",
]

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
    p.sum_slots = config.sum_slots
    return p


def make_simulation(
    ic: InitialConditions, params: _engine.Params, distributed: bool = False
) -> _engine.Simulation:
    """A simulation of the particles of ``ic`` (densities and forces computed); with
    ``distributed``, one run across the MPI ranks (every rank passes all particles)."""
    return _engine.Simulation(ic.pos, ic.vel, ic.mass, ic.u, ic.box, params, distributed)


def max_threads() -> int:
    """The OpenMP threads a run with ``threads: 0`` uses (every core)."""
    return int(_engine.build_info()["max_threads"])


def abort_mpi(code: int) -> None:
    """End every rank of the MPI job with exit status ``code`` (a failure on one rank)."""
    _engine.abort_mpi(code)
