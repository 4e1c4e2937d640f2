"""Run time against error: work-precision studies of the engine.

Two kinds of problem, each swept over the resolution N, the neighbour number N_ngb and
the largest time step Δt_max, each run timed (wall and CPU seconds of that run alone,
one thread):

- the analytic problems of the test suite (``tests/python/test_engine_physics.py``):

  * ``sod``: Sod shock tube of the ideal gas γ = 2 (a = b = 0), volume-weighted L1
    errors of ρ, v_x and P at t = 0.1 against :func:`spinodal.validation.riemann.exact_riemann`;
  * ``sound``: a travelling sound wave of relative amplitude 1e-3 in the supercritical
    fluid (T = 1.5, ρ = 0.5), relative error of the phase speed against
    c_s² = 2k_bT/(1 − bρ)² − 2aρ;
  * ``conduction``: a sinusoidal temperature mode on a frozen lattice, relative error of
    the fitted decay rate against κ0 k²/k_b;
  * ``thermostat``: the time-scale law T̄(t) = T0 + (T̄(0) − T0) e^(−t/τ) on a frozen
    lattice with conduction moving heat, and ST holding T̄ = T0 in a moving quench
    (largest relative deviations);

- the study's own observables (``study``): quenches of a glass to T0 = 0.8 for
  τ = 10⁻⁴, τ = 10¹ and PT up to ``t_max`` (3 for ``full``, 2 for ``small``), each
  setting compared with the reference setting (the highest resolution of the budget)
  by RMS differences over the common output times of ξ_l(t) (eq. 17, as the run files
  compute it), ξ_l on a common grid (see :func:`grid_domain_length`), μ_l(t), T̄(t) and
  ρ_l(t), and by the difference of the onset time (μ_l first reaching 0.1). Glass-seed
  replicas at a cheap setting give the statistical floor: the same metrics between runs
  that differ only in the glass seed.

Length scales: every box is the unit cube, so ξ_l is in the same physical units at any
N; but eq. 17 measures distances between particle centres, so a coarse run sees its
interfaces a fraction of its own particle spacing further away. The grid variant
classifies the points of a fixed 64³ grid by their nearest particle and applies eq. 17
to the grid points, which removes that N-dependent offset.

``python -m spinodal.validation.work_precision --problems
sod,sound,conduction,thermostat,study --out-dir DIR [--budget small|full]`` writes
``DIR/work_precision_<problem>.csv`` (one row per run and error kind),
``DIR/work_precision.csv`` (all of them), ``DIR/study_timeseries.csv`` and one figure
per problem, ``DIR/work_precision_<problem>.pdf`` and ``.png``.
``small`` (reference N = 4096, N_ngb = 64, Δt_max = 10⁻³, t_max = 2) took 4 min 57 s on
two idle cores, glasses included; ``full`` (reference N = 32768, N_ngb = 64, t_max = 3)
took 26 min (``snakemake --cores 2 accuracy --config "accuracy={budget: full,
stability_budget: small}"``, 2026-12-13). ``--cost cpu_s`` plots CPU seconds, which a
machine shared with other work disturbs less than wall time.

What the full budget said (T0 = 0.8, t <= 3; docs/accuracy/ holds the numbers):
Δt_max from 5 × 10⁻⁴ to 5 × 10⁻³ changes no observable by more than the spread between
glass seeds (the RMS μ_l error against the reference is 0.332 to 0.334 at N = 4096 for
every Δt_max, 0.123 and 0.124 at N = 16384 for 10⁻³ and 5 × 10⁻³). The resolution moves
everything far beyond that spread: μ_l reaches 0.1 at t = 0.5 (reference 32768/64),
0.6-0.7 (16384/64), 0.8-0.9 (8192/64), 1.1-1.2 (4096/64), 1.3-1.4 (8192/128), 1.5
(4096/100) and not before t = 3 at 4096/250; the largest RMS μ_l error over the three
scenes falls 0.33 -> 0.23 -> 0.12 from N = 4096 to 16384 at N_ngb = 64, against 0.43 at
4096/100 and 0.70 at 4096/250 (seed spread 0.010). Fewer neighbours at the same cost
come closer still (0.13 at 2048/32, 0.11 at 4096/40), where the kernel's self term
(20.6 neighbour masses) biases the density; the reference itself is not converged.
"""

