"""Runs: glass, quench with each thermostat, checkpoint and resume, bad input.

Small scenes (a few hundred particles, N_ngb = 50) so that the file runs in well under a
minute on two cores.
"""

from __future__ import annotations

import time
from pathlib import Path

import numpy as np
import pytest
import xarray as xr
import yaml
from cli_helpers import spinodal_cli, stop_after_checkpoint

from spinodal.config.model import RunConfig
from spinodal.ic.conditions import InitialConditions
from spinodal.ic.files import read_initial_conditions, write_initial_conditions
from spinodal.ic.glass import make_glass
from spinodal.run.checkpoint import Checkpoint, checkpoint_path
from spinodal.run.driver import Run
from spinodal.run.simulation import resolve_config

N_SMALL = 600
NGB = 50


@pytest.fixture(scope="module")
def glass_file(tmp_path_factory: pytest.TempPathFactory) -> Path:
    path = tmp_path_factory.mktemp("glass") / "glass.nc"
    result = make_glass(N_SMALL, seed=11, n_ngb=NGB, threads=2, sph_rounds=20)
    write_initial_conditions(path, result.ic)
    return path


def small_config(**sections: dict) -> dict:
    cfg = {
        "sph": {"n_ngb": NGB},
        "thermostat": {"kind": "scaling", "T0": 0.8},
        "quench": {"T0": 0.8},
        "time": {"dt_max": 2e-3, "t_max": 0.3},
        "output": {"interval": 0.05, "snapshots": [0.1, 0.3]},
        "threads": 2,
    }
    cfg.update(sections)
    return cfg


def test_glass_is_uniform_and_reproducible(tmp_path: Path) -> None:
    a = make_glass(800, seed=5, n_ngb=64, threads=2, sph_rounds=15)
    b = make_glass(800, seed=5, n_ngb=64, threads=2, sph_rounds=15)
    c = make_glass(800, seed=6, n_ngb=64, threads=2, sph_rounds=15)
    assert np.array_equal(a.ic.pos, b.ic.pos) and np.array_equal(a.ic.u, b.ic.u)
    assert not np.array_equal(a.ic.pos, c.ic.pos)
    # Relaxing lowers the density scatter of the random start by a large factor.
    assert a.sigma_rho < 0.2 * a.history["sigma_rho_random_start"][0]
    assert a.sigma_rho < a.history["sigma_rho"][0]
    assert a.ic.attrs["sigma_rho"] == a.sigma_rho and a.ic.attrs["seed"] == 5
    assert np.allclose(a.ic.mass.sum(), 0.5) and np.all(a.ic.vel == 0.0)
    # The file round trip keeps every bit.
    write_initial_conditions(tmp_path / "g.nc", a.ic)
    back = read_initial_conditions(tmp_path / "g.nc")
    assert np.array_equal(back.pos, a.ic.pos) and back.attrs["n_ngb"] == 64


@pytest.mark.parametrize(
    "thermostat",
    [
        {"kind": "scaling", "T0": 0.8},
        {"kind": "timescale", "T0": 0.8, "tau": 0.1},
        {"kind": "none"},
    ],
)
def test_quench_with_each_thermostat(glass_file: Path, tmp_path: Path, thermostat: dict) -> None:
    out = tmp_path / "run.nc"
    Run(small_config(thermostat=thermostat), glass_file, out).execute()
    ds = xr.open_dataset(out)
    assert ds.sizes["t"] == 7 and ds.sizes["snapshot"] == 2 and ds.sizes["particle"] == N_SMALL
    T_mean = ds.T_mean.values
    # The quench sets T = 0.8 at t = 0, for every thermostat kind.
    assert T_mean[0] == pytest.approx(0.8, abs=1e-12)
    if thermostat["kind"] == "scaling":
        assert np.allclose(T_mean, 0.8, atol=1e-12)
        assert ds.attrs["tau"] == 0.0
    elif thermostat["kind"] == "none":
        # PT: no bath, so total energy is conserved (to the integrator's accuracy).
        E = ds.E_tot.values
        assert np.all(ds.E_bath.values == 0.0)
        assert np.max(np.abs(E - E[0])) < 1e-4 * np.abs(ds.E_int.values[0])
        assert np.isinf(ds.attrs["tau"])
    else:
        assert ds.attrs["tau"] == 0.1
    # Energy bookkeeping: E_tot - E_bath is conserved for every kind.
    balance = ds.E_tot.values - ds.E_bath.values
    assert np.max(np.abs(balance - balance[0])) < 1e-4 * np.abs(ds.E_int.values[0])
    # Total momentum stays zero to round-off.
    assert np.max(np.abs(ds.momentum.values)) < 1e-13
    assert ds.attrs["thermostat_kind"] == thermostat["kind"]
    assert "config_yaml" in ds.attrs and "engine_flags" in ds.attrs
    assert ds.xi_l.attrs["units"] == "length"
    # Snapshots come back in particle-id order with the run's own densities.
    assert np.all(ds.rho.values > 0) and ds.pos.shape == (2, N_SMALL, 3)


