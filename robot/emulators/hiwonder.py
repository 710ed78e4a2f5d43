"""The emulated robot as a bus of Hiwonder / LewanSoul LX servos (LX-16A behaviour, ids from
robot.toml).  Qt-free, no port: ``HiwonderResponder.feed`` takes the bytes a host sent and returns
the replies that ``robot.emulators.pty_robot.PtyEmulator`` writes back.

Every read command of the protocol is answered (position, last move, id, offset, angle and
voltage limits, temperature, voltage, mode, load, LED, LED alarms); writes get no reply, as on
the servo.  MOVE_TIME_WRITE moves linearly to the goal in the time given (at the servo's full
speed if that is too short), loading (powering) a servo that was unloaded; MOVE_TIME_WAIT_WRITE
waits for MOVE_START; MOVE_STOP holds where it is.  Goals are clamped to the angle limits; the
offset (0.24 degrees a unit, -125..125) shifts what the position reads.  A packet with a bad
checksum, a broadcast (but ID_READ when one servo is on the bus) and an id on no servo get no
answer.  The LX protocol has no status byte: its replies carry no error bits to emulate.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from robot.serial import hiwonder as hw
from robot.serial import ticks as servo_ticks
from robot.serial.errors import ChecksumError, MalformedReply

FULL_SPEED_RAD_S = math.radians(60) / 0.16  # LX-16A at 7.4 V, no load


@dataclass
class LxServo:
    """What an LX servo keeps besides its position (the emulated robot's)."""

    servo_id: int
    offset: int = 0
    angle_low: int = 0
    angle_high: int = 1000
    vin_low_mv: int = 4500
    vin_high_mv: int = 12000
    temp_max_c: int = 85
    mode: int = 0
    led_off: int = 0
    led_alarms: int = 7
    last_move: tuple[int, int] = (500, 0)
    waiting_move: tuple[int, int] | None = None


def _s16(value: int) -> bytes:
    return int(value).to_bytes(2, "little", signed=True)


class HiwonderResponder:
    """The emulated robot's joints as LX servos; one instance per bus."""

    def __init__(self, robot, baud: int | None = None):
        self.robot = robot  # an EmulatedRobot
        self.servos = [robot.robot.servos[j] for j in robot.robot.joint_names]
        self.ticks = servo_ticks.resolution(robot.robot.sidecar, "hiwonder", hw.TICKS_PER_TURN)
        self.state = [LxServo(s.id) for s in self.servos]
        self.joint_of = {s.id: k for k, s in enumerate(self.servos)}
        self._buffer = bytearray()
        robot.speed_rad_s[:] = FULL_SPEED_RAD_S
        for joint, state in enumerate(self.state):
            state.last_move = (self._position(joint), 0)

    def _mechanical(self, joint: int, angle_rad: float) -> int:
        return servo_ticks.to_ticks(angle_rad, self.servos[joint], self.ticks, hw.CENTER)

    def _position(self, joint: int) -> int:
        return self._mechanical(joint, self.robot.position[joint]) - self.state[joint].offset

    def _move(self, joint: int, position: int, time_ms: int) -> None:
        robot, state = self.robot, self.state[joint]
        position = min(max(position, state.angle_low), state.angle_high)
        state.last_move = (position, time_ms)
        raw = position + state.offset
        angle = robot.set_goal(joint, servo_ticks.from_ticks(raw, self.servos[joint], self.ticks, hw.CENTER))
        distance = abs(angle - robot.position[joint])
        speed = distance / (time_ms / 1000) if time_ms > 0 else FULL_SPEED_RAD_S
        robot.speed_rad_s[joint] = min(max(speed, 1e-6), FULL_SPEED_RAD_S)
        robot.powered[joint] = True  # a move loads the servo

    def feed(self, data: bytes, now: float) -> list[tuple[float, bytes]]:
        self._buffer.extend(data)
        replies = []
        for raw in hw.split_packets(self._buffer):
            try:
                servo_id, command, params = hw.parse(raw)
            except (ChecksumError, MalformedReply):
                continue
            with self.robot.lock:
                self.robot.advance(now)
                if servo_id == hw.BROADCAST:
                    if command == hw.ID_READ:
                        if len(self.joint_of) == 1:
                            replies.append(hw.packet(next(iter(self.joint_of)), hw.ID_READ,
                                                     bytes([next(iter(self.joint_of))])))
                        continue
                    for joint in list(self.joint_of.values()):
                        self._write(joint, command, params)
                    continue
                joint = self.joint_of.get(servo_id)
                if joint is None:
                    continue
                if command in hw.REPLY_BYTES:
                    if not params:
                        replies.append(hw.packet(servo_id, command, self._read(joint, command)))
                else:
                    self._write(joint, command, params)
        return [(0.0, reply) for reply in replies]

    def _read(self, joint: int, command: int) -> bytes:
        state, robot = self.state[joint], self.robot
        if command == hw.POS_READ:
            return _s16(self._position(joint))
        if command == hw.MOVE_TIME_READ:
            return hw.u16(state.last_move[0]) + hw.u16(state.last_move[1])
        if command == hw.ID_READ:
            return bytes([state.servo_id])
        if command == hw.OFFSET_READ:
            return state.offset.to_bytes(1, "little", signed=True)
        if command == hw.ANGLE_LIMIT_READ:
            return hw.u16(state.angle_low) + hw.u16(state.angle_high)
        if command == hw.VIN_LIMIT_READ:
            return hw.u16(state.vin_low_mv) + hw.u16(state.vin_high_mv)
        if command == hw.TEMP_MAX_LIMIT_READ:
            return bytes([state.temp_max_c])
        if command == hw.TEMP_READ:
            return bytes([30])
        if command == hw.VIN_READ:
            return hw.u16(7400)
        if command == hw.MODE_READ:
            return bytes([state.mode, 0]) + hw.u16(0)
        if command == hw.LOAD_READ:
            return bytes([int(robot.powered[joint])])
        if command == hw.LED_READ:
            return bytes([state.led_off])
        return bytes([state.led_alarms])  # LED_ERROR_READ

    def _write(self, joint: int, command: int, params: bytes) -> None:
        """Apply a write; a write with the wrong number of parameters is ignored, as on the servo."""
        state, robot = self.state[joint], self.robot
        u16 = [int.from_bytes(params[k:k + 2], "little") for k in range(0, len(params) - 1, 2)]
        if command == hw.MOVE_TIME_WRITE and len(params) == 4:
            self._move(joint, u16[0], min(u16[1], hw.MAX_TIME_MS))
        elif command == hw.MOVE_TIME_WAIT_WRITE and len(params) == 4:
            state.waiting_move = (u16[0], min(u16[1], hw.MAX_TIME_MS))
        elif command == hw.MOVE_START and not params and state.waiting_move is not None:
            self._move(joint, *state.waiting_move)
            state.waiting_move = None
        elif command == hw.MOVE_STOP and not params:
            robot.target[joint] = robot.position[joint]
        elif command == hw.ID_WRITE and len(params) == 1 and params[0] <= 253:
            del self.joint_of[state.servo_id]
            state.servo_id = params[0]
            self.joint_of[state.servo_id] = joint
        elif command == hw.OFFSET_ADJUST and len(params) == 1:  # (OFFSET_WRITE keeps it over power-off)
            offset = int.from_bytes(params, "little", signed=True)
            if -125 <= offset <= 125:
                state.offset = offset
        elif command == hw.ANGLE_LIMIT_WRITE and len(params) == 4 and u16[0] < u16[1] <= 1000:
            state.angle_low, state.angle_high = u16
        elif command == hw.VIN_LIMIT_WRITE and len(params) == 4 and 4500 <= u16[0] < u16[1] <= 12000:
            state.vin_low_mv, state.vin_high_mv = u16
        elif command == hw.TEMP_MAX_LIMIT_WRITE and len(params) == 1 and 50 <= params[0] <= 100:
            state.temp_max_c = params[0]
        elif command == hw.MODE_WRITE and len(params) == 4 and params[0] in (0, 1):
            state.mode = params[0]
        elif command == hw.LOAD_WRITE and len(params) == 1 and params[0] in (0, 1):
            robot.powered[joint] = bool(params[0])
            robot.target[joint] = robot.position[joint]
        elif command == hw.LED_WRITE and len(params) == 1:
            state.led_off = params[0] & 1
        elif command == hw.LED_ERROR_WRITE and len(params) == 1 and params[0] <= 7:
            state.led_alarms = params[0]
