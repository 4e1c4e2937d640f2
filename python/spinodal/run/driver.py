"""The run driver: one simulation from a run configuration and an initial-condition file.

A run advances the engine (:class:`spinodal.run.simulation.Simulation`) from stop to stop:
the output times (``output.interval``), where it records the in-situ diagnostics, and
``output.snapshots``, where it keeps full particle snapshots
(:class:`spinodal.run.record.Record`); at the end it writes one run file atomically.

Checkpoints (:mod:`spinodal.run.checkpoint`): every ``checkpoint.interval_wall_s`` of wall
time, and on SIGTERM or SIGINT, the whole state is written to ``RUN.nc.checkpoint.npz``.
Giving the same command again resumes from it; the resumed run reproduces the
uninterrupted one to the bit on the same machine and thread count, because the engine's
state is restored exactly and the step sequence does not depend on where the run was
stopped.

The run file records the run's cost: ``wall_time_s``, the wall time spent advancing, and
``cpu_time_s``, the CPU time of the process meanwhile (:func:`time.process_time`, which
counts every thread, so the engine's OpenMP threads too; across MPI ranks the sum over the
ranks). Both are carried across checkpoints, so a resumed run reports the whole run's. The
CPU time holds when other work shares the cores, where the wall time does not; a
checkpoint that does not record it makes it NaN.

Under ``mpirun -n R`` (:mod:`spinodal.engine.mpi`) the run spans the R ranks: every rank
runs this driver, the engine keeps them in step, fields are gathered to rank 0 in
particle-id order, and rank 0 alone holds the output's lock and writes the checkpoints
and the run file, the same file a serial run writes. Checkpoints hold the state in id
order and resume on any number of ranks (docs/mpi.md).
"""

from __future__ import annotations

import contextlib
import math
import signal
import sys
import time
from pathlib import Path
from typing import Any, TextIO

from spinodal.engine import mpi
from spinodal.engine.params import Simulation as EngineSimulation
from spinodal.engine.state import load_state
from spinodal.run import outputs
from spinodal.run.checkpoint import Checkpoint, checkpoint_path, write_checkpoint
from spinodal.run.record import Record
from spinodal.run.simulation import ConfigSource, ICSource, Simulation, resolve_config

__all__ = ["Run", "RunInterrupted", "run"]

#: Seconds of wall time between progress lines on stderr.
PROGRESS_INTERVAL_S = 5.0
#: Longest stretch the engine runs without returning to Python (signals, checkpoints).
CHUNK_WALL_S = 1.0


class RunInterrupted(Exception):
    """The run stopped on a signal after writing a checkpoint."""

    def __init__(self, signum: int, checkpoint: Path) -> None:
        super().__init__(f"stopped by signal {signum}; checkpoint written to {checkpoint}")
        self.signum = signum
        self.checkpoint = checkpoint


