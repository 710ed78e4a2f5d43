"""The analyses on small hand-made datasets whose answers are known."""

import math

import numpy as np
import pytest

from interpret.analysis.structure import (
    classical_mds,
    extract_rules,
    group_rules,
    online_subspace_errors,
    pca_reconstruction_error,
    sensor_expression,
    subspace_error,
    user_distances,
)
from interpret.analysis.usage import (
    motor_classes,
    motor_motor_nmi,
    normalised_mi,
    sensor_motor_nmi,
    teaching_curve,
    usage_matrix,
)


def test_the_three_ratios_of_the_teaching_curve():
    curve = teaching_curve([True, False, True, False], [0, 1, 1, 2])
    assert curve["taught_per_touch"] == pytest.approx([1, 0.5, 2 / 3, 0.5])
    assert curve["taught_per_instruction"] == pytest.approx([1, 0.5, 0.5, 1 / 3])
    assert curve["taught_so_far"] == pytest.approx([0, 0.5, 0.5, 1])


def test_which_sensor_moved_which_joint():
    touches = np.array([[1, 0], [0.5, 0.5], [0, 1]])
    deltas = np.array([[0.2, 0], [0.2, -0.2], [0, 0.01]])  # 0.01 rad is below 5 degrees
    assert motor_classes(deltas).tolist() == [[1, 0], [1, -1], [0, 0]]
    assert usage_matrix(touches, deltas).tolist() == [[2, 1], [1, 1]]


def test_normalised_mutual_information():
    a = np.array([0, 0, 1, 1, 0, 1])
    assert normalised_mi(a, a) == pytest.approx(1.0)
    assert normalised_mi(a, 1 - a) == pytest.approx(1.0)
    assert normalised_mi(np.array([0, 0, 1, 1]), np.array([0, 1, 0, 1])) == pytest.approx(0.0)
    assert normalised_mi(a, np.zeros(6)) == 0.0
    touches = np.array([[1, 0], [1, 0], [0, 1], [0, 1]])
    deltas = np.array([[0.3, 0.0], [0.3, 0.0], [0.0, -0.3], [0.0, -0.3]])
    nmi = sensor_motor_nmi(touches, deltas)
    assert nmi[0, 0] == pytest.approx(1.0) and nmi[1, 1] == pytest.approx(1.0)
    assert motor_motor_nmi(deltas)[0, 1] == pytest.approx(1.0)  # one moves exactly when the other does not


def test_rules_have_no_counterexample_and_are_minimal():
    touches = np.array([[1, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0], [0, 1, 0]])
    deltas = np.array([[0.3, 0, 0], [0.3, 0.2, 0], [0.3, -0.2, 0], [0, -0.2, 0], [0, -0.2, 0]])
    rules = {r.sensors: r for r in extract_rules(touches, deltas)}
    assert rules[(0,)].motors == (0,) and rules[(0,)].support == 3  # joint 1 not moved once: not in the rule
    assert rules[(1,)].motors == (1,) and rules[(1,)].support == 3  # unsigned: moved either way
    assert (0, 1) not in rules  # support 1


def test_pca_reconstruction_and_subspace():
    t = np.linspace(-1, 1, 9)[:, None]
    on_a_line = np.hstack([t, 2 * t, -t]) + [0.1, 0.2, 0.3]
    errors = pca_reconstruction_error(on_a_line)
    assert errors[0] > 1.0 and errors[1] == pytest.approx(0.0, abs=1e-12)
    assert subspace_error(np.array([[1.0, 2.0, -1.0]]), on_a_line, 1) == pytest.approx(0.0, abs=1e-12)
    assert subspace_error(np.array([[0.0, 0.0, 1.0]]), on_a_line, 1) > 0.5


def test_user_distance_and_the_mds_map():
    queries = [(np.array([1.0, 0.0]), np.zeros(2)), (np.array([0.0, 1.0]), np.zeros(2))]
    same = lambda touch, context: np.array([touch[0], touch[1]])  # noqa: E731
    alike = lambda touch, context: 2 * np.array([touch[0], touch[1]])  # noqa: E731
    other = lambda touch, context: np.array([touch[1], -touch[0] * 0.0 + 0.3])  # noqa: E731
    d = user_distances([same, alike, other], queries)
    assert d[0, 1] == pytest.approx(0.0, abs=1e-12)  # same directions, another scale: same meaning
    assert d[0, 2] > 0.3 and d[0, 2] == pytest.approx(d[1, 2])
    square = np.array([[0, 0], [1, 0], [1, 1], [0, 1]], float)
    true = np.linalg.norm(square[:, None] - square[None], axis=2)
    points = classical_mds(true)
    assert np.linalg.norm(points[:, None] - points[None], axis=2) == pytest.approx(true, abs=1e-9)
    assert math.isfinite(points.sum())


