"""Figures 1-9 of Pütz & Nielaba (2016) from a study dataset (and, for Fig. 1, run files).

Every figure is built on a :class:`matplotlib.figure.Figure` (the Agg canvas; pyplot and
its global backend are not touched), in a small serif "paper" style, and states the
resolution it was made at (N, N_ngb, Δt_max, t_max) in its title line. Figures draw
whatever subset of the T0 x tau grid the study holds:

- the single-T0 figures (1-4, 8) use the requested T0 (0.8, the paper's) or the nearest
  one in the study, and say which;
- the "fast" and "slow" couplings of Figs. 5-8 are the paper's τ = 10⁻⁴ and τ = 10¹ when
  present, else the smallest and the largest time-scale τ of the study (else ST and PT);
- a panel without data says so instead of failing.

:data:`FIGURES` maps names ("fig1" ... "fig9") to functions ``f(ds, runs, T0) ->
Figure``; :func:`make_figure` builds one and :func:`save_figure` writes it as PDF and PNG.
With several seeds the curves are the means over the seeds.

1. density slices (thickness 0.02 in z, half the box in y) at the snapshot times, one row
   per coupling at T0 (needs the run files with snapshots);
2. T-ρ phase tracks of both phases at T0 with the binodal and spinodal;
3. and 4. ξ_l and ξ_v at T0, log-log, curves shifted by factors 10^0.1, guide slopes;
5. early-stage ξ_l with the Table I fits (best form, red) for the fast and slow couplings
   at every T0;
6. phase tracks of every T0 for the fast and slow couplings;
7. liquid mass fraction μ_l(t) of every T0 for the fast and slow couplings;
8. density histograms at several times for the slow (a) and fast (b) couplings at T0;
9. the intermediate-stage intervals [t1, t2] (Table II) on the liquid tracks in the phase
   diagram.
"""

from __future__ import annotations

import math
import os
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

import matplotlib as mpl
import numpy as np
import xarray as xr
from matplotlib.axes import Axes
from matplotlib.figure import Figure

from spinodal.analysis.diagnostics import RHO_C_DEFAULT, density_slice
from spinodal.analysis.fits import fit_early_stage, reflection_points
from spinodal.analysis.study import iter_runs, tau_label, tau_of_run
from spinodal.io.atomic import atomic_output
from spinodal.paper.figure_style import (
    COLUMN,
    PAGE,
    PAPER_STYLE,
    PAPER_T0,
    T0_colors,
    T0_note,
    coexistence,
    fast_slow,
    figure_title,
    has_run,
    legend_order,
    log_axes,
    marker_style,
    mean_over_seeds,
    no_data,
    phase_axes,
    phase_track,
    pick_T0,
    style_rank,
    tau_colors,
    taus_at,
)

__all__ = ["FIGURES", "PAPER_STYLE", "make_figure", "save_figure"]

# --------------------------------------------------------------------------------------
# Figures


