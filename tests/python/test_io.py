"""Tests of the netCDF files (spinodal.io, spinodal.ic.files)."""

from __future__ import annotations

import datetime
import re
import subprocess
from pathlib import Path

import netCDF4
import numpy as np
import pytest
import xarray as xr
import yaml

from spinodal import __version__
from spinodal.config.model import load_config
from spinodal.ic.checks import ICError
from spinodal.ic.conditions import InitialConditions
from spinodal.ic.files import read_initial_conditions, write_initial_conditions
from spinodal.io.atomic import atomic_output
from spinodal.io.provenance import provenance
from spinodal.io.run_file import open_run, write_run_file
from spinodal.io.schema import VARIABLES

N = 64


def _ic(n: int = N, seed: int = 0) -> InitialConditions:
    rng = np.random.default_rng(seed)
    box = np.array([1.0, 2.0, 0.5])
    return InitialConditions(
        pos=rng.random((n, 3)) * box,
        vel=rng.normal(size=(n, 3)),
        mass=np.full(n, 0.5 / n),
        u=rng.normal(size=n),  # u = k_b T - a rho may be negative
        box=box,
        attrs={"seed": 7, "kind": "glass"},
    )


def _write_raw(path: Path, variables: dict, box: object = (1.0, 1.0, 1.0)) -> None:
    """A netCDF file written directly, to build malformed initial conditions.

    Axes take the schema's dim names (particle, xyz) where their length allows it.
    """
    with netCDF4.Dataset(path, "w") as ds:
        for name, value in variables.items():
            arr = np.asarray(value, dtype=np.float64)
            dims = []
            for i, size in enumerate(arr.shape):
                dim = ("particle", "xyz")[i] if i < 2 else f"{name}_{i}"
                if dim in ds.dimensions and ds.dimensions[dim].size != size:
                    dim = f"{name}_{i}"
                if dim not in ds.dimensions:
                    ds.createDimension(dim, size)
                dims.append(dim)
            ds.createVariable(name, "f8", dims)[...] = arr
        if box is not None:
            ds.setncattr("box_size", box)


def _good_variables(n: int = 8) -> dict[str, np.ndarray]:
    return {
        "pos": np.linspace(0.05, 0.95, 3 * n).reshape(n, 3),  # no two at the same place
        "vel": np.zeros((n, 3)),
        "mass": np.full(n, 1.0 / n),
        "u": np.ones(n),
    }


# --------------------------------------------------------------------------------------
# Initial conditions


def test_ic_round_trip(tmp_path: Path) -> None:
    ic = _ic()
    path = tmp_path / "ic.nc"
    write_initial_conditions(path, ic)
    back = read_initial_conditions(path)
    for name in ("pos", "vel", "mass", "u", "box"):
        np.testing.assert_array_equal(getattr(back, name), getattr(ic, name))
        assert getattr(back, name).dtype == np.float64
    assert back.attrs == ic.attrs
    assert back.n == N
    assert back.mean_density == pytest.approx(0.5 / 1.0)
    assert list(tmp_path.iterdir()) == [path]


def test_ic_file_follows_the_schema(tmp_path: Path) -> None:
    path = tmp_path / "ic.nc"
    write_initial_conditions(path, _ic())
    with xr.open_dataset(path) as ds:
        assert ds.pos.dims == ("particle", "xyz")
        assert ds.vel.dims == ("particle", "xyz")
        assert ds.mass.dims == ("particle",)
        assert ds.u.dims == ("particle",)
        assert ds.sizes == {"particle": N, "xyz": 3}
        np.testing.assert_array_equal(ds.attrs["box_size"], [1.0, 2.0, 0.5])
        for name in ("pos", "vel", "mass", "u"):
            assert ds[name].attrs["units"] == VARIABLES[name][0]
            assert ds[name].attrs["long_name"] == VARIABLES[name][1]


