"""The step benchmark and its particles: tiled glasses and demixed states (what is
measured, not how fast)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from spinodal import _engine
from spinodal.benchmarks import states
from spinodal.benchmarks.step import bench
from spinodal.ic.files import read_initial_conditions


@pytest.fixture()
def cache(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> Path:
    monkeypatch.setattr(states, "GLASS_CACHE", tmp_path / "glasses")
    monkeypatch.setattr(states, "STATE_CACHE", tmp_path / "states")
    return tmp_path


def _densities(ic: object, n_ngb: int) -> np.ndarray:
    p = _engine.Params()
    p.n_ngb = n_ngb
    p.threads = 1
    sim = _engine.Simulation(ic.pos, ic.vel, ic.mass, ic.u, ic.box, p)  # type: ignore[attr-defined]
    rho = np.empty(sim.n)
    rho[np.asarray(sim.ids)] = np.asarray(sim.rho)
    return rho


def test_tiled_glass_is_the_glass_repeated(cache: Path) -> None:
    base = states.bench_glass(216, 40, 1, 1)
    tiled = states.tiled_glass(8 * 216, 40, 1, 1, tile=2)
    assert tiled.n == 8 * 216
    assert np.all((tiled.pos >= 0.0) & (tiled.pos < 1.0))
    assert tiled.mass.sum() == pytest.approx(base.mass.sum(), rel=1e-14)
    # Every copy of a particle has the density of the original (periodic images).
    rho_base = _densities(base, 40)
    rho_tiled = _densities(tiled, 40).reshape(8, 216)
    np.testing.assert_allclose(rho_tiled, np.broadcast_to(rho_base, (8, 216)), rtol=1e-6)
    with pytest.raises(ValueError, match="tile"):
        states.tiled_glass(1000, 40, 1, 1, tile=3)


def test_bench_record(cache: Path) -> None:
    rec = bench(n=8 * 216, n_ngb=40, steps=2, tile=2, conduction="rkl2")
    assert rec["N"] == 8 * 216 and rec["initial_conditions"] == "glass tiled 2³"
    assert rec["us_per_particle_step_per_core"] > 0.0
    split = rec["split_us_per_particle_step_wall"]
    assert set(split) == {"neighbour_search", "density", "forces", "conduction", "other"}
    assert split["conduction"] > 0.0  # the RKL2 stages
    assert rec["us_per_particle_per_unit_time_per_core"] > 0.0
    assert sum(split.values()) <= rec["us_per_particle_step_wall"] * 1.05
    assert rec["engine_memory_bytes_per_particle"] > 0.0
    # At least one density evaluation per particle-step (the pair pass), a few more for
    # the Newton solves of the first steps after the quench.
    assert 1.0 <= rec["density_evaluations_per_particle_step"] < 3.0
    # A relaxed glass: no h grows past the search radius of its prediction.
    assert rec["wide_searches_per_step"] == 0.0
    with pytest.raises(ValueError, match="physics"):
        bench(n=216, n_ngb=40, physics="nothing")


def test_bench_demixed_state_is_half_liquid(cache: Path) -> None:
    """--state demixed: the quenched glass run on until half the mass is liquid, cached."""
    rec = bench(n=512, n_ngb=40, steps=2, state="demixed", conduction="explicit")
    assert rec["state"] == "demixed" and rec["conduction"] == "explicit"
    assert rec["split_us_per_particle_step_wall"]["conduction"] == 0.0
    cached = list((cache / "states").glob("demixed_*.nc"))
    assert len(cached) == 1
    state = read_initial_conditions(cached[0])
    assert state.attrs["time"] > 0.0
    rho = _densities(state, 40)
    liquid = np.sum(state.mass[rho > 2.0 / 3.0]) / np.sum(state.mass)
    assert 0.4 < liquid < 0.9  # measured about 0.5 once the state is made
    with pytest.raises(ValueError, match="state"):
        bench(n=216, n_ngb=40, state="boiling")


def test_tiled_demixed_state_is_the_cached_state_repeated(cache: Path) -> None:
    """--tile with --state demixed: copies of the demixed state of N / tile³ (not a quench
    of the tiled glass), so every copy of a particle has the original's density."""
    base = states.bench_initial_conditions(512, 40, 1, 1, False, 1, "demixed")
    tiled = states.bench_initial_conditions(8 * 512, 40, 1, 1, False, 2, "demixed")
    assert len(list((cache / "states").glob("demixed_*.nc"))) == 1  # only the small one
    assert tiled.n == 8 * 512
    np.testing.assert_array_equal(tiled.vel, np.tile(base.vel, (8, 1)))
    rho_base = _densities(base, 40)
    rho_tiled = _densities(tiled, 40).reshape(8, 512)
    np.testing.assert_allclose(rho_tiled, np.broadcast_to(rho_base, (8, 512)), rtol=1e-6)
    with pytest.raises(ValueError, match="tile"):
        states.bench_initial_conditions(1000, 40, 1, 1, False, 3, "demixed")