def fig1(ds: xr.Dataset, runs: Sequence[str | os.PathLike[str]] | None, T0: float) -> Figure:
    """Fig. 1: kernel-interpolated density slices at the snapshot times, rows by tau."""
    fig = Figure(layout="constrained")
    entries = []
    for path in runs or []:
        with xr.open_dataset(path) as run:
            if run.sizes.get("snapshot", 0) == 0 or "pos" not in run:
                continue
            kind = str(run.attrs.get("thermostat_kind", ""))
            tau_attr = run.attrs.get("tau")
            tau = tau_of_run(kind, None if tau_attr is None else float(tau_attr))
            entries.append((float(run.attrs.get("T0", np.nan)), tau, Path(path)))
    if not entries:
        ax = fig.add_subplot()
        no_data(ax, "no run files with snapshots were given")
        figure_title(fig, ds, "Fig. 1: density slices")
        return fig
    T0s = np.array(sorted({e[0] for e in entries}))
    T0_used = float(T0s[np.argmin(np.abs(T0s - T0))])
    chosen = {tau: path for t0, tau, path in entries if math.isclose(t0, T0_used)}
    taus = sorted(chosen, key=legend_order)

    slices: dict[tuple[float, float], Any] = {}
    times: list[float] = []
    for tau in taus:
        with xr.open_dataset(chosen[tau]) as run:
            snap_t = np.asarray(run["snapshot"].values, dtype=float)
            use = snap_t.tolist()  # the snapshot times of the config (paper: 0.2 ... 3.0)
            n_ngb = float(run.attrs.get("n_ngb", ds.attrs.get("n_ngb", 250)))
            box = np.asarray(run.attrs.get("box_size", (1.0, 1.0, 1.0)), dtype=float)
            for s in use:
                i = int(np.argmin(np.abs(snap_t - s)))
                snap = run.isel(snapshot=i)
                pos = np.asarray(snap["pos"].values, dtype=float)
                h = np.asarray(snap["h"].values, dtype=float)
                rho = np.asarray(snap["rho"].values, dtype=float)
                mass = _particle_mass(run, rho, h, n_ngb)
                slices[(tau, float(s))] = density_slice(
                    pos, rho, h, mass, box, z0=0.5 * box[2], thickness=0.02,
                    y_range=(0.0, 0.5 * box[1]), resolution=128,
                )  # fmt: skip
                if float(s) not in times:
                    times.append(float(s))
    times.sort()
    nrow, ncol = len(taus), len(times)
    panel = PAGE / (ncol + 0.6)
    fig.set_size_inches(PAGE, panel * 0.5 * nrow + 0.5)
    grid = fig.add_gridspec(nrow, ncol, wspace=0.04, hspace=0.08)
    image = None
    for r, tau in enumerate(taus):
        for c, s in enumerate(times):
            ax = fig.add_subplot(grid[r, c])
            ax.set_xticks([])
            ax.set_yticks([])
            ax.minorticks_off()
            sl = slices.get((tau, s))
            if sl is None:
                ax.set_facecolor("0.9")
            else:
                dx = sl.x[1] - sl.x[0] if sl.x.size > 1 else 1.0
                dy = sl.y[1] - sl.y[0] if sl.y.size > 1 else 1.0
                extent = (sl.x[0] - dx / 2, sl.x[-1] + dx / 2, sl.y[0] - dy / 2, sl.y[-1] + dy / 2)
                image = ax.imshow(
                    sl.rho, origin="lower", extent=extent, cmap="inferno", vmin=0.0,
                    vmax=1.6, interpolation="bilinear", aspect="equal",
                )  # fmt: skip
            if r == 0:
                ax.set_title(f"$t = {s:g}$", fontsize=7)
            if c == 0:
                ax.set_ylabel(tau_label(tau), fontsize=7)
    if image is not None:
        bar = fig.colorbar(image, ax=fig.axes, fraction=0.02, pad=0.01)
        bar.set_label(r"$\rho$")
    figure_title(fig, ds, f"Fig. 1: density slices (z-thickness 0.02, half box in y), "
           f"{T0_note(T0, T0_used)}")  # fmt: skip
    return fig


def _particle_mass(run: xr.Dataset, rho: np.ndarray, h: np.ndarray, n_ngb: float) -> Any:
    """Particle mass from the run file, else from (4π/3) h³ ρ = N_ngb m (the h rule)."""
    if "mass" in run:
        return np.asarray(run["mass"].values, dtype=float)
    for key in ("particle_mass", "mass"):
        if key in run.attrs:
            return float(run.attrs[key])
    return 4.0 * np.pi / 3.0 * h**3 * rho / n_ngb


