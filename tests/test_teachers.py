"""Simulated teachers, baselines and the thesis metric."""

import math

import numpy as np
import pytest

from conftest import MOTIONS
from interpret.baselines import GaussianKernelInterpreter, RidgeInterpreter
from interpret.evaluate import Dataset, error_table, mean_error, trained
from interpret.hard_teachers import (
    CasesTeacher,
    DirectTableTeacher,
    Habits,
    LooseTeacher,
    hard_teachers,
    strictly_accepts,
)
from interpret.interpreter import Pressed, TouchInterpreter
from interpret.kernel import predict
from interpret.methods import make
from interpret.protocol import probe_set, run_session, session_targets
from interpret.robot_options import robot_options
from interpret.teachers import (
    STEP_RAD,
    DirectTeacher,
    PhysicalTeacher,
    PrimitiveTeacher,
    motion_targets,
    taught_fraction_per_block,
    teach_session,
)


def test_direct_teacher_has_its_own_sensor_for_each_joint_and_direction(vision4g):
    teacher = DirectTeacher(vision4g)
    sensors = list(teacher.sensor_for.values())
    assert len(sensors) == 2 * vision4g.n_joints == len(set(sensors))
    knee = vision4g.joint_index["RkneePitch2"]
    part = vision4g.sensors[teacher.sensor_for[(knee, 1)]].part
    assert part in ("RlowerLeg", "RankleInner", "RankleOuter", "Rfoot")
    elbow = vision4g.joint_index["RelbowRoll"]
    assert vision4g.sensors[teacher.sensor_for[(elbow, 1)]].part == "Rhand"


def test_physical_teacher_means_what_yielding_joints_would_do(vision4g):
    teacher = PhysicalTeacher(vision4g)
    responses = teacher.responses(vision4g.default_posture)
    front = vision4g.sensor_index["RhandFront"]
    # pushing the front of the right hand backwards swings the shoulder pitch positive (arm back)
    assert responses[front][vision4g.joint_index["RshoulderPitch"]] > 0
    assert responses[front][vision4g.joint_index["LshoulderPitch"]] == 0
    torso = vision4g.sensor_index["bodyFront"]
    assert np.allclose(responses[torso], 0)  # the torso is the root: no joint yields


def test_primitive_teacher_taps_for_whole_movements(vision4g):
    teacher = PrimitiveTeacher(vision4g)
    target = vision4g.default_posture + teacher.primitives[0][2]
    intent = teacher.intent(vision4g.default_posture, target)
    assert intent.touch[vision4g.sensor_index["RkneeFront"]] == pytest.approx(0.6)
    assert np.count_nonzero(intent.delta) == 4


def test_the_judge_accepts_roughly_right_and_rejects_wrong(vision4g):
    teacher = DirectTeacher(vision4g)
    current = vision4g.default_posture
    delta = np.zeros(vision4g.n_joints)
    delta[0] = 0.2
    intent = type("I", (), {"delta": delta})()
    assert teacher.accepts(current, current + 0.7 * delta, intent)
    assert not teacher.accepts(current, current + 0.2 * delta, intent)
    assert not teacher.accepts(current, current + 2.0 * delta, intent)
    wrong = np.zeros(vision4g.n_joints)
    wrong[1] = 0.2
    assert not teacher.accepts(current, current + wrong, intent)


@pytest.mark.parametrize("teacher_class", [DirectTeacher, PhysicalTeacher, PrimitiveTeacher])
def test_the_teaching_burden_falls(vision4g, teacher_class):
    teacher = teacher_class(vision4g)
    if teacher_class is PrimitiveTeacher:
        targets = teacher.targets(120, np.random.default_rng(0))
    else:
        targets = motion_targets([MOTIONS / "walk.json", MOTIONS / "kick.json", MOTIONS / "walk.json"], vision4g,
                                 mirrored=True)
    assert len(targets) >= 30
    interpreter = TouchInterpreter(vision4g.n_sensors, vision4g.n_joints)
    taught = []
    records = teach_session(teacher, interpreter, targets, on_taught=taught.append)
    assert interpreter.n_examples == len(taught) == sum(r.taught for r in records)
    blocks = taught_fraction_per_block(records)
    assert len(blocks) >= 3
    assert blocks[0] >= 0.8  # an empty database: nearly everything must be taught
    assert np.mean(blocks[-2:]) <= 0.5 * blocks[0]


