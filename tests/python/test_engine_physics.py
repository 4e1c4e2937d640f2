"""Physics validation of the SPH engine against analytic answers and brute force.

Each test fails when the physics is wrong by a sign or a factor. Tolerances are the
measured errors plus a margin; the measured values are stated next to each assertion
(measured on the development machine, 2 threads).

Kernel note: the Wendland C4 kernel with the mass-weighted neighbour criterion includes a
self contribution worth (4 pi/3) 495/(32 pi) m = 20.6 m of the n_ngb m target, so small
n_ngb gives biased SPH estimates on any particle arrangement. Measured on a cubic lattice,
density bias +4.3 % (n_ngb 40), +2.0 % (50), +1.1 % (64), +0.43 % (100), +0.037 % (250); a
linear pressure gradient on a lattice stretched 1.4 : 1 : 1 comes out 30 % low at n_ngb 50,
14 % at 64, 3 % at 100. Tests that compare with continuum answers therefore use n_ngb >= 64
or 100; tests of conservation and of exact sums use smaller n_ngb.
"""

from __future__ import annotations

import numpy as np
import pytest
import sph_reference as ref
from engine_helpers import by_id, jittered_lattice, make_params, total_energy

from spinodal import _engine as E
from spinodal.validation.riemann import exact_riemann, sod_l1_errors, star_state

# ------------------------------------------------------------- the reference solver


def test_exact_riemann_matches_toro_tables_and_conserves() -> None:
    # Toro, Riemann Solvers, Table 4.3 (gamma = 1.4): p*, u*, rho*_L, rho*_R.
    cases = [
        ((1.0, 0.0, 1.0), (0.125, 0.0, 0.1), (0.30313, 0.92745, 0.42632, 0.26557)),
        ((1.0, -2.0, 0.4), (1.0, 2.0, 0.4), (0.00189, 0.0, 0.02185, 0.02185)),
        ((1.0, 0.0, 1000.0), (1.0, 0.0, 0.01), (460.894, 19.5975, 0.57506, 5.99924)),
        ((1.0, 0.0, 0.01), (1.0, 0.0, 100.0), (46.0950, -6.19633, 5.99242, 0.57511)),
        (
            (5.99924, 19.5975, 460.894),
            (5.99242, -6.19633, 46.0950),
            (1691.64, 8.68975, 14.2823, 31.0426),
        ),
    ]
    for left, right, expected in cases:
        s = star_state(left, right, 1.4)
        got = (s.p, s.u, s.rho_left, s.rho_right)
        for g, e in zip(got, expected, strict=True):
            assert g == pytest.approx(e, rel=2e-4, abs=1e-5)

    # Conservation of the sampled solution on [-1, 1] (discontinuity at 0), every wave
    # pattern: int q dx (t) = int q dx (0) - t (F(right) - F(left)) for q = (rho, rho u, E)
    # with fluxes F = (rho u, rho u^2 + p, u (E + p)), while the waves stay inside.
    x = np.linspace(-1.0, 1.0, 400_001)
    patterns = [
        ((1.0, 0.0, 1.0), (0.125, 0.0, 0.1), 2.0, 0.3),  # Sod: rarefaction | shock
        ((0.125, 0.0, 0.1), (1.0, 0.0, 1.0), 2.0, 0.3),  # mirrored: shock | rarefaction
        ((1.0, -2.0, 0.4), (1.0, 2.0, 0.4), 1.4, 0.15),  # two rarefactions
        ((1.0, 2.0, 1.0), (0.5, -1.0, 0.5), 1.4, 0.15),  # two shocks
        ((1.0, 0.5, 1.0), (0.3, 0.7, 0.2), 5.0 / 3.0, 0.2),  # moving states
    ]
    for left, right, gamma, t in patterns:
        rho, u, p = exact_riemann(x, t, 0.0, left, right, gamma)
        assert (rho[0], u[0], p[0]) == left and (rho[-1], u[-1], p[-1]) == right
        energy = p / (gamma - 1.0) + 0.5 * rho * u * u
        totals = np.array([np.trapezoid(q, x) for q in (rho, rho * u, energy)])
        (q_l, f_l), (q_r, f_r) = _conserved_and_flux(left, gamma), _conserved_and_flux(right, gamma)
        expected = q_l + q_r - t * (f_r - f_l)  # each initial state fills a unit length
        np.testing.assert_allclose(totals, expected, rtol=1e-4, atol=1e-5)


