"""Checkpoints: a run's whole state in ``RUN.nc.checkpoint.npz``, to resume it to the bit.

A checkpoint holds every engine array in its internal order (across MPI ranks gathered in
id order, so that it resumes on any number of ranks), the clock, the wall and CPU time
spent so far (``wall``, ``cpu``), the record so far
(:class:`spinodal.run.record.Record`), and what it was made from: the configuration, a
fingerprint of the initial conditions and the engine's identity. A checkpoint that
differs from the run in any of these is refused, naming what differs.
"""

from __future__ import annotations

import hashlib
import json
import math
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from spinodal.config.model import RunConfig
from spinodal.engine import identity
from spinodal.engine.params import Simulation as EngineSimulation
from spinodal.engine.state import save_state
from spinodal.ic.conditions import InitialConditions
from spinodal.io.atomic import atomic_output
from spinodal.run.record import Record

__all__ = ["Checkpoint", "checkpoint_path", "write_checkpoint"]


def checkpoint_path(out: Path) -> Path:
    """Where the checkpoint of run file ``out`` lives."""
    return out.with_name(out.name + ".checkpoint.npz")


def fingerprint(ic: InitialConditions) -> str:
    """A hash of the particles and box of ``ic``."""
    h = hashlib.sha256()
    for a in (ic.pos, ic.vel, ic.mass, ic.u, ic.box):
        h.update(np.ascontiguousarray(a, dtype=np.float64).tobytes())
    return h.hexdigest()


def changed_keys(old: Any, new: Any, prefix: str = "") -> list[str]:
    """Dotted keys whose values differ between two parsed configurations."""
    if isinstance(old, dict) and isinstance(new, dict):
        keys = sorted(set(old) | set(new), key=str)
        return [
            k for key in keys for k in changed_keys(old.get(key), new.get(key), f"{prefix}{key}.")
        ]
    return [] if old == new else [prefix.rstrip(".")]


def write_checkpoint(
    path: Path,
    sim: EngineSimulation,
    record: Record,
    next_stop: int,
    wall: float,
    cpu: float,
    ic: InitialConditions,
    root: bool,
) -> None:
    """Write the checkpoint (collective across ranks: every rank calls it, rank 0 writes)."""
    state = save_state(sim)
    if not root:
        return
    arrays: dict[str, Any] = {f"engine/{key}": value for key, value in state.items()}
    arrays.update(record.arrays())
    arrays["next_stop"] = next_stop
    arrays["wall"] = wall
    arrays["cpu"] = cpu
    arrays["config_yaml"] = record.config.to_yaml()
    arrays["ic_fingerprint"] = fingerprint(ic)
    arrays["engine_identity"] = json.dumps(identity.engine_identity(), sort_keys=True)
    with atomic_output(path) as tmp:
        with open(tmp, "wb") as f:
            np.savez(f, **arrays)


class Checkpoint:
    """A checkpoint read back: the engine state, the record's arrays, where to go on, and
    the wall and CPU time spent so far (``cpu`` NaN in a checkpoint that lacks it, so that
    the run's total is NaN rather than too small)."""

    def __init__(
        self,
        engine: dict[str, Any],
        record: dict[str, Any],
        next_stop: int,
        wall: float,
        cpu: float = math.nan,
    ) -> None:
        self.engine = engine
        self.record = record
        self.next_stop = next_stop
        self.wall = wall
        self.cpu = cpu

    @classmethod
    def load(cls, path: Path, config: RunConfig, ic: InitialConditions) -> Checkpoint | None:
        """The checkpoint at ``path`` (None if there is none); ValueError if it was made
        from another configuration, initial condition or engine."""
        if not path.exists():
            return None
        with np.load(path, allow_pickle=False) as z:
            if differs := differences(z, config, ic):
                raise ValueError(
                    f"{path}: not resuming a checkpoint of a different "
                    f"{'; '.join(differs)}; give --restart to start afresh"
                )
            engine = {k[7:]: z[k] for k in z.files if k.startswith("engine/")}
            record = {
                k: z[k] for k in z.files if k.startswith(("diag/", "snap/")) or k == "histograms"
            }
            cpu = float(z["cpu"]) if "cpu" in z.files else math.nan
            return cls(engine, record, int(z["next_stop"]), float(z["wall"]), cpu)


def differences(z: Any, config: RunConfig, ic: InitialConditions) -> list[str]:
    """What differs between a checkpoint and this run: config, IC or engine."""
    out = []
    if (old := str(z["config_yaml"])) != config.to_yaml():
        keys = changed_keys(yaml.safe_load(old), yaml.safe_load(config.to_yaml()))
        out.append(f"configuration ({', '.join(keys) or 'text'})")
    if str(z["ic_fingerprint"]) != fingerprint(ic):
        out.append("initial condition (fingerprint)")
    # A checkpoint without an identity comes from an engine before identities.
    recorded = json.loads(str(z["engine_identity"])) if "engine_identity" in z else {}
    if engine_changes := identity.differences(recorded, identity.engine_identity()):
        out.append(f"engine ({'; '.join(engine_changes)})")
    return out
