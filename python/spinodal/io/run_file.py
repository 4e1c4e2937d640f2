"""NetCDF files: initial conditions, run files, and provenance.

Units convention
----------------
Every quantity is in the reduced units of Pütz & Nielaba (2016): k_b = 1, a = 2, b = 0.5,
box length L = 1. The ``units`` attribute of each variable names its dimension in four
reduced base units, written in UDUNITS syntax: ``length``, ``mass``, ``time`` and
``temperature``; ``"1"`` marks a dimensionless quantity and ``"s"`` real (wall-clock)
seconds. For example a density has ``units = "mass length-3"`` and a specific internal
energy ``"length2 time-2"``. Units and long names of every variable come from the one
table :data:`VARIABLES`.

Initial-condition file
----------------------
Dims ``particle`` and ``xyz`` (3); variables ``pos(particle, xyz)``, ``vel(particle,
xyz)``, ``mass(particle)``, ``u(particle)`` (specific internal energy); global attribute
``box_size`` = (Lx, Ly, Lz); periodic in every direction. Stored as float64.

Run file
--------
- dim ``t``: coordinate ``t(t)`` and the diagnostics, each ``name(t)``, or ``name(t,
  xyz)`` for vectors such as ``momentum``; float64 (int64 for integer counts).
- ``density_histogram(t, rho_bin)``: number of particles in each density bin (int32),
  with ``rho_bin_edges(rho_bin_edge)`` (length n_bins + 1) and the bin centres as the
  coordinate ``rho_bin(rho_bin)``.
- dim ``snapshot``: coordinate ``snapshot(snapshot)`` holding the snapshot times, and
  particle data ``pos(snapshot, particle, xyz)``, ``vel``, ``rho(snapshot, particle)``,
  ``u``, ``T``, ``h``, optionally ``ids(particle)`` (int64). Snapshots are stored as
  float32 to save disk (about 7 significant digits, ample for analysis and figures;
  restart from checkpoints, not from snapshots).
- every variable is compressed with zlib (level 4, shuffle); global attributes hold the
  provenance (see :func:`provenance`).

Files are written through :func:`atomic_output`, so a file at the final path is always
complete.
"""

from __future__ import annotations

import contextlib
import datetime
import errno
import os
import shutil
import socket
import subprocess
from collections.abc import Iterator, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import netCDF4
import numpy as np
import xarray as xr
import yaml

from spinodal import ic_checks
from spinodal.ic_checks import ICError

__all__ = [
    "ICError",
    "InitialConditions",
    "VARIABLES",
    "atomic_output",
    "open_run",
    "provenance",
    "read_initial_conditions",
    "write_initial_conditions",
    "write_run_file",
]

UNITS_CONVENTION = (
    "reduced units of Puetz & Nielaba, PRE 94, 022616 (2016): k_b = 1, a = 2, b = 0.5, "
    "L = 1; units name the reduced base units length, mass, time, temperature; "
    "'1' = dimensionless; 's' = wall-clock seconds"
)

_DENSITY = "mass length-3"
_ENERGY = "mass length2 time-2"