def test_positions_outside_the_box_are_wrapped(tmp_path: Path) -> None:
    variables = _good_variables(4)
    variables["pos"] = np.array(
        [[1.25, -0.25, 0.5], [-1e-17, 2.0, 3.5], [0.0, 0.999, -2.75], [5, 5, 5]]
    )
    path = tmp_path / "ic.nc"
    _write_raw(path, variables)
    pos = read_initial_conditions(path).pos
    assert np.all(pos >= 0) and np.all(pos < 1)
    np.testing.assert_allclose(pos[0], [0.25, 0.75, 0.5])
    np.testing.assert_allclose(pos[2], [0.0, 0.999, 0.25])


def test_a_file_written_by_xarray_in_the_schema_is_read(tmp_path: Path) -> None:
    n = 5
    ds = xr.Dataset(
        {
            "pos": (("particle", "xyz"), np.linspace(0.1, 0.9, 3 * n).reshape(n, 3)),
            "vel": (("particle", "xyz"), np.zeros((n, 3))),
            "mass": ("particle", np.ones(n)),
            "u": ("particle", np.ones(n)),
        },
        attrs={"box_size": np.array([1.0, 1.0, 1.0])},
    )
    ds.to_netcdf(tmp_path / "ic.nc")
    ic = read_initial_conditions(tmp_path / "ic.nc")
    assert ic.n == n
    np.testing.assert_array_equal(ic.box, [1.0, 1.0, 1.0])


@pytest.mark.parametrize(
    ("change", "expected"),
    [
        ({"drop": "vel"}, "missing variable(s) vel"),
        ({"drop": "mass"}, "missing variable(s) mass"),
        ({"box": None}, "missing global attribute box_size"),
        ({"box": (1.0, 1.0)}, "box_size must be 3 numbers"),
        ({"box": (1.0, 0.0, 1.0)}, "box_size must be finite and > 0"),
        ({"box": (1.0, -1.0, 1.0)}, "box_size must be finite and > 0"),
        ({"box": (1.0, np.inf, 1.0)}, "box_size must be finite and > 0"),
        ({"set": ("pos", np.zeros((8, 2)))}, "variable pos has shape (8, 2)"),
        ({"set": ("vel", np.zeros((7, 3)))}, "variable vel has shape (7, 3)"),
        ({"set": ("u", np.zeros((8, 1)))}, "variable u has shape (8, 1)"),
        ({"set": ("mass", np.ones((8, 3)))}, "variable mass has shape (8, 3)"),
        ({"nan": ("pos", (3, 1))}, "variable pos has 1 non-finite"),
        ({"nan": ("u", (2,))}, "variable u has 1 non-finite"),
        ({"inf": ("vel", (0, 0))}, "variable vel has 1 non-finite"),
        ({"set": ("mass", np.r_[np.ones(7), 0.0])}, "masses must be > 0"),
        ({"set": ("mass", -np.ones(8))}, "masses must be > 0"),
    ],
)
def test_malformed_ic_is_refused(tmp_path: Path, change: dict, expected: str) -> None:
    variables = _good_variables()
    box: object = (1.0, 1.0, 1.0)
    if "drop" in change:
        del variables[change["drop"]]
    if "box" in change:
        box = change["box"]
    if "set" in change:
        name, value = change["set"]
        variables[name] = value
    for bad, fill in (("nan", np.nan), ("inf", np.inf)):
        if bad in change:
            name, index = change[bad]
            variables[name][index] = fill
    path = tmp_path / "bad.nc"
    _write_raw(path, variables, box)
    with pytest.raises(ICError) as info:
        read_initial_conditions(path)
    assert str(path) in str(info.value)
    assert expected in str(info.value)


def test_missing_ic_file_is_refused(tmp_path: Path) -> None:
    path = tmp_path / "nope.nc"
    with pytest.raises(ICError, match="file not found") as info:
        read_initial_conditions(path)
    assert str(path) in str(info.value)


def test_garbage_ic_file_is_refused(tmp_path: Path) -> None:
    path = tmp_path / "garbage.nc"
    path.write_bytes(b"this is not a netCDF file\n" * 10)
    with pytest.raises(ICError, match="not a readable netCDF file") as info:
        read_initial_conditions(path)
    assert str(path) in str(info.value)