def test_output_classes_follow_the_thesis_encoding():
    from interpret.analysis.tree import output_classes

    deltas = np.radians([[10, 0], [-10, 0], [0, 10], [10, -10], [1, -2]])
    assert output_classes(deltas).tolist() == [1, 2, 3, 1 + 2 * 3, 0]


def test_c45_splits_on_the_deciding_feature_first_and_learns_the_classes():
    from interpret.analysis.tree import attribute_levels, build_tree, class_error_rates

    rng = np.random.default_rng(0)
    x = rng.uniform(-1, 1, size=(60, 3))
    y = np.where(x[:, 1] > 0.2, "up", np.where(x[:, 2] < -0.5, "down", "still")).astype(object)
    tree = build_tree(x, y)
    levels = attribute_levels(tree, 3)
    assert levels[1] == 0  # the feature that decides most is at the root
    assert levels[2] >= 1
    rates = class_error_rates(tree, x, y)
    assert all(rate == 0.0 for rate in rates.values())
    assert tree.predict(np.array([0.0, 0.9, 0.0])) == "up"


def test_c45_splits_between_values_one_float_apart_and_near_the_largest_floats():
    """The middle of two neighbouring floats rounds onto the upper one; the split must still
    separate them (it left a branch empty and the tree-growing failed)."""
    from interpret.analysis.tree import grow_tree

    for low in (1.0, np.nextafter(1.0, 2.0), np.nextafter(0.1, 1.0), 1e308, -5e-324):  # both roundings
        high = np.nextafter(low, np.inf)
        x = np.array([[low]] * 4 + [[high]] * 4)
        y = np.array(["a"] * 4 + ["b"] * 4, dtype=object)
        tree = grow_tree(x, y)
        assert tree.low is not None and tree.low.cases == 4 and tree.high.cases == 4, low
        assert tree.predict(np.array([low])) == "a" and tree.predict(np.array([high])) == "b"


def test_rules_report_only_what_the_smaller_sensor_sets_do_not_predict():
    # a moves x and y; b alone moves w; a with b moves z as well: the thesis's "z (x y)"; c or d move w
    touches = np.array([[1, 0, 0, 0]] * 2 + [[1, 1, 0, 0]] * 2 + [[0, 1, 0, 0]] * 2 + [[0, 0, 1, 0]] * 2
                       + [[0, 0, 0, 1]] * 2, float)
    x, y, z, w = np.eye(4)[:, None, :] * 0.2
    deltas = np.vstack([x + y, x + y, x + y + z, x + y + z, w, w, w, w, w, w])
    rules = {r.sensors: r for r in extract_rules(touches, deltas)}
    assert rules[(0, 1)].motors == (0, 1, 2) and rules[(0, 1)].new_motors == (2,) and rules[(0, 1)].support == 2
    assert rules[(0,)].motors == (0, 1) and rules[(0,)].support == 4
    groups = group_rules(list(rules.values()), touches)
    by_motors = {g.motors: g for g in groups}
    assert by_motors[(2,)].implied == (0, 1)
    assert by_motors[(3,)].sensor_sets == ((2,), (3,)) and by_motors[(3,)].support == 4  # c or d -> w
    assert (1,) not in rules  # b alone has moved w and x y z: nothing always
    names = ["a", "b", "c", "d"]
    assert sensor_expression(((1,), (2,)), names) == "b ∨ c"
    assert sensor_expression(((0, 1, 2), (0, 1, 3)), names) == "a ∧ b ∧ (c ∨ d)"
    assert sensor_expression(((0, 2), (0, 3), (1,)), names) == "a ∧ (c ∨ d) ∨ b"


def test_rules_of_up_to_four_sensors():
    touches = np.array([[1, 1, 1, 1, 0]] * 2 + [[1, 1, 1, 0, 1]] * 2, float)
    deltas = np.array([[0.3, 0.3]] * 2 + [[0.3, 0.0]] * 2)
    rules = {r.sensors: r for r in extract_rules(touches, deltas)}
    assert rules[(3,)].new_motors == (0, 1)  # sensor 3 is the one that says "joint 1 too"
    assert rules[(0,)].motors == (0,) and (0, 1, 2, 3) not in rules  # not minimal


