"""Every ``spinodal bench`` case on a tiny input, through the command line as a user runs it:
the result's fields, the host description, and numbers that must agree with each other
(what is measured, not how fast)."""

from __future__ import annotations

import json
import shutil
import subprocess
import sys
from pathlib import Path

import pytest
import yaml

from spinodal import _engine
from spinodal.benchmarks.host import HOST_FIELDS, build_isa, cpu_isa
from spinodal.benchmarks.records import (
    append_record,
    default_records_dir,
    make_record,
    markdown_table,
    read_records,
)

N, NGB = 512, 40
REPO = Path(__file__).resolve().parents[2]
RECORDS = REPO / "benchmarks" / "records"


def bench(cwd: Path, *args: str | Path) -> dict:
    """``spinodal bench ARGS`` in ``cwd`` (its results/bench cache); the printed result."""
    done = subprocess.run(
        [sys.executable, "-m", "spinodal.cli", "bench", *map(str, args)],
        cwd=cwd,
        capture_output=True,
        text=True,
        timeout=600,
    )
    assert done.returncode == 0, done.stderr[-3000:]
    result = json.loads(done.stdout.strip().splitlines()[-1])
    for field in HOST_FIELDS:
        assert field in result, field
    assert result["cpu"] and result["cpu"] != "unknown"
    assert result["vector_bits"] in (128, 256, 512)
    assert result["compiler"] == _engine.build_info()["compiler"]
    return result


