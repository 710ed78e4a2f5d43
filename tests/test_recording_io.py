"""Recorded runs are read and written off the editor's thread (the stop and the watchdog never wait
for a disk) and no larger than a cap, told with the file and the cap.  Events order the threads."""

import shutil
import threading

import numpy as np
import pytest

from app.core import Editor
from conftest import MOTIONS, CountingBackend
from robot.errors import InputError
from robot.recording import MAX_RUN_BYTES, Recording, recording_path

WAIT_S = 10.0  # a bound on every wait


@pytest.fixture
def editor(vision4g, tmp_path):
    ed = Editor(vision4g, tmp_path / "meanings.sqlite")
    ed.open(shutil.copy(MOTIONS / "kick.json", tmp_path / "kick.json"))
    yield ed
    ed.close()


def a_run(robot, samples: int = 20) -> Recording:
    run = Recording(list(robot.joint_names), backend="model only")
    backend = CountingBackend(robot)
    for k in range(samples):
        run.append(0.05 * k, backend.latest_state())
    return run


def messages_of(editor) -> list[str]:
    told: list[str] = []
    editor.message.connect(told.append)
    return told


def test_a_run_over_the_cap_is_refused_by_its_size_naming_the_file_and_the_cap(vision4g, tmp_path):
    path = tmp_path / "walk.run.json"
    with open(path, "wb") as f:  # sparse: larger than the cap, nothing on disk; read, it would not parse
        f.truncate(MAX_RUN_BYTES + 1)
    with pytest.raises(InputError, match=rf"walk\.run\.json.*{MAX_RUN_BYTES + 1} bytes.*{MAX_RUN_BYTES} bytes"):
        Recording.load(path, vision4g.joint_names)


def test_a_run_over_the_cap_is_not_written(vision4g, tmp_path):
    run = a_run(vision4g)
    path = tmp_path / "walk.run.json"
    with pytest.raises(InputError, match=r"walk\.run\.json.*larger than the 1000 bytes.*not saved"):
        run.save(path, max_bytes=1000)
    assert not path.exists()
    run.save(path)
    assert len(Recording.load(path, vision4g.joint_names)) == len(run)


def test_opening_a_motion_tells_that_its_oversized_run_was_not_loaded(editor):
    told = messages_of(editor)
    with open(recording_path(editor.path), "wb") as f:
        f.truncate(MAX_RUN_BYTES + 1)
    editor.open(editor.path)
    assert editor.state.recording is None
    assert any("Recorded run not loaded" in m and "kick.run.json" in m and str(MAX_RUN_BYTES) in m for m in told)


def held(function, release: threading.Event, ran_on: list):
    """``function``, noting the thread it runs on and waiting for ``release`` first."""
    def run(*args, **kwargs):
        ran_on.append(threading.get_ident())
        release.wait(WAIT_S)
        return function(*args, **kwargs)
    return run


def test_a_run_is_read_off_the_editor_s_thread_and_shown_at_the_tick(editor, monkeypatch):
    a_run(editor.robot).save(recording_path(editor.path))
    release, ran_on = threading.Event(), []
    monkeypatch.setattr(Recording, "load", held(Recording.load, release, ran_on))
    session = editor.robot_session
    editor.open_loaded(editor.path, editor.motion)  # as the window and the server open
    assert editor.state.recording is None  # not yet: being read
    backend = CountingBackend(editor.robot)
    session.connect_backend(backend)
    told = len(backend.sent)
    assert editor.emergency_stop()  # the stop does not wait for the read
    assert len(backend.sent) == told + 1 and session.safety.stopped
    release.set()
    assert session.files.wait(WAIT_S)
    assert ran_on and ran_on[0] != threading.get_ident()
    editor.tick()
    assert editor.state.recording is not None and len(editor.state.recording) == 20
    assert not editor.state.show_recording  # it comes along; the motion is on show


def test_a_run_is_written_off_the_editor_s_thread(editor, monkeypatch):
    editor.state.set_recording(a_run(editor.robot), show=True)
    release, ran_on = threading.Event(), []
    monkeypatch.setattr(Recording, "save", held(Recording.save, release, ran_on))
    assert editor.robot_session.save_recording(editor.path)
    path = recording_path(editor.path)
    assert not path.exists()  # not yet: being written
    release.set()
    assert editor.robot_session.files.wait(WAIT_S)
    assert ran_on[0] != threading.get_ident() and path.exists()


def test_a_run_read_for_a_motion_no_longer_open_is_not_shown(editor, tmp_path, monkeypatch):
    a_run(editor.robot).save(recording_path(editor.path))
    release, ran_on = threading.Event(), []
    monkeypatch.setattr(Recording, "load", held(Recording.load, release, ran_on))
    editor.open_loaded(editor.path, editor.motion)
    editor.new()  # another document while the run was being read
    release.set()
    assert editor.robot_session.files.wait(WAIT_S)
    assert editor.state.recording is None


def test_a_run_that_cannot_be_written_stays_unsaved_work_and_is_told(editor):
    told = messages_of(editor)
    recording_path(editor.path).mkdir()  # a folder where the run goes
    editor.robot_session.connect_backend(CountingBackend(editor.robot))
    editor.play(now_s=50.0)
    for k in range(1, 10):
        editor.tick(50.0 + 0.05 * k)
    editor.pause()  # the run is recorded and written off this thread
    assert editor.robot_session.files.wait(WAIT_S)
    assert editor.dirty and any("recorded run was not saved" in m and "kick.run.json" in m for m in told)
    assert np.isfinite(editor.state.recording.times).all()


def test_a_run_written_and_read_in_pieces_is_the_json_of_the_whole(vision4g, tmp_path):
    """Runs cross the interpreter lock a few hundred rows at a time; the file is what json.dumps of
    the whole document writes, and any JSON layout of it reads back the same."""
    import json

    from robot import recording

    run = a_run(vision4g, samples=2 * recording.ROWS_AT_ONCE + 7)
    path = tmp_path / "walk.run.json"
    run.save(path)
    doc = json.loads(path.read_text())
    assert path.read_text() == json.dumps(doc) + "\n" and len(doc["postures"]) == len(run)
    again = Recording.load(path, vision4g.joint_names)
    assert again.times == pytest.approx(run.times) and np.allclose(again.postures, run.postures, atol=1e-5)
    path.write_text(json.dumps(doc, indent=1))  # laid out otherwise by another program
    assert len(Recording.load(path, vision4g.joint_names)) == len(run)
    doc["com"][3] = [1.0, 2.0]  # a damaged row
    path.write_text(json.dumps(doc))
    with pytest.raises(InputError, match="com: expected"):
        Recording.load(path, vision4g.joint_names)
    path.write_text(json.dumps(doc)[:-40])  # cut short
    with pytest.raises(InputError, match="not valid JSON"):
        Recording.load(path, vision4g.joint_names)
