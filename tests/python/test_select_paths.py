"""The pair selection's forms (engine select_path.hpp): every one this CPU executes gives
the same run to the bit, `auto` takes the fastest measured, and a form the CPU cannot run
is refused before any work is done."""

from __future__ import annotations

import numpy as np
import pytest
from engine_helpers import by_id, jittered_lattice, make_params

from spinodal import _engine as E

FIELDS = ("pos", "vel", "u", "h", "rho", "f", "acc", "dudt")


def quenched_run(select_path: str, steps: int = 30) -> tuple[E.Simulation, dict[str, np.ndarray]]:
    """A disordered fluid at rho0 = 0.5 quenched to T0 = 0.8 (ST), 1000 particles: density
    passes with Newton solves (tight h tolerance), viscosity and conduction all act."""
    n, rho0 = 10, 0.5
    pos = jittered_lattice(n, 1.0, 0.3, seed=5)
    rng = np.random.default_rng(6)
    vel = rng.normal(0.0, 0.2, pos.shape)
    mass = rho0 / n**3 * rng.uniform(0.8, 1.2, n**3)
    p = make_params(n_ngb=64, dt_max=2e-3, h_tolerance=1e-7, select_path=select_path)
    p.thermostat = E.ThermostatKind.scaling
    sim = E.Simulation(pos, vel, mass, np.full(n**3, 0.8 - 2 * rho0), np.ones(3), p)
    sim.advance(steps)
    return sim, {name: by_id(sim, np.asarray(getattr(sim, name))) for name in FIELDS}


def runnable_paths() -> list[str]:
    return [name for name, t in E.select_calibration()["ns_per_candidate"].items() if t is not None]


def test_every_form_gives_the_same_bits() -> None:
    paths = runnable_paths()
    assert "scalar" in paths
    _, reference = quenched_run("scalar")
    assert np.max(np.abs(reference["vel"])) > 0  # the run moved
    for path in paths:
        sim, got = quenched_run(path)
        assert sim.select_path == path
        for name in FIELDS:
            assert np.array_equal(got[name], reference[name]), f"{path}: {name} differs"


def test_auto_takes_the_fastest_measured() -> None:
    cal = E.select_calibration()
    times = {k: t for k, t in cal["ns_per_candidate"].items() if t is not None}
    assert cal["fastest"] == min(times, key=times.get)
    assert all(t > 0 for t in times.values())
    sim, _ = quenched_run("auto", steps=1)
    assert sim.select_path == cal["fastest"]


def test_a_form_this_cpu_cannot_run_is_refused() -> None:
    missing = [k for k, t in E.select_calibration()["ns_per_candidate"].items() if t is None]
    if not missing:
        pytest.skip("every form runs on this CPU")
    with pytest.raises(ValueError, match="does not run on this CPU"):
        quenched_run(missing[0], steps=1)


def test_an_unknown_form_is_refused() -> None:
    with pytest.raises(ValueError, match="none of auto, scalar"):
        make_params(select_path="avx1024")
