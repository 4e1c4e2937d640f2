"""The study dataset: every run of a T0 x tau grid reduced into one xarray dataset.

``spinodal reduce RUN.nc ... --out results/study.nc`` (or :func:`reduce_runs`) reads
the run files of a study and writes one netCDF file with

- dims ``T0``, ``tau``, ``t`` (plus ``seed`` when runs of several glass seeds are
  given; with a single seed, ``seed`` is a scalar coordinate), ``xyz`` (3) for vector
  diagnostics and ``rho_bin`` for the density histograms;
- coordinate ``tau`` = 0 for the scaling thermostat (ST), the relaxation time for the
  time-scale thermostat and ``inf`` for pure thermal runs (PT), sorted, with the label
  coordinate ``thermostat(tau)`` = "ST", "timescale" or "PT"; no coordinate holds a
  missing value;
- every diagnostic of the run files on ``t`` (``xi_l``, ``mu_l``, ``rho_l``, ``T_l``, ...,
  ``momentum(..., t, xyz)``) and ``density_histogram(..., t, rho_bin)`` with
  ``rho_bin_edges``, each keeping its ``units`` and ``long_name``; a grid cell without a
  run, or a time after a shorter run ended, holds NaN (integer counts are stored as
  integers with ``_FillValue = -1`` and read back as floats with NaN);
- the provenance of every run: ``run_exists``, ``run_path``, ``config_yaml``,
  ``wall_time_s``, ``cpu_time_s`` (NaN for a run file that does not record it) and
  ``run_attrs`` (all global attributes of the run file as a JSON object) on the grid dims;
  attributes shared by every run (resolution, version, compiler flags, ...) are also
  global attributes of the study.

Runs are aligned on one time grid: all runs must share the output interval (checked,
with an error naming the runs otherwise) and their times are mapped to integer
multiples of it, so runs of different lengths share the leading times. Particle
snapshots stay in the run files (``run_path`` points to them).
"""

from __future__ import annotations

import datetime
import json
import math
import os
from collections.abc import Iterable, Iterator, Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import xarray as xr
import yaml

from spinodal._version import __version__
from spinodal.io.atomic import atomic_output

__all__ = [
    "seeds_text",
    "THERMOSTAT_LABELS",
    "iter_runs",
    "log10_tau_label",
    "open_study",
    "reduce_runs",
    "resolution_text",
    "tau_label",
    "tau_of_run",
]

#: thermostat_kind attribute of a run file -> label coordinate in the study.
THERMOSTAT_LABELS = {"scaling": "ST", "timescale": "timescale", "none": "PT"}

#: Global attributes that describe one run, not the study (kept in ``run_attrs``).
_PER_RUN_ATTRS = {
    "config_yaml",
    "created",
    "hostname",
    "wall_time_s",
    "cpu_time_s",
    "T0",
    "tau",
    "thermostat_kind",
    "seed",
}
#: Run-file attributes naming the engine that made a run (spinodal.engine.identity); the study
#: keeps each as a global attribute, listing the distinct values when runs differ.
_ENGINE_ATTRS = (
    "engine_id",
    "engine_source_hash",
    "engine_git_commit",
    "engine_compiler",
    "engine_flags",
    "git_commit",
    "spinodal_version",
)
#: Run-file variables that are particle data, not diagnostics.
_SNAPSHOT_DIMS = {"snapshot", "particle"}
#: Relative tolerance of a run's output time against the common grid.
_T_TOL = 1e-3


@dataclass
class _Run:
    path: Path
    T0: float
    tau: float
    kind: str
    seed: int
    interval: float
    ds: xr.Dataset


def tau_of_run(kind: str, tau: float | None) -> float:
    """The study's tau coordinate of a run: 0 for ST, inf for PT, else tau."""
    if kind == "scaling":
        return 0.0
    if kind == "none":
        return math.inf
    if kind != "timescale":
        raise ValueError(f"unknown thermostat_kind {kind!r} (timescale, scaling or none)")
    if tau is None or not (float(tau) > 0):
        raise ValueError(f"a timescale run needs tau > 0 (got {tau!r})")
    return float(tau)


