"""Fidelity against cost: the resolution sweep's points, each scored against the paper.

Each point of the sweep (config/resolution_sweep.yaml, target ``resolution_sweep``) is a
study of the couplings the fidelity score reads (ST, τ = 10⁻⁴, 1, 10 and PT at every T0)
at one resolution: box L, N, N_ngb, Δt_max. For each point this module gives the score
(:mod:`spinodal.paper.fidelity`), a few of its numbers beside the paper's, and its cost
in core-hours (each run's wall time times its threads) and in CPU hours (each run's own
process CPU time, every thread and rank, ``cpu_time_s`` of the study dataset; the one that
holds when other work shares the cores, where wall time × threads counts the waiting
too); the glass is not counted. The figure plots the score against the CPU hours
(core-hours where those are missing).

``python -m spinodal.paper.frontier STUDY.nc ... --out frontier.csv`` writes the table
(CSV and Markdown) and the figure (PNG and PDF) beside it.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
import xarray as xr

from spinodal.analysis.study import seeds_text
from spinodal.io.atomic import atomic_output
from spinodal.paper.comparison import comparison_table
from spinodal.paper.fidelity import fidelity_rows, score

__all__ = [
    "core_hours",
    "cpu_hours",
    "frontier_figure",
    "frontier_markdown",
    "frontier_table",
    "point_row",
    "study_point",
]

#: The numbers shown beside the score: (kind, T0, coupling, quantity) of a fidelity row.
SHOWN = {
    "onset 0.8": ("onset", 0.8, "ST", "t(μ_l = 0.01)"),
    "β 0.8 exp": ("Table I", 0.8, "tau = 1e-4", None),
    "β 0.8 power": ("Table I", 0.8, "tau = 1e+1", None),
    "t1 0.8 PT": ("Table II", 0.8, "PT", "t1"),
    "t2 0.8 PT": ("Table II", 0.8, "PT", "t2"),
    "t1 1.0 PT": ("Table II", 1.0, "PT", "t1"),
}


def cpu_hours(ds: xr.Dataset) -> float:
    """Sum over the study's runs of their CPU time (``cpu_time_s``), in hours; NaN if any
    run lacks it (run files written before runs recorded it). Unlike wall time it holds
    when other work shares the cores."""
    if "cpu_time_s" not in ds:
        return math.nan
    cpu = np.asarray(ds["cpu_time_s"].values, dtype=float)
    if "run_exists" in ds:
        cpu = cpu[np.asarray(ds["run_exists"].values, dtype=bool)]
    return float(np.sum(cpu) / 3600.0)


def core_hours(ds: xr.Dataset) -> float:
    """Sum over the study's runs of wall time × threads, in hours."""
    wall = np.asarray(ds["wall_time_s"].values, dtype=float)
    threads = np.ones_like(wall)
    if "run_attrs" in ds:
        attrs = np.asarray(ds["run_attrs"].values, dtype=object)
        for index, text in np.ndenumerate(attrs):
            if isinstance(text, str) and text:
                threads[index] = float(json.loads(text).get("threads", 1))
    return float(np.nansum(wall * threads) / 3600.0)


def _shown_value(rows: pd.DataFrame, kind: str, T0: float, coupling: str, qty: str | None) -> float:
    sel = rows[(rows["kind"] == kind) & np.isclose(rows["T0"], T0) & (rows["coupling"] == coupling)]
    if qty is not None:
        sel = sel[sel["quantity"] == qty]
    return float(sel["ours"].iloc[0]) if len(sel) else math.nan


def point_row(table: pd.DataFrame, resolution: dict[str, Any], core_hours: float) -> dict[str, Any]:
    """One point of the sweep from its comparison table (:func:`comparison_table`), its
    resolution (L, N, N_ngb, dt_max, seeds) and its cost: score by kind, numbers, cost."""
    rows = fidelity_rows(table)
    result = score(rows)
    out: dict[str, Any] = {**resolution, "score": result.passed, "of": result.total}
    for kind, (passed, _total) in result.by_kind.items():
        out[kind] = passed
    for label, (kind, T0, coupling, qty) in SHOWN.items():
        out[label] = _shown_value(rows, kind, T0, coupling, qty)
    out["core_hours"] = core_hours
    # h relative to the paper's (N/L^3 = 1e5 at N_ngb = 250): h^3 ∝ N_ngb L^3 / N.
    out["h / h_paper"] = (out["N_ngb"] / 250 * 1e5 * out["L"] ** 3 / out["N"]) ** (1 / 3)
    return out


