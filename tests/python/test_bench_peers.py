"""``spinodal bench peers``: the peers' initial conditions read back field by field, the
smoothing-length conversion against a hand value, the parsers of SWIFT's and Gadget-2's
timing output on text copied from real runs, the case's refusals, and (with a SWIFT binary
in SPINODAL_SWIFT, a Gadget-2 binary in SPINODAL_GADGET2) a real run of each on 512
particles."""

from __future__ import annotations

import json
import math
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from spinodal.benchmarks import peer_files
from spinodal.ic.conditions import InitialConditions

h5py = pytest.importorskip("h5py")

N, NGB = 512, 40

# The step table of a real SWIFT run (N = 4096, N_ngb = 64, --steps=6, one thread), as it
# prints it, shortened to its first lines.
SWIFT_SAMPLE = """\
[00000.0] engine_config: took 7.602 ms.
#   Step           Time Scale-factor     Redshift      Time-step Time-bins      Updates    \
g-Updates    s-Updates sink-Updates    b-Updates  Wall-clock time [ms]  Props    Dead time [ms]
       0   0.000000e+00    1.0000000    0.0000000   0.000000e+00    1   56         4096      \
      0            0            0            0                98.579     25             6.362
       1   9.765625e-04    1.0000000    0.0000000   9.765625e-04   46   46         4096      \
      0            0            0            0                45.693      1            10.024
       2   1.953125e-03    1.0000000    0.0000000   9.765625e-04   46   47         4096      \
      0            0            0            0                38.207      0             1.521
       3   2.929688e-03    1.0000000    0.0000000   9.765625e-04   46   46         4096      \
      0            0            0            0                39.335      0             1.494
       4   3.906250e-03    1.0000000    0.0000000   9.765625e-04   46   48         2048      \
      0            0            0            0                19.516      0             1.440
[00000.4] main: done. Bye.
"""

# cpu.txt and timings.txt of a real Gadget-2 run (N = 4096, DesNumNgb = 64), first steps;
# cpu.txt's 18 columns cut to 4.
GADGET_CPU_SAMPLE = """\
Step 0, Time: 0, CPUs: 1
     20.03       0.00       0.00       0.00
Step 1, Time: 0.000976562, CPUs: 1
     20.11       0.00       0.07       0.00
Step 2, Time: 0.00195312, CPUs: 1
     20.18       0.00       0.14       0.00
Step 3, Time: 0.00292969, CPUs: 1
     20.26       0.00       0.22       0.01
"""
GADGET_TIMINGS_SAMPLE = """\
Step= 0  t= 0  dt= 0
Nf= 0000004096  total-Nf= 0000004096  ex-frac= 0  iter= 0
work-load balance: -nan  max=0 avg=0 PE0=0

Step= 1  t= 0.000976562  dt= 0.000976562
Nf= 0000004096  total-Nf= 0000012288  ex-frac= 0  iter= 0

Step= 2  t= 0.00195312  dt= 0.000976562
Nf= 0000002048  total-Nf= 0000016384  ex-frac= 0  iter= 0
"""


def particles(n: int = 64, seed: int = 3) -> InitialConditions:
    rng = np.random.default_rng(seed)
    box = np.full(3, 2.0)
    return InitialConditions(
        pos=rng.uniform(0.0, 2.0, (n, 3)),
        vel=rng.normal(0.0, 0.1, (n, 3)),
        mass=rng.uniform(1.0, 2.0, n),
        u=rng.uniform(0.4, 0.6, n),
        box=box,
    )


def test_eta_for_the_neighbour_number() -> None:
    # By hand: (3 * 250 / (4 pi))^(1/3) = 59.6831^(1/3) = 3.907963, over gamma = 2.207940.
    assert peer_files.swift_eta(250) == pytest.approx(1.769959, abs=2e-6)
    assert peer_files.swift_neighbours(peer_files.swift_eta(250)) == pytest.approx(250.0)
    # SWIFT's own example: eta 1.2348 is 48 neighbours for the cubic spline (gamma 1.825742).
    assert peer_files.swift_neighbours(1.2348, 1.825742) == pytest.approx(48.0, abs=0.05)
    with pytest.raises(ValueError, match="n_ngb"):
        peer_files.swift_eta(0)


