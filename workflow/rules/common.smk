# Shared definitions: the grid of runs from the config, paths, run configurations.
import importlib.util
import json
import math
import shutil
import subprocess
import sys
from pathlib import Path

import yaml
from snakemake.exceptions import WorkflowError

FIGURES = [f"fig{i}" for i in range(1, 10)]
TABLES = ["table1", "table2", "fidelity"]
STUDY = "results/study.nc"

RESOLUTION = config["resolution"]
GRID = config["grid"]

def installed_engine(checkout):
    """The identity of the engine the jobs run (``python -m spinodal.engine.identity``, with the
    jobs' python); refuses, naming the cause, when it was built from other sources than
    those of ``checkout`` (a .venv not rebuilt after a pull or an edit)."""
    python = shutil.which("python") or sys.executable
    cmd = [python, "-m", "spinodal.engine.identity", "--source", str(checkout)]
    proc = subprocess.run(cmd, capture_output=True, text=True, check=False)
    if proc.returncode != 0:
        raise WorkflowError(
            f"{proc.stderr.strip() or proc.stdout.strip()}\n"
            "The workflow does not run a stale engine: rebuild it with scripts/bootstrap.sh "
            "(./scripts/run_study.sh does that first)."
        )
    return json.loads(proc.stdout)


# Every simulation (glass, run, accuracy sweeps) has the engine's id as a param: a job
# made by another engine is rerun (Snakemake's params trigger), never kept.
ENGINE = installed_engine(Path(workflow.basedir).parent)
ENGINE_ID = ENGINE["id"]


def _load_checkout_module(name, source):
    """A module of the checkout's package loaded from its file (it needs only the standard
    library and PyYAML), so that the workflow always uses the checkout's code, whatever
    Python runs Snakemake."""
    spec = importlib.util.spec_from_file_location(name, source)
    loaded = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(loaded)
    return loaded


# Every analysis step has the hash of the package code its command executes as a param
# (spinodal.code_identity: the modules and, through the import graph, all they import):
# the package is installed editable, so a job runs the checkout's code, and an edit to a
# module reruns exactly the steps that execute it (Snakemake's params trigger), never a
# simulation (runs and glasses depend on the engine's identity and their configuration).
_SRC = Path(workflow.basedir).parent / "python" / "spinodal"
_CODE = _load_checkout_module("_spinodal_code_identity", _SRC / "code_identity.py")
# The grid of runs and every run configuration (spinodal.run.grid).
GRID_CONFIGS = _load_checkout_module("_spinodal_run_grid", _SRC / "run" / "grid.py")
fmt = GRID_CONFIGS.fmt
# The command line runs every command through these; each command's own modules are
# imported inside the function that runs it, so they are named per step.
_CLI = ("spinodal.cli.__main__", "spinodal.cli.main", "spinodal.cli.study")


def command_code(*modules):
    """The code hash of a ``spinodal`` command that runs ``modules``."""
    return _CODE.code_hash(*modules, shallow=_CLI, root=_SRC)


def module_code(*modules):
    """The code hash of ``python -m MODULE``."""
    return _CODE.code_hash(*modules, root=_SRC)


def resolution_dir(resolution):
    """The path part of a resolution: L~<box>/N~<N>/ngb~<N_ngb>/dt~<dt_max>/sigma~<σ_ρ>
    (``glass`` for the glass's own initial scatter)."""
    return "L~{}/N~{}/ngb~{}/dt~{}/sigma~{}".format(
        fmt(resolution.get("box_length", 1.0)),
        resolution["n_particles"],
        resolution["n_ngb"],
        fmt(resolution["dt_max"]),
        GRID_CONFIGS.sigma_path(resolution.get("sigma_rho")),
    )


RES_DIR = resolution_dir(RESOLUTION)


def run_file(scene, name="run.nc", res_dir=RES_DIR):
    """Path of a run's file: results/runs/<resolution>/seed~S/T0~X/thermostat~K/tau~Y/NAME."""
    return "results/runs/{}/seed~{}/T0~{}/thermostat~{}/tau~{}/{}".format(
        res_dir, scene["seed"], scene["T0"], scene["thermostat"], scene["tau"], name
    )


