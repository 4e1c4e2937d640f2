"""One run across MPI ranks (docs/mpi.md), through the command line.

`mpirun -n R spinodal run` must write the run file a serial run writes (diagnostics and
snapshots at round-off), on 2 and 3 ranks (oversubscribed: the CI machine may have fewer
cores), and a killed run must resume from its checkpoint on another number of ranks
(2 -> 3, 3 -> serial, serial -> 2).
The engine's own comparison, step by step, is the ctest test_mpi_step.
"""

from __future__ import annotations

import fcntl
import json
import os
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
import xarray as xr
import yaml

from spinodal import _engine
from spinodal.ic.files import write_initial_conditions
from spinodal.ic.glass import make_glass
from spinodal.run.checkpoint import checkpoint_path
from spinodal.run.outputs import lock_path

MPIRUN = shutil.which("mpirun", path=str(Path(sys.executable).parent)) or shutil.which("mpirun")
pytestmark = pytest.mark.skipif(
    MPIRUN is None or not _engine.build_info().get("mpi", False),
    reason="needs mpirun and an engine built with SPINODAL_MPI",
)

N = 600
NGB = 50
# Everything but the wall time, the momentum (zero up to round-off: compared absolutely)
# and E_bath (a difference of internal energies: compared against E_int).
EXACT_KEYS = ("step", "N_l", "N_v", "ids", "mass", "density_histogram", "rho_bin_edges")


@pytest.fixture(scope="module")
def glass_file(tmp_path_factory: pytest.TempPathFactory) -> Path:
    path = tmp_path_factory.mktemp("glass") / "glass.nc"
    write_initial_conditions(path, make_glass(N, seed=11, n_ngb=NGB, threads=1, sph_rounds=20).ic)
    return path


def _config(tmp_path: Path, **sections: dict) -> Path:
    cfg = {
        "sph": {"n_ngb": NGB},
        "thermostat": {"kind": "timescale", "T0": 0.8, "tau": 0.05},
        "quench": {"T0": 0.8},
        "time": {"dt_max": 2e-3, "t_max": 0.1},
        "output": {"interval": 0.02, "snapshots": [0.04, 0.1]},
        "conduction": {"integrator": "explicit"},
        "threads": 1,
    }
    cfg.update(sections)
    path = tmp_path / "cfg.yaml"
    path.write_text(yaml.safe_dump(cfg))
    return path


def _command(ranks: int, cfg: Path, ic: Path, out: Path) -> list[str]:
    run = [sys.executable, "-m", "spinodal.cli", "run", str(cfg), "--ic", str(ic)]
    run += ["--out", str(out)]
    if ranks == 1:
        return run
    return [MPIRUN, "-n", str(ranks), "--oversubscribe", *run]


def _env(tmp: Path) -> dict[str, str]:
    env = dict(os.environ)
    # Open MPI refuses root (containers, CI) unless told; one thread per rank.
    env.update(OMPI_ALLOW_RUN_AS_ROOT="1", OMPI_ALLOW_RUN_AS_ROOT_CONFIRM="1", OMP_NUM_THREADS="1")
    # mpirun's session directory, $TMPDIR/ompi.<pid>, in the test's own directory. A killed
    # mpirun leaves its directory behind; a later mpirun given the same pid then fails with
    # "The PMIx server's listener thread failed to start" (reproduced by copying a stale
    # directory to the next pids; it failed CI once, with 93 stale ones in /tmp).
    session = tmp / "mpi_session"
    session.mkdir(exist_ok=True)
    env["TMPDIR"] = str(session)
    return env


def _run(ranks: int, cfg: Path, ic: Path, out: Path) -> str:
    proc = subprocess.run(
        _command(ranks, cfg, ic, out),
        capture_output=True,
        text=True,
        env=_env(out.parent),
        timeout=300,
    )
    assert proc.returncode == 0, proc.stderr
    return proc.stderr


