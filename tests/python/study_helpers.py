"""Synthetic run files for the tests of the study: analytic curves in the run-file layout."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import yaml

from spinodal.io.run_file import write_run_file


def synthetic_run(
    path: Path,
    T0: float,
    kind: str,
    tau: float = 1.0,
    *,
    seed: int = 1,
    t_max: float = 3.0,
    interval: float = 0.05,
    n: int = 200,
    snapshots: tuple[float, ...] = (),
    cpu_time_s: float | None = None,
) -> Path:
    """A run file with plausible curves: demixing at t_sep, slow runs with a dip in rho_l."""
    rng = np.random.default_rng(seed + int(100 * T0) + len(kind))
    t = np.round(np.arange(0.0, t_max + 0.5 * interval, interval), 12)
    slow = kind == "none" or (kind == "timescale" and tau >= 1.0)
    t_sep = 0.15 + (T0 - 0.6)
    dtt = np.clip(t - t_sep, 0.0, None)
    liquid = t > t_sep
    if slow:
        xi_l = 0.02 * (dtt + 0.02) ** 0.46
        bump = 0.12 * np.exp(-(((t - t_sep - 1.0) / 0.4) ** 2))
        rho_l = 0.7 + 0.5 * (1 - np.exp(-dtt / 0.15)) - bump
    else:
        xi_l = 0.005 * np.exp(np.minimum(2.2 * dtt, 3.0))
        rho_l = 0.7 + 0.6 * (1 - np.exp(-dtt / 0.2))
    mu_l = np.where(liquid, 0.5 * (1 - np.exp(-dtt / 0.3)), 0.0)
    n_l = np.rint(mu_l * n).astype(np.int64)
    rho_v = np.where(liquid, 0.5 - 0.4 * (1 - np.exp(-dtt / 0.3)), 0.5)
    edges = np.linspace(0.0, 2.0, 51)
    hist = np.zeros((t.size, 50), dtype=np.int64)
    for i in range(t.size):
        dens = np.concatenate(
            [rng.normal(rho_v[i], 0.05, n - n_l[i]), rng.normal(rho_l[i], 0.05, n_l[i])]
        )
        hist[i] = np.histogram(np.clip(dens, 0.0, 1.999), bins=edges)[0]
    T_v = T0 - 0.05 * (1 - np.exp(-dtt))
    diagnostics = {
        "xi_l": np.where(liquid, xi_l * (1 + 0.002 * rng.standard_normal(t.size)), np.nan),
        "xi_v": np.where(liquid, 0.3 * np.exp(-dtt) + 0.05, np.nan),
        "mu_l": mu_l,
        "rho_l": np.where(liquid, rho_l, np.nan),
        "rho_v": rho_v,
        "T_l": np.where(liquid, T0 + 0.1 * (1 - np.exp(-dtt)), np.nan),
        "T_v": T_v,
        "T_mean": T_v + 0.05,
        "N_l": n_l,
        "N_v": n - n_l,
        "E_tot": -0.3 + 0.01 * dtt,
        "momentum": np.zeros((t.size, 3)),
    }
    snap_t = np.asarray(snapshots, dtype=float)
    snaps: dict[str, np.ndarray] = {}
    if snap_t.size:
        rho = np.clip(rng.normal(0.5, 0.3, (snap_t.size, n)), 0.05, 1.8)
        pos = rng.random((snap_t.size, n, 3))
        h = (3 * 50 * (0.5 / n) / (4 * math.pi * rho)) ** (1 / 3)
        snaps = {"pos": pos, "vel": 0 * pos, "rho": rho, "u": 0 * rho, "T": 0 * rho + T0, "h": h}
    config = {
        "thermostat": {"kind": kind, "T0": T0, "tau": tau if kind == "timescale" else 1.0},
        "output": {"interval": interval, "snapshots": list(snapshots)},
    }
    attrs = {
        "config_yaml": yaml.safe_dump(config),
        "thermostat_kind": kind,
        "T0": T0,
        "tau": {"timescale": tau, "scaling": 0.0, "none": math.inf}[kind],
        "seed": seed,
        "n_particles": n,
        "n_ngb": 50,
        "dt_max": 1e-3,
        "git_commit": "abc123",
        "wall_time_s": 1.5,
    }
    if cpu_time_s is not None:  # else a run file that does not record it
        attrs["cpu_time_s"] = cpu_time_s
    write_run_file(
        path,
        times=t,
        diagnostics=diagnostics,
        histogram_edges=edges,
        histograms=hist,
        snapshot_times=snap_t,
        snapshots=snaps,
        attrs=attrs,
    )
    return path


GRID = [("scaling", 0.0), ("timescale", 1e-4), ("timescale", 10.0), ("none", math.inf)]


def synthetic_study(tmp_path: Path, seeds: tuple[int, ...] = (1,)) -> list[Path]:
    paths = []
    for seed in seeds:
        for T0 in (0.6, 0.8):
            for kind, tau in GRID:
                snaps = (0.2, 1.0) if T0 == 0.8 and seed == seeds[0] else ()
                name = f"run_{seed}_{T0}_{kind}_{tau}.nc"
                paths.append(
                    synthetic_run(tmp_path / name, T0, kind, tau, seed=seed, snapshots=snaps)
                )
    return paths


def is_png(path: Path) -> bool:
    return path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def is_pdf(path: Path) -> bool:
    data = path.read_bytes()
    return data[:5] == b"%PDF-" and b"%%EOF" in data[-1024:]
