"""A robot on a pseudo-terminal that speaks the project's ASCII protocol or a bus servo protocol
(``PROTOCOLS``; the servos' side lives in ``robot/emulated_<protocol>.py``), so the real serial code
is what the tests (and a user without hardware) run.  Qt-free.

Servos follow their targets at the VS-SV410's no-load speed (60 deg in 0.14 s), or on a bus at
the speed each servo is told (``speed_rad_s``, per joint); a powered-off
joint stays where it is and can be moved ``by_hand``; the skin returns raw values with a
per-sensor offset and range (so calibration matters) after a scan time (thesis: 110 ms for 90
sensors); the IMU reports an orientation.  Garbage gets an ``E`` reply and the emulator goes on:
an angle that is not a finite number is refused, garbage sent without ``;`` is cut off at the next
command name (or after ``ap.MAX_MESSAGE_BYTES``) with one ``E`` line, and that command is answered;
on the DYNAMIXEL bus a damaged header costs one packet (``dx.split_packets`` resynchronises).
With ``baud`` set, what arrives and each reply are delayed by their time on a real wire (10 bits
per byte), a bus reply also by its servo's return delay.  A bus emulator on a terminal tells on
standard error what a user watching the robot would see of the servo setup's moves
(``robot.emulators.narrator``): which joint a servo moved, which way.
"""

from __future__ import annotations

import contextlib
import ctypes
import math
import os
import select
import sys
import threading
import time
import tty
from collections.abc import Callable

import numpy as np

from robot.emulators.dynamixel import DynamixelResponder
from robot.emulators.feetech import FeetechResponder
from robot.emulators.hiwonder import HiwonderResponder
from robot.emulators.narrator import Narrator
from robot.model import RobotModel
from robot.serial import ascii_protocol as ap
from robot.serial.errors import MalformedReply
from robot.worker import Worker

SERVO_SPEED_RAD_S = math.radians(60) / 0.14
DEFAULT_SCAN_S = 0.11
BATCH_S = 0.001  # bus replies due closer together than this are written together
PR_SET_TIMERSLACK = 29  # prctl(2)
ON_A_TERMINAL = "on a terminal"  # narrate to standard error when it is a terminal (a bus emulator only)
NARRATE_S = 0.02  # how often the narrator looks at the robot


def _fine_sleeps() -> None:
    """Ask Linux for 1 us of timer slack on this thread (the default 50 us is more than the wire
    time of a short packet at 1 Mbaud, so every modelled wait would overshoot by it)."""
    with contextlib.suppress(OSError, AttributeError):
        ctypes.CDLL(None, use_errno=True).prctl(PR_SET_TIMERSLACK, 1000, 0, 0, 0)


