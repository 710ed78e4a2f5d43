"""DYNAMIXEL Protocol 2.0 (ROBOTIS servos): packets as pure encode/decode functions, unit
conversion from robot.toml, and a small bus that does request/reply over a pyserial port.

Packet: FF FF FD 00 | id | length (2, little endian) | instruction | parameters | CRC-16 (2, LE).
Length counts instruction + parameters + CRC.  After the header, any FF FF FD in the payload is
sent as FF FF FD FD (byte stuffing).  CRC-16: polynomial 0x8005, initial 0, not reflected, over
everything before the CRC.
"""

from __future__ import annotations

from dataclasses import dataclass

from robot.description import ServoSpec
from robot.serial import ticks
from robot.serial.errors import ChecksumError, MalformedReply, ReplyTimeout, RobotRefused
from robot.serial.packet_bus import PacketBus

HEADER = b"\xff\xff\xfd\x00"
BROADCAST = 0xFE
PING, READ, WRITE, STATUS, SYNC_READ, SYNC_WRITE = 0x01, 0x02, 0x03, 0x55, 0x82, 0x83
# X-series control table
TORQUE_ENABLE, GOAL_POSITION, PRESENT_POSITION = 64, 116, 132
TICKS_PER_TURN = 4096  # the default; robot.toml [hardware] ticks_per_turn overrides it
MAX_PACKET_BYTES = 1024  # the ROBOTIS SDK's packet buffer: a longer length field is a damaged header
# what a PING answers (model number) -> the servo's name, Protocol 2.0 servos (ROBOTIS e-manual)
MODELS = {350: "XL320", 1060: "XL430-W250", 1090: "2XL430-W250", 1070: "XC430-W150", 1080: "XC430-W240",
          1030: "XM430-W210", 1020: "XM430-W350", 1130: "XM540-W150", 1120: "XM540-W270",
          1010: "XH430-W210", 1000: "XH430-W350", 1050: "XH430-V210", 1040: "XH430-V350",
          1110: "XH540-W150", 1100: "XH540-W270", 1150: "XH540-V150", 1140: "XH540-V270",
          1170: "XW540-T260", 1180: "XW540-T140", 30: "MX-28(2.0)", 311: "MX-64(2.0)", 321: "MX-106(2.0)"}
ERRORS = {1: "result fail", 2: "instruction error", 3: "CRC error", 4: "data range error",
          5: "data length error", 6: "data limit error", 7: "access error"}


def _crc_table() -> list[int]:
    table = []
    for byte in range(256):
        crc = byte << 8
        for _ in range(8):
            crc = ((crc << 1) ^ 0x8005) if crc & 0x8000 else (crc << 1)
        table.append(crc & 0xFFFF)
    return table


_CRC_TABLE = _crc_table()


def crc16(data: bytes) -> int:
    """CRC-16 (0x8005, initial 0, not reflected), a byte at a time from a table."""
    crc = 0
    for byte in data:
        crc = ((crc << 8) & 0xFFFF) ^ _CRC_TABLE[((crc >> 8) ^ byte) & 0xFF]
    return crc


def _stuff(payload: bytes) -> bytes:
    return payload.replace(b"\xff\xff\xfd", b"\xff\xff\xfd\xfd")


def _unstuff(payload: bytes) -> bytes:
    return payload.replace(b"\xff\xff\xfd\xfd", b"\xff\xff\xfd")


def packet(servo_id: int, instruction: int, parameters: bytes = b"") -> bytes:
    """An instruction (or, with STATUS, a status) packet."""
    body = _stuff(bytes([instruction]) + parameters)
    length = len(body) + 2
    head = HEADER + bytes([servo_id, length & 0xFF, length >> 8])
    crc = crc16(head + body)
    return head + body + bytes([crc & 0xFF, crc >> 8])


@dataclass(frozen=True)
class Status:
    servo_id: int
    error: int
    parameters: bytes


def split_packets(buffer: bytearray) -> list[bytes]:
    """Remove and return the complete packets at the front of ``buffer``.  Garbage before a header
    is skipped, and so is a damaged header: a length field too small or past MAX_PACKET_BYTES, or
    a packet still incomplete when the next header has already arrived (byte stuffing keeps a
    header out of a packet's body), so one corrupt length costs that packet, not the stream."""
    out = []
    while True:
        start = buffer.find(HEADER)
        if start < 0:
            del buffer[: max(0, len(buffer) - 3)]
            return out
        del buffer[:start]
        if len(buffer) < 7:
            return out
        length = buffer[5] | (buffer[6] << 8)
        total = 7 + length
        if length < 3 or total > MAX_PACKET_BYTES:
            del buffer[:1]  # not a header after all: look for the next one
            continue
        if len(buffer) < total:
            if buffer.find(HEADER, 1) < 0:
                return out  # the rest is on its way
            del buffer[:1]
            continue
        out.append(bytes(buffer[:total]))
        del buffer[:total]


