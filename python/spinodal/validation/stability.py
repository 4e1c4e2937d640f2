"""The stability map: short quenches far beyond the study's parameters.

Each cell is a quench of a small glass (``N`` particles, its own N_ngb) to T0 with one
thermostat (ST, the time-scale thermostat at τ, or PT), one time-step setting and one
level of extra initial noise, run to ``t_max`` through the Python API. Three panels:

- ``thermostat``: T0 (0.3 .. 1.2) x coupling (ST, τ = 10⁻⁶ .. 10², PT) at the study's
  numerics (N_ngb = 64, Δt_max = 10⁻³);
- ``timestep``: time-step setting x N_ngb (32 .. 400) for the PT quench at T0 = 0.8. A
  setting is either Δt_max (5 × 10⁻⁴ .. 10⁻², below the engine's limits) or ``lim×f``:
  Δt_max = 1 (the engine's limits set the step) with the Courant, acceleration and
  conduction factors all multiplied by f (f = 1: the defaults; f > 1: past them, the
  Courant factor reaching 0.3 f > 1);
- ``noise``: glass positions jittered by Gaussian displacements of σ = jitter x the
  mean spacing per axis, x T0, PT at the study's numerics.

Every cell ends in exactly one status:

- ``stable``: reached t_max and every particle array is finite;
- ``numerical_error``: :class:`spinodal._engine.NumericalError` with its particle,
  quantity, value and time;
- ``value_error``: a ValueError from the engine's parameter checks;
- ``timeout``: the cell's wall budget ran out first (t reached and the last Δt kept), or
  the worker did not answer within the hard limit and was killed;
- ``nonfinite``: reached t_max with a NaN or inf in some array, which the engine should
  never allow (a bug);
- ``crashed``: the worker process died (the exit code is kept);
- ``error``: any other exception (its type and message are kept).

Cells run in worker processes (spawned, one thread each, ``jobs`` side by side); a
worker advances in chunks with ``advance_wall`` so that it stops itself at the soft
budget, and the parent kills it at the hard limit if it does not answer. One cell and
the workers are in stability_cells.py; this module holds the budgets, the map and its
command line.

A failure inside the study's range (T0 in 0.6 .. 1.0, ST, PT or τ in 10⁻⁴ .. 10¹,
Δt_max ≤ 10⁻³ with the default limits, N_ngb 64 .. 250, no extra noise) is a bug; the
``in_study_range`` column marks those cells, and the command line lists any such
failure on stderr (with ``--strict`` it then exits with status 4, after writing its
outputs).

``python -m spinodal.validation.stability --out-dir DIR [--budget small|full]`` writes
``DIR/stability.csv`` and ``DIR/stability_map.pdf`` / ``.png``; ``small`` has 94 cells,
``full`` 652 (1970 s on two cores, 2026-12-16). Besides the three panels above, the
thermostat panel is repeated for every viscosity option (sound speed x Balsara switch),
the time-step panel for the default and the repulsive viscosity, and two more panels
vary κ0 x α (``transport``) and the ideal gas a = b = 0 for every sound speed.

Findings (full budget; docs/accuracy/):

- no NumericalError, NaN or hang anywhere with the default step limits (the
  temperature-change limit included), for any T0 in 0.3 .. 1.2, any coupling, any
  viscosity option, Δt_max up to 10⁻², N_ngb 32 .. 400, glass jitter up to 0.3 spacings,
  κ0 up to 0.5, α up to 3 and the ideal gas; jitter 0.5 puts particles so close that
  ρ ≥ 1/b at t = 0;
- past the limits (all four factors x 4 or x 10) the quench fails with T < 0 within
  0.4-2.7 time units, naming the particle;
- inside the study's range nothing fails. Without the temperature-change limit, the
  default (Gadget-2) viscosity stopped ST quenches at T0 = 0.6 and 0.7 with T < 0 at
  t = 2.2 (N = 512, N_ngb = 64, Δt_max = 5 × 10⁻³).
"""