def test_ic_error_is_a_value_error() -> None:
    assert issubclass(ICError, ValueError)


def test_writing_a_bad_ic_is_refused_and_leaves_nothing(tmp_path: Path) -> None:
    ic = _ic()
    ic.mass[3] = np.nan
    path = tmp_path / "ic.nc"
    with pytest.raises(ICError, match="non-finite"):
        write_initial_conditions(path, ic)
    assert list(tmp_path.iterdir()) == []


# --------------------------------------------------------------------------------------
# Atomic output


def test_atomic_output_renames_on_success(tmp_path: Path) -> None:
    path = tmp_path / "sub" / "RUN.nc"
    with atomic_output(path) as tmp:
        assert tmp.parent == path.parent
        assert tmp.name.startswith(".RUN.nc.partial-")
        tmp.write_text("done")
        assert not path.exists()
    assert path.read_text() == "done"
    assert list(path.parent.iterdir()) == [path]


def test_atomic_output_leaves_nothing_when_the_block_raises(tmp_path: Path) -> None:
    path = tmp_path / "RUN.nc"
    with pytest.raises(RuntimeError, match="killed"), atomic_output(path) as tmp:
        tmp.write_text("half")
        raise RuntimeError("killed")
    assert list(tmp_path.iterdir()) == []


def test_atomic_output_keeps_the_old_file_when_the_block_raises(
    tmp_path: Path,
) -> None:
    path = tmp_path / "RUN.nc"
    path.write_text("old")
    with pytest.raises(KeyboardInterrupt), atomic_output(path) as tmp:
        tmp.write_text("new")
        raise KeyboardInterrupt
    assert path.read_text() == "old"
    assert list(tmp_path.iterdir()) == [path]


def test_atomic_output_refuses_a_block_that_writes_nothing(tmp_path: Path) -> None:
    with pytest.raises(FileNotFoundError), atomic_output(tmp_path / "RUN.nc"):
        pass
    assert list(tmp_path.iterdir()) == []


# --------------------------------------------------------------------------------------
# Run file

N_T, N_BINS, N_SNAP = 11, 50, 3


def _run_data(seed: int = 1) -> dict:
    rng = np.random.default_rng(seed)
    scalars = ["xi_l", "xi_v", "mu_l", "rho_l", "rho_v", "T_l", "T_v", "T_mean"]
    scalars += ["E_kin", "E_int", "E_tot", "dt"]
    diagnostics: dict[str, np.ndarray] = {k: rng.random(N_T) for k in scalars}
    diagnostics["N_l"] = rng.integers(0, N, N_T)
    diagnostics["N_v"] = N - diagnostics["N_l"]
    diagnostics["momentum"] = rng.normal(size=(N_T, 3)) * 1e-15
    edges = np.linspace(0.0, 2.0, N_BINS + 1)
    histograms = rng.integers(0, 10, (N_T, N_BINS))
    snapshots = {
        "pos": rng.random((N_SNAP, N, 3)),
        "vel": rng.normal(size=(N_SNAP, N, 3)),
        "rho": rng.random((N_SNAP, N)),
        "u": rng.normal(size=(N_SNAP, N)),
        "T": rng.random((N_SNAP, N)),
        "h": rng.random((N_SNAP, N)),
        "ids": np.arange(N, dtype=np.int64)[::-1].copy(),
    }
    config = load_config({"output": {"snapshots": [0.0, 0.5, 1.0]}})
    attrs = provenance(
        config.to_yaml(), {"compiler": "g++ 13", "flags": "-O3 -march=native"}, 12.5, 2
    )
    attrs["nested"] = {"a": 1, "b": [1, 2]}
    attrs["flag"] = True
    return {
        "times": np.arange(N_T) * 0.05,
        "diagnostics": diagnostics,
        "histogram_edges": edges,
        "histograms": histograms,
        "snapshot_times": np.array([0.0, 0.5, 1.0]),
        "snapshots": snapshots,
        "attrs": attrs,
    }


