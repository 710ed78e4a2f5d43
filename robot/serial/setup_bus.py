"""One servo at a time on any bus, for the servo setup assistant (robot/servo_setup.py): ping,
present position, torque, a goal, the position limits, in the servo's own ticks.  ``ping`` waits
``timeout_s`` (short: a scan pings every id), everything else the bus's own timeout.  One class per
protocol over the same codecs the backends use; ``open_setup_bus`` opens the port.  A servo that
does not answer is a ReplyTimeout (``ping`` says None instead, and raises StrayReply for a late
reply of another servo, MalformedReply for part of one); writes that need torque off (the
limits, in EEPROM) turn it off themselves."""

from __future__ import annotations

from collections.abc import Callable
from typing import TypeVar

import serial

from robot.serial import dynamixel as dx
from robot.serial import feetech as ft
from robot.serial import hiwonder as hw
from robot.serial.errors import ChecksumError, MalformedReply, PortLost, ReplyTimeout
from robot.serial.packet_bus import PacketBus

T = TypeVar("T")


def _ask_briefly(bus: PacketBus, timeout_s: float, ask: Callable[[], T]) -> T | None:
    """``ask()`` with the bus's reply timeout cut to ``timeout_s`` for it (a scan pings every id);
    None, with the bus resynchronised, when nothing answered in time.  A reply that is not the one
    asked for (StrayReply: a late one from the servo asked before; MalformedReply, ChecksumError)
    is raised after waiting ``timeout_s`` more for the rest of what was late, and dropping it.  So
    is a MalformedReply when nothing whole answered but bytes came all the same: the start of a
    late reply, dropped with the rest by the resynchronisation, which the caller must ask again."""
    patient, bus.timeout_s = bus.timeout_s, timeout_s
    try:
        return ask()
    except ReplyTimeout:
        dropped = bus.resync(0.0, flush=False)  # what comes meanwhile stays for the next ping to see
        if dropped:
            raise MalformedReply(f"{dropped} bytes of a late reply dropped with the timeout") from None
        return None
    except (MalformedReply, ChecksumError):
        bus.resync(timeout_s)
        raise
    finally:
        bus.timeout_s = patient


class _SetupBus:
    """What every setup bus holds: the open ``port`` and the protocol's bus over it."""

    bus_type: type[PacketBus]

    def __init__(self, port, timeout_s: float = 0.5):
        self.port = port
        self.bus = self.bus_type(port, timeout_s)


class DynamixelSetupBus(_SetupBus):
    name = "DYNAMIXEL"
    bus_type = dx.DynamixelBus
    bus: dx.DynamixelBus
    ticks_per_turn, center, max_ticks = 4096, 2048, 4095

    def _read(self, servo_id: int, address: int, size: int) -> bytes:
        return self.bus.send(dx.read(servo_id, address, size), [servo_id])[servo_id].parameters

    def ping(self, servo_id: int, timeout_s: float = 0.02) -> str | None:
        status = _ask_briefly(self.bus, timeout_s, lambda: self.bus.send(dx.ping(servo_id), [servo_id])[servo_id])
        if status is None:
            return None
        model = int.from_bytes(status.parameters[:2], "little")
        return dx.MODELS.get(model, f"model {model}")

    def position(self, servo_id: int) -> int:
        return dx.signed32(self._read(servo_id, dx.PRESENT_POSITION, 4))

    def torque(self, servo_id: int, on: bool) -> None:
        self.bus.send(dx.torque(servo_id, on), [servo_id])

    def move(self, servo_id: int, ticks: int, time_s: float) -> None:
        self.bus.send(dx.write(servo_id, dx.GOAL_POSITION, int(ticks).to_bytes(4, "little", signed=True)),
                      [servo_id])

    def limits(self, servo_id: int) -> tuple[int, int]:
        data = self._read(servo_id, 48, 8)  # max position limit, min position limit
        return dx.signed32(data[4:8]), dx.signed32(data[0:4])

    def set_limits(self, servo_id: int, low: int, high: int) -> None:
        self.torque(servo_id, False)
        self.bus.send(dx.write(servo_id, 48, int(high).to_bytes(4, "little") + int(low).to_bytes(4, "little")),
                      [servo_id])