def _conserved_and_flux(
    state: tuple[float, float, float], gamma: float
) -> tuple[np.ndarray, np.ndarray]:
    """(rho, rho u, E) and the Euler fluxes (rho u, rho u^2 + p, u (E + p)) of a state."""
    rho, u, p = state
    e = p / (gamma - 1.0) + 0.5 * rho * u * u
    return np.array([rho, rho * u, e]), np.array([rho * u, rho * u * u + p, u * (e + p)])


def test_reference_kernel_normalised_and_gradient_consistent() -> None:
    # Checks of the test's own kernel (sph_reference) before it judges the engine.
    h = 0.7
    r = np.linspace(0.0, h, 200_001)
    integral = np.trapezoid(4.0 * np.pi * r**2 * ref.kernel(r, np.full_like(r, h)), r)
    assert integral == pytest.approx(1.0, rel=1e-9)
    rr = np.linspace(0.01, 0.99, 50) * h
    hh = np.full_like(rr, h)
    eps = 1e-6
    dw_dr = (ref.kernel(rr + eps, hh) - ref.kernel(rr - eps, hh)) / (2 * eps)
    np.testing.assert_allclose(ref.kernel_gradient_factor(rr, hh) * rr, dw_dr, rtol=1e-6)
    dw_dh = (ref.kernel(rr, hh + eps) - ref.kernel(rr, hh - eps)) / (2 * eps)
    np.testing.assert_allclose(ref.kernel_dh(rr, hh), dw_dh, rtol=1e-6, atol=1e-9)


# ----------------------------------------------- (a) brute-force SPH sums, varied h

BOX_A = np.array([1.0, 0.8, 1.2])


@pytest.fixture(scope="module")
def random_fluid() -> dict[str, np.ndarray]:
    """500 uniformly random particles in a non-cubic box, masses within a factor 2,
    non-uniform u and random velocities.

    Uniform random points cluster: at mean density 0.5 a few reach rho > 2 = 1/b, so
    the mean mass density is 0.15 (measured SPH density 0.08-1.13, h 0.14-0.37 < 0.4 =
    Ly/2, f 0.76-3.5 at n_ngb 64).
    """
    rng = np.random.default_rng(1)
    n = 500
    m0 = 0.15 * BOX_A.prod() / n / 1.5
    pos = rng.random((n, 3)) * BOX_A
    mass = m0 * rng.uniform(1.0, 2.0, n)
    u = rng.uniform(0.3, 1.5, n)  # T = u + a rho > 0 everywhere
    vel = rng.normal(0.0, 0.3, (n, 3))
    return {"pos": pos, "vel": vel, "mass": mass, "u": u}


