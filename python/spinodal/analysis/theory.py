"""Van der Waals theory in reduced units: equations of state, spinodal and binodal.

Pütz & Nielaba, Phys. Rev. E 94, 022616 (2016), eqs. (12) and (13):

    P(rho, T) = rho k_b T / (1 - b rho) - a rho^2          (12, thermal EOS)
    u(rho, T) = k_b T - a rho                              (13, caloric EOS)

with reduced constants k_b = 1, a = 2.0, b = 0.5 (the defaults below).  All
quantities are per unit mass (u is the specific internal energy), so c_v = k_b.

Both equations follow from the Helmholtz free energy per unit mass

    f(rho, T) = -k_b T ln(1/rho - b) - a rho + g(T),

where g(T) depends on T only (g = -k_b T ln T + const gives u = k_b T - a rho).
Indeed P = rho^2 (df/drho)_T gives eq. (12).  The chemical potential per unit mass
(the specific Gibbs energy) is mu = f + P/rho; the term g(T) is the same for both
phases at one temperature, so it cancels in the Maxwell construction and is
dropped here:

    mu(rho, T) = -k_b T ln(1/rho - b) + k_b T / (1 - b rho) - 2 a rho.

Critical point: T_c = 8a/(27 b k_b), rho_c = 1/(3b), P_c = a/(27 b^2), i.e.
(32/27, 2/3, 8/27) for the paper's constants.

- Spinodal: (dP/drho)_T = k_b T/(1 - b rho)^2 - 2 a rho = 0, i.e.
  k_b T = 2 a rho (1 - b rho)^2; one root on each side of rho_c for T < T_c.
- Binodal (coexistence): equal pressure and equal chemical potential in the two
  phases (Maxwell's equal-area construction).  It is solved as a one-dimensional,
  bracketed root search in the pressure: for a trial pressure between the two
  spinodal pressures the vapour and liquid branches of the isotherm give one density
  each, and mu_l - mu_v decreases monotonically with the pressure (Gibbs-Duhem,
  d(mu_l - mu_v)/dP = 1/rho_l - 1/rho_v < 0), so the root is unique and bracketed.
- Adiabatic sound speed: with c_v = k_b, adiabats obey T (1/rho - b) = const and
  c_s^2 = (dP/drho)_s = 2 k_b T/(1 - b rho)^2 - 2 a rho, negative inside the
  adiabatic spinodal.

Densities must lie in 0 < rho < 1/b; rho = 1/b is the covolume singularity.
"""

from __future__ import annotations

import numpy as np
import numpy.typing as npt
from scipy.optimize import brentq

A_DEFAULT = 2.0
B_DEFAULT = 0.5
KB_DEFAULT = 1.0

FloatOrArray = float | np.ndarray

# Relative tolerance on P and mu used to accept a binodal solution.
_BINODAL_RTOL = 1e-9
# Below this reduced distance t = 1 - T/T_c the binodal uses its critical expansion:
# there the expansion's truncation error (~0.15 t^2 < 2e-10) beats the round-off of
# the numerical construction (~1e-10 at t = 3e-5, growing like 1/t closer to T_c).
_NEAR_CRITICAL = 3e-5

__all__ = [
    "critical_point",
    "vdw_pressure",
    "vdw_dp_drho",
    "vdw_internal_energy",
    "vdw_temperature",
    "vdw_chemical_potential",
    "adiabatic_sound_speed_sq",
    "spinodal",
    "binodal",
    "spinodal_curve",
    "binodal_curve",
]


def critical_point(
    a: float = A_DEFAULT, b: float = B_DEFAULT, k_b: float = KB_DEFAULT
) -> tuple[float, float, float]:
    """Critical point (T_c, rho_c, P_c) of the vdW fluid, eq. (12).

    T_c = 8a/(27 b k_b), rho_c = 1/(3b), P_c = a/(27 b^2), where both
    (dP/drho)_T and (d^2P/drho^2)_T vanish.
    """
    return 8.0 * a / (27.0 * b * k_b), 1.0 / (3.0 * b), a / (27.0 * b * b)