class EmulatedRobot:
    """The robot's state and how it answers a command; no port (the pty server below wraps it)."""

    def __init__(self, robot: RobotModel, seed: int = 0, scan_s: float = DEFAULT_SCAN_S):
        self.robot = robot
        self.n_joints, self.n_sensors = robot.n_joints, robot.n_sensors
        self.position = robot.default_posture.copy()
        self.target = self.position.copy()
        self._ramp: tuple[float, np.ndarray, np.ndarray, float] | None = None
        self.powered = np.ones(self.n_joints, dtype=bool)
        rng = np.random.default_rng(seed)
        raw_max = robot.sidecar.raw_max
        self.touch_offset = rng.uniform(0.05, 0.15, self.n_sensors) * raw_max
        self.touch_range = rng.uniform(0.5, 0.8, self.n_sensors) * raw_max
        self.pressure = np.zeros(self.n_sensors)
        self.orientation = np.zeros(3)
        self.scan_s = scan_s
        self.full_speed_rad_s = SERVO_SPEED_RAD_S
        self.speed_rad_s = np.full(self.n_joints, SERVO_SPEED_RAD_S)  # a bus servo's own speed setting
        self._last = time.monotonic()
        self.lock = threading.Lock()

    # -- physics of the servos ---------------------------------------------------------------

    def advance(self, now: float) -> None:
        dt = max(0.0, now - self._last)
        self._last = now
        if self._ramp is not None:
            start, origin, goal, duration = self._ramp
            s = 1.0 if duration <= 0 else min(1.0, (now - start) / duration)
            self.target = origin + s * (goal - origin)
            if s >= 1.0:
                self._ramp = None
        step = np.clip(self.target - self.position, -self.speed_rad_s * dt, self.speed_rad_s * dt)
        self.position = np.where(self.powered, self.position + step, self.position)

    def by_hand(self, joint: int, angle_rad: float) -> None:
        """Move a powered-off joint (a hand on the limb); a powered joint resists and stays."""
        with self.lock:
            if not self.powered[joint]:
                self.position[joint] = self._clamp_joint(joint, angle_rad)

    def _clamp_joint(self, joint: int, angle_rad: float) -> float:
        return float(min(max(angle_rad, self.robot.lower_rad[joint]), self.robot.upper_rad[joint]))

    def set_goal(self, joint: int, angle_rad: float) -> float:
        """Send ``joint`` toward ``angle_rad`` (within its range) from where it is, ending a ramp in
        progress; returns the goal taken.  The caller holds ``lock``."""
        goal_rad = self._clamp_joint(joint, angle_rad)
        self._ramp = None
        self.target[joint] = goal_rad
        return goal_rad

    def press(self, sensor: int, level: float) -> None:
        with self.lock:
            self.pressure[sensor] = min(1.0, max(0.0, level))

    def raw_touch(self) -> np.ndarray:
        return np.round(self.touch_offset + self.touch_range * self.pressure)

    # -- protocol --------------------------------------------------------------------------

    def answer(self, message: bytes, now: float) -> tuple[bytes, float]:
        """(reply, seconds the robot needs before it can send it) for one command."""
        with self.lock:
            self.advance(now)
            try:
                command = ap.decode(message)
                return self._answer(command, now)
            except MalformedReply as exc:
                return ap.encode("E", str(exc).replace(";", ",")), 0.0
            except (ValueError, IndexError, OverflowError) as exc:  # OverflowError: a number beyond the float range
                return ap.encode("E", f"bad arguments: {exc}".replace(";", ",")), 0.0

    def _joint(self, word: str, allow_all: bool = False) -> int:
        joint = int(word)
        if not (0 <= joint < self.n_joints or (allow_all and joint == ap.ALL)):
            raise ValueError(f"joint {joint} out of range 0..{self.n_joints - 1}")
        return joint

    def _answer(self, command: ap.Message, now: float) -> tuple[bytes, float]:
        name, words = command.name, command.words
        if name == "P":
            joint, on = self._joint(words[0], allow_all=True), words[1] == "1"
            if words[1] not in ("0", "1"):
                raise ValueError("expected 0 or 1")
            chosen = slice(None) if joint == ap.ALL else joint
            self.powered[chosen] = on
            if on:  # hold where the hand left it (a ramp in progress no longer moves that joint)
                self.target[chosen] = self.position[chosen]
                if self._ramp is not None:
                    self._ramp[1][chosen] = self.position[chosen]
                    self._ramp[2][chosen] = self.position[chosen]
            return ap.encode("OK"), 0.0
        if name == "R" and words[:1] == ("JR",):
            joint = self._joint(words[1])
            self.set_goal(joint, command.numbers(2)[0])  # MalformedReply for nan or inf
            return ap.encode("OK"), 0.0
        if name == "RS":
            duration = int(words[0]) / 1000
            angles = command.numbers(1)
            if len(angles) != self.n_joints:
                raise ValueError(f"expected {self.n_joints} angles, found {len(angles)}")
            self._ramp = (now, self.target.copy(), self.robot.clamp(np.array(angles)), duration)
            return ap.encode("OK"), 0.0
        if name == "D" and words[:1] == ("JR",):
            joint = self._joint(words[1], allow_all=True)
            if joint == ap.ALL:
                return ap.encode("JR", ap.ALL, *(float(a) for a in self.position)), 0.0
            return ap.encode("JR", joint, float(self.position[joint])), 0.0
        if name == "U" and words[:1] == ("I",):
            return ap.encode("U", *(int(v) for v in self.raw_touch())), self.scan_s
        if name == "G" and words[:1] == ("R",):
            return ap.encode("G", *(float(v) for v in self.orientation)), 0.0
        if name == "G" and words[:1] == ("I",):
            return ap.encode("G", 0.0, 0.0, 9.81, 0.0, 0.0, 0.0), 0.0
        if name == "TU":
            return ap.encode("OK"), 0.0
        if name == "H":
            return ap.encode("H", " | ".join(ap.COMMANDS.values()).replace(";", ",")), 0.0
        raise ValueError(f"unknown command {name!r}; H lists them")


def _tell(line: str) -> None:
    print(line, file=sys.stderr, flush=True)


RESPONDERS = {"dynamixel": DynamixelResponder, "feetech": FeetechResponder, "hiwonder": HiwonderResponder}
PROTOCOLS = ("ascii", *RESPONDERS)


