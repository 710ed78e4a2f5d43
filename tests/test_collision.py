"""Self-collision on the robot model, and the safety layer stopping a move before contact."""

import numpy as np
import pytest

from conftest import MOTIONS
from robot.backend import ModelOnlyBackend
from robot.collision import SelfCollision
from robot.formats.motion_io import load_motion
from robot.safety import SafetyLayer


@pytest.fixture(scope="module")
def checker(vision4g):
    return SelfCollision(vision4g)


def arm_into_body(robot):
    posture = robot.default_posture.copy()
    posture[robot.joint_index["RshoulderRoll"]] = np.radians(15)
    posture[robot.joint_index["RelbowRoll"]] = np.radians(110)
    return posture


def test_default_posture_is_free_and_an_arm_through_the_body_is_not(vision4g, checker):
    assert checker.colliding(vision4g.default_posture) == set()
    names = {vision4g.parts[p].name for p in checker.colliding_parts(arm_into_body(vision4g))}
    assert {"body", "Rhand"} <= names


def test_a_move_is_stopped_short_of_the_contact(vision4g, checker):
    target = arm_into_body(vision4g)
    safe, free = checker.safe_target(vision4g.default_posture, target)
    assert not free
    assert checker.colliding(safe) == set()
    elbow = vision4g.joint_index["RelbowRoll"]
    assert vision4g.default_posture[elbow] < safe[elbow] < target[elbow]


@pytest.mark.parametrize("name", ["stand", "walk", "kick", "squat_and_stand", "crawl"])
def test_the_sample_motions_never_collide(vision4g, checker, name):
    motion = load_motion(MOTIONS / f"{name}.json", vision4g.joint_names)
    for t in np.arange(0, motion.duration_s, 0.02):
        assert checker.colliding(motion.sample(t)) == set(), t


def test_the_safety_layer_refuses_to_drive_parts_into_each_other(vision4g, checker):
    clock = type("C", (), {"now": 0.0, "__call__": lambda self: self.now})()
    inner = ModelOnlyBackend(vision4g, clock)
    layer = SafetyLayer(inner, vision4g, clock=clock, self_collision=checker)
    layer.connect()
    layer.command(arm_into_body(vision4g), 0.5)
    clock.now += 10
    assert checker.colliding(inner.latest_state().posture) == set()
    assert "Rhand" in {vision4g.parts[p].name for p in layer.last_collision}  # on the way: the thigh


def arm_swing_through_body(robot):
    """Two free postures of the right arm whose straight joint-space path passes through the body."""
    arm = [robot.joint_index[n] for n in ("RshoulderPitch", "RshoulderRoll", "RelbowRoll")]
    start, end = robot.default_posture.copy(), robot.default_posture.copy()
    start[arm] = np.radians([-33.0, -7.8, 55.9])
    end[arm] = np.radians([31.8, -11.4, 60.2])
    return start, end


def path_contacts(checker, start, end, step_deg=0.25):
    n = int(np.degrees(np.max(np.abs(end - start))) / step_deg) + 1
    return [k / n for k in range(n + 1) if checker.colliding(start + (k / n) * (end - start))]


def test_a_move_between_free_postures_is_checked_along_its_path(vision4g, checker):
    start, end = arm_swing_through_body(vision4g)
    assert checker.colliding(start) == set() and checker.colliding(end) == set()
    contacts = path_contacts(checker, start, end)
    assert contacts  # the straight path goes through the body
    found = checker.sweep(start, end)
    assert not found.free and checker.safe_target(start, end)[1] is False
    assert {vision4g.parts[p].name for p in found.parts} >= {"body"}
    reached = np.max(np.abs(found.posture - start)) / np.max(np.abs(end - start))
    assert contacts[0] - 0.02 < reached < contacts[0]  # stopped short of the first contact, close to it
    assert path_contacts(checker, start, found.posture) == []


