"""The repository speaks of the product, not of how it was made.

Users and maintainers read the code, the docs and the file names; none of them knows, or
needs, the rounds of work, the tracker's numbers or the notes the project was built from.
History has one home, ``CHANGELOG.md`` (dated entries naming commits), and benchmark
records may key a measurement by commit. This test fails on any other file that numbers a
round of work, cites a tracker number or names the developers' design notes, and on a
commit hash in the README or in a code comment.
"""

from __future__ import annotations

import re
import subprocess
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]

# Built from parts so that this file does not match itself.
_WORDS = ("sess" + "ion", "iss" + "ue", "ro" + "und", "st" + "op")
DEVELOPMENT_HISTORY = [
    re.compile(rf"\b{_WORDS[0]}s?\s*#?\d", re.IGNORECASE),  # numbered rounds of work
    re.compile(rf"\b{_WORDS[1]}s?\s*#?\d", re.IGNORECASE),  # tracker numbers
    re.compile(rf"\b{_WORDS[2]}s? of work\b", re.IGNORECASE),
    re.compile(rf"\b{_WORDS[3]}\s+\d+\b(?!\s*(?:bits|bytes|steps|s\b))", re.IGNORECASE),
    re.compile("DES" + r"IGN\.md"),  # notes that are not part of the repository
]
# A short hash: 7-12 hex digits with at least one letter and one digit, not a hex literal.
COMMIT_HASH = re.compile(r"(?<![0-9A-Za-z_x])(?=[0-9a-f]*[a-f])(?=[0-9a-f]*\d)[0-9a-f]{7,12}\b")

HISTORY_HOME = {"CHANGELOG.md"}
RECORDS = ("benchmarks/records/",)  # measurements keyed by commit and CPU
CODE_SUFFIXES = {".py", ".cpp", ".hpp", ".smk", ".sh", ".cmake", ".yaml", ".toml", ".txt"}


def _tracked_files() -> list[str]:
    """Files git tracks plus the new ones it does not ignore."""
    out = subprocess.run(
        ["git", "ls-files", "--cached", "--others", "--exclude-standard"],
        cwd=ROOT,
        capture_output=True,
        text=True,
        check=True,
    )
    return [p for p in out.stdout.splitlines() if (ROOT / p).is_file()]


def _text(root: Path, path: str) -> str | None:
    data = (root / path).read_bytes()
    if b"\0" in data[:4096]:
        return None  # binary: a figure, a netCDF file
    return data.decode("utf-8", errors="replace")


def _comment(line: str, suffix: str) -> str:
    """The comment part of a code line (a rough cut: enough for prose in comments)."""
    marker = "//" if suffix in {".cpp", ".hpp"} else "#"
    return line.split(marker, 1)[1] if marker in line else ""


def history_findings(files: list[str], root: Path = ROOT) -> list[str]:
    """Every ``path:line: text`` that tells the development history."""
    found = []
    for path in files:
        if path in HISTORY_HOME or path.startswith(RECORDS) or path.endswith(Path(__file__).name):
            continue
        for pattern in DEVELOPMENT_HISTORY:
            if pattern.search(path):
                found.append(f"{path}: file name")
        text = _text(root, path)
        if text is None:
            continue
        suffix = Path(path).suffix
        for number, line in enumerate(text.splitlines(), start=1):
            if any(p.search(line) for p in DEVELOPMENT_HISTORY):
                found.append(f"{path}:{number}: {line.strip()[:120]}")
            elif path == "README.md" and COMMIT_HASH.search(line):
                found.append(f"{path}:{number}: commit hash: {line.strip()[:120]}")
            elif suffix in CODE_SUFFIXES and COMMIT_HASH.search(_comment(line, suffix)):
                found.append(f"{path}:{number}: commit hash in a comment: {line.strip()[:120]}")
    return found


def test_no_development_history_outside_the_changelog() -> None:
    found = history_findings(_tracked_files())
    assert not found, "development history outside CHANGELOG.md:\n" + "\n".join(found)


@pytest.mark.parametrize(
    "line",
    [
        "measured in sess" + "ion 9 on the AVX2 host",
        "see iss" + "ue 11",
        "this ro" + "und of work",
        "the notes in DES" + "IGN.md",
    ],
)
def test_the_check_finds_history(tmp_path: Path, line: str) -> None:
    """Each pattern catches what it is for (the check itself can fail)."""
    (tmp_path / "notes.md").write_text(f"fine line\n{line}\n")
    assert history_findings(["notes.md"], tmp_path) == [f"notes.md:2: {line}"]


def test_the_check_finds_a_hash_in_a_comment(tmp_path: Path) -> None:
    (tmp_path / "k.cpp").write_text("int x = 0xdeadbeef1;  // fine\n// as of 5996a3f\n")
    found = history_findings(["k.cpp"], tmp_path)
    assert found == ["k.cpp:2: commit hash in a comment: // as of 5996a3f"]


def test_the_check_leaves_product_words_alone(tmp_path: Path) -> None:
    text = (
        "an Open MPI session directory\n"
        "the run may issue a warning\n"
        "round to 3 digits\n"
        "a stop condition\n"
    )
    (tmp_path / "doc.md").write_text(text)
    assert history_findings(["doc.md"], tmp_path) == []
