"""What the editor's start-up leaves for later: the cyclic collector paused while the window is
built, and the modules and panels a window on a keyframe motion does not show or use yet (the
server, its file worker, the CPG panel) made when first needed."""

import gc
import os
import subprocess
import sys
from pathlib import Path

import pytest

from app.gui.launch import collector_paused

ROOT = Path(__file__).resolve().parent.parent


def test_collector_paused_restores_the_collector():
    assert gc.isenabled()
    with collector_paused():
        assert not gc.isenabled()
    assert gc.isenabled()
    with pytest.raises(KeyError), collector_paused():
        raise KeyError("a failed start-up")
    assert gc.isenabled()  # resumed all the same


def test_collector_paused_leaves_a_paused_collector_paused():
    gc.disable()
    try:
        with collector_paused():
            pass
        assert not gc.isenabled()
    finally:
        gc.enable()


def _run(code: str) -> str:
    env = dict(os.environ, QT_QPA_PLATFORM="offscreen")
    done = subprocess.run([sys.executable, "-c", code], cwd=ROOT, env=env, capture_output=True, text=True,
                          timeout=120)
    assert done.returncode == 0, done.stderr
    return done.stdout.strip()


def test_importing_the_launcher_imports_neither_qt_nor_mujoco():
    code = "import sys, app.gui.launch; print(sorted(m for m in ('PySide6', 'mujoco') if m in sys.modules))"
    assert _run(code) == "[]"


WINDOW = """
import sys, tempfile
from pathlib import Path
from sim.gl_backend import choose_gl_backend
choose_gl_backend()
from PySide6.QtCore import QSettings
from app.gui.launch import make_app
from app.gui.main_window import MainWindow, make_editor
from robot.model import load_robot
app = make_app()
with tempfile.TemporaryDirectory() as folder:
    settings = QSettings(str(Path(folder) / "settings.ini"), QSettings.Format.IniFormat)
    editor = make_editor(load_robot("vision4g"), settings, Path(folder))
    editor.open("resources/motions/kick.json")
    window = MainWindow(editor, settings=settings, data_dir=Path(folder), record_session=False)
    window.show()
    window.view.render_frame()
    app.processEvents()
    print(sorted(m for m in ("app.server.server", "app.server.files") if m in sys.modules), window.cpg_panel)
    window.close()
"""


def test_a_window_on_a_keyframe_motion_starts_without_the_server_and_the_cpg_panel():
    assert _run(WINDOW) == "[] None"
