"""``spinodal bench ab --engine A --engine B CASE [OPTIONS]``: two (or more) engines on one
case, alternated in one script.

On a shared machine the only timing that holds is a ratio of runs made minutes apart:
every round runs the case once per engine, each in its own process (nothing shared
between the engines), the order reversed every other round so that a drift of the host's
load favours neither. The result gives every engine's range over the rounds and, per
round, the ratio of each engine to the first; a case may summarise its own way (the
quench compares mu_l(t) with the seed spread).
"""

from __future__ import annotations

import argparse
from collections.abc import Sequence
from typing import Any

from spinodal.benchmarks.cases import Case, Result, value_range
from spinodal.benchmarks.engines import Engine, find_engine, run_case
from spinodal.benchmarks.records import flatten


def generic_summary(
    labels: Sequence[str], runs: Sequence[Sequence[Result]], columns: Sequence[str]
) -> Result:
    """Per column: each engine's [min, max] over the rounds and, per round, the ratio of
    each engine to the first ([min, max] over the rounds)."""
    summary: Result = {}
    flat = [[flatten(r) for r in engine_runs] for engine_runs in runs]
    for column in columns:
        values = [[f.get(column) for f in engine_runs] for engine_runs in flat]
        if not all(isinstance(v, int | float) for vs in values for v in vs):
            continue
        entry: dict[str, list[float]] = {}
        for label, vs in zip(labels, values, strict=True):
            entry[label] = value_range(vs)
        for label, vs in zip(labels[1:], values[1:], strict=True):
            ratios = [v / v0 for v, v0 in zip(vs, values[0], strict=True) if v0]
            if ratios:
                entry[f"{label} / {labels[0]}"] = [round(r, 4) for r in value_range(ratios)]
        summary[column] = entry
    return summary


def _labels(engines: Sequence[Engine], first_round: Sequence[Result]) -> list[str]:
    """The engines' names: given, else their commits (made unique)."""
    labels = []
    for engine, result in zip(engines, first_round, strict=True):
        label = engine.label
        if label == engine.module or "/" in label:  # a path, not a given name
            label = str(result.get("commit", label))
        while label in labels:
            label += "'"
        labels.append(label)
    return labels


def compare(specs: Sequence[str], rounds: int, case: Case, case_args: list[str]) -> dict[str, Any]:
    """Alternate the engines of ``specs`` ``rounds`` times on ``case`` with ``case_args``."""
    if len(specs) < 2:
        raise ValueError("engine: give at least two --engine")
    if rounds < 1:
        raise ValueError(f"rounds: must be >= 1 (got {rounds})")
    engines = [find_engine(s) for s in specs]
    runs: list[list[Result]] = [[] for _ in engines]
    for r in range(rounds):
        order = list(range(len(engines)))
        for i in order if r % 2 == 0 else order[::-1]:
            runs[i].append(run_case(engines[i], [case.name, *case_args]))
    labels = _labels(engines, [engine_runs[0] for engine_runs in runs])
    summary = case.compare(runs) if case.compare else generic_summary(labels, runs, case.columns)
    last = runs[-1][-1]
    return {
        "ab_case": case.name,
        "case_args": case_args,
        "rounds": rounds,
        "engines": [
            {"label": label, "module": engine.module}
            | {k: engine_runs[0].get(k) for k in ("commit", "engine_id", "compiler", "flags")}
            for label, engine, engine_runs in zip(labels, engines, runs, strict=True)
        ],
        "summary": summary,
        "runs": runs,
        # The record's commit and build are the last engine's (the one under test).
        **{k: last[k] for k in ("commit", "engine_id", "compiler", "flags") if k in last},
    }


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "--engine",
        action="append",
        required=True,
        help="[LABEL=]PATH of an engine: a venv, a site-packages, a spinodal package, the "
        "_engine*.so itself, or 'installed' (give two or more)",
    )
    parser.add_argument("--rounds", type=int, default=3, help="rounds (default 3)")
    parser.add_argument("ab_case", metavar="CASE", help="the case to run with each engine")
    parser.add_argument("case_args", nargs=argparse.REMAINDER, help="the case's options")


def run(args: argparse.Namespace) -> Result:
    # The other cases, as the command line registered them (bench_cases).
    cases = {name: case for name, case in args.bench_cases.items() if name != "ab"}
    if args.ab_case not in cases:
        raise ValueError(f"case: must be one of {sorted(cases)} (got {args.ab_case!r})")
    case = cases[args.ab_case]
    # The case's options are checked here, before any engine runs.
    check = argparse.ArgumentParser(prog=f"spinodal bench {case.name}", exit_on_error=False)
    case.add_arguments(check)
    try:
        _, unknown = check.parse_known_args(args.case_args)
    except argparse.ArgumentError as err:
        raise ValueError(f"{case.name}: {err}") from None
    if unknown:
        raise ValueError(f"{case.name}: unrecognized options {unknown}")
    return compare(args.engine, args.rounds, case, args.case_args)


CASE = Case(
    name="ab",
    help="two or more engines alternated on a case (ranges and ratios)",
    add_arguments=add_arguments,
    run=run,
    params=("ab_case", "case_args", "rounds", "engines"),
    columns=("summary",),
)
