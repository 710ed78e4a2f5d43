"""Interpreter methods by name (interpret.methods) and the comparison protocol."""

import math
import warnings

import numpy as np
import pytest

from interpret.hard_teachers import hard_teachers
from interpret.local_meaning import LIGHT, MAX_RATIO, SYMMETRY_TRUST, firm
from interpret.methods import METHODS, make
from interpret.protocol import probe_set, run_session, session_targets
from interpret.robot_options import robot_options
from interpret.teachers import DirectTeacher, PhysicalTeacher


def _random_examples(rng, count, n_sensors=7, n_joints=3):
    touches = np.zeros((count, n_sensors))
    for row in range(count):
        pressed = rng.choice(n_sensors, size=int(rng.integers(1, 4)), replace=False)
        touches[row, pressed] = rng.choice([0.1, 0.3, 0.6, 1.0], size=len(pressed))
    contexts = rng.normal(size=(count, n_joints + 2))
    deltas = rng.normal(scale=0.2, size=(count, n_joints))
    return touches, contexts, deltas


@pytest.mark.parametrize("name", list(METHODS))
def test_every_method_has_the_api(name):
    rng = np.random.default_rng(0)
    touches, contexts, deltas = _random_examples(rng, 30)
    one = make(name, 7, 3)
    assert one.n_examples == 0
    assert one.interpret(touches[0], contexts[0]) == pytest.approx(np.zeros(3))
    assert one.confidence(touches[0], contexts[0]) == 0.0
    for t, c, d in zip(touches, contexts, deltas, strict=True):
        one.teach(t, c, d)
    batch = make(name, 7, 3)
    batch.teach_many(touches, contexts, deltas)
    assert one.n_examples == batch.n_examples == 30
    assert one.context(np.zeros(3)).shape == (5,)
    for t, c in zip(touches[:10], contexts[:10], strict=True):
        answer = one.interpret(t, c)
        assert answer.shape == (3,) and np.all(np.isfinite(answer))
        assert batch.interpret(t, c) == pytest.approx(answer)
        assert 0.0 <= one.confidence(t, c) <= 1.0


def test_make_names_what_it_expected():
    with pytest.raises(ValueError, match="method 'lwr': expected one of default, kernel"):
        make("lwr", 3, 2)
    with pytest.raises(ValueError, match="option 'mirrors'"):
        make("default", 3, 2, mirrors=None)
    with pytest.raises(ValueError, match=r"mirror\.sensor_perm: expected a permutation of 3"):
        make("default", 3, 2, mirror=([0, 0, 1], [1, 0], [1, 1]))
    interpreter = make("default", 3, 2)
    with pytest.raises(ValueError, match=r"example 1\.touch: expected intensities in \[0, 1\]"):
        interpreter.teach_many(np.array([[0.5, 0, 0], [1.5, 0, 0]]), np.zeros((2, 4)), np.zeros((2, 2)))
    with pytest.raises(ValueError, match="2 touches, 1 contexts and 2 deltas"):
        interpreter.teach_many(np.ones((2, 3)), np.zeros((1, 4)), np.zeros((2, 2)))
    assert interpreter.n_examples == 0


def test_kernel_method_is_the_thesis_formula_example_by_example():
    rng = np.random.default_rng(1)
    touches, contexts, deltas = _random_examples(rng, 60)
    kernel = make("kernel", 7, 3)
    kernel.teach_many(touches, contexts, deltas)
    spread = contexts.std(axis=0)
    for _ in range(20):
        query = np.where(rng.random(7) < 0.5, rng.choice([0.2, 0.5, 1.0], 7), 0.0)
        query[rng.integers(7)] = 0.7
        context = rng.normal(size=5)
        expected = np.zeros(3)
        for touch, ctx, delta in zip(touches, contexts, deltas, strict=True):
            pressed = [s for s in range(7) if touch[s] > 0]
            if any(query[s] <= 0 for s in pressed):
                continue
            ratio = math.prod(query[s] / touch[s] for s in pressed)
            rest = sum(query[s] ** 2 for s in range(7) if s not in pressed)
            distance2 = float(np.sum(((ctx - context) / spread) ** 2))
            expected += ratio / (1 + math.sqrt(distance2 + rest)) * delta
        assert kernel.interpret(query, context) == pytest.approx(expected, abs=1e-12)