class PtyEmulator:
    """Serves an EmulatedRobot on a pseudo-terminal; ``device`` is the path a client opens."""

    def __init__(self, robot: EmulatedRobot, baud: int | None = None, protocol: str = "ascii",
                 narrate: Callable[[str], None] | str | None = ON_A_TERMINAL):
        if protocol not in PROTOCOLS:
            raise ValueError(f"protocol: expected one of {', '.join(PROTOCOLS)}, found {protocol!r}")
        if narrate == ON_A_TERMINAL:
            narrate = _tell if protocol in RESPONDERS and sys.stderr.isatty() else None
        self._narrator = None if narrate is None else Narrator(robot, narrate)
        self.robot = robot
        self.baud = baud
        self.protocol = protocol
        self.bus = RESPONDERS[protocol](robot, baud) if protocol in RESPONDERS else None  # None: ASCII
        self._master, self._slave = os.openpty()
        tty.setraw(self._slave)  # no echo, no line editing: bytes as on a wire
        self.device = os.ttyname(self._slave)
        self._worker = Worker(self._serve, "robot-emulator", join_s=2.0)
        self._streaming = False
        self._in_garbage = False  # an E line was sent for garbage that has not ended yet
        self.errors_sent = 0

    def start(self) -> PtyEmulator:
        self._worker.start()
        return self

    def stop(self) -> None:
        self._worker.stop()
        for fd in (self._master, self._slave):
            with contextlib.suppress(OSError):
                os.close(fd)

    def __enter__(self) -> PtyEmulator:
        return self.start()

    def __exit__(self, *exc) -> None:
        self.stop()

    def _send(self, data: bytes) -> None:
        if self.baud:
            time.sleep(len(data) * 10 / self.baud)
        os.write(self._master, data)

    def _send_on_time(self, replies: list[tuple[float, bytes]], ready: float) -> float:
        """Bus replies one after another from ``ready`` (when the request's last byte arrived),
        each once its servo's return delay and (with ``baud``) its wire time have passed after the
        one before; returns when the last one's last byte is out.  Replies due within ``BATCH_S``
        of each other go out in one write when the last of them is due (a sleep that short
        oversleeps by more than it waits), so the last byte arrives on time and a thread that was
        scheduled late catches up instead of adding its lateness to every reply."""
        pending = b""
        for delay_s, reply in replies:
            ready += delay_s + (len(reply) * 10 / self.baud if self.baud else 0.0)
            wait = ready - time.monotonic()
            if wait > BATCH_S and pending:
                os.write(self._master, pending)
                pending = b""
            if wait > BATCH_S:
                time.sleep(wait)
            pending += reply
        if pending:
            time.sleep(max(0.0, ready - time.monotonic()))
            os.write(self._master, pending)
        return ready

    def _serve(self) -> None:
        _fine_sleeps()
        reader = ap.MessageReader()
        next_stream = next_look = 0.0
        line_free_s = 0.0  # when the bus's last byte (a request or a reply) has passed
        while self._worker.running:
            ready, _, _ = select.select([self._master], [], [], 0.005)
            now = time.monotonic()
            if self._narrator is not None and now >= next_look:
                self._narrator.watch(now)
                next_look = now + NARRATE_S
            if ready:
                try:
                    data = os.read(self._master, 4096)
                except OSError:  # the client closed its side: wait for the next one
                    time.sleep(0.01)
                    continue
                if self.bus is not None:  # its wire time is slept once, with the replies'
                    arrived = max(now, line_free_s) + (len(data) * 10 / self.baud if self.baud else 0.0)
                    line_free_s = self._send_on_time(self.bus.feed(data, arrived), arrived)
                    continue
                if self.baud:
                    time.sleep(len(data) * 10 / self.baud)
                dropped = reader.dropped
                messages = reader.feed(data)
                if reader.dropped > dropped and not self._in_garbage:
                    self._error(f"dropped {reader.dropped - dropped} bytes without a terminator")
                    self._in_garbage = True
                for message in messages:
                    self._handle(message, time.monotonic())
            if self._streaming and now >= next_stream:
                with self.robot.lock:
                    frame = ap.encode("U", *(int(v) for v in self.robot.raw_touch()))
                self._send(frame)
                next_stream = now + self.robot.scan_s

    def _error(self, text: str) -> None:
        self.errors_sent += 1
        self._send(ap.encode("E", text.replace(";", ",")))

    def _handle(self, message: bytes, now: float) -> None:
        garbage, message = ap.split_garbage(message)
        if garbage and not self._in_garbage:
            self._error(f"not a command, dropped: {garbage[:40]!r}")
        self._in_garbage = False
        if garbage and not message:
            return
        text = message.strip()
        if text.startswith(b"UC"):
            self._streaming = True
            return
        if text.startswith(b"TU"):
            self._streaming = False
        reply, delay = self.robot.answer(message, now)
        if reply.startswith(b"E"):
            self.errors_sent += 1
        if delay > 0:
            time.sleep(delay)
        self._send(reply)
