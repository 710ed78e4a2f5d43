"""The examples filed by set, the look-up of the sets a touch covers, and that LocalMeaning answers
the same through them as through its examples (interpret/set_rows.py)."""

import numpy as np
import pytest

import interpret.set_rows as set_rows
from interpret.interpreter import mask_words
from interpret.methods import make
from interpret.robot_options import robot_options
from interpret.set_rows import SetRows, sets_within


@pytest.mark.parametrize("batches", [[1] * 40, [5, 1, 1, 30, 2, 1, 200, 1], [300], [0, 3, 0, 1]])
def test_rows_filed_one_by_one_or_in_batches_are_each_sets_rows_in_the_order_taught(batches):
    rng = np.random.default_rng(len(batches))
    set_of = np.zeros(0, dtype=np.int64)
    filed = SetRows()
    n_sets = 0
    for size in batches:
        n_sets += int(rng.integers(0, 3))  # new sets, some never pressed
        set_of = np.concatenate([set_of, rng.integers(0, max(n_sets, 1), size)])
        filed.add(set_of, max(n_sets, 1))
        assert len(filed) == len(set_of)
        for set_id in range(max(n_sets, 1) + 2):  # and sets not numbered yet: none
            assert np.array_equal(filed.rows(set_id), np.flatnonzero(set_of == set_id))


def test_grouped_rows_are_each_sets_own_rows_then_those_of_its_partner():
    set_of = np.array([2, 0, 1, 2, 1, 0, 2, 3])
    filed = SetRows()
    filed.add(set_of, 5)
    rows, own, mirrored = filed.grouped([0, 2, 4], [3, -1, 1])
    assert rows.tolist() == [1, 5, 7, 0, 3, 6, 2, 4]
    assert own.tolist() == [2, 3, 0] and mirrored.tolist() == [1, 0, 2]


def _numbered(sets, n_sensors=90):
    words = (n_sensors + 63) // 64
    return {np.array(mask_words(s, words), dtype=np.uint64).tobytes(): k for k, s in enumerate(sets)}, words


def test_the_sets_within_a_touch_are_those_pressing_only_its_faces():
    rng = np.random.default_rng(3)
    sets = sorted({tuple(sorted(rng.choice(90, size=int(rng.integers(1, 4)), replace=False).tolist()))
                   for _ in range(3000)})
    ids, words = _numbered(sets)
    for _ in range(50):
        pressed = sorted(rng.choice(90, size=int(rng.integers(1, 7)), replace=False).tolist())
        expected = [k for k, s in enumerate(sets) if set(s) <= set(pressed)]
        assert sets_within(pressed, words, ids, largest=3) == expected
    assert sets_within([], words, ids, largest=3) == []
    assert sets_within(list(range(20)), words, ids, largest=3) is None  # 1,350 combinations: too many


def test_sets_of_faces_past_64_are_found():
    sets = [(0, 64), (70,), (3, 64, 89)]
    ids, words = _numbered(sets)
    assert sets_within([0, 3, 64, 70, 89], words, ids, largest=3) == [0, 1, 2]
    assert sets_within([0, 64], words, ids, largest=3) == [0]


def test_local_meaning_answers_the_same_from_the_sets_looked_up_as_from_its_examples(monkeypatch, neony):
    rng = np.random.default_rng(7)
    n, m = neony.n_sensors, neony.n_joints
    interpreter = make("default", n, m, **robot_options(neony))
    count = 3000
    touches = np.zeros((count, n))
    for row in range(count):
        faces = rng.choice(n, size=int(rng.integers(1, 4)), replace=False)
        touches[row, faces] = rng.uniform(0.1, 1.0, len(faces))
    contexts = rng.normal(scale=0.3, size=(count, interpreter.n_context))
    interpreter.teach_many(touches[:2000], contexts[:2000], rng.normal(scale=0.1, size=(2000, m)))
    for row in range(2000, count):  # and some one by one: filed in place
        interpreter.teach(touches[row], contexts[row], rng.normal(scale=0.1, size=m))
    queries = []
    for pressed in (1, 2, 3, 6, 8):
        for _ in range(6):
            touch = np.zeros(n)
            touch[rng.choice(n, size=pressed, replace=False)] = rng.uniform(0.2, 1.0, pressed)
            queries.append((touch, contexts[int(rng.integers(count))] + rng.normal(scale=0.05,
                                                                                  size=interpreter.n_context)))
    looked_up = [interpreter.interpret(touch, context) for touch, context in queries]
    monkeypatch.setattr(set_rows, "SUBSETS_MAX", 0)  # every touch answered from its examples
    from_examples = [interpreter.interpret(touch, context) for touch, context in queries]
    for a, b in zip(looked_up, from_examples, strict=True):
        assert np.array_equal(a, b)
    assert any(np.any(a != 0) for a in looked_up)