def test_ridge_is_eq_3_4_on_the_raw_input():
    rng = np.random.default_rng(2)
    touches, contexts, deltas = _random_examples(rng, 40)
    ridge = make("ridge", 7, 3)
    ridge.teach_many(touches[:25], contexts[:25], deltas[:25])
    ridge.interpret(touches[0], contexts[0])  # solved once, then more examples arrive
    ridge.teach_many(touches[25:], contexts[25:], deltas[25:])
    x = np.hstack([touches, contexts])
    expected = np.linalg.solve(x.T @ x + 0.1 * np.eye(x.shape[1]), x.T @ deltas)
    query = np.concatenate([touches[3], contexts[7]])
    assert ridge.interpret(touches[3], contexts[7]) == pytest.approx(query @ expected)


def test_default_superposes_two_faces_taught_apart_without_halving():
    chin, cheek = np.array([1.0, 0, 0]), np.array([0, 1.0, 0])
    context = np.zeros(4)
    for name, share in (("default", 1.0), ("kernel", 0.5)):
        interpreter = make(name, 3, 2)
        interpreter.teach(chin, context, [0.2, 0.0])
        interpreter.teach(cheek, context, [0.0, -0.3])
        both = interpreter.interpret(chin + cheek, context)
        assert both == pytest.approx([0.2 * share, -0.3 * share]), name


def test_an_untrusted_mirror_image_pressed_as_hard_as_the_query_does_not_outweigh_a_real_example():
    """One real example pressed lightly (0.2) and one mirror image pressed as hard as the query
    (1.0): the mirror image's closeness in intensity counts as far as the pair is trusted."""
    interpreter = make("default", 2, 2, mirror=(np.array([1, 0]), np.array([1, 0]), np.array([1.0, 1.0])))
    interpreter.teach([0.2, 0], np.zeros(4), [0.1, 0.0])
    interpreter.teach([0, 1.0], np.zeros(4), [0.3, 0.0])  # its mirror image presses sensor 0, meaning joint 1
    real, mirrored = np.array([0]), np.array([1])
    for trust, real_wins in ((0.1, True), (0.25, True), (1.0, False)):  # trust: the mirror trust squared
        _, _, prior = interpreter._weights(np.array([1.0, 0]), np.zeros(4), np.array([0]), real, mirrored, trust)
        assert (prior[0] > prior[1]) == real_wins, trust
    _, _, full = interpreter._weights(np.array([1.0, 0]), np.zeros(4), np.array([0]), real, mirrored, 1.0)
    assert full[1] == pytest.approx(0.3)  # fully trusted: MIRROR_WEIGHT, its intensity as close as can be


def test_a_face_taught_only_with_another_answers_what_those_examples_leave():
    """Hand taught alone, hand and elbow together: the elbow alone gets the rest of the pair's
    change, from two such examples (one is not enough; ridge guesses then), and a batch load
    answers as teaching one by one does."""
    hand, elbow = np.array([0.5, 0, 0]), np.array([0, 0.5, 0])
    contexts = np.array([[0.0, 0, 0, 0, 0], [0.1, 0, 0, 0, 0], [-0.1, 0, 0, 0, 0]])
    taught = [(hand, contexts[0], [0.2, 0.0, 0.0]), (hand, contexts[1], [0.2, 0.0, 0.0]),
              (hand + elbow, contexts[1], [0.2, 0.3, 0.0]), (hand + elbow, contexts[2], [0.2, 0.3, 0.0])]
    one_by_one = make("default", 3, 3)
    for touch, context, delta in taught[:3]:
        one_by_one.teach(touch, context, delta)
    index, _ = one_by_one.weights(elbow, contexts[0])
    assert len(index) == 0 and not np.allclose(one_by_one.interpret(elbow, contexts[0]), [0.0, 0.3, 0.0], atol=0.03)
    one_by_one.teach(*taught[3])
    answer = one_by_one.interpret(elbow, contexts[0])
    assert answer == pytest.approx([0.0, 0.3, 0.0], abs=1e-9)
    assert one_by_one.interpret(elbow / 2, contexts[0]) == pytest.approx([0.0, 0.15, 0.0], abs=1e-9)
    index, weights = one_by_one.weights(elbow, contexts[0])
    assert sorted(index.tolist()) == [2, 3] and weights.sum() == pytest.approx(1.0)
    assert one_by_one.confidence(elbow, contexts[0]) > 0.5
    batch = make("default", 3, 3)
    batch.teach_many(*(np.array(column) for column in zip(*taught, strict=True)))
    assert batch.interpret(elbow, contexts[0]) == pytest.approx(answer, abs=1e-12)