def fig2(ds: xr.Dataset, runs: Any, T0: float) -> Figure:
    """Fig. 2: T-ρ tracks of both phases at T0 for every coupling, binodal and spinodal."""
    ds = mean_over_seeds(ds)
    fig = Figure(layout="constrained", figsize=(COLUMN, 2.8))
    ax = fig.add_subplot()
    T0_used = pick_T0(ds, T0)
    taus = taus_at(ds, T0_used)
    colors = tau_colors(taus)
    coexistence(ax)
    temps = []
    for tau in taus:
        run = ds.sel(T0=T0_used, tau=tau)
        for phase in ("l", "v"):
            rho, T = phase_track(run, phase)
            temps.append(T)
            ax.plot(rho, T, label=tau_label(tau) if phase == "l" else None,
                    **marker_style(tau, colors[tau]))  # fmt: skip
    phase_axes(ax, temps)
    ax.axhline(T0_used, color="0.8", lw=0.5, ls=":", zorder=0)
    ax.legend(loc="upper right", ncol=2)
    text = f"Fig. 2: phase tracks (median ρ, mean T per phase), {T0_note(T0, T0_used)}"
    figure_title(fig, ds, text)
    return fig


def _lengths(ds: xr.Dataset, T0: float, name: str, number: int) -> Figure:
    ds = mean_over_seeds(ds)
    fig = Figure(layout="constrained", figsize=(COLUMN, 3.0))
    ax = fig.add_subplot()
    T0_used = pick_T0(ds, T0)
    taus = taus_at(ds, T0_used)
    colors = tau_colors(taus)
    end = 0.0  # the highest last value of a curve (guides go above it)
    t_lo, t_hi = math.inf, 0.0
    t_all = np.asarray(ds["t"].values, dtype=float)
    for i, tau in enumerate(reversed(taus)):  # ST at the bottom, PT on top
        run = ds.sel(T0=T0_used, tau=tau)
        xi = np.asarray(run[name].values, dtype=float)
        if name == "xi_v":  # the paper's convention: xi_v = 1 (= L) before any liquid
            no_liquid = np.asarray(run["N_l"].values == 0) if "N_l" in run else ~np.isfinite(xi)
            xi = np.where(no_liquid & ~np.isfinite(xi), 1.0, xi)
        shift = 10.0 ** (0.1 * i)
        ok = np.isfinite(xi) & (xi > 0) & (t_all > 0)
        if ok.any():
            ax.plot(t_all[ok], xi[ok] * shift, label=tau_label(tau),
                    **marker_style(tau, colors[tau]))  # fmt: skip
            end = max(end, float(xi[ok][-1] * shift))
            t_lo, t_hi = min(t_lo, float(t_all[ok][0])), max(t_hi, float(t_all[ok][-1]))
    if end == 0.0:
        no_data(ax, f"no {name} data at T0 = {T0_used:g}")
    else:
        log_axes(ax)
        _guides(ax, t_lo, t_hi, end, (1 / 3, 1 / 2, 2 / 3) if name == "xi_l" else (1 / 3, 2 / 3))
        _shift_bar(ax, 0.06 if name == "xi_l" else 0.82)
        ax.legend(loc="upper left" if name == "xi_l" else "lower left", ncol=2)
    ax.set_xlabel(r"$t$")
    sym = r"\xi_l" if name == "xi_l" else r"\xi_v"
    ax.set_ylabel(rf"${sym}$ (shifted by $10^{{0.1 k}}$)")
    if name == "xi_v" and 0.01 in [round(v, 12) for v in taus]:
        _xi_v_inset(ax, ds.sel(T0=T0_used, tau=0.01), colors[0.01])
    phase = "liquid" if name == "xi_l" else "vapour"
    figure_title(fig, ds, f"Fig. {number}: characteristic length of the {phase}, "
           f"{T0_note(T0, T0_used)}")  # fmt: skip
    return fig


def _shift_bar(ax: Axes, y_axes: float) -> None:
    """A bar of the shift factor 10^0.1, true to scale, near the right edge of the axes."""
    ax.autoscale_view()
    y0, y1 = ax.get_ylim()
    ax.set_ylim(y0, y1)  # freeze the limits the bar is scaled to
    frac = 0.1 / math.log10(y1 / y0)
    ax.plot([0.95, 0.95], [y_axes, y_axes + frac], transform=ax.transAxes, color="black", lw=1)
    ax.text(0.935, y_axes + frac / 2, r"$\times 10^{0.1}$", transform=ax.transAxes,
            fontsize=6, ha="right", va="center")  # fmt: skip