def test_swift_ic_round_trip(tmp_path: Path) -> None:
    ic = particles()
    path = peer_files.write_swift_ic(tmp_path / "ics.hdf5", ic, NGB)
    with h5py.File(path, "r") as f:
        header = f["Header"].attrs
        np.testing.assert_array_equal(header["BoxSize"], ic.box)
        assert list(header["NumPart_Total"]) == [ic.n, 0, 0, 0, 0, 0]
        assert list(header["NumPart_ThisFile"]) == [ic.n, 0, 0, 0, 0, 0]
        assert not np.any(header["NumPart_Total_HighWord"])
        assert not np.any(header["Flag_Entropy_ICs"])  # u, not entropy
        assert header["NumFilesPerSnapshot"] == 1
        assert header["Dimension"] == 3
        units = f["Units"].attrs
        for symbol in ("L", "M", "t", "I", "T"):
            assert [v for k, v in units.items() if k.endswith(f"(U_{symbol})")] == [1.0]
        gas = f["PartType0"]
        np.testing.assert_array_equal(gas["Coordinates"][()], ic.pos)
        assert gas["Coordinates"].dtype == np.float64
        np.testing.assert_allclose(gas["Velocities"][()], ic.vel, rtol=1e-7)
        np.testing.assert_allclose(gas["Masses"][()], ic.mass, rtol=1e-7)
        np.testing.assert_allclose(gas["InternalEnergy"][()], ic.u, rtol=1e-7)
        np.testing.assert_array_equal(gas["ParticleIDs"][()], np.arange(1, ic.n + 1))
        # SWIFT's h is the support radius over gamma; the support radius holds NGB masses
        # at the mean density: (4 pi / 3) H^3 rho_mean = NGB m.
        support = gas["SmoothingLength"][()] * peer_files.SWIFT_GAMMA_WENDLAND_C4_3D
        rho = ic.mass.sum() / 8.0
        np.testing.assert_allclose(4 * np.pi / 3 * support**3 * rho, NGB * ic.mass, rtol=1e-5)


def test_gadget_ic_round_trip(tmp_path: Path) -> None:
    ic = particles()
    path = peer_files.write_gadget_ic(tmp_path / "ics.dat", ic)
    header = peer_files.read_gadget_header(path)
    assert header["npart"] == [ic.n, 0, 0, 0, 0, 0]
    assert header["npartTotal"] == [ic.n, 0, 0, 0, 0, 0]
    assert header["mass"] == [0.0] * 6  # masses per particle, in their own block
    assert (header["BoxSize"], header["num_files"], header["time"]) == (2.0, 1, 0.0)
    data = path.read_bytes()
    offset, blocks = 0, []
    while offset < len(data):
        (length,) = np.frombuffer(data, "<u4", 1, offset)
        blocks.append(data[offset + 4 : offset + 4 + int(length)])
        assert np.frombuffer(data, "<u4", 1, offset + 4 + int(length))[0] == length
        offset += int(length) + 8
    assert [len(b) for b in blocks] == [256, 12 * ic.n, 12 * ic.n, 4 * ic.n, 4 * ic.n, 4 * ic.n]
    np.testing.assert_allclose(np.frombuffer(blocks[1], "<f4").reshape(-1, 3), ic.pos, rtol=1e-7)
    np.testing.assert_allclose(np.frombuffer(blocks[2], "<f4").reshape(-1, 3), ic.vel, rtol=1e-6)
    np.testing.assert_array_equal(np.frombuffer(blocks[3], "<u4"), np.arange(1, ic.n + 1))
    np.testing.assert_allclose(np.frombuffer(blocks[4], "<f4"), ic.mass, rtol=1e-7)
    np.testing.assert_allclose(np.frombuffer(blocks[5], "<f4"), ic.u, rtol=1e-7)


def test_ic_writers_refuse_what_the_peers_cannot_read(tmp_path: Path) -> None:
    ic = particles()
    ic.box = np.array([2.0, 2.0, 1.0])
    with pytest.raises(ValueError, match="cubic box"):
        peer_files.write_swift_ic(tmp_path / "a.hdf5", ic, NGB)
    ic = particles()
    ic.pos[0, 1] = 2.5
    with pytest.raises(ValueError, match="outside the box"):
        peer_files.write_gadget_ic(tmp_path / "a.dat", ic)


def test_swift_step_parser() -> None:
    steps = peer_files.parse_swift_steps(SWIFT_SAMPLE)
    assert [s.step for s in steps] == [0, 1, 2, 3, 4]
    assert steps[2].seconds == pytest.approx(0.038207)
    assert steps[2].dt == pytest.approx(9.765625e-04)
    assert steps[2].updates == 4096
    timed = peer_files.timed_steps(steps, 1, 2, 4096)
    assert sum(s.seconds for s in timed) == pytest.approx(0.038207 + 0.039335)
    with pytest.raises(ValueError, match="fewer than all"):
        peer_files.timed_steps(steps, 2, 2, 4096)  # step 4 moved half the particles
    with pytest.raises(ValueError, match="timed steps found"):
        peer_files.timed_steps(steps, 2, 5, 4096)
    with pytest.raises(ValueError, match="no step lines"):
        peer_files.parse_swift_steps("SWIFT: error")


def test_gadget_timing_parsers() -> None:
    totals = peer_files.parse_gadget_cpu(GADGET_CPU_SAMPLE)
    assert totals == {0: 20.03, 1: 20.11, 2: 20.18, 3: 20.26}
    seconds = peer_files.gadget_step_seconds(totals, 1, 2)
    assert seconds == pytest.approx([0.07, 0.08])
    with pytest.raises(ValueError, match="missing"):
        peer_files.gadget_step_seconds(totals, 2, 2)
    forces = peer_files.parse_gadget_timings(GADGET_TIMINGS_SAMPLE)
    assert forces[1] == (0.000976562, 4096)
    peer_files.check_gadget_steps(forces, 1, 1, 4096, 2.0**-10)
    with pytest.raises(ValueError, match="did not move all"):
        peer_files.check_gadget_steps(forces, 1, 2, 4096, 2.0**-10)


