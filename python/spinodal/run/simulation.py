"""A simulation in Python: one run configuration from initial conditions, step by step.

:class:`Simulation` builds the compiled engine exactly as ``spinodal run`` does (the
same checks, initial noise and quench; :class:`spinodal.run.driver.Run` is built on it)
and lets a notebook or script advance it and read its arrays::

    import spinodal

    sim = spinodal.Simulation("config/config.yaml", "results/glasses/glass.nc")
    sim.advance(0.5)
    rho = sim.array("rho")        # a copy, in the order of the initial conditions
    d = sim.diagnostics()          # xi_l, xi_v, mu_l, rho_l, ... at sim.time

Files are written only by :func:`spinodal.run` (the run file, checkpoints).
"""

from __future__ import annotations

import os
from collections.abc import Mapping
from typing import Any

import numpy as np

from spinodal.config.model import RunConfig, check_against_initial_conditions, load_config
from spinodal.engine.params import Simulation as EngineSimulation
from spinodal.engine.params import make_params, make_simulation, max_threads
from spinodal.engine.state import by_id
from spinodal.ic.checks import check_for_run
from spinodal.ic.conditions import InitialConditions
from spinodal.ic.files import read_initial_conditions
from spinodal.ic.noise import apply_noise
from spinodal.run.record import engine_diagnostics, histogram_edges, liquid_threshold

__all__ = ["ConfigSource", "ICSource", "Simulation", "resolve_config"]

ConfigSource = RunConfig | str | os.PathLike[str] | Mapping[str, Any]
ICSource = InitialConditions | str | os.PathLike[str]


def resolve_config(config: ConfigSource, threads: int | None = None) -> RunConfig:
    """A validated configuration from a RunConfig, a YAML path or a mapping; ``threads``
    overrides the configuration's."""
    cfg = config if isinstance(config, RunConfig) else load_config(config)
    if threads is not None:
        cfg = load_config({**cfg.model_dump(), "threads": threads})
    return cfg


class Simulation:
    """One run configuration on the engine, from initial conditions, at time ``time``.

    ``config`` is a :class:`~spinodal.config.model.RunConfig`, a YAML path or a mapping;
    ``ic`` an :class:`~spinodal.ic.conditions.InitialConditions` or an IC file. Everything
    is checked before the engine is built (a :class:`ValueError` naming the problem).
    ``distributed`` spans the MPI ranks of the job (every rank builds it; docs/mpi.md).

    Attributes: ``config``, ``initial_conditions`` (what the run starts from, before the
    initial noise), ``noise`` (what the noise did, or None), ``notes`` (what the checks
    said: particles wrapped into the box, a u unused because of the quench) and
    ``engine``, the compiled engine's simulation (:data:`spinodal.engine.params.Simulation`).
    """

    def __init__(
        self,
        config: ConfigSource,
        ic: ICSource,
        *,
        threads: int | None = None,
        distributed: bool = False,
    ) -> None:
        self.config = resolve_config(config, threads)
        self.notes: list[str] = []
        self._check_threads()
        self.initial_conditions = self._checked(ic)
        # The initial noise (spinodal.ic.noise) is part of the initial state.
        start, self.noise = apply_noise(self.initial_conditions, self.config)
        self.engine: EngineSimulation = make_simulation(
            start, make_params(self.config), distributed=distributed
        )
        if self.config.quench is not None:
            self.engine.set_temperature(self.config.quench.T0)

    def _check_threads(self) -> None:
        """A note where the pair passes cannot use every thread (engine sum slots)."""
        threads = self.config.threads or max_threads()
        if threads > self.config.sum_slots:
            self.notes.append(
                f"threads: {threads} threads but sum_slots {self.config.sum_slots}: the pair "
                f"passes use {self.config.sum_slots} of them; set sum_slots >= {threads} to use "
                "all (the bits then hold for any thread count at that value)"
            )

    def _checked(self, source: ICSource) -> InitialConditions:
        """The checks that need the configuration (spinodal.ic.checks)."""
        ic = source if isinstance(source, InitialConditions) else read_initial_conditions(source)
        name = "initial conditions" if isinstance(source, InitialConditions) else str(source)
        check_against_initial_conditions(self.config, ic.mean_density)
        if ic.wrapped:
            self.notes.append(f"{name}: {ic.wrapped} particle(s) outside the box, wrapped into it")
        start = check_for_run(ic, self.config, name)
        if start is not ic:
            T0 = self.config.quench.T0 if self.config.quench is not None else float("nan")
            self.notes.append(
                f"{name}: u gives T <= 0 at some particles; unused, since the quench "
                f"sets T = {T0:g} at t = 0"
            )
        return start

    @property
    def time(self) -> float:
        """The simulation time."""
        return float(self.engine.time)

    @property
    def step(self) -> int:
        """The number of time steps taken."""
        return int(self.engine.step)

    @property
    def n(self) -> int:
        """The number of particles (across every rank)."""
        return int(self.engine.n_global)

    def advance(self, t: float) -> int:
        """Advance to time ``t`` exactly; returns the steps taken (Ctrl-C stops it)."""
        if t < self.time:
            raise ValueError(f"t = {t:g} is before the simulation time {self.time:g}")
        return int(self.engine.advance_to(float(t)))

    def array(self, name: str) -> np.ndarray:
        """A copy of particle array ``name`` (``pos``, ``vel``, ``rho``, ``u``, ``T``, ``h``,
        ``mass``, ...) in the order of the initial conditions."""
        if not hasattr(self.engine, name):
            raise ValueError(f"no particle array {name!r}")
        values = by_id(self.engine, name)
        if values is None:  # an MPI rank other than 0
            raise ValueError(f"{name}: gathered to rank 0 only")
        return values

    def diagnostics(self) -> dict[str, Any]:
        """The in-situ diagnostics at the current time, to the bit as a run records them
        (xi_l, xi_v, mu_l, rho_l, ..., the density histogram; docs/config.md, output)."""
        d = engine_diagnostics(
            self.engine, liquid_threshold(self.config), histogram_edges(self.config)
        )
        if d is None:  # an MPI rank other than 0
            raise ValueError("diagnostics: gathered to rank 0 only")
        return d

    def __repr__(self) -> str:
        return f"Simulation(N = {self.n}, t = {self.time:g}, step {self.step})"