def _guides(ax: Axes, t_lo: float, t_hi: float, top: float, slopes: Sequence[float]) -> None:
    """Black power laws t^slope over the last decade of the data, ending above the curves."""
    if not t_hi > t_lo:
        return
    ts = np.geomspace(max(t_lo, t_hi / 10.0), t_hi, 20)
    for k, slope in enumerate(slopes):
        y = top * 1.4 * 1.3**k * (ts / t_hi) ** slope
        ax.plot(ts, y, color="black", lw=0.6)
        label = {1 / 3: "1/3", 1 / 2: "1/2", 2 / 3: "2/3"}.get(slope, f"{slope:.2g}")
        ax.text(ts[-1], y[-1], rf"$t^{{{label}}}$", fontsize=6, va="bottom", ha="right")


def _xi_v_inset(ax: Axes, run: xr.Dataset, color: Any) -> None:
    t = np.asarray(run["t"].values, dtype=float)
    xi = np.asarray(run["xi_v"].values, dtype=float)
    ok = np.isfinite(xi) & (t <= 3.0)
    if ok.sum() < 2:
        return
    inset = ax.inset_axes((0.12, 0.08, 0.33, 0.3))
    inset.plot(t[ok], xi[ok], color=color, marker="o", ms=1.2, lw=0.6)
    inset.set_title(r"$\tau = 10^{-2}$, linear", fontsize=5)
    inset.tick_params(labelsize=5)


def fig3(ds: xr.Dataset, runs: Any, T0: float) -> Figure:
    """Fig. 3: ξ_l(t) at T0, log-log, shifted by 10^0.1 per curve, guide slopes."""
    return _lengths(ds, T0, "xi_l", 3)


def fig4(ds: xr.Dataset, runs: Any, T0: float) -> Figure:
    """Fig. 4: ξ_v(t) at T0 as Fig. 3; inset: τ = 10⁻² on linear axes."""
    return _lengths(ds, T0, "xi_v", 4)


def _couplings_note(fast: float | None, slow: float | None) -> str:
    parts = []
    if slow is not None:
        parts.append(f"slow {tau_label(slow)} (filled)")
    if fast is not None:
        parts.append(f"fast {tau_label(fast)} (open)")
    return ", ".join(parts)


def _open_or_filled(color: Any, filled: bool) -> dict[str, Any]:
    face = color if filled else "white"
    return {"color": color, "marker": "o", "mfc": face, "mec": color, "ms": 2.2}


def fig5(ds: xr.Dataset, runs: Any, T0: float) -> Figure:
    """Fig. 5: early-stage ξ_l for the fast and slow couplings at every T0, with fits."""
    ds = mean_over_seeds(ds)
    fig = Figure(layout="constrained", figsize=(COLUMN, 3.0))
    ax = fig.add_subplot()
    fast, slow = fast_slow(ds)
    T0s = [float(v) for v in ds["T0"].values]
    colors = T0_colors(T0s)
    t = np.asarray(ds["t"].values, dtype=float)
    window = (t > 0) & (t <= 10.0)
    drawn = False
    for tau, filled in ((slow, True), (fast, False)):
        if tau is None:
            continue
        for T0v in T0s:
            if not has_run(ds, T0v, tau):
                continue
            run = ds.sel(T0=T0v, tau=tau)
            xi = np.asarray(run["xi_l"].values, dtype=float)
            ok = window & np.isfinite(xi) & (xi > 0)
            if not ok.any():
                continue
            label = f"$T_0 = {T0v:g}$" if filled or slow is None else None
            ax.plot(t[ok], xi[ok], label=label, **_open_or_filled(colors[T0v], filled))
            drawn = True
            fit = fit_early_stage(t, xi, np.asarray(run["rho_l"].values, dtype=float))
            if fit is not None:
                best = fit.best
                tf = np.linspace(best.t_start, best.t_end, 50)
                ax.plot(tf, best(tf), color="red", lw=1.1, zorder=5)
    if not drawn:
        no_data(ax, "no ξ_l data for the fast or slow coupling")
    else:
        log_axes(ax)
        ax.plot([], [], color="red", lw=1.1, label="best fit (Table I)")
        ax.legend(loc="lower right")
    ax.set_xlabel(r"$t$")
    ax.set_ylabel(r"$\xi_l$")
    figure_title(fig, ds, f"Fig. 5: early-stage $\\xi_l$, {_couplings_note(fast, slow)}")
    return fig


