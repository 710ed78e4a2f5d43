"""Recovering a damaged meaning database into a new file.  Qt-free.

``PRAGMA integrity_check`` finds damage that ``quick_check`` does not (a row missing from an
index); SQLite would go on writing such a file.  Recovery reads every row it still can from the
tables themselves (``NOT INDEXED``, so a damaged index does not matter), in chunks of row ids and,
where a chunk fails, row by row; it writes them into a new database of the current schema beside
the damaged one, checks that, and only then puts it in place.  Each row keeps its CRC-32 (version
8), so one whose values were damaged is still reported when it is read.  The damaged file is never
changed: it stays beside, renamed ``<name>.damaged-<time>`` (with its write-ahead log, if any).  The
packs (a cache) are not copied.
"""

from __future__ import annotations

import os
import sqlite3
import time
from dataclasses import dataclass
from pathlib import Path
from urllib.parse import quote

from interpret.store_schema import migrate

CHUNK_ROWS = 500
MAX_PROBES = 200_000  # row-by-row reads of a damaged table before the rest is given up
TABLES = {  # table: the columns copied, in order
    "users": ("id", "name", "created"),
    "robots": ("name", "joints", "sensors"),
    "examples": ("id", "user_id", "robot", "motion", "keyframe_time_s", "touch", "context", "delta", "created",
                 "crc"),
}
OPTIONAL = {"crc"}  # columns of later versions: a file without them is read without them (None)


@dataclass(frozen=True)
class Recovery:
    """What a recovery copied and where the files are now."""

    path: Path  # the new, sound database (at the damaged one's place)
    damaged: Path  # the damaged file, kept
    users: int
    examples: int
    unreadable: int  # rows (or chunks of rows whose ids could not be listed) that could not be read

    def describe(self) -> str:
        lost = f"; {self.unreadable} damaged rows could not be read" if self.unreadable else ""
        return (f"{self.examples} meanings of {self.users} users were recovered into a new {self.path.name}"
                f"{lost}; the damaged file is kept as {self.damaged}")


def _rows(db: sqlite3.Connection, table: str, columns: tuple[str, ...]) -> tuple[list[tuple], int]:
    """Every readable row of ``table`` (rowid order) and how many row reads failed."""
    select = f"SELECT rowid, {', '.join(columns)} FROM {table} NOT INDEXED"
    errors = (sqlite3.DatabaseError, UnicodeDecodeError)
    try:
        return [_keyed(row, columns) for row in db.execute(f"{select} ORDER BY rowid")], 0
    except errors:
        pass
    try:
        start, top = db.execute(f"SELECT min(rowid), max(rowid) FROM {table} NOT INDEXED").fetchone()
    except errors:
        return [], 1
    rows, failed, probes = [], 0, 0
    while start is not None and start <= top and probes < MAX_PROBES:
        try:
            chunk = db.execute(f"{select} WHERE rowid >= ? ORDER BY rowid LIMIT ?", (start, CHUNK_ROWS)).fetchall()
        except errors:  # a damaged page among these: the next CHUNK_ROWS ids one by one
            for rowid in range(start, min(start + CHUNK_ROWS, top + 1)):
                probes += 1
                try:
                    rows += [_keyed(row, columns) for row in db.execute(f"{select} WHERE rowid = ?", (rowid,))]
                except errors:
                    failed += 1
            start += CHUNK_ROWS
            continue
        if not chunk:
            break
        rows += [_keyed(row, columns) for row in chunk]
        start = chunk[-1][0] + 1
    return rows, failed


def _keyed(row: tuple, columns: tuple[str, ...]) -> tuple:
    """A row read as (rowid, *columns) as its columns; an ``id`` read NULL is the rowid (its schema's
    ``id INTEGER PRIMARY KEY`` damaged, the id column is no longer the rowid)."""
    if columns[0] == "id" and row[1] is None:
        return (row[0], *row[2:])
    return row[1:]


