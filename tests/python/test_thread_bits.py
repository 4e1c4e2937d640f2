"""A run writes the same bits with any number of OpenMP threads (docs/performance.md).

Every sum of the engine is taken in an order that the thread count does not change: the
pair-symmetric passes and the conduction sweep add into a fixed number of slots summed in
slot order (engine/include/spinodal/slot_sums.hpp). So the run file of a short quench on
1, 2 and 3 threads must be equal bit for bit, every array of it, the wall time aside, and
so must the engine's whole state in double precision at the end (the snapshots of the
file are single precision); the number of slots, not the threads, moves the last bits.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
import pytest
import xarray as xr
import yaml

import spinodal
from spinodal.engine.state import save_state
from spinodal.ic.files import write_initial_conditions
from spinodal.ic.glass import make_glass

N = 800
NGB = 50
# What a run file may hold that the machine, not the physics, decides.
MACHINE_VARIABLES = ("wall_time",)
MACHINE_ATTRS = ("wall_time_s", "cpu_time_s", "threads", "created", "config_yaml")


@pytest.fixture(scope="module")
def glass_file(tmp_path_factory: pytest.TempPathFactory) -> Path:
    path = tmp_path_factory.mktemp("glass") / "glass.nc"
    write_initial_conditions(path, make_glass(N, seed=7, n_ngb=NGB, threads=1, sph_rounds=10).ic)
    return path


def _run(
    glass: Path, out: Path, threads: int, conduction: dict, **extra: Any
) -> tuple[xr.Dataset, dict]:
    """The run file of a short quench, and the engine's state at its end."""
    cfg = {
        "sph": {"n_ngb": NGB, "balsara": conduction["integrator"] == "rkl2"},
        "thermostat": {"kind": "scaling", "T0": 0.8},
        "quench": {"T0": 0.8},
        "time": {"dt_max": 2e-3, "t_max": 0.06},
        "output": {"interval": 0.02, "snapshots": [0.06]},
        "conduction": conduction,
        "threads": threads,
        **extra,
    }
    config_file = out.with_suffix(".yaml")
    config_file.write_text(yaml.safe_dump(cfg))
    spinodal.run(config_file, glass, out)
    sim = spinodal.Simulation(config_file, glass)
    assert sim.advance(cfg["time"]["t_max"]) > 0
    return xr.load_dataset(out), save_state(sim.engine)


def _differing_state(a: dict, b: dict) -> list[str]:
    """The entries of two engine states that are not the same bits."""
    assert sorted(a) == sorted(b)
    return [k for k in a if np.asarray(a[k]).tobytes() != np.asarray(b[k]).tobytes()]


def _differing(a: xr.Dataset, b: xr.Dataset) -> list[str]:
    """The arrays and attributes of two run files that are not the same bits."""
    assert sorted(a.variables) == sorted(b.variables)
    out = []
    for name in a.variables:
        if name in MACHINE_VARIABLES:
            continue
        x, y = a[name].values, b[name].values
        if x.shape != y.shape or x.tobytes() != y.tobytes():
            out.append(str(name))
    out += [k for k in a.attrs if k not in MACHINE_ATTRS and str(a.attrs[k]) != str(b.attrs[k])]
    return out


# Explicit conduction in the force pass, and RKL2 (the recorded pairs' sweep) with the
# Balsara switch (the density pass's velocity gradient).
CONDUCTION = [
    {"integrator": "explicit", "kappa0": 0.05},
    {"integrator": "rkl2", "kappa0": 2.0},
]


@pytest.mark.parametrize("conduction", CONDUCTION, ids=["explicit", "rkl2"])
def test_run_is_the_same_bits_on_1_2_and_3_threads(
    glass_file: Path, tmp_path: Path, conduction: dict
) -> None:
    runs = {t: _run(glass_file, tmp_path / f"t{t}.nc", t, conduction) for t in (1, 2, 3)}
    file_1, state_1 = runs[1]
    assert int(runs[2][0].attrs["threads"]) == 2
    assert int(file_1.attrs["steps"]) >= 30
    # The run did something: the quench moved the particles.
    start = xr.load_dataset(glass_file)
    assert np.mean(file_1.pos.values[-1] != start.pos.values.astype(np.float32)) > 0.5
    assert len(state_1) > 10 and "dudt" in state_1 and "acc" in state_1
    for t in (2, 3):
        assert _differing(file_1, runs[t][0]) == [], f"run file, {t} threads"
        assert _differing_state(state_1, runs[t][1]) == [], f"engine state, {t} threads"


def test_the_slot_count_moves_the_last_bits(glass_file: Path, tmp_path: Path) -> None:
    """The check above can fail: another grouping of the same sums (two slots, not the
    default four) moves the run at round-off, on the same number of threads."""
    conduction = CONDUCTION[1]
    file_a, state_a = _run(glass_file, tmp_path / "s4.nc", 2, conduction)
    file_b, state_b = _run(glass_file, tmp_path / "s2.nc", 2, conduction, sum_slots=2)
    assert "E_int" in _differing(file_a, file_b)
    assert {"u", "dudt", "acc", "rho"} <= set(_differing_state(state_a, state_b))
    scale = float(np.max(np.abs(state_a["u"])))
    assert float(np.max(np.abs(state_a["u"] - state_b["u"]))) < 1e-10 * scale