#: name -> (units, long_name) for every variable this module writes.
VARIABLES: dict[str, tuple[str, str]] = {
    # coordinates
    "t": ("time", "simulation time"),
    "snapshot": ("time", "simulation time of the snapshot"),
    "rho_bin": (_DENSITY, "centre of the density-histogram bin"),
    "rho_bin_edges": (_DENSITY, "edges of the density-histogram bins"),
    # particle data (initial conditions and snapshots)
    "pos": ("length", "particle position"),
    "vel": ("length time-1", "particle velocity"),
    "mass": ("mass", "particle mass"),
    "u": ("length2 time-2", "specific internal energy"),
    "rho": (_DENSITY, "SPH density"),
    "T": ("temperature", "temperature"),
    "h": ("length", "smoothing length (kernel support radius)"),
    "ids": ("1", "particle identifier"),
    # diagnostics
    "xi_l": ("length", "mean distance of a liquid particle to the nearest vapour one"),
    "xi_v": ("length", "mean distance of a vapour particle to the nearest liquid one"),
    "mu_l": ("1", "liquid mass fraction M_l / M"),
    "rho_l": (_DENSITY, "median density of the liquid particles"),
    "rho_v": (_DENSITY, "median density of the vapour particles"),
    "T_l": ("temperature", "mean temperature of the liquid particles"),
    "T_v": ("temperature", "mean temperature of the vapour particles"),
    "T_mean": ("temperature", "mean particle temperature"),
    "T_min": ("temperature", "lowest particle temperature"),
    "T_max": ("temperature", "highest particle temperature"),
    "rho_min": (_DENSITY, "lowest particle density"),
    "rho_max": (_DENSITY, "highest particle density"),
    "N_l": ("1", "number of liquid particles"),
    "N_v": ("1", "number of vapour particles"),
    "E_kin": (_ENERGY, "total kinetic energy"),
    "E_int": (_ENERGY, "total internal energy"),
    "E_tot": (_ENERGY, "total energy E_kin + E_int"),
    "E_bath": (_ENERGY, "energy added by the heat bath since t = 0"),
    "momentum": ("mass length time-1", "total momentum"),
    "dt": ("time", "time step at the output time"),
    "step": ("1", "number of time steps taken"),
    "wall_time": ("s", "wall-clock time since the start of the run"),
    # histograms
    "density_histogram": ("1", "number of particles per density bin"),
}

_IC_VARIABLES = tuple(ic_checks.IC_VARIABLES)
_OWN_ATTRS = ("box_size", "Conventions", "units_convention")  # set by this module
_COMPRESSION: dict[str, Any] = {"zlib": True, "complevel": 4, "shuffle": True}


