"""The emulated robot as a bus of FEETECH STS3215 servos (ids from robot.toml).  Qt-free, no port:
``FeetechResponder.feed`` takes the bytes a host sent and returns the status packets, each with
its servo's return delay, that ``robot.emulators.pty_robot.PtyEmulator`` writes back.

Each servo keeps the STS3215's memory table (little-endian words, sign and magnitude): PING, READ
and WRITE of any address and length, REG WRITE / ACTION, SYNC WRITE and SYNC READ.  What the
servo does not take is not an error it reports: a write to a read-only address, or to EEPROM
(addresses below 40) while Lock (55) is 1, changes nothing and is answered as usual, as the
status byte carries only the fault bits (voltage, angle sensor, overheat, overcurrent, overload;
``inject_fault`` sets them).  A packet with a bad checksum, a broadcast and an id on no servo get
no answer; Response Status Level (8) 0 answers only PING and READ; Return Delay (7) is 2 us a
unit.  A goal (42) is clamped to the angle limits (9, 11) and followed at Goal Speed (46, steps/s),
or in Goal Time (44, ms), or at full speed (both 0); Torque Enable 128 makes the present position
2048 by setting Offset (31).
"""

from __future__ import annotations

import math

from robot.emulators.servo_table import ControlTable, Item, TableError
from robot.serial import feetech as ft
from robot.serial import ticks as servo_ticks
from robot.serial.errors import ChecksumError, MalformedReply

MODEL_NUMBER = 777  # STS3215
STEPS_PER_TURN = 4096
FULL_SPEED_RAD_S = math.radians(60) / 0.222  # STS3215 at 7.4 V, no load
BAUD_CODES = {1_000_000: 0, 500_000: 1, 250_000: 2, 128_000: 3, 115_200: 4, 76_800: 5, 57_600: 6, 38_400: 7}
TABLE_BYTES = 71
EEPROM_END = 40


def sts3215_items(servo_id: int, baud_code: int) -> list[Item]:
    ro = {"writable": False}
    rom = {"eeprom": True}
    return [
        Item("firmware_major", 0, 1, 3, **ro), Item("firmware_minor", 1, 1, 6, **ro),
        Item("model_number", 3, 2, MODEL_NUMBER, **ro),
        Item("id", 5, 1, servo_id, low=0, high=253, **rom), Item("baud_rate", 6, 1, baud_code, low=0, high=7, **rom),
        Item("return_delay", 7, 1, 0, **rom), Item("response_status_level", 8, 1, 1, low=0, high=1, **rom),
        Item("min_angle_limit", 9, 2, 0, **rom), Item("max_angle_limit", 11, 2, 4095, **rom),
        Item("max_temperature_limit", 13, 1, 70, **rom), Item("max_voltage_limit", 14, 1, 140, **rom),
        Item("min_voltage_limit", 15, 1, 40, **rom), Item("max_torque_limit", 16, 2, 1000, **rom),
        Item("phase", 18, 1, 12, **rom), Item("unloading_condition", 19, 1, 44, **rom),
        Item("led_alarm_condition", 20, 1, 47, **rom), Item("p_coefficient", 21, 1, 32, **rom),
        Item("d_coefficient", 22, 1, 32, **rom), Item("i_coefficient", 23, 1, 0, **rom),
        Item("minimum_startup_force", 24, 2, 16, **rom), Item("cw_dead_zone", 26, 1, 1, **rom),
        Item("ccw_dead_zone", 27, 1, 1, **rom), Item("protection_current", 28, 2, 500, **rom),
        Item("angular_resolution", 30, 1, 1, **rom), Item("offset", 31, 2, 0, **rom),
        Item("mode", 33, 1, 0, low=0, high=3, **rom), Item("protective_torque", 34, 1, 20, **rom),
        Item("protection_time", 35, 1, 200, **rom), Item("overload_torque", 36, 1, 80, **rom),
        Item("speed_p", 37, 1, 10, **rom), Item("overcurrent_protection_time", 38, 1, 200, **rom),
        Item("velocity_i", 39, 1, 200, **rom),
        Item("torque_enable", 40, 1, 1), Item("acceleration", 41, 1, 0), Item("goal_position", 42, 2, 2048),
        Item("goal_time", 44, 2, 0), Item("goal_speed", 46, 2, 0), Item("torque_limit", 48, 2, 1000),
        Item("lock", 55, 1, 1, low=0, high=1),
        Item("present_position", 56, 2, 2048, **ro), Item("present_speed", 58, 2, 0, **ro),
        Item("present_load", 60, 2, 0, **ro), Item("present_voltage", 62, 1, 74, **ro),
        Item("present_temperature", 63, 1, 30, **ro), Item("async_write_flag", 64, 1, 0, **ro),
        Item("status", 65, 1, 0, **ro), Item("moving", 66, 1, 0, **ro), Item("present_current", 69, 2, 0, **ro),
    ]


