"""SafetyLayer: sits between the editor and every backend (a real robot is at the other end).

- every command is clamped to the joint limits;
- no joint is commanded faster than ``max_speed_rad_s``: the command's duration is stretched to
  cover the distance from every posture the backend may start its move from (below);
- the first command after connecting or resuming moves softly, over at least ``soft_start_s``;
- ``emergency_stop`` (Esc in the editor) goes limp (torque off) or holds the current posture;
- ``check`` is the watchdog: a backend whose clock stops advancing for ``watchdog_s`` while the
  robot executes a motion (the caller says so, or ``moving``: the last move is under way) is stopped;
- with ``self_collision`` (a ``robot.collision.SelfCollision``), a move whose path would make two
  parts of the robot collide is stopped short of the first contact (``last_collision`` names them);
- a target or a duration that is not a finite number, ``None`` or a posture of the wrong length
  raises ``robot.errors.UnsafeCommand`` and nothing reaches the backend.
After a stop, commands are refused until ``resume``, and torque can be turned off but not on.

The stop may come from any thread (the server's loop, the watchdog) while the editor's thread is
commanding: ``command``, ``emergency_stop``, ``set_power`` and ``resume`` share one lock, held only
across short work (reading the backend's latest state, ``backend.command`` and ``set_power``, which
return at once: each backend owns its thread), never across the collision sweep.  Each stop counts
one more in ``stops``; a command notes the count before its sweep and is sent, under the lock, only
if no stop came meanwhile.  So a move is either sent before the stop (whose hold follows it) or not
at all, and the stop never waits for a sweep.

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
since the last tick (softly after a start), and held after an emergency stop (a target the player
answered while the stop came is the backend's to drop: the simulated robot's stop ends the player,
but that one target may drive one control period).
"""

from __future__ import annotations

import threading
import time
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from robot.backend import RobotBackend, RobotState
from robot.errors import UnsafeCommand
from robot.model import RobotModel