def test_online_subspace_protocol():
    u = np.array([1.0, 2.0, 0.0]) / math.sqrt(5)
    t = np.array([0.1, 0.3, -0.2, 0.4, 0.25])
    responses = t[:, None] * u
    along = [np.outer(np.arange(e + 2), u) for e in range(5)]  # postures moving along u only
    across = [np.outer(np.arange(e + 2), [0.0, 0.0, 1.0]) for e in range(5)]
    on_line = online_subspace_errors(responses, along, 3)
    # e = 2: one earlier response, no direction yet: |M_2 - M_1|; from e = 3 on, u is known
    first = np.max(np.abs(responses[1] - responses[0]))
    assert on_line["responses_online"][1] == pytest.approx(first / 4)
    assert on_line["postures_online"][1] == pytest.approx(0.0, abs=1e-12)
    assert on_line["responses_full"][1] == pytest.approx(0.0, abs=1e-12)
    assert int(on_line["examples"]) == 4
    off = online_subspace_errors(responses, across, 3)
    assert off["postures_online"][1] == pytest.approx(np.mean(np.max(np.abs(responses[1:]), axis=1)))
    assert off["postures_online"][0] == pytest.approx(off["postures_online"][3])  # no component helps


def test_c45_pessimistic_errors_and_pruning_match_quinlans_example():
    from interpret.analysis.tree import Node, added_errors, prune

    # Quinlan (1993), the congressional voting example: U_0.25(0, 6) = 0.206, U_0.25(0, 1) = 0.750
    assert added_errors(6, 0) / 6 == pytest.approx(0.206, abs=0.001)
    assert added_errors(1, 0) == pytest.approx(0.750, abs=0.001)
    assert (1 + added_errors(16, 1)) / 16 == pytest.approx(0.157, abs=0.005)  # normal approximation
    leaves = [Node("d", cases=6), Node("d", cases=9), Node("r", cases=1)]
    tree = Node("d", attribute=0, threshold=0.5, cases=16, errors=1, low=leaves[0],
                high=Node("d", attribute=1, threshold=0.5, cases=10, errors=1, low=leaves[1], high=leaves[2]))
    estimate = prune(tree)
    assert tree.attribute is None and tree.label == "d"  # 2.5 errors as a leaf against 3.27 as a tree
    assert estimate == pytest.approx(16 * 0.157, abs=0.1)


def test_c45_lists_every_level_of_a_feature_and_pruning_removes_noise():
    from interpret.analysis.tree import Node, all_attribute_levels, build_tree

    leaf = Node("a")
    tree = Node("a", 2, 0.0, Node("a", 0, 0.0, leaf, Node("a", 2, 1.0, leaf, leaf)), leaf)
    assert all_attribute_levels(tree, 3) == [[1], [], [0, 2]]
    rng = np.random.default_rng(1)
    x = rng.uniform(-1, 1, size=(80, 2))
    y = np.where(x[:, 0] > 0, "up", "down").astype(object)
    y[rng.choice(80, 4, replace=False)] = "noise"  # 4 stray labels C4.5 should not chase
    grown = all_attribute_levels(build_tree(x, y, confidence=None), 2)
    pruned = all_attribute_levels(build_tree(x, y), 2)
    assert pruned[0] == [0] and sum(map(len, pruned)) < sum(map(len, grown))


def test_tables_3_1_and_3_3_on_two_motions():
    from interpret.analysis.regression import RawRidgeInterpreter, motion_tables
    from interpret.evaluate import Dataset, mean_error, trained

    touches = np.eye(2)
    deltas = np.array([[0.16, 0.0], [0.0, -0.16]])  # 9.2 degrees: class "moved"
    walk = Dataset("walk", touches, np.zeros((2, 4)), deltas)
    kick = Dataset("kick", touches, np.array([[1.0, 0, 0, 0]] * 2), deltas)  # context 1 away (walk's spread: 1)
    pairs = {(p.train, p.test): p for p in motion_tables([walk, kick])}
    assert len(pairs) == 9 and ("combined", "combined") in pairs
    assert pairs[("walk", "walk")].kernel_error_rad == pytest.approx(0.0)
    # the kernel weight in the other motion is 1 / (1 + 1): half the change, 4.6 degrees, "not moved"
    assert pairs[("walk", "kick")].kernel_error_rad == pytest.approx(0.08)
    assert pairs[("walk", "kick")].kernel_class_error == pytest.approx(1.0)
    assert pairs[("walk", "kick")].kernel_size_ratio == pytest.approx(0.5)
    assert pairs[("walk", "walk")].kernel_class_error == 0.0
    # ridge on the raw rows [touch, context, 1], Eq. 3.4 with alpha = 0.1
    x = np.hstack([touches, np.zeros((2, 4)), np.ones((2, 1))])
    fit = np.linalg.solve(x.T @ x + 0.1 * np.eye(7), x.T @ deltas)
    expected = np.mean(np.linalg.norm(x @ fit - deltas, axis=1))
    assert pairs[("walk", "walk")].ridge_error_rad == pytest.approx(expected)
    assert mean_error(trained(lambda n, m: RawRidgeInterpreter(n, m), walk), walk) == pytest.approx(expected)
    assert pairs[("walk", "walk")].c45_class_error == pytest.approx(0.5)  # 2 examples: too few to split


