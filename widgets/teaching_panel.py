"""TeachingPanel: who is teaching, the mode, and how the interpreter is doing: touches, meanings
taught, the ratio taught / touches over the session (thesis Fig. 4.15), and the user's actions
by touch against what the same keyframe edits would have cost with sliders
(app.core.action_counts), in words and as a second curve over the session (below 1: touching
saved actions).

Signals:
    teach_toggled(bool)   the Teach button (the pedal for people without one)
    remember_clicked()    RecPoint: store what is on show as the meaning of the last touch
    alternative_clicked() show the next most likely meaning of the last touch (a pedal tap)
"""

from __future__ import annotations

import numpy as np
import pyqtgraph as pg
from PySide6.QtCore import Signal
from PySide6.QtWidgets import QHBoxLayout, QLabel, QPushButton, QVBoxLayout, QWidget

from interpret.taught_example import meanings
from widgets.qt_utils import signals_blocked

MIN_TOUCHES_SHOWN = 10
LEGEND_ROOM = 1.45  # the chart's top over its highest value: room for the legend above the curves


class TeachingPanel(QWidget):
    teach_toggled = Signal(bool)
    remember_clicked = Signal()
    alternative_clicked = Signal()

    def __init__(self, teaching, pedal_name: str, parent=None):
        """``teaching``: the user's meanings and provision mode (``app.core.teaching.Teaching``)."""
        super().__init__(parent)
        self.teaching = teaching
        column = QVBoxLayout(self)
        column.setContentsMargins(6, 4, 6, 4)
        self.summary = QLabel()
        self.summary.setObjectName("teaching_summary")
        self.summary.setWordWrap(True)
        column.addWidget(self.summary)
        row = QHBoxLayout()
        self.teach = QPushButton(f"Teach (hold {pedal_name})")
        self.teach.setCheckable(True)
        self.teach.setToolTip("Touch-meaning provision: the robot goes back to before the last touch; "
                              "show what the touch meant, then release")
        self.teach.toggled.connect(self.teach_toggled.emit)
        self.remember = QPushButton("Remember")
        self.remember.setToolTip("Store the posture on show as what the last touch should have done")
        self.remember.clicked.connect(self.remember_clicked.emit)
        self.alternative = QPushButton("Other meaning")
        self.alternative.setToolTip("Show the next most likely meaning of the last touch on the robot (a short "
                                    "pedal tap does the same); release the pedal, or touch on, to keep it")
        self.alternative.clicked.connect(self.alternative_clicked.emit)
        row.addWidget(self.teach)
        row.addWidget(self.alternative)
        row.addWidget(self.remember)
        column.addLayout(row)
        self.plot = pg.PlotWidget(background="w", enableMenu=False)  # no right-click menu: none is built
        self.plot.setMinimumHeight(110)
        self.plot.setMouseEnabled(x=False, y=False)
        self.plot.setLabel("bottom", "touches")
        self.plot.setLabel("left", "ratio")
        self.plot.setXRange(0, MIN_TOUCHES_SHOWN, padding=0)
        self.plot.addLegend(offset=(-4, 2), labelTextSize="8pt", brush=pg.mkBrush(255, 255, 255, 220))
        self.curve = self.plot.plot([], [], pen=pg.mkPen("#d62728", width=2), symbol="o", symbolSize=4,
                                    symbolPen=None, symbolBrush="#d62728", name="taught / touches")
        self.actions_curve = self.plot.plot([], [], pen=pg.mkPen("#1f5fbf", width=2),
                                            name="actions by touch / with sliders")
        column.addWidget(self.plot, 1)
        teaching.counts_changed.connect(self._on_counts_changed)
        teaching.mode_changed.connect(self._on_mode_changed)
        teaching.user_changed.connect(self._on_user_changed)
        self._on_counts_changed()

    def set_pedal_name(self, name: str) -> None:
        self.teach.setText(f"Teach (hold {name})")

    def _on_counts_changed(self) -> None:
        counts = self.teaching.counts
        known = meanings(self.teaching.interpreter.n_examples)
        stored = "" if self.teaching.available else " — meaning database unavailable, nothing is saved"
        actions = self.teaching.actions
        picked = f", {actions.picks} picked" if actions.picks else ""
        self.summary.setText(
            f"<b>{self.teaching.user}</b>: {known} known{stored}<br>"
            f"This session: {counts.touches} touches, {counts.taught} taught"
            + (f" ({100 * counts.ratio():.0f} %)" if counts.touches else "") + picked
            + f"<br>Actions: {actions.by_touch} by touch, {actions.by_sliders} with sliders for the same edits"
            + f" ({_saved(actions.saved())})")
        highest = 1.0
        if counts.history:
            history = np.array(counts.history, dtype=float)
            touches = np.maximum(history[:, 0], 1)
            self.curve.setData(history[:, 0], history[:, 1] / touches)
            edited = history[:, 3] > 0  # before any edit changed a joint, sliders cost nothing yet
            ratios = history[edited, 2] / history[edited, 3]
            self.actions_curve.setData(history[edited, 0], ratios)
            if len(ratios):
                highest = max(highest, float(np.ceil(2 * ratios.max()) / 2))  # in halves, for a calm axis
        else:
            self.curve.setData([], [])
            self.actions_curve.setData([], [])
        self.plot.setYRange(0, LEGEND_ROOM * highest, padding=0)  # the legend's rows above the curves
        # whole touches from 0, at least MIN_TOUCHES_SHOWN wide: one touch is a point, not a zoomed axis
        last = float(counts.history[-1][0]) if counts.history else 0.0
        self.plot.setXRange(0, max(MIN_TOUCHES_SHOWN, last), padding=0.02)

    def _on_mode_changed(self, active: bool) -> None:
        with signals_blocked(self.teach):
            self.teach.setChecked(active)
        self._on_counts_changed()

    def _on_user_changed(self, user: str) -> None:
        self._on_counts_changed()


def _saved(count: int) -> str:
    """"5 saved", "3 more than sliders"."""
    return f"{count} saved" if count >= 0 else f"{-count} more than sliders"
