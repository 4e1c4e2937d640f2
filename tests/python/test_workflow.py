"""The Snakemake workflow (the reduction, tables and figures themselves: test_study.py).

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
import re
import shutil
import subprocess
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
import xarray as xr
import yaml
from study_helpers import is_pdf, is_png
from workflow_helpers import CONFIGS, REPO, job_counts, snakemake

from spinodal.analysis.study import open_study
from spinodal.config.model import load_config
from spinodal.engine import identity

FIGURE_RULES = [f"figure_fig{i}" for i in range(1, 10)]
TABLE_RULES = ["table_table1", "table_table2", "table_fidelity"]
ACCURACY_RULES = ["work_precision", "stability_map", "accuracy"]


# --------------------------------------------------------------------------------------
# Snakemake


def _expected(runs: int, glasses: int) -> dict[str, int]:
    counts = {"glass": glasses, "run_config": runs, "run": runs, "reduce": 1, "all": 1}
    counts.update({rule: 1 for rule in FIGURE_RULES + TABLE_RULES})
    counts = {rule: n for rule, n in counts.items() if n}
    counts["total"] = sum(counts.values())
    return counts


@pytest.mark.parametrize(
    ("name", "runs", "glasses"), [("config.yaml", 56, 3), ("paper.yaml", 40, 1)]
)
def test_dry_runjob_counts(tmp_path: Path, name: str, runs: int, glasses: int) -> None:
    """1 glass per resolution and seed, 40 runs per seed (the default study: 8 more for
    each of seeds 2 and 3 at T0 = 0.8), reduce, 9 figures, 3 tables."""
    assert job_counts(tmp_path, CONFIGS / name) == _expected(runs=runs, glasses=glasses)


def test_dry_run_two_seeds(tmp_path: Path) -> None:
    config = yaml.safe_load((CONFIGS / "config.yaml").read_text())
    config["seeds"] = [1, 2]
    config.pop("seeds_by_T0")
    path = tmp_path / "two_seeds.yaml"
    path.write_text(yaml.safe_dump(config))
    assert job_counts(tmp_path, path) == _expected(runs=80, glasses=2)


def test_dry_run_accuracy(tmp_path: Path) -> None:
    """`snakemake accuracy`: both sweeps at the configured budget, then their page in
    results/docs/accuracy/; not part of `all`."""
    counts = {"work_precision": 1, "stability_map": 1, "accuracy": 1, "total": 3}
    assert job_counts(tmp_path, CONFIGS / "test.yaml", "accuracy") == counts
    in_all = job_counts(tmp_path, CONFIGS / "test.yaml", "all")
    assert in_all["all"] == 1 and not set(ACCURACY_RULES) & set(in_all)
    config = yaml.safe_load((CONFIGS / "test.yaml").read_text())
    config["accuracy"] = {"budget": "full", "jobs": 1}
    path = tmp_path / "full.yaml"
    path.write_text(yaml.safe_dump(config))
    proc = snakemake(tmp_path, path, "--dry-run", "accuracy")
    assert proc.returncode == 0, proc.stdout + proc.stderr
    out = proc.stdout
    assert (
        "python -m spinodal.validation.work_precision"
        " --problems sod,sound,conduction,thermostat,study --budget full --jobs 1"
        " --cost wall_s --out-dir results/accuracy/budget~full" in out
    )
    assert "python -m spinodal.validation.stability --budget full --jobs 1" in out
    for name in ("sod", "sound", "conduction", "thermostat", "study"):
        assert f"results/docs/accuracy/work_precision_{name}.png" in out
    assert "results/docs/accuracy/stability_map.png" in out
    assert "results/docs/accuracy/index.md" in out
    config["accuracy"] = {"budget": "huge"}
    path.write_text(yaml.safe_dump(config))
    proc = snakemake(tmp_path, path, "--dry-run", "accuracy")
    assert proc.returncode != 0 and "budget" in proc.stdout + proc.stderr


def _planned_outputs(text: str) -> dict[str, list[str]]:
    """Rule -> the outputs of its jobs, from a dry run's job listing."""
    outputs: dict[str, list[str]] = {}
    for block in re.split(r"\n(?=(?:local)?rule \w+:)", text):
        head = re.match(r"(?:local)?rule (\w+):", block)
        listed = re.search(r"^\s+output: (.+)$", block, re.M)
        if head and listed:
            outputs.setdefault(head[1], []).extend(listed[1].split(", "))
    return outputs


