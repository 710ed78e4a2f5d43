"""The editor window driven through its real widgets (pytest-qt, offscreen, controlled clock)."""

import subprocess
import sys

import numpy as np
import pytest
from PySide6.QtCore import QPoint, Qt
from PySide6.QtGui import QImage
from PySide6.QtTest import QTest

from app.gui.main_window import MainWindow, make_editor
from conftest import MOTIONS, ROOT
from gui_helpers import FakeClock, face_point, key_time, make_window, pixel, press_face


@pytest.fixture
def clock():
    return FakeClock()


@pytest.fixture
def window(qtbot, vision4g, clock, isolated_paths):
    return make_window(qtbot, vision4g, clock, isolated_paths)


def teach_neck_nod(win, sensor_name, intensity=0.5, delta_rad=0.2):
    """One taught example: this touch at the cursor's posture means 'nod the neck'."""
    state = win.state
    touch = np.zeros(state.robot.n_sensors)
    touch[state.robot.sensor_index[sensor_name]] = intensity
    delta = np.zeros(state.robot.n_joints)
    delta[state.robot.joint_index["neck"]] = delta_rad
    win.editor.interpreter.add(touch, win.editor.context(), delta)


def test_press_hold_release_colours_the_face_and_applies_the_touch(window, clock, qtbot):
    state = window.state
    window.view.set_preset("front")
    state.set_cursor(key_time(window, "weight left"))
    teach_neck_nod(window, "bodyFront")
    point = face_point(window, "bodyFront")
    before_pixel = pixel(window, point)
    neck = state.robot.joint_index["neck"]
    neck_before = state.displayed_posture()[neck]

    QTest.mousePress(window.view, Qt.MouseButton.LeftButton, Qt.KeyboardModifier.NoModifier, point)
    clock.now += 0.75  # held half of the 1.5 s full scale
    sensor = state.robot.sensor_index["bodyFront"]
    assert state.touch_intensities(clock())[sensor] == pytest.approx(0.5)
    pressed_pixel = pixel(window, point)
    assert pressed_pixel[0] - pressed_pixel[1:].mean() > before_pixel[0] - before_pixel[1:].mean() + 40
    QTest.mouseRelease(window.view, Qt.MouseButton.LeftButton, Qt.KeyboardModifier.NoModifier, point)
    assert "bodyFront" in window.touch_strip.text()

    clock.now += 0.8  # idle gap passed: the touch completes on the next poll
    qtbot.waitUntil(lambda: state.last_touch is not None, timeout=3000)
    assert state.last_touch.intensities[sensor] == pytest.approx(0.5)
    clock.now += 1.0  # let the transition animation finish
    qtbot.waitUntil(lambda: state.preview is None, timeout=3000)
    index = state.keyframe_at_cursor()
    assert index is not None
    assert state.motion.keyframes[index].posture[neck] == pytest.approx(neck_before + 0.2)
    editor = window.editor
    assert editor.history.labels() == ["Touch bodyFront"]
    editor.undo()
    assert state.displayed_posture()[neck] == pytest.approx(neck_before)
    editor.redo()
    assert state.displayed_posture()[neck] == pytest.approx(neck_before + 0.2)
    assert "1 joint changed" in window.touch_strip.text()


def test_touch_between_keyframes_creates_a_keyframe(window, clock, qtbot):
    state = window.state
    window.view.set_preset("front")
    state.set_cursor(key_time(window, "weight left") / 2)  # between two keyframes
    teach_neck_nod(window, "headFront")
    count = len(state.motion.keyframes)
    press_face(window, clock, "headFront")
    window.editor.complete_touch()  # Enter
    assert len(state.motion.keyframes) == count + 1
    assert state.keyframe_at_cursor() is not None


def test_escape_discards_the_touch(window, clock):
    window.view.set_preset("front")
    press_face(window, clock, "bodyFront", hold_s=0.3)
    window.actions["discard_touch"].trigger()
    assert not window.state.touch.active
    assert len(window.editor.history.steps) == 0


