"""Editing a CPG motion while it runs (thesis 5.3, 5.4): the editor's side.  Qt-free.

``CpgRun`` is the running network (``robot.cpg.CpgState``), told the time by ``Editor.tick``: it
steps the network with the document's parameters of the moment (an edit changes them without a
restart), and every commanded posture goes through the self-collision check along its path
(``robot.collision.CollisionGuard``, thesis 5.4): the robot is never commanded into a collision,
and the parts that would collide are flagged (drawn red).

``CpgTouchProtocol`` reads presses and releases by the thesis's fixed protocol, not the learned
interpreter: the press of a sensor is measured as the phase its joint (``robot.cpg_touch.
touched_joint``) advances meanwhile, read from the running network (``PressTimer``: a tap waits
Theta_P of phase for a second one, a double tap); a completed ``CpgTouch`` is turned into the new
motion by ``apply_cpg_touch``.  Touches are read while the network runs (as in the thesis: the user
touches the moving robot); a press while it is paused is told, not read.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from robot.collision import CollisionGuard, SelfCollision
from robot.cpg import CpgMotion, CpgState
from robot.cpg_touch import CpgTouch, PressTimer, apply_cpg_touch, touched_joint
from robot.model import RobotModel

CONTROL_STEP_S = 0.01  # the network is stepped at most this far at once (motion time)
MAX_CATCH_UP_S = 0.25  # a stalled window does not make the network race to catch up
CLOCK = -1  # CpgState.phase(-1): the clock's phase (a touch on the torso has no joint)


class CpgRun:
    """The network of a CPG document, run while the editor plays it.

    Attributes
    ----------
    network : the CpgState (None before the first play, or after ``reset``)
    output : the network's last outputs m_j (rad)
    commanded : what was commanded: the output, stopped short of a self-collision
    would_collide : the parts the output would have made collide at the last step (empty: free)
    """

    def __init__(self, robot: RobotModel, collisions: SelfCollision):
        self.robot = robot
        self.collisions = collisions
        self.guard = CollisionGuard(collisions)
        self.network: CpgState | None = None
        self.output: np.ndarray | None = None
        self.commanded: np.ndarray | None = None
        self.would_collide: frozenset[int] = frozenset()
        self.stopped_short = 0  # steps whose output was not commanded whole (a collision was on its way)
        self._last_s: float | None = None

    @property
    def running(self) -> bool:
        return self._last_s is not None

    def start(self, motion: CpgMotion, now_s: float, posture: np.ndarray) -> None:
        """Run on from where the network was (from rest the first time), moving from ``posture``."""
        if self.network is None:
            self.network = CpgState(motion)
        if self.commanded is None:  # from the posture on show, or short of it where that collides
            self.guard.reset(self.robot.default_posture)
            self.commanded = self.guard.step(self.robot.clamp(posture)).posture
        self._last_s = float(now_s)

    def pause(self) -> None:
        self._last_s = None

    def reset(self) -> None:
        """A new document, or Stop: the next play starts from the resting network."""
        self.network = None
        self.output = self.commanded = None
        self.would_collide = frozenset()
        self._last_s = None

    def advance(self, motion: CpgMotion, now_s: float) -> bool:
        """Step the network to ``now_s`` of the motion clock (motion time runs ``motion.speed`` times
        faster); False when it is not running or no time passed.  A clock that went back (a
        simulation reset to 0) is followed from where it is now."""
        if self._last_s is None or now_s <= self._last_s:
            if self._last_s is not None and now_s < self._last_s:
                self._last_s = float(now_s)
            return False
        dt = min(now_s - self._last_s, MAX_CATCH_UP_S) * motion.speed
        self._last_s = float(now_s)
        steps = max(1, math.ceil(dt / CONTROL_STEP_S - 1e-9))
        for _ in range(steps):
            output = self.network.step(motion, dt / steps)
        self.output = self.robot.clamp(output)
        self._command(self.output)
        return True

    def _command(self, target: np.ndarray) -> None:
        """The output, as far along the path from the last command as no two parts collide."""
        step = self.guard.step(target)
        self.commanded = step.posture
        self.would_collide = step.parts
        self.stopped_short += 0 if step.free else 1

    def cursor_s(self, motion: CpgMotion) -> float:
        """The clock's phase as a time in one period (the timeline's phase cursor)."""
        if self.network is None:
            return 0.0
        return (self.network.phase(CLOCK) % (2 * math.pi)) / motion.base_frequency

    def phase(self, joint: int | None) -> float:
        return self.network.phase(CLOCK if joint is None else joint)


@dataclass(frozen=True)
class CompletedTouch:
    """A touch read by the protocol, and the posture on show at its (first) push: what
    ``apply_cpg_touch`` is given (the network at the push is ``touch.push_state``)."""

    touch: CpgTouch
    posture: np.ndarray


class CpgTouchProtocol:
    """Presses and releases of sensors -> completed CPG touches, timed by the running network's
    phases (``robot.cpg_touch.PressTimer``).  ``motion()`` gives the document and ``posture()``
    the posture on show; ``run`` is the editor's."""

    def __init__(self, robot: RobotModel, run: CpgRun, motion: Callable[[], CpgMotion],
                 posture: Callable[[], np.ndarray]):
        self.robot = robot
        self.run = run
        self.motion = motion
        self.posture = posture
        self.timer = PressTimer()
        self._push_posture: np.ndarray | None = None  # at the first push of the touch under way
        self._tap_waiting = False

    def clear(self) -> None:
        self.timer = PressTimer()
        self._push_posture, self._tap_waiting = None, False

    @property
    def ready(self) -> bool:
        """Presses are timed only while the network runs (the thesis touches a moving robot)."""
        return self.run.running and self.run.network is not None

    def press(self, sensor: int, now_s: float) -> CompletedTouch | None:
        """A sensor pressed; returns a waiting tap that this press ends (another sensor, or too late)."""
        if not self.ready:
            return None
        name = self.robot.sensors[sensor].name
        posture = self.posture()
        found = touched_joint(self.robot, self.robot, name, posture)
        ended = self.timer.press(name, CLOCK if found is None else found[0], self.run.network)
        done = None
        if ended is not None:
            done = CompletedTouch(ended, self._push_posture)
            self._tap_waiting = False
        if not self._tap_waiting:  # this press begins a touch
            self._push_posture = posture
        return done

    def release(self, sensor: int, now_s: float) -> CompletedTouch | None:
        """A sensor let go: a medium or long press, or a double tap, is complete; a tap waits."""
        if not self.ready or not self.timer.pressed:
            return None
        touch = self.timer.release(self.run.network)
        self._tap_waiting = touch is None
        return None if touch is None else CompletedTouch(touch, self._push_posture)

    def poll(self, now_s: float) -> CompletedTouch | None:
        """A tap with no second press within Theta_P of phase: a single tap, complete."""
        if not self.ready or not self._tap_waiting:
            return None
        touch = self.timer.poll(self.run.network)
        if touch is None:
            return None
        self._tap_waiting = False
        return CompletedTouch(touch, self._push_posture)

    def apply(self, done: CompletedTouch) -> tuple[CpgMotion, str]:
        """The motion after the touch and its description (the undo step's name)."""
        return apply_cpg_touch(self.motion(), self.robot, self.robot, done.touch, done.posture,
                               done.touch.push_state)
