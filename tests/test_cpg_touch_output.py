"""The amplitude and phase rules of thesis 5.3 on m = Re z + o (Eq. 5.1): with a large offset the
sign of m is the offset's, whatever the swing is doing; with no offset they are the rules on Re z."""

from __future__ import annotations

import math

import numpy as np
import pytest

from robot.cpg import CpgMotion, CpgState
from robot.cpg_touch import DELTA_A, THETA_A, THETA_O, CpgTouch, apply_cpg_touch
from robot.cpg_touch_output import apply_cpg_touch_on_output

MEDIUM, TAP, LONG = (THETA_A + THETA_O) / 2, THETA_A / 2, THETA_O + 0.5


def running(robot, offset, until):
    j = robot.joint_index["RshoulderPitch"]
    motion = CpgMotion.resting(robot.joint_names).with_oscillator(j, amplitude=0.52, offset=offset)
    state = CpgState(motion)
    for _ in range(2000):
        state.step(motion, 0.01)
        if state.time_s > 2.0 and until(state.value(j)):
            break
    return motion, state, j


def test_a_medium_press_on_m_follows_the_offset_where_the_swing_is_smaller(vision4g):
    zero = np.zeros(vision4g.n_joints)
    motion, state, j = running(vision4g, 1.0, lambda z: z.real < -0.2)  # swing negative, m = 1 + Re z > 0
    on_m, text = apply_cpg_touch_on_output(motion, vision4g, None, CpgTouch("RarmFront", MEDIUM), zero, state)
    on_swing, _ = apply_cpg_touch(motion, vision4g, None, CpgTouch("RarmFront", MEDIUM), zero, state)
    assert on_m.oscillators[j].amplitude == pytest.approx(0.52 + DELTA_A) and "on m" in text
    assert on_swing.oscillators[j].amplitude == pytest.approx(0.52 - DELTA_A)
    motion, state, j = running(vision4g, 0.0, lambda z: z.real < -0.2)  # no offset: the same rule
    a, _ = apply_cpg_touch_on_output(motion, vision4g, None, CpgTouch("RarmFront", MEDIUM), zero, state)
    b, _ = apply_cpg_touch(motion, vision4g, None, CpgTouch("RarmFront", MEDIUM), zero, state)
    assert a.oscillators[j].amplitude == b.oscillators[j].amplitude


def test_a_tap_on_m_adds_minus_the_angle_of_m_z_and_the_other_rules_are_the_protocol_s(vision4g):
    zero = np.zeros(vision4g.n_joints)
    motion, state, j = running(vision4g, 1.0, lambda z: z.real < -0.2)
    z = state.value(j)
    edited, _ = apply_cpg_touch_on_output(motion, vision4g, None, CpgTouch("RarmFront", TAP), zero, state)
    expected = (motion.oscillators[j].phase - np.angle((z.real + 1.0) * z)) % (2 * math.pi)
    assert edited.oscillators[j].phase == pytest.approx(expected)
    long_m, _ = apply_cpg_touch_on_output(motion, vision4g, None, CpgTouch("RarmFront", LONG), zero, state)
    long_z, _ = apply_cpg_touch(motion, vision4g, None, CpgTouch("RarmFront", LONG), zero, state)
    assert long_m == long_z
