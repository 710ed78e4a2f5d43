"""MujocoBackend: the simulated robot behind the RobotBackend interface.  Physics runs on the
backend's own thread (real time, scaled by ``speed``, or as fast as possible).  Two locks: the
physics thread holds ``_sim_lock`` while it steps; commands, pushes and the published state pass
under ``_lock``, which is never held across a step, so the GUI thread's commands and reads never
wait on physics (only the rare calls that need the simulation itself, a reset, the power of the
joints, ``with_sim``, wait for the step under way to end).  A reactive policy (robust playback)
can be ticked on that thread at every control period (``play_reactive``).

A simulation that goes unstable (``Simulation`` puts the robot back at rest) or warns is reported
through ``problems`` / ``last_problem`` (not fatal: the simulation goes on from rest, the move
under way is dropped), so the editor tells it in the status bar.
"""

from __future__ import annotations

import threading
import time

import numpy as np

from robot.backend import BackendError, RobotState
from robot.model import RobotModel
from robot.worker import Worker
from sim.environment import Environment
from sim.run import FALL_TILT_DEG, tilt_deg
from sim.simulation import Simulation

CONTROL_PERIOD_S = 0.01


class MujocoBackend:
    name = "simulation"
    capabilities = frozenset({"physics", "touch", "imu", "power", "base_pose"})

    def __init__(self, robot: RobotModel, env: Environment | None = None, realtime: bool = True,
                 speed: float = 1.0, fixed_base: bool = False, start: str = "standing"):
        self.robot = robot
        self.joint_names = list(robot.joint_names)
        self.sim = Simulation(robot, env, fixed_base)
        self.realtime = realtime
        self.speed = speed
        self.start = start
        self._lock = threading.Lock()  # the exchange: _command, _policy, _pushes, _release, _state
        self._sim_lock = threading.Lock()  # self.sim and _ramp (the physics thread's own)
        self._worker = Worker(self._loop, "mujoco-backend", join_s=5.0)
        self._paused = False
        self._ramp: tuple[float, np.ndarray, np.ndarray, float] | None = None
        self._command: tuple[np.ndarray, float] | None = None  # the latest command, not yet begun
        self._policy = None  # a ReactivePolicy ticked on the physics thread (play_reactive)
        self._policy_origin_s = 0.0
        self._pushes: tuple[str, np.ndarray, np.ndarray] | None = None
        self._release = False
        self._restart = False  # play_reactive was called: the policy starts (again) at the next period
        self.sim.reset(robot.default_posture, start)
        self._state = self.sim.state()
        self.error: BaseException | None = None
        self.problems = 0
        self.last_problem: BackendError | None = None
        self._physics_problems = self.sim.problems
        self._upright = self._torso_rotation()  # the torso's orientation at the start (prone for a crawl)
        self.fallen = False

    # -- lifecycle ---------------------------------------------------------------------------

    def connect(self) -> None:
        self._worker.start()

    def close(self) -> None:
        self._worker.stop()

    @property
    def connected(self) -> bool:
        return self._worker.alive

    def _loop(self) -> None:
        steps = max(1, round(CONTROL_PERIOD_S / self.sim.timestep_s))
        wall_origin = time.perf_counter()
        sim_origin = self.sim.time_s
        try:
            while self._worker.running:
                if self._paused:
                    self._worker.wait(0.01)
                    wall_origin, sim_origin = time.perf_counter(), self.sim.time_s
                    continue
                sim_elapsed = self._tick(steps) - sim_origin
                if self.realtime:
                    ahead = sim_elapsed / self.speed - (time.perf_counter() - wall_origin)
                    if ahead > 0:
                        self._worker.wait(ahead)
                    elif ahead < -0.25:  # fell behind (slow machine): do not try to catch up
                        wall_origin, sim_origin = time.perf_counter(), self.sim.time_s
        except BaseException as exc:  # the thread ends; the editor reads it and stops the robot
            self.error = exc
            self.last_problem = BackendError(f"{type(exc).__name__}: {exc}", self.name, fatal=True)
            self.problems += 1
            self._worker.end_here()

    def _tick(self, steps: int) -> float:
        """One control period: targets, pushes, physics, published state; returns the sim time."""
        with self._sim_lock:
            with self._lock:
                command, self._command = self._command, None
                policy, pushes, release, self._release = self._policy, self._pushes, self._release, False
                restart, self._restart = self._restart, False
            sim = self.sim
            if release:
                sim.release_pushes()
            if command is not None:
                self._ramp = (sim.time_s, sim.data.ctrl[sim.actuator].copy(), *command)
            if restart and policy is not None:  # a reacting player starts here
                self._ramp = None
                policy.reset()
                self._policy_origin_s = sim.time_s
            if policy is not None:  # closed loop, as sim.run.run_policy: told the state sensed last
                sim.set_targets(policy.act(sim.time_s - self._policy_origin_s, self._state))
            else:
                self._apply_ramp()
            if pushes is not None:
                sim.push(*pushes)
            sim.step(steps)
            if sim.problems != self._physics_problems:
                self._report_physics_problem()
            self._watch_fall()
            state = sim.state()
            with self._lock:
                self._state = state
            return sim.time_s

    def _torso_rotation(self) -> np.ndarray:
        return self.sim.data.xmat[self.sim.torso].reshape(3, 3).copy()

    def _watch_fall(self) -> None:
        """The torso tilted more than FALL_TILT_DEG from how it started: said once (not fatal; the
        robot lies there until it is reset or gets up), and again after it was upright again."""
        tilt = float(tilt_deg(self._upright.T @ self.sim.data.xmat[self.sim.torso].reshape(3, 3)))
        if tilt > FALL_TILT_DEG and not self.fallen:
            self.fallen = True
            self.last_problem = BackendError(f"the robot fell (torso tilted {tilt:.0f} degrees); "
                                             "Robot → Reset the simulated robot stands it up again", self.name)
            self.problems += 1
        elif tilt < FALL_TILT_DEG / 2:
            self.fallen = False

    def _report_physics_problem(self) -> None:
        self._physics_problems = self.sim.problems
        problem = self.sim.last_problem
        if problem.diverged:  # the robot is back at rest: do not drive or push it on from there
            self._ramp = None
            with self._lock:
                self._command = self._policy = self._pushes = None
            self.sim.release_pushes()
        self.last_problem = BackendError(problem.message, self.name)
        self.problems += 1

    def _apply_ramp(self) -> None:
        if self._ramp is None:
            return
        start, origin, target, duration = self._ramp
        s = 1.0 if duration <= 0 else min(1.0, (self.sim.time_s - start) / duration)
        self.sim.set_targets(origin + s * (target - origin))
        if s >= 1.0:
            self._ramp = None

    # -- RobotBackend ------------------------------------------------------------------------

    def command(self, posture: np.ndarray, duration_s: float) -> None:
        """Move to ``posture`` over ``duration_s``, from where the motors are driven when the next
        control period begins; a reactive policy playing stops (a command, e.g. the safety layer's
        emergency stop, always takes over)."""
        target = self.robot.clamp(posture)
        with self._lock:
            self._policy = None
            self._command = (target, max(0.0, float(duration_s)))

    def set_power(self, mask: np.ndarray) -> None:
        with self._sim_lock:
            self.sim.set_power(mask)
            state = self.sim.state()
            with self._lock:
                self._state = state

    def play_reactive(self, policy) -> None:
        """Tick ``policy`` (a ``robot.policy.ReactivePolicy``, reset when it starts) at every control
        period on the physics thread, from the state sensed at the end of the previous one, as
        ``sim.run.run_policy`` does; None stops it (the robot holds its last targets)."""
        with self._lock:
            self._command = None
            self._policy = policy
            self._restart = True

    @property
    def reactive_policy(self):
        return self._policy

    def latest_state(self) -> RobotState:
        with self._lock:
            return self._state

    # -- simulation controls -----------------------------------------------------------------

    def reset(self, posture: np.ndarray | None = None, start: str | None = None) -> None:
        with self._sim_lock:
            self._ramp = None
            self.sim.reset(posture, start or self.start)
            state = self.sim.state()
            with self._lock:
                self._command = self._policy = self._pushes = None
                self._release = self._restart = False
                self._state = state
            self._upright, self.fallen = self._torso_rotation(), False

    def pause(self) -> None:
        self._paused = True

    def resume(self) -> None:
        self._paused = False

    @property
    def paused(self) -> bool:
        return self._paused

    def set_speed(self, speed: float) -> None:
        self.speed = max(0.05, float(speed))

    def push(self, part: str, point_world: np.ndarray, force_n: np.ndarray) -> None:
        """Keep pushing ``part`` at a point (a hand moving a powered-off limb) until ``release``."""
        with self._lock:
            self._pushes = (part, np.asarray(point_world, float), np.asarray(force_n, float))

    def release(self) -> None:
        with self._lock:
            self._pushes = None
            self._release = True  # the physics thread lets go at its next control period

    def with_sim(self, use):
        """``use(simulation)`` between two physics steps; returns what it returns."""
        with self._sim_lock:
            return use(self.sim)

    def run_for(self, seconds: float) -> None:
        """Headless: step ``seconds`` of simulated time now, on the caller's thread (not connected)."""
        if self.connected:
            raise RuntimeError("run_for is for a backend that is not connected")
        steps = max(1, round(CONTROL_PERIOD_S / self.sim.timestep_s))
        for _ in range(max(1, round(seconds / (steps * self.sim.timestep_s)))):
            self._tick(steps)
