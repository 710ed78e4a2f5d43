"""The meaning database under damage: an index that quick_check misses, a migration that fails
half-way, a disk that fills while meanings are taught.  Nothing stored is lost, nothing damaged is
written, and the user is told where things are."""

import errno
import sqlite3

import numpy as np
import pytest

import interpret.store_schema
from interpret.store import Example, MeaningStore, MeaningStoreDamaged, MeaningStoreError
from interpret.store_schema import SCHEMA_VERSION


def example(k: int, size: int = 2) -> Example:
    return Example(np.eye(3)[k % 3] * 0.5, np.zeros(size), np.full(2, 0.01 * k), "vision4g")


def filled(path, n=50):
    with MeaningStore(path) as store:
        for k in range(n):
            store.add_example("ana", example(k))
        store.add_example("ben", example(99))
    db = sqlite3.connect(path)
    db.execute("PRAGMA wal_checkpoint(TRUNCATE)")
    db.close()
    return path


def damage_index(path) -> bytes:
    """One byte of one entry of the examples index changed: quick_check passes, integrity_check
    finds the row missing from the index.  Returns the damaged bytes."""
    db = sqlite3.connect(path)
    root = db.execute("SELECT rootpage FROM sqlite_master WHERE name = 'examples_by_user_robot'").fetchone()[0]
    size = db.execute("PRAGMA page_size").fetchone()[0]
    db.close()
    data = bytearray(path.read_bytes())
    at = bytes(data[(root - 1) * size:root * size]).rfind(b"vision4g")
    data[(root - 1) * size + at + 7] ^= 0x01
    path.write_bytes(bytes(data))
    db = sqlite3.connect(path)
    assert db.execute("PRAGMA quick_check").fetchall() == [("ok",)]
    assert db.execute("PRAGMA integrity_check").fetchall() != [("ok",)]
    db.close()
    return bytes(data)


def test_an_index_damage_quick_check_misses_is_refused_and_never_written(tmp_path):
    path = tmp_path / "meanings.sqlite"
    damaged = damage_index(filled(path))
    with pytest.raises(MeaningStoreDamaged) as info:
        MeaningStore(path)
    assert "integrity_check" in str(info.value) and "missing from index" in str(info.value)
    assert "not modified" in str(info.value) and path.read_bytes() == damaged


def test_the_editor_recovers_a_damaged_file_into_a_new_one_and_keeps_the_damaged_one(tmp_path):
    path = tmp_path / "meanings.sqlite"
    damaged = damage_index(filled(path))
    store, problem = MeaningStore.open_or_memory(path)
    with store:
        assert store.persistent and problem is not None
        message = str(problem)
        assert "damaged" in message and "51 meanings of 2 users were recovered" in message
        kept = next(tmp_path.glob("meanings.sqlite.damaged-*[0-9]"))
        assert str(kept) in message and kept.read_bytes() == damaged
        assert store.count("ana") == 50 and store.count("ben") == 1
        assert len(store.arrays("ana", "vision4g", (3, 2, 2)).ids) == 50
        store.add_example("ana", example(7))  # written to the new, sound file
    db = sqlite3.connect(path)
    assert db.execute("PRAGMA integrity_check").fetchall() == [("ok",)]
    assert db.execute("SELECT count(*) FROM examples").fetchone()[0] == 52
    assert db.execute("PRAGMA user_version").fetchone()[0] == SCHEMA_VERSION
    db.close()
    with MeaningStore(path) as again:  # and it opens as a sound file from now on
        assert again.count("ana") == 51


def test_a_damaged_file_that_cannot_be_recovered_is_read_for_the_session_and_left_alone(tmp_path, monkeypatch):
    import interpret.store_recovery

    path = tmp_path / "meanings.sqlite"
    damaged = damage_index(filled(path))

    def no_space(path):
        raise OSError(errno.ENOSPC, "No space left on device")

    monkeypatch.setattr(interpret.store_recovery, "recover", no_space)
    store, problem = MeaningStore.open_or_memory(path)
    with store:
        assert not store.persistent and store.count("ana") == 50
        assert "No space left on device" in str(problem) and "export them" in str(problem)
    assert path.read_bytes() == damaged
    assert [file.name for file in tmp_path.iterdir() if "damaged" in file.name or "recover" in file.name] == []


