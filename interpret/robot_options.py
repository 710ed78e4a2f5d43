"""What the interpreters may know about the body (``make(..., **options)``): plain numpy arrays and
one function of the kinematics.

Qt-free.  The interpreters themselves never see a RobotModel: the editor calls
``robot_options(robot)`` once and passes the result to ``interpret.methods.make``.

- ``mirror``: (sensor_perm (n,), joint_perm (m,), joint_sign (m,)): the left/right mirror image of
  a touch is ``touch[sensor_perm]``, of a posture or a posture change ``joint_sign * x[joint_perm]``.
- ``opposite``: (n,) each sensor's opposite face on its part (itself when it has none): the face
  whose inward push is the reverse of its own.
- ``sensor_joints``: (n, m) bool, the joints whose rotation moves each sensor's part.
- ``push_response``: a function ``(posture (m,), sensors (k,)) -> (k, m)``, how the joints of a
  compliant body would turn per unit inward push on each of the sensors in that posture (the
  one option that is not an array: it runs the robot's kinematics).  A face of a part no joint
  moves (the torso, the root of the model) is pushed with the feet on the floor
  (``grounded_push_responses``): the legs give way, so a push on the chest leans the body back.
"""

from __future__ import annotations

import numpy as np

from robot.model import RobotModel

MATCH_TOLERANCE_M = 0.01
PROBE_RAD = 1e-4
FOOT_HEIGHT_M = 0.01  # the parts whose lowest face centre is this close to the lowest of all stand on the floor


def joint_mirror(robot: RobotModel) -> tuple[np.ndarray, np.ndarray]:
    """(joint_perm, joint_sign) read off ``robot.mirror``: the mirror of a posture whose joints
    have distinct small angles shows where each angle goes and with which sign (a joint whose
    range keeps the probe from passing unclipped maps to itself).  When the joints do not mirror one
    to one (two joints would take the same joint's angle: a robot that is not left/right symmetric),
    there is no joint mirror: each joint maps to itself, with its own sign."""
    probe = np.arange(1, robot.n_joints + 1) * PROBE_RAD
    mirrored = robot.mirror(probe)
    perm = np.rint(np.abs(mirrored) / PROBE_RAD).astype(int) - 1
    exact = (perm >= 0) & (perm < robot.n_joints) & np.isclose(np.abs(mirrored), (perm + 1) * PROBE_RAD)
    perm = np.where(exact, perm, np.arange(robot.n_joints))
    sign = np.where(exact & (mirrored < 0), -1.0, 1.0)
    if sorted(perm.tolist()) != list(range(robot.n_joints)):  # not one to one: no joint mirror
        return np.arange(robot.n_joints), np.ones(robot.n_joints)
    return perm, sign


def sensor_geometry(robot: RobotModel) -> tuple[np.ndarray, np.ndarray]:
    """(world centres (n, 3), normals (n, 3)) of the sensors in the default posture."""
    centres, normals, _ = robot.sensor_jacobians(robot.default_posture)
    return centres, normals


def sensor_mirror(robot: RobotModel, geometry: tuple[np.ndarray, np.ndarray] | None = None) -> np.ndarray:
    """sensor_perm: each sensor's mirror image (itself when it has none), found geometrically
    (``geometry``: ``sensor_geometry(robot)``, when already at hand).

    The symmetry plane is the one through the torso normal to the axis along which mirroring the
    sensors in the default posture matches them best; a sensor maps to the sensor whose centre and
    normal are the mirror image of its own within 1 cm.  When the sensors do not mirror one to one
    (two sensors would have the same mirror image: a skin that is not left/right symmetric, a body
    moved), there is no sensor mirror, as there is no joint mirror then (``joint_mirror``): each
    sensor maps to itself, and the robot still opens."""
    centres, normals = sensor_geometry(robot) if geometry is None else geometry
    best = None
    for axis in range(3):
        flip = np.ones(3)
        flip[axis] = -1
        origin = np.median(centres[:, axis])
        mirrored = centres.copy()
        mirrored[:, axis] = 2 * origin - centres[:, axis]
        distance = np.linalg.norm(mirrored[:, None] - centres[None], axis=2)
        facing = (normals * flip) @ normals.T > 0.9
        distance = np.where(facing, distance, np.inf)
        perm = np.argmin(distance, axis=1)
        found = distance[np.arange(len(perm)), perm] < MATCH_TOLERANCE_M
        perm = np.where(found, perm, np.arange(len(perm)))
        score = int(found.sum())
        if best is None or score > best[0]:
            best = (score, perm)
    perm = best[1]
    if sorted(perm.tolist()) != list(range(len(perm))):  # not one to one: no sensor mirror
        return np.arange(len(perm))
    return perm


