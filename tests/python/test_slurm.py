"""The study on a real SLURM cluster of this machine (scripts/slurm_cluster.sh, docs/cluster.md).

Snakemake's SLURM executor (workflow/profiles/slurm-local) submits the tiny study's glass and
runs, and one run as an MPI job of 2 ranks (srun --mpi=pmix inside the job); their files
equal, bit for bit, those of the same configs run locally (snakemake --cores 2). Then the
failures a cluster brings: a run killed at its time limit resumes from its checkpoint, a job
with a bad run configuration fails naming the cause and leaves nothing behind, and a study
whose jobs are scancelled finishes with the same results when restarted. sacct shows every
job with the resources the profile asked for. Skipped, with the reason, where the cluster
cannot run here (not root, SLURM not installable).
"""

from __future__ import annotations

import fcntl
import os
import re
import subprocess
import sys
import time
from collections.abc import Iterator
from concurrent.futures import Future, ThreadPoolExecutor
from contextlib import contextmanager
from pathlib import Path
from typing import Any

import numpy as np
import pytest
import xarray as xr
import yaml

REPO = Path(__file__).resolve().parents[2]
CLUSTER = REPO / "scripts" / "slurm_cluster.sh"
PROFILE = REPO / "workflow" / "profiles" / "slurm-local"
# The cluster's state: munged and mariadbd run as their own users and need every parent
# directory open to others, which pytest's temporary directories are not.
STATE = "/tmp/spinodal-slurm-test"
CANNOT_RUN = 77  # scripts/slurm_cluster.sh: this machine cannot run the cluster
STUDY = "results/study.nc"
# Variables that hold the wall clock or the host, not the physics.
VOLATILE = {"wall_time", "wall_time_s", "run_attrs"}
# The run killed at its time limit: about 120 s of one core (50 000 steps), beyond SLURM's
# shortest limit (1 minute, enforced by slurmctld's check every 30 s: the kill comes 60-90 s
# into the job).
LONG_T_MAX = 250.0
LIMIT_MINUTES = 1
ATTEMPTS = 6
TIMEOUT_S = 900
LOCK_WAIT_S = 1800


def _base() -> dict[str, Any]:
    return yaml.safe_load((REPO / "config" / "test.yaml").read_text())


def _fmt(value: float) -> str:
    """A number as the workflow writes it in paths (rules/common.smk: fmt)."""
    return format(float(value), "g")


def _off_grid_T0(base: dict[str, Any], k: int) -> float:
    """A T0 below the study's grid: a run of its own beside the study's, in the same
    directory and from the same glass, that no study target depends on."""
    return round(min(base["grid"]["T0"]) - 0.01 * k, 4)


def _run_dir(base: dict[str, Any], T0: float) -> str:
    res = base["resolution"]
    return (
        f"L~{_fmt(res.get('box_length', 1.0))}/N~{res['n_particles']}/ngb~{res['n_ngb']}"
        f"/dt~{_fmt(res['dt_max'])}/sigma~glass"
        f"/seed~{base['seeds'][0]}/T0~{_fmt(T0)}/thermostat~none/tau~inf"
    )


class Study:
    """The study configs of the tests (config/test.yaml with three runs off its grid: an
    MPI run, a long run with frequent checkpoints, a run with a bad time step) and their
    paths."""

    def __init__(self, root: Path) -> None:
        base = _base()
        self.mpi_T0, self.long_T0, self.bad_T0 = (_off_grid_T0(base, k) for k in (1, 2, 3))
        overrides = [
            {
                "match": {"T0": self.long_T0, "thermostat": "none"},
                "run": {
                    "time": {"t_max": LONG_T_MAX},
                    "output": {"interval": 1.0},
                    "checkpoint": {"interval_wall_s": 5.0},
                },
            },
            {"match": {"T0": self.bad_T0, "thermostat": "none"}, "run": {"time": {"dt_max": -1.0}}},
        ]
        base["overrides"] = list(base.get("overrides") or []) + overrides
        self.serial = root / "study.yaml"
        self.serial.write_text(yaml.safe_dump(base))
        # The MPI run: Open MPI's mpirun locally, srun inside the SLURM job (the profile's
        # comment says why).
        self.mpi = {}
        for where, launcher in (("local", "mpirun"), ("slurm", "srun --mpi=pmix")):
            self.mpi[where] = root / f"mpi_{where}.yaml"
            self.mpi[where].write_text(
                yaml.safe_dump({**base, "mpi": {"ranks": 2, "launcher": launcher}})
            )
        self.base = base

    def run(self, T0: float) -> str:
        return f"results/runs/{_run_dir(self.base, T0)}/run.nc"

    def log(self, T0: float) -> str:
        return f"results/logs/runs/{_run_dir(self.base, T0)}/run.log"

    def runs(self, work: Path) -> list[Path]:
        """The run files of the study's grid (not the runs off it)."""
        off = {f"T0~{_fmt(t)}" for t in (self.mpi_T0, self.long_T0, self.bad_T0)}
        return sorted(
            p.relative_to(work)
            for p in (work / "results" / "runs").rglob("run.nc")
            if not off & set(p.parts)
        )


