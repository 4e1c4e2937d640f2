"""Faults: a full disk, a read-only output directory, two processes on
one output, SIGKILL in the middle of a checkpoint write, an interrupted Snakemake study.

A real full disk and a real read-only directory need a mount: as root the tests mount a
small tmpfs in a private mount namespace (``unshare -m``, gone with the process); they are
skipped where that is not permitted (as another user the read-only test uses chmod). The
same faults are also injected in-process (a writer raising ENOSPC part-way), which runs
everywhere. Small scenes (400 particles, runs of about a second).
"""

from __future__ import annotations

import errno
import json
import os
import shutil
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import numpy as np
import pytest
import xarray as xr
import yaml

import spinodal
from spinodal.cli.main import main as cli_main
from spinodal.ic.files import read_initial_conditions, write_initial_conditions
from spinodal.ic.glass import make_glass
from spinodal.io import run_file
from spinodal.run.checkpoint import checkpoint_path
from spinodal.run.driver import Run
from spinodal.run.outputs import OutputBusy

N, NGB = 400, 40
REPO = Path(__file__).resolve().parents[2]
PHYSICS = ("xi_l", "mu_l", "rho_l", "T_mean", "E_tot", "E_bath", "rho_max", "step")


CONFIG = {
    "sph": {"n_ngb": NGB},
    "thermostat": {"kind": "timescale", "T0": 0.8, "tau": 0.05},
    "quench": {"T0": 0.8},
    "time": {"dt_max": 5e-4, "t_max": 0.5},
    "output": {"interval": 0.05, "snapshots": [0.25, 0.5]},
    "checkpoint": {"interval_wall_s": 0.05},
    "threads": 1,
}


@pytest.fixture(scope="module")
def scene(tmp_path_factory: pytest.TempPathFactory) -> dict[str, Path]:
    """A glass, the run configuration and the uninterrupted run to compare with."""
    root = tmp_path_factory.mktemp("faults")
    glass = root / "glass.nc"
    write_initial_conditions(glass, make_glass(N, seed=4, n_ngb=NGB, threads=2, sph_rounds=5).ic)
    config = root / "config.yaml"
    config.write_text(yaml.safe_dump(CONFIG))
    reference = root / "reference.nc"
    Run(CONFIG, glass, reference).execute()
    return {"glass": glass, "config": config, "reference": reference}


def _env() -> dict[str, str]:
    """Child processes (and Snakemake's jobs) use this interpreter and this package."""
    env = dict(os.environ)
    root = str(Path(spinodal.__file__).resolve().parent.parent)
    env["PYTHONPATH"] = os.pathsep.join(p for p in (root, env.get("PYTHONPATH")) if p)
    env["PATH"] = os.pathsep.join([str(Path(sys.executable).parent), env.get("PATH", "")])
    return env


def assert_same_run(a_path: Path, b_path: Path) -> None:
    """Every physics variable of two run files equal to the bit."""
    with xr.open_dataset(a_path) as a, xr.open_dataset(b_path) as b:
        for name in PHYSICS:
            np.testing.assert_array_equal(a[name].values, b[name].values, err_msg=name)
        np.testing.assert_array_equal(a.density_histogram.values, b.density_histogram.values)
        np.testing.assert_array_equal(a.pos.values, b.pos.values)


def _leftovers(out: Path) -> list[str]:
    """Files of this output other than the run file itself."""
    return sorted(p.name for p in out.parent.iterdir() if out.name in p.name and p != out)


# --------------------------------------------------------------------------------------
# SIGKILL in the middle of a checkpoint write; two processes on one output

