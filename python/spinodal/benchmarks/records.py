"""The benchmark records: one JSON line per measurement, one file per case.

A record is::

    {"case": "step", "commit": "afa7f4c", "engine_id": "...", "date": "2026-12-17T...Z",
     "cpu": "AMD EPYC", "cores": 2, "isa": "avx2", "vector_bits": 256,
     "isa_source": "...", "compiler": "GNU 12.2.0", "flags": "-O3 ...",
     "params": {...what was measured...}, "result": {...what came out...}}

``commit`` and ``cpu`` key the rows: figures of one CPU compare with each other, and
figures of two engines only as ratios measured in one script (``spinodal bench ab``).
``spinodal bench CASE --record`` appends to ``benchmarks/records/CASE.jsonl`` (the file is
rewritten whole, atomically); ``spinodal bench table CASE`` prints a file as Markdown.
"""

from __future__ import annotations

import json
from collections.abc import Iterable, Mapping, Sequence
from pathlib import Path
from typing import Any

from spinodal.benchmarks.host import HOST_FIELDS
from spinodal.io.atomic import atomic_output

#: Where ``--record`` writes, relative to the checkout.
RECORDS_DIR = Path("benchmarks") / "records"


def default_records_dir(start: Path | None = None, source_dir: str | None = None) -> Path:
    """``benchmarks/records`` of the checkout that holds ``start`` (default: the working
    directory), else of the checkout the engine was built from (``source_dir``, default
    the installed engine's), else under the working directory."""
    here = (start or Path.cwd()).resolve()
    for folder in (here, *here.parents):
        if (folder / RECORDS_DIR).is_dir():
            return folder / RECORDS_DIR
    if source_dir is None:
        from spinodal import _engine

        source_dir = str(_engine.build_info().get("source_dir", ""))
    if source_dir and (Path(source_dir) / RECORDS_DIR).is_dir():
        return Path(source_dir) / RECORDS_DIR
    return here / RECORDS_DIR


def make_record(
    case: str, host: Mapping[str, Any], params: Mapping[str, Any], result: Mapping[str, Any]
) -> dict[str, Any]:
    """The record of one measurement (``host``: :func:`spinodal.benchmarks.host.host_fields`)."""
    missing = [k for k in HOST_FIELDS if k not in host]
    if missing:
        raise ValueError(f"record: the host fields {missing} are missing")
    return {
        "case": case,
        **{k: host[k] for k in HOST_FIELDS},
        "params": dict(params),
        "result": dict(result),
    }


def records_path(directory: Path, case: str) -> Path:
    return Path(directory) / f"{case}.jsonl"


def read_records(directory: Path, case: str) -> list[dict[str, Any]]:
    """Every record of ``case`` in ``directory`` (none if the file does not exist)."""
    path = records_path(directory, case)
    if not path.exists():
        return []
    rows = []
    for number, line in enumerate(path.read_text().splitlines(), start=1):
        if not line.strip():
            continue
        try:
            rows.append(json.loads(line))
        except json.JSONDecodeError as err:
            raise ValueError(f"{path}:{number}: not a JSON record ({err})") from None
    return rows


def append_record(directory: Path, record: Mapping[str, Any]) -> Path:
    """Add ``record`` to its case's file; the file is replaced whole, never half-written."""
    path = records_path(directory, str(record["case"]))
    old = path.read_text() if path.exists() else ""
    if old and not old.endswith("\n"):
        old += "\n"
    with atomic_output(path) as tmp:
        tmp.write_text(old + json.dumps(record) + "\n")
    return path


def _flat(prefix: str, value: Any) -> Iterable[tuple[str, Any]]:
    if isinstance(value, Mapping):
        for k, v in value.items():
            yield from _flat(f"{prefix}.{k}" if prefix else str(k), v)
    else:
        yield prefix, value


def flatten(mapping: Mapping[str, Any]) -> dict[str, Any]:
    """Nested dictionaries as dotted keys: ``{"split": {"density": 1}}`` -> ``split.density``."""
    return dict(_flat("", mapping))


def _cell(value: Any) -> str:
    if isinstance(value, float):
        return f"{value:.4g}"
    if isinstance(value, list):
        return ", ".join(_cell(v) for v in value)
    if isinstance(value, Mapping):
        return "; ".join(f"{k}: {_cell(v)}" for k, v in value.items())
    return "" if value is None else str(value)


def _lookup(flat: Mapping[str, Any], column: str) -> Any:
    """A flattened field, or every field under it (``summary`` -> ``summary.*``)."""
    if column in flat:
        return flat[column]
    prefix = column + "."
    under = {k[len(prefix) :]: v for k, v in flat.items() if k.startswith(prefix)}
    return under or None


def markdown_table(records: Sequence[Mapping[str, Any]], columns: Sequence[str]) -> str:
    """The records as a Markdown table: commit, CPU, vector width, the parameters that
    differ between the rows, then ``columns`` of the results (dotted keys)."""
    if not records:
        return "(no records)"
    params = [flatten(r.get("params", {})) for r in records]
    results = [flatten(r.get("result", {})) for r in records]
    keys: list[str] = []
    for p in params:
        keys += [k for k in p if k not in keys]
    varying = [k for k in keys if len({json.dumps(p.get(k)) for p in params}) > 1]
    head = ["commit", "date", "cpu", "vector", *varying, *columns]
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for record, p, res in zip(records, params, results, strict=True):
        cells = [
            str(record.get("commit", "")),
            str(record.get("date", ""))[:10],
            str(record.get("cpu", "")),
            f"{record.get('isa', '')} {record.get('vector_bits', '')}".strip(),
            *(_cell(p.get(k)) for k in varying),
            *(_cell(_lookup(res, c)) for c in columns),
        ]
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines)
