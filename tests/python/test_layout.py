"""The package's layout: imports flow one way, the product never imports the checks or the
benchmarks, and no module or function grows past its limit.

The import graph is :func:`spinodal.code_identity.import_graph` (the one the workflow's
code hashes follow): read from the source with ``ast``, every ``import`` that can run
(also inside functions; not under ``if TYPE_CHECKING:``), the package's modules as nodes;
``from spinodal.x import y`` is an edge to ``spinodal.x.y`` when that is a module, else to
``spinodal.x``. Each rule is also tried on a small synthetic package, so that a rule that
could never fail would fail here.
"""

from __future__ import annotations

import ast
from collections.abc import Iterable
from pathlib import Path

import pytest

from spinodal.code_identity import import_graph

REPO = Path(__file__).resolve().parents[2]
PACKAGE = REPO / "python" / "spinodal"
#: Where the size limits hold: the package, the workflow's scripts and these tests.
SIZED = (PACKAGE, REPO / "workflow" / "scripts", REPO / "tests" / "python")
MAX_MODULE_LINES = 600
MAX_FUNCTION_LINES = 100
#: Subpackages that may import anything and that nothing in the product may import.
CHECKS = ("spinodal.validation", "spinodal.benchmarks")
#: The one exception: the command line presents every tool, so it registers the
#: benchmark suite's subcommand (``spinodal bench``) when it builds its parser.
COMMAND_LINE_DOORS = {("spinodal.cli.main", "spinodal.benchmarks.cli")}


def find_cycle(graph: dict[str, set[str]]) -> list[str] | None:
    """One import cycle as [a, b, ..., a], or None (depth-first search)."""
    state: dict[str, int] = {}  # 1: on the current path, 2: done
    path: list[str] = []

    def visit(node: str) -> list[str] | None:
        state[node] = 1
        path.append(node)
        for nxt in sorted(graph.get(node, ())):
            if state.get(nxt) == 1:
                return [*path[path.index(nxt) :], nxt]
            if nxt not in state and (cycle := visit(nxt)):
                return cycle
        path.pop()
        state[node] = 2
        return None

    for node in sorted(graph):
        if node not in state and (cycle := visit(node)):
            return cycle
    return None


def product_imports_of_checks(graph: dict[str, set[str]]) -> list[str]:
    """Edges "a -> b" from a product module to validation or benchmarks."""

    def under(name: str, packages: Iterable[str]) -> bool:
        return any(name == p or name.startswith(p + ".") for p in packages)

    return sorted(
        f"{a} -> {b}"
        for a, targets in graph.items()
        if not under(a, CHECKS)
        for b in targets
        if under(b, CHECKS) and (a, b) not in COMMAND_LINE_DOORS
    )


def oversized(roots: Iterable[Path]) -> list[str]:
    """Modules past MAX_MODULE_LINES and functions past MAX_FUNCTION_LINES lines."""
    found = []
    for root in roots:
        for path in sorted(root.rglob("*.py")):
            text = path.read_text(encoding="utf-8")
            rel = path.relative_to(REPO) if path.is_relative_to(REPO) else path
            if (n := len(text.splitlines())) > MAX_MODULE_LINES:
                found.append(f"{rel}: {n} lines (module limit {MAX_MODULE_LINES})")
            for node in ast.walk(ast.parse(text, str(path))):
                if isinstance(node, ast.FunctionDef | ast.AsyncFunctionDef):
                    n = node.end_lineno - node.lineno + 1
                    if n > MAX_FUNCTION_LINES:
                        found.append(
                            f"{rel}:{node.lineno} {node.name}: {n} lines "
                            f"(function limit {MAX_FUNCTION_LINES})"
                        )
    return found


# --------------------------------------------------------------------------------------
# The package


@pytest.fixture(scope="module")
def graph() -> dict[str, set[str]]:
    return import_graph(PACKAGE)


def test_the_graph_sees_the_package(graph: dict[str, set[str]]) -> None:
    # A parser that saw nothing would pass every rule below.
    assert {"spinodal.run.driver", "spinodal.io.atomic", "spinodal.cli.main"} <= set(graph)
    assert "spinodal.io.atomic" in graph["spinodal.ic.files"]
    assert "spinodal.run.simulation" in graph["spinodal.run.driver"]
    assert "spinodal.cli.study" in graph["spinodal.cli.main"]  # an import inside a function


def test_the_package_has_no_import_cycle(graph: dict[str, set[str]]) -> None:
    cycle = find_cycle(graph)
    assert cycle is None, "import cycle: " + " -> ".join(cycle or [])


def test_the_product_does_not_import_validation_or_benchmarks(
    graph: dict[str, set[str]],
) -> None:
    assert product_imports_of_checks(graph) == []


def test_no_module_or_function_is_oversized() -> None:
    assert oversized(SIZED) == []


# --------------------------------------------------------------------------------------
# The rules on a synthetic package: each one fails where it must


def _package(tmp_path: Path, files: dict[str, str]) -> Path:
    root = tmp_path / "spinodal"
    for rel, text in files.items():
        path = root / rel
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(text, encoding="utf-8")
    return root


def test_a_cycle_through_a_function_level_import_is_found(tmp_path: Path) -> None:
    root = _package(
        tmp_path,
        {
            "__init__.py": "",
            "io/__init__.py": "",
            "io/a.py": "from spinodal.ic.b import thing\n",
            "ic/__init__.py": "",
            "ic/b.py": "def thing():\n    from spinodal.io import a\n",
            "ic/c.py": "from typing import TYPE_CHECKING\nfrom . import b\n"
            "if TYPE_CHECKING:\n    from spinodal.io import a\n",
        },
    )
    graph = import_graph(root)
    assert graph["spinodal.ic.c"] == {"spinodal.ic.b"}  # relative import resolved
    assert find_cycle(graph) == ["spinodal.ic.b", "spinodal.io.a", "spinodal.ic.b"]
    del graph["spinodal.ic.b"]
    assert find_cycle(graph) is None


def test_a_product_import_of_validation_is_found(tmp_path: Path) -> None:
    root = _package(
        tmp_path,
        {
            "__init__.py": "",
            "run.py": "import spinodal.validation.paper_check\n",
            "validation/__init__.py": "",
            "validation/paper_check.py": "from spinodal import run\n",
            "benchmarks/__init__.py": "from spinodal.run import x\n",
        },
    )
    assert product_imports_of_checks(import_graph(root)) == [
        "spinodal.run -> spinodal.validation.paper_check"
    ]


def test_long_modules_and_functions_are_found(tmp_path: Path) -> None:
    body = "".join(f"    x{i} = {i}\n" for i in range(MAX_FUNCTION_LINES))
    root = _package(
        tmp_path,
        {
            "long_function.py": f"def f():\n{body}",
            "ok_function.py": f"def f():\n{body[: body.rindex('    x')]}",
            "long_module.py": "x = 1\n" * (MAX_MODULE_LINES + 1),
        },
    )
    found = oversized([root])
    assert len(found) == 2
    assert "long_function.py:1 f: 101 lines" in found[0]
    assert "long_module.py: 601 lines" in found[1]
