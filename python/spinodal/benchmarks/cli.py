"""``spinodal bench``: the benchmark suite's command line.

``spinodal bench [OPTIONS]`` is the step case (the engine's cost per particle-step, one
JSON line); ``spinodal bench CASE [OPTIONS]`` runs another case; ``--record`` appends the
result to ``benchmarks/records/CASE.jsonl``. ``spinodal bench ab --engine A --engine B
CASE [OPTIONS]`` alternates two engines on a case; ``spinodal bench table CASE`` prints a
case's records; ``spinodal bench model`` prints the MPI scaling model (no measurement).
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from spinodal.benchmarks import (
    ab,
    flops,
    h_prediction,
    mpi_model,
    pairs,
    parallel,
    peers,
    quench,
    scaling,
    step,
    study_run,
)
from spinodal.benchmarks.cases import Case, split_result
from spinodal.benchmarks.host import HOST_FIELDS, host_fields
from spinodal.benchmarks.records import (
    append_record,
    default_records_dir,
    make_record,
    markdown_table,
    read_records,
)

#: Every measuring case, by name.
CASES: dict[str, Case] = {
    c.name: c
    for c in (
        step.CASE,
        scaling.CASE,
        parallel.CASE,
        quench.CASE,
        study_run.CASE,
        pairs.CASE,
        h_prediction.CASE,
        flops.CASE,
        peers.CASE,
        ab.CASE,
    )
}


def _record_options(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "--record",
        action="store_true",
        help="append the result to the case's records (benchmarks/records/CASE.jsonl)",
    )
    parser.add_argument(
        "--records",
        type=Path,
        default=None,
        help="the records' directory (default: benchmarks/records of the checkout)",
    )


def measure(case: Case, args: argparse.Namespace) -> int:
    """Run ``case``, print its result with the host fields, record it if asked."""
    result = case.run(args)
    if result is None:  # an MPI rank other than 0
        return 0
    host = {k: result[k] for k in HOST_FIELDS if k in result} if case.name == "ab" else {}
    host = {**host_fields(), **host}
    printed = {**result, **host}
    print(json.dumps(printed), flush=True)
    if getattr(args, "record", False):
        params, rest = split_result(case, result, HOST_FIELDS)
        directory = args.records or default_records_dir()
        path = append_record(directory, make_record(case.name, host, params, rest))
        print(f"[bench] recorded in {path}", file=sys.stderr)
    return 0


def _table(args: argparse.Namespace) -> int:
    if args.case not in CASES:
        raise ValueError(f"case: must be one of {sorted(CASES)} (got {args.case!r})")
    case = CASES[args.case]
    records = read_records(args.records or default_records_dir(), args.case)
    for condition in args.where:
        key, sep, value = condition.partition("=")
        if not sep:
            raise ValueError(f"where: {condition!r} is not KEY=VALUE")
        records = [r for r in records if _field(r, key) == value]
    columns = args.columns.split(",") if args.columns else list(case.columns)
    print(markdown_table(records, columns))
    return 0


def _field(record: dict, key: str) -> str:
    """A record's parameter or host field ``key`` as text (JSON for lists)."""
    value = record.get("params", {}).get(key, record.get(key))
    return value if isinstance(value, str) else json.dumps(value)


def _model(args: argparse.Namespace) -> int:
    print(mpi_model.report(args.ngb, volumes_from=args.volumes))
    return 0


def register(sub: argparse._SubParsersAction) -> None:
    """Add ``spinodal bench`` and its cases to the ``spinodal`` command line."""
    bench = sub.add_parser(
        "bench",
        help="benchmarks: cost per particle-step (default), scaling, A/B of two engines, ...",
        description=__doc__.split("\n\n", 1)[1] if __doc__ else None,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    step.add_arguments(bench)
    _record_options(bench)
    bench.set_defaults(func=lambda args: measure(step.CASE, args), bench_case="step")
    cases = bench.add_subparsers(dest="bench_case", metavar="CASE")
    for case in CASES.values():
        p = cases.add_parser(case.name, help=case.help, description=case.help)
        case.add_arguments(p)
        _record_options(p)
        p.set_defaults(func=lambda args, case=case: measure(case, args), bench_cases=CASES)
    t = cases.add_parser("table", help="print a case's records as a Markdown table")
    t.add_argument("case", help=f"one of {', '.join(CASES)}")
    t.add_argument("--records", type=Path, default=None, help="the records' directory")
    t.add_argument("--columns", default=None, help="result fields to show (comma-separated)")
    t.add_argument(
        "--where",
        action="append",
        default=[],
        metavar="KEY=VALUE",
        help="only the records whose parameter or host field KEY is VALUE (e.g. state=demixed, "
        "cpu='AMD EPYC'); repeatable",
    )
    t.set_defaults(func=_table)
    m = cases.add_parser("model", help="the scaling model of one run across MPI ranks")
    m.add_argument("--ngb", type=int, default=250, help="neighbour number (default 250)")
    m.add_argument(
        "--volumes",
        type=Path,
        nargs="+",
        default=None,
        help="JSON output of `spinodal bench --ranks R` runs, one or more files: the counted "
        "halo volumes the model fits (default: those in mpi_model.MEASURED_VOLUMES)",
    )
    m.set_defaults(func=_model)
