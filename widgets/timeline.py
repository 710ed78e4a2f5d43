"""Timeline: keyframe lines, a draggable cursor and joint-angle curves (pyqtgraph).

Dragging the cursor previews the interpolated posture; releasing it selects the time (snapped to a
keyframe when within a few pixels).  All keyframe lines are one item, and drawing costs pixels, not
keyframes: only the keyframes in view get a line, spanning the view's height, and keyframes that
fall on the same pixel column share one line (the first of them), so a motion of 20,000 keyframes
draws at most one line per column.  The joint curves are clipped to the view and downsampled to its
width (pyqtgraph's clipToView and autoDownsample, the peak method, so the extremes stay visible); a
motion of more than CURVE_KEYFRAMES_MAX keyframes is sampled across the view only, a few samples
per pixel (again after a zoom or pan), and in steps, one per pass of the event loop (its joints to
show picked so too), so the GUI thread is never held long by it (widgets/timeline_times.py).
Where keyframes are closer than a few pixels, the lines are plain and the curves thin (dashes and
thick zigzags cost time per pixel, and would not show).
Hovering near a keyframe puts a grip on it (the nearest keyframe, lines merged or not): dragging
the grip retimes that keyframe (one undo step in the editor core), clicking it jumps the cursor
there.  Keyframe labels are shown while they do not overlap at the current zoom.  The curves follow
the joints the last touch or slider changed.  A time range can be selected (``toggle_range``) for
stretching or compressing.  Mouse wheel zooms time, dragging the background pans.

A CPG document has no keyframes: the timeline shows one period of its joints' outputs instead
(widgets/cpg_timeline.py), and the cursor is the running network's phase.
"""

from __future__ import annotations

from collections.abc import Generator

import numpy as np
import pyqtgraph as pg
from PySide6.QtCore import Qt, QTimer
from PySide6.QtWidgets import QLabel, QVBoxLayout, QWidget

from widgets.cpg_timeline import CpgPeriodView
from widgets.models import KeyframeEdits, Shown
from widgets.timeline_times import (
    CURVE_KEYFRAMES_MAX,
    KEYFRAMES_PER_STEP,
    curve_times,
    first_per_column,
    in_view,
    joint_spread,
    nearest,
    run,
    sampled,
)

SNAP_PX = 6
CURVE_COLOURS = ["#1f77b4", "#d62728", "#2ca02c", "#9467bd", "#ff7f0e", "#17becf"]
CURVE_SAMPLES_PER_PX = 1.0  # curves denser than this on screen are downsampled (peak: a min and a max per pixel)
MAX_LABELS = 150  # more keyframes than this are drawn without labels
LABEL_GAP_PX = 8
LINE_COLOUR = "#3a6ea5"
DENSE_GAP_PX = 4  # keyframes closer than this on average are drawn with thin plain pens (dashes would not show)
MIN_ANGLE_SPAN_DEG = 10.0


