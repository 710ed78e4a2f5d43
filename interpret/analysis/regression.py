"""Tables 3.1 and 3.3: the kernel, ridge regression and C4.5 trained on one dataset (one motion of
one user, or the union COMBINED) and tested on each.  Qt-free.

Table 3.1 is the mean over the test examples of the L2 norm of the error of the predicted posture
change (rad), for the kernel (the editor's TouchInterpreter) and ridge regression fitted as in
Eq. 3.4: L = (X^T X + alpha I)^-1 X^T Y, alpha = 0.1, on the raw input rows X_i = [touch, context,
1] (no normalisation).  Table 3.3 is the fraction of test examples whose discretised output class
(tree.output_classes) is predicted wrongly, by ridge, by a pruned C4.5 tree trained on the same raw
inputs, and by the kernel.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from interpret.analysis.tree import build_tree, error_rate, output_classes, predict_classes
from interpret.baselines import RidgeInterpreter
from interpret.evaluate import Dataset, mean_error, trained
from interpret.interpreter import TouchInterpreter

COMBINED = "combined"


class RawRidgeInterpreter(RidgeInterpreter):
    """Ridge regression on the raw input vector [touch, context, 1], as Eq. 3.4 is fitted in the
    thesis (RidgeInterpreter itself normalises the context by its spread)."""

    def _features(self, touches: np.ndarray, contexts: np.ndarray, scale: np.ndarray) -> np.ndarray:
        return np.hstack([touches, contexts, np.ones((touches.shape[0], 1))])


def combined(datasets: list[Dataset], name: str = COMBINED) -> Dataset:
    """The union of the datasets (COMBINED = JUMP ∪ WALK)."""
    return Dataset(name, np.vstack([d.touches for d in datasets]), np.vstack([d.contexts for d in datasets]),
                   np.vstack([d.deltas for d in datasets]))


@dataclass(frozen=True)
class PairResult:
    """One train/test pair of Tables 3.1 and 3.3."""

    train: str
    test: str
    kernel_error_rad: float
    ridge_error_rad: float
    linear_class_error: float
    c45_class_error: float
    kernel_class_error: float
    kernel_size_ratio: float = float("nan")  # median |predicted| / |taught| of the kernel's changes


def _predictions(interpreter: TouchInterpreter, test: Dataset) -> np.ndarray:
    return np.array([interpreter.interpret(t, c) for t, c in zip(test.touches, test.contexts, strict=True)])


def motion_tables(datasets: list[Dataset]) -> list[PairResult]:
    """Every ordered pair of ``datasets`` plus their union (when there are two or more), train on
    the first, test on the second."""
    sets = [d for d in datasets if len(d)]
    if len(sets) >= 2:
        sets = [*sets, combined(sets)]
    out = []
    for train in sets:
        kernel = trained(lambda n, m: TouchInterpreter(n, m), train)
        ridge = trained(lambda n, m: RawRidgeInterpreter(n, m), train)
        tree = build_tree(np.hstack([train.touches, train.contexts]), output_classes(train.deltas))
        for test in sets:
            true = output_classes(test.deltas)
            c45 = predict_classes(tree, np.hstack([test.touches, test.contexts]))
            by_kernel = _predictions(kernel, test)
            sizes = np.linalg.norm(by_kernel, axis=1) / np.maximum(np.linalg.norm(test.deltas, axis=1), 1e-12)
            out.append(PairResult(
                train.name, test.name, mean_error(kernel, test), mean_error(ridge, test),
                error_rate(output_classes(_predictions(ridge, test)), true), error_rate(c45, true),
                error_rate(output_classes(by_kernel), true), float(np.median(sizes))))
    return out