@dataclass(eq=False)
class InitialConditions:
    """Particles in a periodic box: the content of an initial-condition file.

    Arrays are float64: ``pos`` and ``vel`` of shape (N, 3), ``mass`` and ``u``
    (specific internal energy) of shape (N,), ``box`` = (Lx, Ly, Lz). ``attrs`` holds
    the file's other global attributes (not ``box_size``, ``Conventions`` and
    ``units_convention``, which this module writes itself). ``wrapped`` counts the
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


# --------------------------------------------------------------------------------------
# Atomic output


@contextlib.contextmanager
def atomic_output(path: str | os.PathLike[str]) -> Iterator[Path]:
    """Yield a temporary path next to ``path``; move it onto ``path`` on success.

    The temporary file ``.NAME.partial-<pid>`` lives in the same directory (created if
    needed), so the final ``os.replace`` is atomic. On success it is fsynced and renamed;
    if the block raises, it is removed and the exception propagates. A run killed
    outright leaves only the hidden ``.partial`` file, never a file at ``path``.

    A failed write (a full disk, a lost mount; the netCDF library reports these as
    ``RuntimeError: NetCDF: HDF error``) becomes an ``OSError`` naming ``path`` and
    saying that it is unchanged.
    """
    final = Path(path)
    final.parent.mkdir(parents=True, exist_ok=True)
    tmp = final.with_name(f".{final.name}.partial-{os.getpid()}")
    tmp.unlink(missing_ok=True)
    try:
        yield tmp
        if not tmp.exists():
            raise FileNotFoundError(f"{tmp}: the block wrote nothing to the temporary path")
        with open(tmp, "rb") as fh:
            os.fsync(fh.fileno())
        os.replace(tmp, final)
    except (OSError, RuntimeError) as exc:
        failure = _write_failure(exc, final)
        tmp.unlink(missing_ok=True)
        if failure is None:
            raise
        raise failure from exc
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise
    _fsync_directory(final.parent)


_WRITE_ERRNOS = (errno.ENOSPC, errno.EDQUOT, errno.EIO, errno.EROFS, errno.EFBIG)


def _write_failure(exc: BaseException, final: Path) -> OSError | None:
    """A clear OSError for a failed write of ``final``; None for other errors."""
    if isinstance(exc, RuntimeError) and not str(exc).startswith("NetCDF:"):
        return None  # not an I/O failure: let it through as it is
    if isinstance(exc, OSError) and exc.errno not in _WRITE_ERRNOS:
        return None  # e.g. a block that wrote nothing: its own message is clearer
    try:
        free = shutil.disk_usage(final.parent).free  # before the partial file goes
    except OSError:
        free = -1
    full = getattr(exc, "errno", None) in (errno.ENOSPC, errno.EDQUOT) or 0 <= free < 1 << 20
    reason = "no space left on the device" if full else str(getattr(exc, "strerror", None) or exc)
    failure = OSError(
        f"{final}: writing failed ({reason}; {max(free, 0) / 1e6:.1f} MB free in "
        f"{final.parent}); {final} is unchanged"
    )
    failure.errno = errno.ENOSPC if full else getattr(exc, "errno", None) or errno.EIO
    return failure


def _fsync_directory(directory: Path) -> None:
    """Make a rename durable; best effort (not every system allows it)."""
    try:
        fd = os.open(directory, os.O_RDONLY)
    except OSError:
        return
    try:
        os.fsync(fd)
    except OSError:
        pass
    finally:
        os.close(fd)


# --------------------------------------------------------------------------------------
# Initial conditions


def read_initial_conditions(path: str | os.PathLike[str]) -> InitialConditions:
    """Read and check an initial-condition file; wrap positions into the box.

    Raises :class:`ICError` for a missing, empty, truncated or non-netCDF file, a missing
    variable or ``box_size`` attribute, wrong dims or shapes, non-finite or missing
    values, non-positive masses or box sizes, and coincident particles (the checks are in
    :mod:`spinodal.ic_checks`). Positions outside the box are wrapped into it and counted
    in ``wrapped``.
    """
    name = str(path)
    if not Path(path).is_file():
        raise ICError(f"{name}: file not found")
    if Path(path).stat().st_size == 0:
        raise ICError(f"{name}: empty file (0 bytes), not a netCDF file")
    try:
        ds = netCDF4.Dataset(name, "r")
    except OSError as exc:
        raise ICError(f"{name}: not a readable netCDF file ({exc})") from None
    try:
        with ds:
            dims = ic_checks.check_file_variables(ds, name)
            arrays = {v: _read_float(ds, v) for v in _IC_VARIABLES}
            box = ic_checks.check_box(ds.getncattr("box_size"), name)
            attrs = {k: _plain(ds.getncattr(k)) for k in ds.ncattrs() if k not in _OWN_ATTRS}
    except (OSError, RuntimeError) as exc:
        # The netCDF library reports a file cut short as an error reading its data.
        raise ICError(f"{name}: truncated or damaged netCDF file ({exc})") from None
    ic_checks.check_arrays(arrays, name)
    ic_checks.check_dims(dims, name)
    ic = InitialConditions(box=box, attrs=attrs, **arrays)
    ic.pos, ic.wrapped = ic_checks.wrap_into_box(ic.pos, ic.box, name)
    return ic


def _read_float(ds: netCDF4.Dataset, var: str) -> np.ndarray:
    data = ds.variables[var][...]
    return np.ma.filled(np.ma.asarray(data, dtype=np.float64), np.nan)


def write_initial_conditions(path: str | os.PathLike[str], ic: InitialConditions) -> None:
    """Write ``ic`` in the initial-condition schema (float64), atomically.

    The arrays are checked as on reading; ``ic.attrs`` become global attributes.
    """
    name = str(path)
    arrays = {v: np.asarray(getattr(ic, v), dtype=np.float64) for v in _IC_VARIABLES}
    ic_checks.check_arrays(arrays, name)
    box = ic_checks.check_box(ic.box, name)
    ic_checks.wrap_into_box(arrays["pos"], box, name)  # refuses coincident particles
    with atomic_output(path) as tmp, netCDF4.Dataset(tmp, "w", format="NETCDF4") as ds:
        ds.createDimension("particle", arrays["mass"].shape[0])
        ds.createDimension("xyz", 3)
        for var in _IC_VARIABLES:
            dims = ("particle", "xyz") if arrays[var].ndim == 2 else ("particle",)
            _write_variable(ds, var, arrays[var], dims, "f8")
        _set_attrs(ds, {"Conventions": "CF-1.8", "units_convention": UNITS_CONVENTION})
        _set_attrs(ds, {k: v for k, v in ic.attrs.items() if k not in _OWN_ATTRS})
        ds.setncattr("box_size", box)


# --------------------------------------------------------------------------------------
# Run file


def write_run_file(
    path: str | os.PathLike[str],
    *,
    times: np.ndarray,
    diagnostics: Mapping[str, np.ndarray],
    histogram_edges: np.ndarray,
    histograms: np.ndarray,
    snapshot_times: np.ndarray,
    snapshots: Mapping[str, np.ndarray],
    attrs: Mapping[str, Any],
) -> None:
    """Write one run's results (layout in the module docstring), atomically.

    ``diagnostics`` maps names in :data:`VARIABLES` to arrays of shape (n_t,) or
    (n_t, 3); ``histograms`` has shape (n_t, n_bins) and holds particle counts,
    ``histogram_edges`` shape (n_bins + 1,). ``snapshots`` maps ``pos``/``vel`` to
    (n_snap, N, 3), ``rho``/``u``/``T``/``h`` to (n_snap, N) and optionally ``ids`` to
    (N,). ``attrs`` become global attributes (see :func:`provenance`). Raises
    ValueError, before touching the disk, for unknown names or inconsistent shapes.
    """
    times = _vector("times", times)
    n_t = times.shape[0]
    diags = {k: _diagnostic(k, v, n_t) for k, v in diagnostics.items()}
    edges = _vector("histogram_edges", histogram_edges)
    if edges.shape[0] < 2 or np.any(np.diff(edges) <= 0):
        raise ValueError("histogram_edges: need at least 2 strictly increasing edges")
    counts = _counts(histograms, n_t, edges.shape[0] - 1)
    snap_t = _vector("snapshot_times", snapshot_times)
    snaps, n_particles = _snapshot_arrays(snapshots, snap_t.shape[0])
    global_attrs = {"Conventions": "CF-1.8", "units_convention": UNITS_CONVENTION}
    global_attrs.update(attrs)

    with atomic_output(path) as tmp, netCDF4.Dataset(tmp, "w", format="NETCDF4") as ds:
        ds.createDimension("t", n_t)
        ds.createDimension("xyz", 3)
        ds.createDimension("rho_bin", counts.shape[1])
        ds.createDimension("rho_bin_edge", edges.shape[0])
        ds.createDimension("snapshot", snap_t.shape[0])
        if n_particles is not None:
            ds.createDimension("particle", n_particles)
        _write_variable(ds, "t", times, ("t",), "f8")
        for key, value in diags.items():
            dims = ("t",) if value.ndim == 1 else ("t", "xyz")
            _write_variable(ds, key, value, dims, value.dtype.str[1:])
        centres = 0.5 * (edges[1:] + edges[:-1])
        _write_variable(ds, "rho_bin", centres, ("rho_bin",), "f8")
        _write_variable(ds, "rho_bin_edges", edges, ("rho_bin_edge",), "f8")
        _write_variable(ds, "density_histogram", counts, ("t", "rho_bin"), "i4")
        _write_variable(ds, "snapshot", snap_t, ("snapshot",), "f8")
        for key, value in snaps.items():
            if key == "ids":
                _write_variable(ds, key, value, ("particle",), "i8")
            elif key == "mass":
                _write_variable(ds, key, value, ("particle",), "f8")
            else:
                dims = ("snapshot", "particle", "xyz")[: value.ndim]
                _write_variable(ds, key, value, dims, "f4")
        _set_attrs(ds, global_attrs)


_MAX_CHUNK_PARTICLES = 1 << 18
_SNAPSHOT_NDIM = {"pos": 3, "vel": 3, "rho": 2, "u": 2, "T": 2, "h": 2, "ids": 1, "mass": 1}
_PER_PARTICLE = ("ids", "mass")  # one value per particle, not per snapshot


def _vector(label: str, value: Any) -> np.ndarray:
    arr = np.asarray(value, dtype=np.float64)
    if arr.ndim != 1:
        raise ValueError(f"{label}: must be one-dimensional (got shape {arr.shape})")
    return arr


def _diagnostic(key: str, value: Any, n_t: int) -> np.ndarray:
    if key not in VARIABLES:
        raise ValueError(f"diagnostics: no units for {key!r}; add it to spinodal.io.VARIABLES")
    arr = np.asarray(value)
    if arr.shape not in ((n_t,), (n_t, 3)):
        raise ValueError(
            f"diagnostics[{key!r}]: shape {arr.shape}, expected ({n_t},) or ({n_t}, 3)"
        )
    if np.issubdtype(arr.dtype, np.integer):
        return arr.astype(np.int64)
    return arr.astype(np.float64)


def _counts(value: Any, n_t: int, n_bins: int) -> np.ndarray:
    arr = np.asarray(value)
    if arr.shape != (n_t, n_bins):
        raise ValueError(f"histograms: shape {arr.shape}, expected ({n_t}, {n_bins})")
    if arr.size and (np.any(arr < 0) or np.any(arr != np.round(arr))):
        raise ValueError("histograms: must hold particle counts (integers >= 0)")
    return arr.astype(np.int32)


def _snapshot_arrays(
    snapshots: Mapping[str, Any], n_snap: int
) -> tuple[dict[str, np.ndarray], int | None]:
    """Checked snapshot arrays and the particle number (None without snapshots)."""
    arrays = {key: np.asarray(value) for key, value in snapshots.items()}
    for key in arrays:
        if key not in _SNAPSHOT_NDIM:
            known = ", ".join(_SNAPSHOT_NDIM)
            raise ValueError(f"snapshots: unknown variable {key!r} (known: {known})")
    if n_snap > 0 and not arrays:
        raise ValueError(f"snapshots: {n_snap} snapshot times but no snapshot arrays")
    n = None
    for key, arr in arrays.items():
        axis = 0 if key in _PER_PARTICLE else 1
        if arr.ndim > axis:
            n = int(arr.shape[axis])
            break
    for key, arr in arrays.items():
        expected = {1: (n,), 2: (n_snap, n), 3: (n_snap, n, 3)}[_SNAPSHOT_NDIM[key]]
        if arr.shape != expected:
            raise ValueError(
                f"snapshots[{key!r}]: shape {arr.shape}, expected {expected} "
                f"(n_snapshots = {n_snap}, N = {n})"
            )
        if key == "ids":
            if not np.issubdtype(arr.dtype, np.integer):
                raise ValueError("snapshots['ids']: must be integers")
            arrays[key] = arr.astype(np.int64)
        elif key == "mass":
            arrays[key] = arr.astype(np.float64)  # masses exactly, for rendering and sums
        else:
            arrays[key] = arr.astype(np.float32)
    return arrays, n


def _write_variable(
    ds: netCDF4.Dataset, key: str, value: np.ndarray, dims: tuple[str, ...], dtype: str
) -> None:
    """One compressed variable with its units and long_name from VARIABLES."""
    units, long_name = VARIABLES[key]
    chunks = None
    if value.size > 0 and all(ds.dimensions[d].size > 0 for d in dims):
        # one chunk per snapshot (or the whole array): a snapshot reads contiguously
        sizes = [ds.dimensions[d].size for d in dims]
        if dims[0] == "snapshot" and len(dims) > 1:
            sizes[0] = 1
            sizes[1] = min(sizes[1], _MAX_CHUNK_PARTICLES)
        chunks = sizes
    var = ds.createVariable(key, dtype, dims, fill_value=False, chunksizes=chunks, **_COMPRESSION)
    var.units = units
    var.long_name = long_name
    if value.size > 0:
        var[...] = value


def _attr_value(key: str, value: Any) -> Any:
    """A netCDF attribute value: str, number, or numeric array; dicts become YAML."""
    if isinstance(value, bool | np.bool_):
        return int(value)
    if isinstance(value, str | int | float | np.integer | np.floating):
        return value
    if isinstance(value, Mapping):
        return yaml.safe_dump(_plain(dict(value)), sort_keys=False)
    if isinstance(value, list | tuple | np.ndarray):
        arr = np.asarray(value)
        if arr.size and np.issubdtype(arr.dtype, np.number):
            return arr
        return yaml.safe_dump(_plain(list(value)), default_flow_style=True).strip()
    raise TypeError(
        f"attribute {key!r}: cannot store {type(value).__name__} "
        "(use a str, a number, a list of numbers or a dict)"
    )


def _set_attrs(ds: netCDF4.Dataset, attrs: Mapping[str, Any]) -> None:
    for key, value in attrs.items():
        ds.setncattr(key, _attr_value(key, value))


def _plain(value: Any) -> Any:
    """numpy scalars and arrays as Python numbers and lists (for attrs and YAML)."""
    if isinstance(value, np.ndarray):
        return value.tolist() if value.ndim else value.item()
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, Mapping):
        return {k: _plain(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [_plain(v) for v in value]
    return value


def open_run(path: str | os.PathLike[str]) -> xr.Dataset:
    """Open a run file with xarray (lazily; close it or use ``with``)."""
    return xr.open_dataset(path)


# --------------------------------------------------------------------------------------
# Provenance


def provenance(
    config_yaml: str,
    engine_info: Mapping[str, str],
    wall_time_s: float,
    threads: int,
    ranks: int = 1,
) -> dict[str, str | float | int]:
    """Global attributes recording how a run file was made.

    Keys: ``spinodal_version``, ``git_commit`` (commit of the source tree, with
    ``-dirty`` appended when tracked files are modified, or ``"unknown"``: the one the
    engine was built from when ``engine_info`` has it, see :mod:`spinodal.identity`),
    ``engine_<key>`` for each item of ``engine_info`` (id, source_hash, compiler, ...),
    ``config_yaml``, ``wall_time_s``, ``threads``, ``ranks``, ``hostname`` and
    ``created`` (ISO 8601, UTC).
    """
    from spinodal import __version__

    info: dict[str, str | float | int] = {
        "spinodal_version": __version__,
        # An installed package lies outside the checkout; the engine knows its commit.
        "git_commit": str(engine_info.get("git_commit") or _git_commit()),
    }
    info.update({f"engine_{k}": str(v) for k, v in engine_info.items()})
    info.update(
        {
            "config_yaml": config_yaml,
            "wall_time_s": float(wall_time_s),
            "threads": int(threads),
            "ranks": int(ranks),
            "hostname": socket.gethostname(),
            "created": datetime.datetime.now(datetime.UTC).strftime("%Y-%m-%dT%H:%M:%SZ"),
        }
    )
    return info


def _git(*args: str) -> subprocess.CompletedProcess[str]:
    here = Path(__file__).resolve().parent
    return subprocess.run(  # noqa: S603 (fixed arguments)
        ["git", "-C", str(here), *args],  # noqa: S607
        capture_output=True,
        text=True,
        timeout=10,
        check=False,
    )


def _git_commit() -> str:
    """HEAD of the repository holding this source file, or "unknown"; never fails."""
    try:
        tracked = _git("ls-files", "--error-unmatch", Path(__file__).name)
        head = _git("rev-parse", "HEAD")
        if tracked.returncode != 0 or head.returncode != 0:
            return "unknown"
        commit = head.stdout.strip()
        status = _git("status", "--porcelain", "--untracked-files=no")
        if status.returncode == 0 and status.stdout.strip():
            commit += "-dirty"
        return commit
    except (OSError, subprocess.SubprocessError):
        return "unknown"