@pytest.mark.parametrize(
    ("momentum", "viscosity", "conduction", "sound_speed", "balsara"),
    [
        (True, True, True, "repulsive", False),
        (True, False, False, "repulsive", False),
        (False, False, True, "repulsive", False),
        (True, True, True, "adiabatic", False),
        (True, True, True, "gadget2", True),
    ],
    ids=["all", "pressure-only", "conduction-only", "adiabatic-c", "gadget2-c-balsara"],
)
def test_density_and_forces_match_brute_force(
    random_fluid: dict[str, np.ndarray],
    momentum: bool,
    viscosity: bool,
    conduction: bool,
    sound_speed: str,
    balsara: bool,
) -> None:
    n_ngb, alpha, kappa0, h_tol = 64, 1.0, 0.05, 1e-10
    p = make_params(
        n_ngb=n_ngb,
        alpha_visc=alpha,
        kappa0=kappa0,
        h_tolerance=h_tol,
        momentum=momentum,
        viscosity=viscosity,
        conduction=conduction,
        viscosity_sound_speed=getattr(E.ViscositySoundSpeed, sound_speed),
        balsara=balsara,
        # The force pass's conduction term (the RKL2 rate is checked against brute force
        # in tests/cpp/test_brute_force.cpp).
        conduction_integrator=E.ConductionIntegrator.in_force_pass,
    )
    f = random_fluid
    sim = E.Simulation(f["pos"], f["vel"], f["mass"], f["u"], BOX_A, p)
    # Internal order throughout; the forces at construction use v and u as given.
    pos, vel = np.array(sim.pos), np.array(sim.vel)
    mass, h, u = np.array(sim.mass), np.array(sim.h), np.array(sim.u)
    np.testing.assert_array_equal(mass, f["mass"][sim.ids])
    assert h.max() < 0.5 * BOX_A.min()  # one periodic image in the support
    assert h.max() / h.min() > 2.0  # h really varies (measured 2.6)

    # h solves (4 pi/3) h^3 rho = n_ngb m to h_tolerance (measured 9.98e-11).
    crit = 4.0 * np.pi / 3.0 * h**3 * sim.rho / (n_ngb * mass) - 1.0
    assert np.max(np.abs(crit)) <= 1.01 * h_tol

    # Eqs. 5 and 7 at the engine's h (measured 0.9e-15 and 1.0e-15).
    rho, fgrad = ref.density_and_f(pos, mass, h, BOX_A)
    np.testing.assert_allclose(sim.rho, rho, rtol=1e-12)
    np.testing.assert_allclose(sim.f, fgrad, rtol=1e-12)

    # Eqs. 12, 13 and the documented signal speed sqrt(2 k T)/(1 - b rho) (measured 1e-15).
    eos = ref.EosParams()
    T = ref.temperature(rho, u, eos)
    P = ref.pressure(rho, T, eos)
    c = np.sqrt(2.0 * eos.k_b * T) / (1.0 - eos.b * rho)
    np.testing.assert_allclose(sim.T, T, rtol=1e-12)
    np.testing.assert_allclose(sim.P, P, rtol=1e-12, atol=1e-12 * np.abs(P).max())
    np.testing.assert_allclose(sim.c, c, rtol=1e-12)

    # The viscosity's sound speed (sph.viscosity_sound_speed) and the Balsara factor.
    c_visc = {
        "repulsive": c,
        "adiabatic": np.sqrt(np.maximum(ref.sound_speed_sq(rho, T, eos), 0.0)),
        "gadget2": np.sqrt(5.0 / 3.0 * np.maximum(P, 0.0) / rho),
    }[sound_speed]
    np.testing.assert_allclose(sim.c_visc, c_visc, rtol=1e-12, atol=1e-14)
    if sound_speed != "repulsive":  # the options really differ on this fluid
        assert np.mean(np.abs(c_visc - c) / c) > 0.1
    f_balsara = None
    if balsara:
        # div v and |curl v| against brute force (measured 1e-15), then Gadget-2's factor.
        div, curl = ref.velocity_gradient(pos, vel, mass, h, rho, BOX_A)
        np.testing.assert_allclose(sim.div_v, div, rtol=1e-10, atol=1e-12 * np.abs(div).max())
        np.testing.assert_allclose(sim.curl_v, curl, rtol=1e-10, atol=1e-12 * curl.max())
        f_balsara = np.abs(div) / (np.abs(div) + curl + 1e-4 * c_visc / h)
        np.testing.assert_allclose(sim.balsara, f_balsara, rtol=1e-10)
        assert 0.05 < f_balsara.mean() < 0.95  # neither limit: the factor matters here
    else:
        assert np.all(np.asarray(sim.balsara) == 1.0)
    r = ref.rates(pos, vel, mass, h, rho, fgrad, P, T, c, BOX_A, alpha, kappa0, c_visc, f_balsara)
    zero3, zero = np.zeros_like(r.acc_pressure), np.zeros_like(r.work)
    acc = (r.acc_pressure if momentum else zero3) + (r.acc_viscous if viscosity else zero3)
    dudt = (
        (r.work if momentum else zero)
        + (r.heating if viscosity else zero)
        + (r.conduction if conduction else zero)
    )
    # Every switched-on term matters at far above the tolerance, so a wrong sign or
    # factor in any one of them fails (measured: each term >= 10 % of the total's scale).
    for on, term, total in [
        (viscosity, r.acc_viscous, acc),
        (viscosity, r.heating, dudt),
        (conduction, r.conduction, dudt),
        (momentum, r.work, dudt),
    ]:
        if on:
            assert np.max(np.abs(term)) > 1e-2 * np.max(np.abs(total))

    # Pair sums (measured max error / max |value|: 0.9e-15 for acc, 1.5e-15 for du/dt).
    scale_a = np.max(np.abs(acc)) if momentum else 1.0
    assert np.max(np.abs(sim.acc - acc)) <= 1e-12 * scale_a
    assert np.max(np.abs(sim.dudt - dudt)) <= 1e-12 * np.max(np.abs(dudt))
    if momentum:
        _check_step_limits(sim, p, r, fgrad, T, dudt)


