"""The closed-loop run: ``run_policy`` asks a reactive policy for the targets at every control tick
from what the simulation senses; the batched rollouts refuse one; ``rollout_task`` runs either
kind as a picklable task; the speed-dependent noise of thesis 6.1.4.3."""

from __future__ import annotations

import pickle
from dataclasses import asdict

import numpy as np
import pytest

from conftest import MOTIONS
from robot.formats.motion_io import load_motion
from robot.motion_graph_noise import NoisyOpenLoop, SpeedMeter, SpeedNoise
from robot.policy import ReactivePolicy, is_reactive
from sim.environment import Environment
from sim.rollouts import RolloutTask, rollout_task, run_rollouts
from sim.run import run_policy
from sim.simulation import Simulation


class Replay:
    """A reactive policy that plays a motion by its clock and keeps what it was told."""

    def __init__(self, motion):
        self.motion = motion
        self.joint_names = list(motion.joint_names)
        self.seen: list = []
        self.resets = 0

    @property
    def start_posture(self):
        return self.motion.sample(0.0)

    def reset(self):
        self.resets += 1
        self.seen = []

    def act(self, t_s, state):
        self.seen.append((t_s, state))
        return self.motion.sample(self.motion.playback_time(t_s))


def measured(result):
    return {k: v for k, v in asdict(result).items() if k != "wall_time_s"}


def test_a_reactive_policy_is_told_the_sensed_state_every_tick(vision4g):
    walk = load_motion(MOTIONS / "walk.json", vision4g.joint_names)
    player = Replay(walk)
    assert is_reactive(player) and isinstance(player, ReactivePolicy) and not is_reactive(walk)
    closed = run_policy(Simulation(vision4g), player, 0.5)
    assert player.resets == 1
    times = [t for t, _ in player.seen]
    assert times == pytest.approx(np.arange(50) * 0.01)
    # each state is the one sensed after the previous tick: the joints follow the commanded motion
    first, last = player.seen[1][1], player.seen[-1][1]
    assert first.time_s < last.time_s
    assert np.abs(last.posture - walk.sample(0.48)).max() < 0.2
    assert last.touch.shape == (vision4g.n_sensors,) and last.com is not None
    # the same targets as the open-loop fast path give the same physics
    assert measured(closed) == measured(run_policy(Simulation(vision4g), walk, 0.5))


def test_batched_rollouts_refuse_a_reactive_policy(vision4g):
    walk = load_motion(MOTIONS / "walk.json", vision4g.joint_names)
    with pytest.raises(ValueError, match=r"Replay is a reactive policy.*run_policy"):
        run_rollouts(vision4g, Replay(walk), [Environment()], 0.1)


def test_a_rollout_task_is_picklable_and_runs_open_or_closed_loop(vision4g):
    walk_path = str(MOTIONS / "walk.json")
    walk = load_motion(walk_path, vision4g.joint_names)
    task = RolloutTask("vision4g", walk_path, Environment(rough_seed=2), duration_s=0.4)
    assert pickle.loads(pickle.dumps(task)) == task
    by_path = rollout_task(task)
    assert measured(by_path) == measured(run_policy(Simulation(vision4g, Environment(rough_seed=2)), walk, 0.4))
    reactive = RolloutTask("vision4g", Replay(walk), Environment(rough_seed=2), duration_s=0.4)
    assert measured(rollout_task(pickle.loads(pickle.dumps(reactive)))) == measured(by_path)


def test_the_noise_follows_the_speed_and_is_the_same_for_a_seed(vision4g):
    eta = SpeedNoise()
    assert eta.std_rad(0.0) == eta.std_rad(0.038) == 0.035
    assert eta.std_rad(0.059) == pytest.approx(0.014)
    assert eta.std_rad(0.0615) == pytest.approx((0.014 + 0.0064) / 2)  # continuous, toward gamma
    assert eta.std_rad(1.0) == 0.0064
    meter = SpeedMeter(window_s=1.0)
    for k in range(300):  # 3 s at 2 cm/s along x
        meter.add(k * 0.01, np.array([0.02 * k * 0.01, 0.0, 0.1]))
    assert meter.speed_m_s() == pytest.approx(0.02, rel=0.02)
    assert SpeedMeter().speed_m_s() == 0.0

    walk_path = str(MOTIONS / "walk.json")
    noisy = [rollout_task(RolloutTask("vision4g", walk_path, duration_s=0.5, noise=True, seed=s)) for s in (1, 1, 2)]
    plain = rollout_task(RolloutTask("vision4g", walk_path, duration_s=0.5))
    assert measured(noisy[0]) == measured(noisy[1])
    assert measured(noisy[0]) != measured(noisy[2]) and measured(noisy[0]) != measured(plain)
    walk = load_motion(walk_path, vision4g.joint_names)
    with pytest.raises(ValueError, match="expected an open-loop policy"):
        NoisyOpenLoop(Replay(walk))


def test_a_recorded_run_keeps_the_motions_targets_without_the_noise(vision4g):
    from sim.motion_graph_runs import recorded_rollout

    walk_path = str(MOTIONS / "walk.json")
    walk = load_motion(walk_path, vision4g.joint_names)
    noisy = recorded_rollout(RolloutTask("vision4g", walk_path, duration_s=0.3, noise=True, seed=3))
    plain = recorded_rollout(RolloutTask("vision4g", walk_path, duration_s=0.3))
    nominal = np.array([vision4g.clamp(walk.sample(t)) for t in noisy.cycle_times_s])
    assert noisy.commands == pytest.approx(nominal, abs=1e-6)  # what the runs differ by is not kept
    assert noisy.commands == pytest.approx(plain.commands, abs=1e-6)
    assert np.abs(noisy.postures - plain.postures).max() > 1e-3  # but the noise was played


def test_a_fall_is_timed_at_the_first_tick_past_the_limit_open_or_closed_loop(vision4g):
    from sim.environment import parse_environment
    from sim.run import FALL_TILT_DEG, measure

    turned = np.radians([0.0, 30.0, FALL_TILT_DEG + 1, 80.0])  # about x, one tick of 0.25 s each
    rotations = np.array([[[1, 0, 0], [0, np.cos(a), -np.sin(a)], [0, np.sin(a), np.cos(a)]] for a in turned])
    fallen = measure(1.0, 0.0, np.zeros(2), np.eye(3), rotations)
    assert fallen.fell and fallen.fall_time_s == pytest.approx(0.75)
    upright = measure(0.5, 0.0, np.zeros(2), np.eye(3), rotations[:2])
    assert not upright.fell and upright.fall_time_s is None
    walk = load_motion(MOTIONS / "walk.json", vision4g.joint_names)
    steep = parse_environment("slope:40")  # the standing walk topples over at once
    batched = run_rollouts(vision4g, walk, [steep], 1.5)[0]
    played = run_policy(Simulation(vision4g, steep), Replay(walk), 1.5)
    assert batched.fell and played.fell and 0 < batched.fall_time_s < 1.5
    assert played.fall_time_s == pytest.approx(batched.fall_time_s, abs=0.05)
