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
import math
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
VOLATILE = {"wall_time", "wall_time_s", "cpu_time_s", "run_attrs"}
# The run killed at its time limit. SLURM's shortest limit is 1 minute, and slurmctld
# enforces limits in a check every 30 s: the kill comes 60-90 s into the job. The run's
# length is sized from its step rate, measured on this machine just before it is submitted:
# LONG_RUN_S of wall time at that rate, so that it outlasts the kill on a fast machine and
# costs little more on a slow one. A run that still ends inside its first job (the machine
# sped up since the measurement) is sized again from its own rate in the job, at most
# SIZINGS times.
LIMIT_MINUTES = 1
LONG_RUN_S = 150.0
CALIBRATION_S = 4.0
SIZINGS = 3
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
    """The study configs of the tests (config/test.yaml at its T0 = 0.8 alone, 4 runs, with
    runs off its grid: an MPI run, a run with a bad time step, and long runs with frequent
    checkpoints, each in a config of its own) and their paths."""

    def __init__(self, root: Path) -> None:
        base = _base()
        base["grid"]["T0"] = [max(base["grid"]["T0"])]
        self.root = root
        self.mpi_T0, self.bad_T0 = (_off_grid_T0(base, k) for k in (1, 2))
        overrides = [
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

    def long_T0(self, sizing: int) -> float:
        """The T0 of the long run of the given sizing (each sizing a run of its own)."""
        return round(_off_grid_T0(self.base, 3) - 0.001 * sizing, 4)

    def long(self, sizing: int, t_max: float) -> Path:
        """The study config with the long run of ``sizing`` (to ``t_max``, with its output
        and checkpoints often)."""
        T0 = self.long_T0(sizing)
        override = {
            "match": {"T0": T0, "thermostat": "none"},
            "run": {
                "time": {"t_max": t_max},
                "output": {"interval": 1.0},
                "checkpoint": {"interval_wall_s": 5.0},
            },
        }
        path = self.root / f"long_{sizing}.yaml"
        path.write_text(
            yaml.safe_dump({**self.base, "overrides": [*self.base["overrides"], override]})
        )
        return path

    def glass(self) -> str:
        """The study's glass (rules/glass.smk)."""
        res, seed = self.base["resolution"], self.base["seeds"][0]
        return (
            f"results/glass/L~{_fmt(res.get('box_length', 1.0))}/N~{res['n_particles']}"
            f"/ngb~{res['n_ngb']}/seed~{seed}/glass.nc"
        )

    def run(self, T0: float) -> str:
        return f"results/runs/{_run_dir(self.base, T0)}/run.nc"

    def log(self, T0: float) -> str:
        return f"results/logs/runs/{_run_dir(self.base, T0)}/run.log"

    def runs(self, work: Path) -> list[Path]:
        """The run files of the study's grid (not the runs off it)."""
        on = {f"T0~{_fmt(t)}" for t in self.base["grid"]["T0"]}
        return sorted(
            p.relative_to(work)
            for p in (work / "results" / "runs").rglob("run.nc")
            if on & set(p.parts)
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
    proc = _snakemake(work, study.serial, STUDY, "--cores", "2", slurm=False)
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
    """The same study and its MPI run, run locally (the reference), beside the cluster's
    jobs: much of a SLURM job's time is waiting (for the scheduler, for the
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


def _time_rate(config: Path, glass: Path) -> float:
    """Simulated time per second of wall time of the run of ``config`` from ``glass``, over
    its first CALIBRATION_S of wall time on one thread, as in the run's job (threads.run).
    The run config's own threads (0: every core) would time another run: on a machine
    busy with other work, two threads' barriers can make it many times slower."""
    from spinodal.run.simulation import Simulation

    sim = Simulation(config, glass, threads=1, distributed=False)
    start = time.perf_counter()
    while (wall := time.perf_counter() - start) < CALIBRATION_S:
        sim.advance(sim.time + 0.25)
    return sim.time / wall


def _rate_in_log(text: str) -> float:
    """Simulated time per second of wall time of a run that ended (its log's last line)."""
    t, wall = re.findall(r"\[run\] done: .* \(t = (\S+), \d+ steps, (\S+) s\)", text)[-1]
    return float(t) / float(wall)


def _killed_long_run(
    work: Path, ref: Path, study: Study, sizing: int, rate: float
) -> tuple[Future[subprocess.CompletedProcess[str]], Path, float | None]:
    """The long run of ``sizing``, LONG_RUN_S at ``rate``, started locally in ``ref`` (the
    uninterrupted reference) and as a job of LIMIT_MINUTES on the cluster in ``work``.
    Returns the reference's future, the config, and None when the job was killed at its
    limit, else the run's rate in the job (it ended before the kill)."""
    T0 = study.long_T0(sizing)
    config = study.long(sizing, float(max(1, math.ceil(rate * LONG_RUN_S))))
    run, log = study.run(T0), work / study.log(T0)
    pool = ThreadPoolExecutor(max_workers=1)
    reference = pool.submit(_snakemake, ref, config, run, "--cores", "1", slurm=False)
    pool.shutdown(wait=False)
    proc = _snakemake(work, config, run, "--set-resources", f"run:runtime={LIMIT_MINUTES}")
    text = log.read_text()
    assert "[run] resuming" not in text, text
    if "[run] done:" in text:  # ended inside the job: killed late or not at all
        return reference, config, _rate_in_log(text)
    assert proc.returncode != 0 and "TIMEOUT" in proc.stdout + proc.stderr, proc.stderr
    assert _jobs_of(_sacct(), T0)[-1]["State"] == "TIMEOUT"
    assert (work / (run + ".checkpoint.npz")).is_file(), text
    return reference, config, None


def test_time_limit_then_resume(local: Future[Path], on_slurm: Path, study: Study) -> None:
    """A run longer than its time limit is killed (TIMEOUT) after writing its checkpoint;
    the rerun resumes from the checkpoint and finishes, and the run file is the
    uninterrupted run's, bit for bit."""
    ref = local.result(timeout=TIMEOUT_S)
    grid_pt = study.run(max(study.base["grid"]["T0"])).replace("run.nc", "config.yaml")
    rate = _time_rate(on_slurm / grid_pt, on_slurm / study.glass())
    for sizing in range(SIZINGS):
        reference, config, rate_in_job = _killed_long_run(on_slurm, ref, study, sizing, rate)
        if rate_in_job is None:
            break
        reference.result(timeout=TIMEOUT_S)
        rate = rate_in_job
    else:
        pytest.fail(f"the long run ended inside its first job {SIZINGS} times")
    T0 = study.long_T0(sizing)
    run, log = study.run(T0), on_slurm / study.log(T0)
    proc = _snakemake(on_slurm, config, run)  # the profile's 10 minutes
    assert proc.returncode == 0, proc.stdout + proc.stderr
    text = log.read_text()
    resumed = re.findall(r"\[run\] resuming .* at t = (\S+)", text)
    assert len(resumed) == 1 and float(resumed[0]) > 0, f"not resumed from its checkpoint:\n{text}"
    states = [j["State"] for j in _jobs_of(_sacct(), T0)]
    assert states == ["TIMEOUT", "COMPLETED"], states
    assert not (on_slurm / (run + ".checkpoint.npz")).exists()
    done = reference.result(timeout=TIMEOUT_S)
    assert done.returncode == 0, done.stdout + done.stderr
    _assert_same_data(ref / run, on_slurm / run)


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
