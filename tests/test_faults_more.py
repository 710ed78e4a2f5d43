"""Faults and bad input found by a second hostile pass: each test failed before its fix."""

import os

import numpy as np
import pytest

from interpret.methods import METHODS, make


@pytest.mark.parametrize("name", list(METHODS))
def test_an_empty_batch_teaches_nothing_and_breaks_nothing(name):
    interpreter = make(name, 3, 2)
    interpreter.teach_many(np.zeros((0, 3)), np.zeros((0, 4)), np.zeros((0, 2)))
    assert interpreter.n_examples == 0
    interpreter.teach(np.array([0.5, 0.0, 0.0]), np.zeros(4), np.array([0.1, 0.2]))
    interpreter.teach_many(np.zeros((0, 3)), np.zeros((0, 4)), np.zeros((0, 2)))
    assert interpreter.n_examples == 1
    assert np.all(np.isfinite(interpreter.interpret(np.array([0.5, 0.0, 0.0]), np.zeros(4))))


def test_the_kernel_of_many_light_presses_is_the_formula_not_nan():
    """140 sensors pressed at 0.004: their product (1e-336) underflows to 0, the ratio of products
    gave 0 / 0; the formula's product of ratios is finite."""
    from interpret.kernel import predict

    rng = np.random.default_rng(7)
    n, m = 140, 2
    touches = np.zeros((3, n))
    touches[0] = 0.004  # all sensors, lightly (a robot lying on its skin)
    touches[1, :70] = 0.003
    touches[2, 5] = 0.5
    contexts, deltas = rng.normal(size=(3, m + 2)), rng.normal(size=(3, m))
    kernel = make("kernel", n, m)
    kernel.teach_many(touches, contexts, deltas)
    spread = contexts.std(axis=0)
    for query in (np.full(n, 0.004), np.full(n, 0.005), touches[1] + (touches[1] == 0) * 0.01):
        context = rng.normal(size=m + 2)
        expected = predict(query, context / spread, touches, contexts / spread, deltas)
        assert np.all(np.isfinite(expected))
        assert kernel.interpret(query, context) == pytest.approx(expected, rel=1e-9)


@pytest.mark.parametrize("mirror", [False, True])
def test_taught_one_by_one_or_loaded_in_one_batch_the_answers_are_the_same(mirror):
    """Two overlapping sets, equally taught, both fit the touch: which one answers was decided by
    the order the sets were numbered in, which differs between teaching one by one (the session)
    and one batch (the next start, from the store), so a restart changed the answers."""
    options = {"mirror": (np.array([0, 1, 2, 4, 3]), np.array([0, 1]), np.array([1.0, 1.0]))} if mirror else {}
    touches = np.array([[0, 0.6, 0.6, 0, 0], [0.6, 0.6, 0, 0, 0]])  # {1, 2} taught first, then {0, 1}
    contexts, deltas = np.zeros((2, 4)), np.array([[0.3, 0.0], [0.0, -0.2]])
    one_by_one, batch = make("default", 5, 2, **options), make("default", 5, 2, **options)
    for touch, context, delta in zip(touches, contexts, deltas, strict=True):
        one_by_one.teach(touch, context, delta)
    batch.teach_many(touches, contexts, deltas)
    query = np.array([0.6, 0.6, 0.6, 0, 0])
    assert one_by_one.interpret(query, np.zeros(4)) == pytest.approx(batch.interpret(query, np.zeros(4)))
    assert one_by_one.confidence(query, np.zeros(4)) == pytest.approx(batch.confidence(query, np.zeros(4)))


def test_the_symmetry_a_batch_measures_is_the_one_teaching_one_by_one_measured():
    """A batch compared each example with the other side's examples taught after it too, so the
    store's load at the next start counted each pair twice and could switch the mirror off."""
    mirror = (np.array([1, 0]), np.array([0, 1]), np.array([1.0, 1.0]))
    touches = np.array([[0.5, 0.0], [0.0, 0.5]])  # one face, then its mirror image
    deltas = np.array([[1.0, 0.0], [-0.4, np.sqrt(1 - 0.16)]])  # mirror images disagree a little (cosine -0.4)
    one_by_one, batch = make("default", 2, 2, mirror=mirror), make("default", 2, 2, mirror=mirror)
    for touch, delta in zip(touches, deltas, strict=True):
        one_by_one.teach(touch, np.zeros(4), delta)
    batch.teach_many(touches, np.zeros((2, 4)), deltas)
    assert one_by_one.symmetric == batch.symmetric
    for touch in touches:
        assert one_by_one.interpret(touch, np.zeros(4)) == pytest.approx(batch.interpret(touch, np.zeros(4)))


