"""LocalMeaning: the project's own touch interpreter (``make("default", ...)``).  Qt-free.

A touch (intensities in [0, 1] per sensor) in a context (posture in rad, inclination, heading)
is answered with a posture change (rad, n_joints) and a confidence in [0, 1].  The touch is
covered greedily by the largest taught pressed-sensor sets it contains, and their answers add up;
each set answers with the normalised local average of its examples.  The numbered items, which
comments refer to, are described with the measurements behind them in docs/local-meaning.md:

1. each example's change scaled by the intensity ratio to a power learnt from the user (capped);
2. superposition of the covering sets without halving;
3. a Gaussian context weight with the bandwidth of the ``NEIGHBOURS``-th nearest example;
4. intensity closeness: Gaussian in the log intensity ratio (``INTENSITY_SIGMA``);
5. light contacts (<= ``LIGHT``) beside a firmer press dropped (``firm``);
6. mirror images of the examples (option ``mirror``), trusted per pair of sets;
7. ridge regression on [touch, context] for what no taught set covers;
8. the body's push response (option ``push_response``, interpret.push_prior);
9. the reverse of the opposite face for a face never taught (option ``opposite``);
10. faces taught only together with others: what those examples leave;
11. one face, two meanings split on a context component or in time (interpret.context_split);
12. light side contacts: a face pressed lightly beside a firmer face of its part adds its own
    meaning as far as the user's examples say such contacts mean it (interpret.spilled_faces);
13. a set of faces answers with its examples pressed in about the touch's proportions
    (``PATTERN_MAX``): two faces taught with the first pressed firmer say nothing of the second
    pressed firmer, which smaller sets then answer.

Confidence is the share of the pressed intensity the answer has grounds for: per covering set,
support (1 - exp(-sum of the examples' closeness)) times agreement (1 - the spread of their
changes over their mean's length), combined with the push response's weight.
"""

from __future__ import annotations

import math
from concurrent.futures import Future, ThreadPoolExecutor
from typing import NamedTuple

import numpy as np

from interpret.alternatives import AlternativeRanks, Candidate
from interpret.context_split import Split, find_split
from interpret.interpreter import Pressed, TouchInterpreter, mask_words, ridge_moments, spread_of, spreads_of
from interpret.push_prior import PushPrior
from interpret.set_rows import SetRows, SetSensors, sets_within
from interpret.spilled_faces import SpillEvidence, light_faces, share_meant

NEIGHBOURS = 3
MIN_BANDWIDTH = 0.5
RIDGE_ALPHA = 0.1
RIDGE_CONTEXT = True
INTENSITY_SIGMA = 0.25  # in log intensity ratio
MIRROR_WEIGHT = 0.3
MAX_RATIO = 3.0  # a change is scaled by at most this (at least its inverse), and the intensity closeness caps at it
LOG_MAX_RATIO = float(np.log(MAX_RATIO))
LIGHT = 0.1
BESIDE_ROWS = 20_000  # a batch this large (a load) sums its ridge moments on a thread beside the set numbering
SYMMETRY_ALL = 256  # the first taught examples are each compared with the other side's mirror image,
SYMMETRY_PER_DOUBLING = 32  # then this many of each doubling of the examples after them
SYMMETRY_TRUST = 0.3  # mean cosine from which mirror images are trusted fully
SYMMETRY_PRIOR = (0.6, 3)  # (cosine, count) of the pseudo-comparisons
OPPOSITE_PRIOR = (0.3, 3)  # the same for opposite faces
CONFIDENCE_BANDWIDTH = 2.0  # per context component, in units of its spread
CONFIDENCE_INTENSITY_SIGMA = 0.5  # the intensity closeness confidence counts (in log intensity ratio)
GROWTH_PRIOR = 1.0  # pseudo-evidence (squared log intensity ratios) for changes in proportion to the press
GROWTH_AGREE = 0.7  # two changes compared for their sizes must point this close (cosine)
GROWTH_COMPARED = 64  # a taught example's size is compared with at most this many earlier ones of its set
RESIDUAL_MIN = 2  # examples a face taught only with others needs before what they leave answers for it
ALTERNATIVE_EXAMPLES = 4  # other taught examples of one covering set offered as alternatives
SPLIT_MIN = 4  # examples of one set before a split of its meanings is looked for (item 11)
SPLIT_MAX = 200  # the latest examples of a set a split is looked for in
PATTERN_MAX = 0.3  # of a set of faces, examples whose shares of the pressed intensity differ more are left out
RESIDUAL_MAX = 6  # the most of them (the nearest) that answer; the search stops after as many whose rest is uncovered


