"""Simulation.step's per-step bookkeeping (IMU readings into a preallocated backlog, their noise
drawn when read, the health check on MuJoCo's counters): the same numbers as the plain step by
step reference, and a divergence caught in the ``step`` call it happens in."""

import copy
import math

import mujoco
import numpy as np
import pytest

from conftest import MOTIONS
from robot.formats.motion_io import load_motion
from robot.imu import ComplementaryFilter
from sim.environment import parse_environment
from sim.simulation import SENSOR_OFF, Simulation


class PlainReference:
    """The straightforward simulation of the same model: every step's IMU reading gets its noise
    and goes through the filter at once; no backlog, no health check."""

    def __init__(self, sim: Simulation, seed: int):
        self.sim = sim
        self.rng = np.random.default_rng(seed)
        self.filter = ComplementaryFilter()
        self.take_state()

    def take_state(self) -> None:
        """Start from the simulation's state (after its reset): every field of its data."""
        self.data = copy.copy(self.sim.data)
        self.filter.reset(self.sim.data.xquat[self.sim.torso].copy())

    def step(self, count: int) -> None:
        m, d = self.sim.model, self.data
        if count > 1:
            m.opt.disableflags |= SENSOR_OFF
            mujoco.mj_step(m, d, count - 1)
            m.opt.disableflags &= ~SENSOR_OFF
        mujoco.mj_step(m, d)
        accel, gyro = self.imu()
        self.filter.update(accel, gyro, count * m.opt.timestep)

    def imu(self) -> tuple[np.ndarray, np.ndarray]:
        readings = self.data.sensordata[self.sim.sensors.imu_slice]
        noise = self.rng.standard_normal(6) * self.sim._imu_noise
        return readings[:3] + noise[:3], readings[3:] + noise[3:]


def same_bits(a, b) -> bool:
    return np.asarray(a).tobytes() == np.asarray(b).tobytes()


@pytest.mark.parametrize("backlog", [4096, 23])
@pytest.mark.parametrize("env", ["flat", "rough:2"])
def test_a_walk_is_the_plain_reference_to_the_last_bit(vision4g, monkeypatch, env, backlog):
    """Orientation read now and then, the IMU read between steps, a reset half way (its dropped
    readings took their noise), steps of 1 to 7 physics steps, a backlog that fills up."""
    import sim.simulation

    monkeypatch.setattr(sim.simulation, "IMU_BACKLOG", backlog)
    walk = load_motion(MOTIONS / "walk.json", vision4g.joint_names)
    ours = Simulation(vision4g, parse_environment(env), seed=7)
    ours.reset(walk.sample(0.0))
    reference = PlainReference(ours, seed=7)
    orientations = 0
    for k in range(400):
        targets = walk.sample(0.01 * k)
        ours.set_targets(targets)
        reference.data.ctrl[ours.actuator] = vision4g.clamp(targets)
        count = 1 + k % 7
        ours.step(count)
        reference.step(count)
        assert same_bits(ours.data.qpos, reference.data.qpos) and same_bits(ours.data.qvel, reference.data.qvel)
        assert same_bits(ours.data.sensordata, reference.data.sensordata)
        if k % 11 == 0:
            assert same_bits(ours.imu(), reference.imu())
        if k % 37 == 0:
            assert same_bits(ours.orientation(), reference.filter.orientation())
            orientations += 1
        if k == 200:
            ours.reset(walk.sample(0.0))
            reference.take_state()
    assert same_bits(ours.orientation(), reference.filter.orientation())
    assert same_bits(ours.state().orientation, reference.filter.orientation())
    assert ours.problems == 0 and orientations > 5


@pytest.fixture
def nan_in_the_last_physics_step():
    """``arm()`` installs a control callback that makes the velocities NaN once, in the next
    physics step that computes sensors (the last of a ``step`` call): MuJoCo integrates them into
    the positions without a warning of its own, so only ``Simulation``'s finiteness check can
    see it.  The list holds the time it struck."""
    struck = []

    def callback(model, data):
        if not struck and not model.opt.disableflags & SENSOR_OFF:
            data.qvel[:] = np.nan
            struck.append(float(data.time))

    yield lambda: mujoco.set_mjcb_control(callback), struck
    mujoco.set_mjcb_control(None)


def test_a_state_made_not_finite_by_the_last_step_is_caught_in_that_step(vision4g, nan_in_the_last_physics_step):
    arm, struck = nan_in_the_last_physics_step
    sim = Simulation(vision4g)
    rest = sim.data.qpos.copy()
    arm()
    sim.step(5)
    assert struck == [pytest.approx(0.008)] and np.all(sim.data.warning.number == 0)  # MuJoCo said nothing
    assert sim.problems == 1 and sim.last_problem.diverged
    assert "not finite" in sim.last_problem.message
    assert np.array_equal(sim.data.qpos, rest) and sim.time_s == pytest.approx(0.01)  # at rest, the clock on
    assert np.all(np.isfinite(sim.orientation()))
    sim.step(5)
    assert sim.problems == 1


def test_a_divergence_in_the_middle_of_a_step_is_caught_when_it_returns(vision4g):
    """MuJoCo puts a huge velocity back to the model's reference pose itself and zeroes the clock
    in the physics step it meets it; the ``step`` call that ran it tells it and puts the robot at
    rest."""
    sim = Simulation(vision4g)
    rest = sim.data.qpos.copy()
    sim.step(5)
    sim.data.qvel[8] = 1e12
    sim.step(5)
    assert sim.problems == 1 and sim.last_problem.diverged and "QVEL" in sim.last_problem.message
    assert np.array_equal(sim.data.qpos, rest) and sim.time_s == pytest.approx(0.02)


def test_a_divergence_after_as_many_earlier_warnings_is_caught(vision4g):
    """MuJoCo's own reset clears its counters before it counts the divergence: the counters then
    add up to what they did before (one warning), but they differ, and the step says so."""
    sim = Simulation(vision4g)
    sim.step(5)
    sim.data.ctrl[3] = math.nan  # one warning (MuJoCo ignores the control), not a divergence
    sim.step(1)
    sim.data.ctrl[3] = 0.0
    assert sim.problems == 1 and not sim.last_problem.diverged and int(sim.data.warning.number.sum()) == 1
    sim.data.qvel[8] = 1e12
    sim.step(5)
    assert sim.problems == 2 and sim.last_problem.diverged
    assert sim.time_s == pytest.approx(0.022) and sim.data.qpos[2] > 0.1  # the clock kept, standing at rest