def _example(k):
    from interpret.store import Example

    return Example(np.array([0.5, 0.0, 0.2]), np.array([0.1, 0.001 * k]), np.array([0.01 * k, 0.0]), "vision4g")


@pytest.mark.parametrize("how", ["replaced", "deleted"])
def test_a_database_replaced_or_deleted_while_open_is_told_and_never_written(tmp_path, how):
    """Another program (a sync tool, a restore) renames a file over the open database, or deletes
    it: the store went on writing to the old file (lost at exit) beside the new file's journal names,
    and its loader opened the new file and read it with the old write-ahead log (wrong rows) and
    wrote a pack into it."""
    from interpret.store import MeaningStore, MeaningStoreError

    path, other = tmp_path / "meanings.sqlite", tmp_path / "backup.sqlite"
    with MeaningStore(other) as backup:
        backup.add_example("ana", _example(99))
    backup_bytes = other.read_bytes()
    from interpret.meaning_files import write_meanings

    write_meanings(tmp_path / "ana.json", "ana", [_example(k) for k in range(1100)], {})  # a pack's worth
    store = MeaningStore(path)
    store.import_user(tmp_path / "ana.json")
    if how == "replaced":
        os.replace(other, path)
    else:
        path.unlink()
    with pytest.raises(MeaningStoreError, match="while it was open"):
        store.add_example("ana", _example(2000))
    assert len(store.pending) == 1  # kept for retry or export
    with pytest.raises(MeaningStoreError, match="while it was open"):
        store.arrays("ana", "vision4g", (3, 2, 2))
    assert store.export_pending(tmp_path / "kept.json") == 1
    store.close()
    with MeaningStore(store.kept) as kept:  # what the open file held is not lost with it
        assert kept.count("ana") == 1100
    if how == "replaced":
        assert path.read_bytes() == backup_bytes  # the new file is not touched
        with MeaningStore(path) as reopened:  # the meaning taught after the replacement, kept in the pending
            assert reopened.count("ana") == 2  # journal, is added to the file now in place: taught, never lost


def _loaders():
    """(name, what the loader is given, the clean error it may raise) for every file loader."""
    from app.core.session_log import read_session
    from interpret.store import MeaningStore, MeaningStoreError
    from robot.description import read_sidecar
    from robot.errors import InputError, MotionFileError, RobotDescriptionError
    from robot.formats.motion_io import load_motion
    from robot.model import load_robot
    from robot.motion_graph import load_graph
    from robot.recording import Recording
    from robot.skin import Calibration

    return [
        ("motion.json", lambda p: load_motion(p), MotionFileError),
        ("motion.motion", lambda p: load_motion(p), MotionFileError),
        ("motion.csv", lambda p: load_motion(p), MotionFileError),
        ("walk.cpg.json", lambda p: load_motion(p), MotionFileError),
        ("session.jsonl", read_session, InputError),
        ("robot.toml", read_sidecar, RobotDescriptionError),
        ("robot.xml", load_robot, RobotDescriptionError),
        ("skin.json", lambda p: Calibration.load(p, 4), InputError),
        ("run.json", Recording.load, InputError),
        ("meanings.json", lambda p: MeaningStore.in_memory().import_user(p), MeaningStoreError),
        ("meanings.csv", lambda p: MeaningStore.in_memory().import_user(p), MeaningStoreError),
        ("meanings.sqlite", MeaningStore, MeaningStoreError),
        ("walk.graph.json", load_graph, InputError),
    ]


@pytest.mark.parametrize("index", range(13))
def test_a_pipe_in_place_of_a_file_is_refused_at_once(tmp_path, index):
    """A FIFO (or a device: /dev/zero) where a file is expected: every loader blocked for ever on
    the open, or read without end until memory ran out (MemoryError)."""
    import threading

    name, load, error = _loaders()[index]
    fifo = tmp_path / name
    os.mkfifo(fifo)
    outcome = []

    def run():
        try:
            load(fifo)
            outcome.append("loaded")
        except error as exc:
            outcome.append(str(exc))
        except Exception as exc:
            outcome.append(f"{type(exc).__name__}: {exc}")

    worker = threading.Thread(target=run, daemon=True)
    worker.start()
    worker.join(5)
    if worker.is_alive():  # release the blocked open, then fail
        os.close(os.open(fifo, os.O_WRONLY | os.O_NONBLOCK))
        worker.join(10)
        pytest.fail(f"{name}: the loader waited on the pipe")
    assert len(outcome) == 1 and "not a regular file" in outcome[0], outcome


