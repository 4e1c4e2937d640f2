"""``spinodal bench flops``: the engine's flops per particle-step, counted, against the machine.

A few steps of the step case's run (the cached glass or demixed state, one thread) run
under ``valgrind --tool=callgrind --dump-instr=yes``; the measured steps are one dump
(callgrind dumps when the engine's ``build_compiler``, which ``_engine.build_info()``
calls, is entered: once before and once after them). The executed count of every
instruction, with its mnemonic from ``objdump``, gives the flops of every function
(:mod:`spinodal.benchmarks.callgrind`), summed into the passes of the step case's split.

The pairs are counted too: the candidate pairs of each pair pass from the executions of
the selection loop's ``popcnt`` (pair_select.hpp: one per 4 candidates on AVX2; the
scalar tail of each row, at most 3, is not counted), the interacting pairs (r < max(h_i,
h_j)) from the particles after the measured steps (scipy's tree).

With ``--time-repeats R`` the step case runs R times (one thread, the same particles,
each in its own process), and every pass's counted flops over its measured time give
GFLOP/s and a fraction of the core's peak: clock × FP64 flops per cycle (from the CPU's
vector set: 2 FMA pipes × lanes × 2; ``--flops-per-cycle`` to say otherwise). The clock
is /proc/cpuinfo's (``--clock-ghz`` to say otherwise; a boost clock above it makes the
fractions smaller). A STREAM-like copy (numpy) at three sizes gives the bandwidths that
bound a pass whose bytes are those of :data:`BYTES`, a model of the particle data the pass
touches (not a measurement).
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

import numpy as np

from spinodal.benchmarks import callgrind
from spinodal.benchmarks.cases import Case, Result, value_range
from spinodal.benchmarks.engines import INSTALLED, Engine, find_engine, run_case
from spinodal.benchmarks.host import cpu_isa, cpu_model
from spinodal.benchmarks.states import STATES, bench_initial_conditions

# Run under callgrind: the step case's particles and parameters, warm-up steps, then the
# measured steps between two calls of build_info() (each makes callgrind dump).
_CHILD = """
import importlib.util, json, sys
so, spec = sys.argv[1], json.loads(sys.argv[2])
if so != "installed":
    s = importlib.util.spec_from_file_location("spinodal._engine", so)
    module = importlib.util.module_from_spec(s)
    sys.modules["spinodal._engine"] = module
    s.loader.exec_module(module)
    import spinodal
    spinodal._engine = module
import numpy as np
from spinodal import _engine
from spinodal.benchmarks.states import BENCH_T0, bench_initial_conditions
from spinodal.benchmarks.step import step_params
from spinodal.engine.state import by_id
ic = bench_initial_conditions(spec["n"], spec["ngb"], spec["seed"], 1, False, 1, spec["state"])
params = step_params(spec["ngb"], 1, spec["physics"], spec["dt_max"], spec["conduction"])
sim = _engine.Simulation(ic.pos, ic.vel, ic.mass, ic.u, ic.box, params)
if spec["state"] == "glass":
    sim.set_temperature(BENCH_T0)
