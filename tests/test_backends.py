"""One contract for every backend, and the safety layer between the editor and them."""

import time

import numpy as np
import pytest

from robot.backend import ModelOnlyBackend, RobotBackend
from robot.safety import SafetyLayer
from sim.backend import MujocoBackend


class FakeClock:
    def __init__(self):
        self.now = 0.0

    def __call__(self):
        return self.now


def make_model_only(robot):
    clock = FakeClock()
    backend = ModelOnlyBackend(robot, clock)
    return backend, lambda seconds: setattr(clock, "now", clock.now + seconds)


def make_simulation(robot):
    backend = MujocoBackend(robot, realtime=False, fixed_base=True)
    return backend, backend.run_for


def make_serial(robot):
    from robot.emulators.pty_robot import EmulatedRobot, PtyEmulator
    from robot.serial.ascii_backend import AsciiSerialBackend

    server = PtyEmulator(EmulatedRobot(robot, scan_s=0.002)).start()
    backend = AsciiSerialBackend(robot, server.device, timeout_s=0.3, cycle_s=0.005)
    backend.connect()
    original_close = backend.close

    def close():
        original_close()
        server.stop()

    backend.close = close
    deadline = time.monotonic() + 5
    while backend.cycles < 1 and time.monotonic() < deadline:
        time.sleep(0.01)
    return backend, time.sleep


BACKENDS = {"model only": make_model_only, "simulation": make_simulation, "serial (emulator)": make_serial}


@pytest.fixture(params=list(BACKENDS))
def backend_and_wait(request, vision4g):
    backend, wait = BACKENDS[request.param](vision4g)
    yield backend, wait
    backend.close()


def test_follows_the_robot_backend_protocol(backend_and_wait, vision4g):
    backend, _ = backend_and_wait
    assert isinstance(backend, RobotBackend)
    assert backend.joint_names == vision4g.joint_names
    assert "power" in backend.capabilities
    state = backend.latest_state()
    assert state.posture.shape == (22,) and state.powered.shape == (22,) and state.powered.all()
    assert state.touch.shape == (vision4g.n_sensors,) and state.orientation.shape == (2,)


def test_a_command_is_reached_over_its_duration(backend_and_wait, vision4g):
    backend, wait = backend_and_wait
    target = vision4g.default_posture.copy()
    target[vision4g.joint_index["RshoulderPitch"]] = -0.8
    target[vision4g.joint_index["neckYaw"]] = 0.5
    backend.command(target, 0.5)
    wait(0.25)
    halfway = backend.latest_state().posture
    assert -0.8 < halfway[vision4g.joint_index["RshoulderPitch"]] < -0.05
    wait(1.0)
    assert backend.latest_state().posture == pytest.approx(target, abs=np.radians(3))


def test_power_off_is_reported_and_powered_off_joints_do_not_follow(backend_and_wait, vision4g):
    backend, wait = backend_and_wait
    mask = np.ones(22, dtype=bool)
    neck = vision4g.joint_index["neckYaw"]
    mask[neck] = False
    backend.set_power(mask)
    target = vision4g.default_posture.copy()
    target[neck] = 0.6
    backend.command(target, 0.2)
    wait(0.5)
    state = backend.latest_state()
    assert not state.powered[neck]
    assert abs(state.posture[neck]) < 0.05


def test_close_twice_is_harmless(backend_and_wait):
    backend, _ = backend_and_wait
    backend.connect()
    backend.close()
    backend.close()


def test_the_threaded_simulation_runs_in_real_time_without_blocking(vision4g):
    backend = MujocoBackend(vision4g, realtime=True, fixed_base=True)
    backend.connect()
    try:
        start = time.perf_counter()
        for _ in range(200):
            backend.latest_state()  # never waits for physics
        assert time.perf_counter() - start < 0.5
        time.sleep(0.3)
        assert 0.1 < backend.latest_state().time_s < 1.0
    finally:
        backend.close()
    assert backend.error is None


def test_commands_and_the_state_pass_while_a_physics_step_is_under_way(vision4g):
    """The physics thread is held inside a step; the GUI thread's calls must still return."""
    import threading

    backend = MujocoBackend(vision4g, realtime=False, fixed_base=True)
    stepping, finish, done = threading.Event(), threading.Event(), threading.Event()
    step = backend.sim.step

    def held_step(steps):
        stepping.set()
        finish.wait(10)
        step(steps)

    backend.sim.step = held_step
    backend.connect()
    try:
        assert stepping.wait(10)

        def gui():
            backend.latest_state()
            backend.command(vision4g.default_posture + 0.1, 0.2)
            backend.push(vision4g.parts[0].name, np.zeros(3), np.array([0.0, 0.0, 1.0]))
            backend.release()
            backend.play_reactive(None)
            done.set()

        threading.Thread(target=gui, daemon=True).start()
        assert done.wait(5), "a command or the state waited for the physics step"
    finally:
        finish.set()
        backend.sim.step = step
        backend.close()
    assert backend.error is None


# -- safety ---------------------------------------------------------------------------------------

def safety(robot, **kwargs):
    clock = FakeClock()
    inner = ModelOnlyBackend(robot, clock)
    layer = SafetyLayer(inner, robot, clock=clock, **kwargs)
    layer.connect()
    return layer, inner, clock


def test_commands_are_clamped_to_the_limits(vision4g):
    layer, inner, clock = safety(vision4g)
    wild = np.full(22, 10.0)
    layer.command(wild, 0.1)
    clock.now += 100
    assert inner.latest_state().posture == pytest.approx(vision4g.upper_rad)


