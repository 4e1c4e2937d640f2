"""Shared by the tests that drive ``spinodal`` as a user does, in a subprocess: start a
command, and stop a run with SIGTERM once it has written a checkpoint."""

from __future__ import annotations

import signal
import subprocess
import sys
import time
from pathlib import Path

from spinodal.run.checkpoint import checkpoint_path


def spinodal_cli(*args: str | Path) -> subprocess.Popen:
    """``python -m spinodal.cli ARGS`` with its output captured as text."""
    return subprocess.Popen(  # noqa: S603
        [sys.executable, "-m", "spinodal.cli", *map(str, args)],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )


def stop_after_checkpoint(proc: subprocess.Popen, out: Path, timeout: float = 60.0) -> str:
    """SIGTERM a running ``spinodal run`` once it has written ``out``'s checkpoint (made
    progress, not finished); asserts it stopped as interrupted and left the checkpoint.
    Returns its stderr."""
    deadline = time.time() + timeout
    while not checkpoint_path(out).exists() and time.time() < deadline:
        time.sleep(0.05)
    proc.send_signal(signal.SIGTERM)
    _, err = proc.communicate(timeout=timeout)
    assert proc.returncode == 128 + signal.SIGTERM, err
    assert checkpoint_path(out).exists()
    return err
