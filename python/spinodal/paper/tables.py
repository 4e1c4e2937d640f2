"""Tables I and II of Pütz & Nielaba (2016) from a study dataset, beside the paper's values.

Table I (``table1``): for every run, least-squares fits of the early-stage liquid
length xi_l(t) with the three growth laws of :mod:`spinodal.analysis.fits` (exp: xi = A e^(beta t),
power: xi = A t^beta, log: xi = A log10(beta t)), each with the asymptotic standard error
of beta, over one stated fit interval per run, and the form that fits best (lowest
residual sum of squares; all forms have two parameters). The interval is the automatic
early stage of :func:`spinodal.analysis.fits.early_stage_interval`: from the first time the liquid
exists to the first reflection point t1 of rho_l, or to the inflection point of xi_l, or
to twice the start time, whichever comes first; its rule is listed. Where the paper
gives a row, its type, interval, beta and plateau are listed beside ours, together with
our beta for the paper's form fitted on the paper's interval.

Table II (``table2``): the reflection points of the median liquid density rho_l(t),
t1 (first local maximum) and t2 (the following minimum), and Delta t = t2 - t1, for
every run that has an intermediate stage (:func:`spinodal.analysis.fits.reflection_points`),
beside the paper's values; runs where the paper finds one and we do not are listed too,
with our columns empty.

The fidelity table (``fidelity``): the 26 rows of :mod:`spinodal.paper.fidelity` (onsets,
Table I's β and Table II's reflection points against the paper's, each passed or not) and
their score.

Each table is written as CSV (numbers, one row per run), Markdown and HTML (formatted,
with a header stating the resolution) by :func:`write_table`.
"""

from __future__ import annotations

import html
import math
import os
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
import xarray as xr

from spinodal.analysis.fits import FORMS, fit_early_stage, fit_growth, reflection_points
from spinodal.analysis.study import iter_runs, log10_tau_label, resolution_text
from spinodal.io.atomic import atomic_output
from spinodal.paper.fidelity import fidelity_rows, score
from spinodal.paper.reference import PAPER_TABLE_I, PAPER_TABLE_II

__all__ = [
    "TABLES",
    "table_i",
    "table_ii",
    "table_html",
    "table_markdown",
    "write_table",
]


def _paper_row(paper: pd.DataFrame, T0: float, tau: float) -> pd.Series | None:
    match = paper[np.isclose(paper["T0"], T0) & np.isclose(paper["tau"], tau, rtol=1e-9)]
    if tau == math.inf:
        match = paper[np.isclose(paper["T0"], T0) & np.isinf(paper["tau"])]
    return None if match.empty else match.iloc[0]


def _point_columns(point: dict[str, Any]) -> dict[str, Any]:
    cols: dict[str, Any] = {
        "T0": point["T0"],
        "tau": point["tau"],
        "thermostat": point["thermostat"],
        "log10_tau": log10_tau_label(point["tau"]),
    }
    if "seed" in point:
        cols["seed"] = point["seed"]
    return cols


def _series(run: xr.Dataset, name: str) -> np.ndarray:
    if name not in run:
        return np.full(run.sizes.get("t", 0), np.nan)
    return np.asarray(run[name].values, dtype=float)


