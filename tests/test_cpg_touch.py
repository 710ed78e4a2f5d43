"""The CPG touch protocol (robot/cpg_touch.py, thesis 5.3): the touched joint and the sign of rho,
each class of touch changing the right parameter with the right sign, and the press timer."""

from __future__ import annotations

import math

import numpy as np
import pytest

from robot.cpg import CpgMotion, CpgState
from robot.cpg_touch import (
    DELTA_A,
    DELTA_O,
    DELTA_OMEGA0,
    THETA_A,
    THETA_O,
    THETA_P,
    CpgTouch,
    PressTimer,
    apply_cpg_touch,
    chain_joints,
    is_torso,
    touched_joint,
)

LONG, MEDIUM, TAP = THETA_O + 0.5, (THETA_A + THETA_O) / 2, THETA_A / 2


@pytest.fixture(scope="module")
def robot(vision4g):
    return vision4g


def test_the_touched_joint_is_the_most_distal_that_moves_the_face_along_its_normal(robot):
    zero = np.zeros(robot.n_joints)
    j, rho = touched_joint(robot, None, "RarmFront", zero)
    assert robot.joint_names[j] == "RshoulderPitch" and rho > 0
    j_back, rho_back = touched_joint(robot, None, "RarmBack", zero)
    assert j_back == j and rho_back == pytest.approx(-rho)
    # the elbow (roll) is the distal joint of the hand, but a push on its front turns only the shoulder
    hand = robot.parts[robot.part_index["Rhand"]].body_id
    assert robot.joint_names[chain_joints(robot, hand)[0]] == "RelbowRoll"
    assert robot.joint_names[touched_joint(robot, None, "RhandFront", zero)[0]] == "RshoulderPitch"
    assert robot.joint_names[touched_joint(robot, None, "RhandRight", zero)[0]] == "RelbowRoll"
    assert touched_joint(robot, None, "bodyFront", zero) is None and is_torso(robot, "bodyFront")
    assert not is_torso(robot, "RarmFront")
    with pytest.raises(ValueError, match="no sensor named"):
        touched_joint(robot, None, "tail", zero)


def test_rho_sign_is_the_way_the_push_turns_the_joint(robot):
    """Turning the joint by sgn(rho) moves the face centre into the face (the push's way)."""
    zero = np.zeros(robot.n_joints)
    for sensor_name in ("RarmFront", "LlowerLegBack", "headFront", "RhandRight"):
        j, rho = touched_joint(robot, None, sensor_name, zero)
        k = robot.sensor_index[sensor_name]
        centres, normals = robot.sensor_frames(zero)
        turned = zero.copy()
        turned[j] = math.copysign(0.01, rho)
        moved = robot.sensor_frames(turned)[0][k] - centres[k]
        assert float(moved @ normals[k]) < 0  # against the outward normal: into the face


def running(robot, amplitude=0.26, until=lambda z: z.real > 0.2):
    motion = CpgMotion.resting(robot.joint_names).with_oscillator(robot.joint_index["RshoulderPitch"],
                                                                  amplitude=amplitude, offset=0.1)
    state = CpgState(motion)
    j = robot.joint_index["RshoulderPitch"]
    for _ in range(2000):
        state.step(motion, 0.01)
        if state.time_s > 2.0 and until(state.value(j)):
            break
    return motion, state, j


def test_a_long_press_moves_the_offset_by_the_sign_of_rho(robot):
    motion, state, j = running(robot)
    zero = np.zeros(robot.n_joints)
    front, text = apply_cpg_touch(motion, robot, None, CpgTouch("RarmFront", LONG), zero, state)
    assert front.oscillators[j].offset == pytest.approx(0.1 + DELTA_O)
    assert text.startswith("RshoulderPitch offset +15°")
    back, _ = apply_cpg_touch(motion, robot, None, CpgTouch("RarmBack", LONG), zero, state)
    assert back.oscillators[j].offset == pytest.approx(0.1 - DELTA_O)
    assert front.oscillators[j].amplitude == motion.oscillators[j].amplitude


