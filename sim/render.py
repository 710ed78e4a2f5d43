"""Offscreen rendering of a robot with MuJoCo: camera presets and moves, face picking, and the
overlays of the touch editor (pressed faces turning yellow, skin patches, the centre of gravity on
the floor, the centre-of-mass velocity arrow, parts drawn red).  Qt-free: frames are numpy RGB.

A floor plane (physically unbounded, drawn as the size the model gives it) is drawn under the
point the camera looks at, moved by whole periods of its texture so its pattern stays where it
is on the ground: a robot that walks for minutes never walks off the drawn floor.

A ``RobotRenderer`` owns a GL context (``sim/offscreen.py``, made at its first frame; picking needs
none): create and draw with it on one thread.
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np

from robot.faces import face_at, face_axes
from robot.model import RobotModel
from sim.offscreen import OffscreenFrames

# name -> (azimuth deg, elevation deg); the robot faces +x.
CAMERA_PRESETS: dict[str, tuple[float, float]] = {
    "front": (180.0, -8.0),
    "back": (0.0, -8.0),
    "left": (-90.0, -8.0),
    "right": (90.0, -8.0),
    "top": (180.0, -89.0),
    "perspective": (145.0, -18.0),
}
DEFAULT_CAMERA = "perspective"
FRAME_MARGIN = 1.15  # camera distance over the distance at which the robot's extent just fits

RED = np.array([0.95, 0.08, 0.05, 1.0], dtype=np.float32)
PATCH = np.array([0.55, 0.75, 0.55, 1.0], dtype=np.float32)
PRESSED_BASE = np.array([1.0, 0.97, 0.6, 1.0], dtype=np.float32)  # a pressed face at low intensity
TOUCH = np.array([1.0, 0.85, 0.05, 1.0], dtype=np.float32)  # fully pressed: a colour no part has
IDENTITY = np.eye(3).reshape(9)
COG = np.array([1.0, 0.55, 0.0, 1.0], dtype=np.float32)
COG_RADIUS_M = 0.012  # the CoG marker: a disc of this radius at the floor, drawn over the robot
COG_MIN_RADIUS_PX = 4.0
COG_OUTLINE_PX = 1.5
VELOCITY = np.array([0.1, 0.3, 1.0, 1.0], dtype=np.float32)
SKIN_OFFSET_M = 0.0008
# A fitted skin (robot.skin_fit: a cuboid around a body that is not made of boxes) is drawn in the
# colours of the view's legend, right side blue and left side orange (the robot faces +x, its right
# is -y), half see-through over the robot's own meshes, whatever colour those are.
SKIN_RIGHT = np.array([64 / 255, 115 / 255, 217 / 255, 0.5], dtype=np.float32)
SKIN_LEFT = np.array([217 / 255, 89 / 255, 64 / 255, 0.5], dtype=np.float32)
SKIN_MIDDLE = np.array([0.82, 0.84, 0.88, 0.5], dtype=np.float32)
SKIN_MIDDLE_FRACTION = 0.04  # of the robot's extent: parts this near the middle plane are neither side
VELOCITY_ARROW_S = 3.0  # the CoM velocity arrow shows where the CoM would be in 3 s


@dataclass(frozen=True)
class Pick:
    """What lies under a screen point: a part (cuboid) index, its face and the hit point."""

    part: int
    face: str
    point_world: np.ndarray
    point_local: np.ndarray


@dataclass
class Overlays:
    """Extra drawing on top of the robot.

    Parameters
    ----------
    intensities : (n_sensors,) touch intensity in [0, 1]; pressed sensors turn yellower (a colour
        neither side of the robot has)
    show_patches : draw every skin patch (robots with a numbered skin)
    show_cog : orange disc at the floor projection of the centre of gravity, drawn over the robot
        (a marker on the floor itself would be hidden by the feet standing around it)
    com_velocity : (3,) m/s, drawn as a blue arrow from the centre of mass; None = off
    red_parts : part indices drawn red (e.g. parts that would collide)
    highlight_part : part index under the mouse, drawn lighter; None = none
    """

    intensities: np.ndarray | None = None
    show_patches: bool = True
    show_cog: bool = True
    com_velocity: np.ndarray | None = None
    red_parts: frozenset[int] = frozenset()
    highlight_part: int | None = None


class RobotRenderer:
    """Renders ``model`` at a qpos into an RGB array of ``width`` x ``height``."""

    def __init__(self, model: RobotModel, width: int = 640, height: int = 480, shadows: bool = False,
                 mj_model: mujoco.MjModel | None = None):
        """``mj_model``: draw this compiled model instead (a simulation's, with its terrain); the
        robot's parts are found in it by name."""
        self.model = model
        m = mj_model if mj_model is not None else model.mj_model
        self.mj_model = m
        if shadows and m.vis.quality.shadowsize == 0:
            m.vis.quality.shadowsize = 2048
        self._shadows = shadows
        self._data = mujoco.MjData(m)
        self._option = mujoco.MjvOption()
        self.camera = mujoco.MjvCamera()
        self.width, self.height = int(width), int(height)
        self._scene = mujoco.MjvScene(m, maxgeom=10000)  # picking needs it, and no GL
        self._frames: OffscreenFrames | None = None  # the GL context: made at the first frame
        part_geoms = [mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_GEOM, p.name) for p in model.parts]
        self._part_geom = np.array(part_geoms)
        self._geom_to_part = {g: k for k, g in enumerate(part_geoms)}
        self._sensor_geom = np.array([part_geoms[model.part_index[s.part]] for s in model.sensors])
        self._sensor_half = np.zeros((model.n_sensors, 3))
        for k, s in enumerate(model.sensors):
            u, v = face_axes(s.face)
            self._sensor_half[k, u] = s.size_m[0] / 2
            self._sensor_half[k, v] = s.size_m[1] / 2
            self._sensor_half[k, 3 - u - v] = 0.0005
        # patch centres in their part's frame, just off the face, and their outward normals
        self._sensor_centre = np.array([s.centre_m + s.normal * SKIN_OFFSET_M for s in model.sensors]).reshape(-1, 3)
        self._sensor_normal = np.array([s.normal for s in model.sensors]).reshape(-1, 3)
        self._skin_colours = self._side_colours()
        self._floors = _floor_periods(m)
        self.set_preset(DEFAULT_CAMERA)

    def _side_colours(self) -> dict[int, np.ndarray]:
        """{geom id: colour} of each fitted skin cuboid, by the side of the robot it is on in the
        default posture (in the frame of the robot's root body)."""
        model, data = self.model, self._data
        fitted = [(k, part) for k, part in enumerate(model.parts) if part.fitted and self._part_geom[k] >= 0]
        if not fitted or self.mj_model.nbody < 2:
            return {}
        if self.mj_model.nq == model.mj_model.nq:  # else (a simulation's welded base) its reference pose
            data.qpos[:] = model.qpos(model.default_posture)
        mujoco.mj_kinematics(self.mj_model, data)
        root = 1  # the robot's root body, the first below the world
        middle = SKIN_MIDDLE_FRACTION * float(model.mj_model.stat.extent)
        colours = {}
        for k, _ in fitted:
            geom = int(self._part_geom[k])
            y = (data.xmat[root].reshape(3, 3).T @ (data.geom_xpos[geom] - data.xpos[root]))[1]
            colours[geom] = SKIN_RIGHT if y < -middle else SKIN_LEFT if y > middle else SKIN_MIDDLE
        return colours

    # -- camera ------------------------------------------------------------------------------

    def set_preset(self, name: str) -> None:
        """Frame the whole robot from a named direction (CAMERA_PRESETS), whatever its size: the
        sphere of the robot model's extent (MuJoCo's ``stat.extent`` around ``stat.center``) fills
        the view's height."""
        azimuth, elevation = CAMERA_PRESETS[name]
        stat = self.model.mj_model.stat
        half_fov = np.radians(self.mj_model.vis.global_.fovy) / 2
        self.camera.type = mujoco.mjtCamera.mjCAMERA_FREE
        self.camera.lookat[:] = stat.center
        self.camera.distance = FRAME_MARGIN * (float(stat.extent) / 2) / np.sin(half_fov)
        self.camera.azimuth = azimuth
        self.camera.elevation = elevation

    def orbit(self, dx_px: float, dy_px: float) -> None:
        self._move(mujoco.mjtMouse.mjMOUSE_ROTATE_V, dx_px, dy_px)

    def pan(self, dx_px: float, dy_px: float) -> None:
        self._move(mujoco.mjtMouse.mjMOUSE_MOVE_V, dx_px, dy_px)

    def zoom(self, steps: float) -> None:
        """Positive steps move closer."""
        self._move(mujoco.mjtMouse.mjMOUSE_ZOOM, 0.0, -0.05 * steps * self.height)

    def _move(self, action: int, dx_px: float, dy_px: float) -> None:
        mujoco.mjv_moveCamera(self.mj_model, action, dx_px / self.height, dy_px / self.height, self.camera)

    def recentre(self) -> None:
        """Look at the robot model's centre again (as the presets frame it), keeping the angle and distance."""
        self.camera.lookat[:] = self.model.mj_model.stat.center

    def follow(self, point_world: np.ndarray) -> None:
        """Keep the camera looking at ``point_world``'s x, y (a robot walking away)."""
        self.camera.lookat[0], self.camera.lookat[1] = float(point_world[0]), float(point_world[1])

    def camera_state(self) -> dict:
        return {"lookat": [float(x) for x in self.camera.lookat], "distance": float(self.camera.distance),
                "azimuth": float(self.camera.azimuth), "elevation": float(self.camera.elevation)}

    def set_camera_state(self, state: dict) -> None:
        self.camera.lookat[:] = state["lookat"]
        self.camera.distance = state["distance"]
        self.camera.azimuth = state["azimuth"]
        self.camera.elevation = state["elevation"]

    # -- frames ------------------------------------------------------------------------------

    def resize(self, width: int, height: int) -> None:
        """The size of the frames drawn from now on (the offscreen buffer follows it at the next
        frame: clearing and resolving a larger one costs time on software GL)."""
        self.width, self.height = max(16, int(width)), max(16, int(height))

    def _update_scene(self) -> mujoco.MjvScene:
        mujoco.mjv_updateScene(self.mj_model, self._data, self._option, None, self.camera,
                               mujoco.mjtCatBit.mjCAT_ALL, self._scene)
        return self._scene

    def render(self, qpos: np.ndarray, overlays: Overlays | None = None, fast: bool = False) -> np.ndarray:
        """RGB frame (height, width, 3) uint8 of the robot at ``qpos``.  ``fast``: without
        multisampling, for frames while something moves (on software GL the multisampled buffer
        is most of a frame's cost); the view draws the multisampled frame once things are still."""
        overlays = overlays or Overlays()
        m = self.mj_model
        self._data.qpos[:] = qpos
        mujoco.mj_kinematics(m, self._data)
        mujoco.mj_comPos(m, self._data)
        scene = self._update_scene()
        scene.flags[mujoco.mjtRndFlag.mjRND_SHADOW] = int(self._shadows)
        self._follow_floor(scene)
        self._tint_parts(scene, overlays)
        self._add_skin(scene, overlays)
        self._add_com_velocity(scene, overlays)
        if self._frames is None:
            self._frames = OffscreenFrames(m)
        frame = self._frames.draw(scene, self.width, self.height, multisample=not fast)
        if overlays.show_cog:
            frame = self._draw_cog(frame)
        return frame

    def _follow_floor(self, scene: mujoco.MjvScene) -> None:
        """Move the drawn floor planes under the camera's look-at point by whole texture periods."""
        if not self._floors:
            return
        for i in range(scene.ngeom):
            geom = scene.geoms[i]
            period = self._floors.get(geom.objid) if geom.objtype == mujoco.mjtObj.mjOBJ_GEOM else None
            if period is None:
                continue
            home = self._data.geom_xpos[geom.objid, :2]
            geom.pos[:2] = home + np.round((np.asarray(self.camera.lookat[:2]) - home) / period) * period

    def _tint_parts(self, scene: mujoco.MjvScene, overlays: Overlays) -> None:
        if not overlays.red_parts and overlays.highlight_part is None and not self._skin_colours:
            return
        skin = self._skin_colours
        red_geoms = {int(self._part_geom[p]) for p in overlays.red_parts}
        hover = None if overlays.highlight_part is None else int(self._part_geom[overlays.highlight_part])
        for i in range(scene.ngeom):
            geom = scene.geoms[i]
            if geom.objtype != mujoco.mjtObj.mjOBJ_GEOM:
                continue
            if geom.objid in skin:
                geom.rgba[:] = skin[geom.objid]
            if geom.objid in red_geoms:
                geom.rgba[:] = RED
            elif geom.objid == hover:
                geom.rgba[:3] = 0.5 + 0.5 * np.asarray(geom.rgba[:3])

    def _add_geom(self, scene, kind, size, pos, mat, rgba) -> mujoco.MjvGeom | None:
        if scene.ngeom >= scene.maxgeom:
            return None
        geom = scene.geoms[scene.ngeom]
        mujoco.mjv_initGeom(geom, kind, size, pos, mat, rgba)
        geom.category = mujoco.mjtCatBit.mjCAT_DECOR
        scene.ngeom += 1
        return geom

    def _add_skin(self, scene: mujoco.MjvScene, overlays: Overlays) -> None:
        """One thin box per drawn sensor: every patch of a skin, else the pressed faces; their
        poses and colours are computed for all of them at once, and those facing away from the
        camera (hidden behind their own part) are left out: each box is a draw call."""
        model = self.model
        intensities = overlays.intensities
        draw_all = overlays.show_patches and model.sidecar.sensor_kind == "skin"
        if intensities is None and not draw_all:
            return
        pressed = np.zeros(model.n_sensors) if intensities is None else np.clip(intensities, 0, 1)
        drawn = np.arange(model.n_sensors) if draw_all else np.flatnonzero(pressed > 0)
        if not len(drawn):
            return
        geoms = self._sensor_geom[drawn]
        rotations = self._data.geom_xmat[geoms].reshape(-1, 3, 3)
        centres = self._data.geom_xpos[geoms] + np.einsum("kij,kj->ki", rotations, self._sensor_centre[drawn])
        normals = np.einsum("kij,kj->ki", rotations, self._sensor_normal[drawn])
        facing = np.einsum("ki,ki->k", normals, self._camera_frame()[0] - centres) > 0
        drawn, rotations, centres = drawn[facing], rotations[facing], centres[facing]
        level = pressed[drawn, None]
        base = PATCH if draw_all else PRESSED_BASE
        colours = ((1 - level) * base + level * TOUCH).astype(np.float32)
        colours[:, 3] = 1.0
        mats = rotations.reshape(-1, 9)
        box = mujoco.mjtGeom.mjGEOM_BOX
        for k in range(len(drawn)):
            if self._add_geom(scene, box, self._sensor_half[drawn[k]], centres[k], mats[k], colours[k]) is None:
                break

    def _draw_cog(self, frame: np.ndarray) -> np.ndarray:
        """The CoG's floor projection as an orange disc with a dark rim, painted on the frame."""
        com = self._data.subtree_com[1] if self.mj_model.nbody > 1 else np.zeros(3)
        point = np.array([com[0], com[1], 0.0])
        eye, forward, _, _, scale = self._camera_frame()
        depth = float((point - eye) @ forward)
        if depth <= 1e-6:
            return frame
        x, y = self.project(point)
        radius = max(COG_MIN_RADIUS_PX, scale * COG_RADIUS_M / depth)
        outer = radius + COG_OUTLINE_PX
        height, width = frame.shape[:2]
        x0, x1 = max(0, int(x - outer)), min(width, int(x + outer) + 2)
        y0, y1 = max(0, int(y - outer)), min(height, int(y + outer) + 2)
        if x0 >= x1 or y0 >= y1:
            return frame
        if not frame.flags.writeable:
            frame = frame.copy()
        rows, columns = np.ogrid[y0:y1, x0:x1]
        distance = np.hypot(columns + 0.5 - x, rows + 0.5 - y)
        patch = frame[y0:y1, x0:x1]
        patch[distance <= outer] = (40, 25, 0)
        patch[distance <= radius] = np.round(COG[:3] * 255).astype(np.uint8)
        return frame

    def _add_com_velocity(self, scene: mujoco.MjvScene, overlays: Overlays) -> None:
        com = self._data.subtree_com[1] if self.mj_model.nbody > 1 else np.zeros(3)
        if overlays.com_velocity is not None and np.linalg.norm(overlays.com_velocity) > 1e-4:
            geom = self._add_geom(scene, mujoco.mjtGeom.mjGEOM_ARROW, np.array([0.01, 0.01, 0.1]), com, IDENTITY,
                                  VELOCITY)
            if geom is not None:
                tip = com + VELOCITY_ARROW_S * np.asarray(overlays.com_velocity, float)
                mujoco.mjv_connector(geom, mujoco.mjtGeom.mjGEOM_ARROW, 0.008, com, tip)

    # -- picking -----------------------------------------------------------------------------

    def pick(self, x_px: float, y_px: float, qpos: np.ndarray) -> Pick | None:
        """The part and face under pixel (x_px, y_px) (origin top-left) at ``qpos``, or None."""
        m = self.mj_model
        self._data.qpos[:] = qpos
        mujoco.mj_kinematics(m, self._data)
        scene = self._update_scene()
        point = np.zeros(3)
        geom_id = np.array([-1], dtype=np.int32)
        flex_id = np.array([-1], dtype=np.int32)
        skin_id = np.array([-1], dtype=np.int32)
        mujoco.mjv_select(m, self._data, self._option, self.width / self.height, x_px / self.width,
                          (self.height - y_px) / self.height, scene, point, geom_id,
                          flex_id, skin_id)
        part = self._geom_to_part.get(int(geom_id[0]))
        if part is None:
            return None
        geom = int(geom_id[0])
        rotation = self._data.geom_xmat[geom].reshape(3, 3)
        local = rotation.T @ (point - self._data.geom_xpos[geom])
        face = face_at(local, self.model.parts[part].half_size_m)
        return Pick(part, face, point.copy(), local)

    def _camera_frame(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, float]:
        cam = self.camera
        az, el = np.radians(cam.azimuth), np.radians(cam.elevation)
        forward = np.array([np.cos(el) * np.cos(az), np.cos(el) * np.sin(az), np.sin(el)])
        eye = np.asarray(cam.lookat) - cam.distance * forward
        right = np.cross(forward, [0, 0, 1.0])
        right /= np.linalg.norm(right)
        up = np.cross(right, forward)
        scale = (self.height / 2) / np.tan(np.radians(self.mj_model.vis.global_.fovy) / 2)
        return eye, forward, right, up, scale

    def ray(self, x_px: float, y_px: float) -> tuple[np.ndarray, np.ndarray]:
        """(camera position, unit direction) of the ray through pixel (x_px, y_px)."""
        eye, forward, right, up, scale = self._camera_frame()
        direction = forward + ((x_px - self.width / 2) * right - (y_px - self.height / 2) * up) / scale
        return eye, direction / np.linalg.norm(direction)

    def forward_axis(self) -> np.ndarray:
        return self._camera_frame()[1]

    def project(self, point_world: np.ndarray) -> tuple[float, float]:
        """Screen pixel (x, y), origin top-left, of a world point with the current camera."""
        eye, forward, right, up, scale = self._camera_frame()
        rel = np.asarray(point_world) - eye
        depth = rel @ forward
        return (self.width / 2 + scale * (rel @ right) / depth, self.height / 2 - scale * (rel @ up) / depth)

    def close(self) -> None:
        """Free the GL context (on the thread that drew with it); a later frame makes a new one."""
        if self._frames is not None:
            self._frames.close()
            self._frames = None


def _floor_periods(m: mujoco.MjModel) -> dict[int, np.ndarray]:
    """The drawn planes of a bounded size lying flat (the floor): geom id -> the period (x, y, m)
    of its texture on the ground (its whole size without a texture)."""
    out = {}
    for g in np.flatnonzero(m.geom_type == mujoco.mjtGeom.mjGEOM_PLANE).tolist():
        size = m.geom_size[g, :2]
        _, x, y, _ = m.geom_quat[g]
        if np.any(size <= 0) or m.geom_bodyid[g] != 0 or 1 - 2 * (x * x + y * y) < 0.999:
            continue  # unbounded as drawn already, or not lying flat on the world
        period = 2 * size
        material = int(m.geom_matid[g])
        if material >= 0 and int(m.mat_texid[material].max()) >= 0:
            repeat = np.maximum(m.mat_texrepeat[material], 1e-9)
            period = 1.0 / repeat if m.mat_texuniform[material] else 2 * size / repeat
        out[g] = np.asarray(period, dtype=float)
    return out
