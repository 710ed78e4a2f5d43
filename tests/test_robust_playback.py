"""Robust playback in the editor: the graph built from the motion's file and saved beside it, the
graph player ticked by the simulated robot on its physics thread or by the session from a
robot's readings, and in the window: Build motion graph on a worker thread with its progress,
and the status bar saying which player runs."""

from __future__ import annotations

import threading
import time

import numpy as np
import pytest

from app.core.editor import Editor
from app.core.robust_playback import RobustPlayback
from conftest import MOTIONS, CountingBackend
from robot.errors import InputError
from robot.motion_graph import graph_path
from robot.recording import Recording
from sim.backend import MujocoBackend


@pytest.fixture
def saved_walk(tmp_path, vision4g):
    editor = Editor(vision4g)
    editor.open(MOTIONS / "walk.json")
    editor.save(tmp_path / "walk.json")
    return editor


def test_the_graph_is_built_beside_the_motion_and_played_on_the_simulated_robot(saved_walk, vision4g):
    editor = saved_walk
    robust = RobustPlayback(editor.robot_session, vision4g, runs=2, run_s=0.5, workers=1)
    with pytest.raises(InputError, match=r"walk\.graph\.json: file: not found"):
        robust.start(editor.path, editor.motion)
    seen = []
    path, graph = robust.build(editor.path, progress=lambda done, total: seen.append((done, total)))
    assert path == graph_path(editor.path) and path.exists() and graph.runs == 2 and seen[-1] == (2, 2)
    backend = MujocoBackend(vision4g, realtime=False)
    editor.robot_session.connect_backend(backend)  # not started: run_for steps it here
    backend.close()
    text = robust.start(editor.path, editor.motion)
    assert robust.running and "robust" in text and "simulation" in text
    assert backend.reactive_policy.policy is robust.player  # under the safety layer's rules
    backend.run_for(0.3)
    assert robust.player.commands > 0  # ticked by the simulation from what it senses
    robust.stop()
    assert not robust.running and backend.reactive_policy is None and robust.status() == ""
    # a graph of another version of the motion is refused
    editor.set_loop(False)
    with pytest.raises(InputError, match="motion_sha256: built from another version of the motion"):
        robust.start(editor.path, editor.motion)
    editor.robot_session.disconnect()


def test_a_robot_without_physics_is_ticked_from_its_readings_until_a_stop(saved_walk, vision4g):
    editor = saved_walk
    robust = RobustPlayback(editor.robot_session, vision4g, runs=1, run_s=0.3, workers=1)
    robust.build(editor.path)
    backend = CountingBackend(vision4g)
    editor.robot_session.connect_backend(backend)
    robust.start(editor.path, editor.motion)
    backend.sent.clear()
    now = time.monotonic()
    for k in range(5):
        editor.robot_session.tick(now + 0.02 * k)
    assert len(backend.sent) == 5 and robust.player.commands > 0
    editor.robot_session.emergency_stop("test")
    assert not robust.running and editor.robot_session.reactive is None
    editor.robot_session.disconnect()


