"""The paper check: our runs at the paper's own resolution beside the paper's numbers.

Reads a study dataset (``spinodal reduce`` of the paper-check runs, N = 10⁵,
N_ngb = 250) and gives, for every run, the numbers the paper's time axis rests on:

- the onset: the first output time with liquid (ρ > ρ_c) and the times μ_l reaches
  0.01 and 0.1 (linear interpolation between outputs);
- Table I's β, fitted on the paper's own interval with the paper's own form for that
  (T0, τ) where the paper has a row, and with ST compared with the paper's τ = 10⁻⁴ row
  (the paper's fastest coupling; ST is its τ → 0 limit);
- Table II's reflection points t1, t2 of ρ_l (:func:`spinodal.analysis.fits.reflection_points`)
  beside the paper's (:mod:`spinodal.paper.comparison`), then the fidelity score of those
numbers (:mod:`spinodal.paper.fidelity`).

``python -m spinodal.validation.paper_check --study STUDY.nc --out PAPER_CHECK.md`` writes the
table as Markdown and CSV (beside it); the workflow target ``paper_check`` does this
and draws the Fig. 3, 6 and 7 analogues (workflow/rules/paper_check.smk).
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
import xarray as xr

from spinodal.analysis.study import open_study
from spinodal.io.atomic import atomic_output
from spinodal.paper.comparison import comparison_table
from spinodal.paper.fidelity import fidelity_markdown, fidelity_rows


def paper_check_table(ds: xr.Dataset) -> pd.DataFrame:
    """One row per run of the study: onset, β and t1/t2, ours beside the paper's."""
    return comparison_table(ds)


def _num(value: float, fmt: str = "{:.2f}") -> str:
    return "–" if not np.isfinite(value) else fmt.format(value)


def _beta(value: float, err: float) -> str:
    if not np.isfinite(value):
        return "–"
    return f"{value:.2f} ± {err:.2f}" if np.isfinite(err) else f"{value:.2f}"