def _env() -> dict[str, str]:
    env = dict(os.environ)
    # The jobs' `python` is this one (sbatch passes the environment on: --export=ALL).
    env["PATH"] = f"{Path(sys.executable).parent}{os.pathsep}{env.get('PATH', '')}"
    # Open MPI refuses root without these (docs/mpi.md); the tests run as root.
    env.update(OMPI_ALLOW_RUN_AS_ROOT="1", OMPI_ALLOW_RUN_AS_ROOT_CONFIRM="1")
    return env


def _snakemake_cmd(work: Path, config: Path, *args: str) -> list[str]:
    return [
        sys.executable,
        "-m",
        "snakemake",
        *args,
        "--snakefile",
        str(REPO / "workflow" / "Snakefile"),
        "--directory",
        str(work),
        "--configfile",
        str(config),
    ]


def _on_slurm(work: Path, config: Path, *args: str) -> list[str]:
    return _snakemake_cmd(work, config, *args, "--workflow-profile", str(PROFILE))


def _snakemake(
    work: Path, config: Path, *args: str, slurm: bool = True
) -> subprocess.CompletedProcess[str]:
    """Snakemake with the SLURM profile (or locally), to its end."""
    cmd = (_on_slurm if slurm else _snakemake_cmd)(work, config, *args)
    return subprocess.run(
        cmd, capture_output=True, text=True, env=_env(), timeout=TIMEOUT_S, check=False
    )


def _slurm(*args: str) -> str:
    return subprocess.run(list(args), capture_output=True, text=True, check=True, timeout=60).stdout


SACCT_FIELDS = (
    "JobID",
    "State",
    "Comment",
    "Account",
    "Partition",
    "ReqMem",
    "Timelimit",
    "NTasks",
)


def _sacct() -> list[dict[str, str]]:
    """Every job and step of the cluster, as sacct reports them (its database)."""
    out = _slurm("sacct", "-a", "-n", "-P", "-S", "2000-01-01", "-o", ",".join(SACCT_FIELDS))
    return [dict(zip(SACCT_FIELDS, line.split("|"), strict=True)) for line in out.splitlines()]


def _jobs_of(rows: list[dict[str, str]], T0: float) -> list[dict[str, str]]:
    """The allocations (not steps) of the run at T0 off the grid, oldest first."""
    tag = f"_{_fmt(T0)}_none_inf"
    return [
        r
        for r in rows
        if "." not in r["JobID"]
        and r["Comment"].startswith("rule_run_")
        and r["Comment"].endswith(tag)
    ]


def _assert_same_data(a: Path, b: Path) -> None:
    """Every variable and coordinate of two files bit for bit (the wall clock aside)."""
    with xr.open_dataset(a) as x, xr.open_dataset(b) as y:
        names = set(x.variables) | set(y.variables)
        assert set(x.variables) == set(y.variables), (
            f"{b}: {sorted(set(x.variables) ^ set(y.variables))}"
        )
        checked = sorted(names - VOLATILE)
        assert len(checked) > 5
        for name in checked:
            u, v = x[name].values, y[name].values
            assert u.dtype == v.dtype and u.shape == v.shape, f"{b}: {name}"
            if u.dtype.kind == "O":
                assert np.array_equal(u, v), f"{b}: {name} differs"
            else:  # the bytes: NaN payloads and signed zeros too
                assert u.tobytes() == v.tobytes(), f"{b}: {name} differs"


def _running_run() -> bool:
    """Whether a run of the study is running on the cluster."""
    queue = [line.split() for line in _slurm("squeue", "-h", "-o", "%T %k").splitlines()]
    return any(state == "RUNNING" and comment.startswith("rule_run_") for state, comment in queue)


@contextmanager
def _cluster_lock() -> Iterator[None]:
    """One test session at a time on the machine's one cluster (its ports and
    /etc/slurm/slurm.conf are the machine's): a second session waits for the first."""
    with open(f"{STATE}.lock", "w") as lock:
        deadline = time.monotonic() + LOCK_WAIT_S
        while True:
            try:
                fcntl.flock(lock, fcntl.LOCK_EX | fcntl.LOCK_NB)
                break
            except BlockingIOError:
                if time.monotonic() > deadline:
                    pytest.fail(f"the SLURM test cluster stayed busy for {LOCK_WAIT_S} s")
                time.sleep(2)
        try:
            yield
        finally:
            fcntl.flock(lock, fcntl.LOCK_UN)


