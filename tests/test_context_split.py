"""One face taught two meanings: the split on the context that tells them apart (issue 29)."""

import numpy as np
import pytest

from interpret.context_split import Split, find_split, groups
from interpret.methods import make


def two_meanings(count, rng):
    """``count`` examples: joint 0 above 0.1 rad means joint 2 forward, below it joint 3 back."""
    contexts = rng.normal(0, 0.2, size=(count, 6))
    contexts[:, 0] = np.where(np.arange(count) % 2 == 0, 0.3, -0.1) + rng.normal(0, 0.03, count)
    deltas = np.zeros((count, 4))
    high = contexts[:, 0] > 0.1
    deltas[high, 2], deltas[~high, 3] = 0.3, -0.3
    return contexts, deltas * (1 + 0.1 * rng.normal(size=(count, 1)))


def test_the_split_finds_the_joint_the_meaning_switches_on():
    contexts, deltas = two_meanings(10, np.random.default_rng(0))
    split = find_split(contexts, deltas, np.arange(10))
    assert split is not None and split.feature == 0 and -0.05 < split.threshold < 0.25


def test_changes_that_agree_are_not_split():
    deltas = np.array([[0.3, 0.01], [0.25, 0.0], [0.35, -0.02], [0.3, 0.02]])
    assert groups(deltas) is None
    assert find_split(np.random.default_rng(1).normal(size=(4, 3)), deltas, np.arange(4)) is None


def test_a_user_who_changed_their_mind_is_answered_by_the_later_meaning():
    contexts = np.zeros((6, 3))
    deltas = np.array([[0.3, 0.0]] * 3 + [[0.0, 0.3]] * 3)
    split = find_split(contexts, deltas, np.arange(10, 16))
    assert split == Split(-1, 13.0)
    assert list(split.keep(np.arange(10, 16), contexts, contexts[0])) == [False] * 3 + [True] * 3


def test_default_switches_between_the_two_meanings_of_one_face():
    rng = np.random.default_rng(2)
    interpreter = make("default", 5, 4)
    context_size = interpreter.n_context
    contexts, deltas = two_meanings(8, rng)
    touch = np.array([0.5, 0, 0, 0, 0])
    full = np.zeros((8, context_size))
    full[:, :6] = contexts
    for context, delta in zip(full, deltas, strict=True):
        interpreter.teach(touch, context, delta)
    query = np.zeros(context_size)
    query[0] = 0.28
    assert interpreter.interpret(touch, query)[3] == pytest.approx(0.0, abs=1e-9)
    assert interpreter.interpret(touch, query)[2] > 0.2
    query[0] = -0.08
    assert interpreter.interpret(touch, query)[2] == pytest.approx(0.0, abs=1e-9)
    assert interpreter.interpret(touch, query)[3] < -0.2
