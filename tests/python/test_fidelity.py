"""The fidelity score against hand-made studies: a row in, a row out."""

from __future__ import annotations

import math

import numpy as np
import pandas as pd
import pytest
import xarray as xr

from spinodal.paper.fidelity import fidelity_markdown, fidelity_rows, score
from spinodal.paper.reference import PAPER_TABLE_I, PAPER_TABLE_II


def _paper_like_table(seeds: tuple[int, ...] = (1,)) -> pd.DataFrame:
    """A comparison table whose every number is the paper's (one row per run and seed)."""
    rows: dict[tuple[float, float, int], dict[str, float]] = {}

    def add(T0: float, tau: float, **values: float) -> None:
        for seed in seeds:
            empty = {"T0": T0, "tau": tau, "seed": seed, "beta": math.nan, "t_mu_l_0.01": math.nan}
            rows.setdefault((T0, tau, seed), empty | {"t1": math.nan, "t2": math.nan})
            rows[(T0, tau, seed)].update(values)

    for r in PAPER_TABLE_I[PAPER_TABLE_I["log10_tau"] == -4].itertuples():
        add(r.T0, 0.0, **{"t_mu_l_0.01": r.t_start})
    for r in PAPER_TABLE_I.itertuples():
        add(r.T0, r.tau, beta=r.beta)
    for r in PAPER_TABLE_II.itertuples():
        add(r.T0, r.tau, t1=r.t1, t2=r.t2)
    return pd.DataFrame(list(rows.values()))


def _set(table: pd.DataFrame, T0: float, tau: float, column: str, value: float) -> None:
    at = np.isclose(table["T0"], T0) & (
        np.isinf(table["tau"]) if math.isinf(tau) else np.isclose(table["tau"], tau)
    )
    assert at.any()
    table.loc[at & table[column].notna(), column] = value


def test_the_paper_itself_scores_every_row() -> None:
    rows = fidelity_rows(_paper_like_table())
    s = score(rows)
    assert (s.passed, s.total) == (26, 26)
    assert s.by_kind == {"onset": (5, 5), "Table I": (8, 8), "Table II": (13, 13)}


@pytest.mark.parametrize(
    ("T0", "tau", "column", "inside", "outside"),
    [
        # Table I at T0 = 0.8, tau = 1e-4: beta 2.23(4): 15 % (0.33) beats 3 x 0.04.
        (0.8, 1e-4, "beta", 2.23 * 1.14, 2.23 * 1.16),
        # Table I at T0 = 0.6, tau = 1e-4: beta 6.88(43): 3 x 0.43 = 1.29 beats 15 %.
        (0.6, 1e-4, "beta", 6.88 - 1.28, 6.88 - 1.30),
        # Table II at T0 = 0.8, PT: t1 0.65 within 0.2, t2 2.75 within 0.5.
        (0.8, math.inf, "t1", 0.84, 0.86),
        (0.8, math.inf, "t2", 2.75 - 0.49, 2.75 - 0.51),
        # The onset is one-sided: early is fine, later than 0.35 + 0.1 is not.
        (0.8, 0.0, "t_mu_l_0.01", 0.44, 0.46),
        (0.8, 0.0, "t_mu_l_0.01", 0.05, math.nan),
    ],
)
def test_one_row_in_one_row_out(
    T0: float, tau: float, column: str, inside: float, outside: float
) -> None:
    table = _paper_like_table()
    _set(table, T0, tau, column, inside)
    assert score(fidelity_rows(table)).passed == 26
    _set(table, T0, tau, column, outside)
    rows = fidelity_rows(table)
    assert score(rows).passed == 25
    failed = rows[~rows["passed"]]
    assert set(np.round(failed["T0"], 6)) == {T0}


def test_a_run_missing_from_the_study_is_not_passed() -> None:
    table = _paper_like_table()
    table = table[~(np.isclose(table["T0"], 1.0) & np.isinf(table["tau"]))]
    rows = fidelity_rows(table)
    assert score(rows).by_kind["Table II"] == (12, 13)
    assert "not in the study" in set(rows["note"])


def test_the_seed_spread_widens_the_tolerance() -> None:
    """Two seeds at 2.75 +- 0.6: the mean is the paper's, so the row passes; one seed
    alone at 2.75 + 0.6 would not."""
    table = _paper_like_table(seeds=(1, 2))
    pt = np.isclose(table["T0"], 0.8) & np.isinf(table["tau"])
    table.loc[pt & (table["seed"] == 1), "t2"] = 2.75 + 0.6
    table.loc[pt & (table["seed"] == 2), "t2"] = 2.75 - 0.6
    rows = fidelity_rows(table)
    assert score(rows).passed == 26
    row = rows[(rows["quantity"] == "t2") & np.isclose(rows["T0"], 0.8)].iloc[0]
    assert row["seeds"] == 2 and row["spread"] == pytest.approx(0.6)
    one = _paper_like_table()
    _set(one, 0.8, math.inf, "t2", 2.75 + 0.6)
    assert score(fidelity_rows(one)).passed == 25


def _study(mu_l_crossing: float) -> xr.Dataset:
    """A study dataset with one ST run at T0 = 0.8 whose μ_l crosses 0.01 at a given time."""
    t = np.round(np.arange(0.0, 2.0001, 0.05), 10)
    mu_l = np.clip(0.01 + 0.2 * (t - mu_l_crossing), 0.0, 1.0)
    ones = np.ones_like(t)
    shape = (1, 1, t.size)
    data = {
        "mu_l": (("T0", "tau", "t"), mu_l.reshape(shape)),
        "xi_l": (("T0", "tau", "t"), (0.05 * ones).reshape(shape)),
        "rho_l": (("T0", "tau", "t"), (1.2 * ones).reshape(shape)),
        "run_exists": (("T0", "tau"), np.ones((1, 1), dtype=bool)),
    }
    coords = {"T0": [0.8], "tau": [0.0], "t": t, "thermostat": ("tau", ["ST"])}
    return xr.Dataset(data, coords=coords)


def test_the_onset_row_from_a_study_dataset() -> None:
    on_time = fidelity_rows(_study(0.40))
    late = fidelity_rows(_study(0.50))
    row = on_time[(on_time["kind"] == "onset") & np.isclose(on_time["T0"], 0.8)].iloc[0]
    assert row["ours"] == pytest.approx(0.40)
    assert bool(row["passed"])
    row = late[(late["kind"] == "onset") & np.isclose(late["T0"], 0.8)].iloc[0]
    assert row["ours"] == pytest.approx(0.50)
    assert not bool(row["passed"])
    assert score(on_time).passed == 1  # the other 25 rows have no run in this study


def test_the_markdown_gives_the_score_and_every_row() -> None:
    text = fidelity_markdown(fidelity_rows(_paper_like_table()), "N = 8192, N_ngb = 64")
    assert text.startswith("**Fidelity: 26 of 26 rows (onset 5 of 5, Table I 8 of 8,")
    assert text.count("\n| ") == 1 + 5 + 8 + 2 * 13  # the header, then every row