def test_an_untaught_touch_gives_way_along_the_push(window, clock):
    """A new user's chest press is answered by the push prior: the legs bend, the arms stay."""
    window.view.set_preset("front")
    before = window.state.motion.copy()
    press_face(window, clock, "bodyFront", hold_s=0.5)
    window.editor.complete_touch()
    assert not window.state.motion.equals(before)
    shown = window.state.motion.sample(window.state.cursor_s) - before.sample(window.state.cursor_s)
    robot = window.state.robot
    assert abs(shown[robot.joint_index["RanklePitch"]]) > 0.01
    assert shown[robot.joint_index["RshoulderPitch"]] == pytest.approx(0.0, abs=1e-9)
    assert "joints changed" in window.touch_strip.text()


def test_dragging_empty_space_orbits_the_camera(window):
    azimuth = window.view.renderer.camera.azimuth
    QTest.mousePress(window.view, Qt.MouseButton.LeftButton, Qt.KeyboardModifier.NoModifier, QPoint(20, 20))
    QTest.mouseMove(window.view, QPoint(120, 30))
    QTest.mouseRelease(window.view, Qt.MouseButton.LeftButton, Qt.KeyboardModifier.NoModifier, QPoint(120, 30))
    assert window.view.renderer.camera.azimuth != azimuth
    assert not window.state.touch.active


def test_slider_drag_previews_then_commits_one_undo_step(window):
    state = window.state
    chamber = key_time(window, "chamber")
    state.set_cursor(chamber)
    joint = state.robot.joint_index["RshoulderPitch"]
    slider = window.joint_panel.sliders[joint]
    before = state.motion.copy()
    slider.setSliderDown(True)
    slider.setSliderPosition(-600)  # -60 degrees, as a drag does
    assert state.preview is not None
    assert state.displayed_posture()[joint] == pytest.approx(np.radians(-60))
    assert state.motion.equals(before)
    assert window.joint_panel.spins[joint].value() == pytest.approx(-60)
    slider.setSliderDown(False)
    editor = window.editor
    assert editor.history.labels() == ["Set RshoulderPitch"]
    assert state.motion.sample(chamber)[joint] == pytest.approx(np.radians(-60))
    assert state.preview is None
    editor.undo()
    assert state.motion.equals(before)
    assert slider.value() == round(np.degrees(before.sample(chamber)[joint]) * 10)


def test_spin_box_edit_is_clamped_and_undoable(window):
    state = window.state
    joint = state.robot.joint_index["neck"]
    spin = window.joint_panel.spins[joint]
    spin.setValue(30.0)
    spin.editingFinished.emit()
    assert state.motion.sample(state.cursor_s)[joint] == pytest.approx(np.radians(30))
    assert len(window.editor.history.steps) == 1


def test_timeline_cursor_drag_previews_and_snaps(window):
    state, timeline = window.state, window.timeline
    chamber = key_time(window, "chamber")
    timeline.cursor.setValue(chamber + 0.2)
    assert state.cursor_s == pytest.approx(chamber + 0.2)
    assert state.displayed_posture() == pytest.approx(state.motion.sample(chamber + 0.2))
    timeline.cursor.setValue(chamber + 0.001)
    timeline.cursor.sigPositionChangeFinished.emit(timeline.cursor)
    assert state.cursor_s == pytest.approx(chamber)  # snapped to the keyframe
    assert "keyframe 3/7" in window.transport.readout.text()


def test_a_click_in_the_timeline_moves_the_cursor_there_snapping_to_keyframes(window, qtbot):
    import pyqtgraph as pg

    from widgets.timeline import SNAP_PX

    state, timeline = window.state, window.timeline
    view = timeline.plot.getViewBox()
    chamber = key_time(window, "chamber")
    (_, _), (y0, y1) = view.viewRange()

    def click_at(t):
        scene = view.mapViewToScene(pg.Point(t, (y0 + y1) / 2))
        point = timeline.plot.mapFromScene(scene)
        QTest.mouseClick(timeline.plot.viewport(), Qt.MouseButton.LeftButton, Qt.KeyboardModifier.NoModifier,
                         QPoint(int(point.x()), int(point.y())))

    between = (state.motion.times[0] + state.motion.times[1]) / 2
    click_at(between)
    qtbot.waitUntil(lambda: state.cursor_s == pytest.approx(between, abs=0.05))
    click_at(chamber + 0.3 * SNAP_PX * timeline._pixel_s())
    qtbot.waitUntil(lambda: state.cursor_s == pytest.approx(chamber))  # near a keyframe: on it
    assert not window.editor.history.steps  # moving the cursor is not an edit


