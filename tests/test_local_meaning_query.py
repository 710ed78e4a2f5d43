"""The faster query path of LocalMeaning (grouping the candidates by set with one stable sort, the
mirror trusts remembered until the next comparison, fewer numpy calls per part) gives the answers
of the straightforward one it replaced, kept here as the reference: the candidates of each set
picked out with a mask per set, every trust computed afresh."""

import numpy as np
import pytest

from interpret.local_meaning import (
    INTENSITY_SIGMA,
    LOG_MAX_RATIO,
    MIRROR_WEIGHT,
    PATTERN_MAX,
    SYMMETRY_PRIOR,
    SYMMETRY_TRUST,
    Comparisons,
    LocalMeaning,
    Part,
    firm,
)
from interpret.methods import make
from interpret.robot_options import robot_options


def _reference_capped_log(ratio, power=1.0):
    with np.errstate(divide="ignore"):
        logs = np.clip(np.log(ratio), -1e3, 1e3)
    return np.clip(logs * power, -LOG_MAX_RATIO, LOG_MAX_RATIO)


class ReferenceQuery(LocalMeaning):
    """LocalMeaning with the query path as it was before it was made faster."""

    def _mirror_trust(self, set_ids):
        if self._mirror is None:
            return np.zeros(len(set_ids))
        overall, prior_count = self._trust(), SYMMETRY_PRIOR[1]
        out = np.empty(len(set_ids))
        for k, set_id in enumerate(set_ids.tolist()):
            pair = self._pair_symmetry.get(min(set_id, int(self._mirror_set[set_id])), Comparisons())
            out[k] = pair.mean(overall, prior_count) / SYMMETRY_TRUST
        return np.clip(out, 0.0, 1.0)

    def _growth_power(self):
        return float(np.clip((self._growth.xy + 1.0) / (self._growth.xx + 1.0), 0.0, 1.5))

    def _changes(self, rows, n_real, ratio, explained=None):
        changes = self._store._deltas.take(rows, axis=0)
        if explained is not None:
            changes = changes - explained
        changes = changes * np.exp(_reference_capped_log(ratio, self._growth_power()))[:, None]
        if n_real < len(rows):
            _, joint_perm, joint_sign = self._mirror
            changes[n_real:] = joint_sign * changes[n_real:][:, joint_perm]
        return changes

    def _weights(self, touch, context, sensors, rows, mirror_rows, mirror_trust=1.0, spread=None):
        store = self._store
        pressed = touch[sensors].sum()
        ratio = [store._touches[np.ix_(rows, sensors)].sum(axis=1)]
        offset = [store._contexts.take(rows, axis=0) - context]
        if len(mirror_rows):
            ratio.append(store._touches[np.ix_(mirror_rows, self._mirror[0][sensors])].sum(axis=1))
            offset.append(store._contexts.take(mirror_rows, axis=0)[:, self._context_perm] * self._context_sign
                          - context)
            ratio, offset = np.concatenate(ratio), np.concatenate(offset)
        else:
            ratio, offset = ratio[0], offset[0]
        with np.errstate(over="ignore"):
            ratio = pressed / ratio
        d2 = (offset * offset) @ (1.0 / (self._spread() if spread is None else spread) ** 2)
        side = np.r_[np.ones(len(rows)), np.full(len(mirror_rows), MIRROR_WEIGHT * mirror_trust)]
        closeness = np.exp(-_reference_capped_log(ratio) ** 2 / (2 * INTENSITY_SIGMA**2))
        if len(rows) and len(mirror_rows):
            best_real, best_mirror = closeness[: len(rows)].max(), closeness[len(rows):].max()
            if best_mirror > best_real:
                closeness[len(rows):] *= (best_real / best_mirror) ** (1 - mirror_trust)
        return ratio, d2, side * closeness

    def _cover(self, touch, context):
        touch = firm(np.asarray(touch, float).reshape(1, self.n_sensors))[0]
        context = np.asarray(context, float).reshape(self.n_context)
        remaining = touch > 0
        index = self._store._candidates(np.flatnonzero(remaining), ordered=False)
        sets = self._set_of[index]
        mirror_index, mirror_sets, trust_of = index[:0], sets[:0], {}
        if self._mirror is not None and remaining.any():
            mirror_index = self._store._candidates(np.sort(self._mirror[0][np.flatnonzero(remaining)]), ordered=False)
            own = self._set_of[mirror_index]
            mirror_sets = self._mirror_set[own]
            keep = mirror_sets != own
            candidates = np.unique(mirror_sets[keep])
            trust = self._mirror_trust(candidates)
            trust_of = dict(zip(candidates.tolist(), trust.tolist(), strict=True))
            keep &= np.isin(mirror_sets, candidates[trust > 0])
            mirror_index, mirror_sets = mirror_index[keep], mirror_sets[keep]
        if len(index) + len(mirror_index) == 0:
            return touch, [], remaining
        ids, counts = np.unique(np.concatenate([sets, mirror_sets]), return_counts=True)
        sizes = self._set_sensors.sizes(ids)
        used, wanted = 0, sum(1 << int(s) for s in np.flatnonzero(remaining))
        parts = []
        for set_id, _, _ in sorted(zip(ids.tolist(), (-sizes).tolist(), (-counts).tolist(), strict=True),
                                   key=lambda entry: (entry[1], entry[2], self._bits(entry[0]))):
            if self._bits(set_id) & used:
                continue
            sensors = self._set_sensors[set_id]
            rows, mirror_rows = index[sets == set_id], mirror_index[mirror_sets == set_id]
            if len(sensors) > 1:  # the examples pressed in about the touch's proportions, one by one
                shares = touch[sensors] / touch[sensors].sum()

                def alike(row, faces, shares=shares):
                    pressed = self._store._touches[row, faces]
                    return 0.5 * np.abs(pressed / pressed.sum() - shares).sum() <= PATTERN_MAX

                rows = np.array([r for r in rows.tolist() if alike(r, sensors)], dtype=np.int64)
                mirror_rows = np.array([r for r in mirror_rows.tolist() if alike(r, self._mirror[0][sensors])],
                                       dtype=np.int64)
                if not len(rows) and not len(mirror_rows):
                    continue
            used |= self._bits(set_id)
            remaining[sensors] = False
            split, switched = self._split(set_id, rows), None
            if split is not None:
                keep = split.keep(rows, self._store._contexts[rows], context)
                rows, switched = rows[keep], rows[~keep]
                mirror_rows = mirror_rows[:0]
            trust = trust_of.get(set_id, 0.0) if len(mirror_rows) else 0.0
            parts.append(Part(sensors, np.concatenate([rows, mirror_rows]), len(rows), 1.0 if len(rows) else trust,
                              *self._weights(touch, context, sensors, rows, mirror_rows,
                                             trust**2 if len(rows) else trust), switched=switched))
            if used == wanted:
                break
        return touch, parts, remaining