def test_saving_over_a_pipe_or_a_device_refuses_and_leaves_it_in_place(tmp_path, capsys):
    """``convert walk.json /dev/full`` (run as root) replaced the device node by a regular file;
    a FIFO given as the output was replaced the same way."""
    import stat

    from app.cli.main import main
    from conftest import MOTIONS
    from robot.formats.atomic import write_atomic

    fifo = tmp_path / "out.json"
    os.mkfifo(fifo)
    with pytest.raises(OSError, match="not a regular file"):
        write_atomic(fifo, "{}")
    assert main(["convert", str(MOTIONS / "kick.json"), str(fifo)]) == 2
    assert "not a regular file" in capsys.readouterr().err
    assert stat.S_ISFIFO(os.stat(fifo).st_mode)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out.json"]  # no temporary file left


@pytest.mark.parametrize("digits", [320, 400])
def test_the_emulator_answers_an_error_to_a_duration_beyond_the_float_range(digits):
    """``RS 1000…0 <angles>;``: the duration in ms divided by 1000 raised OverflowError out of
    ``answer``, which ended the emulator's serving thread: silent for good."""
    from robot.emulators.pty_robot import EmulatedRobot
    from robot.model import load_robot

    robot = load_robot("neony")
    emulator = EmulatedRobot(robot)
    angles = b" ".join([b"0"] * robot.n_joints)
    for duration in (b"1" + b"0" * digits, b"-9" + b"9" * digits):
        reply, _ = emulator.answer(b"RS " + duration + b" " + angles, 1.0)  # as the reader cuts it
        assert reply.startswith(b"E")
    reply, _ = emulator.answer(b"RS 500 " + angles, 1.0)
    assert reply == b"OK;"


def test_a_full_disk_during_a_migration_is_reported_as_a_full_disk():
    """A disk that fills while a new or old file is brought to the current schema: SQLite rolls
    the transaction back itself, so the ROLLBACK that followed raised "cannot rollback - no
    transaction is active", and that replaced the disk-full error in the message the user saw."""
    import sqlite3

    from interpret.store_schema import migrate

    class FullAtCommit:  # what SQLite does when the commit's write fails: rolls back, says why
        def __init__(self):
            self.db = sqlite3.connect(":memory:", isolation_level=None)

        def execute(self, sql, *args):
            if sql == "COMMIT":
                self.db.execute("ROLLBACK")
                raise sqlite3.OperationalError("database or disk is full")
            return self.db.execute(sql, *args)

    with pytest.raises(sqlite3.OperationalError, match="disk is full"):
        migrate(FullAtCommit(), 0)


def _packed_store(tmp_path):
    """A database of 1100 examples of ana's whose loader has written a pack, and what it loads."""
    from interpret.meaning_files import write_meanings
    from interpret.store import MeaningStore

    path = tmp_path / "meanings.sqlite"
    write_meanings(tmp_path / "ana.json", "ana", [_example(k) for k in range(1100)], {})
    with MeaningStore(path) as store:
        store.import_user(tmp_path / "ana.json")
        loaded = store.arrays("ana", "vision4g", (3, 2, 2))
        with store._sql("checking") as db:
            assert db.execute("SELECT count(*) FROM example_packs").fetchone()[0] == 1
    return path, loaded


def _damage_pack(path, column, value):
    import sqlite3

    db = sqlite3.connect(path, isolation_level=None)
    db.execute(f"UPDATE example_packs SET {column} = ?", (value,))
    db.close()


@pytest.mark.parametrize("skipped", ["[" * 50000, '[[1e400, "x"]]'])
def test_a_damaged_pack_list_of_skipped_rows_falls_back_to_the_rows(tmp_path, skipped):
    """The pack's list of skipped rows nested too deeply (RecursionError) or holding a row id of
    1e400 (OverflowError) escaped the loader: the user could not be loaded at all."""
    from interpret.store import MeaningStore

    path, loaded = _packed_store(tmp_path)
    _damage_pack(path, "skipped", skipped)
    with MeaningStore(path) as store:
        again = store.arrays("ana", "vision4g", (3, 2, 2))
    assert np.array_equal(again.ids, loaded.ids) and np.array_equal(again.delta, loaded.delta)


