"""MujocoBackend: the simulated robot behind the RobotBackend interface.  Physics runs on the
backend's own thread (real time, scaled by ``speed``, or as fast as possible).  Two locks: the
physics thread holds ``_sim_lock`` while it steps; commands, pushes and the published state pass
under ``_lock``, which is never held across a step, so the GUI thread's commands, the power of
the joints (an emergency stop that goes limp) and reads never wait on physics (only the rare calls
that need the simulation itself, a reset and ``with_sim``, wait for the step under way to end).  A
reactive policy (robust playback) can be ticked on that thread at every control period
(``play_reactive``).

A command's move is a ramp in simulated time, made when the command is given: from the servo
setpoint at the time of the state last published (``RobotState.target``) to the target.  Each
control period drives the servos to the latest ramp at its start, so the setpoints sent form one
continuous piecewise linear path whatever the timing of the commands (``robot.safety`` bounds its
speed from that).

Real time: ``timing`` says how fast the physics keeps up with the wall clock (``PhysicsTiming``);
a physics thread that falls behind does not try to catch up, so a motion played on the simulated
robot follows simulated time (``RobotState.time_s``), not the wall clock.

A simulation that goes unstable (``Simulation`` puts the robot back at rest), warns, or falls is
reported through ``problems`` / ``last_problem`` (not fatal: the simulation goes on from rest, the
move under way is dropped), so the editor tells it in the status bar; an exception on the physics
thread ends it, reported ``fatal`` (``error`` says so).
"""

from __future__ import annotations

import threading
import time
from collections.abc import Callable
from dataclasses import dataclass, replace

import numpy as np

from robot.backend import BackendError, RobotState
from robot.model import RobotModel
from robot.safety import Ramp
from robot.worker import Worker
from sim.environment import Environment
from sim.run import FALL_TILT_DEG, tilt_deg
from sim.simulation import Simulation

CONTROL_PERIOD_S = 0.01
TIMING_WINDOW_S = 0.5  # the real-time factor is measured over this much wall time
BEHIND_RESYNC_S = 0.25  # further behind than this, the physics stops trying to catch up


