"""Packs: one user's examples for one robot copied into a few BLOBs, so a user of 100k examples
loads in one read instead of 100k row reads (schema version 5).  Qt-free.

The examples table stays the truth: each taught example is still its own row, committed as it is
taught; a pack is a cache of the rows with ``id <= last_id`` as the loader read them (the rows it
skipped are listed, with the reason, in ``skipped``).  Triggers drop the pack of a (user, robot)
whenever one of its rows with ``id <= last_id`` is deleted, changed or inserted, and the loader
checks a pack before using it (a CRC-32 of its columns, its row count against the table, every
length, sensor number and value), so a stale or damaged pack is never used: its rows are read again
and the pack rewritten.

Columns: ``ids`` int64 per example; ``counts`` uint16 pressed sensors per example; ``sensors``
uint16 and ``touch_values`` float64 per pressed sensor, example after example, sensors rising;
``vectors`` float64 (context then delta) per example; all little-endian.
"""

from __future__ import annotations

import json
import sqlite3
import zlib
from dataclasses import dataclass

import numpy as np

from interpret.interpreter import Pressed
from interpret.store_schema import VECTOR_DTYPE

PACK_MIN_ROWS = 1000  # rows read one by one that make the loader write a new pack

IDS, COUNTS, SENSORS = np.dtype("<i8"), np.dtype("<u2"), np.dtype("<u2")


@dataclass
class Pack:
    """Examples as the loader returns them: touch (E, n) dense, vectors (E, n_context + n_joints),
    read-only (a view of the stored column)."""

    last_id: int
    ids: np.ndarray
    touch: np.ndarray
    vectors: np.ndarray
    skipped: list[tuple[int, str]]


def read_pack(db: sqlite3.Connection, user_id: int, robot: str, sizes: tuple[int, int, int]) -> Pack | None:
    """The pack of ``user_id``'s examples for ``robot`` with rows of ``sizes``; None when there is
    none, or it is stale, damaged or of other sizes (the caller then reads the rows)."""
    row = db.execute("SELECT last_id, rows, ids, counts, sensors, touch_values, vectors, skipped, crc "
                     "FROM example_packs WHERE user_id = ? AND robot = ? "
                     "AND n_sensors = ? AND n_context = ? AND n_joints = ?",
                     (user_id, robot, *sizes)).fetchone()
    if row is None:
        return None
    last_id, rows, *blobs, skipped_text, crc = row
    if crc != _crc(last_id, rows, blobs, skipped_text):  # a value changed (damaged): finite but wrong
        return None
    try:
        pack = _decoded(last_id, rows, blobs, skipped_text, sizes)
    except (ValueError, TypeError, KeyError, IndexError, RecursionError, OverflowError):  # the last two: the
        return None  # list of skipped rows nested too deeply, or a row id beyond the integers
    stored = db.execute("SELECT count(*) FROM examples WHERE user_id = ? AND robot = ? AND id <= ?",
                        (user_id, robot, last_id)).fetchone()[0]
    return pack if stored == len(pack.ids) + len(pack.skipped) else None


def _decoded(last_id, rows, blobs, skipped_text, sizes) -> Pack:
    n, c, m = sizes
    ids_blob, counts_blob, sensors_blob, values_blob, vectors_blob = blobs
    if not (isinstance(last_id, int) and isinstance(rows, int) and all(isinstance(b, bytes) for b in blobs)):
        raise TypeError("pack: expected integers and BLOBs")
    if len(ids_blob) != rows * IDS.itemsize or len(counts_blob) != rows * COUNTS.itemsize \
            or len(vectors_blob) != rows * (c + m) * VECTOR_DTYPE.itemsize:
        raise ValueError("pack: the per-example columns do not hold `rows` examples")
    ids = np.frombuffer(ids_blob, IDS)
    counts = np.frombuffer(counts_blob, COUNTS).astype(np.int64)
    entries = int(counts.sum())
    if len(sensors_blob) != entries * SENSORS.itemsize or len(values_blob) != entries * VECTOR_DTYPE.itemsize:
        raise ValueError("pack: the per-sensor columns do not match the counts")
    if rows and (np.any(np.diff(ids) <= 0) or ids[-1] > last_id or counts.min() < 1):
        raise ValueError("pack: ids must rise up to last_id and every example must press a sensor")
    sensors = np.frombuffer(sensors_blob, SENSORS).astype(np.int64)
    values = np.frombuffer(values_blob, VECTOR_DTYPE)
    owner = np.repeat(np.arange(rows), counts)
    same_row = owner[1:] == owner[:-1]
    if entries and (sensors.max() >= n or np.any(np.diff(sensors)[same_row] <= 0)):
        raise ValueError("pack: sensor numbers must rise within an example and stay below the sensor count")
    if entries and not (np.all(values > 0) and np.all(values <= 1)):  # also false for NaN
        raise ValueError("pack: intensities must be in (0, 1]")
    vectors = np.frombuffer(vectors_blob, VECTOR_DTYPE).reshape(rows, c + m)
    if not np.isfinite(vectors.sum()) and not np.isfinite(vectors).all():
        raise ValueError("pack: context and delta must be finite")
    touch = np.zeros((rows, n), VECTOR_DTYPE)
    touch[owner, sensors] = values
    skipped = [(int(i), str(reason)) for i, reason in json.loads(skipped_text)]
    return Pack(int(last_id), ids.copy(), touch, vectors, skipped)  # vectors: read-only, split by copies


def _crc(last_id, rows, blobs, skipped_text) -> int:
    """CRC-32 of a pack's columns (-2, which no pack holds, when one is not of its type)."""
    if not (isinstance(last_id, int) and isinstance(rows, int) and isinstance(skipped_text, str)
            and all(isinstance(b, bytes) for b in blobs)):
        return -2
    crc = zlib.crc32(f"{last_id} {rows} {' '.join(str(len(b)) for b in blobs)} {skipped_text}".encode())
    for blob in blobs:
        crc = zlib.crc32(blob, crc)
    return crc


def pack_row(user_id: int, robot: str, sizes: tuple[int, int, int], last_id: int, ids: np.ndarray,
             touch: np.ndarray, vectors: np.ndarray, skipped: list[tuple[int, str]]) -> tuple:
    """The ``example_packs`` row of these examples, encoded (before any lock is taken)."""
    pressed = Pressed.of(touch)  # the loaded touches: intensities in (0, 1], every one pressing a sensor
    blobs = [np.asarray(ids, IDS).tobytes(), pressed.counts().astype(COUNTS).tobytes(),
             pressed.sensors.astype(SENSORS).tobytes(), np.ascontiguousarray(pressed.values, VECTOR_DTYPE).tobytes(),
             np.ascontiguousarray(vectors, VECTOR_DTYPE).tobytes()]
    skipped_text = json.dumps(skipped)
    return (user_id, robot, *sizes, int(last_id), len(ids), *blobs, skipped_text,
            _crc(int(last_id), len(ids), blobs, skipped_text))


def write_pack(db: sqlite3.Connection, row: tuple) -> None:
    """Replace the pack of the row's (user, robot) by ``row`` (``pack_row``; inside the caller's transaction)."""
    db.execute("INSERT OR REPLACE INTO example_packs VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?)", row)
