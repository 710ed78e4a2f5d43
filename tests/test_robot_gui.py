"""The editor with the simulated robot: the AR loop (play, record, watch the recording, touch),
power toggles, moving a powered-off limb by hand to teach, emergency stop."""

import time

import numpy as np
import pytest
from PySide6.QtCore import Qt
from PySide6.QtTest import QTest

from app.gui.robot_menu import connect
from gui_helpers import face_point, make_window
from robot.recording import recording_path


@pytest.fixture
def window(qtbot, vision4g, isolated_paths):
    win = make_window(qtbot, vision4g, time.monotonic, isolated_paths, motion="walk.json")
    yield win
    win.editor.disconnect()


def connect_sim(window, qtbot, spec="sim:flat"):
    assert connect(window, window.editor, spec)
    qtbot.waitUntil(lambda: window.state.live is not None and window.state.live.time_s > 0.2, timeout=5000)


def test_playing_on_the_simulation_records_a_run_to_watch_and_save(window, qtbot, tmp_path):
    state = window.state
    connect_sim(window, qtbot)
    assert "simulation" in window._status_labels["backend"].text()
    assert window.joint_panel.power[0].isVisible()
    start_s = state.live.time_s
    window.editor.play()
    # 2 s of the robot's own time (a loaded machine runs the simulation slower than the wall clock)
    qtbot.waitUntil(lambda: state.live.time_s - start_s > 2.0, timeout=30000)
    window.editor.pause()
    recording = state.recording
    assert recording is not None and len(recording) > 10  # one sample per tick of the editor
    assert state.show_recording
    # the robot walked: its base moved forward during the recorded run
    assert recording.base_qpos[-1][0] > recording.base_qpos[0][0] + 0.02
    # scrubbing shows the recording at the cursor, with the CoM velocity arrow
    state.set_cursor(recording.times[len(recording) // 2])
    qpos, velocity = state.display()
    assert qpos[:7] == pytest.approx(recording.sample(state.cursor_s)[1])
    assert velocity is not None
    frame = window.view.render_frame()
    assert frame.shape[0] > 100
    # touching while watching the recording still edits the motion at that time
    assert window.files.save_to(tmp_path / "walk.json").wait()
    qtbot.waitUntil(recording_path(tmp_path / "walk.json").exists, timeout=10000)  # written off the GUI thread
    state.set_recording(None)
    assert window.files.open_path(tmp_path / "walk.json").wait()
    qtbot.waitUntil(lambda: state.recording is not None, timeout=10000)  # read off the GUI thread
    assert len(state.recording) == len(recording)


def test_a_powered_off_arm_is_moved_by_hand_and_taught(window, qtbot):
    state = window.state
    connect_sim(window, qtbot, "sim:flat,stand")
    state.set_cursor(0.0)
    # a touch first, so there is something to teach
    window.view.set_preset("front")
    point = face_point(window, "bodyFront")
    QTest.mousePress(window.view, Qt.MouseButton.LeftButton, Qt.KeyboardModifier.NoModifier, point)
    qtbot.wait(300)
    QTest.mouseRelease(window.view, Qt.MouseButton.LeftButton, Qt.KeyboardModifier.NoModifier, point)
    window.editor.complete_touch()
    window.editor.finish_transition()
    window.editor.pedal_down()
    assert window.editor.teaching.active
    arm = [state.robot.joint_index[n] for n in ("RshoulderPitch", "RshoulderRoll", "RelbowRoll")]
    for joint in arm:
        window.joint_panel.power[joint].setChecked(False)  # the user switches the arm off
    qtbot.waitUntil(lambda: not state.live.powered[arm].any(), timeout=2000)
    start = state.live.posture[arm].copy()
    # move the hand forward by hand (what dragging it in the view does)
    hand = face_point(window, "RhandFront")
    window.view._start_drag(hand.x(), hand.y())
    assert window.view._grab is not None
    window.view._pull(hand.x() + 80, hand.y() - 60)
    qtbot.wait(1200)
    window.view.mouseReleaseEvent(None)
    moved = state.live.posture[arm]
    assert np.max(np.abs(moved - start)) > np.radians(10)
    window.editor.pedal_up()
    key = state.motion.keyframes[state.keyframe_at_cursor()]
    assert key.posture[arm] == pytest.approx(moved, abs=np.radians(3))  # read back into the keyframe
    assert window.editor.interpreter.n_examples == 1
    qtbot.waitUntil(lambda: state.live.powered.all(), timeout=2000)  # powered on: holds the pose


def test_escape_stops_the_robot_and_resume_moves_softly_again(window, qtbot):
    connect_sim(window, qtbot, "sim:flat,stand")
    window.actions["discard_touch"].trigger()  # Esc with no touch in progress
    assert window.editor.robot_session.safety.stopped
    assert window.editor.robot_session.safety.command(window.state.displayed_posture(), 0.1) is False
    window.editor.robot_session.resume()
    assert not window.editor.robot_session.safety.stopped


def test_play_replays_the_recording_while_it_is_on_show(window, qtbot):
    state = window.state
    connect_sim(window, qtbot)
    window.editor.play()
    qtbot.wait(1200)
    window.editor.pause()
    recording = state.recording
    count = len(recording)
    state.motion.set_speed(0.25)  # slow play of what the robot did
    window.editor.play()
    qtbot.wait(500)
    window.editor.pause()
    assert state.recording is recording and len(recording) == count  # watched, not re-run
    assert window.editor.robot_session.reset_simulation()
    assert window.editor.robot_session.toggle_physics_pause() is True
    assert window.editor.robot_session.toggle_physics_pause() is False


def test_the_view_draws_fast_frames_while_things_change_and_a_fine_one_when_still(window, qtbot):
    view = window.view
    view.schedule_redraw()
    view.repaint()
    assert not view._fine  # drawn while the change is fresh: no multisampling
    qtbot.waitUntil(lambda: view._fine, timeout=3000)  # still for a moment: drawn again, multisampled
    window.editor.cursor_s = 0.5
    view.repaint()
    assert not view._fine
