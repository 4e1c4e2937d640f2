"""The box's finite-size effect: the paper check in a small box beside the check at L = 1.

Both tables are :func:`spinodal.paper.comparison.comparison_table` CSVs (``paper_check``
writes them), at the paper's smoothing length: the small box's over the whole grid, with
several glass seeds where it has them, and the L = 1 check where it has the same run. For
every (T0, coupling) of the small box the table sets the onset (μ_l = 0.1), Table I's β
and Table II's t1, t2 of the two boxes and of the paper side by side, each small-box number
the mean over its seeds ± half their range, and the difference of the two boxes where both
have a number.

``python -m spinodal.validation.box_comparison --small GRID.csv --large CHECK.csv
--small-box 0.4 --large-box 1 --out BOXES.md``
"""

from __future__ import annotations

import argparse
import math
import sys
from collections.abc import Sequence
from pathlib import Path

import numpy as np
import pandas as pd

from spinodal.io.atomic import atomic_output

#: The numbers compared, with their column in the comparison table and the paper's column.
QUANTITIES = (
    ("μ_l = 0.1 at", "t_mu_l_0.1", "paper_onset"),
    ("β", "beta", "paper_beta"),
    ("t1", "t1", "paper_t1"),
    ("t2", "t2", "paper_t2"),
)


def _coupling(row: pd.Series) -> str:
    label = row["coupling"] if isinstance(row["coupling"], str) else ""
    return {"scaling": "ST", "none": "PT"}.get(label, label) or f"τ = {row['tau']:g}"


def seed_mean(values: pd.Series) -> tuple[float, float, int]:
    """Mean over the seeds with a value, half their range, and how many have one."""
    v = values.to_numpy(dtype=float)
    v = v[np.isfinite(v)]
    if v.size == 0:
        return math.nan, math.nan, 0
    return float(v.mean()), float(0.5 * (v.max() - v.min())), int(v.size)


def _same_run(table: pd.DataFrame, T0: float, tau: float) -> pd.DataFrame:
    same_tau = np.isinf(table["tau"]) if math.isinf(tau) else np.isclose(table["tau"], tau)
    return table[np.isclose(table["T0"], T0) & same_tau]


def box_comparison(small: pd.DataFrame, large: pd.DataFrame) -> pd.DataFrame:
    """One row per (T0, coupling, quantity) of the small box: both boxes and the paper."""
    rows = []
    for (T0, tau), runs in small.groupby(["T0", "tau"], sort=True):
        reference = _same_run(large, float(T0), float(tau))
        for name, column, paper_column in QUANTITIES:
            mean, spread, seeds = seed_mean(runs[column])
            big, big_spread, big_seeds = (
                seed_mean(reference[column]) if not reference.empty else (math.nan, math.nan, 0)
            )
            paper = runs[paper_column].dropna()
            rows.append(
                {
                    "T0": float(T0),
                    "coupling": _coupling(runs.iloc[0]),
                    "quantity": name,
                    "small": mean,
                    "small_spread": spread,
                    "small_seeds": seeds,
                    "large": big,
                    "large_spread": big_spread,
                    "large_seeds": big_seeds,
                    "difference": mean - big,
                    "paper": float(paper.iloc[0]) if not paper.empty else math.nan,
                }
            )
    return pd.DataFrame(rows)


def _value(value: float, spread: float, seeds: int) -> str:
    if not np.isfinite(value):
        return "–"
    return f"{value:.2f}" + (f" ± {spread:.2f} ({seeds} seeds)" if seeds > 1 else "")


def _num(value: float, signed: bool = False) -> str:
    return "–" if not np.isfinite(value) else (f"{value:+.2f}" if signed else f"{value:.2f}")


def box_markdown(rows: pd.DataFrame, small_box: str, large_box: str) -> str:
    """The comparison as Markdown; rows where neither box has a number are left out."""
    lines = [
        f"| T0 | coupling | quantity | L = {small_box} | L = {large_box} | difference | paper |",
        "|---|---|---|---|---|---|---|",
    ]
    shown = rows[np.isfinite(rows["small"]) | np.isfinite(rows["large"])]
    for r in shown.itertuples():
        lines.append(
            f"| {r.T0:g} | {r.coupling} | {r.quantity} "
            f"| {_value(r.small, r.small_spread, r.small_seeds)} "
            f"| {_value(r.large, r.large_spread, r.large_seeds)} "
            f"| {_num(r.difference, signed=True)} | {_num(r.paper)} |"
        )
    return "\n".join(lines) + "\n"


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(
        prog="python -m spinodal.validation.box_comparison", description=__doc__.split("\n\n")[0]
    )
    parser.add_argument("--small", required=True, type=Path, help="the small box's table (CSV)")
    parser.add_argument("--large", required=True, type=Path, help="the L = 1 check's table")
    parser.add_argument("--small-box", default="0.4", help="the small box's L, for the header")
    parser.add_argument("--large-box", default="1", help="the large box's L, for the header")
    parser.add_argument("--out", required=True, type=Path, help="Markdown table")
    args = parser.parse_args(argv)
    rows = box_comparison(pd.read_csv(args.small), pd.read_csv(args.large))
    text = box_markdown(rows, args.small_box, args.large_box)
    args.out.parent.mkdir(parents=True, exist_ok=True)
    with atomic_output(args.out) as tmp:
        Path(tmp).write_text(text, encoding="utf-8")
    print(text, file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
