"""The meaning database's schema and its migrations (``PRAGMA user_version``), all in one transaction,
and the CRC-32 of each example row (``row_crc``)."""

from __future__ import annotations

import json
import math
import sqlite3
import struct
import zlib
from contextlib import suppress

import numpy as np

SCHEMA_VERSION = 7
VECTOR_DTYPE = np.dtype("<f8")
MIGRATION_CHUNK_ROWS = 5000
# A touch is stored sparse (version 4): b"S", the number of sensors (uint16), then one
# (sensor uint16, intensity float64) pair per pressed sensor, little-endian: 3 + 10 k bytes, never a
# multiple of 8, so a dense float64 touch (versions 3 and older) is still told apart and read.
SPARSE_MARK = b"S"
SPARSE_PAIR = np.dtype([("sensor", "<u2"), ("value", "<f8")])

# The packs of version 5 (see interpret/store_packs.py) and the triggers that drop a stale one
PACK_SCHEMA = (
    """CREATE TABLE example_packs (
        user_id INTEGER NOT NULL REFERENCES users(id) ON DELETE CASCADE,
        robot TEXT NOT NULL,
        n_sensors INTEGER NOT NULL,
        n_context INTEGER NOT NULL,
        n_joints INTEGER NOT NULL,
        last_id INTEGER NOT NULL,
        rows INTEGER NOT NULL,
        ids BLOB NOT NULL,
        counts BLOB NOT NULL,
        sensors BLOB NOT NULL,
        touch_values BLOB NOT NULL,
        vectors BLOB NOT NULL,
        skipped TEXT NOT NULL,
        PRIMARY KEY (user_id, robot)
    )""",
    """CREATE TRIGGER example_packs_stale_on_delete AFTER DELETE ON examples BEGIN
        DELETE FROM example_packs WHERE user_id = OLD.user_id AND robot = OLD.robot AND OLD.id <= last_id;
    END""",
    """CREATE TRIGGER example_packs_stale_on_update AFTER UPDATE ON examples BEGIN
        DELETE FROM example_packs WHERE (user_id = OLD.user_id AND robot = OLD.robot)
                                     OR (user_id = NEW.user_id AND robot = NEW.robot);
    END""",
    """CREATE TRIGGER example_packs_stale_on_insert AFTER INSERT ON examples BEGIN
        DELETE FROM example_packs WHERE user_id = NEW.user_id AND robot = NEW.robot AND NEW.id <= last_id;
    END""",
)

# Version 7: a stamp of the last change to each (user, robot)'s examples, kept by triggers for every
# writer (any program that opens the file, any connection), so a reader that built something from
# the rows knows whether they are still the rows it read (``MeaningStore.examples_version``).  A
# change takes the next stamp of the whole file, and a row is never deleted, not even with its
# user, so no two states of anyone's examples share a stamp (a user id used again included); the
# migration stamps the pairs that have examples already.
CHANGES_SCHEMA = (
    """CREATE TABLE example_changes (
        user_id INTEGER NOT NULL,
        robot TEXT NOT NULL,
        stamp INTEGER NOT NULL,
        PRIMARY KEY (user_id, robot)
    )""",
    "CREATE INDEX example_changes_by_stamp ON example_changes(stamp)",
    """INSERT INTO example_changes SELECT user_id, robot, row_number() OVER (ORDER BY user_id, robot)
        FROM (SELECT DISTINCT user_id, robot FROM examples)""",
    *(f"""CREATE TRIGGER example_changes_{name} AFTER {event} ON examples BEGIN
        INSERT INTO example_changes VALUES ({row}.user_id, {row}.robot,
                                            (SELECT coalesce(max(stamp), 0) + 1 FROM example_changes))
            ON CONFLICT (user_id, robot) DO UPDATE SET stamp = excluded.stamp;
    END""" for name, event, row in (("on_insert", "INSERT", "NEW"), ("on_delete", "DELETE", "OLD"),
                                     ("on_update_old", "UPDATE", "OLD"), ("on_update_new", "UPDATE", "NEW"))),
)

