"""LocalMeaning: the project's own touch interpreter (``make("default", ...)``).  Qt-free.

What it changes from the thesis kernel, each kept because it measured better
(benchmarks/interpreters.py):

1. Normalised, not summed, within one pressed-sensor set.  The kernel adds every matching example,
   so the more often a touch is taught the larger its answer grows; here the examples that press
   exactly the same sensors are averaged (Nadaraya-Watson), each scaled by the intensity ratio
   (capped at ``MAX_RATIO``) so a harder push still means a larger change (the thesis's second
   criterion).
2. Superposition without halving.  A touch is split greedily into the largest taught sensor sets
   it contains; their answers add up, so two faces taught apart and pressed together give the
   whole of both changes (the kernel gives about half of each).
3. Local where dense, broad where sparse.  The context weight is a Gaussian whose bandwidth is the
   distance to the ``NEIGHBOURS``-th nearest example of the same set (at least ``MIN_BANDWIDTH``,
   in units of the context's spread): meanings that depend on the posture are followed where the
   user taught many, a lone example still answers everywhere.
4. Intensity closeness.  Examples pressed about as hard as the query weigh more, which follows
   meanings that do not grow in proportion to the press.
5. Light contacts (intensity <= ``LIGHT``) beside a firmer press are dropped, from examples and
   queries alike: a brushed neighbouring face does not make a new, never-taught touch.
6. Left-right symmetry (option ``mirror``): every example is also stored mirrored, at weight
   ``MIRROR_WEIGHT`` against real ones, so a meaning taught on the left arm answers on the right,
   as long as the user's two sides agree: decided per pair of mirror-image sets from the
   comparisons of that pair, with the user's overall agreement (``symmetric``) as the prior, so
   one asymmetric pair does not switch the mirror off (or on) everywhere.
7. Where no taught set covers a pressed sensor, ridge regression (Eq. 3.4) on [touch, context]
   answers for it (its touch coefficients; the whole of it when nothing is covered), so a touch
   never taught still gets the linear guess, and a low confidence.

Confidence: the share of the pressed intensity covered by taught sets, each share times its
support 1 - exp(-sum_i k_i), with k_i = prior_i exp(-d_i^2 / (2 b^2 c)): d_i the normalised context
distance of example i, c the number of context components, b = ``CONFIDENCE_BANDWIDTH`` (so a typical
component two spreads away gives e^-1/2), prior_i its intensity closeness (and ``MIRROR_WEIGHT``
for mirror images).  One example of the same touch in the same posture gives 0.63.
"""

from __future__ import annotations

import numpy as np

from interpret.interpreter import Pressed, TouchInterpreter, ridge_moments

NEIGHBOURS = 3
MIN_BANDWIDTH = 0.5
RIDGE_ALPHA = 0.1
RIDGE_CONTEXT = True
INTENSITY_SIGMA = 0.5  # in log intensity ratio
MIRROR_WEIGHT = 0.3
MAX_RATIO = 3.0  # intensity ratios beyond this are taken as this
LIGHT = 0.1
SYMMETRY_CHECKS = 256  # examples of a batch compared with the other side's mirror image
SYMMETRY_TRUST = 0.3  # mean cosine
SYMMETRY_PRIOR = (0.6, 3)  # (cosine, count) of the pseudo-comparisons
CONFIDENCE_BANDWIDTH = 2.0  # per context component, in units of its spread


