"""The window's files are written and read off the GUI thread (issue 30, defect 1, the window):
the write is held on an Event while the test goes on, so what it checks is what a user sees
while a long save runs.  No timing is asserted."""

import json
import threading

import pytest
from PySide6.QtCore import Qt
from PySide6.QtWidgets import QApplication, QMessageBox

import app.core.editor
import app.gui.file_worker
from conftest import MOTIONS, CountingBackend
from gui_helpers import FakeClock, make_window
from robot.errors import MotionFileError

HELD_S = 5.0  # how long a held write waits for the test at most (on the GUI thread it would wait so long)


class HeldWrites:
    """The window's motion writer replaced: each of the first ``hold`` writes waits until
    ``release`` (at most HELD_S), then writes; ``events`` gets "written" once a write is done."""

    def __init__(self, events: list, hold: int = 1):
        self.events = events
        self.hold = hold
        self.started = threading.Event()
        self.release = threading.Event()

    def wrap(self, write):
        def held_write(*args, **kwargs):
            if self.hold > 0:
                self.hold -= 1
                self.started.set()
                self.release.wait(HELD_S)
            write(*args, **kwargs)
            self.events.append("written")
        return held_write


class StopNotingBackend(CountingBackend):
    """No robot; notes in ``events`` every command sent after the emergency stop (the hold)."""

    def __init__(self, robot, events: list):
        super().__init__(robot)
        self.events = events
        self.stopping = False

    def command(self, posture, duration_s):
        super().command(posture, duration_s)
        if self.stopping:
            self.events.append("backend told")


@pytest.fixture
def window(qtbot, vision4g, isolated_paths):
    return make_window(qtbot, vision4g, FakeClock(), isolated_paths)


@pytest.fixture
def events():
    return []


@pytest.fixture
def held(monkeypatch, events):
    writes = HeldWrites(events)
    worker = app.gui.file_worker
    monkeypatch.setattr(worker, "write_motion", writes.wrap(getattr(worker, "write_motion", None)), raising=False)
    monkeypatch.setattr(app.core.editor, "save_motion", writes.wrap(app.core.editor.save_motion))  # Editor.save's
    yield writes
    writes.release.set()


def _messages(window) -> list[str]:
    return [m.text for m in window.messages.messages]


def _neck(path) -> float:
    frames = json.loads(path.read_text())["keyframes"]
    return frames[0]["posture"]["neck"]


def test_esc_stops_the_robot_while_a_save_is_written(window, qtbot, held, events, tmp_path):
    backend = StopNotingBackend(window.state.robot, events)
    window.editor.robot_session.connect_backend(backend)
    window.editor.robot_session.stopped.connect(lambda reason: events.append("stopped"))
    window.editor.set_joint("neck", 0.2)
    job = window.files.save_to(tmp_path / "mine.json")
    assert held.started.wait(HELD_S)
    backend.stopping = True
    window.activateWindow()
    qtbot.keyClick(window.view, Qt.Key.Key_Escape)  # the write is still held
    assert events[:2] == ["backend told", "stopped"] and window.editor.robot_session.safety.stopped
    assert not job.done
    held.release.set()
    assert job.wait()
    assert events[-1] == "written" and not window.files.dirty


def test_edits_made_during_a_save_keep_the_document_unsaved(window, held, tmp_path):
    path = tmp_path / "mine.json"
    first = window.state.motion.keyframes[0].time_s
    window.state.set_cursor(first)
    window.editor.set_joint("neck", 0.2)
    job = window.files.save_to(path)
    assert held.started.wait(HELD_S)
    window.editor.set_joint("neck", 0.4)  # while it is written
    held.release.set()
    assert job.wait()
    assert _neck(path) == pytest.approx(0.2)  # the document as it was when saved
    assert window.files.dirty and window.isWindowModified()
    assert window.state.path == path  # saved there: Save writes the rest to the same file
    assert window.files.save().wait()
    assert _neck(path) == pytest.approx(0.4) and not window.files.dirty and not window.isWindowModified()


def test_a_later_save_is_never_overwritten_by_an_earlier_one(window, held, tmp_path):
    path = tmp_path / "mine.json"
    window.state.set_cursor(window.state.motion.keyframes[0].time_s)
    window.editor.set_joint("neck", 0.2)
    earlier = window.files.save_to(path)  # held
    assert held.started.wait(HELD_S)
    window.editor.set_joint("neck", 0.4)
    later = window.files.save_to(path)  # not held: it waits for the earlier one all the same
    held.release.set()
    assert earlier.wait() and later.wait()
    assert _neck(path) == pytest.approx(0.4) and not window.files.dirty