def test_first_command_starts_softly_and_speed_is_limited(vision4g):
    layer, _, _ = safety(vision4g, max_speed_rad_s=2.0, soft_start_s=3.0)
    target = vision4g.default_posture.copy()
    target[0] = 0.5
    assert layer.safe_duration(target, 0.0)[1] == pytest.approx(3.0)
    layer.command(target, 0.0)
    far = vision4g.default_posture.copy()
    far[2] = -2.0  # 2 rad away: at least 1 s at 2 rad/s
    assert layer.safe_duration(far, 0.1)[1] == pytest.approx(1.0, abs=0.01)


@pytest.mark.parametrize("mode", ["hold", "limp"])
def test_emergency_stop_holds_or_goes_limp_and_refuses_commands(vision4g, mode):
    layer, inner, clock = safety(vision4g, stop_mode=mode)
    layer.command(vision4g.default_posture + 0.1, 1.0)
    clock.now += 0.5
    layer.emergency_stop()
    held = inner.latest_state().posture
    clock.now += 2.0
    assert inner.latest_state().posture == pytest.approx(held)
    assert inner.latest_state().powered.all() == (mode == "hold")
    assert layer.command(vision4g.default_posture, 1.0) is False
    layer.resume()
    assert layer.command(vision4g.default_posture, 1.0) is True


def test_watchdog_stops_a_backend_that_stopped_answering(vision4g):
    clock = FakeClock()
    backend = MujocoBackend(vision4g, realtime=False, fixed_base=True)  # never stepped: its clock stands
    layer = SafetyLayer(backend, vision4g, watchdog_s=0.5, clock=clock)
    assert layer.check()
    clock.now += 0.4
    assert layer.check()
    clock.now += 0.2
    assert not layer.check()
    assert "stopped answering" in layer.stop_reason


BAD_COMMANDS = {
    "NaN duration": (lambda p: p, float("nan"), "duration_s"),
    "infinite duration": (lambda p: p, float("inf"), "duration_s"),
    "negative duration": (lambda p: p, -1.0, "duration_s"),
    "NaN target": (lambda p: np.where(np.arange(22) == 2, np.nan, p), 0.5, "joint 2"),
    "infinite target": (lambda p: np.where(np.arange(22) == 4, -np.inf, p), 0.5, "joint 4"),
    "None": (lambda p: None, 0.5, "None"),
    "wrong length": (lambda p: p[:21], 0.5, r"shape \(21,\)"),
}


@pytest.mark.parametrize("first", [True, False], ids=["first move", "later move"])
@pytest.mark.parametrize("case", list(BAD_COMMANDS))
def test_non_finite_or_misshapen_commands_are_refused_before_the_backend(vision4g, case, first):
    layer, inner, clock = safety(vision4g)
    if not first:
        layer.command(vision4g.default_posture, 0.0)
        clock.now += 10
    far = vision4g.default_posture.copy()
    far[2] = -2.36  # a 2.36 rad jump if the limits were bypassed
    make, duration, field = BAD_COMMANDS[case]
    sent = []
    inner.command = lambda posture, duration_s: sent.append((posture, duration_s))
    with pytest.raises(ValueError, match=field) as refused:
        layer.command(make(far), duration)
    assert type(refused.value).__name__ == "UnsafeCommand" and sent == []
    jump = np.max(np.abs(vision4g.clamp(far) - inner.latest_state().posture))
    layer.command(far, 0.01)  # and the layer goes on: the next good command is slowed as always
    assert sent[0][1] == pytest.approx(layer.soft_start_s if first else jump / layer.max_speed_rad_s)


def test_the_simulated_robot_says_once_when_it_falls_and_again_after_it_was_up(vision4g):
    backend = MujocoBackend(vision4g, realtime=False)
    backend.run_for(0.3)
    assert backend.problems == 0 and not backend.fallen  # standing

    def topple(sim):  # on its side, a little above the floor: what a fall leaves
        sim.data.qpos[2] += 0.1
        sim.data.qpos[3:7] = [np.cos(np.pi / 4), np.sin(np.pi / 4), 0.0, 0.0]
    backend.with_sim(topple)
    backend.run_for(1.0)
    assert backend.fallen and backend.problems == 1  # once, not at every tick on the floor
    assert "fell" in str(backend.last_problem) and not backend.last_problem.fatal
    backend.reset()
    assert not backend.fallen
    backend.run_for(0.2)
    assert backend.problems == 1


def test_the_model_only_state_arrives_exactly_at_the_command_and_its_shared_arrays_cannot_change(vision4g):
    backend, advance = make_model_only(vision4g)
    target = vision4g.clamp(vision4g.default_posture + 0.3)
    backend.command(target, 0.5)
    advance(0.25)
    halfway = backend.latest_state()
    assert np.allclose(halfway.posture, (vision4g.default_posture + target) / 2)
    advance(0.25)
    arrived = backend.latest_state()
    assert np.array_equal(arrived.posture, target)  # the command itself, not a sum that rounds near it
    arrived.posture[0] += 1.0  # each state's own posture, which its reader may change
    assert np.array_equal(backend.latest_state().posture, target)
    later = backend.latest_state()
    assert later.touch is arrived.touch and not later.touch.any()  # no skin: one array of zeros, shared
    with pytest.raises(ValueError):
        later.touch[0] = 1.0
    with pytest.raises(ValueError):
        later.orientation[0] = 1.0
