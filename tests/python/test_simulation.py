"""The public Python API: ``spinodal.Simulation`` builds the engine as ``spinodal run``
does, so that advancing it through the run's output times gives the run file's
snapshots and diagnostics to the bit; the other public names."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import yaml

import spinodal
from spinodal.ic.files import read_initial_conditions, write_initial_conditions
from spinodal.ic.glass import make_glass
from spinodal.run.record import output_times

NGB = 50


@pytest.fixture(scope="module")
def glass_file(tmp_path_factory: pytest.TempPathFactory) -> Path:
    path = tmp_path_factory.mktemp("glass") / "glass.nc"
    write_initial_conditions(path, make_glass(400, seed=3, n_ngb=NGB, threads=2, sph_rounds=15).ic)
    return path


CONFIG = {
    "sph": {"n_ngb": NGB},
    "thermostat": {"kind": "timescale", "T0": 0.8, "tau": 0.1},
    "quench": {"T0": 0.8},
    "noise": {"jitter": 0.05, "seed": 4},
    "time": {"dt_max": 2e-3, "t_max": 0.2},
    "output": {"interval": 0.05, "snapshots": [0.1]},
    "threads": 2,
}


def test_simulation_reproduces_the_run_file(glass_file: Path, tmp_path: Path) -> None:
    config_file = tmp_path / "run.yaml"
    config_file.write_text(yaml.safe_dump(CONFIG))
    out = spinodal.run(config_file, glass_file, tmp_path / "run.nc")

    sim = spinodal.Simulation(config_file, glass_file)
    assert sim.time == 0.0 and sim.n == 400 and sim.noise is not None
    assert np.all(sim.array("T") == pytest.approx(0.8))  # the quench
    times = output_times(sim.config)
    with spinodal.open_run(out) as ds:
        for k, t in enumerate(times[1:3], start=1):
            steps = sim.advance(t)
            assert steps > 0 and sim.time == pytest.approx(t, abs=1e-12)
            d = sim.diagnostics()
            for key in ("xi_l", "mu_l", "rho_l", "T_mean", "E_kin", "E_int"):
                assert d[key] == ds[key].values[k] or np.isnan(d[key]), key
            assert ds["step"].values[k] == sim.step
        # The snapshot at t = 0.1 (float32 in the file), in the order of the glass.
        for key in ("pos", "rho", "T", "h"):
            stored = ds[key].sel(snapshot=0.1).values
            np.testing.assert_array_equal(sim.array(key).astype(np.float32), stored)


def test_simulation_checks_its_input(glass_file: Path) -> None:
    with pytest.raises(ValueError, match="sph.n_ngb"):
        spinodal.Simulation({**CONFIG, "sph": {"n_ngb": 1000}}, glass_file)
    ic = read_initial_conditions(glass_file)
    sim = spinodal.Simulation(spinodal.load_config(CONFIG), ic, threads=1)
    assert sim.config.threads == 1 and sim.notes == []
    # More threads than sum slots: the pair passes leave some idle, and the run says so.
    few_slots = spinodal.Simulation({**CONFIG, "sum_slots": 1}, ic, threads=2)
    assert any("sum_slots 1" in note for note in few_slots.notes)
    with pytest.raises(ValueError, match="before the simulation time"):
        sim.advance(-1.0)
    with pytest.raises(ValueError, match="no particle array 'density'"):
        sim.array("density")
    assert repr(sim).startswith("Simulation(N = 400, t = 0")


def test_the_public_names() -> None:
    for name in spinodal.__all__:
        assert getattr(spinodal, name) is not None, name
    assert isinstance(spinodal.load_config({}), spinodal.RunConfig)
    assert spinodal.__version__.count(".") == 2
    assert callable(spinodal.run) and "run" in dir(spinodal)
    with pytest.raises(AttributeError, match="no attribute 'nothing'"):
        spinodal.nothing  # noqa: B018
