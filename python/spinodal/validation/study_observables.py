"""The study's own observables in the work-precision study: quenches of a glass to T0 at a
numerical setting, their time series (ξ_l by eq. 17 and on a common grid, μ_l, T̄, ρ_l)
and their differences from a reference setting (spinodal.validation.work_precision)."""

from __future__ import annotations

import math
import os
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from scipy.spatial import cKDTree

from spinodal.validation.sweep_tools import Timer

#: The study's scenes: name -> (thermostat kind, tau).
SCENES: dict[str, tuple[str, float | None]] = {
    "tau=1e-4": ("timescale", 1e-4),
    "tau=1e1": ("timescale", 10.0),
    "PT": ("none", None),
}
#: Liquid mass fraction above which a run counts as separated (ξ and ρ_l windows).
SEPARATED_MU = 0.05
#: Liquid mass fraction that defines the onset time.
ONSET_MU = 0.1
#: Points per side of the common grid of :func:`grid_domain_length` (spacing 1/64).
GRID_POINTS = 64
#: Time between evaluations of the grid ξ (0.4 s each at 64³; the other observables are
#: computed at every output time).
GRID_INTERVAL = 0.5


@dataclass(frozen=True)
class StudySetting:
    """One numerical setting of a quench: N, N_ngb, Δt_max and the glass seed."""

    n: int
    n_ngb: int
    dt_max: float
    seed: int = 1

    @property
    def label(self) -> str:
        s = f"{self.n}/{self.n_ngb}/{self.dt_max:g}"
        return s if self.seed == 1 else f"{s} s{self.seed}"

    def with_seed(self, seed: int) -> StudySetting:
        return StudySetting(self.n, self.n_ngb, self.dt_max, seed)


def ensure_glass(n: int, n_ngb: int, seed: int, glass_dir: str | os.PathLike[str]) -> Path:
    """The glass of (N, N_ngb, seed), made once with the workflow's settings, then cached."""
    from spinodal.ic.files import write_initial_conditions
    from spinodal.ic.glass import make_glass

    path = Path(glass_dir) / f"glass_N{n}_ngb{n_ngb}_seed{seed}.nc"
    if not path.exists():
        path.parent.mkdir(parents=True, exist_ok=True)
        result = make_glass(n, seed, n_ngb=n_ngb, threads=1)
        write_initial_conditions(path, result.ic)
    return path


def grid_domain_length(
    pos: np.ndarray,
    rho: np.ndarray,
    box: np.ndarray,
    points: int = GRID_POINTS,
    rho_threshold: float = 2.0 / 3.0,
) -> float:
    """ξ_l (eq. 17) on a fixed grid: resolution-independent up to the grid spacing.

    Each of points³ cell centres takes the phase of its nearest particle; ξ is the mean,
    over liquid grid points, of the periodic distance to the nearest vapour grid point.
    NaN when either phase is empty on the grid.
    """
    from spinodal.analysis.diagnostics import wrap_positions

    box = np.asarray(box, dtype=np.float64)
    axes = [(np.arange(points) + 0.5) * (L / points) for L in box]
    grid = np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1).reshape(-1, 3)
    _, nearest = cKDTree(wrap_positions(pos, box), boxsize=box).query(grid, k=1, workers=1)
    liquid = np.asarray(rho)[nearest] > rho_threshold
    if liquid.all() or not liquid.any():
        return float("nan")
    dist, _ = cKDTree(grid[~liquid], boxsize=box).query(grid[liquid], k=1, workers=1)
    return float(np.mean(dist))


def quench_series(
    glass: str | os.PathLike[str],
    n_ngb: int,
    dt_max: float,
    scene: str,
    T0: float = 0.8,
    t_max: float = 3.0,
    interval: float = 0.1,
    threads: int = 1,
    grid_interval: float = GRID_INTERVAL,
) -> dict[str, Any]:
    """One quench of a glass file, as the run driver does it, with in-situ observables.

    The run configuration goes through :func:`spinodal.config.model.load_config` and
    :func:`spinodal.engine.params.make_params` (the study's defaults: κ0 = 0.05, Courant 0.3);
    the quench sets T = T0. Returns the times and ``xi_l``, ``mu_l``, ``T_mean``,
    ``rho_l`` there, ``xi_grid`` at multiples of ``grid_interval`` (NaN in between; 0
    while the grid holds no liquid), plus ``wall_s`` and ``cpu_s`` (the run with the
    in-situ observables of the run driver, the grid ξ excluded), ``engine_wall_s``,
    ``analysis_cpu_s`` (the grid ξ), ``steps`` and ``h_mean`` (at t = 0).
    """
    from spinodal.analysis import diagnostics as analysis
    from spinodal.config.model import load_config
    from spinodal.engine import params as engine
    from spinodal.ic.files import read_initial_conditions

    kind, tau = SCENES[scene]
    thermostat: dict[str, Any] = {"kind": kind, "T0": T0}
    if tau is not None:
        thermostat["tau"] = tau
    cfg = load_config(
        {
            "sph": {"n_ngb": n_ngb},
            "thermostat": thermostat,
            "quench": {"T0": T0},
            "time": {"dt_max": dt_max, "t_max": t_max},
            "threads": threads,
        }
    )
    ic = read_initial_conditions(glass)
    times = interval * np.arange(int(round(t_max / interval)) + 1)
    grid_every = max(1, int(round(grid_interval / interval)))
    series: dict[str, list[float]] = {k: [] for k in ("xi_l", "xi_grid", "mu_l", "T_mean")}
    series["rho_l"] = []
    engine_wall = 0.0
    grid_wall = grid_cpu = 0.0
    with Timer() as timer:
        sim = engine.make_simulation(ic, engine.make_params(cfg))
        sim.set_temperature(T0)
        h_mean = float(np.mean(sim.h))
        for k, t in enumerate(times):
            start = time.perf_counter()
            sim.advance_to(float(t))
            engine_wall += time.perf_counter() - start
            pos, rho, box = np.asarray(sim.pos), np.asarray(sim.rho), np.asarray(sim.box)
            mu_l = analysis.liquid_mass_fraction(sim.mass, rho)
            series["xi_l"].append(analysis.liquid_domain_length(pos, rho, box, workers=1))
            series["mu_l"].append(mu_l)
            series["T_mean"].append(float(np.mean(sim.T)))
            series["rho_l"].append(analysis.phase_tracks(rho, sim.T, sim.mass)["rho_l"])
            xi_grid = math.nan
            if k % grid_every == 0:
                with Timer() as g:
                    xi_grid = grid_domain_length(pos, rho, box) if mu_l > 0 else 0.0
                grid_wall, grid_cpu = grid_wall + g.wall, grid_cpu + g.cpu
                xi_grid = 0.0 if math.isnan(xi_grid) and mu_l < 0.5 else xi_grid
            series["xi_grid"].append(xi_grid)
    out: dict[str, Any] = {k: np.asarray(v) for k, v in series.items()}
    out.update(
        t=times, wall_s=timer.wall - grid_wall, cpu_s=timer.cpu - grid_cpu,
        engine_wall_s=engine_wall, analysis_cpu_s=grid_cpu, steps=int(sim.step),
        h_mean=h_mean, n=int(ic.n),
    )  # fmt: skip
    return out