def vdw_pressure(
    rho: npt.ArrayLike,
    T: npt.ArrayLike,
    a: float = A_DEFAULT,
    b: float = B_DEFAULT,
    k_b: float = KB_DEFAULT,
) -> FloatOrArray:
    """Pressure P = rho k_b T/(1 - b rho) - a rho^2, eq. (12)."""
    rho = np.asarray(rho, dtype=float)
    T = np.asarray(T, dtype=float)
    return rho * k_b * T / (1.0 - b * rho) - a * rho * rho


def vdw_dp_drho(
    rho: npt.ArrayLike,
    T: npt.ArrayLike,
    a: float = A_DEFAULT,
    b: float = B_DEFAULT,
    k_b: float = KB_DEFAULT,
) -> FloatOrArray:
    """Isothermal derivative (dP/drho)_T = k_b T/(1 - b rho)^2 - 2 a rho of eq. (12)."""
    rho = np.asarray(rho, dtype=float)
    T = np.asarray(T, dtype=float)
    return k_b * T / (1.0 - b * rho) ** 2 - 2.0 * a * rho


def vdw_internal_energy(
    rho: npt.ArrayLike,
    T: npt.ArrayLike,
    a: float = A_DEFAULT,
    k_b: float = KB_DEFAULT,
) -> FloatOrArray:
    """Specific internal energy u = k_b T - a rho, eq. (13)."""
    return k_b * np.asarray(T, dtype=float) - a * np.asarray(rho, dtype=float)


def vdw_temperature(
    rho: npt.ArrayLike,
    u: npt.ArrayLike,
    a: float = A_DEFAULT,
    k_b: float = KB_DEFAULT,
) -> FloatOrArray:
    """Temperature from eq. (13) inverted: T = (u + a rho)/k_b."""
    return (np.asarray(u, dtype=float) + a * np.asarray(rho, dtype=float)) / k_b


def vdw_chemical_potential(
    rho: npt.ArrayLike,
    T: npt.ArrayLike,
    a: float = A_DEFAULT,
    b: float = B_DEFAULT,
    k_b: float = KB_DEFAULT,
) -> FloatOrArray:
    """Chemical potential per unit mass, mu = f + P/rho, from eqs. (12)-(13).

    mu = -k_b T ln(1/rho - b) + k_b T/(1 - b rho) - 2 a rho, up to an additive
    function of T alone (it cancels between phases at equal T).  It satisfies the
    Gibbs-Duhem relation (dmu/drho)_T = (dP/drho)_T / rho.
    """
    rho = np.asarray(rho, dtype=float)
    T = np.asarray(T, dtype=float)
    return -k_b * T * np.log(1.0 / rho - b) + k_b * T / (1.0 - b * rho) - 2.0 * a * rho


def adiabatic_sound_speed_sq(
    rho: npt.ArrayLike,
    T: npt.ArrayLike,
    a: float = A_DEFAULT,
    b: float = B_DEFAULT,
    k_b: float = KB_DEFAULT,
) -> FloatOrArray:
    """Adiabatic sound speed squared c_s^2 = (dP/drho)_s, eqs. (12)-(13).

    c_s^2 = 2 k_b T/(1 - b rho)^2 - 2 a rho (c_v = k_b, adiabats
    T (1/rho - b) = const).  Negative inside the adiabatic spinodal.
    """
    rho = np.asarray(rho, dtype=float)
    T = np.asarray(T, dtype=float)
    return 2.0 * k_b * T / (1.0 - b * rho) ** 2 - 2.0 * a * rho


def _check_subcritical(T: float, a: float, b: float, k_b: float) -> float:
    T_c = critical_point(a, b, k_b)[0]
    T = float(T)
    if not np.isfinite(T) or T <= 0.0:
        raise ValueError(f"temperature must be positive and finite, got T = {T!r}")
    if T >= T_c:
        raise ValueError(
            f"T = {T!r} is not below the critical temperature T_c = {T_c!r}: "
            "there is no spinodal or binodal at or above T_c"
        )
    return T