def tau_label(tau: float, tex: bool = True) -> str:
    """Legend label of a tau value: "ST", "PT" or "τ = 10^k" (mathtext if ``tex``)."""
    if tau == 0:
        return "ST"
    if math.isinf(tau):
        return "PT"
    k = math.log10(tau)
    if abs(k - round(k)) < 1e-9:
        exp = int(round(k))
        return rf"$\tau = 10^{{{exp}}}$" if tex else f"tau = 1e{exp:+d}"
    return rf"$\tau = {tau:g}$" if tex else f"tau = {tau:g}"


def log10_tau_label(tau: float) -> str:
    """Table label of a tau value as in the paper: "ST", "PT", "-4", "+1", ..."""
    if tau == 0:
        return "ST"
    if math.isinf(tau):
        return "PT"
    k = math.log10(tau)
    if abs(k - round(k)) < 1e-9:
        return f"{int(round(k)):+d}" if round(k) != 0 else "+0"
    return f"{k:+.2f}"


def resolution_text(ds: xr.Dataset) -> str:
    """The resolution a study was made at, e.g. "L = 0.5, N = 5000, N_ngb = 100, Δt_max = 5e-3"."""
    attrs = ds.attrs

    def get(key: str) -> str:
        value = attrs.get(key)
        if value is None:
            return "?"
        if key == "dt_max":
            return f"{float(value):.0e}".replace("e-0", "e-")
        return f"{int(value)}" if float(value).is_integer() else f"{value}"

    text = f"N = {get('n_particles')}, N_ngb = {get('n_ngb')}, Δt_max = {get('dt_max')}"
    if attrs.get("box_size") is not None:
        text = f"L = {float(np.max(attrs['box_size'])):g}, " + text
    if "t" in ds.sizes and ds.sizes["t"]:
        text += f", t_max = {float(ds.t.max()):g}"
    if "seed" in ds.dims:
        text += f", mean of {seeds_text(ds)} seeds"
    return text


def seeds_text(ds: xr.Dataset) -> str:
    """How many glass seeds the study's runs have: "3", or "1 (3 at T0 = 0.8)" where some
    temperatures have more (the config's ``seeds_by_T0``)."""
    if "seed" not in ds.dims:
        return "1"
    if "run_exists" not in ds:
        return str(ds.sizes["seed"])
    per_T0 = ds["run_exists"].any("tau").sum("seed").values.astype(int)
    common = int(np.bincount(per_T0).argmax())
    more = [
        f"{n} at T0 = {float(T0):g}"
        for T0, n in zip(ds["T0"].values, per_T0, strict=True)
        if n != common
    ]
    return f"{common}" + (f" ({', '.join(more)})" if more else "")


def _attr_float(attrs: Mapping[str, Any], key: str, path: Path) -> float:
    if key not in attrs:
        raise ValueError(f"{path}: run file has no global attribute {key!r}")
    try:
        return float(attrs[key])
    except (TypeError, ValueError):
        raise ValueError(f"{path}: attribute {key}={attrs[key]!r} is not a number") from None


def _output_interval(ds: xr.Dataset, path: Path) -> float:
    """The run's output interval: output.interval of its config, else the median step."""
    text = ds.attrs.get("config_yaml")
    if isinstance(text, str) and text.strip():
        try:
            cfg = yaml.safe_load(text) or {}
            value = (cfg.get("output") or {}).get("interval")
            if value is not None:
                return float(value)
        except (yaml.YAMLError, AttributeError, TypeError, ValueError):
            pass
    t = np.asarray(ds["t"].values, dtype=float)
    if t.size < 2:
        raise ValueError(f"{path}: cannot tell the output interval (fewer than 2 times)")
    return float(np.median(np.diff(t)))


