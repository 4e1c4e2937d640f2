"""The workflow runs the code in the checkout, and reruns exactly what an edit changes.

On a copy of the checkout (tests/python/workflow_helpers.checkout_copy) holding the tiny
study's results:

- editing a figure function redraws the figures with the new code (the figure's size as
  drawn changes), and nothing else reruns;
- editing a comment or the layout of the engine's sources reruns nothing (the engine's
  identity ignores them);
- editing the engine's code makes the installed engine stale: the workflow refuses to
  run rather than keep results of another engine, and once an engine with another
  identity is installed every simulation and what follows from it reruns.
"""

from __future__ import annotations

import json
import shutil
import struct
from pathlib import Path

import pytest
from workflow_helpers import checkout_copy, job_counts, snakemake

from spinodal.engine import identity


def _png_size(path: Path) -> tuple[int, int]:
    """(width, height) in pixels from the PNG header."""
    data = path.read_bytes()[:24]
    assert data[:8] == b"\x89PNG\r\n\x1a\n", path
    return struct.unpack(">II", data[16:24])


class Copy:
    """A copy of the checkout and a workdir holding the finished tiny study."""

    def __init__(self, root: Path, tiny_study: Path) -> None:
        self.checkout, self.env = checkout_copy(root / "checkout")
        self.work = root / "work"
        shutil.copytree(tiny_study / "results", self.work / "results")
        shutil.copytree(
            tiny_study / ".snakemake" / "metadata", self.work / ".snakemake" / "metadata"
        )
        self.config = self.checkout / "config" / "test.yaml"
        self.snakefile = self.checkout / "workflow" / "Snakefile"

    def plan(self) -> dict[str, int]:
        return job_counts(self.work, self.config, snakefile=self.snakefile, environment=self.env)

    def run(self, *args: str):  # noqa: ANN201 - a CompletedProcess
        return snakemake(
            self.work, self.config, *args, snakefile=self.snakefile, environment=self.env
        )

    def edit(self, rel: str, old: str, new: str, after: str = "") -> None:
        """Replace the first ``old`` after ``after`` in the copy's file ``rel``."""
        path = self.checkout / rel
        text = path.read_text()
        start = text.index(after) if after else 0
        at = text.index(old, start)
        path.write_text(text[:at] + new + text[at + len(old) :])


@pytest.fixture
def copy(tiny_study: Path, tmp_path: Path) -> Copy:
    copy = Copy(tmp_path, tiny_study)
    assert copy.plan() == {}, "the copy's code is the checkout's: nothing to redo"
    return copy


def test_editing_a_figure_redraws_the_figures_with_the_new_code(copy: Copy) -> None:
    figures = copy.work / "results" / "figures"
    tables = copy.work / "results" / "tables"
    before = {f.name: _png_size(f) for f in figures.glob("*.png")}
    table_times = {f.name: f.stat().st_mtime_ns for f in tables.iterdir()}
    # Fig. 2 drawn twice as tall.
    copy.edit("python/spinodal/paper/figures.py", "figsize=(COLUMN, 2.8)", "figsize=(COLUMN, 5.6)",
              after="def fig2(")  # fmt: skip
    plan = copy.plan()
    assert plan == {**{f"figure_fig{i}": 1 for i in range(1, 10)}, "all": 1, "total": 10}
    proc = copy.run("--cores", "2")
    assert proc.returncode == 0, proc.stdout[-3000:] + proc.stderr[-3000:]
    after = {f.name: _png_size(f) for f in figures.glob("*.png")}
    assert after["fig2.png"][0] == before["fig2.png"][0]
    # (twice the height to the layout's rounding: constrained layout places the axes anew)
    assert after["fig2.png"][1] == pytest.approx(2 * before["fig2.png"][1], rel=0.02)
    assert {k: v for k, v in after.items() if k != "fig2.png"} == {
        k: v for k, v in before.items() if k != "fig2.png"
    }
    assert {f.name: f.stat().st_mtime_ns for f in tables.iterdir()} == table_times
    assert copy.plan() == {}


def test_a_comment_or_layout_edit_in_the_engine_reruns_nothing(copy: Copy) -> None:
    installed = identity.engine_identity()["source_hash"]
    source = copy.checkout / "engine" / "src" / "simulation.cpp"
    text = source.read_text()
    source.write_text(
        "// a comment added\n" + text.replace("\n  ", "\n    ") + "/* and another */\n"
    )
    assert source.read_text() != text
    assert identity.source_hash(copy.checkout) == installed
    assert copy.plan() == {}


def test_a_code_edit_in_the_engine_reruns_the_simulations(copy: Copy) -> None:
    engine = identity.engine_identity()
    source = copy.checkout / "engine" / "src" / "simulation.cpp"
    original = source.read_text()
    source.write_text(original + "\nnamespace { double twice(double x) { return 2 * x; } }\n")
    edited = identity.source_hash(copy.checkout)
    assert edited != engine["source_hash"]
    assert identity.engine_id({**engine, "source_hash": edited}) != engine["id"]
    # The installed engine is now another one than the sources': the workflow stops.
    proc = copy.run("--dry-run")
    assert proc.returncode != 0
    text = proc.stdout + proc.stderr
    assert "built from other sources" in text and "scripts/bootstrap.sh" in text
    # With an engine of another identity installed (here: the results' records say they
    # were made by another), every simulation reruns, and what follows; no run config.
    source.write_text(original)
    assert identity.source_hash(copy.checkout) == engine["source_hash"]
    for path in (copy.work / ".snakemake" / "metadata").rglob("*"):
        record = json.loads(path.read_text()) if path.is_file() else {}
        if record.get("rule") in ("run", "glass"):
            assert any(engine["id"] in p for p in record["params"]), record
            record["params"] = [p.replace(engine["id"], "0" * 16) for p in record["params"]]
            path.write_text(json.dumps(record))
    # What a study made from nothing runs, but its run configurations.
    empty = copy.work.parent / "empty"
    empty.mkdir()
    from_scratch = job_counts(empty, copy.config, snakefile=copy.snakefile, environment=copy.env)
    expected = {k: v for k, v in from_scratch.items() if k != "run_config"}
    expected["total"] -= from_scratch["run_config"]
    assert expected["run"] == 8 and expected["glass"] == 1
    assert copy.plan() == expected