# The rows' checksums: a CRC-32 of each example row's values (``row_crc``) in ``crc``, checked
# wherever a row is read.  SQLite's own checks (integrity_check) see damaged pages and indexes, not a
# byte changed inside a value: a flipped bit of a posture change or a touch was read as another
# meaning, without a word.  A row whose values do not match its crc is skipped and reported instead.
# NULL: not checked (a row another program wrote with SQL, or changed: the trigger clears the crc of
# a row whose values change while its crc does not).  Not a new version: a file of version 7 gets the
# column and every row's crc when it is opened (``add_row_crcs``), and a program that does not know
# the column still reads and writes the file (its rows are not checked).
CRC_SCHEMA = (
    "ALTER TABLE examples ADD COLUMN crc INTEGER",
    """CREATE TRIGGER examples_crc_cleared AFTER UPDATE OF id, user_id, robot, motion, keyframe_time_s, touch,
            context, delta, created ON examples WHEN NEW.crc IS OLD.crc AND NEW.crc IS NOT NULL BEGIN
        UPDATE examples SET crc = NULL WHERE id = NEW.id;
    END""",
)
CRC_FUNCTION = "touchmotion_row_crc"  # row_crc as an SQL function, on the connections of this program
_ROW_HEAD = struct.Struct("<qqddBIII")

MIGRATIONS = {
    # version 0 -> 1: users and examples
    1: """
        CREATE TABLE users (
            id INTEGER PRIMARY KEY,
            name TEXT NOT NULL UNIQUE,
            created REAL NOT NULL
        );
        CREATE TABLE examples (
            id INTEGER PRIMARY KEY,
            user_id INTEGER NOT NULL REFERENCES users(id) ON DELETE CASCADE,
            robot TEXT NOT NULL,
            motion TEXT NOT NULL DEFAULT '',
            keyframe_time_s REAL,
            touch TEXT NOT NULL,
            context TEXT NOT NULL,
            delta TEXT NOT NULL,
            created REAL NOT NULL
        );
        CREATE INDEX examples_by_user_robot ON examples(user_id, robot);
    """,
    # version 1 -> 2: the robot's joint and sensor names, so examples survive description edits
    2: """
        CREATE TABLE robots (
            name TEXT PRIMARY KEY,
            joints TEXT NOT NULL,
            sensors TEXT NOT NULL
        );
    """,
    # version 3 -> 4: touches stored sparse (converted by _sparse_touches); no table changes
    4: "",
    # version 4 -> 5: packs (interpret/store_packs.py), made by _create_packs: triggers hold ";"
    5: "",
    # version 5 -> 6: a CRC-32 of each pack's columns (the packs of version 5 are dropped: a cache)
    6: """
        DELETE FROM example_packs;
        ALTER TABLE example_packs ADD COLUMN crc INTEGER NOT NULL DEFAULT -1;
    """,
    # version 6 -> 7: the change stamps (CHANGES_SCHEMA), made by _step: triggers hold ";"
    7: "",
    # version 2 -> 3: vectors as float64 BLOBs (the JSON text rows are converted by _vectors_to_blobs)
    3: """
        CREATE TABLE examples_v3 (
            id INTEGER PRIMARY KEY,
            user_id INTEGER NOT NULL REFERENCES users(id) ON DELETE CASCADE,
            robot TEXT NOT NULL,
            motion TEXT NOT NULL DEFAULT '',
            keyframe_time_s REAL,
            touch BLOB NOT NULL,
            context BLOB NOT NULL,
            delta BLOB NOT NULL,
            created REAL NOT NULL
        );
    """,
}