def test_a_free_path_reaches_its_target(vision4g, checker):
    start = vision4g.default_posture
    end = start.copy()
    end[vision4g.joint_index["LshoulderPitch"]] = -1.0
    found = checker.sweep(start, end)
    assert found.free and found.parts == frozenset()
    assert found.posture == pytest.approx(end)
    assert found.checks >= np.degrees(1.0)  # every degree on the way was checked


def test_the_safety_layer_stops_a_swing_through_the_body(vision4g, checker):
    clock = type("C", (), {"now": 0.0, "__call__": lambda self: self.now})()
    inner = ModelOnlyBackend(vision4g, clock)
    layer = SafetyLayer(inner, vision4g, clock=clock, self_collision=checker)
    start, end = arm_swing_through_body(vision4g)
    inner.command(start, 0.0)  # the robot stands at the start
    layer.connect()
    layer.command(end, 0.5)
    seen = []
    for _ in range(40):
        clock.now += 0.05
        seen.append(inner.latest_state().posture)
    assert all(checker.colliding(p) == set() for p in seen)
    assert "body" in {vision4g.parts[p].name for p in layer.last_collision}


# -- a robot of fitted cuboids (capsules, no box geoms) ---------------------------------------------

@pytest.fixture(scope="module")
def capsule_humanoid(tmp_path_factory):
    from generated_robots import capsule_humanoid_xml, write

    from robot.model import load_robot

    return load_robot(write(tmp_path_factory.mktemp("capsules"), "humanoid.xml", capsule_humanoid_xml()))


def right_arm_swing(robot):
    """Two free postures of the right arm whose straight path takes the hand through the torso."""
    arm = [robot.joint_index[n] for n in ("shoulder1_right", "shoulder2_right", "elbow_right")]
    start, end = robot.default_posture.copy(), robot.default_posture.copy()
    start[arm] = np.radians([36.0, -85.0, 33.0])
    end[arm] = np.radians([40.0, -46.0, 4.0])
    return start, end


def test_fitted_cuboids_collide_with_each_other_but_not_with_their_neighbours(capsule_humanoid):
    robot = capsule_humanoid
    checker = SelfCollision(robot)
    bodies = {robot.parts[p].body: p for p in range(len(robot.parts))}
    assert checker.baseline == set()  # the default posture is free, though parent and child overlap
    assert (bodies["torso"], bodies["upper_arm_right"]) in checker.neighbours
    assert (bodies["lower_arm_right"], bodies["hand_right"]) in checker.neighbours  # welded: one body
    assert (bodies["torso"], bodies["pelvis"]) not in checker.neighbours  # two joints apart
    start, end = right_arm_swing(robot)
    assert checker.colliding(start) == set() and checker.colliding(end) == set()
    through = {tuple(sorted(robot.parts[p].body for p in pair)) for pair in checker.colliding((start + end) / 2)}
    assert ("hand_right", "torso") in through
    assert robot.mj_model.geom_margin.max() == 0  # the robot's own model is not touched


def test_an_arm_of_capsules_swung_through_the_torso_is_stopped_short(capsule_humanoid):
    robot = capsule_humanoid
    checker = SelfCollision(robot)
    start, end = right_arm_swing(robot)
    found = checker.sweep(start, end)
    assert not found.free
    assert {robot.parts[p].body for p in found.parts} >= {"torso", "hand_right"}
    assert checker.colliding(found.posture) == set()
    assert path_contacts(checker, start, found.posture) == []
    reached = np.max(np.abs(found.posture - start)) / np.max(np.abs(end - start))
    assert 0 < reached < 0.5  # short of the torso, which the path meets before its middle
    clock = type("C", (), {"now": 0.0, "__call__": lambda self: self.now})()
    inner = ModelOnlyBackend(robot, clock)
    inner.command(start, 0.0)
    layer = SafetyLayer(inner, robot, clock=clock, self_collision=checker)
    layer.connect()
    layer.command(end, 0.5)
    for _ in range(20):
        clock.now += 0.05
        assert checker.colliding(inner.latest_state().posture) == set()
    assert "torso" in {robot.parts[p].body for p in layer.last_collision}
