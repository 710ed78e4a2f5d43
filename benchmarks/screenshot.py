"""``main.py screenshot`` as a user runs it (the whole process: start-up, imports, the window, the
frame, the PNG), against the least a screenshot of a window with a MuJoCo frame needs, in a process
of its own: a Qt window of the same size, the robot's MJCF compiled, one multisampled MuJoCo frame
of the robot view's size, painted into the window, grabbed and written as PNG.

Prints min and median wall time of each over ``--runs`` runs, taken in turns, and the ratio of the
medians (issue 34: at most 1.3).  A third process, in the same turns, is the baseline with
pyqtgraph imported too (the fixed stack's plotting library, which draws the window's timeline and
teaching curve): the least a window with those plots needs, so the floor of ours.

All run as on a user's machine after the first start: one untimed run each first, with Python's
bytecode cache written (this sandbox sets PYTHONDONTWRITEBYTECODE, which would compile the
project's modules from source in every timed run).

    .venv/bin/python benchmarks/screenshot.py [--runs 3] [--rows]
"""

from __future__ import annotations

import argparse
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
OURS = ["main.py", "screenshot", "{out}", "--motion", "resources/motions/kick.json", "--time", "2.6",
        "--touch", "bodyFront=0.8", "--touch", "RhandFront=0.45"]
VIEW_SIZE = (894, 457)  # the robot view's size in the 1280x800 window ours draws

BASELINE = r"""
import os, sys
os.environ.setdefault("QT_QPA_PLATFORM", "offscreen")
import mujoco
from PySide6.QtGui import QImage, QPainter
from PySide6.QtWidgets import QApplication, QWidget
width, height = int(sys.argv[3]), int(sys.argv[4])
app = QApplication([])
model = mujoco.MjModel.from_xml_path(sys.argv[1])
model.vis.global_.offwidth, model.vis.global_.offheight = width, height
data = mujoco.MjData(model)
mujoco.mj_kinematics(model, data)
renderer = mujoco.Renderer(model, height, width)
renderer.update_scene(data)
frame = renderer.render()
image = QImage(frame.data, width, height, 3 * width, QImage.Format.Format_RGB888).copy()

class View(QWidget):
    def paintEvent(self, event):
        painter = QPainter(self)
        painter.drawImage(0, 0, image)
        painter.end()

window = View()
window.resize(1280, 800)
window.show()
app.processEvents()
window.grab().toImage().save(sys.argv[2], "PNG")
"""


FLOOR = BASELINE.replace("import mujoco\n", "import mujoco\nimport pyqtgraph  # noqa: F401\n", 1)


def run_once(command: list[str]) -> float:
    env = dict(os.environ, QT_QPA_PLATFORM="offscreen")
    env.pop("PYTHONDONTWRITEBYTECODE", None)
    start = time.perf_counter()
    subprocess.run(command, cwd=ROOT, env=env, check=True, capture_output=True)
    return time.perf_counter() - start


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--runs", type=int, default=3)
    parser.add_argument("--rows", action="store_true", help="also print the row as ROW {json} (run_all.py)")
    parser.add_argument("--quick", action="store_true", help="the same (already quick)")
    args = parser.parse_args()
    runs = args.runs
    sys.path.insert(0, str(ROOT))
    from benchmarks.rows import Row, emit
    from sim.gl_backend import choose_gl_backend

    choose_gl_backend()  # the same GL for both: ours chooses it so, the baseline inherits it
    ours, bare, floor = [], [], []
    with tempfile.TemporaryDirectory() as folder:
        out = str(Path(folder) / "shot.png")
        ours_command = [sys.executable, *[a.format(out=out) for a in OURS]]
        bare_command = [sys.executable, "-c", BASELINE, str(ROOT / "resources/robots/vision4g/robot.xml"), out,
                        *map(str, VIEW_SIZE)]
        floor_command = [sys.executable, "-c", FLOOR, *bare_command[3:]]
        for command in (ours_command, bare_command, floor_command):
            run_once(command)  # untimed: the bytecode cache written, the files read once
        for _ in range(runs):  # in turns: the machine's load falls on all alike
            ours.append(run_once(ours_command))
            bare.append(run_once(bare_command))
            floor.append(run_once(floor_command))
    load = os.getloadavg()[0]
    print(f"screenshot, whole process ({runs} runs each, load average {load:.1f}):")
    print(f"  main.py screenshot               min {min(ours):5.2f} s  median {statistics.median(ours):5.2f} s")
    print(f"  Qt window + MuJoCo frame + PNG   min {min(bare):5.2f} s  median {statistics.median(bare):5.2f} s"
          "  (baseline)")
    print(f"  the same with pyqtgraph imported min {min(floor):5.2f} s  median {statistics.median(floor):5.2f} s"
          "  (the floor of ours)")
    base = statistics.median(bare)
    emit(Row("screenshot: main.py screenshot, whole process", statistics.median(ours), base, "s",
             "Qt window + one MuJoCo frame + PNG, own process", statistics.median(ours) / base, "<= 1.3"), args.rows)
    emit(Row("screenshot floor: the baseline with pyqtgraph imported (it draws the window's plots)",
             statistics.median(floor), base, "s", "Qt window + one MuJoCo frame + PNG, own process",
             statistics.median(floor) / base, "- (the least the row above can be)"), args.rows)


if __name__ == "__main__":
    main()