def row_crc(row_id, user_id, robot, motion, keyframe_time_s, created, touch, vectors, context_bytes: int
            ) -> int | None:
    """The CRC-32 of an example row's values as stored (version 8), ``vectors`` its context and
    delta BLOBs joined (``context_bytes`` of them the context's); None when they are not of the
    types stored (damaged: such a row matches no crc)."""
    if not (isinstance(touch, bytes) and isinstance(vectors, bytes) and isinstance(robot, str)
            and isinstance(motion, str) and isinstance(row_id, int) and isinstance(user_id, int)):
        return None
    try:
        unset = keyframe_time_s is None or math.isnan(keyframe_time_s)  # SQLite stores a NaN as NULL
        head = _ROW_HEAD.pack(row_id, user_id, float(created), 0.0 if unset else float(keyframe_time_s), unset,
                              len(touch), context_bytes, len(vectors) - context_bytes)
        text = robot.encode("utf-8") + b"\0" + motion.encode("utf-8")
    except (TypeError, ValueError, OverflowError, struct.error, UnicodeEncodeError):
        return None
    return zlib.crc32(vectors, zlib.crc32(touch, zlib.crc32(text, zlib.crc32(head))))


def sql_row_crc(row_id, user_id, robot, motion, keyframe_time_s, created, touch, context, delta) -> int | None:
    """``row_crc`` of the columns as SQL gives them (CRC_FUNCTION), the texts cast to BLOBs: they are
    decoded as the store reads them (a byte that is not UTF-8 becomes U+FFFD)."""
    if not (isinstance(context, bytes) and isinstance(delta, bytes)):
        return None
    robot, motion = (v.decode("utf-8", "replace") if isinstance(v, bytes) else v for v in (robot, motion))
    return row_crc(row_id, user_id, robot, motion, keyframe_time_s, created, touch, context + delta, len(context))


def add_crc_function(db: sqlite3.Connection) -> None:
    db.create_function(CRC_FUNCTION, 9, sql_row_crc, deterministic=True)


def vector_blob(values: np.ndarray) -> bytes:
    """A vector as stored: float64, little-endian."""
    return np.ascontiguousarray(values, dtype=VECTOR_DTYPE).tobytes()


def touch_blob(values: np.ndarray) -> bytes:
    """A touch as stored: sparse (see SPARSE_MARK); intensities are kept exactly."""
    values = np.ascontiguousarray(values, dtype=VECTOR_DTYPE).ravel()
    if len(values) > 0xFFFF:
        raise ValueError(f"touch: {len(values)} sensors; at most 65535 can be stored")
    pressed = np.flatnonzero(values)
    pairs = np.empty(len(pressed), SPARSE_PAIR)
    pairs["sensor"], pairs["value"] = pressed, values[pressed]
    return SPARSE_MARK + np.uint16(len(values)).astype("<u2").tobytes() + pairs.tobytes()


def sparse_touch(blob: bytes) -> tuple[int, np.ndarray, np.ndarray] | None:
    """(sensor count, pressed sensors, intensities) of a sparse touch blob, None when it is not one;
    ValueError when it is damaged."""
    if len(blob) % VECTOR_DTYPE.itemsize == 0 or not blob.startswith(SPARSE_MARK):
        return None
    if len(blob) < 3 or (len(blob) - 3) % SPARSE_PAIR.itemsize:
        raise ValueError(f"touch: a sparse touch of {len(blob)} bytes; expected 3 + 10 per pressed sensor")
    n = int(np.frombuffer(blob, "<u2", 1, 1)[0])
    pairs = np.frombuffer(blob, SPARSE_PAIR, offset=3)
    if len(pairs) and (pairs["sensor"].max() >= n or np.any(np.diff(pairs["sensor"].astype(int)) <= 0)):
        raise ValueError(f"touch: sparse sensor numbers must rise and stay below the sensor count {n}")
    return n, pairs["sensor"].astype(np.int64), pairs["value"]


