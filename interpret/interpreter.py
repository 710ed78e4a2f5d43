"""TouchInterpreter: one user's taught examples for one robot, answering touches with the
thesis kernel (interpret.kernel).  Qt-free.

Context (thesis 3.1, 4.2): the joint angles (m), the orientation as inclination and heading
(o = 2), and optionally the centre-of-mass velocity (v = 3, off by default as on the real robot).
Each context component is normalised by its spread in the stored examples: the population
standard deviation, with components that do not vary (spread < 1e-6) left unscaled.

Queries are fast for large databases: an inverted index lists, for every sensor, the examples whose
lowest pressed sensor it is, so a query looks only at the examples filed under one of its own
pressed sensors; each example's pressed-sensor set is a bit mask (one uint64 word per 64 sensors),
and those that need a sensor the query does not press (the kernel gives them zero weight) are
dropped with a few integer operations before any floating-point work. Examples are appended to
arrays grown by doubling, so adding one is O(1) amortised; ``add_many`` adds a batch at once.
"""

from __future__ import annotations

import numpy as np

SPREAD_FLOOR = 1e-6
WORD = (1 << 64) - 1


def sensor_masks(touches: np.ndarray, pressed: np.ndarray | None = None) -> np.ndarray:
    """Bit masks (E, words) of the pressed sensors (intensity > 0) of each row of ``touches``
    (``pressed``: ``touches > 0`` when the caller has it already)."""
    touches = np.atleast_2d(touches)
    n = touches.shape[1]
    words = max(1, (n + 63) // 64)
    bits = np.zeros((touches.shape[0], words * 64), dtype=bool)
    bits[:, :n] = touches > 0 if pressed is None else pressed
    return np.packbits(bits, axis=1, bitorder="little").view("<u8").astype(np.uint64, copy=False)


def pressed_products(touches: np.ndarray, pressed: np.ndarray) -> np.ndarray:
    """The product of each row's pressed intensities (1 for a row with none), over the pressed
    entries only: touches are sparse, so this is one pass over the few nonzero values."""
    rows, _ = np.nonzero(pressed)
    values = touches[pressed]
    products = np.ones(touches.shape[0])
    if len(values):
        starts = np.flatnonzero(np.r_[True, rows[1:] != rows[:-1]])
        products[rows[starts]] = np.multiply.reduceat(values, starts)
    return products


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
        self._products = np.ones(16)  # product of each example's pressed intensities
        self._norms: np.ndarray | None = None  # cached |c_i / spread|^2 (see _scaled_norms)
        self._spread2: np.ndarray | None = None  # cached spread()^2, dropped when examples are added
        self._masks = np.zeros((max(1, (n_sensors + 63) // 64), 16), dtype=np.uint64)  # (words, capacity)
        self._sum = np.zeros(self.n_context)
        self._sum_sq = np.zeros(self.n_context)
        # inverted index: for each sensor, the examples whose lowest pressed sensor it is
        self._filed = [np.zeros(4, dtype=np.int64) for _ in range(n_sensors)]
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

    def add_many(self, touches: np.ndarray, contexts: np.ndarray, deltas: np.ndarray, checked: bool = False) -> None:
        """Add a batch of examples (E, n), (E, c), (E, m) in one pass (the editor loads 100k at start);
        ``checked``: the caller has already passed them through ``_checked``."""
        if not checked:
            touches, contexts, deltas = self._checked(touches, contexts, deltas)
        count = touches.shape[0]
        if self._count + count > self._touches.shape[0]:
            self._grow(self._count + count)
        rows = slice(self._count, self._count + count)
        self._touches[rows] = touches
        self._contexts[rows] = contexts
        self._deltas[rows] = deltas
        pressed = touches > 0
        self._masks[:, rows] = sensor_masks(touches, pressed).T
        self._products[rows] = pressed_products(touches, pressed)
        self._sum += contexts.sum(axis=0)
        self._spread2 = None
        self._sum_sq += np.einsum("ij,ij->j", contexts, contexts)
        lowest = np.argmax(pressed, axis=1)
        order = np.argsort(lowest, kind="stable")
        sensors, starts = np.unique(lowest[order], return_index=True)
        for sensor, chunk in zip(sensors, np.split(order + self._count, starts[1:]), strict=True):
            self._file(int(sensor), chunk)
        self._count += count

    def _checked(self, touches, contexts, deltas) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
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
        if touches.size and not (touches.min() >= 0 and touches.max() <= 1):
            bad = np.flatnonzero(np.any((touches < 0) | (touches > 1), axis=1))
            raise ValueError(f"example {bad[0]}.touch: expected intensities in [0, 1]")
        if touches.size and not touches.max(axis=1).all():
            bad = np.flatnonzero(~np.any(touches > 0, axis=1))
            raise ValueError(f"example {bad[0]}.touch: expected at least one pressed sensor")
        return touches, contexts, deltas

    def _file(self, sensor: int, examples: np.ndarray) -> None:
        used = self._filed_count[sensor]
        filed = self._filed[sensor]
        if used + len(examples) > len(filed):
            grown = np.zeros(max(2 * len(filed), used + len(examples)), dtype=np.int64)
            grown[:used] = filed[:used]
            self._filed[sensor] = filed = grown
        filed[used:used + len(examples)] = examples
        self._filed_count[sensor] = used + len(examples)

    def _grow(self, minimum: int = 0) -> None:
        size = max(2 * self._touches.shape[0], minimum)
        for name in ("_touches", "_contexts", "_deltas"):
            old = getattr(self, name)
            new = np.zeros((size, old.shape[1]), dtype=old.dtype)
            new[: old.shape[0]] = old
            setattr(self, name, new)
        products = np.ones(size)
        products[: len(self._products)] = self._products
        self._products = products
        masks = np.zeros((self._masks.shape[0], size), dtype=np.uint64)
        masks[:, : self._masks.shape[1]] = self._masks
        self._masks = masks

    def spread(self) -> np.ndarray:
        """Population standard deviation of each context component over the stored examples."""
        if self._count == 0:
            return np.ones(self.n_context)
        mean = self._sum / self._count
        var = np.maximum(self._sum_sq / self._count - mean**2, 0.0)
        std = np.sqrt(var)
        return np.where(std < SPREAD_FLOOR, 1.0, std)

    def candidates(self, touch: np.ndarray) -> np.ndarray:
        """Indices (ascending) of the examples whose pressed sensors are all pressed by ``touch``."""
        touch = np.asarray(touch, float).reshape(self.n_sensors)
        return self._candidates(np.flatnonzero(touch > 0))

    def _candidates(self, pressed: np.ndarray) -> np.ndarray:
        """``candidates`` for the query's pressed sensors ``pressed`` (ascending indices)."""
        if len(pressed) == 0 or self._count == 0:
            return np.zeros(0, dtype=np.int64)
        pressed = pressed.tolist()
        filed = [self._filed[s][: self._filed_count[s]] for s in pressed]
        index = np.concatenate(filed) if len(filed) > 1 else filed[0]
        query = [0] * self._masks.shape[0]  # the query's bit mask as Python integers, one per word
        for s in pressed:
            query[s >> 6] |= 1 << (s & 63)
        outside = self._masks[0].take(index) & np.uint64(~query[0] & WORD)
        for word in range(1, len(query)):
            outside |= self._masks[word].take(index) & np.uint64(~query[word] & WORD)
        return np.sort(index[outside == 0])

    def weights(self, touch: np.ndarray, context: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(indices, kernel weights) of the examples that can answer ``touch`` in ``context``.

        The kernel of interpret.kernel.omega restricted to the candidates: each presses only
        sensors the query presses, so the ratio runs over the query's pressed columns and the
        unexplained part is the query's total squared intensity minus that of the shared sensors."""
        touch = np.asarray(touch, float).reshape(self.n_sensors)
        columns = np.flatnonzero(touch > 0)
        index = self._candidates(columns)
        if len(index) == 0:
            return index, np.zeros(0)
        query = touch[columns]
        width = self._touches.shape[1]
        shared = self._touches.ravel().take((index[:, None] * width + columns).ravel()).reshape(len(index), -1)
        pressed = (shared > 0).astype(float)
        ratio = np.exp(pressed @ np.log(query)) / self._products.take(index)
        unexplained = np.maximum(float(query @ query) - pressed @ (query * query), 0.0)
        # ||(c_i - c*) / s||^2 = |c_i / s|^2 - 2 c_i . c* / s^2 + |c* / s|^2, with |c_i / s|^2 cached
        context = np.asarray(context, float).reshape(self.n_context)
        scaled_query = context / self._squared_spread()
        cross = self._contexts.take(index, axis=0) @ scaled_query
        distance2 = np.maximum(self._scaled_norms().take(index) - 2 * cross + float(context @ scaled_query), 0.0)
        return index, ratio / (1.0 + np.sqrt(distance2 + unexplained))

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
        index, w = self.weights(touch, context)
        if len(index) == 0:
            return np.zeros(self.n_joints)
        return w @ self._deltas.take(index, axis=0)
