"""Where one touch was taught two meanings, the part of the context that tells them apart.  Qt-free.

The thesis's C4.5 analysis (Table 3.2) found users switching a touch's meaning on the joints
near the torso.  ``find_split`` takes the examples of one pressed-sensor set, groups their
changes in two by direction (two-means on unit vectors, seeded with the least alike pair), and
looks for one context component and threshold (a decision stump) that puts each group on its
own side, or failing that, a time: every example of one group taught after every one of the
other (a user who changed their mind).  It is accepted only when the two groups really differ
(mean directions' cosine below ``DIFFERENT_COSINE``), each side holds at least ``MIN_SIDE``
examples and at most ``MISPLACED`` of them fall on the wrong side.  A query then uses the
examples of its own side (of the latest group, for a split in time).
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

MIN_EXAMPLES = 4
MIN_SIDE = 2
DIFFERENT_COSINE = 0.3
MISPLACED = 0.1  # the share of the examples a split may put on the wrong side
ROUNDS = 4  # of two-means


class Split(NamedTuple):
    """Examples on the query's side: context component ``feature`` above ``threshold`` or not
    (``feature`` -1: a split in time, the examples from row ``threshold`` on)."""

    feature: int
    threshold: float

    def keep(self, rows: np.ndarray, contexts: np.ndarray, context: np.ndarray) -> np.ndarray:
        """The mask of ``rows`` (their ``contexts``) on the side of the query's ``context``."""
        if self.feature < 0:
            return rows >= self.threshold
        return (contexts[:, self.feature] > self.threshold) == (context[self.feature] > self.threshold)


def groups(deltas: np.ndarray) -> np.ndarray | None:
    """(len(deltas),) 0/1: the changes in two groups by direction; None when they all agree."""
    sizes = np.linalg.norm(deltas, axis=1)
    if np.any(sizes <= 1e-12):
        return None
    units = deltas / sizes[:, None]
    cosines = units @ units.T
    first, second = np.unravel_index(int(np.argmin(cosines)), cosines.shape)
    if cosines[first, second] >= DIFFERENT_COSINE:
        return None
    centres = units[[first, second]]
    labels = np.zeros(len(units), dtype=np.int64)
    for _ in range(ROUNDS):
        labels = np.argmax(units @ centres.T, axis=1)
        if labels.min() == labels.max():
            return None
        centres = np.array([units[labels == k].mean(axis=0) for k in (0, 1)])
    means = centres / np.linalg.norm(centres, axis=1, keepdims=True)
    return labels if float(means[0] @ means[1]) < DIFFERENT_COSINE else None


def find_split(contexts: np.ndarray, deltas: np.ndarray, rows: np.ndarray) -> Split | None:
    """The split of examples ``rows`` (rising; their ``contexts`` and ``deltas``), None without one."""
    count = len(rows)
    if count < MIN_EXAMPLES:
        return None
    labels = groups(deltas)
    if labels is None:
        return None
    allowed = int(MISPLACED * count)
    best: tuple[int, int, float] | None = None  # (misplaced, feature, threshold)
    for feature in range(contexts.shape[1]):
        order = np.argsort(contexts[:, feature], kind="stable")
        values, ordered = contexts[order, feature], labels[order]
        left = np.arange(1, count)  # a cut after the first k + 1 of the order leaves left[k] below it
        ones_left, ones = np.cumsum(ordered)[:-1], int(ordered.sum())
        # group 0 below and 1 above, or the other way round
        misplaced = np.minimum(ones_left + (count - left) - (ones - ones_left), (left - ones_left) + (ones - ones_left))
        cut_ok = (values[1:] > values[:-1]) & (left >= MIN_SIDE) & (count - left >= MIN_SIDE)
        if not cut_ok.any():
            continue
        misplaced = np.where(cut_ok, misplaced, count)
        k = int(np.argmin(misplaced))
        if misplaced[k] <= allowed and (best is None or misplaced[k] < best[0]):
            best = (int(misplaced[k]), feature, float(values[k] + values[k + 1]) / 2)
    if best is not None:
        return Split(best[1], best[2])
    latest = labels[-1]
    start = int(np.flatnonzero(labels != latest)[-1]) + 1  # the latest group's run at the end
    early_wrong = int(np.sum(labels[:start] == latest))
    if count - start >= MIN_SIDE and start >= MIN_SIDE and early_wrong <= allowed:
        return Split(-1, float(rows[start]))
    return None