RUNS = [run_file(s) for s in GRID_CONFIGS.scenes(config)]


def _nearest(values, target):
    return min(values, key=lambda v: abs(float(v) - float(target)))


def _in(value, values):
    return any(math.isclose(float(value), float(v)) for v in values)


# Fig. 1 draws the runs at the figure T0 (nearest in the grid) that store snapshots.
FIG_T0 = _nearest(GRID["T0"], config["figures"]["T0"])
FIG1_RUNS = [
    run_file(s)
    for s in GRID_CONFIGS.scenes(config)
    if math.isclose(float(s["T0"]), float(FIG_T0))
    and _in(s["T0"], config["output"]["snapshots"]["T0"])
]


def run_config(wildcards):
    """The run configuration (docs/config.md) of one run, from the study config and its
    path (spinodal.run.grid.study_run_config)."""
    return GRID_CONFIGS.study_run_config(
        config,
        T0=wildcards.T0,
        thermostat=wildcards.thermostat,
        tau=wildcards.tau,
        seed=wildcards.seed,
        n_ngb=wildcards.ngb,
        dt_max=wildcards.dt,
        sigma_rho=wildcards.sigma,
    )


# One run across MPI ranks (docs/mpi.md): with mpi.ranks > 1 every simulation is an MPI
# job of that many tasks (snakemake-executor-plugin-slurm's `mpi` and `tasks` resources:
# its SLURM job gets --ntasks=ranks and --cpus-per-task=threads), started by the launcher
# (`mpi` resource: config mpi.launcher, the SLURM profile's srun).
MPI = {"ranks": 1, "launcher": "mpirun", **config.get("mpi", {})}
RUN_MPI_RESOURCES = {"tasks": MPI["ranks"], "mpi": MPI["launcher"]} if MPI["ranks"] > 1 else {}

# The command prefix that starts a simulation on its ranks (none for one rank, so that a
# serial study's commands, and so its finished runs, stay as they were). A local mpirun
# gets a session directory of its own beside the run: Open MPI leaves its `ompi.<pid>`
# there even after a clean exit, and a leftover one stops a later mpirun given the same
# pid (docs/mpi.md, "When mpirun does not start"). It is emptied before the run and
# removed after a successful one (RUN_LAUNCH_END); srun under SLURM needs none.
MPI_SESSION = '"$(dirname {output})/mpi_session"'
RUN_LAUNCH = RUN_LAUNCH_END = ""
if MPI["ranks"] > 1:
    if Path(MPI["launcher"].split()[0]).name == "mpirun":
        RUN_LAUNCH = f"rm -rf {MPI_SESSION} && mkdir {MPI_SESSION} && TMPDIR={MPI_SESSION} "
        RUN_LAUNCH_END = f" && rm -rf {MPI_SESSION}"
    RUN_LAUNCH += "{resources.mpi} -n {resources.tasks} "
# The run rule's command (rules/runs.smk), with the launch around it.
RUN_SHELL = (
    f"{RUN_LAUNCH}python -m spinodal.cli run {{input.config}} --ic {{input.glass}}"
    f" --out {{output}} --threads {{threads}} > {{log}} 2>&1{RUN_LAUNCH_END}"
)


def run_priority(wildcards):
    """The longest runs first (their end time, in tenths): with runs side by side on a few
    cores, a long run started last would leave the other cores idle at the end."""
    return int(round(10 * float(run_config(wildcards)["time"]["t_max"])))


def run_config_yaml(wildcards):
    """The run configuration of one run as YAML text (written by a shell job)."""
    header = "Run configuration generated by the workflow from the study config."
    return GRID_CONFIGS.run_yaml(run_config(wildcards), header)