from __future__ import annotations

import argparse
import math
import os
import sys
import time
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from spinodal.validation.analytic_cases import CASES, AnalyticSweep
from spinodal.validation.study_observables import (
    SCENES,
    StudySetting,
    glass_task,
    observable_errors,
    quench_task,
)
from spinodal.validation.sweep_tools import COLUMNS, dt_text, map_tasks

__all__ = [
    "BUDGETS",
    "COLUMNS",
    "PROBLEMS",
    "Budget",
    "main",
    "plot_work_precision",
    "run_problems",
    "study_sweep",
    "sweep_analytic",
]

PROBLEMS = ("sod", "sound", "conduction", "thermostat", "study")


@dataclass(frozen=True)
class Budget:
    """Everything a budget sweeps."""

    name: str
    sweeps: dict[str, AnalyticSweep]
    t_max: float
    reference: StudySetting
    variants: tuple[StudySetting, ...]
    replica: StudySetting
    replica_seeds: tuple[int, ...]
    interval: float = 0.1
    T0: float = 0.8
    scenes: tuple[str, ...] = tuple(SCENES)


BUDGETS: dict[str, Budget] = {
    "small": Budget(
        name="small",
        sweeps={
            "sod": AnalyticSweep((32, 100, 1.0), (16, 32, 64), (50, 64, 200), (2e-3, 5e-4)),
            "sound": AnalyticSweep((48, 100, 1.0), (24, 48, 96), (50, 64, 200), (1e-3, 2.5e-4)),
            "conduction": AnalyticSweep(
                (48, 100, 1.0), (24, 48, 96), (50, 64, 200), (5e-4, 2.5e-4)
            ),
            "thermostat": AnalyticSweep((8, 40, 1e-3), (6, 8, 12), (64, 100), (4e-3, 2.5e-4)),
        },
        t_max=2.0,
        reference=StudySetting(4096, 64, 1e-3),
        variants=(
            StudySetting(2048, 64, 1e-3),
            StudySetting(2048, 32, 1e-3),
            StudySetting(4096, 64, 2e-3),
            StudySetting(4096, 64, 5e-3),
        ),
        replica=StudySetting(2048, 64, 1e-3),
        replica_seeds=(1, 2, 3),
    ),
    "full": Budget(
        name="full",
        sweeps={
            "sod": AnalyticSweep(
                (64, 100, 1.0), (16, 32, 64, 128), (50, 150, 250), (2e-3, 5e-4), (64, 100)
            ),
            "sound": AnalyticSweep(
                (96, 100, 1.0), (24, 48, 96, 192), (50, 150, 250), (1e-3, 2.5e-4), (64, 100)
            ),
            "conduction": AnalyticSweep(
                (96, 100, 1.0), (24, 48, 96, 192), (50, 150, 250), (2.5e-4, 1e-4), (64, 100)
            ),
            "thermostat": AnalyticSweep((8, 40, 1e-3), (6, 8, 12, 16), (64, 100), (4e-3, 2.5e-4)),
        },
        t_max=3.0,
        reference=StudySetting(32768, 64, 1e-3),
        variants=(
            StudySetting(16384, 64, 1e-3),
            StudySetting(16384, 64, 5e-3),
            StudySetting(8192, 64, 1e-3),
            StudySetting(8192, 128, 1e-3),
            StudySetting(4096, 64, 5e-4),
            StudySetting(4096, 64, 1e-3),
            StudySetting(4096, 64, 2e-3),
            StudySetting(4096, 64, 5e-3),
            StudySetting(4096, 100, 1e-3),
            StudySetting(4096, 250, 1e-3),
            StudySetting(4096, 40, 1e-3),
            StudySetting(2048, 32, 1e-3),
        ),
        replica=StudySetting(4096, 64, 1e-3),
        replica_seeds=(1, 2, 3),
    ),
}


