"""The frames of the DYNAMIXEL 1.0 family (FEETECH, Hiwonder LX): a two-byte header, then id,
length, command and parameters, closed by the inverted low byte of their sum.  Pure functions;
each protocol module says where its header is and how long its frames are."""

from __future__ import annotations

from collections.abc import Callable


def checksum(body: bytes) -> int:
    """The inverted low byte of the sum of ``body`` (id, length, command, parameters)."""
    return ~sum(body) & 0xFF


def split_frames(buffer: bytearray, header: bytes, frame_bytes: Callable[[bytearray], int | None]) -> list[bytes]:
    """Remove and return the whole frames with a good checksum at the front of ``buffer``.

    ``frame_bytes(buffer)`` is the length of the frame the first four bytes of ``buffer`` start
    (header included), or None when they cannot start one.  Bytes before a header, a header that
    starts no frame, and a frame that fails its checksum are skipped one byte at a time, so a
    damaged frame costs that frame and the stream goes on."""
    out = []
    while True:
        start = buffer.find(header)
        if start < 0:
            del buffer[: max(0, len(buffer) - 1)]
            return out
        del buffer[:start]
        if len(buffer) < 4:
            return out
        total = frame_bytes(buffer)
        if total is None:
            del buffer[:1]
            continue
        if len(buffer) < total:
            return out
        raw = bytes(buffer[:total])
        if checksum(raw[2:-1]) != raw[-1]:
            del buffer[:1]
            continue
        out.append(raw)
        del buffer[:total]
