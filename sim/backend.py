"""MujocoBackend: the simulated robot behind the RobotBackend interface.  Physics runs on the
backend's own thread (real time, scaled by ``speed``, or as fast as possible); every public method
only exchanges data under a lock, so the GUI thread never waits on physics.  A reactive policy
(robust playback) can be ticked on that thread at every control period (``play_reactive``).
"""

from __future__ import annotations

import threading
import time

import numpy as np

from robot.backend import BackendError, RobotState
from robot.model import RobotModel
from robot.worker import Worker
from sim.environment import Environment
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
        self._lock = threading.Lock()
        self._worker = Worker(self._loop, "mujoco-backend", join_s=5.0)
        self._paused = False
        self._ramp: tuple[float, np.ndarray, np.ndarray, float] | None = None
        self._policy = None  # a ReactivePolicy ticked on the physics thread (play_reactive)
        self._policy_origin_s = 0.0
        self._pushes: tuple[str, np.ndarray, np.ndarray] | None = None
        self.sim.reset(robot.default_posture, start)
        self._state = self.sim.state()
        self.error: BaseException | None = None
        self.problems = 0
        self.last_problem: BackendError | None = None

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
        with self._lock:
            if self._policy is not None:  # closed loop, as sim.run.run_policy: told the state sensed last
                self.sim.set_targets(self._policy.act(self.sim.time_s - self._policy_origin_s, self._state))
            else:
                self._apply_ramp()
            if self._pushes is not None:
                self.sim.push(*self._pushes)
            self.sim.step(steps)
            self._state = self.sim.state()
            return self.sim.time_s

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
        """Move to ``posture`` over ``duration_s``; a reactive policy playing stops (a command,
        e.g. the safety layer's emergency stop, always takes over)."""
        with self._lock:
            self._policy = None
            origin = self.sim.data.ctrl[self.sim.actuator].copy()
            self._ramp = (self.sim.time_s, origin, self.robot.clamp(posture), max(0.0, float(duration_s)))

    def set_power(self, mask: np.ndarray) -> None:
        with self._lock:
            self.sim.set_power(mask)
            self._state = self.sim.state()

    def play_reactive(self, policy) -> None:
        """Tick ``policy`` (a ``robot.policy.ReactivePolicy``, reset here) at every control period
        on the physics thread, from the state sensed at the end of the previous one, as
        ``sim.run.run_policy`` does; None stops it (the robot holds its last targets)."""
        with self._lock:
            self._ramp = None
            if policy is not None:
                policy.reset()
                self._policy_origin_s = self.sim.time_s
            self._policy = policy

    @property
    def reactive_policy(self):
        return self._policy

    def latest_state(self) -> RobotState:
        with self._lock:
            return self._state

    # -- simulation controls -----------------------------------------------------------------

    def reset(self, posture: np.ndarray | None = None, start: str | None = None) -> None:
        with self._lock:
            self._ramp = None
            self._policy = None
            self._pushes = None
            self.sim.reset(posture, start or self.start)
            self._state = self.sim.state()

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
            self.sim.release_pushes()

    def run_for(self, seconds: float) -> None:
        """Headless: step ``seconds`` of simulated time now, on the caller's thread (not connected)."""
        if self.connected:
            raise RuntimeError("run_for is for a backend that is not connected")
        steps = max(1, round(CONTROL_PERIOD_S / self.sim.timestep_s))
        for _ in range(max(1, round(seconds / (steps * self.sim.timestep_s)))):
            self._tick(steps)
