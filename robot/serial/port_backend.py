"""The part every serial backend shares: one thread owns the port, opens it (so a bad path never
blocks the caller), runs the protocol's cycle, and reopens the port after it is lost.  The
caller's side only exchanges data under a lock: ``command``, ``set_power``, ``latest_state``.

Before anything else is written to a port, the robot is identified: its protocol's handshake
(ASCII ``H;``, a DYNAMIXEL PING of every servo) must answer, and once connected, answer as the
first time, with the same USB serial number where the port has one.  So after the robot is lost,
a terminal that now owns its old path gets at most the handshake, never a move; and the robot is
found again under a new path: ports with its USB serial number, and those ``find_ports`` names.

Nothing a caller or the robot sends ends the thread: a command that is not finite numbers is
refused at once, and a reply the protocol code cannot use is reported.  Every problem goes through
the one channel of ``robot.backend.RobotBackend``: ``problems`` counts them, ``last_problem`` is the
latest (a BackendError whose message starts with the error's type, ``PortLost: ...``); only a bug
in this code ends the thread, reported ``fatal``.

``RobotState.target`` is where the servos are being driven, from what was last sent to them
(``_told``; None before anything was): the subclass records each move as it went out, after its
own conversion and clamping, and a joint without torque, or whose torque was just switched, holds
where it was measured (``_hold_measured``), as a servo takes its present position as its goal
then.  So the safety layer bounds a move's speed from what the servos were really told.
"""

from __future__ import annotations

import os
import threading
import time
from collections.abc import Callable
from dataclasses import replace

import numpy as np
import serial
from serial.tools import list_ports

from robot.backend import BackendError, RobotState
from robot.errors import UnsafeCommand
from robot.model import RobotModel
from robot.safety import Ramp, checked_command
from robot.serial.errors import PORT_ERRORS, PortLost, SerialError
from robot.worker import Worker

RECONNECT_S = 1.0
# what protocol code raises on input it cannot use; reported, never the end of the thread
INPUT_ERRORS = (ValueError, OverflowError, KeyError, IndexError)


def drop_input(port) -> None:
    """Discard what the port has received (stale bytes before a handshake, a reply's remains)."""
    try:
        port.reset_input_buffer()
    except PORT_ERRORS as exc:
        raise PortLost(f"{port.port}: {exc}") from None


def usb_serial_number(path: str) -> str | None:
    """The USB serial number of the serial port at ``path`` (None: not USB, or none given)."""
    real = os.path.realpath(path)
    for port in list_ports.comports():
        if os.path.realpath(port.device) == real:
            return port.serial_number or None
    return None


def ports_with_serial_number(serial_number: str) -> list[str]:
    return [port.device for port in list_ports.comports() if port.serial_number == serial_number]


