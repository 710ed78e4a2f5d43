"""Switching user keeps what a load built: a switch back gives the very interpreter a fresh build
gives, bit for bit, and never one built from rows that have changed since (by this store, another
connection or another program)."""

import sqlite3

import numpy as np
import pytest

from app.core import Editor
from interpret.interpreter_cache import Built, InterpreterCache
from interpret.methods import make
from interpret.robot_options import robot_options
from interpret.store import Example, MeaningStore
from interpret.store_schema import SCHEMA_VERSION


def _examples(robot, n_context: int, count: int, seed: int) -> list[Example]:
    rng = np.random.default_rng(seed)
    out = []
    for _ in range(count):
        touch = np.zeros(robot.n_sensors)
        pressed = rng.choice(robot.n_sensors, size=int(rng.integers(1, 3)), replace=False)
        touch[pressed] = rng.uniform(0.2, 1.0, len(pressed))
        out.append(Example(touch, rng.normal(scale=0.2, size=n_context), rng.normal(scale=0.1, size=robot.n_joints),
                           robot.name, "walk", 1.0))
    return out


@pytest.fixture
def two_users(vision4g, tmp_path):
    """A meaning file with 60 examples of ana and 40 of bea, and the context size."""
    n_context = make("default", vision4g.n_sensors, vision4g.n_joints).n_context
    path = tmp_path / "meanings.sqlite"
    with MeaningStore(path) as store:
        for user, count, seed in (("ana", 60, 1), ("bea", 40, 2)):
            for example in _examples(vision4g, n_context, count, seed):
                store.add_example(user, example)
    return path, n_context


def _fresh(robot, path, user: str):
    """The user's interpreter built from nothing, as a first load does."""
    interpreter = make("default", robot.n_sensors, robot.n_joints, **robot_options(robot))
    with MeaningStore(path) as store:
        arrays = store.arrays(user, robot.name, (robot.n_sensors, interpreter.n_context, robot.n_joints))
    interpreter.teach_many(arrays.touch, arrays.context, arrays.delta)
    return interpreter


def _answers(interpreter, robot, n_context: int) -> list[np.ndarray]:
    rng = np.random.default_rng(7)
    out = []
    for sensor in range(0, robot.n_sensors, 7):
        touch = np.zeros(robot.n_sensors)
        touch[sensor] = 0.6
        context = rng.normal(scale=0.2, size=n_context)
        delta, confidence = interpreter.interpret_with_confidence(touch, context)
        out += [delta, np.array([confidence]), *interpreter.alternatives(touch, context, 3)]
    return out


def _same(first: list[np.ndarray], second: list[np.ndarray]) -> bool:
    return len(first) == len(second) and all(a.tobytes() == b.tobytes() for a, b in zip(first, second, strict=True))


def test_a_switch_back_uses_the_loaded_interpreter_and_answers_as_a_fresh_build(vision4g, two_users):
    path, n_context = two_users
    editor = Editor(vision4g, path)
    try:
        editor.select_user("ana")
        loaded = editor.teaching.interpreter
        editor.select_user("bea")
        editor.select_user("ana")
        assert editor.teaching.interpreter is loaded  # kept, not rebuilt
        assert editor.teaching.interpreter.n_examples == 60
        fresh = _fresh(vision4g, path, "ana")
        assert _same(_answers(loaded, vision4g, n_context), _answers(fresh, vision4g, n_context))
    finally:
        editor.close()


def test_rows_changed_by_another_connection_are_read_again(vision4g, two_users):
    path, n_context = two_users
    editor = Editor(vision4g, path)
    try:
        editor.select_user("ana")
        loaded = editor.teaching.interpreter
        editor.select_user("bea")
        db = sqlite3.connect(path)  # another program changes ana's newest row: the count and the ids stay
        db.execute("UPDATE examples SET touch = (SELECT touch FROM examples WHERE id = 1), "
                   "context = (SELECT context FROM examples WHERE id = 2) WHERE id = "
                   "(SELECT max(id) FROM examples WHERE user_id = (SELECT id FROM users WHERE name = 'ana'))")
        db.commit()
        db.close()
        editor.select_user("ana")
        assert editor.teaching.interpreter is not loaded
        assert editor.teaching.interpreter.n_examples == 60
        assert _same(_answers(editor.teaching.interpreter, vision4g, n_context),
                     _answers(_fresh(vision4g, path, "ana"), vision4g, n_context))
        assert not _same(_answers(loaded, vision4g, n_context), _answers(editor.teaching.interpreter, vision4g,
                                                                         n_context))
    finally:
        editor.close()


