"""``spinodal bench peers --swift BINARY [--gadget BINARY]``: the engine beside SWIFT and
Gadget-2 on the same particles, alternated round by round in one script.

The particles are the step case's cached glass (:func:`bench_initial_conditions`, N and
N_ngb as given): positions, velocities, masses, internal energies and box are written as
each peer's initial conditions (:mod:`spinodal.benchmarks.peer_files`), with its
smoothing-length parameter set so that its neighbour number is N_ngb for its kernel.
Every run is one process on one thread; a round runs the engine's step case once per
``--physics`` choice and each peer once, the order reversed every other round so that a
drift of the host's load favours none. The first ``WARMUP`` steps of every code are left
out (the engine's step case does the same; SWIFT's step 0, its set-up, is never counted),
then ``--steps`` steps are timed: the engine by its step case, SWIFT by the wall-clock time
it prints for every step, Gadget-2 by the growth of the total of its ``cpu.txt``. The
peers run at a fixed step (``--dt``, rounded down to their power-of-two time line) that
moves every particle every step; a step that updated fewer fails the run.

The physics differ: SWIFT's minimal SPH and Gadget-2 integrate an ideal gas (gamma = 5/3,
artificial viscosity only), the engine the van der Waals fluid with heat conduction,
physical viscosity and the quench's thermostat (``--physics all``, the default) or only
its hydrodynamics (``hydro-only``). Their costs per particle-step compare the codes' pair
loops and bookkeeping at one neighbour number, not one model.
"""

from __future__ import annotations

import argparse
import os
import re
import shutil
import subprocess
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

from spinodal.benchmarks import peer_files
from spinodal.benchmarks.cases import Case, Result
from spinodal.benchmarks.engines import find_engine, run_case
from spinodal.benchmarks.states import bench_initial_conditions
from spinodal.benchmarks.step import PHYSICS_CHOICES
from spinodal.ic.conditions import InitialConditions

#: Steps every code takes before the timed ones (the step case's warm-up).
WARMUP = 2
PEERS_DIR = Path("results/bench/peers")
PHYSICS_NOTE = (
    "physics differ: SWIFT minimal SPH and Gadget-2 integrate an ideal gas (gamma 5/3, "
    "artificial viscosity); the engine the van der Waals fluid with conduction, viscosity "
    "and thermostat (physics all) or its hydrodynamics only (hydro-only)"
)


def check_options(
    n: int, n_ngb: int, steps: int, rounds: int, dt: float, physics: list[str], peers: list[Path]
) -> None:
    """A clear error for a bad option, before any particle is made."""
    if n < 2 or n_ngb < 1 or steps < 1 or rounds < 1:
        raise ValueError("n >= 2, ngb >= 1, steps >= 1 and rounds >= 1 are required")
    if not 0 < dt <= 1:
        raise ValueError(f"dt: must be in (0, 1] (got {dt})")
    for choice in physics:
        if choice not in PHYSICS_CHOICES:
            raise ValueError(f"physics: must be among {sorted(PHYSICS_CHOICES)} (got {choice!r})")
    if not peers:
        raise ValueError("give a peer: --swift BINARY and/or --gadget BINARY")
    for binary in peers:
        if not binary.is_file() or not os.access(binary, os.X_OK):
            raise ValueError(f"peer binary: {binary} is not an executable file")


def _run(argv: list[str], cwd: Path, log: Path, timeout: float) -> str:
    """Run a peer; its output goes to ``log`` and is returned; a failure names the log."""
    with open(log, "w") as out:
        done = subprocess.run(
            argv, cwd=cwd, stdout=out, stderr=subprocess.STDOUT, timeout=timeout, check=False
        )
    text = log.read_text(errors="replace")
    if done.returncode != 0:
        tail = "\n".join(text.splitlines()[-15:])
        raise RuntimeError(f"{argv[0]} failed (exit {done.returncode}, {log}):\n{tail}")
    return text


def _banner(text: str, keys: tuple[str, ...]) -> dict[str, str]:
    """``key : value`` lines of a peer's start-up banner."""
    found = {}
    for key in keys:
        m = re.search(rf"^\s*{re.escape(key)}\s*:\s*(.+?)\s*$", text, re.MULTILINE)
        if m:
            found[key] = m.group(1)
    return found


