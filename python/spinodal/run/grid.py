"""The study's grid of runs and the run configuration of each (docs/config.md).

One builder, :func:`run_config`, makes the run configuration of every simulation the
workflow runs: the study's (:func:`study_run_config`, from the study config of
config/README.md) and the paper check's (:func:`paper_check_run_config`, from
config/paper_check.yaml). Each point of a grid is a T0, a heat-bath coupling (thermostat
kind and tau, as written in paths: ``timescale``/``0.01``, ``none``/``inf`` for pure
thermal, PT, ``scaling``/``0`` for the scaling thermostat, ST) and a glass seed.

Standard library and PyYAML only: the workflow loads this file at parse time whatever
Python runs Snakemake.
"""

from __future__ import annotations

import copy
import math
from collections.abc import Iterable, Mapping
from typing import Any

import yaml

__all__ = [
    "coupling_of",
    "couplings",
    "deep_merge",
    "fmt",
    "paper_check_run_config",
    "run_config",
    "run_yaml",
    "scenes",
    "sigma_path",
    "study_run_config",
    "tau_value",
]

#: The thermostat kinds a path names, by their labels in the paper (and in configs).
COUPLING_LABELS = {"ST": ("scaling", "0"), "PT": ("none", "inf")}


def fmt(value: float | str) -> str:
    """A number as written in paths: 0.8 -> "0.8", 1e-4 -> "0.0001", inf -> "inf"."""
    value = float(value)
    return "inf" if math.isinf(value) else format(value, "g")


def deep_merge(base: Mapping[str, Any], extra: Mapping[str, Any] | None) -> dict[str, Any]:
    """``base`` updated by ``extra``, recursively for mappings (``extra`` wins)."""
    out = copy.deepcopy(dict(base))
    for key, value in (extra or {}).items():
        if isinstance(value, Mapping) and isinstance(out.get(key), Mapping):
            out[key] = deep_merge(out[key], value)
        else:
            out[key] = copy.deepcopy(value)
    return out


def tau_value(kind: str, tau: float | str | None) -> float:
    """The relaxation time of a coupling: inf for pure thermal, 0 for scaling."""
    return {"none": math.inf, "scaling": 0.0}.get(kind, float(tau) if tau is not None else math.nan)


def coupling_of(label: float | str) -> tuple[str, str]:
    """(thermostat kind, tau as in paths) of a coupling: "ST", "PT" or a tau."""
    if isinstance(label, str) and label in COUPLING_LABELS:
        return COUPLING_LABELS[label]
    return ("timescale", fmt(label))


def couplings(taus: Iterable[float], pt: bool, st: bool) -> list[tuple[str, str]]:
    """The couplings of one T0 of the study: every tau, then PT and ST if asked for."""
    out = [coupling_of(tau) for tau in taus]
    if pt:
        out.append(coupling_of("PT"))
    if st:
        out.append(coupling_of("ST"))
    return out


def run_config(
    *,
    T0: float,
    thermostat: str,
    tau: float | str | None,
    n_ngb: int,
    kappa0: float,
    t_max: float,
    layers: Iterable[Mapping[str, Any] | None] = (),
    dt_max: float | None = None,
    output: Mapping[str, Any] | None = None,
) -> dict[str, Any]:
    """The run configuration of one simulation: a quench to ``T0`` under the coupling
    (``thermostat``, ``tau``) at the resolution ``n_ngb``, ``dt_max``, with ``kappa0``,
    to ``t_max``; then each of ``layers`` merged over it in turn (the study's ``run`` and
    its matching ``overrides``, or the paper check's ``run`` and variant). Snapshot times
    after the run's end (after the layers) are dropped."""
    heat_bath: dict[str, Any] = {"kind": thermostat, "T0": float(T0)}
    if thermostat == "timescale":
        heat_bath["tau"] = float(tau)  # type: ignore[arg-type]
    cfg: dict[str, Any] = {
        "sph": {"n_ngb": int(n_ngb)},
        "conduction": {"kappa0": float(kappa0)},
        "thermostat": heat_bath,
        "quench": {"T0": float(T0)},
        "time": {"t_max": float(t_max)},
    }
    if dt_max is not None:
        cfg["time"]["dt_max"] = float(dt_max)
    if output is not None:
        cfg["output"] = copy.deepcopy(dict(output))
    for layer in layers:
        cfg = deep_merge(cfg, layer)
    snapshots = cfg.get("output", {}).get("snapshots")
    if snapshots:
        end = float(cfg["time"]["t_max"])
        cfg["output"]["snapshots"] = [float(s) for s in snapshots if float(s) <= end]
    return cfg


