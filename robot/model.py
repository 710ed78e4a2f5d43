"""RobotModel: one robot description (MJCF or URDF + robot.toml) giving joints, cuboid parts,
touch sensors, the mirror map and kinematics through MuJoCo.  Qt-free.

Any humanoid loads: bodies not made of boxes get a fitted cuboid skin (robot.skin_fit), joints
without position servos get servos (robot.servos), a file without a floor, lights or sky gets the
editor's (robot.scenery), all added to the compiled model only, and groups and mirror pairs the
sidecar does not give are inferred (robot.joint_groups).  A position actuator on a joint is that
joint's servo whatever its name (Menagerie's ``*_act``): it is kept, gains and force range as the
file gives them, and named after its joint in the compiled model, as the simulation finds servos.

Posture convention everywhere: a float array of joint angles in radians, in ``joint_names`` order
(the order of the hinge joints in the model tree).
"""

from __future__ import annotations

import threading
from dataclasses import dataclass, field
from pathlib import Path

import mujoco
import numpy as np

from robot.description import ServoSpec, Sidecar, read_sidecar, validate
from robot.errors import RobotDescriptionError
from robot.faces import FACES, face_extent, face_normal, face_point
from robot.formats.file_fields import shown
from robot.formats.regular_files import check_regular
from robot.joint_groups import infer_layout
from robot.scenery import Scenery, add_scenery, plan_scenery
from robot.servos import ServoPlan, add_servos, name_own_servos, own_servos, plan_servos
from robot.skin_fit import FittedCuboid, add_skin, lowest_z, plan_skin

ROBOTS_DIR = Path(__file__).resolve().parent.parent / "resources" / "robots"


@dataclass(frozen=True)
class Joint:
    """A hinge joint: name, limits (rad), slider group, default angle and MuJoCo addresses."""

    name: str
    index: int
    min_rad: float
    max_rad: float
    group: str
    default_rad: float
    qpos_address: int
    dof_address: int


@dataclass(frozen=True)
class Part:
    """One cuboid of the robot (a box geom): the unit the user touches in the 3D view."""

    name: str
    body: str
    geom_id: int
    body_id: int
    half_size_m: np.ndarray
    fitted: bool = False  # a cuboid fitted around a body's geoms (robot.skin_fit), not a box geom


@dataclass(frozen=True)
class Sensor:
    """A touch sensor: a face of a part, or a patch on one.  Geometry in the part (geom) frame."""

    id: int
    name: str
    part: str
    face: str
    centre_m: np.ndarray
    normal: np.ndarray
    size_m: np.ndarray


def bundled_robots() -> list[str]:
    """Names of the robots shipped in resources/robots/."""
    return sorted(p.name for p in ROBOTS_DIR.iterdir() if (p / "robot.xml").exists())


def resolve_robot_files(spec: str | Path) -> tuple[Path, Path | None]:
    """Map a bundled name, a folder, an MJCF/URDF path to (model file, sidecar or None)."""
    text = str(spec)
    path = Path(text)
    if not path.exists() and "/" not in text and (ROBOTS_DIR / text / "robot.xml").exists():
        path = ROBOTS_DIR / text
    if path.is_dir():
        model_file = next((path / n for n in ("robot.xml", "robot.urdf") if (path / n).exists()), None)
        if model_file is None:
            raise RobotDescriptionError(path, "folder", "expected robot.xml or robot.urdf in it")
        sidecar = path / "robot.toml"
        return model_file, sidecar if sidecar.exists() else None
    if not path.exists():
        raise RobotDescriptionError(
            path, "robot", f"no such file or bundled robot; bundled: {', '.join(bundled_robots())}"
        )
    if path.suffix.lower() not in (".xml", ".urdf", ".mjcf"):
        raise RobotDescriptionError(path, "file", "expected an MJCF (.xml) or URDF (.urdf) file")
    sidecar = path.with_suffix(".toml")
    if not sidecar.exists() and (path.parent / "robot.toml").exists():
        sidecar = path.parent / "robot.toml"
    return path, sidecar if sidecar.exists() else None