class Swift:
    """SWIFT on the bench particles: HDF5 ICs, the parameter file, one run per round."""

    name = "swift"

    def __init__(self, binary: Path, work: Path, ic: InitialConditions, n_ngb: int, dt: float):
        self.binary, self.work, self.n = binary.resolve(), work, ic.n
        self.eta = peer_files.swift_eta(n_ngb)
        self.dt = peer_files.fixed_step(dt)
        work.mkdir(parents=True, exist_ok=True)
        peer_files.write_swift_ic(work / "ics.hdf5", ic, n_ngb)
        (work / "params.yml").write_text(peer_files.swift_parameters("ics.hdf5", self.eta, self.dt))
        self.about: dict[str, Any] = {
            "binary": str(self.binary),
            "resolution_eta": round(self.eta, 6),
            "target_neighbours": round(peer_files.swift_neighbours(self.eta), 3),
            "kernel_gamma": peer_files.SWIFT_GAMMA_WENDLAND_C4_3D,
            "dt": self.dt,
        }

    def run(self, steps: int, round_index: int, timeout: float) -> float:
        """One run: µs per particle-step of the timed steps."""
        argv = [str(self.binary), "--hydro", "--threads=1", f"--steps={WARMUP + steps}"]
        log = self.work / f"round{round_index}.log"
        text = _run([*argv, "params.yml"], self.work, log, timeout)
        if "build" not in self.about:
            self.about["build"] = _banner(
                text, ("Version", "Compiler", "CFLAGS", "Config. options")
            )
        timed = peer_files.timed_steps(peer_files.parse_swift_steps(text), WARMUP, steps, self.n)
        bad = [s.step for s in timed if not np.isclose(s.dt, self.dt)]
        if bad:
            raise RuntimeError(f"SWIFT: steps {bad} were not of the fixed dt {self.dt} ({log})")
        return sum(s.seconds for s in timed) / (steps * self.n) * 1e6


class Gadget2:
    """Gadget-2 on the bench particles: format-1 ICs, the parameter file, one run a round."""

    name = "gadget2"

    def __init__(self, binary: Path, work: Path, ic: InitialConditions, n_ngb: int, dt: float):
        self.binary, self.work, self.n, self.n_ngb = binary.resolve(), work, ic.n, n_ngb
        self.dt = peer_files.fixed_step(dt)
        work.mkdir(parents=True, exist_ok=True)
        peer_files.write_gadget_ic(work / "ics.dat", ic)
        self.box = float(ic.box[0])
        self.about = {"binary": str(self.binary), "DesNumNgb": n_ngb, "dt": self.dt}

    def run(self, steps: int, round_index: int, timeout: float) -> float:
        out = self.work / f"round{round_index}"
        if out.exists():
            shutil.rmtree(out)
        out.mkdir()
        text = peer_files.gadget_parameters(
            "../ics.dat", ".", self.box, self.n_ngb, self.dt, WARMUP + steps + 1
        )
        (out / "params.txt").write_text(text)
        _run([str(self.binary), "params.txt"], out, out / "gadget.log", timeout)
        forces = peer_files.parse_gadget_timings((out / "timings.txt").read_text())
        peer_files.check_gadget_steps(forces, WARMUP, steps, self.n, self.dt)
        cumulative = peer_files.parse_gadget_cpu((out / "cpu.txt").read_text())
        timed = peer_files.gadget_step_seconds(cumulative, WARMUP, steps)
        return sum(timed) / (steps * self.n) * 1e6


def _engine_run(n: int, n_ngb: int, steps: int, physics: str, seed: int) -> dict[str, Any]:
    argv = ["step", "--n", str(n), "--ngb", str(n_ngb), "--threads", "1"]
    argv += ["--steps", str(steps), "--physics", physics, "--seed", str(seed)]
    return run_case(find_engine("installed"), argv)


