"""Teaching in the editor: the pedal key, provision mode, Remember, users, and the database."""

import numpy as np
import pytest
from PySide6.QtCore import Qt
from PySide6.QtTest import QTest

from app.gui.teach_controller import REPEAT_GAP_MS
from gui_helpers import FakeClock, face_point, key_time, make_window, press_face
from interpret.store import MeaningStore


@pytest.fixture
def clock():
    return FakeClock()


@pytest.fixture
def window(qtbot, vision4g, clock, isolated_paths):
    win = make_window(qtbot, vision4g, clock, isolated_paths)
    win.view.set_preset("front")
    return win


def touch(window, clock, sensor="bodyFront", hold_s=0.75):
    press_face(window, clock, sensor, hold_s)
    window.editor.complete_touch()
    clock.now += 1.0
    window.editor.finish_transition()


def pedal(window, down: bool):
    send = QTest.keyPress if down else QTest.keyRelease
    send(window.joint_panel, Qt.Key.Key_F9)
    if not down:  # the pedal is up once the key has stayed up longer than an auto-repeat gap
        QTest.qWait(REPEAT_GAP_MS)
        for _ in range(150):
            if not window.teach.key_held:
                break
            QTest.qWait(20)


def set_slider(window, joint_name, degrees):
    joint = window.state.robot.joint_index[joint_name]
    slider = window.joint_panel.sliders[joint]
    slider.setSliderDown(True)
    slider.setSliderPosition(round(degrees * 10))
    slider.setSliderDown(False)


def stored(isolated_paths, user="default"):
    with MeaningStore(isolated_paths[1] / "meanings.sqlite") as store:
        return store.examples(user, "vision4g")


def test_pedal_teaches_a_meaning_that_the_next_touch_uses(window, clock, isolated_paths):
    state = window.state
    state.set_cursor(key_time(window, "weight left"))
    neck = state.robot.joint_index["neck"]
    before = state.displayed_posture()
    touch(window, clock)  # nothing taught yet: the push prior answers, the chest press leans the robot back
    ankle = state.robot.joint_index["RanklePitch"]
    assert state.displayed_posture()[ankle] > before[ankle] + np.radians(2)
    assert state.displayed_posture()[neck] == pytest.approx(before[neck])

    pedal(window, True)
    assert window.editor.teaching.active
    assert "provision" in window._status_labels["mode"].text()
    assert window.teaching_panel.teach.isChecked()
    set_slider(window, "neck", 20.0)  # show what the touch meant
    pedal(window, False)
    assert not window.editor.teaching.active
    examples = stored(isolated_paths)
    assert len(examples) == 1  # committed to the database at once
    assert examples[0].delta[neck] == pytest.approx(np.radians(20) - before[neck])
    assert examples[0].touch[state.robot.sensor_index["bodyFront"]] == pytest.approx(0.5)
    assert state.displayed_posture()[neck] == pytest.approx(np.radians(20))  # the shown posture stays

    state.set_cursor(key_time(window, "recoil"))  # another keyframe, similar posture
    start = state.displayed_posture()
    touch(window, clock)
    change = state.displayed_posture() - start
    assert change[neck] > np.radians(5)  # the taught meaning now answers the touch
    assert np.count_nonzero(np.abs(change) > 1e-9) == 1
    assert window.editor.teaching.counts.touches == 2 and window.editor.teaching.counts.taught == 1
    assert "2 touches, 1 taught" in window.teaching_panel.summary.text()


def test_pedal_returns_to_the_posture_before_a_misinterpreted_touch(window, clock, isolated_paths):
    state = window.state
    state.set_cursor(key_time(window, "weight left"))
    shoulder = state.robot.joint_index["RshoulderPitch"]
    # a first meaning: the chest means "arm back"
    touch(window, clock)
    pedal(window, True)
    set_slider(window, "RshoulderPitch", 30.0)
    pedal(window, False)
    state.set_cursor(key_time(window, "recoil"))
    before = state.displayed_posture()
    touch(window, clock)
    assert state.displayed_posture()[shoulder] != pytest.approx(before[shoulder])
    pedal(window, True)  # "that is not what I meant"
    assert state.displayed_posture() == pytest.approx(before)
    assert window.editor.history.undo_label().startswith("Teach")
    set_slider(window, "neck", -15.0)
    pedal(window, False)
    assert len(stored(isolated_paths)) == 2


def test_touches_are_ignored_while_showing_a_meaning(window, clock):
    touch(window, clock)
    pedal(window, True)
    point = face_point(window, "headFront")
    QTest.mousePress(window.view, Qt.MouseButton.LeftButton, Qt.KeyboardModifier.NoModifier, point)
    assert not window.state.touch.active
    QTest.mouseRelease(window.view, Qt.MouseButton.LeftButton, Qt.KeyboardModifier.NoModifier, point)
    pedal(window, False)


def test_the_pedal_without_a_touch_says_what_to_do(window):
    messages = []
    window.editor.message.connect(messages.append)
    pedal(window, True)
    assert not window.editor.teaching.active
    assert "Touch the robot first" in messages[0]


def test_remember_stores_the_shown_posture_without_the_pedal(window, clock, isolated_paths):
    state = window.state
    state.set_cursor(key_time(window, "weight left"))
    touch(window, clock)
    set_slider(window, "LshoulderPitch", -40.0)
    window.teaching_panel.remember.click()
    assert len(stored(isolated_paths)) == 1
    assert window.editor.interpreter.n_examples == 1