def study_sweep(
    budget: Budget,
    glass_dir: str | os.PathLike[str],
    jobs: int = 2,
    log: Callable[[str], None] | None = None,
) -> tuple[pd.DataFrame, pd.DataFrame]:
    """Quenches of every scene at the reference, the variants and the seed replicas.

    Returns (errors, series): ``errors`` has the :data:`COLUMNS` plus ``scene``,
    ``seed``, ``role`` (``variant``, ``seed_spread`` or ``reference`` with error 0),
    ``label``, ``cpu_s``, ``steps``, ``t_max``; a ``seed_spread`` row compares two seeds
    of the replica setting (its wall_s is their mean). ``series`` holds every time series.
    """
    log = log or (lambda s: None)
    replicas = [budget.replica.with_seed(s) for s in budget.replica_seeds]
    settings = list(dict.fromkeys([budget.reference, *budget.variants, *replicas]))
    glass_keys = sorted({(s.n, s.n_ngb, s.seed) for s in settings}, key=lambda k: -k[0] * k[1])
    start = time.perf_counter()
    glasses = map_tasks(glass_task, [(*k, str(glass_dir)) for k in glass_keys], jobs)
    glass_of = dict(zip(glass_keys, glasses, strict=True))
    log(f"[accuracy] study: {len(glass_keys)} glasses ready ({time.perf_counter() - start:.0f} s)")

    def cost(s: StudySetting) -> float:
        return s.n * (s.n_ngb + 30) / s.dt_max

    tasks = [
        (glass_of[(s.n, s.n_ngb, s.seed)], s, scene, budget.T0, budget.t_max, budget.interval)
        for s in sorted(settings, key=cost, reverse=True)
        for scene in budget.scenes
    ]
    log(f"[accuracy] study: {len(tasks)} quenches to t = {budget.t_max:g}")
    results = map_tasks(quench_task, tasks, jobs)
    log(f"[accuracy] study: done ({time.perf_counter() - start:.0f} s)")
    by_key = {(r["scene"], r["setting"]): r for r in results}

    rows: list[dict[str, Any]] = []
    series_rows: list[pd.DataFrame] = []

    def add(scene: str, s: StudySetting, role: str, errs: dict[str, float], res: Any) -> None:
        for kind, err in errs.items():
            rows.append(
                {
                    "problem": "study", "N": s.n, "n_ngb": s.n_ngb, "dt_max": s.dt_max,
                    "wall_s": res["wall_s"], "error": err, "error_kind": kind,
                    "scene": scene, "seed": s.seed, "role": role, "label": res["label"],
                    "cpu_s": res["cpu_s"], "steps": res["steps"], "t_max": budget.t_max,
                    "h_mean": res["h_mean"],
                }
            )  # fmt: skip

    for scene in budget.scenes:
        ref = by_key[(scene, budget.reference)]
        for s in settings:
            r = by_key[(scene, s)]
            series = pd.DataFrame({k: r[k] for k in ("t", "xi_l", "xi_grid", "mu_l", "T_mean")})
            series["rho_l"] = r["rho_l"]
            series.insert(0, "label", s.label)
            series.insert(0, "scene", scene)
            series_rows.append(series)
            if s == budget.reference:
                zero = dict.fromkeys(observable_errors(ref, ref), 0.0)
                add(scene, s, "reference", zero, {**r, "label": s.label})
            elif s in budget.variants or s.seed == 1:
                add(scene, s, "variant", observable_errors(r, ref), {**r, "label": s.label})
        for i, a in enumerate(replicas):
            for b in replicas[i + 1 :]:
                ra, rb = by_key[(scene, a)], by_key[(scene, b)]
                pair = {
                    "wall_s": 0.5 * (ra["wall_s"] + rb["wall_s"]),
                    "cpu_s": 0.5 * (ra["cpu_s"] + rb["cpu_s"]),
                    "steps": ra["steps"],
                    "h_mean": ra["h_mean"],
                    "label": f"{budget.replica.label} seeds {a.seed}-{b.seed}",
                }
                add(scene, b, "seed_spread", observable_errors(rb, ra), pair)
    return pd.DataFrame(rows), pd.concat(series_rows, ignore_index=True)


