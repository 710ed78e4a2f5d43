"""Chemotaxis (thesis 6.2): the v1 and v2 update rules on synthetic quality signals, the variance
rule for eta, and the humanoid player's goal M̄(t, T_q) and distance A."""

from __future__ import annotations

import numpy as np
import pytest

from robot.backend import RobotState
from sim.chemotaxis import ChemotaxisPlayer, ChemotaxisV1, ChemotaxisV2, subsampled_goal_time


class ScriptedRng:
    """Noise-free Gaussian draws and scripted uniform draws, to follow Eqs. 6.2-6.6 by hand."""

    def __init__(self, uniforms):
        self.uniforms = list(uniforms)

    def standard_normal(self, shape):
        return np.zeros(shape)

    def uniform(self, low, high, shape):
        return np.full(shape, self.uniforms.pop(0))


def walk(rule, start, goal, steps, step_m):
    """A holonomic robot at ``start`` moved by ``step_m * u`` (the thesis's particle test); the
    quality change told to the rule is how much closer to ``goal`` it got.  Returns the distance."""
    x = np.array(start, float)
    distance = np.linalg.norm(x - goal)
    for _ in range(steps):
        x = x + step_m * rule.u
        new = np.linalg.norm(x - goal)
        rule.step(distance - new)
        distance = new
    return distance


def test_v1_steps_along_its_direction_when_better_and_back_when_worse():
    u0 = np.array([0.3, 0.4])  # |u0| = 0.5
    better = ChemotaxisV1(u0, alpha=0.1, beta=0.0, rng=np.random.default_rng(0))
    np.testing.assert_allclose(better.step(+2.0), u0 + 0.1 * u0 / 0.5)
    worse = ChemotaxisV1(u0, alpha=0.1, beta=0.0, rng=np.random.default_rng(0))
    np.testing.assert_allclose(worse.step(-0.01), u0 - 0.1 * u0 / 0.5)  # only the sign of ΔA counts
    same = ChemotaxisV1(u0, alpha=0.1, beta=0.0, rng=np.random.default_rng(0))
    np.testing.assert_allclose(same.step(0.0), u0)
    clipped = ChemotaxisV1(np.array([0.99, 0.0]), alpha=0.5, beta=0.0, rng=np.random.default_rng(0))
    np.testing.assert_allclose(clipped.step(1.0), [1.0, 0.0])  # kept in the command space


def test_v1_with_noise_reaches_the_goal_and_without_noise_it_cannot_turn():
    goal = np.zeros(2)
    start = [10.0, 10.0]
    noisy = [walk(ChemotaxisV1(np.array([1.0, 0.0]), 0.03, 0.01, np.random.default_rng(s)), start, goal, 3000, 0.02)
             for s in range(5)]
    assert max(noisy) < 2.0  # from 14.1
    # beta = 0: u only grows or shrinks along its first direction (+x), so y stays at 10
    deterministic = walk(ChemotaxisV1(np.array([1.0, 0.0]), 0.03, 0.0, np.random.default_rng(0)), start, goal,
                         3000, 0.02)
    assert deterministic > 9.9


def test_v2_keeps_u_while_better_and_redraws_it_when_worse():
    rule = ChemotaxisV2(np.array([0.2, -0.5]), eta=0.0, rng=np.random.default_rng(1), adapt_eta=False)
    np.testing.assert_array_equal(rule.step(0.0), [0.2, -0.5])  # ΔA = 0 counts as "not worse"
    np.testing.assert_array_equal(rule.step(3.0), [0.2, -0.5])
    redrawn = rule.step(-1e-6).copy()
    assert not np.allclose(redrawn, [0.2, -0.5]) and np.all(np.abs(redrawn) <= 1.0)
    noisy = ChemotaxisV2(np.zeros(3), eta=0.01, rng=np.random.default_rng(2), adapt_eta=False)
    kept = noisy.step(1.0)
    assert 0 < np.max(np.abs(kept)) < 0.05  # eta N(0, 1) per component


def test_v2_redraws_uniformly_over_the_command_space():
    rule = ChemotaxisV2(np.zeros(2), eta=0.0, rng=np.random.default_rng(3), low=-2.0, high=2.0, adapt_eta=False)
    draws = np.array([rule.step(-1.0).copy() for _ in range(4000)])
    assert draws.min() >= -2.0 and draws.max() <= 2.0
    np.testing.assert_allclose(draws.mean(axis=0), 0.0, atol=0.1)
    np.testing.assert_allclose(draws.var(axis=0), 4.0 ** 2 / 12, rtol=0.1)


