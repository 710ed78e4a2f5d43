"""The meaning database's write-ahead log read the way SQLite reads it, to find what SQLite would
drop without a word.  Qt-free.

SQLite reads the log (``<file>-wal``) frame by frame, each frame one page and a running checksum,
and stops at the first frame whose checksum or salts do not match: the frames after it are taken
for the remains of a write that never finished.  A byte changed in an older frame therefore drops
every transaction committed after it, meanings already taught and acknowledged among them, and
the next write's checkpoint deletes the log.  ``damage`` finds that: a commit frame bearing the
log's salts at or after the frame where SQLite stops, or a log whose header does not check.

Format: https://www.sqlite.org/fileformat.html#the_write_ahead_log (header 32 bytes, then frames of
a 24-byte header and a page; numbers big-endian; checksums over 32-bit words in the byte order the
magic number names).
"""

from __future__ import annotations

import functools
import struct
from pathlib import Path

import numpy as np

MAGIC = (0x377F0682, 0x377F0683)  # checksums of little-endian, big-endian words
HEADER = struct.Struct(">IIIIIIII")  # magic, version, page size, checkpoint, salt-1, salt-2, checksum-1, -2
FRAME = struct.Struct(">IIIIII")  # page, pages after a commit (0: not a commit), salt-1, salt-2, checksum-1, -2
MAX_READ_BYTES = 256 << 20  # a log larger than this is not read (SQLite's own checks still apply)


@functools.cache
def _powers(pairs: int) -> np.ndarray:
    """M^k mod 2^32 for k = 0 .. pairs, M = [[1, 1], [1, 2]]: one step of SQLite's checksum on a
    pair of words (a, b) is s0 += a + s1; s1 += b + s0, that is (s0, s1) -> M (s0, s1) + (a, a + b)."""
    out = np.empty((pairs + 1, 2, 2), np.uint64)
    m = np.array([[1, 0], [0, 1]], np.uint64)
    step = np.array([[1, 1], [1, 2]], np.uint64)
    for k in range(pairs + 1):
        out[k] = m
        m = (step @ m) & 0xFFFFFFFF
    return out


def checksum(data: bytes, start: tuple[int, int], big_endian: bool) -> tuple[int, int]:
    """SQLite's WAL checksum of ``data`` (a multiple of 8 bytes) going on from ``start``."""
    words = np.frombuffer(data, ">u4" if big_endian else "<u4").astype(np.uint64)
    a, b = words[0::2], words[1::2]
    n = len(a)
    powers = _powers(n)
    weights = powers[n - 1::-1] if n else powers[:0]  # M^(n-1-i) for pair i
    c0, c1 = a, (a + b) & 0xFFFFFFFF
    r0 = int(np.sum(weights[:, 0, 0] * c0 + weights[:, 0, 1] * c1, dtype=np.uint64))
    r1 = int(np.sum(weights[:, 1, 0] * c0 + weights[:, 1, 1] * c1, dtype=np.uint64))
    m = powers[n]
    s0, s1 = start
    return ((int(m[0, 0]) * s0 + int(m[0, 1]) * s1 + r0) & 0xFFFFFFFF,
            (int(m[1, 0]) * s0 + int(m[1, 1]) * s1 + r1) & 0xFFFFFFFF)


def damage(database: Path) -> tuple[str, str] | None:
    """(where, what) when the log beside ``database`` holds committed transactions SQLite would
    drop (or cannot be read at all for its damaged header); None when it is sound, empty or absent.
    The log is read frame by frame (a frame's page at a time in memory)."""
    log = Path(f"{database}-wal")
    try:
        size = log.stat().st_size
        if size == 0 or size > MAX_READ_BYTES:
            return None
        with open(log, "rb") as f:
            return _damage(f, size, log.name)
    except OSError:
        return None  # SQLite's own open says what is wrong with it


def _damage(f, size: int, name: str) -> tuple[str, str] | None:
    head = f.read(HEADER.size)
    if len(head) < HEADER.size:
        return name, f"cut short ({len(head)} bytes, less than its {HEADER.size}-byte header)"
    magic, _, page_size, _, salt1, salt2, check1, check2 = HEADER.unpack(head)
    if magic not in MAGIC or page_size < 512 or page_size > 65536 or page_size & (page_size - 1):
        return f"{name} header", f"not a write-ahead log's (magic {magic:#x}, page size {page_size})"
    big = magic & 1 == 1
    running = checksum(head[:24], (0, 0), big)
    if running != (check1, check2):
        return f"{name} header", "its checksum does not match: SQLite ignores the whole log"
    frame_bytes = FRAME.size + page_size
    frames = (size - HEADER.size) // frame_bytes
    stop = None  # the frame SQLite stops at
    for k in range(frames):
        frame = f.read(frame_bytes)
        if len(frame) < frame_bytes:  # the file shrank meanwhile
            return None
        _, _, s1, s2, c1, c2 = FRAME.unpack_from(frame)
        if (s1, s2) != (salt1, salt2):
            stop = k
            break
        running = checksum(frame[:8] + frame[FRAME.size:], running, big)
        if running != (c1, c2):
            stop = k
            break
    if stop is None:
        return None
    lost = 0
    for k in range(stop, frames):  # the frames' headers only
        f.seek(HEADER.size + k * frame_bytes)
        header = f.read(FRAME.size)
        if len(header) < FRAME.size:
            break
        _, commit, s1, s2, _, _ = FRAME.unpack(header)
        lost += commit != 0 and (s1, s2) == (salt1, salt2)
    if not lost:
        return None  # what follows is a write that never finished, or frames of before the log restarted
    return (f"{name} frame {stop + 1}", f"damaged: SQLite stops reading the log there, dropping the {lost} "
                                        f"transaction{'s' if lost > 1 else ''} committed from there on (the "
                                        "meanings taught last)")
