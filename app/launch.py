"""Start the editor: the QApplication, the robot, the window."""

from __future__ import annotations

import sys
from pathlib import Path

from PySide6.QtWidgets import QApplication

from robot.model import load_robot

ORGANISATION = "touchmotion"
APPLICATION = "touchmotion"


def make_app() -> QApplication:
    app = QApplication.instance() or QApplication(sys.argv[:1])
    app.setOrganizationName(ORGANISATION)
    app.setApplicationName(APPLICATION)
    return app


def run_editor(robot_spec: str, motion_path: str | None, backend: str | None = None) -> int:
    """The editor window on ``motion_path`` (or recovered work), connected to ``backend`` (a spec)."""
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
