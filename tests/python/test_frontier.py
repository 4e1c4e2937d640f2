"""The resolution sweep's table: each point's score and cost from hand-made inputs."""

from __future__ import annotations

import json
import math

import numpy as np
import pandas as pd
import xarray as xr
from test_fidelity import _paper_like_table, _set

from spinodal.paper.frontier import (
    core_hours,
    cpu_hours,
    frontier_markdown,
    point_row,
)

RESOLUTION = {"L": 0.5, "N": 5000, "N_ngb": 100, "dt_max": 5e-3, "seeds": 1}


def test_a_point_scores_its_rows_and_shows_its_numbers() -> None:
    table = _paper_like_table()
    row = point_row(table, RESOLUTION, 0.25)
    assert (row["score"], row["of"]) == (26, 26)
    assert row["t1 0.8 PT"] == 0.65
    _set(table, 0.8, math.inf, "t1", 0.9)  # out of 0.65 +- 0.2
    row = point_row(table, RESOLUTION, 0.25)
    assert row["score"] == 25 and row["Table II"] == 12 and row["onset"] == 5
    assert row["t1 0.8 PT"] == 0.9


def test_h_relative_to_the_papers() -> None:
    # N / L^3 = 4e4 at N_ngb = 100 is the paper's h; 8192 in L = 1 at 64 is 1.46 x it.
    assert math.isclose(point_row(_paper_like_table(), RESOLUTION, 0.0)["h / h_paper"], 1.0)
    coarse = {**RESOLUTION, "L": 1.0, "N": 8192, "N_ngb": 64}
    assert math.isclose(
        point_row(_paper_like_table(), coarse, 0.0)["h / h_paper"], 1.4620, rel_tol=1e-4
    )


def test_core_hours_weigh_each_run_by_its_threads() -> None:
    attrs = np.array([[json.dumps({"threads": 1}), json.dumps({"threads": 2})]], dtype=object)
    ds = xr.Dataset(
        {
            "wall_time_s": (("T0", "tau"), np.array([[1800.0, 900.0]])),
            "run_attrs": (("T0", "tau"), attrs),
        }
    )
    assert math.isclose(core_hours(ds), 1.0)


def test_the_markdown_has_every_point() -> None:
    rows = [point_row(_paper_like_table(), RESOLUTION, h) for h in (0.1, 0.2)]
    text = frontier_markdown(pd.DataFrame(rows))
    assert text.count("**26 of 26**") == 2


def test_cpu_hours_are_the_sum_of_the_runs_cpu_time() -> None:
    cpu = np.array([[1800.0, 5400.0, np.nan]])  # the third point has no run
    exists = np.array([[True, True, False]])
    ds = xr.Dataset(
        {
            "cpu_time_s": (("T0", "tau"), cpu),
            "run_exists": (("T0", "tau"), exists),
        }
    )
    assert math.isclose(cpu_hours(ds), (1800.0 + 5400.0) / 3600.0)
    # A run that does not record its CPU time (an older run file) makes the sum unknown.
    ds["cpu_time_s"][0, 0] = np.nan
    assert math.isnan(cpu_hours(ds))
    assert math.isnan(cpu_hours(ds.drop_vars("cpu_time_s")))