def test_default_averages_a_touch_taught_twice_and_scales_with_the_push():
    interpreter = make("default", 2, 1)
    interpreter.teach([0.5, 0], np.zeros(3), [0.1])
    interpreter.teach([0.5, 0], np.zeros(3), [0.1])
    assert interpreter.interpret(np.array([0.5, 0]), np.zeros(3)) == pytest.approx([0.1])  # the kernel: 0.2
    assert interpreter.interpret(np.array([1.0, 0]), np.zeros(3)) == pytest.approx([0.2])


def test_how_much_more_a_harder_press_means_is_learnt_from_the_user():
    """A user whose change grows as the square root of the press is answered so, after a few
    examples; one whose change is proportional keeps the thesis's proportion; with no example
    taught twice the power is 1."""
    def taught(power):
        interpreter = make("default", 1, 1)
        for k, intensity in enumerate((0.2, 0.4, 0.8, 0.3, 0.6, 1.0)):
            interpreter.teach([intensity], [0.01 * k, 0, 0], [0.3 * intensity**power])
        return interpreter

    root, proportional = taught(0.5), taught(1.0)
    assert 0.5 <= root._growth_power() < 0.75 and proportional._growth_power() == pytest.approx(1.0)
    # a press of 0.1, lighter than any taught: the root user means 0.3 * 0.1 ** 0.5 = 0.095
    light = root.interpret(np.array([0.1]), np.zeros(3))[0]
    assert abs(light - 0.3 * 0.1**0.5) < abs(0.3 * 0.1 / 0.2 * 0.2**0.5 - 0.3 * 0.1**0.5)  # closer than in proportion
    assert proportional.interpret(np.array([0.1]), np.zeros(3))[0] == pytest.approx(0.03, rel=0.05)
    once = make("default", 2, 1)
    once.teach([0.2, 0], np.zeros(3), [0.1])
    once.teach([0, 0.8], np.zeros(3), [0.1])
    assert once._growth_power() == 1.0


def test_the_learnt_power_scales_the_whole_intensity_ratio_and_the_scale_is_capped():
    """Face 0 teaches the power (a change growing as the square root of the press); face 1, taught
    once at 0.1, answers a press of 0.5 with 5 ** power of its change (not 3 ** power: the cap is
    on the scale, not on the ratio) and a press of 1.0 with at most MAX_RATIO of it."""
    interpreter = make("default", 2, 2)
    for k, intensity in enumerate((0.2, 0.4, 0.8, 0.3, 0.6, 1.0)):
        interpreter.teach([intensity, 0], [0.01 * k, 0, 0, 0], [0.3 * intensity**0.5, 0.0])
    interpreter.teach([0, 0.1], np.zeros(4), [0.0, 0.1])
    power = interpreter._growth_power()
    assert 0.5 <= power < 0.75
    assert interpreter.interpret(np.array([0, 0.5]), np.zeros(4))[1] == pytest.approx(0.1 * 5**power)
    assert interpreter.interpret(np.array([0, 1.0]), np.zeros(4))[1] == pytest.approx(0.1 * min(10**power, MAX_RATIO))


def test_default_answers_finitely_and_quietly_beside_an_example_pressed_absurdly_lightly():
    """A press of 1e-310 is a legal intensity: its intensity ratio to a real press overflows, and
    the capped scale and the learnt power must not turn that into a warning, inf or NaN."""
    interpreter = make("default", 2, 2, mirror=(np.array([1, 0]), np.array([1, 0]), np.array([1.0, 1.0])))
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        for k, intensity in enumerate((1e-310, 1.0, 1e-310, 0.5)):
            interpreter.teach([intensity, 0], [0.1 * k, 0, 0, 0], [0.2, 0.0])
        interpreter.teach([0, 1e-310], np.zeros(4), [0.0, 0.1])
        for touch in ([1.0, 0], [1e-310, 0], [0, 1.0], [1.0, 1.0]):
            answer, confidence = interpreter.interpret_with_confidence(np.array(touch), np.zeros(4))
            assert np.all(np.isfinite(answer)) and 0 <= confidence <= 1
    assert 0 <= interpreter._growth_power() <= 1.5


def test_default_follows_meanings_that_depend_on_the_posture():
    """Taught as +0.2 with the joint at -1 rad and -0.2 at +1 rad: each posture gets its own."""
    interpreter = make("default", 1, 1)
    for angle, meant in ((-1.0, 0.2), (1.0, -0.2)):
        for jitter in (-0.05, 0.0, 0.05):
            interpreter.teach([1.0], [angle + jitter, 0, 0], [meant])
    assert interpreter.interpret(np.array([1.0]), np.array([-1.0, 0, 0]))[0] == pytest.approx(0.2, abs=0.02)
    assert interpreter.interpret(np.array([1.0]), np.array([1.0, 0, 0]))[0] == pytest.approx(-0.2, abs=0.02)


