"""A real window on an Xvfb display: open the editor, press a face with xdotool, take a screenshot.

Skipped where Xvfb or xdotool is missing.  The screenshot is grabbed by a second Qt process on
the same display, so what is checked is what a user would see.
"""

import os
import shutil
import subprocess
import sys
import time
from pathlib import Path

import pytest

from conftest import MOTIONS, ROOT

pytestmark = pytest.mark.xvfb

GRAB = """
import sys
from PySide6.QtGui import QGuiApplication
app = QGuiApplication(sys.argv[:1])
image = app.primaryScreen().grabWindow(0).toImage()
x, y = int(sys.argv[2]), int(sys.argv[3])
image.save(sys.argv[1])
c = image.pixelColor(x, y)
print(c.red(), c.green(), c.blue())
"""


def _wait_for(predicate, timeout_s, what):
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        value = predicate()
        if value:
            return value
        time.sleep(0.1)
    pytest.fail(f"timed out waiting for {what}")


@pytest.fixture
def display(tmp_path):
    if not (shutil.which("Xvfb") and shutil.which("xdotool")):
        pytest.skip("Xvfb and xdotool are not installed")
    number = next(n for n in range(90, 140) if not Path(f"/tmp/.X11-unix/X{n}").exists()
                  and not Path(f"/tmp/.X{n}-lock").exists())
    server = subprocess.Popen(["Xvfb", f":{number}", "-screen", "0", "1280x900x24", "-nolisten", "tcp"],
                              stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    _wait_for(lambda: Path(f"/tmp/.X11-unix/X{number}").exists(), 15, "the Xvfb socket")
    yield f":{number}"
    server.terminate()
    server.wait(timeout=10)


def test_editor_window_on_xvfb_colours_a_clicked_face(display, tmp_path):
    env = dict(os.environ, DISPLAY=display, QT_QPA_PLATFORM="xcb", HOME=str(tmp_path),
               XDG_CONFIG_HOME=str(tmp_path / "config"), XDG_DATA_HOME=str(tmp_path / "data"),
               XDG_RUNTIME_DIR=str(tmp_path))
    env.pop("MUJOCO_GL", None)  # let the app choose, as for a user
    editor = subprocess.Popen([sys.executable, "main.py", "edit", str(MOTIONS / "kick.json")], cwd=ROOT, env=env,
                              stdout=subprocess.PIPE, stderr=subprocess.STDOUT)
    try:
        def window_id():
            found = subprocess.run(["xdotool", "search", "--onlyvisible", "--name", "touchmotion"], env=env,
                                   capture_output=True, text=True)
            return found.stdout.split()[0] if found.returncode == 0 and found.stdout.split() else None

        window = _wait_for(window_id, 60, "the editor window")
        time.sleep(1.5)  # first frame
        geometry = subprocess.run(["xdotool", "getwindowgeometry", "--shell", window], env=env,
                                  capture_output=True, text=True, check=True).stdout
        values = dict(line.split("=") for line in geometry.split())
        left, top = int(values["X"]), int(values["Y"])
        width, height = int(values["WIDTH"]), int(values["HEIGHT"])
        # The torso sits at the middle of the 3D view, the upper left area of the default layout.
        x, y = left + round(width * 0.36), top + round(height * 0.33)
        subprocess.run(["xdotool", "mousemove", str(x), str(y), "mousedown", "1"], env=env, check=True)
        time.sleep(1.2)  # hold: the face turns yellow (the touch colour)
        shot = tmp_path / "xvfb.png"
        grabbed = subprocess.run([sys.executable, "-c", GRAB, str(shot), str(x), str(y)], env=env,
                                 capture_output=True, text=True, timeout=60)
        subprocess.run(["xdotool", "mouseup", "1"], env=env, check=True)
        assert grabbed.returncode == 0, grabbed.stderr
        red, green, blue = (int(v) for v in grabbed.stdout.split()[-3:])
        assert shot.exists() and shot.stat().st_size > 10_000
        assert red > blue + 60 and green > blue + 60, f"pixel under the mouse is {red, green, blue}, not yellow"
        assert editor.poll() is None, editor.stdout.read().decode()
    finally:
        editor.terminate()
        try:
            editor.wait(timeout=10)
        except subprocess.TimeoutExpired:
            editor.kill()
