"""The identity of the package's Python code: its import graph, and a hash of the code
that one command executes.

The workflow gives every analysis rule :func:`code_hash` of the modules its command runs
as a param, so that editing a module reruns exactly the steps that execute it (the package
is installed editable: a job runs the checkout's code). The import graph is read from the
source with ``ast``: every ``import`` that can run, anywhere in a module (also inside
functions), not those under ``if TYPE_CHECKING:``, which never run. The layout test checks
the same graph for cycles.

    python -m spinodal.code_identity spinodal.paper.figures   # the hash and the files
"""

from __future__ import annotations

import argparse
import ast
import hashlib
import sys
from collections.abc import Iterable, Iterator
from pathlib import Path

__all__ = ["PACKAGE", "closure", "code_hash", "import_graph", "module_files"]

#: The package's source directory (python/spinodal in the checkout).
PACKAGE = Path(__file__).resolve().parent
#: Compiled modules of the package: nodes without Python source.
EXTENSIONS = ("spinodal._engine",)


def module_files(root: Path = PACKAGE) -> dict[str, Path]:
    """Dotted module name -> file, for every module of the package at ``root``."""
    names = {}
    for path in sorted(root.rglob("*.py")):
        parts = list(path.relative_to(root.parent).with_suffix("").parts)
        if parts[-1] == "__init__":
            parts.pop()
        names[".".join(parts)] = path
    return names


def _targets(node: ast.Import | ast.ImportFrom, module: str, is_package: bool) -> Iterator[str]:
    """The module names one import statement loads: ``from a import b`` loads the module
    ``a.b`` where there is one, else (b a name in ``a``) the module ``a``."""
    if isinstance(node, ast.Import):
        yield from (alias.name for alias in node.names)
        return
    if node.level:  # relative: resolved against the importing module's package
        base = module.split(".")
        base = base[: len(base) - node.level + (1 if is_package else 0)]
        prefix = ".".join([*base, node.module] if node.module else base)
    else:
        prefix = node.module or ""
    for alias in node.names:
        yield f"{prefix}.{alias.name}"
        yield prefix


def _runtime_nodes(tree: ast.AST) -> Iterator[ast.AST]:
    """Every node of ``tree`` except the bodies of ``if TYPE_CHECKING:`` blocks."""
    todo = [tree]
    while todo:
        node = todo.pop()
        yield node
        if isinstance(node, ast.If) and _is_type_checking(node.test):
            todo.extend(node.orelse)
            continue
        todo.extend(ast.iter_child_nodes(node))


def _is_type_checking(test: ast.expr) -> bool:
    return (isinstance(test, ast.Name) and test.id == "TYPE_CHECKING") or (
        isinstance(test, ast.Attribute) and test.attr == "TYPE_CHECKING"
    )


def import_graph(root: Path = PACKAGE) -> dict[str, set[str]]:
    """Module -> the package's modules (and compiled modules) it imports."""
    modules = module_files(root)
    known = set(modules) | set(EXTENSIONS)
    graph: dict[str, set[str]] = {}
    for name, path in modules.items():
        is_package = path.name == "__init__.py"
        targets: set[str] = set()
        for node in _runtime_nodes(ast.parse(path.read_text(encoding="utf-8"), str(path))):
            if isinstance(node, ast.Import):
                targets.update(t for t in _targets(node, name, is_package) if t in known)
            elif isinstance(node, ast.ImportFrom):
                pairs = list(_targets(node, name, is_package))
                for submodule, prefix in zip(pairs[::2], pairs[1::2], strict=True):
                    if submodule in known:
                        targets.add(submodule)
                    elif prefix in known:
                        targets.add(prefix)
        targets.discard(name)
        graph[name] = targets
    return graph


def closure(
    modules: Iterable[str], graph: dict[str, set[str]], shallow: Iterable[str] = ()
) -> set[str]:
    """``modules``, what they import, what that imports, ...; with the packages that
    contain each (their ``__init__`` runs first). The ``shallow`` modules are in it
    without what they import: a command line that imports each command's modules inside
    the function that runs it, the command's own modules named in ``modules``."""
    shallow = set(shallow)
    todo = [*modules, *shallow]
    unknown = [m for m in todo if m not in graph]
    if unknown:
        raise ValueError(f"not modules of the package: {', '.join(unknown)}")
    seen: set[str] = set()
    while todo:
        name = todo.pop()
        if name in seen:
            continue
        seen.add(name)
        parts = name.split(".")
        parents = [".".join(parts[:i]) for i in range(1, len(parts))]
        imported = () if name in shallow else graph.get(name, ())
        todo.extend(p for p in [*imported, *parents] if p in graph)
    return seen


def code_hash(*modules: str, shallow: Iterable[str] = (), root: Path = PACKAGE) -> str:
    """SHA-256 of the source of ``modules`` and everything they import in the package
    (and of the ``shallow`` modules alone; see :func:`closure`).

    Each file enters as its relative path and content: an edit to any module in the
    closure changes the hash; a module outside it does not.
    """
    files = module_files(root)
    digest = hashlib.sha256()
    for name in sorted(closure(modules, import_graph(root), shallow)):
        path = files[name]
        digest.update(f"{path.relative_to(root.parent).as_posix()}\n".encode())
        digest.update(path.read_bytes())
        digest.update(b"\0")
    return digest.hexdigest()


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(
        prog="python -m spinodal.code_identity",
        description="the hash of the package code that modules execute",
    )
    parser.add_argument("modules", nargs="+", help="dotted module names (spinodal.paper.figures)")
    args = parser.parse_args(argv)
    try:
        print(code_hash(*args.modules))
        for name in sorted(closure(args.modules, import_graph())):
            print(f"  {name}")
    except ValueError as err:
        print(f"error: {err}", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    sys.exit(main())
