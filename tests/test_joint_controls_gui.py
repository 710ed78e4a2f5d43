"""Fine joint control: Return in an angle box applies it, T still teaches there, Shift-drag is finer."""

import math

import numpy as np
import pytest
from PySide6.QtCore import Qt
from PySide6.QtTest import QTest

from gui_helpers import FakeClock, make_window


@pytest.fixture
def window(qtbot, vision4g, isolated_paths):
    return make_window(qtbot, vision4g, FakeClock(), isolated_paths)


def test_return_in_an_angle_box_applies_the_typed_value(window, qtbot):
    joint = window.state.robot.joint_index["neck"]
    spin = window.joint_panel.spins[joint]
    window.editor.cursor_s = window.editor.motion.keyframes[1].time_s
    spin.setFocus()
    qtbot.waitUntil(spin.hasFocus)
    spin.lineEdit().selectAll()
    QTest.keyClicks(spin, "12.3")
    QTest.keyClick(spin, Qt.Key.Key_Return)
    assert math.degrees(window.editor.posture()[joint]) == pytest.approx(12.3, abs=0.05)
    assert window.editor.history.labels()[-1] == "Set neck"


def test_t_in_an_angle_box_still_leaves_teach_mode(window, qtbot):
    editor = window.editor
    editor.touch({"bodyFront": 0.5})
    window.actions["teach"].trigger()
    assert editor.teaching.active
    spin = window.joint_panel.spins[editor.robot.joint_index["neck"]]
    spin.setFocus()
    qtbot.waitUntil(spin.hasFocus)
    QTest.keyClick(spin, Qt.Key.Key_T)
    assert not editor.teaching.active


def test_shift_drag_moves_a_slider_ten_times_finer(window, qtbot):
    from PySide6.QtCore import QPointF
    from PySide6.QtGui import QMouseEvent

    joint = window.state.robot.joint_index["RshoulderPitch"]
    slider = window.joint_panel.sliders[joint]
    window.joint_panel.ensureWidgetVisible(slider)
    qtbot.waitUntil(slider.isVisible)

    def move(x, modifiers):
        point = QPointF(x, slider.height() / 2)
        slider.mouseMoveEvent(QMouseEvent(QMouseEvent.Type.MouseMove, point, slider.mapToGlobal(point),
                                          Qt.MouseButton.NoButton, Qt.MouseButton.LeftButton, modifiers))

    slider.setSliderDown(True)
    start = slider.sliderPosition()
    move(20, Qt.KeyboardModifier.ShiftModifier)  # Shift down: fine from here
    move(120, Qt.KeyboardModifier.ShiftModifier)  # 100 px to the right
    fine = slider.sliderPosition() - start
    slider.setSliderDown(False)
    coarse = 100 * slider._value_per_pixel()  # what 100 px move without Shift
    assert fine > 0
    assert fine == pytest.approx(coarse / 10, abs=1.0)
    assert np.isfinite(window.editor.posture()).all()


def test_return_in_the_speed_box_applies_it_as_one_undo_step(window, qtbot):
    speed = window.transport.speed
    speed.setFocus()
    qtbot.waitUntil(speed.hasFocus)
    speed.lineEdit().selectAll()
    QTest.keyClicks(speed, "0.5")
    QTest.keyClick(speed, Qt.Key.Key_Return)
    assert window.editor.motion.speed == pytest.approx(0.5)
    assert window.editor.history.labels()[-1] == "Speed 0.50×"
    window.editor.undo()
    assert window.editor.motion.speed == pytest.approx(1.0)


def test_the_history_list_follows_edits_undo_and_a_click(window):
    view, editor = window.history_view, window.editor
    editor.cursor_s = editor.motion.keyframes[1].time_s
    editor.set_joint("neck", 0.2)
    editor.set_joint("neck", 0.3)
    assert [view.item(k).text() for k in range(view.count())] == ["<opened>", "Set neck", "Set neck"]
    editor.undo()
    assert view.count() == 3 and view.currentRow() == 1
    view.setCurrentRow(0)  # a click on the first row undoes everything
    assert editor.history.index == 0 and not editor.dirty
    editor.set_joint("neck", 0.1)  # a new step drops the undone ones
    assert [view.item(k).text() for k in range(view.count())] == ["<opened>", "Set neck"]
