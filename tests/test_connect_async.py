"""Connecting a robot never holds up the emergency stop: the backend is opened off the GUI thread
while the robot connected meanwhile stays stoppable; Esc during a connect stops that robot and
cancels the new one (closed, never used).  A plain tier on the robot session, a pytest-qt tier on
the window (offscreen, with backends whose connect blocks on an Event)."""

import threading
import time

import numpy as np
import pytest
from PySide6.QtCore import Qt
from PySide6.QtTest import QTest

import app.core.robot_session as robot_session_module
from app.core.robot_session import RobotSession
from app.core.state import EditorState
from app.gui.robot_menu import connect
from gui_helpers import make_window
from robot.backend import ModelOnlyBackend
from robot.motion import Keyframe, KeyframeMotion


class StopNotingBackend(ModelOnlyBackend):
    """No robot; notes each hold it is told (a duration-0 command: the emergency stop), and whether
    ``busy`` (another backend's connect) was still under way then."""

    def __init__(self, robot, name="old robot", busy: threading.Event | None = None, device=""):
        super().__init__(robot)
        self.name = name
        self.device = device
        self.busy = busy or threading.Event()
        self.stops: list[bool] = []  # per hold: was the other connect still blocked
        self.closed = False

    def command(self, posture, duration_s):
        if duration_s == 0.0:
            self.stops.append(self.busy.is_set())
        super().command(posture, duration_s)

    def close(self):
        self.closed = True
        super().close()


class BlockingBackend(StopNotingBackend):
    """A backend whose ``connect`` blocks until ``release`` is set (a port or a model being opened)."""

    def __init__(self, robot, release: threading.Event):
        super().__init__(robot, name="new robot")
        self.release = release
        self.in_connect = threading.Event()

    def connect(self):
        self.in_connect.set()
        self.release.wait(10)
        self.in_connect.clear()
        super().connect()


def one_keyframe_state(robot) -> EditorState:
    motion = KeyframeMotion(robot.joint_names, [Keyframe(0.0, robot.default_posture.copy())],
                            np.zeros(robot.n_joints), robot=robot.name)
    return EditorState(robot, motion)


# -- the robot session, without Qt ------------------------------------------------------------

def test_a_connect_under_way_leaves_the_old_robot_connected_and_is_swapped_in_when_open(vision4g):
    session = RobotSession(one_keyframe_state(vision4g))
    old = StopNotingBackend(vision4g)
    session.connect_backend(old)
    new = StopNotingBackend(vision4g, "new robot")
    connecting = session.begin_connect("model", lambda: new)
    assert session.backend is old and not new.connected
    safety = connecting.open()
    assert session.backend is old and new.connected
    retired = session.finish_connect(connecting, safety)
    assert session.backend is new and session.connecting is None
    assert retired.backend is old and not old.closed  # the caller closes it, off the GUI thread


def test_an_emergency_stop_during_a_connect_stops_the_old_robot_and_cancels_the_new(vision4g):
    session = RobotSession(one_keyframe_state(vision4g))
    messages = []
    session.message.connect(messages.append)
    old = StopNotingBackend(vision4g)
    session.connect_backend(old)
    new = StopNotingBackend(vision4g, "new robot")
    connecting = session.begin_connect("model", lambda: new)
    assert session.emergency_stop("emergency stop (Esc)")
    assert len(old.stops) == 1 and session.safety.stopped
    assert connecting.cancelled.is_set() and "cancelled" in messages[-1]
    assert connecting.open() is None and not new.connected  # never opened
    assert session.finish_connect(connecting, None) is None and session.backend is old


def test_a_connect_cancelled_while_its_backend_opens_closes_it_and_is_not_swapped_in(vision4g):
    session = RobotSession(one_keyframe_state(vision4g))
    old = StopNotingBackend(vision4g)
    session.connect_backend(old)
    new = StopNotingBackend(vision4g, "new robot")

    def make():
        session.disconnect()  # meanwhile (on the GUI thread)
        return new

    connecting = session.begin_connect("model", make)
    assert connecting.open() is None
    assert new.closed and old.closed and session.backend is None


