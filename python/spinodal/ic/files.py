"""Initial-condition files: read (checked, wrapped into the box) and write, atomically.

Layout: dims ``particle`` and ``xyz`` (3); variables ``pos(particle, xyz)``,
``vel(particle, xyz)``, ``mass(particle)``, ``u(particle)`` (specific internal energy);
global attribute ``box_size`` = (Lx, Ly, Lz); periodic in every direction. Stored as
float64, with the units of :data:`spinodal.io.schema.VARIABLES`.
"""

from __future__ import annotations

import os
from pathlib import Path

import netCDF4
import numpy as np

from spinodal.ic import checks
from spinodal.ic.checks import ICError
from spinodal.ic.conditions import InitialConditions
from spinodal.io.atomic import atomic_output
from spinodal.io.schema import (
    IC_VARIABLES,
    OWN_ATTRS,
    UNITS_CONVENTION,
    plain,
    set_attrs,
    write_variable,
)

__all__ = ["ICError", "read_initial_conditions", "write_initial_conditions"]


def read_initial_conditions(path: str | os.PathLike[str]) -> InitialConditions:
    """Read and check an initial-condition file; wrap positions into the box.

    Raises :class:`ICError` for a missing, empty, truncated or non-netCDF file, a missing
    variable or ``box_size`` attribute, wrong dims or shapes, non-finite or missing
    values, non-positive masses or box sizes, and coincident particles (the checks are in
    :mod:`spinodal.ic.checks`). Positions outside the box are wrapped into it and counted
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
            dims = checks.check_file_variables(ds, name)
            arrays = {v: _read_float(ds, v) for v in IC_VARIABLES}
            box = checks.check_box(ds.getncattr("box_size"), name)
            attrs = {k: plain(ds.getncattr(k)) for k in ds.ncattrs() if k not in OWN_ATTRS}
    except (OSError, RuntimeError) as exc:
        # The netCDF library reports a file cut short as an error reading its data.
        raise ICError(f"{name}: truncated or damaged netCDF file ({exc})") from None
    checks.check_arrays(arrays, name)
    checks.check_dims(dims, name)
    ic = InitialConditions(box=box, attrs=attrs, **arrays)
    ic.pos, ic.wrapped = checks.wrap_into_box(ic.pos, ic.box, name)
    return ic


def _read_float(ds: netCDF4.Dataset, var: str) -> np.ndarray:
    data = ds.variables[var][...]
    return np.ma.filled(np.ma.asarray(data, dtype=np.float64), np.nan)


def write_initial_conditions(path: str | os.PathLike[str], ic: InitialConditions) -> None:
    """Write ``ic`` in the initial-condition schema (float64), atomically.

    The arrays are checked as on reading; ``ic.attrs`` become global attributes.
    """
    name = str(path)
    arrays = {v: np.asarray(getattr(ic, v), dtype=np.float64) for v in IC_VARIABLES}
    checks.check_arrays(arrays, name)
    box = checks.check_box(ic.box, name)
    checks.wrap_into_box(arrays["pos"], box, name)  # refuses coincident particles
    with atomic_output(path) as tmp, netCDF4.Dataset(tmp, "w", format="NETCDF4") as ds:
        ds.createDimension("particle", arrays["mass"].shape[0])
        ds.createDimension("xyz", 3)
        for var in IC_VARIABLES:
            dims = ("particle", "xyz") if arrays[var].ndim == 2 else ("particle",)
            write_variable(ds, var, arrays[var], dims, "f8")
        set_attrs(ds, {"Conventions": "CF-1.8", "units_convention": UNITS_CONVENTION})
        set_attrs(ds, {k: v for k, v in ic.attrs.items() if k not in OWN_ATTRS})
        ds.setncattr("box_size", box)
