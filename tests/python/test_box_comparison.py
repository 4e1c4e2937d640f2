"""The box comparison: the small box's seeds averaged, set beside the L = 1 check's run."""

from __future__ import annotations

import math

import numpy as np
import pandas as pd

from spinodal.validation.box_comparison import box_comparison, box_markdown

COLUMNS = ["T0", "tau", "coupling", "t_mu_l_0.1", "beta", "t1", "t2"]
COLUMNS += ["paper_onset", "paper_beta", "paper_t1", "paper_t2"]


def _run(T0: float, tau: float, coupling: str, onset: float, t1: float, t2: float) -> dict:
    paper = {"paper_onset": 0.35, "paper_beta": math.nan, "paper_t1": 0.65, "paper_t2": 2.75}
    row = {"T0": T0, "tau": tau, "coupling": coupling, "t_mu_l_0.1": onset, "beta": math.nan}
    return {**row, "t1": t1, "t2": t2, **paper}


def test_seeds_are_averaged_and_set_beside_the_large_box() -> None:
    small = pd.DataFrame(
        [
            _run(0.8, math.inf, "PT", 0.44, 0.80, 2.6),
            _run(0.8, math.inf, "PT", 0.48, 0.90, 3.0),
            _run(0.8, math.inf, "PT", 0.46, 0.85, math.nan),  # no minimum in this seed
            _run(0.9, math.inf, "PT", 0.95, 1.60, 4.0),  # not in the large box's check
        ],
        columns=COLUMNS,
    )
    large = pd.DataFrame([_run(0.8, math.inf, "PT", 0.47, 0.80, 3.2)], columns=COLUMNS)
    rows = box_comparison(small, large).set_index(["T0", "quantity"])
    t1 = rows.loc[(0.8, "t1")]
    assert math.isclose(t1["small"], 0.85) and math.isclose(t1["small_spread"], 0.05)
    assert t1["small_seeds"] == 3 and math.isclose(t1["large"], 0.80)
    assert math.isclose(t1["difference"], 0.05) and math.isclose(t1["paper"], 0.65)
    t2 = rows.loc[(0.8, "t2")]  # the mean of the seeds that show a minimum
    assert t2["small_seeds"] == 2 and math.isclose(t2["small"], 2.8)
    assert math.isclose(t2["difference"], -0.4)
    alone = rows.loc[(0.9, "t1")]
    assert math.isclose(alone["small"], 1.6) and np.isnan(alone["large"])
    assert np.isnan(alone["difference"])
    text = box_markdown(box_comparison(small, large), "0.4", "1")
    assert "| L = 0.4 | L = 1 |" in text
    assert "| 0.8 | PT | t1 | 0.85 ± 0.05 (3 seeds) | 0.80 | +0.05 | 0.65 |" in text
    assert "| 0.8 | PT | β |" not in text  # neither box has a β for PT


def test_couplings_are_told_apart() -> None:
    small = pd.DataFrame(
        [_run(0.8, 10.0, "", 0.47, 0.80, 2.6), _run(0.8, math.inf, "PT", 0.47, 0.90, 3.0)],
        columns=COLUMNS,
    )
    rows = box_comparison(small, small.iloc[[0]])
    tau10 = rows[(rows["coupling"] == "τ = 10") & (rows["quantity"] == "t1")].iloc[0]
    pt = rows[(rows["coupling"] == "PT") & (rows["quantity"] == "t1")].iloc[0]
    assert math.isclose(tau10["difference"], 0.0) and np.isnan(pt["large"])