def test_v2_variance_rule_for_eta():
    # u_0 = 0; uniform draws 0.6, 0.1 then 0.9; Eq. 6.2 with noise-free R keeps u exactly otherwise
    rule = ChemotaxisV2(np.zeros(1), eta=0.01, rng=ScriptedRng([0.6, 0.1, 0.9]), adapt_eta=True)
    etas = []
    for delta_quality in (-1, +1, -1, +1, +1, -1, +1, +1):
        rule.step(delta_quality)
        etas.append(float(rule.eta[0]))
    # t=0 (even): no change.  t=1: sigma_1 = (0.6-0)^2/2 = 0.18 (no sigma_-1): eta * 1.1.
    # t=3: sigma_3 = (0.1-0.6)^2/2 = 0.125 < 0.18: keep growing, * 1.1.
    # t=5: sigma_5 = (0.1-0.1)^2/2 = 0 < 0.125: * 1.1.  t=7: sigma_7 = (0.9-0.1)^2/2 = 0.32 >= 0:
    # delta inverted, eta / 1.1.
    expected = [0.01, 0.011, 0.011, 0.0121, 0.0121, 0.01331, 0.01331, 0.0121]
    np.testing.assert_allclose(etas, expected)
    assert rule.delta[0] == pytest.approx(1 / 1.1)


def test_v2_with_the_variance_rule_reaches_a_goal_through_a_nonlinear_map():
    """Motor command = heading angle (6.2.4's polar example, where v1's bias is meaningless):
    v2 still gets there, adapting eta from a poor initial value."""
    goal = np.zeros(2)
    finals = []
    for seed in range(4):
        rule = ChemotaxisV2(np.zeros(1), eta=0.5, rng=np.random.default_rng(seed), low=-np.pi, high=np.pi)
        x = np.array([10.0, 10.0])
        distance = np.linalg.norm(x)
        for _ in range(3000):
            x = x + 0.02 * np.array([np.cos(rule.u[0]), np.sin(rule.u[0])])
            new = np.linalg.norm(x - goal)
            rule.step(distance - new)
            distance = new
        finals.append(distance)
        assert not np.isclose(rule.eta[0], 0.5)  # adapted
    assert max(finals) < 1.0  # from 14.1; 3000 steps of 0.02 could go 60 m


class Ramp:
    """A one-joint motion M(t) = t (rad), 1 s long, looping."""

    joint_names = ("j",)
    speed = 1.0
    duration_s = 1.0
    loop = True
    start = "standing"

    def sample(self, t):
        return np.array([t])

    def playback_time(self, elapsed_s):
        return elapsed_s % 1.0


def state(posture, t=0.0):
    return RobotState(t, np.array(posture, float), np.ones(1, bool), np.zeros(0), np.zeros(2))


def test_subsampled_goal_is_the_next_sample():
    assert subsampled_goal_time(0.0, 0.192) == pytest.approx(0.192)
    assert subsampled_goal_time(0.191, 0.192) == pytest.approx(0.192)
    assert subsampled_goal_time(0.192, 0.192) == pytest.approx(0.384)
    player = ChemotaxisPlayer(Ramp(), [-5.0], [5.0], k=6)
    assert player.period_s == pytest.approx(0.192)
    assert player.goal(0.1)[0] == pytest.approx(0.192)
    assert player.goal(0.9)[0] == pytest.approx(0.96)
    assert player.goal(0.97)[0] == pytest.approx(0.152)  # 6 * 0.192 = 1.152: the loop's second cycle
    assert ChemotaxisPlayer(Ramp(), [-5.0], [5.0], k=0).goal(0.1)[0] == pytest.approx(0.102)


def test_player_offsets_the_motion_by_u_and_redraws_when_the_distance_grows():
    player = ChemotaxisPlayer(Ramp(), [-0.05], [5.0], version=2, k=6, eta=0.0, seed=4, offset_range_rad=0.1)
    np.testing.assert_allclose(player.start_posture, [0.0])
    np.testing.assert_allclose(player.act(0.0, state([0.0])), [0.0])  # M(0) + 0: the walk starts at u = 0
    np.testing.assert_allclose(player.act(0.5, state([0.45], 0.5)), [0.5])  # closer to 0.576: u = 0 kept
    player.act(0.51, state([-0.3], 0.51))  # farther: a new u in [-0.1, 0.1]
    u = player.rule.u.copy()
    assert u[0] != 0.0 and abs(u[0]) <= 0.1
    np.testing.assert_allclose(player.act(0.52, state([0.5], 0.52)), 0.52 + u)  # closer again: kept
    limited = ChemotaxisPlayer(Ramp(), [0.2], [5.0])
    np.testing.assert_allclose(limited.act(0.0, state([0.2])), [0.2])  # within the joint limits
    player.reset()
    np.testing.assert_allclose(player.rule.u, [0.0])


def test_player_validates_its_settings():
    with pytest.raises(ValueError, match="version"):
        ChemotaxisPlayer(Ramp(), [-1.0], [1.0], version=3)
    with pytest.raises(ValueError, match="k:"):
        ChemotaxisPlayer(Ramp(), [-1.0], [1.0], k=-1)
    with pytest.raises(ValueError, match="eta"):
        ChemotaxisPlayer(Ramp(), [-1.0], [1.0], eta=-0.1)
    with pytest.raises(ValueError, match="range"):
        ChemotaxisPlayer(Ramp(), [-1.0], [1.0], offset_range_rad=0.0)
