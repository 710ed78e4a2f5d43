"""A CPG document in the editor window (pytest-qt, offscreen, controlled clock): the joint dock is
the slider view of its oscillators, the timeline shows one period with the phase cursor moving
while it runs, a press on a face of the running robot edits it, and colliding parts turn red."""

import math

import numpy as np
import pytest
from PySide6.QtCore import Qt
from PySide6.QtTest import QTest

from app.core.documents import new_cpg_motion
from gui_helpers import FakeClock, face_point, make_window
from robot.formats.motion_io import save_motion

TICK_S = 0.02


@pytest.fixture
def clock():
    return FakeClock()


@pytest.fixture
def window(qtbot, vision4g, clock, isolated_paths, tmp_path):
    win = make_window(qtbot, vision4g, clock, isolated_paths)
    win.set_ticking(False)  # the test tells the core the time
    path = tmp_path / "arms.cpg.json"
    arm = vision4g.joint_index["RshoulderPitch"]
    save_motion(new_cpg_motion(vision4g).with_oscillator(arm, amplitude=0.3), path)  # a swinging right arm
    assert win.files.open_path(path).wait()
    return win


def run_for(window, clock, seconds):
    for _ in range(round(seconds / TICK_S)):
        clock.now += TICK_S
        window.editor.tick(clock())


def test_the_joint_dock_shows_the_oscillators_and_each_typed_value_is_an_undo_step(window, qtbot):
    motion = window.state.motion
    assert window.joint_stack.currentWidget() is window.cpg_panel
    panel = window.cpg_panel
    arm = window.state.robot.joint_index["RshoulderPitch"]
    assert panel.boxes[(arm, "amplitude")].value() == pytest.approx(motion.oscillators[arm].amplitude)
    assert panel.boxes[(arm, "offset")].value() == pytest.approx(math.degrees(motion.oscillators[arm].offset), abs=0.05)
    assert panel.base_frequency.value() == pytest.approx(motion.base_frequency, abs=1e-3)
    assert not window.actions["add_keyframe"].isEnabled()  # no keyframes in a CPG

    box = panel.boxes[(arm, "multiple")]
    box.setFocus()
    box.selectAll()
    QTest.keyClicks(box, "3")
    QTest.keyClick(box, Qt.Key.Key_Return)
    assert window.state.motion.oscillators[arm].multiple == 3
    assert window.editor.history.labels() == ["Set RshoulderPitch multiple"]
    assert window.isWindowModified()
    window.editor.undo()
    assert box.value() == motion.oscillators[arm].multiple  # the box follows the document
    assert "CPG" in window.touch_strip.text()
    window.files.new()  # a keyframe document again: joint sliders, keyframe actions, its touch hint
    assert window.joint_stack.currentWidget() is window.joint_panel
    assert window.actions["add_keyframe"].isEnabled()
    assert "hold longer to press harder" in window.touch_strip.text()


def test_the_timeline_shows_one_period_and_the_phase_cursor_runs(window, clock):
    timeline, motion = window.timeline, window.state.motion
    arm = window.state.robot.joint_index["RshoulderPitch"]
    view = timeline.period_view
    assert len(view.curves) == motion.n_joints
    assert arm in view.swinging
    x, y = view.curves[arm].getData()
    assert x[0] == 0 and x[-1] == pytest.approx(motion.period_s)
    assert np.ptp(y) == pytest.approx(2 * math.degrees(motion.oscillators[arm].radius), rel=0.02)
    assert "RshoulderPitch" in timeline.legend.text()
    assert not timeline.lines.getData()[0].size  # no keyframe lines
    window.editor.play(clock())
    seen = set()
    for _ in range(10):
        run_for(window, clock, motion.period_s / 10)
        assert timeline.cursor.value() == pytest.approx(window.editor.cursor_s)
        seen.add(round(timeline.cursor.value() / motion.period_s * 10) % 10)
    assert len(seen) >= 8  # the cursor went round the whole period
    assert "phase" in window.transport.readout.text()


