"""The initial noise of a run (spinodal.ic.noise, the run section ``noise``): the jitter
reaches the requested density scatter, is reproducible by seed, is refused where it
cannot work, and a run records what it did."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import xarray as xr

from spinodal.config.model import ConfigError, load_config
from spinodal.ic import noise
from spinodal.ic.conditions import InitialConditions
from spinodal.ic.files import write_initial_conditions
from spinodal.ic.glass import make_glass
from spinodal.run.driver import run

NGB = 64


@pytest.fixture(scope="module")
def glass() -> InitialConditions:
    """A relaxed 1000-particle glass (sigma_rho about 1e-3 at N_ngb = 64)."""
    return make_glass(1000, seed=3, n_ngb=NGB, threads=2, sph_rounds=12).ic


def _config(**noise_settings: object):  # noqa: ANN202
    return load_config({"sph": {"n_ngb": NGB}, "noise": noise_settings, "threads": 2})


def test_sigma_rho_target_is_reached(glass: InitialConditions) -> None:
    before = noise.density_scatter(glass, NGB, threads=2)
    target = 4.0 * before
    out, record = noise.apply_noise(glass, _config(sigma_rho=target, seed=7))
    assert record is not None
    assert record.sigma_rho_before == pytest.approx(before)
    # Two secant steps in sigma^2 (measured: within 1 % of the target).
    assert record.sigma_rho == pytest.approx(target, rel=0.03)
    assert noise.density_scatter(out, NGB, threads=2) == pytest.approx(record.sigma_rho)
    # The displacement really has the reported size: rms per component = jitter spacings.
    step = np.mod(out.pos - glass.pos + 0.5 * glass.box, glass.box) - 0.5 * glass.box
    rms = np.sqrt(np.mean(step**2)) / noise.mean_spacing(glass)
    assert rms == pytest.approx(record.jitter, rel=0.05)
    # Only the positions move; the same seed gives the same bits.
    np.testing.assert_array_equal(out.mass, glass.mass)
    np.testing.assert_array_equal(out.u, glass.u)
    again, _ = noise.apply_noise(glass, _config(sigma_rho=target, seed=7))
    np.testing.assert_array_equal(again.pos, out.pos)
    other, _ = noise.apply_noise(glass, _config(sigma_rho=target, seed=8))
    assert not np.array_equal(other.pos, out.pos)


def test_jitter_grows_scatter_in_quadrature(glass: InitialConditions) -> None:
    before = noise.density_scatter(glass, NGB, threads=2)
    _, small = noise.apply_noise(glass, _config(jitter=0.02))
    _, large = noise.apply_noise(glass, _config(jitter=0.04))
    assert small is not None and large is not None
    added_small = np.sqrt(small.sigma_rho**2 - before**2)
    added_large = np.sqrt(large.sigma_rho**2 - before**2)
    # Independent noise: the added scatter is linear in the jitter (measured ratio 2.0).
    assert added_large / added_small == pytest.approx(2.0, rel=0.1)


def test_noise_refused_where_it_cannot_work(glass: InitialConditions) -> None:
    before = noise.density_scatter(glass, NGB, threads=2)
    with pytest.raises(ConfigError, match=r"noise\.sigma_rho: .*already scatter"):
        noise.apply_noise(glass, _config(sigma_rho=0.5 * before))
    with pytest.raises(ConfigError, match=r"noise\.sigma_rho: give either"):
        _config(sigma_rho=1e-3, jitter=0.1)
    with pytest.raises(ConfigError, match=r"noise\.sigma_rho: must be > 0"):
        _config(sigma_rho=-1e-3)
    with pytest.raises(ConfigError, match=r"noise\.velocities"):
        _config(velocities="random")


def test_untouched_without_noise_and_velocities_removed(glass: InitialConditions) -> None:
    out, record = noise.apply_noise(glass, _config())
    assert record is None and out is glass
    moving = InitialConditions(
        pos=glass.pos, vel=np.ones_like(glass.vel), mass=glass.mass, u=glass.u, box=glass.box
    )
    out, record = noise.apply_noise(moving, _config(velocities="zero"))
    assert record is None and not out.vel.any()
    np.testing.assert_array_equal(out.pos, glass.pos)


def test_run_records_its_noise(glass: InitialConditions, tmp_path: Path) -> None:
    ic_path = tmp_path / "glass.nc"
    write_initial_conditions(ic_path, glass)
    before = noise.density_scatter(glass, NGB, threads=2)
    cfg = {
        "sph": {"n_ngb": NGB},
        "noise": {"sigma_rho": 3.0 * before},
        "thermostat": {"kind": "scaling", "T0": 0.8},
        "quench": {"T0": 0.8},
        "time": {"dt_max": 5e-3, "t_max": 0.02},
        "output": {"interval": 0.01},
        "threads": 2,
    }
    out = run(cfg, ic_path, tmp_path / "run.nc")
    with xr.open_dataset(out) as ds:
        assert ds.attrs["ic_sigma_rho"] == pytest.approx(before, rel=1e-3)
        assert ds.attrs["initial_sigma_rho"] == pytest.approx(3.0 * before, rel=0.03)
        assert ds.attrs["noise_jitter"] > 0
