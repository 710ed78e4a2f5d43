"""Defects found by benchmarks/hostile.py (the product tried as a hostile user would), one test
each: the input class, the input that showed it, and what a clear refusal or a right result is."""

from __future__ import annotations

import errno
import os
import re

import numpy as np
import pytest

from interpret.store import Example, MeaningStore
from robot.formats.atomic import write_atomic


def _no_space(fd):
    raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))


# -- a full disk ------------------------------------------------------------------------------

def test_a_full_disk_names_the_file_being_written(tmp_path, monkeypatch):
    """hostile full_disk, "export with 0 bytes free": the export's OSError said only "[Errno 28] No
    space left on device", naming no file (write_atomic's write and fsync carry no file name)."""
    target = tmp_path / "ana.json"
    target.write_text("kept\n")
    monkeypatch.setattr(os, "fsync", _no_space)
    with pytest.raises(OSError, match="No space left on device") as caught:
        write_atomic(target, "new\n")
    assert caught.value.errno == errno.ENOSPC and caught.value.filename == str(target)
    assert str(target) in str(caught.value)
    assert target.read_text() == "kept\n" and [p.name for p in tmp_path.iterdir()] == ["ana.json"]


def test_a_meanings_export_onto_a_full_disk_names_its_file(tmp_path, monkeypatch):
    with MeaningStore(tmp_path / "meanings.sqlite") as store:
        store.add_example("ana", Example(np.eye(3)[0], np.zeros(2), np.full(4, 0.1), "vision4g"))
        monkeypatch.setattr(os, "fsync", _no_space)
        with pytest.raises(OSError) as caught:
            store.export_user("ana", tmp_path / "ana.json")
    assert str(tmp_path / "ana.json") in str(caught.value)


# -- absurd numbers through the editor: what is saved must open again ----------------------------

@pytest.mark.parametrize(("edit", "field"), [
    (lambda editor: editor.set_speed(1e308), "speed"),
    (lambda editor: editor.set_speed(5e-324), "speed"),
    (lambda editor: (editor.add_keyframe(), editor.move_keyframe(0, 172800.0)), "time_s"),
    (lambda editor: (editor.add_keyframe(), editor.retime(0.0, 0.5, 86400.0)), "new_end_s"),
])
def test_a_motion_its_reader_refuses_is_refused_by_the_editor(vision4g, tmp_path, edit, field):
    """hostile editor_api, "set_speed(1e+308)", "move_keyframe(-1, 172800.0)", "retime(-1.0, 99.0,
    inf)": the editor took the number (app/core), and only its save refused the motion ("speed:
    expected a speed factor above 0, up to 100"). The motion now refuses it up front with the
    reader's own bounds (robot/formats/file_fields.py): told, nothing changed, and the work saves."""
    from app.core.editor import Editor
    from robot.formats.motion_io import load_motion

    editor = Editor(vision4g)
    messages = []
    editor.message.connect(messages.append)
    try:
        editor.cursor_s = 1.0
        edit(editor)
        assert messages and messages[-1].startswith(f"{field}:"), messages
        assert editor.motion.speed == 1.0 and editor.motion.duration_s <= 86400.0
        assert all(key.time_s <= 86400.0 for key in editor.motion.keyframes)
        path = editor.save(tmp_path / "kept.json")
        assert load_motion(path, vision4g.joint_names).equals(editor.motion)
    finally:
        editor.close()


def test_the_reader_and_the_motion_share_one_definition_of_each_bound(vision4g):
    from robot.formats import file_fields
    from robot.motion import Keyframe

    motion = _new_motion(vision4g)
    with pytest.raises(ValueError, match="speed: expected a speed factor above 0, up to 100"):
        motion.set_speed(file_fields.MAX_SPEED * 1.01)
    with pytest.raises(ValueError, match="speed"):
        motion.set_speed(file_fields.MIN_SPEED / 2)
    with pytest.raises(ValueError, match="time_s: expected a time from 0 to 86400 seconds"):
        Keyframe(file_fields.MAX_TIME_S + 1, vision4g.default_posture)
    motion.set_speed(file_fields.MIN_SPEED)
    motion.set_speed(file_fields.MAX_SPEED)