def spinodal(
    T: float, a: float = A_DEFAULT, b: float = B_DEFAULT, k_b: float = KB_DEFAULT
) -> tuple[float, float]:
    """Isothermal spinodal densities (rho_low, rho_high) at temperature T < T_c.

    The roots of (dP/drho)_T = 0, i.e. of 2 a rho (1 - b rho)^2 = k_b T, eq. (12),
    found by bracketed root search on (0, rho_c) and (rho_c, 1/b), where the
    left-hand side rises to its maximum k_b T_c at rho_c and falls again.

    Raises ValueError for T <= 0 or T >= T_c.
    """
    T = _check_subcritical(T, a, b, k_b)
    rho_c = critical_point(a, b, k_b)[1]

    def h(rho: float) -> float:
        return 2.0 * a * rho * (1.0 - b * rho) ** 2 - k_b * T

    low = brentq(h, 0.0, rho_c, xtol=1e-15, rtol=1e-15)
    high = brentq(h, rho_c, 1.0 / b, xtol=1e-15, rtol=1e-15)
    return float(low), float(high)


def binodal(
    T: float, a: float = A_DEFAULT, b: float = B_DEFAULT, k_b: float = KB_DEFAULT
) -> tuple[float, float]:
    """Coexistence densities (rho_vapour, rho_liquid) at T < T_c (Maxwell construction).

    Solves P(rho_v, T) = P(rho_l, T) and mu(rho_v, T) = mu(rho_l, T), eqs.
    (12)-(13), by a bracketed search in the coexistence pressure P between the two
    spinodal pressures (clipped below at 0, where the vapour branch ends).  For a
    trial P the vapour density is the root of P(rho) = P on (0, rho_spinodal_low)
    and the liquid density the root on (rho_spinodal_high, 1/b); mu_l - mu_v is
    monotone in P, so the root is unique.  The result is verified (equal P and mu to
    a relative 1e-9) and RuntimeError is raised if the verification fails.

    Within t = 1 - T/T_c < 3e-5 of the critical point, where round-off in P and mu
    starts to dominate, the critical expansion
    rho/rho_c = 1 + (2/5) t -/+ (2 t^(1/2) - (13/25) t^(3/2)) is returned instead
    (relative error ~0.15 t^2 < 2e-10).  Checked against 60-digit reference values
    for 0.05 T_c <= T < T_c (relative error < 1e-10).  Raises ValueError for
    T <= 0 or T >= T_c.
    """
    T = _check_subcritical(T, a, b, k_b)
    T_c, rho_c, _ = critical_point(a, b, k_b)
    t = 1.0 - T / T_c
    if t < _NEAR_CRITICAL:
        # Too close to T_c for double precision: use the critical expansion
        # rho/rho_c = 1 + (2/5) t -/+ (2 t^0.5 - (13/25) t^1.5) + O(t^2).
        half_width = 2.0 * np.sqrt(t) - 0.52 * t**1.5
        mid = 1.0 + 0.4 * t
        return float(rho_c * (mid - half_width)), float(rho_c * (mid + half_width))
    s_low, s_high = spinodal(T, a, b, k_b)
    p_max = float(vdw_pressure(s_low, T, a, b, k_b))  # local maximum of the isotherm
    p_min = float(vdw_pressure(s_high, T, a, b, k_b))  # local minimum
    rho_top = (1.0 - 1e-13) / b  # P -> +inf as rho -> 1/b

    def branches(p: float) -> tuple[float, float]:
        # P(rho) <= rho k_b T/(1 - b rho), so P(rv_lo) <= p: a lower bracket of the
        # vapour root that stays close to it even when p is tiny (ideal-gas limit).
        rv_lo = p * (1.0 - b * s_low) / (k_b * T)
        rv = brentq(
            lambda r: float(vdw_pressure(r, T, a, b, k_b)) - p,
            rv_lo,
            s_low,
            xtol=1e-300,
            rtol=1e-15,
            maxiter=500,
        )
        rl = brentq(
            lambda r: float(vdw_pressure(r, T, a, b, k_b)) - p,
            s_high,
            rho_top,
            xtol=1e-15,
            rtol=1e-15,
            maxiter=500,
        )
        return rv, rl

    def pressure_of(log_p: float) -> float:
        # Clip so that rounding in exp(log(p)) cannot leave the spinodal brackets.
        return min(max(float(np.exp(log_p)), p_lo), p_max)

    def dmu(log_p: float) -> float:
        rv, rl = branches(pressure_of(log_p))
        return float(
            vdw_chemical_potential(rl, T, a, b, k_b) - vdw_chemical_potential(rv, T, a, b, k_b)
        )

    p_lo = max(p_min, 0.0)
    # Tiny positive lower bracket if the isotherm dips below P = 0 (low T): the
    # vapour density then goes to 0 and mu_v to -inf, so mu_l - mu_v > 0 there.
    if p_lo <= 0.0:
        p_lo = p_max * 1e-250
    x_lo, x_hi = float(np.log(p_lo)), float(np.log(p_max))
    f_lo, f_hi = dmu(x_lo), dmu(x_hi)
    if not (f_lo > 0.0 > f_hi):
        raise RuntimeError(
            f"binodal: Maxwell construction not bracketed at T = {T!r} "
            f"(mu_l - mu_v = {f_lo!r} at P = {p_lo!r}, {f_hi!r} at P = {p_max!r})"
        )
    # The search runs in ln P, which handles the tiny coexistence pressures at low T.
    x_coex = brentq(dmu, x_lo, x_hi, xtol=1e-15, rtol=1e-15, maxiter=500)
    rv, rl = branches(pressure_of(x_coex))

    pv, pl = vdw_pressure(rv, T, a, b, k_b), vdw_pressure(rl, T, a, b, k_b)
    mv = vdw_chemical_potential(rv, T, a, b, k_b)
    ml = vdw_chemical_potential(rl, T, a, b, k_b)
    # Scales of the round-off: the liquid pressure is a difference of two terms of
    # size a rho_l^2, and mu is a sum of terms of size k_b T and a rho.
    p_scale = max(abs(pv), abs(pl), a * rl * rl)
    mu_scale = max(abs(mv), abs(ml), k_b * T, a * rl)
    ok = (
        0.0 < rv < s_low < s_high < rl < 1.0 / b
        and abs(pl - pv) <= _BINODAL_RTOL * p_scale
        and abs(ml - mv) <= _BINODAL_RTOL * mu_scale
    )
    if not ok:
        raise RuntimeError(
            f"binodal: Maxwell construction did not converge at T = {T!r}: "
            f"rho = ({rv!r}, {rl!r}), P = ({pv!r}, {pl!r}), mu = ({mv!r}, {ml!r})"
        )
    return float(rv), float(rl)


