"""The study on synthetic run files: the reduction, the tables, the figures and the study
commands of the command line."""

from __future__ import annotations

import json
import math
from pathlib import Path

import netCDF4
import numpy as np
import pandas as pd
import pytest
import xarray as xr
from matplotlib.figure import Figure
from matplotlib.lines import Line2D
from study_helpers import is_pdf, is_png, synthetic_run, synthetic_study

from spinodal.analysis.study import open_study, reduce_runs, seeds_text, tau_label
from spinodal.cli.main import main as cli_main
from spinodal.paper.figures import FIGURES, make_figure, save_figure
from spinodal.paper.tables import table_i, table_ii, write_table

# --------------------------------------------------------------------------------------
# Reduction


def test_reduce_synthetic_grid(tmp_path: Path) -> None:
    paths = synthetic_study(tmp_path)
    reduce_runs(paths, tmp_path / "study.nc")
    ds = open_study(tmp_path / "study.nc")
    np.testing.assert_array_equal(ds.T0.values, [0.6, 0.8])
    np.testing.assert_array_equal(ds.tau.values, [0.0, 1e-4, 10.0, np.inf])
    assert ds.thermostat.values.tolist() == ["ST", "timescale", "timescale", "PT"]
    assert ds.sizes["t"] == 61 and "seed" not in ds.dims and int(ds.seed) == 1
    for coord in ("T0", "tau", "t", "rho_bin"):
        assert not np.isnan(ds[coord].values.astype(float)).any()
    assert ds.xi_l.dims == ("T0", "tau", "t") and ds.momentum.dims == ("T0", "tau", "t", "xyz")
    assert ds.density_histogram.dims == ("T0", "tau", "t", "rho_bin")
    assert ds.xi_l.attrs["units"] == "length"
    # values are those of the run files, at their grid point
    with xr.open_dataset(paths[3]) as run:  # T0 = 0.6, PT
        np.testing.assert_array_equal(ds.mu_l.sel(T0=0.6, tau=np.inf).values, run.mu_l.values)
        np.testing.assert_array_equal(
            ds.density_histogram.sel(T0=0.6, tau=np.inf).values, run.density_histogram.values
        )
    np.testing.assert_array_equal(ds.density_histogram.sum("rho_bin").values, 200)
    # provenance of every run, shared attributes as global ones
    assert bool(ds.run_exists.all())
    attrs = json.loads(ds.run_attrs.sel(T0=0.8, tau=1e-4).item())
    assert attrs["thermostat_kind"] == "timescale" and attrs["git_commit"] == "abc123"
    assert "interval: 0.05" in ds.config_yaml.sel(T0=0.8, tau=0.0).item()
    assert ds.attrs["n_particles"] == 200 and ds.attrs["n_ngb"] == 50
    assert ds.attrs["n_runs"] == 8 and "T0" not in ds.attrs


def test_reduce_holes_seeds_and_lengths(tmp_path: Path) -> None:
    """A missing grid point is NaN; runs of two lengths share a grid; seeds make a dim."""
    paths = [
        synthetic_run(tmp_path / "a.nc", 0.6, "none", t_max=1.0),
        synthetic_run(tmp_path / "b.nc", 0.8, "scaling", t_max=2.0, cpu_time_s=2.5),
        synthetic_run(tmp_path / "c.nc", 0.8, "scaling", seed=2, t_max=2.0),
    ]
    ds = reduce_runs(paths, tmp_path / "study.nc")
    ds = open_study(tmp_path / "study.nc")
    assert ds.sizes["seed"] == 2 and ds.sizes["t"] == 41
    assert not bool(ds.run_exists.sel(T0=0.6, tau=0.0, seed=1))
    assert np.isnan(ds.E_tot.sel(T0=0.6, tau=0.0)).all()
    assert np.isnan(ds.N_l.sel(T0=0.6, tau=0.0)).all()  # integer counts: NaN where missing
    pt = ds.E_tot.sel(T0=0.6, tau=np.inf, seed=1)
    assert np.isfinite(pt.sel(t=slice(0, 1.0))).all() and np.isnan(pt.sel(t=slice(1.01, 3))).all()
    assert ds.run_path.sel(T0=0.6, tau=0.0, seed=1).item() == ""
    # Each run's CPU time; NaN for a run file without it and where no run is.
    cpu = ds.cpu_time_s.sel(T0=0.8, tau=0.0)
    assert cpu.sel(seed=1).item() == 2.5 and np.isnan(cpu.sel(seed=2).item())
    assert np.isnan(ds.cpu_time_s.sel(T0=0.6, tau=0.0, seed=1).item())
    assert "cpu_time_s" not in ds.attrs and ds.cpu_time_s.attrs["units"] == "s"