def _examples(rng, count, n, n_context, m, sensors):
    """``count`` examples pressing 1-3 of ``sensors`` each, their changes a fixed map of the touch
    plus noise (so sides, opposite faces and growth compare to something), some light contacts."""
    touches = np.zeros((count, n))
    for row in touches:
        pressed = rng.choice(sensors, size=int(rng.integers(1, 4)), replace=False)
        row[pressed] = rng.uniform(0.05, 1.0, len(pressed))
    meaning = rng.normal(scale=0.2, size=(n, m))
    deltas = touches @ meaning + rng.normal(scale=0.05, size=(count, m))
    return touches, rng.normal(scale=0.3, size=(count, n_context)), deltas


def _queries(rng, n, contexts, count):
    for _ in range(count):
        touch = np.zeros(n)
        pressed = rng.choice(n, size=min(n, int(rng.integers(1, 9))), replace=False)
        touch[pressed] = rng.uniform(0.05, 1.0, len(pressed))
        yield touch, contexts[int(rng.integers(len(contexts)))] + rng.normal(scale=0.1, size=contexts.shape[1])


def _assert_same_answers(interpreter, reference, queries):
    for touch, context in queries:
        answer, confidence = interpreter.interpret_with_confidence(touch, context)
        expected, expected_confidence = reference.interpret_with_confidence(touch, context)
        np.testing.assert_allclose(answer, expected, rtol=0, atol=1e-12)
        assert confidence == pytest.approx(expected_confidence, rel=0, abs=1e-12)
        indices, weights = interpreter.weights(touch, context)
        expected_indices, expected_weights = reference.weights(touch, context)
        assert np.array_equal(indices, expected_indices)
        np.testing.assert_allclose(weights, expected_weights, rtol=0, atol=1e-12)
        alternatives = interpreter.alternatives(touch, context)
        expected_alternatives = reference.alternatives(touch, context)
        assert len(alternatives) == len(expected_alternatives)
        for one, other in zip(alternatives, expected_alternatives, strict=True):
            np.testing.assert_allclose(one, other, rtol=0, atol=1e-12)


