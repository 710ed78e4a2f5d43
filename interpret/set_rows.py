"""The taught examples grouped by pressed-sensor set, and the sets a touch can be covered by.
Qt-free.

``LocalMeaning`` answers a touch from the sets of faces it was taught with that the touch presses
(each set's examples in the order taught, then the examples whose mirror image is of the set).
``SetRows`` keeps every example's row filed under its set, kept up to date as examples are added
(a few at a time: inserted in place; a batch as large as a fair share of what is kept: filed
anew), so a set's rows are a slice.  ``sets_within`` finds the numbered sets that press only
faces a touch presses by looking up each combination of its pressed faces (of no more faces than
the largest set), up to ``SUBSETS_MAX`` of them: that costs the same at 100 examples and at
100,000, where gathering the candidate examples grows with them.  ``SetSensors`` holds the faces of
each set.
"""

from __future__ import annotations

import math
import sys

import numpy as np

SUBSETS_MAX = 255  # combinations of a touch's faces looked up at most; beyond, it is answered from its examples
REFILE_SHARE = 8  # a batch of more than 1/8 of the examples kept is filed anew, not inserted
WORD = (1 << 64) - 1


class SetRows:
    """Rows (examples, numbered in the order taught) by set: ``rows(s)`` rising."""

    def __init__(self) -> None:
        self._order = np.zeros(0, dtype=np.int64)  # the rows, set by set
        self._bounds = np.zeros(1, dtype=np.int64)  # set s's rows are _order[_bounds[s]:_bounds[s + 1]]

    def __len__(self) -> int:
        return len(self._order)

    def add(self, set_of: np.ndarray, n_sets: int) -> None:
        """File the rows ``len(self) .. len(set_of) - 1`` (``set_of``: every row's set) for ``n_sets`` sets."""
        first = len(self._order)
        bounds = self._bounds
        if len(bounds) < n_sets + 1:  # new sets: empty so far
            bounds = np.concatenate([bounds, np.full(n_sets + 1 - len(bounds), bounds[-1])])
        if len(set_of) - first > first // REFILE_SHARE:
            order = np.argsort(set_of, kind="stable")
            self._order = order
            self._bounds = np.searchsorted(set_of[order], np.arange(len(bounds)))
            return
        new_sets = set_of[first:]
        order = np.argsort(new_sets, kind="stable")  # each set's new rows rising, after its old ones
        self._order = np.insert(self._order, bounds[new_sets[order] + 1], first + order)
        self._bounds = bounds + np.concatenate([[0], np.cumsum(np.bincount(new_sets, minlength=len(bounds) - 1))])

    def rows(self, set_id: int) -> np.ndarray:
        """The rows of set ``set_id``, rising."""
        if set_id + 1 >= len(self._bounds):
            return self._order[:0]
        return self._order[self._bounds[set_id]:self._bounds[set_id + 1]]

    def grouped(self, own: list[int], mirrored: list[int]) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(rows, own counts, mirrored counts): for each k, the rows of set ``own[k]`` then those of set
        ``mirrored[k]`` (-1: none), one group after the other in one array."""
        order, bounds, n = self._order, self._bounds, len(own)
        sets = np.array([set_id for pair in zip(own, mirrored, strict=True) for set_id in pair], dtype=np.int64)
        filed = (sets >= 0) & (sets < len(bounds) - 1)
        at = np.where(filed, sets, 0)
        starts = bounds[at]
        counts = np.where(filed, bounds[at + 1] - starts, 0)
        pieces = [order[start:start + count] for start, count in zip(starts.tolist(), counts.tolist(), strict=True)
                  if count]
        return (np.concatenate(pieces) if pieces else order[:0]), counts[0:2 * n:2], counts[1:2 * n:2]


def sets_within(pressed: list[int], words: int, set_ids: dict[bytes, int], largest: int) -> list[int] | None:
    """The ids (rising) of the numbered sets (``set_ids``: a set's bit mask as ``words`` uint64
    words' bytes -> its id; none presses more than ``largest`` sensors) whose faces ``pressed`` all
    includes; None when that takes more than ``SUBSETS_MAX`` look-ups."""
    most = min(largest, len(pressed))
    if sum(math.comb(len(pressed), size) for size in range(1, most + 1)) > SUBSETS_MAX:
        return None
    masks = [0]  # the combinations of the pressed faces, as integers: bit s for sensor s
    for sensor in pressed:
        masks += [mask | 1 << sensor for mask in masks if mask.bit_count() < most]
    size, order = 8 * words, sys.byteorder  # the store's words are native uint64s, lowest sensors first
    if order == "little":
        keys = [mask.to_bytes(size, "little") for mask in masks[1:]]
    else:
        keys = [b"".join((mask >> 64 * w & WORD).to_bytes(8, order) for w in range(words)) for mask in masks[1:]]
    return sorted(found for key in keys if (found := set_ids.get(key)) is not None)


class SetSensors:
    """The sensors of each pressed-sensor set (``sets[i]``, rising), all in one array: a list of
    30k small arrays costs more to build than the rest of a 100k-example load."""

    def __init__(self):
        self._flat = np.zeros(16, dtype=np.int64)
        self._start = np.zeros(17, dtype=np.int64)
        self._count = 0
        self.largest = 0  # the most sensors a set presses

    def __len__(self) -> int:
        return self._count

    def __getitem__(self, index: int) -> np.ndarray:
        if not 0 <= index < self._count:
            raise IndexError(f"set {index}: {self._count} sets")
        return self._flat[self._start[index]:self._start[index + 1]]

    def containing(self, sensor: int) -> np.ndarray:
        """The ids (rising) of the sets that press ``sensor``."""
        hits = np.flatnonzero(self._flat[: self._start[self._count]] == sensor)
        return np.searchsorted(self._start[1: self._count + 1], hits, side="right")

    def sizes(self, indices: np.ndarray) -> np.ndarray:
        """How many sensors each of the sets ``indices`` presses."""
        return self._start[indices + 1] - self._start[indices]

    def extend(self, sensors: np.ndarray, sizes: np.ndarray) -> None:
        """Append ``len(sizes)`` sets: the first ``sizes[0]`` of ``sensors``, then the next ``sizes[1]``..."""
        used = int(self._start[self._count])
        if used + len(sensors) > len(self._flat):
            self._flat = np.concatenate([self._flat, np.zeros(max(len(self._flat), len(sensors)), np.int64)])
        if self._count + len(sizes) + 1 > len(self._start):
            self._start = np.concatenate([self._start, np.zeros(max(len(self._start), len(sizes)), np.int64)])
        self._flat[used:used + len(sensors)] = sensors
        self._start[self._count + 1:self._count + len(sizes) + 1] = used + np.cumsum(sizes)
        self._count += len(sizes)
        if len(sizes):
            self.largest = max(self.largest, int(np.max(sizes)))