def table_i(ds: xr.Dataset) -> pd.DataFrame:
    """Table I: early-stage fits of xi_l for every run of the study (one row each)."""
    rows = []
    for point, run in iter_runs(ds):
        t = np.asarray(run["t"].values, dtype=float)
        xi, rho_l = _series(run, "xi_l"), _series(run, "rho_l")
        row = _point_columns(point)
        fit = fit_early_stage(t, xi, rho_l)
        row.update(fit_t_start=np.nan, fit_t_end=np.nan, interval_rule="", n_points=0, best_form="")
        for form in FORMS:
            row[f"beta_{form}"] = row[f"beta_{form}_err"] = row[f"rss_{form}"] = np.nan
        if fit is not None:
            row.update(
                fit_t_start=fit.interval.t_start,
                fit_t_end=fit.interval.t_end,
                interval_rule=fit.interval.end_rule,
                n_points=fit.best.n_points,
                best_form=fit.best.form,
            )
            for form, res in fit.results.items():
                row[f"beta_{form}"] = res.beta
                row[f"beta_{form}_err"] = res.beta_err
                row[f"rss_{form}"] = res.rss
        row["plateau"] = reflection_points(t, rho_l) is not None
        paper = _paper_row(PAPER_TABLE_I, point["T0"], point["tau"])
        row.update(
            paper_type="",
            paper_t_start=np.nan,
            paper_t_end=np.nan,
            paper_beta=np.nan,
            paper_beta_err=np.nan,
            paper_plateau=None,
            beta_on_paper_interval=np.nan,
            beta_on_paper_interval_err=np.nan,
        )
        if paper is not None:
            row.update(
                paper_type=paper["type"],
                paper_t_start=paper["t_start"],
                paper_t_end=paper["t_end"],
                paper_beta=paper["beta"],
                paper_beta_err=paper["beta_err"],
                paper_plateau=bool(paper["plateau"]),
            )
            try:
                res = fit_growth(t, xi, paper["form"], paper["t_start"], paper["t_end"])
                row["beta_on_paper_interval"] = res.beta
                row["beta_on_paper_interval_err"] = res.beta_err
            except (ValueError, RuntimeError):
                pass  # the run does not cover the paper's interval
        rows.append(row)
    return pd.DataFrame(rows)


def table_ii(ds: xr.Dataset) -> pd.DataFrame:
    """Table II: reflection points t1, t2 of rho_l for runs with an intermediate stage."""
    rows = []
    for point, run in iter_runs(ds):
        t = np.asarray(run["t"].values, dtype=float)
        found = reflection_points(t, _series(run, "rho_l"))
        paper = _paper_row(PAPER_TABLE_II, point["T0"], point["tau"])
        if found is None and paper is None:
            continue
        row = _point_columns(point)
        t1, t2 = found if found is not None else (np.nan, np.nan)
        row.update(intermediate_stage=found is not None, t1=t1, t2=t2, delta_t=t2 - t1)
        if paper is not None:
            row.update(paper_t1=paper["t1"], paper_t2=paper["t2"], paper_delta_t=paper["delta_t"])
        else:
            row.update(paper_t1=np.nan, paper_t2=np.nan, paper_delta_t=np.nan)
        rows.append(row)
    columns = [
        "T0",
        "tau",
        "thermostat",
        "log10_tau",
        *(["seed"] if "seed" in ds.dims else []),
        "intermediate_stage",
        "t1",
        "t2",
        "delta_t",
        "paper_t1",
        "paper_t2",
        "paper_delta_t",
    ]
    return pd.DataFrame(rows, columns=columns)


def _paren(value: float, err: float) -> str:
    """beta(err) as in the paper: 6.88(43) means 6.88 +- 0.43 (two digits of the error)."""
    if value is None or not np.isfinite(value):
        return ""
    if err is None or not np.isfinite(err) or err <= 0:
        return f"{value:.3g}(?)"
    decimals = max(0, 1 - math.floor(math.log10(err)))
    if decimals > 6 or err > 10 * abs(value):  # a degenerate fit: say so plainly
        return f"{value:.3g} ± {err:.2g}"
    digits = round(err * 10**decimals)
    return f"{value:.{decimals}f}({digits})"


def _num(value: Any, fmt: str = "{:.2f}") -> str:
    if value is None or (isinstance(value, float) and not np.isfinite(value)):
        return ""
    return fmt.format(value)


def _yes_no(value: Any) -> str:
    if value is None or (isinstance(value, float) and math.isnan(value)):
        return ""
    return "yes" if bool(value) else "no"


