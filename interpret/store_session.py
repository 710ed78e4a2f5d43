"""The session file: what is taught into a store in memory (the database could not be used) is
written to a meanings file as it is taught, so that it outlives the session.  Qt-free.

When ``MeaningStore.open_or_memory`` falls back to memory, every example then added is appended to
a JSON meanings file (``interpret.meaning_files``, the format ``import_user`` reads), one file per
user, named ``<database name>.session-<time>-<process id>.json`` (``-<k>`` added for the k-th user
taught, from the second on).  The file is written again, atomically, after each example, so a
crash loses nothing already taught; each example is formatted once.  It goes to the first folder
that takes it: the data folder (the database's own), else the home folder, else the temporary
folder (emptied at the next start of many systems).  Nothing removes it: the user imports it
(Users → Import meanings) once the database works again.
"""

from __future__ import annotations

import os
import tempfile
import time
from dataclasses import dataclass, field
from pathlib import Path

from interpret.meaning_files import example_line, json_text
from interpret.taught_example import Example
from robot.formats.atomic import write_atomic


def session_folders(database: Path) -> list[Path]:
    """Where session files go, in the order tried."""
    out: list[Path] = []
    for folder in (database.parent, Path.home(), Path(tempfile.gettempdir())):
        if folder not in out:
            out.append(folder)
    return out


@dataclass
class _UserFile:
    """One user's taught examples (as JSON lines) and the file holding them, once written."""

    name: str  # the file name
    lines: list[str] = field(default_factory=list)
    robots: dict[str, tuple[list[str], list[str]]] = field(default_factory=dict)
    path: Path | None = None
    written: bool = False  # the file holds every line


class SessionFile:
    """The meanings taught in this session, each user's in a meanings file of their own.

    ``files`` are the files written; ``problem`` says why the last write found no folder (None
    when it did): those examples are then in memory only, and written with the next one.
    """

    def __init__(self, database: Path, stamp: str | None = None):
        self.database = Path(database)
        stamp = stamp or time.strftime("%Y%m%d-%H%M%S")
        self._base = f"{self.database.name}.session-{stamp}-{os.getpid()}"
        self._users: dict[str, _UserFile] = {}
        self.problem: str | None = None

    def planned(self) -> Path:
        """Where the first user's file will be written: the first folder that can be written now."""
        folders = session_folders(self.database)
        folder = next((f for f in folders if os.access(f, os.W_OK | os.X_OK)), folders[0])
        return folder / f"{self._base}.json"

    @property
    def files(self) -> list[Path]:
        return [user.path for user in self._users.values() if user.path is not None]

    def count(self) -> int:
        """The examples taught this session."""
        return sum(len(user.lines) for user in self._users.values())

    def add(self, user: str, example: Example, names: tuple[list[str], list[str]] | None) -> None:
        """Add ``example`` of ``user`` and write their file again (``names``: the joint and sensor
        names of its robot, when known).  A write that no folder takes is kept in ``problem``,
        never raised: the example is in the store already."""
        entry = self._users.get(user)
        if entry is None:
            k = len(self._users) + 1
            entry = self._users[user] = _UserFile(f"{self._base}.json" if k == 1 else f"{self._base}-{k}.json")
        entry.lines.append(example_line(example))
        if names is not None:
            entry.robots[example.robot] = names
        entry.written = False
        self._write(user, entry)

    def flush(self) -> None:
        """Write again the files whose last write failed."""
        for user, entry in self._users.items():
            if not entry.written:
                self._write(user, entry)

    def _write(self, user: str, entry: _UserFile) -> None:
        text = json_text(user, entry.lines, entry.robots)
        folders = session_folders(self.database)
        if entry.path is not None:  # where it went before first: one file per user
            folders.remove(entry.path.parent)
            folders.insert(0, entry.path.parent)
        problems = []
        for folder in folders:
            target = folder / entry.name
            try:
                write_atomic(target, text)
            except OSError as exc:
                problems.append(f"{folder}: {exc.strerror or exc}")
                continue
            if entry.path is not None and entry.path != target:  # the old folder refused: one copy only
                entry.path.unlink(missing_ok=True)
            entry.path, entry.written = target, True
            self.problem = None
            return
        self.problem = f"no folder could take the session file ({'; '.join(problems)})"

    def note(self) -> str:
        """Where this session's meanings are, in a few words for a message."""
        if self.problem:
            return f"the meanings taught in this session are in memory only ({self.problem}): export them"
        files = self.files
        where = ", ".join(map(str, files)) if files else str(self.planned())
        return (f"the meanings taught in this session are written to {where} as they are taught: import "
                "them (Users → Import meanings) once the database works again")
