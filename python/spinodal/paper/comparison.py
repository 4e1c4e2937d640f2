"""Every run of a study beside the paper: the numbers its time axis rests on.

For one run (a point of the T0 x τ grid) :func:`compare_run` gives

- the onset: the first output time with liquid (ρ > ρ_c), the time μ_l reaches 0.01
  and the time it reaches 0.1 (linear interpolation between outputs);
- Table I's β, fitted on the paper's own interval with the paper's own form for that
  (T0, τ) where the paper has a row; ST is compared with the paper's τ = 10⁻⁴ row (the
  paper's fastest coupling; ST is its τ → 0 limit);
- Table II's reflection points t1, t2 of ρ_l (:func:`spinodal.analysis.fits.reflection_points`).

:func:`comparison_table` does it for every run of a study dataset; the paper check
(:mod:`spinodal.validation.paper_check`) prints it, and the fidelity score
(:mod:`spinodal.paper.fidelity`) grades it.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import pandas as pd
import xarray as xr

from spinodal.analysis.fits import fit_growth, reflection_points
from spinodal.analysis.study import iter_runs, log10_tau_label
from spinodal.paper.reference import PAPER_TABLE_I, PAPER_TABLE_II

__all__ = [
    "FIRST_MU_L",
    "ONSET_MU_L",
    "PAPER_ONSET",
    "compare_run",
    "comparison_table",
    "first_liquid",
    "first_time",
    "paper_row",
    "table_i_row",
]

#: μ_l that marks the first demixing (the fidelity score's onset).
FIRST_MU_L = 0.01
#: μ_l that marks a well-developed onset (the paper check's second onset column).
ONSET_MU_L = 0.1
#: The start of Table I's interval for τ = 10⁻⁴ at each T0: the paper's liquid domains
#: exist by then (its Fig. 1 shows them at t = 0.4 for T0 = 0.8).
PAPER_ONSET = {
    float(r.T0): float(r.t_start) for r in PAPER_TABLE_I.itertuples() if r.log10_tau == -4
}


def first_time(t: np.ndarray, values: np.ndarray, level: float) -> float:
    """The first time ``values`` reaches ``level`` (interpolated), NaN if never."""
    v = np.where(np.isfinite(values), values, -np.inf)
    above = np.nonzero(v >= level)[0]
    if above.size == 0:
        return math.nan
    k = int(above[0])
    if k == 0 or not np.isfinite(values[k - 1]):
        return float(t[k])
    v0, v1 = values[k - 1], values[k]
    return float(t[k - 1] + (level - v0) / (v1 - v0) * (t[k] - t[k - 1]))


def first_liquid(t: np.ndarray, mu_l: np.ndarray) -> float:
    """The first output time with any liquid mass (μ_l > 0), NaN if none."""
    idx = np.nonzero(np.nan_to_num(mu_l) > 0.0)[0]
    return float(t[idx[0]]) if idx.size else math.nan


def paper_row(paper: pd.DataFrame, T0: float, tau: float) -> pd.Series | None:
    """The row of one of the paper's tables at (T0, τ), None where it has none."""
    same_tau = np.isinf(paper["tau"]) if math.isinf(tau) else np.isclose(paper["tau"], tau)
    match = paper[np.isclose(paper["T0"], T0) & same_tau]
    return None if match.empty else match.iloc[0]


def table_i_row(T0: float, tau: float) -> pd.Series | None:
    """Table I's row for a run; ST (τ = 0) takes the paper's fastest coupling, τ = 10⁻⁴."""
    return paper_row(PAPER_TABLE_I, T0, 1e-4 if tau == 0.0 else tau)


def _table_i_numbers(t: np.ndarray, xi_l: np.ndarray, T0: float, tau: float) -> dict[str, Any]:
    row: dict[str, Any] = dict(beta_form="", beta=math.nan, beta_err=math.nan)
    row.update(paper_beta=math.nan, paper_beta_err=math.nan, fit_interval="")
    paper_i = table_i_row(T0, tau)
    if paper_i is None:
        return row
    row.update(
        beta_form=paper_i["form"],
        paper_beta=float(paper_i["beta"]),
        paper_beta_err=float(paper_i["beta_err"]),
        fit_interval=f"{paper_i['t_start']:g}-{paper_i['t_end']:g}",
    )
    try:
        fit = fit_growth(t, xi_l, paper_i["form"], paper_i["t_start"], paper_i["t_end"])
        row.update(beta=fit.beta, beta_err=fit.beta_err)
    except (ValueError, RuntimeError):
        pass  # no liquid, hence no xi_l, on the paper's interval
    return row


def compare_run(point: dict[str, Any], run: xr.Dataset) -> dict[str, Any]:
    """The numbers of one run, with the paper's beside them."""
    t = np.asarray(run["t"].values, dtype=float)
    mu_l = np.asarray(run["mu_l"].values, dtype=float)
    finite = np.isfinite(mu_l)
    T0, tau = float(point["T0"]), float(point["tau"])
    row: dict[str, Any] = {
        "T0": T0,
        "tau": tau,
        "coupling": point["thermostat"] if point["thermostat"] != "timescale" else "",
        "log10_tau": log10_tau_label(tau),
        "t_end": float(t[finite][-1]) if finite.any() else math.nan,
        "first_liquid": first_liquid(t, mu_l),
        "t_mu_l_0.01": first_time(t, mu_l, FIRST_MU_L),
        "t_mu_l_0.1": first_time(t, mu_l, ONSET_MU_L),
        "paper_onset": PAPER_ONSET.get(round(T0, 6), math.nan),
    }
    if "seed" in point:
        row["seed"] = point["seed"]
    row.update(_table_i_numbers(t, np.asarray(run["xi_l"].values, dtype=float), T0, tau))
    points = reflection_points(t, np.asarray(run["rho_l"].values, dtype=float))
    row["t1"], row["t2"] = points if points is not None else (math.nan, math.nan)
    paper_ii = paper_row(PAPER_TABLE_II, T0, tau)
    row["paper_t1"] = float(paper_ii["t1"]) if paper_ii is not None else math.nan
    row["paper_t2"] = float(paper_ii["t2"]) if paper_ii is not None else math.nan
    return row


def comparison_table(ds: xr.Dataset) -> pd.DataFrame:
    """One row per run of the study: onset, β and t1/t2, ours beside the paper's."""
    return pd.DataFrame([compare_run(point, run) for point, run in iter_runs(ds)])