def _new_motion(robot):
    from app.core.keyframe_document import new_motion

    return new_motion(robot)


HUGE = 10 ** 5000  # an integer beyond the float range, and with more digits than Python prints


@pytest.mark.parametrize(("call", "field"), [
    (lambda e: e.set_joint("neck", HUGE), "neck"),
    (lambda e: e.set_joint(HUGE, 0.1), "joint"),
    (lambda e: e.set_joint(1.5, 0.1), "joint"),
    (lambda e: setattr(e, "cursor_s", HUGE), "cursor_s"),
    (lambda e: e.set_posture([HUGE] + [0.0] * 21), r"posture\[neck\]"),
    (lambda e: e.set_posture([0.0] * 3), "posture"),
    (lambda e: e.touch({"bodyFront": HUGE}), "sensor 'bodyFront'"),
    (lambda e: e.tick(HUGE), "now_s"),
    (lambda e: e.play(HUGE), "now_s"),
    (lambda e: e.press([0], HUGE), "now_s"),
    (lambda e: e.press([HUGE], 1.0), "sensors"),
    (lambda e: e.release(HUGE), "now_s"),
    (lambda e: e.complete_touch(HUGE), "now_s"),
    (lambda e: e.retime(0.5, HUGE, HUGE), "end_s"),
    (lambda e: e.retime(HUGE, 1.0, 2.0), "start_s"),
    (lambda e: e.retime(-1.0, 99.0, float("inf")), "new_end_s"),
    (lambda e: e.set_speed(HUGE), "speed"),
    (lambda e: e.move_keyframe(5, 1.0), "index"),
    (lambda e: e.move_keyframe(2 ** 63, 1.0), "index"),
    (lambda e: e.move_keyframe(0, HUGE), "time_s"),
    (lambda e: e.move_keyframe(0, float("nan")), "time_s"),
    (lambda e: e.pedal_released(float("nan")), "held_s"),
    (lambda e: e.step(float("nan")), "direction"),
    (lambda e: (e.new_cpg(), e.set_base_frequency(HUGE)), "base_frequency"),
    (lambda e: (e.new_cpg(), e.set_oscillator("neck", offset=HUGE)), "offset"),
    (lambda e: (e.new_cpg(), e.set_oscillator(HUGE, offset=0.1)), "joint"),
])
def test_absurd_numbers_are_refused_naming_the_argument(vision4g, call, field):
    """hostile editor_api: an integer beyond the float range raised a bare "OverflowError: int too
    large to convert to float" naming nothing (set_joint, cursor_s, set_posture, touch, tick, play,
    press, retime, set_base_frequency, set_oscillator); a joint of 10**5000 "Exceeds the limit (4300
    digits)"; move_keyframe(5, 1.0) a bare IndexError, (2**63, 1.0) "cannot fit 'int' into an
    index-sized integer". Each is a ValueError naming the argument and what was expected."""
    from app.core.editor import Editor

    editor = Editor(vision4g)
    try:
        before = editor.motion.copy()
        with pytest.raises(ValueError, match=rf"^{field}: expected ") as caught:
            call(editor)
        assert type(caught.value) is ValueError and "Exceeds the limit" not in str(caught.value)
        assert len(str(caught.value)) < 300 and editor.history.steps == [] and editor.cursor_s == 0.0
        if editor.state.document.has_keyframes:
            assert editor.motion.equals(before) and editor.motion.speed == before.speed
    finally:
        editor.close()


