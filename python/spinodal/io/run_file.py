"""Run files: one run's diagnostics, histograms and snapshots in one netCDF file.

Layout
------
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
- units and long names from :data:`spinodal.io.schema.VARIABLES`; global attributes hold
  the provenance (see :func:`spinodal.io.provenance.provenance`).

Files are written through :func:`spinodal.io.atomic.atomic_output`, so a file at the
final path is always complete.
"""

from __future__ import annotations

import os
from collections.abc import Mapping
from typing import Any

import netCDF4
import numpy as np
import xarray as xr

from spinodal.io.atomic import atomic_output
from spinodal.io.schema import UNITS_CONVENTION, VARIABLES, set_attrs, write_variable

__all__ = ["open_run", "write_run_file"]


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
        write_variable(ds, "t", times, ("t",), "f8")
        for key, value in diags.items():
            dims = ("t",) if value.ndim == 1 else ("t", "xyz")
            write_variable(ds, key, value, dims, value.dtype.str[1:])
        centres = 0.5 * (edges[1:] + edges[:-1])
        write_variable(ds, "rho_bin", centres, ("rho_bin",), "f8")
        write_variable(ds, "rho_bin_edges", edges, ("rho_bin_edge",), "f8")
        write_variable(ds, "density_histogram", counts, ("t", "rho_bin"), "i4")
        write_variable(ds, "snapshot", snap_t, ("snapshot",), "f8")
        for key, value in snaps.items():
            if key == "ids":
                write_variable(ds, key, value, ("particle",), "i8")
            elif key == "mass":
                write_variable(ds, key, value, ("particle",), "f8")
            else:
                dims = ("snapshot", "particle", "xyz")[: value.ndim]
                write_variable(ds, key, value, dims, "f4")
        set_attrs(ds, global_attrs)


_SNAPSHOT_NDIM = {"pos": 3, "vel": 3, "rho": 2, "u": 2, "T": 2, "h": 2, "ids": 1, "mass": 1}
_PER_PARTICLE = ("ids", "mass")  # one value per particle, not per snapshot


def _vector(label: str, value: Any) -> np.ndarray:
    arr = np.asarray(value, dtype=np.float64)
    if arr.ndim != 1:
        raise ValueError(f"{label}: must be one-dimensional (got shape {arr.shape})")
    return arr


def _diagnostic(key: str, value: Any, n_t: int) -> np.ndarray:
    if key not in VARIABLES:
        raise ValueError(
            f"diagnostics: no units for {key!r}; add it to spinodal.io.schema.VARIABLES"
        )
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


def open_run(path: str | os.PathLike[str]) -> xr.Dataset:
    """Open a run file with xarray (lazily; close it or use ``with``)."""
    return xr.open_dataset(path)
