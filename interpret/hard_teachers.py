"""Simulated teachers unlike the three of ``interpret.teachers``: meanings that depend on the
posture, loose same-limb meanings, several faces pressed at once, noisy hold times, saturating
intensity, stray light contacts and a strict judge.  Qt-free.

Each teacher has a table of meanings, ``meanings(posture)`` (n_sensors, n_joints): the posture
change (rad) a full press of each sensor means in that posture.  Its habits (``Habits``) say how the
touches it makes relate to that table.  ``intent`` picks the sensor and intensity whose meaning
best reduces the remaining error, as a person would; random habits use the teacher's own seeded
generator, so a session is reproducible.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from interpret.teachers import STEP_RAD, DirectTeacher, Intent, PhysicalTeacher, Teacher
from robot.model import RobotModel

LEVELS = np.round(np.arange(1, 11) / 10, 1)  # the intensities people press: tenths
STRAY_INTENSITY = 0.1
CASE_THRESHOLD_RAD = math.radians(8)
STRICT_FLOOR_RAD = math.radians(3)
STRICT_FRACTION = 0.3


@dataclass(frozen=True)
class Habits:
    """How a teacher's touches relate to its meanings.

    pair_probability: chance of pressing a second face (on another part) in the same touch,
        meaning the sum of both faces' meanings (superposition).
    hold_noise: spread (log-normal sigma) of the registered intensity around the meant one; the
        meaning follows the intensity the teacher intended, not the one registered.
    saturation: 0 for a meaning proportional to intensity; k > 0 for (1 - e^{-k I}) / (1 - e^{-k}),
        so a light press already means most of the change.
    stray_probability: chance of an accidental light contact (intensity 0.1) on another sensor,
        meaning nothing.
    meaning_noise: relative spread of what the teacher means from one touch to the next.
    strict: judge every joint within max(3 degrees, 30 % of the meant change) instead of the
        direction-and-size judge of ``Teacher.accepts``.
    """

    pair_probability: float = 0.0
    hold_noise: float = 0.0
    saturation: float = 0.0
    stray_probability: float = 0.0
    meaning_noise: float = 0.0
    strict: bool = False

    def __post_init__(self) -> None:
        for name in ("pair_probability", "stray_probability"):
            if not 0.0 <= getattr(self, name) <= 1.0:
                raise ValueError(f"habits.{name}: expected a probability in [0, 1], got {getattr(self, name)}")
        for name in ("hold_noise", "saturation", "meaning_noise"):
            if getattr(self, name) < 0:
                raise ValueError(f"habits.{name}: expected >= 0, got {getattr(self, name)}")

    def gain(self, intensity: np.ndarray | float) -> np.ndarray | float:
        """Fraction of a full press's meaning that ``intensity`` means."""
        if self.saturation == 0:
            return intensity
        k = self.saturation
        return (1 - np.exp(-k * np.asarray(intensity))) / (1 - math.exp(-k))


def strictly_accepts(current: np.ndarray, result: np.ndarray, wanted: np.ndarray) -> bool:
    """Every joint within max(3 degrees, 30 % of its meant change)."""
    allowed = np.maximum(STRICT_FLOOR_RAD, STRICT_FRACTION * np.abs(wanted))
    return bool(np.all(np.abs(result - current - wanted) <= allowed))


class TableTeacher(Teacher):
    """A teacher whose meanings are a posture-dependent table, touched with ``habits``."""

    name = "table"

    def __init__(self, robot: RobotModel, habits: Habits | None = None, seed: int = 0):
        super().__init__(robot)
        self.habits = habits or Habits()
        self.rng = np.random.default_rng(seed)
        self.sensor_part = np.array([robot.part_index[s.part] for s in robot.sensors])

    def meanings(self, posture: np.ndarray) -> np.ndarray:
        raise NotImplementedError

    def _best(self, error: np.ndarray, table: np.ndarray, allowed: np.ndarray) -> tuple[int, float, float]:
        """(sensor, intensity, gain) of the press that most reduces |error|^2."""
        scaled = np.asarray(self.habits.gain(LEVELS))[None, :, None] * table[:, None, :]  # (n, levels, m)
        gain = np.sum(error**2) - np.sum((error[None, None] - scaled) ** 2, axis=2)
        gain[~allowed] = -np.inf
        sensor, level = np.unravel_index(int(np.argmax(gain)), gain.shape)
        return int(sensor), float(LEVELS[level]), float(gain[sensor, level])

    def intent(self, current, target):
        habits = self.habits
        error = target - current
        table = self.meanings(current)
        usable = np.any(np.abs(table) > 1e-9, axis=1)
        sensor, intensity, gain = self._best(error, table, usable)
        if gain <= 1e-6:
            return None
        touch = np.zeros(self.robot.n_sensors)
        delta = habits.gain(intensity) * table[sensor]
        presses = [(sensor, intensity)]
        if habits.pair_probability and self.rng.random() < habits.pair_probability:
            other_part = usable & (self.sensor_part != self.sensor_part[sensor])
            second, second_intensity, second_gain = self._best(error - delta, table, other_part)
            if second_gain > 1e-6:
                presses.append((second, second_intensity))
                delta = delta + habits.gain(second_intensity) * table[second]
        if habits.meaning_noise:
            delta = delta * (1 + habits.meaning_noise * self.rng.standard_normal(delta.shape)) * (delta != 0)
        for pressed, meant in presses:
            registered = meant * math.exp(habits.hold_noise * self.rng.standard_normal()) if habits.hold_noise \
                else meant
            touch[pressed] = min(1.0, max(0.1, round(registered, 1)))
        if habits.stray_probability and self.rng.random() < habits.stray_probability:
            free = np.flatnonzero(touch == 0)
            touch[free[int(self.rng.integers(len(free)))]] = STRAY_INTENSITY
        return Intent(touch, delta)

    def accepts(self, current, result, intent):
        if self.habits.strict:
            return strictly_accepts(current, result, intent.delta)
        return super().accepts(current, result, intent)