def test_bit_masks_prefilter_exactly_the_infeasible_examples():
    rng = np.random.default_rng(3)
    touches = (rng.random((300, 90)) < 0.03) * rng.uniform(0.1, 1.0, (300, 90))
    touches[np.arange(300), rng.integers(0, 90, 300)] = 0.5  # every example presses something
    query = (rng.random(90) < 0.2) * rng.random(90)
    interpreter = TouchInterpreter(90, 4)
    contexts = rng.normal(size=(300, 6))
    deltas = rng.normal(size=(300, 4))
    interpreter.add_many(touches, contexts, deltas)
    feasible = ~np.any((touches > 0) & ~(query > 0), axis=1)
    assert set(interpreter.candidates(query)) == set(np.flatnonzero(feasible))
    scale = interpreter.spread()
    expected = predict(query, contexts[0] / scale, touches, contexts / scale, deltas)
    assert interpreter.interpret(query, contexts[0]) == pytest.approx(expected)
    assert Pressed.of(np.eye(90)[[0, 63, 64, 89]]).masks(90).tolist() == [[1, 0], [1 << 63, 0], [0, 1], [0, 1 << 25]]


def _linear_dataset(name, rng, n=40, offset=0.0):
    touches = np.zeros((n, 3))
    touches[np.arange(n), rng.integers(0, 3, n)] = rng.uniform(0.2, 1.0, n)
    contexts = rng.normal(offset, 0.3, size=(n, 4))
    deltas = np.zeros((n, 2))
    deltas[:, 0] = touches[:, 0] * 0.3
    deltas[:, 1] = touches[:, 1] * -0.2
    return Dataset(name, touches, contexts, deltas)


def test_ridge_recovers_a_linear_map():
    data = _linear_dataset("a", np.random.default_rng(0))
    ridge = trained(lambda n, m: RidgeInterpreter(n, m), data)
    assert mean_error(ridge, data) < 0.03


def test_gaussian_kernel_averages_and_ignores_push_strength():
    interpreter = GaussianKernelInterpreter(1, 1)
    interpreter.add([0.5], np.zeros(3), [0.2])
    assert interpreter.interpret(np.array([1.0]), np.zeros(3)) == pytest.approx([0.2])


def test_error_table_covers_every_pair():
    rng = np.random.default_rng(1)
    sets = [_linear_dataset("walk", rng), _linear_dataset("kick", rng, offset=2.0)]
    methods = {"kernel": lambda n, m: TouchInterpreter(n, m),
               "ridge": lambda n, m: RidgeInterpreter(n, m)}
    table = error_table(methods, sets)
    assert len(table) == 8
    assert all(math.isfinite(v) for v in table.values())
    # the true map ignores the context, so a linear model transfers to the far-away contexts
    assert table[("ridge", "walk", "kick")] < 0.05


# -- the new teachers (interpret.hard_teachers) and the robot options -----------------------------


def test_strict_judge_wants_every_joint_within_3_degrees_or_30_percent(vision4g):
    wanted = np.radians([20.0, 0.0, -5.0])
    start = np.zeros(3)
    assert strictly_accepts(start, wanted + np.radians([5.9, 2.9, 2.9]), wanted)
    assert not strictly_accepts(start, wanted + np.radians([6.1, 0, 0]), wanted)  # 30 % of 20 = 6
    assert not strictly_accepts(start, wanted + np.radians([0, 3.1, 0]), wanted)  # floor 3 degrees
    teacher = DirectTableTeacher(vision4g, Habits(strict=True))
    wanted = np.zeros(vision4g.n_joints)
    wanted[4] = math.radians(20)
    start = np.zeros(vision4g.n_joints)
    intent = type("I", (), {"delta": wanted})()
    assert not teacher.accepts(start, 0.7 * wanted, intent)  # the default judge would accept this
    assert DirectTableTeacher(vision4g).accepts(start, 0.7 * wanted, intent)


def _away(robot, joint, degrees):
    target = robot.default_posture.copy()
    target[joint] += math.radians(degrees)
    return target


def test_pairs_teacher_presses_two_parts_and_means_the_sum(vision4g):
    teacher = DirectTableTeacher(vision4g, Habits(pair_probability=1.0))
    target = _away(vision4g, vision4g.joint_index["RelbowRoll"], 20)
    target[vision4g.joint_index["LkneePitch2"]] -= math.radians(15)
    intent = teacher.intent(vision4g.default_posture, target)
    pressed = np.flatnonzero(intent.touch)
    assert len(pressed) == 2
    assert len({vision4g.sensors[s].part for s in pressed}) == 2
    assert intent.delta == pytest.approx(intent.touch[pressed] @ teacher.table[pressed])


