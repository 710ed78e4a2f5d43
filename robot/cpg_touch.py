"""The thesis's fixed touch protocol for CPG motions (5.3): which oscillator a touch edits and how.

- The joint: the most distal joint between the torso and the pressed sensor's link whose rotation
  moves the sensor centre along the face normal, rho = n_s^T d_j (d_j: MuJoCo's Jacobian column of
  the face centre, the torso held fixed; n_s: the direction of the push, into the face, so that
  sgn(rho) is the way the push turns the joint).
- The duration of a press: tau, the phase that joint's oscillator advances meanwhile (the clock's
  phase for the torso), so a touch means the same at every base frequency.
- The edit (Theta_O = pi, Theta_A = pi/6, Theta_P = 2 pi/3, Delta_O = Delta_A = pi/12, Delta_omega0 = 1):

  ====================================================  =====================================
  press                                                 edit
  ====================================================  =====================================
  tau > Theta_O (long)                                  offset += sgn(rho) Delta_O
  Theta_A < tau <= Theta_O (medium)                     mu += sgn(rho x) Delta_A (mu >= 0)
  tau <= Theta_A, no second press within Theta_P (tap)  phase += -angle(x z): an extreme of the
                                                        swing falls at the push time
  tap, then a second press within Theta_P               multiple +1 (second tau > Theta_A) or -1
  the same double tap on the torso                      base frequency +-Delta_omega0
  ====================================================  =====================================

  z and x = Re z (the joint's swing about its offset: the thesis's m_j less o_j, which would
  otherwise be dominated by the offset) are taken at the push time.  The thesis's prose has the
  frequency rule the other way round from its formal rule; the formal rule is followed.  In a
  motion whose oscillators with no amplitude hold their offset (``rest`` "holds", the editor's new
  CPG), a medium press on a joint that shows no swing yet always starts one (mu += Delta_A): there
  is no visible swing to push with or against.
Pure functions and one small state machine (``PressTimer``), Qt-free.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from robot.cpg import AMPLITUDE_FADE, MAX_BASE_FREQUENCY, MAX_MULTIPLE, CpgMotion, CpgState

THETA_O = math.pi  # a press longer than this (phase advance, rad) moves the offset
THETA_A = math.pi / 6  # longer than this (and up to THETA_O) changes the amplitude; shorter is a tap
THETA_P = 2 * math.pi / 3  # a second press that starts within this after a tap makes a double tap
DELTA_O = math.pi / 12  # rad
DELTA_A = math.pi / 12  # added to mu (rad^2)
DELTA_OMEGA0 = 1.0  # rad/s
RHO_MIN_M = 1e-3  # |rho| (m/rad) below this: the joint does not move the face along its normal
MIN_BASE_FREQUENCY = 0.05  # rad/s: a double tap never stops the clock


def chain_joints(robot, body_id: int) -> list[int]:
    """The robot's joints between the torso and body ``body_id``, most distal first."""
    model = robot.mj_model
    by_body: dict[int, list[int]] = {}
    for joint in robot.joints:
        mj_joint = next(j for j in range(model.njnt) if int(model.jnt_qposadr[j]) == joint.qpos_address)
        by_body.setdefault(int(model.jnt_bodyid[mj_joint]), []).append(joint.index)
    chain = []
    body = body_id
    while body > 0:
        chain.extend(reversed(by_body.get(body, [])))  # within a body the later joint is the distal one
        body = int(model.body_parentid[body])
    return chain


def _sensor(robot, sensor_name: str):
    if sensor_name not in robot.sensor_index:
        raise ValueError(f"sensor: {robot.name} has no sensor named {sensor_name!r}")
    return robot.sensors[robot.sensor_index[sensor_name]]


def is_torso(robot, sensor_name: str) -> bool:
    """Whether the sensor sits on the torso (the root body, moved by no joint)."""
    sensor = _sensor(robot, sensor_name)
    return not chain_joints(robot, robot.parts[robot.part_index[sensor.part]].body_id)


