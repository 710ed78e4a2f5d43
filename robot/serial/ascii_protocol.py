"""The project's ASCII serial protocol (modelled on the thesis command set, Table A.1).

Every command ends with ``;`` and gets exactly one reply ending with ``;``; errors reply
``E <message>;``.  Angles are radians written with up to 6 decimals.  Pure functions: encode a
command, decode a reply (and, for the emulator, decode a command and encode a reply).  The full
description for firmware authors is docs/serial-protocol.md.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

from robot.serial.errors import MalformedReply

TERMINATOR = b";"
MAX_MESSAGE_BYTES = 4096
ALL = -1

COMMANDS = {
    "P": "P <joint> <0|1>; power a joint off/on (-1 = all) -> OK;",
    "R": "R JR <joint> <angle_rad>; move one joint -> OK;",
    "RS": "RS <ms> <angle_0> ... <angle_m-1>; move all joints over a time -> OK;",
    "D": "D JR <joint>; read a position -> JR <joint> <angle_rad>;  D JR -1; -> JR -1 <angle_0> ...;",
    "U": "U I; raw touch values -> U <v_0> ... <v_n-1>;",
    "UC": "UC I; stream raw touch values (U ...; repeatedly) until TU;",
    "TU": "TU; stop the touch stream -> OK;",
    "G": "G R; orientation -> G <roll> <pitch> <yaw>;  G I; raw IMU -> G <ax> <ay> <az> <gx> <gy> <gz>;",
    "H": "H; this list -> H <text>;",
}


def _number(value: float) -> str:
    if not math.isfinite(value):
        raise ValueError(f"expected a finite number, found {value!r}")
    text = f"{value:.6f}".rstrip("0").rstrip(".")
    return "0" if text in ("-0", "") else text


def encode(*words: object) -> bytes:
    """A command from words: ``encode("R", "JR", 3, 0.5)`` -> ``b"R JR 3 0.5;"``."""
    parts = [_number(w) if isinstance(w, float) else str(w) for w in words]
    return (" ".join(parts)).encode("ascii") + TERMINATOR


def power(joint: int, on: bool) -> bytes:
    return encode("P", joint, 1 if on else 0)


def move_joint(joint: int, angle_rad: float) -> bytes:
    return encode("R", "JR", joint, float(angle_rad))


def move_all(duration_ms: int, angles_rad: Sequence[float]) -> bytes:
    return encode("RS", max(0, int(duration_ms)), *(float(a) for a in angles_rad))


def read_joint(joint: int = ALL) -> bytes:
    return encode("D", "JR", joint)


def read_touch() -> bytes:
    return encode("U", "I")


def stream_touch() -> bytes:
    return encode("UC", "I")


def stop_touch_stream() -> bytes:
    return encode("TU")


def read_orientation() -> bytes:
    return encode("G", "R")


def read_imu() -> bytes:
    return encode("G", "I")


def help_command() -> bytes:
    return encode("H")


@dataclass(frozen=True)
class Message:
    """A decoded command or reply: its first word and the rest."""

    name: str
    words: tuple[str, ...]

    def numbers(self, start: int = 0) -> list[float]:
        try:
            values = [float(w) for w in self.words[start:]]
        except ValueError:
            raise MalformedReply(f"'{self.name}' expected numbers, found {' '.join(self.words[start:])!r}") from None
        if not all(math.isfinite(v) for v in values):
            raise MalformedReply(f"'{self.name}' has a value that is not finite")
        return values


_NAMES = sorted((name.encode() for name in COMMANDS), key=len, reverse=True)  # RS before R
_PRINTABLE = bytes(range(0x20, 0x7F)) + b"\t\r\n"


def _starts_command(text: bytes) -> bool:
    return any(text.startswith(name) and text[len(name):len(name) + 1] in (b"", b" ", b"\t", b"\r", b"\n")
               for name in _NAMES)


def split_garbage(message: bytes) -> tuple[bytes, bytes]:
    """(garbage, command) of one message from the host.  Bytes sent without a terminator merge
    with the next command; the command starts at the first command name (a word of printable
    ASCII from there on), what comes before it is garbage.  (message, b"") when no command is in it."""
    text = message.lstrip()
    if _starts_command(text):
        return b"", text
    for start in range(1, len(text)):
        rest = text[start:]
        if _starts_command(rest) and not rest.translate(None, _PRINTABLE):
            return text[:start], rest
    return message, b""


def decode(message: bytes) -> Message:
    """One message without its terminator (bytes) -> Message; MalformedReply when not ASCII words."""
    try:
        text = message.decode("ascii").strip()
    except UnicodeDecodeError as exc:
        raise MalformedReply(f"byte {exc.start} is not ASCII (0x{message[exc.start]:02x})") from None
    if not text:
        raise MalformedReply("empty message")
    words = text.split()
    return Message(words[0], tuple(words[1:]))


class MessageReader:
    """Splits a byte stream into messages at ``;``; a run of more than ``max_bytes`` without a
    terminator is dropped (the next message still comes through).

    ``skip_rest``: after such a run, the bytes up to the next ``;`` are dropped too (the whole
    over-long line goes; the TCP server), instead of reaching the next message as garbage that
    ``split_garbage`` cuts off (the serial emulator).  ``overflows`` counts the runs dropped.
    """

    def __init__(self, max_bytes: int = MAX_MESSAGE_BYTES, skip_rest: bool = False) -> None:
        self._buffer = bytearray()
        self.max_bytes = max_bytes
        self.skip_rest = skip_rest
        self._skipping = False
        self.dropped = 0
        self.overflows = 0

    def feed(self, data: bytes) -> list[bytes]:
        self._buffer.extend(data)
        out = []
        while True:
            end = self._buffer.find(TERMINATOR)
            if end < 0:
                break
            if self._skipping:
                self.dropped += end
                self._skipping = False
            else:
                out.append(bytes(self._buffer[:end]))
            del self._buffer[: end + 1]
        if len(self._buffer) > self.max_bytes:
            if not self._skipping:
                self.overflows += 1
            self.dropped += len(self._buffer)
            self._buffer.clear()
            self._skipping = self.skip_rest
        return out


def expect_ok(reply: Message) -> None:
    if reply.name != "OK":
        raise MalformedReply(f"expected OK, found {reply.name} {' '.join(reply.words)}".strip())


def parse_positions(reply: Message, count: int) -> list[float]:
    """``JR -1 a0 ... a(m-1)`` -> the m angles."""
    if reply.name != "JR" or not reply.words or reply.words[0] != str(ALL):
        raise MalformedReply(f"expected 'JR -1 <angles>', found {reply.name} {' '.join(reply.words[:3])}")
    values = reply.numbers(1)
    if len(values) != count:
        raise MalformedReply(f"expected {count} joint angles, found {len(values)}")
    return values


def parse_touch(reply: Message, count: int) -> list[float]:
    if reply.name != "U":
        raise MalformedReply(f"expected 'U <values>', found {reply.name}")
    values = reply.numbers()
    if len(values) != count:
        raise MalformedReply(f"expected {count} touch values, found {len(values)}")
    return values


def parse_orientation(reply: Message) -> list[float]:
    if reply.name != "G":
        raise MalformedReply(f"expected 'G <roll> <pitch> <yaw>', found {reply.name}")
    values = reply.numbers()
    if len(values) != 3:
        raise MalformedReply(f"expected 3 orientation angles, found {len(values)}")
    return values
