"""FEETECH STS/SMS (and SCS) bus servos: packets as pure encode/decode functions and a small bus
that does request/reply over a pyserial port.  The packet format is DYNAMIXEL Protocol 1.0's:

    FF FF | id | length | instruction (or, in a status, the error byte) | parameters | checksum

``length`` counts instruction + parameters + checksum; the checksum is the inverted low byte of
the sum of id, length, instruction and parameters.  No byte stuffing: a damaged packet is found by
its checksum and ``split_packets`` steps one byte on.  STS/SMS servos store words little endian,
SCS servos big endian (``big_endian``); signed values are sign and magnitude (bit 15 for
positions and speeds, bit 10 for the load), not two's complement.

The status byte carries the servo's fault bits (``FAULTS``); a status with faults still carries
its data.  STS/SMS servos answer SYNC READ (one status per id, in the packet's order); SCS servos
do not, so ``FeetechBus.read_words`` reads them one by one.
"""

from __future__ import annotations

from dataclasses import dataclass

from robot.serial.checksum_frames import checksum, split_frames
from robot.serial.errors import ChecksumError, MalformedReply
from robot.serial.packet_bus import PacketBus

BROADCAST = 0xFE
PING, READ, WRITE, REG_WRITE, ACTION, SYNC_READ, SYNC_WRITE = 0x01, 0x02, 0x03, 0x04, 0x05, 0x82, 0x83
# STS/SMS memory table (the SCS series keeps the same addresses for these)
MODEL_NUMBER, ID, RETURN_DELAY, MIN_ANGLE_LIMIT, MAX_ANGLE_LIMIT = 3, 5, 7, 9, 11
TORQUE_ENABLE, ACCELERATION, GOAL_POSITION, GOAL_TIME, GOAL_SPEED, LOCK = 40, 41, 42, 44, 46, 55
PRESENT_POSITION, PRESENT_SPEED, PRESENT_LOAD, PRESENT_VOLTAGE, PRESENT_TEMPERATURE = 56, 58, 60, 62, 63
MOVING = 66
TICKS_PER_TURN = 4096  # STS3215; SCS servos: 1024 ticks over their range (robot.toml ticks_per_turn)
FAULTS = {0x01: "input voltage", 0x02: "angle sensor", 0x04: "overheat", 0x08: "overcurrent",
          0x20: "overload"}
SCS_MODELS = {1284: "SCS0009"}  # big endian: their model number reads byte-swapped as little endian
MODELS = {777: "STS3215", 2825: "STS3250", **SCS_MODELS}


def packet(servo_id: int, instruction: int, parameters: bytes = b"") -> bytes:
    """An instruction packet, or (with the error byte as ``instruction``) a status packet."""
    body = bytes([servo_id, len(parameters) + 2, instruction]) + parameters
    return b"\xff\xff" + body + bytes([checksum(body)])


@dataclass(frozen=True)
class Status:
    servo_id: int
    error: int  # fault bits (FAULTS)
    parameters: bytes


def faults(error: int) -> str:
    return ", ".join(name for bit, name in FAULTS.items() if error & bit) or f"0x{error:02x}"


def _frame_bytes(buffer: bytearray) -> int | None:
    if buffer[2] == 0xFF or buffer[3] < 2:  # FF FF FF: the header starts one byte later
        return None
    return 4 + buffer[3]


def split_packets(buffer: bytearray) -> list[bytes]:
    """Remove and return the whole packets with a good checksum at the front of ``buffer``.
    Bytes before a header, and a header whose packet fails its checksum, are skipped one byte at a
    time, so a damaged packet costs that packet and the stream goes on."""
    return split_frames(buffer, b"\xff\xff", _frame_bytes)


def parse(raw: bytes) -> tuple[int, int, bytes]:
    """(id, instruction or error byte, parameters) of a whole packet."""
    if len(raw) < 6 or not raw.startswith(b"\xff\xff"):
        raise MalformedReply(f"expected a FEETECH packet, found {raw[:12].hex(' ')}")
    if raw[3] != len(raw) - 4:
        raise MalformedReply(f"length field says {raw[3]} bytes after it, found {len(raw) - 4}")
    if checksum(raw[2:-1]) != raw[-1]:
        raise ChecksumError(f"checksum 0x{raw[-1]:02x}, expected 0x{checksum(raw[2:-1]):02x}")
    return raw[2], raw[4], raw[5:-1]