def sensor_opposite(robot: RobotModel, geometry: tuple[np.ndarray, np.ndarray] | None = None) -> np.ndarray:
    """Each sensor's opposite face (itself when it has none), found geometrically: the sensor of
    the same part whose normal is reversed and whose centre lies across the part from its own
    (within 1 cm, seen along the normal), each the other's (``geometry``: as ``sensor_mirror``)."""
    centres, normals = sensor_geometry(robot) if geometry is None else geometry
    parts = np.array([robot.part_index[s.part] for s in robot.sensors])
    across = centres - np.einsum("ij,ij->i", centres, normals)[:, None] * normals  # seen along the normal
    distance = np.linalg.norm(across[:, None] - across[None], axis=2)
    facing = (normals @ normals.T < -0.9) & (parts[:, None] == parts[None])
    distance = np.where(facing, distance, np.inf)
    nearest = np.argmin(distance, axis=1) if len(distance) else np.zeros(0, dtype=int)
    own = np.arange(robot.n_sensors)
    found = (distance[own, nearest] < MATCH_TOLERANCE_M) & (nearest[nearest] == own)
    return np.where(found, nearest, own)


def sensor_joints(robot: RobotModel) -> np.ndarray:
    """(n_sensors, n_joints) bool: the joints that move each sensor's part."""
    out = np.zeros((robot.n_sensors, robot.n_joints), dtype=bool)
    for k, sensor in enumerate(robot.sensors):
        out[k, robot.joints_moving_part[robot.part_index[sensor.part]]] = True
    return out


def standing_parts(robot: RobotModel, geometry: tuple[np.ndarray, np.ndarray] | None = None) -> list[str]:
    """The parts the robot stands on in its default posture (moved by some joint, with a face
    centre within ``FOOT_HEIGHT_M`` of the lowest of all), e.g. the two feet."""
    centres, _ = sensor_geometry(robot) if geometry is None else geometry
    if not len(centres):
        return []
    lowest = float(centres[:, 2].min())
    out = []
    for part in robot.parts:
        faces = [k for k, s in enumerate(robot.sensors) if s.part == part.name]
        moved = len(robot.joints_moving_part[robot.part_index[part.name]]) > 0
        if faces and moved and float(centres[faces, 2].min()) <= lowest + FOOT_HEIGHT_M:
            out.append(part.name)
    return out


def grounded_push_responses(robot: RobotModel, geometry: tuple[np.ndarray, np.ndarray] | None = None):
    """``robot.push_responses`` where a joint moves the pressed part; on a part no joint moves
    (the model's root), the response with the standing parts held on the floor, shared equally
    between them: a point p of the root moves by -J_f(p) dq when the joints of the chain to foot f
    turn by dq (J_f(p): the Jacobian of p as if fixed to the foot), so the inward push -n gives
    dq = J_f(p)^T n."""
    feet = standing_parts(robot, geometry)
    unmoved = np.array([len(robot.joints_moving_part[robot.part_index[s.part]]) == 0 for s in robot.sensors])
    foot_geoms = [robot.parts[robot.part_index[f]].geom_id for f in feet]

    def push(posture: np.ndarray, sensors) -> np.ndarray:
        sensors = np.asarray(sensors, dtype=np.int64)
        out = robot.push_responses(posture, sensors)
        rows = np.flatnonzero(unmoved[sensors]) if feet else []
        if len(rows):
            centres, normals, _ = robot.sensor_jacobians(posture, sensors[rows])  # of these sensors only
            xpos, xmat = robot.geom_poses(posture)
            for row, centre, normal in zip(rows.tolist(), centres, normals, strict=True):
                for foot, geom in zip(feet, foot_geoms, strict=True):
                    local = xmat[geom].T @ (centre - xpos[geom])
                    out[row] += robot.jacobian(posture, foot, local).T @ normal / len(feet)
        return out

    return push


def robot_options(robot: RobotModel) -> dict:
    """The keyword arguments of ``interpret.methods.make`` that describe ``robot``."""
    perm, sign = joint_mirror(robot)
    geometry = sensor_geometry(robot)  # one kinematics pass for both
    return {"mirror": (sensor_mirror(robot, geometry), perm, sign), "opposite": sensor_opposite(robot, geometry),
            "sensor_joints": sensor_joints(robot), "push_response": grounded_push_responses(robot, geometry)}
