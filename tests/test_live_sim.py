"""The live simulation under load: a motion played on the simulated robot follows simulated time
(it kept the wall clock while the physics fell behind, and the sample walk fell where the headless
``simulate`` walked), the editor says how far the physics runs behind, and an emergency stop
never waits for a physics step.  The load is made, not waited for: the wall clock is a fake one
and the physics is stepped by hand, at a fraction of it."""

import shutil
import threading

import numpy as np
import pytest

from app.core import Editor
from app.core.player import Playback
from conftest import MOTIONS
from robot.formats.motion_io import load_motion
from sim.backend import BEHIND_RESYNC_S, MujocoBackend, PhysicsTiming, RealTimeClock
from sim.run import run_policy
from sim.simulation import Simulation

TICK_S = 1 / 60  # the window's timer
CONTROL_S = 0.01  # one control period of the simulated robot


class FakeClock:
    def __init__(self):
        self.now = 100.0

    def __call__(self):
        return self.now


class ThrottledPhysics:
    """The simulated robot's physics, stepped by hand at ``factor`` of the wall clock, in bursts of
    ``burst_s`` of simulated time (a physics thread that gets the processor now and then)."""

    def __init__(self, backend: MujocoBackend, factor: float, burst_s: float = 0.0):
        self.backend, self.factor, self.burst_s, self.owed_s = backend, factor, burst_s, 0.0

    def advance(self, wall_s: float) -> None:
        self.owed_s += wall_s * self.factor
        if self.owed_s < self.burst_s:
            return
        while self.owed_s >= CONTROL_S:
            self.backend.run_for(CONTROL_S)
            self.owed_s -= CONTROL_S


@pytest.fixture
def walking(vision4g, tmp_path):
    """An editor with the sample walk open and a simulated robot on the floor, its physics
    stepped by the test (the backend's thread is not started)."""
    clock = FakeClock()
    editor = Editor(vision4g, tmp_path / "meanings.sqlite", clock=clock)
    editor.open(shutil.copy(MOTIONS / "walk.json", tmp_path / "walk.json"))
    backend = MujocoBackend(vision4g, realtime=True, start=editor.state.motion.start)
    backend.connect = lambda: None  # stepped by hand (run_for), never by its thread
    editor.robot_session.connect_backend(backend)
    yield editor, backend, clock
    editor.close()


def run(editor, clock, physics, wall_s):
    for _ in range(round(wall_s / TICK_S)):
        clock.now += TICK_S
        physics.advance(TICK_S)
        editor.tick(clock.now)


def test_a_motion_on_a_slow_simulation_follows_simulated_time_and_walks(vision4g, walking):
    editor, backend, clock = walking
    run(editor, clock, ThrottledPhysics(backend, 1.0), 2.5)  # the soft start to the first pose, in real time
    physics = ThrottledPhysics(backend, 0.5, burst_s=0.1)  # a busy machine: half real time, in bursts
    editor.play(clock.now)
    start_sim_s = backend.latest_state().time_s
    motion = editor.state.motion
    behind = []
    for _ in range(round(12.0 / TICK_S)):  # 12 s of wall time: 6 s simulated
        clock.now += TICK_S
        physics.advance(TICK_S)
        editor.tick(clock.now)
        sim_s = backend.latest_state().time_s - start_sim_s
        behind.append((sim_s * motion.speed - editor.state.cursor_s) % motion.duration_s)
    walked_s = backend.latest_state().time_s - start_sim_s
    assert walked_s > 5.8
    assert max(min(b, motion.duration_s - b) for b in behind) < 1e-9  # the motion's time is simulated time
    assert not backend.fallen, backend.last_problem
    headless = run_policy(Simulation(vision4g), load_motion(MOTIONS / "walk.json", vision4g.joint_names),
                          walked_s, motion.start)
    assert not headless.fell


def test_the_player_goes_on_from_where_it_was_when_its_clock_changes_or_goes_back():
    class Loop:
        speed, duration_s, loop = 1.0, 10.0, True

    player = Playback()
    player.play(50.0, 1.0)  # wall clock
    assert player.tick(52.0, Loop()) == pytest.approx(3.0)
    assert player.tick(0.5, Loop(), "simulation") == pytest.approx(3.0)  # a simulation connected
    assert player.tick(1.5, Loop(), "simulation") == pytest.approx(4.0)
    assert player.tick(0.2, Loop(), "simulation") == pytest.approx(4.0)  # the simulation was reset
    assert player.tick(0.7, Loop(), "simulation") == pytest.approx(4.5)


def test_the_physics_account_says_how_far_it_runs_behind_real_time():
    wall = FakeClock()
    account = RealTimeClock(0.0, wall)
    sim_s = 0.0
    for _ in range(200):  # 2 s of wall time, 0.8 s simulated
        wall.now += 0.01
        sim_s += 0.004
        if account.advance(sim_s, 1.0) < -BEHIND_RESYNC_S:
            account.resync(sim_s)  # as the physics thread does: it does not try to catch up
    timing = account.timing()
    assert timing.real_time_factor == pytest.approx(0.4)
    assert timing.behind_s == pytest.approx(1.2, abs=0.01)  # kept across the resyncs
    account.restart(sim_s)
    assert account.timing() == PhysicsTiming()


def test_the_editor_says_when_physics_runs_behind_real_time(vision4g, tmp_path):
    class Lagging(MujocoBackend):
        timing = PhysicsTiming(real_time_factor=0.42, behind_s=3.25)

    editor = Editor(vision4g, tmp_path / "meanings.sqlite", clock=FakeClock())
    backend = Lagging(vision4g, realtime=True, fixed_base=True)
    backend.connect = lambda: None
    session = editor.robot_session
    assert session.physics_lag() == ""  # no simulation
    session.connect_backend(backend)
    try:
        assert session.physics_lag() == "physics at 0.42× real time (3.2 s behind)"
        backend.pause()
        assert session.physics_lag() == ""  # paused on purpose: not behind
    finally:
        editor.close()


@pytest.mark.parametrize("mode", ["hold", "limp"])
def test_an_emergency_stop_never_waits_for_a_physics_step(vision4g, mode):
    """The physics thread is held inside a step; the stop must still be given at once."""
    from robot.safety import SafetyLayer

    backend = MujocoBackend(vision4g, realtime=False, fixed_base=True)
    layer = SafetyLayer(backend, vision4g, stop_mode=mode)
    stepping, finish, stopped = threading.Event(), threading.Event(), threading.Event()
    step = backend.sim.step

    def held_step(steps):
        stepping.set()
        finish.wait(10)
        step(steps)

    backend.sim.step = held_step
    layer.connect()
    try:
        assert stepping.wait(10)

        def escape():
            layer.emergency_stop("Esc")
            stopped.set()

        threading.Thread(target=escape, daemon=True).start()
        assert stopped.wait(5), "the emergency stop waited for the physics step"
        assert backend.latest_state().powered.all() == (mode == "hold")
    finally:
        finish.set()
        backend.sim.step = step
        layer.close()
    assert backend.error is None
    backend.run_for(CONTROL_S)
    assert np.all(backend.sim.powered) == (mode == "hold")  # applied by the physics at its next period