class LocalMeaning:
    """Examples (touch, context, delta) answered set by set with a local normalised kernel."""

    name = "local-meaning"

    def __init__(self, n_sensors: int, n_joints: int, mirror: tuple | None = None,
                 sensor_joints: np.ndarray | None = None, push_response=None,
                 opposite: np.ndarray | None = None):
        self.n_sensors = n_sensors
        self.n_joints = n_joints
        self._store = TouchInterpreter(n_sensors, n_joints)
        self.n_context = self._store.n_context
        self._mirror = None if mirror is None else self._checked_mirror(mirror)
        self._push = None if push_response is None else PushPrior(push_response, n_joints)
        self._opposite = None if opposite is None else self._checked_opposite(opposite)
        self._neighbours = None if sensor_joints is None else _same_joints(np.asarray(sensor_joints, bool), n_sensors)
        self._ranks = AlternativeRanks()
        self._splits: dict[int, KnownSplit] = {}  # set id -> its split, as of some number of its examples
        self._opposition = Comparisons()  # of taught changes with the reverse of their opposite faces'
        self._spill = SpillEvidence()  # what light side contacts meant in taught examples (item 12)
        self._growth = GrowthMoments()
        self._seen = np.zeros(n_sensors, dtype=bool)  # sensors pressed in some taught example
        self._set_of = np.zeros(16, dtype=np.int64)  # example -> id of its pressed-sensor set
        self._mirror_set = np.zeros(16, dtype=np.int64)  # set id -> id of its mirror image (itself: no mirror)
        # mirror images are not stored, but count in the context spread as if they were
        self._mirrored = ContextMoments(0, np.zeros(self.n_context), np.zeros(self.n_context))
        self._scale: np.ndarray | None = None  # the context spread, dropped when examples are added
        self._inverse_square: tuple[np.ndarray, np.ndarray] | None = None  # (the spread, 1 / its square)
        self._set_ids: dict[bytes, int] = {}
        self._set_sensors = SetSensors()
        self._set_bits: dict[int, int] = {}  # the sets asked for, as Python integers (bit s for sensor s)
        self._set_rows = SetRows()  # every example filed under its set
        self._count = 0
        size = n_sensors + self.n_context  # X^T X and X^T Y of ridge regression on X = [touch, context]
        self._gram = np.zeros((size, size))
        self._cross = np.zeros((size, n_joints))
        self._ridge: np.ndarray | None = None
        self._symmetry = Comparisons()  # of taught changes with the mirror image of the other side's
        self._pair_symmetry: dict[int, Comparisons] = {}  # the same per pair of mirror-image sets (the lower set id)
        self._trusts: dict[int, float] = {}  # set id -> _mirror_trust, until the next comparison of the sides

    def _checked_mirror(self, mirror) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        sensor_perm, joint_perm, joint_sign = (np.asarray(a) for a in mirror)
        for name, perm, size in (("sensor_perm", sensor_perm, self.n_sensors),
                                 ("joint_perm", joint_perm, self.n_joints)):
            if perm.shape != (size,) or sorted(perm.tolist()) != list(range(size)):
                raise ValueError(f"mirror.{name}: expected a permutation of {size} indices")
        if joint_sign.shape != (self.n_joints,) or not np.all(np.isin(joint_sign, (-1, 1))):
            raise ValueError(f"mirror.joint_sign: expected {self.n_joints} signs (+1 or -1)")
        m = self.n_joints  # a mirror image's context: the joints mirrored, the inclination kept, the heading negated
        self._context_perm = np.r_[joint_perm, np.arange(m, self.n_context)].astype(np.int64)
        self._context_sign = np.r_[joint_sign, 1.0, -np.ones(self.n_context - m - 1)]
        self._inverse_sensor_perm = np.argsort(sensor_perm).astype(np.int64)
        self._mirror_swaps = bool(np.array_equal(sensor_perm[sensor_perm], np.arange(self.n_sensors)))
        return sensor_perm.astype(np.int64), joint_perm.astype(np.int64), joint_sign.astype(float)

    def _checked_opposite(self, opposite) -> np.ndarray:
        opposite = np.asarray(opposite)
        own = np.arange(self.n_sensors)
        if (opposite.shape != (self.n_sensors,) or not np.issubdtype(opposite.dtype, np.integer)
                or np.any((opposite < 0) | (opposite >= self.n_sensors)) or np.any(opposite[opposite] != own)):
            raise ValueError(f"opposite: expected {self.n_sensors} sensor indices, each sensor's opposite's "
                             "opposite the sensor itself")
        return opposite.astype(np.int64)

    @property
    def n_examples(self) -> int:
        """Examples taught (mirror images are not stored)."""
        return self._count

    def context(self, posture: np.ndarray, orientation: np.ndarray | None = None) -> np.ndarray:
        """The raw context vector: posture (rad) and (inclination, heading)."""
        return self._store.context(posture, orientation)

    # -- teaching -----------------------------------------------------------------------------

    def teach(self, touch: np.ndarray, context: np.ndarray, delta: np.ndarray) -> None:
        self._ranks.credit(np.asarray(touch, float), np.asarray(context, float), np.asarray(delta, float))
        self.teach_many(np.asarray(touch, float)[None], np.asarray(context, float)[None],
                        np.asarray(delta, float)[None])

    add = teach

    def teach_many(self, touches: np.ndarray, contexts: np.ndarray, deltas: np.ndarray) -> None:
        """Add a batch of taught examples in one pass."""
        touches, contexts, deltas, pressed = self._store._validated(touches, contexts, deltas)
        touches, pressed = firm_pressed(touches, pressed)
        first = self._count
        before = (ContextMoments(first, self._store._sum.copy(), self._store._sum_sq.copy()), self._mirrored)
        masks = self._store.add_many(touches, contexts, deltas, checked=True, pressed=pressed) if len(touches) else None
        rows = slice(first, first + len(touches))  # the store's contiguous copies multiply fastest
        moments = (self._store._touches[rows], self._store._contexts[rows], self._store._deltas[rows], pressed)
        beside = _beside(ridge_moments, *moments) if len(touches) >= BESIDE_ROWS else None  # a load
        if masks is not None:
            self._number_sets(masks)
        if beside is None:
            self._add_moments(*ridge_moments(*moments))
        self._seen[pressed.sensors] = True
        try:
            self._compare_taught(first, contexts, before)
        finally:
            if beside is not None:
                self._add_moments(*beside.result())

    add_many = teach_many

    def _add_moments(self, gram: np.ndarray, cross: np.ndarray) -> None:
        self._gram += gram
        self._cross += cross
        self._ridge = None

    def _compare_taught(self, first: int, contexts: np.ndarray, before: tuple[ContextMoments, ContextMoments]) -> None:
        """Compare the examples just taught from row ``first`` (of ``contexts``) with what was taught
        before them, as when taught one by one (``before``: the context moments then)."""
        rows = slice(first, self._count)
        checked = symmetry_checked(first, self._count)
        if self._push is not None:
            for row in checked.tolist():
                self._push.compare(self._store._touches[row], self._store._contexts[row, : self.n_joints],
                                   self._store._deltas[row])
        if first == self._count:
            return
        sets = self._set_of[rows]
        has_mirror = np.zeros(len(contexts))
        if self._mirror is not None:
            has_mirror = (self._mirror_set[sets] != sets).astype(float)  # a set that is its own mirror: none
            count, total, squares = self._mirrored
            perm = self._context_perm
            self._mirrored = ContextMoments(count + int(has_mirror.sum()),
                                            total + self._context_sign * (has_mirror @ contexts)[perm],
                                            squares + np.einsum("i,ij,ij->j", has_mirror, contexts, contexts)[perm])
            self._scale = None
        if len(checked) == 0:
            return
        spreads = self._spreads_at(checked - first, before, contexts, has_mirror)
        for row, spread in zip(checked.tolist(), spreads, strict=True):
            self._check_growth(row, spread)
            if self._mirror is not None:
                self._check_symmetry(row, spread)
            if self._opposite is not None:
                self._check_opposite(row, spread)
            if self._neighbours is not None:
                self._check_spill(row, spread)

    def _number_sets(self, masks: np.ndarray) -> None:
        """Number the pressed-sensor sets of the examples just added to the store (their bit ``masks``)."""
        count = len(masks)
        self._scale = None
        self._set_of = _fitted(self._set_of, self._count + count)
        rows = slice(self._count, self._count + count)
        keys, inverse = unique_rows(masks)
        self._set_of[rows] = self._set_ids_of(keys)[inverse.ravel()]
        self._count += count
        self._set_rows.add(self._set_of[: self._count], len(self._set_sensors))

    def _set_ids_of(self, keys: np.ndarray, mirrors_of: np.ndarray | None = None) -> np.ndarray:
        """The ids of the distinct pressed-sensor sets ``keys`` (bit masks, one row a set), new ones
        numbered; ``mirrors_of``: the sets whose mirror images ``keys`` are (see ``_new_sets``)."""
        raws = np.ascontiguousarray(keys).view(np.dtype((np.void, keys.shape[1] * keys.itemsize))).ravel().tolist()
        ids = np.array([self._set_ids.get(raw, -1) for raw in raws] if self._set_ids else [-1] * len(raws),
                       dtype=np.int64)
        fresh = np.flatnonzero(ids < 0)
        if len(fresh):
            ids[fresh] = self._new_sets([raws[k] for k in fresh.tolist()], keys[fresh],
                                        None if mirrors_of is None else mirrors_of[fresh])
        return ids

    def _new_sets(self, raws: list[bytes], keys: np.ndarray, mirrors_of: np.ndarray | None = None) -> np.ndarray:
        """Number the new pressed-sensor sets ``keys`` (bit masks, one row a set; ``raws`` their bytes)
        in one pass; returns their ids.  ``mirrors_of``: the sets whose mirror images they are, which
        are their own mirror images too when the sensors' mirror map is its own inverse (a left-right
        swap): nothing to look up."""
        set_rows, sensors = _mask_entries(keys)
        inside = sensors < self.n_sensors  # the masks' words have room for more sensors than there are
        if not inside.all():
            set_rows, sensors = set_rows[inside], sensors[inside]
        first = len(self._set_sensors)
        sizes = np.bincount(set_rows, minlength=len(keys))
        self._set_sensors.extend(sensors.astype(np.int64), sizes)
        ids = np.arange(first, first + len(keys))
        self._set_ids.update(zip(raws, ids.tolist(), strict=True))
        self._mirror_set = _fitted(self._mirror_set, len(self._set_sensors))
        self._mirror_set[ids] = ids
        if mirrors_of is not None and self._mirror_swaps:
            self._mirror_set[ids] = mirrors_of
        elif self._mirror is not None:  # number the mirror images too
            mirrored = self._inverse_sensor_perm[sensors]
            order = np.lexsort((mirrored, set_rows))
            masks = Pressed.from_entries(set_rows[order], mirrored[order], np.ones(len(order)), len(keys))
            self._mirror_set[ids] = self._set_ids_of(masks.masks(self.n_sensors), ids)
        return ids

    def _bits(self, set_id: int) -> int:
        """Set ``set_id`` as a Python integer, bit s for sensor s (made when first asked for)."""
        bits = self._set_bits.get(set_id)
        if bits is None:
            bits = self._set_bits[set_id] = sum(1 << int(s) for s in self._set_sensors[set_id])
        return bits

    def _spreads_at(self, rows: np.ndarray, before: tuple[ContextMoments, ContextMoments], contexts: np.ndarray,
                    has_mirror: np.ndarray) -> np.ndarray:
        """(len(rows), n_context): the context spread as it was when each of ``rows`` (indices into
        the batch ``contexts``) had just been taught, had the batch been taught one by one:
        ``before`` is (the examples' moments, the mirror images') before the batch."""
        (taught, total, squares), (count, mirror_total, mirror_squares) = before
        used = contexts[: rows[-1] + 1]
        weighted = has_mirror[: len(used), None] * used
        starts = np.r_[0, rows[:-1] + 1]

        def upto(values):  # the sums of values[: row + 1] for each of the rising rows
            return np.cumsum(np.add.reduceat(values, starts, axis=0), axis=0)

        sums = total + upto(used) + mirror_total
        sums_sq = squares + upto(used * used) + mirror_squares
        if self._mirror is not None:
            perm = self._context_perm
            sums = sums + self._context_sign * upto(weighted)[:, perm]
            sums_sq = sums_sq + upto(weighted * used)[:, perm]
        counts = taught + rows + 1 + count + upto(has_mirror[: len(used)]).astype(np.int64)
        return spreads_of(counts, sums, sums_sq)

    def _check_symmetry(self, row: int, spread: np.ndarray) -> None:
        """Compare taught example ``row`` with the mirror image of the other side's examples, with
        the context ``spread`` of then."""
        set_id = int(self._set_of[row])
        other = int(self._mirror_set[set_id])
        if other == set_id:
            return
        rows = self._rows_before(other, row)
        if len(rows) == 0:
            return
        touch, context = self._store._touches[row], self._store._contexts[row]
        sensors = self._set_sensors[set_id]
        guess = self._combine(rows, 0, *self._weights(touch, context, sensors, rows[:0], rows, spread=spread))
        cosine = _cosine(self._store._deltas[row], guess)
        self._symmetry = self._symmetry.add(cosine)
        pair = min(set_id, other)
        self._pair_symmetry[pair] = self._pair_symmetry.get(pair, Comparisons()).add(cosine)
        self._trusts.clear()

    def _rows_before(self, set_id: int, row: int) -> np.ndarray:
        """The examples of set ``set_id`` taught before example ``row``, as when taught one by one: a
        batch (the store's load at the next start) compares the same pairs."""
        index = self._set_rows.rows(set_id)
        return index[: np.searchsorted(index, row)]

    def _check_opposite(self, row: int, spread: np.ndarray) -> None:
        """Compare taught example ``row`` with the reverse of what the opposite faces, pressed as
        hard, were taught to mean before it, in its context (``spread``: as ``_check_symmetry``)."""
        sensors = self._set_sensors[int(self._set_of[row])]
        flipped_sensors = self._opposite[sensors]
        if set(flipped_sensors.tolist()) & set(sensors.tolist()):
            return  # a face without an opposite (its own), or a touch pressing both sides
        order = np.argsort(flipped_sensors)
        other = self._set_id_of(flipped_sensors[order].tolist())
        if other is None:
            return
        rows = self._rows_before(other, row)
        if len(rows) == 0:
            return
        touch, context = self._store._touches[row], self._store._contexts[row]
        flipped = np.zeros(self.n_sensors)
        flipped[flipped_sensors] = touch[sensors]
        guess = -self._combine(rows, len(rows), *self._weights(flipped, context, flipped_sensors[order], rows,
                                                                rows[:0], spread=spread))
        self._opposition = self._opposition.add(_cosine(self._store._deltas[row], guess))

    def _check_spill(self, row: int, spread: np.ndarray) -> None:
        """Measure how much of what its light side faces mean taught example ``row`` holds (item 12),
        from the examples of its firm faces alone and of its light faces alone taught before it
        (``spread``: as ``_check_symmetry``)."""
        store = self._store
        touch = store._touches[row]
        if np.count_nonzero(touch) < 2:
            return
        light = light_faces(touch, self._neighbours)
        if not light.any():
            return
        answers: list[np.ndarray | None] = []
        for faces in (np.flatnonzero((touch > 0) & ~light), np.flatnonzero(light)):
            set_id = self._set_id_of(faces.tolist()) if len(faces) else None
            rows = self._rows_before(set_id, row) if set_id is not None else faces[:0]
            if len(rows) == 0:
                answers.append(None)
                continue
            alone = np.zeros(self.n_sensors)
            alone[faces] = touch[faces]
            answers.append(self._combine(rows, len(rows), *self._weights(alone, store._contexts[row], faces, rows,
                                                                        rows[:0], spread=spread)))
        if answers[0] is None:  # the firm faces never taught alone: nothing to compare with
            return
        share = share_meant(store._deltas[row], *answers)
        if share is not None:
            self._spill = self._spill.add(share)

    def _check_growth(self, row: int, spread: np.ndarray) -> None:
        """Compare the size of taught example ``row``'s change with those of the last
        ``GROWTH_COMPARED`` earlier examples of its set that point the same way, against how much
        harder it was pressed (``spread``: as ``_check_symmetry``)."""
        set_id = int(self._set_of[row])
        rows = self._rows_before(set_id, row)[-GROWTH_COMPARED:]
        store = self._store
        delta = store._deltas[row]
        size = float(np.linalg.norm(delta))
        if len(rows) == 0 or size <= 1e-9:
            return
        ratio, d2, _ = self._weights(store._touches[row], store._contexts[row], self._set_sensors[set_id], rows,
                                     rows[:0], spread=spread)
        changes = store._deltas[rows]
        sizes = np.linalg.norm(changes, axis=1)
        with np.errstate(divide="ignore"):  # a change of 0 is no size to compare
            x, y = np.log(ratio), np.log(size / sizes)
        usable = (changes @ delta) >= GROWTH_AGREE * size * sizes
        # one pair far apart (a press of 0.001, a change of 1e-6) has the leverage of a few: both logs
        # are taken within +-log(MAX_RATIO^2), which leaves a proportional pair proportional
        bound = 2 * np.log(MAX_RATIO)
        x, y = np.clip(x[usable], -bound, bound), np.clip(y[usable], -bound, bound)
        w = self._closeness(d2[usable])
        self._growth = self._growth.add(float(np.sum(w * x * y)), float(np.sum(w * x * x)))

    def _growth_power(self) -> float:
        """How a change grows with the press: an example answers a press ``r`` times as hard with
        ``r ** power`` times its change; 1 (the thesis) until the user's examples say otherwise."""
        growth = self._growth
        return min(max((growth.xy + GROWTH_PRIOR) / (growth.xx + GROWTH_PRIOR), 0.0), 1.5)

    def _set_id_of(self, sensors: list[int]) -> int | None:
        """The id of the set pressing exactly ``sensors``, None when none was numbered."""
        words = mask_words(sensors, self._store._words)
        return self._set_ids.get(np.array(words, dtype=np.uint64).tobytes())

    def _opposite_trust(self) -> float:
        """In [0, 1]: how far a face answers as the reverse of its opposite face's taught meaning,
        from the comparisons of the two (``_check_opposite``) with ``OPPOSITE_PRIOR``
        pseudo-comparisons, full from a mean cosine of ``SYMMETRY_TRUST``."""
        return float(np.clip(self._opposition.mean(*OPPOSITE_PRIOR) / SYMMETRY_TRUST, 0.0, 1.0))

    @property
    def symmetric(self) -> bool:
        """Whether the user is symmetric overall: the mean cosine between what they taught and the
        mirror image of what they taught on the other side is at least ``SYMMETRY_TRUST`` (with
        ``SYMMETRY_PRIOR`` pseudo-comparisons).  Only taught examples are compared, and a touch is
        taught because its answer was wrong, so a symmetric user whose meanings depend on the
        posture still disagrees in size; an asymmetric one is at chance (mean cosine near 0).
        How far mirror images answer is decided per pair of sets (``_mirror_trust``), with this
        overall trust as the prior."""
        return self._mirror is not None and self._trust() >= SYMMETRY_TRUST

    def _trust(self) -> float:
        return self._symmetry.mean(*SYMMETRY_PRIOR)

    def _mirror_trust(self, set_ids: np.ndarray) -> np.ndarray:
        """Per set, in [0, 1]: how far its mirror images answer.  The comparisons of that set and
        its mirror image decide, with ``SYMMETRY_PRIOR[1]`` pseudo-comparisons at the user's overall
        trust, so a user symmetric in most places but not in one pair keeps the mirror everywhere
        else; a mean cosine of ``SYMMETRY_TRUST`` or more trusts them fully, and below it the trust
        falls in proportion to 0 at chance, so an estimate wavering near the bar changes the
        answers a little, not all at once."""
        if self._mirror is None:
            return np.zeros(len(set_ids))
        known = self._trusts
        ids = set_ids.tolist()
        fresh = [set_id for set_id in ids if set_id not in known]
        if fresh:
            overall, prior_count = self._trust(), SYMMETRY_PRIOR[1]
            out = np.empty(len(fresh))
            for k, set_id in enumerate(fresh):
                pair = self._pair_symmetry.get(min(set_id, int(self._mirror_set[set_id])), Comparisons())
                out[k] = pair.mean(overall, prior_count) / SYMMETRY_TRUST
            known.update(zip(fresh, np.clip(out, 0.0, 1.0).tolist(), strict=True))
        return np.array([known[set_id] for set_id in ids])

    # -- answering ----------------------------------------------------------------------------

    def _spread(self) -> np.ndarray:
        """The context spread over the examples and their mirror images."""
        if self._scale is None:
            store = self._store
            count, total, squares = self._mirrored
            self._scale = spread_of(self._count + count, store._sum + total, store._sum_sq + squares)
        return self._scale

    def _weights(self, touch, context, sensors, rows, mirror_rows, mirror_trust: float = 1.0, spread=None):
        """(intensity ratio (uncapped), context d2, prior) for the query of ``rows`` (examples of one set) then
        ``mirror_rows`` (examples whose mirror image presses that set, weighing ``MIRROR_WEIGHT``
        times ``mirror_trust`` against real ones, their intensity closeness capped as item 6 says)."""
        store = self._store
        pressed = touch[sensors].sum()
        ratio = _row_sums(store._touches, rows, sensors)
        offset = store._contexts.take(rows, axis=0) - context
        if len(mirror_rows):
            ratio = np.concatenate([ratio, _row_sums(store._touches, mirror_rows, self._mirror[0][sensors])])
            offset = np.concatenate([offset, store._contexts.take(mirror_rows, axis=0)[:, self._context_perm]
                                     * self._context_sign - context])
        with np.errstate(over="ignore", divide="ignore"):  # an example pressed at 1e-310: an infinite ratio,
            ratio = pressed / ratio  # capped where used
            logs = _capped(np.log(ratio), 1.0)
        d2 = (offset * offset) @ self._inverse_square_spread(spread)
        closeness = np.exp(-logs ** 2 / (2 * INTENSITY_SIGMA**2))
        if not len(mirror_rows):  # real examples alone: their prior is their closeness
            return ratio, d2, closeness
        if len(rows):  # mirror images pressed closer to the query than any real example:
            best_real, best_mirror = closeness[: len(rows)].max(), closeness[len(rows):].max()
            if best_mirror > best_real:  # that counts only as far as they are trusted
                closeness[len(rows):] *= (best_real / best_mirror) ** (1 - mirror_trust)
        side = np.full(len(rows) + len(mirror_rows), MIRROR_WEIGHT * mirror_trust)
        side[: len(rows)] = 1.0
        return ratio, d2, side * closeness

    def _inverse_square_spread(self, spread: np.ndarray | None = None) -> np.ndarray:
        """1 / ``spread`` ** 2 (the context spread over the examples by default), kept for the spread."""
        spread = self._spread() if spread is None else spread
        known = self._inverse_square
        if known is None or known[0] is not spread:
            known = self._inverse_square = (spread, 1.0 / spread**2)
        return known[1]

    def _combine(self, rows, n_real, ratio, d2, prior, explained=None) -> np.ndarray:
        """The answer of ``rows``: their first ``n_real`` as taught, the rest as mirror images
        (``explained``: what of each row's change its other faces explain, taken off first)."""
        w = self._normalised(d2, prior)
        if not len(w):
            return np.zeros(self.n_joints)
        return w @ self._changes(rows, n_real, ratio, explained)

    def _changes(self, rows, n_real, ratio, explained=None) -> np.ndarray:
        """(len(rows), n_joints): each example's change (less ``explained``, when given) times its
        intensity ratio to the learnt power, capped (item 1), the first ``n_real`` as taught, the
        rest mirrored."""
        changes = self._store._deltas.take(rows, axis=0)
        if explained is not None:
            changes = changes - explained
        changes = changes * np.exp(capped_log(ratio, self._growth_power()))[:, None]  # ratio ** power, capped
        if n_real < len(rows):
            _, joint_perm, joint_sign = self._mirror
            changes[n_real:] = joint_sign * changes[n_real:][:, joint_perm]
        return changes

    @staticmethod
    def _normalised(d2, prior) -> np.ndarray:
        """Weights (summing to 1) of one set's examples: Gaussian in the context distance with the
        bandwidth of the NEIGHBOURS-th nearest, times the prior; empty when no example is usable."""
        usable = d2[prior > 0]
        if not len(usable):
            return np.zeros(0)
        k = min(NEIGHBOURS, len(usable)) - 1
        h2 = max(MIN_BANDWIDTH**2, float(np.partition(usable, k)[k]))
        w = prior * np.exp(-(d2 - usable.min()) / (2 * h2))
        return w / w.sum()

    def weights(self, touch: np.ndarray, context: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(indices, weights) of the taught examples that answer ``touch`` (as mirror images left out;
        indices count taught examples in the order taught, as the meaning store does)."""
        _, parts, _ = self._parts(touch, context)
        indices, weights = [np.zeros(0, dtype=np.int64)], [np.zeros(0)]
        for part in parts:
            n_real = part.n_real
            w = self._normalised(part.d2, part.prior)
            if len(w):
                keep = w[:n_real] > 0
                indices.append(part.rows[:n_real][keep])
                weights.append(w[:n_real][keep])
        return np.concatenate(indices), np.concatenate(weights)

    def _parts(self, touch: np.ndarray, context: np.ndarray):
        """(the touch without its light contacts, a ``Part`` for each taught set chosen to cover
        it, the pressed sensors left uncovered).  A sensor that no taught set (or its mirror image)
        covers but taught examples pressed with others is answered by what those leave
        (``_residual_part``); sensors never taught are then looked up on their opposite faces
        (option ``opposite``): those parts answer the reverse, as far as the user's opposite faces
        have meant reverse changes."""
        touch, parts, remaining = self._cover(touch, context)
        for sensor in np.flatnonzero(remaining & self._seen).tolist():  # taught only with other faces
            part = self._residual_part(touch, context, sensor)
            if part is not None:
                remaining[sensor] = False
                parts.append(part)
        if self._opposite is None or not remaining.any():
            return touch, parts, remaining
        movable = remaining & ~self._seen & (self._opposite != np.arange(self.n_sensors))
        trust = self._opposite_trust() if movable.any() else 0.0
        trust *= 1 - self._push_weight()  # where the push response explains the user, it answers
        if trust <= 0:
            return touch, parts, remaining
        flipped = np.zeros(self.n_sensors)
        flipped[self._opposite[movable]] = touch[movable]
        for part in self._cover(flipped, context)[1]:
            sensors = self._opposite[part.sensors]
            remaining[sensors] = False
            parts.append(part._replace(sensors=sensors, share=part.share * trust, prior=part.prior * trust,
                                       sign=-part.sign))
        return touch, parts, remaining

    def _residual_part(self, touch: np.ndarray, context: np.ndarray, sensor: int) -> Part | None:
        """The part of ``touch`` on ``sensor``, a face no taught set covers but pressed with others
        in taught examples: each such example's change less the answer, in its own context, to its
        other faces (covered by taught sets), scaled and weighed as a set's examples are; the
        ``RESIDUAL_MAX`` nearest of those whose other faces are covered (the search gives up after
        ``RESIDUAL_MAX`` whose are not), None with fewer than ``RESIDUAL_MIN`` (item 10)."""
        sets = self._set_sensors.containing(sensor)
        sets = sets[self._set_sensors.sizes(sets) > 1]
        if not len(sets):
            return None
        member = np.zeros(len(self._set_sensors), dtype=bool)
        member[sets] = True
        rows = np.flatnonzero(member[self._set_of[: self._count]])  # in the order taught
        sensors = np.array([sensor])
        ratio, d2, prior = self._weights(touch, context, sensors, rows, rows[:0])
        usable = np.flatnonzero(prior > 0)
        nearest = usable[np.argsort(d2[usable] - 2 * np.log(prior[usable]), kind="stable")]
        chosen, explained, failed = [], [], 0
        for k in nearest.tolist():
            row = int(rows[k])
            rest = self._store._touches[row].copy()
            rest[sensor] = 0.0
            own_context = self._store._contexts[row]
            covered = self._cover(rest, own_context)
            if covered[1] and not covered[2].any():
                chosen.append(k)
                explained.append(self._answer(own_context, *covered))
            else:
                failed += 1
            if len(chosen) == RESIDUAL_MAX or failed == RESIDUAL_MAX:
                break
        if len(chosen) < RESIDUAL_MIN:
            return None
        return Part(sensors, rows[chosen], len(chosen), 1.0, ratio[chosen], d2[chosen], prior[chosen],
                    explained=np.array(explained))

    def _candidate_groups(self, pressed: np.ndarray):
        """The taught sets that press only sensors of ``pressed`` or whose mirror image does (an
        example's mirror image presses only sensors the touch presses iff the example presses only
        the mirror images of those): (their ids, rising; where each one's rows start in ``rows``;
        how many are its own examples and how many mirror images; ``rows``: each set's own
        examples, rising, then those whose mirror image it is, rising), sets with no rows left out."""
        mirror = self._mirror
        pressed_list, words = pressed.tolist(), self._store._words
        own = sets_within(pressed_list, words, self._set_ids, self._set_sensors.largest)
        if own is not None:  # a touch of few faces: its sets looked up, their rows filed under them
            sources = [] if mirror is None else \
                sets_within(sorted(mirror[0][pressed].tolist()), words, self._set_ids, self._set_sensors.largest)
            source_of = {target: source for source, target in
                         zip(sources, self._mirror_set[sources].tolist(), strict=True) if target != source}
            ids = sorted(set(own).union(source_of))  # a set that is its own mirror image has no other
            rows, real, mirrored = self._set_rows.grouped(ids, [source_of.get(set_id, -1) for set_id in ids])
            counts = real + mirrored
            ids = np.array(ids, dtype=np.int64)
            if not counts.all():
                keep = counts > 0
                ids, real, mirrored, counts = ids[keep], real[keep], mirrored[keep], counts[keep]
            return ids, np.cumsum(counts) - counts, real, mirrored, rows
        index = self._store._candidates(pressed, ordered=False)  # rising within a set
        sets = self._set_of[index]
        n_real = len(index)
        if mirror is not None:
            mirror_index = self._store._candidates(np.sort(mirror[0][pressed]), ordered=False)
            sources = self._set_of[mirror_index]
            targets = self._mirror_set[sources]
            keep = targets != sources  # a set that is its own mirror image has no other
            index, sets = np.concatenate([index, mirror_index[keep]]), np.concatenate([sets, targets[keep]])
        # the candidates grouped by set, stably: each set's own examples (rising), then those whose
        # mirror image it is (rising), as selecting them from ``index`` set by set would give
        if not len(index):
            return index, index, index, index, index
        order = np.argsort(sets, kind="stable")
        grouped, rows = sets[order], index[order]
        starts = np.flatnonzero(np.concatenate([[True], grouped[1:] != grouped[:-1]]))
        mirrored = np.add.reduceat((order >= n_real).astype(np.int64), starts)
        real = np.concatenate((starts[1:], [len(grouped)])) - starts - mirrored  # a set's candidates, less mirrored
        return grouped[starts], starts, real, mirrored, rows

    def _cover(self, touch: np.ndarray, context: np.ndarray):
        """``_parts`` without the opposite faces."""
        touch = _firm_touch(np.asarray(touch, float).reshape(self.n_sensors))
        context = np.asarray(context, float).reshape(self.n_context)
        remaining = touch > 0
        pressed = np.flatnonzero(remaining)
        ids, starts, real, mirrored, rows = self._candidate_groups(pressed)
        if len(ids) == 0:
            return touch, [], remaining
        trust = np.zeros(len(ids))
        if mirrored.any():
            trust[mirrored > 0] = self._mirror_trust(ids[mirrored > 0])
            mirrored[trust <= 0] = 0  # untrusted mirror images do not answer
        counts = real + mirrored
        present = np.flatnonzero(counts > 0)
        # largest sets first, the best taught among equals, then the lower sensors: an order of what
        # the sets are, not of how they were numbered (teaching one by one and loading a batch differ)
        order_of = sorted(zip((-self._set_sensors.sizes(ids[present])).tolist(), (-counts[present]).tolist(),
                              [self._bits(k) for k in ids[present].tolist()], present.tolist(), strict=True))
        used, wanted = 0, sum(1 << s for s in pressed.tolist())
        parts = []
        for _, _, bits, group in order_of:
            if bits & used:
                continue
            set_id, start, own_count = int(ids[group]), int(starts[group]), int(real[group])
            sensors = self._set_sensors[set_id]
            own_rows, mirror_rows = rows[start:start + own_count], rows[start + own_count:start + counts[group]]
            if len(sensors) > 1:  # of a set of faces, the examples pressed in the touch's proportions (item 13)
                own_rows = own_rows[self._alike(touch, sensors, own_rows, sensors)]
                if len(mirror_rows):
                    mirror_rows = mirror_rows[self._alike(touch, sensors, mirror_rows, self._mirror[0][sensors])]
                if not len(own_rows) and not len(mirror_rows):
                    continue  # its faces were taught pressed otherwise: smaller sets answer
            used |= bits
            remaining[sensors] = False
            split, switched = self._split(set_id, own_rows), None
            if split is not None:  # two meanings taught here: those of the query's side (item 11)
                keep = split.keep(own_rows, self._store._contexts[own_rows], context)
                own_rows, switched = own_rows[keep], own_rows[~keep]
                mirror_rows = mirror_rows[:0]
            set_trust = float(trust[group]) if len(mirror_rows) else 0.0
            parts.append(Part(sensors, np.concatenate([own_rows, mirror_rows]), len(own_rows),
                              1.0 if len(own_rows) else set_trust,
                              *self._weights(touch, context, sensors, own_rows, mirror_rows,
                                            set_trust**2 if len(own_rows) else set_trust), switched=switched))
            if used == wanted:
                break
        return touch, parts, remaining

    def alternatives(self, touch: np.ndarray, context: np.ndarray, count: int = 3) -> list[np.ndarray]:
        """Up to ``count`` other posture changes (rad, n_joints) the touch may mean, the likeliest
        first (interpret.alternatives: the hypotheses of ``_candidates``, ranked by how often each
        was what this user taught after an offer)."""
        context = np.asarray(context, float).reshape(self.n_context)
        covered = self._parts(touch, context)
        answer = self._answer(context, *covered)
        return self._ranks.ranked(answer, self._candidates(context, answer, *covered), np.asarray(touch, float),
                                  context, count)

    def _candidates(self, context: np.ndarray, answer: np.ndarray, touch: np.ndarray, parts: list[Part],
                    uncovered: np.ndarray) -> list[Candidate]:
        """The hypotheses' answers to a touch covered (``_parts``) by ``parts``: another taught
        example of a covering set in place of the set's answer (the latest first, then the closest
        in intensity), the answer of the other side of a set's split, the reverse of what the
        opposite faces were taught, what a taught neighbouring face of the same part means, the
        push response, ridge, and the answer twice or half as large."""
        out = []
        for part in parts:
            if not len(part.rows):
                continue
            own = part.share * part.sign * self._combine(part.rows, part.n_real, part.ratio, part.d2, part.prior,
                                                         part.explained)
            changes = part.sign * self._changes(part.rows, part.n_real, part.ratio, part.explained)
            latest = [int(np.argmax(part.rows[: part.n_real]))] if part.n_real else []
            order = latest + [k for k in np.argsort(-part.prior, kind="stable").tolist() if k not in latest]
            out.extend(Candidate("examples", answer - own + changes[k]) for k in order[:ALTERNATIVE_EXAMPLES])
            if part.switched is not None and len(part.switched):  # the meaning of the other side of a split
                other = part.switched
                weights = self._weights(touch, context, part.sensors, other, other[:0])
                out.append(Candidate("switch", answer - own + part.sign * self._combine(other, len(other), *weights)))
        pressed = np.flatnonzero(touch > 0)
        no_ridge = np.zeros(self.n_sensors, dtype=bool)
        if self._opposite is not None and self._count:
            facing = pressed[self._opposite[pressed] != pressed]
            if len(facing):
                flipped = np.zeros(self.n_sensors)
                flipped[self._opposite[facing]] = touch[facing]
                _, flipped_parts, _ = self._cover(flipped, context)
                if flipped_parts:
                    out.append(Candidate("opposite", -self._answer(context, flipped, flipped_parts, no_ridge)))
        if self._neighbours is not None and self._count:
            for sensor in pressed.tolist():
                for other in self._neighbours[sensor]:
                    if not self._seen[other] or touch[other] > 0:
                        continue
                    moved = touch.copy()
                    moved[other], moved[sensor] = touch[sensor], 0.0
                    _, moved_parts, _ = self._cover(moved, context)
                    if moved_parts:
                        out.append(Candidate("neighbour", self._answer(context, moved, moved_parts, no_ridge)))
        if self._push is not None:
            pushed = self._push.scaled(touch, context[: self.n_joints])
            if pushed is not None:
                out.append(Candidate("push", pushed))
        if self._count:
            ridge = self._ridge_map()
            out.append(Candidate("ridge", touch @ ridge[: self.n_sensors] + context @ ridge[self.n_sensors:]))
        out.extend((Candidate("larger", 2 * answer), Candidate("smaller", 0.5 * answer)))
        return out

    def _alike(self, touch: np.ndarray, sensors: np.ndarray, rows: np.ndarray, their_sensors: np.ndarray
               ) -> np.ndarray:
        """(len(rows),) bool: the examples ``rows`` that pressed ``their_sensors`` (the faces of
        ``sensors``, or their mirror images) in about the proportions ``touch`` presses ``sensors``:
        shares of the pressed intensity within ``PATTERN_MAX`` (total variation)."""
        shares = touch[sensors] / touch[sensors].sum()
        pressed = self._store._touches[rows[:, None], their_sensors]
        theirs = pressed / pressed.sum(axis=1, keepdims=True)
        return 0.5 * np.abs(theirs - shares).sum(axis=1) <= PATTERN_MAX

    def _split(self, set_id: int, rows: np.ndarray) -> Split | None:
        """The split of set ``set_id``'s examples ``rows`` (interpret.context_split), made again
        when the set has new examples; sets of more than ``SPLIT_MAX`` examples use their latest."""
        if len(rows) < SPLIT_MIN:
            return None
        known = self._splits.get(set_id)
        if known is None or known.examples != len(rows):
            recent = rows[-SPLIT_MAX:]
            known = KnownSplit(len(rows), find_split(self._store._contexts[recent], self._store._deltas[recent],
                                                     recent))
            self._splits[set_id] = known
        return known.split

    def interpret(self, touch: np.ndarray, context: np.ndarray) -> np.ndarray:
        """Posture change (rad, n_joints): the sum over the covering sets of their local answers
        (a set answered by mirror images alone: as far as they are trusted, the rest by ridge),
        each drawn toward the body's push response as far as the user's meanings follow it."""
        return self._answer(context, *self._parts(touch, context))

    def interpret_with_confidence(self, touch: np.ndarray, context: np.ndarray) -> tuple[np.ndarray, float]:
        """(``interpret``, ``confidence``) from one look-up of the taught sets that cover the touch:
        the editor asks both of every touch."""
        covered = self._parts(touch, context)
        return self._answer(context, *covered), self._confidence(*covered)

    def _answer(self, context: np.ndarray, touch: np.ndarray, parts: list[Part], uncovered: np.ndarray
                ) -> np.ndarray:
        """``interpret`` of a touch covered (``_parts``) by ``parts``, ``uncovered`` left over."""
        context = np.asarray(context, float).reshape(self.n_context)
        if self._count == 0:  # nothing taught: the body's push response alone (item 8), or nothing
            if self._push is None:
                return np.zeros(self.n_joints)
            return self._push.empty_answer(touch, context[: self.n_joints])
        out = np.zeros(self.n_joints)
        by_ridge = np.where(uncovered, touch, 0.0)  # the press ridge answers for
        push = self._push.answers(touch, context[: self.n_joints]) if self._push is not None else None
        push_weight, pushed = push if push is not None else (0.0, None)
        kept = self._kept_shares(touch)  # per sensor: how much of its own answer a face adds (item 12); None: all
        for part in parts:
            answer = part.share * part.sign * self._combine(part.rows, part.n_real, part.ratio, part.d2, part.prior,
                                                            part.explained)
            by_ridge[part.sensors] = (1 - part.share) * touch[part.sensors]
            if push is not None:  # drawn toward the push response, as one example of that support would be
                support = float(np.sum(part.prior * self._closeness(part.d2)))
                answer = (support * answer + push_weight * pushed[part.sensors].sum(axis=0)) / (support + push_weight)
            if kept is not None:
                answer = float(np.max(kept[part.sensors])) * answer  # a part of light side faces alone: its share
            out += answer
        if push is not None:  # faces never taught
            never = uncovered & ~self._seen
            out += push_weight * ((np.ones(self.n_sensors) if kept is None else kept)[never] @ pushed[never])
        if kept is not None:
            by_ridge *= kept
        if by_ridge.any():
            ridge = self._ridge_map()
            out += by_ridge @ ridge[: self.n_sensors]
            untrusted = math.prod(1 - part.share for part in parts)  # 1 when nothing taught covers it
            if untrusted > 0 and RIDGE_CONTEXT:
                out += untrusted * (context @ ridge[self.n_sensors:])
        return out

    def _kept_shares(self, touch: np.ndarray) -> np.ndarray | None:
        """(n_sensors,): 1 for every face but the light side contacts of ``touch`` (item 12), which
        keep the share of their own answer the user's examples gave such contacts; None when
        every face keeps its whole answer."""
        if self._neighbours is None or not self._spill.count:
            return None
        light = light_faces(touch, self._neighbours)
        if not light.any():
            return None
        kept = np.ones(self.n_sensors)
        kept[light] = self._spill.weight()
        return kept

    def _agreement(self, part: Part, kernel: np.ndarray) -> float:
        """In [0, 1]: how far the examples of ``part`` that confidence counts (weights ``kernel``)
        agree: 1 - the weighted RMS spread of their changes (scaled as they answer) about
        their weighted mean, over the mean's length; 1 for a single example."""
        total = float(kernel.sum())
        if len(kernel) < 2 or total <= 0:
            return 1.0
        changes = self._changes(part.rows, part.n_real, part.ratio, part.explained)
        w = kernel / total
        mean = w @ changes
        size = float(np.linalg.norm(mean))
        if size <= 1e-12:
            return 0.0
        spread = float(np.sqrt(w @ np.sum((changes - mean) ** 2, axis=1)))
        return max(0.0, 1.0 - spread / size)

    def _push_weight(self) -> float:
        """In [0, 1]: how far the body's push response explains what the user taught (0 without it)."""
        return self._push.fit()[1] if self._push is not None and self._count else 0.0

    def _closeness(self, d2: np.ndarray) -> np.ndarray:
        """The confidence kernel of context distances ``d2`` (docs/local-meaning.md, Confidence)."""
        return np.exp(-d2 / (2 * CONFIDENCE_BANDWIDTH**2 * self.n_context))

    def _ridge_map(self) -> np.ndarray:
        """(n_sensors + n_context, n_joints): ridge regression (Eq. 3.4) of the taught changes on
        [touch, context], the fallback for sensors no taught set covers."""
        if self._ridge is None:
            self._ridge = np.linalg.solve(self._gram + RIDGE_ALPHA * np.eye(len(self._gram)), self._cross)
        return self._ridge

    def confidence(self, touch: np.ndarray, context: np.ndarray) -> float:
        """In [0, 1]: how well taught examples cover this touch here (docs/local-meaning.md, Confidence)."""
        return self._confidence(*self._parts(touch, context))

    def _confidence(self, touch: np.ndarray, parts: list[Part], uncovered: np.ndarray) -> float:
        """``confidence`` of a touch covered (``_parts``) by ``parts``, ``uncovered`` left over."""
        total = float(touch.sum())
        if total <= 0:
            return 0.0
        covered = 0.0
        push_weight = self._push_weight()
        for part in parts:
            # the intensity closeness at CONFIDENCE_INTENSITY_SIGMA in place of INTENSITY_SIGMA
            logs = capped_log(part.ratio) ** 2
            prior = part.prior * np.exp(logs / (2 * INTENSITY_SIGMA**2) - logs / (2 * CONFIDENCE_INTENSITY_SIGMA**2))
            kernel = prior * self._closeness(part.d2)
            sure = (1 - np.exp(-np.sum(kernel))) * self._agreement(part, kernel)
            # the answer is drawn toward the push response: sure unless both the examples and it fail
            covered += float(touch[part.sensors].sum()) * (1 - (1 - sure) * (1 - push_weight))
        # faces never taught, answered by the push response
        covered += float(touch[uncovered & ~self._seen].sum()) * push_weight
        return covered / total


