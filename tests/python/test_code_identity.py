"""The hash of the code a command executes (spinodal.code_identity), which the workflow
gives each analysis rule: an edit in the command's import closure changes it, an edit
elsewhere does not."""

from __future__ import annotations

from pathlib import Path

import pytest

from spinodal.code_identity import closure, code_hash, import_graph


def _package(tmp_path: Path) -> Path:
    root = tmp_path / "spinodal"
    files = {
        "__init__.py": "",
        "cli.py": "def figure():\n    from spinodal.plots import draw\n\n"
        "def table():\n    from spinodal import tables\n",
        "plots.py": "from spinodal.data import load\n",
        "tables.py": "from spinodal.data import load\n",
        "data.py": "from typing import TYPE_CHECKING\nif TYPE_CHECKING:\n"
        "    from spinodal import tables\nX = 1\n",
        "unrelated.py": "Y = 2\n",
    }
    for rel, text in files.items():
        (root / rel).parent.mkdir(parents=True, exist_ok=True)
        (root / rel).write_text(text)
    return root


def test_closure_follows_imports_but_not_type_checking(tmp_path: Path) -> None:
    root = _package(tmp_path)
    graph = import_graph(root)
    assert graph["spinodal.data"] == set()  # only under TYPE_CHECKING
    assert closure(["spinodal.plots"], graph) == {"spinodal", "spinodal.plots", "spinodal.data"}
    assert closure(["spinodal.cli"], graph) >= {"spinodal.plots", "spinodal.tables"}
    assert closure(["spinodal.plots"], graph, shallow=["spinodal.cli"]) == {
        "spinodal", "spinodal.cli", "spinodal.plots", "spinodal.data",
    }  # fmt: skip
    with pytest.raises(ValueError, match="spinodal.nothing"):
        closure(["spinodal.nothing"], graph)


def test_the_hash_changes_with_exactly_the_code_in_the_closure(tmp_path: Path) -> None:
    root = _package(tmp_path)

    def figure_hash() -> str:
        return code_hash("spinodal.plots", shallow=["spinodal.cli"], root=root)

    before = figure_hash()
    assert figure_hash() == before  # deterministic
    for outside in ("unrelated.py", "tables.py"):
        (root / outside).write_text((root / outside).read_text() + "# edited\n")
        assert figure_hash() == before, outside
    for inside in ("data.py", "plots.py", "cli.py", "__init__.py"):
        (root / inside).write_text((root / inside).read_text() + "# edited\n")
        after = figure_hash()
        assert after != before, inside
        before = after
    (root / "new.py").write_text("Z = 3\n")
    assert figure_hash() == before
    (root / "plots.py").write_text("from spinodal.data import load\nfrom spinodal import new\n")
    assert figure_hash() != before  # a new import brings its module in


def test_the_figures_do_not_run_the_tables_or_the_engine() -> None:
    graph = import_graph()
    cli = ("spinodal.cli.__main__", "spinodal.cli.main", "spinodal.cli.study")
    figures = closure(["spinodal.paper.figures"], graph, shallow=cli)
    assert "spinodal.paper.figure_style" in figures and "spinodal.analysis.fits" in figures
    assert "spinodal.paper.tables" not in figures
    assert not any(name.startswith(("spinodal.run", "spinodal.engine")) for name in figures)
    tables = closure(["spinodal.paper.tables"], graph, shallow=cli)
    assert "spinodal.paper.reference" in tables and "spinodal.paper.figures" not in tables
