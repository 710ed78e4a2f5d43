"""The serial backends report the servo setpoint they last sent (RobotState.target), and report
their problems through problems / last_problem only: checked against the emulated servos, whose
goal (``EmulatedRobot.target``) is what they really received."""

import math
import time

import numpy as np
import pytest

from robot.emulators.pty_robot import EmulatedRobot, PtyEmulator
from robot.model import load_robot
from robot.serial import hiwonder as hw
from robot.serial import ticks
from robot.serial.ascii_backend import AsciiSerialBackend
from robot.serial.dynamixel_backend import DynamixelBackend
from robot.serial.feetech_backend import FeetechBackend
from robot.serial.hiwonder_backend import HiwonderBackend

BUS_BACKENDS = {"dynamixel": DynamixelBackend, "feetech": FeetechBackend, "hiwonder": HiwonderBackend}


def wait_for(condition, timeout_s=3.0):
    deadline = time.monotonic() + timeout_s
    while not condition() and time.monotonic() < deadline:
        time.sleep(0.01)
    return condition()


def bus_robot(protocol):
    """vision4g with the resolution of ``protocol``'s servos (its own copy: the sidecar is changed)."""
    robot = load_robot("vision4g")
    if protocol == "hiwonder":
        robot.sidecar.ticks_per_turn = hw.TICKS_PER_TURN
    return robot


def sent_rad(backend, angle_rad, joint):
    """``angle_rad`` as the servo of ``joint`` receives it: in ticks, within the protocol's range."""
    servo = backend.servos[joint]
    tick = backend._to_ticks(angle_rad, servo)
    if isinstance(backend, HiwonderBackend):
        tick = hw.clamp_position(tick)
    return backend._from_ticks(tick, servo)


def after_move(backend, duration_s):
    """Wait until a state published after the move's time is over (plus a few cycles)."""
    end = time.monotonic() + duration_s + 0.05
    assert wait_for(lambda: backend.latest_state().time_s > end, duration_s + 3), backend.last_problem
    return backend.latest_state()


@pytest.mark.parametrize("protocol", list(BUS_BACKENDS))
def test_a_bus_backend_reports_the_goals_the_servos_hold(protocol):
    robot = bus_robot(protocol)
    with PtyEmulator(EmulatedRobot(robot), protocol=protocol) as server:
        backend = BUS_BACKENDS[protocol](robot, server.device, timeout_s=0.2, cycle_s=0.005)
        backend.connect()
        try:
            assert wait_for(lambda: backend.cycles >= 3), backend.last_problem
            assert backend.latest_state().target is None  # nothing sent yet
            elbow, shoulder = robot.joint_index["LelbowRoll"], robot.joint_index["LshoulderPitch"]
            target = robot.default_posture.copy()
            target[elbow] = -0.5123
            target[shoulder] = math.radians(-130)  # beyond an LX servo's 120 degrees
            backend.command(target, 0.2)
            state = after_move(backend, 0.2)
            with server.robot.lock:
                held = server.robot.target.copy()
            assert np.array_equal(state.target, held)  # what the emulated servos hold, exactly
            told = np.array([sent_rad(backend, a, k) for k, a in enumerate(target)])
            assert np.array_equal(state.target, told)
            tick_rad = 2 * math.pi / backend.ticks
            assert 0 < abs(state.target[elbow] - target[elbow]) <= tick_rad / 2  # rounded to the tick sent
            if protocol == "hiwonder":
                assert state.target[shoulder] == pytest.approx(-math.radians(120))
            else:
                assert abs(state.target[shoulder] - target[shoulder]) <= tick_rad / 2
        finally:
            backend.close()


