"""The engine's identity (spinodal.engine.identity): recorded, printed, and what it protects.

- the checkout's source hash computed in Python equals the build's (cmake/engine_identity.cmake);
  a comment or formatting edit keeps it, a code edit changes it;
- a changed source makes the installed engine stale (what scripts/bootstrap.sh and the
  workflow check); ``spinodal --version`` prints the identity;
- run files record it; a checkpoint of another configuration, initial condition or
  engine is refused naming what differs, and ``--restart`` starts afresh.
"""

from __future__ import annotations

import json
import re
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import xarray as xr
import yaml
from cli_helpers import spinodal_cli, stop_after_checkpoint

from spinodal.engine import identity
from spinodal.ic.files import read_initial_conditions, write_initial_conditions
from spinodal.ic.glass import make_glass
from spinodal.run.checkpoint import checkpoint_path

REPO = Path(__file__).resolve().parents[2]
SCRIPT = REPO / "cmake" / "engine_identity.cmake"


def _cmake_identity(source: Path, tmp_path: Path) -> dict[str, str]:
    """The build's identity of ``source``: the generated file of the CMake script."""
    out = tmp_path / "engine_identity.cpp"
    cmake = shutil.which("cmake", path=str(Path(sys.executable).parent)) or "cmake"
    subprocess.run(  # noqa: S603
        [
            cmake,
            f"-DSOURCE_DIR={source}",
            f"-DOUTPUT={out}",
            f"-DPython_EXECUTABLE={sys.executable}",
            "-P",
            str(SCRIPT),
        ],  # fmt: skip
        check=True,
        capture_output=True,
    )
    return dict(re.findall(r'(\w+)\(\) \{ return R?"\(?(.*?)\)?"; \}', out.read_text()))


def _fake_checkout(tmp_path: Path) -> Path:
    """A copy of the engine's sources (no git): what the hash covers, and the module that
    computes it."""
    root = tmp_path / "checkout"
    for rel in [*identity.source_files(REPO), "python/spinodal/engine/identity.py"]:
        (root / rel).parent.mkdir(parents=True, exist_ok=True)
        shutil.copyfile(REPO / rel, root / rel)
    return root


def test_source_hash_equals_the_builds(tmp_path: Path) -> None:
    root = _fake_checkout(tmp_path)
    built = _cmake_identity(root, tmp_path)
    assert built["source_hash"] == identity.source_hash(root) == identity.source_hash(REPO)
    assert built["git_commit"] == "unknown"  # not a git checkout
    assert re.fullmatch(r"[0-9a-f]{40}(-dirty)?", _cmake_identity(REPO, tmp_path)["git_commit"])
    # An editor's hidden file, a comment and re-indented code change neither hash.
    source = root / "engine" / "src" / "simulation.cpp"
    (source.parent / ".#simulation.cpp").write_text("editor lock")
    assert identity.source_hash(root) == built["source_hash"]
    text = source.read_text()
    source.write_text("// a new comment\n" + text.replace("\n  ", "\n      ") + "\n/* end */\n")
    assert _cmake_identity(root, tmp_path)["source_hash"] == built["source_hash"]
    cmake_file = root / "engine" / "CMakeLists.txt"
    cmake_file.write_text("# a comment\n" + cmake_file.read_text())
    assert identity.source_hash(root) == built["source_hash"]
    # A change to the code changes both, to the same hash.
    source.write_text(text + "\nnamespace { const int edited = 1; }\n")
    edited = _cmake_identity(root, tmp_path)["source_hash"]
    assert edited != built["source_hash"] and edited == identity.source_hash(root)


@pytest.mark.parametrize(
    ("same", "other"),
    [
        ("int a = 1; // one\n", "int  a =\n   1;\n"),
        ("/* a\n block */ f(x);", "f(x);"),
        ('s = "// not a comment";', 's = "// not a comment"; // a comment'),
        ("#include <a>\n#include <b>\nint x;", "#include <a>\n\n#include <b>\n  int x;"),
    ],
)
def test_normalised_source_drops_comments_and_layout(same: str, other: str) -> None:
    assert identity.normalised_source(same) == identity.normalised_source(other)


@pytest.mark.parametrize(
    ("one", "two"),
    [
        ("int a = 1;", "int a = 2;"),
        ('s = "a  b";', 's = "a b";'),  # whitespace inside a literal is code
        ('s = "/* x */";', 's = "";'),
        ("c = '/'; d = 1;", "c = '/'; d = 2;"),
        ("#define A 1\n+2", "#define A 1 +2"),  # a directive ends at its line
        ("n = 1'000; m = 1;", "n = 1'000; m = 2;"),  # digit separators are not literals
    ],
)
def test_normalised_source_keeps_every_change_of_code(one: str, two: str) -> None:
    assert identity.normalised_source(one) != identity.normalised_source(two)


def test_normalised_cmake_drops_comments_only() -> None:
    a = 'set(X "a # b")  # why\nadd(Y)\n'
    assert identity.normalised_source(a, cmake=True) == 'set(X "a # b") add(Y)'
    assert identity.normalised_source(a, cmake=True) != identity.normalised_source(
        'set(X "a")\nadd(Y)', cmake=True
    )


def test_installed_engine_identity() -> None:
    info = identity.engine_identity()
    assert re.fullmatch(r"[0-9a-f]{64}", info["source_hash"])
    assert re.fullmatch(r"[0-9a-f]{40}(-dirty)?", info["git_commit"])  # built from git
    assert info["compiler"] and info["flags"]
    assert info["id"] == identity.engine_id(info) and len(info["id"]) == 16
    other = {**info, "flags": info["flags"] + " -ffast-math"}
    assert identity.engine_id(other) != info["id"]
    assert identity.differences(info, other) == [f"flags: {info['flags']} -> {other['flags']}"]
    assert identity.differences(info, {**info, "git_commit": "0" * 40}) == []


