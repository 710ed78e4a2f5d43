"""The pending-meanings journal: meanings the database refused (a full disk, a file gone
read-only) kept in small files until it takes them.  Qt-free.

Whenever the store's pending list changes it is written again, atomically, as meanings files
(``interpret.meaning_files``, one per user) named ``<database name>.pending-<key>-<n>.json``, where
``key`` is made from the database's absolute path.  They go to the first of these folders that
takes them: the database's own folder, the system's temporary folder, the home folder (a full
disk usually fills one file system only).  When nothing is pending the files are removed.  Opening
the database adds the meanings of every such file found in those folders (one transaction per
file, all or nothing) and removes the file; one that cannot be read is left in place and reported.
"""

from __future__ import annotations

import hashlib
import os
import tempfile
from collections.abc import Callable
from contextlib import suppress
from pathlib import Path


def journal_folders(database: Path) -> list[Path]:
    """Where a journal is written, in the order tried."""
    folders = [database.parent, Path(tempfile.gettempdir()), Path.home()]
    out: list[Path] = []
    for folder in folders:
        if folder not in out:
            out.append(folder)
    return out


def journal_prefix(database: Path) -> str:
    key = hashlib.sha256(str(database.absolute()).encode("utf-8", "surrogatepass")).hexdigest()[:12]
    return f"{database.name}.pending-{key}-"


def journal_files(database: Path) -> list[Path]:
    """The journal files of ``database`` found in any of its folders, oldest first."""
    prefix = journal_prefix(database)
    found = []
    for folder in journal_folders(database):
        try:
            names = os.listdir(folder)
        except OSError:
            continue
        found += [folder / name for name in names if name.startswith(prefix) and name.endswith(".json")]
    return sorted(found, key=lambda path: (_mtime(path), str(path)))


def _mtime(path: Path) -> float:
    try:
        return path.stat().st_mtime
    except OSError:
        return 0.0


def write_journal(database: Path, pending: list[tuple[str, object]], written: list[Path],
                  write: Callable[[Path, str, list], object]) -> list[Path]:
    """Write ``pending`` as the journal of ``database`` with ``write(path, user, examples)`` (an
    atomic write), replacing the files of the last write (``written``); returns the files now
    holding them.  OSError saying why each folder refused when none took them."""
    by_user: dict[str, list] = {}
    for user, example in pending:
        by_user.setdefault(user, []).append(example)
    prefix = journal_prefix(database)
    problems: list[str] = []
    files: list[Path] = []
    if by_user:
        for folder in journal_folders(database):
            files = []
            try:
                for k, (user, examples) in enumerate(by_user.items()):
                    target = folder / f"{prefix}{os.getpid()}-{k}.json"
                    write(target, user, examples)
                    files.append(target)
                break
            except OSError as exc:
                problems.append(f"{folder}: {exc.strerror or exc}")
                for partial in files:
                    _remove(partial)
                files = []
        else:
            raise OSError(f"no folder could take the journal ({'; '.join(problems)})")
    for old in written:
        if old not in files:
            _remove(old)
    return files


def _remove(path: Path) -> None:
    with suppress(OSError):
        path.unlink()
