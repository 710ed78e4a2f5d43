"""The meaning database under faults: damaged, locked, read-only, misplaced, full; bad rows; old files."""

import json
import os
import pickle
import sqlite3
import stat
import tempfile
from pathlib import Path

import numpy as np
import pytest

from interpret.meaning_files import write_meanings
from interpret.store import SCHEMA_VERSION, Example, MeaningStore, MeaningStoreError, MeaningStoreReadOnly


def example(k=0.0, robot="vision4g"):
    return Example(np.array([0.5, 0.0, k]), np.array([0.1, 0.2]), np.array([k, -k]), robot, "walk", 1.5)


def filled(path, count=300):
    """A database with ``count`` of ana's examples (imported: one transaction, fast)."""
    source = path.with_name("source.json")
    write_meanings(source, "ana", [example(k / count) for k in range(count)], {})
    with MeaningStore(path) as store:
        store.import_user(source)
    source.unlink()
    return path


def old_v2_file(path, rows):
    """A version-2 file as the previous release wrote it: vectors as JSON text."""
    db = sqlite3.connect(path)
    db.executescript("""
        CREATE TABLE users (id INTEGER PRIMARY KEY, name TEXT NOT NULL UNIQUE, created REAL NOT NULL);
        CREATE TABLE examples (id INTEGER PRIMARY KEY, user_id INTEGER NOT NULL REFERENCES users(id)
            ON DELETE CASCADE, robot TEXT NOT NULL, motion TEXT NOT NULL DEFAULT '', keyframe_time_s REAL,
            touch TEXT NOT NULL, context TEXT NOT NULL, delta TEXT NOT NULL, created REAL NOT NULL);
        CREATE INDEX examples_by_user_robot ON examples(user_id, robot);
        CREATE TABLE robots (name TEXT PRIMARY KEY, joints TEXT NOT NULL, sensors TEXT NOT NULL);
        INSERT INTO users VALUES (1, 'ana', 0);
        PRAGMA user_version = 2;
    """)
    db.executemany("INSERT INTO examples(user_id, robot, motion, keyframe_time_s, touch, context, delta, created) "
                   "VALUES (1, 'vision4g', '', NULL, ?, ?, ?, 0)", rows)
    db.commit()
    db.close()
    return path


def test_garbage_after_page_2_is_reported_and_the_file_never_modified(tmp_path):
    path = filled(tmp_path / "meanings.sqlite")
    page = 4096
    data = bytearray(path.read_bytes())
    assert len(data) > 4 * page
    data[2 * page:] = np.random.default_rng(1).integers(0, 256, len(data) - 2 * page, dtype=np.uint8).tobytes()
    path.write_bytes(bytes(data))
    with pytest.raises(MeaningStoreError) as info:
        MeaningStore(path)
    message = str(info.value)
    assert "meanings.sqlite" in message and "damaged" in message and "not modified" in message
    assert path.read_bytes() == bytes(data)


@pytest.mark.parametrize("seed", range(6))
def test_random_byte_flips_give_a_clean_error_or_a_usable_store(tmp_path, seed):
    path = filled(tmp_path / "meanings.sqlite")
    rng = np.random.default_rng(seed)
    data = bytearray(path.read_bytes())
    for offset in rng.integers(100, len(data), 40):
        data[offset] ^= int(rng.integers(1, 256))
    path.write_bytes(bytes(data))
    try:
        store = MeaningStore(path)
    except MeaningStoreError as exc:
        assert "meanings.sqlite" in str(exc)
        assert path.read_bytes() == bytes(data)
        return
    with store:
        kept = store.examples("ana")
        assert len(kept) + len(store.last_skipped) <= 300
        store.arrays("ana", "vision4g")


def test_one_unreadable_row_is_skipped_and_reported(tmp_path):
    path = old_v2_file(tmp_path / "m.sqlite", [("[1]", "[0]", "[0.5]"), ("[1", "[0]", "[0.5]"),
                                              (b"\xff\xfe[1]", "[0]", "[0.5]"), ("[0.25]", "[0]", "[0.7]")])
    with MeaningStore(path) as store:
        assert store.schema_version == SCHEMA_VERSION
        got = store.examples("ana", "vision4g")
        assert [e.delta[0] for e in got] == pytest.approx([0.5, 0.7])
        assert [s.id for s in store.last_skipped] == [2, 3]
        loaded = store.arrays("ana", "vision4g")
        assert list(loaded.ids) == [1, 4] and [s.id for s in loaded.skipped] == [2, 3]
        assert store.count("ana") == 4  # the rows are still there, only unreadable