def test_only_publishing_writes_into_docs(tmp_path: Path) -> None:
    """Every rule writes under results/; the generated pages (study, accuracy, paper
    check, model study, the check over the grid, resolution sweep) go to docs/ only by
    the publishing targets (rules/docs.smk)."""
    targets = ("all", "accuracy", "paper_check", "model_study", "paper_check_grid")
    targets += ("study_page", "resolution_page")
    proc = snakemake(tmp_path, CONFIGS / "test.yaml", "--dry-run", *targets)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    outputs = _planned_outputs(proc.stdout)
    expected = {"run", "figure_fig1", "accuracy", "paper_check", "model_study", "resolution_sweep"}
    assert expected <= set(outputs)
    stray = [f for files in outputs.values() for f in files if not f.startswith("results/")]
    assert stray == []
    proc = snakemake(tmp_path, CONFIGS / "test.yaml", "--dry-run", "publish_docs")
    assert proc.returncode == 0, proc.stdout + proc.stderr
    published = _planned_outputs(proc.stdout)
    into_docs = {r: [f for f in fs if f.startswith("docs/")] for r, fs in published.items()}
    assert set(r for r, fs in into_docs.items() if fs) == {"publish_page"}
    docs = set(into_docs["publish_page"])
    assert {"docs/study/fig1.png", "docs/study/table2.md", "docs/accuracy/index.md"} <= docs
    assert {"docs/paper_check/paper_check.md", "docs/paper_check/model_study.md"} <= docs
    assert "docs/paper_check/box_comparison.md" in docs
    assert "docs/resolution/frontier.png" in docs
    assert all(f.startswith("results/") for r, fs in published.items() if r != "publish_page"
               for f in fs)  # fmt: skip