def _posture_of(robot, model_or_sim, posture):
    if posture is not None:
        return np.asarray(posture, dtype=float)
    joint_angles = getattr(model_or_sim, "joint_angles", None)
    if callable(joint_angles):
        return np.asarray(joint_angles(), dtype=float)
    return robot.default_posture


def touched_joint(robot, model_or_sim, sensor_name: str, posture) -> tuple[int, float] | None:
    """(joint index, rho in m/rad) of the joint a press on ``sensor_name`` edits at ``posture``,
    or None on the torso and where no joint moves the face along its normal.

    ``posture`` None: the joint angles of ``model_or_sim`` (a ``Simulation``), else the default
    posture.  rho is frame-invariant, so the robot's own kinematics (torso standing) give it."""
    sensor = _sensor(robot, sensor_name)
    part = robot.parts[robot.part_index[sensor.part]]
    chain = chain_joints(robot, part.body_id)
    if not chain:
        return None
    posture = _posture_of(robot, model_or_sim, posture)
    jacobian = robot.jacobian(posture, sensor.part, sensor.centre_m)  # (3, n_joints)
    _, xmat = robot.geom_poses(posture)
    push = -(xmat[part.geom_id] @ sensor.normal)
    for j in chain:
        rho = float(push @ jacobian[:, j])
        if abs(rho) > RHO_MIN_M:
            return j, rho
    return None


@dataclass
class CpgTouch:
    """One touch as the protocol sees it.

    Parameters
    ----------
    sensor : the pressed sensor's name
    phase_advance : tau, the phase (rad) the touched joint advanced during the press
    second_tap_advance : tau of a second press that began within Theta_P of the first's end, or None
    push_state : the network at the moment of the (first) push; None: the ``state`` given to
        ``apply_cpg_touch`` is that moment
    """

    sensor: str
    phase_advance: float
    second_tap_advance: float | None = None
    push_state: CpgState | None = None

    @property
    def double(self) -> bool:
        return self.second_tap_advance is not None


def _sign(value: float) -> int:
    return 1 if value > 0 else -1 if value < 0 else 0


def _wrap(angle: float) -> float:
    return float(angle % (2 * math.pi))


def apply_cpg_touch(motion: CpgMotion, robot, sim_or_model, touch: CpgTouch, posture,
                    state: CpgState) -> tuple[CpgMotion, str]:
    """The motion edited by ``touch`` (thesis 5.3) and a one-line description of the edit.

    ``state`` is the running network at the push (or ``touch.push_state``); ``posture`` the
    posture rho is computed at.  A touch that changes nothing returns ``motion`` itself."""
    at_push = touch.push_state or state
    if is_torso(robot, touch.sensor):
        if not touch.double:
            return motion, f"{touch.sensor}: on the torso only a double tap changes the base frequency"
        sign = 1 if touch.second_tap_advance > THETA_A else -1
        new = min(MAX_BASE_FREQUENCY, motion.base_frequency + sign * DELTA_OMEGA0)
        if new < MIN_BASE_FREQUENCY:
            return motion, f"base frequency stays {motion.base_frequency:.3f} rad/s (the lowest a tap reaches)"
        return motion.with_base_frequency(new), f"base frequency {sign * DELTA_OMEGA0:+g} rad/s ({new:.3f} rad/s)"
    found = touched_joint(robot, sim_or_model, touch.sensor, posture)
    if found is None:
        return motion, f"{touch.sensor}: no joint moves this face along its normal"
    j, rho = found
    name = motion.joint_names[j]
    oscillator = motion.oscillators[j]
    if touch.double:
        step = 1 if touch.second_tap_advance > THETA_A else -1
        multiple = min(MAX_MULTIPLE, max(1, oscillator.multiple + step))
        if multiple == oscillator.multiple:
            return motion, f"{name} frequency multiple stays {multiple}"
        return motion.with_oscillator(j, multiple=multiple), f"{name} frequency multiple {step:+d} ({multiple})"
    z = at_push.value(j)
    swing = z.real
    tau = touch.phase_advance
    if tau > THETA_O:
        offset = oscillator.offset + _sign(rho) * DELTA_O
        return (motion.with_oscillator(j, offset=offset),
                f"{name} offset {math.degrees(_sign(rho) * DELTA_O):+.0f}° ({math.degrees(offset):.0f}°)")
    if tau > THETA_A:
        if motion.rest == "holds" and oscillator.amplitude < AMPLITUDE_FADE:
            return amplitude_rule(motion, j, 1)  # it shows no swing to push with or against: it starts one
        return amplitude_rule(motion, j, _sign(rho * swing))
    return phase_rule(motion, j, z, swing)


