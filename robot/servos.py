"""Position servos for robots whose model has only torque motors (or no actuators): what the
simulation and playback need to hold and follow a posture.  Added to the compiled model, never
to the user's file.  Qt-free.

Gain rule (docs/robot-description.md): a servo on joint j is a critically damped spring on the
inertia the joint meets.  With I = 1 / (M^-1)[j, j], the joint's effective inertia at the model's
reference pose (M the joint-space inertia matrix, armature included; with a free base this is
the inertia of the two sides of the joint turning against each other),

    omega = min(2 pi * SERVO_BANDWIDTH_HZ, SERVO_OMEGA_TIMESTEP / (timestep * sqrt(c)))
    kp = I * omega**2                      (N m / rad)
    kv = 2 * DAMPING_RATIO * I * omega     (N m s / rad)

where c >= 1 is the largest eigenvalue of (M^-1 diag(I)) over the servoed joints, with the base
free and with it welded: how much faster the stiffest mode of all the servos together is than a
single one.  The bound on omega * timestep so keeps the servos stable at the model's timestep;
a model on the Euler integrator is switched to ``implicitfast``, which integrates the servos'
damping implicitly (Euler would need a far smaller omega).  The torque
is limited only where the model says so for the joint (``actuatorfrcrange``, which MuJoCo also
fills from a URDF's ``effort``): a motor's gear scales a control signal, it is not a servo's
stall torque, so the replaced motors' ranges are not used.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import mujoco
import numpy as np

SERVO_BANDWIDTH_HZ = 25.0
SERVO_OMEGA_TIMESTEP = 1.0  # half the explicit limit (2) of the stiffness term
DAMPING_RATIO = 1.0


@dataclass(frozen=True)
class ServoPlan:
    """A position servo to add on ``joint``, replacing the actuators named in ``replaces``."""

    joint: str
    kp: float
    kv: float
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
    mobility = np.linalg.inv(inertia)  # joint-space inverse inertia
    dofs = np.array([m.jnt_dofadr[j] for j, _, _ in missing])
    moved = 1.0 / np.diag(mobility)[dofs]
    # the stiffest mode of all the servos together, with the base free and with it welded
    fixed_mobility = np.linalg.inv(inertia[np.ix_(dofs, dofs)])
    coupling = max(float(np.max(np.linalg.eigvals(block * moved).real))
                   for block in (mobility[np.ix_(dofs, dofs)], fixed_mobility))
    omega = min(2 * math.pi * SERVO_BANDWIDTH_HZ,
                SERVO_OMEGA_TIMESTEP / (float(m.opt.timestep) * math.sqrt(max(coupling, 1.0))))
    plans = []
    for (_, name, actuators), inertia_j in zip(missing, moved, strict=True):
        plans.append(ServoPlan(
            joint=name, kp=inertia_j * omega**2, kv=2 * DAMPING_RATIO * inertia_j * omega,
            replaces=tuple(mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_ACTUATOR, a) or "" for a in actuators),
        ))
    return plans


def add_servos(spec: mujoco.MjSpec, plans: list[ServoPlan]) -> None:
    """Replace the planned joints' actuators in ``spec`` by position servos named after the joints."""
    replaced = {name for plan in plans for name in plan.replaces if name}
    targets = {plan.joint for plan in plans}
    for actuator in list(spec.actuators):
        if actuator.name in replaced or actuator.target in targets:
            spec.delete(actuator)
    for key in spec.keys:  # a keyframe's controls were those of the replaced actuators
        key.ctrl = []
    if plans and spec.option.integrator == mujoco.mjtIntegrator.mjINT_EULER:
        spec.option.integrator = mujoco.mjtIntegrator.mjINT_IMPLICITFAST  # servo damping, implicitly
    for plan in plans:
        actuator = spec.add_actuator(name=plan.joint, target=plan.joint, trntype=mujoco.mjtTrn.mjTRN_JOINT)
        actuator.set_to_position(kp=plan.kp, kv=plan.kv)  # targets are clipped to the joint range upstream
