"""Fast checks of the work-precision sweeps (spinodal.validation.work_precision) and the
stability map (spinodal.validation.stability) on tiny settings: they run, return their
documented tables, and behave as the physics demands where it demands something
(measured values in comments, development machine, one thread per run).
"""

from __future__ import annotations

import math
from dataclasses import replace
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from spinodal.validation import stability as S
from spinodal.validation import stability_cells
from spinodal.validation import study_observables as O
from spinodal.validation import work_precision as A
from spinodal.validation.compare_work_precision import compare


@pytest.fixture(scope="module")
def glass(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A 512-particle glass at N_ngb = 64 (about 2 s)."""
    return O.ensure_glass(512, 64, 1, tmp_path_factory.mktemp("glasses"))


# ------------------------------------------------------------------ analytic problems


def test_sod_l1_error_falls_with_resolution_at_fixed_ngb() -> None:
    df = A.sweep_analytic("sod", [(16, 100, 1.0), (32, 100, 1.0), (64, 100, 1.0)])
    assert set(A.COLUMNS) <= set(df.columns)
    assert set(df["error_kind"]) == {"L1_rho", "L1_v", "L1_P"}
    assert (df["wall_s"] > 0).all() and (df["problem"] == "sod").all()
    # Measured L1 (n_dense 16, 32, 64): rho 0.0236, 0.0168, 0.0145; v 0.062, 0.045, 0.039;
    # P 0.044, 0.027, 0.023.
    for kind, g in df.groupby("error_kind"):
        err = g.sort_values("N")["error"].to_numpy()
        assert np.all(np.diff(err) < 0), (kind, err)
    # More particles cost more.
    cost = df[df["error_kind"] == "L1_v"].sort_values("N")["steps"].to_numpy()
    assert np.all(np.diff(cost) > 0)


def test_conduction_and_sound_errors_fall_with_ngb() -> None:
    cond = A.sweep_analytic("conduction", [(24, k, 1.0) for k in (50, 64, 100)])
    err = cond.sort_values("n_ngb")["error"].to_numpy()
    assert np.all(np.diff(err) < 0), err  # measured 6.1 %, 2.7 %, 2.0 %
    assert err[-1] < 0.03
    sound = A.sweep_analytic("sound", [(24, 50, 1.0), (24, 100, 1.0)])
    speed = sound.sort_values("n_ngb")["error"].to_numpy()
    assert speed[1] < 0.01 < speed[0]  # measured 4.9 % and 0.38 %


def test_thermostat_laws_hold_to_round_off() -> None:
    df = A.sweep_analytic("thermostat", [(6, 40, 4e-3), (6, 40, 1e-3)])
    assert set(df["error_kind"]) == {"timescale_law", "ST_hold"}
    assert (df["error"] < 1e-12).all()  # measured <= 2e-15


def test_unknown_problem_is_refused() -> None:
    with pytest.raises(ValueError, match="problem"):
        A.sweep_analytic("nonsense", [(8, 40, 1.0)])
    with pytest.raises(SystemExit):
        A.main(["--problems", "sod,bogus", "--out-dir", "/nonexistent"])


# ------------------------------------------------------------------ the study's observables


def test_grid_domain_length_of_a_slab() -> None:
    # Liquid slab 0.25 <= x < 0.75 on a lattice: on the grid, the mean distance from a
    # liquid point to the nearest vapour point is about a quarter of the slab width.
    n = 16
    axes = (np.arange(n) + 0.5) / n
    pos = np.stack(np.meshgrid(axes, axes, axes, indexing="ij"), axis=-1).reshape(-1, 3)
    rho = np.where((pos[:, 0] >= 0.25) & (pos[:, 0] < 0.75), 1.0, 0.4)
    xi = O.grid_domain_length(pos, rho, np.ones(3))
    assert xi == pytest.approx(0.125 + 0.5 / 32, abs=1.0 / 32)
    assert math.isnan(O.grid_domain_length(pos, np.full(len(pos), 0.4), np.ones(3)))


def test_observable_errors_and_onset() -> None:
    t = np.linspace(0.0, 1.0, 11)
    mu = np.clip((t - 0.4) * 1.0, 0.0, None)
    ref = {
        "t": t, "mu_l": mu, "T_mean": 0.8 + 0.1 * t,
        "xi_l": np.where(mu > 0, 0.05 + 0.01 * t, np.nan),
        "xi_grid": np.where(mu > 0, 0.04 + 0.01 * t, np.nan),
        "rho_l": np.where(mu > 0, 0.9, np.nan),
    }  # fmt: skip
    assert O.onset_time(t, mu) == pytest.approx(0.5)
    zero = O.observable_errors(ref, ref)
    assert all(v == 0.0 for v in zero.values())
    later = {**ref, "mu_l": np.clip(t - 0.5, 0.0, None)}
    err = O.observable_errors(later, ref)
    assert err["t_onset"] == pytest.approx(0.1)
    assert err["mu_l"] == pytest.approx(0.1 * math.sqrt(6 / 10))  # 6 of 10 times differ


def test_study_sweep_on_tiny_settings(glass: Path, tmp_path: Path) -> None:
    budget = A.Budget(
        name="tiny", sweeps={}, t_max=1.0, T0=0.5, interval=0.1,
        reference=O.StudySetting(512, 64, 2e-3),
        variants=(O.StudySetting(512, 64, 4e-3),),
        replica=O.StudySetting(512, 64, 4e-3), replica_seeds=(1, 2),
        scenes=("PT",),
    )  # fmt: skip
    glass_dir = glass.parent
    errors, series = A.study_sweep(budget, glass_dir, jobs=1)
    assert set(A.COLUMNS) <= set(errors.columns)
    assert set(errors["role"]) == {"reference", "variant", "seed_spread"}
    # The variant's errors are the RMS differences of its series from the reference's,
    # recomputed here from the series themselves (every output time after t = 0).
    ref = series[series["label"] == "512/64/0.002"].set_index("t")
    variant = series[series["label"] == "512/64/0.004"].set_index("t")
    for kind in ("mu_l", "T_mean"):
        diff = (variant[kind] - ref[kind])[ref.index > 0]
        rms = float(np.sqrt(np.mean(diff.to_numpy() ** 2)))
        row = errors[(errors["role"] == "variant") & (errors["error_kind"] == kind)]
        assert float(row["error"].iloc[0]) == pytest.approx(rms, rel=1e-12, abs=1e-15), kind
    assert rms > 0  # the two steps give different series: the check compares something
    finite = errors["error"].dropna()
    assert (finite >= 0).all() and len(finite) >= 10
    assert set(series["label"]) == {"512/64/0.002", "512/64/0.004", "512/64/0.004 s2"}
    # The quench at T0 = 0.5 separates within t = 1 at this resolution (onset 0.75).
    assert series["mu_l"].max() > 0.3
    # Halving the step changes T_mean far less than a different glass does.
    var = errors[(errors["role"] == "variant") & (errors["error_kind"] == "T_mean")]["error"]
    spread = errors[(errors["role"] == "seed_spread") & (errors["error_kind"] == "T_mean")]
    assert float(var.iloc[0]) < float(spread["error"].iloc[0])
    files = A.plot_work_precision(errors, tmp_path / "wp.pdf")
    assert [f.name for f in files] == ["wp.pdf", "wp.png"]
    assert all(f.stat().st_size > 1000 for f in files)


# ------------------------------------------------------------------ the stability map


def _cell(**kw: object) -> S.Cell:
    base = S.Cell(
        T0=0.8, thermostat="PT", tau=None, dt_max=1e-3, n_ngb=64, jitter=0.0, n=512, t_max=0.5
    )
    return replace(base, **kw)  # type: ignore[arg-type]


def test_cell_in_study_range_is_stable(glass: Path) -> None:
    cell = _cell(thermostat="timescale", tau=1e-4)
    assert S.in_study_range(cell)
    rec = S.run_cell(cell, glass)
    assert rec["status"] == "stable", rec["message"]
    assert rec["t_reached"] == pytest.approx(0.5)
    assert rec["steps"] == 500


def test_temperature_limit_keeps_a_weakly_damped_quench_positive(glass: Path) -> None:
    # Gadget-2's sound speed (0 where P <= 0) damps the liquid weakly: at dt_max = 5e-3
    # the ST quench at T0 = 0.6 overshot T = 0 at t = 2.2 (measured) until the step was
    # limited by the temperature change (time.temperature_factor).
    cell = _cell(T0=0.6, thermostat="ST", dt_max=5e-3, t_max=3.5)
    assert (cell.sound_speed, cell.balsara) == ("gadget2", True)  # the defaults
    rec = S.run_cell(cell, glass)
    assert rec["status"] == "stable", rec["message"]
    # (Without the limit the same quench failed in one glass of this recipe and not in
    # another: where it strikes is chaotic, so only the protected run is asserted.)
    assert rec["steps"] > 3.5 / 5e-3  # the limit did bind


def test_cell_far_past_courant_fails_with_a_named_quantity(glass: Path) -> None:
    # All step limits x 30 (Courant factor 9): the first steps overshoot (measured: rho
    # reached 1/b at t = 1.56 after one step).
    cell = _cell(dt_max=1.0, limit_factor=30.0, t_max=3.0)
    assert not S.in_study_range(cell)
    rec = S.run_cell(cell, glass)
    assert rec["status"] == "numerical_error"
    assert rec["quantity"] in {"rho", "T", "u", "h", "acceleration", "du/dt"}
    assert 0.0 < rec["fail_time"] < 3.0
    assert rec["particle"] >= 0


def test_cell_h_failure_and_soft_timeout(glass: Path) -> None:
    # N_ngb = 400 with 512 particles needs kernels wider than half the box: they sum over
    # several periodic images, and the run is stable.
    rec = S.run_cell(_cell(n_ngb=400, t_max=0.05), glass)
    assert rec["status"] == "stable", rec["message"]
    # N_ngb = 3000 needs more mass than a kernel as wide as the box holds (about
    # 4.2 N m): a numerical failure that names the particle, the quantity h and the time.
    rec = S.run_cell(_cell(n_ngb=3000), glass)
    assert rec["status"] == "numerical_error" and "exceeds the box" in rec["message"]
    assert rec["quantity"] == "h" and rec["particle"] >= 0
    rec = S.run_cell(_cell(t_max=50.0), glass, soft_wall_s=0.3, chunk_s=0.1)
    assert rec["status"] == "timeout"
    assert 0.0 < rec["t_reached"] < 50.0


def test_run_cells_kills_a_silent_worker(glass: Path, tmp_path: Path) -> None:
    # The soft budget exceeds the hard limit, so the parent must kill the worker. The
    # limit is far above what the short cell takes even on a loaded machine (under a
    # second alone), far below what the long one does (minutes).
    cells = [_cell(t_max=50.0), _cell(t_max=0.05)]
    glasses = {(512, 64, 1): str(glass)}
    recs = S.run_cells(cells, glasses, jobs=2, soft_wall_s=100.0, hard_wall_s=20.0)
    assert recs[0]["status"] == "timeout" and "killed" in recs[0]["message"]
    assert recs[1]["status"] == "stable"
    rows = []
    for panel, c, r in zip(("noise", "thermostat"), cells, recs, strict=True):
        row = {"panel": panel, **c.__dict__, "coupling": c.coupling, "step": c.step_setting}
        rows.append({**row, "in_study_range": S.in_study_range(c), **r})
    pdf, png = S.plot_stability_map(pd.DataFrame(rows), tmp_path / "map.pdf")
    assert pdf.stat().st_size > 1000 and png.stat().st_size > 1000


def test_dominant_limit_ignores_stage_counts_and_modes() -> None:
    """The stability map names the binding step limit, never an RKL2 stage count or flag."""
    limits = {
        "dt": 1e-3,
        "courant": 2e-3,
        "acceleration": 5e-2,
        "conduction": 1e-3,
        "temperature": 0.3,
        "conduction_explicit": 4e-4,
        "conduction_stages": 3,
        "conduction_rkl2": True,
    }
    dominant = stability_cells._dominant_limit
    assert dominant(limits, 5e-3) == "conduction"
    assert dominant({**limits, "conduction": 1.0}, 5e-3) == "courant"
    assert dominant({**limits, "conduction": 1.0, "courant": 1.0}, 5e-3) == "dt_max"


def test_compare_work_precision_flags_only_changes_beyond_the_seed_spread() -> None:
    def table(mu_error: float, rho_error: float) -> pd.DataFrame:
        base = {"N": 4096, "n_ngb": 64, "dt_max": 1e-3, "scene": "PT", "seed": 1}
        return pd.DataFrame(
            [
                {**base, "role": "variant", "error_kind": "mu_l", "error": mu_error},
                {**base, "role": "variant", "error_kind": "rho_l", "error": rho_error},
                {**base, "role": "seed_spread", "error_kind": "mu_l", "error": 0.01, "seed": 2},
                {**base, "role": "seed_spread", "error_kind": "rho_l", "error": 0.02, "seed": 2},
            ]
        )

    # mu_l moves by 0.005 (inside its spread 0.01), rho_l by 0.05 (beyond its 0.02).
    out = compare(table(0.100, 0.200), table(0.105, 0.150)).set_index("error_kind")
    assert out.loc["mu_l", "change"] == pytest.approx(0.005)
    assert not out.loc["mu_l", "beyond_spread"]
    assert out.loc["rho_l", "seed_spread"] == 0.02 and out.loc["rho_l", "beyond_spread"]