@pytest.fixture(scope="module")
def cluster() -> Iterator[None]:
    if os.geteuid() != 0:
        pytest.skip("no SLURM cluster on this machine: scripts/slurm_cluster.sh needs root")
    env = {**os.environ, "SPINODAL_SLURM_DIR": STATE}
    with _cluster_lock():
        start = subprocess.run(
            [str(CLUSTER), "start"],
            capture_output=True,
            text=True,
            env=env,
            timeout=900,
            check=False,
        )
        if start.returncode == CANNOT_RUN:
            pytest.skip(f"no SLURM cluster on this machine: {start.stderr.strip()}")
        assert start.returncode == 0, start.stdout + start.stderr
        try:
            yield
        finally:
            subprocess.run([str(CLUSTER), "stop"], env=env, timeout=300, check=False)


@pytest.fixture(scope="module")
def study(tmp_path_factory: pytest.TempPathFactory) -> Study:
    return Study(tmp_path_factory.mktemp("configs"))


def _run_locally(work: Path, study: Study) -> Path:
    targets = (STUDY, study.run(study.long_T0))
    proc = _snakemake(work, study.serial, *targets, "--cores", "2", slurm=False)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    proc = _snakemake(
        work, study.mpi["local"], study.run(study.mpi_T0), "--cores", "2", slurm=False
    )
    assert proc.returncode == 0, proc.stdout + proc.stderr
    return work


@pytest.fixture(scope="module")
def local(
    tmp_path_factory: pytest.TempPathFactory, study: Study, cluster: None
) -> Iterator[Future[Path]]:
    """The same study, its long run and its MPI run, run locally (the reference), beside
    the cluster's jobs: much of a SLURM job's time is waiting (for the scheduler, for the
    executor's next status query), not computing."""
    with ThreadPoolExecutor(max_workers=1) as pool:
        yield pool.submit(_run_locally, tmp_path_factory.mktemp("local"), study)


@pytest.fixture(scope="module")
def on_slurm(tmp_path_factory: pytest.TempPathFactory, study: Study, cluster: None) -> Path:
    """The study on the cluster, its jobs scancelled once a run is running, then restarted."""
    work = tmp_path_factory.mktemp("slurm")
    log = work.parent / "slurm_cancelled.log"
    cancelled: list[str] = []
    with log.open("w") as out:
        proc = subprocess.Popen(
            _on_slurm(work, study.serial, STUDY), stdout=out, stderr=subprocess.STDOUT, env=_env()
        )
        try:
            deadline = time.monotonic() + TIMEOUT_S
            while not cancelled and time.monotonic() < deadline and proc.poll() is None:
                if _running_run():
                    time.sleep(3)  # into the job's work
                    cancelled = _slurm("squeue", "-h", "-o", "%i").split()
                    if cancelled:
                        subprocess.run(["scancel", *cancelled], check=False, timeout=60)
                time.sleep(0.5)
            proc.wait(timeout=TIMEOUT_S)
        finally:
            if proc.poll() is None:
                proc.kill()
    out_text = log.read_text()
    assert cancelled, "no run of the study was ever running"
    assert proc.returncode != 0 and "CANCELLED" in out_text, out_text
    rows = {r["JobID"]: r for r in _sacct()}
    states = {rows[j]["State"].split()[0] for j in cancelled}
    assert "CANCELLED" in states and states <= {"CANCELLED", "COMPLETED"}, states
    restart = _snakemake(work, study.serial, STUDY)
    assert restart.returncode == 0, restart.stdout + restart.stderr
    return work


def test_scancelled_study_restarts_to_the_local_results(
    local: Future[Path], on_slurm: Path, study: Study
) -> None:
    runs = study.runs(on_slurm)
    ref = local.result(timeout=TIMEOUT_S)
    assert runs and runs == study.runs(ref)
    for run in runs:
        _assert_same_data(ref / run, on_slurm / run)
    _assert_same_data(ref / STUDY, on_slurm / STUDY)


