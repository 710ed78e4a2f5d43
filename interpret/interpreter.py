"""TouchInterpreter: one user's taught examples for one robot, answering touches with the
thesis kernel (interpret.kernel).  Qt-free.

Context (thesis 3.1, 4.2): the joint angles (m), the orientation as inclination and heading
(o = 2), and optionally the centre-of-mass velocity (v = 3, off by default as on the real robot).
Each context component is normalised by its spread in the stored examples: the population
standard deviation, with components that do not vary (spread < 1e-6) left unscaled.

Queries are fast for large databases: an inverted index lists, for every sensor, the examples whose
lowest pressed sensor it is, so a query looks only at the examples filed under one of its own
pressed sensors; each example's pressed-sensor set is a bit mask (one uint64 word per 64 sensors),
filed beside it so that a query reads its sensors' masks as a few contiguous blocks, and those
that need a sensor the query does not press (the kernel gives them zero weight) are dropped with a
few integer operations before any floating-point work. Examples are appended to
arrays grown by doubling, so adding one is O(1) amortised; ``add_many`` adds a batch at once.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

SPREAD_FLOOR = 1e-6
WORD = (1 << 64) - 1
SPARSE_PAIRS = 32


class Pressed(NamedTuple):
    """The pressed entries (intensity > 0) of a batch of touches (E, n), in row-major order: touches
    are sparse (a few of 90-140 sensors), so a batch's masks, products and moments are computed
    from these few entries, not from the dense rows."""

    rows: np.ndarray  # (P,) the row of each entry, ascending
    sensors: np.ndarray  # (P,) its sensor, ascending within a row
    values: np.ndarray  # (P,) its intensity
    starts: np.ndarray  # (E + 1,) row r's entries are [starts[r], starts[r + 1])

    @classmethod
    def of(cls, touches: np.ndarray) -> Pressed:
        touches = np.atleast_2d(touches)
        flat = touches.ravel()
        entries = np.flatnonzero(flat > 0)  # a flat scan: faster than a 2-D nonzero
        rows, sensors = np.divmod(entries, max(1, touches.shape[1]))
        return cls.from_entries(rows, sensors, flat[entries], touches.shape[0])

    @classmethod
    def from_entries(cls, rows, sensors, values, n_rows: int) -> Pressed:
        return cls(rows, sensors, values, np.searchsorted(rows, np.arange(n_rows + 1)))

    def counts(self) -> np.ndarray:
        """(E,) the number of pressed sensors of each row."""
        return np.diff(self.starts)

    def subset(self, keep_entries: np.ndarray | None = None, keep_rows: np.ndarray | None = None) -> Pressed:
        """The entries ``keep_entries`` (bool, P) of the rows ``keep_rows`` (bool, E), rows renumbered."""
        n_rows = len(self.starts) - 1
        keep = np.ones(len(self.rows), bool) if keep_entries is None else keep_entries.copy()
        renumber = np.arange(n_rows)
        if keep_rows is not None:
            keep &= keep_rows[self.rows]
            renumber = np.cumsum(keep_rows) - 1
            n_rows = int(keep_rows.sum())
        return Pressed.from_entries(renumber[self.rows[keep]], self.sensors[keep], self.values[keep], n_rows)

    def row_max(self) -> np.ndarray:
        """(E,) the strongest intensity of each row (0 for a row with none)."""
        strongest = np.zeros(len(self.starts) - 1)
        np.maximum.at(strongest, self.rows, self.values)
        return strongest

    def masks(self, n_sensors: int) -> np.ndarray:
        """Bit masks (E, words) of the pressed sensors, bit s of word s // 64 for sensor s."""
        words = max(1, (n_sensors + 63) // 64)
        masks = np.zeros((len(self.starts) - 1, words), dtype=np.uint64)
        if len(self.rows):
            bits = np.left_shift(np.uint64(1), (self.sensors & 63).astype(np.uint64))
            cell = self.rows * words + (self.sensors >> 6)  # ascending: one run per (row, word)
            first = np.flatnonzero(np.r_[True, cell[1:] != cell[:-1]])
            masks.ravel()[cell[first]] = np.bitwise_or.reduceat(bits, first)
        return masks

    def log_products(self) -> np.ndarray:
        """(E,) the log of the product of each row's pressed intensities (0 for a row with none): a
        sum of logs, since the product of many light presses underflows to 0."""
        logs = np.zeros(len(self.starts) - 1)
        filled = self.counts() > 0
        if filled.any():
            logs[filled] = np.add.reduceat(np.log(self.values), self.starts[:-1][filled])
        return logs

    def lowest(self) -> np.ndarray:
        """(E,) each row's lowest pressed sensor (rows must press one)."""
        return self.sensors[self.starts[:-1]]


def ridge_moments(touches: np.ndarray, contexts: np.ndarray, deltas: np.ndarray, pressed: Pressed | None = None
                  ) -> tuple[np.ndarray, np.ndarray]:
    """(X^T X, X^T Y) of ridge regression on X = [touch, context], Y = deltas, block by block
    (building X would copy every row).  With the touches' ``pressed`` entries, the touch block sums
    the products of the pairs of entries of each row: a few per touch, against n^2 for the dense
    product; touches pressing many sensors each (over ``SPARSE_PAIRS`` pairs a row) take the dense one."""
    n = touches.shape[1]
    gram = np.empty((n + contexts.shape[1],) * 2)
    counts = None if pressed is None else pressed.counts()
    if counts is not None and counts @ counts <= SPARSE_PAIRS * len(counts):
        rows, sensors, values = pressed.rows, pressed.sensors, pressed.values
        per_entry = counts[rows]  # entry p pairs with the per_entry[p] entries of its row, its own included
        first = np.repeat(np.arange(len(rows)), per_entry)
        block = np.repeat(np.cumsum(per_entry) - per_entry, per_entry)
        second = pressed.starts[rows[first]] + np.arange(len(first)) - block
        gram[:n, :n] = np.bincount(sensors[first] * n + sensors[second], values[first] * values[second],
                                   n * n).reshape(n, n)
    else:
        gram[:n, :n] = touches.T @ touches
    gram[n:, :n] = contexts.T @ touches  # (row-major rows) this way round multiplies about twice as fast
    gram[:n, n:] = gram[n:, :n].T
    gram[n:, n:] = contexts.T @ contexts
    return gram, np.vstack([(deltas.T @ touches).T, contexts.T @ deltas])


def _unchanging(rows: np.ndarray) -> bool:
    """Whether ``rows`` can be kept as they are: float64, C-contiguous, read-only and owning their data
    or viewing read-only data (nothing writes to them through this array or its base)."""
    base = rows.base
    return (rows.dtype == np.float64 and rows.flags.c_contiguous and not rows.flags.writeable
            and (base is None or (isinstance(base, np.ndarray) and not base.flags.writeable)))


def mask_words(sensors, words: int) -> list[int]:
    """The bit mask of ``sensors`` (ints) as ``words`` Python integers, bit s % 64 of word s // 64,
    as the store keeps the examples' masks."""
    out = [0] * words
    for sensor in sensors:
        out[sensor >> 6] |= 1 << (sensor & 63)
    return out


def spread_of(count: int, total: np.ndarray, squares: np.ndarray) -> np.ndarray:
    """Population standard deviation of each component from ``count`` vectors' sum and sum of
    squares; 1 for a component that does not vary (below ``SPREAD_FLOOR``) and when there are none."""
    return spreads_of(np.array([count]), np.asarray(total)[None], np.asarray(squares)[None])[0]


def spreads_of(counts: np.ndarray, totals: np.ndarray, squares: np.ndarray) -> np.ndarray:
    """``spread_of`` of each row: counts (R,), totals and squares (R, C); the same numbers."""
    counts = np.asarray(counts)[:, None]
    with np.errstate(divide="ignore", invalid="ignore"):
        mean = totals / counts
        std = np.sqrt(np.maximum(squares / counts - mean**2, 0.0))
    return np.where((std < SPREAD_FLOOR) | (counts == 0), 1.0, std)


class TouchInterpreter:
    """Examples (touch, context, delta) and the kernel prediction of a posture change."""

    def __init__(self, n_sensors: int, n_joints: int, use_com_velocity: bool = False):
        self.n_sensors = n_sensors
        self.n_joints = n_joints
        self.use_com_velocity = use_com_velocity
        self.n_context = n_joints + 2 + (3 if use_com_velocity else 0)
        self._count = 0
        self._touches = np.zeros((16, n_sensors))
        self._contexts = np.zeros((16, self.n_context))
        self._deltas = np.zeros((16, n_joints))
        self._log_products = np.zeros(16)  # log of the product of each example's pressed intensities
        self._norms: np.ndarray | None = None  # cached |c_i / spread|^2 (see _scaled_norms)
        self._spread2: np.ndarray | None = None  # cached spread()^2, dropped when examples are added
        self._sum = np.zeros(self.n_context)
        self._sum_sq = np.zeros(self.n_context)
        # inverted index: for each sensor, the examples whose lowest pressed sensor it is, and their
        # bit masks (words, capacity)
        self._words = max(1, (n_sensors + 63) // 64)
        self._filed = [np.zeros(4, dtype=np.int64) for _ in range(n_sensors)]
        self._filed_masks = [np.zeros((self._words, 4), dtype=np.uint64) for _ in range(n_sensors)]
        self._filed_count = np.zeros(n_sensors, dtype=np.int64)

    @property
    def n_examples(self) -> int:
        return self._count

    @property
    def touches(self) -> np.ndarray:
        return self._touches[: self._count]

    @property
    def contexts(self) -> np.ndarray:
        return self._contexts[: self._count]

    @property
    def deltas(self) -> np.ndarray:
        return self._deltas[: self._count]

    def context(self, posture: np.ndarray, orientation: np.ndarray | None = None,
                com_velocity: np.ndarray | None = None) -> np.ndarray:
        """The raw (unnormalised) context vector for a posture, orientation and CoM velocity."""
        parts = [np.asarray(posture, float).reshape(self.n_joints),
                 np.zeros(2) if orientation is None else np.asarray(orientation, float).reshape(2)]
        if self.use_com_velocity:
            parts.append(np.zeros(3) if com_velocity is None else np.asarray(com_velocity, float).reshape(3))
        return np.concatenate(parts)

    def add(self, touch: np.ndarray, context: np.ndarray, delta: np.ndarray) -> None:
        """Add one example; the arrays, the index and the normalisation are updated incrementally."""
        self.add_many(np.asarray(touch, float).reshape(1, self.n_sensors),
                      np.asarray(context, float).reshape(1, self.n_context),
                      np.asarray(delta, float).reshape(1, self.n_joints))

    def add_many(self, touches: np.ndarray, contexts: np.ndarray, deltas: np.ndarray, checked: bool = False,
                 pressed: Pressed | None = None) -> np.ndarray:
        """Add a batch of examples (E, n), (E, c), (E, m) in one pass (the editor loads 100k at start);
        ``checked``: the caller has already passed them through ``_validated``, which gave ``pressed``.
        Returns the batch's bit masks (E, words), made for the index anyway."""
        if not checked:
            touches, contexts, deltas, pressed = self._validated(touches, contexts, deltas)
        elif pressed is None:
            pressed = Pressed.of(touches)
        count = touches.shape[0]
        if count == 0:
            return np.zeros((0, self._words), dtype=np.uint64)
        rows = slice(self._count, self._count + count)
        if self._count == 0 and all(_unchanging(rows) for rows in (touches, contexts, deltas)):
            # a load (a meaning store's reading, read-only) is kept as it is: the next example added grows
            # the arrays, so nothing is ever written into it
            self._touches, self._contexts, self._deltas = touches, contexts, deltas
            self._log_products = np.zeros(count)
        else:
            if self._count + count > self._touches.shape[0]:
                self._grow(self._count + count)
            self._touches[rows] = touches
            self._contexts[rows] = contexts
            self._deltas[rows] = deltas
        self._log_products[rows] = pressed.log_products()
        self._sum += contexts.sum(axis=0)
        self._spread2 = None
        self._sum_sq += np.einsum("ij,ij->j", contexts, contexts)
        lowest = pressed.lowest()
        order = np.argsort(lowest, kind="stable")
        sensors, starts = np.unique(lowest[order], return_index=True)
        masks = pressed.masks(self.n_sensors).T  # (words, count)
        for sensor, chunk in zip(sensors, np.split(order, starts[1:]), strict=True):
            self._file(int(sensor), chunk + self._count, masks[:, chunk])
        self._count += count
        return masks.T

    def _validated(self, touches, contexts, deltas) -> tuple[np.ndarray, np.ndarray, np.ndarray, Pressed]:
        """The batch as float arrays of the right widths, and the touches' pressed entries; raises
        ValueError naming the first bad example and field."""
        touches = np.asarray(touches, float).reshape(-1, self.n_sensors)
        contexts = np.asarray(contexts, float).reshape(-1, self.n_context)
        deltas = np.asarray(deltas, float).reshape(-1, self.n_joints)
        if not touches.shape[0] == contexts.shape[0] == deltas.shape[0]:
            raise ValueError(f"examples: {touches.shape[0]} touches, {contexts.shape[0]} contexts and "
                             f"{deltas.shape[0]} deltas; expected the same number of each")
        for name, rows in (("touch", touches), ("context", contexts), ("delta", deltas)):
            if np.isfinite(rows.sum()):  # one pass when all are finite (an inf - inf or NaN sum is not)
                continue
            bad = np.flatnonzero(~np.all(np.isfinite(rows), axis=1))
            if len(bad):
                raise ValueError(f"example {bad[0]}.{name}: expected finite touch, context and delta")
        pressed = Pressed.of(touches)
        if touches.size and not (touches.min() >= 0 and (pressed.values.max(initial=0.0) <= 1)):
            bad = np.flatnonzero(np.any((touches < 0) | (touches > 1), axis=1))
            raise ValueError(f"example {bad[0]}.touch: expected intensities in [0, 1]")
        if touches.shape[0] and not pressed.counts().all():
            raise ValueError(f"example {np.flatnonzero(pressed.counts() == 0)[0]}.touch: expected at least one "
                             "pressed sensor")
        return touches, contexts, deltas, pressed

    def _file(self, sensor: int, examples: np.ndarray, masks: np.ndarray) -> None:
        """File ``examples`` (ids) and their bit ``masks`` (words, len) under ``sensor``."""
        used = self._filed_count[sensor]
        filed, filed_masks = self._filed[sensor], self._filed_masks[sensor]
        if used + len(examples) > len(filed):
            size = max(2 * len(filed), used + len(examples))
            self._filed[sensor] = np.zeros(size, dtype=np.int64)
            self._filed[sensor][:used] = filed[:used]
            self._filed_masks[sensor] = np.zeros((self._words, size), dtype=np.uint64)
            self._filed_masks[sensor][:, :used] = filed_masks[:, :used]
            filed, filed_masks = self._filed[sensor], self._filed_masks[sensor]
        filed[used:used + len(examples)] = examples
        filed_masks[:, used:used + len(examples)] = masks
        self._filed_count[sensor] = used + len(examples)

    def _grow(self, minimum: int = 0) -> None:
        size = max(2 * self._touches.shape[0], minimum)
        for name in ("_touches", "_contexts", "_deltas"):
            old = getattr(self, name)
            new = np.zeros((size, old.shape[1]), dtype=old.dtype)
            new[: old.shape[0]] = old
            setattr(self, name, new)
        log_products = np.zeros(size)
        log_products[: len(self._log_products)] = self._log_products
        self._log_products = log_products

    def spread(self) -> np.ndarray:
        """Population standard deviation of each context component over the stored examples."""
        return spread_of(self._count, self._sum, self._sum_sq)

    def candidates(self, touch: np.ndarray) -> np.ndarray:
        """Indices (ascending) of the examples whose pressed sensors are all pressed by ``touch``."""
        touch = np.asarray(touch, float).reshape(self.n_sensors)
        return self._candidates(np.flatnonzero(touch > 0))

    def _candidates(self, pressed: np.ndarray, with_masks: bool = False, ordered: bool = True):
        """``candidates`` for the query's pressed sensors ``pressed`` (ascending indices); with
        ``with_masks``, (those, their bit masks (words, len)), gathered to filter them anyway.
        Not ``ordered``: rising within the examples of each pressed sensor's file (so within the
        examples of one pressed-sensor set, all filed under its lowest sensor), not overall, which
        saves a sort (docs/local-meaning.md, Query speed)."""
        words = self._words
        if len(pressed) == 0 or self._count == 0:
            index = np.zeros(0, dtype=np.int64)
            return (index, np.zeros((words, 0), dtype=np.uint64)) if with_masks else index
        pressed = pressed.tolist()
        counts = self._filed_count
        if len(pressed) > 1:
            index = np.concatenate([self._filed[s][: counts[s]] for s in pressed])
            masks = np.concatenate([self._filed_masks[s][:, : counts[s]] for s in pressed], axis=1)
        else:
            only = pressed[0]
            index, masks = self._filed[only][: counts[only]], self._filed_masks[only][:, : counts[only]]
        query = mask_words(pressed, words)
        outside = masks[0] & np.uint64(~query[0] & WORD)
        for word in range(1, words):
            outside |= masks[word] & np.uint64(~query[word] & WORD)
        inside = np.flatnonzero(outside == 0)
        chosen = index.take(inside)
        if ordered:
            order = np.argsort(chosen)
            inside, chosen = inside[order], chosen[order]
        return (chosen, masks.take(inside, axis=1)) if with_masks else chosen

    def weights(self, touch: np.ndarray, context: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(indices, kernel weights) of the examples that can answer ``touch`` in ``context``.

        The kernel of interpret.kernel.omega restricted to the candidates: each presses only
        sensors the query presses, so the ratio runs over the query's pressed columns (which of
        them a candidate presses is read from its bit mask) and the unexplained part is the
        query's total squared intensity minus that of the shared sensors."""
        return self._kernel_weights(touch, context, ordered=True)

    def _kernel_weights(self, touch: np.ndarray, context: np.ndarray, ordered: bool) -> tuple[np.ndarray, np.ndarray]:
        """``weights``, the indices ascending only if ``ordered`` (``_candidates``)."""
        touch = np.asarray(touch, float).reshape(self.n_sensors)
        columns = np.flatnonzero(touch > 0)
        index, masks = self._candidates(columns, with_masks=True, ordered=ordered)
        if len(index) == 0:
            return index, np.zeros(0)
        query = touch[columns]
        bits = masks[columns >> 6] >> (columns & 63).astype(np.uint64)[:, None]  # (columns, candidates)
        # the log intensity ratio's numerator and the shared squared intensity, in one product
        logs, shared = np.array([np.log(query), query * query]) @ (bits & np.uint64(1)).astype(float)
        # ||(c_i - c*) / s||^2 = |c_i / s|^2 - 2 c_i . c* / s^2 + |c* / s|^2, with |c_i / s|^2 cached,
        # plus the unexplained part |q|^2 - shared: both >= 0, so one floor at 0 takes rounding off both
        context = np.asarray(context, float).reshape(self.n_context)
        scaled_query = context / self._squared_spread()
        distance2 = self._scaled_norms().take(index) - shared
        distance2 -= 2 * (self._contexts.take(index, axis=0) @ scaled_query)
        distance2 += float(context @ scaled_query) + float(query @ query)
        with np.errstate(over="ignore"):  # a ratio past 1e308 (an example pressed at 1e-310) is inf, as it is
            ratio = np.exp(logs - self._log_products.take(index))  # in logs: many light presses do not underflow
        return index, ratio / (1.0 + np.sqrt(np.maximum(distance2, 0.0)))

    def _squared_spread(self) -> np.ndarray:
        """``spread() ** 2``, kept until examples are added."""
        if self._spread2 is None:
            self._spread2 = self.spread() ** 2
        return self._spread2

    def _scaled_norms(self) -> np.ndarray:
        """|c_i / spread|^2 of every example, recomputed when examples were added since."""
        if self._norms is None or len(self._norms) != self._count:
            self._norms = (self.contexts**2) @ (1.0 / self._squared_spread())
        return self._norms

    def interpret(self, touch: np.ndarray, context: np.ndarray) -> np.ndarray:
        """Posture change (rad, n_joints) for a touch in a raw context; zeros with no examples."""
        index, w = self._kernel_weights(touch, context, ordered=False)  # a sum: any order
        if len(index) == 0:
            return np.zeros(self.n_joints)
        with np.errstate(invalid="ignore", over="ignore"):  # an infinite weight gives inf or NaN: the caller refuses it
            return w @ self._deltas.take(index, axis=0)