# Runs `spinodal run` with numpy.savez replaced by one that, once a checkpoint exists,
# writes half of the next checkpoint, says so and sleeps (argv[1] seconds) before writing
# the rest, once: a process caught in the middle of a checkpoint write, without any test
# hook in the package.
_HALF_WRITE = textwrap.dedent(
    """
    import io, sys, time
    from pathlib import Path
    import numpy as np
    from spinodal.cli.main import main
    from spinodal.run.checkpoint import checkpoint_path

    pause, args = float(sys.argv[1]), sys.argv[2:]
    out = args[args.index("--out") + 1]
    real = np.savez
    paused = []

    def savez(f, **arrays):
        if paused or not checkpoint_path(Path(out)).exists():
            return real(f, **arrays)
        paused.append(True)
        buf = io.BytesIO()
        real(buf, **arrays)
        data = buf.getvalue()
        f.write(data[: len(data) // 2])
        f.flush()
        print("[test] half-way through a checkpoint write", file=sys.stderr, flush=True)
        time.sleep(pause)
        f.write(data[len(data) // 2 :])

    np.savez = savez
    sys.exit(main(args))
    """
)


def _start_half_write(scene: dict[str, Path], out: Path, pause: float, log: Path):
    cmd = [sys.executable, "-c", _HALF_WRITE, str(pause), "run", str(scene["config"])]
    cmd += ["--ic", str(scene["glass"]), "--out", str(out)]
    with open(log, "w") as err:
        proc = subprocess.Popen(cmd, stderr=err, env=_env())  # noqa: S603
    deadline = time.time() + 120
    while "half-way" not in log.read_text():
        assert proc.poll() is None, log.read_text()
        assert time.time() < deadline, "the run never reached its second checkpoint"
        time.sleep(0.02)
    return proc


def test_sigkill_during_a_checkpoint_write_resumes_from_the_last_one(
    scene: dict[str, Path], tmp_path: Path
) -> None:
    out = tmp_path / "run.nc"
    proc = _start_half_write(scene, out, pause=60.0, log=tmp_path / "killed.log")
    proc.kill()  # SIGKILL, half-way through writing the second checkpoint
    proc.wait(timeout=30)
    assert not out.exists()
    # What it left: the complete first checkpoint, the half-written temporary file and a
    # lock file nobody holds (the kernel dropped the flock with the process).
    left = _leftovers(out)
    assert "run.nc.checkpoint.npz" in left and "run.nc.lock" in left
    assert any(name.startswith(".run.nc.checkpoint.npz.partial-") for name in left), left
    with np.load(checkpoint_path(out)) as z:
        t_checkpoint = float(z["engine/time"])
    assert 0 < t_checkpoint < CONFIG["time"]["t_max"]

    resumed = subprocess.run(  # noqa: S603
        [sys.executable, "-m", "spinodal.cli", "run", str(scene["config"]), "--ic"]
        + [str(scene["glass"]), "--out", str(out)],
        capture_output=True,
        text=True,
        timeout=300,
        env=_env(),
    )
    assert resumed.returncode == 0, resumed.stderr
    assert f"resuming {out} at t = {t_checkpoint:.6g}" in resumed.stderr
    assert _leftovers(out) == []  # checkpoint, partial file and lock all gone
    assert_same_run(scene["reference"], out)


def test_a_second_process_on_the_same_output_refuses(
    scene: dict[str, Path], tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "run.nc"
    first = _start_half_write(scene, out, pause=3.0, log=tmp_path / "first.log")
    # The first process is inside a checkpoint write, holding the lock.
    with pytest.raises(OutputBusy, match=f"pid {first.pid} on"):
        Run(CONFIG, scene["glass"], out).execute()
    argv = ["run", str(scene["config"]), "--ic", str(scene["glass"]), "--out", str(out)]
    assert cli_main(argv) == 2
    err = capsys.readouterr().err
    assert err.startswith(f"spinodal run: error: {out}: another process is writing this output")
    assert len(err.strip().splitlines()) == 1
    assert first.wait(timeout=300) == 0, (tmp_path / "first.log").read_text()
    # The first run, undisturbed, gives the uninterrupted result.
    assert _leftovers(out) == []
    assert_same_run(scene["reference"], out)


# --------------------------------------------------------------------------------------
# No space left on the device, injected in-process


def _enospc() -> OSError:
    return OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))