class Part(NamedTuple):
    """One taught set covering part of a touch: its ``sensors``; ``rows``, the examples of the set
    then the ``len(rows) - n_real`` whose mirror image is of the set; ``share``, how far their answer
    counts (1 with real examples, the mirror trust without); per row the intensity ``ratio`` (uncapped),
    the context distance ``d2`` and the ``prior``; and ``sign``, -1 for a part answered by the
    examples of the opposite faces; ``explained``, for a part answered by examples that also press
    other faces, what of each example's change those faces explain (``_residual_part``);
    ``switched``, the set's examples on the other side of its split (item 11), left out."""

    sensors: np.ndarray
    rows: np.ndarray
    n_real: int
    share: float
    ratio: np.ndarray
    d2: np.ndarray
    prior: np.ndarray
    sign: float = 1.0
    explained: np.ndarray | None = None
    switched: np.ndarray | None = None


class Comparisons(NamedTuple):
    """Cosines of comparisons of taught changes with what other examples say: their sum and count."""

    total: float = 0.0
    count: int = 0

    def add(self, cosine: float) -> Comparisons:
        return Comparisons(self.total + cosine, self.count + 1)

    def mean(self, prior_cosine: float, prior_count: int) -> float:
        """The mean cosine with ``prior_count`` pseudo-comparisons at ``prior_cosine``."""
        return (self.total + prior_cosine * prior_count) / (self.count + prior_count)