def _open(path: str | os.PathLike[str]) -> _Run:
    p = Path(path)
    if not p.is_file():
        raise FileNotFoundError(f"{p}: run file not found")
    ds = xr.open_dataset(p)
    keep = [v for v in ds.variables if not (set(ds[v].dims) & _SNAPSHOT_DIMS)]
    keep = [v for v in keep if v != "snapshot"]
    diag = ds[keep].load()
    attrs = dict(ds.attrs)
    ds.close()
    if "t" not in diag.dims:
        raise ValueError(f"{p}: run file has no dimension t")
    kind = str(attrs.get("thermostat_kind", ""))
    tau_attr = attrs.get("tau")
    try:
        tau = tau_of_run(kind, None if tau_attr is None else float(tau_attr))
    except ValueError as exc:
        raise ValueError(f"{p}: {exc}") from None
    seed_value = attrs.get("seed", 0)
    return _Run(
        path=p,
        T0=_attr_float(attrs, "T0", p),
        tau=tau,
        kind=kind,
        seed=int(seed_value),
        interval=_output_interval(diag, p),
        ds=diag,
    )


def _json_value(value: Any) -> Any:
    if isinstance(value, np.ndarray):
        return [_json_value(v) for v in value.tolist()]
    if isinstance(value, np.generic):
        value = value.item()
    if isinstance(value, float) and not math.isfinite(value):
        return str(value)  # JSON has no inf/nan
    if isinstance(value, list | tuple):
        return [_json_value(v) for v in value]
    return value


def _same(a: Any, b: Any) -> bool:
    try:
        return bool(np.array_equal(np.asarray(a), np.asarray(b)))
    except (TypeError, ValueError):
        return a == b


def _time_index(run: _Run, interval: float) -> np.ndarray:
    """Integer index k of each output time t = k * interval, checked."""
    t = np.asarray(run.ds["t"].values, dtype=float)
    k = np.rint(t / interval).astype(np.int64)
    off = np.abs(t - k * interval)
    if off.size and off.max() > _T_TOL * interval:
        i = int(np.argmax(off))
        raise ValueError(
            f"{run.path}: output time t = {t[i]!r} is not a multiple of the output "
            f"interval {interval!r}; the runs cannot be aligned on one time grid"
        )
    if np.unique(k).size != k.size:
        raise ValueError(f"{run.path}: two output times fall on one grid point")
    return k


def _check_common(runs: list[_Run]) -> tuple[float, xr.DataArray | None]:
    """The common output interval and histogram edges; clear errors otherwise."""
    intervals = sorted({r.interval for r in runs})
    if not np.allclose(intervals, intervals[0], rtol=1e-9, atol=0):
        listing = "; ".join(f"{r.path}: {r.interval:g}" for r in runs)
        raise ValueError(
            "runs on different time grids cannot be reduced into one study: output "
            f"intervals differ ({listing}); rerun them with one output.interval"
        )
    edges = None
    for r in runs:
        if "rho_bin_edges" in r.ds:
            if edges is None:
                edges = r.ds["rho_bin_edges"]
            elif edges.shape != r.ds["rho_bin_edges"].shape or not np.allclose(
                edges.values, r.ds["rho_bin_edges"].values
            ):
                raise ValueError(f"{r.path}: density-histogram bins differ from the other runs")
    seen: dict[tuple[float, float, int], Path] = {}
    for r in runs:
        key = (r.T0, r.tau, r.seed)
        if key in seen:
            raise ValueError(
                f"{r.path} and {seen[key]} are the same grid point "
                f"(T0 = {r.T0:g}, tau = {r.tau:g}, seed = {r.seed})"
            )
        seen[key] = r.path
    for key in ("n_particles", "n_ngb", "dt_max", "box_size"):
        values = {str(np.asarray(r.ds.attrs.get(key)).tolist()) for r in runs}
        if len(values) > 1:
            raise ValueError(
                f"runs of different resolutions cannot be reduced into one study: "
                f"{key} takes the values {sorted(values)}"
            )
    return float(intervals[0]), edges


def _diagnostic_names(runs: list[_Run]) -> list[str]:
    names: list[str] = []
    for r in runs:
        for name, var in r.ds.data_vars.items():
            if "t" in var.dims and name not in names:
                names.append(str(name))
    return names