def test_old_json_rows_are_migrated_to_float64_blobs_in_one_go(tmp_path):
    rows = [(json.dumps([0.01 * k + 0.01, 1.0]), json.dumps([k]), json.dumps([0.25, -k / 3])) for k in range(50)]
    path = old_v2_file(tmp_path / "m.sqlite", rows)
    with MeaningStore(path) as store:
        kinds = store._db.execute("SELECT DISTINCT typeof(touch), typeof(context), typeof(delta) FROM examples")
        assert kinds.fetchall() == [("blob", "blob", "blob")]
        loaded = store.arrays("ana", "vision4g")
        assert loaded.touch.shape == (50, 2) and loaded.delta[7] == pytest.approx([0.25, -7 / 3], abs=0)


def test_locked_by_another_program(tmp_path):
    path = filled(tmp_path / "meanings.sqlite", 3)
    other = sqlite3.connect(path, isolation_level=None)
    other.execute("PRAGMA locking_mode = EXCLUSIVE")
    other.execute("BEGIN EXCLUSIVE")
    try:
        with pytest.raises(MeaningStoreError, match="locked by another program") as info:
            MeaningStore(path, busy_timeout_s=0.05)
        assert str(info.value).startswith(str(path))
        store, problem = MeaningStore.open_or_memory(path, busy_timeout_s=0.05)
        assert problem is not None and not store.persistent
        store.add_example("ana", example())  # the session goes on in memory
        assert store.count("ana") == 1
    finally:
        other.execute("ROLLBACK")
        other.close()


def test_a_folder_in_place_of_the_file(tmp_path):
    (tmp_path / "meanings.sqlite").mkdir()
    with pytest.raises(MeaningStoreError, match="is a folder"):
        MeaningStore(tmp_path / "meanings.sqlite")
    store, problem = MeaningStore.open_or_memory(tmp_path / "meanings.sqlite")
    assert "is a folder" in str(problem) and store.users() == []


def test_a_data_folder_that_cannot_be_made(tmp_path):
    (tmp_path / "plain-file").write_text("")
    with pytest.raises(MeaningStoreError, match="cannot create the data folder"):
        MeaningStore(tmp_path / "plain-file" / "touchmotion" / "meanings.sqlite")


def _unprivileged(function, *args):
    """``function(*args)`` without root's power to ignore permissions: as is for another user, in a
    child process switched to 'nobody' for root.  Returns its result or the exception it raised."""
    if os.geteuid() != 0:
        try:
            return function(*args)
        except Exception as exc:
            return exc
    read_end, write_end = os.pipe()
    pid = os.fork()
    if pid == 0:  # the child: drop root, run, send the outcome back, leave without cleanup
        try:
            os.setgid(65534)
            os.setuid(65534)
            try:
                outcome = function(*args)
            except Exception as exc:
                outcome = exc
            payload = pickle.dumps(outcome)
        except BaseException as exc:
            payload = pickle.dumps(RuntimeError(repr(exc)))
        os.write(write_end, payload)
        os._exit(0)
    os.close(write_end)
    with os.fdopen(read_end, "rb") as pipe:
        payload = pipe.read()
    os.waitpid(pid, 0)
    return pickle.loads(payload)


@pytest.fixture
def shared_dir():
    """A folder other users can enter (pytest's tmp_path is private to its owner)."""
    folder = Path(tempfile.mkdtemp(prefix="touchmotion-test-"))
    folder.chmod(0o755)
    yield folder
    for path in sorted(folder.rglob("*"), reverse=True):
        path.chmod(0o700)
    for path in sorted(folder.rglob("*"), reverse=True):
        path.rmdir() if path.is_dir() else path.unlink()
    folder.rmdir()


def _open_and_describe(path):
    store, problem = MeaningStore.open_or_memory(path)
    with store:
        return type(problem).__name__, str(problem), store.persistent, store.count("ana")


def test_a_read_only_file_is_reported_and_its_meanings_kept_for_the_session(shared_dir):
    path = filled(shared_dir / "meanings.sqlite", 5)
    path.chmod(0o444)
    before = path.read_bytes()
    kind, message, persistent, count = _unprivileged(_open_and_describe, path)
    assert kind == MeaningStoreReadOnly.__name__ and "read-only" in message and str(path) in message
    assert not persistent and count == 5
    assert path.read_bytes() == before


