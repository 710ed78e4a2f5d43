"""The foot pedal on a Linux input device, through a FIFO that speaks struct input_event."""

import os
import threading
import time

import pytest

from robot.pedal import EV_KEY, EVENT, EvdevPedal, key_event

KEY_B = 48


def wait_for(predicate, seconds=3.0):
    deadline = time.monotonic() + seconds
    while time.monotonic() < deadline and not predicate():
        time.sleep(0.01)
    return predicate()


@pytest.fixture
def fifo(tmp_path):
    path = tmp_path / "event0"
    os.mkfifo(path)
    return path


def test_down_and_up_of_the_pedal_key_with_repeats_and_other_events_ignored(fifo):
    calls = []
    pedal = EvdevPedal(str(fifo), lambda: calls.append("down"), lambda: calls.append("up"), key_code=KEY_B).start()
    writer = open(fifo, "wb", buffering=0)  # noqa: SIM115 - the test writes events over time
    try:
        writer.write(EVENT.pack(0, 0, 4, 4, 458756))  # EV_MSC scan code: not a key event
        writer.write(key_event(KEY_B, 1))
        writer.write(key_event(KEY_B, 2) * 3)  # auto-repeat while held
        writer.write(key_event(30, 1) + key_event(30, 0))  # another key
        writer.write(key_event(KEY_B, 0)[:10])  # half an event ...
        time.sleep(0.05)
        writer.write(key_event(KEY_B, 0)[10:])  # ... and the rest
        assert wait_for(lambda: calls == ["down", "up"])
    finally:
        writer.close()
        pedal.stop()
    assert EV_KEY == 1 and EVENT.size == 24


def test_a_device_that_cannot_be_opened_says_why(tmp_path):
    pedal = EvdevPedal(str(tmp_path / "missing"), lambda: None, lambda: None).start()
    assert wait_for(lambda: "cannot open" in pedal.error)
    pedal.stop()


def test_the_editor_teaches_with_the_device_pedal(qtbot, vision4g, isolated_paths, fifo):
    from gui_helpers import FakeClock, make_window, press_face

    settings, _ = isolated_paths
    settings.setValue("teach/pedal_device", str(fifo))
    clock = FakeClock()
    opened = threading.Thread(target=lambda: writers.append(open(fifo, "wb", buffering=0)))  # noqa: SIM115
    writers = []
    opened.start()
    window = make_window(qtbot, vision4g, clock, isolated_paths)
    opened.join(timeout=5)
    writer = writers[0]
    try:
        window.view.set_preset("front")
        press_face(window, clock, "bodyFront")
        window.editor.complete_touch()
        writer.write(key_event(KEY_B, 1))
        qtbot.waitUntil(lambda: window.editor.teaching.active, timeout=3000)
        clock.now += 1.0  # held, not tapped: a tap would show the next alternative instead
        writer.write(key_event(KEY_B, 0))
        qtbot.waitUntil(lambda: not window.editor.teaching.active, timeout=3000)
    finally:
        writer.close()
        window.teach.open_pedal_device("")


@pytest.mark.parametrize("device", ["/dev/zero", "/dev/null", "regular file", "folder"])
def test_a_device_that_is_not_an_input_device_is_refused_at_once(tmp_path, device):
    import resource

    if device == "regular file":
        device = tmp_path / "events"
        device.write_bytes(key_event(KEY_B, 1) * 10)
    elif device == "folder":
        device = tmp_path
    reported = []
    cpu_before = resource.getrusage(resource.RUSAGE_SELF).ru_utime
    pedal = EvdevPedal(str(device), lambda: None, lambda: None, on_error=reported.append).start()
    try:
        assert wait_for(lambda: pedal.error != "" and not pedal.reading, seconds=1)
    finally:
        pedal.stop()
    assert "not an input device" in pedal.error and str(device) in pedal.error
    assert reported == [pedal.error]  # the window is told once
    assert resource.getrusage(resource.RUSAGE_SELF).ru_utime - cpu_before < 0.5  # no busy reading


def test_a_fifo_sending_other_than_input_events_is_dropped_with_a_message(fifo):
    reported = []
    pedal = EvdevPedal(str(fifo), lambda: None, lambda: None, on_error=reported.append).start()
    writer = open(fifo, "wb", buffering=0)  # noqa: SIM115 - written while the reader runs
    try:
        writer.write(b"\xff" * EVENT.size)
        assert wait_for(lambda: reported != [])
        assert "other than input events" in reported[0]
        assert wait_for(lambda: not pedal.reading)
    finally:
        writer.close()
        pedal.stop()


def test_check_device_names_the_problem(tmp_path, fifo):
    from robot.pedal import check_device

    assert check_device(str(fifo)) == ""
    assert "cannot open" in check_device(str(tmp_path / "missing"))
    assert "not an input device" in check_device("/dev/zero")


def test_preferences_and_the_window_say_why_a_device_cannot_be_a_pedal(qtbot, vision4g, isolated_paths):
    from app.gui.preferences import PreferencesDialog
    from gui_helpers import make_window
    from robot.touch import TouchAccumulator

    settings, _ = isolated_paths
    dialog = PreferencesDialog(settings, TouchAccumulator(4))
    qtbot.addWidget(dialog)
    dialog.pedal_device.setText("/dev/zero")
    assert "not an input device" in dialog.pedal_problem.text()
    dialog.pedal_device.setText("")
    assert dialog.pedal_problem.text() == ""
    settings.setValue("teach/pedal_device", "/dev/zero")
    window = make_window(qtbot, vision4g, lambda: 0.0, isolated_paths)
    label = window._status_labels["pedal"]
    assert "Pedal: /dev/zero" in label.text() and "not an input device" in label.toolTip()