class LocalMeaning:
    """Examples (touch, context, delta) answered set by set with a local normalised kernel."""

    name = "local-meaning"

    def __init__(self, n_sensors: int, n_joints: int, mirror: tuple | None = None,
                 sensor_joints: np.ndarray | None = None):
        self.n_sensors = n_sensors
        self.n_joints = n_joints
        self._store = TouchInterpreter(n_sensors, n_joints)
        self.n_context = self._store.n_context
        self._mirror = None if mirror is None else self._checked_mirror(mirror)
        self._real = np.zeros(16, dtype=bool)
        self._set_of = np.zeros(16, dtype=np.int64)  # example -> id of its pressed-sensor set
        self._set_ids: dict[bytes, int] = {}
        self._set_sensors = SetSensors()
        self._set_bits: list[int] = []  # the same sets as Python integers, bit s for sensor s
        self._count = 0
        size = n_sensors + self.n_context  # X^T X and X^T Y of ridge regression on X = [touch, context]
        self._gram = np.zeros((size, size))
        self._cross = np.zeros((size, n_joints))
        self._ridge: np.ndarray | None = None
        self._symmetry = [0.0, 0]  # (sum of cosines, count) comparing the two sides
        self._pair_symmetry: dict[int, list] = {}  # the same per pair of mirror-image sets (_pair_key)

    def _checked_mirror(self, mirror) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        sensor_perm, joint_perm, joint_sign = (np.asarray(a) for a in mirror)
        for name, perm, size in (("sensor_perm", sensor_perm, self.n_sensors),
                                 ("joint_perm", joint_perm, self.n_joints)):
            if perm.shape != (size,) or sorted(perm.tolist()) != list(range(size)):
                raise ValueError(f"mirror.{name}: expected a permutation of {size} indices")
        if joint_sign.shape != (self.n_joints,) or not np.all(np.isin(joint_sign, (-1, 1))):
            raise ValueError(f"mirror.joint_sign: expected {self.n_joints} signs (+1 or -1)")
        return sensor_perm.astype(np.int64), joint_perm.astype(np.int64), joint_sign.astype(float)

    @property
    def n_examples(self) -> int:
        """Examples taught (mirror images not counted)."""
        return int(self._real[: self._count].sum())

    def context(self, posture: np.ndarray, orientation: np.ndarray | None = None) -> np.ndarray:
        """The raw context vector: posture (rad) and (inclination, heading)."""
        return self._store.context(posture, orientation)

    # -- teaching -----------------------------------------------------------------------------

    def teach(self, touch: np.ndarray, context: np.ndarray, delta: np.ndarray) -> None:
        self.teach_many(np.asarray(touch, float)[None], np.asarray(context, float)[None],
                        np.asarray(delta, float)[None])

    add = teach

    def teach_many(self, touches: np.ndarray, contexts: np.ndarray, deltas: np.ndarray) -> None:
        """Add a batch of taught examples (and their mirror images) in one pass."""
        touches, contexts, deltas, pressed = self._store._validated(touches, contexts, deltas)
        touches, pressed = firm_pressed(touches, pressed)
        first = self._count
        self._store.reserve(first + len(touches) * (1 if self._mirror is None else 2))  # grown once, not twice
        self._append(touches, contexts, deltas, pressed, real=True)
        rows = slice(first, first + len(touches))  # the store's contiguous copies multiply fastest
        gram, cross = ridge_moments(self._store._touches[rows], self._store._contexts[rows], self._store._deltas[rows],
                                     pressed)
        self._gram += gram
        self._cross += cross
        self._ridge = None
        if self._mirror is None:
            return
        sensor_perm, joint_perm, joint_sign = self._mirror
        # the mirror image presses sensor j where the example pressed sensor_perm[j]
        mirrored_sensor = np.argsort(sensor_perm)[pressed.sensors]
        order = np.lexsort((mirrored_sensor, pressed.rows))
        mirrored = Pressed(pressed.rows, mirrored_sensor[order], pressed.values[order], pressed.starts)
        changed = mirrored.sensors != pressed.sensors
        differs = np.zeros(len(touches), bool)  # a set that is its own mirror: skip
        differs[pressed.rows[changed]] = True
        m = self.n_joints
        rows = np.flatnonzero(differs)
        contexts_m = np.hstack([joint_sign * contexts[rows][:, joint_perm], contexts[rows, m:m + 1],
                                -contexts[rows, m + 1:]])
        self._append(touches[np.ix_(rows, sensor_perm)], contexts_m, joint_sign * deltas[np.ix_(rows, joint_perm)],
                     mirrored.subset(keep_rows=differs), real=False)
        checked = np.unique(np.linspace(0, len(touches) - 1, min(len(touches), SYMMETRY_CHECKS)).astype(int))
        for k in checked:
            self._check_symmetry(first + int(k))

    add_many = teach_many

    def _append(self, touches, contexts, deltas, pressed: Pressed, real: bool) -> None:
        count = touches.shape[0]
        if count == 0:
            return
        self._store.add_many(touches, contexts, deltas, checked=True, pressed=pressed)
        if self._count + count > len(self._real):  # grown once to fit the batch
            size = max(2 * len(self._real), self._count + count)
            self._real = np.concatenate([self._real, np.zeros(size - len(self._real), bool)])
            self._set_of = np.concatenate([self._set_of, np.zeros(size - len(self._set_of), np.int64)])
        rows = slice(self._count, self._count + count)
        self._real[rows] = real
        keys, inverse = unique_rows(self._store._masks[:, rows].T)  # the store has just made them
        raws = np.ascontiguousarray(keys).view(np.dtype((np.void, keys.shape[1] * keys.itemsize))).ravel().tolist()
        ids = np.array([self._set_ids.get(raw, -1) for raw in raws] if self._set_ids else [-1] * len(raws),
                       dtype=np.int64)
        fresh = np.flatnonzero(ids < 0)
        if len(fresh):
            ids[fresh] = self._new_sets([raws[k] for k in fresh.tolist()], keys[fresh])
        self._set_of[rows] = ids[inverse.ravel()]
        self._count += count

    def _new_sets(self, raws: list[bytes], keys: np.ndarray) -> np.ndarray:
        """Number the new pressed-sensor sets ``keys`` (bit masks, one row a set; ``raws`` their bytes)
        in one pass; returns their ids."""
        keys = np.ascontiguousarray(keys, dtype="<u8")  # bit s of the little-endian words is sensor s
        bits = np.unpackbits(keys.view(np.uint8), axis=1, bitorder="little")[:, :self.n_sensors]
        set_rows, sensors = np.nonzero(bits)
        first = len(self._set_sensors)
        sizes = np.bincount(set_rows, minlength=len(keys))
        self._set_sensors.extend(sensors.astype(np.int64), sizes)
        self._set_bits.extend(int.from_bytes(raw, "little") for raw in raws)
        ids = np.arange(first, first + len(keys))
        self._set_ids.update(zip(raws, ids.tolist(), strict=True))
        return ids

    def _check_symmetry(self, row: int) -> None:
        """Compare taught example ``row`` with the mirror image of the other side's examples."""
        touch, context = self._store._touches[row], self._store._contexts[row]
        index = self._store.candidates(touch)
        rows = index[(self._set_of[index] == self._set_of[row]) & ~self._real[index]]
        if len(rows) == 0:
            return
        guess = self._local_answer(touch, context, self._set_sensors[self._set_of[row]], rows, use_mirror=True)
        wanted = self._store._deltas[row]
        sizes = float(np.linalg.norm(wanted) * np.linalg.norm(guess))
        cosine = float(wanted @ guess) / sizes if sizes > 1e-12 else 0.0
        self._symmetry[0] += cosine
        self._symmetry[1] += 1
        pair = self._pair_symmetry.setdefault(self._pair_key(int(self._set_of[row])), [0.0, 0])
        pair[0] += cosine
        pair[1] += 1

    def _pair_key(self, set_id: int) -> int:
        """The bits of set ``set_id`` or of its mirror image, whichever is smaller: one key for both
        (remembered per set: a set's sensors never change)."""
        keys = self.__dict__.setdefault("_pair_keys", {})
        if set_id not in keys:
            inverse = np.argsort(self._mirror[0])
            mirrored = sum(1 << int(s) for s in inverse[self._set_sensors[set_id]])
            keys[set_id] = min(self._set_bits[set_id], mirrored)
        return keys[set_id]

    @property
    def symmetric(self) -> bool:
        """Whether the user is symmetric overall: the mean cosine between what they taught and the
        mirror image of what they taught on the other side is at least ``SYMMETRY_TRUST`` (with
        ``SYMMETRY_PRIOR`` pseudo-comparisons).  Only taught examples are compared, and a touch is
        taught because its answer was wrong, so a symmetric user whose meanings depend on the
        posture still disagrees in size; an asymmetric one is at chance (mean cosine near 0).
        Which mirror images answer is decided per pair of sets (``_mirror_trusted``), with this
        overall trust as the prior."""
        return self._mirror is not None and self._trust() >= SYMMETRY_TRUST

    def _trust(self) -> float:
        total, count = self._symmetry
        prior_cosine, prior_count = SYMMETRY_PRIOR
        return (total + prior_cosine * prior_count) / (count + prior_count)

    def _mirror_trusted(self, set_ids: np.ndarray) -> np.ndarray:
        """Per set: whether its mirror images answer.  The comparisons of that set and its mirror
        image decide, with ``SYMMETRY_PRIOR[1]`` pseudo-comparisons at the user's overall trust, so
        a user symmetric in most places but not in one pair keeps the mirror everywhere else."""
        if self._mirror is None:
            return np.zeros(len(set_ids), dtype=bool)
        overall, prior_count = self._trust(), SYMMETRY_PRIOR[1]
        out = np.empty(len(set_ids), dtype=bool)
        for k, set_id in enumerate(set_ids.tolist()):
            total, count = self._pair_symmetry.get(self._pair_key(set_id), (0.0, 0))
            out[k] = (total + overall * prior_count) / (count + prior_count) >= SYMMETRY_TRUST
        return out

    # -- answering ----------------------------------------------------------------------------

    def _weights(self, touch, context, sensors, rows, use_mirror: bool):
        """(intensity ratio, context d2, prior) of ``rows`` (examples of one set) for the query."""
        scale = self._store.spread()
        ratio = touch[sensors].sum() / self._store._touches[np.ix_(rows, sensors)].sum(axis=1)
        ratio = np.clip(ratio, 1 / MAX_RATIO, MAX_RATIO)
        offset = self._store._contexts.take(rows, axis=0) - context
        d2 = (offset * offset) @ (1.0 / scale**2)
        side = np.where(self._real[rows], 1.0, MIRROR_WEIGHT if use_mirror else 0.0)
        prior = side * np.exp(-np.log(ratio) ** 2 / (2 * INTENSITY_SIGMA**2))
        return ratio, d2, prior

    def _local_answer(self, touch, context, sensors, rows, use_mirror: bool) -> np.ndarray:
        ratio, d2, prior = self._weights(touch, context, sensors, rows, use_mirror)
        return self._combine(rows, ratio, d2, prior)

    def _combine(self, rows, ratio, d2, prior) -> np.ndarray:
        w = self._normalised(d2, prior)
        return (w * ratio) @ self._store._deltas.take(rows, axis=0) if len(w) else np.zeros(self.n_joints)

    @staticmethod
    def _normalised(d2, prior) -> np.ndarray:
        """Weights (summing to 1) of one set's examples: Gaussian in the context distance with the
        bandwidth of the NEIGHBOURS-th nearest, times the prior; empty when no example is usable."""
        usable = prior > 0
        if not usable.any():
            return np.zeros(0)
        k = min(NEIGHBOURS, int(usable.sum())) - 1
        h2 = max(MIN_BANDWIDTH**2, float(np.partition(d2[usable], k)[k]))
        w = prior * np.exp(-(d2 - d2[usable].min()) / (2 * h2))
        return w / w.sum()

    def weights(self, touch: np.ndarray, context: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(indices, weights) of the taught examples that answer ``touch`` (mirror images left out;
        indices count taught examples in the order taught, as the meaning store does)."""
        _, parts, _ = self._parts(touch, context)
        taught_index = np.cumsum(self._real[: self._count]) - 1
        indices, weights = [np.zeros(0, dtype=np.int64)], [np.zeros(0)]
        for _, rows, _, d2, prior in parts:
            w = self._normalised(d2, prior)
            if len(w):
                keep = self._real[rows] & (w > 0)
                indices.append(taught_index[rows[keep]])
                weights.append(w[keep])
        return np.concatenate(indices), np.concatenate(weights)

    def _parts(self, touch: np.ndarray, context: np.ndarray):
        """For each taught set chosen to cover the touch: (sensors, rows, ratio, context d2, prior)."""
        touch = firm(np.asarray(touch, float).reshape(1, self.n_sensors))[0]
        context = np.asarray(context, float).reshape(self.n_context)
        index = self._store.candidates(touch)
        remaining = touch > 0
        if len(index) == 0:
            return touch, [], remaining
        real = self._real[index]
        if not real.all():
            mirrored = np.unique(self._set_of[index[~real]])
            index = index[real | np.isin(self._set_of[index], mirrored[self._mirror_trusted(mirrored)])]
        if len(index) == 0:
            return touch, [], remaining
        sets = self._set_of[index]
        ids, counts = np.unique(sets, return_counts=True)
        sizes = self._set_sensors.sizes(ids)
        bits = self._set_bits
        used, wanted = 0, sum(1 << int(s) for s in np.flatnonzero(remaining))
        parts = []
        for k in np.lexsort((-counts, -sizes)).tolist():  # largest sets first, the best taught among equals
            set_id = int(ids[k])
            if bits[set_id] & used:
                continue
            used |= bits[set_id]
            sensors = self._set_sensors[set_id]
            remaining[sensors] = False
            rows = index[sets == set_id]
            parts.append((sensors, rows, *self._weights(touch, context, sensors, rows, use_mirror=True)))
            if used == wanted:
                break
        return touch, parts, remaining

    def interpret(self, touch: np.ndarray, context: np.ndarray) -> np.ndarray:
        """Posture change (rad, n_joints): the sum over the covering sets of their local answers."""
        touch, parts, uncovered = self._parts(touch, context)
        out = np.zeros(self.n_joints)
        for _, rows, ratio, d2, prior in parts:
            out += self._combine(rows, ratio, d2, prior)
        if uncovered.any() and self._count:
            ridge = self._ridge_map()
            out += touch[uncovered] @ ridge[: self.n_sensors][uncovered]
            if not parts and RIDGE_CONTEXT:
                out += np.asarray(context, float).reshape(self.n_context) @ ridge[self.n_sensors:]
        return out

    def _ridge_map(self) -> np.ndarray:
        """(n_sensors + n_context, n_joints): ridge regression (Eq. 3.4) of the taught changes on
        [touch, context], the fallback for sensors no taught set covers."""
        if self._ridge is None:
            self._ridge = np.linalg.solve(self._gram + RIDGE_ALPHA * np.eye(len(self._gram)), self._cross)
        return self._ridge

    def confidence(self, touch: np.ndarray, context: np.ndarray) -> float:
        """In [0, 1]: how well taught examples cover this touch here (see the module docstring)."""
        touch, parts, _ = self._parts(touch, context)
        total = float(touch.sum())
        if total <= 0:
            return 0.0
        covered = 0.0
        for sensors, _, _, d2, prior in parts:
            support = 1 - np.exp(-np.sum(prior * np.exp(-d2 / (2 * CONFIDENCE_BANDWIDTH**2 * self.n_context))))
            covered += float(touch[sensors].sum()) * support
        return covered / total


class SetSensors:
    """The sensors of each pressed-sensor set (``sets[i]``, rising), all in one array: a list of
    30k small arrays costs more to build than the rest of a 100k-example load."""

    def __init__(self):
        self._flat = np.zeros(16, dtype=np.int64)
        self._start = np.zeros(17, dtype=np.int64)
        self._count = 0

    def __len__(self) -> int:
        return self._count

    def __getitem__(self, index: int) -> np.ndarray:
        if not 0 <= index < self._count:
            raise IndexError(f"set {index}: {self._count} sets")
        return self._flat[self._start[index]:self._start[index + 1]]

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


def unique_rows(masks: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(the distinct rows of the integer array ``masks`` in lexicographic order, the index of each
    row's one among them): ``np.unique(masks, axis=0, return_inverse=True)`` without its slow
    structured sort."""
    order = np.lexsort(masks.T[::-1])
    ordered = masks[order]
    starts = np.r_[True, np.any(ordered[1:] != ordered[:-1], axis=1)] if len(masks) else np.zeros(0, bool)
    inverse = np.empty(len(masks), dtype=np.int64)
    inverse[order] = np.cumsum(starts) - 1
    return ordered[starts], inverse


def firm(touches: np.ndarray) -> np.ndarray:
    """Touches (E, n) without their light contacts (intensity <= ``LIGHT``) where a firmer press
    is part of the same touch: a brush of another face while pressing is taken as accidental.
    Returns ``touches`` itself (as floats) when there is nothing to drop."""
    touches = np.atleast_2d(np.asarray(touches, dtype=float))
    return firm_pressed(touches, Pressed.of(touches))[0]


def firm_pressed(touches: np.ndarray, pressed: Pressed) -> tuple[np.ndarray, Pressed]:
    """``firm`` of touches whose pressed entries are ``pressed``: (touches, their pressed entries)."""
    light = pressed.values <= LIGHT
    if not light.any():
        return touches, pressed
    drop = light & (pressed.row_max()[pressed.rows] > LIGHT)
    if not drop.any():
        return touches, pressed
    touches = touches.copy()
    touches[pressed.rows[drop], pressed.sensors[drop]] = 0.0
    return touches, pressed.subset(keep_entries=~drop)
