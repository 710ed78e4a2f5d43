"""Start the editor: the QApplication, the robot, the window."""

from __future__ import annotations

import os
import sys
from pathlib import Path

from PySide6.QtWidgets import QApplication

from robot.errors import InputError
from robot.model import load_robot

ORGANISATION = "touchmotion"
APPLICATION = "touchmotion"


def check_display() -> None:
    """On Linux, a window needs an X or Wayland display: say so in one line instead of Qt's abort."""
    if not sys.platform.startswith("linux") or os.environ.get("QT_QPA_PLATFORM"):
        return
    if not (os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY")):
        raise InputError(None, "display", "no display found (DISPLAY and WAYLAND_DISPLAY are unset): run the "
                         "editor on a desktop, under Xvfb (xvfb-run -a .venv/bin/python main.py edit), or use "
                         "the headless commands (screenshot, replay --headless, simulate, analyze)")


def make_app() -> QApplication:
    app = QApplication.instance() or QApplication(sys.argv[:1])
    app.setOrganizationName(ORGANISATION)
    app.setApplicationName(APPLICATION)
    return app


def run_editor(robot_spec: str, motion_path: str | None, backend: str | None = None) -> int:
    """The editor window on ``motion_path`` (or recovered work), connected to ``backend`` (a spec)."""
    check_display()
    app = make_app()
    from PySide6.QtCore import QSettings

    from app.main_window import MainWindow, make_editor, user_data_dir

    settings = QSettings()
    data_dir = user_data_dir()
    editor = make_editor(load_robot(robot_spec), settings, data_dir)
    window = MainWindow(editor, settings, data_dir)
    window.show()
    if editor.store_problem:
        from PySide6.QtWidgets import QMessageBox

        QMessageBox.warning(window, "Meaning database", f"{editor.store_problem}\n\nTouches are interpreted "
                            "with what you teach in this session only, and nothing is saved.")
    if motion_path:
        window.files.open_path(Path(motion_path))
    else:
        window.files.offer_recovery()
    if backend:
        from app.robot_menu import connect

        connect(window, editor, backend)
    return app.exec()