def test_a_run_records_its_cpu_time(glass_file: Path, tmp_path: Path) -> None:
    out = tmp_path / "run.nc"
    run = Run(small_config(threads=1), glass_file, out)
    before = time.process_time()
    run.execute()
    spent = time.process_time() - before  # by this process, in the run and around it
    with xr.open_dataset(out) as ds:
        cpu, wall, threads = (ds.attrs[k] for k in ("cpu_time_s", "wall_time_s", "threads"))
    assert threads == 1
    # The advancing is most of the run; the rest (lock, file) is small.
    assert 0.5 * spent <= cpu <= spent
    # One thread: no more CPU than wall time. No lower bound against the wall time: beside
    # other work a niced test gets a fraction of a core.
    assert 0.0 < cpu <= 1.5 * wall * threads


def test_killed_run_resumes_to_the_same_result(glass_file: Path, tmp_path: Path) -> None:
    cfg = small_config(
        time={"dt_max": 5e-4, "t_max": 0.5},
        output={"interval": 0.05, "snapshots": [0.25, 0.5]},
        thermostat={"kind": "timescale", "T0": 0.8, "tau": 0.05},
        checkpoint={"interval_wall_s": 0.5},
    )
    cfg_path = tmp_path / "cfg.yaml"
    cfg_path.write_text(yaml.safe_dump(cfg))
    ref = tmp_path / "ref.nc"
    Run(cfg, glass_file, ref).execute()

    out = tmp_path / "killed.nc"
    stop_after_checkpoint(spinodal_cli("run", cfg_path, "--ic", glass_file, "--out", out), out)
    assert not out.exists(), "a killed run must not leave a file that looks complete"
    config, ic = resolve_config(cfg_path), read_initial_conditions(glass_file)
    saved = Checkpoint.load(checkpoint_path(out), config, ic)
    assert saved is not None and 0.0 < saved.cpu < np.inf
    _assert_a_checkpoint_without_cpu_time_loads_as_nan(checkpoint_path(out), config, ic)

    resumed = spinodal_cli("run", cfg_path, "--ic", glass_file, "--out", out)
    # Against a hang only: the uninterrupted run takes 5-30 s, but beside the other test
    # worker and other work on the machine its two threads have taken over 120 s.
    _, err = resumed.communicate(timeout=600)
    assert resumed.returncode == 0, err
    assert "resuming" in err
    assert not checkpoint_path(out).exists()
    a, b = xr.open_dataset(ref), xr.open_dataset(out)
    for name in ("xi_l", "mu_l", "rho_l", "T_mean", "E_tot", "E_bath", "rho_max", "step"):
        np.testing.assert_array_equal(a[name].values, b[name].values, err_msg=name)
    np.testing.assert_array_equal(a.density_histogram.values, b.density_histogram.values)
    np.testing.assert_array_equal(a.pos.values, b.pos.values)
    # The resumed run's CPU time includes the part before the interruption.
    assert b.attrs["cpu_time_s"] > saved.cpu and b.attrs["wall_time_s"] > saved.wall
    assert a.attrs["cpu_time_s"] > 0.0


def _assert_a_checkpoint_without_cpu_time_loads_as_nan(
    path: Path, config: RunConfig, ic: InitialConditions
) -> None:
    old = path.with_name("old." + path.name)
    with np.load(path) as z:
        np.savez(old, **{k: z[k] for k in z.files if k != "cpu"})
    saved = Checkpoint.load(old, config, ic)
    assert saved is not None and np.isnan(saved.cpu) and saved.wall > 0.0
    old.unlink()


def test_bad_config_is_refused_before_any_work(glass_file: Path, tmp_path: Path) -> None:
    bad = tmp_path / "bad.yaml"
    bad.write_text("thermostat: {kind: timescale, T0: 0.8, tau: -1}\nsph: {n_ngb: 0}\n")
    out = tmp_path / "never.nc"
    proc = spinodal_cli("run", bad, "--ic", glass_file, "--out", out)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == 2
    assert "thermostat.tau" in err and "sph.n_ngb" in err and "> 0" in err
    assert not out.exists() and not checkpoint_path(out).exists()
    # A missing IC file and a dense IC (rho0 >= 1/b) are refused too, naming the problem.
    good = tmp_path / "good.yaml"
    good.write_text(yaml.safe_dump(small_config()))
    proc = spinodal_cli("run", good, "--ic", tmp_path / "none.nc", "--out", out)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == 2 and "none.nc" in err
    dense = read_initial_conditions(glass_file)
    dense.mass = dense.mass * 5.0  # rho0 = 2.5 > 1/b = 2
    write_initial_conditions(tmp_path / "dense.nc", dense)
    proc = spinodal_cli("run", good, "--ic", tmp_path / "dense.nc", "--out", out)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == 2 and "eos.b" in err
    assert not out.exists()