def test_a_medium_press_changes_mu_by_the_sign_of_rho_times_the_swing(robot):
    zero = np.zeros(robot.n_joints)
    motion, state, j = running(robot, amplitude=0.52, until=lambda z: z.real > 0.2)  # swinging to the positive side
    more, text = apply_cpg_touch(motion, robot, None, CpgTouch("RarmFront", MEDIUM), zero, state)
    assert more.oscillators[j].amplitude == pytest.approx(0.52 + DELTA_A) and "amplitude +" in text
    less, _ = apply_cpg_touch(motion, robot, None, CpgTouch("RarmBack", MEDIUM), zero, state)
    assert less.oscillators[j].amplitude == pytest.approx(0.52 - DELTA_A)
    motion, state, j = running(robot, amplitude=0.52, until=lambda z: z.real < -0.2)  # the other side: signs swap
    less, _ = apply_cpg_touch(motion, robot, None, CpgTouch("RarmFront", MEDIUM), zero, state)
    assert less.oscillators[j].amplitude == pytest.approx(0.52 - DELTA_A)
    floor = less.with_oscillator(j, amplitude=0.1)
    floor, _ = apply_cpg_touch(floor, robot, None, CpgTouch("RarmFront", MEDIUM), zero, state)
    assert floor.oscillators[j].amplitude == 0.0  # mu never goes below 0
    assert less.oscillators[j].offset == motion.oscillators[j].offset


def test_a_tap_puts_an_extreme_of_the_swing_at_the_push_time(robot):
    zero = np.zeros(robot.n_joints)
    motion, state, j = running(robot, until=lambda z: 0.1 < np.angle(z) < 1.5)
    edited, text = apply_cpg_touch(motion, robot, None, CpgTouch("RarmFront", TAP), zero, state)
    assert "phase" in text and edited.oscillators[j].amplitude == motion.oscillators[j].amplitude
    settled_angle = edited.oscillators[j].multiple * state.clock_phase + edited.oscillators[j].phase
    assert math.cos(settled_angle) == pytest.approx(1.0)  # the swing was positive: its maximum
    # the edited network, run on from the push, has its maximum there one period later
    later = state.copy()
    outputs = []
    for _ in range(round(20 * motion.period_s / 0.01)):
        outputs.append((later.step(edited, 0.01)[j], later.clock_phase))
    last_period = [(out, phase % (2 * math.pi)) for out, phase in outputs[-round(motion.period_s / 0.01):]]
    top = max(last_period)[1]
    push = state.clock_phase % (2 * math.pi)
    assert abs(math.remainder(top - push, 2 * math.pi)) < 0.05


def test_a_double_tap_changes_the_frequency_multiple(robot):
    zero = np.zeros(robot.n_joints)
    motion, state, j = running(robot)
    up, text = apply_cpg_touch(motion, robot, None, CpgTouch("RarmBack", TAP, MEDIUM), zero, state)
    assert up.oscillators[j].multiple == 2 and "multiple +1" in text
    down, _ = apply_cpg_touch(up, robot, None, CpgTouch("RarmFront", TAP, TAP), zero, state)
    assert down.oscillators[j].multiple == 1
    same, _ = apply_cpg_touch(down, robot, None, CpgTouch("RarmFront", TAP, TAP), zero, state)
    assert same is down  # p >= 1


def test_the_torso_double_tap_changes_the_base_frequency(robot):
    zero = np.zeros(robot.n_joints)
    motion, state, _ = running(robot)
    faster, text = apply_cpg_touch(motion, robot, None, CpgTouch("bodyFront", TAP, MEDIUM), zero, state)
    assert faster.base_frequency == pytest.approx(motion.base_frequency + DELTA_OMEGA0)
    assert text.startswith("base frequency +1 rad/s")
    slower, _ = apply_cpg_touch(faster, robot, None, CpgTouch("bodyBack", TAP, TAP), zero, state)
    assert slower.base_frequency == pytest.approx(motion.base_frequency)
    assert slower.oscillators == motion.oscillators
    ignored, _ = apply_cpg_touch(motion, robot, None, CpgTouch("bodyFront", LONG), zero, state)
    assert ignored is motion


def test_the_press_timer_measures_phase_advance(robot):
    motion, state, j = running(robot)
    timer = PressTimer()

    def hold(advance):
        start = state.phase(j)
        while state.phase(j) - start < advance:
            state.step(motion, 0.005)

    timer.press("RarmFront", j, state)
    hold(LONG)
    long_press = timer.release(state)
    assert long_press.sensor == "RarmFront" and long_press.phase_advance >= LONG
    assert not long_press.double and long_press.push_state is not None

    timer.press("RarmFront", j, state)
    hold(TAP)
    assert timer.release(state) is None  # a tap waits for a possible second press
    hold(THETA_P / 3)
    assert timer.poll(state) is None
    timer.press("RarmFront", j, state)
    hold(MEDIUM)
    double = timer.release(state)
    assert double.double and double.phase_advance < THETA_A and double.second_tap_advance > THETA_A

    timer.press("RarmFront", j, state)
    hold(TAP)
    assert timer.release(state) is None
    hold(THETA_P)
    single = timer.poll(state)
    assert single is not None and not single.double and single.phase_advance < THETA_A
    assert timer.poll(state) is None
