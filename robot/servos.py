"""Position servos for robots whose model has only torque motors (or no actuators): what the
simulation and playback need to hold and follow a posture.  Added to the compiled model, never
to the user's file.  Qt-free.  A file's own position servo on a joint is kept whatever its name,
and named after its joint in the compiled model (``own_servos``, ``name_own_servos``).

The rule (docs/robot-description.md), with ``M(q)`` the joint-space inertia matrix at posture
``q`` (armature included) and ``S`` the servoed joints:

1. Armature.  The servo brings the reflected inertia of a geared servo's rotor: a servoed
   joint's armature is raised (never lowered) to ``SERVO_ARMATURE_FRACTION * L_j``, with
   ``L_j = 1 / (M^-1)[j, j]`` of the links alone (no armature) at the reference pose.  Without
   it the inertia a light distal joint meets changes a hundred fold between postures (a forearm
   folded or outstretched, the base free), and no single gain is stable over all of them at the
   model's timestep; with it the stiffest mode varies ~2-5 fold.
2. Gains: a spring on the inertia the joint meets at the reference pose, ``I_j = 1 /
   (M^-1)[j, j]`` (armature included; with a free base, the two sides of the joint turning
   against each other), damped critically for the largest inertia it meets, ``H_j`` (over the
   postures below, the base free and welded: a waist servo swinging both legs of a robot held
   by its torso), so it never rings:

       omega = min(2 pi * SERVO_BANDWIDTH_HZ, SERVO_OMEGA_TIMESTEP / (timestep * sqrt(c)))
       kp = I_j * omega**2                          (N m / rad)
       kv = 2 * DAMPING_RATIO * sqrt(kp * H_j)      (N m s / rad; = 2 I_j omega when H_j = I_j)

   where ``c >= 1`` is the largest eigenvalue of ``M(q)^-1 diag(I)`` over ``S``, with the base
   free and with it welded, and over the reference pose and ``POSTURE_SAMPLES`` postures drawn
   (seeded) within the joint ranges: how much faster the stiffest mode of all the servos
   together, in the worst posture found, is than one servo at the reference pose.  So
   ``omega * timestep <= 1.5`` for every mode: below the stability limit of an explicit spring
   even with no damping (2; with critical damping integrated implicitly it is 2 + 2 sqrt 2).
3. Integration.  A model on an explicit integrator (Euler, RK4) is switched to
   ``implicitfast``, which integrates the servos' damping implicitly (explicitly it would need a
   far smaller omega).
4. Stall torque.  ``SERVO_TORQUE_FACTOR`` times the largest torque gravity can put on the joint:
   the weight of either side of it (its subtree, or the rest of the robot) times the distance of
   that side's centre of mass from the joint at the reference pose.  Enough to hold and move any
   limb; without it a servo whose armature dwarfs its links (0.01 kg m^2 on a 0.3 kg robot) has
   the gain to throw the robot at thousands of g into the floor or itself, which no contact
   survives at the timestep.  The joint's own ``actuatorfrcrange`` (MuJoCo also fills it from a
   URDF's ``effort``) still applies on top; the replaced motors' ranges are not used (a motor's
   gear scales a control signal, it is not a servo's stall torque).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import mujoco
import numpy as np

SERVO_BANDWIDTH_HZ = 25.0
SERVO_OMEGA_TIMESTEP = 1.5  # below the limit (2) of an explicit spring even without its damping
DAMPING_RATIO = 1.0
SERVO_TORQUE_FACTOR = 3.0  # stall torque, in multiples of the largest gravity torque on the joint
SERVO_ARMATURE_FRACTION = 0.3  # added rotor inertia, as a fraction of the link inertia the joint meets
POSTURE_SAMPLES = 48  # postures within the joint ranges searched for the stiffest mode
IMPLICIT_INTEGRATORS = (mujoco.mjtIntegrator.mjINT_IMPLICIT, mujoco.mjtIntegrator.mjINT_IMPLICITFAST)


@dataclass(frozen=True)
class ServoPlan:
    """A position servo to add on ``joint``, replacing the actuators named in ``replaces``;
    ``armature_kg_m2``: the armature added to the joint's own (rule 1 of the module docstring)."""

    joint: str
    kp: float
    kv: float
    replaces: tuple[str, ...]
    armature_kg_m2: float = 0.0
    torque_limit_nm: float = math.inf


