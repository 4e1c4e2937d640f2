"""Heat conduction in the engine against the analytic decay of a sine mode.

The fundamental temperature mode of a frozen lattice decays at kappa0 k^2 / c_v (explicit
conduction in the force pass, and RKL2 super-time-steps); the default and the longest
RKL2 steps stay stable; the automatic integrator uses RKL2 only where the explicit limit
would bind the step.
"""

from __future__ import annotations

import numpy as np
import pytest
import sph_reference as ref
from engine_helpers import by_id, make_params

from spinodal import _engine as E


def _conduction_lattice(n_ngb: int, **kw: object) -> tuple[E.Simulation, float, float]:
    """Frozen cubic lattice 48 x 6 x 6 (elongated along x), rho0 = 0.5 with the paper's
    vdW constants, and T = 1.5 + 0.1 sin(2 pi x / Lx).

    The vdW EOS is kept (not a = 0): with frozen particles rho is constant, so
    u = k_b T - a rho differs from the ideal gas by a constant per particle and the
    temperature obeys k_b dT/dt = du/dt either way; keeping a = 2 runs the paper's EOS.
    Returns the simulation, k and the amplitude dT.
    """
    n = (48, 6, 6)
    d = 1.0 / n[0]
    pos = ref.lattice(n, d)
    box = np.array(n) * d
    k = 2.0 * np.pi / box[0]
    dT = 0.1
    T = 1.5 + dT * np.sin(k * pos[:, 0])
    mass = np.full(len(pos), 0.5 * box.prod() / len(pos))
    p = make_params(n_ngb=n_ngb, momentum=False, conduction=True, **kw)
    sim = E.Simulation(pos, np.zeros_like(pos), mass, T - 2 * 0.5, box, p)
    sim.set_temperature(T)
    return sim, k, dT


def _mode_amplitude(sim: E.Simulation, values: np.ndarray, k: float) -> float:
    """Projection 2 <q sin(k x)> of a quantity on the fundamental sine mode."""
    x = np.asarray(sim.pos)[:, 0]
    return float(2.0 * np.mean((values - np.mean(values)) * np.sin(k * x)))


def _fundamental_mode_fit(sim: E.Simulation, k: float) -> tuple[float, float]:
    """Sine amplitude of T on the fundamental mode, and the largest deviation of T from
    that mode (sine and cosine): 0 to round-off while no other mode has grown."""
    x = np.asarray(sim.pos)[:, 0]
    T = np.asarray(sim.T)
    a_sin = _mode_amplitude(sim, T, k)
    a_cos = float(2.0 * np.mean((T - T.mean()) * np.cos(k * x)))
    residual = T - T.mean() - a_sin * np.sin(k * x) - a_cos * np.cos(k * x)
    return a_sin, float(np.max(np.abs(residual)))


# Explicit conduction only inside its limit (beyond it, it is unstable: the next tests).
@pytest.mark.parametrize(
    ("integrator", "steps_per_explicit_limit"),
    [("in_force_pass", 0.01 / 0.015), ("rkl2", 0.01 / 0.015), ("rkl2", 40.0)],
)
def test_conduction_mode_decays_at_kappa0_k2(
    integrator: str, steps_per_explicit_limit: float
) -> None:
    """The fundamental mode decays at kappa0 k^2 / c_v, explicitly and with RKL2 steps of
    40 times the explicit limit (s = 13 stages)."""
    kappa0, n_ngb = 0.05, 100
    kind = getattr(E.ConductionIntegrator, integrator)
    probe, _, _ = _conduction_lattice(n_ngb, kappa0=kappa0)
    # 0.01 h^2 / kappa0 is well inside the explicit stability limit (see the next test).
    dt = steps_per_explicit_limit * 0.015 * probe.h[0] ** 2 / kappa0
    sim, k, dT = _conduction_lattice(n_ngb, kappa0=kappa0, dt_max=dt, conduction_integrator=kind)
    rate = kappa0 * k**2 / 1.0  # c_v = k_b = 1
    assert sim.dt == pytest.approx(dt, rel=1e-12)  # no other limit binds

    # Sign: heat flows from hot to cold, u falls on the hot crest.
    u0 = np.asarray(sim.u).copy()
    sim.advance(1)
    assert _mode_amplitude(sim, np.asarray(sim.u) - u0, k) < 0.0
    if kind == E.ConductionIntegrator.rkl2:
        assert sim.limits["conduction_stages"] == (
            2 if dt < 0.015 * probe.h[0] ** 2 / kappa0 else 13
        )
    e_int0 = sim.internal_energy()

    times, amps = [], []
    for t in np.linspace(sim.time, 0.5 / rate, 6):
        sim.advance_to(float(t))
        times.append(sim.time)
        amps.append(_mode_amplitude(sim, np.asarray(sim.T), k))
    # Within 3 % of the decay so far (the SPH rate's own bias, below), and (rate dt)^2 / 2:
    # u between the ends of a step is interpolated by its half kicks (RKL2's steps).
    decay = rate * times[0]
    interpolation = 0.5 * (rate * dt) ** 2
    assert amps[0] == pytest.approx(dT * np.exp(-decay), rel=0.03 * decay + interpolation + 1e-4)
    fit_rate = -np.polyfit(times, np.log(amps), 1)[0]
    # Measured fit_rate / (kappa0 k^2) - 1 = -1.41 % at n_ngb 100 (-2.2 % at 64, -5.7 % at
    # 50: the SPH Laplacian's n_ngb bias, including the +0.43 % density bias in m/rho).
    assert fit_rate == pytest.approx(rate, rel=0.03)
    # Conduction only moves heat: sum m u is conserved (measured 1e-15 relative).
    assert sim.internal_energy() == pytest.approx(e_int0, rel=1e-12)