def test_changed_sources_make_the_engine_stale(tmp_path: Path) -> None:
    """What scripts/bootstrap.sh (--check-install) and the workflow (--source) test."""
    root = _fake_checkout(tmp_path)
    source = root / "engine" / "src" / "forces.cpp"
    text = source.read_text()
    # A comment is not the engine: the installed one still matches (if it matched before).
    source.write_text(text + "\n// edited\n")
    assert identity.source_hash(root) == identity.source_hash(REPO)
    source.write_text(text + "\nnamespace { int edited; }\n")
    for flag in ("--source", "--check-install"):
        proc = subprocess.run(  # noqa: S603
            [sys.executable, "-m", "spinodal.engine.identity", flag, str(root)],
            capture_output=True,
            text=True,
            check=False,
        )
        assert proc.returncode == 1, flag
        assert "built from other sources" in proc.stderr
        assert json.loads(proc.stdout)["id"] == identity.engine_identity()["id"]


def test_version_prints_the_identity() -> None:
    proc = subprocess.run(  # noqa: S603
        [sys.executable, "-m", "spinodal.cli", "--version"],
        capture_output=True,
        text=True,
        check=True,
    )
    info = identity.engine_identity()
    from spinodal import __version__

    assert proc.stdout.startswith(f"spinodal {__version__}\n")
    for key in ("id", "source_hash", "git_commit", "compiler", "flags"):
        assert f"engine {key}: {info[key].strip()}\n" in proc.stdout, key


# --------------------------------------------------------------------------------------
# Run files and checkpoints


@pytest.fixture(scope="module")
def glass_file(tmp_path_factory: pytest.TempPathFactory) -> Path:
    path = tmp_path_factory.mktemp("glass") / "glass.nc"
    write_initial_conditions(path, make_glass(600, seed=3, n_ngb=50, threads=2, sph_rounds=20).ic)
    return path


def _config(tau: float = 0.05, t_max: float = 0.5) -> dict:
    return {
        "sph": {"n_ngb": 50},
        "thermostat": {"kind": "timescale", "T0": 0.8, "tau": tau},
        "quench": {"T0": 0.8},
        "time": {"dt_max": 5e-4, "t_max": t_max},
        "output": {"interval": 0.05, "snapshots": []},
        "checkpoint": {"interval_wall_s": 0.5},
        "threads": 2,
    }


def _interrupted_run(cfg: Path, ic: Path, out: Path) -> None:
    """Start a run and stop it with SIGTERM once it has written a checkpoint."""
    stop_after_checkpoint(spinodal_cli("run", cfg, "--ic", ic, "--out", out), out)


def _refused(cfg: Path, ic: Path, out: Path) -> str:
    proc = spinodal_cli("run", cfg, "--ic", ic, "--out", out)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == 2, err
    assert "not resuming a checkpoint" in err and "--restart" in err
    assert not out.exists()
    return err


def test_checkpoint_resumes_only_what_matches(glass_file: Path, tmp_path: Path) -> None:
    cfg, other_cfg = tmp_path / "cfg.yaml", tmp_path / "other.yaml"
    cfg.write_text(yaml.safe_dump(_config()))
    other_cfg.write_text(yaml.safe_dump(_config(tau=0.1, t_max=0.1)))
    out = tmp_path / "run.nc"
    _interrupted_run(cfg, glass_file, out)
    ckpt = checkpoint_path(out)
    with np.load(ckpt) as z:
        saved = {k: z[k] for k in z.files}
    assert json.loads(str(saved["engine_identity"]))["id"] == identity.engine_identity()["id"]

    # Another configuration: refused, naming the keys.
    assert "configuration (thermostat.tau, time.t_max)" in _refused(other_cfg, glass_file, out)
    # Other initial conditions (same particles, one velocity changed).
    ic = read_initial_conditions(glass_file)
    ic.vel[0, 0] += 1e-3
    other_ic = tmp_path / "other_ic.nc"
    write_initial_conditions(other_ic, ic)
    assert "initial condition" in _refused(cfg, other_ic, out)
    # Another engine: the recorded identity of the checkpoint edited.
    recorded = json.loads(str(saved["engine_identity"]))
    recorded["source_hash"] = "0" * 64
    with open(ckpt, "wb") as f:
        np.savez(f, **{**saved, "engine_identity": json.dumps(recorded)})
    err = _refused(cfg, glass_file, out)
    assert f"engine (source_hash: {'0' * 64} -> {identity.engine_identity()['source_hash']})" in err
    # A checkpoint from before identities (none recorded) is another engine too.
    with open(ckpt, "wb") as f:
        np.savez(f, **{k: v for k, v in saved.items() if k != "engine_identity"})
    assert "engine (source_hash: unknown" in _refused(cfg, glass_file, out)

    # --restart starts afresh, with the new configuration, and leaves no checkpoint.
    proc = spinodal_cli("run", other_cfg, "--ic", glass_file, "--out", out, "--restart")
    _, err = proc.communicate(timeout=120)
    assert proc.returncode == 0, err
    assert "resuming" not in err and not ckpt.exists()
    ds = xr.load_dataset(out)
    assert ds.attrs["tau"] == 0.1

    # The run file records the engine's identity and the package version.
    info = identity.engine_identity()
    for key in ("id", "source_hash", "git_commit", "compiler", "flags"):
        assert ds.attrs[f"engine_{key}"] == info[key], key
    assert ds.attrs["git_commit"] == info["git_commit"] != "unknown"
    from spinodal import __version__

    assert ds.attrs["spinodal_version"] == __version__
