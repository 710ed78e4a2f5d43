"""The simulated robot's sensors as MuJoCo sensors in the MJCF (thesis appendix A), computed in C
during the step and read from ``sensordata``.  Qt-free.

Touch: every sensor face or skin patch is covered by ``touch`` sites ("zones"): thin boxes just
outside the face, ``TOUCH_ZONE_GAP_M`` off it and reaching ``TOUCH_ZONE_GAP_M`` beyond its edges.
MuJoCo's touch sensor adds the normal force of a contact of the part's body when the ray from
the contact point along the force (pointing out of the body) passes through the zone, so a
contact counts on the face it pushes through: for a corner or edge contact, the face whose
normal is closest to the contact normal (the 45 degree split of ``robot.faces.face_facing``).
On a skin robot a face is cut into cells at the midlines between its patches (between all the
part's patches when the face itself has none), and each cell's zone belongs to the patch nearest
to the cell centre (``RobotModel.sensor_at``), so, as before, the whole load on a face goes to its
nearest patch.

IMU: ``accelerometer`` and ``gyro`` on a site at the torso's centre of mass (torso axes),
``framequat`` of that site; ``subtreecom`` and ``subtreelinvel`` of the torso (the whole robot).
"""

from __future__ import annotations

from dataclasses import dataclass
from itertools import pairwise

import mujoco
import numpy as np

from robot.faces import FACES, face_axes
from robot.model import RobotModel
from robot.scenery import PREFIX

TOUCH_ZONE_GAP_M = 0.002
TOUCH_ZONE_DEPTH_M = 0.02
SITE_GROUP = 5  # not drawn by the default visual options (groups 0-2)
IMU_SITE = PREFIX + "imu"
IMU_SENSORS = {  # name -> (type, dimension)
    "accelerometer": (mujoco.mjtSensor.mjSENS_ACCELEROMETER, 3),
    "gyro": (mujoco.mjtSensor.mjSENS_GYRO, 3),
    "framequat": (mujoco.mjtSensor.mjSENS_FRAMEQUAT, 4),
    "subtreecom": (mujoco.mjtSensor.mjSENS_SUBTREECOM, 3),
    "subtreelinvel": (mujoco.mjtSensor.mjSENS_SUBTREELINVEL, 3),
}


@dataclass(frozen=True)
class TouchZone:
    """A rectangle [low, high] (m, along the face's (u, v) axes, part frame) of one face of a part,
    whose contacts count for ``sensor``."""

    sensor: int
    part: int
    face: str
    low: tuple[float, float]
    high: tuple[float, float]


def touch_zones(robot: RobotModel) -> list[TouchZone]:
    """The zones covering every sensing face of ``robot``, in a fixed order."""
    zones = []
    for p, part in enumerate(robot.parts):
        on_part = [k for k, s in enumerate(robot.sensors) if s.part == part.name]
        if not on_part:
            continue
        half = part.half_size_m
        for face in FACES:
            u, v = face_axes(face)
            axis, sign = FACES[face]
            on_face = [k for k in on_part if robot.sensors[k].face == face]
            if robot.sidecar.sensor_kind == "faces":
                if on_face:
                    zones.append(TouchZone(on_face[0], p, face, (-half[u], -half[v]), (half[u], half[v])))
                continue
            centres = np.array([robot.sensors[k].centre_m for k in on_face or on_part])
            edges_u = _cell_edges(centres[:, u], half[u])
            edges_v = _cell_edges(centres[:, v], half[v])
            owner = np.full((len(edges_u) - 1, len(edges_v) - 1), -1)
            for i, (u0, u1) in enumerate(pairwise(edges_u.tolist())):
                for j, (v0, v1) in enumerate(pairwise(edges_v.tolist())):
                    point = np.zeros(3)
                    point[axis], point[u], point[v] = sign * half[axis], (u0 + u1) / 2, (v0 + v1) / 2
                    sensor = robot.sensor_at(part.name, face, point, reach_m=np.inf)
                    owner[i, j] = -1 if sensor is None else sensor
            for (i0, j0), (i1, j1), sensor in _merged_cells(owner):
                zones.append(TouchZone(sensor, p, face, (edges_u[i0], edges_v[j0]), (edges_u[i1], edges_v[j1])))
    return zones


def _merged_cells(owner: np.ndarray) -> list[tuple[tuple[int, int], tuple[int, int], int]]:
    """Rectangles of neighbouring cells with the same sensor (fewer zones, the same coverage):
    ((first u cell, first v cell), (end u, end v), sensor), greedily along v, then along u."""
    free = owner >= 0
    rectangles = []
    for i0, j0 in zip(*np.nonzero(free), strict=True):
        if not free[i0, j0]:
            continue
        sensor = owner[i0, j0]
        j1 = j0 + 1
        while j1 < owner.shape[1] and free[i0, j1] and owner[i0, j1] == sensor:
            j1 += 1
        i1 = i0 + 1
        while i1 < owner.shape[0] and np.all(free[i1, j0:j1] & (owner[i1, j0:j1] == sensor)):
            i1 += 1
        free[i0:i1, j0:j1] = False
        rectangles.append(((int(i0), int(j0)), (int(i1), int(j1)), int(sensor)))
    return rectangles


