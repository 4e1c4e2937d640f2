"""The look of the figures (figures.py), and what they share: the paper style, the choice
of the T0 and couplings a figure shows, colours and line styles, log axes, the theory
curves of the phase diagram and the phase tracks of a run.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from functools import partial
from typing import Any

import matplotlib as mpl
import numpy as np
import xarray as xr
from matplotlib.axes import Axes
from matplotlib.figure import Figure
from matplotlib.ticker import FuncFormatter

from spinodal.analysis.study import resolution_text
from spinodal.analysis.theory import binodal_curve, critical_point, spinodal_curve

#: rcParams of the figures: serif text, inward ticks on all sides, thin lines.
PAPER_STYLE: dict[str, Any] = {
    "font.family": "serif",
    "font.serif": ["DejaVu Serif"],
    "mathtext.fontset": "dejavuserif",
    "font.size": 8,
    "axes.labelsize": 8,
    "axes.titlesize": 8,
    "legend.fontsize": 6,
    "legend.frameon": False,
    "xtick.labelsize": 7,
    "ytick.labelsize": 7,
    "xtick.direction": "in",
    "ytick.direction": "in",
    "xtick.top": True,
    "ytick.right": True,
    "xtick.minor.visible": True,
    "ytick.minor.visible": True,
    "axes.linewidth": 0.6,
    "lines.linewidth": 0.8,
    "lines.markersize": 2.5,
    "savefig.dpi": 300,
    "savefig.bbox": "tight",
    "savefig.pad_inches": 0.03,
}

COLUMN = 3.4  # width of a PRE column, inches
PAGE = 7.0  # width of a PRE page, inches
PAPER_T0 = 0.8
FAST_TAU = 1e-4
SLOW_TAU = 10.0


# --------------------------------------------------------------------------------------
# Selection helpers


def mean_over_seeds(ds: xr.Dataset) -> xr.Dataset:
    """Numeric variables averaged over the seed dim (if any); strings dropped."""
    if "seed" not in ds.dims:
        return ds
    numeric = [v for v in ds.data_vars if ds[v].dtype.kind in "fiub" and "seed" in ds[v].dims]
    out = ds[numeric].mean("seed", keep_attrs=True)
    if "run_exists" in ds:
        out["run_exists"] = ds["run_exists"].any("seed")
    for v in ds.data_vars:
        if "seed" not in ds[v].dims:
            out[v] = ds[v]
    out.attrs = dict(ds.attrs)
    out.attrs["n_seeds"] = int(ds.sizes["seed"])
    return out


def has_run(ds: xr.Dataset, T0: float, tau: float) -> bool:
    if T0 not in ds["T0"].values or tau not in ds["tau"].values:
        return False
    if "run_exists" not in ds:
        return True
    return bool(ds["run_exists"].sel(T0=T0, tau=tau).any())


def pick_T0(ds: xr.Dataset, T0: float) -> float:
    values = np.asarray(ds["T0"].values, dtype=float)
    return float(values[np.argmin(np.abs(values - T0))])


def taus_at(ds: xr.Dataset, T0: float) -> list[float]:
    """Taus with a run at T0, ordered as in the paper's legends: PT, slow ... fast, ST."""
    taus = [float(v) for v in ds["tau"].values if has_run(ds, T0, float(v))]
    return sorted(taus, key=legend_order)


def legend_order(tau: float) -> tuple[int, float]:
    """Sort key: PT first, then the time scales from slow to fast, ST last."""
    if math.isinf(tau):
        return (0, 0.0)
    if tau == 0:
        return (2, 0.0)
    return (1, -tau)


def log_axes(ax: Axes, x: bool = True, y: bool = True) -> None:
    """Logarithmic axes with plain labels; minor ticks 2 and 5 labelled on short ranges."""
    if x:
        ax.set_xscale("log")
        ax.xaxis.set_major_formatter(FuncFormatter(lambda v, _: f"{v:g}"))
        ax.xaxis.set_minor_formatter(FuncFormatter(partial(minor_label, limits=ax.get_xlim)))
    if y:
        ax.set_yscale("log")
        ax.yaxis.set_major_formatter(FuncFormatter(lambda v, _: f"{v:g}"))
        ax.yaxis.set_minor_formatter(FuncFormatter(partial(minor_label, limits=ax.get_ylim)))


def minor_label(value: float, _pos: int, limits: Callable[[], tuple[float, float]]) -> str:
    lo, hi = limits()
    if lo <= 0 or math.log10(hi / lo) > 1.5:
        return ""
    lead = round(value / 10 ** math.floor(math.log10(value) + 1e-9))
    return f"{value:g}" if lead in (2, 5) else ""