def model_name(m: mujoco.MjModel) -> str:
    """The name the file gives its model (``<mujoco model="...">``, a URDF's ``<robot name>``), or
    "" when it gives none (MuJoCo then says "MuJoCo Model")."""
    names = bytes(m.names)  # the model's name comes first in MuJoCo's name buffer
    name = names[:names.index(b"\0")].decode("utf-8", "replace") if b"\0" in names else ""
    return "" if name == UNNAMED_MODEL else name


UNNAMED_MODEL = "MuJoCo Model"


@dataclass(frozen=True)
class ModelAdditions:
    """What loading adds to the user's model in memory (never to the file): fitted cuboid skins,
    position servos, the names of the file's own servos, and a floor, lights and sky."""

    skin: tuple[FittedCuboid, ...] = ()
    servos: tuple[ServoPlan, ...] = ()
    floating: bool = False  # the robot has a free base, so its skin meets the ground
    servo_names: tuple[tuple[int, str], ...] = ()  # (actuator index, its joint's name): the file's servos
    scenery: Scenery = field(default_factory=Scenery)

    def __bool__(self) -> bool:
        return bool(self.skin or self.servos or self.servo_names or self.scenery)

    def apply(self, spec: mujoco.MjSpec) -> None:
        name_own_servos(spec, self.servo_names)
        add_scenery(spec, self.scenery)  # before the skin, which makes the ground meet it
        add_skin(spec, list(self.skin), self.floating)
        add_servos(spec, list(self.servos))


def _hinges(m: mujoco.MjModel) -> list[int]:
    return [j for j in range(m.njnt) if m.jnt_type[j] == mujoco.mjtJoint.mjJNT_HINGE]


def _compile(model_file: Path, additions: ModelAdditions) -> mujoco.MjModel:
    try:
        spec = mujoco.MjSpec.from_file(str(model_file))
        additions.apply(spec)
        return spec.compile()
    except ValueError as exc:
        raise RobotDescriptionError(model_file, "model", str(exc).strip()) from None


def _check_utf8(model_file: Path) -> None:
    """RobotDescriptionError naming the file and the first byte that is not UTF-8 (MuJoCo takes such
    a name, and reading it back would raise a bare UnicodeDecodeError naming neither)."""
    try:
        raw = model_file.read_bytes()
    except OSError as exc:
        raise RobotDescriptionError(model_file, "file", f"cannot be read ({exc.strerror or exc})") from None
    try:
        raw.decode("utf-8")
    except UnicodeDecodeError as exc:
        line = raw.count(b"\n", 0, exc.start) + 1
        raise RobotDescriptionError(model_file, f"byte {exc.start} (line {line})",
                                    f"expected UTF-8 text, found the byte 0x{raw[exc.start]:02x}") from None


def _check_names(m: mujoco.MjModel, model_file: Path) -> None:
    """Every name MuJoCo holds is UTF-8 (a file the model includes is not checked byte by byte)."""
    try:
        bytes(m.names).decode("utf-8")
    except UnicodeDecodeError as exc:
        name = bytes(m.names)[exc.start:].split(b"\0", 1)[0]
        raise RobotDescriptionError(model_file, "model", f"a name is not UTF-8 text: {name!r}") from None


def load_robot(spec: str | Path) -> RobotModel:
    """Load a robot by bundled name (``vision4g``), folder, or model file path."""
    model_file, sidecar_file = resolve_robot_files(spec)
    try:
        check_regular(model_file)  # MuJoCo would wait on a pipe
    except OSError as exc:
        raise RobotDescriptionError(model_file, "file", f"cannot be read ({exc.strerror})") from None
    _check_utf8(model_file)
    raw = _compile(model_file, ModelAdditions())
    _check_names(raw, model_file)
    floating = bool(raw.njnt) and raw.jnt_type[0] == mujoco.mjtJoint.mjJNT_FREE
    named_otherwise = own_servos(raw, _hinges(raw))
    unservoed = [j for j in _hinges(raw) if j not in named_otherwise]
    additions = ModelAdditions(tuple(plan_skin(raw)), tuple(plan_servos(raw, unservoed)), floating,
                               tuple(named_otherwise.values()), plan_scenery(raw, floating))
    mj_model = _compile(model_file, additions) if additions else raw
    return RobotModel(mj_model, read_sidecar(sidecar_file), model_file, additions)