def test_a_missing_data_folder_under_an_unwritable_parent(shared_dir):
    parent = shared_dir / "locked"
    parent.mkdir()
    parent.chmod(stat.S_IRUSR | stat.S_IXUSR | stat.S_IRGRP | stat.S_IXGRP | stat.S_IROTH | stat.S_IXOTH)
    kind, message, persistent, count = _unprivileged(_open_and_describe, parent / "touchmotion" / "meanings.sqlite")
    assert kind == "MeaningStoreError" and "cannot create the data folder" in message
    assert not persistent and count == 0


def test_a_full_disk_keeps_the_meaning_pending_and_the_store_usable(tmp_path):
    path = tmp_path / "meanings.sqlite"
    with MeaningStore(path) as store:
        store.add_example("ana", example(0.1))
        pages = store._db.execute("PRAGMA page_count").fetchone()[0]
        store._db.execute(f"PRAGMA max_page_count = {pages}")  # the file cannot grow: SQLITE_FULL
        big = Example(np.zeros(2), np.zeros(20000), np.zeros(2), "vision4g")  # larger than the free pages
        with pytest.raises(MeaningStoreError, match="disk is full") as info:
            store.add_example("ana", big)
        assert "saving a meaning" in str(info.value) and "meanings.sqlite" in str(info.value)
        with pytest.raises(MeaningStoreError, match="disk is full"):
            store.add_example("ben", big)
        assert [user for user, _ in store.pending] == ["ana", "ben"]
        assert store.count("ana") == 1 and store.users() == ["ana"]  # still readable, nothing half-written
        with pytest.raises(MeaningStoreError, match="disk is full"):
            store.retry_pending()
        assert len(store.pending) == 2
        assert store.export_pending(tmp_path / "pending.json") == 2
        store._db.execute("PRAGMA max_page_count = 1073741823")  # space again
        assert store.retry_pending() == 2 and store.pending == []
        assert store.count("ana") == 2 and store.count("ben") == 1
    with MeaningStore(tmp_path / "other.sqlite") as other:
        assert other.import_user(tmp_path / "pending.json") == ("ana", 2)


def test_arrays_loads_in_chunks_with_progress(tmp_path, monkeypatch):
    import interpret.store

    monkeypatch.setattr(interpret.store, "LOAD_CHUNK_ROWS", 7)
    path = tmp_path / "m.sqlite"
    with MeaningStore(path) as store:
        for k in range(20):
            store.add_example("ana", example(k / 20))
        store.add_example("ana", Example(np.zeros(4), np.zeros(2), np.zeros(2), "vision4g"))  # another robot size
        store.add_example("ana", example(1.0, robot="neony"))
        store._db.execute("UPDATE examples SET delta = ? WHERE id = 3", (np.array([np.nan, 0]).tobytes(),))
        calls = []
        loaded = store.arrays("ana", "vision4g", progress=lambda done, total: calls.append((done, total)))
    assert calls == [(7, 21), (14, 21), (20, 21), (21, 21)]  # chunks of 7, then the misfit row
    assert loaded.touch.shape == (19, 3) and loaded.context.shape == (19, 2) and loaded.delta.shape == (19, 2)
    assert [s.id for s in loaded.skipped] == [3, 21]
    assert "NaN" in loaded.skipped[0].reason and "expected 3 values, found 4" in loaded.skipped[1].reason
    assert loaded.delta[:, 0] == pytest.approx([k / 20 for k in range(20) if k != 2])
    assert loaded.ids[0] == 1 and 3 not in loaded.ids


def test_a_stored_row_of_implausible_numbers_is_skipped_and_named(tmp_path):
    with MeaningStore(tmp_path / "m.sqlite") as store:
        for k in range(3):
            store.add_example("ana", example(k / 10))
        store._db.execute("UPDATE examples SET context = ? WHERE id = 2", (np.array([1e150, 0]).tobytes(),))
        loaded = store.arrays("ana", "vision4g")
    assert list(loaded.ids) == [1, 3] and [s.id for s in loaded.skipped] == [2]
    assert "implausible" in loaded.skipped[0].reason and "radians" in loaded.skipped[0].reason
    with pytest.raises(ValueError, match=r"example\.delta: expected angles in radians .* found 1e\+03"):
        Example(np.ones(1), np.zeros(2), np.array([0.0, -1000.0]))


def test_arrays_of_an_unknown_user_are_empty(tmp_path):
    with MeaningStore(tmp_path / "m.sqlite") as store:
        loaded = store.arrays("nobody", "vision4g", sizes=(3, 2, 2))
    assert loaded.touch.shape == (0, 3) and loaded.skipped == []


