"""3D view frame time (issue 17): ``RobotRenderer.render`` at 800x600 with the editor's overlays
against a bare MuJoCo scene of the same boxes, in the same process.

Baseline: a plain ``mujoco.Renderer`` of a copy of the same robot model (its floor, lights and
24 boxes; 90 skin patches are extra geoms for M3-Neony), its offscreen buffer the frame's size,
the same camera, ``update_scene`` + ``render``.  Ours: the robot posed at its default posture
with a pressed face, the centre of gravity, the CoM velocity arrow, a red part and a highlighted
part; then with no overlays; then M3-Neony with its whole skin drawn.  The renders alternate for
``ROUNDS`` rounds (the machine is shared) and each figure is the best round (the least
disturbed; RENDER_ROUNDS sets how many).  For scale, also a scene of only the robot's boxes (no
floor, sky or extra lights), each box a static geom where the posture puts it.  For a robot with a
skin, also the bare scene with every patch a box geom of its part: plain MuJoCo drawing the same
boxes as the view with its whole skin (the skin's own baseline).
While something moves (playing, dragging, touching) the view draws fast frames, without
multisampling, and the multisampled frame once things are still; both are printed.
Target: <= 1.2x the bare scene."""

from __future__ import annotations

import copy
import os
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from sim.gl_backend import choose_gl_backend

choose_gl_backend()

import mujoco  # noqa: E402
import numpy as np  # noqa: E402

from robot.model import load_robot  # noqa: E402
from sim.render import PATCH, Overlays, RobotRenderer  # noqa: E402

WIDTH, HEIGHT = 800, 600
ROUNDS = int(os.environ.get("RENDER_ROUNDS", "30"))


def plain_frame(model: mujoco.MjModel, qpos: np.ndarray | None, camera):
    """(a frame function drawing ``model`` at ``qpos`` with a plain ``mujoco.Renderer``, the renderer)."""
    model.vis.global_.offwidth, model.vis.global_.offheight = WIDTH, HEIGHT
    renderer = mujoco.Renderer(model, HEIGHT, WIDTH)
    data = mujoco.MjData(model)
    if qpos is not None:
        data.qpos[:] = qpos

    def frame():
        mujoco.mj_kinematics(model, data)
        renderer.update_scene(data, camera)
        return renderer.render()

    return frame, renderer


def bare_frame(robot, qpos, camera):
    """A plain MuJoCo renderer of the robot's boxes: the baseline frame function."""
    return plain_frame(copy.copy(robot.mj_model), qpos, camera)


def boxes_only_frame(robot, qpos, camera):
    """Only the robot's boxes, posed, in an otherwise empty MuJoCo scene."""
    xpos, xmat = robot.geom_poses(robot.posture_from_qpos(qpos), qpos)
    spec = mujoco.MjSpec()
    for part in robot.parts:
        quat = np.zeros(4)
        mujoco.mju_mat2Quat(quat, xmat[part.geom_id].reshape(9))
        spec.worldbody.add_geom(type=mujoco.mjtGeom.mjGEOM_BOX, size=part.half_size_m, pos=xpos[part.geom_id],
                                quat=quat, rgba=robot.mj_model.geom_rgba[part.geom_id])
    return plain_frame(spec.compile(), None, camera)


def bare_skin_frame(robot, qpos, camera, ours: RobotRenderer):
    """The bare scene with every skin patch a box geom of its part's body, where and as large as
    the view draws it: plain MuJoCo drawing the same boxes as the view with its whole skin."""
    spec = robot.model_spec()
    m = robot.mj_model
    for k, sensor in enumerate(robot.sensors):
        geom = robot.parts[robot.part_index[sensor.part]].geom_id
        rotation = np.zeros(9)
        mujoco.mju_quat2Mat(rotation, m.geom_quat[geom])
        body = spec.body(mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_BODY, int(m.geom_bodyid[geom])))
        body.add_geom(type=mujoco.mjtGeom.mjGEOM_BOX, size=ours._sensor_half[k], quat=m.geom_quat[geom],
                      pos=m.geom_pos[geom] + rotation.reshape(3, 3) @ ours._sensor_centre[k], rgba=PATCH,
                      contype=0, conaffinity=0)
    return plain_frame(spec.compile(), qpos, camera)


