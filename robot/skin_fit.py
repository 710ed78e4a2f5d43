"""A touch skin for any robot: one cuboid fitted around each body whose geoms are not all boxes.

The thesis approximates every link by a cuboid.  A body made of boxes keeps its boxes as the
touchable parts; any other body (capsules, spheres, cylinders, ellipsoids, meshes, or a mix) gets
the oriented bounding box of all its geoms, added to the compiled model as a massless,
translucent box geom named ``<body>_skin``.  Its six faces are the sensors ``<body><Face>``.

On a free-floating robot the skin box meets the ground (the world's planes and height fields)
but not the robot itself,
so the simulation's contact forces land on its faces while the robot's own geoms keep their
physics and self-collisions.  It stands ``SKIN_PAD_M`` off its geoms, so that a ray or the
ground meets it first.  Qt-free.
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass

import mujoco
import numpy as np

SKIN_SUFFIX = "_skin"
SKIN_PAD_M = 0.002  # the skin stands off its geoms, so rays and the ground meet it first
SKIN_RGBA = (0.55, 0.7, 0.95, 0.18)  # drawn faintly, so the user sees the faces to press
SKIN_CONTYPE = 2  # a bit the robot's geoms do not listen to ...
GROUND_CONAFFINITY_BIT = 2  # ... and the ground is given, so skins touch only the ground
_GEOM = mujoco.mjtGeom
_SUPPORTED = {int(t) for t in (_GEOM.mjGEOM_SPHERE, _GEOM.mjGEOM_CAPSULE, _GEOM.mjGEOM_CYLINDER,
                                _GEOM.mjGEOM_ELLIPSOID, _GEOM.mjGEOM_BOX, _GEOM.mjGEOM_MESH)}
_GROUND = (_GEOM.mjGEOM_PLANE, _GEOM.mjGEOM_HFIELD)


@dataclass(frozen=True)
class FittedCuboid:
    """The cuboid around one body's geoms, in the body frame."""

    body: str
    body_id: int
    pos_m: np.ndarray
    quat: np.ndarray  # w, x, y, z
    half_size_m: np.ndarray

    @property
    def geom_name(self) -> str:
        return self.body + SKIN_SUFFIX


def geom_support(m: mujoco.MjModel, geom: int, local: np.ndarray) -> np.ndarray:
    """How far geom ``geom`` reaches from its centre along each unit direction (k, 3) of its own
    frame."""
    size = m.geom_size[geom]
    kind = m.geom_type[geom]
    if kind == _GEOM.mjGEOM_SPHERE:
        return np.full(len(local), size[0])
    if kind == _GEOM.mjGEOM_CAPSULE:
        return size[1] * np.abs(local[:, 2]) + size[0]
    if kind == _GEOM.mjGEOM_CYLINDER:
        return size[1] * np.abs(local[:, 2]) + size[0] * np.sqrt(np.clip(1 - local[:, 2] ** 2, 0, 1))
    if kind == _GEOM.mjGEOM_ELLIPSOID:
        return np.linalg.norm(local * size, axis=1)
    if kind == _GEOM.mjGEOM_BOX:
        return np.abs(local) @ size
    if kind == _GEOM.mjGEOM_MESH:
        mesh = int(m.geom_dataid[geom])
        start, count = int(m.mesh_vertadr[mesh]), int(m.mesh_vertnum[mesh])
        return (local @ m.mesh_vert[start:start + count].T).max(axis=1)
    return np.full(len(local), float(m.geom_rbound[geom]))  # any other kind: its bounding sphere


def geom_reach(m: mujoco.MjModel, geom: int, directions: np.ndarray) -> np.ndarray:
    """How far geom ``geom`` reaches along each unit direction (k, 3) of its body frame."""
    rotation = np.zeros(9)
    mujoco.mju_quat2Mat(rotation, m.geom_quat[geom])
    return directions @ m.geom_pos[geom] + geom_support(m, geom, directions @ rotation.reshape(3, 3))