def _check_step_limits(
    sim: E.Simulation,
    p: E.Params,
    r: ref.Rates,
    fgrad: np.ndarray,
    T: np.ndarray,
    dudt: np.ndarray,
) -> None:
    """The signal speed, the Courant limit and the temperature-change limit against the
    brute-force rates (internal order)."""
    pos, vel = np.array(sim.pos), np.array(sim.vel)
    mass, h = np.array(sim.mass), np.array(sim.h)
    eos = ref.EosParams()
    np.testing.assert_allclose(sim.vsig, r.vsig, rtol=1e-12)
    # The Courant limit min_i C h_i / vsig_i.
    assert sim.limits["courant"] == pytest.approx(np.min(p.courant * h / r.vsig), rel=1e-12)
    # The continuity equation in its grad-h form, which predicts h and enters the
    # temperature-change limit: drho_i/dt = f_i sum_j m_j v_ij . grad_i W(r_ij, h_i).
    d, dist = ref.separations(pos, BOX_A)
    inside = (dist < h[:, None]) & (dist > 0.0)
    F_i = np.where(inside, ref.kernel_gradient_factor(np.where(inside, dist, 1.0), h[:, None]), 0.0)
    v_dot_r = np.einsum("ijk,ijk->ij", vel[:, None, :] - vel[None, :, :], d)
    drho_dt = fgrad * np.sum(mass[None, :] * F_i * v_dot_r, axis=1)
    assert np.max(np.abs(sim.drho_dt - drho_dt)) <= 1e-12 * np.max(np.abs(drho_dt))
    # The temperature-change limit min_i f T_i / |dT_i/dt| from the brute-force rates,
    # dT/dt = (du/dt + a drho/dt) / k_b (eq. 13): a wrong sign of the a term fails.
    dT_dt = (dudt + eos.a * drho_dt) / eos.k_b
    limit = np.min(p.temperature_factor * T / np.abs(dT_dt))
    assert sim.limits["temperature"] == pytest.approx(limit, rel=1e-10)
    wrong_sign = np.min(p.temperature_factor * T / np.abs(dudt - eos.a * drho_dt) * eos.k_b)
    assert abs(wrong_sign / limit - 1.0) > 1e-3


# --------------------------------------------------------- (b) lattice density


def test_lattice_density_is_uniform() -> None:
    n, length, rho0, n_ngb = 10, 1.0, 0.5, 250
    pos = ref.lattice((n, n, n), length / n)
    m = rho0 * length**3 / len(pos)
    p = make_params(n_ngb=n_ngb)
    sim = E.Simulation(
        pos, np.zeros_like(pos), np.full(len(pos), m), np.full(len(pos), 0.5), np.ones(3), p
    )
    rho, h = np.asarray(sim.rho), np.asarray(sim.h)
    # Measured rho/rho0 - 1 = +3.74e-4 at n_ngb 250 (the Wendland self-term bias); the
    # spread over particles and h is round-off (measured 2e-15, 1e-15).
    assert np.max(np.abs(rho / rho0 - 1.0)) < 1e-3
    assert np.ptp(rho) < 1e-12 * rho0
    assert np.ptp(h) < 1e-12 * h.mean()
    # Converged to the neighbour criterion (measured 2e-15).
    crit = 4.0 * np.pi / 3.0 * h**3 * rho / (n_ngb * m) - 1.0
    assert np.max(np.abs(crit)) <= 1.01 * p.h_tolerance
    assert np.all(sim.f > 0.0)