def copy_rows(source: Path, target: Path) -> tuple[int, int, int]:
    """Copy the readable rows of ``source`` into the new database ``target``: (users, examples, unreadable)."""
    uri = f"file:{quote(str(source.absolute()))}?mode=ro"
    src = sqlite3.connect(uri, uri=True, isolation_level=None)
    src.text_factory = bytes  # damaged text stays bytes here, decoded leniently below
    dst = sqlite3.connect(target, isolation_level=None)
    try:
        migrate(dst, 0)
        read = {}
        unreadable = 0
        for table, columns in TABLES.items():
            read[table], failed = _rows(src, table, _present(src, table, columns))
            unreadable += failed
        users = {row[0]: row for row in read["users"] if isinstance(row[0], int)}
        names = set()
        dst.execute("BEGIN")
        for row_id, name, created in list(users.values()):
            name = _text(name) or f"recovered user {row_id}"
            if name in names:
                name = f"{name} (recovered {row_id})"
            names.add(name)
            dst.execute("INSERT INTO users(id, name, created) VALUES (?, ?, ?)",
                        (row_id, name, created if isinstance(created, (int, float)) else 0.0))
        for name, joints, sensors in read["robots"]:
            if name is None:
                continue
            dst.execute("INSERT OR REPLACE INTO robots VALUES (?, ?, ?)", (_text(name), _text(joints), _text(sensors)))
        examples = 0
        for row in read["examples"]:
            row_id, user_id, robot, motion, key_t, touch, context, delta, created, crc = (*row, None)[:10]
            if not (isinstance(row_id, int) and isinstance(user_id, int)) or None in (touch, context, delta):
                unreadable += 1  # a damaged row: no owner, or a vector lost
                continue
            if user_id not in users:
                dst.execute("INSERT OR IGNORE INTO users(id, name, created) VALUES (?, ?, 0)",
                            (user_id, f"recovered user {user_id}"))
                users[user_id] = (user_id, None, 0)
            try:
                # the crc as it was: a row whose values no longer match it is reported when it is read
                dst.execute("INSERT INTO examples VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?, ?)",
                            (row_id, user_id, _text(robot), _text(motion), key_t, touch, context, delta,
                             created if isinstance(created, (int, float)) else 0.0,
                             crc if isinstance(crc, int) else None))
            except sqlite3.IntegrityError:  # a row id read twice from damaged pages
                unreadable += 1
                continue
            examples += 1
        dst.execute("COMMIT")
        problems = [row[0] for row in dst.execute("PRAGMA integrity_check(5)")]
        if problems != ["ok"]:
            raise sqlite3.DatabaseError(f"the recovered copy does not check: {'; '.join(problems)}")
        return len(users), examples, unreadable
    finally:
        src.close()
        dst.close()


def _present(db: sqlite3.Connection, table: str, columns: tuple[str, ...]) -> tuple[str, ...]:
    """``columns`` without the OPTIONAL ones ``table`` does not have (a file of an older version, or
    one whose schema is too damaged to tell)."""
    def present(column: str) -> bool:
        try:
            db.execute(f"SELECT {column} FROM {table} NOT INDEXED LIMIT 0").fetchall()
        except (sqlite3.DatabaseError, UnicodeDecodeError):
            return False
        return True

    return tuple(c for c in columns if c not in OPTIONAL or present(c))


def _text(value) -> str:
    if isinstance(value, bytes):
        return value.decode("utf-8", "replace")
    return "" if value is None else str(value)


def recover(path: Path) -> Recovery:
    """Copy what the damaged database at ``path`` still holds into a new file put at ``path``;
    the damaged one is kept beside.  OSError or sqlite3.DatabaseError when that cannot be done
    (then nothing has changed: the damaged file is still at ``path``)."""
    path = Path(path)
    stamp = time.strftime("%Y%m%d-%H%M%S")
    damaged = path.with_name(f"{path.name}.damaged-{stamp}")
    new = path.with_name(f".{path.name}.recovering-{stamp}")
    for leftover in (new, Path(f"{new}-journal")):
        leftover.unlink(missing_ok=True)
    try:
        users, examples, unreadable = copy_rows(path, new)
        with open(new, "rb+") as f:
            os.fsync(f.fileno())
        os.link(path, damaged)  # the damaged file under its new name first: it is never without a name
        if os.path.exists(f"{path}-wal"):  # its log goes with it, or the new file would be read through it
            os.replace(f"{path}-wal", f"{damaged}-wal")
        Path(f"{path}-shm").unlink(missing_ok=True)
        os.replace(new, path)
    except BaseException:
        new.unlink(missing_ok=True)
        raise
    _sync_folder(path.parent)
    return Recovery(path, damaged, users, examples, unreadable)


def _sync_folder(folder: Path) -> None:
    try:
        fd = os.open(folder, os.O_RDONLY)
    except OSError:
        return
    try:
        os.fsync(fd)
    except OSError:
        pass
    finally:
        os.close(fd)