def test_a_failing_write_leaves_the_document_unsaved_and_says_which_file(window, monkeypatch, tmp_path):
    path = tmp_path / "mine.json"

    def full_disk(files, motion, target, robot=None):
        raise MotionFileError(target, "file", "cannot be written (No space left on device)")

    monkeypatch.setattr(app.gui.file_worker, "write_motion", full_disk)
    window.editor.set_joint("neck", 0.2)
    edited = window.state.motion.copy()
    assert not window.files.save_to(path).wait()
    assert window.files.dirty and window.isWindowModified() and not path.exists()
    assert window.state.motion.equals(edited)  # nothing lost
    boxes = [w for w in QApplication.topLevelWidgets() if isinstance(w, QMessageBox) and w.isVisible()]
    assert boxes and str(path) in boxes[-1].text() and "No space left on device" in boxes[-1].text()
    assert not boxes[-1].isModal()  # Esc still reaches the window
    assert any(str(path) in text for text in _messages(window))
    for box in boxes:
        box.close()


def test_a_save_into_a_missing_folder_names_the_file(window, monkeypatch, tmp_path):
    shown = []
    monkeypatch.setattr(window.files, "_error", shown.append)
    path = tmp_path / "gone" / "mine.json"
    window.editor.set_joint("neck", 0.2)
    assert not window.files.save_to(path).wait()
    assert str(path) in shown[0] and window.files.dirty


def test_quit_waits_for_the_save_being_written(window, qtbot, held, tmp_path):
    path = tmp_path / "mine.json"
    window.editor.set_joint("neck", 0.2)
    job = window.files.save_to(path)
    assert held.started.wait(HELD_S)
    window.actions["quit"].trigger()
    assert window.isVisible() and not job.done  # not closed under the save
    assert "Closing once mine.json is written…" in _messages(window)
    held.release.set()
    qtbot.waitUntil(lambda: not window.isVisible(), timeout=10000)
    assert job.ok and path.exists() and not window.files.dirty


def test_quit_with_unsaved_changes_saves_then_closes(window, qtbot, held, tmp_path):
    path = tmp_path / "mine.json"
    assert window.files.save_to(path).wait()  # the one held write; the document has a file now
    held.release.set()
    window.editor.set_joint("neck", 0.3)
    window.files.ask = lambda title, text: QMessageBox.StandardButton.Save
    window.close()
    qtbot.waitUntil(lambda: not window.isVisible(), timeout=10000)
    assert _neck(path) == pytest.approx(0.3) and not window.files.dirty


def test_a_file_over_the_size_cap_is_refused_by_its_size(window, monkeypatch, tmp_path):
    shown = []
    monkeypatch.setattr(window.files, "_error", shown.append)
    window.files.motion_files.max_bytes = 1000
    big = tmp_path / "big.json"
    big.write_text((MOTIONS / "walk.json").read_text())
    before = window.state.motion
    job = window.files.open_path(big)
    assert not job.wait()
    assert str(big) in shown[0] and "1000 bytes" in shown[0]
    assert window.state.motion is before


def test_open_reads_on_the_worker_and_swaps_the_document_in(window, tmp_path):
    job = window.files.open_path(MOTIONS / "walk.json")
    assert not job.done  # read elsewhere: the document comes when the reading is done
    assert job.wait()
    assert window.state.motion.name == "walk" and str((MOTIONS / "walk.json").resolve()) in window.files.recent()


def test_an_open_of_a_file_being_saved_reads_what_the_save_wrote(window, held, tmp_path):
    path = tmp_path / "mine.json"
    window.state.set_cursor(window.state.motion.keyframes[0].time_s)
    window.editor.set_joint("neck", 0.2)
    saving = window.files.save_to(path)
    assert held.started.wait(HELD_S)
    opening = window.files.open_path(path)  # asked for while the write is held
    held.release.set()
    assert saving.wait() and opening.wait()
    assert window.state.motion.keyframes[0].posture[window.state.robot.joint_index["neck"]] == pytest.approx(0.2)
    assert window.state.path == path and not window.files.dirty