def amplitude_rule(motion: CpgMotion, j: int, sign: int, note: str = "") -> tuple[CpgMotion, str]:
    """A medium press on joint ``j``: its amplitude mu changed by ``sign`` Delta_A (never below 0),
    and the edit's description (``note`` ends its bracket)."""
    name, oscillator = motion.joint_names[j], motion.oscillators[j]
    amplitude = max(0.0, oscillator.amplitude + sign * DELTA_A)
    if sign == 0 or amplitude == oscillator.amplitude:
        return motion, f"{name} amplitude stays {oscillator.amplitude:.2f}"
    return (motion.with_oscillator(j, amplitude=amplitude),
            f"{name} amplitude {'+' if sign > 0 else '-'}{DELTA_A:.2f} (mu {amplitude:.2f}{note})")


def phase_rule(motion: CpgMotion, j: int, z: complex, signal: float, note: str = "") -> tuple[CpgMotion, str]:
    """A tap on joint ``j``: its phase shifted by -angle(signal z) (-angle(z) when the signal is 0),
    with ``z`` the oscillator's state at the push, and the edit's description."""
    name, oscillator = motion.joint_names[j], motion.oscillators[j]
    shift = -float(np.angle(signal * z)) if signal != 0 else -float(np.angle(z))
    phase = _wrap(oscillator.phase + shift)
    return motion.with_oscillator(j, phase=phase), f"{name} phase {math.degrees(shift):+.0f}° ({phase:.2f} rad{note})"


class PressTimer:
    """Turns presses and releases into ``CpgTouch`` es, timing them by phase advance.

    ``press(sensor, joint, state)`` at a push (``joint``: the touched joint's index, -1 for the
    clock, as on the torso), ``release(state)`` at its end; a medium or long press, or the second
    press of a double tap, is complete at its release (returned); a tap is complete once its
    joint has advanced Theta_P without a second press (``poll(state)`` returns it).
    """

    def __init__(self):
        self._sensor: str | None = None
        self._joint = -1
        self._pushed_at = 0.0
        self._push_state: CpgState | None = None
        self._first: float | None = None  # tau of a tap waiting for a second press
        self._released_at = 0.0
        self._pressing = False

    @property
    def pressed(self) -> bool:
        return self._pressing

    def press(self, sensor: str, joint: int, state: CpgState) -> CpgTouch | None:
        """A push on ``sensor``; returns a waiting tap on another sensor, which this push ends."""
        ended = None
        if self._first is not None and (sensor != self._sensor
                                        or state.phase(self._joint) - self._released_at >= THETA_P):
            ended = self._single()
        if self._first is None:
            self._push_state = state.copy()
        self._sensor, self._joint = sensor, joint
        self._pushed_at = state.phase(joint)
        self._pressing = True
        return ended

    def release(self, state: CpgState) -> CpgTouch | None:
        if not self._pressing:
            return None
        self._pressing = False
        tau = state.phase(self._joint) - self._pushed_at
        if self._first is not None:
            touch = CpgTouch(self._sensor, self._first, tau, self._push_state)
            self._first = None
            return touch
        if tau > THETA_A:
            return CpgTouch(self._sensor, tau, None, self._push_state)
        self._first, self._released_at = tau, state.phase(self._joint)
        return None

    def poll(self, state: CpgState) -> CpgTouch | None:
        """A tap whose Theta_P window has passed without a second press."""
        if self._first is not None and not self._pressing \
                and state.phase(self._joint) - self._released_at >= THETA_P:
            return self._single()
        return None

    def _single(self) -> CpgTouch:
        touch = CpgTouch(self._sensor, self._first, None, self._push_state)
        self._first = None
        return touch