def test_fixed_step_and_parameter_files() -> None:
    assert peer_files.fixed_step(1e-3) == 2.0**-10
    assert peer_files.fixed_step(2.0**-10) == 2.0**-10
    with pytest.raises(ValueError, match="dt"):
        peer_files.fixed_step(0.0)
    swift = peer_files.swift_parameters("ics.hdf5", 1.5, 2.0**-10)
    assert "resolution_eta: 1.5\n" in swift and "dt_max: 0.0009765625\n" in swift
    gadget = dict(
        line.split(maxsplit=1)
        for line in peer_files.gadget_parameters("ics.dat", ".", 1.0, 64, 2.0**-10, 13).splitlines()
    )
    # 13 steps need the time line of the next power of two: 16 steps of dt.
    assert float(gadget["TimeMax"]) == 16 * 2.0**-10
    assert gadget["DesNumNgb"] == "64" and gadget["PeriodicBoundariesOn"] == "1"


def bench_peers(cwd: Path, *args: str | Path, code: int = 0) -> subprocess.CompletedProcess:
    done = subprocess.run(
        [sys.executable, "-m", "spinodal.cli", "bench", "peers", *map(str, args)],
        cwd=cwd,
        capture_output=True,
        text=True,
        timeout=900,
    )
    assert done.returncode == code, done.stderr[-3000:]
    return done


def test_case_refuses_bad_input(tmp_path: Path) -> None:
    fake = tmp_path / "swift"
    fake.write_text("not a program")
    for args, message in [
        ((), "give a peer"),
        (("--swift", tmp_path / "missing"), "not an executable"),
        (("--swift", fake), "not an executable"),
        (("--gadget", fake), "not an executable"),
        (("--swift", sys.executable, "--steps", "0"), "steps >= 1"),
        (("--swift", sys.executable, "--dt", "2"), "dt"),
        (("--swift", sys.executable, "--physics", "all,nothing"), "physics"),
    ]:
        done = bench_peers(tmp_path, "--n", N, "--ngb", NGB, *args, code=2)
        assert message in done.stderr, (args, done.stderr)
        assert not done.stdout.strip()
        assert not (tmp_path / "results").exists()  # refused before any particle is made


PEERS = {"swift": os.environ.get("SPINODAL_SWIFT"), "gadget": os.environ.get("SPINODAL_GADGET2")}


@pytest.mark.parametrize("peer", list(PEERS))
def test_real_peer_run(tmp_path: Path, peer: str) -> None:
    binary = PEERS[peer]
    if not binary:
        variable = "SPINODAL_SWIFT" if peer == "swift" else "SPINODAL_GADGET2"
        pytest.skip(f"no {peer} binary: set {variable} (benchmarks/peers/build_*.sh)")
    done = bench_peers(
        tmp_path, f"--{peer}", binary, "--n", N, "--ngb", NGB, "--steps", "2", "--rounds", "2"
    )
    result = json.loads(done.stdout.strip().splitlines()[-1])
    name = "swift" if peer == "swift" else "gadget2"
    costs = result["us_per_particle_step"]
    assert set(costs) == {"engine all", "engine hydro-only", name}
    assert all(len(v) == 2 and all(x > 0 for x in v) for v in costs.values())
    for choice in ("all", "hydro-only"):
        ratios = result["ratio_peer_over_engine"][f"{name} / engine {choice}"]
        expected = [p / e for p, e in zip(costs[name], costs[f"engine {choice}"], strict=True)]
        assert ratios == pytest.approx(expected, rel=2e-3)
    if peer == "swift":
        about = result["peers"]["swift"]
        assert about["target_neighbours"] == pytest.approx(NGB, abs=1e-3)
        assert "wendland-C4" in about["build"]["Config. options"]
    assert math.isclose(result["peers"][name]["dt"], 2.0**-10)


@pytest.mark.parametrize("script", ["build_swift.sh", "build_gadget2.sh"])
def test_build_scripts_refuse_clearly(tmp_path: Path, script: str) -> None:
    path = Path(__file__).resolve().parents[2] / "benchmarks" / "peers" / script
    inside = path.parents[2] / "build" / "peer-refused"
    for args, message in [
        ((), "usage"),
        ((tmp_path, tmp_path / "out"), "is not"),  # an empty directory is no source tree
        ((tmp_path, inside), "inside the repository"),
    ]:
        done = subprocess.run(
            ["bash", str(path), *map(str, args)], capture_output=True, text=True, timeout=60
        )
        assert done.returncode == 2, (args, done.stderr)
        assert message in done.stderr, (args, done.stderr)
    assert not (tmp_path / "out").exists() and not inside.exists()
