"""What a touch edits: the seam between the interpreter and the kind of motion.  Qt-free.

The editor interprets a touch into a posture change and hands the resulting posture to its touch
target; teaching returns the target to the posture before the touch the same way.  A keyframe
motion's target is the posture at the timeline cursor; another kind of motion (a CPG, whose touches
change oscillator parameters) brings a target of its own, and the window does not change.
"""

from __future__ import annotations

from typing import Protocol

import numpy as np

from app.core.state import EditorState


class TouchTarget(Protocol):
    def posture(self) -> np.ndarray:
        """The posture the touch acts on (radians, joint order)."""
        ...

    def apply(self, posture: np.ndarray) -> None:
        """Make ``posture`` the edited one (called inside the editor's edit path)."""
        ...


class KeyframeTouchTarget:
    """A keyframe motion: the posture at the cursor, stored as a keyframe there."""

    def __init__(self, state: EditorState):
        self.state = state

    def posture(self) -> np.ndarray:
        return self.state.displayed_posture()

    def apply(self, posture: np.ndarray) -> None:
        self.state.set_posture_at_cursor(posture)
