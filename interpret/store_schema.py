"""The meaning database's schema and its migrations (``PRAGMA user_version``), each one transaction."""

from __future__ import annotations

import json
import sqlite3
from contextlib import suppress

import numpy as np

SCHEMA_VERSION = 3
VECTOR_DTYPE = np.dtype("<f8")
MIGRATION_CHUNK_ROWS = 5000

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



def vector_blob(values: np.ndarray) -> bytes:
    """A vector as stored: float64, little-endian."""
    return np.ascontiguousarray(values, dtype=VECTOR_DTYPE).tobytes()


def migrate(db: sqlite3.Connection, version: int) -> None:
    """Bring a database of schema ``version`` to SCHEMA_VERSION; each step commits or leaves no trace."""
    for target in range(version + 1, SCHEMA_VERSION + 1):
        db.execute("BEGIN IMMEDIATE")
        try:
            for statement in MIGRATIONS[target].split(";"):
                if statement.strip():
                    db.execute(statement)
            if target == 3:
                _vectors_to_blobs(db)
            db.execute(f"PRAGMA user_version = {target}")
            db.execute("COMMIT")
        except BaseException:
            db.execute("ROLLBACK")
            raise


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
