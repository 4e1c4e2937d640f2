"""The study workflow: reduction, figures, tables and the Snakemake workflow.

- the reduction, figures, tables and study commands on synthetic run files;
- dry-run job counts of the default and paper studies (and with two seeds), and of the
  target ``accuracy`` (work-precision sweeps and stability map, not part of ``all``);
- ``snakemake --lint`` and the generated run configurations;
- the tiny study (config/test.yaml) end to end through Snakemake with ``--cores 2``, its
  study.nc, figures, tables and report checked for content, and a tau added to the
  finished study scheduling only the new runs and what depends on them.
"""

from __future__ import annotations

import json
import math
import os
import re
import shutil
import subprocess
import sys
from pathlib import Path

import netCDF4
import numpy as np
import pandas as pd
import pytest
import xarray as xr
import yaml

import spinodal
from spinodal import identity
from spinodal.cli import main as cli_main
from spinodal.config import load_config
from spinodal.figures import FIGURES, make_figure, save_figure
from spinodal.io import write_run_file
from spinodal.study import open_study, reduce_runs
from spinodal.tables import table_i, table_ii, write_table

REPO = Path(__file__).resolve().parents[2]
SNAKEFILE = REPO / "workflow" / "Snakefile"
CONFIGS = REPO / "config"
FIGURE_RULES = [f"figure_fig{i}" for i in range(1, 10)]
TABLE_RULES = ["table_table1", "table_table2"]
ACCURACY_RULES = ["work_precision", "stability_map", "accuracy"]


# --------------------------------------------------------------------------------------
# Synthetic run files


def synthetic_run(
    path: Path,
    T0: float,
    kind: str,
    tau: float = 1.0,
    *,
    seed: int = 1,
    t_max: float = 3.0,
    interval: float = 0.05,
    n: int = 200,
    snapshots: tuple[float, ...] = (),
) -> Path:
    """A run file with plausible curves: demixing at t_sep, slow runs with a dip in rho_l."""
    rng = np.random.default_rng(seed + int(100 * T0) + len(kind))
    t = np.round(np.arange(0.0, t_max + 0.5 * interval, interval), 12)
    slow = kind == "none" or (kind == "timescale" and tau >= 1.0)
    t_sep = 0.15 + (T0 - 0.6)
    dtt = np.clip(t - t_sep, 0.0, None)
    liquid = t > t_sep
    if slow:
        xi_l = 0.02 * (dtt + 0.02) ** 0.46
        bump = 0.12 * np.exp(-(((t - t_sep - 1.0) / 0.4) ** 2))
        rho_l = 0.7 + 0.5 * (1 - np.exp(-dtt / 0.15)) - bump
    else:
        xi_l = 0.005 * np.exp(np.minimum(2.2 * dtt, 3.0))
        rho_l = 0.7 + 0.6 * (1 - np.exp(-dtt / 0.2))
    mu_l = np.where(liquid, 0.5 * (1 - np.exp(-dtt / 0.3)), 0.0)
    n_l = np.rint(mu_l * n).astype(np.int64)
    rho_v = np.where(liquid, 0.5 - 0.4 * (1 - np.exp(-dtt / 0.3)), 0.5)
    edges = np.linspace(0.0, 2.0, 51)
    hist = np.zeros((t.size, 50), dtype=np.int64)
    for i in range(t.size):
        dens = np.concatenate(
            [rng.normal(rho_v[i], 0.05, n - n_l[i]), rng.normal(rho_l[i], 0.05, n_l[i])]
        )
        hist[i] = np.histogram(np.clip(dens, 0.0, 1.999), bins=edges)[0]
    T_v = T0 - 0.05 * (1 - np.exp(-dtt))
    diagnostics = {
        "xi_l": np.where(liquid, xi_l * (1 + 0.002 * rng.standard_normal(t.size)), np.nan),
        "xi_v": np.where(liquid, 0.3 * np.exp(-dtt) + 0.05, np.nan),
        "mu_l": mu_l,
        "rho_l": np.where(liquid, rho_l, np.nan),
        "rho_v": rho_v,
        "T_l": np.where(liquid, T0 + 0.1 * (1 - np.exp(-dtt)), np.nan),
        "T_v": T_v,
        "T_mean": T_v + 0.05,
        "N_l": n_l,
        "N_v": n - n_l,
        "E_tot": -0.3 + 0.01 * dtt,
        "momentum": np.zeros((t.size, 3)),
    }
    snap_t = np.asarray(snapshots, dtype=float)
    snaps: dict[str, np.ndarray] = {}
    if snap_t.size:
        rho = np.clip(rng.normal(0.5, 0.3, (snap_t.size, n)), 0.05, 1.8)
        pos = rng.random((snap_t.size, n, 3))
        h = (3 * 50 * (0.5 / n) / (4 * math.pi * rho)) ** (1 / 3)
        snaps = {"pos": pos, "vel": 0 * pos, "rho": rho, "u": 0 * rho, "T": 0 * rho + T0, "h": h}
    config = {
        "thermostat": {"kind": kind, "T0": T0, "tau": tau if kind == "timescale" else 1.0},
        "output": {"interval": interval, "snapshots": list(snapshots)},
    }
    attrs = {
        "config_yaml": yaml.safe_dump(config),
        "thermostat_kind": kind,
        "T0": T0,
        "tau": {"timescale": tau, "scaling": 0.0, "none": math.inf}[kind],
        "seed": seed,
        "n_particles": n,
        "n_ngb": 50,
        "dt_max": 1e-3,
        "git_commit": "abc123",
        "wall_time_s": 1.5,
    }
    write_run_file(
        path,
        times=t,
        diagnostics=diagnostics,
        histogram_edges=edges,
        histograms=hist,
        snapshot_times=snap_t,
        snapshots=snaps,
        attrs=attrs,
    )
    return path