def test_reduce_refuses_inconsistent_runs(tmp_path: Path) -> None:
    a = synthetic_run(tmp_path / "a.nc", 0.6, "none")
    b = synthetic_run(tmp_path / "b.nc", 0.8, "none", interval=0.1)
    with pytest.raises(ValueError, match="output intervals differ"):
        reduce_runs([a, b], tmp_path / "study.nc")
    c = synthetic_run(tmp_path / "c.nc", 0.6, "none")
    with pytest.raises(ValueError, match="same grid point"):
        reduce_runs([a, c], tmp_path / "study.nc")
    d = synthetic_run(tmp_path / "d.nc", 0.8, "none", n=300)
    with pytest.raises(ValueError, match="n_particles"):
        reduce_runs([a, d], tmp_path / "study.nc")
    assert not (tmp_path / "study.nc").exists()


def _set_engine(path: Path, engine_id: str, commit: str = "abc123") -> None:
    with netCDF4.Dataset(path, "a") as nc:
        nc.setncattr("engine_id", engine_id)
        nc.setncattr("engine_git_commit", commit)


def test_reduce_refuses_mixed_engines(tmp_path: Path) -> None:
    """Runs of different engines (engine_id) go into one study only when allowed."""
    paths = synthetic_study(tmp_path)
    for p in paths:
        _set_engine(p, "aaaa", commit="c1")
    _set_engine(paths[-1], "aaaa", commit="c2")  # another commit of the same engine: fine
    ds = reduce_runs(paths, tmp_path / "study.nc")
    assert ds.attrs["engine_id"] == "aaaa" and ds.attrs["engine_git_commit"] == "c1, c2"
    _set_engine(paths[0], "bbbb")
    study = tmp_path / "mixed.nc"
    with pytest.raises(ValueError, match="runs of different engines") as err:
        reduce_runs(paths, study)
    assert "aaaa: 7 run(s)" in str(err.value) and f"bbbb: 1 run(s), e.g. {paths[0]}" in str(
        err.value
    )
    args = ["reduce", *map(str, paths), "--out", str(study)]
    assert cli_main(args) == 2 and not study.exists()
    assert cli_main([*args, "--allow-mixed-engines"]) == 0
    assert open_study(study).attrs["engine_id"] == "aaaa, bbbb"
    # A run without an identity (made before identities) is another engine.
    with netCDF4.Dataset(paths[0], "a") as nc:
        nc.delncattr("engine_id")
    with pytest.raises(ValueError, match="unknown: 1 run"):
        reduce_runs(paths, study)


# --------------------------------------------------------------------------------------
# Tables and figures


def test_tables_synthetic(tmp_path: Path) -> None:
    paths = synthetic_study(tmp_path)
    ds = reduce_runs(paths, tmp_path / "study.nc")
    t1 = table_i(ds)
    assert len(t1) == 8
    fast = t1[(t1.T0 == 0.8) & (t1.log10_tau == "-4")].iloc[0]
    assert fast.best_form == "exp" and not fast.plateau
    assert abs(fast.beta_exp - 2.2) < 0.1 and fast.beta_exp_err > 0
    assert fast.paper_type == "exp" and fast.paper_beta == 2.23
    assert np.isfinite(fast.beta_on_paper_interval)  # 0.35-0.70 lies in the early stage
    slow = t1[(t1.T0 == 0.8) & (t1.log10_tau == "+1")].iloc[0]
    assert slow.plateau and slow.interval_rule == "reflection"
    t2 = table_ii(ds)
    assert set(zip(t2.T0, t2.log10_tau, strict=True)) == {
        (0.6, "+1"),
        (0.6, "PT"),
        (0.8, "+1"),
        (0.8, "PT"),
    }
    assert t2.intermediate_stage.all() and (t2.delta_t > 0).all()
    assert (t2.paper_t1 == [0.50, 0.50, 0.65, 0.65]).all()
    csv, md = write_table("table2", ds, tmp_path / "t2.csv")
    assert len(pd.read_csv(csv)) == 4
    text = md.read_text()
    assert "Resolution: N = 200, N_ngb = 50" in text and "| 0.8  | PT" in text
    assert (tmp_path / "t2.html").read_text().startswith("<!DOCTYPE html>")


