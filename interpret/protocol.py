"""The interpreter comparison protocol (issue 12).  Qt-free.

A seeded sequence of chained edits: the teacher touches toward its current target, the interpreter
answers, and the teacher teaches only when its judge says the answer is wrong (the robot then
takes the meant change; otherwise it keeps the answer).  A separate probe set of the teacher's own
touches, never taught, is scored every few edits: the mean over probes of the largest joint
error (degrees).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from interpret.teachers import PrimitiveTeacher, Teacher, motion_targets
from robot.model import RobotModel

MOTIONS = Path(__file__).resolve().parent.parent / "resources" / "motions"
MOTION_FILES = ("walk.json", "kick.json", "squat_and_stand.json", "crawl.json")
JITTER_RAD = math.radians(4)
TOLERANCE_RAD = math.radians(4)
TOUCHES_PER_TARGET = 12


@dataclass(frozen=True)
class Probes:
    """Never-taught touches: touches (P, n), contexts (P, c), meant deltas (P, m)."""

    touches: np.ndarray
    contexts: np.ndarray
    deltas: np.ndarray

    def empty_error_deg(self) -> float:
        """The probe error of an interpreter that answers nothing."""
        return float(np.degrees(np.mean(np.max(np.abs(self.deltas), axis=1))))


@dataclass
class Curve:
    """One session: after ``edits[k]`` touches and ``taught[k]`` taught meanings the probe error
    was ``error_deg[k]``; ``was_taught`` per touch."""

    empty_error_deg: float
    edits: list[int] = field(default_factory=list)
    taught: list[int] = field(default_factory=list)
    error_deg: list[float] = field(default_factory=list)
    was_taught: list[bool] = field(default_factory=list)

    def taught_to_reach(self, fraction: float) -> int | None:
        """Taught meanings when the probe error first fell to ``fraction`` of the empty one."""
        for taught, error in zip(self.taught, self.error_deg, strict=True):
            if error <= fraction * self.empty_error_deg:
                return taught
        return None

    def taught_ratio(self, third: int) -> float:
        """Fraction of touches taught in the first (0), middle (1) or last (2) third."""
        chunks = np.array_split(np.array(self.was_taught, dtype=float), 3)
        return float(chunks[third].mean()) if len(chunks[third]) else float("nan")


def session_targets(teacher: Teacher, count: int, seed: int) -> list[np.ndarray]:
    """A seeded motion to build: the bundled motions' keyframes and their mirrors, shuffled and
    jittered by 4 degrees (the primitive teacher chains its own whole movements instead)."""
    rng = np.random.default_rng(seed)
    if isinstance(teacher, PrimitiveTeacher):
        return teacher.targets(count, rng)
    robot = teacher.robot
    pool = motion_targets([MOTIONS / name for name in MOTION_FILES], robot, mirrored=True)
    picks = rng.integers(len(pool), size=count)
    return [robot.clamp(pool[k] + rng.normal(0, JITTER_RAD, robot.n_joints)) for k in picks]


def probe_set(teacher: Teacher, count: int, seed: int, n_context: int) -> Probes:
    """``count`` touches the teacher makes from one target posture toward another."""
    targets = session_targets(teacher, 2 * count + 40, seed)
    touches, contexts, deltas = [], [], []
    k = 0
    while len(touches) < count and k + 1 < len(targets):
        current, target = targets[k], targets[k + 1]
        k += 2
        intent = teacher.intent(current, target)
        if intent is None:
            continue
        touches.append(intent.touch)
        contexts.append(np.concatenate([current, np.zeros(n_context - len(current))]))
        deltas.append(intent.delta)
    return Probes(np.array(touches), np.array(contexts), np.array(deltas))


def probe_error_deg(interpreter, probes: Probes) -> float:
    """Mean over probes of the largest joint error (degrees)."""
    errors = [np.max(np.abs(interpreter.interpret(t, c) - d))
              for t, c, d in zip(probes.touches, probes.contexts, probes.deltas, strict=True)]
    return float(np.degrees(np.mean(errors)))


class TargetWalk:
    """The teacher's touches toward ``targets`` in turn (cycled), as the chained edits make them:
    a target is left once the posture is within ``TOLERANCE_RAD`` of it or after
    ``TOUCHES_PER_TARGET`` touches toward it."""

    def __init__(self, teacher: Teacher, targets: Sequence[np.ndarray]):
        self.teacher = teacher
        self.targets = targets
        self.target_index = 0
        self.on_target = 0  # touches toward the current target
        self.stalls = 0  # targets left in a row without a touch

    def next_intent(self, current: np.ndarray):
        """The teacher's next touch from ``current`` toward the current target, or None when that
        target is done (the walk has moved on to the next); RuntimeError when no target drew a
        touch in a whole cycle."""
        robot = self.teacher.robot
        target = robot.clamp(self.targets[self.target_index % len(self.targets)])
        intent = None
        if np.max(np.abs(target - current)) >= TOLERANCE_RAD and self.on_target < TOUCHES_PER_TARGET:
            intent = self.teacher.intent(current, target)
        if intent is None:
            self.target_index, self.on_target = self.target_index + 1, 0
            self.stalls += 1
            if self.stalls > len(self.targets):
                raise RuntimeError(f"teacher {self.teacher.name}: no touch toward any target")
            return None
        self.stalls, self.on_target = 0, self.on_target + 1
        return intent


def run_session(teacher: Teacher, interpreter, targets: list[np.ndarray], probes: Probes, edits: int,
                score_every: int, on_touch: Callable[[np.ndarray, np.ndarray, bool, float], None] | None = None
                ) -> Curve:
    """Chained edits toward ``targets`` (cycled) until ``edits`` touches; scored every ``score_every``.

    ``on_touch(touch, context, accepted, confidence)`` is called per touch when given and the
    interpreter has ``confidence``."""
    robot: RobotModel = teacher.robot
    curve = Curve(probes.empty_error_deg())
    current = robot.default_posture.copy()
    taught = 0

    def score() -> None:
        curve.edits.append(len(curve.was_taught))
        curve.taught.append(taught)
        curve.error_deg.append(probe_error_deg(interpreter, probes))

    score()
    walk = TargetWalk(teacher, targets)
    while len(curve.was_taught) < edits:
        intent = walk.next_intent(current)
        if intent is None:
            continue
        context = interpreter.context(current)
        result = robot.clamp(current + interpreter.interpret(intent.touch, context))
        accepted = teacher.accepts(current, result, intent)
        if on_touch is not None and hasattr(interpreter, "confidence"):
            on_touch(intent.touch, context, accepted, interpreter.confidence(intent.touch, context))
        if not accepted:
            interpreter.teach(intent.touch, context, intent.delta)
            taught += 1
            result = robot.clamp(current + intent.delta)
        current = result
        curve.was_taught.append(not accepted)
        if len(curve.was_taught) % score_every == 0:
            score()
    return curve
