"""What a benchmark case is to the command line, the records and the A/B runner."""

from __future__ import annotations

import argparse
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

Result = dict[str, Any]


@dataclass(frozen=True)
class Case:
    """One ``spinodal bench CASE``.

    ``run`` measures and returns the printed result (None on the MPI ranks other than 0);
    ``params`` names the result's fields that describe what was measured (the record's
    ``params``; the rest is its ``result``); ``columns`` are the result fields
    ``spinodal bench table`` shows; ``compare`` summarises ``spinodal bench ab``: it gets
    the results of every round, one list per engine in the order given, and returns
    ranges and ratios (None: the A/B runner's generic summary of ``columns``).
    """

    name: str
    help: str
    add_arguments: Callable[[argparse.ArgumentParser], None]
    run: Callable[[argparse.Namespace], Result | None]
    params: tuple[str, ...]
    columns: tuple[str, ...]
    compare: Callable[[Sequence[Sequence[Result]]], Result] | None = None


def split_result(case: Case, result: Result, host_fields: Sequence[str]) -> tuple[Result, Result]:
    """(params, result) of a record from a printed result (host fields left out)."""
    params = {k: result[k] for k in case.params if k in result}
    rest = {k: v for k, v in result.items() if k not in params and k not in host_fields}
    return params, rest


def value_range(values: Sequence[float]) -> list[float]:
    """[min, max] of ``values``."""
    return [min(values), max(values)]