@pytest.mark.parametrize("protocol", list(BUS_BACKENDS))
def test_a_joint_without_torque_is_driven_nowhere_and_holds_where_it_is_powered(protocol):
    robot = bus_robot(protocol)
    with PtyEmulator(EmulatedRobot(robot), protocol=protocol) as server:
        backend = BUS_BACKENDS[protocol](robot, server.device, timeout_s=0.2, cycle_s=0.005)
        backend.connect()
        try:
            assert wait_for(lambda: backend.cycles >= 3), backend.last_problem
            joint = robot.joint_index["RelbowRoll"]
            target = robot.default_posture.copy()
            target[joint] = 0.9
            backend.command(target, 0.1)
            after_move(backend, 0.1)
            mask = np.ones(robot.n_joints, dtype=bool)
            mask[joint] = False
            backend.set_power(mask)
            assert wait_for(lambda: not server.robot.powered[joint])
            server.robot.by_hand(joint, 0.3)
            assert wait_for(lambda: abs(backend.latest_state().posture[joint] - 0.3) < 0.01)
            state = backend.latest_state()
            assert state.target[joint] == state.posture[joint]  # limp: its measured angle
            backend.set_power(np.ones(robot.n_joints, dtype=bool))
            assert wait_for(lambda: backend.latest_state().powered[joint])
            state = after_move(backend, 0.0)
            with server.robot.lock:
                held = server.robot.target[joint]
            assert state.target[joint] == pytest.approx(held, abs=2 * math.pi / backend.ticks)
            assert abs(state.target[joint] - 0.3) < 0.01  # powered again where the hand left it
        finally:
            backend.close()


def test_a_host_ramp_starts_from_the_goal_last_written():
    """A new command's goals go on from the reported target, never back to the measured posture
    (which lags behind the goal of a servo told to move faster than it can)."""
    robot = bus_robot("feetech")
    with PtyEmulator(EmulatedRobot(robot), protocol="feetech") as server:
        backend = FeetechBackend(robot, server.device, timeout_s=0.2, cycle_s=0.005)
        backend.connect()
        try:
            assert wait_for(lambda: backend.cycles >= 3), backend.last_problem
            joint = robot.joint_index["RhipYaw"]
            servo_id, far = backend.servos[joint].id, ticks.to_ticks(0.6, backend.servos[joint], backend.ticks)
            goals = []
            written = backend._write_goals

            def recording(bus, ticks_by_id, duration_s):
                goals.append(ticks_by_id[servo_id])
                return written(bus, ticks_by_id, duration_s)

            backend._write_goals = recording
            target = robot.default_posture.copy()
            target[joint] = 0.6
            backend.command(target, 0.05)  # 12 rad/s: faster than the servo's 4.7
            # the goal written, and reported: the state's target follows once the write is done
            assert wait_for(lambda: far in goals and abs(backend.latest_state().target[joint] - 0.6) <= 0.002)
            lagging = backend.latest_state()
            backend.command(robot.default_posture, 0.3)
            after_move(backend, 0.3)
            assert lagging.posture[joint] < 0.5 and lagging.target[joint] == pytest.approx(0.6, abs=0.002)
            back = goals[goals.index(far):]
            steps_rad = np.abs(np.diff(back)) * 2 * math.pi / backend.ticks
            assert steps_rad.max() < 0.15, back  # a cycle's step of the ramp back, never a jump to the posture
            assert back[-1] == ticks.to_ticks(robot.default_posture[joint], backend.servos[joint], backend.ticks)
        finally:
            backend.close()


def test_the_ascii_backend_reports_the_move_the_robot_took(vision4g):
    with PtyEmulator(EmulatedRobot(vision4g, scan_s=0.002)) as server:
        backend = AsciiSerialBackend(vision4g, server.device, timeout_s=0.3, cycle_s=0.01)
        backend.connect()
        try:
            assert wait_for(lambda: backend.cycles >= 2), backend.last_problem
            assert backend.latest_state().target is None
            target = vision4g.default_posture.copy()
            target[vision4g.joint_index["RshoulderPitch"]] = -0.123456789
            backend.command(target, 0.3)
            assert wait_for(lambda: backend.latest_state().target is not None)
            moving = backend.latest_state()
            assert not np.allclose(moving.target, target)  # on its way: the robot ramps it
            state = after_move(backend, 0.3)
            with server.robot.lock:
                held = server.robot.target.copy()
            assert np.array_equal(state.target, held)
            assert np.array_equal(state.target, np.round(target, 6))  # as the robot read the numbers
        finally:
            backend.close()


def test_a_bug_in_the_cycle_ends_the_thread_reported_fatal(vision4g):
    with PtyEmulator(EmulatedRobot(vision4g), protocol="dynamixel") as server:
        backend = DynamixelBackend(vision4g, server.device, timeout_s=0.2, cycle_s=0.005)

        def broken(bus):
            raise TypeError("a bug")

        backend._read_ticks = broken
        backend.connect()
        try:
            assert wait_for(lambda: not backend.alive)
            problem = backend.last_problem
            assert problem.fatal and "TypeError: a bug" in str(problem) and backend.problems == 1
            assert isinstance(problem.__cause__, TypeError)
        finally:
            backend.close()
