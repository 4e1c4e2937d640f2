"""Tests of spinodal.analysis.fits: growth-law fits (Table I) and reflection points (Table II)."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from scipy import stats
from scipy.interpolate import PchipInterpolator

from spinodal.analysis.fits import (
    FORMS,
    FitResult,
    best_fit,
    best_form,
    early_stage_interval,
    fit_growth,
    growth_model,
    reflection_points,
    sample_scatter,
)
from spinodal.paper.reference import PAPER_TABLE_I, PAPER_TABLE_II

# Output cadence of the paper's diagnostics (Delta t = 0.05), as float sample times.
T = np.arange(0, 1001) * 0.05

# (form, amplitude, beta, t_start, t_end): parameters modelled on Table I rows.
CASES = [
    ("exp", 0.01, 2.23, 0.35, 0.70),
    ("power", 0.05, 0.46, 0.20, 2.00),
    ("log", 0.10, 0.401, 4.05, 5.55),
]


def synthetic(form: str, amp: float, beta: float, rel_noise: float, seed: int) -> np.ndarray:
    """xi(t) from one growth law with Gaussian noise of rel_noise times its scale."""
    with np.errstate(divide="ignore", invalid="ignore"):
        xi = growth_model(form)(T, amp, beta)
    rng = np.random.default_rng(seed)
    return xi * (1.0 + rel_noise * rng.standard_normal(T.size))


@pytest.mark.parametrize("form, amp, beta, t0, t1", CASES)
def test_exact_data_recovers_parameters(form, amp, beta, t0, t1):
    with np.errstate(divide="ignore", invalid="ignore"):
        xi = growth_model(form)(T, amp, beta)
    res = fit_growth(T, xi, form, t0, t1)
    assert res.beta == pytest.approx(beta, rel=1e-8)
    assert res.amplitude == pytest.approx(amp, rel=1e-8)
    assert res.r2 == pytest.approx(1.0, abs=1e-12)
    assert res.rss < 1e-20
    assert (res.form, res.t_start, res.t_end) == (form, t0, t1)


@pytest.mark.parametrize("form, amp, beta, t0, t1", CASES)
def test_noisy_data_recovers_beta_within_error(form, amp, beta, t0, t1):
    xi = synthetic(form, amp, beta, rel_noise=3e-3, seed=7)
    res = fit_growth(T, xi, form, t0, t1)
    assert abs(res.beta - beta) < 3.0 * res.beta_err
    assert 0.0 < res.beta_err < 0.05 * beta
    assert abs(res.amplitude - amp) < 3.0 * res.amplitude_err
    assert res.r2 > 0.99
    # Residuals match the injected noise: rss/(n - 2) ~ (3e-3 * xi)^2.
    sel = (T >= t0 - 1e-9) & (T <= t1 + 1e-9)
    assert res.n_points == int(sel.sum())
    with np.errstate(divide="ignore", invalid="ignore"):
        clean = growth_model(form)(T[sel], amp, beta)
    expected = np.mean((3e-3 * clean) ** 2)
    assert 0.3 < res.rss / (res.n_points - 2) / expected < 3.0


@pytest.mark.parametrize("form, amp, beta, t0, t1", CASES)
def test_best_fit_picks_generating_form(form, amp, beta, t0, t1):
    xi = synthetic(form, amp, beta, rel_noise=2e-3, seed=11)
    results = best_fit(T, xi, t0, t1)
    assert set(results) == set(FORMS)
    assert best_form(results) == form
    assert next(iter(results)) == form  # ordered best first
    r2 = {k: v.r2 for k, v in results.items()}
    assert r2[form] == max(r2.values())  # lowest RSS <=> highest R^2


def test_error_scales_linearly_with_noise():
    form, amp, beta, t0, t1 = CASES[0]
    rng = np.random.default_rng(3)
    eps = rng.standard_normal(T.size)
    xi = growth_model(form)(T, amp, beta)
    errs = [fit_growth(T, xi + s * 1e-4 * eps, form, t0, t1).beta_err for s in (1.0, 4.0)]
    assert errs[1] / errs[0] == pytest.approx(4.0, rel=0.1)


def test_error_bars_are_calibrated():
    """(beta_hat - beta)/beta_err follows Student's t with n - 2 degrees of freedom."""
    form, amp, beta, t0, t1 = CASES[0]
    xi = growth_model(form)(T, amp, beta)
    z = []
    for seed in range(400):
        noise = 2e-4 * np.random.default_rng(seed).standard_normal(T.size)
        res = fit_growth(T, xi + noise, form, t0, t1)
        z.append((res.beta - beta) / res.beta_err)
    q = stats.t.ppf(0.975, res.n_points - 2)
    coverage = np.mean(np.abs(np.array(z)) < q)
    assert 0.92 < coverage < 0.98


