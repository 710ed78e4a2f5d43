"""AsciiSerialBackend: a robot on a serial port speaking the project's ASCII protocol, behind the
RobotBackend interface.  One thread owns the port: it opens it, sends the latest target, reads
the positions, the skin and the IMU every cycle, and reopens the port after it is lost.  The GUI
thread only exchanges data with it (``command``, ``set_power``, ``latest_state``).

``latest_state().time_s`` advances only with successful reads, so the SafetyLayer's watchdog
stops the editor's commands when the robot stops answering.  The robot is identified by its
answer to ``H;`` before anything else is written (see robot.serial.port_backend).

The robot ramps a move itself (``RS``: linearly from its setpoint over the time given), so
``RobotState.target`` is that ramp from the angles and time as the robot decodes them.
"""

from __future__ import annotations

import time

import numpy as np
import serial

from robot.backend import RobotState
from robot.model import RobotModel
from robot.serial import ascii_protocol as ap
from robot.serial.errors import MalformedReply, PortLost, ReplyTimeout, RobotRefused
from robot.serial.port_backend import INPUT_ERRORS, PortBackend, drop_input
from robot.skin import Calibration


class AsciiLink:
    """Request/reply over an open pyserial port: write a command, read exactly one reply."""

    def __init__(self, port: serial.SerialBase, timeout_s: float):
        self.port = port
        self.timeout_s = timeout_s
        self.reader = ap.MessageReader()
        self._pending: list[bytes] = []

    def request(self, command: bytes) -> ap.Message:
        try:
            self.port.write(command)
            deadline = time.monotonic() + self.timeout_s
            while not self._pending:
                if time.monotonic() > deadline:
                    raise ReplyTimeout(f"no reply to {command.decode(errors='replace')!r} "
                                       f"within {self.timeout_s:.2f} s")
                data = self.port.read(max(1, self.port.in_waiting))
                self._pending.extend(self.reader.feed(data))
        except (serial.SerialException, OSError) as exc:
            raise PortLost(f"{self.port.port}: {exc}") from None
        reply = ap.decode(self._pending.pop(0))
        if reply.name == "E":
            raise RobotRefused(" ".join(reply.words) or "error")
        return reply

    def resync(self) -> None:
        """After a bad or missing reply: drop what is buffered, so the next reply starts clean."""
        self.reader = ap.MessageReader()
        self._pending.clear()


class AsciiSerialBackend(PortBackend):
    capabilities = frozenset({"touch", "calibrate", "imu", "power"})

    def __init__(self, robot: RobotModel, device: str, baud: int = 115200, timeout_s: float = 0.5,
                 cycle_s: float = 0.02, touch_every: int = 1, calibration: Calibration | None = None,
                 find_ports=None):
        super().__init__(robot, device, baud, timeout_s, cycle_s, find_ports)
        self.name = f"serial {device}"
        self.touch_every = max(1, touch_every)
        self.calibration = calibration or Calibration.default(robot)
        self.raw_touch = np.zeros(robot.n_sensors)

    def _handshake(self, port) -> str:
        """The robot's answer to ``H;`` (its command list), before any other byte is written."""
        drop_input(port)
        reply = AsciiLink(port, self.timeout_s).request(ap.help_command())
        if reply.name != "H":
            raise MalformedReply(f"expected 'H <commands>' in answer to H;, found {reply.name}")
        return " ".join(reply.words)

    def _cycle_until_lost(self, port) -> None:
        link = AsciiLink(port, self.timeout_s)
        touch = self._state.touch
        self._setpoint = None  # the robot's setpoint is not known again until a move goes out
        while self._worker.running:
            start = time.monotonic()
            switched = np.zeros(self.robot.n_joints, dtype=bool)
            try:
                self._send_pending(link, switched)
                positions = np.array(ap.parse_positions(link.request(ap.read_joint()), self.robot.n_joints))
                if self.cycles % self.touch_every == 0:
                    self.raw_touch = np.array(ap.parse_touch(link.request(ap.read_touch()), self.robot.n_sensors))
                    touch = self.calibration.normalise(self.raw_touch)
                roll, pitch, yaw = ap.parse_orientation(link.request(ap.read_orientation()))
            except PortLost as exc:
                self._fail(exc)
                return
            except (ReplyTimeout, MalformedReply, RobotRefused, *INPUT_ERRORS) as exc:
                self._fail(exc)
                link.resync()
                continue
            inclination = float(np.arccos(np.clip(np.cos(roll) * np.cos(pitch), -1, 1)))
            self._hold_measured(switched | ~self._powered, positions)
            self._publish(RobotState(time.monotonic(), positions, self._powered.copy(), touch,
                                     np.array([inclination, yaw])))
            self._pace(start)

    def _send_pending(self, link: AsciiLink, switched: np.ndarray) -> None:
        """Send the pending torque changes (marking the joints ``switched``) and move."""
        power, target = self._take_pending()
        try:
            if power is not None:
                for joint in np.flatnonzero(power != self._powered):
                    ap.expect_ok(link.request(ap.power(int(joint), bool(power[joint]))))
                    self._powered[joint] = power[joint]
                    switched[joint] = True
                power = None
            if target is not None:
                posture, duration = target
                command = ap.move_all(round(1000 * duration), posture)
                now = time.monotonic()
                ap.expect_ok(link.request(command))
                target = None
                self._told_move(now, ap.decode(command.removesuffix(ap.TERMINATOR)), switched)
        except INPUT_ERRORS:
            power = target = None  # what cannot be encoded is dropped, not retried
            raise
        finally:
            self._put_back(power, target)

    def _told_move(self, now: float, move: ap.Message, switched: np.ndarray) -> None:
        """Record the ``RS`` move the robot took: from its setpoint (the measured posture on a joint
        without one) to the angles as it read them, over the time as it read it."""
        measured = self._state.posture
        here = self._setpoint_at(now)
        origin = measured if here is None else np.where(switched | ~self._powered, measured, here)
        self._told(now, origin, np.array(move.numbers(1)), int(move.words[0]) / 1000)
