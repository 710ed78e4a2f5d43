"""Helpers shared by the GUI tests: a controlled clock and screen points of faces."""

from PySide6.QtCore import QPoint, Qt
from PySide6.QtTest import QTest
from PySide6.QtWidgets import QMessageBox

from app.gui.main_window import MainWindow, make_editor
from conftest import MOTIONS


class FakeClock:
    def __init__(self):
        self.now = 100.0

    def __call__(self):
        return self.now


def face_point(win, name):
    """Widget point of the centre of face sensor ``name`` in the robot view."""
    view = win.view
    view.render_frame()
    robot = win.state.robot
    centres, _ = robot.sensor_frames(win.state.displayed_posture(), grounded=True)
    x, y = view.renderer.project(centres[robot.sensor_index[name]])
    ratio = view.devicePixelRatioF()
    return QPoint(round(x / ratio), round(y / ratio))


def pixel(win, point):
    frame = win.view.render_frame()
    ratio = win.view.devicePixelRatioF()
    return frame[round(point.y() * ratio), round(point.x() * ratio)].astype(int)


def make_window(qtbot, robot, clock, isolated_paths, motion="kick.json"):
    """The editor window on ``motion`` with isolated settings and data, shown and exposed."""
    settings, data_dir = isolated_paths
    editor = make_editor(robot, settings, data_dir, clock)
    editor.open(MOTIONS / motion)
    editor.state.path = None  # a copy to edit: saving asks for a file
    win = MainWindow(editor, settings=settings, data_dir=data_dir, clock=clock)
    win.files.ask = lambda title, text: QMessageBox.StandardButton.Discard
    qtbot.addWidget(win)
    win.resize(1280, 800)
    win.show()
    qtbot.waitExposed(win)
    qtbot.waitUntil(lambda: not win.editor.teaching.loading, timeout=10000)  # the user's meanings are in
    return win


def key_time(window, name):
    """Time of the keyframe called ``name`` in the window's motion (tests stay independent of the
    sample motion's timing)."""
    return next(k.time_s for k in window.state.motion.keyframes if k.name == name)


def press_face(window, clock, name, hold_s=0.75):
    """Press face sensor ``name`` in the robot view for ``hold_s`` (controlled clock) and release."""
    point = face_point(window, name)
    QTest.mousePress(window.view, Qt.MouseButton.LeftButton, Qt.KeyboardModifier.NoModifier, point)
    clock.now += hold_s
    QTest.mouseRelease(window.view, Qt.MouseButton.LeftButton, Qt.KeyboardModifier.NoModifier, point)
