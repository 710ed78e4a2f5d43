"""The timeline of a CPG document: one settled period of each oscillating joint's output
(``CpgDocument.period_curves``, within the joint limits) against the time in the period; the
timeline's cursor is the clock's phase, moving while the network runs.  Joints with no amplitude
(mu = 0: they hold their offset) are thin grey lines without a legend entry, so the curves of the
joints that were given a swing stay readable."""

from __future__ import annotations

import numpy as np
import pyqtgraph as pg
from PySide6.QtWidgets import QLabel

PERIOD_POINTS = 240
COLOURS = ["#1f77b4", "#d62728", "#2ca02c", "#9467bd", "#ff7f0e", "#17becf", "#8c564b", "#e377c2",
           "#7f7f7f", "#bcbd22"]
RESTING_PEN = pg.mkPen("#c8c8c8", width=1)


class CpgPeriodView:
    """The curves of a CPG's period on the timeline's plot (shown or hidden with the document)."""

    def __init__(self, plot: pg.PlotWidget, legend: QLabel, joint_names: list[str]):
        self.plot = plot
        self.legend = legend
        self.joint_names = joint_names
        self.curves: list[pg.PlotDataItem] = []  # one per joint, in joint order
        self.swinging: list[int] = []  # the joints given an amplitude (coloured, in the legend)

    def show(self, document) -> np.ndarray:
        """Draw the period of ``document`` (``CpgDocument``: within the joint limits); returns the
        degrees drawn (for the angle range)."""
        motion = document.motion
        times, postures = document.period_curves(PERIOD_POINTS)
        degrees = np.degrees(postures)
        while len(self.curves) < len(self.joint_names):
            self.curves.append(self.plot.plot([], [], pen=RESTING_PEN))
        self.swinging = [j for j, o in enumerate(motion.oscillators) if o.amplitude > 0]
        entries = []
        for j, curve in enumerate(self.curves):
            if j in self.swinging:
                colour = COLOURS[len(entries) % len(COLOURS)]
                curve.setPen(pg.mkPen(colour, width=2))
                curve.setZValue(1)
                entries.append(f'<span style="color:{colour}">━ {self.joint_names[j]}</span>')
            else:
                curve.setPen(RESTING_PEN)
                curve.setZValue(0)
            curve.setData(times, degrees[:, j])
        resting = len(self.joint_names) - len(self.swinging)
        note = f'<span style="color:#777">one period ({motion.period_s:.2f} s); '
        note += f"grey: {resting} joints with no amplitude" if self.swinging else \
            "no joint has an amplitude yet: touch the robot while it runs (a medium press)"
        self.legend.setText("&nbsp;&nbsp;".join([*entries, note + "</span>"]))
        return degrees

    def hide(self) -> None:
        while self.curves:
            self.plot.removeItem(self.curves.pop())
        self.swinging = []