def test_a_clock_that_is_not_a_number_is_refused_and_the_cursor_stays(vision4g):
    """hostile editor_api, "play(0.0); tick(nan)": the cursor went to NaN (and the posture shown with
    it). A clock time that is not a finite number is refused (ValueError naming now_s): the player
    goes on at the next good tick, from where it was."""
    from app.core.editor import Editor

    editor = Editor(vision4g)
    try:
        editor.add_keyframe()
        editor.cursor_s = 1.0
        editor.add_keyframe()
        editor.cursor_s = 0.0
        editor.play(0.0)
        editor.tick(0.25)
        shown = editor.cursor_s
        for bad in (float("nan"), float("inf"), HUGE):
            with pytest.raises(ValueError, match="now_s: expected a finite clock time"):
                editor.tick(bad)
            assert editor.cursor_s == shown and np.all(np.isfinite(editor.posture()))
        assert editor.playing
        editor.tick(0.5)
        assert editor.cursor_s == pytest.approx(0.5)
    finally:
        editor.close()


def test_a_slider_preview_that_is_not_a_number_shows_nothing_new(vision4g):
    """hostile editor_api, "preview_joint('neck', nan)": the posture shown held NaN."""
    from app.core.editor import Editor

    editor = Editor(vision4g)
    try:
        before = editor.posture()
        for bad in (float("nan"), float("-inf"), HUGE):
            with pytest.raises(ValueError, match=r"^neck: expected a finite angle in radians"):
                editor.preview_joint("neck", bad)
        assert np.array_equal(editor.posture(), before)
    finally:
        editor.close()


def test_keyframes_closer_than_the_reader_takes_are_not_written(vision4g, tmp_path):
    from robot.errors import MotionFileError
    from robot.formats.motion_io import load_motion, save_motion
    from robot.motion import Keyframe

    motion = load_motion(_kick(), vision4g.joint_names)
    motion.keyframes.insert(1, Keyframe(motion.keyframes[0].time_s + 0.0004, motion.keyframes[0].posture))
    with pytest.raises(MotionFileError, match=r"keyframes\[1\]\.time_s: two keyframes"):
        save_motion(motion, tmp_path / "close.json")
    assert not (tmp_path / "close.json").exists()


def _kick():
    from conftest import MOTIONS

    return MOTIONS / "kick.json"

# -- damaged meaning databases -----------------------------------------------------------------

def _taught(tmp_path, count=6):
    """A closed meaning database of ``count`` examples of ana's, and the examples."""
    path = tmp_path / "meanings.sqlite"
    rng = np.random.default_rng(4)
    taught = [Example(np.eye(5)[k % 5] * 0.5, rng.uniform(-1, 1, 3), rng.uniform(-0.5, 0.5, 4), "vision4g")
              for k in range(count)]
    with MeaningStore(path) as store:
        for example in taught:
            store.add_example("ana", example)
    return path, taught


def _flip(path, old: bytes, new: bytes) -> None:
    raw = path.read_bytes()
    assert raw.count(old) == 1 and len(old) == len(new)
    path.write_bytes(raw.replace(old, new))


def test_a_byte_changed_inside_a_stored_meaning_is_reported_not_read_as_another(tmp_path):
    """hostile meaning_dbs, "page 18: bytes [72915, 70923] flipped": the file still checks (SQLite's
    integrity_check sees pages and indexes, not values), and example 34 was read with another
    posture change, without a word."""
    path, taught = _taught(tmp_path)
    delta = taught[3].delta.astype("<f8").tobytes()
    flipped = bytearray(delta)
    flipped[7] ^= 0x80  # the sign of the first joint's change: still a plausible meaning
    _flip(path, delta, bytes(flipped))
    with MeaningStore(path) as store:  # opened without a problem: the pages are sound
        read = store.examples("ana")
        assert [e.id for e in read] == [1, 2, 3, 5, 6]
        assert [s.id for s in store.last_skipped] == [4] and "checksum" in store.last_skipped[0].reason
        for got, want in zip(read, taught[:3] + taught[4:], strict=True):
            assert np.array_equal(got.delta, want.delta) and np.array_equal(got.touch, want.touch)
        arrays = store.arrays("ana", "vision4g")
        assert arrays.ids.tolist() == [1, 2, 3, 5, 6] and [s.id for s in arrays.skipped] == [4]


