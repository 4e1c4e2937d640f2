"""Study subcommands of the ``spinodal`` command line: reduce, figure, table.

:mod:`spinodal.cli.main` calls :func:`register` to add them:

- ``spinodal reduce RUN.nc ... --out STUDY.nc``: the study dataset (:mod:`spinodal.analysis.study`);
- ``spinodal figure NAME --study STUDY.nc [--runs RUN.nc ...] [--T0 0.8] --out FILE.pdf``:
  one of the paper's figures (``fig1`` ... ``fig9``, :mod:`spinodal.paper.figures`) as PDF and
  as PNG beside it;
- ``spinodal table NAME --study STUDY.nc --out FILE.csv``: Table I or II (``table1``,
  ``table2``, :mod:`spinodal.paper.tables`) or the fidelity score (``fidelity``,
  :mod:`spinodal.paper.fidelity`) as CSV and as Markdown beside it.

Each prints the files it wrote to stderr and returns 0; a bad input gives a one-line
message and exit status 2.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

__all__ = ["register"]

_FIGURE_HELP = {
    "fig1": "density slices at the snapshot times, rows by coupling (needs --runs)",
    "fig2": "phase tracks at T0 with binodal and spinodal",
    "fig3": "xi_l(t) at T0, log-log, shifted curves",
    "fig4": "xi_v(t) at T0, log-log, shifted curves",
    "fig5": "early-stage xi_l with fits, fast and slow coupling, every T0",
    "fig6": "phase tracks of every T0, fast and slow coupling",
    "fig7": "liquid mass fraction mu_l(t), every T0, fast and slow coupling",
    "fig8": "density histograms at several times at T0, slow (a) and fast (b)",
    "fig9": "intermediate-stage intervals in the phase diagram",
}
_TABLE_HELP = {
    "table1": "early-stage fits of xi_l (exp, power, log) and the best form",
    "table2": "reflection points t1, t2 of rho_l (intermediate stage)",
    "fidelity": "the study's onsets, Table I and Table II rows graded against the paper",
}


def _reduce(args: argparse.Namespace) -> int:
    from spinodal.analysis.study import reduce_runs

    try:
        ds = reduce_runs(args.runs, args.out, allow_mixed_engines=args.allow_mixed_engines)
    except (ValueError, FileNotFoundError, OSError) as exc:
        print(f"spinodal reduce: {exc}", file=sys.stderr)
        return 2
    dims = ", ".join(f"{k}={v}" for k, v in ds.sizes.items())
    print(f"spinodal reduce: wrote {args.out} ({len(args.runs)} runs; {dims})", file=sys.stderr)
    return 0


def _figure(args: argparse.Namespace) -> int:
    from spinodal.analysis.study import open_study
    from spinodal.paper.figures import make_figure, save_figure

    try:
        ds = open_study(args.study)
        fig = make_figure(args.name, ds, runs=args.runs, T0=args.T0)
        pdf, png = save_figure(fig, args.out)
    except (ValueError, FileNotFoundError, OSError) as exc:
        print(f"spinodal figure: {exc}", file=sys.stderr)
        return 2
    print(f"spinodal figure: wrote {pdf} and {png}", file=sys.stderr)
    return 0


def _table(args: argparse.Namespace) -> int:
    from spinodal.analysis.study import open_study
    from spinodal.paper.tables import write_table

    try:
        ds = open_study(args.study)
        csv, md = write_table(args.name, ds, args.out)
    except (ValueError, FileNotFoundError, OSError) as exc:
        print(f"spinodal table: {exc}", file=sys.stderr)
        return 2
    print(f"spinodal table: wrote {csv} and {md}", file=sys.stderr)
    return 0


def _choices_help(items: dict[str, str]) -> str:
    return "; ".join(f"{k}: {v}" for k, v in items.items())


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add the ``reduce``, ``figure`` and ``table`` subcommands to ``subparsers``."""
    p = subparsers.add_parser(
        "reduce",
        help="reduce run files into the study dataset (results/study.nc)",
        description="Reduce run files into one study dataset with dims T0, tau, t "
        "(and seed with several glass seeds); see spinodal.study.",
    )
    p.add_argument("runs", nargs="+", type=Path, metavar="RUN.nc", help="run files")
    p.add_argument("--out", required=True, type=Path, metavar="STUDY.nc", help="output file")
    p.add_argument(
        "--allow-mixed-engines",
        action="store_true",
        help="reduce runs made by different engines (engine_id) into one study",
    )
    p.set_defaults(func=_reduce)

    p = subparsers.add_parser(
        "figure",
        help="draw one of the paper's figures (PDF and PNG)",
        description="Draw one of the paper's figures from a study dataset. "
        + _choices_help(_FIGURE_HELP),
    )
    p.add_argument("name", choices=sorted(_FIGURE_HELP), metavar="NAME", help="fig1 ... fig9")
    p.add_argument("--study", required=True, type=Path, metavar="STUDY.nc")
    p.add_argument(
        "--runs",
        nargs="*",
        default=[],
        type=Path,
        metavar="RUN.nc",
        help="run files with snapshots (Fig. 1)",
    )
    p.add_argument(
        "--T0",
        type=float,
        default=0.8,
        help="T0 of the single-temperature figures 1-4 and 8 (nearest in the study; default 0.8)",
    )
    p.add_argument(
        "--out", required=True, type=Path, metavar="FILE.pdf", help="PDF; the PNG goes beside"
    )
    p.set_defaults(func=_figure)

    p = subparsers.add_parser(
        "table",
        help="compute Table I, Table II or the fidelity score (CSV and Markdown)",
        description="Compute one of the paper's tables from a study dataset. "
        + _choices_help(_TABLE_HELP),
    )
    p.add_argument("name", choices=sorted(_TABLE_HELP), metavar="NAME", help=", ".join(_TABLE_HELP))
    p.add_argument("--study", required=True, type=Path, metavar="STUDY.nc")
    p.add_argument(
        "--out", required=True, type=Path, metavar="FILE.csv", help="CSV; the .md goes beside"
    )
    p.set_defaults(func=_table)