def fast_slow(ds: xr.Dataset) -> tuple[float | None, float | None]:
    """The couplings of Figs. 5-8: the paper's 1e-4 and 10, else the extremes present."""
    taus = [float(v) for v in ds["tau"].values]
    finite = [v for v in taus if 0 < v < math.inf]

    def pick(want: float, extreme: Callable, limit: float) -> float | None:
        if any(math.isclose(v, want) for v in finite):
            return next(v for v in finite if math.isclose(v, want))
        if finite:
            return extreme(finite)
        return limit if limit in taus else None

    fast, slow = pick(FAST_TAU, min, 0.0), pick(SLOW_TAU, max, math.inf)
    if fast is not None and fast == slow:
        slow = math.inf if math.inf in taus else None
    return fast, slow


def tau_colors(taus: Sequence[float]) -> dict[float, Any]:
    """Colour per tau: plasma from fast (dark) to slow (light); PT black, ST grey."""
    finite = sorted(v for v in taus if 0 < v < math.inf)
    cmap = mpl.colormaps["plasma"]
    colors: dict[float, Any] = {0.0: "0.45", math.inf: "black"}
    if finite:
        lo, hi = math.log10(finite[0]), math.log10(finite[-1])
        for v in finite:
            x = 0.5 if hi == lo else (math.log10(v) - lo) / (hi - lo)
            colors[v] = cmap(0.05 + 0.8 * x)
    return colors


def T0_colors(T0s: Sequence[float]) -> dict[float, Any]:
    cmap = mpl.colormaps["viridis"]
    values = sorted(T0s)
    n = len(values)
    return {v: cmap(0.9 * i / max(n - 1, 1)) for i, v in enumerate(values)}


def marker_style(tau: float, color: Any) -> dict[str, Any]:
    """PT and ST as open dots (the paper's highlighting), the others filled."""
    if tau == 0 or math.isinf(tau):
        return {"color": color, "marker": "o", "mfc": "white", "mec": color, "ms": 2.8}
    return {"color": color, "marker": "o", "mfc": color, "mec": color, "ms": 1.8}


def figure_title(fig: Figure, ds: xr.Dataset, text: str) -> None:
    fig.suptitle(f"{text}\n[{resolution_text(ds)}]", fontsize=7)


def no_data(ax: Axes, text: str) -> None:
    ax.text(0.5, 0.5, text, ha="center", va="center", transform=ax.transAxes, fontsize=7)
    ax.set_xticks([])
    ax.set_yticks([])
    ax.minorticks_off()


def T0_note(requested: float, used: float) -> str:
    if math.isclose(requested, used):
        return f"$T_0 = {used:g}$"
    return f"$T_0 = {used:g}$ (nearest to the requested {requested:g})"


# --------------------------------------------------------------------------------------
# Theory curves


def coexistence(ax: Axes, T_min: float = 0.1) -> None:
    """Binodal (solid) and spinodal (dashed) of the vdW fluid, grey, and the critical point."""
    T_c, rho_c, _ = critical_point()
    T = T_c - (T_c - T_min) * np.linspace(0.0, 1.0, 90) ** 2  # dense near T_c
    for curve, style in ((binodal_curve, "-"), (spinodal_curve, "--")):
        for branch in curve(T):  # low- and high-density branches meet at T_c
            ax.plot(branch, T, style, color="0.6", lw=0.7, zorder=0)
    ax.plot([rho_c], [T_c], "o", color="0.6", ms=2, zorder=0)


def phase_track(run: xr.Dataset, phase: str) -> tuple[np.ndarray, np.ndarray]:
    rho = np.asarray(run[f"rho_{phase}"].values, dtype=float)
    T = np.asarray(run[f"T_{phase}"].values, dtype=float)
    ok = np.isfinite(rho) & np.isfinite(T)
    if phase == "v" and "rho_l" in run:  # start both tracks with the liquid (demixing)
        ok &= np.isfinite(np.asarray(run["rho_l"].values, dtype=float))
    return rho[ok], T[ok]


def phase_axes(ax: Axes, tracks_T: list[np.ndarray]) -> None:
    ax.set_xlabel(r"$\rho$")
    ax.set_ylabel(r"$T$")
    ax.set_xlim(0.0, 2.0)
    values = np.concatenate([v for v in tracks_T if v.size] or [np.array([0.6, 1.2])])
    lo, hi = float(np.nanmin(values)), float(np.nanmax(values))
    lo, hi = min(lo, critical_point()[0]), max(hi, critical_point()[0])
    pad = 0.05 * (hi - lo)
    ax.set_ylim(max(lo - pad, 0.0), hi + pad)


def style_rank(tau: float, n: int) -> int:
    """Line style index: PT 0, tau = 10 -> 1, 1 -> 2, 0.1 and below -> 3 (capped at n - 1)."""
    if math.isinf(tau):
        return 0
    if tau <= 0:
        return n - 1
    return min(1 + max(0, round(1 - math.log10(tau))), n - 1)