from __future__ import annotations

import argparse
import os
import sys
import time
from collections.abc import Callable, Sequence
from dataclasses import asdict, dataclass, replace
from pathlib import Path

import pandas as pd

from spinodal.validation.stability_cells import (
    DEFAULT_LIMITS,
    STATUSES,
    Cell,
    in_study_range,
    run_cell,
    run_cells,
)
from spinodal.validation.stability_plot import plot_stability_map

__all__ = [
    "BUDGETS",
    "STATUSES",
    "Cell",
    "StabilityBudget",
    "in_study_range",
    "main",
    "make_cells",
    "plot_stability_map",
    "run_cell",
    "run_cells",
]


@dataclass(frozen=True)
class StabilityBudget:
    """The cells of one budget: the panels, their N and t_max.

    ``step_settings`` lists (Δt_max, limit factor, N_ngb values) of the time-step panel,
    run for each of ``step_models``; ``models`` are the viscosity options (sound speed,
    Balsara switch) of the thermostat panel, one sub-panel each. t_max is long enough
    that the PT quench at T0 = 0.8 separates at that N (the onset comes later at
    smaller N: about t = 2.9 at N = 512, 2.1 at 1024, 0.95 at 4096, all at N_ngb = 64).
    """

    name: str
    T0: tuple[float, ...]
    couplings: tuple[tuple[str, float | None], ...]
    models: tuple[tuple[str, bool], ...]
    step_settings: tuple[tuple[float, float, tuple[int, ...]], ...]
    step_models: tuple[tuple[str, bool], ...]
    jitters: tuple[float, ...]
    noise_T0: tuple[float, ...]
    kappa0s: tuple[float, ...]  # transport panel: κ0 x α, PT at T0 = 0.8
    alphas: tuple[float, ...]
    ideal_T0: tuple[float, ...]  # ideal-gas panel (a = b = 0): T0 x coupling x sound speed
    ideal_couplings: tuple[tuple[str, float | None], ...]
    n_small: int  # N of the thermostat, noise, transport and ideal-gas panels
    t_small: float  # their t_max
    n_step: int  # N of the time-step panel
    t_step: float  # its t_max
    soft_wall_s: float
    hard_wall_s: float


_LIM = 1.0  # dt_max that leaves the step to the engine's limits
_NGB_SMALL = (32, 64, 250, 400)
_NGB_FULL = (32, 64, 100, 250, 400)
_MODELS_ALL = tuple((c, b) for c in ("repulsive", "adiabatic", "gadget2") for b in (False, True))

