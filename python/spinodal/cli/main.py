"""The command line: ``spinodal glass``, ``spinodal run``, ``spinodal bench`` and the study
commands (``reduce``, ``figure``, ``table``, from :mod:`spinodal.cli_study`).

Every command checks its input before doing any work and exits with status 2 and a
message naming the bad parameter; a run stopped by a signal exits with 128 + the signal
number after writing its checkpoint, a numerical failure with status 3.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path


def _glass(args: argparse.Namespace) -> int:
    from spinodal.glass import make_glass
    from spinodal.io import write_initial_conditions
    from spinodal.outputs import check_writable

    check_writable(args.out)  # before the relaxation, not after it
    try:
        result = make_glass(
            args.n,
            args.seed,
            n_ngb=args.n_ngb,
            rho0=args.rho0,
            temperature=args.temperature,
            threads=args.threads,
            progress=args.verbose,
        )
    except _engine_error() as err:
        print(f"[glass] failed: {err}", file=sys.stderr)
        return 3
    write_initial_conditions(args.out, result.ic)
    print(
        f"[glass] {args.out}: N = {args.n}, N_ngb = {args.n_ngb}, seed = {args.seed}, "
        f"sigma_rho = {result.sigma_rho:.3e} ({result.sigma_rho / args.rho0:.2e} relative), "
        f"{result.wall_time_s:.1f} s",
        file=sys.stderr,
    )
    return 0


def _engine_error() -> type[Exception]:
    from spinodal.engine import NumericalError

    return NumericalError


def _run(args: argparse.Namespace) -> int:
    from spinodal.engine import NumericalError
    from spinodal.run import Run, RunInterrupted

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
    """Across MPI ranks, a failure on one rank ends the job (spinodal.mpi): the other ranks
    would otherwise wait for this one forever."""
    from spinodal import _engine, mpi

    if not mpi.distributed():
        return
    if traceback:
        import traceback as tb

        tb.print_exc()
    sys.stderr.flush()
    _engine.abort_mpi(code)


def _bench(args: argparse.Namespace) -> int:
    from spinodal import bench_mpi, mpi
    from spinodal.bench import bench, bench_initial_conditions

    if args.ranks < 1:
        raise ValueError(f"ranks: must be >= 1 (got {args.ranks})")
    if args.ranks > 1 and not mpi.distributed():
        # The cached particles first (one writer), then the MPI job (spinodal.bench_mpi).
        bench_initial_conditions(
            args.n, args.ngb, args.seed, args.threads, args.lattice, args.tile, args.state
        )
        return bench_mpi.launch(args.ranks, args.threads, sys.argv[sys.argv.index("bench") + 1 :])
    result = bench(
        n=args.n,
        n_ngb=args.ngb,
        threads=args.threads,
        steps=args.steps,
        physics=args.physics,
        seed=args.seed,
        lattice=args.lattice,
        tile=args.tile,
        state=args.state,
        dt_max=args.dt_max,
        conduction=args.conduction,
        ranks=args.ranks,
    )
    if result is not None:  # rank 0 of an MPI job, or a serial benchmark
        print(json.dumps(result))
    return 0


def version_text() -> str:
    """The package version and the installed engine's identity (spinodal.identity)."""
    from spinodal import __version__

    lines = [f"spinodal {__version__}"]
    try:
        from spinodal.identity import engine_identity, stale_engine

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

    b = sub.add_parser("bench", help="cost per particle-step of the engine (one JSON line)")
    b.add_argument("--n", type=int, default=32768)
    b.add_argument("--ngb", type=int, default=250)
    b.add_argument("--threads", type=int, default=1)
    b.add_argument("--steps", type=int, default=20)
    b.add_argument(
        "--ranks",
        type=int,
        default=1,
        help="MPI ranks of one run (started with mpirun; docs/mpi.md): adds communication, "
        "halo volume and imbalance to the record",
    )
    b.add_argument("--seed", type=int, default=1)
    b.add_argument(
        "--lattice", action="store_true", help="jittered lattice instead of a glass (large N)"
    )
    b.add_argument(
        "--tile",
        type=int,
        default=1,
        help="large N: tile³ copies of the cached glass (or, with --state demixed, of the "
        "cached demixed state) of N / tile³ particles",
    )
    b.add_argument(
        "--state",
        default="glass",
        choices=["glass", "demixed"],
        help="glass: right after the quench; demixed: the quench run on to half the mass "
        "liquid (made once, cached in results/bench/states)",
    )
    b.add_argument(
        "--dt-max", type=float, default=5e-3, help="largest step (default 5e-3, the study's)"
    )
    b.add_argument(
        "--conduction",
        default="automatic",
        choices=["automatic", "rkl2", "explicit"],
        help="conduction integrator (default automatic: RKL2 where explicit conduction "
        "would limit the step)",
    )
    b.add_argument(
        "--physics",
        default="all",
        choices=[
            "all",
            "no-conduction",
            "no-viscosity",
            "no-thermostat",
            "hydro-only",
            "repulsive-viscosity",
        ],
        help="which modules are on (default all)",
    )
    b.set_defaults(func=_bench)

    try:
        from spinodal import cli_study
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