def test_build_runs_on_a_worker_and_the_status_bar_names_the_player(qtbot, vision4g, isolated_paths, tmp_path):
    from PySide6.QtGui import QAction
    from PySide6.QtWidgets import QPushButton

    from app.gui.robot_menu import connect
    from gui_helpers import make_window

    win = make_window(qtbot, vision4g, time.monotonic, isolated_paths, motion="walk.json")
    win.editor.save(tmp_path / "walk.json")
    robust = win.robust.robust
    robust.runs, robust.run_s, robust.workers = 2, 0.4, 1
    threads = []
    build = robust.build

    def spying(*args, **kwargs):
        threads.append(threading.current_thread())
        return build(*args, **kwargs)

    robust.build = spying
    assert win.robust.label.text() == "Player: keyframes"
    with qtbot.waitSignal(win.robust.built, timeout=30000) as built:
        win.findChild(QAction, "action_build_motion_graph").trigger()
        assert win.robust.dialog is not None and win.robust.dialog.isVisible()  # the GUI thread goes on
    assert built.args == [str(tmp_path / "walk.graph.json")]
    assert threads and threads[0] is not threading.main_thread()
    assert win.robust.dialog is None

    assert connect(win, win.editor, "sim:flat").wait()  # opened off the GUI thread
    win.findChild(QAction, "action_robust_playback").trigger()
    assert win.robust.label.text().startswith("Player: robust (motion graph")
    backend = win.editor.robot_session.backend
    qtbot.waitUntil(lambda: backend.reactive_policy is not None and backend.reactive_policy.commands > 2,
                    timeout=5000)
    win.findChild(QAction, "action_robust_playback").trigger()
    assert win.robust.label.text() == "Player: keyframes" and backend.reactive_policy is None
    # the view shows the robot the player drives, not a recorded run; Stop and Play end it
    recorded = Recording(list(vision4g.joint_names), times=[0.0], postures=[vision4g.default_posture])
    for stop in (win.transport.stop.click, win.editor.toggle_play):
        win.editor.state.set_recording(recorded, show=True)  # watching a recorded run
        win.findChild(QAction, "action_robust_playback").trigger()
        assert not win.editor.state.show_recording
        assert win.robust.label.text().startswith("Player: robust") and backend.reactive_policy is not None
        stop()
        assert win.robust.label.text() == "Player: keyframes" and backend.reactive_policy is None
        win.editor.pause()

    # a long build is cancelled from its dialog
    robust.runs = 200
    with qtbot.waitSignal(win.robust.built, timeout=30000) as built:
        assert win.robust.build_graph()
        win.robust.dialog.findChild(QPushButton).click()  # its Cancel button
    assert built.args == [""]
    win.editor.disconnect()


def test_build_asks_for_a_saved_motion_first(qtbot, vision4g, isolated_paths):
    from gui_helpers import make_window

    win = make_window(qtbot, vision4g, time.monotonic, isolated_paths, motion="walk.json")  # no file of its own
    messages = []
    win.editor.message.connect(messages.append)
    assert not win.robust.build_graph()
    assert "Save the motion first" in messages[-1]
    win.robust.toggle_robust()
    assert "save the motion and build its motion graph first" in messages[-1]


def test_a_reacting_player_the_simulation_ticks_keeps_the_safety_rules(vision4g):
    """Robust playback on the simulated robot runs on its physics thread, but each target still
    passes the safety layer: clamped to the limits, never faster than the speed limit (softly at
    first), stopped short of a self-collision, held after an emergency stop, refused when not finite."""
    from robot.backend import RobotState
    from robot.collision import SelfCollision
    from robot.errors import UnsafeCommand
    from robot.safety import SafetyLayer

    rest = vision4g.default_posture.copy()
    state = RobotState(0.0, rest.copy(), np.ones(vision4g.n_joints, bool), np.zeros(vision4g.n_sensors),
                       np.zeros(2))

    class Jumpy:
        joint_names = vision4g.joint_names
        start_posture = rest
        target = rest + 3.0  # far past every limit

        def reset(self):
            pass

        def act(self, t_s, state):
            return self.target

    class Backend:
        name = "test"

        def latest_state(self):
            return state

    safety = SafetyLayer(Backend(), vision4g, max_speed_rad_s=4.0, soft_start_s=2.0,
                         self_collision=SelfCollision(vision4g))
    policy = safety.guarded(Jumpy())
    previous, soft = rest.copy(), []
    for k in range(400):
        target = policy.act(0.01 * k, state)
        step = float(np.max(np.abs(target - previous)))
        assert step <= 4.0 * 0.01 + 1e-9  # the speed limit per tick
        assert np.all(target >= vision4g.lower_rad - 1e-9) and np.all(target <= vision4g.upper_rad + 1e-9)
        soft.append(step)
        previous = target
    assert soft[1] <= 0.011 < max(soft)  # about a quarter of the speed limit at first, then faster
    safety.stopped = True
    assert np.array_equal(policy.act(5.0, state), previous)  # held after a stop
    safety.stopped = False
    Jumpy.target = np.full(vision4g.n_joints, np.nan)
    with pytest.raises(UnsafeCommand):
        policy.act(5.01, state)