class RobotModel:
    """Joints, parts, sensors, mirror map and kinematics of one robot.

    Kinematic queries use a private ``MjData`` behind a lock, so they are safe from any thread.
    """

    def __init__(self, mj_model: mujoco.MjModel, sidecar: Sidecar, model_file: Path,
                 additions: ModelAdditions | None = None):
        self.mj_model = mj_model
        self.additions = additions or ModelAdditions()
        self.sidecar = sidecar
        self.model_file = model_file
        # robot.xml and a Menagerie-style scene.xml (which includes the robot) take their folder's name
        self.name = model_file.parent.name if model_file.stem in ("robot", "scene") else model_file.stem
        self.model_name = model_name(mj_model)
        self.title = sidecar.title or self.model_name or self.name
        self._data = mujoco.MjData(mj_model)
        self._lock = threading.Lock()

        hinge_ids = _hinges(mj_model)
        if not hinge_ids:
            raise RobotDescriptionError(model_file, "joints", "expected at least one hinge joint")
        names = [mujoco.mj_id2name(mj_model, mujoco.mjtObj.mjOBJ_JOINT, j) or f"joint{j}" for j in hinge_ids]
        limits = {}
        for j, name in zip(hinge_ids, names, strict=True):
            if mj_model.jnt_limited[j]:
                limits[name] = (float(mj_model.jnt_range[j][0]), float(mj_model.jnt_range[j][1]))
            else:
                limits[name] = (-np.pi, np.pi)

        self.parts = self._find_parts()
        validate(sidecar, names, limits, [p.name for p in self.parts])

        default_rad = dict(sidecar.default_posture_rad)
        if not default_rad and mj_model.nkey:  # the model's first keyframe
            default_rad = {n: float(mj_model.key_qpos[0][mj_model.jnt_qposadr[j]])
                           for j, n in zip(hinge_ids, names, strict=True)}
        self.layout = infer_layout(mj_model, hinge_ids, names, mj_model.key_qpos[0] if mj_model.nkey
                                   else mj_model.qpos0)
        self.inferred = [what for what, given in (("groups", sidecar.groups),
                                                  ("mirror", sidecar.mirror_pairs or sidecar.mirror_negate))
                         if not given]
        groups = self.layout.groups if "groups" in self.inferred else sidecar.groups
        group_of = {j: g for g, joints in groups.items() for j in joints}
        self.joints = [
            Joint(
                name=name,
                index=k,
                min_rad=limits[name][0],
                max_rad=limits[name][1],
                group=group_of.get(name, "other"),
                default_rad=float(np.clip(default_rad.get(name, 0.0), *limits[name])),
                qpos_address=int(mj_model.jnt_qposadr[j]),
                dof_address=int(mj_model.jnt_dofadr[j]),
            )
            for k, (j, name) in enumerate(zip(hinge_ids, names, strict=True))
        ]
        self.joint_names = [j.name for j in self.joints]
        self.joint_index = {j.name: j.index for j in self.joints}
        self.lower_rad = np.array([j.min_rad for j in self.joints])
        self.upper_rad = np.array([j.max_rad for j in self.joints])
        self.default_posture = np.array([j.default_rad for j in self.joints])
        self.groups: dict[str, list[str]] = {}
        for joint in self.joints:
            self.groups.setdefault(joint.group, []).append(joint.name)
        self._qpos_index = np.array([j.qpos_address for j in self.joints])
        self._dof_index = np.array([j.dof_address for j in self.joints])

        mirror_negate = sidecar.mirror_negate
        self.mirror_pairs = list(sidecar.mirror_pairs)
        if "mirror" in self.inferred:
            self.mirror_pairs, mirror_negate = list(self.layout.mirror_pairs), self.layout.mirror_negate
        self._mirror_source = np.arange(len(self.joints))
        self._mirror_sign = np.ones(len(self.joints))
        for right, left, sign in self.mirror_pairs:
            r, l_ = self.joint_index[right], self.joint_index[left]
            self._mirror_source[r], self._mirror_source[l_] = l_, r
            self._mirror_sign[r] = self._mirror_sign[l_] = sign
        for name in mirror_negate:
            self._mirror_sign[self.joint_index[name]] = -1

        self.sensors = self._make_sensors()
        self.sensor_index = {s.name: k for k, s in enumerate(self.sensors)}
        self.part_index = {p.name: k for k, p in enumerate(self.parts)}
        self.servos: dict[str, ServoSpec] = dict(sidecar.servos)
        centre_jacobians = [self.jacobian(self.default_posture, p.name, np.zeros(3)) for p in self.parts]
        self.joints_moving_part = [np.flatnonzero(np.linalg.norm(j, axis=0) > 1e-9) for j in centre_jacobians]

    # -- structure -------------------------------------------------------------------------

    @property
    def n_joints(self) -> int:
        return len(self.joints)

    @property
    def n_sensors(self) -> int:
        return len(self.sensors)

    def model_spec(self) -> mujoco.MjSpec:
        """A fresh MjSpec of the user's file with this model's additions (skin, servos) applied:
        what a simulation builds on, so that its parts and actuators match this model.  Keyframes
        are left out: the default posture already holds the first, and a keyframe would no longer
        fit once a simulation welds the base (removes the free joint)."""
        spec = mujoco.MjSpec.from_file(str(self.model_file))
        self.additions.apply(spec)
        for key in list(spec.keys):
            spec.delete(key)
        return spec

    def _find_parts(self) -> list[Part]:
        """Box geoms of bodies made of boxes, and the fitted cuboid of every other body."""
        m = self.mj_model
        skins = {c.geom_name: c.body for c in self.additions.skin}
        parts = []
        for g in range(m.ngeom):
            if m.geom_type[g] != mujoco.mjtGeom.mjGEOM_BOX or m.geom_bodyid[g] == 0:
                continue
            body = mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_BODY, int(m.geom_bodyid[g])) or f"body{m.geom_bodyid[g]}"
            name = mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_GEOM, g) or f"{body}Box{g}"
            if name in skins or body not in skins.values():
                parts.append(Part(name, body, g, int(m.geom_bodyid[g]), np.array(m.geom_size[g], dtype=float),
                                  fitted=name in skins))
        return parts

    def _make_sensors(self) -> list[Sensor]:
        sidecar = self.sidecar
        if sidecar.sensor_kind == "faces":
            return [
                Sensor(
                    id=k,
                    name=f"{part.body if part.fitted else part.name}{face}",
                    part=part.name,
                    face=face,
                    centre_m=face_point(face, part.half_size_m, 0.0, 0.0),
                    normal=face_normal(face),
                    size_m=face_extent(face, part.half_size_m),
                )
                for k, (part, face) in enumerate((p, f) for p in self.parts for f in FACES)
            ]
        by_name = {p.name: p for p in self.parts}
        sensors = []
        for patch in sorted(sidecar.skin, key=lambda s: s.id):
            part = by_name[patch.part]
            size = np.minimum(np.array(sidecar.patch_size_m), face_extent(patch.face, part.half_size_m))
            sensors.append(
                Sensor(
                    id=patch.id,
                    name=patch.name,
                    part=part.name,
                    face=patch.face,
                    centre_m=face_point(patch.face, part.half_size_m, *patch.at),
                    normal=face_normal(patch.face),
                    size_m=size,
                )
            )
        return sensors

    def sensor_at(self, part: str, face: str, point_local: np.ndarray, reach_m: float = 0.02) -> int | None:
        """The sensor pressed by touching ``point_local`` (part frame) on ``face`` of ``part``: the
        face itself on a face-sensor robot, else the nearest skin patch on that part within
        ``reach_m`` of its edge (None where the skin has no sensor)."""
        candidates = [k for k, s in enumerate(self.sensors) if s.part == part]
        on_face = [k for k in candidates if self.sensors[k].face == face]
        if self.sidecar.sensor_kind == "faces":
            return on_face[0] if on_face else None
        best, best_d = None, np.inf
        for k in on_face or candidates:
            sensor = self.sensors[k]
            d = float(np.linalg.norm(np.asarray(point_local) - sensor.centre_m)) - float(sensor.size_m.max()) / 2
            if d < best_d:
                best, best_d = k, d
        return best if best_d <= reach_m else None

    def joint_number(self, joint: str | int) -> int:
        """The index of ``joint``, given by name or by index; a joint this robot lacks is told."""
        if isinstance(joint, str):
            if joint not in self.joint_index:
                raise ValueError(f"joint {joint!r}: expected one of {', '.join(self.joint_names)}")
            return self.joint_index[joint]
        if isinstance(joint, bool) or not isinstance(joint, (int, np.integer)) or not 0 <= joint < self.n_joints:
            raise ValueError(f"joint: expected a joint's name or an index 0 .. {self.n_joints - 1}, "
                             f"found {shown(joint)}")
        return int(joint)

    def clamp(self, posture: np.ndarray) -> np.ndarray:
        """``posture`` clipped to the joint limits."""
        return np.clip(np.asarray(posture, dtype=float), self.lower_rad, self.upper_rad)

    def mirror(self, posture: np.ndarray) -> np.ndarray:
        """The left/right mirror image of ``posture`` (clipped to the limits)."""
        posture = np.asarray(posture, dtype=float)
        return self.clamp(self._mirror_sign * posture[self._mirror_source])

    def mirror_mask(self, mask: np.ndarray) -> np.ndarray:
        """Which joints a mirrored keyframe sets, given which the original sets."""
        return np.asarray(mask, dtype=bool)[self._mirror_source]

    def qpos(self, posture: np.ndarray) -> np.ndarray:
        """Full MuJoCo qpos for ``posture`` with the base at its standing pose."""
        qpos = self.mj_model.qpos0.copy()
        qpos[self._qpos_index] = posture
        return qpos

    def qpos_with_base(self, posture: np.ndarray, base_qpos: np.ndarray) -> np.ndarray:
        """qpos for ``posture`` with the base at ``base_qpos`` (position + quaternion, 7 values)."""
        qpos = self.qpos(posture)
        if self.mj_model.nq - len(self.joints) >= 7:
            qpos[:7] = base_qpos
        return qpos

    def grounded_qpos(self, posture: np.ndarray, base_quat: np.ndarray | None = None) -> np.ndarray:
        """qpos for ``posture`` with the base upright (or turned to ``base_quat``, w x y z) and
        lowered or raised so that the lowest point of its cuboids and collision geoms touches the
        floor (z = 0): how the robot would stand (or lie) in that posture, whatever its size."""
        qpos = self.qpos(posture)
        m = self.mj_model
        if not (m.njnt and m.jnt_type[0] == mujoco.mjtJoint.mjJNT_FREE):
            return qpos
        if base_quat is not None:
            qpos[3:7] = base_quat
        geoms = np.union1d([p.geom_id for p in self.parts],
                           np.flatnonzero((m.geom_bodyid != 0) & ((m.geom_contype | m.geom_conaffinity) != 0)))
        if len(geoms):
            xpos, xmat = self.geom_poses(posture, qpos)
            qpos[2] -= lowest_z(m, geoms.astype(int), xpos, xmat)
        return qpos

    def posture_from_qpos(self, qpos: np.ndarray) -> np.ndarray:
        return np.asarray(qpos)[self._qpos_index].copy()

    @property
    def dof_index(self) -> np.ndarray:
        """MuJoCo dof address of every joint, in posture order."""
        return self._dof_index

    # -- kinematics --------------------------------------------------------------------------

    def geom_poses(self, posture: np.ndarray, qpos: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
        """World positions (ngeom, 3) and rotation matrices (ngeom, 3, 3) of all geoms (at ``qpos``
        when given, else at ``posture`` with the base standing)."""
        with self._lock:
            self._data.qpos[:] = self.qpos(posture) if qpos is None else qpos
            mujoco.mj_kinematics(self.mj_model, self._data)
            return self._data.geom_xpos.copy(), self._data.geom_xmat.reshape(-1, 3, 3).copy()

    def sensor_frames(self, posture: np.ndarray, grounded: bool = False) -> tuple[np.ndarray, np.ndarray]:
        """World centres (n, 3) and outward normals (n, 3) of all sensors at ``posture`` (with the
        base lowered onto the floor as the editor draws it, when ``grounded``)."""
        xpos, xmat = self.geom_poses(posture, self.grounded_qpos(posture) if grounded else None)
        centres = np.empty((self.n_sensors, 3))
        normals = np.empty((self.n_sensors, 3))
        for k, sensor in enumerate(self.sensors):
            geom = self.parts[self.part_index[sensor.part]].geom_id
            centres[k] = xpos[geom] + xmat[geom] @ sensor.centre_m
            normals[k] = xmat[geom] @ sensor.normal
        return centres, normals

    def jacobian(self, posture: np.ndarray, part: str, point_local: np.ndarray) -> np.ndarray:
        """Positional Jacobian (3, n_joints) of a point given in ``part``'s frame, w.r.t. the joints."""
        p = self.parts[self.part_index[part]]
        jacp = np.zeros((3, self.mj_model.nv))
        with self._lock:
            self._data.qpos[:] = self.qpos(posture)
            mujoco.mj_kinematics(self.mj_model, self._data)
            mujoco.mj_comPos(self.mj_model, self._data)
            xmat = self._data.geom_xmat[p.geom_id].reshape(3, 3)
            point = self._data.geom_xpos[p.geom_id] + xmat @ np.asarray(point_local, dtype=float)
            mujoco.mj_jac(self.mj_model, self._data, jacp, None, point, p.body_id)
        return jacp[:, self._dof_index]

    def sensor_jacobians(self, posture: np.ndarray, sensors=None) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """World centres (n, 3), normals (n, 3) and positional Jacobians (n, 3, n_joints) of every
        sensor centre at ``posture`` (or of the sensors indexed by ``sensors``), from one
        kinematics pass."""
        m = self.mj_model
        indices = range(self.n_sensors) if sensors is None else [int(k) for k in sensors]
        centres = np.empty((len(indices), 3))
        normals = np.empty((len(indices), 3))
        jacobians = np.empty((len(indices), 3, self.n_joints))
        jacp = np.zeros((3, m.nv))
        with self._lock:
            self._data.qpos[:] = self.qpos(posture)
            mujoco.mj_kinematics(m, self._data)
            mujoco.mj_comPos(m, self._data)
            for row, k in enumerate(indices):
                sensor = self.sensors[k]
                part = self.parts[self.part_index[sensor.part]]
                xmat = self._data.geom_xmat[part.geom_id].reshape(3, 3)
                centres[row] = self._data.geom_xpos[part.geom_id] + xmat @ sensor.centre_m
                normals[row] = xmat @ sensor.normal
                mujoco.mj_jac(m, self._data, jacp, None, centres[row], part.body_id)
                jacobians[row] = jacp[:, self._dof_index]
        return centres, normals, jacobians

    def push_responses(self, posture: np.ndarray, sensors=None) -> np.ndarray:
        """(len(sensors), n_joints): how the joints of a compliant body would turn per unit inward
        push on each of ``sensors`` (None: all) at ``posture``, J^T (-normal)."""
        _, normals, jacobians = self.sensor_jacobians(posture, sensors)
        return np.einsum("nij,ni->nj", jacobians, -normals)

    def total_mass_kg(self) -> float:
        return float(np.sum(self.mj_model.body_mass))

    def describe(self) -> dict:
        """A plain dict of joints, sensors and parts (what ``main.py info --json`` prints)."""
        return {
            "robot": self.name,
            "model_name": self.model_name,
            "title": self.title,
            "model_file": str(self.model_file),
            "mass_kg": round(self.total_mass_kg(), 3),
            "joints": [
                {"name": j.name, "min_rad": j.min_rad, "max_rad": j.max_rad, "group": j.group,
                 "default_rad": j.default_rad}
                for j in self.joints
            ],
            "groups": self.groups,
            "mirror": [[r, l_, s] for r, l_, s in self.mirror_pairs],
            "mirror_negate": [j.name for j in self.joints if self._mirror_sign[j.index] < 0
                              and self._mirror_source[j.index] == j.index],
            "inferred": list(self.inferred),
            "servos_added": [s.joint for s in self.additions.servos],
            "sensor_kind": self.sidecar.sensor_kind,
            "sensors": [{"id": s.id, "name": s.name, "part": s.part, "face": s.face} for s in self.sensors],
            "parts": [
                {"name": p.name, "body": p.body, "size_m": [round(2 * float(h), 4) for h in p.half_size_m],
                 "fitted": p.fitted}
                for p in self.parts
            ],
        }