def test_a_light_brush_beside_a_firm_press_is_taken_as_accidental():
    assert firm(np.array([[0.6, LIGHT, 0.0], [LIGHT, LIGHT, 0.0]])).tolist() == [[0.6, 0, 0], [LIGHT, LIGHT, 0]]
    interpreter = make("default", 3, 1)
    interpreter.teach([0.6, 0.1, 0.0], np.zeros(3), [0.3])
    assert interpreter.interpret(np.array([0.6, 0, 0]), np.zeros(3)) == pytest.approx([0.3])
    assert interpreter.interpret(np.array([0.6, 0, 0.1]), np.zeros(3)) == pytest.approx([0.3])


def test_mirror_transfers_a_meaning_to_the_other_side_until_the_user_proves_asymmetric():
    # sensors 0 and 1 mirror each other, 2 is on the plane; joints 0 and 1 mirror with sign -1
    mirror = (np.array([1, 0, 2]), np.array([1, 0]), np.array([-1.0, -1.0]))
    interpreter = make("default", 3, 2, mirror=mirror)
    interpreter.teach([0.5, 0, 0], [0.1, 0.0, 0, 0], [0.2, 0.0])
    assert interpreter.n_examples == 1
    assert interpreter.interpret(np.array([0, 0.5, 0]), np.array([0.0, -0.1, 0, 0])) == pytest.approx([0.0, -0.2])
    assert interpreter.confidence(np.array([0, 0.5, 0]), np.zeros(4)) < interpreter.confidence(
        np.array([0.5, 0, 0]), np.zeros(4))
    assert interpreter.symmetric
    for _ in range(4):  # the other side means the opposite of the mirror image, again and again
        interpreter.teach([0, 0.5, 0], [0.0, -0.1, 0, 0], [0.0, 0.2])
        interpreter.teach([0.5, 0, 0], [0.1, 0.0, 0, 0], [0.2, 0.0])
    assert not interpreter.symmetric
    assert interpreter.interpret(np.array([0, 0.5, 0]), np.zeros(4)) == pytest.approx([0.0, 0.2])


def test_one_asymmetric_pair_of_faces_keeps_its_own_meaning_and_the_mirror_elsewhere():
    # sensor pairs (0, 1), (3, 4), (5, 6) mirror each other, 2 is on the plane; joints 0 and 1 mirror
    mirror = (np.array([1, 0, 2, 4, 3, 6, 5]), np.array([1, 0]), np.array([-1.0, -1.0]))
    interpreter = make("default", 7, 2, mirror=mirror)
    context = np.zeros(4)

    def touch(sensor):
        out = np.zeros(7)
        out[sensor] = 0.5
        return out

    for _ in range(6):  # the user's faces 5 and 6 mean mirror images of each other
        interpreter.teach(touch(5), context, [0.1, 0.0])
        interpreter.teach(touch(6), context, [0.0, -0.1])
    for _ in range(2):  # but face 4 means the opposite of face 3's mirror image
        interpreter.teach(touch(3), context, [0.2, 0.0])
        interpreter.teach(touch(4), context, [0.0, 0.2])
    interpreter.teach(touch(0), context, [0.2, 0.0])
    assert interpreter.symmetric
    assert interpreter.interpret(touch(4), context) == pytest.approx([0.0, 0.2])  # its own meaning only
    assert interpreter.interpret(touch(3), context) == pytest.approx([0.2, 0.0])
    assert interpreter.interpret(touch(1), context) == pytest.approx([0.0, -0.2])  # face 0's mirror image


def test_confidence_grows_with_support_and_is_zero_for_an_untaught_face():
    interpreter = make("default", 2, 1)
    touch, context = np.array([0.5, 0.0]), np.zeros(3)
    interpreter.teach(touch, context, [0.1])
    one = interpreter.confidence(touch, context)
    interpreter.teach(touch, context, [0.1])
    assert 0.5 < one < interpreter.confidence(touch, context) <= 1.0
    assert interpreter.confidence(np.array([0.0, 0.5]), context) == 0.0
    assert interpreter.confidence(np.array([0.5, 0.5]), context) == pytest.approx(
        interpreter.confidence(touch, context) / 2)