GRID = [("scaling", 0.0), ("timescale", 1e-4), ("timescale", 10.0), ("none", math.inf)]


def _synthetic_study(tmp_path: Path, seeds: tuple[int, ...] = (1,)) -> list[Path]:
    paths = []
    for seed in seeds:
        for T0 in (0.6, 0.8):
            for kind, tau in GRID:
                snaps = (0.2, 1.0) if T0 == 0.8 and seed == seeds[0] else ()
                name = f"run_{seed}_{T0}_{kind}_{tau}.nc"
                paths.append(
                    synthetic_run(tmp_path / name, T0, kind, tau, seed=seed, snapshots=snaps)
                )
    return paths


def _is_png(path: Path) -> bool:
    return path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def _is_pdf(path: Path) -> bool:
    data = path.read_bytes()
    return data[:5] == b"%PDF-" and b"%%EOF" in data[-1024:]


# --------------------------------------------------------------------------------------
# Reduction


def test_reduce_synthetic_grid(tmp_path: Path) -> None:
    paths = _synthetic_study(tmp_path)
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
        synthetic_run(tmp_path / "b.nc", 0.8, "scaling", t_max=2.0),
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
    paths = _synthetic_study(tmp_path)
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
    paths = _synthetic_study(tmp_path)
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
    paths = _synthetic_study(tmp_path)
    full = reduce_runs(paths, tmp_path / "study.nc")
    only_pt = reduce_runs([paths[3]], tmp_path / "pt.nc")  # T0 = 0.6, PT
    runs_08 = [p for p in paths if "_0.8_" in p.name]
    for name in FIGURES:
        for label, ds in (("full", full), ("pt", only_pt)):
            fig = make_figure(name, ds, runs=runs_08 if label == "full" else [], T0=0.8)
            pdf, png = save_figure(fig, tmp_path / f"{name}_{label}.pdf")
            assert _is_pdf(pdf) and _is_png(png) and png.stat().st_size > 5000
            assert "N = 200" in fig.get_suptitle()