def best_ms(frames: dict) -> tuple[dict, dict]:
    """Best (wall ms, CPU ms of the whole process, GL threads included) per frame function."""
    wall = {name: [] for name in frames}
    cpu = {name: [] for name in frames}
    for fn in frames.values():
        fn()
    for _ in range(ROUNDS):
        for name, fn in frames.items():
            start, start_cpu = time.perf_counter(), time.process_time()
            fn()
            wall[name].append(time.perf_counter() - start)
            cpu[name].append(time.process_time() - start_cpu)
    return ({name: 1000 * min(v) for name, v in wall.items()}, {name: 1000 * min(v) for name, v in cpu.items()})


def main() -> None:
    print(f"MUJOCO_GL={os.environ.get('MUJOCO_GL', '')}, {WIDTH}x{HEIGHT}, load average {os.getloadavg()[0]:.1f}")
    for name in ("vision4g", "neony"):
        robot = load_robot(name)
        qpos = robot.grounded_qpos(robot.default_posture)
        ours = RobotRenderer(robot, WIDTH, HEIGHT)
        bare, bare_renderer = bare_frame(robot, qpos, ours.camera)
        boxes, boxes_renderer = boxes_only_frame(robot, qpos, ours.camera)
        intensities = np.zeros(robot.n_sensors)
        intensities[0] = 0.7
        editor = Overlays(intensities=intensities, com_velocity=np.array([0.05, 0.01, 0.0]),
                          red_parts=frozenset({3}), highlight_part=5)
        frames = {"bare": bare, "boxes": boxes, "overlays": lambda r=ours, q=qpos, o=editor: r.render(q, o),
                  "none": lambda r=ours, q=qpos: r.render(q, Overlays(show_patches=False, show_cog=False)),
                  "fast": lambda r=ours, q=qpos, o=editor: r.render(q, o, fast=True)}
        skin = robot.sidecar.sensor_kind == "skin"
        if skin:
            frames["bare skin"], skin_renderer = bare_skin_frame(robot, qpos, ours.camera, ours)
        ms, cpu = best_ms(frames)
        base = ms["bare"]
        what = "whole skin, a pressed patch" if robot.sidecar.sensor_kind == "skin" else "a pressed face"
        print(f"{name}: bare scene {base:.1f} ms; ours with overlays ({what}, CoG, velocity, red and highlighted "
              f"parts) {ms['overlays']:.1f} ms, ratio {ms['overlays'] / base:.2f}; ours without overlays "
              f"{ms['none']:.1f} ms, ratio {ms['none'] / base:.2f} (target <= 1.2); only the boxes "
              f"{ms['boxes']:.1f} ms, ratio of the bare scene to it {base / ms['boxes']:.2f}")
        print(f"  while something moves the view draws fast frames (no multisampling; the multisampled one "
              f"follows once still): with overlays {ms['fast']:.1f} ms, ratio {ms['fast'] / base:.2f} to the bare "
              f"scene, {ms['fast'] / ms['boxes']:.2f} to only the boxes (target <= 1.2)")
        print(f"  CPU ms per frame (GL threads included): bare {cpu['bare']:.1f}, with overlays {cpu['overlays']:.1f} "
              f"(ratio {cpu['overlays'] / cpu['bare']:.2f}), without {cpu['none']:.1f} (ratio "
              f"{cpu['none'] / cpu['bare']:.2f}), only the boxes {cpu['boxes']:.1f}")
        if skin:
            print(f"  the same boxes as ours with its whole skin, drawn by plain MuJoCo (every patch a box geom): "
                  f"{ms['bare skin']:.1f} ms; ours with overlays {ms['overlays']:.1f} ms, ratio "
                  f"{ms['overlays'] / ms['bare skin']:.2f} (target <= 1.2); fast frames ratio "
                  f"{ms['fast'] / ms['bare skin']:.2f}")
            skin_renderer.close()
        for renderer in (ours, bare_renderer, boxes_renderer):
            renderer.close()


if __name__ == "__main__":
    main()
