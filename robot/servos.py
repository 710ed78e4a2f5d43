"""Position servos for robots whose model has only torque motors (or no actuators): what the
simulation and playback need to hold and follow a posture.  Added to the compiled model, never
to the user's file.  Qt-free.

Gain rule (docs/robot-description.md): a servo on joint j is a critically damped spring on the
inertia it moves.  With I = M[j, j], the diagonal of the joint-space inertia matrix at the model's
reference pose (everything the joint carries, about its axis, plus armature),

    omega = min(2 pi * SERVO_BANDWIDTH_HZ, SERVO_OMEGA_TIMESTEP / timestep)
    kp = I * omega**2          (N m / rad)
    kv = 2 * DAMPING_RATIO * I * omega   (N m s / rad)

and the torque limit is that of the motor it replaces (|gear| x the larger |ctrlrange| end),
or none.  The bound on omega * timestep keeps the stiffest joint stable at the model's timestep.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import mujoco
import numpy as np

SERVO_BANDWIDTH_HZ = 8.0
SERVO_OMEGA_TIMESTEP = 0.25
DAMPING_RATIO = 1.0


@dataclass(frozen=True)
class ServoPlan:
    """A position servo to add on ``joint``, replacing the actuators named in ``replaces``."""

    joint: str
    kp: float
    kv: float
    force_limit_nm: float | None
    replaces: tuple[str, ...]


def _is_position_servo(m: mujoco.MjModel, actuator: int) -> bool:
    return (m.actuator_gaintype[actuator] == mujoco.mjtGain.mjGAIN_FIXED
            and m.actuator_biastype[actuator] == mujoco.mjtBias.mjBIAS_AFFINE
            and m.actuator_gainprm[actuator, 0] > 0
            and math.isclose(m.actuator_biasprm[actuator, 1], -m.actuator_gainprm[actuator, 0], rel_tol=1e-6))


def plan_servos(m: mujoco.MjModel, joints: list[int]) -> list[ServoPlan]:
    """Servos for the named hinge ``joints`` that have no position actuator named after them."""
    names = [mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_JOINT, j) or "" for j in joints]
    on_joint: dict[int, list[int]] = {}
    for a in range(m.nu):
        if m.actuator_trntype[a] == mujoco.mjtTrn.mjTRN_JOINT:
            on_joint.setdefault(int(m.actuator_trnid[a, 0]), []).append(a)
    missing = []
    for j, name in zip(joints, names, strict=True):
        actuators = on_joint.get(j, [])
        if not name:  # a servo is found by its joint's name; an unnamed joint cannot have one
            continue
        if not any(_is_position_servo(m, a) and mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_ACTUATOR, a) == name
                   for a in actuators):
            missing.append((j, name, actuators))
    if not missing:
        return []
    data = mujoco.MjData(m)
    mujoco.mj_forward(m, data)
    inertia = np.zeros((m.nv, m.nv))
    mujoco.mj_fullM(m, data, inertia)
    omega = min(2 * math.pi * SERVO_BANDWIDTH_HZ, SERVO_OMEGA_TIMESTEP / float(m.opt.timestep))
    plans = []
    for j, name, actuators in missing:
        moved = float(inertia[m.jnt_dofadr[j], m.jnt_dofadr[j]])
        limits = [abs(float(m.actuator_gear[a, 0])) * float(np.max(np.abs(m.actuator_ctrlrange[a])))
                  for a in actuators if m.actuator_ctrllimited[a]]
        plans.append(ServoPlan(
            joint=name, kp=moved * omega**2, kv=2 * DAMPING_RATIO * moved * omega,
            force_limit_nm=max(limits) if limits else None,
            replaces=tuple(mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_ACTUATOR, a) or "" for a in actuators),
        ))
    return plans


def add_servos(spec: mujoco.MjSpec, plans: list[ServoPlan]) -> None:
    """Replace the planned joints' actuators in ``spec`` by position servos named after the joints."""
    replaced = {name for plan in plans for name in plan.replaces}
    targets = {plan.joint for plan in plans}
    for actuator in list(spec.actuators):
        if actuator.name in replaced or actuator.target in targets:
            spec.delete(actuator)
    for key in spec.keys:  # a keyframe's controls were those of the replaced actuators
        key.ctrl = []
    for plan in plans:
        actuator = spec.add_actuator(name=plan.joint, target=plan.joint, trntype=mujoco.mjtTrn.mjTRN_JOINT)
        actuator.set_to_position(kp=plan.kp, kv=plan.kv)  # targets are clipped to the joint range upstream
        if plan.force_limit_nm is not None:
            actuator.forcerange = [-plan.force_limit_nm, plan.force_limit_nm]
            actuator.forcelimited = mujoco.mjtLimited.mjLIMITED_TRUE
