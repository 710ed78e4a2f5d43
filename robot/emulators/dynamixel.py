"""The emulated robot as a bus of DYNAMIXEL XM430-W350 servos (Protocol 2.0, ids from robot.toml).
Qt-free, no port: ``DynamixelResponder.feed`` takes the bytes a host sent and returns the status
packets, each with the servo's return delay, that ``robot.emulators.pty_robot.PtyEmulator`` writes back.

Each servo keeps the XM430's control table (e-manual addresses, sizes, defaults): PING (also
broadcast), READ and WRITE of any address and length, REG WRITE / ACTION, REBOOT, SYNC and BULK
READ / WRITE.  Status packets carry the Protocol 2.0 error numbers: 2 an unknown instruction, 3 a
CRC error, 4 a value out of an item's range, 5 part of an item written, 6 a goal position outside
the position limits, 7 a write of a read only, undefined or (with torque on) EEPROM address,
or a read past the table's end (reserved bytes read as zeros).  Status Return
Level (68) and Return Delay Time (9, 2 us a unit) are honoured; a broadcast gets no status, and an
id on no servo never answers.  Goal Position moves the joint at Profile Velocity (112; 0 = the
emulated servo's full speed); Homing Offset (20) shifts Present Position.  Indirect addresses
(168-661) are not emulated: writing them is an access error.
"""

from __future__ import annotations

import math
import time

from robot.emulators.servo_table import ControlTable, Item, TableError
from robot.serial import dynamixel as dx
from robot.serial import ticks as servo_ticks
from robot.serial.errors import ChecksumError, MalformedReply

MODEL_NUMBER = 1020  # XM430-W350
FIRMWARE = 45
PROFILE_VELOCITY_RAD_S = 0.229 * 2 * math.pi / 60  # one unit of Profile Velocity (0.229 rev/min)
REG_WRITE, ACTION, FACTORY_RESET, REBOOT, BULK_READ, BULK_WRITE = 0x04, 0x05, 0x06, 0x08, 0x92, 0x93
ERROR_OF = {TableError.ACCESS: 7, TableError.RANGE: 4, TableError.LENGTH: 5, TableError.LIMIT: 6}
BAUD_CODES = {9600: 0, 57600: 1, 115200: 2, 1_000_000: 3, 2_000_000: 4, 3_000_000: 5, 4_000_000: 6,
              4_500_000: 7}
TABLE_BYTES = 662


