"""The user's actions this session, by touch, against what the same keyframe edits would have cost
with sliders (the count of benchmarks/actions.py, live).  Qt-free.

By touch: every touch, pedal press and tap to another alternative is one action, and so is each
joint moved with a slider while showing a meaning (by at least ``DRAG_MIN_RAD`` from the posture
on show when provision began or the last alternative was shown).  By sliders: for every keyframe
time touched, one drag per joint the touches and teachings there changed by at least
``TOLERANCE_RAD`` (what the simulated teachers work to) from the posture before the first of them.
The thresholds and the count of changed joints are interpret.action_sessions', so the live count and
the benchmark's agree.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from interpret.action_sessions import DRAG_MIN_RAD, changed_joints
from interpret.protocol import TOLERANCE_RAD


@dataclass
class KeyframeEdit:
    """The posture at one keyframe time before the first touch there, and after the latest."""

    start: np.ndarray
    latest: np.ndarray


@dataclass
class ActionCounts:
    touches: int = 0
    pedal_presses: int = 0
    taps: int = 0
    drags: int = 0
    picks: int = 0
    edits: dict[float, KeyframeEdit] = field(default_factory=dict)  # keyed by the cursor time (s)

    @property
    def by_touch(self) -> int:
        return self.touches + self.pedal_presses + self.taps + self.drags

    @property
    def by_sliders(self) -> int:
        return sum(changed_joints(e.start, e.latest, TOLERANCE_RAD) for e in self.edits.values())

    def saved(self) -> int:
        """Actions the session saved against sliders (negative: it cost more)."""
        return self.by_sliders - self.by_touch

    def changed(self, time_s: float, before: np.ndarray, after: np.ndarray) -> None:
        """The keyframe at ``time_s`` went from ``before`` to ``after`` (a touch or a teaching)."""
        key = round(float(time_s), 6)
        edit = self.edits.get(key)
        if edit is None:
            self.edits[key] = KeyframeEdit(np.array(before, float), np.array(after, float))
        else:
            edit.latest = np.array(after, float)

    def dragged(self, shown: np.ndarray, kept: np.ndarray) -> None:
        """A meaning shown with the sliders: from ``shown`` to ``kept``."""
        self.drags += changed_joints(np.asarray(shown), np.asarray(kept), DRAG_MIN_RAD)