class FeetechResponder:
    """The emulated robot's joints as STS3215 servos; one instance per bus."""

    def __init__(self, robot, baud: int | None = None):
        self.robot = robot  # an EmulatedRobot
        self.servos = [robot.robot.servos[j] for j in robot.robot.joint_names]
        self.ticks = servo_ticks.resolution(robot.robot.sidecar, "feetech", STEPS_PER_TURN)
        code = BAUD_CODES.get(baud or 1_000_000, 0)
        self.tables = [ControlTable(sts3215_items(s.id, code), TABLE_BYTES) for s in self.servos]
        self.joint_of = {s.id: k for k, s in enumerate(self.servos)}
        self.faults = [0] * len(self.servos)
        self._registered: dict[int, tuple[int, bytes]] = {}
        self._buffer = bytearray()
        robot.speed_rad_s[:] = FULL_SPEED_RAD_S
        for joint, table in enumerate(self.tables):
            self._refresh(joint)
            table.set("goal_position", table.get("present_position"))

    def inject_fault(self, servo_id: int, bits: int) -> None:
        """Make the servo report fault ``bits`` (ft.FAULTS) in every status from now on."""
        self.faults[self.joint_of[servo_id]] = bits

    def _raw(self, joint: int, angle_rad: float) -> int:
        return servo_ticks.to_ticks(angle_rad, self.servos[joint], self.ticks)

    def _refresh(self, joint: int) -> None:
        robot, table = self.robot, self.tables[joint]
        offset = ft.from_sign_magnitude(table.get("offset"), 11)
        table.set("present_position", ft.sign_magnitude(self._raw(joint, robot.position[joint]) - offset, 15))
        table.set("torque_enable", int(robot.powered[joint]))
        gap = robot.target[joint] - robot.position[joint]
        moving = bool(robot.powered[joint]) and abs(gap) * STEPS_PER_TURN / (2 * math.pi) >= 1
        table.set("moving", int(moving))
        steps_s = round(robot.speed_rad_s[joint] * STEPS_PER_TURN / (2 * math.pi)) if moving else 0
        table.set("present_speed", ft.sign_magnitude(steps_s if gap >= 0 else -steps_s, 15))
        table.set("status", self.faults[joint])

    def _table(self, joint: int) -> ControlTable:
        """``joint``'s table, its live items (present position, speed, moving, ...) brought up to
        the emulated robot (only a read needs them, so only the servos read are refreshed)."""
        self._refresh(joint)
        return self.tables[joint]

    def _applied(self, joint: int, names: set[str]) -> None:
        robot, table = self.robot, self.tables[joint]
        if "torque_enable" in names:
            value = table.get("torque_enable")
            if value == 128:  # this position becomes the middle: 2048
                table.set("offset", ft.sign_magnitude(self._raw(joint, robot.position[joint]) - 2048, 11))
                value = int(robot.powered[joint])
                table.set("torque_enable", value)
            robot.powered[joint] = bool(value)
            robot.target[joint] = robot.position[joint]
            self._refresh(joint)
            table.set("goal_position", table.get("present_position"))
        if names & {"goal_position", "goal_time", "goal_speed"} and robot.powered[joint]:
            low, high = table.get("min_angle_limit"), table.get("max_angle_limit")
            position = ft.from_sign_magnitude(table.get("goal_position"), 15)
            if low < high:  # equal limits: wheel mode, no position control
                position = min(max(position, low), high)
            raw = position + ft.from_sign_magnitude(table.get("offset"), 11)
            angle = robot.set_goal(joint, servo_ticks.from_ticks(raw, self.servos[joint], self.ticks))
            speed = abs(ft.from_sign_magnitude(table.get("goal_speed"), 15)) * 2 * math.pi / STEPS_PER_TURN
            time_s = table.get("goal_time") / 1000
            if speed > 0:
                robot.speed_rad_s[joint] = min(speed, FULL_SPEED_RAD_S)
            elif time_s > 0:
                robot.speed_rad_s[joint] = min(abs(angle - robot.position[joint]) / time_s, FULL_SPEED_RAD_S)
            else:
                robot.speed_rad_s[joint] = FULL_SPEED_RAD_S
        if "id" in names:
            self.joint_of = {table.get("id"): k for k, table in enumerate(self.tables)}

    def _write(self, joint: int, address: int, data: bytes) -> None:
        """Write what the servo takes; the rest is ignored, as on the servo."""
        table = self.tables[joint]
        if address < EEPROM_END and table.get("lock"):
            return
        result = table.write(address, data, torque_on=False)
        if not isinstance(result, TableError):
            self._applied(joint, {item.name for item in result})

    def _status(self, servo_id: int, data: bytes = b"") -> bytes:
        return ft.packet(servo_id, self.faults[self.joint_of[servo_id]], data)

    def delay_s(self, servo_id: int) -> float:
        joint = self.joint_of.get(servo_id)
        return 0.0 if joint is None else 2e-6 * self.tables[joint].get("return_delay")

    def feed(self, data: bytes, now: float) -> list[tuple[float, bytes]]:
        self._buffer.extend(data)
        replies = []
        for raw in ft.split_packets(self._buffer):
            try:
                servo_id, instruction, params = ft.parse(raw)
            except (ChecksumError, MalformedReply):
                continue
            with self.robot.lock:
                self.robot.advance(now)
                replies.extend(self._answer(servo_id, instruction, params))
        return [(self.delay_s(reply[2]), reply) for reply in replies]

    def _answer(self, servo_id: int, instruction: int, params: bytes) -> list[bytes]:
        if instruction == ft.SYNC_WRITE and servo_id == ft.BROADCAST and len(params) >= 2:
            address, size = params[0], params[1]
            for k in range(2, len(params) - size, size + 1):
                joint = self.joint_of.get(params[k])
                if joint is not None:
                    self._write(joint, address, params[k + 1:k + 1 + size])
            return []
        if instruction == ft.SYNC_READ and servo_id == ft.BROADCAST and len(params) >= 2:
            address, size = params[0], params[1]
            out = []
            for sid in params[2:]:
                joint = self.joint_of.get(sid)
                result = None if joint is None else self._table(joint).read(address, size)
                if isinstance(result, bytes):
                    out.append(self._status(sid, result))
            return out
        targets = sorted(self.joint_of) if servo_id == ft.BROADCAST else [servo_id]
        replies = []
        for sid in (i for i in targets if i in self.joint_of):
            joint = self.joint_of[sid]
            data = b""
            if instruction == ft.READ and len(params) == 2:
                result = self._table(joint).read(params[0], params[1])
                if isinstance(result, TableError):
                    continue  # past the end of the table: no answer
                data = result
            elif instruction in (ft.WRITE, ft.REG_WRITE) and len(params) >= 2:
                if instruction == ft.WRITE:
                    self._write(joint, params[0], params[1:])
                else:
                    self._registered[sid] = (params[0], params[1:])
            elif instruction == ft.ACTION:
                if sid in self._registered:
                    self._write(joint, *self._registered.pop(sid))
            elif instruction != ft.PING:
                continue
            if servo_id == ft.BROADCAST:
                continue
            level = self.tables[joint].get("response_status_level")
            if level == 1 or instruction in (ft.PING, ft.READ):
                replies.append(self._status(sid, data))
        return replies