def test_fit_ignores_nan_and_includes_float_sample_times():
    t = np.arange(20) * 0.05  # 0.15000000000000002 etc.
    xi = growth_model("exp")(t, 0.01, 3.0)
    xi[5] = np.nan
    res = fit_growth(t, xi, "exp", 0.15, 0.30)
    assert res.n_points == 3  # 0.15, 0.20 (0.25 is NaN), 0.30
    assert res.beta == pytest.approx(3.0, rel=1e-8)


def test_scale_alias_and_result_is_frozen():
    xi = growth_model("power")(T, 0.05, 0.5)
    res = fit_growth(T, xi, "scale", 0.35, 0.65)
    assert isinstance(res, FitResult) and res.form == "power"
    np.testing.assert_allclose(res(T[7:14]), xi[7:14], rtol=1e-8)
    with pytest.raises(dataclasses.FrozenInstanceError):
        res.beta = 1.0  # type: ignore[misc]


def test_fit_errors():
    xi = growth_model("exp")(T, 0.01, 2.0)
    with pytest.raises(ValueError, match="at least 3"):
        fit_growth(T, xi, "exp", 0.35, 0.40)
    with pytest.raises(ValueError, match="xi > 0"):
        fit_growth(T, xi - 0.0105, "exp", 0.0, 1.0)
    with pytest.raises(ValueError, match="xi > 0"):
        fit_growth(T, -xi, "power", 0.1, 1.0)
    with pytest.raises(ValueError, match="t > 0"):
        fit_growth(T, xi, "power", 0.0, 1.0)
    with pytest.raises(ValueError, match="t > 0"):
        fit_growth(T, xi, "log", 0.0, 1.0)
    with pytest.raises(ValueError, match="unknown growth form"):
        fit_growth(T, xi, "cubic", 0.1, 1.0)
    # best_fit leaves out forms that cannot be fitted (t = 0 in the interval).
    results = best_fit(T, xi, 0.0, 1.0)
    assert list(results) == ["exp"]


# A planted liquid-density history: the liquid appears at t = 0.1, rho_l rises to a
# maximum at t1 = 0.65, falls to a minimum at t2 = 2.65 and rises again (Table II,
# T0 = 0.8, tau = 10).  Pchip keeps the extrema exactly at the knots.
_PLANTED = PchipInterpolator([0.1, 0.65, 2.65, 6.0, 50.0], [0.67, 1.30, 1.22, 1.38, 1.42])
RHO_PLANTED = np.where(T >= 0.1 - 1e-9, _PLANTED(np.maximum(T, 0.1)), np.nan)


@pytest.mark.parametrize("seed", range(5))
def test_reflection_points_planted_pair(seed):
    noise = 2e-4 * np.random.default_rng(seed).standard_normal(T.size)
    rp = reflection_points(T, RHO_PLANTED + noise)
    assert rp is not None
    t1, t2 = rp
    assert t1 == pytest.approx(0.65, abs=0.051)
    assert t2 == pytest.approx(2.65, abs=0.11)
    assert reflection_points(T, RHO_PLANTED) == pytest.approx((0.65, 2.65), abs=1e-9)
    assert reflection_points(T, RHO_PLANTED, smooth=1) == pytest.approx((0.65, 2.65))


def test_sample_scatter_measures_the_noise_not_the_trend():
    rng = np.random.default_rng(3)
    trend = 1.0 + 0.05 * np.sin(T / 3.0)  # rho_l's slow change in a stage
    for sigma in (1e-4, 1e-3):
        measured = sample_scatter(trend + sigma * rng.standard_normal(T.size))
        assert measured == pytest.approx(sigma * (1 - 1 / 7) ** 0.5, rel=0.1)
    assert sample_scatter(trend) < 1e-3 * 0.05  # a smooth trend alone: far below either


def test_a_wiggle_within_the_noise_does_not_end_the_intermediate_stage():
    # A slowly falling stage (1.30 at t1 = 0.65 to 1.285 at t2 = 2.65) in a small system:
    # noise of 2e-3 per sample and a bump of 4e-3 at t = 1.6 (domains merging). The 2e-3
    # relative tolerance alone (2.6e-3) often takes a dip before the bump for t2; three
    # times the series' own scatter (5.6e-3) does not.
    planted = PchipInterpolator([0.1, 0.65, 2.65, 6.0, 50.0], [0.67, 1.30, 1.285, 1.38, 1.42])
    rho = np.where(T >= 0.1 - 1e-9, planted(np.maximum(T, 0.1)), np.nan)
    rho = rho + 4e-3 * np.exp(-(((T - 1.6) / 0.15) ** 2))
    fooled = 0
    for seed in range(8):
        noisy = rho + 2e-3 * np.random.default_rng(seed).standard_normal(T.size)
        t1, t2 = reflection_points(T, noisy)
        assert t1 == pytest.approx(0.65, abs=0.35)
        assert t2 == pytest.approx(2.65, abs=0.25)
        fooled += reflection_points(T, noisy, noise_sigmas=0.0)[1] < 1.6
    assert fooled >= 2


