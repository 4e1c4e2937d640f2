"""Run configuration: the single source of defaults and checks.

A run is described by a YAML file such as::

    thermostat: {kind: timescale, T0: 0.8, tau: 1.0}
    quench: {T0: 0.8}
    time: {t_max: 50.0}

Every key is optional; a missing key takes the default, and the defaults are the values
of Pütz & Nielaba, Phys. Rev. E 94, 022616 (2016). All quantities are in the paper's
reduced units (k_b = 1, box length L = 1). The models below carry every default, allowed
range and description; ``docs/config.md`` is generated from them by
:func:`config_reference_markdown` (``python -m spinodal.config > docs/config.md``).

Types are strict: a string where a number is expected is refused (an int is accepted
for a float, a float is refused for an int, and a bool is accepted only for a switch).
The YAML reader also reads ``5e-4`` as a number (PyYAML alone, following YAML 1.1,
would read it as a string), and refuses duplicate keys.
"""

from __future__ import annotations

import math
import os
import re
from collections.abc import Mapping
from pathlib import Path
from typing import Any, Literal

import yaml
from pydantic import (
    BaseModel,
    ConfigDict,
    Field,
    ValidationError,
    field_validator,
    model_validator,
)
from pydantic_core import PydanticCustomError

from spinodal.config.text import CHECK_ERROR, format_error, reference_markdown

__all__ = [
    "CheckpointConfig",
    "ConductionConfig",
    "ConfigError",
    "EosConfig",
    "NoiseConfig",
    "OutputConfig",
    "PhysicsConfig",
    "QuenchConfig",
    "RunConfig",
    "SphConfig",
    "ThermostatConfig",
    "TimeConfig",
    "check_against_initial_conditions",
    "config_reference_markdown",
    "load_config",
]

_T_MAX = 50.0  # default end time (paper)


class ConfigError(ValueError):
    """A run configuration was refused.

    The message lists every problem, one per line, each starting with the dotted key
    (e.g. ``thermostat.tau: must be > 0 for kind 'timescale' (got -1.0)``). The same
    lines are in :attr:`problems`.
    """

    def __init__(self, problems: str | list[str], source: str | None = None) -> None:
        self.problems = [problems] if isinstance(problems, str) else list(problems)
        where = f" in {source}" if source else ""
        header = f"invalid run configuration{where}:"
        super().__init__("\n".join([header, *(f"  {p}" for p in self.problems)]))


def _number(default: Any = ..., description: str = "", **constraints: Any) -> Any:
    """A finite float field with constraints (gt, ge, lt, le) and a description."""
    return Field(default, allow_inf_nan=False, description=description, **constraints)


def _custom(key: str, text: str) -> PydanticCustomError:
    """An error for a check that pydantic constraints cannot express."""
    return PydanticCustomError(CHECK_ERROR, "{text}", {"key": key, "text": text})


class _Section(BaseModel):
    """Common settings: unknown keys and loose types refused, values read-only."""

    model_config = ConfigDict(extra="forbid", strict=True, frozen=True)


class EosConfig(_Section):
    """Van der Waals equation of state, eqs. (12) and (13)."""

    a: float = _number(2.0, "attraction parameter a in P = ρk_bT/(1 − bρ) − aρ²", ge=0)
    b: float = _number(0.5, "excluded volume per unit mass b; densities must stay below 1/b", ge=0)
    k_b: float = _number(1.0, "Boltzmann constant per unit mass k_b (c_v = k_b)", gt=0)


class SphConfig(_Section):
    """Smoothed particle hydrodynamics."""

    n_ngb: int = Field(
        250,
        ge=21,
        description=(
            "neighbour number N_ngb fixing h by (4π/3) h³ ρ = N_ngb m; at least 21, since "
            "a particle's own Wendland C4 kernel holds 20.6 of its masses"
        ),
    )
    h_tolerance: float = Field(
        1.0e-4,
        gt=0,
        lt=0.1,
        description=(
            "relative tolerance of the h solve: |(4π/3) h³ ρ − N_ngb m| <= this × N_ngb m. "
            "Gadget-2 accepts a deviation of MaxNumNgbDeviation neighbours (a parameter "
            "the paper does not state); 1/N_ngb is a deviation of one neighbour"
        ),
    )
    alpha_visc: float = _number(
        1.0, "artificial viscosity strength α (Gadget-2 form, eq. 11)", ge=0
    )
    viscosity_sound_speed: Literal["repulsive", "adiabatic", "gadget2"] = Field(
        "gadget2",
        description=(
            "sound speed c_i in the viscosity's v_sig = c_i + c_j − 3w (eq. 11): "
            "'repulsive': √(2k_bT)/(1 − bρ), the repulsive part of eq. 12; "
            "'adiabatic': √max(c_s², 0); 'gadget2': Gadget-2's √(γP/ρ) with γ = "
            "sph.gadget_gamma, 0 where P ≤ 0. The Courant condition always uses "
            "'repulsive'"
        ),
    )
    gadget_gamma: float = _number(
        5.0 / 3.0, "Gadget-2's adiabatic index γ in its sound speed √(γP/ρ)", gt=0
    )
    balsara: bool = Field(
        True,
        description=(
            "Gadget-2's Balsara switch: the viscosity scaled by (f_i + f_j)/2, "
            "f = |∇·v| / (|∇·v| + |∇×v| + 10⁻⁴ c/h)"
        ),
    )