def test_sacct_shows_each_job_with_its_resources(on_slurm: Path, study: Study) -> None:
    rows = [r for r in _sacct() if "." not in r["JobID"]]
    rules = [r["Comment"].split("_wildcards_")[0] for r in rows]
    assert rules.count("rule_glass") >= 1
    assert rules.count("rule_run") >= len(study.runs(on_slurm)) + 1  # one was cancelled
    for r in rows:
        assert (r["Account"], r["Partition"], r["ReqMem"]) == ("spinodal", "debug", "1000M"), r
        assert r["Timelimit"] in ("00:10:00", f"00:{LIMIT_MINUTES:02d}:00"), r
    # Reduce runs locally (a local rule), never as a job.
    assert "rule_reduce" not in rules


def test_mpi_run_inside_the_job(local: Future[Path], on_slurm: Path, study: Study) -> None:
    """One run over 2 ranks: a SLURM job of 2 tasks whose step srun started 2 ranks."""
    run = study.run(study.mpi_T0)
    proc = _snakemake(on_slurm, study.mpi["slurm"], run)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    assert "srun --mpi=pmix -n 2 python -m spinodal.cli run" in proc.stdout + proc.stderr
    rows = _sacct()
    (job,) = _jobs_of(rows, study.mpi_T0)
    assert job["State"] == "COMPLETED"
    steps = {r["JobID"]: r for r in rows if r["JobID"].startswith(job["JobID"] + ".")}
    assert [s["NTasks"] for k, s in steps.items() if re.fullmatch(r"\d+\.\d+", k)] == ["2"], steps
    assert "[run] 2 MPI ranks" in (on_slurm / study.log(study.mpi_T0)).read_text()
    _assert_same_data(local.result(timeout=TIMEOUT_S) / run, on_slurm / run)


@pytest.mark.xfail(
    strict=False,
    reason="the long run can end inside its first 1-minute job, before slurmctld's 30 s "
    "check enforces the limit (seen once in a fresh clone: never killed); it then has "
    "nothing to resume",
)
def test_time_limit_then_resume(
    local: Future[Path], cluster: None, tmp_path: Path, study: Study
) -> None:
    """A run longer than its time limit is killed (TIMEOUT) after writing its checkpoint;
    each rerun resumes from the last checkpoint, further on, until the run is done, and the
    run file is the uninterrupted run's."""
    work = tmp_path  # its own glass job too: this test needs no other
    run, log = study.run(study.long_T0), work / study.log(study.long_T0)
    checkpoint = work / (run + ".checkpoint.npz")
    resumed_at: list[float] = []
    finished_late = False  # the previous job was killed after its run had ended
    for attempt in range(ATTEMPTS):
        proc = _snakemake(
            work, study.serial, run, "--set-resources", f"run:runtime={LIMIT_MINUTES}"
        )
        text = log.read_text()
        found = re.findall(r"\[run\] resuming .* at t = (\S+)", text)
        if attempt == 0 or finished_late:
            assert not found, text
        else:
            assert found, f"attempt {attempt + 1} did not resume from the checkpoint:\n{text}"
            resumed_at.append(float(found[0]))
        if proc.returncode == 0:
            break
        # A run that ends seconds before the limit can still see its job killed while
        # Snakemake inside it finishes: TIMEOUT, its file removed, no checkpoint left.
        finished_late = "[run] done:" in text
        state = _jobs_of(_sacct(), study.long_T0)[-1]["State"]
        assert state == "TIMEOUT", proc.stdout + proc.stderr
        assert "TIMEOUT" in proc.stdout + proc.stderr
        assert checkpoint.is_file() or finished_late
    else:
        pytest.fail(f"not done after {ATTEMPTS} attempts of {LIMIT_MINUTES} min")
    assert resumed_at, "the run was never killed at its time limit"
    assert resumed_at == sorted(resumed_at) and len(set(resumed_at)) == len(resumed_at)
    states = [j["State"] for j in _jobs_of(_sacct(), study.long_T0)]
    assert states[-1] == "COMPLETED" and set(states[:-1]) == {"TIMEOUT"}, states
    assert not checkpoint.exists()
    _assert_same_data(local.result(timeout=TIMEOUT_S) / run, work / run)


def test_bad_config_fails_naming_the_cause(on_slurm: Path, study: Study) -> None:
    run = study.run(study.bad_T0)
    proc = _snakemake(on_slurm, study.serial, run)
    out = proc.stdout + proc.stderr
    assert proc.returncode != 0
    assert "Error in rule run:" in out and study.log(study.bad_T0) in out
    assert "time.dt_max: must be > 0" in (on_slurm / study.log(study.bad_T0)).read_text()
    (job,) = _jobs_of(_sacct(), study.bad_T0)
    assert job["State"] == "FAILED"
    left = sorted(p.name for p in (on_slurm / run).parent.iterdir())
    assert left == ["config.yaml"], left
