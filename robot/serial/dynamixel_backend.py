"""DynamixelBackend: ROBOTIS servos on one Protocol 2.0 bus, behind the RobotBackend interface.
Each cycle: torque changes, the goal positions of all joints in one SYNC WRITE (the host ramps
a command's duration, as DYNAMIXEL goals take effect at once), then the present positions in
one SYNC READ.  The bus is identified by a PING of every servo before anything else is written
(``robot.serial.bus_backend``)."""

from __future__ import annotations

from robot.model import RobotModel
from robot.serial import dynamixel as dx
from robot.serial.bus_backend import BusServoBackend


class DynamixelBackend(BusServoBackend):
    protocol = "DYNAMIXEL"
    kind = "dynamixel"

    def __init__(self, robot: RobotModel, device: str, baud: int = 1_000_000, timeout_s: float = 0.05,
                 cycle_s: float = 0.01, find_ports=None):
        super().__init__(robot, device, baud, timeout_s, cycle_s, find_ports)

    def _bus(self, port) -> dx.DynamixelBus:
        return dx.DynamixelBus(port, self.timeout_s)

    def _model(self, bus, servo_id: int) -> int:
        status = bus.send(dx.ping(servo_id), [servo_id])[servo_id]
        return int.from_bytes(status.parameters[:2], "little")

    def _torque(self, bus, servo_id: int, on: bool) -> None:
        bus.send(dx.torque(servo_id, on), [servo_id])

    def _torque_is_on(self, bus, servo_id: int) -> bool:
        return bus.send(dx.read(servo_id, dx.TORQUE_ENABLE, 1), [servo_id])[servo_id].parameters == b"\x01"

    def _write_goals(self, bus, ticks_by_id: dict[int, int], duration_s: float) -> dict[int, int]:
        bus.send(dx.sync_write(dx.GOAL_POSITION, 4, ticks_by_id))
        return ticks_by_id

    def _read_ticks(self, bus) -> dict[int, int]:
        return bus.read_positions(self.ids)