def parse(raw: bytes) -> tuple[int, int, bytes]:
    """(id, instruction, parameters) of a whole packet; ChecksumError / MalformedReply when damaged."""
    if len(raw) < 10 or not raw.startswith(HEADER):
        raise MalformedReply(f"expected a DYNAMIXEL 2.0 packet, found {raw[:12].hex(' ')}")
    length = raw[5] | (raw[6] << 8)
    if len(raw) != 7 + length:
        raise MalformedReply(f"length field says {length} bytes after it, found {len(raw) - 7}")
    expected = crc16(raw[:-2])
    found = raw[-2] | (raw[-1] << 8)
    if expected != found:
        raise ChecksumError(f"CRC 0x{found:04x}, expected 0x{expected:04x}")
    body = _unstuff(raw[7:-2])
    return raw[4], body[0], body[1:]


def parse_status(raw: bytes) -> Status:
    servo_id, instruction, rest = parse(raw)
    if instruction != STATUS or not rest:
        raise MalformedReply(f"expected a status packet (0x55), found instruction 0x{instruction:02x}")
    return Status(servo_id, rest[0] & 0x7F, rest[1:])


def ping(servo_id: int) -> bytes:
    return packet(servo_id, PING)


def read(servo_id: int, address: int, length: int) -> bytes:
    return packet(servo_id, READ, address.to_bytes(2, "little") + length.to_bytes(2, "little"))


def write(servo_id: int, address: int, data: bytes) -> bytes:
    return packet(servo_id, WRITE, address.to_bytes(2, "little") + data)


def sync_write(address: int, size: int, values: dict[int, int]) -> bytes:
    params = address.to_bytes(2, "little") + size.to_bytes(2, "little")
    for servo_id, value in values.items():
        params += bytes([servo_id]) + (value & (2 ** (8 * size) - 1)).to_bytes(size, "little")
    return packet(BROADCAST, SYNC_WRITE, params)


def sync_read(address: int, size: int, ids: list[int]) -> bytes:
    return packet(BROADCAST, SYNC_READ, address.to_bytes(2, "little") + size.to_bytes(2, "little") + bytes(ids))


def torque(servo_id: int, on: bool) -> bytes:
    return write(servo_id, TORQUE_ENABLE, bytes([1 if on else 0]))


def to_ticks(angle_rad: float, servo: ServoSpec, ticks_per_turn: int = TICKS_PER_TURN) -> int:
    """Model angle -> goal position ticks (0 rad at half a turn), with offset and direction."""
    return ticks.to_ticks(angle_rad, servo, ticks_per_turn)


def from_ticks(position: int, servo: ServoSpec, ticks_per_turn: int = TICKS_PER_TURN) -> float:
    return ticks.from_ticks(position, servo, ticks_per_turn)


def _refuse_error(status: Status) -> None:
    if status.error:
        raise RobotRefused(f"servo {status.servo_id}: {ERRORS.get(status.error, status.error)}")


def signed32(data: bytes) -> int:
    return int.from_bytes(data[:4], "little", signed=True)


class DynamixelBus(PacketBus):
    """Request/reply of DYNAMIXEL packets over an open pyserial port (one thread uses it)."""

    def __init__(self, port, timeout_s: float = 0.1):
        super().__init__(port, timeout_s)

    def send(self, data: bytes, reply_ids: list[int] | None = None) -> dict[int, Status]:
        """Write a packet and wait for the status of each of ``reply_ids`` (none: do not wait); a
        status with its error byte set raises RobotRefused."""
        self._write(data)
        return self._statuses(reply_ids, split_packets, parse_status, _refuse_error) if reply_ids else {}

    def read_positions(self, ids: list[int], size: int = 4) -> dict[int, int]:
        """SYNC READ of the present position (``size`` bytes, signed) of ``ids``."""
        statuses = self.send(sync_read(PRESENT_POSITION, size, ids), ids)
        for status in statuses.values():
            if len(status.parameters) != size:
                raise MalformedReply(f"servo {status.servo_id}: expected {size} bytes of present position, "
                                     f"found {len(status.parameters)}")
        return {servo_id: int.from_bytes(s.parameters, "little", signed=True) for servo_id, s in statuses.items()}

    def ping(self, servo_id: int) -> bool:
        try:
            return bool(self.send(ping(servo_id), [servo_id]))
        except ReplyTimeout:
            return False
