"""What the interpreters may know about the body, as plain numpy arrays (``make(..., **options)``).

Qt-free.  The interpreters themselves never see a RobotModel: the editor calls
``robot_options(robot)`` once and passes the result to ``interpret.methods.make``.

- ``mirror``: (sensor_perm (n,), joint_perm (m,), joint_sign (m,)): the left/right mirror image of
  a touch is ``touch[sensor_perm]``, of a posture or a posture change ``joint_sign * x[joint_perm]``.
- ``sensor_joints``: (n, m) bool, the joints whose rotation moves each sensor's part.
"""

from __future__ import annotations

import numpy as np

from robot.model import RobotModel

MATCH_TOLERANCE_M = 0.01


def joint_mirror(robot: RobotModel) -> tuple[np.ndarray, np.ndarray]:
    """(joint_perm, joint_sign) from the robot's mirror pairs and its negated centre joints."""
    perm = np.arange(robot.n_joints)
    sign = np.ones(robot.n_joints)
    for right, left, pair_sign in robot.mirror_pairs:
        r, left_index = robot.joint_index[right], robot.joint_index[left]
        perm[r], perm[left_index] = left_index, r
        sign[r] = sign[left_index] = pair_sign
    for name in robot.sidecar.mirror_negate:
        sign[robot.joint_index[name]] = -1
    return perm, sign


def sensor_mirror(robot: RobotModel) -> np.ndarray:
    """sensor_perm: each sensor's mirror image (itself when it has none), found geometrically.

    The symmetry plane is the one through the torso normal to the axis along which mirroring the
    sensors in the default posture matches them best; a sensor maps to the sensor whose centre and
    normal are the mirror image of its own within 1 cm."""
    centres, normals, _ = robot.sensor_jacobians(robot.default_posture)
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
    return best[1]


def sensor_joints(robot: RobotModel) -> np.ndarray:
    """(n_sensors, n_joints) bool: the joints that move each sensor's part."""
    out = np.zeros((robot.n_sensors, robot.n_joints), dtype=bool)
    for k, sensor in enumerate(robot.sensors):
        out[k, robot.joints_moving_part[robot.part_index[sensor.part]]] = True
    return out


def robot_options(robot: RobotModel) -> dict:
    """The keyword arguments of ``interpret.methods.make`` that describe ``robot``."""
    perm, sign = joint_mirror(robot)
    return {"mirror": (sensor_mirror(robot), perm, sign), "sensor_joints": sensor_joints(robot)}
