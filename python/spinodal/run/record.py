"""What a run keeps: diagnostics at the output times, density histograms, snapshots.

The diagnostics are computed in situ at every output time (``output.interval``,
:func:`spinodal.analysis.diagnostics.diagnostics`); full particle snapshots are kept only at
``output.snapshots``. At the end :meth:`Record.write` writes them as one run file
(:func:`spinodal.io.run_file.write_run_file`) with the run's provenance.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import numpy as np

from spinodal.analysis import diagnostics as diag
from spinodal.config.model import RunConfig
from spinodal.engine import identity
from spinodal.engine.params import Simulation as EngineSimulation
from spinodal.engine.params import max_threads
from spinodal.engine.state import by_id
from spinodal.ic.conditions import InitialConditions
from spinodal.ic.noise import NoiseRecord
from spinodal.io.provenance import provenance
from spinodal.io.run_file import write_run_file

__all__ = [
    "PHYSICS_KEYS",
    "SNAPSHOT_FIELDS",
    "Record",
    "engine_diagnostics",
    "histogram_edges",
    "liquid_threshold",
    "output_times",
]

#: The diagnostics recorded at every output time (besides ``wall_time``).
PHYSICS_KEYS = (
    "xi_l", "xi_v", "mu_l", "rho_l", "rho_v", "T_l", "T_v", "T_mean", "T_min", "T_max",
    "rho_min", "rho_max", "N_l", "N_v", "E_kin", "E_int", "E_tot", "E_bath", "momentum",
    "dt", "step",
)  # fmt: skip
#: The particle fields of a snapshot.
SNAPSHOT_FIELDS = ("pos", "vel", "rho", "u", "T", "h")


def output_times(config: RunConfig) -> np.ndarray:
    """Diagnostic times: 0, interval, 2 interval, ... up to t_max (t_max included)."""
    interval, t_max = config.output.interval, config.time.t_max
    n = int(math.floor(t_max / interval + 1e-9))
    times = interval * np.arange(n + 1)
    if t_max - times[-1] > 1e-9 * max(1.0, t_max):
        times = np.append(times, t_max)
    return times


def liquid_threshold(config: RunConfig) -> float:
    """The density that separates liquid from vapour: the critical density 1/(3b)."""
    b = config.eos.b
    return 1.0 / (3.0 * b) if b > 0 else diag.RHO_C_DEFAULT


def histogram_edges(config: RunConfig) -> np.ndarray:
    """The density histogram's bin edges: ``output.histogram_bins`` bins on [0, 1/b]."""
    b = config.eos.b
    rho_top = 1.0 / b if b > 0 else 2.0
    return np.linspace(0.0, rho_top, config.output.histogram_bins + 1)


def engine_diagnostics(
    sim: EngineSimulation, rho_threshold: float, hist_edges: np.ndarray
) -> dict[str, Any] | None:
    """The diagnostics of a run file at the engine's current time, from its arrays in
    internal order (so to the bit what a run records). Across ranks every rank calls it
    and rank 0 gets them (None on the others)."""
    f = _fields(sim, ("pos", "vel", "rho", "u", "T", "mass"))
    if f["pos"] is None:
        return None
    d = diag.diagnostics(
        f["pos"], f["vel"], f["rho"], f["u"], f["T"], f["mass"], sim.box,
        rho_threshold=rho_threshold, hist_edges=hist_edges,
    )  # fmt: skip
    T = np.asarray(f["T"])
    d["T_min"], d["T_max"] = float(T.min()), float(T.max())
    d["E_bath"] = sim.bath_energy
    d["dt"] = sim.dt
    d["step"] = sim.step
    return d


def _tau_label(config: RunConfig) -> float:
    kind = config.thermostat.kind
    if kind == "scaling":
        return 0.0
    if kind == "none":
        return math.inf
    return float(config.thermostat.tau)


def _at(t: float, times: np.ndarray) -> bool:
    return bool(np.any(np.isclose(t, times, rtol=0, atol=1e-9 * max(1.0, t))))


