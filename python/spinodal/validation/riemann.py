"""Exact Riemann solver for a polytropic ideal gas (Toro, *Riemann Solvers and Numerical
Methods for Fluid Dynamics*, 3rd ed., ch. 4).

The gas obeys P = (gamma - 1) rho u.  The van der Waals fluid of the engine with
a = b = 0 is such a gas with gamma = 2 (P = rho u, u = k_b T), which is what the Sod
shock-tube test and the accuracy study compare against.

Method:

- the pressure function f(p) = f_L(p) + f_R(p) + (u_R - u_L), whose root is the pressure
  p* of the star region between the two nonlinear waves; f_K is the shock branch
  (p > p_K, Rankine-Hugoniot) or the rarefaction branch (p <= p_K, isentropic);
- Newton-Raphson for p* from the two-rarefaction / PVRS guess, kept positive;
- u* = (u_L + u_R)/2 + (f_R(p*) - f_L(p*))/2;
- sampling of the self-similar solution at xi = (x - x0)/t: left wave (shock or
  rarefaction fan), contact at u*, right wave.

Vacuum is not handled: states whose velocity jump opens a vacuum
(u_R - u_L >= 2 (c_L + c_R)/(gamma - 1)) raise ValueError.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

__all__ = ["State", "StarState", "exact_riemann", "sound_speed", "star_state"]

State = tuple[float, float, float]
"""A primitive state (rho, u, p): density, velocity, pressure."""


@dataclass(frozen=True)
class StarState:
    """The star region between the left and right nonlinear waves."""

    p: float  # pressure p* (equal on both sides of the contact)
    u: float  # velocity u* (the contact speed)
    rho_left: float  # density left of the contact
    rho_right: float  # density right of the contact
    left_is_shock: bool
    right_is_shock: bool


def sound_speed(rho: float, p: float, gamma: float) -> float:
    """Adiabatic sound speed sqrt(gamma p / rho) of the ideal gas."""
    return float(np.sqrt(gamma * p / rho))


def _check_state(name: str, state: State) -> tuple[float, float, float]:
    rho, u, p = (float(v) for v in state)
    if not (rho > 0.0 and p > 0.0 and np.isfinite(u)):
        raise ValueError(f"{name}: need rho > 0, p > 0 and a finite velocity, got {state}")
    return rho, u, p


def _pressure_branch(
    p: float, rho_k: float, p_k: float, c_k: float, gamma: float
) -> tuple[float, float]:
    """f_K(p) and its derivative for one side K (Toro eqs. 4.6, 4.7, 4.37)."""
    if p > p_k:  # shock
        a_k = 2.0 / ((gamma + 1.0) * rho_k)
        b_k = (gamma - 1.0) / (gamma + 1.0) * p_k
        root = np.sqrt(a_k / (p + b_k))
        f = (p - p_k) * root
        df = root * (1.0 - 0.5 * (p - p_k) / (p + b_k))
    else:  # rarefaction
        ratio = p / p_k
        f = 2.0 * c_k / (gamma - 1.0) * (ratio ** ((gamma - 1.0) / (2.0 * gamma)) - 1.0)
        df = ratio ** (-(gamma + 1.0) / (2.0 * gamma)) / (rho_k * c_k)
    return float(f), float(df)


def star_state(
    left: State, right: State, gamma: float, tol: float = 1e-14, max_iter: int = 100
) -> StarState:
    """Solve for p*, u* and the star densities of the Riemann problem (left | right).

    Newton iteration on the pressure function, stopped when the relative pressure change
    2 |p_new - p| / (p_new + p) falls below ``tol``.
    """
    if not gamma > 1.0:
        raise ValueError(f"gamma must be > 1, got {gamma}")
    rho_l, u_l, p_l = _check_state("left", left)
    rho_r, u_r, p_r = _check_state("right", right)
    c_l = sound_speed(rho_l, p_l, gamma)
    c_r = sound_speed(rho_r, p_r, gamma)
    du = u_r - u_l
    if 2.0 * (c_l + c_r) / (gamma - 1.0) <= du:
        raise ValueError("the initial states generate a vacuum, which is not supported")

    # Initial guess (Toro sec. 9.5.1): PVRS, or the two-rarefaction solution when the
    # PVRS value lies below both pressures.
    p_pv = 0.5 * (p_l + p_r) - 0.125 * du * (rho_l + rho_r) * (c_l + c_r)
    p = max(p_pv, 1e-12 * min(p_l, p_r))
    if p < min(p_l, p_r):
        z = (gamma - 1.0) / (2.0 * gamma)
        p = ((c_l + c_r - 0.5 * (gamma - 1.0) * du) / (c_l / p_l**z + c_r / p_r**z)) ** (1.0 / z)

    for _ in range(max_iter):
        f_l, df_l = _pressure_branch(p, rho_l, p_l, c_l, gamma)
        f_r, df_r = _pressure_branch(p, rho_r, p_r, c_r, gamma)
        p_new = p - (f_l + f_r + du) / (df_l + df_r)
        if p_new <= 0.0:  # Newton overshoot into p < 0: halve instead
            p_new = 0.5 * p
        change = 2.0 * abs(p_new - p) / (p_new + p)
        p = p_new
        if change < tol:
            break
    else:
        raise RuntimeError("Newton iteration for the star pressure did not converge")

    f_l, _ = _pressure_branch(p, rho_l, p_l, c_l, gamma)
    f_r, _ = _pressure_branch(p, rho_r, p_r, c_r, gamma)
    u_star = 0.5 * (u_l + u_r) + 0.5 * (f_r - f_l)
    g = (gamma - 1.0) / (gamma + 1.0)
    rho_star = []
    for rho_k, p_k in ((rho_l, p_l), (rho_r, p_r)):
        ratio = p / p_k
        if ratio > 1.0:  # shock (Toro eq. 4.50)
            rho_star.append(rho_k * (ratio + g) / (g * ratio + 1.0))
        else:  # isentropic rarefaction
            rho_star.append(rho_k * ratio ** (1.0 / gamma))
    return StarState(
        p=float(p),
        u=float(u_star),
        rho_left=float(rho_star[0]),
        rho_right=float(rho_star[1]),
        left_is_shock=p > p_l,
        right_is_shock=p > p_r,
    )


def exact_riemann(
    x: npt.ArrayLike,
    t: float,
    x0: float,
    left: State,
    right: State,
    gamma: float,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Exact solution (rho, u, p) at positions ``x`` and time ``t`` of the Riemann problem
    with the discontinuity at ``x0``: state ``left`` for x < x0 and ``right`` for x > x0.

    Arrays of the shape of ``x``. At t = 0 the initial states are returned (the left
    state at x = x0). Positions exactly on a discontinuity take the state on its left.
    """
    xs = np.asarray(x, dtype=float)
    if t < 0.0:
        raise ValueError(f"t must be >= 0, got {t}")
    rho_l, u_l, p_l = _check_state("left", left)
    rho_r, u_r, p_r = _check_state("right", right)
    if t == 0.0:
        is_left = xs <= x0
        return (
            np.where(is_left, rho_l, rho_r),
            np.where(is_left, u_l, u_r),
            np.where(is_left, p_l, p_r),
        )
    star = star_state(left, right, gamma)
    c_l = sound_speed(rho_l, p_l, gamma)
    c_r = sound_speed(rho_r, p_r, gamma)
    xi = (xs - x0) / t
    rho = np.empty_like(xi)
    vel = np.empty_like(xi)
    p = np.empty_like(xi)
    gm1, gp1 = gamma - 1.0, gamma + 1.0

    # Left of the contact.
    lhs = xi <= star.u
    if star.left_is_shock:
        s_l = u_l - c_l * np.sqrt(gp1 / (2.0 * gamma) * star.p / p_l + gm1 / (2.0 * gamma))
        ahead = lhs & (xi <= s_l)
        behind = lhs & (xi > s_l)
        rho[ahead], vel[ahead], p[ahead] = rho_l, u_l, p_l
        rho[behind], vel[behind], p[behind] = star.rho_left, star.u, star.p
    else:
        c_star = c_l * (star.p / p_l) ** (gm1 / (2.0 * gamma))
        head, tail = u_l - c_l, star.u - c_star
        ahead = lhs & (xi <= head)
        fan = lhs & (xi > head) & (xi < tail)
        behind = lhs & (xi >= tail)
        rho[ahead], vel[ahead], p[ahead] = rho_l, u_l, p_l
        rho[behind], vel[behind], p[behind] = star.rho_left, star.u, star.p
        w = 2.0 / gp1 + gm1 / (gp1 * c_l) * (u_l - xi[fan])
        rho[fan] = rho_l * w ** (2.0 / gm1)
        vel[fan] = 2.0 / gp1 * (c_l + 0.5 * gm1 * u_l + xi[fan])
        p[fan] = p_l * w ** (2.0 * gamma / gm1)

    # Right of the contact.
    rhs = ~lhs
    if star.right_is_shock:
        s_r = u_r + c_r * np.sqrt(gp1 / (2.0 * gamma) * star.p / p_r + gm1 / (2.0 * gamma))
        ahead = rhs & (xi > s_r)
        behind = rhs & (xi <= s_r)
        rho[ahead], vel[ahead], p[ahead] = rho_r, u_r, p_r
        rho[behind], vel[behind], p[behind] = star.rho_right, star.u, star.p
    else:
        c_star = c_r * (star.p / p_r) ** (gm1 / (2.0 * gamma))
        head, tail = u_r + c_r, star.u + c_star
        ahead = rhs & (xi >= head)
        fan = rhs & (xi > tail) & (xi < head)
        behind = rhs & (xi <= tail)
        rho[ahead], vel[ahead], p[ahead] = rho_r, u_r, p_r
        rho[behind], vel[behind], p[behind] = star.rho_right, star.u, star.p
        w = 2.0 / gp1 - gm1 / (gp1 * c_r) * (u_r - xi[fan])
        rho[fan] = rho_r * w ** (2.0 / gm1)
        vel[fan] = 2.0 / gp1 * (-c_r + 0.5 * gm1 * u_r + xi[fan])
        p[fan] = p_r * w ** (2.0 * gamma / gm1)
    return rho, vel, p


