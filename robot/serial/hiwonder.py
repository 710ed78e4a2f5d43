"""Hiwonder / LewanSoul LX bus servos (LX-16A, LX-224, the HTS/LX servos of AiNex and TonyPi):
packets as pure encode/decode functions and a small bus over a pyserial port.  No maker's
package exists, so this codec is the project's own, tested against the protocol description's
frames.

    55 55 | id | length | command | parameters | checksum

``length`` counts itself, the command, the parameters and the checksum (parameters + 3); the
checksum is the inverted low byte of the sum of id, length, command and parameters.  Writes get
no reply; a read is answered with a packet of the same command.  Positions are 0-1000 over 240
degrees (500 in the middle), little endian, signed in a position reply; times are milliseconds.
"""

from __future__ import annotations

from robot.serial.checksum_frames import checksum, split_frames
from robot.serial.errors import ChecksumError, MalformedReply, StrayReply
from robot.serial.packet_bus import PacketBus

HEADER = b"\x55\x55"
BROADCAST = 0xFE
MOVE_TIME_WRITE, MOVE_TIME_READ, MOVE_TIME_WAIT_WRITE, MOVE_START, MOVE_STOP = 1, 2, 7, 11, 12
ID_WRITE, ID_READ, OFFSET_ADJUST, OFFSET_WRITE, OFFSET_READ = 13, 14, 17, 18, 19
ANGLE_LIMIT_WRITE, ANGLE_LIMIT_READ, VIN_LIMIT_WRITE, VIN_LIMIT_READ = 20, 21, 22, 23
TEMP_MAX_LIMIT_WRITE, TEMP_MAX_LIMIT_READ, TEMP_READ, VIN_READ, POS_READ = 24, 25, 26, 27, 28
MODE_WRITE, MODE_READ, LOAD_WRITE, LOAD_READ, LED_WRITE, LED_READ, LED_ERROR_WRITE, LED_ERROR_READ = (
    29, 30, 31, 32, 33, 34, 35, 36)
# the parameter bytes of each read's reply
REPLY_BYTES = {MOVE_TIME_READ: 4, ID_READ: 1, OFFSET_READ: 1, ANGLE_LIMIT_READ: 4, VIN_LIMIT_READ: 4,
               TEMP_MAX_LIMIT_READ: 1, TEMP_READ: 1, VIN_READ: 2, POS_READ: 2, MODE_READ: 4, LOAD_READ: 1,
               LED_READ: 1, LED_ERROR_READ: 1}
TICKS_PER_TURN = 1500  # 1000 ticks over 240 degrees
CENTER = 500
MAX_POSITION = 1000
MAX_TIME_MS = 30000


def packet(servo_id: int, command: int, parameters: bytes = b"") -> bytes:
    body = bytes([servo_id, len(parameters) + 3, command]) + parameters
    return HEADER + body + bytes([checksum(body)])


def _frame_bytes(buffer: bytearray) -> int | None:
    if (buffer[2] == 0x55 and buffer[3] == 0x55) or buffer[3] < 3:  # 55 55 55 ...: the header starts later
        return None
    return 3 + buffer[3]


def split_packets(buffer: bytearray) -> list[bytes]:
    """Remove and return the whole packets with a good checksum at the front of ``buffer``; a
    damaged one is skipped a byte at a time, so it costs that packet only."""
    return split_frames(buffer, HEADER, _frame_bytes)


def parse(raw: bytes) -> tuple[int, int, bytes]:
    """(id, command, parameters) of a whole packet."""
    if len(raw) < 6 or not raw.startswith(HEADER):
        raise MalformedReply(f"expected a Hiwonder bus servo packet, found {raw[:12].hex(' ')}")
    if raw[3] != len(raw) - 3:
        raise MalformedReply(f"length field says {raw[3]}, found {len(raw) - 3}")
    if checksum(raw[2:-1]) != raw[-1]:
        raise ChecksumError(f"checksum 0x{raw[-1]:02x}, expected 0x{checksum(raw[2:-1]):02x}")
    return raw[2], raw[4], raw[5:-1]


def u16(value: int) -> bytes:
    return int(value).to_bytes(2, "little")


def clamp_position(position: int) -> int:
    """The position a MOVE_TIME_WRITE sends for ``position``: within 0-1000."""
    return min(max(int(position), 0), MAX_POSITION)


def move_time(servo_id: int, position: int, time_ms: int) -> bytes:
    """Move to ``position`` (0-1000) in ``time_ms`` (0-30000), linearly; the servo times the move."""
    position = clamp_position(position)
    time_ms = min(max(int(time_ms), 0), MAX_TIME_MS)
    return packet(servo_id, MOVE_TIME_WRITE, u16(position) + u16(time_ms))


def load(servo_id: int, on: bool) -> bytes:
    """Torque on (load) or off (unload: the servo can be turned by hand)."""
    return packet(servo_id, LOAD_WRITE, bytes([1 if on else 0]))


def read(servo_id: int, command: int) -> bytes:
    return packet(servo_id, command)


def angle_limits(servo_id: int, low: int, high: int) -> bytes:
    return packet(servo_id, ANGLE_LIMIT_WRITE, u16(low) + u16(high))


class HiwonderBus(PacketBus):
    """Request/reply of LX packets over an open pyserial port (one thread uses it)."""

    def __init__(self, port, timeout_s: float = 0.05):
        super().__init__(port, timeout_s)

    def send(self, data: bytes) -> None:
        self._write(data)

    def request(self, servo_id: int, command: int) -> bytes:
        """The parameters of ``servo_id``'s reply to the read ``command``."""
        self.send(read(servo_id, command))
        for batch in self._arrivals(split_packets, lambda: f"reply from servo {servo_id}"):
            for raw in batch:
                reply_id, reply_command, params = parse(raw)
                if reply_command == command and reply_id == servo_id:
                    if len(params) != REPLY_BYTES[command]:
                        raise MalformedReply(f"servo {servo_id}: expected {REPLY_BYTES[command]} bytes "
                                             f"in reply to command {command}, found {len(params)}")
                    return params
                message = (f"reply from servo {reply_id} to command {reply_command}, "
                           f"expected servo {servo_id} to command {command}")
                raise MalformedReply(message) if reply_id == servo_id else StrayReply(reply_id, message)
        raise AssertionError("unreachable: the arrivals end only by raising")

    def position(self, servo_id: int) -> int:
        return int.from_bytes(self.request(servo_id, POS_READ), "little", signed=True)

    def resync(self, quiet_s: float = 0.01, flush: bool = True) -> int:
        return super().resync(quiet_s, flush)
