"""The engine's identity: which sources, commit, compiler and flags built the installed engine.

Every build hashes the engine's sources (``cmake/engine_identity.cmake``) and compiles the
hash and the git commit of the checkout into the module; :func:`engine_identity` reads
them back, with the compiler and flags. ``id``, a short hash of the source hash, compiler
and flags, is what results are keyed on: run files and ``study.nc`` record it
(``engine_id``), the workflow reruns a simulation made with another one, the reduction
refuses to mix them and a checkpoint of another engine is not resumed. The git commit is
recorded too, but does not take part: a commit that leaves the engine's sources alone
makes the same engine.

:func:`source_hash` hashes a checkout's sources exactly as the build does, so the set-up
(``scripts/bootstrap.sh``) and the workflow can tell cheaply whether the installed engine
was built from the sources in front of them::

    python -m spinodal.identity                    # the installed engine's identity (JSON)
    python -m spinodal.identity --source ROOT      # ... exit 1 if ROOT's sources differ
    python -m spinodal.identity --check-install ROOT   # exit 1 if a reinstall is needed
"""

from __future__ import annotations

import argparse
import filecmp
import functools
import hashlib
import json
import sys
from collections.abc import Mapping
from pathlib import Path

#: Identity fields that make two engines different (the git commit does not).
ENGINE_FIELDS = ("source_hash", "compiler", "flags")

# The engine's source files; keep in step with cmake/engine_identity.cmake.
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


def source_hash(root: str | Path) -> str:
    """SHA-256 of the engine's sources in checkout ``root``, as the build computes it."""
    root = Path(root)
    lines = []
    for rel in source_files(root):
        digest = hashlib.sha256((root / rel).read_bytes()).hexdigest()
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


def stale_package(root: str | Path) -> list[str]:
    """Files of the package in ``root`` (python/spinodal) that differ from the installed ones."""
    import spinodal

    src = Path(root) / "python" / "spinodal"
    installed = Path(spinodal.__file__).resolve().parent
    if installed == src.resolve():
        return []

    def files(base: Path) -> set[str]:
        return {
            p.relative_to(base).as_posix()
            for p in base.rglob("*")
            if p.is_file() and "__pycache__" not in p.parts and p.suffix not in (".so", ".pyd")
        }

    ours, theirs = files(src), files(installed)
    changed = [f for f in sorted(ours & theirs) if not filecmp.cmp(src / f, installed / f, False)]
    return sorted(set(changed) | (ours ^ theirs))


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(
        prog="python -m spinodal.identity", description="the installed engine's identity"
    )
    parser.add_argument("--source", type=Path, help="exit 1 if this checkout's sources differ")
    parser.add_argument(
        "--check-install", type=Path, help="exit 1 if this checkout needs a reinstall"
    )
    args = parser.parse_args(argv)
    identity = engine_identity()
    status = 0
    if args.source is not None and (why := stale_engine(args.source)):
        print(why, file=sys.stderr)
        status = 1
    if args.check_install is not None:
        reasons = []
        if why := stale_engine(args.check_install):
            reasons.append(why)
        if changed := stale_package(args.check_install):
            reasons.append("package files changed: " + ", ".join(changed[:5]))
        for why in reasons:
            print(why, file=sys.stderr)
        status = status or int(bool(reasons))
    print(json.dumps(identity, sort_keys=True))
    return status


if __name__ == "__main__":
    sys.exit(main())
