"""C4.5 on the discretised outputs (thesis 3.4.2, Tables 3.2-3.3): which context features the
tree uses near its root, and how often each class is mistaken.  Qt-free.

Each joint's change is discretised (0: |delta| < 5 deg, 1: more than 5 deg up, 2: down) and the
class of an example is C = sum_j 3^j q(M_j).  The tree splits continuous attributes in two at the
threshold with the best gain ratio (Quinlan's C4.5), among splits with at least the average gain,
with at least two examples on each side.  It is then pruned as C4.5 does by default (error-based
pruning, confidence 0.25): a subtree becomes a leaf when the leaf's pessimistic error estimate
(the upper confidence limit of its training errors) is no larger than the sum of its leaves' own,
plus 0.1.  C4.5's subtree raising is not done.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from statistics import NormalDist

import numpy as np

from interpret.analysis.usage import motor_classes

MIN_LEAF = 2
CONFIDENCE = 0.25  # C4.5's default pruning confidence


def output_classes(deltas: np.ndarray) -> np.ndarray:
    """C = sum_j 3^j q_j with q = 0 (still), 1 (up), 2 (down)."""
    q = motor_classes(deltas)
    q = np.where(q == 1, 1, np.where(q == -1, 2, 0))
    weights = 3 ** np.arange(q.shape[1], dtype=object)
    return np.array([int(np.dot(row.astype(object), weights)) for row in q], dtype=object)


@dataclass
class Node:
    """A test ``x[attribute] <= threshold`` (low) or a leaf; ``cases`` training examples reached
    it, ``errors`` of them are not of its majority class ``label``."""

    label: object
    attribute: int | None = None
    threshold: float = 0.0
    low: Node | None = None
    high: Node | None = None
    cases: int = 0
    errors: int = 0

    def predict(self, x: np.ndarray) -> object:
        node = self
        while node.attribute is not None:
            node = node.low if x[node.attribute] <= node.threshold else node.high
        return node.label


def _majority(labels: np.ndarray) -> object:
    values, counts = np.unique(labels.astype(str), return_counts=True)
    best = values[np.argmax(counts)]
    return next(label for label in labels if str(label) == best)


def _entropies(counts: np.ndarray) -> np.ndarray:
    """Entropy (bits) of each row of class counts."""
    totals = counts.sum(axis=1, keepdims=True)
    p = np.divide(counts, totals, out=np.zeros(counts.shape), where=totals > 0)
    logs = np.log2(p, out=np.zeros(p.shape), where=p > 0)
    return -(p * logs).sum(axis=1)


def _best_split(x: np.ndarray, y: np.ndarray) -> tuple[int, float] | None:
    """Every threshold between two consecutive distinct values of every attribute, scored with
    class counts accumulated along the sorted values (one pass per attribute)."""
    n = len(y)
    codes = np.unique(y.astype(str), return_inverse=True)[1].reshape(-1)
    one_hot = np.eye(codes.max() + 1)[codes]
    base = float(_entropies(one_hot.sum(axis=0, keepdims=True))[0])
    gains, ratios, attributes, thresholds = [], [], [], []
    for attribute in range(x.shape[1]):
        order = np.argsort(x[:, attribute], kind="stable")
        values = x[order, attribute]
        n_left = np.flatnonzero(values[1:] > values[:-1]) + 1  # examples left of each threshold
        n_left = n_left[(n_left >= MIN_LEAF) & (n - n_left >= MIN_LEAF)]
        if len(n_left) == 0:
            continue
        left = np.cumsum(one_hot[order], axis=0)[n_left - 1]
        right = one_hot.sum(axis=0) - left
        p = n_left / n
        gain = base - p * _entropies(left) - (1 - p) * _entropies(right)
        split_info = -(p * np.log2(p) + (1 - p) * np.log2(1 - p))
        gains.append(gain)
        ratios.append(np.divide(gain, split_info, out=np.zeros(len(gain)), where=split_info > 0))
        attributes.append(np.full(len(gain), attribute))
        lower, upper = values[n_left - 1], values[n_left]
        middle = lower / 2 + upper / 2  # halves first: no overflow near the largest floats
        thresholds.append(np.where((middle >= lower) & (middle < upper), middle, lower))  # one ulp apart:
        # the middle rounds onto the upper value, and `<= threshold` would send every example low
    if not gains:
        return None
    gain, ratio = np.concatenate(gains), np.concatenate(ratios)
    ratio = np.where(gain >= gain.mean() - 1e-12, ratio, -np.inf)  # C4.5: at least the average gain
    best = int(np.argmax(ratio))
    if gain[best] <= 1e-12:
        return None
    return int(np.concatenate(attributes)[best]), float(np.concatenate(thresholds)[best])


def grow_tree(x: np.ndarray, y: np.ndarray, max_depth: int = 40) -> Node:
    """The unpruned tree."""
    x = np.asarray(x, float)
    y = np.asarray(y, dtype=object)
    label = _majority(y)
    node = Node(label, cases=len(y), errors=int(sum(str(v) != str(label) for v in y)))
    if max_depth == 0 or node.errors == 0:
        return node
    split = _best_split(x, y)
    if split is None:
        return node
    node.attribute, node.threshold = split
    left = x[:, node.attribute] <= node.threshold
    node.low = grow_tree(x[left], y[left], max_depth - 1)
    node.high = grow_tree(x[~left], y[~left], max_depth - 1)
    return node


def added_errors(cases: float, errors: float, confidence: float = CONFIDENCE) -> float:
    """Errors to add to ``errors`` observed in ``cases`` for C4.5's pessimistic estimate: the
    upper limit, at the given confidence, of the binomial error rate (normal approximation with
    continuity correction; the exact limits for zero and fewer than one error), times ``cases``."""
    if cases <= 0:
        return 0.0
    if errors < 1e-6:
        return cases * (1 - confidence ** (1 / cases))
    if errors < 0.9999:
        at_zero = cases * (1 - confidence ** (1 / cases))
        return at_zero + errors * (added_errors(cases, 1.0, confidence) - at_zero)
    if errors + 0.5 >= cases:
        return 0.67 * (cases - errors)
    z2 = NormalDist().inv_cdf(1 - confidence) ** 2
    e = errors + 0.5
    upper = (e + z2 / 2 + math.sqrt(z2 * (e * (1 - e / cases) + z2 / 4))) / (cases + z2)
    return cases * upper - errors


def prune(node: Node, confidence: float = CONFIDENCE) -> float:
    """Error-based pruning in place, bottom-up; returns the subtree's estimated errors."""
    as_leaf = node.errors + added_errors(node.cases, node.errors, confidence)
    if node.attribute is None:
        return as_leaf
    as_tree = prune(node.low, confidence) + prune(node.high, confidence)
    if as_leaf <= as_tree + 0.1:
        node.attribute, node.low, node.high = None, None, None
        return as_leaf
    return as_tree