def test_rows_another_program_writes_or_changes_with_sql_are_read_as_they_are(tmp_path):
    import sqlite3

    path, taught = _taught(tmp_path, 2)
    db = sqlite3.connect(path)
    db.execute("UPDATE examples SET delta = (SELECT delta FROM examples WHERE id = 1) WHERE id = 2")
    db.execute("INSERT INTO examples(user_id, robot, touch, context, delta, created) SELECT user_id, robot, touch, "
               "context, delta, created FROM examples WHERE id = 1")
    db.commit()
    db.close()
    with MeaningStore(path) as store:
        read = store.examples("ana")
        assert [e.id for e in read] == [1, 2, 3] and store.last_skipped == []
        assert np.array_equal(read[1].delta, taught[0].delta)


def test_an_older_file_gets_the_rows_checksums_when_opened(tmp_path):
    import sqlite3

    path, taught = _taught(tmp_path, 3)
    db = sqlite3.connect(path)  # as a file written before the checksums
    db.execute("DROP TRIGGER examples_crc_cleared")
    db.execute("ALTER TABLE examples DROP COLUMN crc")
    db.commit()
    db.close()
    with MeaningStore(path) as store:
        assert len(store.examples("ana")) == 3
    delta = taught[1].delta.astype("<f8").tobytes()
    _flip(path, delta, delta[:7] + bytes([delta[7] ^ 0x80]) + delta[8:])
    with MeaningStore(path) as store:
        assert [e.id for e in store.examples("ana")] == [1, 3] and [s.id for s in store.last_skipped] == [2]


def test_a_damaged_schema_key_is_reported_and_the_users_recovered(tmp_path):
    """hostile meaning_dbs, "15 bytes flipped at [18598, ...]": a byte of ``id INTEGER PRIMARY KEY``
    in the users table's schema changed (``PR\xacMARY``); the file still checked, but every user
    id read NULL, and every example (of users still listed) was lost without a word."""
    from interpret.store import MeaningStoreDamaged

    path, taught = _taught(tmp_path)
    raw = path.read_bytes()
    at = raw.index(b"CREATE TABLE users")
    key = raw.index(b"PRIMARY KEY", at)
    path.write_bytes(raw[:key + 2] + b"\xac" + raw[key + 3:])  # id INTEGER PR?MARY KEY: no key
    damaged = path.read_bytes()
    with pytest.raises(MeaningStoreDamaged, match="schema of users is damaged") as caught:
        MeaningStore(path)
    assert str(path) in str(caught.value) and path.read_bytes() == damaged
    store, problem = MeaningStore.open_or_memory(path)
    try:
        assert problem is not None and "recovered" in str(problem)
        assert store.users() == ["ana"] and len(store.examples("ana")) == len(taught)
    finally:
        store.close()
    kept = [p for p in tmp_path.iterdir() if ".damaged-" in p.name and not p.name.endswith("-wal")]
    assert len(kept) == 1 and kept[0].read_bytes() == damaged


def test_a_damaged_schema_version_is_reported(tmp_path):
    """hostile meaning_dbs, "header byte 60 flipped": the schema version (bytes 60-63) read
    negative and the migration failed with a KeyError."""
    from interpret.store import MeaningStoreDamaged

    path, taught = _taught(tmp_path)
    raw = bytearray(path.read_bytes())
    raw[60] ^= 0xA4
    path.write_bytes(bytes(raw))
    with pytest.raises(MeaningStoreDamaged, match="byte 60") as caught:
        MeaningStore(path)
    assert str(path) in str(caught.value)
    store, problem = MeaningStore.open_or_memory(path)
    try:
        assert problem is not None and len(store.examples("ana")) == len(taught)
    finally:
        store.close()