def test_figures_draw_any_subset(tmp_path: Path) -> None:
    """Every figure draws the full synthetic grid and a study with only PT at one T0."""
    paths = synthetic_study(tmp_path)
    full = reduce_runs(paths, tmp_path / "study.nc")
    only_pt = reduce_runs([paths[3]], tmp_path / "pt.nc")  # T0 = 0.6, PT
    runs_08 = [p for p in paths if "_0.8_" in p.name]
    for name in FIGURES:
        for label, ds in (("full", full), ("pt", only_pt)):
            fig = make_figure(name, ds, runs=runs_08 if label == "full" else [], T0=0.8)
            pdf, png = save_figure(fig, tmp_path / f"{name}_{label}.pdf")
            assert is_pdf(pdf) and is_png(png) and png.stat().st_size > 5000
            assert "N = 200" in fig.get_suptitle()


def test_study_commands(tmp_path: Path) -> None:
    paths = synthetic_study(tmp_path, seeds=(1, 2))
    study = tmp_path / "study.nc"
    assert cli_main(["reduce", *map(str, paths), "--out", str(study)]) == 0
    assert open_study(study).sizes["seed"] == 2
    out = tmp_path / "fig" / "fig1.pdf"
    runs = [str(p) for p in paths if "_0.8_" in p.name]
    assert (
        cli_main(["figure", "fig1", "--study", str(study), "--runs", *runs, "--out", str(out)]) == 0
    )
    assert is_pdf(out) and is_png(out.with_suffix(".png"))
    assert (
        cli_main(["table", "table1", "--study", str(study), "--out", str(tmp_path / "t.csv")]) == 0
    )
    table = pd.read_csv(tmp_path / "t.csv")
    assert len(table) == 16 and set(table.seed) == {1, 2}
    assert cli_main(["reduce", str(tmp_path / "missing.nc"), "--out", str(study)]) == 2
    with pytest.raises(SystemExit):
        cli_main(["figure", "fig10", "--study", str(study), "--out", str(out)])


def _lines(fig: Figure) -> list[Line2D]:
    return [line for ax in fig.axes for line in ax.get_lines() if len(line.get_xdata()) > 1]


def test_figures_plot_the_study_data(tmp_path: Path) -> None:
    """The curves of Figs. 3 and 7 are the dataset's xi_l and mu_l (the figure functions
    return the Figure; its lines hold the data drawn)."""
    ds = reduce_runs(synthetic_study(tmp_path), tmp_path / "study.nc")
    t = ds["t"].values
    # Fig. 3: xi_l(t) at T0 = 0.8, every tau, each curve shifted by 10^(0.1 k).
    fig = make_figure("fig3", ds, T0=0.8)
    curves = {line.get_label(): line for line in _lines(fig) if line.get_label()[0] != "_"}
    assert set(curves) == {tau_label(tau) for tau in ds["tau"].values}
    shifts = set()
    for tau in ds["tau"].values:
        line = curves[tau_label(tau)]
        xi = ds["xi_l"].sel(T0=0.8, tau=tau).values
        drawn = np.isfinite(xi) & (t > 0)
        np.testing.assert_array_equal(line.get_xdata(), t[drawn])
        ratio = np.asarray(line.get_ydata()) / xi[drawn]
        np.testing.assert_allclose(ratio, ratio[0], rtol=1e-12)
        shifts.add(round(math.log10(ratio[0]) * 10))
    assert shifts == set(range(len(ds["tau"])))  # 10^(0.1 k), k = 0, 1, ...
    # Fig. 7: mu_l(t) of every T0 for the slow (filled) and the fast coupling (open).
    fig = make_figure("fig7", ds, T0=0.8)
    drawn = sorted(tuple(np.round(line.get_ydata(), 12)) for line in _lines(fig))
    expected = sorted(
        tuple(np.round(ds["mu_l"].sel(T0=T0, tau=tau).values[t > 0], 12))
        for T0 in ds["T0"].values
        for tau in (10.0, 1e-4)  # the slow and the fast coupling of the synthetic grid
    )
    assert drawn == expected


def test_seeds_text_names_the_temperatures_with_more_seeds() -> None:
    def study(exists: np.ndarray) -> xr.Dataset:  # T0 x tau x seed
        coords = {"T0": [0.6, 0.8, 1.0], "tau": [0.0, math.inf], "seed": [1, 2, 3]}
        return xr.Dataset({"run_exists": (("T0", "tau", "seed"), exists)}, coords=coords)

    one = np.zeros((3, 2, 3), dtype=bool)
    one[:, :, 0] = True
    assert seeds_text(study(one)) == "1"
    more = one.copy()
    more[1, :, :] = True  # every seed at T0 = 0.8
    assert seeds_text(study(more)) == "1 (3 at T0 = 0.8)"
    assert seeds_text(study(np.ones((3, 2, 3), dtype=bool))) == "3"
    assert seeds_text(study(one).isel(seed=0, drop=True).drop_vars("run_exists")) == "1"