def test_full_disk_during_a_checkpoint_keeps_the_previous_one(
    scene: dict[str, Path], tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    out = tmp_path / "run.nc"
    real = np.savez
    saved: list[bytes] = []

    def savez(f, **arrays) -> None:
        if saved:  # the second checkpoint: half of it, then the disk is full
            f.write(b"PK\x03\x04" + b"\0" * 1000)
            raise _enospc()
        real(f, **arrays)
        f.flush()
        saved.append(Path(f.name).read_bytes())

    monkeypatch.setattr(np, "savez", savez)
    log = tmp_path / "log.txt"
    with open(log, "w") as fh, pytest.raises(OSError, match="no space left on the device") as info:
        Run(CONFIG, scene["glass"], out, log=fh).execute()
    assert info.value.errno == errno.ENOSPC
    assert f"{checkpoint_path(out)}: writing failed" in str(info.value)
    assert f"{checkpoint_path(out)} is unchanged" in str(info.value)
    assert checkpoint_path(out).read_bytes() == saved[0]  # the previous checkpoint survives
    assert _leftovers(out) == ["run.nc.checkpoint.npz"]  # no partial file, lock released

    monkeypatch.setattr(np, "savez", real)  # space returns
    with open(log, "w") as fh:
        Run(CONFIG, scene["glass"], out, log=fh).execute()
    assert "resuming" in log.read_text()
    assert _leftovers(out) == []
    assert_same_run(scene["reference"], out)


def test_full_disk_during_the_run_file_keeps_the_finished_state(
    scene: dict[str, Path], tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    out = tmp_path / "run.nc"
    out.write_bytes(b"an older run file")  # an earlier result must not be clobbered
    real = run_file.write_variable
    calls = [0]

    def write_variable(*args, **kwargs) -> None:
        calls[0] += 1
        if calls[0] == 6:  # part-way through the run file
            raise _enospc()
        real(*args, **kwargs)

    monkeypatch.setattr(run_file, "write_variable", write_variable)
    log = tmp_path / "log.txt"
    # No periodic checkpoint: what is left is the state written when the run file failed.
    config = {**CONFIG, "checkpoint": {"interval_wall_s": 600.0}}
    with open(log, "w") as fh, pytest.raises(OSError, match="no space left on the device") as info:
        Run(config, scene["glass"], out, log=fh).execute()
    assert f"{out}: writing failed" in str(info.value) and f"{out} is unchanged" in str(info.value)
    assert out.read_bytes() == b"an older run file"
    assert _leftovers(out) == ["run.nc.checkpoint.npz"]  # the finished state, kept
    with np.load(checkpoint_path(out)) as z:
        assert float(z["engine/time"]) == pytest.approx(CONFIG["time"]["t_max"])

    monkeypatch.setattr(run_file, "write_variable", real)  # space returns
    with open(log, "w") as fh:
        Run(config, scene["glass"], out, log=fh).execute()
    assert "resuming" in log.read_text() and "t = 0.5" in log.read_text()
    assert _leftovers(out) == []
    assert_same_run(scene["reference"], out)


# --------------------------------------------------------------------------------------
# A real full disk and a real read-only directory (a tmpfs in a private mount namespace)


def _mount_namespace_available() -> bool:
    if shutil.which("unshare") is None or shutil.which("mount") is None:
        return False
    probe = (
        "d=$(mktemp -d) && mount -t tmpfs -o size=64k none $d && umount $d; "
        "rc=$?; rmdir $d; exit $rc"
    )
    try:
        proc = subprocess.run(  # noqa: S603
            ["unshare", "-m", "sh", "-c", probe],  # noqa: S607
            capture_output=True,
            timeout=30,
        )
    except (OSError, subprocess.SubprocessError):
        return False
    return proc.returncode == 0


needs_mount = pytest.mark.skipif(
    not _mount_namespace_available(), reason="mounting a tmpfs (unshare -m) is not permitted here"
)


def _in_mount_namespace(script: str, *args: str) -> dict:
    """Run a Python script in a private mount namespace; it prints one JSON line."""
    proc = subprocess.run(  # noqa: S603
        ["unshare", "-m", sys.executable, "-c", textwrap.dedent(script), *args],  # noqa: S607
        capture_output=True,
        text=True,
        timeout=600,
        env=_env(),
    )
    assert proc.returncode == 0, proc.stdout + proc.stderr
    return json.loads(proc.stdout.strip().splitlines()[-1])


_FULL_DISK = """
    import json, os, subprocess, sys, time
    from pathlib import Path
    import numpy as np

    config, glass, disk, keep = sys.argv[1:]
    disk = Path(disk)
    disk.mkdir()
    subprocess.run(["mount", "-t", "tmpfs", "-o", "size=4m", "none", str(disk)], check=True)
    out, ckpt = disk / "run.nc", disk / "run.nc.checkpoint.npz"
    cmd = [sys.executable, "-m", "spinodal.cli", "run", config, "--ic", glass, "--out", str(out)]
    run = subprocess.Popen(cmd, stderr=subprocess.PIPE, text=True)
    while not ckpt.exists() and run.poll() is None:
        time.sleep(0.005)
    # The disk fills up behind the run's back.
    with open(disk / "filler", "wb") as f:
        try:
            while True:
                f.write(b"x" * 65536)
                f.flush()
        except OSError:
            pass
    first_err = run.communicate()[1]
    result = {"first_rc": run.returncode, "first_err": first_err.strip().splitlines()[-1]}
    try:
        with np.load(ckpt) as z:
            result["checkpoint_t"] = float(z["engine/time"])
    except Exception as exc:
        result["checkpoint_t"] = repr(exc)
    result["left_full"] = sorted(p.name for p in disk.iterdir())
    # The netCDF writer on the full disk, directly.
    from spinodal.io.run_file import write_run_file
    try:
        write_run_file(disk / "other.nc", times=np.arange(3.0), diagnostics={},
                       histogram_edges=np.linspace(0, 2, 3), histograms=np.zeros((3, 2)),
                       snapshot_times=np.array([1.0]),
                       snapshots={"pos": np.random.rand(1, 50000, 3)}, attrs={})
        result["netcdf_err"] = "no error"
    except Exception as exc:
        result["netcdf_err"] = f"{type(exc).__name__}: {exc}"
    (disk / "filler").unlink()  # space returns
    second = subprocess.run(cmd, capture_output=True, text=True)
    result.update(second_rc=second.returncode, second_err=second.stderr)
    result["left_after"] = sorted(p.name for p in disk.iterdir())
    if out.exists():
        Path(keep).write_bytes(out.read_bytes())
    print(json.dumps(result))
"""


@needs_mount
def test_full_disk_for_real(scene: dict[str, Path], tmp_path: Path) -> None:
    keep = tmp_path / "resumed.nc"
    r = _in_mount_namespace(
        _FULL_DISK, str(scene["config"]), str(scene["glass"]), str(tmp_path / "disk"), str(keep)
    )
    disk = tmp_path / "disk"
    assert r["first_rc"] == 2, r
    assert r["first_err"].startswith(f"spinodal run: error: {disk}/run.nc"), r
    assert "writing failed (no space left on the device" in r["first_err"], r
    assert "is unchanged" in r["first_err"], r
    assert isinstance(r["checkpoint_t"], float) and r["checkpoint_t"] > 0, r  # it survived
    assert [n for n in r["left_full"] if "partial" in n or n == "run.nc"] == [], r
    assert r["netcdf_err"].startswith(f"OSError: {disk}/other.nc: writing failed (no space"), r
    assert r["second_rc"] == 0 and "resuming" in r["second_err"], r
    assert r["left_after"] == ["run.nc"], r
    assert_same_run(scene["reference"], keep)


_READ_ONLY = """
    import json, subprocess, sys, time
    from pathlib import Path

    config, glass, ro = sys.argv[1:]
    Path(ro).mkdir()
    subprocess.run(["mount", "-t", "tmpfs", "-o", "ro,size=1m", "none", ro], check=True)
    result = {}
    for name, cmd in {
        "run": ["run", config, "--ic", glass, "--out", f"{ro}/sub/run.nc"],
        "run_here": ["run", config, "--ic", glass, "--out", f"{ro}/run.nc"],
        "glass": ["glass", "--n", "4000", "--seed", "1", "--out", f"{ro}/glass.nc"],
    }.items():
        start = time.perf_counter()
        proc = subprocess.run([sys.executable, "-m", "spinodal.cli", *cmd],
                              capture_output=True, text=True)
        result[name] = [proc.returncode, proc.stderr, time.perf_counter() - start]
    print(json.dumps(result))
"""


def _check_read_only_refusals(result: dict, ro: Path) -> None:
    for name in ("run", "run_here", "glass"):
        rc, err, _ = result[name]
        assert rc == 2, (name, err)
        assert len(err.strip().splitlines()) == 1 and "Traceback" not in err, (name, err)
    assert "cannot create the output directory" in result["run"][1]
    assert f"{ro}/run.nc: the output directory {ro} is not writable" in result["run_here"][1]
    assert f"{ro}/glass.nc: the output directory {ro} is not writable" in result["glass"][1]
    # Before any work: a glass of 4000 particles takes far longer than its refusal.
    assert result["glass"][2] < 15


@needs_mount
def test_read_only_output_directory_is_refused(scene: dict[str, Path], tmp_path: Path) -> None:
    ro = tmp_path / "ro"
    result = _in_mount_namespace(_READ_ONLY, str(scene["config"]), str(scene["glass"]), str(ro))
    _check_read_only_refusals(result, ro)
    for name in ("run", "run_here"):
        assert "(Read-only file system)" in result[name][1]


@pytest.mark.skipif(os.geteuid() == 0, reason="root writes into a chmod 0555 directory")
def test_read_only_output_directory_is_refused_chmod(
    scene: dict[str, Path], tmp_path: Path
) -> None:
    ro = tmp_path / "ro"
    ro.mkdir()
    ro.chmod(0o555)
    try:
        result = {}
        for name, cmd in {
            "run": ["run", str(scene["config"]), "--ic", str(scene["glass"])]
            + ["--out", f"{ro}/sub/run.nc"],
            "run_here": ["run", str(scene["config"]), "--ic", str(scene["glass"])]
            + ["--out", f"{ro}/run.nc"],
            "glass": ["glass", "--n", "4000", "--seed", "1", "--out", f"{ro}/glass.nc"],
        }.items():
            start = time.perf_counter()
            proc = subprocess.run(  # noqa: S603
                [sys.executable, "-m", "spinodal.cli", *cmd],
                capture_output=True,
                text=True,
                env=_env(),
            )
            result[name] = [proc.returncode, proc.stderr, time.perf_counter() - start]
        _check_read_only_refusals(result, ro)
    finally:
        ro.chmod(0o755)


# --------------------------------------------------------------------------------------
# A Snakemake study interrupted mid-way and started again

# The parts of study.nc that are not physics: wall-clock times, and the run attributes
# (which hold them, with the host and creation time).
NOT_PHYSICS = ("wall_time", "wall_time_s", "cpu_time_s", "run_attrs")


def _snakemake(workdir: Path, configfile: Path, *args: str) -> list[str]:
    return [
        sys.executable, "-m", "snakemake", "--snakefile", str(REPO / "workflow" / "Snakefile"),
        "--directory", str(workdir), "--configfile", str(configfile), "--cores", "2", *args,
    ]  # fmt: skip


@pytest.fixture(scope="module")
def small_study(tmp_path_factory: pytest.TempPathFactory) -> dict[str, Path]:
    """Two runs (ST and one tau at T0 = 0.8) of the tiny study, run without interruption.

    (T0 = 0.8, not deeper: at N = 500, N_ngb = 40 a quench to 0.6-0.7 stops with T < 0 for
    a few glasses in ten; which ones depends on the round-off of the glass. This test is
    about resuming, not that limit.)"""
    root = tmp_path_factory.mktemp("small_study")
    config = yaml.safe_load((REPO / "config" / "test.yaml").read_text())
    config["grid"] = {"T0": [0.8], "tau": [1e-4], "pt": False, "st": True}
    config["resolution"]["t_max"] = 1.5  # 31 output times: enough to stop in between
    config["run"] = {"checkpoint": {"interval_wall_s": 0.1}}  # something to resume from
    path = root / "study.yaml"
    path.write_text(yaml.safe_dump(config))
    reference = root / "reference"
    proc = subprocess.run(  # noqa: S603
        _snakemake(reference, path, "results/study.nc"),
        capture_output=True,
        text=True,
        timeout=600,
        env=_env(),
    )
    assert proc.returncode == 0, proc.stdout[-3000:] + proc.stderr[-3000:]
    return {"config": path, "study": reference / "results" / "study.nc"}


def _assert_no_incomplete_output(results: Path, t_points: int) -> None:
    """Every file at an output's path is complete; temporary files are hidden."""
    for glass in results.rglob("glass.nc"):
        assert read_initial_conditions(glass).n == 500
    for run in results.rglob("run.nc"):
        with xr.open_dataset(run) as ds:
            assert ds.sizes["t"] == t_points, run
    assert not (results / "study.nc").exists()


@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGKILL], ids=["SIGINT", "SIGKILL"])
def test_interrupted_study_finishes_like_an_uninterrupted_one(
    small_study: dict[str, Path], tmp_path: Path, sig: signal.Signals
) -> None:
    """Ctrl-C (SIGINT to the whole process group) and a crash (SIGKILL to all of it)
    while the runs are going; started again, the study ends with the same physics."""
    workdir = tmp_path / "study"
    results = workdir / "results"
    cmd = _snakemake(workdir, small_study["config"], "results/study.nc")
    with open(tmp_path / "first.log", "w") as log:
        first = subprocess.Popen(  # noqa: S603
            cmd, stdout=log, stderr=subprocess.STDOUT, env=_env(), start_new_session=True
        )
    deadline = time.time() + 300
    while not list(results.glob("runs/**/run.nc.checkpoint.npz")):
        assert first.poll() is None, "the study finished before it could be interrupted"
        assert time.time() < deadline
        time.sleep(0.005)
    os.killpg(first.pid, sig)  # Snakemake and every job it started
    first.wait(timeout=120)
    assert first.returncode != 0
    _assert_no_incomplete_output(results, t_points=31)

    again = subprocess.run(cmd, capture_output=True, text=True, timeout=600, env=_env())  # noqa: S603
    if sig == signal.SIGKILL:
        # Snakemake's own lock outlives a killed Snakemake: it says so and how to go on.
        assert again.returncode != 0 and "--unlock" in again.stdout + again.stderr
        unlock = subprocess.run(  # noqa: S603
            _snakemake(workdir, small_study["config"], "--unlock"),
            capture_output=True,
            text=True,
            timeout=120,
            env=_env(),
        )
        assert unlock.returncode == 0, unlock.stderr
        again = subprocess.run(cmd, capture_output=True, text=True, timeout=600, env=_env())  # noqa: S603
    assert again.returncode == 0, again.stdout[-3000:] + again.stderr[-3000:]
    logs = [p.read_text() for p in (results / "logs" / "runs").rglob("run.log")]
    assert any("[run] resuming" in text for text in logs), logs
    leftovers = [
        p.name for p in results.rglob("*") if p.name.startswith(".") or "run.nc." in p.name
    ]
    assert leftovers == []  # no checkpoint, lock or partial file left
    with xr.open_dataset(small_study["study"]) as ref, xr.open_dataset(results / "study.nc") as got:
        assert set(ref.data_vars) == set(got.data_vars)
        for name in ref.data_vars:
            if name not in NOT_PHYSICS:
                xr.testing.assert_identical(ref[name], got[name])