def test_study_commands(tmp_path: Path) -> None:
    paths = _synthetic_study(tmp_path, seeds=(1, 2))
    study = tmp_path / "study.nc"
    assert cli_main(["reduce", *map(str, paths), "--out", str(study)]) == 0
    assert open_study(study).sizes["seed"] == 2
    out = tmp_path / "fig" / "fig1.pdf"
    runs = [str(p) for p in paths if "_0.8_" in p.name]
    assert (
        cli_main(["figure", "fig1", "--study", str(study), "--runs", *runs, "--out", str(out)]) == 0
    )
    assert _is_pdf(out) and _is_png(out.with_suffix(".png"))
    assert (
        cli_main(["table", "table1", "--study", str(study), "--out", str(tmp_path / "t.csv")]) == 0
    )
    table = pd.read_csv(tmp_path / "t.csv")
    assert len(table) == 16 and set(table.seed) == {1, 2}
    assert cli_main(["reduce", str(tmp_path / "missing.nc"), "--out", str(study)]) == 2
    with pytest.raises(SystemExit):
        cli_main(["figure", "fig10", "--study", str(study), "--out", str(out)])


# --------------------------------------------------------------------------------------
# Snakemake


def _env() -> dict[str, str]:
    """Jobs use this interpreter and this copy of the package."""
    env = dict(os.environ)
    package_root = str(Path(spinodal.__file__).resolve().parent.parent)
    env["PYTHONPATH"] = os.pathsep.join([package_root, env.get("PYTHONPATH", "")]).rstrip(
        os.pathsep
    )
    env["PATH"] = os.pathsep.join([str(Path(sys.executable).parent), env.get("PATH", "")])
    return env


def _snakemake(
    workdir: Path, configfile: Path, *args: str, timeout: float = 600, snakefile: Path = SNAKEFILE
):
    cmd = [
        sys.executable,
        "-m",
        "snakemake",
        "--snakefile",
        str(snakefile),
        "--directory",
        str(workdir),
        "--configfile",
        str(configfile),
        *args,
    ]
    return subprocess.run(  # noqa: S603 (fixed arguments)
        cmd, cwd=workdir, env=_env(), capture_output=True, text=True, timeout=timeout
    )


def _job_counts(workdir: Path, configfile: Path, *targets: str) -> dict[str, int]:
    """Job counts per rule of a dry run (the 'Job stats' table) of the targets."""
    proc = _snakemake(workdir, configfile, "--dry-run", *targets, "--quiet", "rules")
    assert proc.returncode == 0, proc.stdout + proc.stderr
    text = proc.stdout + proc.stderr
    if "Nothing to be done" in text:
        return {}
    block = text.split("Job stats:")[1]
    counts = {}
    for line in block.splitlines()[3:]:
        match = re.fullmatch(r"(\S+)\s+(\d+)", line.strip())
        if not match:
            break
        counts[match.group(1)] = int(match.group(2))
    return counts


def _expected(runs: int, glasses: int) -> dict[str, int]:
    counts = {"glass": glasses, "run_config": runs, "run": runs, "reduce": 1, "all": 1}
    counts.update({rule: 1 for rule in FIGURE_RULES + TABLE_RULES})
    counts = {rule: n for rule, n in counts.items() if n}
    counts["total"] = sum(counts.values())
    return counts


@pytest.mark.parametrize("name", ["config.yaml", "paper.yaml"])
def test_dry_run_job_counts(tmp_path: Path, name: str) -> None:
    """1 glass per resolution and seed, 40 runs per seed, reduce, 9 figures, 2 tables."""
    assert _job_counts(tmp_path, CONFIGS / name) == _expected(runs=40, glasses=1)


def test_dry_run_two_seeds(tmp_path: Path) -> None:
    config = yaml.safe_load((CONFIGS / "config.yaml").read_text())
    config["seeds"] = [1, 2]
    path = tmp_path / "two_seeds.yaml"
    path.write_text(yaml.safe_dump(config))
    assert _job_counts(tmp_path, path) == _expected(runs=80, glasses=2)