def _analytic_task(args: tuple[str, int, int, float]) -> list[dict[str, Any]]:
    problem, res, ngb, dt = args
    return CASES[problem](res, ngb, dt)


def sweep_analytic(
    problem: str, sweep: AnalyticSweep | Iterable[tuple[int, int, float]], jobs: int = 1
) -> pd.DataFrame:
    """Every case of ``sweep`` (an :class:`AnalyticSweep` or (resolution, N_ngb, dt_max)
    triples) of an analytic problem; one row per case and error kind."""
    if problem not in CASES:
        raise ValueError(f"problem: one of {', '.join(CASES)} (got {problem!r})")
    cases = sweep.cases() if isinstance(sweep, AnalyticSweep) else list(sweep)
    cases = sorted(cases, key=lambda c: -(c[0] ** 3) * c[1] / min(c[2], 1e-2))
    results = map_tasks(_analytic_task, [(problem, *c) for c in cases], jobs)
    df = pd.DataFrame([row for rows in results for row in rows])
    return df.sort_values(["error_kind", "n_ngb", "dt_max", "N"], ignore_index=True)


@dataclass
class ProblemResults:
    tables: dict[str, pd.DataFrame] = field(default_factory=dict)
    series: pd.DataFrame | None = None


def run_problems(
    problems: Sequence[str],
    budget: str | Budget = "small",
    glass_dir: str | os.PathLike[str] = "results/accuracy/glasses",
    jobs: int = 2,
    log: Callable[[str], None] | None = None,
) -> ProblemResults:
    """Run the named problems at a budget; returns one table per problem."""
    b = BUDGETS[budget] if isinstance(budget, str) else budget
    log = log or (lambda s: None)
    out = ProblemResults()
    for problem in problems:
        if problem not in PROBLEMS:
            raise ValueError(f"problem: one of {', '.join(PROBLEMS)} (got {problem!r})")
        start = time.perf_counter()
        if problem == "study":
            out.tables[problem], out.series = study_sweep(b, glass_dir, jobs, log)
        else:
            out.tables[problem] = sweep_analytic(problem, b.sweeps[problem], jobs)
        log(f"[accuracy] {problem}: {time.perf_counter() - start:.1f} s")
    return out


def _tick_text(v: float, _: Any = None) -> str:
    """A log-axis tick label: whole numbers as such (300, not 3e+02), others in 2 digits."""
    return f"{v:.0f}" if 1.0 <= v < 1e5 and float(v).is_integer() else f"{v:.2g}"


