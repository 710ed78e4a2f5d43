"""Esc latency in the window while a 20k-keyframe motion plays, is saved or opened, or a robot is
connected, against Esc idle.

The window (offscreen) holds a motion of 20,000 keyframes and a robot without hardware whose
backend notes when it is told to hold (the emergency stop).  A thread plays the user: at random
gaps it asks the GUI thread for an Esc key press (a queued signal, as a real key waits in the
event loop) and measures the time until the backend is told; then it asks for Robot → Resume.
First with nothing else going on, then while the motion plays (the stop pauses it; it plays on
after the resume: the timeline, joint panel and 3D view follow it), then while the motion is saved
again and again (File → Save),
then while it is opened again and again (File → Open; this includes the window drawing the
opened motion, its timeline above all, on the GUI thread as it must), then while a simulated robot
is connected again and again (Robot → Simulate: the MuJoCo model is compiled each time; the robot
swapped in is again one that notes its stops, so every Esc is measured on the robot connected;
Esc is pressed only while a connect is under way, and the next starts 0.3 s after one ends).
Also printed: the longest gap of a 16 ms GUI-thread timer (the window's tick, which runs the
robot's watchdog, is such a timer).  Target (issue 30): p100 <= 50 ms.

    .venv/bin/python benchmarks/window_estop.py [--tries 100]
"""

from __future__ import annotations

import argparse
import os
import sys
import tempfile
import threading
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))
os.environ.setdefault("QT_QPA_PLATFORM", "offscreen")

from sim.gl_backend import choose_gl_backend

choose_gl_backend()

import numpy as np  # noqa: E402
from PySide6.QtCore import QObject, QSettings, Qt, QTimer, Signal  # noqa: E402
from PySide6.QtTest import QTest  # noqa: E402
from PySide6.QtWidgets import QMessageBox  # noqa: E402

import app.core.robot_session as robot_session_module  # noqa: E402
from app.gui.launch import make_app  # noqa: E402
from app.gui.main_window import MainWindow, make_editor  # noqa: E402
from app.gui.robot_menu import connect  # noqa: E402
from robot.backend import ModelOnlyBackend  # noqa: E402
from robot.model import load_robot  # noqa: E402
from robot.motion import Keyframe, KeyframeMotion  # noqa: E402

KEYFRAMES = 20_000
CONNECT_GAP_MS = 300  # between one connect's end and the next one's start


class HoldNotes:
    """Whether the robot connected was told to hold (duration 0, the emergency stop) once armed."""

    def __init__(self):
        self.armed = False
        self.told = threading.Event()
        self.told_at = 0.0


class HoldNotingBackend(ModelOnlyBackend):
    """No robot; sets ``notes.told`` when a hold is sent while ``notes`` is armed."""

    def __init__(self, robot, notes: HoldNotes):
        super().__init__(robot)
        self.notes = notes

    def command(self, posture, duration_s):
        super().command(posture, duration_s)
        notes = self.notes
        if notes.armed and duration_s == 0.0:
            notes.told_at = time.perf_counter()
            notes.armed = False
            notes.told.set()


def compiling_backends(robot, notes: HoldNotes):
    """``open_backend`` for the connecting phase: the real simulated robot is made (its MuJoCo
    model compiled) and closed, and a HoldNotingBackend is returned in its place."""
    from app.core.backends import open_backend

    def make(spec, *args, **kwargs):
        open_backend(spec, *args, **kwargs).close()
        return HoldNotingBackend(robot, notes)

    return make


class User(QObject):
    """Asks the GUI thread for an Esc press or a resume (queued signals, from the user's thread)."""

    press = Signal()
    resume = Signal()


def long_motion(robot) -> KeyframeMotion:
    rng = np.random.default_rng(0)
    keys = [Keyframe(0.01 * k, rng.uniform(-0.3, 0.3, robot.n_joints)) for k in range(KEYFRAMES)]
    return KeyframeMotion(robot.joint_names, keys, np.zeros(robot.n_joints), robot=robot.name, name="long")


def measure(app, user: User, backend: HoldNotes, tries: int, busy: threading.Event | None) -> list[float]:
    """Esc latencies (ms) over ``tries`` presses, made only while ``busy`` is set (if given)."""
    latencies: list[float] = []
    rng = np.random.default_rng(1)

    def play_user() -> None:
        while len(latencies) < tries:
            time.sleep(rng.uniform(0.02, 0.06))
            if busy is not None and not busy.wait(10):
                continue
            backend.told.clear()
            backend.armed = True
            pressed = time.perf_counter()
            user.press.emit()
            if not backend.told.wait(30):
                raise SystemExit("the emergency stop never reached the backend")
            latencies.append(1000 * (backend.told_at - pressed))
            user.resume.emit()

    thread = threading.Thread(target=play_user, daemon=True)
    thread.start()
    while thread.is_alive():
        app.processEvents()
        thread.join(0.001)
    return latencies