def parse_status(raw: bytes) -> Status:
    servo_id, error, params = parse(raw)
    return Status(servo_id, error, params)


def ping(servo_id: int) -> bytes:
    return packet(servo_id, PING)


def read(servo_id: int, address: int, length: int) -> bytes:
    return packet(servo_id, READ, bytes([address, length]))


def write(servo_id: int, address: int, data: bytes) -> bytes:
    return packet(servo_id, WRITE, bytes([address]) + data)


def sync_write(address: int, size: int, data: dict[int, bytes]) -> bytes:
    params = bytes([address, size])
    for servo_id, values in data.items():
        if len(values) != size:
            raise ValueError(f"servo {servo_id}: expected {size} bytes, found {len(values)}")
        params += bytes([servo_id]) + values
    return packet(BROADCAST, SYNC_WRITE, params)


def sync_read(address: int, size: int, ids: list[int]) -> bytes:
    return packet(BROADCAST, SYNC_READ, bytes([address, size]) + bytes(ids))


def torque(servo_id: int, on: bool) -> bytes:
    return write(servo_id, TORQUE_ENABLE, bytes([1 if on else 0]))


def sign_magnitude(value: int, sign_bit: int = 15) -> int:
    """A signed value as the servo's raw number: the magnitude (capped) below ``sign_bit``, the
    sign in it."""
    magnitude = min(abs(int(value)), (1 << sign_bit) - 1)
    return magnitude | ((1 << sign_bit) if value < 0 else 0)


def from_sign_magnitude(raw: int, sign_bit: int = 15) -> int:
    magnitude = raw & ((1 << sign_bit) - 1)
    return -magnitude if raw & (1 << sign_bit) else magnitude


def word(value: int, sign_bit: int = 15, big_endian: bool = False) -> bytes:
    """A signed value as the servo's sign-and-magnitude 16-bit word."""
    return sign_magnitude(value, sign_bit).to_bytes(2, "big" if big_endian else "little")


def from_word(data: bytes, sign_bit: int = 15, big_endian: bool = False) -> int:
    return from_sign_magnitude(int.from_bytes(data[:2], "big" if big_endian else "little"), sign_bit)


def goal(position: int, speed: int = 0, time_ms: int = 0, big_endian: bool = False) -> bytes:
    """Goal position, goal time and goal speed (addresses 42-47): one write moves the servo."""
    return word(position, 15, big_endian) + word(time_ms, 15, big_endian) + word(speed, 15, big_endian)


class FeetechBus(PacketBus):
    """Request/reply of FEETECH packets over an open pyserial port (one thread uses it).
    ``faults``: the fault bits each servo last reported (the data still counts)."""

    def __init__(self, port, timeout_s: float = 0.05, big_endian: bool = False):
        super().__init__(port, timeout_s)
        self.big_endian = big_endian
        self.faults: dict[int, int] = {}

    def _note_faults(self, status: Status) -> None:
        if status.error:
            self.faults[status.servo_id] = status.error
        else:
            self.faults.pop(status.servo_id, None)

    def send(self, data: bytes, reply_ids: list[int] | None = None) -> dict[int, Status]:
        """Write a packet and wait for the status of each of ``reply_ids`` (none: do not wait)."""
        self._write(data)
        return self._statuses(reply_ids, split_packets, parse_status, self._note_faults) if reply_ids else {}

    def read(self, servo_id: int, address: int, length: int) -> bytes:
        data = self.send(read(servo_id, address, length), [servo_id])[servo_id].parameters
        if len(data) != length:
            raise MalformedReply(f"servo {servo_id}: expected {length} bytes from address {address}, "
                                 f"found {len(data)}")
        return data

    def read_words(self, ids: list[int], address: int) -> dict[int, int]:
        """The signed word at ``address`` of each of ``ids``, a READ each (for SCS servos, which
        have no SYNC READ)."""
        return {i: from_word(self.read(i, address, 2), 15, self.big_endian) for i in ids}

    def model(self, servo_id: int) -> int:
        """PING, then the model number (as the FEETECH SDK's ping does)."""
        self.send(ping(servo_id), [servo_id])
        return int.from_bytes(self.read(servo_id, MODEL_NUMBER, 2), "big" if self.big_endian else "little")