def _markdown_i(df: pd.DataFrame) -> pd.DataFrame:
    out = pd.DataFrame()
    out["T0"] = df["T0"].map(lambda v: f"{v:g}")
    out["log10(τ)"] = df["log10_tau"]
    if "seed" in df:
        out["seed"] = df["seed"]
    out["fit interval"] = [
        f"{a:.2f} – {b:.2f} ({r})" if np.isfinite(a) else "no liquid"
        for a, b, r in zip(df["fit_t_start"], df["fit_t_end"], df["interval_rule"], strict=True)
    ]
    for form in FORMS:
        out[f"{form} β(δβ)"] = [
            _paren(v, e) for v, e in zip(df[f"beta_{form}"], df[f"beta_{form}_err"], strict=True)
        ]
    out["best"] = df["best_form"]
    out["plateau"] = df["plateau"].map(_yes_no)
    out["paper: type"] = df["paper_type"]
    out["paper: interval"] = [
        f"{a:.2f} – {b:.2f}" if np.isfinite(a) else ""
        for a, b in zip(df["paper_t_start"], df["paper_t_end"], strict=True)
    ]
    out["paper: β(δβ)"] = [
        _paren(v, e) for v, e in zip(df["paper_beta"], df["paper_beta_err"], strict=True)
    ]
    out["paper: plateau"] = df["paper_plateau"].map(_yes_no)
    out["ours, paper's form and interval"] = [
        _paren(v, e)
        for v, e in zip(df["beta_on_paper_interval"], df["beta_on_paper_interval_err"], strict=True)
    ]
    return out


def _markdown_ii(df: pd.DataFrame) -> pd.DataFrame:
    out = pd.DataFrame()
    out["T0"] = df["T0"].map(lambda v: f"{v:g}")
    out["log10(τ)"] = df["log10_tau"]
    if "seed" in df:
        out["seed"] = df["seed"]
    for col in ("t1", "t2", "delta_t"):
        label = "Δt" if col == "delta_t" else col
        out[label] = df[col].map(_num)
    for col in ("t1", "t2", "delta_t"):
        label = "Δt" if col == "delta_t" else col
        out[f"paper: {label}"] = df[f"paper_{col}"].map(_num)
    return out


def _markdown_fidelity(df: pd.DataFrame) -> pd.DataFrame:
    out = df[["kind", "T0", "coupling", "quantity"]].copy()
    out["T0"] = df["T0"].map(lambda v: f"{v:g}")
    out["ours"] = [
        _num(v) + (f" ± {s:.2f} ({n} seeds)" if n > 1 else "")
        for v, s, n in zip(df["ours"], df["spread"], df["seeds"], strict=True)
    ]
    out["paper"] = df["paper"].map(_num)
    out["tolerance"] = [
        ("≤ +" if kind == "onset" else "±") + f"{tol:g}"
        for kind, tol in zip(df["kind"], df["tolerance"], strict=True)
    ]
    out["passed"] = df["passed"].map(_yes_no)
    out["note"] = df["note"]
    return out


_TITLES = {
    "table1": "Table I: early-stage fits of the liquid domain length ξ_l",
    "table2": "Table II: reflection points of the liquid density ρ_l (intermediate stage)",
    "fidelity": "Fidelity: the study's onsets, Table I and Table II against the paper's",
}

_NOTES = {
    "table1": (
        "β(δβ): fitted parameter with its asymptotic standard error in the last digits "
        "(6.88(43) = 6.88 ± 0.43). Forms: exp ξ = A e^(βt), power ξ = A t^β (the paper's "
        "'scale'), log ξ = A log10(βt). Fit interval: from the first time the liquid "
        "exists to the first reflection point of ρ_l (reflection), the inflection point of "
        "ξ_l (inflection) or twice the start time (span). Best: lowest residual sum of "
        "squares. Plateau: an intermediate stage (reflection points of ρ_l) exists. The "
        "last column fits the paper's form on the paper's interval to our ξ_l."
    ),
    "table2": (
        "t1: first local maximum of the median liquid density ρ_l(t); t2: the following "
        "local minimum; Δt = t2 − t1. Runs without an intermediate stage are left out "
        "unless the paper lists them (our columns then empty)."
    ),
    "fidelity": (
        "Onset (ST): μ_l reaches 0.01 no later than the start of the paper's Table I "
        "interval + 0.1. Table I: β of the paper's form on the paper's interval within "
        "max(3 δβ, 15 % of β) of the paper's. Table II: t1 within 0.2 and t2 within 0.5 of "
        "the paper's; a row passes when both do. With several glass seeds the value is the "
        "mean over the seeds and the tolerance grows by half their range "
        "(spinodal.paper.fidelity)."
    ),
}