def _curve(
    func, T_array: npt.ArrayLike, a: float, b: float, k_b: float
) -> tuple[np.ndarray, np.ndarray]:
    T_arr = np.asarray(T_array, dtype=float)
    T_c, rho_c, _ = critical_point(a, b, k_b)
    low = np.full(T_arr.shape, np.nan)
    high = np.full(T_arr.shape, np.nan)
    for idx, T in np.ndenumerate(T_arr):
        if 0.0 < T < T_c:
            low[idx], high[idx] = func(T, a, b, k_b)
        elif T == T_c:
            low[idx] = high[idx] = rho_c
    return low, high


def spinodal_curve(
    T_array: npt.ArrayLike,
    a: float = A_DEFAULT,
    b: float = B_DEFAULT,
    k_b: float = KB_DEFAULT,
) -> tuple[np.ndarray, np.ndarray]:
    """Spinodal densities (rho_low, rho_high) for each temperature, for phase diagrams.

    Arrays of the shape of T_array; rho_c at T = T_c exactly, NaN where T <= 0
    or T > T_c.
    """
    return _curve(spinodal, T_array, a, b, k_b)


def binodal_curve(
    T_array: npt.ArrayLike,
    a: float = A_DEFAULT,
    b: float = B_DEFAULT,
    k_b: float = KB_DEFAULT,
) -> tuple[np.ndarray, np.ndarray]:
    """Binodal densities (rho_vapour, rho_liquid) for each temperature.

    Arrays of the shape of T_array; rho_c at T = T_c exactly, NaN where T <= 0
    or T > T_c.
    """
    return _curve(binodal, T_array, a, b, k_b)
