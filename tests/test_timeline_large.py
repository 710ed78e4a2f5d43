"""The timeline draws what its pixels can show: a motion of 20,000 keyframes draws at most one
keyframe line per pixel column and joint curves downsampled to the view's width, while hovering,
dragging and clicking keyframes works as it does on a short motion (pytest-qt, offscreen)."""

import numpy as np
import pytest
from PySide6.QtCore import QEvent, QPoint, QPointF, Qt
from PySide6.QtGui import QMouseEvent
from PySide6.QtTest import QTest
from PySide6.QtWidgets import QApplication

from gui_helpers import FakeClock, make_window
from robot.motion import Keyframe, KeyframeMotion
from widgets.timeline import SNAP_PX
from widgets.timeline_times import CURVE_VIEW_SAMPLES_PER_PX

KEYFRAMES = 20_000


@pytest.fixture
def window(qtbot, vision4g, isolated_paths):
    return make_window(qtbot, vision4g, FakeClock(), isolated_paths)


def long_motion(robot, count=KEYFRAMES, step_s=0.01) -> KeyframeMotion:
    rng = np.random.default_rng(0)
    keys = [Keyframe(step_s * k, rng.uniform(-0.3, 0.3, robot.n_joints)) for k in range(count)]
    return KeyframeMotion(robot.joint_names, keys, np.zeros(robot.n_joints), robot=robot.name, name="long")


def open_long(window, qtbot):
    window.editor.restore_document(long_motion(window.state.robot))
    timeline = window.timeline
    timeline.show_curves([0, 1, 2])
    qtbot.waitUntil(lambda: len(timeline.curves) == 3  # the long motion's curves, not the last one's
                    and all(c.getOriginalDataset()[0][-1] > 0.9 * KEYFRAMES * 0.01 for c in timeline.curves))
    return timeline


def view_width_px(timeline) -> float:
    return timeline.plot.getViewBox().width()


def hover(timeline, t):
    """Move the mouse over the plot at time ``t`` (mid-height), as a user does."""
    point = QPointF(timeline.time_to_x(t), timeline.plot.height() / 2)
    viewport = timeline.plot.viewport()
    move = QMouseEvent(QEvent.Type.MouseMove, point, viewport.mapToGlobal(point), Qt.MouseButton.NoButton,
                       Qt.MouseButton.NoButton, Qt.KeyboardModifier.NoModifier)
    QApplication.sendEvent(viewport, move)  # QTest.mouseMove moves no mouse on the offscreen platform


def test_a_long_motion_draws_at_most_one_keyframe_line_per_pixel_column(window, qtbot):
    timeline = open_long(window, qtbot)
    width = view_width_px(timeline)
    assert width > 100
    assert 0 < timeline.drawn_line_count() <= width + 1
    assert all(0 < points <= 8 * width for points in timeline.drawn_curve_points())
    # sampled by the pixel, not by the keyframe
    assert all(len(c.getOriginalDataset()[0]) <= CURVE_VIEW_SAMPLES_PER_PX * width + 2 for c in timeline.curves)


def test_zoomed_in_a_long_motion_draws_the_lines_in_view_each_at_its_keyframe(window, qtbot):
    timeline = open_long(window, qtbot)
    times = window.state.motion.times
    timeline.plot.setXRange(times[1000], times[1030], padding=0)
    shown = times[1000:1031]
    assert timeline.drawn_line_count() == len(shown)
    assert timeline.line_times() == pytest.approx(shown)
    # the curves are sampled again across the view, through each keyframe in it
    qtbot.waitUntil(lambda: timeline.curves[0].getOriginalDataset()[0][-1] <= times[1030] + 1e-9)
    for curve in timeline.curves:
        x, _ = curve.getOriginalDataset()
        assert x[0] >= times[1000] - 1e-9 and np.isin(shown, x).all()
        assert len(x) <= CURVE_VIEW_SAMPLES_PER_PX * view_width_px(timeline) + len(shown) + 2
    assert all(0 < points <= 8 * view_width_px(timeline) for points in timeline.drawn_curve_points())


def test_a_short_motion_draws_every_keyframe_line_and_its_curves_undownsampled(window, qtbot):
    timeline = window.timeline
    timeline.show_curves([0, 1])
    qtbot.waitUntil(lambda: len(timeline.curves) == 2)
    assert timeline.line_times() == pytest.approx(window.state.motion.times)
    for curve in timeline.curves:
        drawn_x, drawn_y = curve.getData()
        x, y = curve.getOriginalDataset()
        assert np.array_equal(drawn_x, x) and np.array_equal(drawn_y, y)


@pytest.mark.parametrize("long", [False, True])
def test_hovering_near_a_keyframe_grips_it_and_dragging_the_grip_retimes_it(window, qtbot, long):
    timeline = open_long(window, qtbot) if long else window.timeline
    state = window.state
    index = 5 if not long else 12_345
    if long:
        timeline.plot.setXRange(state.motion.times[index - 20], state.motion.times[index + 20], padding=0)
    original = float(state.motion.times[index])
    hover(timeline, original + 0.5 * SNAP_PX * timeline._pixel_s())  # near its line, not on it
    qtbot.waitUntil(lambda: timeline.grip_index == index)
    grip = timeline.grip
    target = round((state.motion.times[index - 1] + original) / 2, 3)
    grip.setValue(target)
    grip.sigPositionChangeFinished.emit(grip)
    assert state.motion.times[index] == pytest.approx(target)
    assert window.editor.history.steps[-1].label == "Retime keyframe"


@pytest.mark.parametrize("long", [False, True])
def test_clicking_the_gripped_keyframe_line_puts_the_cursor_on_it(window, qtbot, long):
    timeline = open_long(window, qtbot) if long else window.timeline
    state = window.state
    index = 3 if not long else 7_000
    if long:
        timeline.plot.setXRange(state.motion.times[index - 10], state.motion.times[index + 10], padding=0)
    at = float(state.motion.times[index])
    hover(timeline, at)
    qtbot.waitUntil(lambda: timeline.grip_index == index)
    point = QPoint(round(timeline.time_to_x(at)), round(timeline.plot.height() / 2))
    QTest.mouseClick(timeline.plot.viewport(), Qt.MouseButton.LeftButton, Qt.KeyboardModifier.NoModifier, point)
    qtbot.waitUntil(lambda: state.cursor_s == pytest.approx(at))
