"""Simulated teachers with habits none of ``interpret.teachers`` or ``interpret.hard_teachers``
has: a user who changes their mind halfway, one who moves the body as a whole (both sides at
once), and one whose hand spills onto the neighbouring face of the part it presses.  Qt-free.

- ``MindChangeTeacher`` ("mind-change"): the direct sensor -> joint map until ``switch_after``
  touches, then the physical meanings (the part gives way along the push): what the early
  examples taught becomes wrong, and an interpreter must let the newer examples win.  ``settle``
  moves a teacher to its second mind at once (the probes of a session measure the final meanings).
- ``BothSidesTeacher`` ("both-sides"): every face means the direct map's change on its own side
  and the mirror image of that change on the other: a knee press bends both knees, an arm press
  lifts both arms (whole-body coordination, symmetric).
- ``ClumsyTeacher`` ("clumsy"): the direct map, but two touches in five also press a
  neighbouring face of the same part at 0.2-0.4 of the intensity (a palm covers an edge), which
  means nothing: above the light-contact threshold an interpreter drops, so the touch looks like
  a two-face set never taught.
"""

from __future__ import annotations

import numpy as np

from interpret.hard_teachers import DirectTableTeacher, Habits, TableTeacher
from interpret.robot_options import joint_mirror
from interpret.teachers import PhysicalTeacher
from robot.model import RobotModel

SWITCH_AFTER = 150  # touches before the mind-change teacher means something else
SPILL_PROBABILITY = 0.4
SPILL_FRACTION = (0.2, 0.4)  # of the meant intensity, on the neighbouring face


class MindChangeTeacher(DirectTableTeacher):
    """The direct map for the first ``switch_after`` touches, then the physical meanings."""

    name = "mind-change"

    def __init__(self, robot: RobotModel, habits: Habits | None = None, seed: int = 0,
                 switch_after: int = SWITCH_AFTER):
        super().__init__(robot, habits, seed)
        if switch_after < 0:
            raise ValueError(f"switch_after: expected >= 0 touches, got {switch_after}")
        self.switch_after = switch_after
        self.physical = PhysicalTeacher(robot)
        self.touches = 0

    def settle(self) -> None:
        """Mean the second meanings from now on."""
        self.touches = max(self.touches, self.switch_after)

    def meanings(self, posture):
        if self.touches < self.switch_after:
            return self.table
        return self.physical.compliance * self.physical.responses(posture)

    def intent(self, current, target):
        intent = super().intent(current, target)
        if intent is not None:
            self.touches += 1
        return intent


class BothSidesTeacher(DirectTableTeacher):
    """Each face means the direct map's change and its mirror image on the other side."""

    name = "both-sides"

    def __init__(self, robot: RobotModel, habits: Habits | None = None, seed: int = 0):
        super().__init__(robot, habits, seed)
        perm, sign = joint_mirror(robot)
        mirrored = sign * self.table[:, perm]
        self.table = np.where(np.abs(self.table) > 0, self.table, mirrored)


class ClumsyTeacher(TableTeacher):
    """The direct map; a touch often also presses a neighbouring face of the same part, lighter."""

    name = "clumsy"

    def __init__(self, robot: RobotModel, habits: Habits | None = None, seed: int = 0):
        super().__init__(robot, habits, seed)
        self.table = DirectTableTeacher(robot).table
        self.neighbours = [np.flatnonzero((self.sensor_part == self.sensor_part[k]) & (np.arange(robot.n_sensors) != k))
                           for k in range(robot.n_sensors)]

    def meanings(self, posture):
        return self.table

    def intent(self, current, target):
        intent = super().intent(current, target)
        if intent is None or self.rng.random() >= SPILL_PROBABILITY:
            return intent
        pressed = int(np.argmax(intent.touch))
        free = [k for k in self.neighbours[pressed].tolist() if intent.touch[k] == 0]
        if not free:
            return intent
        touch = intent.touch.copy()
        spill = float(touch[pressed] * self.rng.uniform(*SPILL_FRACTION))
        touch[free[int(self.rng.integers(len(free)))]] = min(1.0, max(0.2, round(spill, 1)))
        return type(intent)(touch, intent.delta)


def everyday_teachers(robot: RobotModel, seed: int = 0) -> dict[str, TableTeacher]:
    """The teachers of this module by name, each seeded."""
    return {"mind-change": MindChangeTeacher(robot, seed=seed), "both-sides": BothSidesTeacher(robot, seed=seed),
            "clumsy": ClumsyTeacher(robot, seed=seed)}