def _largest_differences(a: xr.Dataset, b: xr.Dataset) -> dict[str, float]:
    """Largest difference of every variable relative to its largest |value|, after checking
    what must be identical."""
    out = {}
    for name in a.data_vars:
        x, y = a[name].values, b[name].values
        assert x.shape == y.shape, name
        if name in EXACT_KEYS:
            np.testing.assert_array_equal(x, y, err_msg=name)
        elif name == "pos":
            d = x - y
            out[name] = float(np.max(np.abs(d - np.round(d))))  # periodic, box 1
        elif name == "momentum":
            # Against M |v|_rms = sqrt(2 M E_kin): the scale of what cancels.
            scale = np.sqrt(2.0 * float(a.mass.values.sum()) * float(a.E_kin.values.max()))
            out[name] = float(np.max(np.abs(x - y))) / scale
        elif name == "E_bath":
            out[name] = float(np.max(np.abs(x - y)) / np.max(np.abs(a.E_int.values)))
        elif name != "wall_time":
            np.testing.assert_array_equal(np.isnan(x), np.isnan(y), err_msg=name)
            if np.isfinite(x).any():
                d = float(np.nanmax(np.abs(x - y)))
                scale = float(np.nanmax(np.abs(x)))
                out[name] = d / scale if scale > 0 else d
    return out


@pytest.mark.parametrize(("ranks", "integrator"), [(2, "explicit"), (3, "explicit"), (2, "rkl2")])
def test_mpi_run_writes_the_serial_run_file(
    glass_file: Path, tmp_path: Path, ranks: int, integrator: str
) -> None:
    # RKL2 (conduction.hpp) across ranks: every stage exchanges the ghosts' energies; a
    # strong conduction makes each step take several stages.
    kappa0 = 2.0 if integrator == "rkl2" else 0.05
    cfg = _config(tmp_path, conduction={"integrator": integrator, "kappa0": kappa0})
    serial, dist = tmp_path / "serial.nc", tmp_path / f"mpi{ranks}.nc"
    _run(1, cfg, glass_file, serial)
    err = _run(ranks, cfg, glass_file, dist)
    assert f"{ranks} MPI ranks" in err
    a, b = xr.open_dataset(serial), xr.open_dataset(dist)
    assert int(b.attrs["ranks"]) == ranks and int(a.attrs["ranks"]) == 1
    assert int(b.attrs["n_particles"]) == N
    diffs = _largest_differences(a, b)
    worst = max(diffs, key=diffs.get)
    print(f"{ranks} ranks: largest relative difference {diffs[worst]:.3g} ({worst})")
    assert diffs[worst] < 1e-10, diffs


def test_mpi_run_on_3_and_4_ranks_writes_the_serial_run_file(
    glass_file: Path, tmp_path: Path
) -> None:
    """On 3 and 4 ranks (the halo over a neighbour graph that need not hold every rank):
    the serial run file, and the two runs agree with each other as closely."""
    cfg = _config(tmp_path)
    serial = tmp_path / "serial.nc"
    _run(1, cfg, glass_file, serial)
    a = xr.open_dataset(serial)
    runs = {}
    for ranks in (3, 4):
        runs[ranks] = tmp_path / f"mpi{ranks}.nc"
        assert f"{ranks} MPI ranks" in _run(ranks, cfg, glass_file, runs[ranks])
        b = xr.open_dataset(runs[ranks])
        assert int(b.attrs["ranks"]) == ranks and int(b.attrs["n_particles"]) == N
        diffs = _largest_differences(a, b)
        worst = max(diffs, key=diffs.get)
        print(f"{ranks} ranks: largest relative difference {diffs[worst]:.3g} ({worst})")
        assert diffs[worst] < 1e-10, diffs
    diffs = _largest_differences(xr.open_dataset(runs[3]), xr.open_dataset(runs[4]))
    assert max(diffs.values()) < 1e-10, diffs


def test_mpi_run_is_the_same_bits_on_1_and_2_threads_per_rank(
    glass_file: Path, tmp_path: Path
) -> None:
    """On a fixed number of ranks the threads per rank change no bit of the run file
    (every rank sums its pairs in slots; docs/mpi.md, bits across ranks)."""
    files = []
    for threads in (1, 2):
        d = tmp_path / f"threads{threads}"
        d.mkdir()
        cfg = _config(d, threads=threads, conduction={"integrator": "rkl2", "kappa0": 2.0})
        _run(2, cfg, glass_file, d / "run.nc")
        files.append(xr.load_dataset(d / "run.nc"))
    a, b = files
    assert int(b.attrs["threads"]) == 2 and int(b.attrs["ranks"]) == 2
    same = [k for k in a.variables if a[k].values.tobytes() == b[k].values.tobytes()]
    assert sorted(set(a.variables) - set(same)) == ["wall_time"]