# ------------------------------------------------------- (c) momentum conservation


def test_momentum_conserved_to_round_off() -> None:
    # A disordered (jittered lattice) fluid at rho0 = 0.5 quenched to T0 = 0.8, inside the
    # spinodal, with random velocities: pressure, viscosity and conduction all act.
    n, rho0 = 8, 0.5
    pos = jittered_lattice(n, 1.0, 0.3, seed=2)
    rng = np.random.default_rng(3)
    vel = rng.normal(0.0, 0.2, pos.shape)
    mass = rho0 / n**3 * rng.uniform(0.8, 1.2, n**3)
    p = make_params(n_ngb=64, dt_max=2e-3)
    sim = E.Simulation(pos, vel, mass, np.full(n**3, 0.8 - 2 * rho0), np.ones(3), p)
    sim.set_temperature(0.8)
    P0 = np.array(sim.momentum())
    sim.advance(50)
    P1 = np.array(sim.momentum())
    scale = np.sum(np.asarray(sim.mass)[:, None] * np.abs(sim.vel))
    moved = np.sum(np.asarray(sim.mass)[:, None] * np.abs(np.asarray(sim.vel) - vel[sim.ids]))
    assert moved > 0.1 * scale  # the forces did change the velocities
    # Measured |P(t) - P(0)| / sum m|v| = 1.3e-17 to 5e-17 (engine versions).
    assert np.max(np.abs(P1 - P0)) < 1e-13 * scale

    # After the particles moved, density and f still are the eq. 5 and 7 sums at the
    # engine's h (measured 8e-16) and h meets the neighbour criterion to h_tolerance
    # (measured 9.7e-7 with the default 1e-6).
    h, m = np.array(sim.h), np.array(sim.mass)
    rho, fgrad = ref.density_and_f(np.array(sim.pos), m, h, np.ones(3))
    np.testing.assert_allclose(sim.rho, rho, rtol=1e-12)
    np.testing.assert_allclose(sim.f, fgrad, rtol=1e-12)
    crit = 4.0 * np.pi / 3.0 * h**3 * rho / (p.n_ngb * m) - 1.0
    assert np.max(np.abs(crit)) <= 1.01 * p.h_tolerance


# ---------------------------------------- (d) energy conservation, second order in dt


def test_energy_error_and_trajectory_are_second_order() -> None:
    # PT run (thermostat none) of a supercritical fluid (rho0 = 0.5, T = 1.5 +- 0.2) with
    # random velocities: pressure, viscosity (dissipation into heat) and conduction act.
    # The continuous equations conserve sum m (u + v^2/2) exactly; KDK errs by O(dt^2).
    n, rho0 = 8, 0.5
    pos = jittered_lattice(n, 1.0, 0.2, seed=3)
    rng = np.random.default_rng(4)
    vel = rng.normal(0.0, 0.3, pos.shape)
    T = 1.5 + 0.2 * rng.uniform(-1.0, 1.0, n**3)
    mass = np.full(n**3, rho0 / n**3)
    t_end, checkpoints = 0.12, np.arange(1, 4) * 0.04  # multiples of every dt below
    errors: dict[float, float] = {}
    finals: dict[float, tuple[np.ndarray, np.ndarray]] = {}
    for dt in (4e-3, 2e-3, 1e-3):
        p = make_params(n_ngb=64, dt_max=dt, thermostat=E.ThermostatKind.none, kappa0=0.05)
        sim = E.Simulation(pos, vel, mass, T - 2 * rho0, np.ones(3), p)
        sim.set_temperature(T)
        e0, k0 = total_energy(sim), sim.kinetic_energy()
        worst = 0.0
        for t in checkpoints:
            sim.advance_to(float(t))
            # The step is dt_max throughout: the Courant, acceleration and conduction limits
            # stay above it (measured smallest limit 1.02e-2).
            lim = sim.limits
            assert min(lim["courant"], lim["acceleration"], lim["conduction"]) > dt
            worst = max(worst, abs(total_energy(sim) / e0 - 1.0))
        assert sim.step == round(t_end / dt)
        assert sim.kinetic_energy() < 0.9 * k0  # motion turned into heat (measured 0.23 k0)
        errors[dt] = worst
        finals[dt] = (by_id(sim, np.asarray(sim.u)), by_id(sim, np.asarray(sim.vel)))
    # Measured relative energy errors 1.68e-4, 4.57e-5, 1.19e-5: ratios 3.66 and 3.84.
    assert errors[4e-3] < 5e-4
    assert errors[4e-3] / errors[2e-3] > 3.3
    assert errors[2e-3] / errors[1e-3] > 3.3
    # Self-convergence of the state at t_end: successive differences shrink 4x for a
    # second-order scheme (measured 3.87 for u, 4.08 for v; a first-order prediction of
    # u in the drift gives 2.1 for both while the energy error barely changes).
    for k in range(2):
        coarse = np.max(np.abs(finals[4e-3][k] - finals[2e-3][k]))
        fine = np.max(np.abs(finals[2e-3][k] - finals[1e-3][k]))
        assert coarse / fine > 3.3