class GrowthMoments(NamedTuple):
    """The weighted moments of the growth regression (item 1) of the log size ratio y of two taught
    changes on the log intensity ratio x of their presses, through the origin."""

    xy: float = 0.0  # sum of w x y
    xx: float = 0.0  # sum of w x^2

    def add(self, xy: float, xx: float) -> GrowthMoments:
        return GrowthMoments(self.xy + xy, self.xx + xx)


class ContextMoments(NamedTuple):
    """Moments of a number of contexts: their ``count``, ``total`` and sum of ``squares`` (n_context,)."""

    count: int
    total: np.ndarray
    squares: np.ndarray


class KnownSplit(NamedTuple):
    """The ``split`` (None: none) of a set's examples when it had ``examples`` of them."""

    examples: int
    split: Split | None


def _same_joints(sensor_joints: np.ndarray, n_sensors: int) -> list[list[int]]:
    """Per sensor, the other sensors whose parts the same joints move (faces of one part, or of
    parts fixed together): the neighbouring faces a hand pressing one may have meant."""
    if sensor_joints.shape[0] != n_sensors:
        raise ValueError(f"sensor_joints: expected {n_sensors} rows, got {sensor_joints.shape[0]}")
    keys = [row.tobytes() for row in sensor_joints]
    groups: dict[bytes, list[int]] = {}
    for sensor, key in enumerate(keys):
        groups.setdefault(key, []).append(sensor)
    return [[other for other in groups[key] if other != sensor] for sensor, key in enumerate(keys)]


