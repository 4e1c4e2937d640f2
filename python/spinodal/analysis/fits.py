"""Early-stage domain-growth fits and liquid-density reflection points.

Pütz & Nielaba, Phys. Rev. E 94, 022616 (2016), Sec. III A (Table I) and Sec. III B
(Table II).

Table I fits the early-stage characteristic length xi_l(t) of the liquid (eq. 17)
with one of three two-parameter growth laws,

    exp:    xi = A exp(beta t)
    power:  xi = A t^beta          (the paper's "scale")
    log:    xi = A log10(beta t)

by unweighted nonlinear least squares; beta_err is the *asymptotic standard error*
(the square root of the diagonal of the covariance matrix, scaled by the residual
variance RSS/(n - 2), which is what gnuplot and scipy's ``curve_fit`` report).

Table II lists the two reflection points of the median liquid density rho_l(t):
t1, its first local maximum, and t2, the following local minimum; the interval
between them is the intermediate stage (the plateau of xi_l).

The paper's own values are :mod:`spinodal.paper.reference`.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np
import numpy.typing as npt
from scipy.ndimage import uniform_filter1d
from scipy.optimize import curve_fit

FORMS: tuple[str, ...] = ("exp", "power", "log")
_ALIASES = {"scale": "power", "exponential": "exp", "logarithmic": "log"}

# Default relative tolerance of reflection_points: a maximum of rho_l counts only if
# rho_l then drops by more than this fraction of its largest value (and a minimum
# only if it then rises again by as much).  The median liquid density of an SPH run
# with 1e5 particles scatters by ~1e-4 relative, well below this.
REFLECTION_REL_TOL = 2e-3
# ... and, in a small system, only if the swing also exceeds this many times the
# series' own sample-to-sample scatter (sample_scatter): with a few thousand liquid
# particles rho_l wiggles by several 1e-3 as domains merge, and the first such wiggle
# would otherwise be taken for the end of the intermediate stage.
REFLECTION_NOISE_SIGMAS = 3.0
REFLECTION_NOISE_WINDOW = 7  # samples: 0.35 in time at the paper's output interval

__all__ = [
    "FORMS",
    "FitResult",
    "EarlyStageInterval",
    "growth_model",
    "fit_growth",
    "best_fit",
    "best_form",
    "early_stage_interval",
    "reflection_points",
    "EarlyStageFit",
    "fit_early_stage",
]


def canonical_form(form: str) -> str:
    name = _ALIASES.get(form.lower(), form.lower())
    if name not in FORMS:
        raise ValueError(f"unknown growth form {form!r}; expected one of {FORMS}")
    return name


def growth_model(form: str) -> Callable[[np.ndarray, float, float], np.ndarray]:
    """The model function f(t, amplitude, beta) of a growth form ("scale" = "power")."""
    name = canonical_form(form)
    if name == "exp":
        return lambda t, amp, beta: amp * np.exp(beta * t)
    if name == "power":
        return lambda t, amp, beta: amp * np.power(t, beta)
    return lambda t, amp, beta: amp * np.log10(beta * t)


@dataclass(frozen=True)
class FitResult:
    """Result of one growth-law fit over [t_start, t_end] (Table I).

    beta_err and amplitude_err are asymptotic standard errors; rss is the residual
    sum of squares and r2 = 1 - rss/tss the coefficient of determination.
    """

    form: str
    t_start: float
    t_end: float
    beta: float
    beta_err: float
    amplitude: float
    amplitude_err: float
    rss: float
    r2: float
    n_points: int

    def __call__(self, t: npt.ArrayLike) -> np.ndarray:
        """Evaluate the fitted law at times t (for overlays such as Fig. 5)."""
        t = np.asarray(t, dtype=float)
        return growth_model(self.form)(t, self.amplitude, self.beta)


class EarlyStageInterval(NamedTuple):
    """Automatic fit interval; end_rule is "reflection", "inflection" or "span"."""

    t_start: float
    t_end: float
    end_rule: str


def _select(
    t: npt.ArrayLike, xi: npt.ArrayLike, t_start: float, t_end: float
) -> tuple[np.ndarray, np.ndarray]:
    t = np.asarray(t, dtype=float)
    xi = np.asarray(xi, dtype=float)
    if t.shape != xi.shape or t.ndim != 1:
        raise ValueError(f"t and xi must be 1-d arrays of one length: {t.shape} {xi.shape}")
    if not t_end > t_start:
        raise ValueError(f"empty fit interval: t_start = {t_start}, t_end = {t_end}")
    # Sample times such as 0.15000000000000002 belong to the interval [0.15, ...].
    eps = 1e-9 * max(1.0, abs(t_start), abs(t_end))
    mask = np.isfinite(t) & np.isfinite(xi) & (t >= t_start - eps) & (t <= t_end + eps)
    if mask.sum() < 3:
        raise ValueError(
            f"only {int(mask.sum())} finite samples in the fit interval "
            f"[{t_start}, {t_end}]; a two-parameter fit needs at least 3"
        )
    return t[mask], xi[mask]


def _initial_guess(form: str, t: np.ndarray, xi: np.ndarray) -> tuple[float, float]:
    """Start values from the linearised laws (log-linear regressions)."""
    if form in ("exp", "power") and np.any(xi <= 0.0):
        raise ValueError(
            f"the {form} form needs xi > 0 in the fit interval (it fits log xi); "
            f"min xi = {xi.min()}"
        )
    if form in ("power", "log") and np.any(t <= 0.0):
        raise ValueError(f"the {form} form needs t > 0 in the fit interval; t_min = {t.min()}")
    if form == "exp":  # ln xi = ln A + beta t
        slope, intercept = np.polyfit(t, np.log(xi), 1)
        return float(np.exp(intercept)), float(slope)
    if form == "power":  # ln xi = ln A + beta ln t
        slope, intercept = np.polyfit(np.log(t), np.log(xi), 1)
        return float(np.exp(intercept)), float(slope)
    # log: xi = A log10 t + A log10 beta, linear in log10 t (exact least squares).
    slope, intercept = np.polyfit(np.log10(t), xi, 1)
    if slope == 0.0:
        raise ValueError("the log form cannot fit a constant xi")
    return float(slope), float(10.0 ** (intercept / slope))


def fit_growth(
    t: npt.ArrayLike,
    xi: npt.ArrayLike,
    form: str,
    t_start: float | None = None,
    t_end: float | None = None,
) -> FitResult:
    """Least-squares fit of one growth law to xi(t) on [t_start, t_end] (Table I).

    form is "exp", "power" (alias "scale") or "log".  Samples with non-finite t or
    xi are ignored.  If t_start or t_end is None it is taken from
    :func:`early_stage_interval` (without rho_l).  Start values come from the
    linearised law (log-linear regressions), then ``scipy.optimize.curve_fit``
    refines amplitude and beta.

    Raises ValueError if fewer than 3 samples fall in the interval, or if xi <= 0
    (exp, power) or t <= 0 (power, log) where a logarithm is needed; RuntimeError
    if the least-squares iteration fails.
    """
    name = canonical_form(form)
    if t_start is None or t_end is None:
        auto = early_stage_interval(t, xi)
        t_start = auto.t_start if t_start is None else t_start
        t_end = auto.t_end if t_end is None else t_end
    ts, xs = _select(t, xi, float(t_start), float(t_end))
    p0 = _initial_guess(name, ts, xs)
    model = growth_model(name)
    try:
        with np.errstate(over="ignore", invalid="ignore", divide="ignore"):
            popt, pcov = curve_fit(model, ts, xs, p0=p0, maxfev=20000)
    except RuntimeError as exc:
        raise RuntimeError(f"{name} fit on [{t_start}, {t_end}] failed: {exc}") from exc
    amp, beta = (float(v) for v in popt)
    errs = np.sqrt(np.abs(np.diag(pcov)))
    resid = xs - model(ts, amp, beta)
    rss = float(np.sum(resid**2))
    tss = float(np.sum((xs - xs.mean()) ** 2))
    r2 = 1.0 - rss / tss if tss > 0.0 else float("nan")
    return FitResult(
        form=name,
        t_start=float(t_start),
        t_end=float(t_end),
        beta=beta,
        beta_err=float(errs[1]),
        amplitude=amp,
        amplitude_err=float(errs[0]),
        rss=rss,
        r2=r2,
        n_points=int(ts.size),
    )


def best_fit(
    t: npt.ArrayLike,
    xi: npt.ArrayLike,
    t_start: float | None = None,
    t_end: float | None = None,
    forms: tuple[str, ...] = FORMS,
) -> dict[str, FitResult]:
    """Fit every growth form on the same interval; results ordered best first.

    The rule (also :func:`best_form`): the best form has the lowest residual sum
    of squares.  All forms have two parameters and see the same samples, so this is
    the same as the highest R^2 (and the lowest AIC/BIC).  Forms that cannot be
    fitted on the interval (e.g. "power" or "log" with t <= 0) are left out; if none
    can be fitted, ValueError is raised.
    """
    if t_start is None or t_end is None:
        auto = early_stage_interval(t, xi)
        t_start = auto.t_start if t_start is None else t_start
        t_end = auto.t_end if t_end is None else t_end
    results: dict[str, FitResult] = {}
    errors: list[str] = []
    for form in forms:
        try:
            res = fit_growth(t, xi, form, t_start, t_end)
        except (ValueError, RuntimeError) as exc:
            errors.append(f"{form}: {exc}")
            continue
        results[res.form] = res
    if not results:
        raise ValueError("no growth form could be fitted: " + "; ".join(errors))
    return dict(sorted(results.items(), key=lambda kv: kv[1].rss))


def best_form(results: dict[str, FitResult]) -> str:
    """Name of the best form among fit results: the lowest residual sum of squares."""
    if not results:
        raise ValueError("no fit results to choose from")
    return min(results.values(), key=lambda r: r.rss).form


def _pivots(y: np.ndarray, delta: float) -> list[tuple[int, int]]:
    """Significant turning points of y: [(index, +1 for a maximum / -1 for a minimum)].

    A maximum is confirmed only once y has fallen more than delta below it, and a
    minimum only once y has risen more than delta above it, so wiggles smaller
    than delta are ignored.  The first turning point is the start of the first
    swing larger than delta; pivots alternate between maxima and minima.
    """
    pivots: list[tuple[int, int]] = []
    if y.size < 2:
        return pivots
    i_lo = i_hi = i_ext = 0
    trend = 0
    for i in range(1, y.size):
        if trend == 0:
            if y[i] > y[i_hi]:
                i_hi = i
            if y[i] < y[i_lo]:
                i_lo = i
            if y[i] - y[i_lo] > delta:
                pivots.append((i_lo, -1))
                trend = 1
                i_ext = i_lo + int(np.argmax(y[i_lo : i + 1]))
            elif y[i_hi] - y[i] > delta:
                pivots.append((i_hi, 1))
                trend = -1
                i_ext = i_hi + int(np.argmin(y[i_hi : i + 1]))
        elif trend == 1:
            if y[i] > y[i_ext]:
                i_ext = i
            elif y[i_ext] - y[i] > delta:
                pivots.append((i_ext, 1))
                trend = -1
                i_ext = i
        else:
            if y[i] < y[i_ext]:
                i_ext = i
            elif y[i] - y[i_ext] > delta:
                pivots.append((i_ext, -1))
                trend = 1
                i_ext = i
    return pivots


def _smooth(y: np.ndarray, window: int) -> np.ndarray:
    if window < 1 or window % 2 == 0:
        raise ValueError(f"smooth must be a positive odd number of samples, got {window}")
    if window == 1:
        return y.copy()
    return uniform_filter1d(y, size=window, mode="nearest")


def sample_scatter(y: np.ndarray, window: int = REFLECTION_NOISE_WINDOW) -> float:
    """The scatter of a series about its running mean over ``window`` samples: 1.4826 ×
    the median absolute residual (the standard deviation of independent noise, times
    √(1 - 1/window); robust to a few jumps). It takes in every wiggle faster than the
    window, whether noise or the merging of domains, and no trend slower than it."""
    y = np.asarray(y, dtype=float)
    if y.size < window:
        return 0.0
    return float(1.4826 * np.median(np.abs(y - uniform_filter1d(y, size=window, mode="nearest"))))


def reflection_points(
    t: npt.ArrayLike,
    rho_l: npt.ArrayLike,
    smooth: int = 3,
    rel_tol: float = REFLECTION_REL_TOL,
    noise_sigmas: float = REFLECTION_NOISE_SIGMAS,
) -> tuple[float, float] | None:
    """Reflection points (t1, t2) of the median liquid density rho_l(t) (Table II).

    t1 is the first local maximum of rho_l after the liquid appears, t2 the local
    minimum that follows; the intermediate stage lasts t2 - t1.  Returns None if
    there is no such maximum/minimum pair (no intermediate stage).

    Robustness to noise: samples where rho_l is not finite (no liquid yet) are
    dropped; the rest is smoothed by a centred running mean over ``smooth``
    samples (odd; 1 = no smoothing); and a turning point counts only if the
    (smoothed) density swings by more than ``rel_tol`` times its largest value, and by
    more than ``noise_sigmas`` times its sample scatter (:func:`sample_scatter`; 0 turns
    this off), on both sides of it: rho_l must rise by that much to the maximum, then
    drop by that much below it, and rise again by that much above the minimum.  Each turning
    point is then placed at the extremum of the raw samples within half a smoothing
    window, so the times returned are sample times.
    """
    t = np.asarray(t, dtype=float)
    y = np.asarray(rho_l, dtype=float)
    if t.shape != y.shape or t.ndim != 1:
        raise ValueError(f"t and rho_l must be 1-d arrays of one length: {t.shape} {y.shape}")
    mask = np.isfinite(t) & np.isfinite(y)
    t, y = t[mask], y[mask]
    if t.size < 3:
        return None
    ys = _smooth(y, smooth)
    delta = max(rel_tol * float(np.max(np.abs(ys))), noise_sigmas * sample_scatter(y))
    piv = _pivots(ys, delta)
    half = smooth // 2
    for k, (idx, kind) in enumerate(piv):
        # A maximum reached by a rise (k >= 1) and followed by a confirmed minimum.
        if kind == 1 and k >= 1 and k + 1 < len(piv):
            # Smoothing shifts the extremum of an asymmetric peak, so each turning
            # point is placed at the raw extremum within half a window of it.
            i_max = _refine(y, idx, half, np.argmax)
            i_min = _refine(y, piv[k + 1][0], half, np.argmin)
            return float(t[i_max]), float(t[i_min])
    return None


def _refine(y: np.ndarray, idx: int, half: int, arg: Callable) -> int:
    lo, hi = max(idx - half, 0), min(idx + half + 1, y.size)
    return lo + int(arg(y[lo:hi]))


def early_stage_interval(
    t: npt.ArrayLike,
    xi: npt.ArrayLike,
    rho_l: npt.ArrayLike | None = None,
    *,
    min_points: int = 3,
    smooth: int = 3,
    rel_tol: float = 0.05,
    max_span: float = 2.0,
) -> EarlyStageInterval:
    """Automatic early-stage fit interval [t_start, t_end] for xi_l(t).

    The rule (the caller may always pass an interval to :func:`fit_growth` instead):

    - t_start: the first sample from which xi is finite and positive for at least
      ``min_points`` consecutive samples (the liquid has appeared and persists).
    - t_end: the earliest of
        * "reflection": the first reflection point t1 of rho_l (if rho_l is given and
          :func:`reflection_points` finds one after t_start); the paper notes that
          t1 coincides with the end of its early-stage fit intervals;
        * "inflection": the inflection point of xi, i.e. the first maximum of the
          growth rate d xi/dt (finite differences, then a running mean over
          ``smooth`` samples), counted only if d xi/dt first rises from
          t_start and then falls by more than ``rel_tol`` times its largest value
          (the end of accelerating, exponential-like growth);
      and if neither exists, "span": t_end = max_span * t_start (the paper's
      intervals span factors 1.3 to 2.7 in time).
    - t_end is clipped to the last valid sample and, if needed, extended so that
      the interval holds at least ``min_points`` samples.

    Raises ValueError if xi never becomes positive for ``min_points`` samples.
    """
    t = np.asarray(t, dtype=float)
    xi = np.asarray(xi, dtype=float)
    if t.shape != xi.shape or t.ndim != 1:
        raise ValueError(f"t and xi must be 1-d arrays of one length: {t.shape} {xi.shape}")
    valid = np.isfinite(t) & np.isfinite(xi) & (xi > 0.0)
    run = 0
    i0 = -1
    for i, ok in enumerate(valid):
        run = run + 1 if ok else 0
        if run == min_points:
            i0 = i - min_points + 1
            break
    if i0 < 0:
        raise ValueError(
            f"xi is never finite and positive for {min_points} consecutive samples: "
            "no liquid phase to fit"
        )
    # The contiguous valid stretch starting at i0.
    i1 = i0
    while i1 + 1 < t.size and valid[i1 + 1]:
        i1 += 1
    tv, xv = t[i0 : i1 + 1], xi[i0 : i1 + 1]
    t_start = float(tv[0])

    candidates: list[tuple[float, str]] = []
    if rho_l is not None:
        rp = reflection_points(t, rho_l, smooth=smooth)
        if rp is not None and rp[0] > t_start:
            candidates.append((rp[0], "reflection"))
    if tv.size >= 3:
        # Differentiate first, then smooth: a running mean with "nearest" edges keeps
        # a monotone rate monotone (smoothing xi first would bend it at t_start).
        rate = _smooth(np.gradient(xv, tv), smooth)
        scale = float(np.max(np.abs(rate)))
        piv = _pivots(rate, rel_tol * scale) if scale > 0.0 else []
        if len(piv) >= 2 and piv[0][1] == -1 and piv[1][1] == 1:
            candidates.append((float(tv[piv[1][0]]), "inflection"))
    if candidates:
        t_end, rule = min(candidates)
    elif t_start > 0.0:
        t_end, rule = max_span * t_start, "span"
    else:
        t_end, rule = float(tv[-1]), "span"

    t_end = min(t_end, float(tv[-1]))
    n_in = int(np.sum(tv <= t_end + 1e-9 * max(1.0, abs(t_end))))
    if n_in < min_points:
        t_end = float(tv[min(min_points, tv.size) - 1])
    return EarlyStageInterval(t_start, float(t_end), rule)


@dataclass(frozen=True)
class EarlyStageFit:
    """The early-stage fits of one run: interval and results by form, best first."""

    interval: EarlyStageInterval
    results: dict[str, FitResult]

    @property
    def best(self) -> FitResult:
        return next(iter(self.results.values()))


def fit_early_stage(t: np.ndarray, xi_l: np.ndarray, rho_l: np.ndarray) -> EarlyStageFit | None:
    """Fit every growth form to xi_l over the automatic early-stage interval.

    Returns None when no interval or no fit exists (e.g. the liquid never appears).
    """
    try:
        interval = early_stage_interval(t, xi_l, rho_l)
        results = best_fit(t, xi_l, interval.t_start, interval.t_end)
    except (ValueError, RuntimeError):
        return None
    return EarlyStageFit(interval, results)