def test_a_pack_with_a_changed_value_is_not_used(tmp_path):
    """One byte of a pack's contexts and changes flipped (the disk, another program): the loader
    checked the lengths, the sensors and that values are finite, so it loaded a different,
    finite, wrong meaning; the rows, the truth, were never read."""
    import sqlite3

    from interpret.store import MeaningStore

    path, loaded = _packed_store(tmp_path)
    db = sqlite3.connect(path, isolation_level=None)
    vectors = bytearray(db.execute("SELECT vectors FROM example_packs").fetchone()[0])
    db.close()
    vectors[8 * 5 + 7] ^= 0x01  # the sign-and-exponent byte of one value: still finite, now wrong
    _damage_pack(path, "vectors", bytes(vectors))
    with MeaningStore(path) as store:
        again = store.arrays("ana", "vision4g", (3, 2, 2))
    assert np.array_equal(again.context, loaded.context) and np.array_equal(again.delta, loaded.delta)


def _damaged_session(tmp_path, change):
    """The shipped direct-teacher session with ``change(events)`` applied, written as JSONL."""
    import json

    from conftest import ROOT

    lines = (ROOT / "resources" / "sessions" / "direct-teacher.jsonl").read_text().splitlines()[:40]
    events = [json.loads(line) for line in lines]
    change(events)
    path = tmp_path / "damaged.jsonl"
    path.write_text("".join(json.dumps(event) + "\n" for event in events))
    return path


def _taught(events):
    return next(e for e in events if e["type"] == "taught")


@pytest.mark.parametrize("change, where", [
    (lambda events: _taught(events).pop("delta"), "line 7"),
    (lambda events: _taught(events).update(delta={"neck": 0.1}), "line 7"),
    (lambda events: _taught(events).update(touch=[0.5]), "line 7"),
    (lambda events: next(e for e in events if e["type"] == "touch").update(cursor_s=10**400), "cursor_s"),
    (lambda events: events[0].update(method=["default"]), "line 1: method"),
])
def test_a_damaged_session_replays_to_a_clear_error(tmp_path, vision4g, change, where):
    """Found by mutating the shipped sessions (150 inputs, 3 tracebacks): a taught event without its
    change or with a change that is not numbers (KeyError, TypeError when the result is compared), a
    number beyond the float range (OverflowError), a method that is not a name (TypeError)."""
    from app.core.session_log import Replayer, read_session
    from robot.errors import InputError

    path = _damaged_session(tmp_path, change)
    with pytest.raises(InputError, match=where):
        Replayer(read_session(path), vision4g, path).run()


def _analysed_examples(path):
    from app.cli.analyze import load_users
    from robot.errors import InputError

    try:
        _, users = load_users([str(path)], "vision4g", None)
    except InputError as exc:  # sent back as text: an InputError is not rebuilt from a pickle
        return f"{type(exc).__name__}: {exc}"
    return sum(len(data.examples) for data in users.values())


def _meanings_of_both_sizes(path):
    """ana's database: 4 examples that fit vision4g (138 sensors, 22 joints), 3 that do not."""
    from interpret.meaning_files import write_meanings
    from interpret.store import Example, MeaningStore

    fitting = [Example(np.eye(138)[k] * 0.5, np.zeros(24), np.full(22, 0.01 * k), "vision4g") for k in range(4)]
    source = path.with_name("ana.json")
    write_meanings(source, "ana", fitting + [_example(k) for k in range(3)], {})
    with MeaningStore(path) as store:
        store.import_user(source)
    source.unlink()
    return path


def test_analyze_leaves_out_meanings_that_do_not_fit_the_robot(tmp_path):
    """A database of examples of another size (an older description of the robot): analyze
    ended in a traceback (ValueError: cannot reshape array of size 3 into shape (1,138))."""
    assert _analysed_examples(_meanings_of_both_sizes(tmp_path / "meanings.sqlite")) == 4


def test_analyze_reads_a_read_only_meaning_database():
    """``analyze meanings.sqlite`` only reads, yet a read-only file (a shared folder, a CD, chmod
    444) ended in exit 2: "the file or its folder is read-only"."""
    import importlib
    import tempfile
    from pathlib import Path

    from test_store_faults import _unprivileged

    for module in ("app.cli.analyze", "app.core.session_log"):  # now: the unprivileged child cannot read them
        importlib.import_module(module)

    folder = Path(tempfile.mkdtemp(prefix="touchmotion-test-"))
    folder.chmod(0o755)
    try:
        path = _meanings_of_both_sizes(folder / "meanings.sqlite")
        path.chmod(0o444)
        before = path.read_bytes()
        outcome = _unprivileged(_analysed_examples, path)
        assert outcome == 4, outcome
        assert path.read_bytes() == before
    finally:
        for item in folder.iterdir():
            item.unlink()
        folder.rmdir()


