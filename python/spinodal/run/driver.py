"""The run driver: one simulation from a run configuration and an initial-condition file.

A run advances the engine from output time to output time (``output.interval``), computes
the in-situ diagnostics there (:func:`spinodal.analysis.diagnostics`), keeps full particle
snapshots only at ``output.snapshots``, and at the end writes one run file atomically
(:func:`spinodal.io.write_run_file`).

Checkpoints: every ``checkpoint.interval_wall_s`` of wall time, and on SIGTERM or SIGINT,
the whole state (every engine array in its internal order, the clock, the diagnostics so
far) is written to ``RUN.nc.checkpoint.npz``. Giving the same command again resumes from
it; the resumed run reproduces the uninterrupted one to the bit on the same machine and
thread count, because the engine's state is restored exactly and the step sequence does
not depend on where the run was stopped.

Under ``mpirun -n R`` (spinodal.mpi) the run spans the R ranks: every rank runs this
driver, the engine keeps them in step, fields are gathered to rank 0 in particle-id order,
and rank 0 alone holds the output's lock and writes the checkpoints and the run file, the
same file a serial run writes. Checkpoints hold the state in id order and resume on any
number of ranks (docs/mpi.md).
"""

from __future__ import annotations

import contextlib
import hashlib
import json
import math
import os
import signal
import sys
import time
from collections.abc import Mapping
from pathlib import Path
from typing import Any, TextIO

import numpy as np
import yaml

from spinodal import _engine, analysis, engine, ic_checks, identity, mpi, outputs
from spinodal.config import RunConfig, check_against_initial_conditions, load_config
from spinodal.io import (
    InitialConditions,
    atomic_output,
    provenance,
    read_initial_conditions,
    write_run_file,
)
from spinodal.noise import apply_noise

#: Seconds of wall time between progress lines on stderr.
PROGRESS_INTERVAL_S = 5.0
#: Longest stretch the engine runs without returning to Python (signals, checkpoints).
CHUNK_WALL_S = 1.0

_PHYSICS_KEYS = (
    "xi_l", "xi_v", "mu_l", "rho_l", "rho_v", "T_l", "T_v", "T_mean", "T_min", "T_max",
    "rho_min", "rho_max", "N_l", "N_v", "E_kin", "E_int", "E_tot", "E_bath", "momentum",
    "dt", "step",
)  # fmt: skip


class RunInterrupted(Exception):
    """The run stopped on a signal after writing a checkpoint."""

    def __init__(self, signum: int, checkpoint: Path) -> None:
        super().__init__(f"stopped by signal {signum}; checkpoint written to {checkpoint}")
        self.signum = signum
        self.checkpoint = checkpoint


def checkpoint_path(out: Path) -> Path:
    """Where the checkpoint of run file ``out`` lives."""
    return out.with_name(out.name + ".checkpoint.npz")


def output_times(config: RunConfig) -> np.ndarray:
    """Diagnostic times: 0, interval, 2 interval, ... up to t_max (t_max included)."""
    interval, t_max = config.output.interval, config.time.t_max
    n = int(math.floor(t_max / interval + 1e-9))
    times = interval * np.arange(n + 1)
    if t_max - times[-1] > 1e-9 * max(1.0, t_max):
        times = np.append(times, t_max)
    return times


def _fingerprint(ic: InitialConditions) -> str:
    h = hashlib.sha256()
    for a in (ic.pos, ic.vel, ic.mass, ic.u, ic.box):
        h.update(np.ascontiguousarray(a, dtype=np.float64).tobytes())
    return h.hexdigest()


def _changed_keys(old: Any, new: Any, prefix: str = "") -> list[str]:
    """Dotted keys whose values differ between two parsed configurations."""
    if isinstance(old, dict) and isinstance(new, dict):
        keys = sorted(set(old) | set(new), key=str)
        return [
            k for key in keys for k in _changed_keys(old.get(key), new.get(key), f"{prefix}{key}.")
        ]
    return [] if old == new else [prefix.rstrip(".")]


def _tau_label(config: RunConfig) -> float:
    kind = config.thermostat.kind
    if kind == "scaling":
        return 0.0
    if kind == "none":
        return math.inf
    return float(config.thermostat.tau)