# ---------------------------------------------------------------- (e) thermostats


def _frozen_lattice_sim(**kw: object) -> tuple[E.Simulation, np.ndarray]:
    """Frozen particles (momentum off) with conduction off: no heat is released or moved,
    so only the thermostat changes u. Non-uniform T in 1.0 .. 2.0."""
    n, rho0 = 6, 0.5
    pos = jittered_lattice(n, 1.0, 0.2, seed=5)
    T = np.random.default_rng(6).uniform(1.0, 2.0, n**3)
    p = make_params(n_ngb=40, momentum=False, conduction=False, **kw)
    sim = E.Simulation(
        pos, np.zeros_like(pos), np.full(n**3, rho0 / n**3), T - 2 * rho0, np.ones(3), p
    )
    sim.set_temperature(T)
    return sim, T


def test_timescale_thermostat_relaxes_exponentially() -> None:
    T0, tau = 0.8, 0.05
    sim, T_init = _frozen_lattice_sim(
        thermostat=E.ThermostatKind.timescale, T0=T0, tau=tau, dt_max=4e-3
    )
    T_bar0 = sim.mean_temperature()
    assert T_bar0 == pytest.approx(np.mean(T_init), rel=1e-14)
    # Checkpoints off the step grid: advance_to shortens steps, the law stays exact.
    worst = 0.0
    for t in (0.011, 0.05, 0.1234, 0.2):
        sim.advance_to(t)
        expected = T0 + (T_bar0 - T0) * np.exp(-sim.time / tau)
        worst = max(worst, abs(sim.mean_temperature() / expected - 1.0))
        # Eq. 16: every T_i is scaled by the same factor, the profile keeps its shape.
        ratio = by_id(sim, np.asarray(sim.T)) / T_init
        assert np.ptp(ratio) < 1e-12 * ratio.mean()
    assert sim.time == pytest.approx(0.2, abs=1e-12)
    assert abs(sim.mean_temperature() - T0) < 0.05 * abs(T_bar0 - T0)  # it did relax
    # Measured worst relative deviation 6.7e-16.
    assert worst < 1e-12


def test_scaling_thermostat_holds_mean_temperature() -> None:
    # A rho0 = 0.5 fluid quenched to T0 = 0.8 (inside the spinodal) with momentum on:
    # the fluid starts to separate and release heat; ST holds T_bar = T0 every step.
    n, rho0, T0 = 8, 0.5, 0.8
    pos = jittered_lattice(n, 1.0, 0.2, seed=7)
    p = make_params(n_ngb=64, thermostat=E.ThermostatKind.scaling, T0=T0, dt_max=2e-3)
    sim = E.Simulation(
        pos, np.zeros_like(pos), np.full(n**3, rho0 / n**3), np.full(n**3, 0.5), np.ones(3), p
    )
    sim.set_temperature(T0)
    rho_start = np.array(by_id(sim, np.asarray(sim.rho)))
    worst = 0.0
    for _ in range(10):
        sim.advance(10)
        worst = max(worst, abs(sim.mean_temperature() / T0 - 1.0))
    assert sim.kinetic_energy() > 0.0
    assert np.max(np.abs(by_id(sim, np.asarray(sim.rho)) - rho_start)) > 1e-2  # it moved
    assert np.ptp(sim.T) > 1e-3  # the particle temperatures differ; only the mean is held
    # Measured worst relative deviation 1.0e-15.
    assert worst < 1e-13