class PortBackend:
    """Subclasses implement ``_handshake(port)`` (the robot's identity, or a SerialError) and
    ``_cycle_until_lost(port)``, calling ``_take_pending`` and ``_publish``.

    ``find_ports``: where else to look for the robot after it is lost (paths; the default finds
    it by USB serial number only)."""

    capabilities: frozenset[str] = frozenset({"power"})

    def __init__(self, robot: RobotModel, device: str, baud: int, timeout_s: float, cycle_s: float,
                 find_ports: Callable[[], list[str]] | None = None):
        self.robot = robot
        self.joint_names = list(robot.joint_names)
        self.device, self.baud, self.timeout_s, self.cycle_s = device, baud, timeout_s, cycle_s
        self.find_ports = find_ports or (lambda: [])
        self.port_path = device  # where the robot was last found
        self.identity: str | None = None  # the handshake's answer the first time
        self.serial_number: str | None = None
        self._lock = threading.Lock()
        self._target: tuple[np.ndarray, float] | None = None
        self._power: np.ndarray | None = None
        self._powered = np.ones(robot.n_joints, dtype=bool)
        self._state = RobotState(0.0, robot.default_posture.copy(), self._powered.copy(),
                                 np.zeros(robot.n_sensors), np.zeros(2))
        self._worker = Worker(self._run, f"serial {device}")
        self._setpoint: Ramp | None = None  # (the port's thread only) what the servos were last told
        self.problems = 0
        self.last_problem: BackendError | None = None
        self.cycles = 0

    def connect(self) -> None:
        self._worker.start()

    def close(self) -> None:
        self._worker.stop()

    @property
    def alive(self) -> bool:
        """Whether the port's thread runs (it ends only with ``close``)."""
        return self._worker.alive

    def command(self, posture: np.ndarray, duration_s: float) -> None:
        """Move to ``posture``; a target or duration that is not finite numbers is refused (reported
        as a problem), so only what the protocol can encode reaches the thread."""
        try:
            target, duration = checked_command(posture, duration_s, self.robot.n_joints)
        except UnsafeCommand as exc:
            self._fail(exc)
            return
        with self._lock:
            self._target = (self.robot.clamp(target), duration)

    def set_power(self, mask: np.ndarray) -> None:
        mask = np.asarray(mask, dtype=bool)
        if mask.shape != (self.robot.n_joints,):
            self._fail(UnsafeCommand(f"power mask: expected {self.robot.n_joints} values, found shape {mask.shape}"))
            return
        with self._lock:
            self._power = mask.copy()

    def latest_state(self) -> RobotState:
        with self._lock:
            return self._state

    def _run(self) -> None:
        try:
            self._reconnect_until_closed()
        except BaseException as exc:  # a bug: the thread ends, and the editor stops the robot
            self._fail(exc, fatal=True)
            self._worker.end_here()

    def _reconnect_until_closed(self) -> None:
        while self._worker.running:
            port = self._open_robot()
            if port is None:
                self._worker.wait(RECONNECT_S)
                continue
            try:
                self._cycle_until_lost(port)
            except (SerialError, *INPUT_ERRORS) as exc:  # what the cycle did not handle: report, reopen
                self._fail(exc)
            finally:
                port.close()

    def _candidates(self) -> list[str]:
        paths = [self.port_path, self.device]
        if self.serial_number is not None:
            paths += ports_with_serial_number(self.serial_number)
        paths += list(self.find_ports())
        return list(dict.fromkeys(paths))

    def _open_robot(self):
        """The open port of the robot (identified), or None after reporting why not."""
        for path in self._candidates():
            if not self._worker.running:
                return None
            found = usb_serial_number(path)
            if self.serial_number is not None and found != self.serial_number:
                self._fail(PortLost(f"{path}: not the robot (USB serial number {found}, "
                                    f"expected {self.serial_number})"))
                continue
            try:
                port = serial.serial_for_url(path, baudrate=self.baud, timeout=0.01, write_timeout=1.0)
            except (serial.SerialException, OSError, ValueError) as exc:
                self._fail(PortLost(f"{path}: cannot open ({exc})"))
                continue
            try:
                identity = self._handshake(port)
            except SerialError as exc:
                port.close()
                self._fail(PortLost(f"{path}: not the robot ({type(exc).__name__}: {exc})"))
                continue
            if self.identity is not None and identity != self.identity:
                port.close()
                self._fail(PortLost(f"{path}: another device answers ({identity[:60]!r})"))
                continue
            self.identity, self.serial_number, self.port_path = identity, found, path
            return port
        return None

    def _handshake(self, port) -> str:
        raise NotImplementedError

    def _cycle_until_lost(self, port) -> None:
        raise NotImplementedError

    def _take_pending(self) -> tuple[np.ndarray | None, tuple[np.ndarray, float] | None]:
        with self._lock:
            power, self._power = self._power, None
            target, self._target = self._target, None
        return power, target

    def _put_back(self, power, target) -> None:
        """What did not get through is sent again, unless something newer came meanwhile."""
        with self._lock:
            if power is not None and self._power is None:
                self._power = power
            if target is not None and self._target is None:
                self._target = target

    def _told(self, time_s: float, start: np.ndarray, sent: np.ndarray, duration_s: float = 0.0) -> None:
        """The servos were sent ``sent`` (rad, joint order, as they received it) at ``time_s``, to
        reach linearly from ``start`` over ``duration_s`` (0: a goal taken at once)."""
        self._setpoint = Ramp(time_s, np.array(start, dtype=float), np.array(sent, dtype=float), duration_s)

    def _setpoint_at(self, time_s: float) -> np.ndarray | None:
        return None if self._setpoint is None else self._setpoint.at(time_s)

    def _hold_measured(self, joints: np.ndarray, positions: np.ndarray) -> None:
        """The setpoint of ``joints`` (a mask) is their measured angle: a servo without torque is
        driven nowhere, and one whose torque is switched on holds where it is."""
        told = self._setpoint
        if told is None or not joints.any():
            return
        self._setpoint = Ramp(told.time_s, np.where(joints, positions, told.start),
                              np.where(joints, positions, told.target), told.duration_s)

    def _publish(self, state: RobotState) -> None:
        """The state of a cycle that succeeded, with the setpoint at its time as its target."""
        state = replace(state, target=self._setpoint_at(state.time_s))
        with self._lock:
            self._state = state
        self.cycles += 1

    def _fail(self, exc: BaseException, fatal: bool = False) -> None:
        """Report ``exc`` through ``problems`` / ``last_problem`` (the problem is set before it is
        counted, so a reader that sees the count sees the problem)."""
        problem = BackendError(f"{type(exc).__name__}: {exc}", self.name, fatal)
        problem.__cause__ = exc
        self.last_problem = problem
        self.problems += 1

    def _pace(self, start: float) -> None:
        time.sleep(max(0.0, self.cycle_s - (time.monotonic() - start)))
