"""Editor view speed: pick a face, touch completion to redrawn view, frame time, start-up, the GUI
cost of one edit on a long motion, and opening a very long motion.

Each figure is printed with a baseline measured in the same process:
- frame time and pick: against one plain MuJoCo render of the same model at the same size;
- touch-to-redraw: against the bare frame it includes;
- start-up to first frame: against showing an empty QMainWindow;
- one edit at 1,000 keyframes (the work every widget does at once; the 3D view only schedules its
  redraw) and opening 10,000 keyframes: against a bare redraw of the view.
Targets: pick < 2 ms, touch-to-redraw < 50 ms, start-up < 3 s, an edit <= 5 ms at 1,000 keyframes,
opening 10,000 keyframes <= 2 s.
"""

from __future__ import annotations

import os
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))
os.environ.setdefault("QT_QPA_PLATFORM", "offscreen")

from sim.gl_backend import choose_gl_backend

choose_gl_backend()

import mujoco  # noqa: E402
import numpy as np  # noqa: E402

from benchmarks.timing import median_ms  # noqa: E402
from robot.model import load_robot  # noqa: E402
from sim.render import Overlays, RobotRenderer  # noqa: E402


def plain_render_ms(robot, width, height, qpos):
    renderer = mujoco.Renderer(robot.mj_model, height, width)
    data = mujoco.MjData(robot.mj_model)
    data.qpos[:] = qpos

    def frame():
        mujoco.mj_kinematics(robot.mj_model, data)
        renderer.update_scene(data)
        renderer.render()

    ms = median_ms(frame)
    renderer.close()
    return ms


def main() -> None:
    robot = load_robot("vision4g")
    qpos = robot.grounded_qpos(robot.default_posture)
    intensities = np.zeros(robot.n_sensors)
    intensities[robot.sensor_index["bodyFront"]] = 0.7
    print(f"MUJOCO_GL={os.environ.get('MUJOCO_GL', '')}")
    for width, height in ((800, 600), (915, 460)):
        renderer = RobotRenderer(robot, width, height)
        ours = median_ms(lambda r=renderer: r.render(qpos, Overlays(intensities=intensities)))
        base = plain_render_ms(robot, width, height, qpos)
        print(f"frame {width}x{height}: {ours:.2f} ms (plain MuJoCo render {base:.2f} ms, ratio {ours / base:.2f})")
        if (width, height) == (800, 600):
            renderer.set_preset("front")
            pick = median_ms(lambda r=renderer, x=width / 2, y=height / 2: r.pick(x, y, qpos), repeat=100)
            print(f"pick a face: {pick:.3f} ms (ratio to a frame {pick / base:.3f}; target < 2 ms)")
        renderer.close()

    from PySide6.QtWidgets import QApplication, QMainWindow

    from app.main_window import MainWindow, make_editor
    from robot.motion import Keyframe, KeyframeMotion
    from robot.motion_io import save_motion
    from robot.touch import TouchPattern

    app = QApplication.instance() or QApplication(sys.argv[:1])
    start = time.perf_counter()
    empty = QMainWindow()
    empty.resize(1280, 800)
    empty.show()
    app.processEvents()
    empty_s = time.perf_counter() - start
    empty.close()

    import tempfile

    from PySide6.QtCore import QSettings

    with tempfile.TemporaryDirectory() as scratch:
        settings = QSettings(f"{scratch}/s.ini", QSettings.Format.IniFormat)
        start = time.perf_counter()
        editor = make_editor(load_robot("vision4g"), settings, Path(scratch))
        window = MainWindow(editor, settings=settings, data_dir=Path(scratch), record_session=False)
        window.show()
        window.view.render_frame()
        app.processEvents()
        startup_s = time.perf_counter() - start
        print(f"start-up to first frame: {startup_s:.2f} s (empty window {empty_s:.3f} s; target < 3 s)")

        touch = np.zeros(robot.n_sensors)
        touch[robot.sensor_index["bodyFront"]] = 0.5
        delta = np.zeros(robot.n_joints)
        delta[robot.joint_index["neck"]] = 0.1
        editor.interpreter.add(touch, editor.context(), delta)
        editor.animate_touches = False
        bare = median_ms(window.view.render_frame)

        def touch_to_redraw():
            editor.apply_touch(TouchPattern(touch, 0.0, 1.0))
            window.view.repaint()  # as the window draws a change: a fast frame (no multisampling)
            editor.undo()

        def touch_to_fine_redraw():
            editor.apply_touch(TouchPattern(touch, 0.0, 1.0))
            window.view.render_frame()  # the multisampled frame the view draws once still
            editor.undo()

        ours = median_ms(touch_to_redraw)
        fine = median_ms(touch_to_fine_redraw)
        print(f"touch completion to redrawn view: {ours:.2f} ms (bare frame {bare:.2f} ms, ratio "
              f"{ours / bare:.2f}; target <= 35 ms); to the multisampled frame drawn once still {fine:.2f} ms")

        rng = np.random.default_rng(0)

        def long_motion(count: int) -> Path:
            keys = [Keyframe(0.1 * k, robot.clamp(robot.default_posture + rng.normal(0, 0.1, robot.n_joints)))
                    for k in range(count)]
            path = Path(scratch) / f"long{count}.json"
            save_motion(KeyframeMotion(robot.joint_names, keys, robot.default_posture.copy(), robot="vision4g"), path)
            return path

        editor.open(long_motion(1000))
        editor.cursor_s = 50.0  # on the 501st keyframe
        app.processEvents()
        angles = iter(np.linspace(-0.5, 0.5, 1000))

        def one_edit():
            editor.set_joint("neck", next(angles))

        edit_ms = median_ms(one_edit)
        app.processEvents()
        print(f"one edit at 1,000 keyframes: {edit_ms:.2f} ms of GUI work (bare redraw {bare:.2f} ms, ratio "
              f"{edit_ms / bare:.2f}; target <= 5 ms)")
        path = long_motion(10_000)
        start = time.perf_counter()
        editor.open(path)
        app.processEvents()
        open_s = time.perf_counter() - start
        print(f"opening 10,000 keyframes: {open_s:.2f} s (bare redraw {bare:.2f} ms, ratio "
              f"{1000 * open_s / bare:.0f}; target <= 2 s)")
        editor.history.set_clean()
        window.close()


if __name__ == "__main__":
    main()
