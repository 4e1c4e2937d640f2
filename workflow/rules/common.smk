# Shared definitions: the grid of runs from the config, paths, run configurations.
import copy
import json
import math
import shutil
import subprocess
import sys
from pathlib import Path

import yaml
from snakemake.exceptions import WorkflowError

FIGURES = [f"fig{i}" for i in range(1, 10)]
TABLES = ["table1", "table2"]
STUDY = "results/study.nc"

RESOLUTION = config["resolution"]
GRID = config["grid"]

# Package modules each analysis step runs: an edit reruns that step (and what follows),
# never a simulation (runs and glasses do not list them).
_SRC = Path(workflow.basedir).parent / "python" / "spinodal"


def installed_engine(checkout):
    """The identity of the engine the jobs run (``python -m spinodal.identity``, with the
    jobs' python); refuses, naming the cause, when it was built from other sources than
    those of ``checkout`` (a .venv not rebuilt after a pull or an edit)."""
    python = shutil.which("python") or sys.executable
    cmd = [python, "-m", "spinodal.identity", "--source", str(checkout)]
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


def package_code(*modules):
    """Paths of the package modules an analysis step runs ("validation/stability" for a
    module of a subpackage); a name without its file is an error, not a silent skip."""
    paths = [_SRC / f"{name}.py" for name in modules]
    missing = [str(p) for p in paths if not p.is_file()]
    if missing:
        raise WorkflowError(f"package_code: no such module {', '.join(missing)}")
    return [str(p) for p in paths]


# The validation modules (python/spinodal/validation) each validation step runs.
VALIDATION_WORK_PRECISION = [
    f"validation/{m}"
    for m in ("work_precision", "analytic_cases", "study_observables", "sweep_tools", "riemann")
]
VALIDATION_STABILITY = [
    f"validation/{m}"
    for m in ("stability", "stability_cells", "stability_plot", "study_observables", "sweep_tools")
]


def fmt(value):
    """A number as written in paths: 0.8 -> "0.8", 1e-4 -> "0.0001", inf -> "inf"."""
    value = float(value)
    return "inf" if math.isinf(value) else format(value, "g")


def scenes():
    """Every run of the study: dicts of the path values seed, T0, thermostat, tau."""
    out = []
    for seed in config["seeds"]:
        for T0 in GRID["T0"]:
            points = [("timescale", fmt(tau)) for tau in GRID["tau"]]
            if GRID["pt"]:
                points.append(("none", "inf"))
            if GRID["st"]:
                points.append(("scaling", "0"))
            for thermostat, tau in points:
                out.append(
                    {"seed": seed, "T0": fmt(T0), "thermostat": thermostat, "tau": tau}
                )
    return out


RES_DIR = "N~{}/ngb~{}/dt~{}".format(
    RESOLUTION["n_particles"], RESOLUTION["n_ngb"], fmt(RESOLUTION["dt_max"])
)


def run_file(scene, name="run.nc"):
    """Path of a run's file: results/runs/<resolution>/seed~S/T0~X/thermostat~K/tau~Y/NAME."""
    return "results/runs/{}/seed~{}/T0~{}/thermostat~{}/tau~{}/{}".format(
        RES_DIR, scene["seed"], scene["T0"], scene["thermostat"], scene["tau"], name
    )


RUNS = [run_file(s) for s in scenes()]


def _nearest(values, target):
    return min(values, key=lambda v: abs(float(v) - float(target)))


def _in(value, values):
    return any(math.isclose(float(value), float(v)) for v in values)


# Fig. 1 draws the runs at the figure T0 (nearest in the grid) that store snapshots.
FIG_T0 = _nearest(GRID["T0"], config["figures"]["T0"])
FIG1_RUNS = [
    run_file(s)
    for s in scenes()
    if math.isclose(float(s["T0"]), float(FIG_T0))
    and _in(s["T0"], config["output"]["snapshots"]["T0"])
]


def deep_merge(base, extra):
    """base updated by extra, recursively for mappings (extra wins)."""
    out = copy.deepcopy(base)
    for key, value in (extra or {}).items():
        if isinstance(value, dict) and isinstance(out.get(key), dict):
            out[key] = deep_merge(out[key], value)
        else:
            out[key] = copy.deepcopy(value)
    return out


def _matches(match, point):
    for key, want in match.items():
        have = point[key]
        if key == "thermostat" or key == "seed":
            if str(have) != str(want):
                return False
        elif not math.isclose(float(have), float(want)):
            return False
    return True


def run_config(wildcards):
    """The run YAML (docs/config.md) of one run, from the study config and its path."""
    T0 = float(wildcards.T0)
    thermostat = {"kind": wildcards.thermostat, "T0": T0}
    if wildcards.thermostat == "timescale":
        thermostat["tau"] = float(wildcards.tau)
    t_max = float(RESOLUTION["t_max"])
    snaps = config["output"]["snapshots"]
    times = [float(s) for s in snaps["times"]] if _in(T0, snaps["T0"]) else []
    cfg = {
        "sph": {"n_ngb": int(wildcards.ngb)},
        "conduction": {"kappa0": float(config["physics"]["kappa0"])},
        "thermostat": thermostat,
        "quench": {"T0": T0},
        "time": {"dt_max": float(wildcards.dt), "t_max": t_max},
        "output": {
            "interval": float(config["output"]["interval"]),
            "histogram_bins": int(config["output"]["histogram_bins"]),
            "snapshots": times,
        },
    }
    cfg = deep_merge(cfg, config["run"])
    point = {
        "T0": T0,
        "thermostat": wildcards.thermostat,
        "tau": {"none": math.inf, "scaling": 0.0}.get(wildcards.thermostat, thermostat.get("tau")),
        "seed": wildcards.seed,
    }
    for override in config["overrides"]:
        if _matches(override.get("match", {}), point):
            cfg = deep_merge(cfg, override["run"])
    # snapshot times beyond the run's end (after overrides) are dropped
    end = float(cfg["time"]["t_max"])
    cfg["output"]["snapshots"] = [s for s in cfg["output"]["snapshots"] if s <= end]
    return cfg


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
    header = "# Run configuration generated by the workflow from the study config.\n"
    return header + yaml.safe_dump(run_config(wildcards), sort_keys=True)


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
DOCS_ACCURACY = "docs/accuracy"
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


# What the target `accuracy` copies into docs/accuracy/ (under the same names).
ACCURACY_DOC_FIGURES = [work_precision_file(p, "png") for p in ACCURACY_PROBLEMS] + [
    f"{STABILITY_DIR}/stability_map.png"
]
ACCURACY_DOC_TABLES = [work_precision_file(p, "csv") for p in ACCURACY_PROBLEMS] + [
    f"{STABILITY_DIR}/stability.csv"
]