def _draw_panel(ax: Any, df: pd.DataFrame, title: str, cost: str) -> None:
    """Error against cost, log-log: points labelled, lines over N at fixed N_ngb and dt.

    Errors that are exactly 0 (a setting identical to the reference in that observable)
    are drawn as open markers at a tenth of the panel's smallest positive error.
    """
    import matplotlib as mpl
    from matplotlib.ticker import FuncFormatter, LogLocator, NullFormatter

    colours = mpl.colormaps["viridis"]
    ngbs = sorted(df["n_ngb"].unique())
    colour = {k: colours(i / max(1, len(ngbs) - 1) * 0.85) for i, k in enumerate(ngbs)}
    markers = "osD^v<>p*h"
    dts = sorted(df["dt_max"].unique())
    marker = {dt: markers[i % len(markers)] for i, dt in enumerate(dts)}
    role = df["role"] if "role" in df else pd.Series("variant", index=df.index)
    spread = df[role == "seed_spread"]
    main = df[role == "variant"]
    positive = df["error"][(df["error"] > 0) & np.isfinite(df["error"])]
    floor = float(positive.min()) / 10.0 if len(positive) else 1e-16
    for (ngb, dt), g in main.groupby(["n_ngb", "dt_max"]):
        g = g.sort_values("N")
        err = np.where(g["error"] > 0, g["error"], floor)
        ax.plot(
            g[cost], err, marker=marker[dt], color=colour[ngb],
            linestyle="-" if len(g) > 1 else "none", label=f"N_ngb {ngb}, Δt {dt_text(dt)}",
        )  # fmt: skip
        zero = (g["error"] <= 0).to_numpy()
        if zero.any():
            ax.plot(g[cost][zero], err[zero], marker=marker[dt], color="w", ls="none", ms=1.5)
        for (_, r), e in zip(g.iterrows(), err, strict=True):
            text = str(r["label"]) + (" (=0)" if r["error"] <= 0 else "")
            ax.annotate(text, (r[cost], e), fontsize=4, xytext=(2, 2), textcoords="offset points")
    if len(spread):
        lo, hi = float(spread["error"].min()), float(spread["error"].max())
        ax.axhspan(max(lo, floor), max(hi, floor), color="0.85", lw=0, zorder=0)
        ax.axhline(max(float(spread["error"].mean()), floor), color="0.5", lw=0.6, ls="--")
        ax.plot([], [], color="0.7", lw=3, label="seed spread, " + spread["label"].iloc[0])
    ref = df[role == "reference"]
    if len(ref):
        ax.axvline(float(ref[cost].iloc[0]), color="k", lw=0.5, ls=":")
        ax.plot([], [], color="k", lw=0.5, ls=":", label="reference " + ref["label"].iloc[0])
    ax.set_xscale("log")
    ax.set_yscale("log")
    for axis, lim in ((ax.xaxis, ax.get_xlim()), (ax.yaxis, ax.get_ylim())):
        decades = math.log10(max(lim) / min(lim)) if min(lim) > 0 else 10.0
        subs = (1.0, 2.0, 5.0) if decades < 1.2 else (1.0, 3.0) if decades < 2.5 else (1.0,)
        if axis is ax.xaxis and decades >= 1.2:
            subs = (1.0,)  # the panels are narrow: "100 300" labels ran into each other
        axis.set_major_locator(LogLocator(base=10.0, subs=subs, numticks=5))
        axis.set_major_formatter(FuncFormatter(_tick_text))
        axis.set_minor_locator(LogLocator(base=10.0, subs=tuple(range(2, 10)), numticks=15))
        axis.set_minor_formatter(NullFormatter())
    ax.set_title(title)
    ax.set_xlabel("wall time per run (s, 1 thread)" if cost == "wall_s" else "CPU s per run")
    ax.set_ylabel("error")


_KIND_TEXT = {
    "L1_rho": "L1 error of ρ",
    "L1_v": "L1 error of v_x",
    "L1_P": "L1 error of P",
    "speed": "|c/c_s − 1|",
    "rate": "|rate/(κ0k²) − 1|",
    "timescale_law": "time-scale law, max |T̄/T̄_law − 1|",
    "ST_hold": "ST, max |T̄/T0 − 1|",
    "xi_l": "RMS Δξ_l (eq. 17)",
    "xi_grid": "RMS Δξ_l (64³ grid)",
    "mu_l": "RMS Δμ_l",
    "T_mean": "RMS ΔT̄",
    "rho_l": "RMS Δρ_l",
    "t_onset": "|Δt_onset| (μ_l = 0.1)",
}