def test_mpi_quench_to_t1_agrees_within_the_glass_seed_spread(
    glass_file: Path, tmp_path: Path
) -> None:
    """The diagnostics of a quench to t = 1 on 2 ranks against the serial run: far closer
    than a second glass seed moves them (the round-off of the decomposition grows over
    the 500 steps, but stays below the physical spread)."""
    other = tmp_path / "glass_seed12.nc"
    write_initial_conditions(other, make_glass(N, seed=12, n_ngb=NGB, threads=1, sph_rounds=20).ic)
    cfg = _config(
        tmp_path,
        thermostat={"kind": "scaling", "T0": 0.6},
        quench={"T0": 0.6},
        time={"dt_max": 2e-3, "t_max": 1.0},
        output={"interval": 0.05, "snapshots": []},
    )
    serial, seed12, dist = tmp_path / "serial.nc", tmp_path / "seed12.nc", tmp_path / "mpi2.nc"
    _run(1, cfg, glass_file, serial)
    _run(1, cfg, other, seed12)
    _run(2, cfg, glass_file, dist)
    a, b, c = (xr.open_dataset(f) for f in (serial, dist, seed12))
    assert float(a.mu_l.max()) > 0.5  # the quench demixes: the diagnostics mean something
    # (T_mean is held at T0 by the scaling thermostat in both.)
    for name in ("mu_l", "xi_l", "xi_v", "rho_l", "rho_v", "E_int", "E_kin"):
        x, y, z = (np.nan_to_num(d[name].values) for d in (a, b, c))
        decomposition, seeds = float(np.max(np.abs(y - x))), float(np.max(np.abs(z - x)))
        print(f"{name}: 2 ranks vs serial {decomposition:.3g}, seed 12 vs seed 11 {seeds:.3g}")
        assert decomposition < 0.01 * seeds, name


def _wait_for_lock_release(out: Path, timeout_s: float = 60.0) -> None:
    deadline = time.time() + timeout_s
    with open(lock_path(out), "a") as f:
        while True:
            try:
                fcntl.flock(f, fcntl.LOCK_EX | fcntl.LOCK_NB)
            except BlockingIOError:
                if time.time() > deadline:
                    message = f"{out}: still locked {timeout_s} s after the kill"
                    raise AssertionError(message) from None
                time.sleep(0.05)
            else:
                fcntl.flock(f, fcntl.LOCK_UN)
                return


def test_killed_mpi_run_resumes_on_other_rank_counts(glass_file: Path, tmp_path: Path) -> None:
    cfg = _config(
        tmp_path,
        time={"dt_max": 5e-4, "t_max": 0.6},
        output={"interval": 0.05, "snapshots": [0.2, 0.4]},
        # Checkpoints often, and a run long enough that one exists well before its end. With
        # t_max = 0.4 and a checkpoint every 0.3 s the test failed once in a fresh clone on
        # a quiet host: no checkpoint after the kill. The likeliest cause is a run that
        # ended before the loop saw its only checkpoint. Not proven; the assertion after
        # the loop now names that case.
        checkpoint={"interval_wall_s": 0.05},
    )
    ref = tmp_path / "ref.nc"
    _run(1, cfg, glass_file, ref)
    results = {}
    for first, second in ((2, 3), (3, 1), (1, 2)):
        out = tmp_path / f"killed_{first}_{second}.nc"
        proc = subprocess.Popen(
            _command(first, cfg, glass_file, out),
            stdout=subprocess.DEVNULL,
            stderr=subprocess.PIPE,
            env=_env(tmp_path),
            start_new_session=True,  # its own process group: kill mpirun and every rank
        )
        deadline = time.time() + 120
        while not checkpoint_path(out).exists() and time.time() < deadline:
            time.sleep(0.01)
        assert proc.poll() is None, "the run ended before it could be killed: make it longer"
        os.killpg(proc.pid, signal.SIGKILL)
        proc.wait(timeout=60)
        # Open MPI starts the ranks through its own daemon, outside mpirun's process group:
        # kill them too, as a scheduler ending the job does (every process of this output),
        # and wait until rank 0's lock on the output is gone.
        subprocess.run(["pkill", "-KILL", "-f", str(out)], check=False)
        _wait_for_lock_release(out)
        assert checkpoint_path(out).exists() and not out.exists()
        err = _run(second, cfg, glass_file, out)
        assert "resuming" in err, err
        assert not checkpoint_path(out).exists()
        diffs = _largest_differences(xr.open_dataset(ref), xr.open_dataset(out))
        worst = max(diffs, key=diffs.get)
        results[(first, second)] = (worst, diffs[worst])
        # 800 steps of a quench: round-off grows, but stays far below any physical scale.
        assert diffs[worst] < 1e-8, (first, second, diffs)
    print("killed on / resumed on: largest relative difference", results)


