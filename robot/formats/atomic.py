"""Atomic file writes: a crash or a full disk never leaves a half-written file in place.

The one writer every save goes through.  It writes through a symbolic link to the file it points
to (the link stays a link), keeps an existing file's permission bits, and gives a new file the
permissions the umask allows (as ``open`` would), not mkstemp's 0600.  It never replaces what is
not a regular file (a device, a pipe: OSError).  Every OSError it raises names a file (a full
disk's ``No space left on device`` the file being written).
"""

from __future__ import annotations

import os
import stat
import tempfile
from pathlib import Path

from robot.formats.regular_files import refuse_irregular


def current_umask() -> int:
    """The process umask, read without changing it where the system tells (Linux), else set and restored."""
    try:
        with open("/proc/self/status", encoding="ascii") as status:
            for line in status:
                if line.startswith("Umask:"):
                    return int(line.split()[1], 8)
    except (OSError, ValueError):
        pass
    mask = os.umask(0o022)
    os.umask(mask)
    return mask


def write_atomic(path: str | Path, data: str | bytes) -> None:
    """Write ``data`` to ``path`` through a temporary file in the target's folder, fsync, rename."""
    payload = data.encode("utf-8") if isinstance(data, str) else data
    target = Path(os.path.realpath(path))  # through symlinks (also dangling ones) to the real file
    directory = target.parent
    try:
        info = os.stat(target)
    except FileNotFoundError:
        mode = 0o666 & ~current_umask()
    else:
        refuse_irregular(info.st_mode, target)  # a device or a pipe the rename would destroy, or a folder
        mode = stat.S_IMODE(info.st_mode)
    fd, tmp_name = tempfile.mkstemp(prefix=f".{target.name}.", suffix=".tmp", dir=directory)
    try:
        with os.fdopen(fd, "wb") as tmp:
            os.fchmod(tmp.fileno(), mode)
            tmp.write(payload)
            tmp.flush()
            os.fsync(tmp.fileno())
        os.replace(tmp_name, target)
    except OSError as exc:
        Path(tmp_name).unlink(missing_ok=True)
        if exc.filename is not None or exc.errno is None:
            raise
        # a write or fsync to a full disk says only "No space left on device": name the file
        raise OSError(exc.errno, exc.strerror or str(exc), str(path)) from None
    except BaseException:
        Path(tmp_name).unlink(missing_ok=True)
        raise
    try:
        dir_fd = os.open(directory, os.O_RDONLY)
    except OSError:  # some platforms cannot open folders; the rename is still atomic
        return
    try:
        os.fsync(dir_fd)
    finally:
        os.close(dir_fd)