def plot_work_precision(
    df: pd.DataFrame, out_pdf: str | os.PathLike[str], cost: str = "wall_s"
) -> list[Path]:
    """One work-precision figure per problem of ``df`` (error against wall time, log-log).

    With one problem in ``df`` the figure goes to ``out_pdf`` (and a PNG beside it);
    with several, to ``<stem>_<problem>.pdf`` / ``.png`` next to ``out_pdf``. Panels:
    one per error kind (study: one row per scene). Points are labelled
    ``resolution/N_ngb/Δt_max`` (lim: the engine's step limits set Δt); lines join the
    resolutions at one N_ngb and Δt_max; for the study the grey band is the spread
    between glass seeds and
    the dotted line the reference's cost. ``cost`` is the x column (``wall_s`` or
    ``cpu_s``, the latter robust on a machine shared with other work). Returns the files
    written.
    """
    import matplotlib as mpl
    from matplotlib.figure import Figure

    from spinodal.paper.figure_style import PAGE, PAPER_STYLE
    from spinodal.paper.figures import save_figure

    out_pdf = Path(out_pdf)
    problems = list(dict.fromkeys(df["problem"]))
    written: list[Path] = []
    for problem in problems:
        sub = df[df["problem"] == problem]
        kinds = list(dict.fromkeys(sub["error_kind"]))
        scenes = list(dict.fromkeys(sub["scene"])) if "scene" in sub and problem == "study" else []
        nrows = max(1, len(scenes))
        ncols = len(kinds)
        with mpl.rc_context(PAPER_STYLE):
            fig = Figure(figsize=(max(PAGE / 2, 2.0 * ncols), 1.9 * nrows + 0.5))
            axes = fig.subplots(nrows, ncols, squeeze=False)
            for i in range(nrows):
                rows = sub[sub["scene"] == scenes[i]] if scenes else sub
                for j, kind in enumerate(kinds):
                    title = _KIND_TEXT.get(kind, kind)
                    if scenes:
                        title = f"{scenes[i]}: {title}"
                    _draw_panel(axes[i, j], rows[rows["error_kind"] == kind], title, cost)
            handles, labels = axes[0, 0].get_legend_handles_labels()
            for ax in axes.flat[1:]:
                for h, lab in zip(*ax.get_legend_handles_labels(), strict=True):
                    if lab not in labels:
                        handles.append(h)
                        labels.append(lab)
            fig.legend(handles, labels, loc="lower center", ncol=4, fontsize=5)
            t_note = ""
            if problem == "study" and "t_max" in sub:
                t_note = f", quench to T0 = 0.8 up to t = {float(sub['t_max'].iloc[0]):g}"
            fig.suptitle(f"work-precision: {problem}{t_note}", fontsize=8)
            fig.tight_layout(rect=(0, 0.04 + 0.06 / nrows, 1, 1))
        pdf = out_pdf if len(problems) == 1 else out_pdf.with_name(f"{out_pdf.stem}_{problem}.pdf")
        written += list(save_figure(fig, pdf))
    return written


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(
        prog="python -m spinodal.validation.work_precision", description=__doc__.split("\n\n")[0]
    )
    parser.add_argument("--problems", default=",".join(PROBLEMS), help="comma-separated")
    parser.add_argument("--out-dir", required=True, type=Path)
    parser.add_argument("--budget", choices=sorted(BUDGETS), default="small")
    parser.add_argument("--jobs", type=int, default=2, help="runs side by side (1 thread each)")
    parser.add_argument(
        "--glass-dir", type=Path, default=None, help="glass cache (default OUT_DIR/glasses)"
    )
    parser.add_argument(
        "--cost", choices=("wall_s", "cpu_s"), default="wall_s", help="x axis of the figures"
    )
    args = parser.parse_args(argv)
    problems = [p.strip() for p in args.problems.split(",") if p.strip()]
    bad = [p for p in problems if p not in PROBLEMS]
    if bad or not problems:
        parser.error(f"--problems: each one of {', '.join(PROBLEMS)} (got {args.problems!r})")
    if args.jobs < 1:
        parser.error("--jobs: must be >= 1")
    from spinodal.io.atomic import atomic_output

    out_dir: Path = args.out_dir
    out_dir.mkdir(parents=True, exist_ok=True)
    glass_dir = args.glass_dir or out_dir / "glasses"

    def log(s: str) -> None:
        print(s, file=sys.stderr, flush=True)

    start = time.perf_counter()
    results = run_problems(problems, args.budget, glass_dir, args.jobs, log)
    tables = []
    for problem, df in results.tables.items():
        with atomic_output(out_dir / f"work_precision_{problem}.csv") as tmp:
            df.to_csv(tmp, index=False)
        plot_work_precision(df, out_dir / f"work_precision_{problem}.pdf", cost=args.cost)
        tables.append(df)
    with atomic_output(out_dir / "work_precision.csv") as tmp:
        pd.concat(tables, ignore_index=True).to_csv(tmp, index=False)
    if results.series is not None:
        with atomic_output(out_dir / "study_timeseries.csv") as tmp:
            results.series.to_csv(tmp, index=False)
    log(f"[accuracy] budget {args.budget}: {time.perf_counter() - start:.0f} s in all")
    return 0


if __name__ == "__main__":
    sys.exit(main())
