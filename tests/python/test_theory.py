"""Tests of spinodal.analysis.theory: vdW equations of state (eqs. 12-13), spinodal, binodal.

Every check is against an independent route (finite differences, the equal-area
integral, the cubic in the volume, 60-digit reference values), so a wrong sign or
factor in the EOS, the chemical potential or the constructions fails a test.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import quad
from scipy.optimize import brentq

from spinodal.analysis.theory import (
    adiabatic_sound_speed_sq,
    binodal,
    binodal_curve,
    critical_point,
    spinodal,
    spinodal_curve,
    vdw_chemical_potential,
    vdw_dp_drho,
    vdw_internal_energy,
    vdw_pressure,
    vdw_temperature,
)

T_C, RHO_C, P_C = critical_point()
# Temperatures from 0.3 T_c to 0.9999 T_c, including the paper's T0 grid.
TEMPS = [0.3 * T_C, 0.6, 0.7, 0.8, 0.9, 1.0, 1.1, 0.99 * T_C, 0.9999 * T_C]

# Binodal densities computed independently with 60-digit decimal arithmetic
# (nested bisection on the pressure), T -> (rho_vapour, rho_liquid).
REFERENCE_BINODAL = {
    0.6: (0.0156094980987645309436753477938, 1.63324963773601401316974454216),
    0.7: (0.0367205935095201729105218960784, 1.55081902684293718082460008598),
    0.8: (0.0716963317250522035037741155518, 1.45734205344497919097186728422),
    0.9: (0.125206098340291934079088343338, 1.34851701377407932091416305692),
    1.0: (0.205690995655042816291600830399, 1.21595377861164748025030453589),
    1.1: (0.335639848628551994489319717427, 1.03705585253119283263804672517),
    0.05 * T_C: (6.44057289271210994306842279260e-28, 1.96991790412423088785734355680),
    0.3 * T_C: (2.66043511001718332882454973990e-4, 1.80277619025650397231059246896),
}


def fd1(f, x: float, h: float) -> float:
    return (f(x + h) - f(x - h)) / (2.0 * h)


def fd2(f, x: float, h: float) -> float:
    return (f(x + h) - 2.0 * f(x) + f(x - h)) / (h * h)


def test_critical_point_values():
    assert T_C == pytest.approx(32.0 / 27.0, rel=1e-15)
    assert RHO_C == pytest.approx(2.0 / 3.0, rel=1e-15)
    assert P_C == pytest.approx(8.0 / 27.0, rel=1e-15)
    assert vdw_pressure(RHO_C, T_C) == pytest.approx(P_C, rel=1e-14)


@pytest.mark.parametrize("a, b, k_b", [(2.0, 0.5, 1.0), (3.0, 0.4, 1.5), (1.0, 1.0, 0.5)])
def test_critical_point_is_stationary_inflection(a, b, k_b):
    T_c, rho_c, P_c = critical_point(a, b, k_b)

    def p(r):
        return float(vdw_pressure(r, T_c, a, b, k_b))

    h = 1e-3 * rho_c
    assert p(rho_c) == pytest.approx(P_c, rel=1e-13)
    # dP/drho and d2P/drho2 vanish (truncation error of the stencils ~ h^2).
    assert abs(fd1(p, rho_c, h)) < 1e-5 * P_c / rho_c
    assert abs(fd2(p, rho_c, h)) < 1e-4 * P_c / rho_c**2
    # ... while they do not vanish slightly away from the critical point.
    assert fd1(lambda r: float(vdw_pressure(r, 1.01 * T_c, a, b, k_b)), rho_c, h) > 0
    assert fd2(p, 1.1 * rho_c, h) > 1e-2 * P_c / rho_c**2
    assert fd1(p, rho_c, h) >= 0  # critical isotherm rises monotonically


def test_pressure_formula_and_derivative():
    # Ideal-gas limit and an explicit value.
    assert vdw_pressure(1e-8, 0.8) == pytest.approx(0.8e-8, rel=1e-7)
    assert vdw_pressure(1.0, 0.8) == pytest.approx(1.0 * 0.8 / 0.5 - 2.0, rel=1e-15)
    for rho in (0.1, 0.5, 1.2, 1.8):
        for T in (0.6, 1.0, 1.5):
            num = fd1(lambda r, T=T: float(vdw_pressure(r, T)), rho, 1e-6)
            assert vdw_dp_drho(rho, T) == pytest.approx(num, rel=1e-7, abs=1e-8)
    rho = np.linspace(0.1, 1.9, 7)
    assert vdw_pressure(rho, 0.8).shape == (7,)


def test_internal_energy_and_temperature():
    assert vdw_internal_energy(0.5, 0.8) == pytest.approx(0.8 - 1.0)
    rho = np.array([0.2, 0.7, 1.5])
    T = np.array([0.6, 0.9, 1.3])
    np.testing.assert_allclose(vdw_temperature(rho, vdw_internal_energy(rho, T)), T)


def test_chemical_potential_gibbs_duhem():
    """(dmu/drho)_T = (dP/drho)_T / rho, from mu = f + P/rho."""
    for rho in (0.05, 0.4, 0.9, 1.5, 1.9):
        for T in (0.4, 0.8, 1.2):
            dmu = fd1(lambda r, T=T: float(vdw_chemical_potential(r, T)), rho, 1e-6 * rho)
            dp = fd1(lambda r, T=T: float(vdw_pressure(r, T)), rho, 1e-6 * rho)
            assert dmu == pytest.approx(dp / rho, rel=1e-6, abs=1e-7)


def test_chemical_potential_ideal_gas_limit():
    # mu -> k_b T ln(rho) + const at low density: d mu / d ln rho = k_b T.
    T = 0.9
    m1, m2 = vdw_chemical_potential(1e-9, T), vdw_chemical_potential(1e-8, T)
    assert (m2 - m1) / math.log(10.0) == pytest.approx(T, rel=1e-6)


@pytest.mark.parametrize("T", TEMPS)
def test_spinodal_zero_slope_both_sides(T):
    low, high = spinodal(T)
    assert 0.0 < low < RHO_C < high < 2.0
    for rho in (low, high):
        h = 1e-6
        slope = fd1(lambda r: float(vdw_pressure(r, T)), rho, h)
        assert abs(slope) < 1e-7
    # Unstable (dP/drho < 0) strictly between, stable outside.
    assert vdw_dp_drho(0.5 * (low + high), T) < 0
    assert vdw_dp_drho(0.99 * low, T) > 0
    assert vdw_dp_drho(1.01 * high, T) > 0


def test_spinodal_other_constants():
    a, b, k_b = 3.0, 0.4, 1.5
    T_c, rho_c, _ = critical_point(a, b, k_b)
    low, high = spinodal(0.8 * T_c, a, b, k_b)
    assert low < rho_c < high < 1.0 / b
    for rho in (low, high):
        assert abs(vdw_dp_drho(rho, 0.8 * T_c, a, b, k_b)) < 1e-12


@pytest.mark.parametrize("bad", [T_C, 1.5, 0.0, -0.3, float("nan")])
def test_spinodal_and_binodal_reject_bad_temperatures(bad):
    with pytest.raises(ValueError, match="T"):
        spinodal(bad)
    with pytest.raises(ValueError, match="T"):
        binodal(bad)


@pytest.mark.parametrize("T", TEMPS + [0.05 * T_C])
def test_binodal_equal_pressure_and_mu(T):
    rv, rl = binodal(T)
    pv, pl = vdw_pressure(rv, T), vdw_pressure(rl, T)
    mv, ml = vdw_chemical_potential(rv, T), vdw_chemical_potential(rl, T)
    assert abs(pl - pv) <= 1e-9 * max(abs(pv), 2.0 * rl**2)
    assert abs(ml - mv) <= 1e-9 * max(abs(mv), 1.0)
    assert pv > 0.0


@pytest.mark.parametrize("T", TEMPS)
def test_binodal_brackets_spinodal(T):
    rv, rl = binodal(T)
    sl, sh = spinodal(T)
    assert 0.0 < rv < sl < RHO_C < sh < rl < 2.0


@pytest.mark.parametrize("T", sorted(REFERENCE_BINODAL))
def test_binodal_against_high_precision_reference(T):
    rv, rl = binodal(T)
    ref_v, ref_l = REFERENCE_BINODAL[T]
    assert rv == pytest.approx(ref_v, rel=1e-10)
    assert rl == pytest.approx(ref_l, rel=1e-10)


def test_binodal_approaches_critical_point():
    widths = []
    for t_nominal in (1e-1, 1e-2, 1e-3, 1e-4, 1e-5, 1e-7, 1e-10):
        T = (1.0 - t_nominal) * T_C
        t = 1.0 - T / T_C  # the reduced distance actually represented by T
        rv, rl = binodal(T)
        widths.append(rl - rv)
        # Critical scaling: (rho_l - rho_v)/rho_c -> 4 sqrt(t), mid -> 1 + 2t/5.
        assert (rl - rv) / (2.0 * RHO_C * math.sqrt(t)) == pytest.approx(2.0, rel=0.6 * t)
        assert (rl + rv) / (2.0 * RHO_C) == pytest.approx(1.0 + 0.4 * t, abs=0.2 * t * t + 1e-14)
    assert np.all(np.diff(widths) < 0)
    assert widths[-1] < 1e-4


def test_binodal_numerics_match_critical_expansion():
    # The numerical construction (used for t >= 3e-5) agrees with the expansion
    # rho/rho_c = 1 + 2t/5 -/+ (2 t^0.5 - 13/25 t^1.5) to its O(t^2) error.
    for t in (1e-3, 1e-4, 3.1e-5):
        rv, rl = binodal((1.0 - t) * T_C)
        w = 2.0 * math.sqrt(t) - 0.52 * t**1.5
        m = 1.0 + 0.4 * t
        assert rv / RHO_C == pytest.approx(m - w, abs=0.2 * t * t + 1e-12)
        assert rl / RHO_C == pytest.approx(m + w, abs=0.2 * t * t + 1e-12)


def test_binodal_low_temperature_vapour_is_dilute_ideal_gas():
    T = 0.3 * T_C
    rv, rl = binodal(T)
    assert rv < 1e-3
    assert rl > 1.75
    assert vdw_pressure(rv, T) == pytest.approx(rv * T, rel=2e-3)


def _volume_roots(p: float, T: float, a: float = 2.0, b: float = 0.5) -> np.ndarray:
    """Real roots v of P(v) = p: p v^3 - (p b + T) v^2 + a v - a b = 0."""
    roots = np.roots([p, -(p * b + T), a, -a * b])
    return np.sort(roots[np.abs(roots.imag) < 1e-9].real)


def _pressure_of_volume(v: float, T: float) -> float:
    return float(vdw_pressure(1.0 / v, T))


@pytest.mark.parametrize("T", [0.6, 0.8, 1.0, 1.15])
def test_binodal_equal_area(T):
    """Integral of P dv between the phase volumes equals P_coex * delta v."""
    rv, rl = binodal(T)
    p = float(vdw_pressure(rv, T))
    v_l, v_v = 1.0 / rl, 1.0 / rv
    roots = _volume_roots(p, T)
    assert roots.size == 3
    assert roots[0] == pytest.approx(v_l, rel=1e-8)
    assert roots[2] == pytest.approx(v_v, rel=1e-8)
    area, _ = quad(_pressure_of_volume, v_l, v_v, args=(T,), epsabs=0, epsrel=1e-12, limit=200)
    assert area == pytest.approx(p * (v_v - v_l), rel=1e-8)


def test_binodal_against_brute_force_equal_area_solution():
    """An independent Maxwell construction using only P(v) and numerical areas."""
    T = 0.8
    sl, sh = spinodal(T)
    p_lo = max(float(vdw_pressure(sh, T)), 1e-12)
    p_hi = float(vdw_pressure(sl, T))

    def excess_area(p: float) -> float:
        roots = _volume_roots(p, T)
        v_l, v_v = roots[0], roots[-1]
        area, _ = quad(_pressure_of_volume, v_l, v_v, args=(T,), epsrel=1e-13, limit=200)
        return area - p * (v_v - v_l)

    p_coex = brentq(excess_area, p_lo * (1 + 1e-9), p_hi * (1 - 1e-9), xtol=1e-15)
    roots = _volume_roots(p_coex, T)
    rv, rl = binodal(T)
    assert 1.0 / roots[-1] == pytest.approx(rv, rel=1e-7)
    assert 1.0 / roots[0] == pytest.approx(rl, rel=1e-7)
    assert float(vdw_pressure(rv, T)) == pytest.approx(p_coex, rel=1e-7)


def test_curves():
    T = np.array([0.0, 0.6, 0.8, 1.0, T_C, 1.3])
    bv, bl = binodal_curve(T)
    sv, sl = spinodal_curve(T)
    for arr in (bv, bl, sv, sl):
        assert arr.shape == T.shape
        assert np.isnan(arr[0]) and np.isnan(arr[-1])
        assert arr[4] == pytest.approx(RHO_C)
    assert bv[2] == pytest.approx(binodal(0.8)[0])
    assert sl[3] == pytest.approx(spinodal(1.0)[1])
    inside = slice(1, 5)
    assert np.all(np.diff(bv[inside]) > 0) and np.all(np.diff(bl[inside]) < 0)
    assert np.all(bv[1:4] < sv[1:4]) and np.all(sl[1:4] < bl[1:4])
    grid_v, grid_l = binodal_curve(np.linspace(0.3, 1.18, 12).reshape(3, 4))
    assert grid_v.shape == (3, 4) and np.all(np.isfinite(grid_l))


def test_adiabatic_sound_speed_along_adiabat():
    """c_s^2 = (dP/drho)_s with adiabats T (1/rho - b) = const (c_v = k_b)."""
    b = 0.5
    for rho0, T0 in [(0.5, 1.5), (0.3, 0.8), (1.3, 1.0), (0.6, 0.7)]:
        const = T0 * (1.0 / rho0 - b)

        def t_adiabat(r, const=const):
            return const / (1.0 / r - b)

        # The adiabat conserves entropy: du = (P/rho^2) drho with u from eq. (13).
        h = 1e-6
        du = fd1(lambda r: float(vdw_internal_energy(r, t_adiabat(r))), rho0, h)
        assert du == pytest.approx(float(vdw_pressure(rho0, T0)) / rho0**2, rel=1e-7)
        dp = fd1(lambda r: float(vdw_pressure(r, t_adiabat(r))), rho0, h)
        assert adiabatic_sound_speed_sq(rho0, T0) == pytest.approx(dp, rel=1e-7, abs=1e-9)
    assert adiabatic_sound_speed_sq(0.5, 1.5) == pytest.approx(2 * 1.5 / 0.75**2 - 2.0)
    assert adiabatic_sound_speed_sq(0.5, 0.3) < 0.0  # inside the adiabatic spinodal
