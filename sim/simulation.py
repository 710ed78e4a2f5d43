"""Simulation: MuJoCo physics of one robot in an environment.  Qt-free and thread-free: it is
told to step; ``sim.backend.MujocoBackend`` runs it on its own thread.

Sensors (thesis appendix A): joint angles; touch = the normal contact force on each sensor face
or patch, normalised by ``TOUCH_FULL_SCALE_N``; accelerometer and gyro of the torso with noise,
and the orientation estimated from them; centre of mass and its velocity.  All but the joint
angles are MuJoCo sensors in the model (``sim.sensors``), computed in C on the last physics step
of each ``step`` call (the earlier ones skip them) and read from ``sensordata``.  The IMU readings
wait in a backlog for the filter, which runs when the orientation is read; their noise is drawn
then too, in the order of the readings: the very numbers of a draw at every step.
A joint that is powered off has no actuator torque (only its damping and friction), so it can be
moved by a perturbation force, like a limb moved by hand.

Divergence: at the end of every ``step`` call the simulation checks MuJoCo's warning counters
(``data.warning``) and that the state is finite, so a divergence is caught in the call it happens
in, even one the call's last physics step makes (MuJoCo itself sees that only at the next).  A
NaN, infinite or huge acceleration, velocity or position (MuJoCo resets such a state to the
model's reference pose on its own, silently for the caller) puts the robot back at rest where it
last started (``reset``), keeping the clock, and is counted in ``problems`` with ``last_problem``
saying what and where; any other new MuJoCo warning (contact buffer full, ...) is counted and
told the same way without a reset.
"""

from __future__ import annotations

import copy
import math
from dataclasses import dataclass

import mujoco
import numpy as np

from robot.backend import RobotState
from robot.imu import ComplementaryFilter, inclination_heading
from robot.model import RobotModel
from sim.environment import Environment, build_model
from sim.sensors import SensorLayout

TOUCH_FULL_SCALE_N = 20.0
ACCEL_NOISE = 0.05  # m/s^2, standard deviation
GYRO_NOISE = 0.005  # rad/s
GROUND_CLEARANCE_M = 1e-4  # a start this deep in the ground is left as it is
PRONE_QUAT = np.array([math.cos(math.pi / 4), 0.0, math.sin(math.pi / 4), 0.0])  # x (front) turned down
SENSOR_OFF = int(mujoco.mjtDisableBit.mjDSBL_SENSOR)
DIVERGED = tuple(int(w) for w in (mujoco.mjtWarning.mjWARN_BADQACC, mujoco.mjtWarning.mjWARN_BADQVEL,
                                  mujoco.mjtWarning.mjWARN_BADQPOS))
IMU_BACKLOG = 4096  # IMU readings kept unfiltered at most (an open-loop run reads no orientation)


@dataclass(frozen=True)
class PhysicsProblem:
    """A MuJoCo warning in a step; ``diverged``: the state was unusable and the robot was put
    back at rest."""

    time_s: float
    message: str
    diverged: bool


class _ImuBacklog:
    """IMU readings not yet filtered (accelerometer, gyro; the noise added to the first ``noisy``)
    and the time each stands for, in preallocated arrays: one row copy a step."""

    def __init__(self, size: int):
        self.readings = np.empty((size, 6))
        self.dt_s = np.empty(size)
        self.count = 0
        self.noisy = 0