def _tracks_all_T0(ax: Axes, ds: xr.Dataset, fast: float | None, slow: float | None) -> list:
    T0s = [float(v) for v in ds["T0"].values]
    colors = T0_colors(T0s)
    temps = []
    for tau, filled in ((slow, False), (fast, True)):  # paper's Fig. 6: slow open
        if tau is None:
            continue
        for T0v in T0s:
            if not has_run(ds, T0v, tau):
                continue
            run = ds.sel(T0=T0v, tau=tau)
            for phase in ("l", "v"):
                rho, T = phase_track(run, phase)
                temps.append(T)
                label = f"$T_0 = {T0v:g}$" if (phase == "l" and not filled) else None
                ax.plot(rho, T, label=label, **_open_or_filled(colors[T0v], filled))
    return temps


def fig6(ds: xr.Dataset, runs: Any, T0: float) -> Figure:
    """Fig. 6: phase tracks of every T0 for the slow (open) and fast (filled) couplings."""
    ds = mean_over_seeds(ds)
    fig = Figure(layout="constrained", figsize=(COLUMN, 2.8))
    ax = fig.add_subplot()
    fast, slow = fast_slow(ds)
    coexistence(ax)
    temps = _tracks_all_T0(ax, ds, fast, slow)
    phase_axes(ax, temps)
    if temps:
        ax.legend(loc="upper right")
    notes = []
    if slow is not None:
        notes.append(f"slow {tau_label(slow)} (open)")
    if fast is not None:
        notes.append(f"fast {tau_label(fast)} (filled)")
    figure_title(fig, ds, "Fig. 6: phase tracks for every $T_0$, " + ", ".join(notes))
    return fig


def fig7(ds: xr.Dataset, runs: Any, T0: float) -> Figure:
    """Fig. 7: liquid mass fraction μ_l(t) for every T0, slow (filled) and fast (open)."""
    ds = mean_over_seeds(ds)
    fig = Figure(layout="constrained", figsize=(COLUMN, 2.6))
    ax = fig.add_subplot()
    fast, slow = fast_slow(ds)
    T0s = [float(v) for v in ds["T0"].values]
    colors = T0_colors(T0s)
    t = np.asarray(ds["t"].values, dtype=float)
    drawn = False
    for tau, filled in ((slow, True), (fast, False)):
        if tau is None:
            continue
        for T0v in T0s:
            if not has_run(ds, T0v, tau):
                continue
            mu = np.asarray(ds["mu_l"].sel(T0=T0v, tau=tau).values, dtype=float)
            ok = np.isfinite(mu) & (t > 0)
            label = f"$T_0 = {T0v:g}$" if filled or slow is None else None
            ax.plot(t[ok], mu[ok], label=label, **_open_or_filled(colors[T0v], filled))
            drawn = drawn or bool(ok.any())
    if drawn:
        log_axes(ax, y=False)
        ax.set_ylim(0.0, 1.0)
        ax.legend(loc="upper left")
    else:
        no_data(ax, "no μ_l data for the fast or slow coupling")
    ax.set_xlabel(r"$t$")
    ax.set_ylabel(r"$\mu_l$")
    figure_title(fig, ds, f"Fig. 7: liquid mass fraction, {_couplings_note(fast, slow)}")
    return fig