def test_a_sound_file_is_written_only_after_the_read_only_check(tmp_path, monkeypatch):
    path = filled(tmp_path / "meanings.sqlite", 2)
    order = []
    connect = MeaningStore._connect_path

    def spy(target, mode, timeout):
        order.append(mode)
        return connect(target, mode, timeout)

    monkeypatch.setattr(MeaningStore, "_connect_path", staticmethod(spy))
    MeaningStore(path).close()
    assert order == ["ro", "rwc"]


def test_arrays_skip_touches_the_interpreter_cannot_use(tmp_path):
    with MeaningStore(tmp_path / "m.sqlite") as store:
        store.add_example("ana", example(0.2))
        store.add_example("ana", Example(np.zeros(3), np.zeros(2), np.zeros(2), "vision4g"))  # nothing pressed
        store.add_example("ana", Example(np.array([2.0, 0, 0]), np.zeros(2), np.zeros(2), "vision4g"))
        loaded = store.arrays("ana", "vision4g")
    assert list(loaded.ids) == [1] and [s.id for s in loaded.skipped] == [2, 3]


GOOD_ITEM = {"touch": [0.5], "context": [0.0], "delta": [0.1]}
BAD_IMPORTS = {  # name: (file name, text, what the message names)
    "a string version": ("v.json", json.dumps({"format": "touchmotion.meanings", "version": "2"}), "version"),
    "deep nesting": ("deep.json", '{"format": "touchmotion.meanings", "examples": ' + "[" * 50_000, "nested"),
    "an integer of 5000 digits": ("digits.json", '{"format": "touchmotion.meanings", "version": 1' + "0" * 5000 + "}",
                                  "line 1"),
    "robots as a list": ("robots.json", json.dumps({"format": "touchmotion.meanings", "robots": ["vision4g"]}),
                         "robots"),
    "examples as an object": ("obj.json", json.dumps({"format": "touchmotion.meanings", "examples": {"a": 1}}),
                              "line 1"),
    "a huge integer in a vector": ("big.json", json.dumps({"format": "touchmotion.meanings",
                                                          "examples": [{**GOOD_ITEM, "touch": [10**400]}]}),
                                   "examples[0].touch"),
    "a nested vector": ("nested.json", json.dumps({"format": "touchmotion.meanings",
                                                   "examples": [{**GOOD_ITEM, "delta": [[1], [2]]}]}),
                        "examples[0].delta"),
    "NaN keyframe time": ("nan.json", json.dumps({"format": "touchmotion.meanings",
                                                  "examples": [{**GOOD_ITEM, "keyframe_time_s": float("nan")}]}),
                          "examples[0].keyframe_time_s"),
    "a posture change of 1e300 rad": ("huge.json", json.dumps({"format": "touchmotion.meanings",
                                                               "examples": [{**GOOD_ITEM, "delta": [1e300]}]}),
                                      "examples[0].delta"),
    "a CSV context of 1e6 rad": ("huge.csv", "robot,touch,context,delta\nv,[1],[1e6],[0]\n", "line 2.context"),
    "a user that is not a name": ("user.json", json.dumps({"format": "touchmotion.meanings", "user": [1]}), "user"),
    "a CSV field over the limit": ("field.csv", "robot,touch,context,delta\nv," + "1" * 200_000 + ",[0],[0]\n",
                                   "line 2"),
    "a CSV vector nested too deeply": ("deep.csv", "robot,touch,context,delta\nv," + "[" * 5000 + ",[0],[0]\n",
                                       "line 2.touch"),
    "a CSV created of 1e999": ("late.csv", "robot,created,touch,context,delta\nv,1e999,[1],[0],[0]\n",
                               "line 2.created"),
    "not UTF-8": ("latin.json", b'{"format": "touchmotion.meanings", "user": "J\xf6rg"}', "UTF-8"),
    "a folder": ("folder.json", None, "cannot be read"),
}


@pytest.mark.parametrize("case", BAD_IMPORTS)
def test_a_bad_import_file_raises_the_store_error_only(case, tmp_path):
    name, text, where = BAD_IMPORTS[case]
    path = tmp_path / name
    if text is None:
        path.mkdir()
    elif isinstance(text, bytes):
        path.write_bytes(text)
    else:
        path.write_text(text)
    with MeaningStore(tmp_path / "m.sqlite") as store:
        with pytest.raises(MeaningStoreError) as info:
            store.import_user(path, "zoe")
        assert str(info.value).startswith(f"{path}: ") and where in str(info.value)
        assert store.users() == [] and store._db.execute("SELECT count(*) FROM examples").fetchone()[0] == 0