def test_pure_thermal_frozen_particles_keep_u() -> None:
    sim, _ = _frozen_lattice_sim(thermostat=E.ThermostatKind.none, dt_max=1e-2)
    u0 = by_id(sim, np.asarray(sim.u))
    sim.advance(20)
    assert sim.time > 0.0
    np.testing.assert_array_equal(by_id(sim, np.asarray(sim.u)), u0)


# ------------------------------------------------------------ (f) heat conduction


def test_sound_speed_of_supercritical_vdw_fluid() -> None:
    # Travelling adiabatic wave of relative amplitude 1e-3 in the supercritical fluid
    # T = 1.5, rho = 0.5 (a = 2, b = 0.5), conduction off, viscosity on, thermostat none,
    # in a 48 x 6 x 6 lattice box of length 1 (kh = 0.38 with n_ngb = 100).
    a, b, T0, rho0, eps = 2.0, 0.5, 1.5, 0.5, 1e-3
    n = (48, 6, 6)
    d = 1.0 / n[0]
    lat = ref.lattice(n, d)
    box = np.array(n) * d
    k = 2.0 * np.pi / box[0]
    mass = np.full(len(lat), rho0 * box.prod() / len(lat))
    p = make_params(n_ngb=100, conduction=False, thermostat=E.ThermostatKind.none, dt_max=1.0)

    # The SPH density of the unperturbed lattice (0.50216, +0.43 % kernel bias) is the
    # fluid's density; c_s^2 = 2 k T/(1 - b rho)^2 - 2 a rho there (0.1 % above the
    # value at rho = 0.5).
    rest = E.Simulation(lat, np.zeros_like(lat), mass, np.full(len(lat), T0 - a * rho0), box, p)
    rho_bar = float(np.mean(rest.rho))
    cs = np.sqrt(2.0 * T0 / (1.0 - b * rho_bar) ** 2 - 2.0 * a * rho_bar)

    # Displacement xi = (eps/k) sin(kx): drho/rho = -eps cos(kx); a right-moving wave has
    # v = c_s drho/rho; T follows the adiabat T (1/rho - b) = const (c_v = k_b).
    pos = lat.copy()
    pos[:, 0] += eps / k * np.sin(k * lat[:, 0])
    vel = np.zeros_like(lat)
    vel[:, 0] = -cs * eps * np.cos(k * lat[:, 0])
    sim = E.Simulation(pos, vel, mass, np.full(len(lat), T0 - a * rho0), box, p)
    rho = by_id(sim, np.asarray(sim.rho))
    sim.set_temperature(T0 * (1.0 / rho_bar - b) / (1.0 / rho - b))

    times, phases = [], []
    for t in np.linspace(0.0, box[0] / cs, 21):  # one period
        sim.advance_to(float(t))
        x = np.asarray(sim.pos)[:, 0]
        mode = np.mean(np.asarray(sim.vel)[:, 0] * np.exp(-1j * k * x))
        times.append(sim.time)
        phases.append(np.angle(mode))
    omega = -np.polyfit(times, np.unwrap(phases), 1)[0]  # mode ~ exp(-i omega t)
    # Measured omega / (c_s k) - 1 = +0.19 % (+1.3 % at n_ngb 64, +5.4 % at 50).
    assert omega / k == pytest.approx(cs, rel=0.015)


# --------------------------------------------------------- (h) Sod shock tube


