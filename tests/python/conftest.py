"""Fixtures shared by the workflow tests: the tiny study (config/test.yaml) run once."""

from __future__ import annotations

from pathlib import Path

import pytest
from workflow_helpers import CONFIGS, run_command_available, snakemake


@pytest.fixture(scope="session")
def tiny_study(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """The tiny study run end to end: snakemake --cores 2 on config/test.yaml."""
    assert run_command_available(), "spinodal run must be installed for the workflow test"
    workdir = tmp_path_factory.mktemp("tiny_study")
    proc = snakemake(workdir, CONFIGS / "test.yaml", "--cores", "2", timeout=900)
    assert proc.returncode == 0, proc.stdout[-5000:] + proc.stderr[-5000:]
    return workdir