def test_dry_run_accuracy(tmp_path: Path) -> None:
    """`snakemake accuracy`: both sweeps at the configured budget, then docs/accuracy/;
    not part of `all`."""
    counts = {"work_precision": 1, "stability_map": 1, "accuracy": 1, "total": 3}
    assert _job_counts(tmp_path, CONFIGS / "test.yaml", "accuracy") == counts
    in_all = _job_counts(tmp_path, CONFIGS / "test.yaml", "all")
    assert in_all["all"] == 1 and not set(ACCURACY_RULES) & set(in_all)
    config = yaml.safe_load((CONFIGS / "test.yaml").read_text())
    config["accuracy"] = {"budget": "full", "jobs": 1}
    path = tmp_path / "full.yaml"
    path.write_text(yaml.safe_dump(config))
    proc = _snakemake(tmp_path, path, "--dry-run", "accuracy")
    assert proc.returncode == 0, proc.stdout + proc.stderr
    out = proc.stdout
    assert (
        "python -m spinodal.validation.work_precision"
        " --problems sod,sound,conduction,thermostat,study --budget full --jobs 1"
        " --cost wall_s --out-dir results/accuracy/budget~full" in out
    )
    assert "python -m spinodal.validation.stability --budget full --jobs 1" in out
    for name in ("sod", "sound", "conduction", "thermostat", "study"):
        assert f"docs/accuracy/work_precision_{name}.png" in out
    assert "docs/accuracy/stability_map.png" in out and "docs/accuracy/index.md" in out
    config["accuracy"] = {"budget": "huge"}
    path.write_text(yaml.safe_dump(config))
    proc = _snakemake(tmp_path, path, "--dry-run", "accuracy")
    assert proc.returncode != 0 and "budget" in proc.stdout + proc.stderr


def test_slurm_profile(tmp_path: Path) -> None:
    """The SLURM profile gives the simulations their threads (16) and resources."""
    proc = _snakemake(
        tmp_path,
        CONFIGS / "paper.yaml",
        "--workflow-profile",
        str(REPO / "workflow" / "profiles" / "slurm"),
        "--dry-run",
    )
    assert proc.returncode == 0, proc.stdout + proc.stderr
    threads = re.findall(r"spinodal\.cli (glass|run) .*?--threads (\d+)", proc.stdout)
    assert len(threads) == 41 and {n for _, n in threads} == {"16"}
    assert proc.stdout.count("runtime=2880") == 40


def test_slurm_profile_submits_mpi_jobs() -> None:
    """The sbatch line of one paper run (scripts/show_sbatch.sh: an sbatch that refuses
    shows what the executor plugin submits): 4 tasks of 16 threads, srun inside."""
    proc = subprocess.run(
        [str(REPO / "scripts" / "show_sbatch.sh")], capture_output=True, text=True, timeout=300
    )
    assert proc.returncode == 0, proc.stdout + proc.stderr
    sbatch, shell = proc.stdout.strip().splitlines()
    assert sbatch.startswith("sbatch ") and "--ntasks=4 --cpus-per-task=16" in sbatch
    assert "-t 2880" in sbatch and "--mem 8000" in sbatch
    assert shell.startswith("Shell command: srun --mpi=pmix -n 4 python -m spinodal.cli run")
    assert "--threads 16" in shell


def test_config_is_validated(tmp_path: Path) -> None:
    config = yaml.safe_load((CONFIGS / "test.yaml").read_text())
    config["resolution"]["n_ngb"] = "many"
    path = tmp_path / "bad.yaml"
    path.write_text(yaml.safe_dump(config))
    proc = _snakemake(tmp_path, path, "--dry-run")
    assert proc.returncode != 0 and "n_ngb" in proc.stdout + proc.stderr


def test_lint(tmp_path: Path) -> None:
    proc = _snakemake(tmp_path, CONFIGS / "config.yaml", "--lint")
    assert proc.returncode == 0, proc.stdout + proc.stderr
    assert "in a good condition" in proc.stdout + proc.stderr