def symmetry_checked(first: int, end: int) -> np.ndarray:
    """The taught examples among ``first .. end - 1`` (numbered in the order taught) that are
    compared with the other side, with the push response and with the earlier examples of their
    set for the growth of item 1: all of the first ``SYMMETRY_ALL``,
    then ``SYMMETRY_PER_DOUBLING`` evenly spaced ones of each doubling after them.  The same
    examples whether they were taught one by one or loaded in one batch (so a restart measures
    the symmetry the session measured), and a load of 100k examples compares about 530, not 100k."""
    rows = np.arange(first, end)
    bands = np.zeros(len(rows), dtype=np.int64)  # row in [ALL * 2^band, ALL * 2^(band + 1))
    later = rows >= SYMMETRY_ALL
    bands[later] = np.floor(np.log2(rows[later] // SYMMETRY_ALL)).astype(np.int64)
    steps = np.maximum(1, (SYMMETRY_ALL << bands) // SYMMETRY_PER_DOUBLING)
    return rows[~later | (rows % steps == 0)]


def capped_log(ratio: np.ndarray, power: float = 1.0) -> np.ndarray:
    """log(ratio ** power) within +-log(``MAX_RATIO``), finite for an infinite ratio (an example
    pressed at 1e-310) and for a power of 0."""
    with np.errstate(divide="ignore"):
        return _capped(np.log(ratio), power)


def _capped(logs: np.ndarray, power: float) -> np.ndarray:
    """``capped_log`` of the logs ``logs`` (``np.clip`` is minimum of maximum, in fewer calls)."""
    logs = np.minimum(np.maximum(logs, -1e3), 1e3) * power
    return np.minimum(np.maximum(logs, -LOG_MAX_RATIO), LOG_MAX_RATIO)


def _row_sums(touches: np.ndarray, rows: np.ndarray, sensors: np.ndarray) -> np.ndarray:
    """(len(rows),): the intensities of ``sensors`` summed in each of the examples ``rows``."""
    if len(sensors) == 1:
        return touches[rows, sensors[0]]
    return touches[rows[:, None], sensors].sum(axis=1)


def _firm_touch(touch: np.ndarray) -> np.ndarray:
    """``firm`` of one touch (n_sensors,)."""
    light = (touch > 0) & (touch <= LIGHT)
    if light.any() and np.any(touch > LIGHT):
        return np.where(light, 0.0, touch)
    return touch


def _cosine(a: np.ndarray, b: np.ndarray) -> float:
    sizes = float(np.linalg.norm(a) * np.linalg.norm(b))
    return float(a @ b) / sizes if sizes > 1e-12 else 0.0


def _mask_entries(keys: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(row, sensor) of every bit set in the bit masks ``keys`` (one row of uint64 words a mask, bit
    s of the little-endian words is sensor s), rising by row and by sensor within one, as
    ``np.nonzero`` of the unpacked bits gives them: only the bytes that hold a bit are unpacked (a
    mask has a few bits of hundreds)."""
    octets = np.ascontiguousarray(keys, dtype="<u8").view(np.uint8)
    rows, at = np.nonzero(octets)
    bits = np.unpackbits(octets[rows, at][:, None], axis=1, bitorder="little")
    entry, bit = np.nonzero(bits)
    return rows[entry], 8 * at[entry] + bit


def _fitted(array: np.ndarray, size: int) -> np.ndarray:
    """``array`` itself when it holds ``size`` entries, else grown (doubling) with zeros."""
    if size <= len(array):
        return array
    return np.concatenate([array, np.zeros(max(len(array), size - len(array)), array.dtype)])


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


def _beside(fn, *args) -> Future:
    """``fn(*args)`` on a thread of its own (NumPy's products let go of the interpreter lock, so a
    long one runs on the other core while the caller goes on); its future's ``result()`` waits."""
    pool = ThreadPoolExecutor(max_workers=1, thread_name_prefix="beside")
    try:
        return pool.submit(fn, *args)
    finally:
        pool.shutdown(wait=False)  # the thread ends with its one call
