"""Editor view speed: pick a face, touch completion to redrawn view, frame time, start-up, the GUI
cost of one edit on a long motion, and opening a very long motion.

Each figure is printed with a baseline measured in the same process:
- frame time and pick: against one plain MuJoCo render of the same model, the same size (an
  offscreen buffer of the frame's size, as ours has), the same camera and scene flags (no
  shadows), multisampled as ours; ours adds the overlays (skin patches, tints, the CoG marker);
- touch-to-redraw: against the bare frame it includes;
- start-up to first frame: against showing an empty QMainWindow;
- the longest stall of the GUI thread while the window is resized and the robot clicked after
  each resize: against the view's bare frame;
- one edit at 1,000 keyframes (the work every widget does at once; the 3D view only schedules its
  redraw) and opening 10,000 keyframes: against a bare redraw of the view.
Targets: pick < 2 ms, touch-to-redraw < 50 ms, start-up < 3 s, a GUI stall <= 50 ms, an edit <= 5 ms at 1,000 keyframes,
opening 10,000 keyframes <= 2 s.

    .venv/bin/python benchmarks/editor_view.py [--rows] [--quick]
"""

from __future__ import annotations

import argparse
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

from benchmarks.rows import Row, emit  # noqa: E402
from benchmarks.timing import median_ms  # noqa: E402
from robot.model import load_robot  # noqa: E402
from sim.render import Overlays, RobotRenderer  # noqa: E402


def plain_render_ms(robot, width, height, qpos, camera, repeat):
    """A bare MuJoCo frame of ``robot`` at ``qpos``: a buffer of the frame's size, ``camera``, no shadows."""
    model = robot.mj_model
    size = model.vis.global_
    previous = int(size.offwidth), int(size.offheight)
    size.offwidth, size.offheight = width, height
    try:
        renderer = mujoco.Renderer(model, height, width)
    finally:
        size.offwidth, size.offheight = previous
    data = mujoco.MjData(model)
    data.qpos[:] = qpos

    def frame():
        mujoco.mj_kinematics(model, data)
        renderer.update_scene(data, camera)
        renderer.scene.flags[mujoco.mjtRndFlag.mjRND_SHADOW] = 0
        renderer.render()

    ms = median_ms(frame, repeat)
    renderer.close()
    return ms


