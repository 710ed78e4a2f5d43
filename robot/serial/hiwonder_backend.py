"""HiwonderBackend: Hiwonder / LewanSoul LX bus servos behind the RobotBackend interface.  The
servos time a move themselves, so a command goes out once per servo (MOVE_TIME_WRITE with the
time left) instead of a goal each cycle; each cycle reads every position (POS_READ, one servo at a
time: the protocol has no sync read or write).  Torque is LOAD_OR_UNLOAD_WRITE.  The servos have
no model number: the bus is identified by each servo answering ID_READ with its id, and its angle
limits (kept in the servo's memory), before anything else is written.

Positions are 0-1000 over 240 degrees, 500 in the middle: robot.toml ``ticks_per_turn = 1500``."""

from __future__ import annotations

from robot.model import RobotModel
from robot.serial import hiwonder as hw
from robot.serial.bus_backend import BusServoBackend
from robot.serial.errors import MalformedReply


class HiwonderBackend(BusServoBackend):
    protocol = "Hiwonder"
    kind = "hiwonder"
    native_ticks = hw.TICKS_PER_TURN
    center = hw.CENTER
    servo_ramps = True

    def __init__(self, robot: RobotModel, device: str, baud: int = 115_200, timeout_s: float = 0.05,
                 cycle_s: float = 0.02, find_ports=None):
        super().__init__(robot, device, baud, timeout_s, cycle_s, find_ports)

    def _bus(self, port) -> hw.HiwonderBus:
        return hw.HiwonderBus(port, self.timeout_s)

    def _model(self, bus, servo_id: int) -> str:
        answered = bus.request(servo_id, hw.ID_READ)[0]
        if answered != servo_id:
            raise MalformedReply(f"servo {servo_id} says it is servo {answered}")
        limits = bus.request(servo_id, hw.ANGLE_LIMIT_READ)
        return f"LX[{int.from_bytes(limits[:2], 'little')}-{int.from_bytes(limits[2:], 'little')}]"

    def _torque(self, bus, servo_id: int, on: bool) -> None:
        bus.send(hw.load(servo_id, on))

    def _torque_is_on(self, bus, servo_id: int) -> bool:
        return bus.request(servo_id, hw.LOAD_READ) != b"\x00"

    def _write_goals(self, bus, ticks_by_id: dict[int, int], duration_s: float) -> dict[int, int]:
        written = {i: hw.clamp_position(t) for i, t in ticks_by_id.items()}
        bus.send(b"".join(hw.move_time(i, t, round(1000 * duration_s)) for i, t in written.items()))
        return written

    def _read_ticks(self, bus) -> dict[int, int]:
        return {servo_id: bus.position(servo_id) for servo_id in self.ids}