def test_bench_across_ranks_reports_communication_halo_and_imbalance(tmp_path: Path) -> None:
    cmd = [sys.executable, "-m", "spinodal.cli", "bench", "--n", "1000", "--ngb", "40"]
    cmd += ["--lattice", "--steps", "3", "--ranks", "2"]
    proc = subprocess.run(cmd, capture_output=True, text=True, env=_env(tmp_path), timeout=300)
    assert proc.returncode == 0, proc.stderr
    lines = [line for line in proc.stdout.splitlines() if line.startswith("{")]
    assert len(lines) == 1, proc.stdout  # rank 0 alone prints the record
    rec = json.loads(lines[0])
    assert rec["ranks"] == 2 and rec["N"] == 1000
    assert rec["us_per_particle_step_per_core"] > 0
    # (each rank's own clock: the ranks leave the starting barrier microseconds apart)
    assert 0 <= rec["communication_s_max"] <= 1.01 * rec["wall_s"] + 1e-3
    assert rec["imbalance"] >= 1.0 and rec["particle_imbalance"] >= 1.0
    assert rec["halo_ghosts_per_step"] > 0 and rec["halo_mb_per_step"] > 0
    # Counted volumes: two ranks are each other's one neighbour.
    assert rec["halo_neighbours_max"] == 1 and rec["halo_graph_builds"] >= 1
    assert rec["halo_particles_sent_per_rank_max"] > 0
    assert rec["halo_bytes_sent_per_rank_max"] >= 80 * rec["halo_particles_sent_per_rank_max"]
    assert "communication" in rec["split_us_per_particle_step_wall"]


def test_tiny_workflow_runs_a_simulation_across_ranks(tmp_path: Path) -> None:
    """One run of the tiny study through Snakemake with mpi.ranks = 2 (the path the SLURM
    profile takes, with mpirun as the launcher)."""
    repo = Path(__file__).resolve().parents[2]
    config = yaml.safe_load((repo / "config" / "test.yaml").read_text())
    config["mpi"] = {"ranks": 2, "launcher": "mpirun --oversubscribe"}
    config["resolution"]["t_max"] = 0.2
    path = tmp_path / "study.yaml"
    path.write_text(yaml.safe_dump(config))
    run = "results/runs/L~1/N~500/ngb~40/dt~0.005/sigma~glass/seed~1"
    run += "/T0~0.75/thermostat~none/tau~inf/run.nc"
    cmd = [sys.executable, "-m", "snakemake", "--snakefile", str(repo / "workflow" / "Snakefile")]
    cmd += ["--directory", str(tmp_path), "--configfile", str(path), "--cores", "2", run]
    proc = subprocess.run(
        cmd, cwd=tmp_path, capture_output=True, text=True, env=_env(tmp_path), timeout=600
    )
    assert proc.returncode == 0, proc.stdout + proc.stderr
    ds = xr.open_dataset(tmp_path / run)
    assert int(ds.attrs["ranks"]) == 2 and int(ds.attrs["n_particles"]) == 500
    log = tmp_path / run.replace("results/runs", "results/logs/runs").replace(".nc", ".log")
    assert "2 MPI ranks" in log.read_text()
    # The local mpirun's session directory of its own (beside the run, where Open MPI
    # leaves its ompi.<pid> even after a clean exit) is removed after the run.
    assert not ((tmp_path / run).parent / "mpi_session").exists()
    assert not any(Path(_env(tmp_path)["TMPDIR"]).glob("ompi.*"))