_FORMATTERS = {"table1": _markdown_i, "table2": _markdown_ii, "fidelity": _markdown_fidelity}


def _formatted(name: str, df: pd.DataFrame) -> pd.DataFrame:
    return _FORMATTERS[name](df)


def table_markdown(name: str, df: pd.DataFrame, ds: xr.Dataset) -> str:
    """The Markdown version of a table: title, resolution, the table and a note."""
    if name not in TABLES:
        raise ValueError(f"unknown table {name!r}; known: {', '.join(TABLES)}")
    lines = [f"# {_TITLES[name]}", "", f"Resolution: {resolution_text(ds)}.", ""]
    if name == "fidelity":
        lines += [f"**Score: {score(df)}.**", ""]
    if df.empty:
        lines.append("No run of this study has a row in this table.")
    else:
        lines.append(_formatted(name, df).to_markdown(index=False, disable_numparse=True))
    lines += ["", _NOTES[name], ""]
    return "\n".join(lines)


def table_html(name: str, df: pd.DataFrame, ds: xr.Dataset) -> str:
    """A standalone HTML page of a table (for the Snakemake report)."""
    if name not in TABLES:
        raise ValueError(f"unknown table {name!r}; known: {', '.join(TABLES)}")
    if df.empty:
        body = "<p>No run of this study has a row in this table.</p>"
    else:
        body = _formatted(name, df).to_html(index=False, border=0, classes="spinodal-table")
    style = (
        "body{font-family:serif;font-size:13px} table{border-collapse:collapse}"
        "th,td{padding:2px 8px;text-align:right;border-bottom:1px solid #ddd}"
    )
    return (
        f"<!DOCTYPE html>\n<html><head><meta charset='utf-8'><title>{_TITLES[name]}</title>"
        f"<style>{style}</style></head><body>\n<h3>{html.escape(_TITLES[name])}</h3>\n"
        f"<p>Resolution: {html.escape(resolution_text(ds))}.</p>\n{body}\n"
        f"<p>{html.escape(_NOTES[name])}</p>\n</body></html>\n"
    )


TABLES = {"table1": table_i, "table2": table_ii, "fidelity": fidelity_rows}


def write_table(name: str, ds: xr.Dataset, out_csv: str | os.PathLike[str]) -> tuple[Path, Path]:
    """Compute table ``name`` ("table1", "table2", "fidelity"); write it as CSV and Markdown.

    The Markdown file is written beside the CSV (same name, suffix ``.md``), and so is
    an HTML page (``.html``, for the Snakemake report), all atomically. Returns the CSV
    and Markdown paths.
    """
    if name not in TABLES:
        raise ValueError(f"unknown table {name!r}; known: {', '.join(TABLES)}")
    df = TABLES[name](ds)
    csv_path = Path(out_csv)
    md_path = csv_path.with_suffix(".md")
    with atomic_output(csv_path) as tmp:
        df.to_csv(tmp, index=False)
    with atomic_output(md_path) as tmp:
        tmp.write_text(table_markdown(name, df, ds), encoding="utf-8")
    with atomic_output(csv_path.with_suffix(".html")) as tmp:
        tmp.write_text(table_html(name, df, ds), encoding="utf-8")
    return csv_path, md_path