def xm430_items(servo_id: int, baud_code: int) -> list[Item]:
    """The XM430-W350 control table (Protocol 2.0), without the indirect addresses."""
    ro = {"writable": False}
    rom = {"eeprom": True}
    return [
        Item("model_number", 0, 2, MODEL_NUMBER, **ro), Item("model_information", 2, 4, 0, **ro),
        Item("firmware_version", 6, 1, FIRMWARE, **ro),
        Item("id", 7, 1, servo_id, low=0, high=252, **rom), Item("baud_rate", 8, 1, baud_code, low=0, high=7, **rom),
        Item("return_delay_time", 9, 1, 250, low=0, high=254, **rom),
        Item("drive_mode", 10, 1, 0, low=0, high=13, **rom), Item("operating_mode", 11, 1, 3, low=0, high=16, **rom),
        Item("secondary_id", 12, 1, 255, low=0, high=255, **rom), Item("protocol_type", 13, 1, 2, low=1, high=2, **rom),
        Item("homing_offset", 20, 4, 0, signed=True, low=-1_044_479, high=1_044_479, **rom),
        Item("moving_threshold", 24, 4, 10, low=0, high=1023, **rom),
        Item("temperature_limit", 31, 1, 80, low=0, high=100, **rom),
        Item("max_voltage_limit", 32, 2, 160, low=95, high=160, **rom),
        Item("min_voltage_limit", 34, 2, 95, low=95, high=160, **rom),
        Item("pwm_limit", 36, 2, 885, low=0, high=885, **rom),
        Item("current_limit", 38, 2, 1193, low=0, high=1193, **rom),
        Item("velocity_limit", 44, 4, 200, low=0, high=1023, **rom),
        Item("max_position_limit", 48, 4, 4095, low=0, high=4095, **rom),
        Item("min_position_limit", 52, 4, 0, low=0, high=4095, **rom),
        Item("startup_configuration", 60, 1, 0, low=0, high=3, **rom), Item("shutdown", 63, 1, 52, **rom),
        Item("torque_enable", 64, 1, 1, low=0, high=1), Item("led", 65, 1, 0, low=0, high=1),
        Item("status_return_level", 68, 1, 2, low=0, high=2),
        Item("registered_instruction", 69, 1, 0, **ro), Item("hardware_error_status", 70, 1, 0, **ro),
        Item("velocity_i_gain", 76, 2, 1920, low=0, high=16383), Item("velocity_p_gain", 78, 2, 100, low=0, high=16383),
        Item("position_d_gain", 80, 2, 0, low=0, high=16383), Item("position_i_gain", 82, 2, 0, low=0, high=16383),
        Item("position_p_gain", 84, 2, 800, low=0, high=16383),
        Item("feedforward_2nd_gain", 88, 2, 0, low=0, high=16383),
        Item("feedforward_1st_gain", 90, 2, 0, low=0, high=16383),
        Item("bus_watchdog", 98, 1, 0, low=0, high=127),
        Item("goal_pwm", 100, 2, 0, signed=True, low=-885, high=885),
        Item("goal_current", 102, 2, 0, signed=True, low=-1193, high=1193),
        Item("goal_velocity", 104, 4, 0, signed=True, low=-200, high=200),
        Item("profile_acceleration", 108, 4, 0, low=0, high=32767),
        Item("profile_velocity", 112, 4, 0, low=0, high=32767),
        Item("goal_position", 116, 4, 2048, signed=True),
        Item("realtime_tick", 120, 2, 0, **ro), Item("moving", 122, 1, 0, **ro), Item("moving_status", 123, 1, 0, **ro),
        Item("present_pwm", 124, 2, 0, signed=True, **ro), Item("present_current", 126, 2, 0, signed=True, **ro),
        Item("present_velocity", 128, 4, 0, signed=True, **ro),
        Item("present_position", 132, 4, 2048, signed=True, **ro),
        Item("velocity_trajectory", 136, 4, 0, signed=True, **ro),
        Item("position_trajectory", 140, 4, 0, signed=True, **ro),
        Item("present_input_voltage", 144, 2, 120, **ro), Item("present_temperature", 146, 1, 30, **ro),
        Item("backup_ready", 147, 1, 0, **ro),
    ]


def _u16(data: bytes, at: int) -> int:
    return int.from_bytes(data[at:at + 2], "little")


