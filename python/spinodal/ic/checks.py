"""Checks of initial conditions: everything a bad IC file can get wrong, in one place.

Two stages, both before any work:

- :func:`check_file_variables`, :func:`check_arrays`, :func:`check_dims`,
  :func:`check_box` and :func:`wrap_into_box` (called by
  :func:`spinodal.ic.files.read_initial_conditions` and
  :func:`~spinodal.ic.files.write_initial_conditions`): the schema (dims, shapes, ``box_size``),
  finite values, masses > 0, particles inside the box (wrapped, and counted), no two
  particles at exactly the same position. These need only the file.
- :func:`check_for_run` (called by :class:`spinodal.run.driver.Run`): what depends on the run
  configuration: N >= sph.n_ngb, the SPH density at t = 0 below 1/b, and T > 0 at t = 0.

The SPH density at t = 0 is the engine's own (the same kernel, h solve and neighbour
criterion as the run), computed by building an ideal-gas :class:`_engine.Simulation` with
every force module off: the density does not depend on the equation of state, so this is
bit for bit the density the run starts with, at the cost of one density pass.

Temperature: T = (u + a rho) / k_b (eq. 13) must be > 0 at t = 0. A quench
(``quench.T0``) sets every particle's T at t = 0 and so overwrites u; a u giving T <= 0
is then not refused, since the run never uses it: :func:`check_for_run` returns initial
conditions whose u is the quench's, so that the engine (which itself refuses T <= 0) can
start. Non-finite values are refused in every case: they are a broken file, not a
mismatch with the configuration.

Every error is an :class:`ICError` (a ``ValueError``, reported by the command line as one
line, exit status 2) naming the file, the variable, the particle index and the value.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping
from typing import TYPE_CHECKING, Any

import numpy as np

from spinodal.io.schema import IC_VARIABLES

if TYPE_CHECKING:
    import netCDF4

    from spinodal.config.model import RunConfig
    from spinodal.ic.conditions import InitialConditions

__all__ = [
    "ICError",
    "check_arrays",
    "check_box",
    "check_dims",
    "check_file_variables",
    "check_for_run",
    "wrap_into_box",
]


class ICError(ValueError):
    """An initial-condition file was refused; the message names the file and problem."""


def num(value: Any) -> str:
    """A value as a plain number in a message (``-0.25``, not ``np.float64(-0.25)``)."""
    return f"{float(value):.10g}"


# --------------------------------------------------------------------------------------
# The file alone


def check_file_variables(ds: netCDF4.Dataset, name: str) -> dict[str, tuple[str, ...]]:
    """Every schema variable present and numeric, ``box_size`` present; returns the dims."""
    missing = [v for v in IC_VARIABLES if v not in ds.variables]
    if missing:
        raise ICError(f"{name}: missing variable(s) {', '.join(missing)}")
    if "box_size" not in ds.ncattrs():
        raise ICError(f"{name}: missing global attribute box_size = (Lx, Ly, Lz)")
    for var in IC_VARIABLES:
        dtype = ds.variables[var].dtype
        if not np.issubdtype(dtype, np.number):
            raise ICError(f"{name}: variable {var} is not numeric (dtype {dtype})")
    return {var: tuple(ds.variables[var].dimensions) for var in IC_VARIABLES}


def check_dims(dims: Mapping[str, tuple[str, ...]], name: str) -> None:
    """The schema's dimension names (after the shapes, whose message says more).

    Names matter: an (xyz, particle) array of 3 particles has the right shape.
    """
    for var, expected in IC_VARIABLES.items():
        if tuple(dims[var]) != expected:
            raise ICError(
                f"{name}: variable {var} has dims ({', '.join(dims[var])}), "
                f"expected ({', '.join(expected)})"
            )


def check_box(value: Any, name: str) -> np.ndarray:
    """``box_size`` as three finite positive float64 numbers."""
    try:
        box = np.asarray(value, dtype=np.float64).reshape(-1)
    except (TypeError, ValueError):
        raise ICError(f"{name}: box_size must be 3 numbers (got {value!r})") from None
    if box.shape != (3,):
        shown = box.tolist() if box.size < 10 else f"{box.size} values"
        raise ICError(f"{name}: box_size must be 3 numbers (Lx, Ly, Lz) (got {shown})")
    if not (np.all(np.isfinite(box)) and np.all(box > 0)):
        shown = ", ".join(num(x) for x in box)
        raise ICError(f"{name}: box_size must be finite and > 0 (got ({shown}))")
    return box


def check_arrays(arrays: Mapping[str, np.ndarray], name: str) -> None:
    """Shapes, at least one particle, finite values and positive masses."""
    mass_shape = np.shape(arrays["mass"])
    if len(mass_shape) != 1:
        raise ICError(f"{name}: variable mass has shape {mass_shape}, expected (N,) (dim particle)")
    n = mass_shape[0]
    for var, shape in {"pos": (n, 3), "vel": (n, 3), "u": (n,)}.items():
        got = np.shape(arrays[var])
        if got != shape:
            dims = "(particle, xyz = 3)" if len(shape) == 2 else "(particle)"
            raise ICError(
                f"{name}: variable {var} has shape {got}, expected {shape} "
                f"with dims {dims}, N = {n} from mass"
            )
    if n == 0:
        raise ICError(f"{name}: no particles (dim particle has length 0)")
    for var in IC_VARIABLES:
        bad = ~np.isfinite(arrays[var])
        if bad.any():
            first = tuple(int(i) for i in np.argwhere(bad)[0])
            where = ", ".join(str(i) for i in first)
            raise ICError(
                f"{name}: variable {var} has {int(bad.sum())} non-finite or missing "
                f"value(s), the first {var}[{where}] = {num(arrays[var][first])} "
                f"(particle {first[0]})"
            )
    mass = arrays["mass"]
    if np.any(mass <= 0):
        i = int(np.argmax(mass <= 0))
        count = int(np.sum(mass <= 0))
        raise ICError(
            f"{name}: masses must be > 0: mass[{i}] = {num(mass[i])} "
            f"({count} particle(s) with mass <= 0)"
        )


def wrap_into_box(pos: np.ndarray, box: np.ndarray, name: str) -> tuple[np.ndarray, int]:
    """Positions mapped periodically into [0, L), and how many were outside.

    Refuses two particles at exactly the same position (after wrapping): SPH exerts no
    force between them (the kernel gradient vanishes at r = 0), so they move as one
    doubled particle; such a file is a mistake (a duplicated row, a lattice written
    twice), not a scene.
    """
    outside = np.any((pos < 0) | (pos >= box), axis=1)
    wrapped = np.mod(pos, box)
    wrapped = np.where(wrapped >= box, wrapped - box, wrapped)  # mod may round up to L
    order = np.lexsort(wrapped.T[::-1])
    sorted_pos = wrapped[order]
    same = np.all(sorted_pos[1:] == sorted_pos[:-1], axis=1)
    if same.any():
        k = int(np.argmax(same))
        i, j = sorted(int(x) for x in order[k : k + 2])
        where = ", ".join(num(x) for x in wrapped[i])
        raise ICError(
            f"{name}: particles {i} and {j} are at exactly the same position ({where}) "
            f"({int(same.sum())} coincident pair(s)); SPH cannot separate them"
        )
    return wrapped, int(outside.sum())


# --------------------------------------------------------------------------------------
# The file against the run configuration


def check_for_run(ic: InitialConditions, config: RunConfig, name: str) -> InitialConditions:
    """Refuse initial conditions the run cannot start from; return what it starts from.

    Checks N >= sph.n_ngb, then, with the SPH density rho at t = 0, rho < 1/b and
    T = (u + a rho) / k_b > 0 for every particle. With a quench the returned initial
    conditions carry the quench's u where the file's would give T <= 0 (see the module
    docstring); otherwise ``ic`` itself is returned.
    """
    n_ngb = config.sph.n_ngb
    if ic.n < n_ngb:
        raise ICError(
            f"{name}: N = {ic.n} particles, fewer than sph.n_ngb = {n_ngb} neighbours "
            "(give more particles or a smaller sph.n_ngb)"
        )
    rho = sph_density(ic, n_ngb, config.threads, name)
    a, b, k_b = config.eos.a, config.eos.b, config.eos.k_b
    if b > 0 and np.any(rho >= 1.0 / b):
        i = int(np.argmax(rho))
        raise ICError(
            f"{name}: SPH density at t = 0 rho[{i}] = {num(rho[i])} >= 1/b = {num(1.0 / b)} "
            f"(eos.b = {num(b)}), where the van der Waals pressure diverges "
            f"({int(np.sum(rho >= 1.0 / b))} particle(s))"
        )
    T = (ic.u + a * rho) / k_b
    if np.all(T > 0):
        return ic
    if config.quench is not None:
        # The quench sets T = quench.T0 at t = 0: the file's u is never used.
        return dataclasses.replace(ic, u=k_b * config.quench.T0 - a * rho)
    i = int(np.argmin(T))
    raise ICError(
        f"{name}: u[{i}] = {num(ic.u[i])} gives T = (u + a rho)/k_b = {num(T[i])} <= 0 "
        f"at the SPH density rho[{i}] = {num(rho[i])} at t = 0 (eos.a = {num(a)}, "
        f"eos.k_b = {num(k_b)}; {int(np.sum(T <= 0))} particle(s)); "
        "set quench.T0 to start from a temperature instead"
    )


def sph_density(ic: InitialConditions, n_ngb: int, threads: int, name: str) -> np.ndarray:
    """The engine's SPH density of ``ic`` at t = 0, in the order of the file."""
    from spinodal import _engine

    p = _engine.Params()
    p.a, p.b, p.k_b = 0.0, 0.0, 1.0  # an ideal gas: no EOS failure can hide the density
    p.n_ngb, p.threads = n_ngb, threads
    p.thermostat = _engine.ThermostatKind.none
    p.momentum = p.viscosity = p.conduction = False
    try:
        sim = _engine.Simulation(ic.pos, ic.vel, ic.mass, np.ones(ic.n), ic.box, p)
    except _engine.NumericalError as exc:
        raise ICError(f"{name}: no SPH density at t = 0 with sph.n_ngb = {n_ngb}: {exc}") from None
    rho = np.empty(ic.n)
    rho[np.asarray(sim.ids)] = np.asarray(sim.rho)
    return rho