def test_rkl2_matches_explicit_conduction_at_second_order() -> None:
    """RKL2 with 20 and 40 times the explicit step against a converged explicit run, on
    the fundamental mode plus its fifth harmonic (which decays 25 times faster)."""
    kappa0, n_ngb = 0.05, 64
    probe, _, _ = _conduction_lattice(n_ngb, kappa0=kappa0)
    dt_explicit = 0.015 * probe.h[0] ** 2 / kappa0
    runs = {}
    for name, kind, dt in (
        ("explicit", E.ConductionIntegrator.in_force_pass, 0.5 * dt_explicit),
        ("rkl2_20", E.ConductionIntegrator.rkl2, 20.0 * dt_explicit),
        ("rkl2_40", E.ConductionIntegrator.rkl2, 40.0 * dt_explicit),
    ):
        sim, k, dT = _conduction_lattice(
            n_ngb, kappa0=kappa0, dt_max=dt, conduction_integrator=kind
        )
        x = np.asarray(sim.pos)[:, 0]
        T = np.asarray(sim.T) + 0.5 * dT * np.sin(5 * k * x)
        sim.set_temperature(by_id(sim, T))
        sim.advance_to(400.0 * dt_explicit)
        runs[name] = by_id(sim, np.asarray(sim.T))
    error_20 = np.max(np.abs(runs["rkl2_20"] - runs["explicit"]))
    error_40 = np.max(np.abs(runs["rkl2_40"] - runs["explicit"]))
    # Measured 5.9e-4 dT at 40 times the explicit step, below the SPH operator's own bias
    # (1.4 % in the rate), and second order: the error falls about 4 times when the step
    # is halved.
    assert error_40 < 2e-3 * dT
    assert 2.5 < error_40 / error_20 < 6.0


def test_conduction_default_time_step_is_stable() -> None:
    # With the default conduction_factor the step is dt = factor h^2 k_b / kappa0. The
    # update of u (kick, predict u + dt du/dt, kick) is stable for lambda dt < 1, lambda
    # the largest decay rate of the SPH conduction operator: on a cubic lattice
    # lambda_max h^2 / kappa0 = 34.0 (checkerboard mode, h = 2.27-2.88 spacings), so a
    # factor above ~0.029 amplifies round-off exponentially (measured: 0.03 stable,
    # 0.04 and the default 0.1 end in T < 0 within ~30 steps). A stable run keeps the
    # temperature a pure sine mode to round-off.
    sim, k, dT = _conduction_lattice(
        64, kappa0=0.05, dt_max=1.0, conduction_integrator=E.ConductionIntegrator.in_force_pass
    )
    assert sim.dt == sim.limits["conduction"]  # the conduction limit sets the step
    factor = sim.params.conduction_factor
    try:
        sim.advance(80)
    except E.NumericalError as err:
        pytest.fail(
            f"conduction_factor = {factor} (dt = {sim.dt:.3g}) is explicitly unstable: "
            f"{err}; the lattice limit is about 0.03"
        )
    a_sin, residual = _fundamental_mode_fit(sim, k)
    assert residual < 1e-9 * dT
    assert 0.0 < a_sin < dT


def test_rkl2_longest_step_is_stable() -> None:
    # With dt_max = 1 the RKL2 step is its own limit, (s^2 + s - 2)/4 = 104.5 times the
    # explicit one at s = max_stages = 20: a stable super-step keeps the temperature a
    # pure sine mode to round-off (an unstable one amplifies the checkerboard mode).
    sim, k, dT = _conduction_lattice(
        64, kappa0=0.05, dt_max=1.0, conduction_integrator=E.ConductionIntegrator.rkl2
    )
    assert sim.dt == sim.limits["conduction"]
    assert sim.dt == pytest.approx(104.5 * sim.limits["conduction_explicit"], rel=1e-12)
    sim.advance(30)
    assert sim.limits["conduction_stages"] == 20
    a_sin, residual = _fundamental_mode_fit(sim, k)
    assert residual < 1e-9 * dT
    # 30 steps of 104.5 explicit limits: exp(-kappa0 k^2 t) within the SPH rate's bias.
    t = sim.time
    assert a_sin == pytest.approx(dT * np.exp(-0.05 * k**2 * t), rel=0.03 * 0.05 * k**2 * t)


@pytest.mark.parametrize("dt_over_explicit", [0.5, 1.2, 10.0])
def test_automatic_conduction_uses_rkl2_only_where_explicit_would_bind(
    dt_over_explicit: float,
) -> None:
    probe, _, _ = _conduction_lattice(64, kappa0=0.05)
    dt_explicit = 0.015 * probe.h[0] ** 2 / 0.05
    sim, k, dT = _conduction_lattice(64, kappa0=0.05, dt_max=dt_over_explicit * dt_explicit)
    assert sim.params.conduction_integrator == E.ConductionIntegrator.automatic  # the default
    u0 = np.asarray(sim.u).copy()
    sim.advance(3)
    rkl2 = dt_over_explicit > sim.params.conduction_rkl2_ratio
    assert sim.limits["conduction_rkl2"] == rkl2
    assert (sim.limits["conduction_stages"] > 0) == rkl2
    # Between 1 and conduction_rkl2_ratio (1.3) explicit steps are cheaper: dt is their limit.
    expected = dt_over_explicit if rkl2 or dt_over_explicit <= 1.0 else 1.0
    assert sim.dt == pytest.approx(expected * dt_explicit, rel=1e-9)
    assert _mode_amplitude(sim, np.asarray(sim.u) - u0, k) < 0.0  # heat flowed downhill


# --------------------------------------------------------------- (g) sound speed