def test_reflection_points_none_without_intermediate_stage():
    monotone = np.where(T >= 0.1, 1.45 - 0.78 * np.exp(-T), np.nan)
    assert reflection_points(T, monotone) is None
    for seed in range(10):
        noise = 3e-4 * np.random.default_rng(seed).standard_normal(T.size)
        trend = np.where(T >= 0.1, 1.0 + 0.004 * T, np.nan)
        assert reflection_points(T, trend + noise) is None
        assert reflection_points(T, trend + noise, smooth=1) is None
    # A maximum that is never followed by a re-increase is not a max/min pair.
    peak_only = np.where(T >= 0.1, 1.3 - 0.3 * (T - 1.0) ** 2 / (1.0 + (T - 1.0) ** 2), 0.0)
    assert reflection_points(T, peak_only) is None
    assert reflection_points(T[:2], RHO_PLANTED[:2]) is None


def test_reflection_tolerance_is_operative():
    # A dip of 0.1 % is below the default tolerance (0.2 %); 1 % is above it.
    base = np.where(T >= 0.1, 1.3 - 0.6 * np.exp(-5.0 * T), np.nan)
    bump = np.exp(-(((T - 2.0) / 0.4) ** 2))
    assert reflection_points(T, base * (1.0 - 0.001 * (T > 1.0) * bump)) is None
    rp = reflection_points(T, base - 0.013 * np.where(T > 1.0, np.sin(np.pi * (T - 1.0)), 0.0))
    assert rp is not None and rp[0] < rp[1]
    assert reflection_points(T, base - 0.0013 * bump, rel_tol=1e-4) is not None


def test_early_stage_interval_inflection_and_reflection():
    # Logistic growth from t = 0.15: accelerating until its inflection at t = 0.7.
    xi = np.where(T >= 0.15 - 1e-9, 0.3 / (1.0 + np.exp(-6.0 * (T - 0.7))), np.nan)
    auto = early_stage_interval(T, xi)
    assert auto.t_start == pytest.approx(0.15)
    assert auto.t_end == pytest.approx(0.70)
    assert auto.end_rule == "inflection"
    # With rho_l the earlier reflection point t1 = 0.65 ends the early stage.
    auto = early_stage_interval(T, xi, RHO_PLANTED)
    assert (auto.t_end, auto.end_rule) == (pytest.approx(0.65), "reflection")
    res = fit_growth(T, xi, "exp")  # automatic interval
    assert (res.t_start, res.t_end) == (pytest.approx(0.15), pytest.approx(0.70))


def test_early_stage_interval_fallback_span_and_start():
    # Power-law growth has no inflection: without rho_l the span rule applies.
    xi = np.where(T >= 0.35 - 1e-9, 0.05 * T**0.46, 0.0)
    xi[8] = 0.01  # an isolated flicker of liquid at t = 0.40 is not the start ...
    xi[9] = np.nan
    auto = early_stage_interval(T, xi)
    assert auto.t_start == pytest.approx(0.50)  # ... the persistent liquid from 0.50 is
    assert (auto.t_end, auto.end_rule) == (pytest.approx(1.0), "span")
    with pytest.raises(ValueError, match="no liquid"):
        early_stage_interval(T, np.full(T.size, np.nan))


def test_paper_table_i():
    tab = PAPER_TABLE_I
    assert len(tab) == 10
    assert set(tab["form"]) == set(FORMS)
    assert set(tab["type"]) == {"exp", "scale", "log"}
    row = tab[(tab.T0 == 0.8) & (tab.log10_tau == -4)].iloc[0]
    assert (row.type, row.t_start, row.t_end, row.beta, row.beta_err) == (
        "exp",
        0.35,
        0.70,
        2.23,
        0.04,
    )
    row = tab[(tab.T0 == 0.7) & (tab.log10_tau == 1)].iloc[0]
    assert (row.beta, row.beta_err, bool(row.plateau)) == (0.460, 0.008, True)
    assert tab.loc[0, "beta_err"] == 0.43  # 6.88(43)
    assert (tab.plateau == (tab.log10_tau == 1)).all()
    assert (tab.t_end > tab.t_start).all()
    np.testing.assert_allclose(tab.tau, 10.0**tab.log10_tau)


def test_paper_table_ii():
    tab = PAPER_TABLE_II
    assert len(tab) == 13
    np.testing.assert_allclose(tab.t2 - tab.t1, tab.delta_t, atol=1e-12)
    pt = tab[tab.log10_tau == "PT"]
    assert len(pt) == 5 and np.isinf(pt.tau).all()
    row = tab[(tab.T0 == 1.0) & (tab.log10_tau == "PT")].iloc[0]
    assert (row.t1, row.t2, row.delta_t) == (6.20, 9.70, 3.50)
    # The intermediate stage is longest without a thermostat (PT) at each T0.
    for _, group in tab.groupby("T0"):
        assert group.delta_t.idxmax() == group[group.log10_tau == "PT"].index[0]