def test_confidence_is_lower_where_the_taught_examples_disagree():
    touch, context = np.array([0.5, 0.0]), np.zeros(4)
    agreeing, disagreeing, reversed_ = make("default", 2, 2), make("default", 2, 2), make("default", 2, 2)
    for delta in ([0.1, 0.0], [0.1, 0.01], [0.09, 0.0]):
        agreeing.teach(touch, context, delta)
    for delta in ([0.1, 0.0], [0.0, 0.1], [0.1, 0.1]):
        disagreeing.teach(touch, context, delta)
    for delta in ([0.1, 0.0], [-0.1, 0.0]):
        reversed_.teach(touch, context, delta)
    sure, unsure = agreeing.confidence(touch, context), disagreeing.confidence(touch, context)
    assert 0.8 < sure <= 1.0 and 0.2 < unsure < 0.6 * sure  # the same support, 3 examples each
    assert reversed_.confidence(touch, context) == 0.0  # taught both ways: nothing to be sure of


def test_default_beats_kernel_on_a_short_session_of_two_kinds_of_teacher(vision4g):
    options = robot_options(vision4g)
    for name, teacher_of in (("direct", lambda seed: DirectTeacher(vision4g)),
                             ("cases", lambda seed: hard_teachers(vision4g, seed)["cases"])):
        probes = probe_set(teacher_of(1000), 25, 1000, vision4g.n_joints + 2)
        result = {}
        for method in ("kernel", "default"):
            teacher = teacher_of(0)
            interpreter = make(method, vision4g.n_sensors, vision4g.n_joints, **options)
            result[method] = run_session(teacher, interpreter, session_targets(teacher, 80, 0), probes, 80, 10)
        kernel_reach = result["kernel"].taught_to_reach(0.5)
        ours = result["default"].taught_to_reach(0.5)
        assert ours is not None, name
        assert kernel_reach is None or ours <= 0.7 * kernel_reach, name
        assert result["default"].error_deg[-1] < 0.6 * result["kernel"].error_deg[-1], name


@pytest.mark.parametrize("name", list(METHODS))
def test_weights_name_the_taught_examples_that_answer(name):
    interpreter = make(name, 3, 1, mirror=(np.array([1, 0, 2]), np.array([0]), np.array([1.0])))
    interpreter.teach([0.5, 0, 0], np.zeros(3), [0.1])
    interpreter.teach([0, 0, 0.5], np.zeros(3), [0.2])
    index, weights = interpreter.weights(np.array([0.5, 0, 0]), np.zeros(3))
    assert len(index) == len(weights) and set(index.tolist()) <= {0, 1}
    assert 0 in index[weights > 0].tolist()


def test_a_batch_stores_firm_touches_and_the_ridge_moments_and_spreads_over_mirror_images():
    """The batch path works on the pressed entries only; this is what it must equal, densely.  Mirror
    images are not stored, but the context spread counts them as if they were."""
    rng = np.random.default_rng(4)
    touches, contexts, deltas = _random_examples(rng, 60)
    touches[::5, 6] = LIGHT  # light brushes beside firmer presses are dropped
    mirror = (np.array([1, 0, 3, 2, 4, 6, 5]), np.array([1, 0, 2]), np.array([-1.0, -1.0, 1.0]))
    interpreter = make("default", 7, 3, mirror=mirror)
    interpreter.teach_many(touches, contexts, deltas)
    light = (touches > 0) & (touches <= LIGHT) & (touches > LIGHT).any(axis=1, keepdims=True)
    firm_touches = np.where(light, 0.0, touches)
    mirrored = firm_touches[:, mirror[0]]
    differs = np.any((mirrored > 0) != (firm_touches > 0), axis=1)
    assert 0 < differs.sum() < 60
    assert np.array_equal(interpreter._store.touches, firm_touches) and interpreter.n_examples == 60
    mirrored_contexts = np.hstack([mirror[2] * contexts[:, mirror[1]], contexts[:, 3:4], -contexts[:, 4:]])[differs]
    assert interpreter._spread() == pytest.approx(np.vstack([contexts, mirrored_contexts]).std(axis=0), rel=1e-9)
    x = np.hstack([firm_touches, contexts])
    assert interpreter._gram == pytest.approx(x.T @ x, abs=1e-12)
    assert interpreter._cross == pytest.approx(x.T @ deltas, abs=1e-12)


