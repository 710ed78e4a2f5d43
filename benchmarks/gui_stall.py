"""How long the GUI thread is blocked by the robot while a simulated robot plays.

The window's one timer tells the editor core the time (``Editor.tick``); the physics runs on the
backend's own thread, and the tick only exchanges data with it and runs the safety layer (limits,
speed, the self-collision check along the path).  This plays the walk on the simulated robot for
10 s in the real window (offscreen) and prints the longest and the 99th-percentile tick, against a
tick of the same editor with no robot (the baseline: the player alone), and the longest gap of the
event loop overall (which also holds the 3D view's own drawing).
The robot's part of each tick (what the issue names: physics and collision checks) is printed
apart.  Target: no tick longer than 5 ms.
"""

from __future__ import annotations

import os
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))
os.environ.setdefault("QT_QPA_PLATFORM", "offscreen")

from sim.gl_backend import choose_gl_backend

choose_gl_backend()

import numpy as np  # noqa: E402
from PySide6.QtCore import QElapsedTimer, QSettings, QTimer  # noqa: E402
from PySide6.QtWidgets import QApplication  # noqa: E402

from app.gui.main_window import MainWindow, make_editor  # noqa: E402
from robot.model import load_robot  # noqa: E402

ROOT = Path(__file__).resolve().parent.parent
PLAY_S = 10.0


def play(app, window, seconds: float) -> tuple[list[float], list[float], list[float]]:
    """(tick durations, event-loop gaps, the robot's part of each tick), in ms, while the motion
    plays for ``seconds``."""
    editor = window.editor
    ticks: list[float] = []
    robot: list[float] = []
    original = window._on_tick
    session = editor.robot_session
    robot_tick = session.tick

    def timed_robot_tick(now_s):
        start = time.perf_counter()
        robot_tick(now_s)
        robot.append(1000 * (time.perf_counter() - start))

    session.tick = timed_robot_tick

    def timed_tick():
        start = time.perf_counter()
        original()
        ticks.append(1000 * (time.perf_counter() - start))

    window._ticker.timeout.disconnect()
    window._ticker.timeout.connect(timed_tick)
    gaps: list[float] = []
    clock = QElapsedTimer()
    clock.start()
    last = [clock.nsecsElapsed()]

    def beat():
        now = clock.nsecsElapsed()
        gaps.append((now - last[0]) / 1e6)
        last[0] = now

    heartbeat = QTimer()
    heartbeat.setInterval(1)
    heartbeat.timeout.connect(beat)
    heartbeat.start()
    editor.cursor_s = 0.0
    editor.play()
    end = time.monotonic() + seconds
    while time.monotonic() < end:
        app.processEvents()
    editor.pause()
    heartbeat.stop()
    window._ticker.timeout.disconnect()
    window._ticker.timeout.connect(original)
    session.tick = robot_tick
    return ticks, gaps, robot


def main() -> None:
    app = QApplication.instance() or QApplication(sys.argv[:1])
    robot = load_robot("vision4g")
    with tempfile.TemporaryDirectory() as scratch:
        settings = QSettings(f"{scratch}/s.ini", QSettings.Format.IniFormat)
        editor = make_editor(robot, settings, Path(scratch))
        window = MainWindow(editor, settings=settings, data_dir=Path(scratch), record_session=False)
        window.resize(1280, 800)
        window.show()
        walk = Path(scratch) / "walk.json"  # a copy: the run recorded on the robot is saved beside it
        walk.write_bytes((ROOT / "resources" / "motions" / "walk.json").read_bytes())
        editor.open(walk)
        base_ticks, _, _ = play(app, window, 3.0)
        editor.connect("sim:flat")
        time.sleep(0.5)
        ticks, gaps, robot = play(app, window, PLAY_S)
        editor.disconnect()
        editor.history.set_clean()
        editor.run_unsaved = False
        window.close()
    base = float(np.percentile(base_ticks, 99))
    print(f"ticks while the walk plays on the simulated robot for {PLAY_S:.0f} s: {len(ticks)}")
    print(f"longest tick {max(ticks):.2f} ms, 99th percentile {np.percentile(ticks, 99):.2f} ms, median "
          f"{np.median(ticks):.2f} ms (no robot: 99th percentile {base:.2f} ms, ratio "
          f"{np.percentile(ticks, 99) / max(base, 1e-6):.1f}); target: longest <= 5 ms")
    print(f"the robot's part of a tick (the exchange with the physics thread, the safety layer and its "
          f"collision check along the path): longest {max(robot):.2f} ms, 99th percentile "
          f"{np.percentile(robot, 99):.2f} ms, median {np.median(robot):.2f} ms")
    print(f"longest event-loop gap {max(gaps):.1f} ms (includes drawing the 3D view), median {np.median(gaps):.1f} ms")


if __name__ == "__main__":
    main()
