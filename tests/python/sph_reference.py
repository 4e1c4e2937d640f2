"""Reference implementations for the engine physics tests: lattices, and brute-force
O(N^2) SPH sums written from the equations of the paper (Pütz & Nielaba 2016, eqs. 4-11),
independent of the engine's code.

Sign conventions: r_ij = r_i - r_j (periodic minimum image), v_ij = v_i - v_j, and
grad_i W(r_ij, h) = F(r_ij, h) r_ij with F = (dW/dr) / r <= 0.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

NORM = 495.0 / (32.0 * np.pi)  # Wendland C4 normalisation in 3D


def lattice(n: tuple[int, int, int], spacing: float, origin: float = 0.0) -> np.ndarray:
    """Simple cubic lattice of n[0] x n[1] x n[2] points at cell centres, shape (N, 3)."""
    axes = [origin + (np.arange(nk) + 0.5) * spacing for nk in n]
    return np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1).reshape(-1, 3)


def kernel(r: np.ndarray, h: np.ndarray) -> np.ndarray:
    """Eq. 4: W(r, h) = 495/(32 pi h^3) (1 - q)^6 (1 + 6 q + 35 q^2 / 3), q = r/h < 1."""
    q = r / h
    t = np.clip(1.0 - q, 0.0, None)
    return NORM / h**3 * t**6 * (1.0 + 6.0 * q + 35.0 / 3.0 * q * q)


def kernel_dq(q: np.ndarray) -> np.ndarray:
    """d/dq of (1 - q)^6 (1 + 6 q + 35 q^2 / 3) by the product rule (zero for q >= 1)."""
    t = np.clip(1.0 - q, 0.0, None)
    return -6.0 * t**5 * (1.0 + 6.0 * q + 35.0 / 3.0 * q * q) + t**6 * (6.0 + 70.0 / 3.0 * q)


def kernel_gradient_factor(r: np.ndarray, h: np.ndarray) -> np.ndarray:
    """F = (dW/dr) / r, so that grad_i W(r_ij, h) = F r_ij (r > 0)."""
    return NORM / h**4 * kernel_dq(r / h) / r


def kernel_dh(r: np.ndarray, h: np.ndarray) -> np.ndarray:
    """dW/dh at fixed r: -(3 W + q dW/dq (norm / h^3)) / h."""
    q = r / h
    t = np.clip(1.0 - q, 0.0, None)
    w = t**6 * (1.0 + 6.0 * q + 35.0 / 3.0 * q * q)
    return -NORM / h**4 * (3.0 * w + q * kernel_dq(q))


def separations(pos: np.ndarray, box: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """All pair separations r_ij = r_i - r_j (minimum image), shape (N, N, 3), and |r_ij|."""
    d = pos[:, None, :] - pos[None, :, :]
    d -= box * np.round(d / box)
    return d, np.sqrt(np.sum(d * d, axis=-1))


@dataclass
class EosParams:
    a: float = 2.0
    b: float = 0.5
    k_b: float = 1.0


def temperature(rho: np.ndarray, u: np.ndarray, eos: EosParams) -> np.ndarray:
    """Eq. 13 solved for T: T = (u + a rho) / k_b."""
    return (u + eos.a * rho) / eos.k_b


def pressure(rho: np.ndarray, T: np.ndarray, eos: EosParams) -> np.ndarray:
    """Eq. 12: P = rho k_b T / (1 - b rho) - a rho^2."""
    return rho * eos.k_b * T / (1.0 - eos.b * rho) - eos.a * rho**2


def sound_speed_sq(rho: np.ndarray, T: np.ndarray, eos: EosParams) -> np.ndarray:
    """(dP/drho)_s of eqs. 12-13: 2 k_b T / (1 - b rho)^2 - 2 a rho."""
    return 2.0 * eos.k_b * T / (1.0 - eos.b * rho) ** 2 - 2.0 * eos.a * rho


def density_and_f(
    pos: np.ndarray, mass: np.ndarray, h: np.ndarray, box: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """Eq. 5 (self term included) and eq. 7 at given smoothing lengths h_i."""
    _, r = separations(pos, box)
    hi = h[:, None]
    rho = np.sum(mass[None, :] * kernel(r, hi), axis=1)
    drho_dh = np.sum(mass[None, :] * kernel_dh(r, hi), axis=1)
    f = 1.0 / (1.0 + h / (3.0 * rho) * drho_dh)
    return rho, f


@dataclass
class Rates:
    """The terms of dv/dt and du/dt, kept apart so that tests can switch them."""

    acc_pressure: np.ndarray  # eq. 6, (N, 3)
    acc_viscous: np.ndarray  # eq. 11 momentum part, (N, 3)
    work: np.ndarray  # eq. 8, (N,)
    heating: np.ndarray  # viscous heating, (N,)
    conduction: np.ndarray  # eq. 9, (N,)
    vsig: np.ndarray  # max of 2 c_i and the pair signal speeds c_i + c_j - 3 min(w_ij, 0)


def rates(
    pos: np.ndarray,
    vel: np.ndarray,
    mass: np.ndarray,
    h: np.ndarray,
    rho: np.ndarray,
    f: np.ndarray,
    P: np.ndarray,
    T: np.ndarray,
    c: np.ndarray,
    box: np.ndarray,
    alpha: float,
    kappa0: float,
    c_visc: np.ndarray | None = None,
    balsara: np.ndarray | None = None,
) -> Rates:
    """dv_i/dt and du_i/dt summed over all pairs with 0 < r_ij < max(h_i, h_j):

    - eq. 6: dv_i/dt = -sum_j m_j [f_i P_i/rho_i^2 grad_i W(h_i) + f_j P_j/rho_j^2 grad_i W(h_j)]
    - eq. 8: du_i/dt = f_i P_i/rho_i^2 sum_j m_j v_ij . grad_i W(h_i)
    - eq. 11 (Gadget-2): for v_ij . r_ij < 0, w = v_ij . r_ij / r, v_sig = c_i + c_j - 3 w,
      Pi_ij = -alpha v_sig w / (2 rho_bar); dv_i/dt -= sum_j m_j Pi_ij grad_i W_bar and
      du_i/dt += 1/2 sum_j m_j Pi_ij v_ij . grad_i W_bar, W_bar = (W(h_i) + W(h_j)) / 2;
      with ``c_visc`` the viscosity's v_sig takes it in place of c (the Courant vsig keeps
      c), with ``balsara`` Pi_ij is scaled by (f_i + f_j) / 2
    - eq. 9 with kappa = kappa0 rho (eq. 10), heat from hot to cold:
      du_i/dt += sum_j m_j/(rho_i rho_j) (kappa_i + kappa_j) (T_i - T_j) F_bar.
    """
    d, r = separations(pos, box)
    n = len(mass)
    hi, hj = h[:, None], h[None, :]
    pair = (r < np.maximum(hi, hj)) & ~np.eye(n, dtype=bool)
    r_safe = np.where(pair, r, 1.0)
    F_i = np.where(pair, kernel_gradient_factor(r_safe, hi), 0.0)
    F_j = np.where(pair, kernel_gradient_factor(r_safe, hj), 0.0)
    F_bar = 0.5 * (F_i + F_j)
    mj = mass[None, :]
    pf = f * P / rho**2
    dv = vel[:, None, :] - vel[None, :, :]
    v_dot_r = np.sum(dv * d, axis=-1)

    w = np.where(pair & (v_dot_r < 0.0), v_dot_r / r_safe, 0.0)
    v_sig = c[:, None] + c[None, :] - 3.0 * w
    cv = c if c_visc is None else c_visc
    v_sig_visc = cv[:, None] + cv[None, :] - 3.0 * w
    pi = -alpha * v_sig_visc * w / (rho[:, None] + rho[None, :])
    if balsara is not None:
        pi = pi * 0.5 * (balsara[:, None] + balsara[None, :])

    s_pressure = -mj * (pf[:, None] * F_i + pf[None, :] * F_j)
    s_viscous = -mj * pi * F_bar
    acc_pressure = np.sum(s_pressure[:, :, None] * d, axis=1)
    acc_viscous = np.sum(s_viscous[:, :, None] * d, axis=1)
    work = pf * np.sum(mj * F_i * v_dot_r, axis=1)
    heating = 0.5 * np.sum(mj * pi * F_bar * v_dot_r, axis=1)
    kappa = kappa0 * rho
    cond = np.sum(
        mj
        / (rho[:, None] * rho[None, :])
        * (kappa[:, None] + kappa[None, :])
        * (T[:, None] - T[None, :])
        * F_bar,
        axis=1,
    )
    vsig = np.maximum(2.0 * c, np.max(np.where(pair, v_sig, 0.0), axis=1))
    return Rates(
        acc_pressure=acc_pressure,
        acc_viscous=acc_viscous,
        work=work,
        heating=heating,
        conduction=cond,
        vsig=vsig,
    )


def velocity_gradient(
    pos: np.ndarray,
    vel: np.ndarray,
    mass: np.ndarray,
    h: np.ndarray,
    rho: np.ndarray,
    box: np.ndarray,
) -> tuple[np.ndarray, np.ndarray]:
    """Gadget-2's div v_i = -(1/rho_i) sum_j m_j v_ij . grad_i W(r_ij, h_i) and |curl v_i|
    = |(1/rho_i) sum_j m_j v_ij x grad_i W(r_ij, h_i)| (density.c), brute force."""
    d, r = separations(pos, box)
    n = len(mass)
    pair = (r < h[:, None]) & ~np.eye(n, dtype=bool)
    F = np.where(pair, kernel_gradient_factor(np.where(pair, r, 1.0), h[:, None]), 0.0)
    dv = vel[:, None, :] - vel[None, :, :]
    grad = F[:, :, None] * d  # grad_i W(r_ij, h_i)
    w = mass[None, :, None]
    div = -np.sum(w[..., 0] * np.sum(dv * grad, axis=-1), axis=1) / rho
    curl = np.sum(w * np.cross(dv, grad), axis=1) / rho[:, None]
    return div, np.linalg.norm(curl, axis=1)