def test_a_mirror_image_answers_with_the_mirrored_change_in_the_mirrored_posture():
    mirror = (np.array([1, 0, 2]), np.array([1, 0, 2]), np.array([1.0, 1.0, -1.0]))
    interpreter = make("default", 3, 3, mirror=mirror)
    context = np.array([0.3, -0.1, 0.2, 0.05, 0.4])
    interpreter.teach(np.array([0.5, 0.0, 0.0]), context, np.array([0.2, 0.0, 0.1]))
    interpreter.teach(np.array([0.0, 0.0, 0.5]), context, np.array([0.0, 0.0, 0.3]))  # its own mirror image
    mirrored_context = np.array([-0.1, 0.3, -0.2, 0.05, -0.4])
    assert interpreter.interpret(np.array([0.0, 0.5, 0.0]), mirrored_context) == pytest.approx([0.0, 0.2, -0.1])
    assert interpreter.weights(np.array([0.0, 0.5, 0.0]), mirrored_context)[0].size == 0  # no taught example of it
    assert interpreter.interpret(np.array([0.0, 0.0, 0.5]), context) == pytest.approx([0.0, 0.0, 0.3])


@pytest.mark.parametrize("pressed_per_row", [2, 12])
def test_ridge_moments_sparse_and_dense_agree(pressed_per_row):
    from interpret.interpreter import Pressed, ridge_moments

    rng = np.random.default_rng(5)
    touches = np.zeros((50, 20))
    for row in touches:
        row[rng.choice(20, pressed_per_row, replace=False)] = rng.uniform(0.05, 1.0, pressed_per_row)
    contexts, deltas = rng.normal(size=(50, 4)), rng.normal(size=(50, 3))
    gram, cross = ridge_moments(touches, contexts, deltas, Pressed.of(touches))  # 12 a row: the dense product
    x = np.hstack([touches, contexts])
    assert gram == pytest.approx(x.T @ x, abs=1e-12) and cross == pytest.approx(x.T @ deltas, abs=1e-12)


def test_mirror_trust_near_the_bar_changes_the_mirrored_answer_a_little_not_all_at_once():
    # a session's overall trust wavered around the bar: with a hard switch every face taught only on
    # the other side lost its answer at once (probe error 5.9 -> 9.8 degrees) and got it back later
    mirror = (np.array([1, 0, 3, 2, 4]), np.array([1, 0]), np.array([-1.0, -1.0]))
    context = np.zeros(4)
    cosine = 0.2  # faces 2 and 3 mean changes at this cosine to each other's mirror image

    def touch(sensor):
        out = np.zeros(5)
        out[sensor] = 0.5
        return out

    interpreter = make("default", 5, 2, mirror=mirror)
    interpreter.teach(touch(0), context, [0.2, 0.0])  # face 1 is never taught: it answers as face 0's mirror
    answers, trusts = [], []
    for _ in range(12):
        interpreter.teach(touch(2), context, [0.1, 0.0])
        interpreter.teach(touch(3), context, [0.1 * np.sqrt(1 - cosine**2), -0.1 * cosine])
        answers.append(-interpreter.interpret(touch(1), context)[1])
        trusts.append(interpreter._trust())
    assert trusts[0] > SYMMETRY_TRUST > trusts[-1] > cosine  # the overall trust crossed the bar
    assert answers[0] == pytest.approx(0.2)  # trusted: the whole mirror image
    assert np.all(np.diff(answers) <= 1e-12)  # less and less of it, never more
    assert np.max(-np.diff(answers)) < 0.1 * 0.2  # no one comparison takes a tenth of it away
    assert answers[-1] == pytest.approx(0.2 * trusts[-1] / SYMMETRY_TRUST)  # as far as it is trusted


def _pushing_user(n=6, m=3, seed=0):
    """A fake body whose push responses are a fixed matrix, and a function giving them."""
    responses = np.random.default_rng(seed).normal(size=(n, m))
    return responses, (lambda posture, sensors: responses[np.asarray(sensors, dtype=int)])


def test_a_user_who_moves_limbs_as_they_yield_is_answered_on_faces_never_taught():
    responses, push = _pushing_user()
    interpreter, without = make("default", 6, 3, push_response=push), make("default", 6, 3)
    context = np.zeros(5)
    for _ in range(10):  # the user taught faces 0-2, each meaning 0.4 x its push response
        for sensor in range(3):
            touch = np.zeros(6)
            touch[sensor] = 0.5
            interpreter.teach(touch, context, 0.4 * 0.5 * responses[sensor])
            without.teach(touch, context, 0.4 * 0.5 * responses[sensor])
    touch = np.zeros(6)
    touch[4] = 0.8  # never taught
    meant = 0.4 * 0.8 * responses[4]
    error = np.max(np.abs(interpreter.interpret(touch, context) - meant))
    assert error < 0.4 * np.max(np.abs(meant))  # most of the way there after 30 examples
    assert error < 0.5 * np.max(np.abs(without.interpret(touch, context) - meant))
    weight = interpreter._push.fit()[1]
    assert 0.5 < weight < 1 and interpreter.confidence(touch, context) == pytest.approx(weight)
    assert without.confidence(touch, context) == 0.0
    taught, far = np.eye(6)[0] * 0.5, np.full(5, 5.0)  # a taught face, far from where it was taught
    unsure = without.confidence(taught, far)
    assert 0 < unsure < 0.5 and interpreter.confidence(taught, far) == pytest.approx(1 - (1 - unsure) * (1 - weight))


