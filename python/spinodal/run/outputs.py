"""Guarding a run's output path: writable before any work, one writer at a time.

- :func:`check_writable`: the output directory exists (or can be made) and a file can be
  created in it. Tried for real (a probe file), since permission bits say nothing on a
  read-only mount or for root.
- :func:`exclusive_output`: an exclusive ``fcntl.flock`` on ``RUN.nc.lock`` for the
  whole run, so a second process given the same output refuses at once instead of
  interleaving its checkpoints and run file with the first one's. The kernel releases a
  flock when its holder dies, even by SIGKILL, so a stale lock file never blocks a rerun;
  the file is removed on a normal exit.
- :func:`remove_stale_partials`: under the lock, the ``.partial`` files that a killed
  writer of this output left behind (see :func:`spinodal.io.atomic_output`).
"""

from __future__ import annotations

import contextlib
import errno
import fcntl
import os
import socket
from collections.abc import Iterator
from pathlib import Path

__all__ = ["OutputBusy", "check_writable", "exclusive_output", "lock_path", "remove_stale_partials"]


class OutputBusy(OSError):
    """Another live process holds the lock of the same output."""


def lock_path(out: Path) -> Path:
    """The lock file of run file ``out``."""
    return out.with_name(out.name + ".lock")


def check_writable(out: Path) -> None:
    """Refuse an output whose directory cannot be made or written (OSError naming it)."""
    directory = out.parent
    try:
        directory.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise _refusal(exc, f"{out}: cannot create the output directory {directory}") from None
    if out.is_dir():
        raise IsADirectoryError(f"{out}: the output path is a directory")
    probe = directory / f".{out.name}.probe-{os.getpid()}"
    try:
        probe.open("wb").close()
        probe.unlink()
    except OSError as exc:
        raise _refusal(exc, f"{out}: the output directory {directory} is not writable") from None


def _refusal(exc: OSError, text: str) -> OSError:
    err = OSError(f"{text} ({exc.strerror or exc})")
    err.errno = exc.errno
    return err


@contextlib.contextmanager
def exclusive_output(out: Path) -> Iterator[None]:
    """Hold the lock of ``out`` for the block; OutputBusy if another process holds it."""
    lock = lock_path(out)
    while True:
        fd = os.open(lock, os.O_RDWR | os.O_CREAT, 0o644)
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError as exc:
            holder = os.pread(fd, 200, 0).decode(errors="replace").strip() or "unknown"
            os.close(fd)
            if exc.errno not in (errno.EAGAIN, errno.EACCES):
                raise
            raise OutputBusy(
                f"{out}: another process is writing this output ({holder}; lock {lock}); "
                "refusing to start a second one"
            ) from None
        # A holder that just finished removes the file: if ours is no longer the one at
        # the path, a third process may lock a new file there, so start over.
        try:
            current = os.stat(lock)
            ours = os.fstat(fd)
            if (current.st_dev, current.st_ino) == (ours.st_dev, ours.st_ino):
                break
        except FileNotFoundError:
            pass
        os.close(fd)
    try:
        os.ftruncate(fd, 0)
        os.pwrite(fd, f"pid {os.getpid()} on {socket.gethostname()}\n".encode(), 0)
        yield
    finally:
        # Removed while still locked, so nobody can lock the file being removed.
        with contextlib.suppress(FileNotFoundError):
            os.unlink(lock)
        os.close(fd)


def remove_stale_partials(out: Path) -> list[Path]:
    """Remove the temporary files of earlier, killed writers of ``out`` (hold the lock).

    Those are ``.RUN.nc.partial-<pid>`` and ``.RUN.nc.checkpoint.npz.partial-<pid>``
    (:func:`spinodal.io.atomic_output`); no reader ever takes them for the real files,
    they only take space. Returns the files removed.
    """
    removed = []
    for pattern in (f".{out.name}.partial-*", f".{out.name}.checkpoint.npz.partial-*"):
        for path in out.parent.glob(pattern):
            with contextlib.suppress(FileNotFoundError):
                path.unlink()
                removed.append(path)
    return removed