def test_a_user_taught_in_the_session_is_built_again_from_the_store(vision4g, two_users):
    path, n_context = two_users
    editor = Editor(vision4g, path)
    try:
        editor.select_user("ana")
        editor.touch({"RhandFront": 0.6})
        editor.pedal_down()
        posture = editor.posture()
        posture[vision4g.joint_index["RshoulderPitch"]] += 0.3
        editor.set_posture(posture, "Sliders")
        editor.pedal_up()
        taught = editor.teaching.interpreter
        assert taught.n_examples == 61
        editor.select_user("bea")
        editor.select_user("ana")
        assert editor.teaching.interpreter is not taught
        assert _same(_answers(editor.teaching.interpreter, vision4g, n_context),
                     _answers(_fresh(vision4g, path, "ana"), vision4g, n_context))
    finally:
        editor.close()


def test_the_version_changes_with_every_change_and_never_repeats_a_state_with_rows(tmp_path):
    path = tmp_path / "meanings.sqlite"
    example = Example(np.array([0.5, 0.0]), np.zeros(3), np.ones(2) * 0.1, "r")
    with MeaningStore(path) as store:
        assert store.examples_version("ana", "r") == 0
        seen = [0]
        first = store.add_example("ana", example)
        seen.append(store.examples_version("ana", "r"))
        store.add_example("bea", example)
        assert store.examples_version("ana", "r") == seen[-1]  # another user's change is not ana's
        assert store.arrays("ana", "r").version == seen[-1]
        store.delete_example(first)
        seen.append(store.examples_version("ana", "r"))
        store.add_example("ana", example)
        seen.append(store.examples_version("ana", "r"))
        store.delete_user("ana")  # its rows go with it
        assert len(set(seen)) == len(seen)
        store.create_user("ana")
        assert store.examples_version("ana", "r") == 0  # none ever, as for a new user
        store.add_example("ana", example)
        assert store.examples_version("ana", "r") not in seen


def test_an_older_file_s_examples_are_stamped_when_it_is_migrated(tmp_path):
    path = tmp_path / "meanings.sqlite"
    example = Example(np.array([0.5, 0.0]), np.zeros(3), np.ones(2) * 0.1, "r")
    with MeaningStore(path) as store:
        store.add_example("ana", example)
        store.add_example("bea", example)
    db = sqlite3.connect(path)  # as version 6 left it: no stamps
    db.execute("DROP TABLE example_changes")
    for name in ("on_insert", "on_delete", "on_update_old", "on_update_new"):
        db.execute(f"DROP TRIGGER example_changes_{name}")
    db.execute(f"PRAGMA user_version = {SCHEMA_VERSION - 1}")
    db.commit()
    db.close()
    with MeaningStore(path) as store:
        stamps = {store.examples_version(user, "r") for user in ("ana", "bea")}
        assert 0 not in stamps and len(stamps) == 2
        store.add_example("ana", example)
        assert store.examples_version("ana", "r") not in stamps | {0}


def test_the_cache_keeps_the_newest_and_drops_a_stale_or_forgotten_entry():
    cache = InterpreterCache(size=2)
    for user in ("ana", "bea", "cy"):
        cache.put((user, "default"), Built(1, user, []))
    assert cache.get(("ana", "default"), 1) is None and len(cache) == 2
    assert cache.get(("bea", "default"), 2) is None  # stale: dropped
    assert len(cache) == 1
    cache.forget("cy")
    assert len(cache) == 0