def _copied_while_open(tmp_path, reader: bool):
    """A database of 6 of ana's examples with 5 more taught while it stays open (a reader holding an
    old snapshot meanwhile, when ``reader``: the checkpoint cannot copy them into the file), its
    files copied then, as a crash leaves them: (the copy's path, the 11 examples' ids)."""
    import shutil
    import sqlite3

    path, _ = _taught(tmp_path)
    store = MeaningStore(path)
    snapshot = sqlite3.connect(path)
    if reader:
        snapshot.execute("BEGIN")
        snapshot.execute("SELECT count(*) FROM examples").fetchall()
    for k in range(5):
        store.add_example("ana", Example(np.eye(5)[k] * 0.7, np.zeros(3), np.full(4, 0.01 * k), "vision4g"))
    copy = tmp_path / "copy"
    copy.mkdir()
    for name in ("meanings.sqlite", "meanings.sqlite-wal"):
        if (tmp_path / name).exists():
            shutil.copy(tmp_path / name, copy / name)
    snapshot.close()
    store.close()
    return copy / "meanings.sqlite", list(range(1, 12))


def test_a_damaged_write_ahead_log_is_reported_not_dropped(tmp_path):
    """hostile meaning_dbs, "wal wal.sqlite-wal: page 48: bytes [194831] flipped": SQLite reads a log
    only up to its first frame whose checksum fails, so the meanings committed after it were gone
    without a word (and the next write's checkpoint deleted the log)."""
    from interpret.store import MeaningStoreDamaged

    path, _ = _copied_while_open(tmp_path, reader=True)
    log = path.with_name("meanings.sqlite-wal")
    raw = bytearray(log.read_bytes())
    raw[32 + 24 + 200] ^= 0x01  # the first frame's page
    log.write_bytes(bytes(raw))
    damaged = {p.name: p.read_bytes() for p in path.parent.iterdir()}
    with pytest.raises(MeaningStoreDamaged, match=r"meanings\.sqlite-wal frame 1:") as caught:
        MeaningStore(path)
    assert str(path) in str(caught.value) and "committed" in str(caught.value)
    assert {p.name: p.read_bytes() for p in path.parent.iterdir() if p.name in damaged} == damaged
    store, problem = MeaningStore.open_or_memory(path)
    store.close()
    assert problem is not None and "kept as" in str(problem)
    kept = {p.name.split(".damaged-")[0] + ("-wal" if p.name.endswith("-wal") else ""): p.read_bytes()
            for p in path.parent.iterdir() if ".damaged-" in p.name}
    assert kept == damaged


def test_a_sound_log_and_a_write_that_never_finished_are_no_damage(tmp_path):
    path, ids = _copied_while_open(tmp_path, reader=True)
    with MeaningStore(path) as store:
        assert [e.id for e in store.examples("ana")] == ids
    (tmp_path / "torn").mkdir()
    path, ids = _copied_while_open(tmp_path / "torn", reader=True)
    log = path.with_name("meanings.sqlite-wal")
    raw = log.read_bytes()
    log.write_bytes(raw[:-100])  # the last frame cut: a crash while it was written (it never committed)
    with MeaningStore(path) as store:
        assert [e.id for e in store.examples("ana")] == ids[:-1]


def test_a_meaning_taught_is_in_the_database_file_not_only_in_its_log(tmp_path):
    """hostile meaning_dbs, "wal wal.sqlite-wal: cut at page 33": a log cut short drops its last
    transactions, and nothing tells that from a crash before they were written: the meanings
    taught were in the log alone until the next automatic checkpoint (1000 pages later)."""
    path, ids = _copied_while_open(tmp_path, reader=False)
    path.with_name("meanings.sqlite-wal").unlink()  # the log lost
    with MeaningStore(path) as store:
        assert [e.id for e in store.examples("ana")] == ids



