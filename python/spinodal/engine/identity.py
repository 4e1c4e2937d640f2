"""The engine's identity: which sources, commit, compiler and flags built the installed engine.

Every build hashes the engine's sources (``cmake/engine_identity.cmake`` runs this file
with ``--hash-sources``) and compiles the hash and the git commit of the checkout into the
module; :func:`engine_identity` reads
them back, with the compiler and flags. ``id``, a short hash of the source hash, compiler
and flags, is what results are keyed on: run files and ``study.nc`` record it
(``engine_id``), the workflow reruns a simulation made with another one, the reduction
refuses to mix them and a checkpoint of another engine is not resumed. The git commit is
recorded too, but does not take part: a commit that leaves the engine's sources alone
makes the same engine.

The hash is of what makes the engine, not of the files' bytes: comments are removed and
whitespace normalised first (:func:`normalised_source`), so that editing a comment or the
formatting keeps the engine (and every result made with it), while any change to the code
is another engine. :func:`source_hash` is the one implementation, so the set-up
(``scripts/bootstrap.sh``) and the workflow can tell cheaply whether the installed engine
was built from the sources in front of them::

    python -m spinodal.engine.identity                   # the installed engine (JSON)
    python -m spinodal.engine.identity --source ROOT     # ... exit 1 if ROOT's sources differ
    python -m spinodal.engine.identity --check-install ROOT  # exit 1 if a reinstall is needed

This file imports only the standard library at the top, so that the build can run it
before the package is installed.
"""

from __future__ import annotations

import argparse
import functools
import hashlib
import json
import re
import sys
from collections.abc import Mapping
from pathlib import Path

#: Identity fields that make two engines different (the git commit does not).
ENGINE_FIELDS = ("source_hash", "compiler", "flags")

# The engine's source files (the build's identity script takes its hash from here).
_SOURCE_DIRS = ("engine/include", "engine/src", "python/src")
_SOURCE_SUFFIXES = (".hpp", ".h", ".cpp")
_BUILD_FILES = ("CMakeLists.txt", "engine/CMakeLists.txt", "cmake/engine_identity.cmake")


def source_files(root: str | Path) -> list[str]:
    """Relative paths (sorted) of the files that make up the engine module in ``root``."""
    root = Path(root)
    files = set(_BUILD_FILES)
    for d in _SOURCE_DIRS:
        for path in (root / d).rglob("*"):
            if path.suffix in _SOURCE_SUFFIXES and path.is_file():
                files.add(path.relative_to(root).as_posix())
    # Hidden names are editor files (.#x.cpp, .x.cpp.swp), not sources.
    return sorted(f for f in files if not any(p.startswith(".") for p in f.split("/")))


def _strip_c_comments(text: str, literals: list[str]) -> str:
    """C++ source without its comments (``//`` and ``/* */``; each becomes one space), every
    string and character literal (raw strings too) replaced by a placeholder ``\0<k>\0``
    and appended to ``literals`` as it is."""
    out: list[str] = []
    i, n = 0, len(text)

    def literal(stop: int) -> int:
        literals.append(text[i:stop])
        out.append(f"\0{len(literals) - 1}\0")
        return stop

    while i < n:
        c = text[i]
        if text.startswith("//", i):
            i = text.find("\n", i)
            i = n if i < 0 else i
            out.append(" ")
        elif text.startswith("/*", i):
            end = text.find("*/", i + 2)
            i = n if end < 0 else end + 2
            out.append(" ")
        elif c == "R" and text.startswith('"', i + 1) and (i == 0 or not _word(text[i - 1])):
            delim = text[i + 2 : text.find("(", i + 2)]
            end = text.find(f'){delim}"', i)
            i = literal(n if end < 0 else end + len(delim) + 2)
        elif c == '"' or (c == "'" and not (i > 0 and text[i - 1].isalnum())):
            j = i + 1
            while j < n and text[j] != c and text[j] != "\n":
                j += 2 if text[j] == "\\" else 1
            i = literal(j + 1)
        else:
            out.append(c)
            i += 1
    return "".join(out)


def _word(c: str) -> bool:
    return c.isalnum() or c == "_"


def _strip_cmake_comments(text: str) -> str:
    """CMake source without its ``#`` comments (outside quoted arguments)."""
    lines = []
    for line in text.splitlines():
        quoted, kept = False, []
        for k, c in enumerate(line):
            if c == '"' and (k == 0 or line[k - 1] != "\\"):
                quoted = not quoted
            elif c == "#" and not quoted:
                break
            kept.append(c)
        lines.append("".join(kept))
    return "\n".join(lines)