def test_a_user_whose_meanings_do_not_follow_the_push_is_answered_as_without_it():
    _, push = _pushing_user()
    rng = np.random.default_rng(1)
    interpreter, without = make("default", 6, 3, push_response=push), make("default", 6, 3)
    for _ in range(30):
        touch = np.zeros(6)
        touch[rng.integers(6)] = rng.uniform(0.2, 1.0)
        context, delta = rng.normal(size=5), rng.normal(scale=0.2, size=3)
        interpreter.teach(touch, context, delta)
        without.teach(touch, context, delta)
    for _ in range(20):
        touch = np.zeros(6)
        touch[rng.choice(6, 2, replace=False)] = rng.uniform(0.2, 1.0, 2)
        context = rng.normal(size=5)
        assert interpreter.interpret(touch, context) == pytest.approx(without.interpret(touch, context))


def test_the_push_prior_is_the_same_after_a_restart_and_ignores_a_broken_body():
    responses, push = _pushing_user()
    rng = np.random.default_rng(2)
    touches = np.zeros((40, 6))
    touches[np.arange(40), rng.integers(4, size=40)] = rng.uniform(0.2, 1.0, 40)
    contexts = rng.normal(size=(40, 5))
    deltas = 0.3 * touches @ responses + rng.normal(scale=0.01, size=(40, 3))
    one_by_one, batch = make("default", 6, 3, push_response=push), make("default", 6, 3, push_response=push)
    for touch, context, delta in zip(touches, contexts, deltas, strict=True):
        one_by_one.teach(touch, context, delta)
    batch.teach_many(touches, contexts, deltas)
    query = np.zeros(6)
    query[[1, 5]] = [0.6, 0.7]
    assert one_by_one.interpret(query, contexts[0]) == pytest.approx(batch.interpret(query, contexts[0]))
    broken = make("default", 6, 3, push_response=lambda posture, sensors: np.full((len(sensors), 3), np.nan))
    broken.teach_many(touches, contexts, deltas)
    assert np.all(np.isfinite(broken.interpret(query, contexts[0])))
    with pytest.raises(ValueError, match="push_response"):
        make("default", 6, 3, push_response=np.zeros((6, 3)))


def test_the_physical_teacher_is_answered_on_a_face_never_taught(vision4g):
    options = robot_options(vision4g)
    teacher = PhysicalTeacher(vision4g)
    interpreter = make("default", vision4g.n_sensors, vision4g.n_joints, **options)
    without = make("default", vision4g.n_sensors, vision4g.n_joints, mirror=options["mirror"])
    rng = np.random.default_rng(3)
    posture = vision4g.default_posture
    taught = set()
    while interpreter.n_examples < 30:
        target = vision4g.clamp(posture + rng.normal(scale=0.3, size=vision4g.n_joints))
        intent = teacher.intent(posture, target)
        if intent is not None:
            interpreter.teach(intent.touch, interpreter.context(posture), intent.delta)
            without.teach(intent.touch, interpreter.context(posture), intent.delta)
            taught.update(np.flatnonzero(intent.touch).tolist())
            taught.update(options["mirror"][0][np.flatnonzero(intent.touch)].tolist())
    responses = teacher.compliance * teacher.responses(posture)
    strong = [s for s in np.argsort(-np.max(np.abs(responses), axis=1)) if s not in taught][:5]
    for sensor in strong:
        touch = np.zeros(vision4g.n_sensors)
        touch[sensor] = 1.0
        meant = responses[sensor]
        error = np.max(np.abs(interpreter.interpret(touch, interpreter.context(posture)) - meant))
        assert error < 0.35 * np.max(np.abs(meant)), vision4g.sensors[sensor].name
        assert error < 0.5 * np.max(np.abs(without.interpret(touch, interpreter.context(posture)) - meant))