class ConductionConfig(_Section):
    """Heat conduction, eqs. (9) and (10)."""

    kappa0: float = _number(
        0.05,
        "conduction coefficient κ0 in κ_i = κ0 ρ_i; 0 switches conduction off",
        ge=0,
    )
    integrator: Literal["automatic", "rkl2", "explicit"] = Field(
        "automatic",
        description=(
            "'rkl2': conduction integrated every step by Runge-Kutta-Legendre super-steps "
            "(Meyer, Balsara & Aslam 2012), so it does not limit the step; 'explicit': "
            "inside the force pass, dt <= 0.015 h² k_b/κ0 (the paper's explicit scheme); "
            "'automatic': RKL2 in the steps where the other limits allow rkl2_ratio "
            "explicit conduction steps or more, else explicit"
        ),
    )
    max_stages: int = Field(
        20,
        ge=2,
        le=1000,
        description=(
            "most RKL2 stages per step; the step is limited to (s² + s − 2)/4 times the "
            "explicit conduction limit with s this number"
        ),
    )
    rkl2_ratio: float = Field(
        1.3,
        ge=1.0,
        le=1000.0,
        description=(
            "'automatic' takes RKL2 in a step when the other limits allow at least this "
            "many explicit conduction steps (an RKL2 step costs 26-27 % more at N_ngb = 250)"
        ),
    )


class ThermostatConfig(_Section):
    """Heat-bath coupling, eqs. (14)-(16)."""

    kind: Literal["timescale", "scaling", "none"] = Field(
        "timescale",
        description=(
            "'timescale': T̄ relaxes to T0 with time τ (eq. 15); "
            "'scaling': ST, T̄ set to T0 after every step (τ → 0); "
            "'none': PT, no heat bath (τ → ∞)"
        ),
    )
    T0: float = _number(0.8, "heat-bath temperature T0", gt=0)
    tau: float = Field(
        1.0,
        description="relaxation time τ of kind 'timescale'; ignored for the other kinds",
        json_schema_extra={"range": "> 0 for kind 'timescale' (.inf allowed)"},
    )

    @model_validator(mode="after")
    def _check_tau(self) -> ThermostatConfig:
        if math.isnan(self.tau):
            raise _custom("tau", f"must be a number, not NaN (got {self.tau!r})")
        if self.kind == "timescale" and not self.tau > 0:
            raise _custom("tau", f"must be > 0 for kind 'timescale' (got {self.tau!r})")
        return self


class QuenchConfig(_Section):
    """The quench at t = 0."""

    T0: float = _number(
        description="temperature every particle is set to at t = 0 (u follows, eq. 13)",
        gt=0,
    )


class TimeConfig(_Section):
    """Time integration (kick-drift-kick leapfrog)."""

    dt_max: float = _number(5e-4, "largest allowed time step Δt_max", gt=0)
    t_max: float = _number(_T_MAX, "end time of the run", ge=0)
    courant: float = _number(0.3, "Courant factor C in Δt ≤ C h / v_sig", gt=0, le=1)
    temperature_factor: float = _number(
        0.3,
        "largest fraction of T_i a step may change it, Δt ≤ f T_i / |dT_i/dt|; 0 switches "
        "this limit off",
        ge=0,
        le=1,
    )


class PhysicsConfig(_Section):
    """Switches for the physics modules (off skips the work)."""

    momentum: bool = Field(True, description="pressure forces (eq. 6); off keeps velocities fixed")
    viscosity: bool = Field(
        True, description="artificial viscosity (eq. 11) in momentum and energy"
    )
    conduction: bool = Field(True, description="heat conduction (eq. 9)")