class Simulation:
    def __init__(self, robot: RobotModel, env: Environment | None = None, fixed_base: bool = False,
                 seed: int = 0, accel_noise: float = ACCEL_NOISE, gyro_noise: float = GYRO_NOISE,
                 model: mujoco.MjModel | None = None):
        """``model``: a copy of this model is simulated instead of building one (it must come from
        ``build_model(robot, env, fixed_base)``; rollouts share one build per environment)."""
        self.robot = robot
        self.env = env or Environment()
        self.fixed_base = fixed_base
        self.model = copy.copy(model) if model is not None else build_model(robot, self.env, fixed_base)
        self.data = mujoco.MjData(self.model)
        m = self.model
        ids = [mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, n) for n in robot.joint_names]
        self.qpos_index = np.array([m.jnt_qposadr[j] for j in ids])
        self.dof_index = np.array([m.jnt_dofadr[j] for j in ids])
        self.actuator = np.array([mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_ACTUATOR, n) for n in robot.joint_names])
        if np.any(self.actuator < 0):
            missing = [n for n, a in zip(robot.joint_names, self.actuator, strict=True) if a < 0]
            raise ValueError(f"{robot.model_file}: joints without a position actuator: {', '.join(missing)}")
        self._kp = m.actuator_gainprm[self.actuator, 0].copy()
        self._bias = m.actuator_biasprm[self.actuator, :3].copy()
        self.powered = np.ones(robot.n_joints, dtype=bool)
        self.torso = 1  # the root body (welded to the world when fixed_base)
        self.sensors = SensorLayout(m, robot)
        self._timestep_s = float(m.opt.timestep)
        self._option = m.opt
        # views into sensordata (its buffer lives as long as self.data)
        self._readings = readings = self.data.sensordata
        self._accel, self._gyro, self._quat, self._com, self._com_velocity = (
            readings[self.sensors.slices[name]]
            for name in ("accelerometer", "gyro", "framequat", "subtreecom", "subtreelinvel"))
        self._accel_gyro = readings[self.sensors.imu_slice]
        self._qpos, self._qvel = self.data.qpos, self.data.qvel
        self._warning_counts = self.data.warning.number  # a view: MuJoCo's counters of each kind
        self._imu_noise = np.array([accel_noise] * 3 + [gyro_noise] * 3)
        self._rng = np.random.default_rng(seed)
        self.accel_noise, self.gyro_noise = accel_noise, gyro_noise
        self.imu_filter = ComplementaryFilter()
        self._backlog = _ImuBacklog(IMU_BACKLOG)
        self.problems = 0
        self.last_problem: PhysicsProblem | None = None
        self._warnings_seen = self._warning_counts.tobytes()
        self._rest: tuple[np.ndarray, str] = (robot.default_posture, "standing")
        self.reset()

    @property
    def time_s(self) -> float:
        return float(self.data.time)

    @property
    def timestep_s(self) -> float:
        return float(self.model.opt.timestep)

    # -- set-up ------------------------------------------------------------------------------

    def reset(self, posture: np.ndarray | None = None, start: str = "standing") -> None:
        """Put the robot at rest at ``posture``: standing on its feet, or ``prone`` (on its belly),
        its lowest point on the floor (``RobotModel.grounded_qpos``) and lifted clear of any
        ground it would start in (a tile of the rough terrain)."""
        posture = self.robot.default_posture if posture is None else self.robot.clamp(posture)
        self._rest = (posture, start)
        mujoco.mj_resetData(self.model, self.data)
        self._warnings_seen = self._warning_counts.tobytes()  # mj_resetData clears the warnings
        if self.fixed_base:
            self.data.qpos[self.qpos_index] = posture
        else:
            if start not in ("standing", "prone"):
                raise ValueError(f"start: expected 'standing' or 'prone', found {start!r}")
            qpos = self.robot.grounded_qpos(posture, PRONE_QUAT if start == "prone" else None)
            self.data.qpos[:7] = qpos[:7]
            self.data.qpos[self.qpos_index] = posture
        self.data.ctrl[self.actuator] = posture
        self.set_power(np.ones(self.robot.n_joints, dtype=bool))
        mujoco.mj_forward(self.model, self.data)
        if not self.fixed_base:
            self._lift_clear_of_ground()
        self.imu_filter.reset(self.data.xquat[self.torso].copy())
        self._add_imu_noise()  # the readings dropped took their noise, as if read at their step
        self._backlog.count = self._backlog.noisy = 0

    def _lift_clear_of_ground(self) -> None:
        """Raise the base by the deepest penetration of the robot into the world's geoms."""
        m, d = self.model, self.data
        for _ in range(3):
            on_world = m.geom_bodyid[d.contact.geom.reshape(-1, 2)] == 0
            ground = on_world[:, 0] != on_world[:, 1]
            depth = float(-d.contact.dist[ground].min()) if ground.any() else 0.0
            if depth <= GROUND_CLEARANCE_M:
                return
            d.qpos[2] += depth
            mujoco.mj_forward(m, d)

    # -- control -----------------------------------------------------------------------------

    def set_targets(self, posture: np.ndarray, clamp: bool = True) -> None:
        """Servo targets (rad); ``clamp=False`` for a posture already within the joint limits."""
        self.data.ctrl[self.actuator] = self.robot.clamp(posture) if clamp else posture

    def set_power(self, mask: np.ndarray) -> None:
        """Unpowered joints get no actuator force; powering on holds the joint where it is."""
        mask = np.asarray(mask, dtype=bool)
        m = self.model
        turned_on = mask & ~self.powered
        for k, a in enumerate(self.actuator):
            m.actuator_gainprm[a, 0] = self._kp[k] if mask[k] else 0.0
            m.actuator_biasprm[a, :3] = self._bias[k] if mask[k] else 0.0
        self.data.ctrl[self.actuator[turned_on]] = self.data.qpos[self.qpos_index[turned_on]]
        self.powered = mask.copy()

    def push(self, part: str, point_world: np.ndarray, force_n: np.ndarray) -> None:
        """Apply ``force_n`` (world) at a point of ``part`` until ``release_pushes``."""
        body = self.robot.parts[self.robot.part_index[part]].body
        body_id = mujoco.mj_name2id(self.model, mujoco.mjtObj.mjOBJ_BODY, body)
        torque = np.cross(np.asarray(point_world) - self.data.xipos[body_id], force_n)
        self.data.xfrc_applied[body_id, :3] = force_n
        self.data.xfrc_applied[body_id, 3:] = torque

    def release_pushes(self) -> None:
        self.data.xfrc_applied[:] = 0.0

    def step(self, count: int = 1) -> None:
        """``count`` physics steps (one call into MuJoCo); the sensors are computed on the last."""
        if count < 1:
            return
        m, d, option = self.model, self.data, self._option
        end_s = float(d.time) + count * self._timestep_s  # MuJoCo's own reset of a diverged state zeroes d.time
        if count > 1:
            option.disableflags |= SENSOR_OFF
            try:
                mujoco.mj_step(m, d, count - 1)
            finally:
                option.disableflags &= ~SENSOR_OFF
        mujoco.mj_step(m, d)
        q, v = self._qpos, self._qvel
        # NaN, inf or overflow (huge values) make the sum not finite; the counters, a new warning
        if not math.isfinite(np.dot(q, q) + np.dot(v, v)) or self._warning_counts.tobytes() != self._warnings_seen:
            self._check_health(end_s)
        backlog = self._backlog
        n = backlog.count
        backlog.readings[n] = self._accel_gyro
        backlog.dt_s[n] = count * self._timestep_s
        backlog.count = n + 1
        if n + 1 == len(backlog.dt_s):
            self.orientation()

    def orientation(self) -> np.ndarray:
        """(inclination, heading) of the torso as its IMU estimates it (``RobotState.orientation``):
        the filter's, every reading since the last call filtered in order, so an open-loop run that
        never reads the orientation does not pay for the filter at every step, and one that does
        gets the very same estimate."""
        self._add_imu_noise()
        backlog, update = self._backlog, self.imu_filter.update
        n = backlog.count
        for reading, dt_s in zip(backlog.readings[:n].tolist(), backlog.dt_s[:n].tolist(), strict=True):
            update(reading[:3], reading[3:], dt_s)
        backlog.count = backlog.noisy = 0
        return self.imu_filter.orientation()

    def _add_imu_noise(self) -> None:
        """Add their noise to the backlog's readings that have none yet: drawn in one call, the
        very numbers (and the same generator state) of one draw of 6 per reading in order."""
        backlog = self._backlog
        if backlog.count > backlog.noisy:
            backlog.readings[backlog.noisy:backlog.count] += (
                self._rng.standard_normal((backlog.count - backlog.noisy, 6)) * self._imu_noise)
            backlog.noisy = backlog.count

    def _check_health(self, end_s: float) -> None:
        """After a step whose state is not finite or with a new MuJoCo warning (``step`` checks
        both): count the new warnings, put a diverged robot back at rest (module docstring)."""
        q, v = self._qpos, self._qvel
        finite = math.isfinite(np.dot(q, q) + np.dot(v, v))
        counts = self._warning_counts
        seen = np.frombuffer(self._warnings_seen, dtype=counts.dtype)
        # MuJoCo's own reset of a diverged state clears the counts before it counts its warning
        new = np.flatnonzero(counts > seen if (counts >= seen).all() else counts)
        self._warnings_seen = counts.tobytes()
        diverged = not finite or any(k in DIVERGED for k in new)
        what = [self._warning_text(int(k)) for k in new] or ["the state is not finite"]
        if diverged:
            self.reset(*self._rest)
            self.data.time = end_s
            message = f"simulation unstable at {end_s:.2f} s ({'; '.join(what)}); the robot is put back at rest"
        else:
            message = f"simulation warning at {end_s:.2f} s: {'; '.join(what)}"
        self.problems += 1
        self.last_problem = PhysicsProblem(end_s, message, diverged)

    def _warning_text(self, kind: int) -> str:
        info = int(self.data.warning[kind].lastinfo)
        text = mujoco.mju_warningText(kind, info).split(". ")[0].removesuffix(".")
        if kind in DIVERGED and 0 <= info < self.model.nv:
            joint = mujoco.mj_id2name(self.model, mujoco.mjtObj.mjOBJ_JOINT, int(self.model.dof_jntid[info]))
            text += f" (joint {joint})" if joint else ""
        return text

    # -- sensors -----------------------------------------------------------------------------

    def posture(self) -> np.ndarray:
        return self.data.qpos[self.qpos_index].copy()

    def touch(self) -> np.ndarray:
        """Normal contact force on each sensor, normalised to [0, 1] (full scale 20 N)."""
        return np.minimum(self.sensors.touch_force_n(self._readings) / TOUCH_FULL_SCALE_N, 1.0)

    def imu(self) -> tuple[np.ndarray, np.ndarray]:
        """(accelerometer specific force m/s^2, gyro rad/s), torso frame, with noise."""
        self._add_imu_noise()  # the generator draws in the order the readings were taken
        noise = self._rng.standard_normal(6) * self._imu_noise
        return self._accel + noise[:3], self._gyro + noise[3:]

    def torso_quat(self) -> np.ndarray:
        """Orientation (body -> world unit quaternion) of the torso, as of the last step."""
        return self._quat.copy()

    def true_orientation(self) -> np.ndarray:
        """(inclination, heading) of the torso from the simulation itself (no sensor noise)."""
        return inclination_heading(self.torso_quat())

    def com(self) -> tuple[np.ndarray, np.ndarray]:
        """Centre of mass of the robot and its velocity (world frame)."""
        return self._com.copy(), self._com_velocity.copy()

    def base_qpos(self) -> np.ndarray:
        if self.fixed_base:
            return np.concatenate((self.data.xpos[self.torso], self.data.xquat[self.torso]))
        return self.data.qpos[:7].copy()

    def state(self) -> RobotState:
        com, com_velocity = self.com()
        return RobotState(self.time_s, self.posture(), self.powered.copy(), self.touch(),
                          self.orientation(), None, self.base_qpos(), com, com_velocity,
                          self.data.ctrl[self.actuator].copy())
