"""The figure of the stability map (spinodal.validation.stability): one coloured cell map
per panel."""

from __future__ import annotations

import math
import os
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

_STATUS_COLOUR = {
    "stable": "#7fc97f",
    "numerical_error": "#f0027f",
    "value_error": "#fdc086",
    "timeout": "#beaed4",
    "nonfinite": "#000000",
    "crashed": "#666666",
    "error": "#386cb0",
}
_QUANTITY_TEXT = {"acceleration": "acc", "du/dt": "du/dt", "rho": "ρ", "u": "u", "T": "T"}


def _cell_text(r: pd.Series) -> str:
    status = r["status"]
    if status == "stable":
        return ""
    if status == "numerical_error":
        return f"{_QUANTITY_TEXT.get(r['quantity'], r['quantity'])}\nt={r['fail_time']:.2g}"
    if status == "value_error":
        what = "h>L" if "exceeds the box" in str(r["message"]) else "VE"
        t = r["fail_time"]
        return what if not np.isfinite(t) else f"{what}\nt={t:.2g}"
    if status == "timeout":
        t = r["t_reached"]
        return "TO" if not np.isfinite(t) else f"TO\nt={t:.2g}"
    return status


def _panel(ax: Any, df: pd.DataFrame, x: str, y: str, xlabel: str, ylabel: str) -> None:
    """One panel: a cell per (x, y) level pair, coloured by status."""
    from matplotlib.patches import Rectangle

    def levels(col: str) -> list[Any]:  # numbers sorted, labels in the budget's order
        values = list(dict.fromkeys(df[col]))
        numeric = all(isinstance(v, (int, float, np.number)) for v in values)
        return sorted(values) if numeric else values

    xs, ys = levels(x), levels(y)
    for _, r in df.iterrows():
        i, j = xs.index(r[x]), ys.index(r[y])
        colour = _STATUS_COLOUR.get(r["status"], "#386cb0")
        ax.add_patch(Rectangle((i - 0.5, j - 0.5), 1, 1, facecolor=colour, edgecolor="w", lw=0.5))
        if r["in_study_range"]:
            ax.add_patch(
                Rectangle((i - 0.45, j - 0.45), 0.9, 0.9, fill=False, edgecolor="k", lw=0.8)
            )
        text = _cell_text(r)
        if text:
            ax.text(i, j, text, ha="center", va="center", fontsize=4)
    ax.set_xlim(-0.5, len(xs) - 0.5)
    ax.set_ylim(-0.5, len(ys) - 0.5)
    ax.set_xticks(range(len(xs)), [f"{v:g}" if isinstance(v, float) else str(v) for v in xs])
    ax.set_yticks(range(len(ys)), [f"{v:g}" if isinstance(v, float) else str(v) for v in ys])
    ax.tick_params(which="minor", length=0)
    ax.tick_params(axis="x", labelrotation=45)
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)


#: Axes of each kind of panel: (x column, y column, x label, y label).
_PANEL_AXES = {
    "thermostat": ("coupling", "T0", "coupling (ST, τ, PT)", "T0"),
    "timestep": ("step", "n_ngb", "Δt_max or lim×f (f × all step limits)", "N_ngb"),
    "noise": ("jitter", "T0", "glass jitter σ / spacing", "T0"),
    "transport": ("alpha", "kappa0", "α", "κ0"),
    "ideal gas": ("coupling", "T0", "coupling (ST, τ, PT)", "T0"),
}


def _panel_title(name: str, first: pd.Series) -> str:
    kind = next(k for k in _PANEL_AXES if name.startswith(k))
    model = name[len(kind) :].strip()
    what = {
        "thermostat": f"Δt_max = {first['dt_max']:g}, N_ngb = {first['n_ngb']}",
        "timestep": f"T0 = {first['T0']:g}, {first['coupling']}",
        "noise": f"{first['coupling']}, Δt_max = {first['dt_max']:g}",
        "transport": f"T0 = {first['T0']:g}, {first['coupling']}, engine limits",
        "ideal gas": "a = b = 0",
    }[kind]
    head = f"{kind} [{model}]" if model else kind
    return f"{head}: N = {first['n']}, t_max = {first['t_max']:g}, {what}"


def plot_stability_map(df: pd.DataFrame, out_pdf: str | os.PathLike[str]) -> tuple[Path, Path]:
    """Every panel as a coloured cell map (PDF at ``out_pdf`` and PNG beside it).

    Colour: the status; text: the failing quantity and time (NumericalError), ``h>L``
    or ``VE`` (ValueError), ``TO`` (timeout); black frames mark the study's range.
    Panel titles name the viscosity options ([repulsive+balsara], ...).
    """
    import matplotlib as mpl
    from matplotlib.figure import Figure
    from matplotlib.patches import Patch

    from spinodal.paper.figure_style import PAGE, PAPER_STYLE
    from spinodal.paper.figures import save_figure

    names = list(dict.fromkeys(df["panel"]))
    n_cols = min(4, max(1, len(names)))
    n_rows = math.ceil(len(names) / n_cols)
    with mpl.rc_context(PAPER_STYLE):
        fig = Figure(figsize=(1.6 * PAGE, 2.6 * n_rows + 0.4))
        axes = fig.subplots(n_rows, n_cols, squeeze=False).ravel()
        for ax, name in zip(axes, names, strict=False):
            sub = df[df["panel"] == name]
            kind = next(k for k in _PANEL_AXES if name.startswith(k))
            _panel(ax, sub, *_PANEL_AXES[kind])
            ax.set_title(_panel_title(name, sub.iloc[0]), fontsize=5)
        for ax in axes[len(names) :]:
            ax.set_visible(False)
        handles = [Patch(color=c, label=s) for s, c in _STATUS_COLOUR.items()]
        handles.append(Patch(facecolor="w", edgecolor="k", label="study range"))
        fig.legend(handles=handles, loc="lower center", ncol=len(handles), fontsize=6)
        fig.tight_layout(rect=(0, 0.3 / (2.6 * n_rows + 0.4), 1, 1))
    return save_figure(fig, out_pdf)