def _cell_edges(coordinates: np.ndarray, half: float) -> np.ndarray:
    """Cell boundaries along one face axis: the face's edges and the midlines between patches."""
    inside = np.unique(np.clip(coordinates, -half, half))
    middles = (inside[:-1] + inside[1:]) / 2
    return np.concatenate(([-half], middles, [half]))


def add_sensors(spec: mujoco.MjSpec, robot: RobotModel) -> None:
    """Add the touch zones and the IMU/centre-of-mass sensors of ``robot`` to ``spec``."""
    m = robot.mj_model
    for z, zone in enumerate(touch_zones(robot)):
        part = robot.parts[zone.part]
        u, v = face_axes(zone.face)
        axis, sign = FACES[zone.face]
        low, high = np.array(zone.low), np.array(zone.high)
        # reach past the face's edges, so that a contact on an edge is seen by one of its faces
        low[low <= -part.half_size_m[[u, v]] + 1e-12] -= TOUCH_ZONE_GAP_M
        high[high >= part.half_size_m[[u, v]] - 1e-12] += TOUCH_ZONE_GAP_M
        centre, size = np.zeros(3), np.zeros(3)
        centre[[u, v]], size[[u, v]] = (low + high) / 2, (high - low) / 2
        centre[axis] = sign * (part.half_size_m[axis] + TOUCH_ZONE_GAP_M + TOUCH_ZONE_DEPTH_M / 2)
        size[axis] = TOUCH_ZONE_DEPTH_M / 2
        pos = np.zeros(3)
        mujoco.mju_rotVecQuat(pos, centre, m.geom_quat[part.geom_id])
        name = f"{PREFIX}touch{z}"
        _body(spec, part.body, robot).add_site(name=name, type=mujoco.mjtGeom.mjGEOM_BOX, size=size,
                                      pos=pos + m.geom_pos[part.geom_id], quat=m.geom_quat[part.geom_id].copy(),
                                      group=SITE_GROUP, rgba=[0, 0, 0, 0])
        spec.add_sensor(name=name, type=mujoco.mjtSensor.mjSENS_TOUCH, objtype=mujoco.mjtObj.mjOBJ_SITE,
                        objname=name)
    torso = _body(spec, mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_BODY, 1), robot)
    torso.add_site(name=IMU_SITE, pos=m.body_ipos[1].copy(), size=[0.005, 0.005, 0.005], group=SITE_GROUP,
                   rgba=[0, 0, 0, 0])
    for name, (kind, _) in IMU_SENSORS.items():
        on_body = kind in (mujoco.mjtSensor.mjSENS_SUBTREECOM, mujoco.mjtSensor.mjSENS_SUBTREELINVEL)
        spec.add_sensor(name=PREFIX + name, type=kind,
                        objtype=mujoco.mjtObj.mjOBJ_BODY if on_body else mujoco.mjtObj.mjOBJ_SITE,
                        objname=torso.name if on_body else IMU_SITE)


def _body(spec: mujoco.MjSpec, name: str | None, robot: RobotModel) -> mujoco.MjsBody:
    body = spec.body(name) if name else None
    if body is None:
        raise ValueError(f"{robot.model_file}: body {name!r} not found by name; the simulated sensors need the "
                         f"robot's root body and every body with a box part to be named")
    return body


class SensorLayout:
    """Where ``add_sensors``' readings sit in ``sensordata`` of a compiled model."""

    def __init__(self, model: mujoco.MjModel, robot: RobotModel):
        zones = touch_zones(robot)
        self.n_sensors = robot.n_sensors
        self.zone_sensor = np.array([z.sensor for z in zones], dtype=int)
        self.touch_start = self._address(model, f"{PREFIX}touch0", 1) if zones else 0
        if zones and self._address(model, f"{PREFIX}touch{len(zones) - 1}", 1) != self.touch_start + len(zones) - 1:
            raise ValueError(f"{robot.model_file}: the touch sensors are not consecutive in sensordata")
        self.touch_stop = self.touch_start + len(zones)
        # one zone per sensor, in sensor order (a face-sensor robot): the readings need no sums
        self._one_zone_each = np.array_equal(self.zone_sensor, np.arange(self.n_sensors))
        self.slices = {name: slice(a, a + dim) for name, (_, dim) in IMU_SENSORS.items()
                       for a in [self._address(model, PREFIX + name, dim)]}
        accelerometer, gyro = self.slices["accelerometer"], self.slices["gyro"]
        if accelerometer.stop != gyro.start:
            raise ValueError(f"{robot.model_file}: the gyro does not follow the accelerometer in sensordata")
        self.imu_slice = slice(accelerometer.start, gyro.stop)  # (accelerometer, gyro): one copy per step

    @staticmethod
    def _address(model: mujoco.MjModel, name: str, dim: int) -> int:
        sensor = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SENSOR, name)
        if sensor < 0 or model.sensor_dim[sensor] != dim:
            raise ValueError(f"sensor {name!r}: expected in the model with {dim} values (built by add_sensors)")
        return int(model.sensor_adr[sensor])

    def touch_force_n(self, sensordata: np.ndarray) -> np.ndarray:
        """Normal force (N) on each of the robot's touch sensors."""
        if self._one_zone_each:
            return sensordata[self.touch_start:self.touch_stop].copy()
        return np.bincount(self.zone_sensor, weights=sensordata[self.touch_start:self.touch_stop],
                           minlength=self.n_sensors)
