"""The speed limit holds for what is actually sent, whatever the commands do: a sine faster than
the limit, writers fighting over one joint, a joint reversed every 50 ms, while the robot moves on
during each command's self-collision sweep.  Structure, not timing: the clocks are the fake
clock of the model-only backend and the simulated clock of the physics."""

import numpy as np
import pytest

from robot.backend import ModelOnlyBackend
from robot.collision import SelfCollision
from robot.safety import SafetyLayer
from sim.backend import MujocoBackend

LIMIT_RAD_S = 4.0
SWEEP_S = 0.01  # the robot moves on this long while a command's path is checked


class FakeClock:
    def __init__(self):
        self.now = 0.0

    def __call__(self):
        return self.now


class SlowSweep:
    """The real self-collision check, during which the robot goes on moving (``elapse``)."""

    def __init__(self, checker: SelfCollision, elapse):
        self.checker, self.elapse = checker, elapse

    def sweep(self, current, target):
        found = self.checker.sweep(current, target)
        self.elapse(SWEEP_S)
        return found


def sine(robot, joint):
    """A sine on ``joint`` at 20 Hz whose peak speed (5.7 rad/s) is above the limit."""
    def commands(k):
        posture = robot.default_posture.copy()
        posture[joint] = 0.6 * np.sin(2 * np.pi * 1.5 * k * 0.05)
        return posture, 0.05
    return commands, 0.05


def writers(robot, joint):
    """Four writers each wanting ``joint`` somewhere else, writing in turn every 12.5 ms."""
    wanted = [-0.6, 0.6, -0.3, 0.45]

    def commands(k):
        posture = robot.default_posture.copy()
        posture[joint] = wanted[k % 4]
        return posture, 0.0
    return commands, 0.0125


def reversals(robot, joint):
    """``joint`` sent to the other end every 50 ms (it never gets there)."""
    def commands(k):
        posture = robot.default_posture.copy()
        posture[joint] = 0.6 if k % 2 else -0.6
        return posture, 0.0
    return commands, 0.05


PATTERNS = {"sine at 20 Hz": sine, "four writers": writers, "reversed every 50 ms": reversals}


@pytest.fixture(scope="module")
def checker(vision4g):
    return SelfCollision(vision4g)


@pytest.mark.parametrize("pattern", list(PATTERNS))
def test_the_model_only_robot_is_never_commanded_faster_than_the_limit(vision4g, checker, pattern):
    clock = FakeClock()
    inner = ModelOnlyBackend(vision4g, clock)
    speeds = []
    original = inner.command

    def command(posture, duration_s):  # the speed of the ramp the backend starts now, from where it is
        distance = np.max(np.abs(np.asarray(posture) - inner.latest_state().posture))
        speeds.append(distance / duration_s if duration_s > 0 else (0.0 if distance < 1e-12 else np.inf))
        original(posture, duration_s)
    inner.command = command

    def elapse(seconds):
        clock.now += seconds
    layer = SafetyLayer(inner, vision4g, max_speed_rad_s=LIMIT_RAD_S, clock=clock,
                        self_collision=SlowSweep(checker, elapse))
    layer.connect()
    commands, period_s = PATTERNS[pattern](vision4g, vision4g.joint_index["neck"])
    layer.command(vision4g.default_posture, 0.0)
    clock.now += 3.0  # past the soft start
    for k in range(120):
        layer.command(*commands(k))
        clock.now += period_s
    assert len(speeds) == 121
    assert max(speeds) <= LIMIT_RAD_S * (1 + 1e-9)
    assert max(speeds) > 0.9 * LIMIT_RAD_S  # the moves did go at the limit: the test tested it


@pytest.mark.parametrize("pattern", list(PATTERNS))
def test_the_simulated_servos_are_never_driven_faster_than_the_limit(vision4g, checker, pattern):
    backend = MujocoBackend(vision4g, realtime=False, fixed_base=True)
    targets = []  # (simulated time, the servo targets set for the next control period)
    original = backend.sim.set_targets

    def set_targets(posture, clamp=True):
        targets.append((backend.sim.time_s, vision4g.clamp(posture)))
        original(posture, clamp)
    backend.sim.set_targets = set_targets
    layer = SafetyLayer(backend, vision4g, max_speed_rad_s=LIMIT_RAD_S,
                        clock=lambda: backend.latest_state().time_s,
                        self_collision=SlowSweep(checker, backend.run_for))
    commands, period_s = PATTERNS[pattern](vision4g, vision4g.joint_index["neck"])
    layer.command(vision4g.default_posture, 0.0)
    backend.run_for(3.0)
    targets.clear()
    for k in range(60):
        layer.command(*commands(k))
        backend.run_for(max(period_s - SWEEP_S, 0.01))
    times = np.array([t for t, _ in targets])
    postures = np.array([p for _, p in targets])
    speeds = np.max(np.abs(np.diff(postures, axis=0)), axis=1) / np.diff(times)
    assert max(speeds) <= LIMIT_RAD_S * (1 + 1e-9)
    assert max(speeds) > 0.8 * LIMIT_RAD_S
