"""The window's emergency stop while it draws and opens: the 3D view's frames are drawn on a
thread of the view's own, so an Esc pressed while a frame is drawn reaches the robot before the
frame is done; an opened motion comes with its sampling table built on the file worker; a long
motion's curves are made in steps, the joints to show picked in steps too.  A plain tier on the
steps (widgets/timeline_times.py), a pytest-qt tier on the window (offscreen)."""

import threading

import numpy as np
import pytest
from PySide6.QtCore import Qt
from PySide6.QtTest import QTest

import robot.motion as motion_module
import widgets.robot_view as robot_view_module
from gui_helpers import FakeClock, make_window
from robot.backend import ModelOnlyBackend
from robot.formats.motion_io import save_motion
from robot.motion import Keyframe, KeyframeMotion
from widgets.timeline_times import joint_spread, run, sampled

KEYFRAMES = 20_000


def long_motion(robot, count=KEYFRAMES) -> KeyframeMotion:
    rng = np.random.default_rng(0)
    keys = [Keyframe(0.01 * k, rng.uniform(-0.3, 0.3, robot.n_joints)) for k in range(count)]
    return KeyframeMotion(robot.joint_names, keys, np.zeros(robot.n_joints), robot=robot.name, name="long")


class HoldNotingBackend(ModelOnlyBackend):
    """No robot; notes each hold (a duration-0 command: the emergency stop) it is told."""

    def __init__(self, robot):
        super().__init__(robot)
        self.holds = 0

    def command(self, posture, duration_s):
        if duration_s == 0.0:
            self.holds += 1
        super().command(posture, duration_s)


class HeldRenderer(robot_view_module.RobotRenderer):
    """A renderer whose frames wait for ``release`` while ``hold`` is set (a slow frame)."""

    hold = threading.Event()
    drawing = threading.Event()
    release = threading.Event()
    held_done = threading.Event()  # a held frame was let go

    def render(self, *args, **kwargs):
        if self.hold.is_set():
            self.drawing.set()
            self.release.wait(10)
            self.held_done.set()
        return super().render(*args, **kwargs)


# -- plain: the steps -------------------------------------------------------------------------


def test_sampling_in_steps_gives_what_one_call_gives(vision4g):
    motion = long_motion(vision4g, 3000)
    times = np.linspace(0.0, motion.duration_s, 1001)
    steps = sampled(motion, times, per_step=100)
    taken = 0
    while True:
        try:
            next(steps)
            taken += 1
        except StopIteration as done:
            postures = done.value
            break
    assert taken == 10  # 11 pieces of at most 100 times, a step between each two
    assert np.array_equal(postures, motion.sample_many(times))


def test_joint_spread_in_steps_is_each_joints_range(vision4g):
    motion = long_motion(vision4g, 4500)
    postures = np.array([key.posture for key in motion.keyframes])
    spread = run(joint_spread(motion.keyframes, per_step=1000))
    assert np.array_equal(spread, postures.max(axis=0) - postures.min(axis=0))


# -- the window --------------------------------------------------------------------------------


@pytest.fixture
def held_window(qtbot, vision4g, isolated_paths, monkeypatch):
    monkeypatch.setattr(robot_view_module, "RobotRenderer", HeldRenderer)
    HeldRenderer.hold.clear()
    HeldRenderer.drawing.clear()
    HeldRenderer.release.clear()
    HeldRenderer.held_done.clear()
    window = make_window(qtbot, vision4g, FakeClock(), isolated_paths)
    yield window
    HeldRenderer.release.set()


def test_esc_pressed_while_a_frame_is_drawn_stops_the_robot_before_the_frame_is_done(held_window, qtbot):
    window = held_window
    backend = HoldNotingBackend(window.state.robot)
    window.editor.robot_session.connect_backend(backend)
    window.view.render_frame()  # the view has a frame: later ones are drawn on its thread
    HeldRenderer.hold.set()
    window.view.schedule_redraw()
    window.view.repaint()
    assert HeldRenderer.drawing.wait(10)  # a frame is being drawn, and held there
    QTest.keyClick(window.view, Qt.Key.Key_Escape)
    assert backend.holds == 1
    assert not HeldRenderer.held_done.is_set()  # told while the frame is still being drawn
    HeldRenderer.hold.clear()
    HeldRenderer.release.set()
    qtbot.waitUntil(lambda: window.view._drawing is None)


def test_the_frame_drawn_last_is_the_one_on_show(held_window, qtbot):
    window = held_window
    view = window.view
    first = view.render_frame().copy()
    HeldRenderer.hold.set()
    view.set_preset("top")  # another picture, drawn on the view's thread
    view.repaint()
    assert HeldRenderer.drawing.wait(10)
    HeldRenderer.hold.clear()
    HeldRenderer.release.set()
    qtbot.waitUntil(lambda: view._drawing is None and not view._dirty)
    top = view.render_frame()
    assert not np.array_equal(first, top)
    qtbot.waitUntil(lambda: view._fine, timeout=5000)
    image = view._image.convertToFormat(view._image.Format.Format_RGB888)
    shown = np.frombuffer(image.constBits(), np.uint8).reshape(image.height(), image.bytesPerLine())
    assert np.array_equal(shown[:, :3 * image.width()].reshape(top.shape), top)


def test_an_opened_motion_has_its_sampling_table_built_off_the_gui_thread(qtbot, vision4g, isolated_paths,
                                                                          monkeypatch, tmp_path):
    window = make_window(qtbot, vision4g, FakeClock(), isolated_paths)
    path = tmp_path / "long.json"
    save_motion(long_motion(vision4g, 3000), path)
    built_on: list[threading.Thread] = []
    table = motion_module.TrackTable

    class NotedTable(table):
        def __init__(self, *args, **kwargs):
            built_on.append(threading.current_thread())
            super().__init__(*args, **kwargs)

    monkeypatch.setattr(motion_module, "TrackTable", NotedTable)
    assert window.files.open_path(path).wait()
    window.view.render_frame()
    qtbot.waitUntil(lambda: len(window.timeline.curves) > 0)
    assert len(window.state.motion.keyframes) == 3000
    assert built_on and threading.main_thread() not in built_on


def test_a_long_motions_curves_are_made_in_steps_and_a_joint_chosen_meanwhile_stays(qtbot, vision4g,
                                                                                   isolated_paths):
    window = make_window(qtbot, vision4g, FakeClock(), isolated_paths)
    timeline = window.timeline
    window.editor.restore_document(long_motion(vision4g))
    timeline._refresh()  # the curves due: their first step only
    assert timeline._steps is not None
    timeline.show_curves([4])  # the user picks a joint while the motion's own are still being picked
    qtbot.waitUntil(lambda: timeline._steps is None and len(timeline.curves) == 1)
    assert timeline.curve_joints == [4]
    assert "━" in timeline.legend.text() and vision4g.joint_names[4] in timeline.legend.text()
    window.editor.restore_document(long_motion(vision4g, 5000))
    qtbot.waitUntil(lambda: timeline._steps is None and len(timeline.curves) == 3)
    assert timeline.curve_joints == timeline.most_moving_joints()
