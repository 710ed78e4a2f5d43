"""TouchStrip: the touch in progress (or the last one), as sensor names with intensity bars; for a
CPG document, the pressed faces and what the length of a press does."""

from __future__ import annotations

import time
from collections.abc import Callable

import numpy as np
from PySide6.QtCore import QTimer
from PySide6.QtWidgets import QLabel

from widgets.models import Shown

KEYFRAME_HINT = "Touch: press a face of the robot; hold longer to press harder"
CPG_HINT = "long press: offset, medium: amplitude, tap: phase, two taps: frequency"
CPG_TIP = ("A press is timed by its joint's running oscillator: longer than half a cycle moves the offset, "
           "longer than 1/12 cycle changes the amplitude, a tap moves the phase; a second tap within a third "
           "of a cycle changes the frequency multiple (up when the second is the longer), on the torso the "
           "base frequency")


class TouchStrip(QLabel):
    def __init__(self, state: Shown, clock: Callable[[], float] = time.monotonic, parent=None):
        super().__init__(parent)
        self.state = state
        self.clock = clock
        self.setObjectName("touch_strip")
        self.setMinimumHeight(22)
        self._showing_cpg = False
        self._last_result = ""  # what the last applied touch did
        self._timer = QTimer(self)
        self._timer.setInterval(50)
        self._timer.timeout.connect(self._on_tick)
        state.touch_changed.connect(self._on_touch_changed)
        state.touch_applied.connect(self._on_touch_applied)
        state.document_changed.connect(self._on_document_changed)
        self._on_touch_changed()

    def describe(self, intensities: np.ndarray) -> str:
        names = self.state.robot.sensors
        pressed = np.flatnonzero(intensities > 0)
        return "  ".join(f"{names[k].name} {'▮' * max(1, round(intensities[k] * 10))} {intensities[k]:.2f}"
                         for k in pressed)

    def _on_document_changed(self) -> None:
        if self._reads_presses() != self._showing_cpg:  # another kind of document: its hint
            if not self._reads_presses():
                self.setText(KEYFRAME_HINT)
            self._on_tick()

    def _reads_presses(self) -> bool:
        """The document reads each press itself (a CPG: by its length), not a learned meaning."""
        return not self.state.document.learned_touches

    def _on_touch_changed(self) -> None:
        if self.state.touch.pressing:
            self._timer.start()
        else:
            self._timer.stop()
        self._on_tick()

    def _on_tick(self) -> None:
        self._showing_cpg = self._reads_presses()
        if self._showing_cpg:  # read by the fixed protocol: the press's length, not its intensity
            now = self.state.touch_intensities(self.clock()) if self.state.touch.pressing else np.zeros(1)
            pressed = [self.state.robot.sensors[k].name for k in np.flatnonzero(now > 0)]
            self.setText(f"Touch: {', '.join(pressed)} pressed ({CPG_HINT})" if pressed else
                         f"Touch (CPG): play it, then press a face ({CPG_HINT})")
            self.setToolTip(CPG_TIP)
            return
        self.setToolTip("")
        if self.state.touch.active:
            self.setText("Touch: " + self.describe(self.state.touch_intensities(self.clock()))
                         + "   (Enter: apply now, Esc: discard)")
        else:  # none under way (applied, or discarded): the last result, else the hint
            self.setText(self._last_result if self.state.last_touch is not None and self._last_result
                         else KEYFRAME_HINT)

    def _on_touch_applied(self, pattern, delta) -> None:
        moved = int(np.count_nonzero(np.abs(delta) > 1e-6))
        result = (f"{moved} joint{'s' if moved != 1 else ''} changed" if moved
                  else "no change (no taught meaning matches)")
        self._last_result = f"Last touch: {self.describe(pattern.intensities)}  →  {result}"
        self.setText(self._last_result)