def test_saturating_teacher_means_most_of_the_change_with_a_light_press(vision4g):
    habits = Habits(saturation=4.0)
    assert habits.gain(1.0) == pytest.approx(1.0)
    assert habits.gain(0.3) > 0.7
    teacher = DirectTableTeacher(vision4g, habits)
    intent = teacher.intent(vision4g.default_posture, _away(vision4g, 4, 10))
    sensor = int(np.flatnonzero(intent.touch)[0])
    assert intent.delta == pytest.approx(habits.gain(intent.touch[sensor]) * teacher.table[sensor])
    assert np.max(np.abs(intent.delta)) > intent.touch[sensor] * STEP_RAD * 1.5


def test_noisy_hold_registers_other_intensities_than_meant(vision4g):
    teacher = DirectTableTeacher(vision4g, Habits(hold_noise=0.35), seed=3)
    target = _away(vision4g, 4, 10)
    meant, registered = set(), set()
    for _ in range(30):
        intent = teacher.intent(vision4g.default_posture, target)
        sensor = int(np.flatnonzero(intent.touch)[0])
        meant.add(round(float(intent.delta[4] / teacher.table[sensor, 4]), 6))
        registered.add(float(intent.touch[sensor]))
    assert len(meant) == 1 and len(registered) >= 3  # the same meaning, pressed for various times
    assert Habits(hold_noise=0.35) != Habits()
    with pytest.raises(ValueError, match=r"habits\.pair_probability"):
        Habits(pair_probability=1.5)


def test_cases_teacher_means_other_joints_in_another_posture(vision4g):
    teacher = CasesTeacher(vision4g)
    first, second = teacher.pairs[0]
    sensor = teacher.sensor_for[(first, 1)]
    straight = teacher.meanings(vision4g.default_posture)
    assert np.flatnonzero(straight[sensor]).tolist() == [first]
    bent = teacher.meanings(_away(vision4g, first, 12))
    assert np.flatnonzero(bent[sensor]).tolist() == [second]


def test_loose_teacher_moves_joints_of_the_touched_limb_and_wavers(vision4g):
    teacher = LooseTeacher(vision4g, seed=2)
    options = robot_options(vision4g)
    assert np.all((np.abs(teacher.table) > 0) <= options["sensor_joints"])
    assert np.sum(np.count_nonzero(teacher.table, axis=1) >= 2) > vision4g.n_sensors // 2
    target = _away(vision4g, vision4g.joint_index["RshoulderPitch"], 25)
    a, b = teacher.intent(vision4g.default_posture, target), teacher.intent(vision4g.default_posture, target)
    assert np.array_equal(a.touch, b.touch) and not np.allclose(a.delta, b.delta)
    assert np.array_equal(LooseTeacher(vision4g, seed=5).table, teacher.table)  # the same person


def test_stray_contacts_are_light_and_mean_nothing(vision4g):
    teacher = DirectTableTeacher(vision4g, Habits(stray_probability=1.0))
    intent = teacher.intent(vision4g.default_posture, _away(vision4g, 4, 10))
    assert sorted(intent.touch[intent.touch > 0])[0] == pytest.approx(0.1)
    firm_sensor = int(np.argmax(intent.touch))
    assert intent.delta == pytest.approx(teacher.habits.gain(intent.touch[firm_sensor]) * teacher.table[firm_sensor])


def test_every_hard_teacher_builds_a_motion_and_the_protocol_scores_it(vision4g):
    for name, teacher in hard_teachers(vision4g, seed=0).items():
        interpreter = make("kernel", vision4g.n_sensors, vision4g.n_joints)
        probes = probe_set(hard_teachers(vision4g, seed=9)[name], 6, 9, vision4g.n_joints + 2)
        curve = run_session(teacher, interpreter, session_targets(teacher, 20, 0), probes, 20, 10)
        assert len(curve.was_taught) == 20 and curve.edits == [0, 10, 20], name
        assert curve.was_taught[0] and curve.taught[-1] == sum(curve.was_taught) == interpreter.n_examples, name
        assert curve.error_deg[0] == pytest.approx(curve.empty_error_deg), name


def test_robot_options_mirror_left_and_right(vision4g):
    sensor_perm, joint_perm, joint_sign = robot_options(vision4g)["mirror"]
    assert np.array_equal(sensor_perm[sensor_perm], np.arange(vision4g.n_sensors))
    names = [s.name for s in vision4g.sensors]
    assert names[sensor_perm[vision4g.sensor_index["RarmRight"]]] == "LarmLeft"
    assert names[sensor_perm[vision4g.sensor_index["bodyFront"]]] == "bodyFront"
    posture = np.random.default_rng(0).uniform(-0.3, 0.3, vision4g.n_joints)
    assert vision4g.clamp(joint_sign * posture[joint_perm]) == pytest.approx(vision4g.mirror(posture))