def measure(args: argparse.Namespace) -> Result:
    """Alternate the engine's step case and the peers for ``args.rounds`` rounds."""
    physics = [p for p in args.physics.split(",") if p]
    binaries = [b for b in (args.swift, args.gadget) if b is not None]
    check_options(args.n, args.ngb, args.steps, args.rounds, args.dt, physics, binaries)
    ic = bench_initial_conditions(args.n, args.ngb, args.seed, 1, False, 1, "glass")
    if np.any(ic.u <= 0):
        raise ValueError("the peers' ideal gas needs u > 0: the glass has u <= 0")
    work = (args.workdir or PEERS_DIR) / f"N{ic.n}_ngb{args.ngb}_seed{args.seed}"
    peers: list[Swift | Gadget2] = []
    if args.swift is not None:
        peers.append(Swift(args.swift, work / "swift", ic, args.ngb, args.dt))
    if args.gadget is not None:
        peers.append(Gadget2(args.gadget, work / "gadget2", ic, args.ngb, args.dt))
    runs: list[tuple[str, Callable[[int], float]]] = []
    engine_results: dict[str, list[dict[str, Any]]] = {p: [] for p in physics}
    for choice in physics:

        def engine(r: int, choice: str = choice) -> float:
            result = _engine_run(ic.n, args.ngb, args.steps, choice, args.seed)
            engine_results[choice].append(result)
            return float(result["us_per_particle_step_per_core"])

        runs.append((f"engine {choice}", engine))
    for peer in peers:
        runs.append((peer.name, lambda r, peer=peer: peer.run(args.steps, r, args.timeout)))
    cost: dict[str, list[float]] = {label: [] for label, _ in runs}
    started = time.time()
    for r in range(args.rounds):
        for label, run in runs if r % 2 == 0 else runs[::-1]:
            cost[label].append(round(run(r), 3))
    ratios = {
        f"{peer.name} / engine {choice}": [
            round(p / e, 3) for p, e in zip(cost[peer.name], cost[f"engine {choice}"], strict=True)
        ]
        for peer in peers
        for choice in physics
    }
    first = engine_results[physics[0]][0]
    return {
        "N": ic.n,
        "N_ngb": args.ngb,
        "threads": 1,
        "steps": args.steps,
        "warmup_steps": WARMUP,
        "rounds": args.rounds,
        "state": "glass",
        "seed": args.seed,
        "physics": physics,
        "peers": {peer.name: peer.about for peer in peers},
        "us_per_particle_step": cost,
        "ratio_peer_over_engine": ratios,
        "engine_mean_dt": {c: engine_results[c][0]["mean_dt"] for c in physics},
        "wall_s": round(time.time() - started, 1),
        "load_average": [round(x, 2) for x in os.getloadavg()],
        "note": PHYSICS_NOTE,
        "compiler": first.get("compiler"),
        "flags": first.get("flags"),
    }


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--swift", type=Path, default=None, help="SWIFT binary (build_swift.sh)")
    parser.add_argument(
        "--gadget", type=Path, default=None, help="Gadget-2 binary (build_gadget2.sh)"
    )
    parser.add_argument("--n", type=int, default=32768, help="particles (default 32768)")
    parser.add_argument("--ngb", type=int, default=250, help="neighbour number (default 250)")
    parser.add_argument("--steps", type=int, default=10, help="timed steps (default 10)")
    parser.add_argument("--rounds", type=int, default=3, help="rounds (default 3)")
    parser.add_argument("--seed", type=int, default=1, help="glass seed (default 1)")
    parser.add_argument(
        "--physics",
        default="all,hydro-only",
        help="the engine's step-case physics choices, comma-separated (default all,hydro-only)",
    )
    parser.add_argument(
        "--dt",
        type=float,
        default=1e-3,
        help="the peers' fixed step (default 1e-3, rounded down to 1 / 2^k)",
    )
    parser.add_argument(
        "--workdir",
        type=Path,
        default=None,
        help="where the peers' files and logs go (default results/bench/peers)",
    )
    parser.add_argument(
        "--timeout", type=float, default=3600.0, help="seconds one peer run may take"
    )


CASE = Case(
    name="peers",
    help="the engine beside SWIFT (and Gadget-2) on the bench glass, alternated per round",
    add_arguments=add_arguments,
    run=measure,
    params=("N", "N_ngb", "threads", "steps", "warmup_steps", "rounds", "state", "seed", "physics"),
    columns=("us_per_particle_step", "ratio_peer_over_engine"),
)