def test_a_large_import_streams(tmp_path, monkeypatch):
    """The JSON reader works in pieces: a file read 64 characters at a time imports the same."""
    import interpret.meaning_files as files

    monkeypatch.setattr(files._JsonStream, "CHUNK", 64)
    examples = [example(k / 40) for k in range(40)]
    write_meanings(tmp_path / "ana.json", "ana", examples, {"vision4g": (["a", "b"], ["s0", "s1", "s2"])})
    text = (tmp_path / "ana.json").read_text().replace(", ", ",\n  ")  # another layout, same document
    (tmp_path / "ana.json").write_text(text)
    with MeaningStore(tmp_path / "m.sqlite") as store:
        assert store.import_user(tmp_path / "ana.json") == ("ana", 40)
        assert [e.delta[0] for e in store.examples("ana")] == pytest.approx([k / 40 for k in range(40)])
        assert store.robot_names("vision4g") == (["a", "b"], ["s0", "s1", "s2"])
        (tmp_path / "cut.json").write_text(text[:-40])
        with pytest.raises(MeaningStoreError, match=r"cut.json: line \d+ column \d+: not valid JSON"):
            store.import_user(tmp_path / "cut.json", "cut")
        assert store.users() == ["ana"]


def test_touches_are_stored_sparse_and_old_dense_rows_still_load_exactly(tmp_path):
    """Version 4 stores a touch's pressed sensors only; a version-3 file's dense touches are
    converted when it is opened, and a dense row written by an older program still loads."""
    rng = np.random.default_rng(3)
    touches = np.zeros((40, 30))
    for row in touches:
        row[rng.choice(30, 2, replace=False)] = rng.uniform(0.05, 1.0, 2)
    contexts, deltas = rng.normal(size=(40, 4)), rng.normal(size=(40, 2))
    path = old_v2_file(tmp_path / "m.sqlite", [(json.dumps(t.tolist()), json.dumps(c.tolist()), json.dumps(d.tolist()))
                                               for t, c, d in zip(touches, contexts, deltas, strict=True)])
    with MeaningStore(path) as store:
        assert store.schema_version == SCHEMA_VERSION
        lengths = {n for (n,) in store._db.execute("SELECT length(touch) FROM examples")}
        assert lengths == {3 + 2 * 10}  # two pressed sensors of 30: 23 bytes, not 240
        dense = store._db.execute("SELECT id FROM examples ORDER BY id LIMIT 1").fetchone()[0]
        store._db.execute("UPDATE examples SET touch = ? WHERE id = ?", (touches[0].astype("<f8").tobytes(), dense))
        loaded = store.arrays("ana", "vision4g")
        assert not loaded.skipped
        assert np.array_equal(loaded.touch, touches) and np.array_equal(loaded.context, contexts)
        assert np.array_equal(store.examples("ana")[5].touch, touches[5])


def test_a_damaged_sparse_touch_skips_only_its_row(tmp_path):
    with MeaningStore(tmp_path / "m.sqlite") as store:
        for k in range(4):
            store.add_example("ana", example(0.1 * (k + 1)))
        first = store._db.execute("SELECT touch FROM examples ORDER BY id LIMIT 1").fetchone()[0]
        n = int.from_bytes(first[1:3], "little")
        pair = np.zeros(2, [("sensor", "<u2"), ("value", "<f8")])
        pair["sensor"], pair["value"] = [1, 1], [0.5, 0.5]  # the same sensor twice
        store._db.execute("UPDATE examples SET touch = ? WHERE id = 2", (first[:3] + pair.tobytes(),))
        pair["sensor"] = [0, n]  # a sensor beyond the count
        store._db.execute("UPDATE examples SET touch = ? WHERE id = 3", (first[:3] + pair.tobytes(),))
        store._db.execute("UPDATE examples SET touch = ? WHERE id = 4", (first[:3] + b"\x00",))  # cut short
        loaded = store.arrays("ana", "vision4g")
        assert list(loaded.ids) == [1]
        assert {row.id: row.reason.startswith("touch:") for row in loaded.skipped} == \
            {2: True, 3: True, 4: True}
        assert [e.id for e in store.examples("ana")] == [1] and len(store.last_skipped) == 3