def test_generated_run_configs(tmp_path: Path) -> None:
    """The run configurations the workflow writes are valid and carry every setting."""
    config = yaml.safe_load((CONFIGS / "test.yaml").read_text())
    config["run"] = {"time": {"courant": 0.25}}
    config["overrides"] = [
        {"match": {"T0": 0.7, "thermostat": "none"}, "run": {"time": {"t_max": 1.0}}}
    ]
    path = tmp_path / "study.yaml"
    path.write_text(yaml.safe_dump(config))
    base = "results/runs/N~500/ngb~40/dt~0.005/seed~1"
    targets = [
        f"{base}/T0~0.7/thermostat~none/tau~inf/config.yaml",
        f"{base}/T0~0.7/thermostat~scaling/tau~0/config.yaml",
        f"{base}/T0~0.6/thermostat~timescale/tau~0.0001/config.yaml",
    ]
    proc = _snakemake(tmp_path, path, "--cores", "1", *targets)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    pt, st, ts = (load_config(tmp_path / t) for t in targets)
    assert pt.thermostat.kind == "none" and pt.time.t_max == 1.0 and pt.time.courant == 0.25
    assert pt.output.snapshots == [0.5, 1.0]  # snapshots at T0 = 0.7, within t_max
    assert st.thermostat.kind == "scaling" and st.time.t_max == 1.5
    assert ts.thermostat.tau == 1e-4 and ts.quench.T0 == 0.6 and ts.output.snapshots == []
    for cfg in (pt, st, ts):
        assert cfg.sph.n_ngb == 40 and cfg.time.dt_max == 5e-3 and cfg.conduction.kappa0 == 0.05


def _run_command_available() -> bool:
    proc = subprocess.run(  # noqa: S603
        [sys.executable, "-m", "spinodal.cli", "run", "--help"],
        env=_env(),
        capture_output=True,
        timeout=60,
        check=False,
    )
    return proc.returncode == 0