class Run:
    """One run: ``Run(config, ic, out).execute()``; usable from notebooks.

    ``config`` is a :class:`RunConfig`, a YAML path or a mapping; ``ic`` an
    :class:`InitialConditions` or a path. Everything is checked before any work.
    """

    def __init__(
        self,
        config: RunConfig | str | os.PathLike[str] | Mapping[str, Any],
        ic: InitialConditions | str | os.PathLike[str],
        out: str | os.PathLike[str],
        threads: int | None = None,
        log: TextIO | None = None,
        restart: bool = False,
    ) -> None:
        cfg = config if isinstance(config, RunConfig) else load_config(config)
        if threads is not None:
            cfg = load_config({**cfg.model_dump(), "threads": threads})
        self.config = cfg
        self.out = Path(out)
        outputs.check_writable(self.out)
        self.log = log if log is not None else sys.stderr
        self.ic = ic if isinstance(ic, InitialConditions) else read_initial_conditions(ic)
        check_against_initial_conditions(cfg, self.ic.mean_density)
        self._check_initial_conditions(ic)
        self.checkpoint = checkpoint_path(self.out)
        self.times = output_times(cfg)
        snaps = np.asarray(cfg.output.snapshots, dtype=float)
        self.snapshot_times = snaps
        # Snapshot times that coincide with output times (to round-off) share their stop.
        extra = [t for t in snaps if not np.any(np.isclose(t, self.times, rtol=0, atol=1e-9))]
        self.stops = np.sort(np.concatenate([self.times, np.asarray(extra, dtype=float)]))
        b = cfg.eos.b
        self.rho_threshold = 1.0 / (3.0 * b) if b > 0 else analysis.RHO_C_DEFAULT
        rho_top = 1.0 / b if b > 0 else 2.0
        self.hist_edges = np.linspace(0.0, rho_top, cfg.output.histogram_bins + 1)
        self._stop_signal: int | None = None
        # Start afresh even when a checkpoint exists (it is overwritten by the new run's).
        self.restart = restart
        # Across MPI ranks: rank 0 writes every file and reports progress.
        self.distributed = mpi.distributed()
        self.root = mpi.world_rank() == 0

    def _check_initial_conditions(self, source: object) -> None:
        """The checks that need the configuration (spinodal.ic_checks), said on the log."""
        name = "initial conditions" if isinstance(source, InitialConditions) else str(source)
        if self.ic.wrapped:
            print(
                f"[run] {name}: {self.ic.wrapped} particle(s) outside the box, wrapped into it",
                file=self.log,
                flush=True,
            )
        start = ic_checks.check_for_run(self.ic, self.config, name)
        if start is not self.ic:
            print(
                f"[run] {name}: u gives T <= 0 at some particles; unused, since the quench "
                f"sets T = {self.config.quench.T0:g} at t = 0",
                file=self.log,
                flush=True,
            )
        self.ic = start

    # ----------------------------------------------------------------------------------
    def execute(self) -> Path:
        """Run (or resume) to t_max and write the run file; returns its path.

        Holds the lock of the output for the whole run (spinodal.outputs): a second
        process given the same output refuses to start.
        """
        if not self.root:
            return self._execute()
        with outputs.exclusive_output(self.out):
            outputs.remove_stale_partials(self.out)
            return self._execute()

    def _execute(self) -> Path:
        params = engine.make_params(self.config)
        # The initial noise (noise.py) is part of the initial state: a resumed run takes
        # its particles from the checkpoint, and only the record is made again.
        ic, self.noise_record = apply_noise(self.ic, self.config)
        sim = engine.make_simulation(ic, params, distributed=self.distributed)
        if self.distributed and self.root:
            print(f"[run] {sim.ranks} MPI ranks", file=self.log, flush=True)
        state = None if self.restart else self._load_checkpoint()
        if state is None:
            if self.config.quench is not None:
                sim.set_temperature(self.config.quench.T0)
            self.diags: dict[str, list[Any]] = {k: [] for k in _PHYSICS_KEYS}
            self.diags["wall_time"] = []
            self.histograms: list[np.ndarray] = []
            self.snapshots: dict[str, list[np.ndarray]] = {
                k: [] for k in ("pos", "vel", "rho", "u", "T", "h")
            }
            next_stop = 0
            wall_before = 0.0
        else:
            engine.load_state(sim, state["engine"])
            self.diags = state["diags"]
            self.histograms = state["histograms"]
            self.snapshots = state["snapshots"]
            next_stop = state["next_stop"]
            wall_before = state["wall"]
            if self.root:
                print(f"[run] resuming {self.out} at t = {sim.time:.6g}", file=self.log, flush=True)

        start = time.perf_counter()
        self._t_start = sim.time
        old_handlers = self._install_signal_handlers()
        try:
            last_ckpt = last_progress = time.perf_counter()
            t_max = self.config.time.t_max
            for k in range(next_stop, len(self.stops)):
                stop = float(self.stops[k])
                while sim.time < stop - 1e-12 * max(1.0, stop):
                    sim.advance_wall(stop, CHUNK_WALL_S)
                    now = time.perf_counter()
                    wall = wall_before + now - start
                    # Across ranks, what one rank decides every rank does (any_rank).
                    if sim.any_rank(self._stop_signal is not None):
                        self._write_checkpoint(sim, k, wall)
                        raise RunInterrupted(self._stop_signal or signal.SIGTERM, self.checkpoint)
                    if self.root and now - last_progress >= PROGRESS_INTERVAL_S:
                        self._progress(sim, t_max, wall, now - start)
                        last_progress = now
                    if sim.any_rank(now - last_ckpt >= self.config.checkpoint.interval_wall_s):
                        self._write_checkpoint(sim, k, wall)
                        last_ckpt = now
                self._record(sim, stop, wall_before + time.perf_counter() - start)
            wall = wall_before + time.perf_counter() - start
            if not self.root:
                return self.out
            try:
                self._write_run_file(sim, wall)
            except OSError:
                if self.distributed:  # the other ranks are gone: no state to gather
                    raise
                # E.g. a full disk: keep the finished state if it fits, so that the rerun
                # after space returns only writes the run file; else the last checkpoint
                # stays as it was (atomic_output).
                with contextlib.suppress(OSError):
                    self._write_checkpoint(sim, len(self.stops), wall)
                raise
        finally:
            self._restore_signal_handlers(old_handlers)
        self.checkpoint.unlink(missing_ok=True)
        print(
            f"[run] done: {self.out} (t = {sim.time:.6g}, {sim.step} steps, {wall:.1f} s)",
            file=self.log,
            flush=True,
        )
        return self.out

    # ----------------------------------------------------------------------------------
    def _fields(self, sim: _engine.Simulation, names: tuple[str, ...]) -> dict[str, Any]:
        """Particle fields for the diagnostics: the views, or across ranks gathered to rank
        0 (None elsewhere; every rank must call this)."""
        if not sim.distributed:
            return {name: getattr(sim, name) for name in names}
        return {name: sim.gather(name) for name in names}

    def _record(self, sim: _engine.Simulation, t: float, wall: float) -> None:
        if np.any(np.isclose(t, self.times, rtol=0, atol=1e-9 * max(1.0, t))):
            f = self._fields(sim, ("pos", "vel", "rho", "u", "T", "mass"))
            if self.root:
                self._record_diagnostics(sim, f, wall)
        if np.any(np.isclose(t, self.snapshot_times, rtol=0, atol=1e-9 * max(1.0, t))):
            for key in self.snapshots:
                values = engine.by_id(sim, key)
                if self.root:
                    self.snapshots[key].append(np.array(values))

    def _record_diagnostics(self, sim: _engine.Simulation, f: dict[str, Any], wall: float) -> None:
        d = analysis.diagnostics(
            f["pos"], f["vel"], f["rho"], f["u"], f["T"], f["mass"], sim.box,
            rho_threshold=self.rho_threshold, hist_edges=self.hist_edges,
        )  # fmt: skip
        T = np.asarray(f["T"])
        d["T_min"], d["T_max"] = float(T.min()), float(T.max())
        d["E_bath"] = sim.bath_energy
        d["dt"] = sim.dt
        d["step"] = sim.step
        for key in _PHYSICS_KEYS:
            self.diags[key].append(d[key])
        self.diags["wall_time"].append(wall)
        self.histograms.append(np.asarray(d["density_histogram"]))

    def _progress(
        self, sim: _engine.Simulation, t_max: float, wall: float, wall_now: float
    ) -> None:
        rate = (sim.time - self._t_start) / wall_now if wall_now > 0 else 0.0
        eta = (t_max - sim.time) / rate if rate > 0 else math.inf
        print(
            f"[run] t = {sim.time:.4f} / {t_max:g}  step {sim.step}  dt {sim.dt:.3e}  "
            f"wall {wall:.0f} s  ETA {eta:.0f} s",
            file=self.log,
            flush=True,
        )

    # ----------------------------------------------------------------------------------
    def _install_signal_handlers(self) -> dict[int, Any]:
        old: dict[int, Any] = {}

        def handler(signum: int, frame: Any) -> None:
            self._stop_signal = signum

        try:
            for sig in (signal.SIGTERM, signal.SIGINT):
                old[sig] = signal.signal(sig, handler)
        except ValueError:  # not the main thread: no handlers, no clean stop
            pass
        return old

    @staticmethod
    def _restore_signal_handlers(old: dict[int, Any]) -> None:
        for sig, h in old.items():
            signal.signal(sig, h)

    # ----------------------------------------------------------------------------------
    def _write_checkpoint(self, sim: _engine.Simulation, next_stop: int, wall: float) -> None:
        arrays: dict[str, Any] = {}
        state = engine.save_state(sim)  # collective across ranks
        if not self.root:
            return
        for key, value in state.items():
            arrays[f"engine/{key}"] = value
        for key, values in self.diags.items():
            arrays[f"diag/{key}"] = np.asarray(values)
        arrays["histograms"] = np.asarray(self.histograms)
        for key, values in self.snapshots.items():
            arrays[f"snap/{key}"] = np.asarray(values)
        arrays["next_stop"] = next_stop
        arrays["wall"] = wall
        arrays["config_yaml"] = self.config.to_yaml()
        arrays["ic_fingerprint"] = _fingerprint(self.ic)
        arrays["engine_identity"] = json.dumps(identity.engine_identity(), sort_keys=True)
        with atomic_output(self.checkpoint) as tmp:
            with open(tmp, "wb") as f:
                np.savez(f, **arrays)

    def _load_checkpoint(self) -> dict[str, Any] | None:
        if not self.checkpoint.exists():
            return None
        with np.load(self.checkpoint, allow_pickle=False) as z:
            if differs := self._checkpoint_differences(z):
                raise ValueError(
                    f"{self.checkpoint}: not resuming a checkpoint of a different "
                    f"{'; '.join(differs)}; give --restart to start afresh"
                )
            eng = {k[7:]: z[k] for k in z.files if k.startswith("engine/")}
            diags = {k[5:]: list(z[k]) for k in z.files if k.startswith("diag/")}
            hist = list(z["histograms"])
            snaps = {k[5:]: list(z[k]) for k in z.files if k.startswith("snap/")}
            return {
                "engine": eng,
                "diags": diags,
                "histograms": hist,
                "snapshots": snaps,
                "next_stop": int(z["next_stop"]),
                "wall": float(z["wall"]),
            }

    def _checkpoint_differences(self, z: Any) -> list[str]:
        """What differs between a checkpoint and this run: config, IC or engine."""
        out = []
        if (old := str(z["config_yaml"])) != self.config.to_yaml():
            keys = _changed_keys(yaml.safe_load(old), yaml.safe_load(self.config.to_yaml()))
            out.append(f"configuration ({', '.join(keys) or 'text'})")
        if str(z["ic_fingerprint"]) != _fingerprint(self.ic):
            out.append("initial condition (fingerprint)")
        # A checkpoint without an identity comes from an engine before identities.
        recorded = json.loads(str(z["engine_identity"])) if "engine_identity" in z else {}
        if engine_changes := identity.differences(recorded, identity.engine_identity()):
            out.append(f"engine ({'; '.join(engine_changes)})")
        return out

    def _write_run_file(self, sim: _engine.Simulation, wall: float) -> None:
        cfg = self.config
        diagnostics = {k: np.asarray(v) for k, v in self.diags.items()}
        n_snap = len(self.snapshots["pos"])
        snapshots: dict[str, np.ndarray] = {}
        if n_snap:
            snapshots = {k: np.asarray(v) for k, v in self.snapshots.items()}
            snapshots["ids"] = np.arange(sim.n_global, dtype=np.int64)
            snapshots["mass"] = np.asarray(self.ic.mass, dtype=np.float64)
        attrs = provenance(
            cfg.to_yaml(),
            identity.engine_identity(),
            wall,
            threads=self.config.threads or int(_engine.build_info()["max_threads"]),
            ranks=sim.ranks,
        )
        T0 = cfg.quench.T0 if cfg.quench is not None else cfg.thermostat.T0
        if self.noise_record is not None:
            attrs["noise_jitter"] = self.noise_record.jitter
            attrs["initial_sigma_rho"] = self.noise_record.sigma_rho
            attrs["ic_sigma_rho"] = self.noise_record.sigma_rho_before
        attrs.update(
            {
                "title": "Spinodal SPH run (Puetz & Nielaba 2016)",
                "thermostat_kind": cfg.thermostat.kind,
                "T0": float(T0),
                "tau": _tau_label(cfg),
                "seed": int(self.ic.attrs.get("seed", -1)),
                "n_particles": int(sim.n_global),
                "n_ngb": int(cfg.sph.n_ngb),
                "dt_max": float(cfg.time.dt_max),
                "t_max": float(cfg.time.t_max),
                "kappa0": float(cfg.conduction.kappa0),
                "steps": int(sim.step),
                "ic_sigma_rho": float(self.ic.attrs.get("sigma_rho", math.nan)),
                "box_size": np.asarray(self.ic.box, dtype=np.float64),
                "total_mass": float(np.sum(self.ic.mass)),
            }
        )
        write_run_file(
            self.out,
            times=self.times,
            diagnostics=diagnostics,
            histogram_edges=self.hist_edges,
            histograms=np.asarray(self.histograms),
            snapshot_times=self.snapshot_times[:n_snap],
            snapshots=snapshots,
            attrs=attrs,
        )


def run(
    config: RunConfig | str | os.PathLike[str] | Mapping[str, Any],
    ic: InitialConditions | str | os.PathLike[str],
    out: str | os.PathLike[str],
    threads: int | None = None,
    restart: bool = False,
) -> Path:
    """Run one scene to t_max and write its run file (resuming a checkpoint if any, unless
    ``restart``)."""
    return Run(config, ic, out, threads=threads, restart=restart).execute()
