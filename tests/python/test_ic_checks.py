"""Bad initial-condition files and impossible glass requests, refused before any work:
every case through the command line, one line of message naming the variable, the
particle index and the value as a plain number, exit status 2, nothing written.
"""

from __future__ import annotations

import subprocess
import sys
from collections.abc import Callable
from pathlib import Path

import netCDF4
import numpy as np
import pytest
import yaml

from spinodal.cli.main import main as cli_main
from spinodal.ic.checks import ICError
from spinodal.ic.conditions import InitialConditions
from spinodal.ic.files import read_initial_conditions
from spinodal.ic.glass import make_glass
from spinodal.run.checkpoint import checkpoint_path
from spinodal.run.outputs import lock_path

N = 300
NGB = 40


@pytest.fixture(scope="module")
def glass() -> InitialConditions:
    return make_glass(N, seed=3, n_ngb=NGB, threads=2, sph_rounds=5).ic


def _config(tmp_path: Path, **sections: dict) -> Path:
    cfg = {
        "sph": {"n_ngb": NGB},
        "thermostat": {"kind": "scaling", "T0": 0.8},
        "time": {"dt_max": 5e-3, "t_max": 0.01},
        "output": {"interval": 0.01, "snapshots": []},
        "threads": 2,
    }
    cfg.update(sections)
    path = tmp_path / "cfg.yaml"
    path.write_text(yaml.safe_dump(cfg))
    return path


def write_raw(
    path: Path,
    arrays: dict[str, np.ndarray],
    box: object = (1.0, 1.0, 1.0),
    dims: dict[str, tuple[str, ...]] | None = None,
) -> Path:
    """An IC file written with netCDF4 directly, so that nothing checks it on the way."""
    with netCDF4.Dataset(path, "w") as ds:
        for var, value in arrays.items():
            arr = np.asarray(value)
            names = (dims or {}).get(var) or ("particle", "xyz")[: arr.ndim]
            for dim, size in zip(names, arr.shape, strict=True):
                if dim not in ds.dimensions:
                    ds.createDimension(dim, size)
            ds.createVariable(var, "f8", names)[...] = arr
        if box is not None:
            ds.setncattr("box_size", box)
    return path


def _arrays(ic: InitialConditions) -> dict[str, np.ndarray]:
    return {v: np.array(getattr(ic, v)) for v in ("pos", "vel", "mass", "u")}


def _refused(capsys: pytest.CaptureFixture[str], cfg: Path, ic: Path, out: Path) -> str:
    """`spinodal run` on a bad IC: status 2, one plain line, nothing on disk."""
    status = cli_main(["run", str(cfg), "--ic", str(ic), "--out", str(out)])
    err = capsys.readouterr().err
    assert status == 2, err
    assert len(err.strip().splitlines()) == 1, err
    assert err.startswith("spinodal run: error: ") and str(ic) in err
    assert "Traceback" not in err and "np.float64" not in err and "array(" not in err
    assert not out.exists() and not checkpoint_path(out).exists()
    assert not lock_path(out).exists()
    return err


def _set(var: str, index: tuple[int, ...], value: float) -> Callable[[dict], None]:
    def change(arrays: dict) -> None:
        arrays[var][index] = value

    return change


def _squeeze(arrays: dict) -> None:
    # 60 particles moved into a cube of side 0.1: rho ~ 60 m / 1e-3 = 100 >> 1/b = 2
    arrays["pos"][:60] = 0.4 + 0.1 * (arrays["pos"][:60] % 1.0)


def _coincide(arrays: dict) -> None:
    arrays["pos"][12] = arrays["pos"][3]


def _cold(arrays: dict) -> None:
    arrays["u"][9] = -5.0


ARRAY_CASES = {
    "nan pos": (_set("pos", (7, 1), np.nan), ["variable pos", "pos[7, 1] = nan", "particle 7"]),
    "inf vel": (_set("vel", (3, 0), np.inf), ["variable vel", "vel[3, 0] = inf", "particle 3"]),
    "nan u": (_set("u", (5,), np.nan), ["variable u", "u[5] = nan", "particle 5"]),
    "-inf u": (_set("u", (6,), -np.inf), ["u[6] = -inf"]),
    "inf mass": (_set("mass", (2,), np.inf), ["variable mass", "mass[2] = inf"]),
    "nan mass": (_set("mass", (8,), np.nan), ["mass[8] = nan"]),
    "zero mass": (_set("mass", (4,), 0.0), ["masses must be > 0", "mass[4] = 0 "]),
    "negative mass": (_set("mass", (4,), -1e-3), ["masses must be > 0", "mass[4] = -0.001"]),
    "T <= 0": (_cold, ["u[9] = -5 gives T = (u + a rho)/k_b = -", "<= 0", "rho[9] = 0."]),
    "rho >= 1/b": (_squeeze, ["SPH density at t = 0 rho[", ">= 1/b = 2", "eos.b = 0.5"]),
    "coincident": (_coincide, ["particles 3 and 12 are at exactly the same position ("]),
}