def study_point(ds: xr.Dataset) -> dict[str, Any]:
    """:func:`point_row` of a study dataset."""
    resolution = {
        "L": float(np.max(ds.attrs.get("box_size", 1.0))),
        "N": int(ds.attrs["n_particles"]),
        "N_ngb": int(ds.attrs["n_ngb"]),
        "dt_max": float(ds.attrs["dt_max"]),
        "sigma_rho": float(
            ds.attrs.get("initial_sigma_rho", ds.attrs.get("ic_sigma_rho", math.nan))
        ),
        "seeds": seeds_text(ds),
    }
    row = point_row(comparison_table(ds), resolution, core_hours(ds))
    row["cpu_hours"] = cpu_hours(ds)
    return row


def frontier_table(studies: Sequence[xr.Dataset]) -> pd.DataFrame:
    """Every point of the sweep, the cheapest first (in CPU hours where every point has
    them, else in wall core-hours)."""
    df = pd.DataFrame([study_point(ds) for ds in studies])
    key = "cpu_hours" if df["cpu_hours"].notna().all() else "core_hours"
    return df.sort_values(key, ignore_index=True)


def frontier_markdown(df: pd.DataFrame) -> str:
    """The sweep's table as Markdown."""
    lines = [
        "| L | N | N_ngb | h / h_paper | Δt_max | σ_ρ | seeds | score | onset | Table I | Table II "
        "| " + " | ".join(SHOWN) + " | core-hours | CPU hours |",
        "|" + "---|" * (13 + len(SHOWN)),
    ]
    for r in df.to_dict("records"):
        shown = " | ".join("–" if not np.isfinite(r[k]) else f"{r[k]:.2f}" for k in SHOWN)
        lines.append(
            f"| {r['L']:g} | {r['N']} | {r['N_ngb']} | {r['h / h_paper']:.2f} | {r['dt_max']:g} "
            f"| {r.get('sigma_rho', math.nan):.2g} | {r['seeds']} "
            f"| **{r['score']} of {r['of']}** | {r.get('onset', 0)} "
            f"| {r.get('Table I', 0)} | {r.get('Table II', 0)} | {shown} "
            f"| {r['core_hours']:.3f} | {r.get('cpu_hours', math.nan):.3f} |"
        )
    paper = "paper: onset 0.8 by 0.45, β 2.23 (exp) and 0.46 (power), t1/t2 0.65/2.75 (PT 0.8), "
    paper += "t1 6.2 (PT 1.0)"
    return "\n".join(lines) + f"\n\n{paper}.\n"


def frontier_figure(df: pd.DataFrame, out: Path) -> None:
    """The score against core-hours, each point labelled by its resolution."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(6.0, 3.8))
    cost = df["cpu_hours"].fillna(df["core_hours"]) if "cpu_hours" in df else df["core_hours"]
    ax.scatter(cost, df["score"], c=df["N_ngb"], cmap="viridis", zorder=3)
    for x, r in zip(cost, df.to_dict("records"), strict=True):
        sigma = "" if not np.isfinite(r.get("sigma_rho", math.nan)) else f" σ={r['sigma_rho']:.1e}"
        ax.annotate(
            f"L={r['L']:g} N={r['N']} ngb={r['N_ngb']}{sigma}",
            (x, r["score"]),
            fontsize=6,
            xytext=(4, -2),
            textcoords="offset points",
        )
    ax.margins(x=0.6)
    ax.set_xlim(left=0.0)
    ax.set_ylim(0, int(df["of"].max()) + 1 if len(df) else 27)
    ax.set_xlabel("CPU hours of the point's runs")
    ax.set_ylabel(f"fidelity score (of {int(df['of'].max()) if len(df) else 26} rows)")
    ax.grid(alpha=0.3)
    fig.tight_layout()
    for suffix in (".png", ".pdf"):
        target = out.with_suffix(suffix)
        with atomic_output(target) as tmp:
            fig.savefig(tmp, dpi=150, format=suffix[1:])
    plt.close(fig)


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("studies", nargs="+", type=Path, help="study datasets, one per point")
    parser.add_argument("--out", type=Path, required=True, help="the table (.csv; .md beside)")
    args = parser.parse_args(argv)
    studies = []
    for path in args.studies:
        with xr.open_dataset(path) as ds:
            studies.append(ds.load())
    df = frontier_table(studies)
    with atomic_output(args.out) as tmp:
        df.to_csv(tmp, index=False)
    with atomic_output(args.out.with_suffix(".md")) as tmp:
        Path(tmp).write_text(frontier_markdown(df), encoding="utf-8")
    frontier_figure(df, args.out.with_suffix(".png"))
    print(f"frontier: wrote {args.out} ({len(df)} points)", file=sys.stderr)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
