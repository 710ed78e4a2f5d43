"""A robot already in a self-collision can always be moved out of it (it stayed stuck: every move
from a colliding posture was refused), never further in; and when the robot stops short of the
posture on show, the editor says why."""

import shutil

import numpy as np
import pytest

from app.core import Editor
from conftest import MOTIONS
from robot.backend import ModelOnlyBackend
from robot.collision import SelfCollision
from robot.safety import SafetyLayer
from sim.backend import MujocoBackend


class FakeClock:
    def __init__(self):
        self.now = 0.0

    def __call__(self):
        return self.now


@pytest.fixture(scope="module")
def checker(vision4g):
    return SelfCollision(vision4g)


def arm_through_body(robot):
    """A posture with the right hand through the body (no robot gets there)."""
    posture = robot.default_posture.copy()
    posture[robot.joint_index["RshoulderRoll"]] = np.radians(15)
    posture[robot.joint_index["RelbowRoll"]] = np.radians(110)
    return posture


@pytest.fixture(scope="module")
def pressed(vision4g):
    """Where the simulated arm ends when it is driven into the body without the safety layer:
    pressed against the body and the thigh, in contact."""
    backend = MujocoBackend(vision4g, realtime=False, fixed_base=True)
    backend.command(arm_through_body(vision4g), 1.0)
    backend.run_for(2.0)
    return backend.latest_state().posture


def stuck(robot, checker, pressed):
    """A model-only robot standing in the contact (put there from outside the safety layer)."""
    clock = FakeClock()
    inner = ModelOnlyBackend(robot, clock)
    inner.command(pressed, 0.0)
    layer = SafetyLayer(inner, robot, clock=clock, self_collision=checker)
    layer.connect()
    assert checker.colliding(inner.latest_state().posture)
    return layer, inner, clock


def test_a_move_out_of_the_contact_is_allowed(vision4g, checker, pressed):
    layer, inner, clock = stuck(vision4g, checker, pressed)
    layer.command(vision4g.default_posture, 0.3)  # the undo
    clock.now += 10
    assert inner.latest_state().posture == pytest.approx(vision4g.default_posture)
    assert layer.last_collision == frozenset()


def test_another_limb_moves_while_the_arm_is_in_contact(vision4g, checker, pressed):
    layer, inner, clock = stuck(vision4g, checker, pressed)
    target = pressed.copy()
    target[vision4g.joint_index["neckYaw"]] = 0.4
    layer.command(target, 0.3)
    clock.now += 10
    assert inner.latest_state().posture == pytest.approx(target)
    assert "Rhand" in {vision4g.parts[p].name for p in layer.last_collision}  # still in contact: said


def test_a_move_further_into_the_contact_is_stopped(vision4g, checker, pressed):
    layer, inner, clock = stuck(vision4g, checker, pressed)
    before = checker.contact(inner.latest_state().posture)
    layer.command(arm_through_body(vision4g), 0.3)
    clock.now += 10
    after = checker.contact(inner.latest_state().posture)
    assert after.pairs <= before.pairs and after.depth_m <= before.depth_m + 1e-5
    assert layer.last_collision


def test_the_sweep_from_a_contact_goes_as_far_as_it_gets_no_worse(vision4g, checker, pressed):
    out = checker.sweep(pressed, vision4g.default_posture)
    assert out.posture == pytest.approx(vision4g.default_posture) and out.parts == frozenset()
    back_in = checker.sweep(vision4g.default_posture, pressed)  # from a free start: stops before contact
    assert not back_in.free and checker.colliding(back_in.posture) == set()
    deeper = checker.sweep(pressed, arm_through_body(vision4g))
    assert not deeper.free and checker.contact(deeper.posture).depth_m <= checker.contact(pressed).depth_m + 1e-5


def test_the_simulated_robot_stuck_in_a_contact_is_moved_out(vision4g, checker, pressed):
    backend = MujocoBackend(vision4g, realtime=False, fixed_base=True)
    backend.reset(pressed)  # where the physics left the arm
    backend.run_for(0.2)
    layer = SafetyLayer(backend, vision4g, clock=lambda: backend.latest_state().time_s, self_collision=checker)
    layer.connect = lambda: None
    assert checker.colliding(backend.latest_state().posture)
    for angle in np.linspace(0.0, 0.3, 4):  # as a client's R JR neck <angle> would
        target = layer.last_command[0].copy() if layer.last_command else backend.latest_state().posture.copy()
        target[vision4g.joint_index["neckYaw"]] = angle
        layer.command(target, 0.0)
        backend.run_for(0.1)
    assert backend.latest_state().posture[vision4g.joint_index["neckYaw"]] == pytest.approx(0.3, abs=0.03)
    layer.command(vision4g.default_posture, 0.0)  # the undo
    backend.run_for(4.0)
    assert checker.colliding(backend.latest_state().posture) == set()


def test_the_editor_says_when_the_robot_stops_short_of_the_posture_on_show(vision4g, tmp_path):
    clock = FakeClock()
    editor = Editor(vision4g, tmp_path / "meanings.sqlite", clock=clock)
    editor.open(shutil.copy(MOTIONS / "kick.json", tmp_path / "kick.json"))
    said = []
    editor.message.connect(said.append)
    backend = ModelOnlyBackend(vision4g, clock)
    editor.robot_session.connect_backend(backend)
    try:
        editor.set_posture(vision4g.default_posture)
        clock.now += 10
        editor.tick(clock.now)
        editor.set_posture(arm_through_body(vision4g), "Arm into the thigh")
        clock.now += 10
        editor.tick(clock.now)
        shown, robot = editor.posture(), backend.latest_state().posture
        assert not np.allclose(shown, robot)  # the robot stopped short ...
        told = [m for m in said if "stops short" in m]
        assert len(told) == 1 and "Rhand" in told[0]  # ... and the editor said why
        editor.undo()
        clock.now += 10
        editor.tick(clock.now)
        assert backend.latest_state().posture == pytest.approx(editor.posture())  # they agree again
    finally:
        editor.close()