@pytest.mark.parametrize("case", list(ARRAY_CASES))
def test_bad_values_are_refused(
    glass: InitialConditions, tmp_path: Path, capsys: pytest.CaptureFixture[str], case: str
) -> None:
    change, expected = ARRAY_CASES[case]
    arrays = _arrays(glass)
    change(arrays)
    ic = write_raw(tmp_path / "bad.nc", arrays)
    err = _refused(capsys, _config(tmp_path), ic, tmp_path / "run.nc")
    for text in expected:
        assert text in err, (text, err)


def test_cold_u_is_accepted_when_a_quench_overwrites_it(
    glass: InitialConditions, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """The run never uses a u that the quench replaces: said, not refused."""
    arrays = _arrays(glass)
    arrays["u"][:] = -5.0
    ic = write_raw(tmp_path / "cold.nc", arrays)
    out = tmp_path / "run.nc"
    cfg = _config(tmp_path, quench={"T0": 0.8})
    assert cli_main(["run", str(cfg), "--ic", str(ic), "--out", str(out)]) == 0
    assert "u gives T <= 0 at some particles; unused, since the quench sets T = 0.8" in (
        capsys.readouterr().err
    )
    with netCDF4.Dataset(out) as ds:
        assert ds["T_mean"][0] == pytest.approx(0.8, abs=1e-12)


def test_particles_outside_the_box_are_wrapped_and_said(
    glass: InitialConditions, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    arrays = _arrays(glass)
    arrays["pos"][:5] += np.array([1.0, -3.0, 0.0])
    ic = write_raw(tmp_path / "outside.nc", arrays)
    np.testing.assert_allclose(read_initial_conditions(ic).pos, glass.pos, rtol=0, atol=1e-14)
    assert read_initial_conditions(ic).wrapped == 5
    out = tmp_path / "run.nc"
    assert cli_main(["run", str(_config(tmp_path)), "--ic", str(ic), "--out", str(out)]) == 0
    assert "5 particle(s) outside the box, wrapped into it" in capsys.readouterr().err


def _schema_file(tmp_path: Path, glass: InitialConditions, case: str) -> Path:
    arrays, box, dims = _arrays(glass), (1.0, 1.0, 1.0), None
    path = tmp_path / "bad.nc"
    if case == "transposed pos":
        arrays["pos"] = arrays["pos"][:3].T.copy()
        arrays = {k: v[:3] for k, v in arrays.items() if k != "pos"} | {"pos": arrays["pos"]}
        dims = {"pos": ("xyz", "particle")}
    elif case == "pos of 2 components":
        arrays["pos"] = arrays["pos"][:, :2]
        dims = {"pos": ("particle", "xy")}
    elif case == "u on its own dim":
        arrays["u"] = arrays["u"][:-1]
        dims = {"u": ("particle2",)}
    elif case == "mass 2-d":
        arrays["mass"] = np.tile(arrays["mass"][:, None], 3)
        dims = {"mass": ("particle", "xyz")}
    elif case == "no particles":
        arrays = {k: v[:0] for k, v in arrays.items()}
    elif case == "missing u":
        del arrays["u"]
    elif case.startswith("box"):
        box = {
            "box missing": None,
            "box of 2": (1.0, 1.0),
            "box zero": (1.0, 0.0, 1.0),
            "box negative": (1.0, -1.0, 1.0),
            "box nan": (1.0, np.nan, 1.0),
            "box inf": (1.0, np.inf, 1.0),
        }[case]
    return write_raw(path, arrays, box, dims)


SCHEMA_CASES = {
    "transposed pos": "variable pos has dims (xyz, particle), expected (particle, xyz)",
    "pos of 2 components": "variable pos has shape (300, 2), expected (300, 3)",
    "u on its own dim": "variable u has shape (299,), expected (300,)",
    "mass 2-d": "variable mass has shape (300, 3), expected (N,)",
    "no particles": "no particles",
    "missing u": "missing variable(s) u",
    "box missing": "missing global attribute box_size",
    "box of 2": "box_size must be 3 numbers (Lx, Ly, Lz) (got [1.0, 1.0])",
    "box zero": "box_size must be finite and > 0 (got (1, 0, 1))",
    "box negative": "box_size must be finite and > 0 (got (1, -1, 1))",
    "box nan": "box_size must be finite and > 0 (got (1, nan, 1))",
    "box inf": "box_size must be finite and > 0 (got (1, inf, 1))",
}


@pytest.mark.parametrize("case", list(SCHEMA_CASES))
def test_bad_schema_is_refused(
    glass: InitialConditions, tmp_path: Path, capsys: pytest.CaptureFixture[str], case: str
) -> None:
    ic = _schema_file(tmp_path, glass, case)
    err = _refused(capsys, _config(tmp_path), ic, tmp_path / "run.nc")
    assert SCHEMA_CASES[case] in err


def test_fewer_particles_than_neighbours_is_refused(
    glass: InitialConditions, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    arrays = {k: v[:30] for k, v in _arrays(glass).items()}
    ic = write_raw(tmp_path / "few.nc", arrays)
    err = _refused(capsys, _config(tmp_path), ic, tmp_path / "run.nc")
    assert "N = 30 particles, fewer than sph.n_ngb = 40" in err


def _good_file(tmp_path: Path, glass: InitialConditions) -> Path:
    return write_raw(tmp_path / "good.nc", _arrays(glass))


@pytest.mark.parametrize("keep", [0, 8, 100, 0.5, -200, -1])
def test_empty_truncated_and_foreign_files_are_refused(
    glass: InitialConditions,
    tmp_path: Path,
    capsys: pytest.CaptureFixture[str],
    keep: float,
) -> None:
    """A file cut after `keep` bytes (a fraction, or counted from the end)."""
    data = _good_file(tmp_path, glass).read_bytes()
    n = int(keep * len(data)) if isinstance(keep, float) else keep % len(data) if keep else 0
    ic = tmp_path / "cut.nc"
    ic.write_bytes(data[:n])
    err = _refused(capsys, _config(tmp_path), ic, tmp_path / "run.nc")
    assert any(
        text in err
        for text in ("empty file (0 bytes)", "not a readable netCDF file", "truncated or damaged")
    ), err


def test_a_text_file_is_refused(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    ic = tmp_path / "notes.nc"
    ic.write_text("pos vel mass u\n" * 100)
    assert "not a readable netCDF file" in _refused(
        capsys, _config(tmp_path), ic, tmp_path / "r.nc"
    )


def test_the_good_file_runs(
    glass: InitialConditions, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """The control: the file the bad cases were made from passes every check."""
    out = tmp_path / "run.nc"
    ic = _good_file(tmp_path, glass)
    assert cli_main(["run", str(_config(tmp_path)), "--ic", str(ic), "--out", str(out)]) == 0
    assert out.exists() and not lock_path(out).exists()


def test_the_real_command_prints_one_line(glass: InitialConditions, tmp_path: Path) -> None:
    arrays = _arrays(glass)
    _coincide(arrays)
    ic = write_raw(tmp_path / "bad.nc", arrays)
    cmd = [sys.executable, "-m", "spinodal.cli", "run", str(_config(tmp_path)), "--ic", str(ic)]
    proc = subprocess.run(  # noqa: S603 (fixed arguments)
        [*cmd, "--out", str(tmp_path / "run.nc")], capture_output=True, text=True, timeout=120
    )
    assert proc.returncode == 2
    assert proc.stderr.strip().splitlines() == [
        f"spinodal run: error: {ic}: particles 3 and 12 are at exactly the same position "
        + proc.stderr.split("same position ", 1)[1].strip()
    ]


def test_writing_coincident_particles_is_refused(glass: InitialConditions, tmp_path: Path) -> None:
    from spinodal.ic.files import write_initial_conditions

    pos = glass.pos.copy()
    pos[1] = pos[0]
    with pytest.raises(ICError, match="particles 0 and 1 are at exactly the same position"):
        write_initial_conditions(
            tmp_path / "ic.nc", InitialConditions(**{**vars(glass), "pos": pos})
        )
    assert not (tmp_path / "ic.nc").exists()


GLASS_CASES = {
    "n zero": (["--n", "0"], "n: must be >= 1 (got 0)"),
    "n negative": (["--n", "-5"], "n: must be >= 1 (got -5)"),
    "n_ngb = n": (["--n", "30", "--n-ngb", "30"], "n_ngb: must be in [21, n) (got 30 for n = 30)"),
    "n_ngb below the self term": (["--n", "100", "--n-ngb", "20"], "must be in [21, n) (got 20"),
    "n_ngb > n": (["--n", "100", "--n-ngb", "250"], "n_ngb: must be in [21, n) (got 250"),
    "n_ngb zero": (["--n", "100", "--n-ngb", "0"], "n_ngb: must be in [21, n) (got 0"),
    "rho0 >= 1/b": (["--n", "100", "--n-ngb", "40", "--rho0", "2.5"], "rho0: must be in (0, 1/b"),
    "rho0 nan": (["--n", "100", "--n-ngb", "40", "--rho0", "nan"], "rho0: must be in (0, 1/b"),
    "T zero": (["--n", "100", "--n-ngb", "40", "--temperature", "0"], "temperature: must be"),
    "T inf": (["--n", "100", "--n-ngb", "40", "--temperature", "inf"], "finite and > 0 (got inf)"),
    "seed negative": (["--n", "100", "--n-ngb", "40", "--seed", "-1"], "seed: must be >= 0"),
    "threads negative": (["--n", "100", "--n-ngb", "40", "--threads", "-2"], "threads: must be"),
}


@pytest.mark.parametrize("case", list(GLASS_CASES))
def test_impossible_glass_requests_are_refused(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], case: str
) -> None:
    args, expected = GLASS_CASES[case]
    if "--seed" not in args:
        args = [*args, "--seed", "1"]
    out = tmp_path / "glass.nc"
    assert cli_main(["glass", *args, "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert err.startswith("spinodal glass: error: ") and expected in err, err
    assert len(err.strip().splitlines()) == 1 and not out.exists()