def test_each_user_has_their_own_meanings(window, clock, isolated_paths, qtbot):
    touch(window, clock)
    pedal(window, True)
    set_slider(window, "neck", 20.0)
    pedal(window, False)
    window.teach.select_user("bea")  # loaded on a worker thread
    qtbot.waitUntil(lambda: window.editor.teaching.user == "bea" and not window.editor.teaching.loading)
    assert window.editor.interpreter.n_examples == 0  # a new user starts empty
    assert "User: bea" in window._status_labels["user"].text()
    window.teach.select_user("default")
    qtbot.waitUntil(lambda: window.editor.teaching.user == "default" and not window.editor.teaching.loading)
    assert window.editor.interpreter.n_examples == 1  # reloaded from the database
    assert window.settings.value("teach/user") == "default"


def test_a_corrupt_database_is_reported_and_left_alone(qtbot, vision4g, clock, isolated_paths):
    data_dir = isolated_paths[1]
    data_dir.mkdir(parents=True)
    path = data_dir / "meanings.sqlite"
    path.write_bytes(b"garbage" * 100)
    window = make_window(qtbot, vision4g, clock, isolated_paths)
    window.view.set_preset("front")
    assert "meanings.sqlite" in window.editor.store_problem
    assert "unavailable" in window.teaching_panel.summary.text()
    assert path.read_bytes() == b"garbage" * 100
    touch(window, clock)
    pedal(window, True)
    set_slider(window, "neck", 20.0)
    pedal(window, False)
    assert window.editor.interpreter.n_examples == 1  # still usable in this session
    assert path.read_bytes() == b"garbage" * 100


def test_a_held_pedal_key_with_unmarked_repeats_stays_one_provision(window, clock, isolated_paths):
    """X11 marks only some auto-repeats: release/press pairs closer than the repeat gap are the key
    still held, so provision is entered once, the shown meaning is stored once and whole."""
    modes = []
    window.editor.teaching.mode_changed.connect(modes.append)
    touch(window, clock)
    QTest.keyPress(window.joint_panel, Qt.Key.Key_F9)
    for step in range(12):  # 12 repeats 30 ms apart, none of them marked as auto-repeat
        QTest.keyRelease(window.joint_panel, Qt.Key.Key_F9)
        QTest.keyPress(window.joint_panel, Qt.Key.Key_F9)
        if step == 5:
            set_slider(window, "neck", 15.0)
        QTest.qWait(30)
        assert window.editor.teaching.active
    set_slider(window, "RshoulderPitch", 25.0)
    pedal(window, False)
    assert modes == [True, False]
    examples = stored(isolated_paths)
    assert len(examples) == 1
    robot = window.state.robot
    assert examples[0].delta[robot.joint_index["neck"]] != 0
    assert examples[0].delta[robot.joint_index["RshoulderPitch"]] != 0


def test_a_user_s_method_is_chosen_in_preferences_and_remembered(window, clock, isolated_paths, qtbot):
    from app.gui.preferences import PreferencesDialog

    touch(window, clock)
    pedal(window, True)
    set_slider(window, "neck", 20.0)
    pedal(window, False)
    assert window.editor.teaching.method == "default"  # a new user gets ours
    dialog = PreferencesDialog(window.settings, window.state.touch, window, method=window.editor.teaching.method)
    qtbot.addWidget(dialog)
    dialog.method.setCurrentIndex(dialog.method.findData("kernel"))
    window.teach.set_method(dialog.chosen_method())
    qtbot.waitUntil(lambda: window.editor.teaching.method == "kernel" and not window.editor.teaching.loading)
    assert window.editor.interpreter.n_examples == 1  # the same meanings, interpreted by the thesis kernel
    assert window.settings.value("teach/method/default") == "kernel"
    assert "kernel" in window._status_labels["user"].toolTip()


def test_the_shortcuts_dialog_names_the_pedal_key_set_in_preferences(window):
    from PySide6.QtGui import QKeySequence
    from PySide6.QtWidgets import QTextBrowser

    window.settings.setValue("teach/pedal_key", "F8")
    window.teach.set_pedal_key(QKeySequence("F8")[0].key())
    window._show_pedal_key()
    window.show_shortcuts()
    html = window.shortcuts_dialog.findChild(QTextBrowser).toPlainText()
    assert "pedal, F8" in html and "F8 (held)" in html and "F9" not in html
    window.shortcuts_dialog.close()


def test_the_teaching_chart_shows_whole_touches_from_zero_even_after_one(window, clock):
    panel = window.teaching_panel
    touch(window, clock)
    (x0, x1), _ = panel.plot.getViewBox().viewRange()
    assert x0 <= 0 and x1 >= 10  # not an axis zoomed around the one point
    xs, _ = panel.curve.getData()
    assert len(xs) == 1 and xs[0] == 1


def test_a_pedal_tap_shows_another_meaning_and_the_panel_counts_the_actions(window, clock):
    state, teaching = window.state, window.editor.teaching
    state.set_cursor(key_time(window, "weight left"))
    touch(window, clock)  # an empty user: the push prior leans the robot back
    answered = state.displayed_posture()
    window.teach._on_pedal(True)
    window.teach._on_pedal(False)  # a tap (no time passed, nothing moved): the first alternative
    assert teaching.active and teaching.offer_index == 0
    assert not np.allclose(state.displayed_posture(), answered)
    window.teaching_panel.alternative.click()  # the panel's button: the next one
    assert teaching.active and teaching.actions.taps == 1
    pedal(window, True)
    clock.now += 1.0  # held: its release keeps what is on show
    pedal(window, False)
    assert not teaching.active and teaching.counts.taught == 1
    assert "Actions: " in window.teaching_panel.summary.text()
    assert f"{teaching.actions.by_touch} by touch" in window.teaching_panel.summary.text()
    xs, ratios = window.teaching_panel.actions_curve.getData()  # the same counts over the session
    assert xs[-1] == teaching.counts.touches
    assert ratios[-1] == pytest.approx(teaching.actions.by_touch / teaching.actions.by_sliders)