def run_yaml(cfg: Mapping[str, Any], header: str) -> str:
    """A run configuration as YAML text, under a comment line."""
    return f"# {header}\n" + yaml.safe_dump(dict(cfg), sort_keys=True)


# --------------------------------------------------------------------------------------
# The study (config/config.yaml; config/README.md)


def seeds_at(study: Mapping[str, Any], T0: float | str) -> list[int]:
    """The glass seeds of the runs at ``T0``: its entry in ``seeds_by_T0``, else ``seeds``."""
    for key, seeds in (study.get("seeds_by_T0") or {}).items():
        if math.isclose(float(key), float(T0)):
            return list(seeds)
    return list(study["seeds"])


def scenes(study: Mapping[str, Any]) -> list[dict[str, Any]]:
    """Every run of the study: dicts of the path values seed, T0, thermostat, tau."""
    grid = study["grid"]
    by_T0 = (study.get("seeds_by_T0") or {}).values()
    every_seed = dict.fromkeys([*study["seeds"], *(seed for seeds in by_T0 for seed in seeds)])
    return [
        {"seed": seed, "T0": fmt(T0), "thermostat": kind, "tau": tau}
        for seed in every_seed
        for T0 in grid["T0"]
        if seed in seeds_at(study, T0)
        for kind, tau in couplings(grid["tau"], grid.get("pt", True), grid.get("st", True))
    ]


def _in(value: float | str, values: Iterable[float | str]) -> bool:
    return any(math.isclose(float(value), float(v)) for v in values)


def _matches(match: Mapping[str, Any], point: Mapping[str, Any]) -> bool:
    """Whether an override's ``match`` (T0, thermostat, tau, seed; each a value or a list
    of values, any of which matches) selects ``point``."""
    for key, want in match.items():
        have = point[key]
        wants = want if isinstance(want, list) else [want]
        if key in ("thermostat", "seed"):
            if str(have) not in {str(w) for w in wants}:
                return False
        elif not _in(have, wants):
            return False
    return True


def study_run_config(
    study: Mapping[str, Any],
    *,
    T0: float | str,
    thermostat: str,
    tau: float | str,
    seed: int | str,
    n_ngb: int | str,
    dt_max: float | str,
    sigma_rho: float | str = "glass",
) -> dict[str, Any]:
    """The run configuration of one run of the study at the path values given
    (``sigma_rho``: the initial density scatter, ``"glass"`` for the glass's own)."""
    out = study["output"]
    snaps = out.get("snapshots", {"T0": [], "times": []})
    times = [float(s) for s in snaps.get("times", [])] if _in(T0, snaps.get("T0", [])) else []
    point = {"T0": float(T0), "thermostat": thermostat, "tau": tau_value(thermostat, tau)}
    point["seed"] = seed
    overrides = [
        o["run"] for o in study.get("overrides", []) if _matches(o.get("match", {}), point)
    ]
    return run_config(
        T0=float(T0),
        thermostat=thermostat,
        tau=tau,
        n_ngb=int(n_ngb),
        kappa0=float(study["physics"]["kappa0"]),
        t_max=float(study["resolution"]["t_max"]),
        dt_max=float(dt_max),
        output={
            "interval": float(out["interval"]),
            "histogram_bins": int(out.get("histogram_bins", 50)),
            "snapshots": times,
        },
        layers=[_noise_layer(sigma_rho), study.get("run", {}), *overrides],
    )


def sigma_path(sigma_rho: float | str | None) -> str:
    """The initial scatter as written in paths: ``glass`` (the glass's own) or a number."""
    return "glass" if sigma_rho in (None, "glass") else fmt(sigma_rho)


def _noise_layer(sigma_rho: float | str | None) -> dict[str, Any]:
    """The run settings of an initial scatter: none for the glass's own."""
    if sigma_path(sigma_rho) == "glass":
        return {}
    return {"noise": {"sigma_rho": float(sigma_rho)}}  # type: ignore[arg-type]


# --------------------------------------------------------------------------------------
# The paper check (config/paper_check.yaml)


def paper_check_run_config(
    check: Mapping[str, Any],
    *,
    variant: str,
    T0: float | str,
    thermostat: str,
    tau: float | str,
    t_max: float | str,
) -> dict[str, Any]:
    """The run configuration of one paper-check run: its settings, variant and scene."""
    if variant not in check["variants"]:
        known = ", ".join(check["variants"])
        raise ValueError(f"variant {variant!r}: not in the paper check's variants ({known})")
    return run_config(
        T0=float(T0),
        thermostat=thermostat,
        tau=tau,
        n_ngb=int(check["n_ngb"]),
        kappa0=float(check["kappa0"]),
        t_max=float(t_max),
        layers=[check.get("run", {}), check["variants"][variant]],
    )