BUDGETS: dict[str, StabilityBudget] = {
    "small": StabilityBudget(
        name="small",
        T0=(0.3, 0.6, 0.8, 1.0, 1.2),
        couplings=(
            ("ST", None),
            ("timescale", 1e-6),
            ("timescale", 1e-4),
            ("timescale", 1e1),
            ("timescale", 1e2),
            ("PT", None),
        ),
        models=(("gadget2", True), ("repulsive", False)),
        step_settings=(
            (1e-3, 1.0, (64, 250)),
            (5e-3, 1.0, _NGB_SMALL),
            (_LIM, 1.0, _NGB_SMALL),
            (_LIM, 3.0, _NGB_SMALL),
            (_LIM, 10.0, _NGB_SMALL),
        ),
        step_models=(("gadget2", True),),
        jitters=(0.1, 0.3, 0.5),
        noise_T0=(0.6, 0.8),
        kappa0s=(0.0, 0.5),
        alphas=(0.0, 3.0),
        ideal_T0=(0.8,),
        ideal_couplings=(("ST", None), ("PT", None)),
        n_small=512,
        t_small=3.5,
        n_step=1024,
        t_step=3.0,
        soft_wall_s=60.0,
        hard_wall_s=90.0,
    ),
    "full": StabilityBudget(
        name="full",
        T0=(0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.9, 1.0, 1.1, 1.2),
        couplings=(
            ("ST", None),
            ("timescale", 1e-6),
            ("timescale", 1e-4),
            ("timescale", 1e-2),
            ("timescale", 1.0),
            ("timescale", 1e1),
            ("timescale", 1e2),
            ("PT", None),
        ),
        models=_MODELS_ALL,
        step_settings=tuple(
            (dt, f, _NGB_FULL)
            for dt, f in (
                (5e-4, 1.0),
                (1e-3, 1.0),
                (2e-3, 1.0),
                (5e-3, 1.0),
                (1e-2, 1.0),
                (_LIM, 1.0),
                (_LIM, 2.0),
                (_LIM, 4.0),
                (_LIM, 10.0),
            )
        ),
        step_models=(("gadget2", True), ("repulsive", False)),
        jitters=(0.05, 0.1, 0.2, 0.3, 0.5, 1.0),
        noise_T0=(0.3, 0.6, 0.8, 1.0, 1.2),
        kappa0s=(0.0, 0.005, 0.05, 0.15, 0.5),
        alphas=(0.0, 0.5, 1.0, 2.0, 3.0),
        ideal_T0=(0.3, 0.8, 1.2),
        ideal_couplings=(("ST", None), ("timescale", 1e-2), ("PT", None)),
        n_small=512,
        t_small=3.5,
        n_step=1024,
        t_step=3.0,
        soft_wall_s=150.0,
        hard_wall_s=210.0,
    ),
}


def _model_label(model: tuple[str, bool]) -> str:
    return model[0] + ("+balsara" if model[1] else "")


def make_cells(budget: StabilityBudget) -> list[tuple[str, Cell]]:
    """(panel, cell) pairs of a budget; a cell may appear in several panels.

    Panels: ``thermostat <model>`` (T0 x coupling), ``timestep <model>`` (step setting
    x N_ngb, PT at T0 = 0.8), ``noise`` (jitter x T0), ``transport`` (κ0 x α) and
    ``ideal gas`` (a = b = 0: T0 x coupling, for each viscosity sound speed).
    """
    base = Cell(
        T0=0.8, thermostat="PT", tau=None, dt_max=1e-3, n_ngb=64, jitter=0.0,
        n=budget.n_small, t_max=budget.t_small,
    )  # fmt: skip
    out: list[tuple[str, Cell]] = []
    for model in budget.models:
        panel = f"thermostat {_model_label(model)}"
        for T0 in budget.T0:
            for kind, tau in budget.couplings:
                cell = replace(
                    base, T0=T0, thermostat=kind, tau=tau, sound_speed=model[0], balsara=model[1]
                )
                out.append((panel, cell))
    for model in budget.step_models:
        for dt, factor, ngbs in budget.step_settings:
            for ngb in ngbs:
                cell = replace(
                    base, dt_max=dt, limit_factor=factor, n_ngb=ngb, n=budget.n_step,
                    t_max=budget.t_step, sound_speed=model[0], balsara=model[1],
                )  # fmt: skip
                out.append((f"timestep {_model_label(model)}", cell))
    for T0 in budget.noise_T0:
        for jitter in (0.0, *budget.jitters):
            out.append(("noise", replace(base, T0=T0, jitter=jitter)))
    for kappa0 in budget.kappa0s:
        for alpha in budget.alphas:
            # The engine's limits set the step (the conduction limit shrinks with κ0).
            cell = replace(base, kappa0=kappa0, alpha=alpha, dt_max=_LIM)
            out.append(("transport", cell))
    for sound_speed in ("gadget2", "repulsive", "adiabatic"):
        for T0 in budget.ideal_T0:
            for kind, tau in budget.ideal_couplings:
                cell = replace(
                    base, T0=T0, thermostat=kind, tau=tau, ideal_gas=True, sound_speed=sound_speed
                )
                out.append((f"ideal gas {sound_speed}", cell))
    return out