@pytest.fixture
def run_file(tmp_path: Path) -> tuple[Path, dict]:
    data = _run_data()
    path = tmp_path / "RUN.nc"
    write_run_file(path, **data)
    return path, data


def test_run_file_dims_and_values(run_file: tuple[Path, dict]) -> None:
    path, data = run_file
    with open_run(path) as ds:
        assert dict(ds.sizes) == {
            "t": N_T,
            "xyz": 3,
            "rho_bin": N_BINS,
            "rho_bin_edge": N_BINS + 1,
            "snapshot": N_SNAP,
            "particle": N,
        }
        np.testing.assert_array_equal(ds.t, data["times"])
        for key, value in data["diagnostics"].items():
            expected_dims = ("t", "xyz") if key == "momentum" else ("t",)
            assert ds[key].dims == expected_dims
            np.testing.assert_array_equal(ds[key], value)
            assert ds[key].dtype in (np.float64, np.int64)
        assert ds.density_histogram.dims == ("t", "rho_bin")
        np.testing.assert_array_equal(ds.density_histogram, data["histograms"])
        np.testing.assert_array_equal(ds.rho_bin_edges, data["histogram_edges"])
        assert ds.rho_bin_edges.dims == ("rho_bin_edge",)
        edges = data["histogram_edges"]
        np.testing.assert_allclose(ds.rho_bin, 0.5 * (edges[1:] + edges[:-1]))
        np.testing.assert_array_equal(ds.snapshot, data["snapshot_times"])
        for key in ("pos", "vel"):
            assert ds[key].dims == ("snapshot", "particle", "xyz")
        for key in ("rho", "u", "T", "h"):
            assert ds[key].dims == ("snapshot", "particle")
        for key in ("pos", "vel", "rho", "u", "T", "h"):
            assert ds[key].dtype == np.float32
            np.testing.assert_allclose(ds[key], data["snapshots"][key], rtol=1e-6, atol=1e-7)
        assert ds.ids.dims == ("particle",)
        assert ds.ids.dtype == np.int64
        np.testing.assert_array_equal(ds.ids, data["snapshots"]["ids"])
        # selecting a snapshot by its time
        np.testing.assert_allclose(ds.rho.sel(snapshot=0.5), data["snapshots"]["rho"][1], rtol=1e-6)


def test_every_variable_has_units_long_name_and_compression(
    run_file: tuple[Path, dict],
) -> None:
    path, _ = run_file
    with open_run(path) as ds:
        for name in ds.variables:
            var = ds[name]
            assert var.attrs["units"] == VARIABLES[name][0], name
            assert var.attrs["long_name"] == VARIABLES[name][1], name
            assert var.encoding["zlib"], name
            assert var.encoding["complevel"] == 4, name
            assert var.encoding["shuffle"], name


def test_run_file_attributes(run_file: tuple[Path, dict]) -> None:
    path, data = run_file
    with open_run(path) as ds:
        attrs = ds.attrs
        assert attrs["spinodal_version"] == __version__
        assert attrs["engine_flags"] == "-O3 -march=native"
        assert attrs["engine_compiler"] == "g++ 13"
        assert load_config(yaml.safe_load(attrs["config_yaml"])) == load_config(
            yaml.safe_load(data["attrs"]["config_yaml"])
        )
        assert attrs["wall_time_s"] == 12.5
        assert attrs["threads"] == 2 and attrs["ranks"] == 1
        assert yaml.safe_load(attrs["nested"]) == {"a": 1, "b": [1, 2]}
        assert attrs["flag"] == 1
        assert "units_convention" in attrs


def test_run_file_is_written_atomically(tmp_path: Path) -> None:
    data = _run_data()
    path = tmp_path / "RUN.nc"
    write_run_file(path, **data)
    assert list(tmp_path.iterdir()) == [path]
    data["attrs"]["bad"] = object()
    with pytest.raises(TypeError, match="attribute 'bad'"):
        write_run_file(tmp_path / "RUN2.nc", **data)
    assert list(tmp_path.iterdir()) == [path]


