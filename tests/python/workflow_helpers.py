"""Running the workflow from the tests: Snakemake with this interpreter and package, the
job counts of a dry run, and a copy of the checkout whose code a test may edit."""

from __future__ import annotations

import os
import re
import shutil
import subprocess
import sys
from pathlib import Path

import spinodal
from spinodal.engine import identity

REPO = Path(__file__).resolve().parents[2]
SNAKEFILE = REPO / "workflow" / "Snakefile"
CONFIGS = REPO / "config"


def env() -> dict[str, str]:
    """Jobs use this interpreter and this copy of the package."""
    env = dict(os.environ)
    package_root = str(Path(spinodal.__file__).resolve().parent.parent)
    env["PYTHONPATH"] = os.pathsep.join([package_root, env.get("PYTHONPATH", "")]).rstrip(
        os.pathsep
    )
    env["PATH"] = os.pathsep.join([str(Path(sys.executable).parent), env.get("PATH", "")])
    return env


def snakemake(
    workdir: Path,
    configfile: Path,
    *args: str,
    timeout: float = 600,
    snakefile: Path = SNAKEFILE,
    environment: dict[str, str] | None = None,
) -> subprocess.CompletedProcess[str]:
    """Snakemake on ``snakefile`` in ``workdir`` (jobs in ``environment``, default env())."""
    cmd = [
        sys.executable,
        "-m",
        "snakemake",
        "--snakefile",
        str(snakefile),
        "--directory",
        str(workdir),
        "--configfile",
        str(configfile),
        *args,
    ]
    return subprocess.run(  # noqa: S603 (fixed arguments)
        cmd,
        cwd=workdir,
        env=environment or env(),
        capture_output=True,
        text=True,
        timeout=timeout,
    )


def job_counts(workdir: Path, configfile: Path, *targets: str, **kwargs: object) -> dict[str, int]:
    """Job counts per rule of a dry run (the 'Job stats' table) of the targets; ``kwargs``
    go to :func:`snakemake`."""
    proc = snakemake(workdir, configfile, "--dry-run", *targets, "--quiet", "rules", **kwargs)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    text = proc.stdout + proc.stderr
    if "Nothing to be done" in text:
        return {}
    block = text.split("Job stats:")[1]
    counts = {}
    for line in block.splitlines()[3:]:
        match = re.fullmatch(r"(\S+)\s+(\d+)", line.strip())
        if not match:
            break
        counts[match.group(1)] = int(match.group(2))
    return counts


def checkout_copy(root: Path) -> tuple[Path, dict[str, str]]:
    """A copy of the checkout's workflow, configs, package and engine sources at ``root``,
    and the environment whose ``python`` runs the copy's package (with the installed
    compiled engine): a test may edit the copy's code and see what the workflow does.

    The jobs' ``python`` is a wrapper that runs this interpreter with ``-S``: without the
    site module the editable install's import hook stays out, and PYTHONPATH holds the
    copy's package, then the environment's site-packages.
    """
    ignore = shutil.ignore_patterns("__pycache__", "*.pyc")
    for part in ("workflow", "config"):
        shutil.copytree(REPO / part, root / part, ignore=ignore)
    shutil.copytree(REPO / "python" / "spinodal", root / "python" / "spinodal", ignore=ignore)
    for rel in identity.source_files(REPO):
        (root / rel).parent.mkdir(parents=True, exist_ok=True)
        shutil.copyfile(REPO / rel, root / rel)
    from spinodal import _engine

    shutil.copy2(_engine.__file__, root / "python" / "spinodal" / Path(_engine.__file__).name)
    bin_dir = root / "bin"
    bin_dir.mkdir()
    wrapper = bin_dir / "python"
    wrapper.write_text(f'#!/bin/sh\nexec "{sys.executable}" -S "$@"\n')
    wrapper.chmod(0o755)
    environment = dict(os.environ)
    site_packages = [p for p in sys.path if Path(p).name in ("site-packages", "dist-packages")]
    environment["PYTHONPATH"] = os.pathsep.join([str(root / "python"), *site_packages])
    environment["PATH"] = os.pathsep.join([str(bin_dir), str(Path(sys.executable).parent),
                                           environment.get("PATH", "")])  # fmt: skip
    return root, environment


def run_command_available() -> bool:
    """Whether ``spinodal run`` starts (the engine is built)."""
    proc = subprocess.run(  # noqa: S603
        [sys.executable, "-m", "spinodal.cli", "run", "--help"],
        env=env(),
        capture_output=True,
        timeout=60,
        check=False,
    )
    return proc.returncode == 0
