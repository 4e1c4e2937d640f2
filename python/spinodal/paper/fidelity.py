"""How much of the paper a study reproduces: 26 rows, each passed or not.

The rows and their criteria:

- **onset** (5 rows, ST at T0 = 0.6, 0.7, 0.8, 0.9, 1.0): μ_l reaches 0.01 no later
  than the start of the paper's Table I interval for that T0 (τ = 10⁻⁴) plus 0.1;
- **Table I** (8 rows, T0 = 0.6-0.9 at τ = 10⁻⁴ and τ = 10): β of the paper's form,
  fitted on the paper's interval, within max(3 δβ, 15 % of β) of the paper's β, with δβ
  the paper's printed uncertainty;
- **Table II** (13 rows, every row of the paper's table): t1 within 0.2 and t2 within
  0.5 of the paper's reflection points.

With runs of several glass seeds, a row's value is the mean over the seeds and its
tolerance grows by half their range (our number is not known better than that). A row
whose run is not in the study, or whose quantity the run does not show (no liquid, no
reflection point before the run ends), is not passed.

``spinodal fidelity --study results/study.nc --out results/tables/fidelity.md`` writes the
rows as Markdown and CSV; :func:`fidelity_rows` and :func:`score` are the API.
"""

from __future__ import annotations

import math
from collections.abc import Iterable
from dataclasses import dataclass
from typing import Any

import numpy as np
import pandas as pd
import xarray as xr

from spinodal.analysis.study import tau_label
from spinodal.paper.comparison import PAPER_ONSET, comparison_table
from spinodal.paper.reference import PAPER_TABLE_I, PAPER_TABLE_II

__all__ = [
    "ONSET_LATENESS",
    "T1_TOLERANCE",
    "T2_TOLERANCE",
    "BETA_RELATIVE",
    "BETA_ERRORS",
    "Score",
    "fidelity_markdown",
    "fidelity_rows",
    "score",
]

#: How much later than the paper's interval start the onset (μ_l = 0.01) may come.
ONSET_LATENESS = 0.1
#: Table I: β passes within max(BETA_ERRORS × δβ, BETA_RELATIVE × β) of the paper's.
BETA_ERRORS = 3.0
BETA_RELATIVE = 0.15
#: Table II: the reflection points' tolerances.
T1_TOLERANCE = 0.2
T2_TOLERANCE = 0.5

ONSET_T0 = (0.6, 0.7, 0.8, 0.9, 1.0)
TABLE_I_T0 = (0.6, 0.7, 0.8, 0.9)
TABLE_I_TAU = (1e-4, 10.0)

COLUMNS = ("kind", "T0", "coupling", "quantity", "ours", "spread", "seeds", "paper")
COLUMNS += ("tolerance", "passed", "note")


@dataclass(frozen=True)
class Score:
    """Rows passed, of all rows, in all and by kind."""

    passed: int
    total: int
    by_kind: dict[str, tuple[int, int]]

    def __str__(self) -> str:
        kinds = ", ".join(f"{k} {p} of {n}" for k, (p, n) in self.by_kind.items())
        return f"{self.passed} of {self.total} rows ({kinds})"


def _runs(table: pd.DataFrame, T0: float, tau: float) -> pd.DataFrame:
    if table.empty:
        return table
    same_tau = np.isinf(table["tau"]) if math.isinf(tau) else np.isclose(table["tau"], tau)
    return table[np.isclose(table["T0"], T0) & same_tau]


def _seed_value(values: Iterable[float]) -> tuple[float, float, int]:
    """Mean over the seeds, half their range, and how many seeds have a value."""
    v = np.asarray(list(values), dtype=float)
    v = v[np.isfinite(v)]
    if v.size == 0:
        return math.nan, math.nan, 0
    return float(v.mean()), float(0.5 * (v.max() - v.min())), int(v.size)


def _row(kind: str, T0: float, tau: float, quantity: str, runs: pd.DataFrame) -> dict[str, Any]:
    ours, spread, seeds = _seed_value(runs[quantity]) if not runs.empty else (math.nan, 0.0, 0)
    note = "" if seeds else ("not in the study" if runs.empty else "not shown by the run")
    if seeds and seeds < len(runs):
        note = f"{len(runs) - seeds} of {len(runs)} seeds without a value"
    return {
        "kind": kind,
        "T0": T0,
        "coupling": tau_label(tau, tex=False),
        "quantity": quantity,
        "ours": ours,
        "spread": spread if seeds > 1 else 0.0,
        "seeds": seeds,
        "note": note,
    }


