"""Fixtures shared by the workflow tests: the tiny study (config/test.yaml) run once, and
the order of the test modules, the slowest first."""

from __future__ import annotations

import fcntl
import os
import shutil
from pathlib import Path

import pytest
from workflow_helpers import CONFIGS, run_command_available, snakemake

# Modules first in this order, the slowest first (pytest --durations, two workers on
# 2 cores), the others after them as collected. Under pytest-xdist (scripts/run_tests.sh:
# -n 2 --dist loadfile, each module on one worker) a worker is given the next module once
# at most 2 of its tests are left: longest first, so that no long module starts last while
# the other worker idles. test_slurm.py mostly waits for the cluster and for its local
# reference runs.
FIRST = (
    "test_slurm.py",
    "test_workflow.py",
    "test_mpi.py",
    "test_faults.py",
    "test_runs.py",
    "test_engine_physics.py",
    "test_workflow_code.py",
)


def pytest_collection_modifyitems(items: list[pytest.Item]) -> None:
    def rank(item: pytest.Item) -> int:
        name = item.path.name
        return FIRST.index(name) if name in FIRST else len(FIRST)

    items.sort(key=rank)  # stable: the collected order within a module and after FIRST


def _shared_dir(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A directory of this test session that every pytest-xdist worker shares."""
    base = tmp_path_factory.getbasetemp()
    return base.parent if os.environ.get("PYTEST_XDIST_WORKER") else base


@pytest.fixture(scope="session")
def tiny_study(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """The tiny study run end to end: snakemake --cores 2 on config/test.yaml; once per
    session, whichever worker asks first (the others wait for it, then use its files)."""
    workdir = _shared_dir(tmp_path_factory) / "tiny_study"
    with open(f"{workdir}.lock", "w") as lock:
        fcntl.flock(lock, fcntl.LOCK_EX)
        done = Path(f"{workdir}.done")
        if not done.exists():
            assert run_command_available(), "spinodal run must be installed for the workflow test"
            shutil.rmtree(workdir, ignore_errors=True)
            workdir.mkdir()
            proc = snakemake(workdir, CONFIGS / "test.yaml", "--cores", "2", timeout=900)
            assert proc.returncode == 0, proc.stdout[-5000:] + proc.stderr[-5000:]
            done.touch()
    return workdir
