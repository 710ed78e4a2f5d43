"""Files read or replaced must be regular files: a FIFO blocks its reader until a writer comes, a
device (/dev/zero, /dev/urandom) never ends, and replacing either by a saved file destroys it.
Qt-free."""

from __future__ import annotations

import errno
import os
import stat
from pathlib import Path

NOT_REGULAR = "not a regular file but a device, a pipe or a socket"


def open_regular(path: str | Path, mode: str = "rb", **options):
    """``open(path, mode, **options)`` for reading, refusing what is not a regular file with an
    OSError (IsADirectoryError for a folder) at once: a FIFO is opened without waiting for a writer."""
    fd = os.open(path, os.O_RDONLY | os.O_NONBLOCK)
    try:
        refuse_irregular(os.fstat(fd).st_mode, path)
        os.set_blocking(fd, True)
        return open(fd, mode, **options)
    except BaseException:
        os.close(fd)
        raise


def refuse_irregular(kind: int, path: str | Path) -> None:
    """For the file type ``kind`` (``st_mode``) of ``path``: IsADirectoryError for a folder, OSError
    for what is neither a folder nor a regular file."""
    if stat.S_ISDIR(kind):
        raise IsADirectoryError(errno.EISDIR, os.strerror(errno.EISDIR), str(path))
    if not stat.S_ISREG(kind):
        raise OSError(errno.EINVAL, NOT_REGULAR, str(path))


def check_regular(path: str | Path) -> None:
    """OSError when ``path`` (through symbolic links) exists and is neither a regular file nor a
    folder: for a path handed to a library that would open it itself (MuJoCo, SQLite)."""
    try:
        kind = os.stat(path).st_mode
    except OSError:  # none there, or not reachable: the caller's own open says so
        return
    if not (stat.S_ISREG(kind) or stat.S_ISDIR(kind)):
        raise OSError(errno.EINVAL, NOT_REGULAR, str(path))