class OutputConfig(_Section):
    """What the run file holds."""

    interval: float = _number(0.05, "time between diagnostics and density histograms", gt=0)
    snapshots: list[float] = Field(
        default_factory=list,
        description="times of particle snapshots; stored sorted, duplicates dropped",
        json_schema_extra={"range": "each in [0, time.t_max]"},
    )
    histogram_bins: int = Field(50, ge=1, description="number of bins of the density histograms")

    @field_validator("snapshots", mode="after")
    @classmethod
    def _sort_snapshots(cls, value: list[float]) -> list[float]:
        return sorted(set(value))


class NoiseConfig(_Section):
    """Initial noise, added to the initial conditions at the start of a run."""

    jitter: float = _number(
        0.0,
        "Gaussian position jitter, standard deviation per component in mean spacings "
        "(V/N)^(1/3); 0 leaves the positions as in the file",
        ge=0,
        le=1,
    )
    sigma_rho: float | None = Field(
        None,
        description=(
            "target density scatter σ_ρ (standard deviation of the SPH density at "
            "sph.n_ngb), reached by choosing the jitter; null keeps the file's "
            "(paper: 3.5e-4 at N = 10⁵, N_ngb = 250)"
        ),
        json_schema_extra={"range": "> 0, or null; not together with jitter"},
    )
    velocities: Literal["keep", "zero"] = Field(
        "keep", description="'zero' removes the velocities of the initial conditions"
    )
    seed: int = Field(0, ge=0, description="seed of the jitter's random numbers")

    @model_validator(mode="after")
    def _check_target(self) -> NoiseConfig:
        if self.sigma_rho is not None:
            if not (math.isfinite(self.sigma_rho) and self.sigma_rho > 0):
                raise _custom("sigma_rho", f"must be > 0 or null (got {self.sigma_rho!r})")
            if self.jitter > 0:
                raise _custom("sigma_rho", "give either noise.jitter or noise.sigma_rho, not both")
        return self


class CheckpointConfig(_Section):
    """Restart files."""

    interval_wall_s: float = _number(600.0, "wall-clock seconds between checkpoints", gt=0)


_SECTIONS = ("eos", "sph", "conduction", "thermostat", "time", "physics", "noise", "output")


class RunConfig(_Section):
    """The full configuration of one run."""

    eos: EosConfig = Field(default_factory=EosConfig, description="equation of state")
    sph: SphConfig = Field(default_factory=SphConfig, description="SPH")
    conduction: ConductionConfig = Field(
        default_factory=ConductionConfig, description="heat conduction"
    )
    thermostat: ThermostatConfig = Field(default_factory=ThermostatConfig, description="heat bath")
    quench: QuenchConfig | None = Field(
        None,
        description=(
            "optional; when present, every particle's temperature is set to "
            "quench.T0 at t = 0; absent or null starts from the file as it is"
        ),
    )
    time: TimeConfig = Field(default_factory=TimeConfig, description="time stepping")
    physics: PhysicsConfig = Field(default_factory=PhysicsConfig, description="physics switches")
    noise: NoiseConfig = Field(default_factory=NoiseConfig, description="initial noise")
    output: OutputConfig = Field(default_factory=OutputConfig, description="output")
    checkpoint: CheckpointConfig = Field(
        default_factory=CheckpointConfig, description="checkpoints"
    )
    threads: int = Field(0, ge=0, description="OpenMP threads; 0 uses every available core")
    sum_slots: int = Field(
        4,
        ge=1,
        le=256,
        description=(
            "slots of the engine's pair sums: a run gives the same bits for any number of "
            "threads at one value of this; its pair passes keep at most this many threads "
            "busy (docs/performance.md)"
        ),
    )

    @model_validator(mode="before")
    @classmethod
    def _empty_sections(cls, data: Any) -> Any:
        """An empty section (``eos:`` with nothing under it) means all defaults."""
        if isinstance(data, Mapping):
            data = dict(data)
            for name in (*_SECTIONS, "checkpoint"):
                if name in data and data[name] is None:
                    data[name] = {}
        return data

    @model_validator(mode="after")
    def _check_across_sections(self) -> RunConfig:
        problems = _snapshot_problems(self.time.t_max, self.output.snapshots)
        if problems:
            key, text = problems[0]
            raise _custom(key, text)
        return self

    def to_yaml(self) -> str:
        """The full configuration, defaults filled in, as YAML (for provenance)."""
        return yaml.safe_dump(
            self.model_dump(mode="python"),
            sort_keys=False,
            default_flow_style=False,
            allow_unicode=True,
        )