def test_meanings_taught_while_a_load_reads_are_in_the_file_when_it_ends(tmp_path):
    """The checkpoint after each meaning taught cannot copy it while another connection (the
    loader on its worker thread) holds an older snapshot: the load's end does it."""
    import shutil
    import sqlite3

    path, _ = _taught(tmp_path, 2)
    with MeaningStore(path) as store:
        reader = sqlite3.connect(path)
        reader.execute("BEGIN")
        reader.execute("SELECT count(*) FROM examples").fetchall()
        for k in range(3):
            store.add_example("ana", Example(np.eye(5)[k], np.zeros(3), np.full(4, 0.1), "vision4g"))
        reader.close()
        store.arrays("ana", "vision4g")
        (tmp_path / "copy").mkdir()
        shutil.copy(path, tmp_path / "copy" / path.name)  # the file alone, as if its log were lost
    with MeaningStore(tmp_path / "copy" / path.name) as copy:
        assert [e.id for e in copy.examples("ana")] == [1, 2, 3, 4, 5]

# -- the command line ----------------------------------------------------------------------------

@pytest.mark.parametrize(("flag", "value", "expected"), [
    ("--seed", "-1", "expected a whole number from 0 up, found '-1'"),  # numpy's ValueError, a traceback
    ("--workers", "2147483648", "up to 1024"),  # OverflowError: Python int too large to convert to C int
    ("--workers", "100000", "up to 1024"),  # a hundred thousand processes started at once
])
def test_experiment_numbers_out_of_range_are_refused_by_the_parser(flag, value, expected, capsys):
    """hostile editor_api, "main.py experiment cpg-touch --workers 2147483648 --json": exit 1 with a
    traceback; ``--seed -1`` the same, from numpy."""
    from app.cli.main import build_parser

    with pytest.raises(SystemExit) as caught:
        build_parser().parse_args(["experiment", "cpg-touch", flag, value])
    assert caught.value.code == 2
    error = capsys.readouterr().err.strip().splitlines()[-1]
    assert flag in error and expected in error




def test_a_simulated_run_shorter_than_one_control_tick_is_refused(capsys):
    """hostile editor_api, "main.py simulate stand.json --duration 1e-320": a positive duration with
    no control tick in it ended in sim/run.py's "cannot reshape array of size 0", a traceback."""
    from app.cli.main import build_parser, main
    from conftest import MOTIONS

    assert main(["simulate", str(MOTIONS / "stand.json"), "--duration", "1e-320"]) == 2
    assert capsys.readouterr().err.strip() == ("error: --duration: expected a positive number of seconds from 0.01 "
                                               "up to 3600, found 1e-320")
    with pytest.raises(SystemExit):
        build_parser().parse_args(["experiment", "cpg-touch", "--trial-seconds", "1e-9"])
    assert "--trial-seconds: expected a positive number of seconds from 0.01 up to 3600" in capsys.readouterr().err

# -- paths the system does not take --------------------------------------------------------------

LONG_NAME = "x" * 300 + ".json"  # beyond the 255 bytes a file name may have: ENAMETOOLONG


def test_a_file_name_too_long_is_refused_naming_the_file(vision4g, tmp_path):
    """hostile editor_api, "main.py convert stand.json xxx...x.json": Path.is_dir() raised the OSError
    "File name too long" (Python ignores only a missing file there), a traceback."""
    from conftest import MOTIONS
    from robot.errors import MotionFileError
    from robot.formats.cpg_file import load_cpg, save_cpg
    from robot.formats.motion_io import load_motion, save_motion

    for motion, name in ((load_motion(MOTIONS / "kick.json", vision4g.joint_names), LONG_NAME),
                         (load_cpg(MOTIONS / "crawl.cpg.json", vision4g.joint_names), "x" * 300 + ".cpg.json")):
        target = tmp_path / name
        with pytest.raises(MotionFileError, match="File name too long") as caught:
            (save_cpg if name.endswith(".cpg.json") else save_motion)(motion, target)
        assert str(caught.value).startswith(f"{target}: file: cannot be written")