class Run:
    """One run: ``Run(config, ic, out).execute()``; usable from notebooks.

    ``config`` is a :class:`RunConfig`, a YAML path or a mapping; ``ic`` an
    :class:`InitialConditions` or a path. The output path and the configuration are
    checked here; the initial conditions against the configuration when the run starts
    (:class:`~spinodal.run.simulation.Simulation`), before any step. ``restart`` starts
    afresh even when a checkpoint exists (it is overwritten by the new run's).
    """

    def __init__(
        self,
        config: ConfigSource,
        ic: ICSource,
        out: str | Path,
        threads: int | None = None,
        log: TextIO | None = None,
        restart: bool = False,
    ) -> None:
        self.config = resolve_config(config, threads)
        self.out = Path(out)
        outputs.check_writable(self.out)
        self.log = log if log is not None else sys.stderr
        self.ic_source = ic
        self.checkpoint = checkpoint_path(self.out)
        self.restart = restart
        self._stop_signal: int | None = None
        # Across MPI ranks: rank 0 writes every file and reports progress.
        self.distributed = mpi.distributed()
        self.root = mpi.world_rank() == 0
        # Bad initial conditions are refused here, before the output is locked.
        self.simulation = Simulation(self.config, ic, distributed=self.distributed)
        for note in self.simulation.notes:
            self._say(note)

    def _say(self, text: str) -> None:
        print(f"[run] {text}", file=self.log, flush=True)

    # ----------------------------------------------------------------------------------
    def execute(self) -> Path:
        """Run (or resume) to t_max and write the run file; returns its path.

        Holds the lock of the output for the whole run (spinodal.run.outputs): a second
        process given the same output refuses to start.
        """
        if not self.root:
            return self._execute()
        with outputs.exclusive_output(self.out):
            outputs.remove_stale_partials(self.out)
            return self._execute()

    def _execute(self) -> Path:
        sim = self.simulation.engine
        if self.distributed and self.root:
            self._say(f"{sim.ranks} MPI ranks")
        record = Record(self.config)
        next_stop, wall_before, cpu_before = 0, 0.0, 0.0
        ic = self.simulation.initial_conditions
        saved = None if self.restart else Checkpoint.load(self.checkpoint, self.config, ic)
        if saved is not None:
            load_state(sim, saved.engine)
            record.restore(saved.record)
            next_stop, wall_before, cpu_before = saved.next_stop, saved.wall, saved.cpu
            if self.root:
                self._say(f"resuming {self.out} at t = {sim.time:.6g}")
        old_handlers = self._install_signal_handlers()
        try:
            wall, cpu = self._advance(sim, record, next_stop, wall_before, cpu_before)
            if not self.root:
                return self.out
            try:
                record.write(self.out, sim, wall, cpu, ic, self.simulation.noise)
            except OSError:
                if self.distributed:  # the other ranks are gone: no state to gather
                    raise
                # E.g. a full disk: keep the finished state if it fits, so that the rerun
                # after space returns only writes the run file; else the last checkpoint
                # stays as it was (atomic_output).
                with contextlib.suppress(OSError):
                    self._checkpoint(sim, record, len(record.stops), wall, cpu)
                raise
        finally:
            self._restore_signal_handlers(old_handlers)
        self.checkpoint.unlink(missing_ok=True)
        self._say(f"done: {self.out} (t = {sim.time:.6g}, {sim.step} steps, {wall:.1f} s)")
        return self.out

    def _advance(
        self,
        sim: EngineSimulation,
        record: Record,
        next_stop: int,
        wall_before: float,
        cpu_before: float,
    ) -> tuple[float, float]:
        """Advance through the stops from ``next_stop``, recording at each; checkpoint on
        the wall-time interval and on a signal. Returns the run's wall time and CPU time
        (each including ``*_before``, the part before a resume)."""
        cpu_start = time.process_time()
        start = last_ckpt = last_progress = time.perf_counter()

        def cpu() -> float:  # collective across ranks
            return cpu_before + sim.allreduce([time.process_time() - cpu_start], "sum")[0]

        t_start, t_max = sim.time, self.config.time.t_max
        for k in range(next_stop, len(record.stops)):
            stop = float(record.stops[k])
            while sim.time < stop - 1e-12 * max(1.0, stop):
                sim.advance_wall(stop, CHUNK_WALL_S)
                now = time.perf_counter()
                wall = wall_before + now - start
                # Across ranks, what one rank decides every rank does (any_rank).
                if sim.any_rank(self._stop_signal is not None):
                    self._checkpoint(sim, record, k, wall, cpu())
                    raise RunInterrupted(self._stop_signal or signal.SIGTERM, self.checkpoint)
                if self.root and now - last_progress >= PROGRESS_INTERVAL_S:
                    self._progress(sim, t_start, t_max, wall, now - start)
                    last_progress = now
                if sim.any_rank(now - last_ckpt >= self.config.checkpoint.interval_wall_s):
                    self._checkpoint(sim, record, k, wall, cpu())
                    last_ckpt = now
            record.record(sim, stop, wall_before + time.perf_counter() - start, self.root)
        return wall_before + time.perf_counter() - start, cpu()

    def _checkpoint(
        self, sim: EngineSimulation, record: Record, k: int, wall: float, cpu: float
    ) -> None:
        ic = self.simulation.initial_conditions
        write_checkpoint(self.checkpoint, sim, record, k, wall, cpu, ic, self.root)

    def _progress(
        self, sim: EngineSimulation, t_start: float, t_max: float, wall: float, wall_now: float
    ) -> None:
        rate = (sim.time - t_start) / wall_now if wall_now > 0 else 0.0
        eta = (t_max - sim.time) / rate if rate > 0 else math.inf
        self._say(
            f"t = {sim.time:.4f} / {t_max:g}  step {sim.step}  dt {sim.dt:.3e}  "
            f"wall {wall:.0f} s  ETA {eta:.0f} s"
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


def run(
    config: ConfigSource,
    ic: ICSource,
    out: str | Path,
    threads: int | None = None,
    restart: bool = False,
) -> Path:
    """Run one scene to t_max and write its run file (resuming a checkpoint if any, unless
    ``restart``); returns the run file's path."""
    return Run(config, ic, out, threads=threads, restart=restart).execute()