def normalised_source(text: str, cmake: bool = False) -> str:
    """What of a source file makes the engine: the text without comments, every whitespace
    run outside literals as one space. C++ preprocessor lines (``#...``) stay lines of their
    own; every other line break is a space, so re-wrapping or re-indenting a statement
    (clang-format) leaves the text as it is, while any change of a token, literal or
    directive changes it. CMake files lose their ``#`` comments, their layout likewise."""
    if cmake:
        return " ".join(_strip_cmake_comments(text).split())
    literals: list[str] = []
    stripped = _strip_c_comments(text, literals)
    parts: list[str] = []
    for line in stripped.splitlines():
        line = " ".join(line.split())
        if line.startswith("#"):
            parts.append(f"\n{line}\n")
        elif line:
            parts.append(line + " ")
    flat = re.sub(r" *\n+ *", "\n", re.sub(" +", " ", "".join(parts))).strip()
    return re.sub("\0([0-9]+)\0", lambda m: literals[int(m[1])], flat)


def source_hash(root: str | Path) -> str:
    """SHA-256 of the engine's sources in checkout ``root`` without comments and with
    whitespace normalised (:func:`normalised_source`): the hash compiled into the engine
    (cmake/engine_identity.cmake runs this module), so that editing a comment or the
    formatting makes the same engine."""
    root = Path(root)
    lines = []
    for rel in source_files(root):
        text = (root / rel).read_text(encoding="utf-8")
        cmake = rel.endswith((".cmake", "CMakeLists.txt"))
        digest = hashlib.sha256(normalised_source(text, cmake).encode()).hexdigest()
        lines.append(f"{rel} {digest}\n")
    return hashlib.sha256("".join(lines).encode()).hexdigest()


def engine_id(identity: Mapping[str, object]) -> str:
    """The short key of an engine: a hash of its source hash, compiler and flags."""
    text = "\n".join(str(identity.get(k, "")) for k in ENGINE_FIELDS)
    return hashlib.sha256(text.encode()).hexdigest()[:16]


@functools.cache
def engine_identity() -> dict[str, str]:
    """The installed engine: ``id``, ``source_hash``, ``git_commit``, ``compiler``,
    ``flags``, ``openmp`` and ``source_dir`` (the checkout it was built from)."""
    from spinodal import _engine

    info = {k: str(v) for k, v in _engine.build_info().items() if k != "max_threads"}
    info.setdefault("source_hash", "unknown")  # an engine built before identities
    info.setdefault("git_commit", "unknown")
    info["id"] = engine_id(info)
    return info


def differences(recorded: Mapping[str, object], current: Mapping[str, object]) -> list[str]:
    """The engine fields in which two identities differ, as "field: old -> new"."""
    return [
        f"{k}: {recorded.get(k, 'unknown')} -> {current.get(k, 'unknown')}"
        for k in ENGINE_FIELDS
        if str(recorded.get(k, "unknown")) != str(current.get(k, "unknown"))
    ]


def stale_engine(root: str | Path) -> str | None:
    """Why the installed engine does not match the sources of checkout ``root``, or None."""
    have = engine_identity()["source_hash"]
    want = source_hash(root)
    if have == want:
        return None
    return (
        f"the installed engine was built from other sources than those in {root} "
        f"(source hash {have[:12]}, the checkout's {want[:12]})"
    )


def stale_package(root: str | Path) -> str | None:
    """Why the imported package is not the checkout's ``python/spinodal``, or None.

    The package is installed editable (scripts/bootstrap.sh): every job runs the code in
    the checkout, so an edited module takes effect without a reinstall. Another install
    (a copy in site-packages) would run code the checkout no longer holds.
    """
    src = (Path(root) / "python" / "spinodal").resolve()
    here = Path(__file__).resolve().parents[1]  # the package this module is part of
    if here == src:
        return None
    return f"the package is imported from {here}, not from the checkout's {src}"


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(
        prog="python -m spinodal.engine.identity", description="the installed engine's identity"
    )
    parser.add_argument("--source", type=Path, help="exit 1 if this checkout's sources differ")
    parser.add_argument(
        "--check-install", type=Path, help="exit 1 if this checkout needs a reinstall"
    )
    parser.add_argument(
        "--hash-sources",
        type=Path,
        metavar="ROOT",
        help="print the source hash of checkout ROOT and exit (the build runs this file)",
    )
    args = parser.parse_args(argv)
    if args.hash_sources is not None:
        print(source_hash(args.hash_sources))
        return 0
    identity = engine_identity()
    status = 0
    if args.source is not None and (why := stale_engine(args.source)):
        print(why, file=sys.stderr)
        status = 1
    if args.check_install is not None:
        reasons = []
        if why := stale_engine(args.check_install):
            reasons.append(why)
        if why := stale_package(args.check_install):
            reasons.append(why)
        for why in reasons:
            print(why, file=sys.stderr)
        status = status or int(bool(reasons))
    print(json.dumps(identity, sort_keys=True))
    return status


if __name__ == "__main__":
    sys.exit(main())