class FeetechSetupBus(_SetupBus):
    name = "FEETECH"
    bus_type = ft.FeetechBus
    bus: ft.FeetechBus
    ticks_per_turn, center, max_ticks = 4096, 2048, 4095

    def ping(self, servo_id: int, timeout_s: float = 0.02) -> str | None:
        model = _ask_briefly(self.bus, timeout_s, lambda: self.bus.model(servo_id))
        return None if model is None else ft.MODELS.get(model, f"model {model}")

    def position(self, servo_id: int) -> int:
        return ft.from_word(self.bus.read(servo_id, ft.PRESENT_POSITION, 2))

    def torque(self, servo_id: int, on: bool) -> None:
        self.bus.send(ft.torque(servo_id, on), [servo_id])

    def move(self, servo_id: int, ticks: int, time_s: float) -> None:
        self.bus.send(ft.write(servo_id, ft.GOAL_POSITION, ft.goal(ticks, time_ms=round(1000 * time_s))), [servo_id])

    def limits(self, servo_id: int) -> tuple[int, int]:
        data = self.bus.read(servo_id, ft.MIN_ANGLE_LIMIT, 4)
        return int.from_bytes(data[:2], "little"), int.from_bytes(data[2:], "little")

    def set_limits(self, servo_id: int, low: int, high: int) -> None:
        self.bus.send(ft.write(servo_id, ft.LOCK, b"\x00"), [servo_id])
        self.bus.send(ft.write(servo_id, ft.MIN_ANGLE_LIMIT, int(low).to_bytes(2, "little")
                               + int(high).to_bytes(2, "little")), [servo_id])
        self.bus.send(ft.write(servo_id, ft.LOCK, b"\x01"), [servo_id])


class HiwonderSetupBus(_SetupBus):
    name = "Hiwonder"
    bus_type = hw.HiwonderBus
    bus: hw.HiwonderBus
    ticks_per_turn, center, max_ticks = hw.TICKS_PER_TURN, hw.CENTER, 1000

    def ping(self, servo_id: int, timeout_s: float = 0.02) -> str | None:
        answered = _ask_briefly(self.bus, timeout_s, lambda: self.bus.request(servo_id, hw.ID_READ)[0])
        return "LX" if answered == servo_id else None

    def position(self, servo_id: int) -> int:
        return self.bus.position(servo_id)

    def torque(self, servo_id: int, on: bool) -> None:
        self.bus.send(hw.load(servo_id, on))

    def move(self, servo_id: int, ticks: int, time_s: float) -> None:
        self.bus.send(hw.move_time(servo_id, ticks, round(1000 * time_s)))

    def limits(self, servo_id: int) -> tuple[int, int]:
        data = self.bus.request(servo_id, hw.ANGLE_LIMIT_READ)
        return int.from_bytes(data[:2], "little"), int.from_bytes(data[2:], "little")

    def set_limits(self, servo_id: int, low: int, high: int) -> None:
        self.bus.send(hw.angle_limits(servo_id, low, high))


SETUP_BUSES = {"dynamixel": DynamixelSetupBus, "feetech": FeetechSetupBus, "hiwonder": HiwonderSetupBus}


def open_setup_bus(protocol: str, device: str, baud: int, ticks_per_turn: int | None = None):
    """The setup bus of ``protocol`` on ``device`` (PortLost when it cannot be opened);
    ``ticks_per_turn`` from robot.toml overrides the protocol's usual resolution."""
    if protocol not in SETUP_BUSES:
        raise ValueError(f"protocol: expected one of {', '.join(SETUP_BUSES)}, found {protocol!r}")
    try:
        port = serial.serial_for_url(device, baudrate=baud, timeout=0.01, write_timeout=1.0)
    except (serial.SerialException, OSError, ValueError) as exc:
        raise PortLost(f"{device}: cannot open ({exc})") from None
    bus = SETUP_BUSES[protocol](port)
    if ticks_per_turn is not None and protocol != "hiwonder":
        bus.ticks_per_turn, bus.center, bus.max_ticks = ticks_per_turn, ticks_per_turn // 2, ticks_per_turn - 1
    return bus