def table_markdown(df: pd.DataFrame, ds: xr.Dataset) -> str:
    """The table as Markdown, with the resolution and model options it was made with."""
    lines = [
        "| T0 | coupling | first liquid | μ_l = 0.1 at | paper: onset ≤ | β (form, interval)"
        " | paper β | t1 | t2 | paper t1 | paper t2 |",
        "|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for _, r in df.iterrows():
        coupling = r["coupling"] or f"τ = {r['tau']:g}"
        form = f" ({r['beta_form']}, {r['fit_interval']})" if r["beta_form"] else ""
        lines.append(
            f"| {r['T0']:g} | {coupling} | {_num(r['first_liquid'])} | "
            f"{_num(r['t_mu_l_0.1'])} | {_num(r['paper_onset'])} | "
            f"{_beta(r['beta'], r['beta_err'])}{form} | "
            f"{_beta(r['paper_beta'], r['paper_beta_err'])} | {_num(r['t1'])} | "
            f"{_num(r['t2'])} | {_num(r['paper_t1'])} | {_num(r['paper_t2'])} |"
        )
    attrs = ds.attrs
    head = (
        f"N = {attrs.get('n_particles', '?')}, N_ngb = {attrs.get('n_ngb', '?')}, "
        f"Δt_max = {attrs.get('dt_max', '?')}; runs end at t = "
        + ", ".join(sorted({_num(v) for v in df["t_end"]}))
        + ". β is fitted on the paper's interval with the paper's form (ST against the "
        "paper's τ = 10⁻⁴ row); t1, t2 are the maximum and the following minimum of ρ_l "
        "(– where the run shows none before its end)."
    )
    return head + "\n\n" + "\n".join(lines) + "\n"


def _settings_text(settings: dict[str, Any]) -> str:
    """A variant's run settings as one line: ``sph.balsara = True, noise.sigma_rho = ...``."""
    items = []
    for section, values in (settings or {}).items():
        for key, value in (values or {}).items():
            items.append(f"{section}.{key} = {value}")
    return ", ".join(items) or "the engine's defaults"


def _seed_stat(values: pd.Series, fmt: str = "{:.2f}") -> str:
    """Mean over the seeds, with the spread (half the range) when there are several."""
    v = values.to_numpy(dtype=float)
    v = v[np.isfinite(v)]
    if v.size == 0:
        return "–"
    text = fmt.format(v.mean())
    if values.size > 1:
        text += f" ± {fmt.format(0.5 * (v.max() - v.min()))}" if v.size == values.size else ""
        text += f" ({v.size} seeds)" if v.size == values.size else f" ({v.size} of {values.size})"
    return text


def _is(df: pd.DataFrame, coupling: str) -> pd.Series:
    return (
        df["coupling"]
        .fillna("")
        .astype(str)
        .str.upper()
        .isin({"ST": {"ST", "SCALING"}, "PT": {"PT", "NONE"}}[coupling])
    )


def model_study_summary(tables: dict[str, pd.DataFrame], variants: dict[str, Any]) -> str:
    """One row per variant: the onset and Table I's β of its ST runs, Table II's t1 and t2
    of its PT runs, each the mean over the glass seeds ± half their range."""
    lines = [
        "| variant | settings | first liquid (ST) | μ_l = 0.1 at (ST) | β (ST, exp, 0.35-0.70) "
        "| t1 (PT) | t2 (PT) |",
        "|---|---|---|---|---|---|---|",
    ]
    for name, df in tables.items():
        st, pt = df[_is(df, "ST")], df[_is(df, "PT")]
        lines.append(
            f"| {name} | {_settings_text(variants.get(name, {}))} | "
            f"{_seed_stat(st['first_liquid'])} | {_seed_stat(st['t_mu_l_0.1'], '{:.3f}')} | "
            f"{_seed_stat(st['beta'], '{:.3f}')} | {_seed_stat(pt['t1'])} | "
            f"{_seed_stat(pt['t2'])} |"
        )
    lines.append("| **paper** | | ≤ 0.35 | | 2.23 ± 0.04 (τ = 10⁻⁴) | 0.65 | 2.75 |")
    return "\n".join(lines) + "\n"


def model_study_markdown(tables: dict[str, pd.DataFrame], variants: dict[str, Any]) -> str:
    """One row per variant, scene and seed of the controlled study, the paper's beside."""
    lines = [
        "| variant | settings | T0 | coupling | seed | first liquid | μ_l = 0.1 at |"
        " β (paper's form and interval) | t1 | t2 |",
        "|---|---|---|---|---|---|---|---|---|---|",
    ]
    paper_rows = []
    for name, df in tables.items():
        for _, r in df.iterrows():
            coupling = (
                r["coupling"]
                if isinstance(r["coupling"], str) and r["coupling"]
                else (f"τ = {r['tau']:g}")
            )
            seed = r["seed"] if "seed" in r and pd.notna(r.get("seed")) else "1"
            lines.append(
                f"| {name} | {_settings_text(variants.get(name, {}))} | {r['T0']:g} | "
                f"{coupling} | {seed} | {_num(r['first_liquid'])} | {_num(r['t_mu_l_0.1'])} | "
                f"{_beta(r['beta'], r['beta_err'])} | {_num(r['t1'])} | {_num(r['t2'])} |"
            )
            key = (r["T0"], coupling)
            if key not in [k for k, _ in paper_rows]:
                paper_rows.append((key, r))
    for (T0, coupling), r in paper_rows:
        lines.append(
            f"| **paper** | | {T0:g} | {coupling} | | | ≤ {_num(r['paper_onset'])} | "
            f"{_beta(r['paper_beta'], r['paper_beta_err'])} | {_num(r['paper_t1'])} | "
            f"{_num(r['paper_t2'])} |"
        )
    return "\n".join(lines) + "\n"


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(
        prog="python -m spinodal.validation.paper_check", description=__doc__.split("\n\n")[0]
    )
    parser.add_argument("--study", type=Path, help="reduced paper-check runs")
    parser.add_argument("--out", required=True, type=Path, help="Markdown table (CSV beside)")
    parser.add_argument(
        "--combine",
        nargs="+",
        metavar="NAME=CSV",
        help="instead of --study: the tables of the controlled study's variants",
    )
    parser.add_argument(
        "--variants-config", type=Path, help="config/paper_check.yaml (with --combine)"
    )
    args = parser.parse_args(argv)
    if args.combine:
        import yaml

        tables = {}
        for item in args.combine:
            name, _, path = item.partition("=")
            tables[name] = pd.read_csv(path)
        variants: dict[str, Any] = {}
        if args.variants_config is not None:
            text = args.variants_config.read_text(encoding="utf-8")
            variants = yaml.safe_load(text).get("variants", {})
        text = (
            "Per variant (the mean over the glass seeds ± half their range):\n\n"
            + model_study_summary(tables, variants)
            + "\nEvery run:\n\n"
            + model_study_markdown(tables, variants)
        )
        with atomic_output(args.out) as tmp:
            Path(tmp).write_text(text, encoding="utf-8")
        return 0
    if args.study is None:
        parser.error("--study or --combine is required")
    ds = open_study(args.study)
    df = paper_check_table(ds)
    args.out.parent.mkdir(parents=True, exist_ok=True)
    with atomic_output(args.out.with_suffix(".csv")) as tmp:
        df.to_csv(tmp, index=False)
    resolution = f"N = {ds.attrs.get('n_particles', '?')}, N_ngb = {ds.attrs.get('n_ngb', '?')}"
    text = table_markdown(df, ds) + "\n" + fidelity_markdown(fidelity_rows(df), resolution)
    with atomic_output(args.out) as tmp:
        Path(tmp).write_text(text, encoding="utf-8")
    print(text, file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
