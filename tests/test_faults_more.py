"""Faults and bad input found by a second hostile pass: each test failed before its fix."""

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