@dataclass(frozen=True)
class PhysicsTiming:
    """How the physics thread keeps up with the wall clock.

    Parameters
    ----------
    real_time_factor : simulated seconds per wall second, divided by the speed asked for, over the
        last ``TIMING_WINDOW_S`` (1.0: keeping up; 0.4: the motion runs at 0.4 of its speed)
    behind_s : how far simulated time (scaled by the speed) is behind the wall clock since the
        physics last started (connect, reset, resume)
    """

    real_time_factor: float = 1.0
    behind_s: float = 0.0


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
        self._lock = threading.Lock()  # the exchange: _ramp, _held, _power, _policy, _pushes, _release, _state
        self._sim_lock = threading.Lock()  # self.sim (the physics thread's own)
        self._worker = Worker(self._loop, "mujoco-backend", join_s=5.0)
        self._paused = False
        self._ramp: Ramp | None = None  # the move under way, in simulated time
        self._held = np.zeros(robot.n_joints)  # the servo targets when no move is under way (set below)
        self._power: np.ndarray | None = None  # a power mask not yet applied
        self._timing = PhysicsTiming()
        self._epoch = 0  # counts resets and speed changes (the real-time account starts again)
        self._policy = None  # a ReactivePolicy ticked on the physics thread (play_reactive)
        self._policy_origin_s = 0.0
        self._pushes: tuple[str, np.ndarray, np.ndarray] | None = None
        self._release = False
        self._restart = False  # play_reactive was called: the policy starts (again) at the next period
        self.sim.reset(robot.default_posture, start)
        self._held = self.sim.data.ctrl[self.sim.actuator].copy()
        self._state = self.sim.state()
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

    @property
    def error(self) -> BackendError | None:
        """The problem that ended the physics thread (None while it runs, or when ``close``
        ended it): ``last_problem`` when it is fatal, its ``__cause__`` the exception."""
        problem = self.last_problem
        return problem if problem is not None and problem.fatal else None

    def _loop(self) -> None:
        steps = max(1, round(CONTROL_PERIOD_S / self.sim.timestep_s))
        clock = RealTimeClock(self.sim.time_s)
        epoch = self._epoch
        try:
            while self._worker.running:
                if self._paused:
                    self._worker.wait(0.01)
                    clock.restart(self.sim.time_s)
                    continue
                sim_s = self._tick(steps)
                if epoch != self._epoch:  # reset or a new speed: the account starts again
                    epoch = self._epoch
                    clock.restart(self.sim.time_s)
                    continue
                ahead = clock.advance(sim_s, self.speed)
                if self.realtime and ahead > 0:
                    self._worker.wait(ahead)
                elif self.realtime and ahead < -BEHIND_RESYNC_S:  # fell behind (slow machine): do not catch up
                    clock.resync(sim_s)
                timing = clock.timing()
                with self._lock:
                    self._timing = timing
        except BaseException as exc:  # the thread ends; the editor reads it and stops the robot
            problem = BackendError(f"{type(exc).__name__}: {exc}", self.name, fatal=True)
            problem.__cause__ = exc
            self.last_problem = problem
            self.problems += 1
            self._worker.end_here()

    def _tick(self, steps: int) -> float:
        """One control period: targets, pushes, physics, published state; returns the sim time."""
        with self._sim_lock:
            sim = self.sim
            with self._lock:
                policy, pushes, release, self._release = self._policy, self._pushes, self._release, False
                restart, self._restart = self._restart, False
                power, self._power = self._power, None
                if power is not None:
                    self._apply_power(power)
                if restart and policy is not None:  # a reacting player starts here
                    self._ramp = None
                    policy.reset()
                    self._policy_origin_s = sim.time_s
                targets = None if policy is not None else self._targets_at(sim.time_s)
            if release:
                sim.release_pushes()
            if policy is not None:  # closed loop, as sim.run.run_policy: told the state sensed last
                sim.set_targets(policy.act(sim.time_s - self._policy_origin_s, self._state))
            elif targets is not None:
                sim.set_targets(targets, clamp=False)
            if pushes is not None:
                sim.push(*pushes)
            sim.step(steps)
            if sim.problems != self._physics_problems:
                self._report_physics_problem()
            self._watch_fall()
            state = sim.state()
            with self._lock:
                if policy is not None and self._ramp is None:  # a command starts from the policy's last targets
                    self._held = sim.data.ctrl[sim.actuator].copy()
                self._state = replace(state, target=self._setpoint_at(state.time_s))
            return sim.time_s

    def _targets_at(self, time_s: float) -> np.ndarray | None:
        """(under ``_lock``) The servo targets of the move under way at ``time_s``; None when none
        is (the targets stay); a finished move becomes the held targets."""
        ramp = self._ramp
        if ramp is None:
            return None
        targets = ramp.at(time_s)
        if time_s >= ramp.time_s + ramp.duration_s:
            self._ramp, self._held = None, ramp.target
        return targets

    def _setpoint_at(self, time_s: float) -> np.ndarray:
        """(under ``_lock``) Where the servos are driven at ``time_s``."""
        return self._held.copy() if self._ramp is None else self._ramp.at(time_s)

    def _apply_power(self, mask: np.ndarray) -> None:
        """(under ``_lock``, on the physics thread) A joint powered on holds where it is: the move
        under way and the held targets take its measured angle."""
        turned_on = mask & ~self.sim.powered
        self.sim.set_power(mask)
        if not turned_on.any():
            return
        here = self.sim.posture()
        self._held = np.where(turned_on, here, self._held)
        if self._ramp is not None:
            ramp = self._ramp
            self._ramp = Ramp(ramp.time_s, np.where(turned_on, here, ramp.start),
                              np.where(turned_on, here, ramp.target), ramp.duration_s)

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
            with self._lock:
                self._ramp = self._policy = self._pushes = None
                self._held = self.sim.data.ctrl[self.sim.actuator].copy()
            self.sim.release_pushes()
        self.last_problem = BackendError(problem.message, self.name)
        self.problems += 1

    # -- RobotBackend ------------------------------------------------------------------------

    def command(self, posture: np.ndarray, duration_s: float) -> None:
        """Move to ``posture`` over ``duration_s`` of simulated time, from where the servos are
        driven at the time of the latest state (``RobotState.target``); a reactive policy playing
        stops (a command, e.g. the safety layer's emergency stop, always takes over)."""
        target = self.robot.clamp(posture)
        with self._lock:
            self._policy = None
            now = self._state.time_s
            self._ramp = Ramp(now, self._setpoint_at(now), target, max(0.0, float(duration_s)))

    def set_power(self, mask: np.ndarray) -> None:
        """Torque on or off per joint from the next control period; reported at once, never
        waiting for physics (an emergency stop that goes limp)."""
        mask = np.asarray(mask, dtype=bool).copy()
        with self._lock:
            self._power = mask
            self._state = replace(self._state, powered=mask.copy())
        if not self.connected:  # no physics thread to apply it: applied here
            with self._sim_lock, self._lock:
                if self._power is not None:
                    self._apply_power(self._power)
                    self._power = None

    def play_reactive(self, policy) -> None:
        """Tick ``policy`` (a ``robot.policy.ReactivePolicy``, reset when it starts) at every control
        period on the physics thread, from the state sensed at the end of the previous one, as
        ``sim.run.run_policy`` does; None stops it (the robot holds its last targets)."""
        with self._lock:
            self._ramp = None
            self._held = self._setpoint_at(self._state.time_s)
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
            self.sim.reset(posture, start or self.start)
            state = self.sim.state()
            with self._lock:
                self._ramp = self._policy = self._pushes = self._power = None
                self._release = self._restart = False
                self._held = self.sim.data.ctrl[self.sim.actuator].copy()
                self._state = state
                self._epoch += 1
                self._timing = PhysicsTiming()
            self._upright, self.fallen = self._torso_rotation(), False

    def pause(self) -> None:
        self._paused = True

    def resume(self) -> None:
        self._paused = False

    @property
    def paused(self) -> bool:
        return self._paused

    @property
    def timing(self) -> PhysicsTiming:
        """How the physics keeps up with the wall clock (``PhysicsTiming``)."""
        with self._lock:
            return self._timing

    def set_speed(self, speed: float) -> None:
        self.speed = max(0.05, float(speed))
        self._epoch += 1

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