@dataclass(frozen=True)
class _Grid:
    """The study's grid of runs: T0 x tau (x seed, with several glass seeds)."""

    T0s: np.ndarray
    taus: np.ndarray
    seeds: np.ndarray

    @classmethod
    def of(cls, runs: list[_Run]) -> _Grid:
        return cls(
            np.array(sorted({r.T0 for r in runs}), dtype=float),
            np.array(sorted({r.tau for r in runs}), dtype=float),
            np.array(sorted({r.seed for r in runs}), dtype=np.int64),
        )

    @property
    def with_seed(self) -> bool:
        return self.seeds.size > 1

    @property
    def dims(self) -> list[str]:
        return ["T0", "tau", *(["seed"] if self.with_seed else [])]

    @property
    def shape(self) -> list[int]:
        return [self.T0s.size, self.taus.size, *([self.seeds.size] if self.with_seed else [])]

    def cell(self, r: _Run) -> tuple[int, ...]:
        where = (int(np.searchsorted(self.T0s, r.T0)), int(np.searchsorted(self.taus, r.tau)))
        return (*where, int(np.searchsorted(self.seeds, r.seed))) if self.with_seed else where


def _coords(runs: list[_Run], grid: _Grid, t: np.ndarray) -> dict[str, Any]:
    labels = []
    for tau in grid.taus:
        kinds = {THERMOSTAT_LABELS[r.kind] for r in runs if r.tau == tau}
        labels.append(kinds.pop() if len(kinds) == 1 else "timescale")
    coords: dict[str, Any] = {
        "T0": ("T0", grid.T0s, {"units": "temperature", "long_name": "heat-bath temperature T0"}),
        "tau": (
            "tau",
            grid.taus,
            {
                "units": "time",
                "long_name": "thermostat relaxation time (0: scaling thermostat ST, "
                "inf: pure thermal PT)",
            },
        ),
        "thermostat": (
            "tau",
            np.array(labels, dtype=object),
            {"long_name": "heat-bath coupling: ST, timescale or PT"},
        ),
        "t": ("t", t, {"units": "time", "long_name": "simulation time"}),
    }
    if grid.with_seed:
        coords["seed"] = ("seed", grid.seeds, {"long_name": "glass seed (replica)"})
    else:
        coords["seed"] = ((), int(grid.seeds[0]), {"long_name": "glass seed"})
    for r in runs:  # coordinates of the extra dims (the histogram bin centres)
        for dim in r.ds.dims:
            if dim not in ("t", "xyz") and dim in r.ds.coords and dim not in coords:
                coords[str(dim)] = (dim, r.ds[dim].values, dict(r.ds[dim].attrs))
    return coords


def _diagnostic_vars(
    runs: list[_Run], grid: _Grid, interval: float
) -> tuple[np.ndarray, dict[str, Any], dict[str, dict[str, Any]]]:
    """The study's times, every diagnostic on the grid (NaN where a run has none), and
    their encoding."""
    index = {r.path: _time_index(r, interval) for r in runs}
    ks = np.unique(np.concatenate(list(index.values())))
    k_pos = {int(k): i for i, k in enumerate(ks)}
    data_vars: dict[str, Any] = {}
    encoding: dict[str, dict[str, Any]] = {}
    for name in _diagnostic_names(runs):
        template = next(r.ds[name] for r in runs if name in r.ds)
        extra_dims = [d for d in template.dims if d != "t"]
        extra_shape = [template.sizes[d] for d in extra_dims]
        arr = np.full((*grid.shape, ks.size, *extra_shape), np.nan)
        for r in runs:
            if name not in r.ds:
                continue
            values = r.ds[name].transpose("t", *extra_dims).values
            rows = [k_pos[int(k)] for k in index[r.path]]
            arr[(*grid.cell(r), rows)] = values
        data_vars[name] = ([*grid.dims, "t", *extra_dims], arr, dict(template.attrs))
        enc: dict[str, Any] = {"zlib": True, "complevel": 4}
        if np.issubdtype(template.dtype, np.integer):
            enc.update(dtype="int32" if template.dtype.itemsize <= 4 else "int64", _FillValue=-1)
        else:
            enc["_FillValue"] = np.nan
        encoding[name] = enc
    return np.round(ks * interval, 12), data_vars, encoding


