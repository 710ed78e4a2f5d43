"""What a session of edits costs the user in actions, by touch and by sliders (issue 29).  Qt-free.

The same chained edits as ``interpret.protocol.run_session`` (the teacher touches toward each
target in turn; a wrong answer is taught; a probe set scores the interpreter every few touches),
with every user action counted:

- by touch: each touch is one action; a wrong answer then costs one pedal press.  When the
  interpreter offers ranked alternatives (``alternatives(touch, context, count)``) and ``picks`` >
  0, the press shows the first, a tap each the next ones, and the first the teacher's judge
  accepts is kept as the taught example; when none fits, a last tap goes back to the posture
  before the touch.  Without a fitting alternative, one slider drag follows per joint the meaning
  moves by at least ``DRAG_MIN_RAD``;
- by sliders: the same edits made with one drag per joint each edit changed by at least the
  tolerance the teacher works to (``TOLERANCE_RAD``), an edit being the work on one target (from
  the posture it started from to the one it ended at).

A touch answered by a picked alternative is taught (it stores an example) but costs no slider.
With ``interpreter`` None the answers are what the teacher means (a perfect interpreter): the
fewest actions by touch this teacher's habits allow (the probe error is then 0).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

from interpret.protocol import TOLERANCE_RAD, Curve, Probes, TargetWalk, probe_error_deg
from interpret.teachers import Teacher

DRAG_MIN_RAD = math.radians(0.5)  # a joint a teaching user moves with its slider


@dataclass
class ActionCurve(Curve):
    """A ``Curve`` with the user's actions after each touch: ``by_touch[k]`` and ``by_sliders[k]``
    after touch k + 1 (cumulative), and per touch whether a picked alternative answered it."""

    by_touch: list[int] = field(default_factory=list)
    by_sliders: list[int] = field(default_factory=list)
    picked: list[bool] = field(default_factory=list)

    def action_ratio(self, touches: int) -> float:
        """Actions by touch over actions by sliders after ``touches`` touches (nan before any edit)."""
        k = min(touches, len(self.by_touch)) - 1
        return self.by_touch[k] / self.by_sliders[k] if k >= 0 and self.by_sliders[k] else float("nan")

    def picked_ratio(self, third: int) -> float:
        """Fraction of touches answered by a picked alternative in the first, middle or last third."""
        chunks = np.array_split(np.array(self.picked, dtype=float), 3)
        return float(chunks[third].mean()) if len(chunks[third]) else float("nan")


def changed_joints(start: np.ndarray, end: np.ndarray, at_least_rad: float) -> int:
    return int(np.sum(np.abs(end - start) >= at_least_rad))


def run_action_session(teacher: Teacher, interpreter, targets: Sequence[np.ndarray], probes: Probes, edits: int,
                       score_every: int, picks: int = 0) -> ActionCurve:
    """Chained edits toward ``targets`` (cycled) until ``edits`` touches, counting actions;
    ``picks``: how many ranked alternatives the user looks at before the sliders (0: none)."""
    robot = teacher.robot
    curve = ActionCurve(probes.empty_error_deg())
    current = robot.default_posture.copy()
    taught = 0
    touch_actions = slider_actions = 0  # slider_actions: of the edits finished
    offers = picks > 0 and hasattr(interpreter, "alternatives")

    def score() -> None:
        curve.edits.append(len(curve.was_taught))
        curve.taught.append(taught)
        curve.error_deg.append(0.0 if interpreter is None else probe_error_deg(interpreter, probes))

    score()
    walk = TargetWalk(teacher, targets)
    edit_start = current.copy()
    while len(curve.was_taught) < edits:
        intent = walk.next_intent(current)
        if intent is None:  # the edit toward that target is finished
            slider_actions += changed_joints(edit_start, current, TOLERANCE_RAD)
            edit_start = current.copy()
            continue
        if interpreter is None:
            context, answer = None, intent.delta
        else:
            context = interpreter.context(current)
            answer = interpreter.interpret(intent.touch, context)
        result = robot.clamp(current + answer)
        touch_actions += 1
        accepted = teacher.accepts(current, result, intent)
        picked = False
        if not accepted:
            shown = None
            touch_actions += 1  # the pedal: the first alternative on show, or the posture before the touch
            offered = interpreter.alternatives(intent.touch, context, picks) if offers else []
            for k, alternative in enumerate(offered):
                candidate = robot.clamp(current + alternative)
                if teacher.accepts(current, candidate, intent):
                    shown, picked = candidate, True
                    touch_actions += k  # a tap for each alternative after the first
                    break
            if shown is None:
                shown = robot.clamp(current + intent.delta)
                # a tap past each alternative to the posture before the touch, then the sliders
                touch_actions += len(offered) + changed_joints(current, shown, DRAG_MIN_RAD)
            interpreter.teach(intent.touch, context, shown - current)
            taught += 1
            result = shown
        current = result
        curve.was_taught.append(not accepted)
        curve.picked.append(picked)
        curve.by_touch.append(touch_actions)
        curve.by_sliders.append(slider_actions + changed_joints(edit_start, current, TOLERANCE_RAD))
        if len(curve.was_taught) % score_every == 0:
            score()
    return curve
