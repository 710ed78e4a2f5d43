"""Simulated teachers: users at the three abstraction levels the thesis found (3.5), for tests and
benchmarks.  Qt-free.

A teacher wants a sequence of target postures.  At each step it touches the robot as that user
would (``intent``: which sensors, how hard, and what it *means* by that), looks at what the
interpreter did (``accepts``), and when the result is wrong teaches the meaning it had in mind.

- ``DirectTeacher``: a fixed sensor -> joint map ("press the front of the shin to bend the knee");
  the harder the press, the larger the step.
- ``PhysicalTeacher``: pushes where it wants the robot to yield; it means the change that springs
  at the joints would give: delta = k J^T (-n) * intensity (Jacobian transpose of the force at the
  pressed face).
- ``PrimitiveTeacher``: one tap means a whole movement (a knee tap = a step, a head tap = crouch).

``teach_session`` runs one teacher against an interpreter and records every touch, so the
teaching curve (the fraction of touches that needed teaching) can be measured honestly.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np

from interpret.interpreter import TouchInterpreter
from robot.model import RobotModel

STEP_RAD = 0.35  # what a full-intensity touch means to the direct and physical teachers
TAP_INTENSITY = 0.6


@dataclass(frozen=True)
class Intent:
    """A touch and the posture change its author means by it."""

    touch: np.ndarray
    delta: np.ndarray


@dataclass(frozen=True)
class TouchRecord:
    """One touch of a teaching session."""

    target_index: int
    touch: np.ndarray
    context: np.ndarray
    predicted: np.ndarray
    wanted: np.ndarray
    taught: bool


def quantised(intensity: float) -> float:
    """People press in coarse steps: intensities in tenths, at least 0.1."""
    return float(min(1.0, max(0.1, round(intensity, 1))))


class Teacher:
    """Base: the judgement shared by all teachers (direction right, size roughly right)."""

    name = "teacher"

    def __init__(self, robot: RobotModel):
        self.robot = robot

    def intent(self, current: np.ndarray, target: np.ndarray) -> Intent | None:
        raise NotImplementedError

    def accepts(self, current: np.ndarray, result: np.ndarray, intent: Intent) -> bool:
        """True when the robot moved roughly as meant: within 35 degrees of the intended direction
        and between 0.4 and 1.6 times the intended size."""
        wanted = intent.delta
        got = result - current
        size_wanted = float(np.linalg.norm(wanted))
        size_got = float(np.linalg.norm(got))
        if size_wanted < 1e-9:
            return size_got < 1e-3
        if size_got < 1e-9:
            return False
        cosine = float(wanted @ got) / (size_wanted * size_got)
        return cosine >= math.cos(math.radians(35)) and 0.4 <= size_got / size_wanted <= 1.6


class DirectTeacher(Teacher):
    """Fixed sensor -> joint map: two sensors per joint (one per direction)."""

    name = "direct"

    def __init__(self, robot: RobotModel):
        super().__init__(robot)
        self.sensor_for = self._build_map()

    def _build_map(self) -> dict[tuple[int, int], int]:
        """For each joint and sign, the unused sensor whose inward push best turns that joint.

        Distal joints choose first, so the elbow gets the forearm and the shoulder the upper arm,
        as a person would press the link just below the joint."""
        _, normals, jacobians = self.robot.sensor_jacobians(self.robot.default_posture)
        moved = np.linalg.norm(jacobians, axis=1) > 1e-9  # (n_sensors, n_joints)
        used: set[int] = set()
        mapping = {}
        for joint in sorted(range(self.robot.n_joints), key=lambda j: int(moved[:, j].sum())):
            for sign in (1, -1):
                motion = sign * jacobians[:, :, joint]  # (n, 3): how each centre moves for +sign
                lever = np.linalg.norm(motion, axis=1)
                alignment = np.einsum("ij,ij->i", -normals, motion) / np.maximum(lever, 1e-12)
                score = np.where(lever > 1e-6, alignment * lever, -np.inf)
                score[list(used)] = -np.inf
                best = int(np.argmax(score))
                if not np.isfinite(score[best]):
                    raise ValueError(f"no sensor can turn joint {self.robot.joint_names[joint]}")
                used.add(best)
                mapping[(joint, sign)] = best
        return mapping

    def intent(self, current, target):
        error = target - current
        joint = int(np.argmax(np.abs(error)))
        if abs(error[joint]) < 1e-3:
            return None
        sign = 1 if error[joint] > 0 else -1
        intensity = quantised(abs(error[joint]) / STEP_RAD)
        touch = np.zeros(self.robot.n_sensors)
        touch[self.sensor_for[(joint, sign)]] = intensity
        delta = np.zeros(self.robot.n_joints)
        delta[joint] = sign * STEP_RAD * intensity
        return Intent(touch, delta)


class PhysicalTeacher(Teacher):
    """Pushes a face; means what compliant joints would do: delta = k J^T (-n) * intensity."""

    name = "physical"

    def __init__(self, robot: RobotModel):
        super().__init__(robot)
        responses = self.responses(robot.default_posture)
        peak = np.max(np.abs(responses), axis=1)
        self.compliance = STEP_RAD / float(np.median(peak[peak > 1e-9]))

    def responses(self, posture: np.ndarray) -> np.ndarray:
        """(n_sensors, n_joints): joint motion per unit inward push on each sensor (before k)."""
        return self.robot.push_responses(posture)

    def intent(self, current, target):
        error = target - current
        responses = self.compliance * self.responses(current)
        power = np.einsum("nj,nj->n", responses, responses)
        usable = power > 1e-12
        amount = np.where(usable, responses @ error / np.where(usable, power, 1.0), 0.0)
        amount = np.clip(amount, 0.0, 1.0)
        gain = 2 * amount * (responses @ error) - amount**2 * power
        best = int(np.argmax(gain))
        if gain[best] <= 1e-6:
            return None
        intensity = quantised(amount[best])
        touch = np.zeros(self.robot.n_sensors)
        touch[best] = intensity
        return Intent(touch, intensity * responses[best])


# Whole movements of the thesis humanoids, in degrees: (sensor, opposite sensor, change).
PRIMITIVES_DEG = [
    ("RkneeFront", "RkneeBack", {"RhipPitch": -25, "RkneePitch1": 25, "RkneePitch2": 25, "RanklePitch": -25}),
    ("LkneeFront", "LkneeBack", {"LhipPitch": -25, "LkneePitch1": 25, "LkneePitch2": 25, "LanklePitch": -25}),
    ("headUp", "neckBack", {"RhipPitch": -20, "RkneePitch1": 20, "RkneePitch2": 20, "RanklePitch": -20,
                            "LhipPitch": -20, "LkneePitch1": 20, "LkneePitch2": 20, "LanklePitch": -20}),
    ("bodyLeft", "bodyRight", {"RhipRoll": 8, "LhipRoll": 8, "RankleRoll": -8, "LankleRoll": -8}),
    ("RhandBack", "RhandFront", {"RshoulderPitch": -50, "RelbowRoll": 20}),
    ("LhandBack", "LhandFront", {"LshoulderPitch": -50, "LelbowRoll": -20}),
    ("RarmRight", "RarmLeft", {"RshoulderRoll": -40}),
    ("LarmLeft", "LarmRight", {"LshoulderRoll": 40}),
]


class PrimitiveTeacher(Teacher):
    """A tap means a whole movement; the opposite side means the movement back."""

    name = "primitive"

    def __init__(self, robot: RobotModel):
        super().__init__(robot)
        self.primitives: list[tuple[int, int, np.ndarray]] = []
        for forward, back, change in PRIMITIVES_DEG:
            if forward not in robot.sensor_index or back not in robot.sensor_index:
                raise ValueError(f"robot {robot.name} has no sensor {forward} / {back} for the primitive teacher")
            delta = np.zeros(robot.n_joints)
            for joint, degrees in change.items():
                delta[robot.joint_index[joint]] = math.radians(degrees)
            self.primitives.append((robot.sensor_index[forward], robot.sensor_index[back], delta))

    def movements(self) -> list[tuple[int, np.ndarray]]:
        """(sensor, change) for every primitive and its reverse."""
        return [(f, d) for f, _, d in self.primitives] + [(b, -d) for _, b, d in self.primitives]

    def targets(self, count: int, rng: np.random.Generator) -> list[np.ndarray]:
        """A motion made of whole movements: a random chain of primitives from the default posture."""
        posture = self.robot.default_posture.copy()
        out = []
        moves = self.movements()
        while len(out) < count:
            _, change = moves[int(rng.integers(len(moves)))]
            nxt = posture + change
            if np.allclose(self.robot.clamp(nxt), nxt):
                posture = nxt
                out.append(posture.copy())
        return out

    def intent(self, current, target):
        error = target - current
        best, best_gain = None, 1e-6
        for sensor, change in self.movements():
            gain = float(np.sum(error**2) - np.sum((error - change) ** 2))
            if gain > best_gain:
                best, best_gain = (sensor, change), gain
        if best is None:
            return None
        touch = np.zeros(self.robot.n_sensors)
        touch[best[0]] = TAP_INTENSITY
        return Intent(touch, best[1].copy())


TEACHERS: dict[str, type[Teacher]] = {t.name: t for t in (DirectTeacher, PhysicalTeacher, PrimitiveTeacher)}


def teach_session(teacher: Teacher, interpreter: TouchInterpreter, targets: Sequence[np.ndarray],
                  start: np.ndarray | None = None, max_touches_per_target: int = 12,
                  tolerance_rad: float = math.radians(4),
                  on_taught: Callable[[TouchRecord], None] | None = None) -> list[TouchRecord]:
    """The teacher builds a motion reaching each target in turn, teaching when misunderstood."""
    robot = teacher.robot
    current = robot.default_posture.copy() if start is None else np.asarray(start, float).copy()
    records: list[TouchRecord] = []
    for index, target in enumerate(targets):
        target = robot.clamp(target)
        for _ in range(max_touches_per_target):
            if np.max(np.abs(target - current)) < tolerance_rad:
                break
            intent = teacher.intent(current, target)
            if intent is None:
                break
            context = interpreter.context(current)
            predicted = interpreter.interpret(intent.touch, context)
            result = robot.clamp(current + predicted)
            taught = not teacher.accepts(current, result, intent)
            record = TouchRecord(index, intent.touch, context, result - current, intent.delta, taught)
            records.append(record)
            if taught:
                interpreter.add(intent.touch, context, intent.delta)
                if on_taught is not None:
                    on_taught(record)
                result = robot.clamp(current + intent.delta)
            current = result
    return records


def taught_fraction_per_block(records: Sequence[TouchRecord], block: int = 20) -> list[float]:
    """Fraction of touches that needed teaching in each block of ``block`` touches."""
    return [float(np.mean([r.taught for r in records[k:k + block]]))
            for k in range(0, len(records) - block + 1, block)]


def motion_targets(paths: Sequence, robot: RobotModel, mirrored: bool = False) -> list[np.ndarray]:
    """The keyframe postures of motion files, in order (optionally followed by their mirrors)."""
    from robot.formats.motion_io import load_motion

    out = []
    for path in paths:
        motion = load_motion(path, robot.joint_names)
        out.extend(robot.clamp(k.posture) for k in motion.keyframes)
        if mirrored:
            out.extend(robot.mirror(k.posture) for k in motion.keyframes)
    return out