def _is_position_servo(m: mujoco.MjModel, actuator: int) -> bool:
    return (m.actuator_gaintype[actuator] == mujoco.mjtGain.mjGAIN_FIXED
            and m.actuator_biastype[actuator] == mujoco.mjtBias.mjBIAS_AFFINE
            and m.actuator_gainprm[actuator, 0] > 0
            and math.isclose(m.actuator_biasprm[actuator, 1], -m.actuator_gainprm[actuator, 0], rel_tol=1e-6))


def _is_joint_servo(m: mujoco.MjModel, actuator: int, joint: int) -> bool:
    """``actuator`` is a position servo turning ``joint`` one for one (a unit gear), whatever its name."""
    return (m.actuator_trntype[actuator] == mujoco.mjtTrn.mjTRN_JOINT and int(m.actuator_trnid[actuator, 0]) == joint
            and math.isclose(m.actuator_gear[actuator, 0], 1.0) and _is_position_servo(m, actuator))


def own_servos(m: mujoco.MjModel, joints: list[int]) -> dict[int, tuple[int, str]]:
    """The file's own servos named otherwise than their joints (Menagerie's ``*_act``): {joint id:
    (actuator index, joint name)} for each named hinge whose position servo (the first, with unit
    gear) has another name and no other actuator has the joint's name."""
    found: dict[int, tuple[int, str]] = {}
    actuator_names = {mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_ACTUATOR, a) for a in range(m.nu)}
    for j in joints:
        name = mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_JOINT, j)
        if not name or name in actuator_names:
            continue
        servo = next((a for a in range(m.nu) if _is_joint_servo(m, a, j)), None)
        if servo is not None:
            found[j] = (servo, name)
    return found


def name_own_servos(spec: mujoco.MjSpec, renames: tuple[tuple[int, str], ...]) -> None:
    """Rename the file's servos after their joints, and the sensors that name them with them."""
    actuators = list(spec.actuators)
    for index, joint in renames:
        actuator = actuators[index]
        for sensor in spec.sensors:
            if sensor.objtype == mujoco.mjtObj.mjOBJ_ACTUATOR and sensor.objname == actuator.name:
                sensor.objname = joint
        actuator.name = joint


def _inertia_matrices(m: mujoco.MjModel, joints: np.ndarray) -> np.ndarray:
    """M (k, nv, nv) at the reference pose, then at ``POSTURE_SAMPLES`` seeded postures of ``joints``."""
    data = mujoco.MjData(m)
    rng = np.random.default_rng(0)
    limited = m.jnt_limited[joints].astype(bool)
    low = np.where(limited, m.jnt_range[joints, 0], -math.pi)
    high = np.where(limited, m.jnt_range[joints, 1], math.pi)
    matrices = np.zeros((POSTURE_SAMPLES + 1, m.nv, m.nv))
    for k in range(POSTURE_SAMPLES + 1):
        data.qpos[:] = m.qpos0
        if k:
            data.qpos[m.jnt_qposadr[joints]] = rng.uniform(low, high)
        mujoco.mj_kinematics(m, data)
        mujoco.mj_comPos(m, data)
        mujoco.mj_crb(m, data)
        mujoco.mj_fullM(m, data, matrices[k])
    return matrices


def _holding_torques(m: mujoco.MjModel, joints: np.ndarray) -> np.ndarray:
    """For each joint, the largest torque gravity can put on it in any posture: the weight of
    either side of it (its subtree, or the rest of the robot) times the distance of that side's
    centre of mass from the joint at the reference pose."""
    data = mujoco.MjData(m)
    mujoco.mj_forward(m, data)
    g = float(np.linalg.norm(m.opt.gravity))
    roots = np.flatnonzero(m.body_parentid == 0)[1:]  # the bodies on the world (the world is its own parent)
    total_mass = float(m.body_subtreemass[roots].sum())
    total_moment = m.body_subtreemass[roots] @ data.subtree_com[roots]
    torques = np.zeros(len(joints))
    for k, j in enumerate(joints):
        body = int(m.jnt_bodyid[j])
        anchor = data.xanchor[j]
        child_mass = float(m.body_subtreemass[body])
        child_com = data.subtree_com[body]
        rest_mass = total_mass - child_mass
        rest_com = (total_moment - child_mass * child_com) / rest_mass if rest_mass > 1e-9 else anchor
        torques[k] = g * max(child_mass * np.linalg.norm(child_com - anchor),
                             rest_mass * np.linalg.norm(rest_com - anchor))
    return torques