def test_analyze_does_not_write_to_a_writable_meaning_database(tmp_path):
    """It only reads: it used to open the file as the editor does, migrating an older one and
    switching it to WAL (a file written, a -wal beside it)."""
    import sqlite3

    path = _meanings_of_both_sizes(tmp_path / "meanings.sqlite")
    db = sqlite3.connect(path)
    db.execute("PRAGMA journal_mode = DELETE")  # as a file from elsewhere may be
    db.close()
    before = path.read_bytes()
    assert _analysed_examples(path) == 4
    assert path.read_bytes() == before
    assert sorted(p.name for p in tmp_path.iterdir()) == ["meanings.sqlite"]


@pytest.mark.parametrize("args", [
    ["experiment", "chemotaxis", "--runs", "1", "--duration", "inf"],
    ["experiment", "chemotaxis", "--runs", "1", "--duration", "1e300"],
    ["simulate", "MOTION", "--duration", "1e300"],
    ["experiment", "robust", "--motion", "MOTION", "--runs", "1", "--duration", "1e300"],
    ["experiment", "robust", "--motion", "MOTION", "--runs", "1", "--graph-duration", "inf"],
    ["experiment", "cpg-ga", "--trial-seconds", "1e300"],
    ["experiment", "cpg-touch", "--check-seconds", "1e300"],
])
def test_a_simulated_duration_beyond_what_can_be_run_is_refused(args, capsys):
    """``--duration inf`` passed the "positive number" check, and 1e300 s was accepted: both ended
    in MemoryError after allocating the run's control ticks."""
    from app.cli.main import main
    from conftest import MOTIONS

    args = [str(MOTIONS / "kick.json") if a == "MOTION" else a for a in args]
    try:
        status = main(args)
    except SystemExit as exit_:  # argparse's refusal
        status = exit_.code
    assert status == 2
    assert next(a for a in args if a.endswith(("duration", "seconds"))) in capsys.readouterr().err


def test_a_user_of_many_examples_measures_the_same_symmetry_after_a_restart():
    """A load of more than 256 examples compared 256 evenly spaced ones with the other side, while
    teaching one by one compared every one: a restart of a user with many examples measured other
    pairs, so mirror images could answer differently.  Both now compare the same examples."""
    from interpret.local_meaning import SYMMETRY_ALL

    rng = np.random.default_rng(11)
    n, m, count = 8, 4, 3 * SYMMETRY_ALL
    mirror = (np.array([1, 0, 3, 2, 5, 4, 7, 6]), np.array([1, 0, 3, 2]), np.ones(4))
    touches = np.zeros((count, n))
    for row in touches:
        row[rng.choice(n, int(rng.integers(1, 3)), replace=False)] = rng.uniform(0.2, 1.0)
    contexts = rng.normal(size=(count, m + 2))
    deltas = rng.normal(scale=0.1, size=(count, m))
    # every other example the mirror image of the one before, with a little disagreement
    touches[1::2], contexts[1::2, :m] = touches[::2][:, mirror[0]], contexts[::2][:, mirror[1]]
    deltas[1::2] = deltas[::2][:, mirror[1]] + rng.normal(scale=0.03, size=(count // 2, m))
    one_by_one, batch = make("default", n, m, mirror=mirror), make("default", n, m, mirror=mirror)
    for touch, context, delta in zip(touches, contexts, deltas, strict=True):
        one_by_one.teach(touch, context, delta)
    batch.teach_many(touches, contexts, deltas)
    assert one_by_one._symmetry[1] == batch._symmetry[1] > SYMMETRY_ALL // 2

    def counts_by_pair(interpreter):  # set numbers differ with the teaching order: keyed by the sensors
        bits, pairs = interpreter._bits, interpreter._pair_symmetry
        return {min(bits(k), bits(int(interpreter._mirror_set[k]))): v[1] for k, v in pairs.items()}

    assert counts_by_pair(one_by_one) == counts_by_pair(batch)
    assert one_by_one._trust() == pytest.approx(batch._trust(), abs=0.02)  # the spread then and now differ a little
    for _ in range(200):
        query = np.zeros(n)
        query[rng.choice(n, int(rng.integers(1, 4)), replace=False)] = rng.uniform(0.2, 1.0)
        context = rng.normal(size=m + 2)
        assert one_by_one.interpret(query, context) == pytest.approx(batch.interpret(query, context), abs=1e-6)
