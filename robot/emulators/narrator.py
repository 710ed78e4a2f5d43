"""What a user would see of the emulated robot, told in words.  A real robot shows the servo setup
assistant's moves (robot/servo_setup.py): a wiggle (which joint moved), a probe (which way it
turned), the servos going limp (the robot to be posed by hand).  An emulated one has nothing to
look at, so the emulator tells them: ``main.py emulate`` on a terminal prints these lines on its
standard error.  Qt-free, no port.

A joint is moving once it is more than ``MOVING_RAD`` from where it rested; a move is over once
every moving joint has stood still for ``STILL_S``.  A move of one joint alone is told (with its
servo id, and its way against the model's angle, the way its slider's + goes); joints moving
together (a motion playing) are not.  Servos going limp together are told with how far the robot
stands from its default posture (no hand poses an emulated robot).
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np

MOVING_RAD = math.radians(1.5)
STILL_RAD = math.radians(0.05)  # a joint that moved less than this since the last look stands still
STILL_S = 1.0  # longer than the assistant's probe holds its turn (robot.servo_setup.MOVE_S)


class Narrator:
    """Watches an EmulatedRobot (``robot.emulators.pty_robot``) and says what one joint did."""

    def __init__(self, robot, say: Callable[[str], None]):
        self.robot = robot
        self.say = say
        with robot.lock:
            self.rest = robot.position.copy()
            self._powered = robot.powered.copy()
        self._last = self.rest.copy()
        self._low = np.zeros_like(self.rest)
        self._high = np.zeros_like(self.rest)
        self._moving = np.zeros(len(self.rest), dtype=bool)
        self._still_since = 0.0

    def watch(self, now: float) -> None:
        """Look at the robot at ``now`` (monotonic seconds); say what a move that ended did."""
        with self.robot.lock:
            self.robot.advance(now)
            position = self.robot.position.copy()
            powered = self.robot.powered.copy()
        limp = self._powered & ~powered
        if limp.sum() > 1:  # released together (a probe ending limps one servo: not told)
            self._tell_limp(position, limp, not powered.any())
        self._powered = powered
        offset = position - self.rest
        self._moving |= np.abs(offset) > MOVING_RAD
        self._low = np.minimum(self._low, offset)
        self._high = np.maximum(self._high, offset)
        if np.any(np.abs(position - self._last) > STILL_RAD):
            self._still_since = now
        self._last = position
        if not self._moving.any():
            self._low[:] = self._high[:] = 0.0
            return
        if now - self._still_since < STILL_S:
            return
        moved = np.flatnonzero(self._moving)
        if len(moved) == 1:
            self._tell_move(int(moved[0]), position)
        self.rest = position.copy()
        self._moving[:] = False
        self._low[:] = self._high[:] = 0.0

    def _servo(self, joint: int) -> str:
        name = self.robot.robot.joint_names[joint]
        spec = self.robot.robot.servos.get(name)
        return name if spec is None else f"servo {spec.id} ({name})"

    def _tell_move(self, joint: int, position: np.ndarray) -> None:
        low, high = math.degrees(self._low[joint]), math.degrees(self._high[joint])
        end = math.degrees(position[joint] - self.rest[joint])
        back = " and back" if abs(end) < math.degrees(MOVING_RAD) else f", to {end:+.0f}°"
        if low < -math.degrees(MOVING_RAD) and high > math.degrees(MOVING_RAD):
            self.say(f"{self._servo(joint)} wiggled: {high:+.0f}° and {low:+.0f}°{back}")
        elif high > math.degrees(MOVING_RAD):
            self.say(f"{self._servo(joint)} turned {high:+.0f}°{back}: the way its slider's + goes")
        else:
            self.say(f"{self._servo(joint)} turned {low:+.0f}°{back}: against its slider's +")

    def _tell_limp(self, position: np.ndarray, limp: np.ndarray, every: bool) -> None:
        robot = self.robot.robot
        which = "Every servo is limp" if every else f"{int(limp.sum())} servos are limp"
        away = np.where(limp, np.abs(position - robot.default_posture), 0.0)
        worst = int(np.argmax(away))
        if away[worst] < math.radians(0.5):
            there = "" if every else " there"
            self.say(f"{which}: the emulated robot stands in its default posture{there} (no hand poses it "
                     "here; it stays as it is).")
        else:
            self.say(f"{which}: the emulated robot stands {math.degrees(away[worst]):.0f}° from its default "
                     f"posture at {robot.joint_names[worst]} (no hand poses it here: start the emulator again "
                     "to have it in its default posture).")
