"""SafetyLayer: sits between the editor and every backend (a real robot is at the other end).

- every command is clamped to the joint limits;
- no joint is commanded faster than ``max_speed_rad_s``: the command's duration is stretched to
  cover the distance from every posture the backend may start its move from (below);
- the first command after connecting or resuming moves softly, over at least ``soft_start_s``;
- ``emergency_stop`` (Esc in the editor) goes limp (torque off) or holds the current posture;
- ``check`` is the watchdog: a backend whose clock stops advancing for ``watchdog_s`` is stopped;
- with ``self_collision`` (a ``robot.collision.SelfCollision``), a move whose path would make two
  parts of the robot collide is stopped short of the first contact (``last_collision`` names them);
- a target or a duration that is not a finite number, ``None`` or a posture of the wrong length
  raises ``robot.errors.UnsafeCommand`` and nothing reaches the backend.
After a stop, commands are refused until ``resume``.

The speed limit holds for the stream actually sent, by construction rather than by timing: a
backend moves linearly from where its servo setpoint is when the command reaches it.  The layer
reads that setpoint (``RobotState.target``; without one, its own record of what it sent, on its
clock, and the measured posture) after the collision sweep, just before sending.  Until the
command arrives the setpoint can only go on along the previous move, towards the previous target,
so the distance is taken from both ends of that segment: per joint, a point between them is never
further from the new target than the further of the two.

A reacting player that a backend ticks itself (robust playback on the simulated robot, on its
physics thread) gets the same rules through ``guarded(policy)``: each tick's target is checked,
clamped, swept for self-collision from the last target, limited to the speed limit over the time
since the last tick (softly after a start), and held after an emergency stop.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from robot.backend import RobotBackend, RobotState
from robot.errors import UnsafeCommand
from robot.model import RobotModel

STOP_MODES = ("hold", "limp")


def checked_command(posture, duration_s, n_joints: int) -> tuple[np.ndarray, float]:
    """(posture as floats, duration) of a command, or UnsafeCommand naming what is wrong."""
    if posture is None:
        raise UnsafeCommand(f"posture: expected {n_joints} joint angles (rad), found None")
    try:
        target = np.asarray(posture, dtype=float)
    except (TypeError, ValueError):
        raise UnsafeCommand(f"posture: expected {n_joints} joint angles (rad), found {posture!r:.80}") from None
    if target.shape != (n_joints,):
        raise UnsafeCommand(f"posture: expected {n_joints} joint angles (rad), found shape {target.shape}")
    bad = np.flatnonzero(~np.isfinite(target))
    if bad.size:
        raise UnsafeCommand(f"posture: joint {bad[0]} is {target[bad[0]]}, expected a finite angle (rad)")
    try:
        duration = float(duration_s)
    except (TypeError, ValueError):
        raise UnsafeCommand(f"duration_s: expected a number of seconds, found {duration_s!r:.80}") from None
    if not (np.isfinite(duration) and duration >= 0):
        raise UnsafeCommand(f"duration_s: expected a finite number of seconds >= 0, found {duration}")
    return target, duration


class SafetyLayer:
    def __init__(self, backend: RobotBackend, robot: RobotModel, max_speed_rad_s: float = 4.0,
                 soft_start_s: float = 2.0, stop_mode: str = "hold", watchdog_s: float = 1.0,
                 clock: Callable[[], float] = time.monotonic, self_collision=None):
        if stop_mode not in STOP_MODES:
            raise ValueError(f"stop_mode: expected one of {STOP_MODES}, found {stop_mode!r}")
        self.backend = backend
        self.robot = robot
        self.max_speed_rad_s = max_speed_rad_s
        self.soft_start_s = soft_start_s
        self.stop_mode = stop_mode
        self.watchdog_s = watchdog_s
        self.clock = clock
        self.self_collision = self_collision
        self.last_collision: frozenset[int] = frozenset()
        self.last_command: tuple[np.ndarray, float] | None = None  # (target, duration_s) last sent
        self._sent: Ramp | None = None  # the last move sent, as the backend runs it (on this layer's clock)
        self.stopped = False
        self.stop_reason = ""
        self.started = False  # a command went out since connecting or resuming (else: the soft start)
        self._last_time: float | None = None
        self._last_change = clock()

    @property
    def name(self) -> str:
        return self.backend.name

    @property
    def capabilities(self) -> frozenset[str]:
        return self.backend.capabilities

    @property
    def joint_names(self) -> list[str]:
        return self.backend.joint_names

    def connect(self) -> None:
        self.backend.connect()
        self.started = False
        self._sent = None
        self._last_change = self.clock()

    def close(self) -> None:
        self.backend.close()

    def latest_state(self) -> RobotState:
        return self.backend.latest_state()

    def set_power(self, mask: np.ndarray) -> None:
        self.backend.set_power(mask)

    def setpoints(self) -> list[np.ndarray]:
        """The postures the backend may start the next move from (see the module docstring):
        where its setpoint is now and the target of the move under way; UnsafeCommand when the
        backend reports a posture that is not finite."""
        state = self.backend.latest_state()
        measured = np.asarray(state.posture, dtype=float)
        if state.target is not None:
            now = [np.asarray(state.target, dtype=float)]
        elif self._sent is not None:
            now = [self._sent.at(self.clock()), measured]
        else:
            now = [measured]
        found = now if self._sent is None else [*now, self._sent.target]
        if not all(np.isfinite(p).all() for p in found):
            raise UnsafeCommand(f"{self.backend.name}: the measured posture is not finite; "
                                "the speed limit cannot be kept")
        return found

    def safe_duration(self, posture: np.ndarray, duration_s: float) -> tuple[np.ndarray, float]:
        """The clamped target (stopped short of a self-collision) and the duration the command
        really gets; UnsafeCommand for a command that is not finite numbers of the right shape."""
        target, duration = checked_command(posture, duration_s, self.robot.n_joints)
        target = self.robot.clamp(target)
        if self.self_collision is not None:
            found = self.self_collision.sweep(self.setpoints()[0], target)
            target, self.last_collision = found.posture, found.parts
        starts = self.setpoints()  # read again: the robot moved on while the path was checked
        distance = max(float(np.max(np.abs(target - start), initial=0.0)) for start in starts)
        duration = max(duration, distance / self.max_speed_rad_s)
        if not self.started:
            duration = max(duration, self.soft_start_s)
        return target, duration

    def command(self, posture: np.ndarray, duration_s: float) -> bool:
        """Send a safe version of the command; False (nothing sent) after an emergency stop;
        UnsafeCommand (nothing sent) for non-finite or misshapen input."""
        if self.stopped:
            return False
        target, duration = self.safe_duration(posture, duration_s)
        self._send(target, duration)
        self.started = True
        return True

    def _send(self, target: np.ndarray, duration_s: float) -> None:
        """``backend.command``, and the record of what it was told (``last_command``, ``_sent``)."""
        now = self.clock()
        if self._sent is not None:
            start = self._sent.at(now)
        else:
            start = np.asarray(self.backend.latest_state().posture, dtype=float).copy()
        self.backend.command(target, duration_s)
        self.last_command = (target, duration_s)
        self._sent = Ramp(now, start, target, duration_s)

    def guarded(self, policy) -> GuardedPolicy:
        """``policy``, a reacting player the backend ticks itself, under this layer's rules."""
        return GuardedPolicy(self, policy)

    def emergency_stop(self, reason: str = "emergency stop") -> None:
        self.stopped = True
        self.stop_reason = reason
        if self.stop_mode == "limp":
            self.backend.set_power(np.zeros(self.robot.n_joints, dtype=bool))
        else:  # held where it is measured: a stop, not a move
            held = np.asarray(self.backend.latest_state().posture, dtype=float).copy()
            self._sent = None
            self._send(held, 0.0)

    def resume(self) -> None:
        self.stopped = False
        self.stop_reason = ""
        self.started = False  # move softly again
        self._last_change = self.clock()

    def check(self) -> bool:
        """Watchdog; call it regularly.  False once the backend stopped answering (and was stopped)."""
        now = self.clock()
        backend_time = self.backend.latest_state().time_s
        if backend_time != self._last_time:
            self._last_time = backend_time
            self._last_change = now
        elif now - self._last_change > self.watchdog_s and not self.stopped:
            self.emergency_stop(f"{self.backend.name} stopped answering for {now - self._last_change:.1f} s")
        return not self.stopped