def face_pixel(robot, renderer, qpos, sensor: str) -> tuple[float, float]:
    """The pixel of ``sensor``'s face centre at ``qpos`` in ``renderer``'s view (a pick that hits)."""
    face = robot.sensors[robot.sensor_index[sensor]]
    data = mujoco.MjData(robot.mj_model)
    data.qpos[:] = qpos
    mujoco.mj_kinematics(robot.mj_model, data)
    geom = mujoco.mj_name2id(robot.mj_model, mujoco.mjtObj.mjOBJ_GEOM, face.part)
    centre = data.geom_xpos[geom] + data.geom_xmat[geom].reshape(3, 3) @ np.asarray(face.centre_m)
    return renderer.project(centre)


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--rows", action="store_true", help="also print each row as ROW {json} (run_all.py)")
    parser.add_argument("--quick", action="store_true", help="fewer repeats, 2,000 keyframes instead of 10,000")
    args = parser.parse_args()
    repeat = 10 if args.quick else 30
    robot = load_robot("vision4g")
    qpos = robot.grounded_qpos(robot.default_posture)
    intensities = np.zeros(robot.n_sensors)
    intensities[robot.sensor_index["bodyFront"]] = 0.7
    print(f"MUJOCO_GL={os.environ.get('MUJOCO_GL', '')}")
    for width, height in ((800, 600), (915, 460)):
        renderer = RobotRenderer(robot, width, height)
        ours = median_ms(lambda r=renderer: r.render(qpos, Overlays(intensities=intensities)), repeat)
        base = plain_render_ms(robot, width, height, qpos, renderer.camera, repeat)
        emit(Row(f"view: frame {width}x{height}", ours, base, "ms", "plain MuJoCo frame, same size and camera",
                 ours / base, "-"), args.rows)
        if (width, height) == (800, 600):
            renderer.set_preset("front")
            x, y = face_pixel(robot, renderer, qpos, "bodyFront")
            assert renderer.pick(x, y, qpos) is not None, "the pick misses the robot"
            pick = median_ms(lambda r=renderer, x=x, y=y: r.pick(x, y, qpos), repeat=100)
            emit(Row("view: pick a face (bodyFront, a hit)", pick, base, "ms", "plain MuJoCo frame", pick / base,
                     "< 2 ms"), args.rows)
        renderer.close()

    from PySide6.QtWidgets import QApplication, QMainWindow

    from app.gui.main_window import MainWindow, make_editor
    from robot.formats.motion_io import save_motion
    from robot.motion import Keyframe, KeyframeMotion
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
        emit(Row("view: start-up to the first frame", startup_s, empty_s, "s", "empty QMainWindow shown",
                 startup_s / empty_s, "< 3 s"), args.rows)
        bare_frame = median_ms(window.view.render_frame, repeat)
        gap = longest_gap_ms(app, window, resizes=4 if args.quick else 12)
        emit(Row("view: longest GUI stall, resized 12 times, a click on the robot after each", gap, bare_frame,
                 "ms", "the view's bare frame", gap / bare_frame, "<= 50 ms"), args.rows)

        touch = np.zeros(robot.n_sensors)
        touch[robot.sensor_index["bodyFront"]] = 0.5
        delta = np.zeros(robot.n_joints)
        delta[robot.joint_index["neck"]] = 0.1
        editor.interpreter.add(touch, editor.context(), delta)
        editor.animate_touches = False
        bare = median_ms(window.view.render_frame, repeat)

        def touch_to_redraw():
            editor.apply_touch(TouchPattern(touch, 0.0, 1.0))
            window.view.repaint()  # as the window draws a change: a fast frame (no multisampling)
            editor.undo()

        def touch_to_fine_redraw():
            editor.apply_touch(TouchPattern(touch, 0.0, 1.0))
            window.view.render_frame()  # the multisampled frame the view draws once still
            editor.undo()

        ours = median_ms(touch_to_redraw, repeat)
        fine = median_ms(touch_to_fine_redraw, repeat)
        emit(Row("view: touch completion to redrawn view", ours, bare, "ms", "the view's bare frame", ours / bare,
                 "<= 35 ms"), args.rows)
        print(f"  (to the multisampled frame drawn once still {fine:.2f} ms)")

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

        edit_ms = median_ms(one_edit, repeat)
        app.processEvents()
        emit(Row("view: one edit at 1,000 keyframes (GUI work)", edit_ms, bare, "ms", "the view's bare frame",
                 edit_ms / bare, "<= 5 ms"), args.rows)
        keyframes = 2_000 if args.quick else 10_000
        path = long_motion(keyframes)
        start = time.perf_counter()
        editor.open(path)
        app.processEvents()
        open_s = time.perf_counter() - start
        emit(Row(f"view: opening {keyframes:,} keyframes", open_s, bare / 1000, "s", "the view's bare frame",
                 1000 * open_s / bare, "<= 2 s at 10,000"), args.rows)
        editor.history.set_clean()
        window.close()


def longest_gap_ms(app, window, resizes: int) -> float:
    """The longest the GUI thread's event loop went without turning, over the first click on the
    robot of a window just shown and ``resizes`` resizes of the window, each followed by a click
    (a pick) once its frame is drawn: what a user resizing the window and touching meets."""
    from PySide6.QtCore import QElapsedTimer, QTimer

    view, clock, gaps = window.view, QElapsedTimer(), []
    clock.start()
    last = [clock.elapsed()]

    def beat():
        now = clock.elapsed()
        gaps.append(now - last[0])
        last[0] = now

    timer = QTimer()
    timer.timeout.connect(beat)
    timer.start(5)
    width, height = window.width(), window.height()
    for k in range(resizes + 1):
        if k:
            window.resize(width - 40 * k, height - 20 * k)
        end = time.monotonic() + 0.3
        while time.monotonic() < end:  # the frame of the new size is drawn meanwhile
            app.processEvents()
            time.sleep(0.001)
        view.renderer.pick(view.width() / 2, view.height() / 2, view.qpos())
    for _ in range(20):
        app.processEvents()
        time.sleep(0.001)
    timer.stop()
    window.resize(width, height)
    return float(max(gaps[1:]))


if __name__ == "__main__":
    main()