def _modes(matrices: np.ndarray, dofs: np.ndarray, moved: np.ndarray) -> tuple[float, np.ndarray]:
    """(the largest eigenvalue of M^-1 diag(moved) over ``dofs``, the largest inertia each joint
    meets), with the base free and welded, over all ``matrices`` (k, nv, nv)."""
    free = np.linalg.inv(matrices)[:, dofs][:, :, dofs]
    welded = np.linalg.inv(matrices[:, dofs][:, :, dofs])
    scale = np.sqrt(moved)
    worst, heaviest = 1.0, moved.copy()
    for mobility in (free, welded):
        # M^-1 diag(I) has the eigenvalues of the symmetric diag(sqrt I) M^-1 diag(sqrt I)
        worst = max(worst, float(np.linalg.eigvalsh(scale[:, None] * mobility * scale[None, :]).max()))
        heaviest = np.maximum(heaviest, (1.0 / np.diagonal(mobility, axis1=1, axis2=2)).max(axis=0))
    return worst, heaviest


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
    joint_ids = np.array([j for j, _, _ in missing])
    dofs = m.jnt_dofadr[joint_ids]
    matrices = _inertia_matrices(m, joint_ids)
    link_inertia = 1.0 / np.diag(np.linalg.inv(matrices[0] - np.diag(m.dof_armature)))[dofs]  # links alone
    armature = np.maximum(SERVO_ARMATURE_FRACTION * link_inertia - m.dof_armature[dofs], 0.0)
    added = np.zeros(m.nv)
    added[dofs] = armature
    matrices = matrices + np.diag(added)  # MuJoCo adds armature to M's diagonal
    moved = 1.0 / np.diag(np.linalg.inv(matrices[0]))[dofs]
    coupling, heaviest = _modes(matrices, dofs, moved)
    omega = min(2 * math.pi * SERVO_BANDWIDTH_HZ,
                SERVO_OMEGA_TIMESTEP / (float(m.opt.timestep) * math.sqrt(coupling)))
    kp = moved * omega**2
    kv = 2 * DAMPING_RATIO * np.sqrt(kp * heaviest)  # critical on the heaviest side, over-damped elsewhere
    torque = SERVO_TORQUE_FACTOR * _holding_torques(m, joint_ids)
    return [
        ServoPlan(joint=name, kp=float(kp_j), kv=float(kv_j),
                  replaces=tuple(mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_ACTUATOR, a) or "" for a in actuators),
                  armature_kg_m2=float(added_j), torque_limit_nm=float(torque_j) if torque_j > 0 else math.inf)
        for (_, name, actuators), kp_j, kv_j, added_j, torque_j in zip(missing, kp, kv, armature, torque, strict=True)
    ]


def add_servos(spec: mujoco.MjSpec, plans: list[ServoPlan]) -> None:
    """Replace the planned joints' actuators in ``spec`` by position servos named after the joints
    (and add the planned armature to the joints')."""
    replaced = {name for plan in plans for name in plan.replaces if name}
    targets = {plan.joint for plan in plans}
    for actuator in list(spec.actuators):
        if actuator.name in replaced or actuator.target in targets:
            spec.delete(actuator)
    for key in spec.keys:  # a keyframe's controls were those of the replaced actuators
        key.ctrl = []
    if plans and spec.option.integrator not in IMPLICIT_INTEGRATORS:
        spec.option.integrator = mujoco.mjtIntegrator.mjINT_IMPLICITFAST  # servo damping, implicitly
    for plan in plans:
        if plan.armature_kg_m2 > 0:
            spec.joint(plan.joint).armature += plan.armature_kg_m2
        actuator = spec.add_actuator(name=plan.joint, target=plan.joint, trntype=mujoco.mjtTrn.mjTRN_JOINT)
        actuator.set_to_position(kp=plan.kp, kv=plan.kv)  # targets are clipped to the joint range upstream
        if math.isfinite(plan.torque_limit_nm):
            actuator.forcelimited = mujoco.mjtLimited.mjLIMITED_TRUE
            actuator.forcerange = [-plan.torque_limit_nm, plan.torque_limit_nm]
