"""The file variables, declared once: units, long names and how they are written.

Units convention
----------------
Every quantity is in the reduced units of Pütz & Nielaba (2016): k_b = 1, a = 2, b = 0.5,
box length L = 1. The ``units`` attribute of each variable names its dimension in four
reduced base units, written in UDUNITS syntax: ``length``, ``mass``, ``time`` and
``temperature``; ``"1"`` marks a dimensionless quantity and ``"s"`` real (wall-clock)
seconds. For example a density has ``units = "mass length-3"`` and a specific internal
energy ``"length2 time-2"``. Units and long names of every variable come from the one
table :data:`VARIABLES`; the initial-condition schema is :data:`IC_VARIABLES`.

Every variable is compressed with zlib (level 4, shuffle) by :func:`write_variable`.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import netCDF4
import numpy as np
import yaml

__all__ = [
    "IC_VARIABLES",
    "OWN_ATTRS",
    "UNITS_CONVENTION",
    "VARIABLES",
    "attr_value",
    "plain",
    "set_attrs",
    "write_variable",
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

#: The variables of the initial-condition schema and their dimensions.
IC_VARIABLES: dict[str, tuple[str, ...]] = {
    "pos": ("particle", "xyz"),
    "vel": ("particle", "xyz"),
    "mass": ("particle",),
    "u": ("particle",),
}

#: Global attributes the writers set themselves (never copied from a file's attrs).
OWN_ATTRS = ("box_size", "Conventions", "units_convention")
_COMPRESSION: dict[str, Any] = {"zlib": True, "complevel": 4, "shuffle": True}
_MAX_CHUNK_PARTICLES = 1 << 18


def write_variable(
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


def attr_value(key: str, value: Any) -> Any:
    """A netCDF attribute value: str, number, or numeric array; dicts become YAML."""
    if isinstance(value, bool | np.bool_):
        return int(value)
    if isinstance(value, str | int | float | np.integer | np.floating):
        return value
    if isinstance(value, Mapping):
        return yaml.safe_dump(plain(dict(value)), sort_keys=False)
    if isinstance(value, list | tuple | np.ndarray):
        arr = np.asarray(value)
        if arr.size and np.issubdtype(arr.dtype, np.number):
            return arr
        return yaml.safe_dump(plain(list(value)), default_flow_style=True).strip()
    raise TypeError(
        f"attribute {key!r}: cannot store {type(value).__name__} "
        "(use a str, a number, a list of numbers or a dict)"
    )


def set_attrs(ds: netCDF4.Dataset, attrs: Mapping[str, Any]) -> None:
    for key, value in attrs.items():
        ds.setncattr(key, attr_value(key, value))


def plain(value: Any) -> Any:
    """numpy scalars and arrays as Python numbers and lists (for attrs and YAML)."""
    if isinstance(value, np.ndarray):
        return value.tolist() if value.ndim else value.item()
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, Mapping):
        return {k: plain(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [plain(v) for v in value]
    return value