def test_a_medium_press_on_the_running_arm_changes_its_amplitude(window, clock, qtbot):
    window.view.set_preset("front")
    editor = window.editor
    editor.play(clock())
    run_for(window, clock, 0.5)
    point = face_point(window, "RarmFront")
    QTest.mousePress(window.view, Qt.MouseButton.LeftButton, Qt.KeyboardModifier.NoModifier, point)
    run_for(window, clock, 0.25 * editor.motion.period_s)  # pi/2 of the arm's phase: a medium press
    QTest.mouseRelease(window.view, Qt.MouseButton.LeftButton, Qt.KeyboardModifier.NoModifier, point)
    labels = editor.history.labels()
    assert len(labels) == 1 and "amplitude" in labels[0], labels
    arm = window.state.robot.joint_index["RshoulderPitch"]
    swing = window.cpg_panel.boxes[(arm, "amplitude")].value()
    assert swing == pytest.approx(editor.motion.oscillators[arm].amplitude, abs=1e-3)


def test_parts_a_running_cpg_would_collide_are_drawn_red(window, clock):
    editor = window.editor
    editor.new_cpg()
    editor.set_oscillator("RshoulderRoll", amplitude=0.3)  # through the body
    window.view.set_preset("front")
    editor.play(clock())
    red = False
    for _ in range(round(editor.motion.period_s / TICK_S / 4)):
        run_for(window, clock, 4 * TICK_S)
        window.view.render_frame()
        if editor.document.would_collide:
            red = True
            assert editor.document.would_collide <= window.view.red_parts
    assert red


def test_unsaved_cpg_work_is_autosaved_as_a_cpg_and_recovered(window, tmp_path):
    editor = window.editor
    editor.set_base_frequency(2.5)
    job = window.files.autosave()
    assert job is not None and job.wait()
    saved = job.path
    assert saved.name.endswith(".cpg.json")
    edited = editor.motion
    editor.new()  # the work is gone from the window ...
    assert window.files.recover(saved).wait()  # ... and back, unsaved
    assert editor.motion == edited and editor.dirty
    assert window.joint_stack.currentWidget() is window.cpg_panel


def test_the_status_bar_names_the_open_document_s_player_and_the_pedal_keeps_touches(window, clock, qtbot):
    """A CPG plays as a CPG ("Player: keyframes" was shown before); after a keyframe touch and a new
    CPG, the pedal (F9, held with auto-repeat) has nothing to teach and touches still work."""
    assert window.robust.label.text() == "Player: CPG"
    window.editor.play()
    run_for(window, clock, 0.5)
    assert window.robust.label.text() == "Player: CPG"
    assert not window.teaching_panel.teach.isEnabled()  # nothing to teach on a CPG
    window.editor.new()
    assert window.robust.label.text() == "Player: keyframes" and window.teaching_panel.teach.isEnabled()
    window.editor.press([window.state.robot.sensor_index["bodyBack"]], clock())
    window.editor.discard_touch()  # Esc during a press: the strip no longer shows it under way
    assert not window.touch_strip.text().startswith("Touch: bodyBack")
    window.editor.touch({"RarmFront": 0.6})
    window.editor.new_cpg()
    assert window.robust.label.text() == "Player: CPG"
    for _ in range(3):  # a pedal held: the key repeats
        QTest.keyPress(window, Qt.Key.Key_F9, Qt.KeyboardModifier.NoModifier)
    QTest.keyRelease(window, Qt.Key.Key_F9, Qt.KeyboardModifier.NoModifier)
    assert window.state.touch_allowed and not window.editor.teaching.active
    window.editor.play()
    sensor = window.state.robot.sensor_index["RarmFront"]
    window.editor.press([sensor], clock())
    run_for(window, clock, 0.6 * window.state.motion.period_s)  # longer than half a cycle: the offset
    window.editor.release(clock(), [sensor])
    run_for(window, clock, 0.2)
    assert window.editor.history.labels()  # the press on the running CPG was read: an undo step
