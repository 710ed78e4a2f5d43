"""Playing a bundled motion records its run into the user's data folder, never into resources/
(tracked in git); a motion in a folder the user may write keeps its run beside it."""

from __future__ import annotations

import os
import shutil
import subprocess

import pytest

from app.core import Editor
from conftest import MOTIONS, ROOT, CountingBackend
from robot.recording import is_bundled, recording_path, user_runs_dir


def _resources_snapshot() -> dict[str, tuple[int, int]]:
    folder = ROOT / "resources"
    return {str(path.relative_to(folder)): (path.stat().st_mtime_ns, path.stat().st_size)
            for path in folder.rglob("*") if path.is_file() and "__pycache__" not in path.parts}


def _git_status_of_resources() -> str | None:
    if shutil.which("git") is None or not (ROOT / ".git").exists():
        return None
    status = subprocess.run(["git", "status", "--porcelain", "--", "resources"], cwd=ROOT, capture_output=True,
                            text=True, timeout=60)
    return status.stdout if status.returncode == 0 else None


def _play_a_second(editor: Editor) -> None:
    """Play the open motion on a robot for about a second (told the time) and pause."""
    editor.robot_session.connect_backend(CountingBackend(editor.robot))
    editor.cursor_s = 0.0
    editor.play(now_s=50.0)
    for k in range(1, 20):
        editor.tick(50.0 + 0.05 * k)
    editor.pause()


@pytest.fixture
def data_home(tmp_path, monkeypatch):
    monkeypatch.setenv("XDG_DATA_HOME", str(tmp_path / "data-home"))
    return tmp_path / "data-home"


def test_playing_a_bundled_motion_leaves_resources_untouched(vision4g, tmp_path, data_home):
    before, git_before = _resources_snapshot(), _git_status_of_resources()
    editor = Editor(vision4g, tmp_path / "meanings.sqlite")
    messages: list[str] = []
    editor.message.connect(messages.append)
    try:
        walk = MOTIONS / "walk.json"
        assert is_bundled(walk)
        editor.open(walk)
        _play_a_second(editor)
        assert editor.robot_session.files.wait()  # the run is written off the editor's thread
        run = recording_path(walk)
        assert run.parent == user_runs_dir() and run.is_relative_to(data_home)
        assert run.exists() and not editor.dirty
        assert f"Recorded run saved as {run.name}" in messages
        recorded = len(editor.state.recording)
        editor.state.set_recording(None)
        editor.open(walk)  # the user's run comes back with the bundled motion
        assert editor.state.recording is not None and len(editor.state.recording) == recorded
    finally:
        editor.close()
    assert _resources_snapshot() == before
    assert _git_status_of_resources() == git_before


def test_a_user_motion_keeps_its_run_beside_it(vision4g, tmp_path, data_home):
    motion = shutil.copy(MOTIONS / "walk.json", tmp_path / "walk.json")
    editor = Editor(vision4g, tmp_path / "meanings.sqlite")
    try:
        editor.open(motion)
        _play_a_second(editor)
    finally:
        editor.close()
    assert (tmp_path / "walk.run.json").exists()
    assert not data_home.exists()


@pytest.mark.skipif(hasattr(os, "geteuid") and os.geteuid() == 0, reason="root may write a read-only folder")
def test_a_read_only_folder_s_motion_records_into_the_user_s_folder(tmp_path, data_home):
    folder = tmp_path / "shared"
    folder.mkdir()
    motion = shutil.copy(MOTIONS / "walk.json", folder / "walk.json")
    folder.chmod(0o555)
    try:
        assert recording_path(motion).parent == user_runs_dir()
    finally:
        folder.chmod(0o755)


def test_two_folders_motions_of_one_name_keep_their_own_runs(tmp_path):
    runs = tmp_path / "runs"
    first, second = MOTIONS / "walk.json", ROOT / "resources" / "other" / "walk.json"
    assert recording_path(first, runs) != recording_path(second, runs)
    assert recording_path(first, runs).parent == runs
