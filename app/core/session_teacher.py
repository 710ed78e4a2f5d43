"""A simulated teacher using the editor as a person would: it puts the cursor at the time of
each target posture, touches, judges what the robot did, and when it is wrong presses the pedal,
shows the meaning with the sliders and releases the pedal.  Qt-free; drives the Editor's public
API only, so the sample sessions it makes replay through the same code."""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from app.core.editor import Editor
from interpret.teachers import Teacher
from robot.touch import TouchPattern

KEYFRAME_GAP_S = 0.5


def teach_in_editor(teacher: Teacher, editor: Editor, targets: Sequence[np.ndarray],
                    max_touches_per_target: int = 12, tolerance_rad: float = math.radians(4),
                    max_total_touches: int | None = None) -> tuple[int, int]:
    """Build a motion with one keyframe per target (until ``max_total_touches``); returns
    (touches, meanings taught)."""
    touches = taught = 0
    clock = 0.0
    for k, target in enumerate(targets):
        if max_total_touches is not None and touches >= max_total_touches:
            break
        editor.cursor_s = k * KEYFRAME_GAP_S
        target = editor.robot.clamp(target)
        for _ in range(max_touches_per_target):
            current = editor.posture()
            if np.max(np.abs(target - current)) < tolerance_rad:
                break
            intent = teacher.intent(current, target)
            if intent is None:
                break
            pressed = np.flatnonzero(intent.touch > 0)
            editor.press(pressed, clock)  # the presses the mouse makes, held for their intensity
            clock += float(intent.touch.max()) * editor.state.touch.full_scale_s
            editor.release(clock)
            editor.state.discard_touch()
            clock += 1.0
            editor.apply_touch(TouchPattern(intent.touch, clock - 1.0, clock))
            touches += 1
            if not teacher.accepts(current, editor.posture(), intent):
                editor.pedal_down()  # back to the posture before the touch
                editor.set_posture(current + intent.delta, "Sliders")  # the sliders
                if editor.pedal_up() is not None:  # pedal up: stored
                    taught += 1
    return touches, taught
