"""The backend interface between the editor and a robot (real, simulated or none).  Qt-free.

Every backend owns its thread (if it needs one): the methods below only exchange data and never
wait on a port or on physics, so the GUI thread can call them freely.
"""

from __future__ import annotations

import threading
import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import Protocol, runtime_checkable

import numpy as np

from robot.model import RobotModel


class BackendError(Exception):
    """The one error type of the backends: a backend that cannot be opened, a spec that names
    none, or a problem a running backend reports (a refused command, a damaged reply, a lost
    port).  ``fatal``: the backend stopped (its thread ended) and the robot must be stopped."""

    def __init__(self, message: str, backend: str = "", fatal: bool = False):
        super().__init__(message)
        self.backend = backend
        self.fatal = fatal


@dataclass(frozen=True)
class RobotState:
    """What a backend last observed.

    Parameters
    ----------
    time_s : the backend's clock (simulation time, or the robot's)
    posture : joint angles (rad, robot joint order)
    powered : which joints have torque
    touch : intensity in [0, 1] per sensor (zeros when the robot has no skin)
    orientation : (inclination, heading) rad, estimated from the IMU (zeros without one)
    pedal : the robot-side pedal, when there is one
    base_qpos : (7,) base position and quaternion, for drawing (simulation only)
    com, com_velocity : centre of mass (m) and its velocity (m/s), world frame (simulation only)
    target : where the servos are being driven at ``time_s`` (their setpoint, rad, robot joint
        order), from what the backend really sent them (after its own conversion and clamping;
        a serial backend gives a joint without torque its measured angle).  None while the
        backend does not know it (before its first command).  A new command moves linearly from
        there (``robot.safety``)
    """

    time_s: float
    posture: np.ndarray
    powered: np.ndarray
    touch: np.ndarray
    orientation: np.ndarray
    pedal: bool | None = None
    base_qpos: np.ndarray | None = None
    com: np.ndarray | None = None
    com_velocity: np.ndarray | None = None
    target: np.ndarray | None = None


@runtime_checkable
class RobotBackend(Protocol):
    """capabilities: a subset of {"physics", "touch", "calibrate", "imu", "power", "base_pose"}.

    problems / last_problem: the one way a backend reports problems: how many it has reported,
    and the last one (a BackendError; ``fatal`` when the backend stopped; ``__cause__`` the
    exception behind it, if any).  ``last_problem`` is set before ``problems`` counts it, so a
    reader that sees a new count sees its problem.  The editor tells each new one once.  No
    backend prints, logs or keeps another record of its problems; "is it failed now" is derived
    from these (``last_problem.fatal``).
    """

    name: str
    capabilities: frozenset[str]
    joint_names: list[str]
    problems: int
    last_problem: BackendError | None

    def connect(self) -> None: ...

    def close(self) -> None: ...

    def command(self, posture: np.ndarray, duration_s: float) -> None:
        """Move to ``posture`` (rad) linearly over ``duration_s``; returns at once."""
        ...

    def set_power(self, mask: np.ndarray) -> None:
        """Torque on (True) or off (False) per joint; an unpowered joint can be moved by hand."""
        ...

    def latest_state(self) -> RobotState: ...


class ModelOnlyBackend:
    """No robot: the state is the commanded posture, reached linearly over the command's duration."""

    name = "model only"
    capabilities = frozenset({"power"})
    problems = 0
    last_problem = None

    def __init__(self, robot: RobotModel, clock: Callable[[], float] = time.monotonic):
        self.robot = robot
        self.joint_names = list(robot.joint_names)
        self.clock = clock
        self._lock = threading.Lock()
        self._from = robot.default_posture.copy()
        self._to = robot.default_posture.copy()
        self._start_s = clock()
        self._duration_s = 0.0
        self._powered = np.ones(robot.n_joints, dtype=bool)
        self._untouched = _read_only(np.zeros(robot.n_sensors))  # no skin, no IMU: the same zeros each time
        self._level = _read_only(np.zeros(2))
        self.connected = False

    def connect(self) -> None:
        self.connected = True

    def close(self) -> None:
        self.connected = False

    def _posture(self, now: float) -> np.ndarray:
        if self._duration_s <= 0 or now - self._start_s >= self._duration_s:  # arrived
            return self._to.copy()
        s = max(0.0, (now - self._start_s) / self._duration_s)
        return self._from + s * (self._to - self._from)

    def command(self, posture: np.ndarray, duration_s: float) -> None:
        now = self.clock()
        with self._lock:
            current = self._posture(now)
            target = np.where(self._powered, np.asarray(posture, float), current)
            self._from, self._to, self._start_s, self._duration_s = current, target, now, max(0.0, duration_s)

    def set_power(self, mask: np.ndarray) -> None:
        """A joint turned off stays where it is (nothing moves it without a robot)."""
        now = self.clock()
        with self._lock:
            mask = np.asarray(mask, dtype=bool).copy()
            current = self._posture(now)
            off = ~mask
            self._from = np.where(off, current, self._from)
            self._to = np.where(off, current, self._to)
            self._powered = mask

    def latest_state(self) -> RobotState:
        now = self.clock()
        with self._lock:
            posture = self._posture(now)
            powered = self._powered.copy()
        return RobotState(now, posture, powered, self._untouched, self._level, target=posture)


def _read_only(array: np.ndarray) -> np.ndarray:
    """``array``, which nothing may change from now on (a state shares it with the next)."""
    array.flags.writeable = False
    return array