class RealTimeClock:
    """The physics thread's account of simulated against wall time (``PhysicsTiming``);
    ``wall_clock`` is told, so tests decide it."""

    def __init__(self, sim_s: float, wall_clock: Callable[[], float] = time.perf_counter):
        self.wall_clock = wall_clock
        self.restart(sim_s)

    def restart(self, sim_s: float) -> None:
        """The physics (re)starts now at ``sim_s``: nothing is behind."""
        self.wall_origin, self.sim_origin = self.wall_clock(), sim_s
        self.window_wall, self.window_sim = self.wall_origin, sim_s
        self.factor, self.lost_s, self.behind_s = 1.0, 0.0, 0.0

    def advance(self, sim_s: float, speed: float) -> float:
        """The physics reached ``sim_s``: how far it is ahead of the wall clock (s; < 0 behind)."""
        now = self.wall_clock()
        ahead = (sim_s - self.sim_origin) / speed - (now - self.wall_origin)
        self.behind_s = self.lost_s + max(0.0, -ahead)
        if now - self.window_wall >= TIMING_WINDOW_S:
            self.factor = (sim_s - self.window_sim) / speed / (now - self.window_wall)
            self.window_wall, self.window_sim = now, sim_s
        return ahead

    def resync(self, sim_s: float) -> None:
        """Do not catch up: what is behind now is lost (kept in ``behind_s``)."""
        self.lost_s = self.behind_s
        self.wall_origin, self.sim_origin = self.wall_clock(), sim_s

    def timing(self) -> PhysicsTiming:
        return PhysicsTiming(self.factor, self.behind_s)