sim.advance(2)
newton = sim.newton_iterations
_engine.build_info()
sim.advance(spec["steps"])
_engine.build_info()
np.savez(spec["particles"], pos=by_id(sim, "pos"), h=by_id(sim, "h"), box=np.asarray(ic.box))
print(json.dumps({"N": int(ic.n), "newton": sim.newton_iterations - newton}))
"""

#: Bytes of particle data per unit of work, a model from the pair loops' sources (8-byte
#: doubles, 4-byte selection indices; every field a loop reads or writes counted once,
#: whole cache lines not):
#: - ``candidate``: the selection reads x, y, z, h² of every candidate (both passes);
#: - ``pair``: per selected pair, the row loop's reads (index, and density: x, y, z, m,
#:   1/h, v; forces: those, h², rho, 1/rho, fP/rho², c, T, c_visc, Balsara factor), its
#:   six row outputs, and the scatter after the row (index, row outputs, the j sums read
#:   and written): density 68 + 48 + 148, forces 132 + 48 + 148;
#: - ``buffered``: per buffered particle, the fill (position and h read, index, x, y, z,
#:   h² written), the kernel's copies of j's fields, the zeroed sums and their flush into
#:   the thread's arrays: density 360, forces 476.
BYTES = {
    "density": {"candidate": 32, "pair": 264, "buffered": 360},
    "forces": {"candidate": 32, "pair": 328, "buffered": 476},
}

#: FP64 flops per cycle per core: FMA pipes × lanes × 2 (Zen 3 and most AVX2 cores: 2 × 4;
#: AVX-512 cores with two 512-bit FMA units: 2 × 8; SSE2: 2 × 2).
FLOPS_PER_CYCLE = {"avx512": 32, "avx2": 16, "avx": 8, "sse2": 4}

#: The passes whose counted functions are what their timer measures. Not the neighbour
#: search (the cell lists the pair passes build are counted with it, timed with them) nor
#: "other" (one of the step's two equation-of-state updates is timed with the density).
TIMED_PASSES = ("density", "forces", "conduction")

#: Selection lanes per executed popcnt (pair_select.hpp's AVX2 loop).
SELECT_LANES = 4


def clock_ghz() -> float:
    """The clock /proc/cpuinfo reports for the first core (else lscpu's max), in GHz."""
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("cpu MHz"):
                return round(float(line.split(":")[1]) / 1000.0, 3)
    except (OSError, ValueError):
        pass
    lscpu = shutil.which("lscpu")
    if lscpu:
        for line in subprocess.run([lscpu], capture_output=True, text=True).stdout.splitlines():
            if line.startswith("CPU max MHz"):
                return round(float(line.split(":")[1]) / 1000.0, 3)
    raise RuntimeError("clock: not in /proc/cpuinfo nor lscpu; give --clock-ghz")


def copy_bandwidth(size_bytes: int, seconds: float = 0.3) -> float:
    """GB/s of ``numpy.copyto`` between two arrays of ``size_bytes`` (read + written bytes
    counted, write-allocate not), the best of repeats over about ``seconds``."""
    a = np.ones(size_bytes // 8)
    b = np.empty_like(a)
    np.copyto(b, a)
    best = float("inf")
    start = time.perf_counter()
    while time.perf_counter() - start < seconds or best == float("inf"):
        reps = max(1, int(2e8 // size_bytes))
        t0 = time.perf_counter()
        for _ in range(reps):
            np.copyto(b, a)
        best = min(best, (time.perf_counter() - t0) / reps)
    return round(2 * size_bytes / best / 1e9, 2)


def bandwidths() -> dict[str, float]:
    """Copy bandwidths of arrays that fit L2 (128 KiB each), L3 (4 MiB) and none (256 MiB)."""
    return {
        "l2_128KiB": copy_bandwidth(128 << 10),
        "l3_4MiB": copy_bandwidth(4 << 20),
        "dram_256MiB": copy_bandwidth(256 << 20, seconds=1.0),
    }


def engine_module(engine: Engine) -> Path:
    if engine.module != INSTALLED:
        return Path(engine.module)
    from spinodal import _engine

    return Path(str(_engine.__file__))


def run_callgrind(engine: Engine, spec: dict[str, Any], out: Path) -> dict[str, Any]:
    """The measured steps of ``spec`` under callgrind, dumps under ``out``; what the run
    printed."""
    valgrind = shutil.which("valgrind")
    if valgrind is None:
        raise RuntimeError("valgrind is not installed: the flops are counted with callgrind")
    cmd = [
        valgrind,
        "--tool=callgrind",
        "--dump-instr=yes",
        "--dump-before=*build_compiler*",
        f"--callgrind-out-file={out / 'callgrind.out'}",
        sys.executable,
        "-c",
        _CHILD,
        engine.module,
        json.dumps(spec),
    ]
    env = dict(os.environ, OMP_NUM_THREADS="1", OPENBLAS_NUM_THREADS="1")
    done = subprocess.run(cmd, capture_output=True, text=True, env=env, check=False)
    if done.returncode != 0:
        raise RuntimeError(f"callgrind run failed:\n{done.stderr[-3000:]}")
    return json.loads(done.stdout.strip().splitlines()[-1])


def measured_dump(out: Path) -> Path:
    """The dump of the measured steps: the one made at the second marker (callgrind
    numbers the dumps it makes on the way, the one at the exit has no number)."""
    parts = list(callgrind.dump_parts(out / "callgrind.out"))
    if len(parts) < 2:
        raise RuntimeError(f"callgrind: {len(parts)} numbered dumps, expected 2 (no markers?)")
    return parts[-1]


def count(engine: Engine, spec: dict[str, Any]) -> dict[str, Any]:
    """Flops per pass and pairs of the measured steps of ``spec`` (see the module's text)."""
    so = engine_module(engine)
    if not callgrind.has_symbol_table(so):
        raise RuntimeError(
            f"{so} has no symbol table (stripped): callgrind cannot name its functions; "
            "rebuild it with `pip install --no-build-isolation --no-deps --editable .`"
            " (pyproject.toml keeps the symbols; a fresh ./scripts/bootstrap.sh builds it so)"
        )
    with tempfile.TemporaryDirectory(prefix="spinodal-flops-") as tmp:
        out = Path(tmp)
        spec = {**spec, "particles": str(out / "particles.npz")}
        printed = run_callgrind(engine, spec, out)
        prof = callgrind.read_profile(measured_dump(out))
        particles = np.load(spec["particles"])
        pos, h, box = particles["pos"], particles["h"], particles["box"]
    per = printed["N"] * spec["steps"]
    objects = prof.objects()
    total = sum(objects.values())
    engine_obj = next((o for o in objects if Path(o).resolve() == so.resolve()), None)
    if engine_obj is None:
        raise RuntimeError(f"callgrind: the engine {so} ran no instruction in the measured steps")
    text = callgrind.objdump_text(so)
    tables = {engine_obj: callgrind.disassemble(so, text)}
    functions = callgrind.count_flops(prof, tables)
    passes = callgrind.by_pass(functions)
    popcnt = callgrind.find_mnemonics(so, ("popcnt",), text)
    candidates = {
        name: SELECT_LANES * callgrind.executed(prof, engine_obj, popcnt, pattern) / per
        for name, pattern in (("density", "DensityPass"), ("forces", "ForcePass"))
    }
    from spinodal.benchmarks.pairs import interacting_pairs_per_particle

    interacting = interacting_pairs_per_particle((pos / box[0]) % 1.0, h / box[0])
    top = sorted(functions.items(), key=lambda kv: -kv[1]["flops"])[:12]
    return {
        "per": per,
        "passes": passes,
        "candidates_per_particle_step": candidates,
        "interacting_pairs_per_particle": round(interacting, 2),
        "density_evaluations_per_particle_step": round(printed["newton"] / per, 3),
        "engine_share_of_instructions": round(objects[engine_obj] / total, 4),
        "objects": {Path(o).name: n for o, n in sorted(objects.items(), key=lambda kv: -kv[1])[:6]},
        "top_functions": {k: v["flops"] for k, v in top},
    }


def step_times(engine: Engine, spec: dict[str, Any], repeats: int, steps: int) -> list[dict]:
    """µs per particle-step of every pass, ``repeats`` runs of the step case (one thread,
    each in its own process)."""
    argv = [
        *("step", "--n", str(spec["n"]), "--ngb", str(spec["ngb"]), "--threads", "1"),
        *("--steps", str(steps), "--state", spec["state"], "--seed", str(spec["seed"])),
        *("--physics", spec["physics"], "--conduction", spec["conduction"]),
        *("--dt-max", repr(spec["dt_max"])),
    ]
    return [run_case(engine, argv)["split_us_per_particle_step_wall"] for _ in range(repeats)]


def pass_bytes(name: str, candidates: float, pairs: float, cell_particles: float) -> float:
    """Model bytes per particle-step of a pair pass (:data:`BYTES`): ``candidates`` and
    selected ``pairs`` per particle-step (each pair once), and the buffered particles per
    particle: a row l of a cell of C has B - l - 1 candidates, so B = candidates + (C + 1) / 2
    and each particle's share of the buffer is B / C."""
    model = BYTES[name]
    buffered = (candidates + 0.5 * (cell_particles + 1.0)) / cell_particles
    return model["candidate"] * candidates + model["pair"] * pairs + model["buffered"] * buffered


def roofline(
    counted: dict[str, Any],
    times: list[dict],
    clock: float,
    per_cycle: float,
    bandwidth: dict[str, float],
    cell_particles: float,
) -> dict[str, dict[str, Any]]:
    """Per pass: counted flops and instructions per particle-step, the measured µs, GFLOP/s
    and % of the core's peak (ranges over the timed runs; ``clock`` in GHz), instructions
    per cycle, and for the pair passes the
    model bytes, their arithmetic intensity and the bound each bandwidth sets."""
    per = counted["per"]
    peak_core = clock * per_cycle
    pairs = counted["interacting_pairs_per_particle"] / 2.0  # each pair once
    out: dict[str, dict[str, Any]] = {}
    for name, row in counted["passes"].items():
        flops = row["flops"] / per
        entry: dict[str, Any] = {
            "flops_per_particle_step": round(flops, 1),
            "instructions_per_particle_step": round(row["instructions"] / per, 1),
            "flops_per_instruction": round(row["flops"] / row["instructions"], 3)
            if row["instructions"]
            else 0.0,
            "lanes_per_particle_step": {
                k: round(row[k] / per, 1) for k in callgrind.FLOP_WEIGHTS if row[k]
            },
        }
        us = [t.get(name, 0.0) for t in times]
        if name in TIMED_PASSES and times and min(us) > 0:
            gflops = [flops / (u * 1e3) for u in us]
            entry["us_per_particle_step"] = value_range(us)
            entry["gflops"] = [round(g, 2) for g in value_range(gflops)]
            entry["percent_of_peak"] = [round(100 * g / peak_core, 1) for g in value_range(gflops)]
            # Counted instructions over the measured cycles (at the clock assumed).
            ipc = [row["instructions"] / per / (u * clock) / 1e3 for u in us]
            entry["instructions_per_cycle"] = [round(x, 2) for x in value_range(ipc)]
        if name in BYTES:
            cand = counted["candidates_per_particle_step"][name]
            model = pass_bytes(name, cand, pairs, cell_particles)
            entry["model_bytes_per_particle_step"] = round(model)
            entry["flops_per_byte"] = round(flops / model, 3)
            entry["bound_gflops"] = {
                "peak": round(peak_core, 1),
                **{k: round(flops / model * bw, 1) for k, bw in bandwidth.items()},
            }
            if pairs > 0:
                entry["flops_per_interacting_pair"] = round(flops / pairs, 1)
        out[name] = entry
    return out


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--n", type=int, default=32768, help="particles (default 32768)")
    parser.add_argument("--ngb", type=int, default=250, help="neighbour number (default 250)")
    parser.add_argument(
        "--steps", type=int, default=3, help="steps counted under callgrind (default 3)"
    )
    parser.add_argument("--state", default="glass", choices=list(STATES), help="bench state")
    parser.add_argument("--seed", type=int, default=1, help="glass seed (default 1)")
    parser.add_argument("--physics", default="all", help="which modules are on (step case's)")
    parser.add_argument(
        "--conduction", default="automatic", help="conduction integrator (step case's)"
    )
    parser.add_argument("--dt-max", type=float, default=5e-3, help="largest step (5e-3)")
    parser.add_argument(
        "--engine", default=INSTALLED, help="the engine counted and timed (default installed)"
    )
    parser.add_argument(
        "--time-repeats",
        type=int,
        default=3,
        help="runs of the step case that time the passes (one thread; 0: count only)",
    )
    parser.add_argument(
        "--time-steps", type=int, default=8, help="measured steps per timed run (default 8)"
    )
    parser.add_argument(
        "--clock-ghz", type=float, default=None, help="the core clock (default /proc/cpuinfo's)"
    )
    parser.add_argument(
        "--flops-per-cycle",
        type=float,
        default=None,
        help="FP64 flops per cycle per core (default from the CPU's vector set: AVX2 16)",
    )
    parser.add_argument(
        "--no-bandwidth", action="store_true", help="skip the copy-bandwidth measurement"
    )


def _check(args: argparse.Namespace, isa: str) -> None:
    if args.n < 2 or args.ngb < 1 or args.steps < 1 or args.time_repeats < 0:
        raise ValueError("n >= 2, ngb >= 1, steps >= 1 and time-repeats >= 0 are required")
    if args.time_steps < 1:
        raise ValueError("time-steps: must be >= 1")
    if isa == "avx512":
        raise ValueError(
            "the engine uses AVX-512, which valgrind does not run: build the engine to be "
            "counted for x86-64-v3 (CMAKE_ARGS='-DSPINODAL_NATIVE=OFF "
            "-DCMAKE_CXX_FLAGS=-march=x86-64-v3' pip install --no-build-isolation --no-deps "
            "--editable .) and say so with its figures"
        )


def run(args: argparse.Namespace) -> Result:
    from spinodal.benchmarks.host import host_fields

    engine = find_engine(args.engine)
    host = host_fields() if engine.module == INSTALLED else {}
    isa = str(host.get("isa", cpu_isa()[0]))
    _check(args, isa)
    spec = {
        "n": args.n,
        "ngb": args.ngb,
        "seed": args.seed,
        "state": args.state,
        "steps": args.steps,
        "physics": args.physics,
        "conduction": args.conduction,
        "dt_max": args.dt_max,
    }
    # The particles are made (and cached) here, not under callgrind.
    bench_initial_conditions(args.n, args.ngb, args.seed, 1, False, 1, args.state)
    counted = count(engine, spec)
    times = step_times(engine, spec, args.time_repeats, args.time_steps)
    clock = args.clock_ghz or clock_ghz()
    per_cycle = args.flops_per_cycle or FLOPS_PER_CYCLE.get(isa, 4)
    peak_core = clock * per_cycle
    bandwidth = {} if args.no_bandwidth else bandwidths()
    passes = roofline(counted, times, clock, per_cycle, bandwidth, 20.0)
    total = sum(p["flops_per_particle_step"] for p in passes.values())
    return {
        "N": counted["per"] // args.steps,
        "N_ngb": args.ngb,
        **{k: spec[k] for k in ("state", "steps", "physics", "conduction")},
        "counted_with": "valgrind --tool=callgrind --dump-instr=yes, objdump -d",
        "cpu_model": cpu_model(),
        "isa_counted": isa,
        "vector_bits_counted": int(host.get("vector_bits", cpu_isa()[1])),
        "clock_ghz": clock,
        "clock_source": "--clock-ghz" if args.clock_ghz else "/proc/cpuinfo cpu MHz",
        "flops_per_cycle_per_core": per_cycle,
        "peak_gflops_per_core": round(peak_core, 2),
        "copy_bandwidth_gb_s": bandwidth,
        "interacting_pairs_per_particle": counted["interacting_pairs_per_particle"],
        "candidates_per_particle_step": {
            k: round(v, 1) for k, v in counted["candidates_per_particle_step"].items()
        },
        "density_evaluations_per_particle_step": counted["density_evaluations_per_particle_step"],
        "flops_per_particle_step": round(total, 1),
        "passes": passes,
        "timed_runs": len(times),
        "engine_share_of_instructions": counted["engine_share_of_instructions"],
        "instructions_by_object": counted["objects"],
        "top_functions_flops": counted["top_functions"],
    }


CASE = Case(
    name="flops",
    help="flops per particle-step of each pass, counted with callgrind; fraction of peak",
    add_arguments=add_arguments,
    run=run,
    params=("N", "N_ngb", "state", "steps", "physics", "conduction", "timed_runs"),
    columns=(
        "flops_per_particle_step",
        "interacting_pairs_per_particle",
        "candidates_per_particle_step",
        "passes.density.flops_per_particle_step",
        "passes.density.percent_of_peak",
        "passes.forces.flops_per_particle_step",
        "passes.forces.percent_of_peak",
    ),
)