STOP_MODES = ("hold", "limp")
SETTLED_RAD = 0.02  # a measured posture this close to the target has arrived (servos settle short)
SETPOINT_RAD = 5e-3  # a reported setpoint this close has arrived: a servo rounds it to its tick
# (half a tick: 7.7e-4 rad at 4096 a turn, 2.1e-3 at Hiwonder's 1500)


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
        self._lock = threading.Lock()  # what reaches the backend, and the stop; never held across a sweep
        self.stops = 0  # emergency stops so far: a command swept before a stop is not sent after it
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
        with self._lock:
            self.started = False
            self._sent = None
            self._last_change = self.clock()

    def close(self) -> None:
        self.backend.close()

    def latest_state(self) -> RobotState:
        return self.backend.latest_state()

    def set_power(self, mask: np.ndarray) -> bool:
        """Torque on or off per joint; after a stop, until ``resume``, joints can only be turned
        off (the mask is cut to those powered now).  True when applied as asked."""
        mask = np.asarray(mask, dtype=bool)
        with self._lock:
            if self.stopped:
                powered = np.asarray(self.backend.latest_state().powered, dtype=bool)
                if mask.shape == powered.shape and (mask & ~powered).any():
                    self.backend.set_power(mask & powered)
                    return False
            self.backend.set_power(mask)
        return True

    def setpoints(self) -> list[np.ndarray]:
        """The postures the backend may start the next move from (see the module docstring):
        where its setpoint is now and the target of the move under way; UnsafeCommand when the
        backend reports a posture that is not finite."""
        state = self.backend.latest_state()
        measured = np.asarray(state.posture, dtype=float)
        sent = self._sent
        if state.target is not None:
            now = [np.asarray(state.target, dtype=float)]
        elif sent is not None:
            now = [sent.at(self.clock()), measured]
        else:
            now = [measured]
        found = now if sent is None else [*now, sent.target]
        if not all(np.isfinite(p).all() for p in found):
            raise UnsafeCommand(f"{self.backend.name}: the measured posture is not finite; "
                                "the speed limit cannot be kept")
        return found

    def _swept(self, posture, duration_s) -> tuple[np.ndarray, float, frozenset[int]]:
        """(target clamped and stopped short of a self-collision, duration asked, colliding parts);
        UnsafeCommand for a command that is not finite numbers of the right shape.  Slow (the
        sweep): never under the lock."""
        target, duration = checked_command(posture, duration_s, self.robot.n_joints)
        target = self.robot.clamp(target)
        parts: frozenset[int] = frozenset()
        if self.self_collision is not None:
            found = self.self_collision.sweep(self.setpoints()[0], target)
            target, parts = found.posture, found.parts
        return target, duration, parts

    def _bounded(self, target: np.ndarray, duration_s: float) -> float:
        """The duration ``target`` gets: within the speed limit from every setpoint the backend may
        start from, read now (just before sending), and the soft start's after a start."""
        distance = max(float(np.max(np.abs(target - start), initial=0.0)) for start in self.setpoints())
        duration = max(duration_s, distance / self.max_speed_rad_s)
        return duration if self.started else max(duration, self.soft_start_s)

    def safe_duration(self, posture: np.ndarray, duration_s: float) -> tuple[np.ndarray, float]:
        """The clamped target (stopped short of a self-collision) and the duration the command
        would get now; UnsafeCommand for a command that is not finite numbers of the right shape."""
        target, duration, _ = self._swept(posture, duration_s)
        with self._lock:
            return target, self._bounded(target, duration)

    def command(self, posture: np.ndarray, duration_s: float) -> bool:
        """Send a safe version of the command; False (nothing sent) after an emergency stop, also
        one that came while its path was being checked; UnsafeCommand (nothing sent) for
        non-finite or misshapen input."""
        with self._lock:
            if self.stopped:
                return False
            stops = self.stops
        target, duration, parts = self._swept(posture, duration_s)
        with self._lock:
            if self.stopped or self.stops != stops:
                return False
            self._send(target, self._bounded(target, duration))
            self.last_collision = parts
            self.started = True
        return True

    def _send(self, target: np.ndarray, duration_s: float) -> None:
        """(under the lock) ``backend.command``, and the record of what it was told
        (``last_command``, ``_sent``)."""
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
        """Stop now, from any thread: hold where the robot is measured, or go limp.  No command
        reaches the backend after this returns until ``resume``."""
        with self._lock:
            self.stops += 1
            self.stopped = True
            self.stop_reason = reason
            if self.stop_mode == "limp":
                self.backend.set_power(np.zeros(self.robot.n_joints, dtype=bool))
            else:  # held where it is measured: a stop, not a move
                held = np.asarray(self.backend.latest_state().posture, dtype=float).copy()
                self._sent = None
                self._send(held, 0.0)

    def resume(self) -> None:
        with self._lock:
            self.stopped = False
            self.stop_reason = ""
            self.started = False  # move softly again
            self._last_change = self.clock()

    def moving(self) -> bool:
        """Whether the robot is executing a motion sent through this layer: a move was sent within
        the last ``watchdog_s`` (a stream of short moves, such as a play, is one motion), its time
        is not over on this layer's clock, or the backend's setpoint (within SETPOINT_RAD, a tick's
        rounding) or else its measured posture (within SETTLED_RAD) is not yet at its target on the
        powered joints."""
        sent = self._sent
        if sent is None:
            return False
        if self.clock() < sent.time_s + max(sent.duration_s, self.watchdog_s):
            return True
        state = self.backend.latest_state()
        at, tolerance = (state.posture, SETTLED_RAD) if state.target is None else (state.target, SETPOINT_RAD)
        powered = np.asarray(state.powered, dtype=bool)
        return bool(np.any(np.abs(np.asarray(at, dtype=float) - sent.target)[powered] > tolerance))

    def check(self, watching: bool | None = True) -> bool:
        """Watchdog; call it regularly (from any thread).  While watched, a backend whose clock
        stands for more than ``watchdog_s`` is stopped; time not watched does not count.
        ``watching``: True (the caller knows a motion is under way), None (while this layer's
        account says one is: ``moving``) or False (it cannot move: a paused simulation).  False
        once stopped."""
        if watching is None:
            watching = self.moving()
        now = self.clock()
        backend_time = self.backend.latest_state().time_s
        with self._lock:
            if backend_time != self._last_time or not watching:
                self._last_time = backend_time
                self._last_change = now
            silent_s = now - self._last_change
            fire = silent_s > self.watchdog_s and not self.stopped
        if fire:
            self.emergency_stop(f"{self.backend.name} stopped answering for {silent_s:.1f} s")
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