def _snapshot_problems(t_max: float, snapshots: list[float]) -> list[tuple[str, str]]:
    """(key, text) naming the snapshot times outside [0, t_max], if any."""
    bad = [s for s in snapshots if not 0 <= s <= t_max]
    if not bad:
        return []
    got = ", ".join(repr(s) for s in bad)
    text = f"every time must be within [0, time.t_max = {t_max:g}] (got {got})"
    return [("output.snapshots", text)]


# --------------------------------------------------------------------------------------
# Reading YAML


class _Loader(yaml.SafeLoader):
    """Safe YAML loader that reads 1e-3 as a float and refuses duplicate keys."""

    def construct_mapping(self, node: yaml.MappingNode, deep: bool = False) -> dict:
        seen: set[Any] = set()
        for key_node, _ in node.value:
            key = self.construct_object(key_node, deep=deep)
            if key in seen:
                raise yaml.constructor.ConstructorError(
                    None, None, f"duplicate key {key!r}", key_node.start_mark
                )
            seen.add(key)
        return super().construct_mapping(node, deep=deep)


_Loader.add_implicit_resolver(
    "tag:yaml.org,2002:float",
    re.compile(r"^[-+]?(?:[0-9]+(?:\.[0-9]*)?|\.[0-9]+)[eE][-+]?[0-9]+$"),
    list("-+0123456789."),
)


def load_config(source: str | os.PathLike[str] | Mapping[str, Any]) -> RunConfig:
    """Read and check a run configuration.

    ``source`` is the path of a YAML file or a mapping of the same shape. An empty file
    gives every default. Raises :class:`ConfigError` listing every problem found.
    """
    origin: str | None = None
    if isinstance(source, Mapping):
        raw: Any = dict(source)
    else:
        origin = str(source)
        try:
            text = Path(source).read_text(encoding="utf-8")
        except FileNotFoundError:
            raise ConfigError("file not found", origin) from None
        except (OSError, UnicodeDecodeError) as exc:
            raise ConfigError(f"cannot read the file ({exc})", origin) from None
        try:
            raw = yaml.load(text, Loader=_Loader)  # _Loader is a SafeLoader
        except yaml.YAMLError as exc:
            raise ConfigError(f"not valid YAML: {_yaml_problem(exc)}", origin) from None
        if raw is None:
            raw = {}
    if not isinstance(raw, Mapping):
        raise ConfigError(
            f"the top level must be a mapping of sections (got {type(raw).__name__})",
            origin,
        )
    try:
        return RunConfig.model_validate(raw)
    except ValidationError as exc:
        problems = [format_error(RunConfig, err) for err in exc.errors()]
        for problem in _snapshot_problems_of_raw(raw):
            if problem not in problems:
                problems.append(problem)
        raise ConfigError(problems, origin) from None


def _yaml_problem(exc: yaml.YAMLError) -> str:
    """A one-line description of a YAML syntax error."""
    if isinstance(exc, yaml.MarkedYAMLError) and exc.problem_mark is not None:
        mark = exc.problem_mark
        return f"{exc.problem} at line {mark.line + 1}, column {mark.column + 1}"
    return " ".join(str(exc).split())


def _snapshot_problems_of_raw(raw: Mapping[str, Any]) -> list[str]:
    """The snapshot check, when other problems stopped pydantic before it."""
    time, output = raw.get("time") or {}, raw.get("output") or {}
    if not (isinstance(time, Mapping) and isinstance(output, Mapping)):
        return []
    try:
        t_max = TimeConfig.model_validate({"t_max": time.get("t_max", _T_MAX)}).t_max
        snapshots = OutputConfig.model_validate(
            {"snapshots": output.get("snapshots", [])}
        ).snapshots
    except ValidationError:
        return []
    return [f"{key}: {text}" for key, text in _snapshot_problems(t_max, snapshots)]


def check_against_initial_conditions(config: RunConfig, rho0: float) -> None:
    """Refuse a configuration that cannot run from initial conditions of mean density rho0.

    The van der Waals pressure diverges at ρ = 1/b, so a fluid whose mean density is at
    or above 1/b cannot be simulated.
    """
    if not (math.isfinite(rho0) and rho0 > 0):
        raise ConfigError(f"initial conditions: mean density must be finite and > 0 (got {rho0!r})")
    b = config.eos.b
    if b > 0 and rho0 >= 1.0 / b:
        raise ConfigError(
            f"eos.b: must be < 1/rho0 = {1.0 / rho0:g} for the initial conditions' "
            f"mean density rho0 = {rho0:g}, since densities must stay below 1/b "
            f"(got {b!r})"
        )


def config_reference_markdown() -> str:
    """The configuration reference (``docs/config.md``), generated from the models."""
    return reference_markdown(RunConfig)