def test_a_meaning_database_name_too_long_is_refused_naming_it(tmp_path):
    """hostile editor_api, "main.py serve --port 0 --store xxx...x.json": a traceback."""
    from interpret.store import MeaningStoreError

    target = tmp_path / LONG_NAME
    for open_it in (MeaningStore, MeaningStore.read_copy):
        with pytest.raises(MeaningStoreError, match="File name too long") as caught:
            open_it(target)
        assert str(target) in str(caught.value)
    store, problem = MeaningStore.open_or_memory(target)
    store.close()
    assert not store.persistent and "File name too long" in str(problem)


def test_the_command_line_names_a_file_it_cannot_use(tmp_path, capsys):
    """hostile editor_api, "main.py info xxx...x.json": the robot's path checked by robot/model.py
    raised the OSError, a traceback; any OSError naming a file ends as one error line."""
    from app.cli.main import main

    assert main(["info", str(tmp_path / LONG_NAME)]) == 2
    error = capsys.readouterr().err.strip()
    assert error == f"error: {tmp_path / LONG_NAME}: File name too long"


def test_serve_says_when_its_meaning_database_cannot_be_used(tmp_path):
    """hostile editor_api, "main.py serve --store ...": a database that could not be used was put
    aside for one in memory without a word (what was taught went to a session file)."""
    import subprocess
    import sys

    from conftest import ROOT

    store = tmp_path / "meanings.sqlite"
    store.write_bytes(b"not a database, " * 8)
    server = subprocess.Popen([sys.executable, str(ROOT / "main.py"), "serve", "--port", "0", "--store", str(store)],
                              stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        assert server.stdout.readline().startswith("listening on ")
        warning = server.stderr.readline()
    finally:
        server.kill()
        server.communicate()
    assert warning.startswith(f"warning: --store: {store}: byte 0: expected an SQLite database")


# -- damaged robot descriptions ------------------------------------------------------------------

def _robot_copy(tmp_path, name):
    import shutil
    from pathlib import Path

    folder = tmp_path / name
    shutil.copytree(Path(__file__).resolve().parents[1] / "resources" / "robots" / name, folder)
    return folder


def test_a_robot_description_that_is_not_utf8_is_named_with_its_byte(tmp_path):
    """hostile robots, "robot.xml byte 3568 ^ 0x81" (inside the geom name r_thigh): load_robot raised
    a bare UnicodeDecodeError from MuJoCo's names, naming neither the file nor the byte."""
    from robot.errors import RobotDescriptionError
    from robot.model import load_robot

    folder = _robot_copy(tmp_path, "lx16a_humanoid")
    raw = bytearray((folder / "robot.xml").read_bytes())
    raw[3568] ^= 0x81
    (folder / "robot.xml").write_bytes(bytes(raw))
    with pytest.raises(RobotDescriptionError, match=r"robot\.xml: byte 3568 \(line \d+\): expected UTF-8 text"):
        load_robot(folder)


def test_a_skin_that_does_not_mirror_one_to_one_leaves_no_sensor_mirror_and_the_editor_opens(tmp_path):
    """hostile robots, neony with its Rhand box moved to the wrist: the sensors no longer mirror one
    to one, and the Editor could not open the robot ("mirror.sensor_perm: expected a permutation of
    90 indices"). As the joint mirror does, there is no sensor mirror then."""
    from app.core.editor import Editor
    from interpret.robot_options import robot_options, sensor_mirror
    from robot.model import load_robot

    folder = _robot_copy(tmp_path, "neony")
    text = (folder / "robot.xml").read_text()
    at = text.index('"0 0 -0.055"', 2500)
    (folder / "robot.xml").write_text(text[:at] + '"0 0 0"' + text[at + len('"0 0 -0.055"'):])
    robot = load_robot(folder)
    assert np.array_equal(sensor_mirror(robot), np.arange(robot.n_sensors))
    perm = robot_options(robot)["mirror"][0]
    assert sorted(perm.tolist()) == list(range(robot.n_sensors))
    editor = Editor(robot)
    try:
        editor.touch({robot.sensors[0].name: 0.5})
    finally:
        editor.close()
    intact = load_robot("neony")
    assert not np.array_equal(sensor_mirror(intact), np.arange(intact.n_sensors))  # the intact one mirrors


# -- simulation inputs ----------------------------------------------------------------------------

@pytest.mark.parametrize("spec", ["rough:-1", "flat+rough:-7", "friction:inf", "mass:inf"])
def test_an_environment_the_simulation_cannot_build_is_refused_naming_it(spec, capsys):
    """hostile editor_api, "simulate stand.json --env rough:-1": the seed was taken, and numpy's
    default_rng ended the run in a traceback ("expected non-negative integer")."""
    from app.cli.main import main
    from conftest import MOTIONS
    from robot.errors import InputError
    from sim.environment import parse_environment

    with pytest.raises(InputError, match=rf"--env {re.escape(spec)}: "):
        parse_environment(spec)
    if spec == "rough:-1":
        assert main(["simulate", str(MOTIONS / "stand.json"), "--duration", "0.2", "--env", spec]) == 2
        assert "rough:SEED: expected a whole number from 0" in capsys.readouterr().err


@pytest.mark.parametrize("duration_s", [1e-9, 1e-320, 0.0, -1.0, float("nan"), float("inf")])
def test_a_run_with_no_control_tick_is_refused_by_run_policy(vision4g, duration_s):
    """hostile editor_api: run_policy with 1e-9 s or less crashed with "cannot reshape array of size
    0" (the command line refused it, a direct caller did not); an infinite one would never end."""
    from conftest import MOTIONS
    from robot.formats.motion_io import load_motion
    from sim.run import run_policy
    from sim.simulation import Simulation

    motion = load_motion(MOTIONS / "stand.json", vision4g.joint_names)
    sim = Simulation(vision4g)
    with pytest.raises(ValueError, match=r"^duration_s: expected a finite number of seconds"):
        run_policy(sim, motion, duration_s)
    assert sim.data.time == 0.0  # refused before the simulation was touched


# -- a motion reopened ------------------------------------------------------------------------------

def _motion_with_a_recorded_run(robot, tmp_path):
    """kick.json, played on the model robot and saved with its recorded run beside it."""
    import shutil

    from app.core.editor import Editor
    from robot.recording import recording_path

    path = shutil.copy(_kick(), tmp_path / "kick.json")
    editor = Editor(robot, tmp_path / "meanings.sqlite")
    try:
        editor.open(path)
        editor.connect("model")
        editor.play(now_s=50.0)
        for k in range(1, 20):
            editor.tick(50.0 + 0.05 * k)
        editor.pause()
        assert editor.state.show_recording  # the run just recorded is on show, as asked
        assert editor.robot_session.files.wait(10.0)
        editor.tick(52.0)
    finally:
        editor.close()
    assert recording_path(path).exists()
    return path


def test_a_motion_reopened_shows_the_motion_not_its_recorded_run(vision4g, tmp_path):
    """hostile editor_api, File → Open of a motion with a recorded run beside it (and New, then
    Open): it came back showing "View: the recorded run", where Play replays the recording instead
    of driving the robot. A freshly opened document shows the motion; its run comes along."""
    from app.core.editor import Editor

    path = _motion_with_a_recorded_run(vision4g, tmp_path)
    editor = Editor(vision4g, tmp_path / "meanings.sqlite")
    try:
        for reopen in (lambda: editor.open(path), lambda: (editor.new(), editor.open(path))):
            reopen()
            assert editor.robot_session.files.wait(10.0)
            editor.tick(1.0)
            editor.tick(1.1)
            assert editor.state.recording is not None and len(editor.state.recording)  # it came along
            assert not editor.state.show_recording
            editor.state.set_recording(editor.state.recording, True)  # Robot → Show the recorded run
            assert editor.state.show_recording
            editor.state.set_recording(editor.state.recording, False)
        editor.connect("model")
        editor.play(now_s=10.0)
        editor.tick(10.2)
        editor.pause()
        assert editor.state.show_recording  # the new run, recorded by playing, is on show
    finally:
        editor.close()