class Timeline(QWidget):
    def __init__(self, state: Shown, edits: KeyframeEdits, parent=None):
        super().__init__(parent)
        self.editor = edits
        self.state = state
        self.curve_joints: list[int] = []
        self.plot = pg.PlotWidget(background="w", enableMenu=False)  # no right-click menu: none is built
        self.plot.setObjectName("timeline_plot")
        self.plot.showGrid(x=True, y=True, alpha=0.25)
        self.plot.setLabel("bottom", "time", units="s")
        self.plot.setLabel("left", "angle (°)")
        self.plot.getAxis("left").enableAutoSIPrefix(False)
        self.plot.getViewBox().setMouseEnabled(x=True, y=False)
        self.plot.setMinimumHeight(140)
        self.plot.setClipToView(True)  # the PlotItem's settings are its curves' (it sets them on each one added)
        self.plot.setDownsampling(auto=True, mode="peak")
        self.cursor = pg.InfiniteLine(pos=0.0, angle=90, movable=True, pen=pg.mkPen("#e4572e", width=2),
                                      hoverPen=pg.mkPen("#ff0000", width=3))
        self.cursor.setZValue(10)
        self.plot.addItem(self.cursor)
        self.range = pg.LinearRegionItem(values=(0.0, 1.0), movable=True, brush=(255, 200, 60, 50))
        self.range.setZValue(-10)
        self.range.setVisible(False)
        self.plot.addItem(self.range)
        self._dense = False  # keyframes closer than DENSE_GAP_PX on screen: thin plain lines and curves
        self.lines = pg.PlotCurveItem(pen=self._line_pen(), connect="pairs")
        self.lines.setZValue(-5)
        self.plot.addItem(self.lines, ignoreBounds=True)
        self.grip = pg.InfiniteLine(pos=0.0, angle=90, movable=True, pen=pg.mkPen(LINE_COLOUR, width=3),
                                    hoverPen=pg.mkPen("#1b3f6b", width=4))
        self.grip.setVisible(False)
        self.grip.setZValue(5)
        self.plot.addItem(self.grip, ignoreBounds=True)
        self.grip_index: int | None = None
        self.labels: list[pg.TextItem] = []
        self.curves: list[pg.PlotDataItem] = []
        self._motion = None
        self._times = np.zeros(0)
        self._curves_due = QTimer(self)  # many document changes in one go: the curves are redrawn once
        self._curves_due.setSingleShot(True)
        self._curves_due.setInterval(0)
        self._curves_due.timeout.connect(self._refresh)
        self._sampled_view: tuple[float, float, float] | None = None  # (x0, x1, width) a long motion was sampled for
        self._resample_due = QTimer(self)  # a long motion's curves after a zoom or pan, once
        self._resample_due.setSingleShot(True)
        self._resample_due.setInterval(0)
        self._resample_due.timeout.connect(self._on_resample_due)
        self._pick_joints = False  # a long motion just opened: the joints to show are picked in steps
        self._steps: Generator[None, None, None] | None = None  # the curves being made, a step at a time
        self._steps_refit = False  # and whether the angle axis is fitted to them once made
        self._step_due = QTimer(self)
        self._step_due.setSingleShot(True)
        self._step_due.setInterval(0)
        self._step_due.timeout.connect(self._on_step_due)
        self._letting_go: list[list] = []  # keyframes of motions shown before, freed a step at a time
        self._let_go_due = QTimer(self)
        self._let_go_due.setSingleShot(True)
        self._let_go_due.setInterval(0)
        self._let_go_due.timeout.connect(self._on_let_go_due)
        self.legend = QLabel()  # beside the plot, never over a curve
        self.legend.setObjectName("timeline_legend")
        self.legend.setContentsMargins(6, 0, 0, 0)
        layout = QVBoxLayout(self)
        layout.setContentsMargins(0, 0, 0, 0)
        layout.setSpacing(0)
        self.legend.setWordWrap(True)
        layout.addWidget(self.legend)
        layout.addWidget(self.plot)
        self.period_view = CpgPeriodView(self.plot, self.legend, state.robot.joint_names)
        self.cursor.sigPositionChanged.connect(self._on_cursor_dragged)
        self.cursor.sigPositionChangeFinished.connect(self._on_cursor_released)
        self.grip.sigPositionChangeFinished.connect(self._on_grip_released)
        self.grip.sigClicked.connect(self._on_grip_clicked)
        self.plot.scene().sigMouseMoved.connect(self._on_mouse_moved)
        self.plot.scene().sigMouseClicked.connect(self._on_clicked)
        self.plot.getViewBox().sigRangeChanged.connect(self._on_range_changed)
        self.plot.getViewBox().sigResized.connect(self._on_range_changed)
        state.document_changed.connect(self._on_document_changed)
        state.cursor_changed.connect(self._on_cursor_changed)
        state.touch_applied.connect(self._on_touch_applied)
        self._on_document_changed()

    # -- model -> view ----------------------------------------------------------------------

    def fit(self) -> None:
        end = max(self.state.motion.duration_s, 1.0)
        self.plot.setXRange(-0.02 * end, 1.05 * end, padding=0)

    def _on_cursor_changed(self, t: float) -> None:
        if abs(self.cursor.value() - t) > 1e-9:
            self.cursor.blockSignals(True)
            self.cursor.setValue(t)
            self.cursor.blockSignals(False)

    def _on_document_changed(self) -> None:
        motion = self.state.motion
        if not self._keyframes():
            self._show_period(self.state.document)
            return
        if self.period_view.curves:  # a period was on show
            self.period_view.hide()
            self._motion = None
        if motion is not self._motion:  # a new document: fit it and pick its curves (a long one's in steps)
            self._let_go(self._motion)
            self._motion = motion
            self._pick_joints = len(motion.keyframes) > CURVE_KEYFRAMES_MAX
            if not self._pick_joints:
                self.curve_joints = self.most_moving_joints()
            self.fit()
        self._steps = None  # of the motion as it was: made again once the changes are in
        self._times = motion.times.copy()
        self._draw_lines()
        if self.grip_index is not None and not self.grip.moving:
            self._hide_grip()
        self._curves_due.start()

    def _let_go(self, motion) -> None:
        """Hold the keyframes of the motion shown before a moment longer, to be freed a step at a
        time: when this was the last hold on a long motion, freeing its keyframes at once would
        keep the GUI thread for tens of milliseconds."""
        keys = getattr(motion, "keyframes", None)
        if keys is not None and len(keys) > KEYFRAMES_PER_STEP:
            self._letting_go.append(list(keys))
            self._let_go_due.start()

    def _on_let_go_due(self) -> None:
        keys = self._letting_go[-1]
        del keys[-KEYFRAMES_PER_STEP:]
        if not keys:
            self._letting_go.pop()
        if self._letting_go:
            self._let_go_due.start()

    def _keyframes(self) -> bool:
        return self.state.document.has_keyframes

    def _show_period(self, document) -> None:
        """A document with no keyframes (a CPG): its period's curves (fitted when the period changes)."""
        motion = document.motion
        refit = self._motion is None or getattr(self._motion, "period_s", None) != motion.period_s
        if motion is not self._motion:
            self._let_go(self._motion)
        self._motion = motion
        self._times = np.zeros(0)
        self._steps = None
        self.lines.setData([], [])
        self._hide_grip()
        self.range.setVisible(False)
        while self.labels:
            self.plot.removeItem(self.labels.pop())
        while self.curves:
            self.plot.removeItem(self.curves.pop())
        self._fit_angles(self.period_view.show(document))
        if refit:
            self.fit()

    def _refresh(self) -> None:
        """The labels and curves, redrawn once after any number of changes."""
        if not self._keyframes():
            return
        self._redraw_curves()
        self._update_labels()

    def _on_touch_applied(self, pattern, delta) -> None:
        if not self._keyframes():
            return
        changed = [int(j) for j in np.argsort(-np.abs(delta)) if abs(delta[j]) > 1e-6][:len(CURVE_COLOURS)]
        if changed:
            self.show_curves(changed)

    def _update_labels(self) -> None:
        keys = self.state.motion.keyframes
        wanted = len(keys) if len(keys) <= MAX_LABELS else 0
        while len(self.labels) > wanted:
            self.plot.removeItem(self.labels.pop())
        while len(self.labels) < wanted:
            label = pg.TextItem(color=LINE_COLOUR, anchor=(0.0, 0.0))  # to the right of its line
            label.setZValue(6)
            self.plot.addItem(label, ignoreBounds=True)
            self.labels.append(label)
        for k, (label, key) in enumerate(zip(self.labels, keys, strict=False)):
            text = key.name or f"{k + 1}"
            if label.toPlainText() != text:
                label.setText(text)
        self._place_labels()

    def _on_range_changed(self, *args) -> None:
        self._draw_lines()
        self._place_labels()
        if self._sampled_view is not None and self._sampled_view != self._view_key():
            self._resample_due.start()

    def _on_resample_due(self) -> None:
        if self._keyframes() and self._sampled_view is not None and self._sampled_view != self._view_key():
            self._redraw_curves(refit=False)

    def _view_key(self) -> tuple[float, float, float]:
        (x0, x1), _ = self.plot.getViewBox().viewRange()
        return float(x0), float(x1), float(self.plot.getViewBox().width())

    def curve_times(self) -> np.ndarray:
        """Where the curves are sampled (widgets.timeline_times.curve_times): across the motion, or
        for a motion of more than CURVE_KEYFRAMES_MAX keyframes across the view, again after a
        zoom or pan."""
        end = max(self.state.motion.duration_s, 1e-3)
        keys = self._times[self._times <= end]
        self._sampled_view = None if len(keys) <= CURVE_KEYFRAMES_MAX else self._view_key()
        return curve_times(keys, end, self._sampled_view)

    def _times_in_view(self) -> np.ndarray:
        (x0, x1), _ = self.plot.getViewBox().viewRange()
        return in_view(self._times, x0, x1)

    def line_times(self) -> np.ndarray:
        """The times a keyframe line is drawn at: the keyframes in view, the first of each pixel
        column (so never more lines than the view is pixels wide)."""
        (x0, _), _ = self.plot.getViewBox().viewRange()
        return first_per_column(self._times_in_view(), x0, self._pixel_s())

    def drawn_line_count(self) -> int:
        """How many keyframe lines are drawn (for tests: bounded by the view's width)."""
        x, _ = self.lines.getData()
        return 0 if x is None else len(x) // 2

    def drawn_curve_points(self) -> list[int]:
        """How many points of each joint curve are drawn, after clipping and downsampling."""
        return [0 if curve.getData()[0] is None else len(curve.getData()[0]) for curve in self.curves]

    def _line_pen(self):
        """Dashed keyframe lines; thin plain ones where they are too close for dashes to show
        (dashing costs time per pixel of line)."""
        if self._dense:
            return pg.mkPen(LINE_COLOUR, width=1)
        return pg.mkPen(LINE_COLOUR, width=1.5, style=Qt.PenStyle.DashLine)

    def _curve_pen(self, k: int):
        """The pen of the ``k``-th curve: thin where keyframes are dense (a thick zigzag costs time
        per pixel it covers)."""
        return pg.mkPen(CURVE_COLOURS[k % len(CURVE_COLOURS)], width=1 if self._dense else 2)

    def _draw_lines(self) -> None:
        """The keyframe lines in view, from the bottom of the view to its top (a dashed line is
        dashed along its whole length, so it is drawn no longer than it is seen)."""
        dense = len(self._times_in_view()) * DENSE_GAP_PX > self.plot.getViewBox().width()
        if dense != self._dense:
            self._dense = dense
            self.lines.setPen(self._line_pen())
            for k, curve in enumerate(self.curves):
                curve.setPen(self._curve_pen(k))
        times = self.line_times()
        _, (y0, y1) = self.plot.getViewBox().viewRange()
        self.lines.setData(np.repeat(times, 2), np.tile([y0, y1], len(times)))

    def _place_labels(self) -> None:
        """Labels at the top of the view, each shown only if it clears the previous shown one."""
        if not self.labels:
            return
        view = self.plot.getViewBox()
        (x0, x1), (_, y1) = view.viewRange()
        pixel_s = self._pixel_s()
        last_right = -np.inf
        for label, t in zip(self.labels, self._times, strict=False):
            label.setPos(float(t), y1)
            width_s = (label.boundingRect().width() + LABEL_GAP_PX) * pixel_s
            visible = x0 <= t <= x1 and t >= last_right
            label.setVisible(bool(visible))
            if visible:
                last_right = t + width_s

    def toggle_range(self) -> None:
        """Show (over the current view) or hide the time-range selection."""
        if self.range.isVisible() or not self._keyframes():
            self.range.setVisible(False)
            return
        (x0, x1), _ = self.plot.getViewBox().viewRange()
        start = max(0.0, self.state.cursor_s)
        self.range.setRegion((start, min(start + (x1 - x0) / 4, max(x1, start + 0.1))))
        self.range.setVisible(True)

    def selected_range(self) -> tuple[float, float] | None:
        if not self.range.isVisible():
            return None
        start, end = self.range.getRegion()
        return max(0.0, float(start)), max(0.0, float(end))

    def most_moving_joints(self, count: int = 3) -> list[int]:
        """The joints whose angle ranges over the motion's keyframes are largest."""
        keys = self.state.motion.keyframes
        return self._most_spread(run(joint_spread(keys)) if len(keys) >= 2 else None, count)

    @staticmethod
    def _most_spread(spread: np.ndarray | None, count: int = 3) -> list[int]:
        if spread is None:
            return []
        return [int(j) for j in np.argsort(-spread)[:count] if spread[j] > 1e-6]

    def show_curves(self, joints: list[int]) -> None:
        if not self._keyframes():
            return
        if self._pick_joints or list(joints) != self.curve_joints:
            self._pick_joints = False  # the joints asked for, not those being picked
            self.curve_joints = list(joints)
            self._curves_due.start()

    def _redraw_curves(self, refit: bool = True) -> None:
        """The curves made again: at once for a short motion, a step per pass of the event loop
        for a long one (a redraw asked for meanwhile starts again, fitting if either was to)."""
        refit = refit or (self._steps is not None and self._steps_refit)
        self._steps, self._steps_refit = self._curve_steps(refit), refit
        if len(self._times) <= CURVE_KEYFRAMES_MAX:
            steps, self._steps = self._steps, None
            run(steps)
        else:
            self._on_step_due()

    def _on_step_due(self) -> None:
        if self._steps is None:
            return
        try:
            next(self._steps)
        except StopIteration:
            self._steps = None
        else:
            self._step_due.start()

    def _curve_steps(self, refit: bool) -> Generator[None, None, None]:
        motion = self.state.motion
        if self._pick_joints:
            keys = list(motion.keyframes)
            spread = (yield from joint_spread(keys)) if len(keys) >= 2 else None
            if self._pick_joints:  # not chosen meanwhile (show_curves)
                self._pick_joints = False
                self.curve_joints = self._most_spread(spread)
            yield
        joints = list(self.curve_joints)
        times = self.curve_times()
        postures = (yield from sampled(motion, times)) if joints else None
        self._draw_curves(joints, times, postures, refit)

    def _draw_curves(self, joints: list[int], times: np.ndarray, postures: np.ndarray | None, refit: bool) -> None:
        while len(self.curves) > len(joints):
            self.plot.removeItem(self.curves.pop())
        entries = []
        for k, joint in enumerate(joints):
            colour = CURVE_COLOURS[k % len(CURVE_COLOURS)]
            if k == len(self.curves):
                self.curves.append(self.plot.plot([], [], pen=self._curve_pen(k),
                                                  autoDownsampleFactor=CURVE_SAMPLES_PER_PX))
            self.curves[k].setData(times, np.degrees(postures[:, joint]))
            entries.append(f'<span style="color:{colour}">━ {self.state.robot.joint_names[joint]}</span>')
        hint = '<span style="color:#777">curves: drag a slider or touch to show the joints it moves</span>'
        self.legend.setText("&nbsp;&nbsp;".join(entries) if entries else hint)
        if refit:
            self._fit_angles(None if postures is None else np.degrees(postures[:, joints]))

    def _fit_angles(self, degrees: np.ndarray | None) -> None:
        """A y range that shows the curves with room, never a degenerate one."""
        if degrees is None or degrees.size == 0:
            low, high = -MIN_ANGLE_SPAN_DEG, MIN_ANGLE_SPAN_DEG
        else:
            low, high = float(degrees.min()), float(degrees.max())
            if high - low < MIN_ANGLE_SPAN_DEG:
                middle = (high + low) / 2
                low, high = middle - MIN_ANGLE_SPAN_DEG / 2, middle + MIN_ANGLE_SPAN_DEG / 2
        span = high - low
        self.plot.setYRange(low - 0.08 * span, high + 0.2 * span, padding=0)  # room for the labels on top

    # -- view -> model ----------------------------------------------------------------------

    def _pixel_s(self) -> float:
        (x0, x1), _ = self.plot.getViewBox().viewRange()
        width = max(self.plot.getViewBox().width(), 1.0)
        return (x1 - x0) / width

    def nearest_keyframe(self, t: float) -> int | None:
        """The keyframe within SNAP_PX pixels of time ``t``, or None."""
        if not len(self._times):
            return None
        index = nearest(self._times, t)
        return index if abs(self._times[index] - t) <= SNAP_PX * self._pixel_s() else None

    def snap(self, t: float) -> float:
        """``t`` snapped to the nearest keyframe within SNAP_PX pixels."""
        index = self.nearest_keyframe(t)
        return float(self._times[index]) if index is not None else max(0.0, t)

    def grab_keyframe(self, index: int) -> pg.InfiniteLine:
        """Put the grip on keyframe ``index`` (what hovering near its line does); returns the grip."""
        self.grip_index = index
        self.grip.setValue(float(self._times[index]))
        self.grip.setVisible(True)
        return self.grip

    def _hide_grip(self) -> None:
        self.grip_index = None
        self.grip.setVisible(False)

    def _on_mouse_moved(self, scene_pos) -> None:
        if self.grip.moving:
            return
        t = self.plot.getViewBox().mapSceneToView(scene_pos).x()
        index = self.nearest_keyframe(t)
        if index is None:
            if self.grip_index is not None:
                self._hide_grip()
        elif index != self.grip_index:
            self.grab_keyframe(index)

    def _on_clicked(self, event) -> None:
        """A click in the plot puts the cursor there (on a keyframe within SNAP_PX of it)."""
        view = self.plot.getViewBox()
        if event.button() != Qt.MouseButton.LeftButton or not view.sceneBoundingRect().contains(event.scenePos()):
            return
        self.state.set_cursor(self.snap(view.mapSceneToView(event.scenePos()).x()))

    def _on_cursor_dragged(self) -> None:
        self.state.scrub(max(0.0, self.cursor.value()))  # drawn; the robot takes it at the release

    def _on_cursor_released(self) -> None:
        self.state.set_cursor(self.snap(self.cursor.value()))

    def _on_grip_released(self, line: pg.InfiniteLine) -> None:
        if self.grip_index is not None:
            self.editor.move_keyframe(self.grip_index, max(0.0, round(line.value(), 3)))

    def _on_grip_clicked(self, line, event) -> None:
        if self.grip_index is not None:
            self.state.set_cursor(float(self._times[self.grip_index]))

    def time_to_x(self, t: float) -> float:
        """Widget x (pixels) of time ``t``: for tests that drag things."""
        view = self.plot.getViewBox()
        scene_point = view.mapViewToScene(pg.Point(t, 0))
        return self.plot.mapFromScene(scene_point).x()
