"""The command line: ``spinodal glass``, ``spinodal run``, ``spinodal bench`` and the study
commands (``reduce``, ``figure``, ``table``, from :mod:`spinodal.cli.study`).

Every command checks its input before doing any work and exits with status 2 and a
message naming the bad parameter; a run stopped by a signal exits with 128 + the signal
number after writing its checkpoint, a numerical failure with status 3.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path


def _glass(args: argparse.Namespace) -> int:
    from spinodal.ic.files import write_initial_conditions
    from spinodal.ic.glass import make_glass
    from spinodal.run.outputs import check_writable

    check_writable(args.out)  # before the relaxation, not after it
    try:
        result = make_glass(
            args.n,
            args.seed,
            n_ngb=args.n_ngb,
            rho0=args.rho0,
            temperature=args.temperature,
            box_length=args.box_length,
            threads=args.threads,
            progress=args.verbose,
        )
    except _engine_error() as err:
        print(f"[glass] failed: {err}", file=sys.stderr)
        return 3
    write_initial_conditions(args.out, result.ic)
    print(
        f"[glass] {args.out}: N = {args.n}, L = {args.box_length:g}, N_ngb = {args.n_ngb}, "
        f"seed = {args.seed}, "
        f"sigma_rho = {result.sigma_rho:.3e} ({result.sigma_rho / args.rho0:.2e} relative), "
        f"{result.wall_time_s:.1f} s",
        file=sys.stderr,
    )
    return 0


def _engine_error() -> type[Exception]:
    from spinodal.engine.params import NumericalError

    return NumericalError


def _run(args: argparse.Namespace) -> int:
    from spinodal.engine.params import NumericalError
    from spinodal.run.driver import Run, RunInterrupted

    runner = Run(args.config, args.ic, args.out, threads=args.threads, restart=args.restart)
    try:
        runner.execute()
    except RunInterrupted as stop:
        print(f"[run] {stop}", file=sys.stderr)
        return 128 + stop.signum
    except NumericalError as err:
        print(f"[run] failed: {err}", file=sys.stderr)
        _abort_other_ranks(3)
        return 3
    except BaseException:
        _abort_other_ranks(1, traceback=True)
        raise
    return 0


def _abort_other_ranks(code: int, traceback: bool = False) -> None:
    """Across MPI ranks, a failure on one rank ends the job (spinodal.engine.mpi): the other ranks
    would otherwise wait for this one forever."""
    from spinodal.engine import mpi
    from spinodal.engine.params import abort_mpi

    if not mpi.distributed():
        return
    if traceback:
        import traceback as tb

        tb.print_exc()
    sys.stderr.flush()
    abort_mpi(code)


def version_text() -> str:
    """The package version and the installed engine's identity (spinodal.engine.identity)."""
    from spinodal._version import __version__

    lines = [f"spinodal {__version__}"]
    try:
        from spinodal.engine.identity import engine_identity, stale_engine

        info = engine_identity()
    except ImportError as err:  # the pure-Python parts work without the engine
        return "\n".join([*lines, f"engine: not available ({err})"])
    for key in ("id", "source_hash", "git_commit", "compiler", "flags", "source_dir"):
        lines.append(f"engine {key}: {info.get(key, 'unknown').strip()}")
    # The usual surprise: a checkout edited or pulled after the last build.
    source = Path(info.get("source_dir", ""))
    if (source / "cmake" / "engine_identity.cmake").is_file() and (why := stale_engine(source)):
        lines.append(f"warning: {why}; run scripts/bootstrap.sh")
    return "\n".join(lines)


class _VersionAction(argparse.Action):
    """--version: the identity is read only when asked for (it imports the engine)."""

    def __call__(self, parser: argparse.ArgumentParser, *args: object) -> None:
        print(version_text())
        parser.exit()


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="spinodal", description="SPH spinodal decomposition (Puetz & Nielaba 2016)"
    )
    parser.add_argument(
        "--version",
        action=_VersionAction,
        nargs=0,
        default=argparse.SUPPRESS,
        help="print the package version and the engine's identity",
    )
    sub = parser.add_subparsers(dest="command", required=True)

    g = sub.add_parser("glass", help="make a relaxed glass initial condition")
    g.add_argument("--n", type=int, required=True, help="number of particles")
    g.add_argument("--seed", type=int, required=True, help="random seed")
    g.add_argument("--out", type=Path, required=True, help="output .nc file")
    g.add_argument("--n-ngb", type=int, default=250, help="neighbour number (default 250)")
    g.add_argument("--rho0", type=float, default=0.5, help="mean density (default 0.5)")
    g.add_argument("--temperature", type=float, default=1.5, help="relaxation T (default 1.5)")
    g.add_argument(
        "--box-length", type=float, default=1.0, help="edge L of the periodic cube (default 1)"
    )
    g.add_argument("--threads", type=int, default=0, help="OpenMP threads (0: all cores)")
    g.add_argument("--verbose", action="store_true", help="print the relaxation history")
    g.set_defaults(func=_glass)

    r = sub.add_parser("run", help="run one scene from a YAML configuration")
    r.add_argument("config", type=Path, help="run configuration (YAML, see docs/config.md)")
    r.add_argument("--ic", type=Path, required=True, help="initial-condition file (.nc)")
    r.add_argument("--out", type=Path, required=True, help="run file to write (.nc)")
    r.add_argument("--threads", type=int, default=None, help="override the config's threads")
    r.add_argument(
        "--restart",
        action="store_true",
        help="start afresh, ignoring a checkpoint (one of another config, IC or engine is "
        "refused otherwise)",
    )
    r.set_defaults(func=_run)

    try:  # the benchmark suite needs the compiled engine
        from spinodal.benchmarks.cli import register as register_bench
    except ImportError:  # pragma: no cover - no engine, no benchmarks
        register_bench = None
    if register_bench is not None:
        register_bench(sub)

    try:
        from spinodal.cli import study as cli_study
    except ImportError:  # pragma: no cover - the study commands are optional
        cli_study = None
    if cli_study is not None:
        cli_study.register(sub)
    return parser


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return int(args.func(args))
    except (ValueError, OSError) as err:
        # Bad input (config, IC, parameters): one clear message, nothing computed.
        print(f"spinodal {args.command}: error: {err}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