def test_slurm_profile(tmp_path: Path) -> None:
    """The SLURM profile gives the simulations their threads (16) and resources."""
    proc = snakemake(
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
    proc = snakemake(tmp_path, path, "--dry-run")
    assert proc.returncode != 0 and "n_ngb" in proc.stdout + proc.stderr


def test_lint(tmp_path: Path) -> None:
    proc = snakemake(tmp_path, CONFIGS / "config.yaml", "--lint")
    assert proc.returncode == 0, proc.stdout + proc.stderr
    assert "in a good condition" in proc.stdout + proc.stderr


def test_generated_run_configs(tmp_path: Path) -> None:
    """The run configurations the workflow writes are valid and carry every setting."""
    config = yaml.safe_load((CONFIGS / "test.yaml").read_text())
    config["run"] = {"time": {"courant": 0.25}}
    config["overrides"] = [
        {"match": {"T0": 0.8, "thermostat": "none"}, "run": {"time": {"t_max": 1.75}}}
    ]
    path = tmp_path / "study.yaml"
    path.write_text(yaml.safe_dump(config))
    base = "results/runs/L~1/N~500/ngb~40/dt~0.005/sigma~glass/seed~1"
    targets = [
        f"{base}/T0~0.8/thermostat~none/tau~inf/config.yaml",
        f"{base}/T0~0.8/thermostat~scaling/tau~0/config.yaml",
        f"{base}/T0~0.75/thermostat~timescale/tau~0.0001/config.yaml",
    ]
    proc = snakemake(tmp_path, path, "--cores", "1", *targets)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    pt, st, ts = (load_config(tmp_path / t) for t in targets)
    assert pt.thermostat.kind == "none" and pt.time.t_max == 1.75 and pt.time.courant == 0.25
    assert pt.output.snapshots == [1.0, 1.75]  # snapshots at T0 = 0.8, within t_max
    assert st.thermostat.kind == "scaling" and st.time.t_max == 2.5
    assert ts.thermostat.tau == 1e-4 and ts.quench.T0 == 0.75 and ts.output.snapshots == []
    for cfg in (pt, st, ts):
        assert cfg.sph.n_ngb == 40 and cfg.time.dt_max == 5e-3 and cfg.conduction.kappa0 == 0.05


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
        assert is_pdf(pdf) and pdf.stat().st_size > 5000, pdf
        assert is_png(png) and png.stat().st_size > 20000, png
    t1 = pd.read_csv(results / "tables" / "table1.csv")
    assert len(t1) == 8
    assert set(zip(t1.T0, t1.tau, strict=True)) == {
        (T0, tau) for T0 in (0.75, 0.8) for tau in (0.0, 1e-4, 10.0, np.inf)
    }
    st = t1[t1.thermostat == "ST"]
    assert st.best_form.isin(["exp", "power", "log"]).all()
    assert np.isfinite(st[[f"beta_{f}" for f in ("exp", "power", "log")]]).all().all()
    # The paper's rows beside ours where the paper has one (T0 = 0.8), none at T0 = 0.75.
    fast = t1[t1.tau == 1e-4].set_index("T0")
    assert fast.loc[0.8, "paper_beta"] == 2.23 and np.isnan(fast.loc[0.75, "paper_beta"])
    t2 = pd.read_csv(results / "tables" / "table2.csv")
    assert {"t1", "t2", "delta_t", "paper_t1", "intermediate_stage"} <= set(t2.columns)
    assert (t2[t2.intermediate_stage].delta_t > 0).all()
    fidelity = pd.read_csv(results / "tables" / "fidelity.csv")
    assert len(fidelity) == 5 + 8 + 2 * 13  # Table II's rows take a line per point
    # The tiny grid has no T0 of the paper's rows but 0.8, so the others are not passed.
    assert set(fidelity[~fidelity.passed].note) >= {"not in the study"}
    assert fidelity[np.isclose(fidelity.T0, 0.8)].ours.notna().any()
    for name in ("table1", "table2", "fidelity"):
        text = (results / "tables" / f"{name}.md").read_text()
        assert "Resolution: L = 1, N = 500, N_ngb = 40" in text
        assert (results / "tables" / f"{name}.html").stat().st_size > 500
    logs = results / "logs"
    assert len(list((logs / "runs").rglob("run.log"))) == 8
    assert len(list((logs / "glass").rglob("*.log"))) == 1 and (logs / "reduce.log").is_file()


def test_tiny_study_report(tiny_study: Path) -> None:
    report = tiny_study / "report.html"
    proc = snakemake(tiny_study, CONFIGS / "test.yaml", "--report", str(report))
    assert proc.returncode == 0, proc.stdout + proc.stderr
    html = report.read_text(errors="replace")
    for i in range(1, 10):
        assert f"fig{i}.png" in html and f"Fig. {i}." in html
    assert "table1.html" in html and "Table I." in html and "Table II." in html
    assert "N = 500" in html  # captions state the resolution


def test_tiny_study_add_tau(tiny_study: Path, tmp_path: Path) -> None:
    """A tau added to the finished study schedules only its runs and their dependents."""
    assert job_counts(tiny_study, CONFIGS / "test.yaml") == {}  # nothing left to do
    config = yaml.safe_load((CONFIGS / "test.yaml").read_text())
    config["grid"]["tau"] = [*config["grid"]["tau"], 1.0]
    path = tmp_path / "more.yaml"
    path.write_text(yaml.safe_dump(config))
    assert job_counts(tiny_study, path) == _expected(runs=2, glasses=0)  # 2 T0 x 1 tau


# --------------------------------------------------------------------------------------
# The engine's identity in the workflow

ONE_RUN = (
    "results/runs/L~1/N~500/ngb~40/dt~0.005/sigma~glass/seed~1"
    "/T0~0.75/thermostat~scaling/tau~0/run.nc"
)


def test_other_engine_reruns_the_simulation(tmp_path: Path) -> None:
    """A run recorded with another engine id (Snakemake's params) is scheduled again."""
    engine = identity.engine_identity()["id"]
    proc = snakemake(tmp_path, CONFIGS / "test.yaml", "--cores", "2", ONE_RUN)
    assert proc.returncode == 0, proc.stdout[-3000:] + proc.stderr[-3000:]
    assert xr.load_dataset(tmp_path / ONE_RUN).attrs["engine_id"] == engine
    assert job_counts(tmp_path, CONFIGS / "test.yaml", ONE_RUN) == {}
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
    assert job_counts(tmp_path, CONFIGS / "test.yaml", ONE_RUN) == {"run": 1, "total": 1}


def test_stale_engine_is_refused(tmp_path: Path) -> None:
    """A workflow whose checkout's engine sources differ from the installed engine stops."""
    checkout = tmp_path / "checkout"
    shutil.copytree(REPO / "workflow", checkout / "workflow")
    for rel in identity.source_files(REPO):
        (checkout / rel).parent.mkdir(parents=True, exist_ok=True)
        shutil.copyfile(REPO / rel, checkout / rel)
    source = checkout / "engine" / "src" / "forces.cpp"
    source.write_text(source.read_text() + "\nnamespace { int edited_after_the_build; }\n")
    workdir = tmp_path / "work"
    workdir.mkdir()
    snakefile = checkout / "workflow" / "Snakefile"
    proc = snakemake(workdir, CONFIGS / "test.yaml", "--dry-run", snakefile=snakefile)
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
    counts = job_counts(tmp_path, CONFIGS / "config.yaml", "paper_check")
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
    counts = job_counts(tmp_path, CONFIGS / "config.yaml", "model_study")
    assert counts["paper_check_run"] == runs and counts["paper_check_reduce"] == variants
    # The check and the study share the runs they have in common (the same variant, seed,
    # scene and t_max): both targets together make fewer runs than the two apart.
    both = job_counts(tmp_path, CONFIGS / "config.yaml", "paper_check", "model_study")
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
    in_all = job_counts(tmp_path, CONFIGS / "config.yaml", "all")
    assert not {"paper_check", "model_study", "paper_check_run"} & set(in_all)
    # The generated run configurations: the paper's resolution, the scene's t_max and
    # the variant's settings on top of the common ones.
    base = f"results/paper_check/runs/L~1/N~100000/variant~{pc['check']['variant']}/seed~1"
    target = f"{base}/T0~0.8/thermostat~none/tau~inf/t_max~4/config.yaml"
    proc = snakemake(tmp_path, CONFIGS / "config.yaml", "--cores", "1", target)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    cfg = load_config(tmp_path / target)
    assert cfg.sph.n_ngb == 250 and cfg.time.t_max == 4.0 and cfg.thermostat.kind == "none"
    assert cfg.conduction.kappa0 == 0.05 and cfg.quench is not None and cfg.quench.T0 == 0.8
    variant = pc["variants"][pc["check"]["variant"]]
    for section, values in variant.items():
        for key, value in values.items():
            assert getattr(getattr(cfg, section), key) == value


def test_dry_run_paper_check_grid(tmp_path: Path) -> None:
    """`paper_check_grid`: the small box's glasses (one per seed) and runs, a scene's own
    seeds replacing the part's, its table and the box comparison; not in `all`."""
    pc = yaml.safe_load((CONFIGS / "paper_check.yaml").read_text())
    block = pc["grid_check"]
    box, N = block["box_length"], block["n_particles"]
    assert math.isclose(N, 400 * pc["n_ngb"] * box**3)  # the paper's h
    runs = sum(len(s.get("seeds", block["seeds"])) * len(s["couplings"]) for s in block["scenes"])
    seeds = {seed for s in block["scenes"] for seed in s.get("seeds", block["seeds"])}
    counts = job_counts(tmp_path, CONFIGS / "config.yaml", "paper_check_grid")
    assert counts == {
        "glass": len(seeds), "paper_check_run_config": runs, "paper_check_run": runs,
        "paper_check_reduce": 1, "paper_check_table": 1, "paper_check_grid": 1,
        "total": 2 * runs + len(seeds) + 3,
    }  # fmt: skip
    assert len(seeds) > 1 and "paper_check_grid" not in job_counts(
        tmp_path, CONFIGS / "config.yaml", "all"
    )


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
    proc = snakemake(
        tmp_path, CONFIGS / "test.yaml", "--cores", "2", "paper_check", "model_study",
        "--config", f"paper_check={path}", timeout=900,
    )  # fmt: skip
    assert proc.returncode == 0, proc.stdout[-5000:] + proc.stderr[-5000:]
    table = pd.read_csv(tmp_path / "results/docs/paper_check/paper_check.csv")
    assert len(table) == 2 and set(table["coupling"]) == {"ST", "PT"}
    # Both quenches at T0 = 0.6 demix before t = 1.5 at this resolution.
    assert table["first_liquid"].notna().all() and (table["first_liquid"] < 1.5).all()
    assert (table["t_mu_l_0.1"] >= table["first_liquid"]).all()
    # The paper's numbers beside ours: Table I's row for tau = 1e-4 (ST), Table II's PT.
    st = table[table["coupling"] == "ST"].iloc[0]
    pt = table[table["coupling"] == "PT"].iloc[0]
    assert st["paper_beta"] == 6.88 and st["fit_interval"] == "0.15-0.3"
    assert (pt["paper_t1"], pt["paper_t2"]) == (0.5, 2.35)
    md = (tmp_path / "results/docs/paper_check/paper_check.md").read_text()
    assert "N = 500, N_ngb = 40" in md and "| 0.6 | ST |" in md
    for fig in ("fig3", "fig6", "fig7"):
        assert (tmp_path / f"results/docs/paper_check/{fig}.png").stat().st_size > 1000
    study = (tmp_path / "results/docs/paper_check/model_study.md").read_text()
    assert "| adiabatic | sph.viscosity_sound_speed = adiabatic" in study
    assert "| default | the engine's defaults |" in study and "**paper**" in study
    assert study.startswith("Per variant") and "| adiabatic | sph.viscosity_sound_speed" in study