def refused(cwd: Path, *args: str) -> str:
    done = subprocess.run(
        [sys.executable, "-m", "spinodal.cli", "bench", *args],
        cwd=cwd,
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert done.returncode == 2, done.stderr
    assert not done.stdout.strip()
    return done.stderr


@pytest.fixture(scope="module")
def work(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A working directory whose results/bench cache the cases share."""
    return tmp_path_factory.mktemp("bench")


def test_step_record_and_table(work: Path) -> None:
    records = work / "records"
    r = bench(work, "--n", N, "--ngb", NGB, "--steps", 2, "--record", "--records", records)
    assert (r["N"], r["N_ngb"], r["steps"], r["state"]) == (N, NGB, 2, "glass")
    wall = r["us_per_particle_step_wall"]
    assert wall > 0.0 and r["us_per_particle_step_per_core"] == pytest.approx(wall, rel=1e-3)
    assert r["wall_s"] == pytest.approx(wall * 1e-6 * N * 2, rel=0.02, abs=2e-4)
    split = r["split_us_per_particle_step_wall"]
    assert split["density"] > 0.0 and split["forces"] > 0.0
    assert sum(split.values()) <= wall * 1.05
    # A relaxed glass right after the quench: h predicted from continuity meets the
    # tolerance nearly everywhere, so about one density evaluation per particle-step.
    assert 1.0 <= r["density_evaluations_per_particle_step"] < 1.5
    assert r["mean_dt"] == pytest.approx(r["dt_max"])  # no other limit binds in 2 steps
    rows = read_records(records, "step")
    assert len(rows) == 1
    assert rows[0]["params"]["N"] == N and rows[0]["commit"] == r["commit"]
    assert rows[0]["result"]["us_per_particle_step_wall"] == wall
    assert "N" not in rows[0]["result"] and "cpu" not in rows[0]["result"]
    # The explicit case name runs the same case and appends a second row.
    again = bench(
        work, "step", "--n", N, "--ngb", NGB, "--steps", 2, "--record", "--records", records
    )
    assert again["N"] == N and len(read_records(records, "step")) == 2
    table = subprocess.run(
        [sys.executable, "-m", "spinodal.cli", "bench", "table", "step", "--records", records],
        capture_output=True,
        text=True,
        check=True,
    ).stdout.splitlines()
    assert table[0].startswith("| commit | date | cpu | vector |")
    assert len(table) == 4 and r["commit"] in table[2] and r["cpu"] in table[2]


def test_step_options_are_checked_before_any_work(work: Path) -> None:
    assert "physics" in refused(work, "--n", "216", "--physics", "nothing")
    assert "h_tolerance" in refused(work, "--n", "216", "--h-tolerance", "-1")
    assert "ranks" in refused(work, "--ranks", "0")


def test_h_tolerance_cell_size_and_slots_reach_the_engine(work: Path) -> None:
    r = bench(
        work,
        *("--n", N, "--ngb", NGB, "--steps", 2, "--h-tolerance", 0.02),
        *("--cell-particles", 40, "--sum-slots", 3),
    )
    assert r["h_tolerance"] == 0.02 and r["cell_particles"] == 40.0 and r["sum_slots"] == 3
    # A tolerance of 2 % of N_ngb is met by the prediction everywhere: no Newton solve.
    assert r["density_evaluations_per_particle_step"] == 1.0


def test_scaling(work: Path) -> None:
    args = ("--sizes", f"{N},{8 * N}x2", "--states", "glass", "--ngb", NGB)
    r = bench(work, "scaling", *args, "--particle-steps", 1000, "--rounds", 1)
    assert [(row["N"], row["tile"], row["steps"]) for row in r["rows"]] == [
        (N, 1, 3),
        (8 * N, 2, 3),
    ]
    assert all(row["us_per_particle_step_per_core"] > 0.0 for row in r["rows"])
    best = [row["us_per_particle_step_per_core"] for row in r["rows"]]
    assert r["growth_largest_over_smallest"]["glass"] == pytest.approx(best[1] / best[0], rel=1e-2)
    assert "sizes" in refused(work, "scaling", "--sizes", "1000x3")


def test_quench(work: Path) -> None:
    r = bench(
        work, "quench", "--n", N, "--ngb", NGB, "--t-end", 0.1, "--interval", 0.05,
        "--seeds", "1,2", "--couplings", "ST,PT",
    )  # fmt: skip
    assert [(run["coupling"], run["seed"]) for run in r["runs"]] == [
        ("ST", 1), ("ST", 2), ("PT", 1), ("PT", 2)
    ]  # fmt: skip
    for run in r["runs"]:
        assert run["t"] == [0.05, 0.1]
        # No step is longer than dt_max = 5e-3: at least 10 steps per interval.
        assert run["steps"][0] >= 10 and run["steps"][1] >= run["steps"][0] + 10
        assert all(0.0 <= mu <= 1.0 for mu in run["mu_l"])
        assert 1.0 <= run["density_evaluations_per_particle_step"] < 3.0
    assert [f["steps"] for f in r["final"]] == [run["steps"][-1] for run in r["runs"]]
    assert "couplings" in refused(work, "quench", "--couplings", "XY")


def test_pairs_of_a_state(work: Path) -> None:
    r = bench(work, "pairs", "--n", N, "--ngb", NGB, "--state", "glass")
    (snap,) = r["snapshots"]
    # Each particle meets about N_ngb others within its own h; within max(h_i, h_j) a
    # few more. The cells' buffers hold more than that, never fewer.
    assert 0.7 * NGB < snap["interacting_pairs_per_particle"] < 1.5 * NGB
    assert snap["evaluations_per_particle"] >= snap["interacting_pairs_per_particle"]
    assert snap["share_interacting"] == pytest.approx(
        snap["interacting_pairs_per_particle"] / snap["evaluations_per_particle"], rel=1e-2
    )


def test_h_prediction(work: Path) -> None:
    r = bench(work, "h-prediction", "--n", N, "--ngb", NGB, "--state", "glass", "--steps", 3)
    assert len(r["per_step"]) == 3 and r["per_step"][0]["second_order_misses"] is None
    for row in r["per_step"]:
        assert row["dt"] > 0.0 and 1.0 <= row["density_evaluations"] < 3.0
        assert 0.0 <= row["first_order_misses"] <= 1.0
    assert 0.0 <= r["mean_second_order_misses"] <= 1.0
    assert r["h_tolerance"] > 0.0


def test_study_run_and_pairs_of_its_snapshots(work: Path) -> None:
    bench(work, "--n", N, "--ngb", NGB, "--steps", 2)  # the cached glass
    glass = work / "results" / "bench" / "glasses" / f"glass_N{N}_ngb{NGB}_seed1.nc"
    config = work / "run.yaml"
    config.write_text(
        yaml.safe_dump(
            {
                "sph": {"n_ngb": NGB},
                "thermostat": {"kind": "timescale", "T0": 0.8, "tau": 0.05},
                "quench": {"T0": 0.8},
                "time": {"dt_max": 5e-3, "t_max": 0.05},
                "output": {"interval": 0.05, "snapshots": [0.05]},
                "threads": 1,
            }
        )
    )
    r = bench(
        work, "study-run", "--config", config, "--ic", glass, "--t-from", 0.01, "--t-to", 0.03
    )
    assert r["N"] == N and r["steps"] >= 4  # 0.02 at dt <= 5e-3
    assert r["us_per_particle_step_wall"] > 0.0 and 0.0 <= r["mu_l"] <= 1.0
    split = r["split_us_per_particle_step_wall"]
    assert 0.0 < split["density"] + split["forces"] <= r["us_per_particle_step_wall"] * 1.05
    run_file = work / "run.nc"
    done = subprocess.run(
        [sys.executable, "-m", "spinodal.cli", "run", config, "--ic", glass, "--out", run_file],
        cwd=work,
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert done.returncode == 0, done.stderr[-2000:]
    p = bench(work, "pairs", "--run", run_file)
    assert [s["t"] for s in p["snapshots"]] == [0.05]
    assert 0.7 * NGB < p["snapshots"][0]["interacting_pairs_per_particle"] < 1.5 * NGB


def test_ab_alternates_two_engines(work: Path) -> None:
    module = _engine.__file__
    r = bench(
        work, "ab", "--engine", "installed", "--engine", f"again={module}", "--rounds", 2,
        "step", "--n", N, "--ngb", NGB, "--steps", 2,
    )  # fmt: skip
    assert r["ab_case"] == "step" and r["rounds"] == 2
    labels = [e["label"] for e in r["engines"]]
    assert labels[1] == "again" and r["engines"][1]["module"] == str(Path(module).resolve())
    assert r["engines"][0]["engine_id"] == r["engines"][1]["engine_id"]
    assert [len(runs) for runs in r["runs"]] == [2, 2]
    cost = r["summary"]["us_per_particle_step_wall"]
    for label in labels:
        lo, hi = cost[label]
        assert 0.0 < lo <= hi
    lo, hi = cost[f"again / {labels[0]}"]
    assert 0.0 < lo <= hi
    # The same engine twice: the same physics, to the bit.
    evals = [[run["density_evaluations_per_particle_step"] for run in runs] for runs in r["runs"]]
    assert len({e for runs in evals for e in runs}) == 1
    assert "engine" in refused(
        work, "ab", "--engine", "installed", "--engine", "/nonexistent", "step"
    )
    assert "step" in refused(
        work, "ab", "--engine", "installed", "--engine", module, "step", "--bad"
    )


def test_ab_compares_quenches_with_the_seed_spread(work: Path) -> None:
    module = _engine.__file__
    r = bench(
        work, "ab", "--engine", "installed", "--engine", module, "--rounds", 1,
        "quench", "--n", N, "--ngb", NGB, "--t-end", 0.1, "--seeds", "1,2",
    )  # fmt: skip
    st = r["summary"]["ST"]
    # One engine against itself: no shift in mu_l, the same steps.
    assert st["engine 1"]["max_mu_l_shift_per_seed"] == [0.0, 0.0]
    assert st["engine 1"]["steps"] == st["engine 0"]["steps"]
    assert st["engine 0"]["seed_spread_mu_l"] >= 0.0


@pytest.mark.skipif(
    not (shutil.which("mpirun", path=str(Path(sys.executable).parent)) or shutil.which("mpirun"))
    or not _engine.build_info().get("mpi", False),
    reason="needs mpirun and an engine built with MPI",
)
def test_mpi_ranks_threads_and_copies(work: Path) -> None:
    r = bench(work, "mpi", "--n", N, "--ngb", NGB, "--steps", 2, "--rounds", 1)
    assert r["ranks"] == 2 and r["configurations"] == ["ranks", "threads", "copies"]
    (rnd,) = r["rounds"]
    assert rnd["ranks"]["ranks"] == 2 and rnd["threads"]["threads"] == 2
    assert rnd["ranks"]["particle_imbalance"] >= 1.0
    assert rnd["ranks"]["halo_ghosts_per_particle"] > 0.0  # two domains share a boundary
    assert len(rnd["copies"]) == 2
    s = r["summary"]
    for key in ("speed_up_ranks", "speed_up_threads", "copies_slowdown"):
        lo, hi = s[key]
        assert 0.0 < lo <= hi
    # The largest rank's time in exchanges over rank 0's wall time of the benchmark: the
    # two windows differ by the ranks' skew, so on a loaded machine it can pass 1 a little.
    assert 0.0 <= s["communication_fraction"][0] < 1.5


def test_model_tables() -> None:
    out = subprocess.run(
        [sys.executable, "-m", "spinodal.cli", "bench", "model"],
        capture_output=True,
        text=True,
        check=True,
    ).stdout
    assert "Strong scaling" in out and "| 1e+05 |" in out
    from spinodal.benchmarks import mpi_model

    # Two slabs of a periodic box: g = 4 delta / L; the speed-up between 1 and 2.
    g, s = mpi_model.speed_up(1e5, 250, 2)
    assert g == pytest.approx(4 * 1.02 * mpi_model.mean_h(1e5, 250))
    assert 1.0 < s < 2.0
    assert mpi_model.speed_up(1e5, 250, 1) == (0.0, 1.0)
    # The counted volumes' model: a shell of known thickness is fitted back, and the
    # counted neighbours are used where counted.
    assert "Counted halo volumes" in out and "Largest speed-up" in out
    n, delta = 100000, 0.08
    volumes = {r: (mpi_model.shell_ghosts(delta, r) * n / r, 0.0, r - 1.0) for r in (2, 4, 8)}
    assert mpi_model.fit_delta(n, volumes) == pytest.approx(delta, rel=1e-6)
    assert mpi_model.neighbour_ranks(8, 0.1, volumes) == 7.0
    assert mpi_model.neighbour_ranks(2**9, 0.1, volumes) == 3 * 3 * 3 - 1  # cubes of L/8


@pytest.mark.parametrize(
    ("flags", "cpu", "expected"),
    [
        ("-O3 -march=native -mprefer-vector-width=512", ("avx512", 512), ("avx512", 512)),
        ("-O3 -march=native", ("avx512", 512), ("avx512", 256)),  # GCC's default on AVX-512
        ("-O3 -march=native -mprefer-vector-width=512", ("avx2", 256), ("avx2", 256)),
        ("-O3", ("avx2", 256), ("sse2", 128)),
        ("-O3 -mavx2", ("avx512", 512), ("avx2", 256)),
    ],
)
def test_vector_width_from_flags_and_cpu(flags: str, cpu: tuple, expected: tuple) -> None:
    assert build_isa(flags, cpu) == expected


def test_cpu_isa_from_flags() -> None:
    assert cpu_isa("fpu sse2 avx avx2 fma") == ("avx2", 256)
    assert cpu_isa("fpu sse2 avx avx2 avx512f") == ("avx512", 512)
    assert cpu_isa("fpu sse2") == ("sse2", 128)


def test_records_round_trip(tmp_path: Path) -> None:
    host = {k: f"{k}-value" for k in HOST_FIELDS}
    first = make_record("step", host, {"N": 512}, {"us": 1.5})
    append_record(tmp_path, first)
    append_record(tmp_path, make_record("step", host, {"N": 4096}, {"us": 2.5}))
    rows = read_records(tmp_path, "step")
    assert rows[0] == first and rows[1]["params"] == {"N": 4096}
    table = markdown_table(rows, ["us"]).splitlines()
    assert table[0] == "| commit | date | cpu | vector | N | us |"  # only N varies
    assert table[3].endswith("| 4096 | 2.5 |")
    assert not list(tmp_path.glob(".*"))  # no temporary file left
    with pytest.raises(ValueError, match="host fields"):
        make_record("step", {"commit": "x"}, {}, {})
    (tmp_path / "bad.jsonl").write_text('{"case": "bad"}\nnot json\n')
    with pytest.raises(ValueError, match="bad.jsonl:2"):
        read_records(tmp_path, "bad")


def test_records_go_to_the_checkout(tmp_path: Path) -> None:
    """--record without --records: benchmarks/records of the checkout around the working
    directory, else of the checkout the engine was built from."""
    inner = tmp_path / "checkout" / "results" / "bench"
    inner.mkdir(parents=True)
    (tmp_path / "checkout" / "benchmarks" / "records").mkdir(parents=True)
    found = default_records_dir(inner, source_dir="")
    assert found == tmp_path / "checkout" / "benchmarks" / "records"
    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    assert default_records_dir(elsewhere, source_dir=str(REPO)) == RECORDS
    assert default_records_dir(elsewhere, source_dir="") == elsewhere / "benchmarks" / "records"


def test_committed_records_are_well_formed() -> None:
    """Every committed record has the host fields, its case and params/result, and a
    commit that names the engine measured."""
    files = sorted(RECORDS.glob("*.jsonl"))
    assert files
    for path in files:
        for row in read_records(RECORDS, path.stem):
            assert row["case"] == path.stem
            assert set(HOST_FIELDS) <= set(row), (path, row.get("commit"))
            assert row["params"] and row["result"]
            assert row["cpu"] and row["vector_bits"] in (128, 256, 512)
            assert len(row["commit"]) >= 7