def lowest_z(m: mujoco.MjModel, geoms: np.ndarray, xpos: np.ndarray, xmat: np.ndarray) -> float:
    """The lowest world z reached by ``geoms`` placed at ``xpos`` (ngeom, 3), ``xmat`` (ngeom, 3, 3)."""
    down = np.array([[0.0, 0.0, -1.0]])
    return min(float(xpos[g, 2] - geom_support(m, g, down @ xmat[g])[0]) for g in geoms)


def _align_to_body_axes(frame: np.ndarray) -> np.ndarray:
    """The same box frame (columns = axes) with its axes permuted and flipped to lie closest to
    the body's x, y, z, so that a fitted cuboid's Front faces the body's front."""
    best, best_score = frame, -np.inf
    for order in itertools.permutations(range(3)):
        candidate = frame[:, order]
        score = float(np.sum(np.abs(np.diag(candidate))))
        if score > best_score:
            best, best_score = candidate, score
    best = best * np.where(np.diag(best) < 0, -1.0, 1.0)
    if np.linalg.det(best) < 0:
        weakest = int(np.argmin(np.abs(np.diag(best))))
        best[:, weakest] *= -1
    return best


def fit_cuboid(m: mujoco.MjModel, geoms: list[int]) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(centre, rotation (3, 3), half sizes) of the smallest-volume box around ``geoms`` among
    those aligned with the body frame or with one of the geoms' own frames (body frame)."""
    frames = [np.eye(3)]
    for g in geoms:
        rotation = np.zeros(9)
        mujoco.mju_quat2Mat(rotation, m.geom_quat[g])
        frames.append(_align_to_body_axes(rotation.reshape(3, 3)))
    best = None
    for frame in frames:
        directions = np.concatenate((frame.T, -frame.T))  # +x, +y, +z, -x, -y, -z of the box
        reach = np.max([geom_reach(m, g, directions) for g in geoms], axis=0)
        upper, lower = reach[:3], -reach[3:]
        half = (upper - lower) / 2 + SKIN_PAD_M
        volume = float(np.prod(half))
        if best is None or volume < 0.99 * best[0]:
            best = (volume, frame @ ((upper + lower) / 2), frame, half)
    _, centre, frame, half = best
    return centre, frame, half


def plan_skin(m: mujoco.MjModel) -> list[FittedCuboid]:
    """The cuboids to add: one per body (not the world) with a geom that is not a box."""
    by_body: dict[int, list[int]] = {}
    for g in range(m.ngeom):
        if m.geom_bodyid[g] != 0 and int(m.geom_type[g]) in _SUPPORTED:
            by_body.setdefault(int(m.geom_bodyid[g]), []).append(g)
    cuboids = []
    for body, geoms in by_body.items():
        if all(m.geom_type[g] == _GEOM.mjGEOM_BOX for g in geoms):
            continue
        centre, frame, half = fit_cuboid(m, geoms)
        quat = np.zeros(4)
        mujoco.mju_mat2Quat(quat, frame.reshape(9))
        name = mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_BODY, body) or f"body{body}"
        cuboids.append(FittedCuboid(name, body, centre, quat, half))
    return cuboids


def add_skin(spec: mujoco.MjSpec, cuboids: list[FittedCuboid], meets_ground: bool) -> None:
    """Add the fitted cuboids to ``spec`` as box geoms that touch only the ground, or nothing
    (``meets_ground`` False: a robot fixed to the world, whose base would rub on the floor)."""
    if not cuboids:
        return
    if meets_ground:
        for geom in spec.worldbody.geoms:
            if geom.type in _GROUND and (geom.contype or geom.conaffinity):
                geom.conaffinity = geom.conaffinity | GROUND_CONAFFINITY_BIT
    for cuboid in cuboids:
        body = spec.body(cuboid.body) or spec.bodies[cuboid.body_id]  # an unnamed body: by its index
        body.add_geom(
            name=cuboid.geom_name, type=_GEOM.mjGEOM_BOX, size=list(cuboid.half_size_m),
            pos=list(cuboid.pos_m), quat=list(cuboid.quat), rgba=list(SKIN_RGBA),
            # contype is never 0: a geom with no contact bits is "visual", which URDF loading discards
            contype=SKIN_CONTYPE, conaffinity=0, density=0.0, mass=0.0, group=0,
        )
