"""Issue 29 in a real window on an Xvfb display: a new user's first press on the chest leans the
robot back, and with the pedal key held the Teaching panel's Other meaning shows the alternatives,
the release keeping the one on show as a taught pick.  Skipped where xvfb-run is missing."""

import os
import shutil
import subprocess
import sys

import pytest

from conftest import MOTIONS, ROOT

pytestmark = pytest.mark.xvfb

SCRIPT = '''
"""Under Xvfb (xcb): a new user's chest press, then F9 held and tapped, in the real editor window."""
import sys, tempfile, time
from pathlib import Path
import numpy as np
from PySide6.QtCore import QSettings, Qt
from PySide6.QtTest import QTest
from PySide6.QtWidgets import QApplication, QMessageBox
app = QApplication(sys.argv[:1])
from app.gui.main_window import MainWindow, make_editor
from robot.model import load_robot
tmp = Path(tempfile.mkdtemp())
settings = QSettings(str(tmp / "settings.ini"), QSettings.Format.IniFormat)
robot = load_robot("vision4g")
editor = make_editor(robot, settings, tmp)
editor.open(Path(sys.argv[1])); editor.state.path = None
win = MainWindow(editor, settings=settings, data_dir=tmp)
win.resize(1280, 800); win.show()
def wait(ms):
    end = time.monotonic() + ms / 1000
    while time.monotonic() < end:
        app.processEvents(); time.sleep(0.01)
wait(1500)
print("platform", app.platformName(), "user", editor.teaching.user, "examples", editor.interpreter.n_examples)
before = editor.posture()
editor.touch({"bodyFront": 0.5})
editor.finish_transition()
after = editor.posture()
lean = {robot.joint_names[j]: round(float(np.degrees(v)), 1) for j, v in enumerate(after - before) if abs(v) > 1e-3}
print("lean", lean.get("RanklePitch", 0.0), lean.get("LanklePitch", 0.0))
win.grab().save(str(tmp / "lean.png"))
def key(down):
    (QTest.keyPress if down else QTest.keyRelease)(win.joint_panel, Qt.Key.Key_F9)
key(True); wait(300)   # the pedal key held down: provision
QTest.mouseClick(win.teaching_panel.alternative, Qt.MouseButton.LeftButton); wait(300)  # Other meaning
print("pedal held, clicked: provision", editor.teaching.active, "alternative", editor.teaching.offer_index,
      "of", len(editor.teaching.offer or []), "|", win.statusBar().currentMessage())
QTest.mouseClick(win.teaching_panel.alternative, Qt.MouseButton.LeftButton); wait(300)
print("clicked again: alternative", editor.teaching.offer_index, "taps", editor.teaching.actions.taps)
win.grab().save(str(tmp / "alternative.png"))
wait(800); key(False); wait(1500)  # the held pedal released: keeps what is on show
print("after a held press: provision", editor.teaching.active, "taught via", editor.teaching.via,
      "examples", editor.interpreter.n_examples)
print("panel:", win.teaching_panel.summary.text().replace("<br>", " | "))
print("screenshots in", tmp)
win.files.ask = lambda title, text: QMessageBox.StandardButton.Discard  # the touched motion: no prompt
win.close()
'''


def test_alternatives_and_the_first_touch_in_a_real_window(tmp_path):
    if not shutil.which("xvfb-run"):
        pytest.skip("xvfb-run is not installed")
    env = dict(os.environ, QT_QPA_PLATFORM="xcb", HOME=str(tmp_path), XDG_CONFIG_HOME=str(tmp_path / "config"),
               XDG_DATA_HOME=str(tmp_path / "data"), XDG_RUNTIME_DIR=str(tmp_path), PYTHONPATH=str(ROOT))
    env.pop("MUJOCO_GL", None)  # let the app choose, as for a user
    done = subprocess.run(["xvfb-run", "-a", "-s", "-screen 0 1280x900x24", sys.executable, "-c", SCRIPT,
                           str(MOTIONS / "kick.json")], cwd=ROOT, env=env, capture_output=True, text=True,
                          timeout=300)
    assert done.returncode == 0, done.stderr
    lines = {line.split(" ", 1)[0]: line for line in done.stdout.splitlines()}
    assert lines["platform"].startswith("platform xcb")
    right, left = (float(v) for v in lines["lean"].split()[1:3])
    assert right > 2 and left > 2  # the ankles pitch: the robot leans back over its feet
    assert "provision True alternative 0 of" in lines["pedal"]
    assert "taught via pick examples 1" in lines["after"]