def old_v2_file(path):
    db = sqlite3.connect(path)
    db.executescript("""
        CREATE TABLE users (id INTEGER PRIMARY KEY, name TEXT NOT NULL UNIQUE, created REAL NOT NULL);
        CREATE TABLE examples (id INTEGER PRIMARY KEY, user_id INTEGER NOT NULL REFERENCES users(id) ON DELETE
            CASCADE, robot TEXT NOT NULL, motion TEXT NOT NULL DEFAULT '', keyframe_time_s REAL, touch TEXT NOT NULL,
            context TEXT NOT NULL, delta TEXT NOT NULL, created REAL NOT NULL);
        CREATE INDEX examples_by_user_robot ON examples(user_id, robot);
        CREATE TABLE robots (name TEXT PRIMARY KEY, joints TEXT NOT NULL, sensors TEXT NOT NULL);
        INSERT INTO users VALUES (1, 'ana', 0);
        PRAGMA user_version = 2;
    """)
    db.executemany("INSERT INTO examples(user_id, robot, touch, context, delta, created) "
                   "VALUES (1, 'vision4g', ?, '[0, 0]', ?, 0)", [(f"[0.5, 0, {k / 100}]", f"[{k / 100}, 0]")
                                                                for k in range(20)])
    db.commit()
    db.close()
    return path


def dump(path):
    db = sqlite3.connect(path)
    try:
        return db.execute("PRAGMA user_version").fetchone()[0], list(db.iterdump())
    finally:
        db.close()


@pytest.mark.parametrize("failing_step", [4, 5, 6])
def test_a_migration_that_fails_half_way_leaves_the_file_as_it_was(tmp_path, monkeypatch, failing_step):
    path = old_v2_file(tmp_path / "meanings.sqlite")
    before = dump(path)
    real = interpret.store_schema._step

    def failing(db, target):
        real(db, target)
        if target == failing_step:  # its work done, not committed: the disk fills, the program dies
            raise sqlite3.OperationalError("database or disk is full")

    monkeypatch.setattr(interpret.store_schema, "_step", failing)
    with pytest.raises(MeaningStoreError, match="disk is full"):
        MeaningStore(path)
    assert dump(path) == before  # version 2, the JSON rows, no table of a later version
    monkeypatch.setattr(interpret.store_schema, "_step", real)
    with MeaningStore(path) as store:  # and it migrates when the disk has room again
        assert store.schema_version == SCHEMA_VERSION and len(store.examples("ana")) == 20


class FullDisk:
    """The store's connection, refusing every write with SQLite's disk-full error while ``full``."""

    def __init__(self, db):
        self.db, self.full = db, True

    def execute(self, sql, *args):
        if self.full and sql.lstrip().upper().startswith(("INSERT", "UPDATE", "DELETE")):
            raise sqlite3.OperationalError("database or disk is full")
        return self.db.execute(sql, *args)

    def __getattr__(self, name):
        return getattr(self.db, name)


@pytest.fixture
def folders(tmp_path, monkeypatch):
    """The database's folder and the two fallback folders (temporary, home) of the journal."""
    import tempfile

    out = {name: tmp_path / name for name in ("data", "tmp", "home")}
    for folder in out.values():
        folder.mkdir()
    monkeypatch.setattr(tempfile, "gettempdir", lambda: str(out["tmp"]))
    monkeypatch.setenv("HOME", str(out["home"]))
    return out


