"""Atomic output: a file at its final path is always complete.

Every file the package writes (initial conditions, run files, checkpoints, the study,
tables and figures) goes through :func:`atomic_output`.
"""

from __future__ import annotations

import contextlib
import errno
import os
import shutil
from collections.abc import Iterator
from pathlib import Path

__all__ = ["atomic_output"]


@contextlib.contextmanager
def atomic_output(path: str | os.PathLike[str]) -> Iterator[Path]:
    """Yield a temporary path next to ``path``; move it onto ``path`` on success.

    The temporary file ``.NAME.partial-<pid>`` lives in the same directory (created if
    needed), so the final ``os.replace`` is atomic. On success it is fsynced and renamed;
    if the block raises, it is removed and the exception propagates. A run killed
    outright leaves only the hidden ``.partial`` file, never a file at ``path``.

    A failed write (a full disk, a lost mount; the netCDF library reports these as
    ``RuntimeError: NetCDF: HDF error``) becomes an ``OSError`` naming ``path`` and
    saying that it is unchanged.
    """
    final = Path(path)
    final.parent.mkdir(parents=True, exist_ok=True)
    tmp = final.with_name(f".{final.name}.partial-{os.getpid()}")
    tmp.unlink(missing_ok=True)
    try:
        yield tmp
        if not tmp.exists():
            raise FileNotFoundError(f"{tmp}: the block wrote nothing to the temporary path")
        with open(tmp, "rb") as fh:
            os.fsync(fh.fileno())
        os.replace(tmp, final)
    except (OSError, RuntimeError) as exc:
        failure = _write_failure(exc, final)
        tmp.unlink(missing_ok=True)
        if failure is None:
            raise
        raise failure from exc
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise
    _fsync_directory(final.parent)


_WRITE_ERRNOS = (errno.ENOSPC, errno.EDQUOT, errno.EIO, errno.EROFS, errno.EFBIG)


def _write_failure(exc: BaseException, final: Path) -> OSError | None:
    """A clear OSError for a failed write of ``final``; None for other errors."""
    if isinstance(exc, RuntimeError) and not str(exc).startswith("NetCDF:"):
        return None  # not an I/O failure: let it through as it is
    if isinstance(exc, OSError) and exc.errno not in _WRITE_ERRNOS:
        return None  # e.g. a block that wrote nothing: its own message is clearer
    try:
        free = shutil.disk_usage(final.parent).free  # before the partial file goes
    except OSError:
        free = -1
    full = getattr(exc, "errno", None) in (errno.ENOSPC, errno.EDQUOT) or 0 <= free < 1 << 20
    reason = "no space left on the device" if full else str(getattr(exc, "strerror", None) or exc)
    failure = OSError(
        f"{final}: writing failed ({reason}; {max(free, 0) / 1e6:.1f} MB free in "
        f"{final.parent}); {final} is unchanged"
    )
    failure.errno = errno.ENOSPC if full else getattr(exc, "errno", None) or errno.EIO
    return failure


def _fsync_directory(directory: Path) -> None:
    """Make a rename durable; best effort (not every system allows it)."""
    try:
        fd = os.open(directory, os.O_RDONLY)
    except OSError:
        return
    try:
        os.fsync(fd)
    except OSError:
        pass
    finally:
        os.close(fd)