# The work-precision sweeps and the stability map (rules/accuracy.smk, target `accuracy`,
# not part of `all`): their budget, the runs side by side (one thread each: the jobs'
# threads) and the cost axis of the work-precision figures. The schema sets the same
# defaults; they stand here too for a config validated without them.
ACCURACY = {"budget": "small", "jobs": 2, "cost": "wall_s", **config.get("accuracy", {})}
# The stability map has its own budget (its full one costs hours); by default the same.
ACCURACY.setdefault("stability_budget", ACCURACY["budget"])
ACCURACY_PROBLEMS = ["sod", "sound", "conduction", "thermostat", "study"]
ACCURACY_DIR = "results/accuracy/budget~{}".format(ACCURACY["budget"])
STABILITY_DIR = "results/stability/budget~{}".format(ACCURACY["stability_budget"])
# Pages for docs/ are generated whole into results/docs/<page>/ (rules/docs.smk publishes
# them): no rule but the publishing one writes into the tracked docs/.
PAGES = "results/docs"
DOCS_ACCURACY = f"{PAGES}/accuracy"


def published(outputs):
    """Where a page's files (under PAGES) are published: the same path under docs/."""
    return [str(Path("docs") / Path(f).relative_to(PAGES)) for f in outputs]

ACCURACY_GLASSES = "results/accuracy/glasses"
STABILITY_GLASSES = "results/stability/glasses"
# minutes of a sweep as a cluster job (the SLURM profile's default is 30)
ACCURACY_RUNTIME = {"small": 30, "full": 180}[ACCURACY["budget"]]


def accuracy_commands(jobs):
    """The package commands of the two sweeps (jobs: a number, or "{threads}")."""
    budget, cost = ACCURACY["budget"], ACCURACY["cost"]
    return {
        "work_precision": (
            f"python -m spinodal.validation.work_precision --problems {','.join(ACCURACY_PROBLEMS)}"
            f" --budget {budget} --jobs {jobs} --cost {cost} --out-dir {ACCURACY_DIR}"
            f" --glass-dir {ACCURACY_GLASSES}"
        ),
        "stability_map": (
            f"python -m spinodal.validation.stability --budget {ACCURACY['stability_budget']} --jobs {jobs}"
            f" --out-dir {STABILITY_DIR} --glass-dir {STABILITY_GLASSES}"
        ),
    }


def work_precision_file(problem, ext):
    """A file of the work-precision sweep: results/accuracy/budget~B/work_precision_P.EXT."""
    return f"{ACCURACY_DIR}/work_precision_{problem}.{ext}"


# What the target `accuracy` puts into its page, results/docs/accuracy/ (same names).
ACCURACY_DOC_FIGURES = [work_precision_file(p, "png") for p in ACCURACY_PROBLEMS] + [
    f"{STABILITY_DIR}/stability_map.png"
]
ACCURACY_DOC_TABLES = [work_precision_file(p, "csv") for p in ACCURACY_PROBLEMS] + [
    f"{STABILITY_DIR}/stability.csv"
]


# The resolution sweep (config/resolution_sweep.yaml; rules/resolution_sweep.smk): the
# fidelity score's runs at each of its points, through the study's own rules.
SWEEP_CONFIG = config.get(
    "resolution_sweep", str(Path(workflow.basedir).parent / "config" / "resolution_sweep.yaml")
)
SWEEP = yaml.safe_load(Path(SWEEP_CONFIG).read_text(encoding="utf-8"))
SWEEP_DIR = "results/resolution"
SWEEP_POINTS = [resolution_dir(point) for point in SWEEP["points"]]


def sweep_runs(wildcards):
    """The run files of one point of the sweep (its resolution directory)."""
    res_dir = "/".join(
        f"{name}~{value}"
        for name, value in (
            ("L", wildcards.L),
            ("N", wildcards.N),
            ("ngb", wildcards.ngb),
            ("dt", wildcards.dt),
            ("sigma", wildcards.sigma),
        )
    )
    return [run_file(scene, res_dir=res_dir) for scene in GRID_CONFIGS.scenes(SWEEP)]
