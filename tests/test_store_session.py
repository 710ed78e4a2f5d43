"""A store in memory (the database could not be used) writes what is taught into it to a session
file, which a later session imports."""

from __future__ import annotations

import errno
import json

import numpy as np
import pytest

from interpret.store import Example, MeaningStore
from tests.test_store_damage import damage_index, filled


def taught(k: int, robot: str = "vision4g") -> Example:
    return Example(np.array([0.0, 0.5 + 0.1 * k, 0.0]), np.array([0.1 * k, -0.2]), np.array([0.01 * k, 0.3]),
                   robot, "walk", 0.5 * k, 1000.0 + k)


def same(a: Example, b: Example) -> bool:
    return (a.robot, a.motion, a.keyframe_time_s, a.created) == (b.robot, b.motion, b.keyframe_time_s, b.created) \
        and all(np.array_equal(getattr(a, name), getattr(b, name)) for name in ("touch", "context", "delta"))


def test_meanings_taught_into_a_damaged_file_s_memory_store_are_imported_by_a_later_session(tmp_path, monkeypatch):
    import interpret.store_recovery

    path = tmp_path / "meanings.sqlite"
    damaged = damage_index(filled(path))

    def no_space(path):
        raise OSError(errno.ENOSPC, "No space left on device")

    monkeypatch.setattr(interpret.store_recovery, "recover", no_space)
    store, problem = MeaningStore.open_or_memory(path)
    assert not store.persistent
    store.register_robot("vision4g", ["hip", "knee"], ["a", "b", "c"])
    examples = [taught(k) for k in range(5)]
    for example in examples[:3]:
        store.add_example("ana", example)
    session = store.session.files
    assert len(session) == 1 and session[0].parent == tmp_path  # the data folder
    assert str(session[0]) in str(problem)  # the user is told where (the name was planned before the write)
    assert len(json.loads(session[0].read_text())["examples"]) == 3  # written as taught, before the close
    for example in examples[3:]:
        store.add_example("ana", example)
    store.add_example("ben", taught(9))
    store.close()
    assert path.read_bytes() == damaged  # the damaged file is never written

    ana, ben = store.session.files
    fresh = MeaningStore(tmp_path / "later" / "meanings.sqlite")
    assert fresh.import_user(ana) == ("ana", 5) and fresh.import_user(ben) == ("ben", 1)
    back = fresh.examples("ana")
    assert len(back) == 5 and all(same(a, b) for a, b in zip(back, examples, strict=True))
    assert same(fresh.examples("ben")[0], taught(9))
    assert fresh.robot_names("vision4g") == (["hip", "knee"], ["a", "b", "c"])
    fresh.close()


def test_only_what_is_taught_goes_to_the_session_file(tmp_path):
    (tmp_path / "meanings.sqlite").mkdir()  # a folder in place of the file
    store, problem = MeaningStore.open_or_memory(tmp_path / "meanings.sqlite")
    assert "is a folder" in str(problem) and "Import meanings" in str(problem)
    source = tmp_path / "other.json"
    with MeaningStore.in_memory() as other:
        other.add_example("ana", taught(1))
        other.export_user("ana", source)
    store.import_user(source)  # the file it came from has it
    assert store.session.files == [] and store.session.count() == 0
    store.add_example("ana", taught(2))
    (written,) = store.session.files
    assert [e["created"] for e in json.loads(written.read_text())["examples"]] == [1002.0]
    store.close()


def test_a_data_folder_that_refuses_the_file_sends_it_to_the_home_folder(tmp_path, monkeypatch):
    home = tmp_path / "home"
    home.mkdir()
    monkeypatch.setenv("HOME", str(home))
    (tmp_path / "meanings.sqlite").mkdir()
    store, _ = MeaningStore.open_or_memory(tmp_path / "meanings.sqlite")
    import interpret.store_session

    real = interpret.store_session.write_atomic

    def refusing(target, text):
        if target.parent == tmp_path:
            raise OSError(errno.EROFS, "Read-only file system")
        real(target, text)

    monkeypatch.setattr(interpret.store_session, "write_atomic", refusing)
    store.add_example("ana", taught(1))
    assert [p.parent for p in store.session.files] == [home] and str(home) in store.session.note()
    store.close()


def test_a_session_file_no_folder_takes_is_told_and_written_at_the_close(tmp_path, monkeypatch):
    (tmp_path / "meanings.sqlite").mkdir()
    store, _ = MeaningStore.open_or_memory(tmp_path / "meanings.sqlite")
    import interpret.store_session

    real = interpret.store_session.write_atomic

    def full(target, text):
        raise OSError(errno.ENOSPC, "No space left on device")

    monkeypatch.setattr(interpret.store_session, "write_atomic", full)
    store.add_example("ana", taught(1))  # taught all the same
    assert store.count("ana") == 1 and "No space left" in store.session.note()
    monkeypatch.setattr(interpret.store_session, "write_atomic", real)
    store.close()
    (written,) = store.session.files
    assert len(json.loads(written.read_text())["examples"]) == 1


def test_a_working_database_has_no_session_file(tmp_path):
    store, problem = MeaningStore.open_or_memory(tmp_path / "meanings.sqlite")
    assert problem is None and store.session is None
    store.add_example("ana", taught(1))
    store.close()
    assert not list(tmp_path.glob("*.session-*"))


@pytest.fixture(autouse=True)
def _home(tmp_path, monkeypatch):
    """No session file of a test reaches the real home folder."""
    if not (tmp_path / "home").exists():
        monkeypatch.setenv("HOME", str(tmp_path))