@dataclass(frozen=True)
class Ramp:
    """A move as backends run it: linearly from ``start`` to ``target`` over ``duration_s`` from
    ``time_s``."""

    time_s: float
    start: np.ndarray
    target: np.ndarray
    duration_s: float

    def at(self, time_s: float) -> np.ndarray:
        """The setpoint at ``time_s``."""
        s = 1.0 if self.duration_s <= 0 else min(1.0, max(0.0, (time_s - self.time_s) / self.duration_s))
        return self.start + s * (self.target - self.start)


class GuardedPolicy:
    """``policy`` (a ``robot.policy.ReactivePolicy``) with the safety layer's rules applied to every
    target it answers; made by ``SafetyLayer.guarded``."""

    def __init__(self, safety: SafetyLayer, policy):
        self.safety = safety
        self.policy = policy
        self.joint_names = policy.joint_names
        self.last_collision: frozenset[int] = frozenset()
        self._last: np.ndarray | None = None
        self._last_t = 0.0
        self._speed = safety.max_speed_rad_s

    def __getattr__(self, name: str):  # what the player reports (its mode, its commands) reads through
        return getattr(self.__dict__["policy"], name)

    @property
    def start_posture(self) -> np.ndarray:
        return self.safety.robot.clamp(np.asarray(self.policy.start_posture, dtype=float))

    def reset(self) -> None:
        self.policy.reset()
        self._last = None

    def act(self, t_s: float, state: RobotState) -> np.ndarray:
        safety = self.safety
        if self._last is None:  # from where the servos are driven now (else sensed), softly
            start = state.posture if state.target is None else state.target
            self._last, self._last_t = np.asarray(start, dtype=float).copy(), t_s
            self._speed = safety.max_speed_rad_s * 0.25 if not safety.started else safety.max_speed_rad_s
        if safety.stopped:
            return self._last
        target, _ = checked_command(self.policy.act(t_s, state), 0.0, safety.robot.n_joints)
        target = safety.robot.clamp(target)
        if safety.self_collision is not None:
            found = safety.self_collision.sweep(self._last, target)
            target, self.last_collision = found.posture, found.parts
        dt = max(t_s - self._last_t, 1e-3)
        step = np.clip(target - self._last, -self._speed * dt, self._speed * dt)
        ramp = safety.max_speed_rad_s * dt / max(safety.soft_start_s, dt)  # up to full speed over the soft start
        self._speed = min(safety.max_speed_rad_s, self._speed + ramp)
        self._last, self._last_t = self._last + step, t_s
        safety.started = True
        return self._last
