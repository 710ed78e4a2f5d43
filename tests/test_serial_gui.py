"""The editor on a serial robot (the emulator over a pty, neony's skin): touch the real skin to
edit, teach with the pedal key, hold both sides of a hand to move the arm, stop safely."""

import time

import pytest
from PySide6.QtCore import Qt
from PySide6.QtTest import QTest

from app.gui.robot_menu import connect
from gui_helpers import make_window
from robot.emulators.pty_robot import EmulatedRobot, PtyEmulator
from robot.skin import Calibration


@pytest.fixture
def emulator(neony):
    with PtyEmulator(EmulatedRobot(neony, scan_s=0.005)) as server:
        yield server


@pytest.fixture
def window(qtbot, neony, isolated_paths, emulator):
    win = make_window(qtbot, neony, time.monotonic, isolated_paths, motion="kick.json")
    robot = emulator.robot
    Calibration(robot.touch_offset.copy(), robot.touch_range.copy()).save(win.editor.robot_session.calibration_path)
    assert connect(win, win.editor, f"serial:{emulator.device}")
    qtbot.waitUntil(lambda: win.state.live is not None and win.editor.robot_session.backend.cycles > 3, timeout=5000)
    yield win
    win.editor.disconnect()


def tap(emulator, qtbot, *names, level=0.7, hold_ms=150):
    robot = emulator.robot
    for name in names:
        robot.press(robot.robot.sensor_index[name], level)
    qtbot.wait(hold_ms)
    for name in names:
        robot.press(robot.robot.sensor_index[name], 0.0)
    qtbot.wait(150)


def test_teaching_on_the_real_skin(window, emulator, qtbot, isolated_paths):
    state, neony = window.state, window.state.robot
    assert "serial" in window._status_labels["backend"].text()
    state.set_cursor(0.0)
    tap(emulator, qtbot, "ChinL")  # untaught: no change, but it counts as the touch to teach
    qtbot.waitUntil(lambda: state.last_touch is not None, timeout=3000)
    assert state.last_touch.intensities[neony.sensor_index["ChinL"]] == pytest.approx(0.7, abs=0.02)

    QTest.keyPress(window.joint_panel, Qt.Key.Key_F9)  # pedal down
    assert window.editor.teaching.active
    arm = [neony.joint_index[n] for n in ("RshoulderPitch", "RshoulderRoll", "RelbowRoll")]
    robot = emulator.robot
    for name in ("rHandpalmT", "rHandtopB"):  # hold the hand on both sides: the arm goes limp
        robot.press(neony.sensor_index[name], 0.8)
    qtbot.waitUntil(lambda: not robot.powered[arm].any(), timeout=3000)
    robot.by_hand(arm[0], -1.2)  # lift the arm forward by hand
    qtbot.waitUntil(lambda: abs(state.live.posture[arm[0]] + 1.2) < 1e-3, timeout=3000)
    for name in ("rHandpalmT", "rHandtopB"):
        robot.press(neony.sensor_index[name], 0.0)
    qtbot.waitUntil(lambda: robot.powered.all(), timeout=3000)  # let go: powered on, holding
    QTest.keyRelease(window.joint_panel, Qt.Key.Key_F9)  # pedal up: stored, posture kept
    qtbot.waitUntil(lambda: not window.editor.teaching.active, timeout=3000)
    key = state.motion.keyframes[state.keyframe_at_cursor()]
    assert key.posture[arm[0]] == pytest.approx(-1.2, abs=1e-3)
    assert window.editor.interpreter.n_examples == 1

    # the same touch at another keyframe now lifts the arm, and the robot moves there
    state.set_cursor(state.motion.keyframes[-1].time_s)
    before = state.displayed_posture()[arm[0]]
    tap(emulator, qtbot, "ChinL")
    qtbot.waitUntil(lambda: state.last_touch is not None and state.preview is None
                    and state.displayed_posture()[arm[0]] < before - 0.3, timeout=3000)
    target = state.displayed_posture()[arm[0]]
    qtbot.waitUntil(lambda: abs(robot.position[arm[0]] - target) < 0.02, timeout=5000)


def test_escape_stops_the_serial_robot(window, emulator, qtbot):
    window.actions["discard_touch"].trigger()
    assert window.editor.robot_session.safety.stopped
    held = emulator.robot.position.copy()
    window.state.set_cursor(1.0)  # the editor moves on, the stopped robot does not
    qtbot.wait(300)
    assert emulator.robot.position == pytest.approx(held, abs=1e-3)
    window.editor.robot_session.resume()
    assert not window.editor.robot_session.safety.stopped


def test_guided_skin_calibration(window, emulator, qtbot):
    from app.gui.calibration_dialog import REST_SAMPLES, CalibrationDialog

    robot, neony = emulator.robot, window.state.robot
    dialog = CalibrationDialog(window.editor.robot_session, window)
    qtbot.addWidget(dialog)
    dialog.start_rest()
    qtbot.waitUntil(lambda: dialog.step == "press", timeout=5000)
    assert len(dialog.rest) == REST_SAMPLES
    pressed = [neony.sensor_index[n] for n in ("ChinL", "HeadtopC", "rHandpalmT")]
    for sensor in pressed:
        robot.press(sensor, 1.0)
        qtbot.wait(120)
        robot.press(sensor, 0.0)
    dialog.finish()
    saved = Calibration.load(window.editor.robot_session.calibration_path, neony.n_sensors)
    assert saved.offset == pytest.approx(robot.touch_offset, abs=1)
    assert saved.range[pressed] == pytest.approx(robot.touch_range[pressed], abs=2)
    assert window.editor.robot_session.backend.calibration is not None