def test_dragging_a_keyframe_marker_retimes_it(window):
    state = window.state
    marker = window.timeline.grab_keyframe(2)  # what hovering near its line does
    original = state.motion.times[2]
    target = round((state.motion.times[1] + original) / 2, 3)
    marker.setValue(target)
    marker.sigPositionChangeFinished.emit(marker)
    assert state.motion.times[2] == pytest.approx(target)
    assert window.editor.history.steps[0].label == "Retime keyframe"
    window.editor.undo()
    assert state.motion.times[2] == pytest.approx(original)


def test_keyframe_operations_mirror_delete_and_undo(window):
    state, controller = window.state, window.editor
    state.set_cursor(key_time(window, "chamber"))
    posture = state.displayed_posture()
    window.actions["mirror"].trigger()
    assert state.displayed_posture() == pytest.approx(state.robot.mirror(posture))
    count = len(state.motion.keyframes)
    window.actions["delete_keyframe"].trigger()
    assert len(state.motion.keyframes) == count - 1
    window.actions["undo"].trigger()
    window.actions["undo"].trigger()
    assert len(state.motion.keyframes) == count
    assert state.displayed_posture() == pytest.approx(posture)
    controller.copy_posture()
    state.set_cursor(0.0)
    window.actions["paste_posture"].trigger()
    assert state.displayed_posture() == pytest.approx(posture)


def test_playback_moves_the_cursor_and_stops_at_the_end(window, clock, qtbot):
    controller = window.editor
    controller.play()
    clock.now += 1.0
    qtbot.waitUntil(lambda: window.state.cursor_s == pytest.approx(1.0), timeout=2000)
    clock.now += 5.0
    qtbot.waitUntil(lambda: not controller.playing, timeout=2000)
    assert window.state.cursor_s == pytest.approx(window.state.motion.duration_s)


def test_save_and_open_round_trip(window, tmp_path):
    state = window.state
    state.set_cursor(key_time(window, "chamber"))  # not symmetric, so mirroring changes it
    window.editor.mirror()
    assert window.isWindowModified()
    path = tmp_path / "mine.json"
    assert window.files.save_to(path).wait()
    assert not window.isWindowModified()
    saved = state.motion.copy()
    window.files.new()
    assert len(state.motion.keyframes) == 1
    assert window.files.open_path(path).wait()
    assert state.motion.equals(saved, atol=1e-6)
    assert str(path.resolve()) in window.files.recent()


def test_opening_a_bad_file_shows_the_message(window, tmp_path, monkeypatch):
    shown = []
    monkeypatch.setattr(window.files, "_error", shown.append)
    bad = tmp_path / "bad.json"
    bad.write_text("{")
    assert not window.files.open_path(bad).wait()
    assert "bad.json" in shown[0] and "not valid JSON" in shown[0]


def test_autosave_and_recovery(window, qtbot, vision4g, clock, isolated_paths):
    assert window.files.autosave() is None  # nothing unsaved yet
    window.state.set_cursor(key_time(window, "chamber"))
    window.editor.mirror()
    job = window.files.autosave()
    assert job is not None and job.wait()
    path = job.path
    assert path.exists()
    settings, data_dir = isolated_paths
    other = MainWindow(make_editor(vision4g, settings, data_dir, clock), settings=settings, data_dir=data_dir,
                       clock=clock)
    qtbot.addWidget(other)
    assert other.files.recoverable() == [path]
    assert other.files.recover(path).wait()
    assert other.state.motion.equals(window.state.motion, atol=1e-6)
    assert other.files.dirty and not path.exists()
    other.editor.history.set_clean()


def test_recovery_restores_the_work_of_its_file(window, qtbot, vision4g, clock, isolated_paths, tmp_path):
    saved = tmp_path / "my walk.json"
    assert window.files.save_to(saved).wait()
    window.editor.set_joint("neck", 0.3)
    job = window.files.autosave()
    assert job.wait()
    path = job.path
    settings, data_dir = isolated_paths
    other = MainWindow(make_editor(vision4g, settings, data_dir, clock), settings=settings, data_dir=data_dir,
                       clock=clock)
    qtbot.addWidget(other)
    assert other.files.recover(path).wait()
    assert other.state.path == saved.resolve()  # not untitled
    assert other.windowTitle().startswith("my walk.json[*]") and other.isWindowModified()
    other.editor.history.set_clean()
    window.editor.history.set_clean()