def _run_vars(runs: list[_Run], grid: _Grid) -> dict[str, Any]:
    """Per grid point: whether a run exists, its file, configuration, attributes, wall and
    CPU time."""
    exists = np.zeros(grid.shape, dtype=bool)
    paths = np.full(grid.shape, "", dtype=object)
    configs = np.full(grid.shape, "", dtype=object)
    attrs_json = np.full(grid.shape, "", dtype=object)
    wall = np.full(grid.shape, np.nan)
    cpu = np.full(grid.shape, np.nan)
    for r in runs:
        c = grid.cell(r)
        exists[c] = True
        paths[c] = str(r.path)
        configs[c] = str(r.ds.attrs.get("config_yaml", ""))
        attrs_json[c] = json.dumps(
            {k: _json_value(v) for k, v in r.ds.attrs.items()}, sort_keys=True
        )
        wall[c] = float(r.ds.attrs.get("wall_time_s", np.nan))
        cpu[c] = float(r.ds.attrs.get("cpu_time_s", np.nan))
    dims = grid.dims
    return {
        "run_exists": (dims, exists, {"long_name": "a run exists at this point"}),
        "run_path": (dims, paths, {"long_name": "run file (snapshots live there)"}),
        "config_yaml": (dims, configs, {"long_name": "full run configuration"}),
        "run_attrs": (
            dims,
            attrs_json,
            {"long_name": "global attributes (provenance) of the run file, as JSON"},
        ),
        "wall_time_s": (dims, wall, {"units": "s", "long_name": "run wall time"}),
        "cpu_time_s": (
            dims,
            cpu,
            {"units": "s", "long_name": "run CPU time (process, every thread and rank)"},
        ),
    }


def _study_attrs(runs: list[_Run], interval: float) -> dict[str, Any]:
    """The attributes every run shares, the engines, and the study's own."""
    common: dict[str, Any] = {}
    first = runs[0].ds.attrs
    for key, value in first.items():
        if key in _PER_RUN_ATTRS:
            continue
        if all(key in r.ds.attrs and _same(r.ds.attrs[key], value) for r in runs[1:]):
            common[key] = value
    for key in _ENGINE_ATTRS:
        values = sorted({str(r.ds.attrs[key]) for r in runs if key in r.ds.attrs})
        if key not in common and values:
            common[key] = ", ".join(values)
    return {
        **common,
        "title": "Spinodal study: runs of a T0 x tau grid (Puetz & Nielaba, PRE 94, 022616)",
        "source": "spinodal reduce",
        "study_spinodal_version": __version__,
        "study_created": datetime.datetime.now(datetime.UTC).strftime("%Y-%m-%dT%H:%M:%SZ"),
        "n_runs": len(runs),
        "output_interval": interval,
    }


def _build(runs: list[_Run]) -> tuple[xr.Dataset, dict[str, dict[str, Any]]]:
    """The study dataset and its netCDF encoding."""
    interval, edges = _check_common(runs)
    grid = _Grid.of(runs)
    t, data_vars, encoding = _diagnostic_vars(runs, grid, interval)
    if edges is not None:
        data_vars["rho_bin_edges"] = (list(edges.dims), edges.values, dict(edges.attrs))
    data_vars.update(_run_vars(runs, grid))
    ds = xr.Dataset(
        data_vars=data_vars, coords=_coords(runs, grid, t), attrs=_study_attrs(runs, interval)
    )
    if "xyz" in ds.dims:
        ds = ds.assign_coords(xyz=("xyz", np.array(["x", "y", "z"], dtype=object)))
    for name in ("run_path", "config_yaml", "run_attrs"):
        encoding[name] = {"dtype": str, "zlib": True}
    for name in ds.coords:
        if ds[name].dtype.kind == "f":
            encoding[str(name)] = {"_FillValue": None}  # coordinates never miss a value
    return ds, encoding


def _check_engines(runs: list[_Run]) -> None:
    """Refuse runs made by different engines (``engine_id``; none recorded: "unknown")."""
    groups: dict[str, list[Path]] = {}
    for r in runs:
        groups.setdefault(str(r.ds.attrs.get("engine_id", "unknown")), []).append(r.path)
    if len(groups) > 1:
        listing = "; ".join(
            f"{eid}: {len(paths)} run(s), e.g. {paths[0]}" for eid, paths in sorted(groups.items())
        )
        raise ValueError(
            f"runs of different engines cannot be reduced into one study (engine_id {listing}); "
            "rerun them with one engine, or give --allow-mixed-engines"
        )