@pytest.mark.parametrize("count, taught_share", [(1500, 1.0), (400, 0.5)])
def test_the_query_gives_the_reference_answers_with_the_robot_options(neony, count, taught_share):
    # taught_share 0.5: half the faces never taught, so opposite faces, faces taught only with others
    # and ridge answer too
    options = robot_options(neony)
    n, m = neony.n_sensors, neony.n_joints
    rng = np.random.default_rng(count)
    sensors = np.sort(rng.choice(n, size=int(taught_share * n), replace=False))
    touches, contexts, deltas = _examples(rng, count, n, m + 2, m, sensors)
    interpreter, reference = make("default", n, m, **options), ReferenceQuery(n, m, **options)
    for one in (interpreter, reference):
        one.teach_many(touches[: count // 2], contexts[: count // 2], deltas[: count // 2])
        for k in range(count // 2, count // 2 + 20):  # one by one, as the editor teaches
            one.teach(touches[k], contexts[k], deltas[k])
        one.teach_many(touches[count // 2 + 20:], contexts[count // 2 + 20:], deltas[count // 2 + 20:])
    assert any(part.n_real < len(part.rows) for touch, context in _queries(np.random.default_rng(1), n, contexts, 40)
               for part in interpreter._parts(touch, context)[1])  # mirror images answer in these queries
    _assert_same_answers(interpreter, reference, list(_queries(rng, n, contexts, 80)))


def test_the_remembered_mirror_trusts_follow_each_new_comparison_of_the_sides():
    mirror = (np.array([1, 0, 3, 2, 5, 4, 6]), np.array([1, 0, 2]), np.array([-1.0, -1.0, 1.0]))
    rng = np.random.default_rng(3)
    interpreter, reference = make("default", 7, 3, mirror=mirror), ReferenceQuery(7, 3, mirror=mirror)
    touches, contexts, deltas = _examples(rng, 120, 7, 5, 3, np.arange(7))
    queries = list(_queries(rng, 7, contexts, 10))
    for touch, context, delta in zip(touches, contexts, deltas, strict=True):
        for one in (interpreter, reference):
            one.teach(touch, context, delta)
        _assert_same_answers(interpreter, reference, queries[:2])  # trusts remembered, then compared again
    assert interpreter._symmetry.count > 0
    _assert_same_answers(interpreter, reference, queries)


def test_the_entries_of_bit_masks_are_those_of_their_unpacked_bits_in_the_same_order():
    """The sets a load numbers read their sensors from the bytes of their masks that hold a bit:
    the same (row, sensor) pairs, rising, as every bit unpacked (empty masks and full words too)."""
    from interpret.local_meaning import _mask_entries

    rng = np.random.default_rng(0)
    for count, words in [(0, 1), (1, 1), (7, 3), (2000, 3)]:
        keys = rng.integers(0, 2**63, (count, words), dtype=np.uint64)
        keys &= rng.integers(0, 2**63, (count, words), dtype=np.uint64)  # sparser, as masks are
        keys[: count // 3] = 0
        keys[count // 3: count // 3 + 1] = np.uint64(2**64 - 1)
        bits = np.unpackbits(np.ascontiguousarray(keys, dtype="<u8").view(np.uint8), axis=1, bitorder="little")
        rows, sensors = _mask_entries(keys)
        expected_rows, expected_sensors = np.nonzero(bits)
        assert np.array_equal(rows, expected_rows) and np.array_equal(sensors, expected_sensors)


def test_a_load_summing_its_ridge_moments_beside_the_set_numbering_learns_the_same_bits(neony, monkeypatch):
    import threading

    from interpret import local_meaning

    options = robot_options(neony)
    n, m = neony.n_sensors, neony.n_joints
    rng = np.random.default_rng(5)
    count = local_meaning.BESIDE_ROWS + 500
    touches, contexts, deltas = _examples(rng, count, n, m + 2, m, np.arange(n))
    threads = []
    real = local_meaning.ridge_moments

    def seen(*args):
        threads.append(threading.current_thread() is threading.main_thread())
        return real(*args)

    monkeypatch.setattr(local_meaning, "ridge_moments", seen)
    beside = make("default", n, m, **options)
    beside.teach_many(touches, contexts, deltas)
    monkeypatch.setattr(local_meaning, "BESIDE_ROWS", count + 1)
    alone = make("default", n, m, **options)
    alone.teach_many(touches, contexts, deltas)
    assert threads == [False, True]  # the load's moments on a thread of their own, then on the caller's
    assert np.array_equal(beside._gram, alone._gram) and np.array_equal(beside._cross, alone._cross)
    for touch, context in _queries(np.random.default_rng(2), n, contexts, 20):
        assert np.array_equal(beside.interpret(touch, context), alone.interpret(touch, context))
    # a failure on that thread reaches the caller
    monkeypatch.setattr(local_meaning, "BESIDE_ROWS", 1)
    monkeypatch.setattr(local_meaning, "ridge_moments", lambda *args: 1 / 0)
    with pytest.raises(ZeroDivisionError):
        make("default", n, m, **options).teach_many(touches[:10], contexts[:10], deltas[:10])


def test_the_mirror_images_of_new_sets_are_numbered_as_when_each_is_looked_up(neony):
    """A left-right mirror map is its own inverse: a new mirror image's own mirror image is the set
    it came from, which the numbering then takes without looking it up; the same ids and pairs."""
    options = robot_options(neony)
    n, m = neony.n_sensors, neony.n_joints
    rng = np.random.default_rng(11)
    touches, contexts, deltas = _examples(rng, 3000, n, m + 2, m, np.arange(n))
    swapped, looked_up = make("default", n, m, **options), make("default", n, m, **options)
    assert swapped._mirror_swaps
    looked_up._mirror_swaps = False  # every mirror image's mirror image looked up, as for any permutation
    for one in (swapped, looked_up):
        one.teach_many(touches[:2000], contexts[:2000], deltas[:2000])
        for k in range(2000, 2010):
            one.teach(touches[k], contexts[k], deltas[k])
        one.teach_many(touches[2010:], contexts[2010:], deltas[2010:])
    assert swapped._set_ids == looked_up._set_ids
    count = len(swapped._set_sensors)
    assert count == len(looked_up._set_sensors) and count > 2000
    assert np.array_equal(swapped._mirror_set[:count], looked_up._mirror_set[:count])
    mirror_set = swapped._mirror_set[:count]
    assert np.array_equal(mirror_set[mirror_set], np.arange(count))  # each pair both ways
    for touch, context in _queries(np.random.default_rng(4), n, contexts, 20):
        assert np.array_equal(swapped.interpret(touch, context), looked_up.interpret(touch, context))


def test_a_mirror_map_that_is_not_its_own_inverse_is_still_followed_set_by_set():
    cycle = (np.array([1, 2, 0, 3]), np.array([0, 1]), np.array([1.0, 1.0]))  # sensors 0 -> 1 -> 2 -> 0
    interpreter = make("default", 4, 2, mirror=cycle)
    assert not interpreter._mirror_swaps
    interpreter.teach_many(np.array([[1.0, 0, 0, 0], [0, 0, 0, 1.0]]), np.zeros((2, 2 + 2)), np.ones((2, 2)))
    count = len(interpreter._set_sensors)
    sets = [tuple(interpreter._set_sensors[k].tolist()) for k in range(count)]
    assert sorted(sets) == [(0,), (1,), (2,), (3,)]  # {0}, its images {2} (inverse map) and {1}, and {3}
    mirror_set = interpreter._mirror_set[:count]
    for k in range(count):
        image = tuple(np.sort(np.argsort(cycle[0])[interpreter._set_sensors[k]]).tolist())
        assert sets[int(mirror_set[k])] == image