def _histogram_times(run: xr.Dataset, n: int = 6) -> list[float]:
    """About n times, log-spaced from the onset of demixing to the last output."""
    t = np.asarray(run["t"].values, dtype=float)
    counts = np.asarray(run["density_histogram"].values, dtype=float)
    valid = np.isfinite(counts).all(axis=-1) & (t > 0)
    if not valid.any():
        return []
    mu = np.asarray(run["mu_l"].values, dtype=float) if "mu_l" in run else np.zeros_like(t)
    onset = valid & (np.nan_to_num(mu) > 0)
    t0 = float(t[onset][0]) if onset.any() else float(t[valid][0])
    t1 = float(t[valid][-1])
    targets = np.geomspace(t0, t1, n) if t1 > t0 else np.array([t0])
    tv = t[valid]
    chosen = sorted({float(tv[np.argmin(np.abs(tv - x))]) for x in targets})
    return chosen


def _histogram_panel(ax: Axes, run: xr.Dataset, zoom: tuple[float, float]) -> None:
    times = _histogram_times(run)
    centres = np.asarray(run["rho_bin"].values, dtype=float)
    cmap = mpl.colormaps["Reds"]
    inset = ax.inset_axes((0.5, 0.45, 0.46, 0.5))
    zoom_max = 0.0
    for i, s in enumerate(times):
        counts = np.asarray(run["density_histogram"].sel(t=s).values, dtype=float)
        color = cmap(0.3 + 0.7 * i / max(len(times) - 1, 1))
        for target in (ax, inset):
            target.plot(centres, counts, drawstyle="steps-mid", color=color,
                        label=f"$t = {s:g}$" if target is ax else None)  # fmt: skip
        in_zoom = (centres >= zoom[0]) & (centres <= zoom[1])
        if in_zoom.any():
            zoom_max = max(zoom_max, float(counts[in_zoom].max()))
    ax.axvline(RHO_C_DEFAULT, color="0.7", lw=0.5, ls=":")
    inset.set_xlim(*zoom)
    inset.set_ylim(0.0, 1.1 * zoom_max if zoom_max > 0 else 1.0)
    inset.tick_params(labelsize=5)
    ax.set_xlabel(r"$\rho$")
    ax.set_ylabel("particles per bin")
    ax.set_xlim(0.0, 2.0)
    ax.legend(loc="upper left", fontsize=5)


def fig8(ds: xr.Dataset, runs: Any, T0: float) -> Figure:
    """Fig. 8: density histograms at several times, (a) slow and (b) fast coupling, at T0."""
    ds = mean_over_seeds(ds)
    fig = Figure(layout="constrained", figsize=(COLUMN, 4.6))
    T0_used = pick_T0(ds, T0)
    fast, slow = fast_slow(ds)
    for k, (tau, zoom) in enumerate(((slow, (0.9, 1.8)), (fast, (0.0, 0.4)))):
        ax = fig.add_subplot(2, 1, k + 1)
        letter = "(a)" if k == 0 else "(b)"
        if tau is None or not has_run(ds, T0_used, tau) or "density_histogram" not in ds:
            no_data(ax, f"{letter} no run")
            continue
        _histogram_panel(ax, ds.sel(T0=T0_used, tau=tau), zoom)
        ax.set_title(f"{letter} {tau_label(tau)}, inset: zoom to the "
                     f"{'liquid' if k == 0 else 'vapour'}", fontsize=7)  # fmt: skip
    figure_title(fig, ds, f"Fig. 8: density histograms ({ds.sizes.get('rho_bin', 0)} bins), "
           f"{T0_note(T0, T0_used)}")  # fmt: skip
    return fig


