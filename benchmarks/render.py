"""3D view frame time (issue 17): ``RobotRenderer.render`` at 800x600 with the editor's overlays
against a bare MuJoCo scene of the same boxes, in the same process.

Baseline: a plain ``mujoco.Renderer`` of a copy of the same robot model (its floor, lights and
24 boxes; 90 skin patches are extra geoms for M3-Neony), its offscreen buffer the frame's size,
the same camera, ``update_scene`` + ``render``.  Ours: the robot posed at its default posture
with a pressed face, the centre of gravity, the CoM velocity arrow, a red part and a highlighted
part; then with no overlays; then M3-Neony with its whole skin drawn.  The renders alternate for
``ROUNDS`` rounds (the machine is shared) and each figure is the median.
Target: <= 1.2x the bare scene."""

from __future__ import annotations

import copy
import os
import statistics
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from sim.gl_backend import choose_gl_backend

choose_gl_backend()

import mujoco  # noqa: E402
import numpy as np  # noqa: E402

from robot.model import load_robot  # noqa: E402
from sim.render import Overlays, RobotRenderer  # noqa: E402

WIDTH, HEIGHT = 800, 600
ROUNDS = 40


def bare_frame(robot, qpos, camera):
    """A plain MuJoCo renderer of the robot's boxes: the baseline frame function."""
    model = copy.copy(robot.mj_model)
    model.vis.global_.offwidth, model.vis.global_.offheight = WIDTH, HEIGHT
    renderer = mujoco.Renderer(model, HEIGHT, WIDTH)
    data = mujoco.MjData(model)
    data.qpos[:] = qpos

    def frame():
        mujoco.mj_kinematics(model, data)
        renderer.update_scene(data, camera)
        return renderer.render()

    return frame, renderer


def medians_ms(frames: dict) -> dict:
    samples = {name: [] for name in frames}
    for fn in frames.values():
        fn()
    for _ in range(ROUNDS):
        for name, fn in frames.items():
            start = time.perf_counter()
            fn()
            samples[name].append(time.perf_counter() - start)
    return {name: 1000 * statistics.median(v) for name, v in samples.items()}


def main() -> None:
    print(f"MUJOCO_GL={os.environ.get('MUJOCO_GL', '')}, {WIDTH}x{HEIGHT}, load average {os.getloadavg()[0]:.1f}")
    for name in ("vision4g", "neony"):
        robot = load_robot(name)
        qpos = robot.grounded_qpos(robot.default_posture)
        ours = RobotRenderer(robot, WIDTH, HEIGHT)
        bare, bare_renderer = bare_frame(robot, qpos, ours.camera)
        intensities = np.zeros(robot.n_sensors)
        intensities[0] = 0.7
        editor = Overlays(intensities=intensities, com_velocity=np.array([0.05, 0.01, 0.0]),
                          red_parts=frozenset({3}), highlight_part=5)
        frames = {"bare": bare, "overlays": lambda r=ours, q=qpos, o=editor: r.render(q, o),
                  "none": lambda r=ours, q=qpos: r.render(q, Overlays(show_patches=False, show_cog=False))}
        ms = medians_ms(frames)
        base = ms["bare"]
        what = "whole skin, a pressed patch" if robot.sidecar.sensor_kind == "skin" else "a pressed face"
        print(f"{name}: bare scene {base:.1f} ms; ours with overlays ({what}, CoG, velocity, red and highlighted "
              f"parts) {ms['overlays']:.1f} ms, ratio {ms['overlays'] / base:.2f}; ours without overlays "
              f"{ms['none']:.1f} ms, ratio {ms['none'] / base:.2f} (target <= 1.2)")
        ours.close()
        bare_renderer.close()


if __name__ == "__main__":
    main()