def onset_time(t: np.ndarray, mu_l: np.ndarray, level: float = ONSET_MU) -> float:
    """First time μ_l reaches ``level`` (linear interpolation); t[-1] if it never does."""
    above = np.flatnonzero(np.asarray(mu_l) >= level)
    if len(above) == 0:
        return float(t[-1])
    k = int(above[0])
    if k == 0:
        return float(t[0])
    m0, m1 = mu_l[k - 1], mu_l[k]
    return float(t[k - 1] + (t[k] - t[k - 1]) * (level - m0) / (m1 - m0))


def _on_grid(t_from: np.ndarray, values: np.ndarray, t_to: np.ndarray) -> np.ndarray:
    """Interpolate the finite samples of ``values`` onto ``t_to`` (NaN outside them)."""
    v = np.asarray(values, dtype=float)
    ok = np.isfinite(v)
    if not ok.any():
        return np.full(len(t_to), np.nan)
    tf = np.asarray(t_from)[ok]
    out = np.interp(t_to, tf, v[ok])
    # Keep only target times that coincide with a computed sample.
    near = np.min(np.abs(np.asarray(t_to)[:, None] - tf[None, :]), axis=1)
    return np.where(near < 1e-9 * max(1.0, float(tf.max())), out, np.nan)


def _rms(x: np.ndarray) -> float:
    return float(np.sqrt(np.mean(np.square(x)))) if len(x) else float("nan")


def observable_errors(run: dict[str, Any], ref: dict[str, Any]) -> dict[str, float]:
    """Errors of a quench series against a reference series (interpolated onto its times).

    - ``mu_l``, ``T_mean``: RMS difference over every output time after t = 0;
    - ``xi_l``, ``xi_grid``: RMS difference over the times where either run is separated
      (μ_l ≥ 0.05), ξ of a run without liquid counted as 0 (``xi_grid`` only at the
      times where both have it);
    - ``rho_l``: RMS difference over the times where both are separated;
    - ``t_onset``: |difference| of the times at which μ_l first reaches 0.1.
    """
    t = np.asarray(ref["t"])
    keep = t > 0
    t_run = np.asarray(run["t"])

    def on_ref(name: str) -> np.ndarray:
        return np.interp(t, t_run, np.asarray(run[name], dtype=float))

    mu_run, mu_ref = on_ref("mu_l"), np.asarray(ref["mu_l"])
    either = keep & ((mu_run >= SEPARATED_MU) | (mu_ref >= SEPARATED_MU))
    both = keep & (mu_run >= SEPARATED_MU) & (mu_ref >= SEPARATED_MU)
    out = {
        "mu_l": _rms((mu_run - mu_ref)[keep]),
        "T_mean": _rms((on_ref("T_mean") - np.asarray(ref["T_mean"]))[keep]),
    }
    a = np.nan_to_num(on_ref("xi_l"), nan=0.0)
    b = np.nan_to_num(np.asarray(ref["xi_l"], dtype=float), nan=0.0)
    out["xi_l"] = _rms((a - b)[either])
    # xi_grid is NaN where it was not computed (0 where there was no liquid).
    a, b = _on_grid(t_run, run["xi_grid"], t), np.asarray(ref["xi_grid"], dtype=float)
    out["xi_grid"] = _rms((a - b)[either & np.isfinite(a) & np.isfinite(b)])
    out["rho_l"] = _rms((on_ref("rho_l") - np.asarray(ref["rho_l"]))[both])
    out["t_onset"] = abs(onset_time(t_run, run["mu_l"]) - onset_time(t, ref["mu_l"]))
    return out


def quench_task(args: tuple[str, StudySetting, str, float, float, float]) -> dict[str, Any]:
    glass, setting, scene, T0, t_max, interval = args
    res = quench_series(glass, setting.n_ngb, setting.dt_max, scene, T0, t_max, interval)
    res["setting"], res["scene"] = setting, scene
    return res


def glass_task(args: tuple[int, int, int, str]) -> str:
    return str(ensure_glass(*args))