def fig9(ds: xr.Dataset, runs: Any, T0: float) -> Figure:
    """Fig. 9: intermediate-stage intervals [t1, t2] on the liquid tracks (Table II)."""
    fig = Figure(layout="constrained", figsize=(COLUMN, 2.8))
    ax = fig.add_subplot()
    coexistence(ax)
    T0s = [float(v) for v in ds["T0"].values]
    colors = T0_colors(T0s)
    styles = ["-", "--", ":", "-."]
    rho_seen: list[float] = []
    T_seen: list[float] = []
    count = 0
    for point, run in iter_runs(ds):
        t = np.asarray(run["t"].values, dtype=float)
        rho = np.asarray(run["rho_l"].values, dtype=float)
        T = np.asarray(run["T_l"].values, dtype=float)
        found = reflection_points(t, rho)
        if found is None:
            continue
        t1, t2 = found
        color = colors[point["T0"]]
        style = styles[style_rank(point["tau"], len(styles))]
        ok = np.isfinite(rho) & np.isfinite(T)
        ax.plot(rho[ok], T[ok], style, color=color, lw=0.6, alpha=0.6)
        seg = ok & (t >= t1 - 1e-9) & (t <= t2 + 1e-9)
        label = f"$T_0 = {point['T0']:g}$, {tau_label(point['tau'])}"
        if "seed" in point:
            label += f", seed {point['seed']}"
        ax.plot(rho[seg], T[seg], style, color=color, lw=2.0, label=label)
        ax.plot(rho[seg][[0, -1]], T[seg][[0, -1]], "o", color=color, mfc="white", ms=3)
        rho_seen += list(rho[ok])
        T_seen += list(T[ok])
        count += 1
    if count == 0:
        ax.text(0.5, 0.5, "no run of this study shows an intermediate stage\n"
                "(no reflection points of $\\rho_l$)", ha="center", va="center",
                transform=ax.transAxes, fontsize=7)  # fmt: skip
        phase_axes(ax, [])
    else:
        ax.set_xlabel(r"$\rho$")
        ax.set_ylabel(r"$T$")
        r_lo, r_hi = min(rho_seen), max(rho_seen)
        T_lo, T_hi = min(T_seen), max(T_seen)
        ax.set_xlim(r_lo - 0.1 * (r_hi - r_lo + 0.1), r_hi + 0.1 * (r_hi - r_lo + 0.1))
        ax.set_ylim(T_lo - 0.1 * (T_hi - T_lo + 0.1), T_hi + 0.1 * (T_hi - T_lo + 0.1))
        ax.legend(loc="best", fontsize=5)
    figure_title(fig, ds, r"Fig. 9: intermediate stages $[t_1, t_2]$ (thick) on the liquid tracks")
    return fig


FIGURES: dict[str, Callable[[xr.Dataset, Any, float], Figure]] = {
    "fig1": fig1,
    "fig2": fig2,
    "fig3": fig3,
    "fig4": fig4,
    "fig5": fig5,
    "fig6": fig6,
    "fig7": fig7,
    "fig8": fig8,
    "fig9": fig9,
}


def make_figure(
    name: str,
    ds: xr.Dataset,
    runs: Sequence[str | os.PathLike[str]] | None = None,
    T0: float = PAPER_T0,
) -> Figure:
    """Build figure ``name`` ("fig1" ... "fig9") from a study dataset.

    ``runs`` are run files with snapshots (Fig. 1 only); ``T0`` is the temperature of
    the single-T0 figures (the nearest in the study is used).
    """
    if name not in FIGURES:
        raise ValueError(f"unknown figure {name!r}; known: {', '.join(FIGURES)}")
    with mpl.rc_context(PAPER_STYLE):
        return FIGURES[name](ds, runs, T0)


def save_figure(fig: Figure, out_pdf: str | os.PathLike[str]) -> tuple[Path, Path]:
    """Write ``fig`` as PDF at ``out_pdf`` and as PNG beside it (atomically)."""
    pdf = Path(out_pdf)
    png = pdf.with_suffix(".png")
    with mpl.rc_context(PAPER_STYLE):
        for path, fmt in ((pdf, "pdf"), (png, "png")):
            with atomic_output(path) as tmp:
                fig.savefig(tmp, format=fmt)
    return pdf, png