#: The Sod states of the test suite and the accuracy study: (rho, v, P) inside the slab
#: 0.25 < x < 0.75 and outside it, gamma = 2 (a = b = 0 in the van der Waals EOS).
SOD_INSIDE: State = (1.0, 0.0, 1.0)
SOD_OUTSIDE: State = (0.125, 0.0, 0.1)


def sod_l1_errors(
    x: np.ndarray, vx: np.ndarray, rho: np.ndarray, P: np.ndarray, vol: np.ndarray, t: float
) -> dict[str, float]:
    """Volume-weighted L1 errors of rho, v and P in the periodic double Sod tube.

    The slab 0.25 < x < 0.75 holds the dense state, so there are two mirror-image
    discontinuities; the half x < 0.5 is folded onto x > 0.5 (x -> 1 - x, v -> -v) and
    both are compared with the exact solution of the discontinuity at x0 = 0.75.
    """
    x = np.array(x, dtype=float)
    vx = np.array(vx, dtype=float)
    left = x < 0.5
    x[left] = 1.0 - x[left]
    vx[left] = -vx[left]
    re, ue, pe = exact_riemann(x, t, 0.75, SOD_INSIDE, SOD_OUTSIDE, 2.0)
    return {
        name: float(np.sum(vol * np.abs(q - qe)) / np.sum(vol))
        for name, q, qe in (("rho", rho, re), ("v", vx, ue), ("P", P, pe))
    }