def stability_map(
    budget: str | StabilityBudget = "small",
    glass_dir: str | os.PathLike[str] = "results/stability/glasses",
    jobs: int = 2,
    log: Callable[[str], None] | None = None,
) -> pd.DataFrame:
    """Run every cell of a budget; one row per (panel, cell) with its outcome."""
    from spinodal.validation.study_observables import glass_task
    from spinodal.validation.sweep_tools import map_tasks

    b = BUDGETS[budget] if isinstance(budget, str) else budget
    log = log or (lambda s: None)
    pairs = make_cells(b)
    cells = list(dict.fromkeys(c for _, c in pairs))
    keys = sorted({(c.n, c.n_ngb, c.seed) for c in cells}, key=lambda k: -k[0] * k[1])
    start = time.perf_counter()
    paths = map_tasks(glass_task, [(*k, str(glass_dir)) for k in keys], jobs)
    glasses = dict(zip(keys, paths, strict=True))
    log(f"[stability] {len(keys)} glasses ready ({time.perf_counter() - start:.0f} s)")

    def cost(c: Cell) -> float:  # longest first, for the load balance
        return c.n * (c.n_ngb + 30) * c.t_max / min(c.dt_max, 0.02)

    order = sorted(cells, key=cost, reverse=True)
    records = run_cells(order, glasses, jobs, b.soft_wall_s, b.hard_wall_s, log)
    by_cell = dict(zip(order, records, strict=True))
    rows = []
    for panel, c in pairs:
        row = {"panel": panel, **asdict(c), "coupling": c.coupling, "step": c.step_setting}
        row["courant"] = DEFAULT_LIMITS["courant"] * c.limit_factor
        row["in_study_range"] = in_study_range(c)
        row.update(by_cell[c])
        rows.append(row)
    log(f"[stability] {len(cells)} cells in {time.perf_counter() - start:.0f} s")
    return pd.DataFrame(rows)


def study_range_failures(df: pd.DataFrame) -> pd.DataFrame:
    """Rows inside the study's range that did not end stable (each one is a bug)."""
    return df[df["in_study_range"] & (df["status"] != "stable")]


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(
        prog="python -m spinodal.validation.stability", description=__doc__.split("\n\n")[0]
    )
    parser.add_argument("--out-dir", required=True, type=Path)
    parser.add_argument("--budget", choices=sorted(BUDGETS), default="small")
    parser.add_argument("--jobs", type=int, default=2, help="cells side by side (1 thread each)")
    parser.add_argument(
        "--glass-dir", type=Path, default=None, help="glass cache (default OUT_DIR/glasses)"
    )
    parser.add_argument(
        "--strict", action="store_true", help="exit with status 4 on a study-range failure"
    )
    args = parser.parse_args(argv)
    if args.jobs < 1:
        parser.error("--jobs: must be >= 1")
    from spinodal.io.atomic import atomic_output

    out_dir: Path = args.out_dir
    out_dir.mkdir(parents=True, exist_ok=True)

    def log(s: str) -> None:
        print(s, file=sys.stderr, flush=True)

    df = stability_map(args.budget, args.glass_dir or out_dir / "glasses", args.jobs, log)
    with atomic_output(out_dir / "stability.csv") as tmp:
        df.to_csv(tmp, index=False)
    plot_stability_map(df, out_dir / "stability_map.pdf")
    counts = df.drop_duplicates(subset=[c for c in df.columns if c != "panel"])["status"]
    log("[stability] " + ", ".join(f"{k}: {v}" for k, v in counts.value_counts().items()))
    bad = study_range_failures(df)
    for _, r in bad.iterrows():
        log(
            f"[stability] STUDY-RANGE FAILURE (a bug): T0={r['T0']:g} {r['coupling']} "
            f"dt_max={r['dt_max']:g} ngb={r['n_ngb']} N={r['n']}: {r['status']} {r['message']}"
        )
    return 4 if len(bad) and args.strict else 0


if __name__ == "__main__":
    sys.exit(main())