def test_run_file_without_snapshots(tmp_path: Path) -> None:
    data = _run_data()
    data["snapshot_times"] = []
    data["snapshots"] = {}
    path = tmp_path / "RUN.nc"
    write_run_file(path, **data)
    with open_run(path) as ds:
        assert ds.sizes["snapshot"] == 0
        assert "pos" not in ds and "particle" not in ds.sizes
        np.testing.assert_array_equal(ds.xi_l, data["diagnostics"]["xi_l"])


@pytest.mark.parametrize(
    ("change", "expected"),
    [
        (("diagnostics", "nonsense", np.zeros(N_T)), "add it to spinodal.io.schema.VARIABLES"),
        (("diagnostics", "xi_l", np.zeros(N_T + 1)), "diagnostics['xi_l']: shape"),
        (("snapshots", "pos", np.zeros((N_SNAP, N, 2))), "snapshots['pos']: shape"),
        (("snapshots", "rho", np.zeros((N_SNAP + 1, N))), "snapshots['rho']: shape"),
        (("snapshots", "ids", np.zeros(N)), "must be integers"),
        (("snapshots", "P", np.zeros((N_SNAP, N))), "unknown variable 'P'"),
        (("histograms", None, np.zeros((N_T, N_BINS + 1))), "histograms: shape"),
        (("histograms", None, np.full((N_T, N_BINS), 0.5)), "particle counts"),
        (("histogram_edges", None, np.zeros(N_BINS + 1)), "strictly increasing"),
    ],
)
def test_inconsistent_run_data_is_refused(tmp_path: Path, change: tuple, expected: str) -> None:
    data = _run_data()
    where, key, value = change
    if key is None:
        data[where] = value
    else:
        data[where][key] = value
    with pytest.raises(ValueError, match=re.escape(expected)):
        write_run_file(tmp_path / "RUN.nc", **data)
    assert list(tmp_path.iterdir()) == []


# --------------------------------------------------------------------------------------
# Provenance


def _checkout_commit() -> str:
    """HEAD of the checkout these tests are in, with -dirty as git status says; "unknown"
    outside a git checkout (an unpacked source tree)."""
    repo = Path(__file__).resolve().parents[2]

    def git(*args: str) -> subprocess.CompletedProcess[str]:
        return subprocess.run(
            ["git", "-C", str(repo), *args], capture_output=True, text=True, check=False
        )

    head = git("rev-parse", "HEAD")
    if head.returncode != 0 or git("ls-files", "--error-unmatch", "pyproject.toml").returncode:
        return "unknown"
    dirty = git("status", "--porcelain", "--untracked-files=no").stdout.strip()
    return head.stdout.strip() + ("-dirty" if dirty else "")


def test_provenance() -> None:
    info = provenance("threads: 0\n", {"flags": "-O2"}, 3.0, 4, ranks=2, cpu_time_s=9.0)
    assert info["spinodal_version"] == __version__
    # Without the engine's commit, the checkout's (the package is imported from it).
    assert info["git_commit"] == _checkout_commit()
    # The engine's commit, where it has one, is the run's: the code that computed it.
    built = provenance("", {"git_commit": "0" * 40 + "-dirty"}, 1.0, 1)
    assert built["git_commit"] == "0" * 40 + "-dirty"
    assert info["engine_flags"] == "-O2"
    assert info["config_yaml"] == "threads: 0\n"
    assert (info["wall_time_s"], info["threads"], info["ranks"]) == (3.0, 4, 2)
    assert info["cpu_time_s"] == 9.0 and np.isnan(built["cpu_time_s"])
    assert isinstance(info["hostname"], str) and info["hostname"]
    created = datetime.datetime.fromisoformat(info["created"])
    assert created.utcoffset() == datetime.timedelta(0)
    assert all(isinstance(v, str | int | float) for v in info.values())