def _within(row: dict[str, Any], paper: float, tolerance: float, one_sided: bool = False) -> None:
    """Grade a row: its value within ``tolerance`` (plus the seed spread) of the paper's."""
    allowed = tolerance + (row["spread"] if np.isfinite(row["spread"]) else 0.0)
    diff = row["ours"] - paper if one_sided else abs(row["ours"] - paper)
    row.update(paper=paper, tolerance=tolerance, passed=bool(np.isfinite(diff) and diff <= allowed))


def _onset_rows(table: pd.DataFrame) -> list[dict[str, Any]]:
    rows = []
    for T0 in ONSET_T0:
        row = _row("onset", T0, 0.0, "t_mu_l_0.01", _runs(table, T0, 0.0))
        _within(row, PAPER_ONSET[T0], ONSET_LATENESS, one_sided=True)
        row["quantity"] = "t(μ_l = 0.01)"
        rows.append(row)
    return rows


def _table_i_rows(table: pd.DataFrame) -> list[dict[str, Any]]:
    rows = []
    for T0 in TABLE_I_T0:
        for tau in TABLE_I_TAU:
            paper = PAPER_TABLE_I[
                np.isclose(PAPER_TABLE_I["T0"], T0) & np.isclose(PAPER_TABLE_I["tau"], tau)
            ].iloc[0]
            row = _row("Table I", T0, tau, "beta", _runs(table, T0, tau))
            tol = max(BETA_ERRORS * paper["beta_err"], BETA_RELATIVE * abs(paper["beta"]))
            _within(row, float(paper["beta"]), float(tol))
            row["quantity"] = f"beta ({paper['form']}, {paper['t_start']:g}-{paper['t_end']:g})"
            rows.append(row)
    return rows


def _table_ii_rows(table: pd.DataFrame) -> list[dict[str, Any]]:
    rows = []
    for paper in PAPER_TABLE_II.itertuples():
        runs = _runs(table, paper.T0, paper.tau)
        t1 = _row("Table II", paper.T0, paper.tau, "t1", runs)
        t2 = _row("Table II", paper.T0, paper.tau, "t2", runs)
        _within(t1, paper.t1, T1_TOLERANCE)
        _within(t2, paper.t2, T2_TOLERANCE)
        # One row of the paper's table: passed when both of its points are.
        t2["passed"] = t2["passed"] and t1["passed"]
        t1["passed"] = t2["passed"]
        rows += [t1, t2]
    return rows


def fidelity_rows(source: xr.Dataset | pd.DataFrame) -> pd.DataFrame:
    """The graded rows of a study dataset, or of its :func:`comparison_table`.

    Table II's rows take two lines (t1, t2) that pass or fail together.
    """
    table = comparison_table(source) if isinstance(source, xr.Dataset) else source
    rows = _onset_rows(table) + _table_i_rows(table) + _table_ii_rows(table)
    return pd.DataFrame(rows, columns=list(COLUMNS))


def score(rows: pd.DataFrame) -> Score:
    """Rows passed, counting each of the paper's Table II rows once."""
    by_kind: dict[str, tuple[int, int]] = {}
    for kind, group in rows.groupby("kind", sort=False):
        graded = group[group["quantity"] != "t2"]  # t1 and t2 of one row pass together
        by_kind[str(kind)] = (int(graded["passed"].sum()), len(graded))
    passed = sum(p for p, _ in by_kind.values())
    total = sum(n for _, n in by_kind.values())
    return Score(passed, total, by_kind)


def _num(value: float) -> str:
    return "–" if not np.isfinite(value) else f"{value:.2f}"


def fidelity_markdown(rows: pd.DataFrame, resolution: str = "") -> str:
    """The score and every row as Markdown."""
    lines = [
        f"**Fidelity: {score(rows)}**" + (f" at {resolution}" if resolution else "") + ".",
        "",
        "| kind | T0 | coupling | quantity | ours | paper | tolerance | passed | note |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for r in rows.itertuples():
        ours = _num(r.ours) + (f" ± {r.spread:.2f} ({r.seeds} seeds)" if r.seeds > 1 else "")
        tol = ("≤ +" if r.kind == "onset" else "±") + f"{r.tolerance:g}"
        lines.append(
            f"| {r.kind} | {r.T0:g} | {r.coupling} | {r.quantity} | {ours} | {_num(r.paper)} "
            f"| {tol} | {'yes' if r.passed else 'no'} | {r.note} |"
        )
    return "\n".join(lines) + "\n"