@pytest.fixture(scope="module")
def tiny_study(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """The tiny study run end to end: snakemake --cores 2 on config/test.yaml."""
    assert _run_command_available(), "spinodal run must be installed for the workflow test"
    workdir = tmp_path_factory.mktemp("tiny_study")
    proc = _snakemake(workdir, CONFIGS / "test.yaml", "--cores", "2", timeout=900)
    assert proc.returncode == 0, proc.stdout[-5000:] + proc.stderr[-5000:]
    return workdir


def test_tiny_study_dataset(tiny_study: Path) -> None:
    ds = open_study(tiny_study / "results" / "study.nc")
    config = yaml.safe_load((CONFIGS / "test.yaml").read_text())
    np.testing.assert_array_equal(ds.T0.values, config["grid"]["T0"])
    np.testing.assert_array_equal(ds.tau.values, [0.0, *config["grid"]["tau"], np.inf])
    assert ds.thermostat.values.tolist() == ["ST", "timescale", "timescale", "PT"]
    t_max, interval = config["resolution"]["t_max"], config["output"]["interval"]
    np.testing.assert_allclose(ds.t.values, np.arange(0.0, t_max + 1e-9, interval), atol=1e-9)
    assert bool(ds.run_exists.all())
    assert ds.attrs["n_particles"] == 500 and ds.attrs["n_ngb"] == 40
    assert ds.attrs["dt_max"] == 5e-3
    n = ds.attrs["n_particles"]
    for name in ("mu_l", "T_mean", "E_tot", "E_kin"):
        assert np.isfinite(ds[name]).all(), name
    assert ((ds.mu_l >= 0) & (ds.mu_l <= 1)).all()
    np.testing.assert_array_equal(ds.density_histogram.sum("rho_bin").values, n)
    np.testing.assert_array_equal((ds.N_l + ds.N_v).values, n)
    # ST holds the mean temperature at T0 (eq. 16)
    st_mean, T0s = xr.broadcast(ds.T_mean.sel(tau=0.0), ds.T0)
    np.testing.assert_allclose(st_mean.values, T0s.values, rtol=1e-9)
    # where both phases exist, the lengths are finite and positive, the phases on the
    # right side of rho_c
    both = (ds.N_l > 0) & (ds.N_v > 0)
    assert both.any()
    assert (ds.xi_l.where(both) > 0).sum() == both.sum()
    assert (ds.xi_v.where(both) > 0).sum() == both.sum()
    assert (ds.rho_l.where(ds.N_l > 0) > 2 / 3).sum() == (ds.N_l > 0).sum()
    assert (ds.rho_v.where(ds.N_v > 0) <= 2 / 3).sum() == (ds.N_v > 0).sum()
    assert (ds.mu_l.sel(tau=0.0).isel(t=-1) > 0).all()  # both T0 demix by t_max under ST
    for T0 in ds.T0.values:
        for tau in ds.tau.values:
            attrs = json.loads(ds.run_attrs.sel(T0=T0, tau=tau).item())
            assert attrs["T0"] == T0
            assert attrs["tau"] == (str(tau) if math.isinf(tau) else tau)
            assert attrs["git_commit"] and attrs["config_yaml"]


def test_tiny_study_figures_and_tables(tiny_study: Path) -> None:
    results = tiny_study / "results"
    for i in range(1, 10):
        pdf, png = results / "figures" / f"fig{i}.pdf", results / "figures" / f"fig{i}.png"
        assert _is_pdf(pdf) and pdf.stat().st_size > 5000, pdf
        assert _is_png(png) and png.stat().st_size > 20000, png
    t1 = pd.read_csv(results / "tables" / "table1.csv")
    assert len(t1) == 8
    assert set(zip(t1.T0, t1.tau, strict=True)) == {
        (T0, tau) for T0 in (0.6, 0.7) for tau in (0.0, 1e-4, 10.0, np.inf)
    }
    st = t1[t1.thermostat == "ST"]
    assert st.best_form.isin(["exp", "power", "log"]).all()
    assert np.isfinite(st[[f"beta_{f}" for f in ("exp", "power", "log")]]).all().all()
    assert (t1[t1.tau == 1e-4].paper_beta.notna()).all()  # the paper's rows beside ours
    t2 = pd.read_csv(results / "tables" / "table2.csv")
    assert {"t1", "t2", "delta_t", "paper_t1", "intermediate_stage"} <= set(t2.columns)
    assert (t2[t2.intermediate_stage].delta_t > 0).all()
    for name in ("table1", "table2"):
        text = (results / "tables" / f"{name}.md").read_text()
        assert "Resolution: N = 500, N_ngb = 40" in text
        assert (results / "tables" / f"{name}.html").stat().st_size > 500
    logs = results / "logs"
    assert len(list((logs / "runs").rglob("run.log"))) == 8
    assert (logs / "glass").rglob("*.log") and (logs / "reduce.log").is_file()


def test_tiny_study_report(tiny_study: Path) -> None:
    report = tiny_study / "report.html"
    proc = _snakemake(tiny_study, CONFIGS / "test.yaml", "--report", str(report))
    assert proc.returncode == 0, proc.stdout + proc.stderr
    html = report.read_text(errors="replace")
    for i in range(1, 10):
        assert f"fig{i}.png" in html and f"Fig. {i}." in html
    assert "table1.html" in html and "Table I." in html and "Table II." in html
    assert "N = 500" in html  # captions state the resolution


def test_tiny_study_add_tau(tiny_study: Path, tmp_path: Path) -> None:
    """A tau added to the finished study schedules only its runs and their dependents."""
    assert _job_counts(tiny_study, CONFIGS / "test.yaml") == {}  # nothing left to do
    config = yaml.safe_load((CONFIGS / "test.yaml").read_text())
    config["grid"]["tau"] = [*config["grid"]["tau"], 1.0]
    path = tmp_path / "more.yaml"
    path.write_text(yaml.safe_dump(config))
    assert _job_counts(tiny_study, path) == _expected(runs=2, glasses=0)  # 2 T0 x 1 tau


# --------------------------------------------------------------------------------------
# The engine's identity in the workflow

ONE_RUN = "results/runs/N~500/ngb~40/dt~0.005/seed~1/T0~0.6/thermostat~scaling/tau~0/run.nc"


def test_other_engine_reruns_the_simulation(tmp_path: Path) -> None:
    """A run recorded with another engine id (Snakemake's params) is scheduled again."""
    engine = identity.engine_identity()["id"]
    proc = _snakemake(tmp_path, CONFIGS / "test.yaml", "--cores", "2", ONE_RUN)
    assert proc.returncode == 0, proc.stdout[-3000:] + proc.stderr[-3000:]
    assert xr.load_dataset(tmp_path / ONE_RUN).attrs["engine_id"] == engine
    assert _job_counts(tmp_path, CONFIGS / "test.yaml", ONE_RUN) == {}
    edited = []
    for path in (tmp_path / ".snakemake" / "metadata").rglob("*"):
        record = json.loads(path.read_text()) if path.is_file() else {}
        if record.get("rule") in ("run", "glass"):
            assert any(engine in p for p in record["params"]), record["params"]
            if record["rule"] == "run":
                record["params"] = [p.replace(engine, "0" * 16) for p in record["params"]]
                path.write_text(json.dumps(record))
                edited.append(path)
    assert len(edited) == 1
    assert _job_counts(tmp_path, CONFIGS / "test.yaml", ONE_RUN) == {"run": 1, "total": 1}


def test_stale_engine_is_refused(tmp_path: Path) -> None:
    """A workflow whose checkout's engine sources differ from the installed engine stops."""
    checkout = tmp_path / "checkout"
    shutil.copytree(REPO / "workflow", checkout / "workflow")
    for rel in identity.source_files(REPO):
        (checkout / rel).parent.mkdir(parents=True, exist_ok=True)
        shutil.copyfile(REPO / rel, checkout / rel)
    source = checkout / "engine" / "src" / "forces.cpp"
    source.write_text(source.read_text() + "\n// edited after the build\n")
    workdir = tmp_path / "work"
    workdir.mkdir()
    snakefile = checkout / "workflow" / "Snakefile"
    proc = _snakemake(workdir, CONFIGS / "test.yaml", "--dry-run", snakefile=snakefile)
    text = proc.stdout + proc.stderr
    assert proc.returncode != 0, text
    assert "built from other sources" in text and "scripts/bootstrap.sh" in text


# --------------------------------------------------------------------------------------
# The paper check and the controlled study (rules/paper_check.smk)


def _paper_check_runs(block: dict) -> int:
    return len(block["seeds"]) * sum(len(s["couplings"]) for s in block["scenes"])


def test_dry_run_paper_check(tmp_path: Path) -> None:
    """`paper_check`: one glass at N = 1e5, N_ngb = 250, the runs of config/paper_check.yaml,
    their table and Figs. 3, 6, 7; `model_study`: every variant; neither is in `all`."""
    pc = yaml.safe_load((CONFIGS / "paper_check.yaml").read_text())
    assert (pc["n_particles"], pc["n_ngb"]) == (100000, 250)
    runs = _paper_check_runs(pc["check"])
    assert runs == 7  # T0 = 0.8: ST, 1e-4, 1, 10, PT; T0 = 0.6: ST, PT
    counts = _job_counts(tmp_path, CONFIGS / "config.yaml", "paper_check")
    assert counts == {
        "glass": 1, "paper_check_run_config": runs, "paper_check_run": runs,
        "paper_check_reduce": 1, "paper_check_figure": 3, "paper_check_table": 1,
        "paper_check": 1, "total": 2 * runs + 7,
    }  # fmt: skip
    variants = len(pc["variants"])
    study = pc["model_study"]
    # Every variant with its own seeds (the seed spread on some), every scene's couplings.
    runs = sum(
        len(study.get("seeds_by_variant", {}).get(v, study["seeds"]))
        * sum(len(s["couplings"]) for s in study["scenes"])
        for v in pc["variants"]
    )
    assert runs > variants * _paper_check_runs(study)  # the spread's extra seeds
    counts = _job_counts(tmp_path, CONFIGS / "config.yaml", "model_study")
    assert counts["paper_check_run"] == runs and counts["paper_check_reduce"] == variants
    # The check and the study share the runs they have in common (the same variant, seed,
    # scene and t_max): both targets together make fewer runs than the two apart.
    both = _job_counts(tmp_path, CONFIGS / "config.yaml", "paper_check", "model_study")
    shared = sum(
        1
        for s in pc["check"]["scenes"]
        for c in s["couplings"]
        for m in study["scenes"]
        if pc["check"]["variant"] in pc["variants"]
        and m["T0"] == s["T0"] and m["t_max"] == s["t_max"] and c in m["couplings"]
    ) * len(set(pc["check"]["seeds"]) & set(
        study.get("seeds_by_variant", {}).get(pc["check"]["variant"], study["seeds"])
    ))  # fmt: skip
    assert both["paper_check_run"] == runs + _paper_check_runs(pc["check"]) - shared
    seeds = {
        seed
        for v in pc["variants"]
        for seed in study.get("seeds_by_variant", {}).get(v, study["seeds"])
    }
    assert counts["model_study"] == 1 and counts["glass"] == len(seeds)  # one glass per seed
    in_all = _job_counts(tmp_path, CONFIGS / "config.yaml", "all")
    assert not {"paper_check", "model_study", "paper_check_run"} & set(in_all)
    # The generated run configurations: the paper's resolution, the scene's t_max and
    # the variant's settings on top of the common ones.
    base = f"results/paper_check/runs/variant~{pc['check']['variant']}/seed~1"
    target = f"{base}/T0~0.8/thermostat~none/tau~inf/t_max~4/config.yaml"
    proc = _snakemake(tmp_path, CONFIGS / "config.yaml", "--cores", "1", target)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    cfg = load_config(tmp_path / target)
    assert cfg.sph.n_ngb == 250 and cfg.time.t_max == 4.0 and cfg.thermostat.kind == "none"
    assert cfg.conduction.kappa0 == 0.05 and cfg.quench is not None and cfg.quench.T0 == 0.8
    variant = pc["variants"][pc["check"]["variant"]]
    for section, values in variant.items():
        for key, value in values.items():
            assert getattr(getattr(cfg, section), key) == value


def test_tiny_paper_check_end_to_end(tmp_path: Path) -> None:
    """The paper-check pipeline on a tiny config: runs, reduction, table beside the
    paper's numbers, figures, and the model-study table of two variants."""
    tiny = {
        "n_particles": 500,
        "n_ngb": 40,
        "kappa0": 0.05,
        "run": {"time": {"dt_max": 5e-3}, "output": {"interval": 0.05}, "threads": 1},
        "check": {
            "variant": "default",
            "seeds": [1],
            "scenes": [{"T0": 0.6, "couplings": ["ST", "PT"], "t_max": 1.5}],
        },
        "model_study": {"seeds": [1], "scenes": [{"T0": 0.6, "couplings": ["ST"], "t_max": 1.0}]},
        "variants": {
            "default": {},
            # (Gadget-2's sound speed stops this coarse quench with T < 0: docs/accuracy.)
            "adiabatic": {"sph": {"viscosity_sound_speed": "adiabatic"}},
        },
    }
    path = tmp_path / "tiny_paper_check.yaml"
    path.write_text(yaml.safe_dump(tiny))
    proc = _snakemake(
        tmp_path, CONFIGS / "test.yaml", "--cores", "2", "paper_check", "model_study",
        "--config", f"paper_check={path}", timeout=900,
    )  # fmt: skip
    assert proc.returncode == 0, proc.stdout[-5000:] + proc.stderr[-5000:]
    table = pd.read_csv(tmp_path / "docs/paper_check/paper_check.csv")
    assert len(table) == 2 and set(table["coupling"]) == {"ST", "PT"}
    # Both quenches at T0 = 0.6 demix before t = 1.5 at this resolution.
    assert table["first_liquid"].notna().all() and (table["first_liquid"] < 1.5).all()
    assert (table["t_mu_l_0.1"] >= table["first_liquid"]).all()
    # The paper's numbers beside ours: Table I's row for tau = 1e-4 (ST), Table II's PT.
    st = table[table["coupling"] == "ST"].iloc[0]
    pt = table[table["coupling"] == "PT"].iloc[0]
    assert st["paper_beta"] == 6.88 and st["fit_interval"] == "0.15-0.3"
    assert (pt["paper_t1"], pt["paper_t2"]) == (0.5, 2.35)
    md = (tmp_path / "docs/paper_check/paper_check.md").read_text()
    assert "N = 500, N_ngb = 40" in md and "| 0.6 | ST |" in md
    for fig in ("fig3", "fig6", "fig7"):
        assert (tmp_path / f"docs/paper_check/{fig}.png").stat().st_size > 1000
    study = (tmp_path / "docs/paper_check/model_study.md").read_text()
    assert "| adiabatic | sph.viscosity_sound_speed = adiabatic" in study
    assert "| default | the engine's defaults |" in study and "**paper**" in study
    assert study.startswith("Per variant") and "| adiabatic | sph.viscosity_sound_speed" in study
