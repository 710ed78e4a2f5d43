"""A meaning store's reading is read-only and an interpreter taught it keeps it without a copy;
nothing it is taught later writes into it, and arrays a caller may still change are copied."""

import numpy as np
import pytest

import interpret.store as store_module
from interpret.methods import make
from interpret.robot_options import robot_options
from interpret.store import Example, MeaningStore


def _data(robot, n_context: int, count: int, seed: int):
    rng = np.random.default_rng(seed)
    touches = np.zeros((count, robot.n_sensors))
    for row in range(count):
        faces = rng.choice(robot.n_sensors, size=int(rng.integers(1, 3)), replace=False)
        touches[row, faces] = rng.uniform(0.2, 1.0, len(faces))
    return touches, rng.normal(scale=0.2, size=(count, n_context)), rng.normal(scale=0.1, size=(count, robot.n_joints))


def _queries(robot, n_context: int):
    rng = np.random.default_rng(99)
    out = []
    for pressed in (1, 2, 3):
        touch = np.zeros(robot.n_sensors)
        touch[rng.choice(robot.n_sensors, size=pressed, replace=False)] = rng.uniform(0.3, 1.0, pressed)
        out.append((touch, rng.normal(scale=0.2, size=n_context)))
    return out


@pytest.mark.parametrize("method", ["default", "kernel", "nadaraya-watson"])
def test_read_only_examples_are_kept_and_later_ones_do_not_write_into_them(vision4g, method):
    options = robot_options(vision4g) if method == "default" else {}
    kept = make(method, vision4g.n_sensors, vision4g.n_joints, **options)
    copied = make(method, vision4g.n_sensors, vision4g.n_joints, **options)
    touches, contexts, deltas = _data(vision4g, kept.n_context, 300, seed=1)
    frozen = [a.copy() for a in (touches, contexts, deltas)]
    for a in frozen:
        a.flags.writeable = False
    kept.teach_many(*frozen)
    copied.teach_many(touches.copy(), contexts.copy(), deltas.copy())
    more = _data(vision4g, kept.n_context, 20, seed=2)
    for row in range(20):  # taught one by one after the load
        kept.teach(more[0][row], more[1][row], more[2][row])
        copied.teach(more[0][row], more[1][row], more[2][row])
    for a, original in zip(frozen, (touches, contexts, deltas), strict=True):
        assert np.array_equal(a, original) and not a.flags.writeable
    for touch, context in _queries(vision4g, kept.n_context):
        assert np.array_equal(kept.interpret(touch, context), copied.interpret(touch, context))


def test_writable_examples_are_copied(vision4g):
    interpreter = make("default", vision4g.n_sensors, vision4g.n_joints, **robot_options(vision4g))
    touches, contexts, deltas = _data(vision4g, interpreter.n_context, 200, seed=3)
    interpreter.teach_many(touches, contexts, deltas)
    queries = _queries(vision4g, interpreter.n_context)
    before = [interpreter.interpret(touch, context) for touch, context in queries]
    deltas *= -5.0  # the caller's arrays change after teaching: not the interpreter's examples
    contexts += 1.0
    assert all(np.array_equal(interpreter.interpret(t, c), b) for (t, c), b in zip(queries, before, strict=True))


def test_a_stores_reading_is_read_only(vision4g, tmp_path, monkeypatch):
    monkeypatch.setattr(store_module, "PACK_MIN_ROWS", 10)  # the first reading writes a pack, the second reads it
    with MeaningStore(tmp_path / "m.sqlite") as store:
        n_context = make("default", vision4g.n_sensors, vision4g.n_joints).n_context
        touches, contexts, deltas = _data(vision4g, n_context, 50, seed=4)
        for row in range(50):
            store.add_example("ana", Example(touches[row], contexts[row], deltas[row], robot=vision4g.name))
        sizes = (vision4g.n_sensors, n_context, vision4g.n_joints)
        for _reading in ("from the rows, writing a pack", "from that pack"):
            arrays = store.arrays("ana", vision4g.name, sizes)
            with store._sql("checking") as db:
                assert db.execute("SELECT count(*) FROM example_packs").fetchone()[0] == 1
            assert np.array_equal(arrays.delta, deltas)
            for a in (arrays.touch, arrays.context, arrays.delta):
                assert not a.flags.writeable
                with pytest.raises(ValueError):
                    a[0, 0] = 1.0