def full_folders(monkeypatch, *full):
    """Atomic writes into the folders ``full`` fail as on a full disk; returns the function that
    frees the space."""
    import interpret.meaning_files

    real = interpret.meaning_files.write_atomic

    def write_atomic(path, data):
        if any(path.parent == folder for folder in full):
            raise OSError(errno.ENOSPC, "No space left on device")
        return real(path, data)

    monkeypatch.setattr(interpret.meaning_files, "write_atomic", write_atomic)
    return lambda: monkeypatch.setattr(interpret.meaning_files, "write_atomic", real)


def test_meanings_kept_while_the_disk_is_full_survive_the_close_and_are_added_at_the_next_open(folders, monkeypatch):
    path = folders["data"] / "meanings.sqlite"
    free = full_folders(monkeypatch, folders["data"])  # the database's disk is full; /tmp is another
    store = MeaningStore(path)
    store._db = FullDisk(store._db)
    for k in range(3):
        with pytest.raises(MeaningStoreError, match="disk is full"):
            store.add_example("ana", example(k))
    with pytest.raises(MeaningStoreError, match="disk is full"):
        store.add_example("ben", example(5))
    assert len(store.pending) == 4 and len(store.journal) == 2
    assert all(file.parent == folders["tmp"] for file in store.journal)
    assert str(store.journal[0]) in store.pending_note()
    store._db = store._db.db
    store.close()  # closed while the disk is still full: the meanings are in the journal
    free()
    with MeaningStore(path) as again:  # space again
        assert again.count("ana") == 3 and again.count("ben") == 1
        assert sorted((user, count) for _, user, count in again.replayed) == [("ana", 3), ("ben", 1)]
        assert not any(list(folder.iterdir()) for name, folder in folders.items() if name != "data")
    with MeaningStore(path) as third:  # added once
        assert third.count("ana") == 3 and third.replayed == []


def test_the_journal_follows_the_pending_list_and_is_removed_once_stored(folders):
    path = folders["data"] / "meanings.sqlite"
    with MeaningStore(path) as store:
        store._db = FullDisk(store._db)
        with pytest.raises(MeaningStoreError):
            store.add_example("ana", example(1))
        (file,) = store.journal
        assert file.parent == folders["data"]  # beside the database, when its folder takes it
        store._db.full = False
        assert store.retry_pending() == 1
        assert store.journal == [] and not file.exists() and store.pending_note() == ""
        store._db = store._db.db


def test_no_folder_takes_the_journal_and_the_user_is_told(folders, monkeypatch):
    full_folders(monkeypatch, *folders.values())
    with MeaningStore(folders["data"] / "meanings.sqlite") as store:
        store._db = FullDisk(store._db)
        with pytest.raises(MeaningStoreError):
            store.add_example("ana", example(1))
        assert store.journal == [] and "No space left" in store.journal_problem
        assert "export them before closing" in store.pending_note()
        store._db = store._db.db


def test_the_editor_says_where_the_meanings_it_could_not_save_are(folders, monkeypatch, vision4g):
    from app.core.editor import Editor
    from robot.touch import TouchPattern

    free = full_folders(monkeypatch, folders["data"])
    path = folders["data"] / "meanings.sqlite"
    editor = Editor(vision4g, path, "ana")
    messages = []
    editor.teaching.message.connect(messages.append)
    editor.teaching.store._db = FullDisk(editor.teaching.store._db)
    intensities = np.zeros(vision4g.n_sensors)
    intensities[0] = 0.6
    editor.apply_touch(TouchPattern(intensities, 0.0, 0.3))
    editor.pedal_down()
    shown = editor.state.displayed_posture().copy()
    shown[0] += 0.2
    editor.state.set_posture_at_cursor(shown)
    editor.pedal_up()
    editor.close()
    (journal,) = editor.teaching.store.journal
    assert journal.parent == folders["tmp"]
    assert any("Meaning not saved" in m and str(journal) in m for m in messages)
    assert any("still not saved" in m and str(journal) in m for m in messages)  # said again at the close
    editor.teaching.store._db = editor.teaching.store._db.db
    editor.teaching.store.close()
    free()
    with MeaningStore(path) as store:
        assert store.count("ana") == 1 and not journal.exists()