class Record:
    """The diagnostics, histograms and snapshots of one run so far.

    ``stops`` are the times the run must stop at: the output times and the snapshot times
    (a snapshot time that coincides with an output time, to round-off, shares its stop).
    """

    def __init__(self, config: RunConfig) -> None:
        self.config = config
        self.times = output_times(config)
        self.snapshot_times = np.asarray(config.output.snapshots, dtype=float)
        extra = [
            t
            for t in self.snapshot_times
            if not np.any(np.isclose(t, self.times, rtol=0, atol=1e-9))
        ]
        self.stops = np.sort(np.concatenate([self.times, np.asarray(extra, dtype=float)]))
        self.rho_threshold = liquid_threshold(config)
        self.hist_edges = histogram_edges(config)
        self.diags: dict[str, list[Any]] = {k: [] for k in (*PHYSICS_KEYS, "wall_time")}
        self.histograms: list[np.ndarray] = []
        self.snapshots: dict[str, list[np.ndarray]] = {k: [] for k in SNAPSHOT_FIELDS}

    # ----------------------------------------------------------------------------------
    def record(self, sim: EngineSimulation, t: float, wall: float, root: bool) -> None:
        """Record what is due at stop ``t`` (every rank calls it; rank 0 keeps the data)."""
        if _at(t, self.times):
            d = engine_diagnostics(sim, self.rho_threshold, self.hist_edges)
            if root and d is not None:
                for key in PHYSICS_KEYS:
                    self.diags[key].append(d[key])
                self.diags["wall_time"].append(wall)
                self.histograms.append(np.asarray(d["density_histogram"]))
        if _at(t, self.snapshot_times):
            for key in self.snapshots:
                values = by_id(sim, key)
                if root:
                    self.snapshots[key].append(np.array(values))

    # ----------------------------------------------------------------------------------
    def arrays(self) -> dict[str, Any]:
        """The record as named arrays (for a checkpoint)."""
        arrays: dict[str, Any] = {f"diag/{k}": np.asarray(v) for k, v in self.diags.items()}
        arrays["histograms"] = np.asarray(self.histograms)
        arrays.update({f"snap/{k}": np.asarray(v) for k, v in self.snapshots.items()})
        return arrays

    def restore(self, arrays: dict[str, Any]) -> None:
        """Continue from the arrays of :meth:`arrays` (a checkpoint's)."""
        self.diags = {k[5:]: list(v) for k, v in arrays.items() if k.startswith("diag/")}
        self.histograms = list(arrays["histograms"])
        self.snapshots = {k[5:]: list(v) for k, v in arrays.items() if k.startswith("snap/")}

    # ----------------------------------------------------------------------------------
    def write(
        self,
        out: Path,
        sim: EngineSimulation,
        wall: float,
        cpu: float,
        ic: InitialConditions,
        noise: NoiseRecord | None,
    ) -> None:
        """Write the run file ``out`` (rank 0), atomically; ``wall`` and ``cpu`` are the
        run's wall and CPU time in seconds."""
        n_snap = len(self.snapshots["pos"])
        snapshots: dict[str, np.ndarray] = {}
        if n_snap:
            snapshots = {k: np.asarray(v) for k, v in self.snapshots.items()}
            snapshots["ids"] = np.arange(sim.n_global, dtype=np.int64)
            snapshots["mass"] = np.asarray(ic.mass, dtype=np.float64)
        write_run_file(
            out,
            times=self.times,
            diagnostics={k: np.asarray(v) for k, v in self.diags.items()},
            histogram_edges=self.hist_edges,
            histograms=np.asarray(self.histograms),
            snapshot_times=self.snapshot_times[:n_snap],
            snapshots=snapshots,
            attrs=run_attributes(self.config, sim, wall, cpu, ic, noise),
        )


def run_attributes(
    cfg: RunConfig,
    sim: EngineSimulation,
    wall: float,
    cpu: float,
    ic: InitialConditions,
    noise: NoiseRecord | None,
) -> dict[str, Any]:
    """The global attributes of a run file: provenance and the run's parameters."""
    attrs: dict[str, Any] = provenance(
        cfg.to_yaml(),
        identity.engine_identity(),
        wall,
        threads=cfg.threads or max_threads(),
        ranks=sim.ranks,
        cpu_time_s=cpu,
    )
    T0 = cfg.quench.T0 if cfg.quench is not None else cfg.thermostat.T0
    if noise is not None:
        attrs["noise_jitter"] = noise.jitter
        attrs["initial_sigma_rho"] = noise.sigma_rho
        attrs["ic_sigma_rho"] = noise.sigma_rho_before
    attrs.update(
        {
            "title": "Spinodal SPH run (Puetz & Nielaba 2016)",
            "thermostat_kind": cfg.thermostat.kind,
            "T0": float(T0),
            "tau": _tau_label(cfg),
            "seed": int(ic.attrs.get("seed", -1)),
            "n_particles": int(sim.n_global),
            "n_ngb": int(cfg.sph.n_ngb),
            "dt_max": float(cfg.time.dt_max),
            "t_max": float(cfg.time.t_max),
            "kappa0": float(cfg.conduction.kappa0),
            "steps": int(sim.step),
            "ic_sigma_rho": float(ic.attrs.get("sigma_rho", math.nan)),
            "box_size": np.asarray(ic.box, dtype=np.float64),
            "total_mass": float(np.sum(ic.mass)),
        }
    )
    return attrs


def _fields(sim: EngineSimulation, names: tuple[str, ...]) -> dict[str, Any]:
    """Particle fields for the diagnostics: the views, or across ranks gathered to rank 0
    (None elsewhere; every rank must call this)."""
    if not sim.distributed:
        return {name: getattr(sim, name) for name in names}
    return {name: sim.gather(name) for name in names}