def test_screen_touches_count_as_pressed_at_any_intensity():
    from interpret.analysis.usage import SENSOR_ON, sensor_threshold

    assert sensor_threshold("faces") == 0.0 and sensor_threshold("skin") == SENSOR_ON == 0.2
    touches = np.array([[0.1, 0.0], [0.5, 0.0]])
    deltas = np.array([[0.2, 0.0], [0.2, 0.0]])
    assert usage_matrix(touches, deltas, sensor_threshold("faces"))[0, 0] == 2
    assert usage_matrix(touches, deltas, sensor_threshold("skin"))[0, 0] == 1


def test_a_heatmap_is_a_paper_figure(tmp_path):
    from interpret.analysis.figures import DPI, heatmap

    heatmap(tmp_path / "m.png", np.array([[0, 3], [1, 2]]), ["bodyFront", "headUp"], ["neck", "neckYaw"],
            title="t", row_title="touch sensor", col_title="joint", colour_label="count", integer=True)
    data = (tmp_path / "m.png").read_bytes()
    assert data[:8] == b"\x89PNG\r\n\x1a\n" and DPI >= 150
    width, height = int.from_bytes(data[16:20], "big"), int.from_bytes(data[20:24], "big")
    assert width >= 6 * DPI and height >= 4.5 * DPI
    assert not list(tmp_path.glob("*.tmp"))


def test_the_report_says_what_cannot_be_measured_and_what_is_not_reproduced():
    from interpret.analysis.regression import PairResult
    from interpret.analysis.report import findings

    single = {"pairs": [PairResult("walk", "walk", 0.1, 0.2, 0, 0, 0)]}
    text = findings({"a": single}, {"labels": ["a", "b", "c"], "distance": np.ones((3, 3)) - np.eye(3),
                                    "across_users": {}})
    assert "NOT measurable here: every user recorded a single motion" in text
    assert "with 3 users any distances embed exactly in 2-D" in text
    worse = PairResult("walk", "kick", 0.3, 0.1, 0, 0, 0)
    two = {"pairs": [PairResult("walk", "walk", 0.05, 0.1, 0, 0, 0, 1.1), worse,
                     PairResult("combined", "walk", 0.2, 0.1, 0, 0, 0, 2.0)]}
    text = findings({"a": two}, {})
    assert "kernel better on 0 of 2 cross-dataset pairs" in text and "NOT reproduced" in text
    assert "(0.200 vs 0.050 rad)" in text and "|predicted|/|taught| 2.00 vs 1.10" in text  # the evidence


def test_analyze_makes_the_thesis_tables_per_motion(tmp_path, vision4g, capsys):
    import argparse
    import csv

    from app.cli.analyze import cmd_analyze
    from interpret.store import Example, MeaningStore

    rng = np.random.default_rng(3)
    with MeaningStore(tmp_path / "meanings.sqlite") as store:
        for motion, bend in (("walk", 0.0), ("kick", 0.4)):
            for k in range(6):
                touch = np.zeros(vision4g.n_sensors)
                touch[k % 3] = rng.uniform(0.3, 1.0)
                context = np.zeros(vision4g.n_joints + 2)
                context[9] = bend + rng.uniform(-0.05, 0.05)
                delta = np.zeros(vision4g.n_joints)
                delta[k % 3] = 0.2
                store.add_example("ana", Example(touch, context, delta, "vision4g", motion))
    out = tmp_path / "out"
    assert cmd_analyze(argparse.Namespace(sources=[str(tmp_path / "meanings.sqlite")], robot=None, user=None,
                                          out=str(out), report=True)) == 0
    rows = list(csv.DictReader((out / "table3_1.csv").open()))
    assert {(r["train"], r["test"]) for r in rows} == {(a, b) for a in ("walk", "kick", "combined")
                                                        for b in ("walk", "kick", "combined")}
    assert all(r["user"] == "ana" and float(r["kernel"]) >= 0 for r in rows)
    assert len(list(csv.DictReader((out / "table3_3.csv").open()))) == 9
    assert next(csv.reader((out / "c45_ana.csv").open())) == ["context_feature", "walk", "kick", "combined"]
    assert (out / "subspace_ana.png").stat().st_size > 1000
    assert "ana: kernel better on" in capsys.readouterr().out


def test_the_report_names_each_users_nearest_with_more_than_three_users():
    from interpret.analysis.report import findings

    pairs = np.array([[0, 0], [0.1, 0], [3, 0], [3, 0.1]])  # two pairs far apart: exactly planar
    distance = np.linalg.norm(pairs[:, None] - pairs[None], axis=2)
    text = findings({}, {"labels": ["a", "b", "c", "d"], "distance": distance, "across_users": {}})
    assert "nearest to a: b" in text and "nearest to d: c" in text
    assert "stress-1 of the map against the distances): 0.00" in text