def timer_gaps(app) -> tuple[QTimer, list[float]]:
    gaps: list[float] = []
    last = [time.perf_counter()]

    def on_timeout() -> None:
        now = time.perf_counter()
        gaps.append(1000 * (now - last[0]))
        last[0] = now

    timer = QTimer()
    timer.setInterval(16)
    timer.timeout.connect(on_timeout)
    timer.start()
    return timer, gaps


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--tries", type=int, default=100)
    args = parser.parse_args()
    app = make_app()  # as the editor starts: the same interpreter switch interval
    folder = Path(tempfile.mkdtemp(prefix="window-estop-"))
    settings = QSettings(str(folder / "settings.ini"), QSettings.Format.IniFormat)
    robot = load_robot("vision4g")
    editor = make_editor(robot, settings, folder / "data")
    window = MainWindow(editor, settings=settings, data_dir=folder / "data", record_session=False)
    window.files.ask = lambda title, text: QMessageBox.StandardButton.Discard
    window.show()
    backend = HoldNotes()
    editor.robot_session.connect_backend(HoldNotingBackend(robot, backend))
    editor.restore_document(long_motion(robot))
    user = User()
    user.press.connect(lambda: QTest.keyClick(window.view, Qt.Key.Key_Escape), Qt.ConnectionType.QueuedConnection)
    phase = ["idle"]

    def resume() -> None:
        editor.robot_session.resume()
        if phase[0] == "play":
            editor.play()  # the emergency stop paused it: the user plays on

    user.resume.connect(resume, Qt.ConnectionType.QueuedConnection)
    for _ in range(50):
        app.processEvents()

    timer, gaps = timer_gaps(app)
    idle = measure(app, user, backend, args.tries, None)
    idle_gap = max(gaps)
    rows = [("idle", idle, idle_gap)]

    phase[0] = "play"
    gaps.clear()
    editor.play()
    rows.append(("playing", measure(app, user, backend, args.tries, None), max(gaps)))
    phase[0] = ""
    for _ in range(10):  # the last resume
        app.processEvents()
    editor.pause()

    target = folder / "long.json"
    busy = threading.Event()
    done_jobs: dict[str, list[float]] = {"save": [], "open": [], "connect": []}  # seconds each

    def start(what: str):
        if what == "save":
            return window.files.save_to(target)
        if what == "open":
            return window.files.open_path(target)
        return connect(window, editor, "sim:flat")

    def again(what: str) -> None:
        """Save (or open the long motion, or connect), and again once done, while ``phase`` is ``what``."""
        if phase[0] != what:
            return
        started = time.perf_counter()
        busy.set()
        job = start(what)

        def done(*_: object) -> None:
            done_jobs[what].append(time.perf_counter() - started)
            if what == "connect":  # the next Esc waits for the next connect to be under way, which
                busy.clear()  # starts once the view has drawn the robot swapped in (a user connects once)
            QTimer.singleShot(CONNECT_GAP_MS if what == "connect" else 0, lambda: again(what))

        if hasattr(job, "then"):
            job.then(done)
        else:  # a window that reads and writes on the GUI thread (the code before issue 30)
            done()

    robot_session_module.open_backend = compiling_backends(robot, backend)
    phases = (("save", "saving (File → Save)"), ("open", f"opening {KEYFRAMES // 1000}k keyframes"),
              ("connect", "connecting (sim:flat)"))
    for what, name in phases:
        phase[0] = what
        gaps.clear()
        QTimer.singleShot(0, lambda w=what: again(w))
        latencies = measure(app, user, backend, args.tries, busy)
        rows.append((name, latencies, max(gaps)))
        phase[0] = ""
        busy.clear()
        worker = getattr(window.files, "worker", None)  # the code before issue 30 has none
        while worker is not None and worker.pending:  # the last save or open finishes before the next phase
            app.processEvents()
        while getattr(editor.robot_session, "connecting", None) is not None:  # the last connect (after its phase)
            app.processEvents()
    timer.stop()

    def row(name: str, values: list[float], gap: float) -> str:
        return (f"{name:<22} median {np.median(values):7.1f} ms   p100 {max(values):7.1f} ms   "
                f"longest 16 ms timer gap {gap:7.1f} ms")

    print(f"Esc latency, window with {KEYFRAMES} keyframes, {args.tries} tries each "
          f"(load average {os.getloadavg()[0]:.1f} on {os.cpu_count()} cores)")
    for name, values, gap in rows:
        print(row(name, values, gap))
    for what, seconds in done_jobs.items():
        print(f"{what}s done meanwhile: {len(seconds)} ({np.mean(seconds) if seconds else 0:.2f} s each)")
    for name, values, _ in rows[1:]:
        print(f"ratio {name.split()[0]}/idle: median {np.median(values) / np.median(idle):.2f}, "
              f"p100 {max(values) / max(idle):.2f}")


if __name__ == "__main__":
    main()
