"""FeetechBackend: FEETECH STS/SMS (or SCS) servos on one bus, behind the RobotBackend interface.
Each cycle: torque changes, goal position, time and speed of all joints in one SYNC WRITE (the
host ramps a command's duration; speed 0 is the servo's full speed), then present position,
speed and load in one SYNC READ (SCS servos, which have no SYNC READ: a READ each).  The bus is
identified by PING and model number of every servo before anything else is written; SCS servos
are told apart by their model number, which reads byte-swapped as little endian."""

from __future__ import annotations

import math

import numpy as np

from robot.model import RobotModel
from robot.serial import feetech as ft
from robot.serial.bus_backend import BusServoBackend
from robot.serial.errors import MalformedReply, RobotRefused

LOAD_FULL = 1000  # present load in 0.1 % of the maximum torque


class FeetechBackend(BusServoBackend):
    """``present_load``: each joint's load as a fraction of the servo's maximum torque (signed);
    ``present_speed_rad_s``: the servos' own speed reading."""

    protocol = "FEETECH"
    kind = "feetech"

    def __init__(self, robot: RobotModel, device: str, baud: int = 1_000_000, timeout_s: float = 0.05,
                 cycle_s: float = 0.01, find_ports=None):
        super().__init__(robot, device, baud, timeout_s, cycle_s, find_ports)
        self.big_endian = False
        self.present_load = np.zeros(robot.n_joints)
        self.present_speed_rad_s = np.zeros(robot.n_joints)
        self._reported_faults: dict[int, int] = {}

    def _bus(self, port) -> ft.FeetechBus:
        return ft.FeetechBus(port, self.timeout_s, self.big_endian)

    def _model(self, bus, servo_id: int) -> int:
        bus.send(ft.ping(servo_id), [servo_id])
        raw = bus.read(servo_id, ft.MODEL_NUMBER, 2)
        if int.from_bytes(raw, "big") in ft.SCS_MODELS:
            self.big_endian = bus.big_endian = True
        return int.from_bytes(raw, "big" if bus.big_endian else "little")

    def _torque(self, bus, servo_id: int, on: bool) -> None:
        bus.send(ft.torque(servo_id, on), [servo_id])

    def _torque_is_on(self, bus, servo_id: int) -> bool:
        return bus.read(servo_id, ft.TORQUE_ENABLE, 1) != b"\x00"

    def _write_goals(self, bus, ticks_by_id: dict[int, int], duration_s: float) -> dict[int, int]:
        goals = {i: ft.goal(t, big_endian=self.big_endian) for i, t in ticks_by_id.items()}
        bus.send(ft.sync_write(ft.GOAL_POSITION, 6, goals))
        return {i: ft.from_word(g[:2], 15, self.big_endian) for i, g in goals.items()}

    def _read_ticks(self, bus) -> dict[int, int]:
        if self.big_endian:
            return bus.read_words(self.ids, ft.PRESENT_POSITION)
        statuses = bus.send(ft.sync_read(ft.PRESENT_POSITION, 6, self.ids), self.ids)
        ticks = {}
        for joint, servo_id in enumerate(self.ids):
            data = statuses[servo_id].parameters
            if len(data) != 6:
                raise MalformedReply(f"servo {servo_id}: expected 6 bytes from address {ft.PRESENT_POSITION}, "
                                     f"found {len(data)}")
            ticks[servo_id] = ft.from_word(data[0:2])
            self.present_speed_rad_s[joint] = ft.from_word(data[2:4]) * 2 * math.pi / self.ticks
            self.present_load[joint] = ft.from_word(data[4:6], 10) / LOAD_FULL
        return ticks

    def _report(self, bus) -> None:
        if bus.faults != self._reported_faults:
            self._reported_faults = dict(bus.faults)
            if bus.faults:
                self._fail(RobotRefused("; ".join(f"servo {i}: {ft.faults(bits)}" for i, bits in bus.faults.items())))