class RefusingBackend(StopNotingBackend):
    """A backend that opens its port, then fails the handshake."""

    def connect(self):
        raise OSError("no answer from the robot")


def test_a_backend_whose_connect_fails_is_closed_again(vision4g):
    from robot.backend import BackendError

    session = RobotSession(one_keyframe_state(vision4g))
    refusing = RefusingBackend(vision4g, "refusing robot")
    connecting = session.begin_connect("model", lambda: refusing)
    with pytest.raises(BackendError, match="refusing robot: cannot connect"):
        connecting.open()
    assert refusing.closed
    with pytest.raises(BackendError, match="cannot connect"):
        session.connect_backend(RefusingBackend(vision4g))


def test_a_robot_on_the_port_a_connect_needs_is_disconnected_first_and_closed_before_the_open(vision4g):
    session = RobotSession(one_keyframe_state(vision4g))
    old = StopNotingBackend(vision4g, device="/dev/ttyUSB0")
    session.connect_backend(old)
    opened = []
    connecting = session.begin_connect("serial:/dev/ttyUSB0", lambda: opened.append(old.closed) or
                                       StopNotingBackend(vision4g, "new robot"))
    assert session.backend is None and not old.closed
    session.finish_connect(connecting, connecting.open())
    assert opened == [True] and session.backend.name == "new robot"


# -- the window ---------------------------------------------------------------------------

@pytest.fixture
def window(qtbot, vision4g, isolated_paths):
    win = make_window(qtbot, vision4g, time.monotonic, isolated_paths)
    yield win
    win.editor.disconnect()


@pytest.fixture
def blocked(window, vision4g, monkeypatch):
    """The window's robot is ``old``; any backend it opens is ``new``, whose connect blocks until
    ``release`` is set."""
    release = threading.Event()
    new = BlockingBackend(vision4g, release)
    old = StopNotingBackend(vision4g, busy=new.in_connect)
    window.editor.robot_session.connect_backend(old)
    monkeypatch.setattr(robot_session_module, "open_backend", lambda *args, **kwargs: new)
    yield old, new, release
    release.set()


def test_esc_during_a_connect_reaches_the_connected_robot_before_the_connect_is_released(window, qtbot, blocked):
    old, new, release = blocked
    job = connect(window, window.editor, "sim:flat")
    assert job is not None
    assert new.in_connect.wait(10)
    QTest.keyClick(window.view, Qt.Key.Key_Escape)
    assert old.stops == [True]  # held while the new backend's connect was still blocked
    assert not release.is_set() and window.editor.robot_session.backend is old
    release.set()
    qtbot.waitUntil(lambda: job.done, timeout=10000)
    assert not job.ok and "cancelled" in job.error
    qtbot.waitUntil(lambda: new.closed, timeout=10000)  # what the cancelled connect opened is closed
    assert window.editor.robot_session.backend is old and not old.closed


def test_a_connect_swaps_the_new_robot_in_once_open_and_closes_the_old(window, qtbot, blocked):
    old, new, release = blocked
    job = connect(window, window.editor, "sim:flat")
    assert new.in_connect.wait(10)
    window.editor.tick(time.monotonic())  # the old robot's watchdog and state go on meanwhile
    assert window.editor.robot_session.backend is old and window.state.live is not None
    release.set()
    assert job.wait(10)
    assert window.editor.robot_session.backend is new
    qtbot.waitUntil(lambda: old.closed, timeout=10000)
    assert "new robot" in window._status_labels["backend"].text()


def test_disconnect_during_a_connect_cancels_it(window, qtbot, blocked):
    old, new, release = blocked
    job = connect(window, window.editor, "sim:flat")
    assert new.in_connect.wait(10)
    window.robot_menu.connector.disconnect()
    assert window.editor.robot_session.backend is None
    release.set()
    qtbot.waitUntil(lambda: job.done and new.closed and old.closed, timeout=10000)
    assert not job.ok and window.editor.robot_session.backend is None