def reduce_runs(
    run_paths: Iterable[str | os.PathLike[str]],
    out_path: str | os.PathLike[str],
    allow_mixed_engines: bool = False,
) -> xr.Dataset:
    """Reduce run files into the study dataset at ``out_path`` (written atomically).

    Raises ValueError, before writing anything, if no run is given, a file lacks the
    attributes that place it on the grid (``T0``, ``thermostat_kind``, ``tau``), two
    files are the same grid point, the runs differ in resolution (``n_particles``,
    ``n_ngb``, ``dt_max``), output interval or histogram bins, an output time is off
    the common grid, or, unless ``allow_mixed_engines``, the runs were made by different
    engines (attribute ``engine_id``, see :mod:`spinodal.engine.identity`). Returns the dataset
    as written.
    """
    paths = [Path(p) for p in run_paths]
    if not paths:
        raise ValueError("reduce: no run files given")
    runs = [_open(p) for p in paths]
    if not allow_mixed_engines:
        _check_engines(runs)
    ds, encoding = _build(runs)
    with atomic_output(out_path) as tmp:
        ds.to_netcdf(tmp, engine="netcdf4", format="NETCDF4", encoding=encoding)
    return ds


def open_study(path: str | os.PathLike[str] = "results/study.nc") -> xr.Dataset:
    """Load the study dataset written by ``spinodal reduce`` into memory.

    The file is read completely and closed (a study is small: diagnostics only), so the
    workflow may rewrite it while the dataset is in use. Examples::

        import numpy as np
        from spinodal.analysis.study import open_study

        ds = open_study()                                    # results/study.nc
        ds.xi_l.sel(T0=0.8, tau=np.inf)                      # a curve: PT at T0 = 0.8
        ds.xi_l.sel(T0=0.8, tau=1e-2).plot(xscale="log", yscale="log")
        ds.mu_l.sel(T0=0.8).sel(t=1.0, method="nearest")     # a slice across tau
        ds.rho_l.sel(T0=0.8, t=[0.5, 1.0, 2.0]).to_pandas()  # a table: t x tau
        ds.T_l.where(ds.thermostat == "timescale", drop=True) # only the timescale runs
        ds.density_histogram.sel(T0=0.8, tau=10.0, t=1.0)    # one histogram (50 bins)
        ds.attrs["n_particles"], ds.attrs["n_ngb"]           # the resolution
        ds.run_path.sel(T0=0.8, tau=0.0).item()              # run file with snapshots

    ``tau`` is 0 for the scaling thermostat (ST) and ``inf`` for pure thermal runs (PT);
    ``thermostat`` labels them. With several glass seeds there is a ``seed`` dim
    (``ds.xi_l.mean("seed")`` averages the replicas). Grid points without a run hold NaN
    (``ds.run_exists`` tells which exist).
    """
    return xr.load_dataset(path, engine="netcdf4")


def iter_runs(ds: xr.Dataset) -> Iterator[tuple[dict[str, Any], xr.Dataset]]:
    """Yield (point, run) for every grid point holding a run, in coordinate order.

    ``point`` has ``T0``, ``tau``, ``thermostat`` (and ``seed`` with a seed dim); ``run``
    is the dataset selected at that point (dims ``t``, ``rho_bin``, ...).
    """
    seeds = ds["seed"].values.tolist() if "seed" in ds.dims else [None]
    for T0 in ds["T0"].values.tolist():
        for tau in ds["tau"].values.tolist():
            for seed in seeds:
                sel: dict[str, Any] = {"T0": T0, "tau": tau}
                if seed is not None:
                    sel["seed"] = seed
                run = ds.sel(sel)
                if "run_exists" in run and not bool(run["run_exists"]):
                    continue
                label = str(run["thermostat"].item())
                point = {"T0": float(T0), "tau": float(tau), "thermostat": label}
                if seed is not None:
                    point["seed"] = int(seed)
                yield point, run