def _sod_l1(n_dense: int) -> dict[str, float]:
    """Sod tube, ideal gas gamma = 2 (a = b = 0, P = rho u), in a periodic box 1 x Ly x Ly:
    rho = 1, P = 1 in [0.25, 0.75) (lattice spacing d = 0.5 / n_dense), rho = 0.125,
    P = 0.1 outside (spacing 2 d), equal masses, Ly = 12 d. Conduction off, viscosity on,
    thermostat none, n_ngb = 100 (h = 5.75 d < Ly/2 in the light gas). At t = 0.1 the two
    mirror-image problems have not met (shock at 0.946, rarefaction head at 0.609).

    Returns volume-weighted L1 errors of rho, v_x and P over the folded slab [0.5, 1).
    """
    ny = 12
    d = 0.5 / n_dense
    dense = ref.lattice((n_dense, ny, ny), d)
    dense[:, 0] += 0.25
    light = ref.lattice((n_dense // 2, ny // 2, ny // 2), 2.0 * d)
    light[:, 0] = np.mod(light[:, 0] + 0.75, 1.0)
    pos = np.vstack([dense, light])
    u = np.r_[np.full(len(dense), 1.0 / 1.0), np.full(len(light), 0.1 / 0.125)]  # u = P/rho
    mass = np.full(len(pos), 1.0 * d**3)
    box = np.array([1.0, ny * d, ny * d])
    p = make_params(
        a=0.0,
        b=0.0,
        n_ngb=100,
        conduction=False,
        viscosity=True,
        thermostat=E.ThermostatKind.none,
        dt_max=1.0,
    )
    sim = E.Simulation(pos, np.zeros_like(pos), mass, u, box, p)
    t = 0.1
    sim.advance_to(t)
    rho = np.array(sim.rho)
    return sod_l1_errors(sim.pos[:, 0], sim.vel[:, 0], rho, sim.P, np.asarray(sim.mass) / rho, t)


def test_sod_shock_tube_converges_to_exact_riemann() -> None:
    coarse = _sod_l1(25)  # 4032 particles
    fine = _sod_l1(50)  # 8100 particles
    finest = _sod_l1(100)  # 16200 particles
    # Measured L1 (n_dense 25, 50, 100): rho 0.0169, 0.0153, 0.0141; v 0.0566, 0.0409,
    # 0.0341; P 0.0325, 0.0249, 0.0207. rho converges slowly: its error is dominated by
    # the contact (the SPH pressure blip) and the kernel's density bias at fixed n_ngb.
    assert finest["rho"] < 0.02
    assert finest["v"] < 0.05
    assert finest["P"] < 0.03
    assert finest["rho"] < fine["rho"] < coarse["rho"]
    assert coarse["v"] / fine["v"] > 1.15  # measured 1.38
    assert fine["v"] / finest["v"] > 1.08  # measured 1.20
    assert coarse["P"] / fine["P"] > 1.15  # measured 1.31
    assert fine["P"] / finest["P"] > 1.08  # measured 1.20


def test_temperature_change_limit(random_fluid: dict[str, np.ndarray]) -> None:
    """dt <= f T_i / |dT_i/dt| with dT/dt = (du/dt + a drho/dt)/k_b (eq. 13); f = 0 is off."""
    f = random_fluid
    p = make_params(n_ngb=64)
    assert p.temperature_factor == 0.3  # the default
    sim = E.Simulation(f["pos"], f["vel"], f["mass"], f["u"], BOX_A, p)
    eos = ref.EosParams()
    dT_dt = (np.asarray(sim.dudt) + eos.a * np.asarray(sim.drho_dt)) / eos.k_b
    expected = np.min(0.3 * np.asarray(sim.T) / np.abs(dT_dt))
    assert sim.limits["temperature"] == pytest.approx(expected, rel=1e-12)
    off = E.Simulation(
        f["pos"], f["vel"], f["mass"], f["u"], BOX_A, make_params(n_ngb=64, temperature_factor=0.0)
    )
    assert off.limits["temperature"] == np.inf


def test_neighbour_number_below_the_self_term_is_refused() -> None:
    """N_ngb <= 20 has no h (a particle's own kernel holds 20.6 of its masses): refused."""
    pos = jittered_lattice(4, 1.0, 0.1, seed=1)
    mass = np.full(len(pos), 0.5 / len(pos))
    with pytest.raises(ValueError, match=r"n_ngb must be >= 21.*20\.6.*got 20"):
        E.Simulation(
            pos, np.zeros_like(pos), mass, np.ones(len(pos)), np.ones(3), make_params(n_ngb=20)
        )
    sim = E.Simulation(
        pos, np.zeros_like(pos), mass, np.ones(len(pos)), np.ones(3), make_params(n_ngb=21)
    )
    assert np.all(np.asarray(sim.h) > 0.0)