def migrate(db: sqlite3.Connection, version: int) -> None:
    """Bring a database of schema ``version`` to SCHEMA_VERSION, with the rows' crc column (CRC_SCHEMA),
    in one transaction: every step commits together, or (a full disk, a damaged row, a crash) none
    does and the file keeps its version and its rows."""
    if version >= SCHEMA_VERSION and _has_row_crcs(db):
        return
    db.execute("BEGIN IMMEDIATE")
    try:
        for target in range(version + 1, SCHEMA_VERSION + 1):
            _step(db, target)
        if not _has_row_crcs(db):
            _add_row_crcs(db)
        db.execute(f"PRAGMA user_version = {max(version, SCHEMA_VERSION)}")
        db.execute("COMMIT")
    except BaseException:
        with suppress(sqlite3.DatabaseError):  # SQLite has rolled back itself after some errors (a full disk)
            db.execute("ROLLBACK")
        raise


def _step(db: sqlite3.Connection, target: int) -> None:
    """The changes from version ``target - 1`` to ``target``, inside the caller's transaction."""
    for statement in MIGRATIONS[target].split(";"):
        if statement.strip():
            db.execute(statement)
    if target == 3:
        _vectors_to_blobs(db)
    if target == 4:
        _sparse_touches(db)
    if target == 5:
        for statement in PACK_SCHEMA:
            db.execute(statement)
    if target == 7:
        for statement in CHANGES_SCHEMA:
            db.execute(statement)


def _has_row_crcs(db: sqlite3.Connection) -> bool:
    return any(row[1] == "crc" for row in db.execute("PRAGMA table_info(examples)"))


def _add_row_crcs(db: sqlite3.Connection) -> None:
    """The crc column, its trigger (CRC_SCHEMA) and every row's crc, inside the caller's transaction."""
    for statement in CRC_SCHEMA:
        db.execute(statement)
    last = -1
    while chunk := db.execute("SELECT id, user_id, CAST(robot AS BLOB), CAST(motion AS BLOB), keyframe_time_s, "
                              "created, touch, context, delta FROM examples WHERE id > ? ORDER BY id LIMIT ?",
                              (last, MIGRATION_CHUNK_ROWS)).fetchall():
        db.executemany("UPDATE examples SET crc = ? WHERE id = ?", [(sql_row_crc(*row), row[0]) for row in chunk])
        last = chunk[-1][0]


def _vectors_to_blobs(db: sqlite3.Connection) -> None:
    """Version 3: JSON text vectors become float64 BLOBs; a row that does not parse is kept as it was."""
    rows = db.execute("SELECT id, user_id, robot, motion, keyframe_time_s, CAST(touch AS BLOB), "
                      "CAST(context AS BLOB), CAST(delta AS BLOB), created FROM examples ORDER BY id")
    while chunk := rows.fetchmany(MIGRATION_CHUNK_ROWS):
        batch = []
        for row in chunk:
            vectors = list(row[5:8])
            with suppress(ValueError, TypeError, RecursionError, OverflowError):  # kept: skipped when loaded
                vectors = [vector_blob(np.array(json.loads(v), dtype=float).ravel()) for v in vectors]
            batch.append((*row[:5], *vectors, row[8]))
        db.executemany("INSERT INTO examples_v3 VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?)", batch)
    db.execute("DROP TABLE examples")
    db.execute("ALTER TABLE examples_v3 RENAME TO examples")
    db.execute("CREATE INDEX examples_by_user_robot ON examples(user_id, robot)")


def _sparse_touches(db: sqlite3.Connection) -> None:
    """Version 4: dense float64 touches become sparse; a row that is not a dense vector is kept."""
    last = -1
    while chunk := db.execute("SELECT id, touch FROM examples WHERE id > ? AND typeof(touch) = 'blob' "
                              "AND length(touch) % 8 = 0 ORDER BY id LIMIT ?", (last, MIGRATION_CHUNK_ROWS)).fetchall():
        db.executemany("UPDATE examples SET touch = ? WHERE id = ?",
                       [(touch_blob(np.frombuffer(touch, VECTOR_DTYPE)), row_id) for row_id, touch in chunk])
        last = chunk[-1][0]