def test_a_face_never_taught_answers_the_reverse_of_its_opposite_face_while_the_user_agrees():
    opposite = np.array([1, 0, 3, 2, 4])  # faces 0 / 1 and 2 / 3 are opposite each other; 4 has none
    interpreter, without = make("default", 5, 2, opposite=opposite), make("default", 5, 2)
    for one in (interpreter, without):
        one.teach([0.5, 0, 0, 0, 0], np.zeros(4), [0.2, 0.0])
    assert interpreter.interpret(np.array([0, 1.0, 0, 0, 0]), np.zeros(4)) == pytest.approx([-0.4, 0.0])
    assert without.interpret(np.array([0, 1.0, 0, 0, 0]), np.zeros(4)) == pytest.approx([0.0, 0.0], abs=1e-9)
    assert interpreter.confidence(np.array([0, 0.5, 0, 0, 0]), np.zeros(4)) > 0.3
    assert interpreter.interpret(np.array([0, 0, 0, 0, 0.5]), np.zeros(4)) == pytest.approx([0.0, 0.0], abs=1e-9)
    for _ in range(4):  # a user whose opposite faces mean the same change, not the reverse
        interpreter.teach([0, 0, 0.5, 0, 0], np.zeros(4), [0.0, 0.2])
        interpreter.teach([0, 0, 0, 0.5, 0], np.zeros(4), [0.0, 0.2])
    assert interpreter._opposite_trust() == 0.0
    assert interpreter.interpret(np.array([0, 1.0, 0, 0, 0]), np.zeros(4))[0] == pytest.approx(0.0, abs=0.05)
    with pytest.raises(ValueError, match="opposite: expected 5 sensor indices"):
        make("default", 5, 2, opposite=[1, 2, 0, 3, 4])


def test_opposite_faces_are_found_on_every_cuboid_and_compared_the_same_after_a_restart(vision4g):
    options = robot_options(vision4g)
    opposite = options["opposite"]
    normals = vision4g.sensor_jacobians(vision4g.default_posture)[1]
    paired = np.flatnonzero(opposite != np.arange(vision4g.n_sensors))
    assert len(paired) == vision4g.n_sensors and np.all(opposite[opposite] == np.arange(vision4g.n_sensors))
    assert np.all(np.einsum("ij,ij->i", normals[paired], normals[opposite[paired]]) < -0.9)
    assert all(vision4g.sensors[s].part == vision4g.sensors[opposite[s]].part for s in paired)
    trusts = {}
    for name in ("cases", "loose"):  # opposite faces mean reverse changes, and a fixed random mix each
        teacher = hard_teachers(vision4g, 0)[name]
        interpreter = make("default", vision4g.n_sensors, vision4g.n_joints, **options)
        run_session(teacher, interpreter, session_targets(teacher, 60, 0),
                    probe_set(hard_teachers(vision4g, 1)[name], 5, 1, vision4g.n_joints + 2), 60, 30)
        store = interpreter._store
        batch = make("default", vision4g.n_sensors, vision4g.n_joints, **options)
        batch.teach_many(store.touches, store.contexts, store.deltas)
        assert interpreter._opposition.count > 0
        assert batch._opposition.count == interpreter._opposition.count
        assert batch._opposition.total == pytest.approx(interpreter._opposition.total)
        trusts[name] = interpreter._opposite_trust()
    assert trusts["cases"] > 0.75 > trusts["loose"]


def test_interpret_with_confidence_is_both_answers_from_one_look_up(vision4g):
    options = robot_options(vision4g)
    rng = np.random.default_rng(2)
    for name in METHODS:
        interpreter = make(name, vision4g.n_sensors, vision4g.n_joints, **options)
        for _ in range(60):
            touch = np.zeros(vision4g.n_sensors)
            touch[rng.choice(vision4g.n_sensors, rng.integers(1, 3), replace=False)] = rng.uniform(0.1, 1)
            interpreter.teach(touch, rng.normal(scale=0.3, size=vision4g.n_joints + 2),
                              rng.normal(scale=0.2, size=vision4g.n_joints))
        for _ in range(30):
            touch = np.zeros(vision4g.n_sensors)
            touch[rng.choice(vision4g.n_sensors, rng.integers(1, 4), replace=False)] = rng.uniform(0.1, 1)
            context = rng.normal(scale=0.3, size=vision4g.n_joints + 2)
            answer, confidence = interpreter.interpret_with_confidence(touch, context)
            assert np.array_equal(answer, interpreter.interpret(touch, context)), name
            assert confidence == interpreter.confidence(touch, context), name