def build_tree(x: np.ndarray, y: np.ndarray, confidence: float | None = CONFIDENCE) -> Node:
    """C4.5: the grown tree, pruned at ``confidence`` (None: unpruned)."""
    tree = grow_tree(x, y)
    if confidence is not None:
        prune(tree, confidence)
    return tree


def all_attribute_levels(tree: Node, n_attributes: int) -> list[list[int]]:
    """Every depth at which each attribute splits (root = 0), sorted; [] where it is not used
    (Table 3.2 lists them all, e.g. "17,21,22")."""
    levels: list[set[int]] = [set() for _ in range(n_attributes)]
    stack = [(tree, 0)]
    while stack:
        node, depth = stack.pop()
        if node.attribute is None:
            continue
        levels[node.attribute].add(depth)
        stack += [(node.low, depth + 1), (node.high, depth + 1)]
    return [sorted(found) for found in levels]


def attribute_levels(tree: Node, n_attributes: int) -> np.ndarray:
    """The shallowest depth at which each attribute splits (root = 0); -1 where it is not used."""
    levels = np.full(n_attributes, -1)
    stack = [(tree, 0)]
    while stack:
        node, depth = stack.pop()
        if node.attribute is None:
            continue
        if levels[node.attribute] < 0 or depth < levels[node.attribute]:
            levels[node.attribute] = depth
        stack += [(node.low, depth + 1), (node.high, depth + 1)]
    return levels


def predict_classes(tree: Node, x: np.ndarray) -> np.ndarray:
    return np.array([tree.predict(row) for row in np.asarray(x, float)], dtype=object)


def error_rate(predicted: np.ndarray, true: np.ndarray) -> float:
    """The fraction of examples put in another class than their own (Table 3.3)."""
    if len(true) == 0:
        return float("nan")
    return float(np.mean([str(p) != str(t) for p, t in zip(predicted, true, strict=True)]))


def class_error_rates(tree: Node, x: np.ndarray, y: np.ndarray) -> dict[object, float]:
    """Per class: the fraction of its examples the tree puts in another class."""
    predicted = np.array([tree.predict(row) for row in np.asarray(x, float)], dtype=object)
    rates = {}
    for label in {str(v): v for v in y}.values():
        mask = np.array([str(v) == str(label) for v in y])
        rates[label] = float(np.mean([str(p) != str(label) for p in predicted[mask]]))
    return rates