class DirectTableTeacher(TableTeacher):
    """The direct teacher's sensor -> joint map as a table (one joint per sensor, 0.35 rad a press)."""

    name = "direct-table"

    def __init__(self, robot: RobotModel, habits: Habits | None = None, seed: int = 0):
        super().__init__(robot, habits, seed)
        self.sensor_for = DirectTeacher(robot).sensor_for
        self.table = np.zeros((robot.n_sensors, robot.n_joints))
        for (joint, sign), sensor in self.sensor_for.items():
            self.table[sensor, joint] = sign * STEP_RAD

    def meanings(self, posture):
        return self.table


class PhysicalTableTeacher(TableTeacher):
    """The physical teacher's meanings (compliant joints yielding to the push) as a table."""

    name = "physical-table"

    def __init__(self, robot: RobotModel, habits: Habits | None = None, seed: int = 0):
        super().__init__(robot, habits, seed)
        self.physical = PhysicalTeacher(robot)

    def meanings(self, posture):
        return self.physical.compliance * self.physical.responses(posture)


class CasesTeacher(DirectTableTeacher):
    """Meanings that depend on the posture (thesis 3.4.2, "cases"): the joints of a limb are paired
    in the order of the slider groups, and when the first joint of a pair is more than 8 degrees
    above its default angle, the sensors of the two joints swap their meanings."""

    name = "cases"

    def __init__(self, robot: RobotModel, habits: Habits | None = None, seed: int = 0):
        super().__init__(robot, habits, seed)
        self.pairs = []
        for names in robot.groups.values():
            joints = [robot.joint_index[n] for n in names]
            self.pairs.extend(zip(joints[0::2], joints[1::2], strict=False))

    def meanings(self, posture):
        table = self.table.copy()
        for first, second in self.pairs:
            if posture[first] > self.robot.default_posture[first] + CASE_THRESHOLD_RAD:
                for sign in (1, -1):
                    a, b = self.sensor_for[(first, sign)], self.sensor_for[(second, sign)]
                    table[[a, b]] = table[[b, a]]
        return table


class LooseTeacher(TableTeacher):
    """Loose same-limb meanings (the thesis's subjects C and F): every face means a fixed random
    mix of the joints that move its part, 0.35 rad long, and what it means wavers by 15 % from one
    touch to the next."""

    name = "loose"

    def __init__(self, robot: RobotModel, habits: Habits | None = None, seed: int = 0, layout_seed: int = 0):
        super().__init__(robot, habits or Habits(meaning_noise=0.15), seed)
        table = np.zeros((robot.n_sensors, robot.n_joints))
        layout = np.random.default_rng(layout_seed)  # the person (fixed), apart from their touches (seed)
        for k, sensor in enumerate(robot.sensors):
            joints = robot.joints_moving_part[robot.part_index[sensor.part]]
            if len(joints) == 0:
                continue
            chosen = joints[-min(3, len(joints)):]  # the (up to) three joints nearest the part
            mix = layout.standard_normal(len(chosen)) * layout.uniform(0.3, 1.0, len(chosen))
            table[k, chosen] = STEP_RAD * mix / np.linalg.norm(mix)
        self.table = table

    def meanings(self, posture):
        return self.table


def hard_teachers(robot: RobotModel, seed: int = 0) -> dict[str, TableTeacher]:
    """The new teachers by name, each with its own seeded habits."""
    teachers = {
        "cases": CasesTeacher(robot, seed=seed),
        "loose": LooseTeacher(robot, seed=seed),
        "pairs": DirectTableTeacher(robot, Habits(pair_probability=0.6), seed),
        "noisy-hold": PhysicalTableTeacher(robot, Habits(hold_noise=0.35), seed),
        "saturating": DirectTableTeacher(robot, Habits(saturation=4.0), seed),
        "strict": PhysicalTableTeacher(robot, Habits(strict=True), seed),
        "mixed": CasesTeacher(robot, Habits(pair_probability=0.3, hold_noise=0.2, saturation=2.0,
                                            stray_probability=0.2, strict=True), seed),
    }
    for name, teacher in teachers.items():
        teacher.name = name
    return teachers