class DynamixelResponder:
    """The emulated robot's joints as XM430 servos; one instance per bus (the pty server's)."""

    def __init__(self, robot, baud: int | None = None):
        self.robot = robot  # an EmulatedRobot
        names = robot.robot.joint_names
        self.servos = [robot.robot.servos[j] for j in names]
        self.ticks = servo_ticks.resolution(robot.robot.sidecar, "dynamixel", 4096)
        code = BAUD_CODES.get(baud or 1_000_000, 3)
        self.tables = [ControlTable(xm430_items(s.id, code), TABLE_BYTES) for s in self.servos]
        self.joint_of = {s.id: k for k, s in enumerate(self.servos)}
        self._registered: dict[int, tuple[int, bytes]] = {}
        self._buffer = bytearray()
        self._start = self._now = time.monotonic()
        for joint in range(len(self.servos)):
            self._refresh(joint, self._start)
            self.tables[joint].set("goal_position", self.tables[joint].get("present_position"))

    # -- the robot behind the tables ----------------------------------------------------------

    def _raw_ticks(self, joint: int, angle_rad: float) -> int:
        return dx.to_ticks(angle_rad, self.servos[joint], self.ticks)

    def _refresh(self, joint: int, now: float) -> None:
        """The live items of ``joint``'s table from the emulated robot."""
        robot, table = self.robot, self.tables[joint]
        offset = table.get("homing_offset")
        table.set("present_position", self._raw_ticks(joint, robot.position[joint]) + offset)
        table.set("torque_enable", int(robot.powered[joint]))
        gap = robot.target[joint] - robot.position[joint]
        moving = bool(robot.powered[joint]) and abs(gap) * self.ticks / (2 * math.pi) > table.get("moving_threshold")
        table.set("moving", int(moving))
        table.set("moving_status", 0x01 | (0x02 if moving else 0))  # in position / profile ongoing
        speed = robot.speed_rad_s[joint] / PROFILE_VELOCITY_RAD_S if moving else 0.0
        table.set("present_velocity", round(math.copysign(speed, gap)))
        table.set("realtime_tick", int((now - self._start) * 1000) % 32768)

    def _applied(self, joint: int, written) -> None:
        """What the servo does after its table was written."""
        robot, table = self.robot, self.tables[joint]
        names = {item.name for item in written}
        if "torque_enable" in names:
            robot.powered[joint] = bool(table.get("torque_enable"))
            robot.target[joint] = robot.position[joint]  # on torque on, the goal becomes where it is
            table.set("goal_position", table.get("present_position"))
        if "profile_velocity" in names:
            units = table.get("profile_velocity")
            robot.speed_rad_s[joint] = units * PROFILE_VELOCITY_RAD_S if units else robot.full_speed_rad_s
        if "goal_position" in names and robot.powered[joint]:
            raw = table.get("goal_position") - table.get("homing_offset")
            robot.set_goal(joint, dx.from_ticks(raw, self.servos[joint], self.ticks))
        if "id" in names:
            old = self.servos[joint].id
            self.joint_of.pop(old, None)
            self.joint_of[table.get("id")] = joint

    def _table(self, joint: int) -> ControlTable:
        """``joint``'s table, its live items brought up to now."""
        self._refresh(joint, self._now)
        return self.tables[joint]

    def _write(self, joint: int, address: int, data: bytes) -> int:
        """Write one servo's table; the Protocol 2.0 error number (0: written)."""
        table = self._table(joint)
        if address <= 116 and address + len(data) >= 120:
            goal = int.from_bytes(data[116 - address:120 - address], "little", signed=True)
            if not table.get("min_position_limit") <= goal <= table.get("max_position_limit"):
                return ERROR_OF[TableError.LIMIT]
        result = table.write(address, data, torque_on=bool(self.robot.powered[joint]))
        if isinstance(result, TableError):
            return ERROR_OF[result]
        self._applied(joint, result)
        return 0

    # -- packets ------------------------------------------------------------------------------

    def _status(self, servo_id: int, error: int = 0, data: bytes = b"") -> bytes:
        return dx.packet(servo_id, dx.STATUS, bytes([error]) + data)

    def delay_s(self, servo_id: int) -> float:
        joint = self.joint_of.get(servo_id)
        return 0.0 if joint is None else 2e-6 * self.tables[joint].get("return_delay_time")

    def feed(self, data: bytes, now: float) -> list[tuple[float, bytes]]:
        """The status packets to send for ``data``, each after its servo's return delay (s)."""
        self._buffer.extend(data)
        replies = []
        for raw in dx.split_packets(self._buffer):
            try:
                servo_id, instruction, params = dx.parse(raw)
            except ChecksumError:
                if raw[4] in self.joint_of:
                    replies.append(self._status(raw[4], error=3))
                continue
            except MalformedReply:
                continue
            with self.robot.lock:
                self.robot.advance(now)
                self._now = now
                replies.extend(self._answer(servo_id, instruction, params))
        return [(self.delay_s(reply[4]), reply) for reply in replies]

    def _level(self, servo_id: int) -> int:
        return self.tables[self.joint_of[servo_id]].get("status_return_level")

    def _answer(self, servo_id: int, instruction: int, params: bytes) -> list[bytes]:
        if instruction == dx.PING:
            ids = sorted(self.joint_of) if servo_id == dx.BROADCAST else [servo_id]
            return [self._status(i, 0, MODEL_NUMBER.to_bytes(2, "little") + bytes([FIRMWARE]))
                    for i in ids if i in self.joint_of]
        if instruction in (dx.SYNC_READ, dx.SYNC_WRITE, BULK_READ, BULK_WRITE):
            return self._group(instruction, params) if servo_id == dx.BROADCAST else []
        targets = sorted(self.joint_of) if servo_id == dx.BROADCAST else [servo_id]
        targets = [i for i in targets if i in self.joint_of]
        replies = []
        for sid in targets:
            error, data = self._one(sid, instruction, params)
            level = self._level(sid)
            if servo_id != dx.BROADCAST and (level == 2 or (level == 1 and instruction == dx.READ)):
                replies.append(self._status(sid, error, data))
        return replies

    def _one(self, servo_id: int, instruction: int, params: bytes) -> tuple[int, bytes]:
        joint = self.joint_of[servo_id]
        if instruction == dx.READ:
            if len(params) != 4:
                return 5, b""
            result = self._table(joint).read(_u16(params, 0), _u16(params, 2))
            return (ERROR_OF[result], b"") if isinstance(result, TableError) else (0, result)
        if instruction == dx.WRITE:
            return (5, b"") if len(params) < 3 else (self._write(joint, _u16(params, 0), params[2:]), b"")
        if instruction == REG_WRITE:
            if len(params) < 3:
                return 5, b""
            self._registered[servo_id] = (_u16(params, 0), params[2:])
            self.tables[joint].set("registered_instruction", 1)
            return 0, b""
        if instruction == ACTION:
            if servo_id not in self._registered:
                return 1, b""
            address, data = self._registered.pop(servo_id)
            self.tables[joint].set("registered_instruction", 0)
            return self._write(joint, address, data), b""
        if instruction == REBOOT:
            self.robot.powered[joint] = False
            self.tables[joint].reset(eeprom_too=False)
            self.tables[joint].set("torque_enable", 0)
            return 0, b""
        return 2, b""

    def _group(self, instruction: int, params: bytes) -> list[bytes]:
        """SYNC / BULK READ (one status per servo that has the id, in the packet's order) and
        SYNC / BULK WRITE (no status)."""
        out = []
        if instruction in (dx.SYNC_READ, dx.SYNC_WRITE):
            if len(params) < 4:
                return []
            address, size = _u16(params, 0), _u16(params, 2)
            if instruction == dx.SYNC_READ:
                entries = [(sid, address, size, b"") for sid in params[4:]]
            else:
                entries = [(params[k], address, size, params[k + 1:k + 1 + size])
                           for k in range(4, len(params) - size, size + 1)]
        elif instruction == BULK_READ:
            entries = [(params[k], _u16(params, k + 1), _u16(params, k + 3), b"")
                       for k in range(0, len(params) - 4, 5)]
        else:
            entries, k = [], 0
            while k + 5 <= len(params):
                size = _u16(params, k + 3)
                entries.append((params[k], _u16(params, k + 1), size, params[k + 5:k + 5 + size]))
                k += 5 + size
        for sid, address, size, data in entries:
            joint = self.joint_of.get(sid)
            if joint is None:
                continue
            if instruction in (dx.SYNC_WRITE, BULK_WRITE):
                self._write(joint, address, data)
                continue
            result = self._table(joint).read(address, size)
            if self._level(sid) >= 1:
                out.append(self._status(sid, ERROR_OF[result], b"") if isinstance(result, TableError)
                           else self._status(sid, 0, result))
        return out