def test_screenshot_command_renders_the_window(tmp_path):
    out = tmp_path / "shot.png"
    result = subprocess.run(
        [sys.executable, "main.py", "screenshot", str(out), "--motion", str(MOTIONS / "walk.json"),
         "--time", "0.3", "--size", "900x600", "--touch", "bodyFront=0.7"],
        cwd=ROOT, capture_output=True, text=True, timeout=120)
    assert result.returncode == 0, result.stderr
    image = QImage(str(out))
    assert (image.width(), image.height()) == (900, 600)
    colours = {image.pixel(x, y) for x in range(0, 900, 15) for y in range(0, 600, 15)}
    assert len(colours) > 50


def test_stretching_a_selected_range_is_one_undo_step(window, monkeypatch):
    state = window.state
    times = state.motion.times.copy()
    window.actions["select_range"].trigger()
    window.timeline.range.setRegion((times[1], times[3]))
    assert window.timeline.selected_range() == pytest.approx((times[1], times[3]))
    new_length = 2 * (times[3] - times[1])
    monkeypatch.setattr("app.gui.main_window.QInputDialog.getDouble", lambda *args: (new_length, True))
    window.actions["stretch_range"].trigger()
    shift = times[3] - times[1]
    expected = [times[0], times[1], times[1] + 2 * (times[2] - times[1]), times[1] + new_length, times[4] + shift]
    assert state.motion.times[:5] == pytest.approx(expected)
    assert window.editor.history.steps[0].label == "Stretch time range"
    window.editor.undo()
    assert state.motion.times == pytest.approx(times)


def test_touch_timing_preferences_are_remembered(window, isolated_paths, vision4g, qtbot, clock):
    from app.gui.preferences import PreferencesDialog

    dialog = PreferencesDialog(window.settings, window.state.touch, window)
    dialog.full_scale.setValue(3.0)
    dialog.idle_gap.setValue(0.4)
    dialog.accept()
    assert window.state.touch.full_scale_s == 3.0 and window.state.touch.idle_gap_s == 0.4
    settings, data_dir = isolated_paths
    again = MainWindow(make_editor(vision4g, settings, data_dir, clock), settings=settings, data_dir=data_dir,
                       clock=clock)
    qtbot.addWidget(again)
    assert again.state.touch.full_scale_s == 3.0


def test_scrubbing_during_the_touch_animation_stops_it(window, clock, qtbot):
    state = window.state
    window.view.set_preset("front")
    state.set_cursor(key_time(window, "weight left"))
    teach_neck_nod(window, "bodyFront")
    press_face(window, clock, "bodyFront")
    window.editor.complete_touch()
    assert state.preview is not None  # animating
    state.set_cursor(key_time(window, "recoil"))  # the user scrubs away at once
    clock.now += 0.1
    window.editor.tick(clock())
    assert state.preview is None
    assert state.displayed_posture() == pytest.approx(state.motion.sample(key_time(window, "recoil")))


def test_parts_that_would_collide_are_drawn_red(window):
    state = window.state
    window.view.set_preset("front")
    posture = state.displayed_posture()
    posture[state.robot.joint_index["RshoulderRoll"]] = np.radians(15)
    posture[state.robot.joint_index["RelbowRoll"]] = np.radians(110)
    state.set_preview(posture)
    window.view.render_frame()
    assert {state.robot.parts[p].name for p in window.view.red_parts} >= {"body", "Rhand"}
    state.set_preview(None)
    window.view.render_frame()
    assert window.view.red_parts == frozenset()


def test_choosing_a_segments_interpolation_is_one_undo_step(window):
    state = window.state
    state.set_cursor(key_time(window, "chamber"))
    index = state.keyframe_at_cursor()
    before = state.motion.keyframes[index].interpolation
    window.actions["interpolation_linear"].trigger()
    assert state.motion.keyframes[index].interpolation == "linear"
    assert window.editor.history.steps[0].label == "Interpolation: linear"
    window.editor.undo()
    assert state.motion.keyframes[index].interpolation == before
    state.set_cursor(key_time(window, "chamber") + 0.01)  # between keyframes: nothing to set
    window.actions["interpolation_smooth"].trigger()
    assert len(window.editor.history.steps) == 1
