"""Start the editor: the QApplication, a splash screen at once (loading the robot and building the
window take seconds on a slow machine), the robot, the window.  Importing this module imports
neither Qt nor MuJoCo: ``collector_paused`` covers their imports too."""

from __future__ import annotations

import gc
import os
import sys
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import TYPE_CHECKING

from robot.errors import InputError

if TYPE_CHECKING:
    from PySide6.QtWidgets import QApplication, QSplashScreen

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


@contextmanager
def collector_paused() -> Iterator[None]:
    """No cyclic garbage collection while the window is built: start-up makes some 100k objects that
    live as long as the window (MainWindow freezes them), and each collection meanwhile would only
    walk them again."""
    enabled = gc.isenabled()
    gc.disable()
    try:
        yield
    finally:
        if enabled:
            gc.enable()


GUI_SWITCH_S = 0.001  # how long another Python thread may hold the interpreter before the GUI's turn


def make_app() -> QApplication:
    # the file and robot workers run Python while the GUI thread waits for the interpreter lock: hand
    # it over every millisecond (Python's default is 5 ms), so an Esc waits less behind them
    from PySide6.QtWidgets import QApplication

    sys.setswitchinterval(GUI_SWITCH_S)
    app = QApplication.instance() or QApplication(sys.argv[:1])
    app.setOrganizationName(ORGANISATION)
    app.setApplicationName(APPLICATION)
    return app


def show_splash(app: QApplication, robot_spec: str) -> QSplashScreen:
    """A splash screen saying what is being loaded, painted before anything slow starts."""
    from PySide6.QtCore import Qt
    from PySide6.QtGui import QColor, QFont, QPainter, QPixmap
    from PySide6.QtWidgets import QSplashScreen

    pixmap = QPixmap(460, 150)
    pixmap.fill(QColor(236, 240, 246))
    painter = QPainter(pixmap)
    painter.setPen(QColor(40, 60, 110))
    font = QFont()
    font.setPointSize(18)
    font.setBold(True)
    painter.setFont(font)
    painter.drawText(24, 56, "touchmotion")
    painter.end()
    splash = QSplashScreen(pixmap)
    splash.setObjectName("splash")
    splash.show()
    splash.showMessage(f"Loading the robot {robot_spec} and the editor…",
                       Qt.AlignmentFlag.AlignLeft | Qt.AlignmentFlag.AlignBottom, QColor(40, 40, 40))
    app.processEvents()
    return splash


def run_editor(robot_spec: str, motion_path: str | None, backend: str | None = None) -> int:
    """The editor window on ``motion_path`` (or recovered work), connected to ``backend`` (a spec)."""
    check_display()
    with collector_paused():
        app = make_app()
        splash = show_splash(app, robot_spec)
        from PySide6.QtCore import QSettings

        from app.gui.data_folder import user_data_dir
        from app.gui.main_window import MainWindow, make_editor
        from robot.model import load_robot

        settings = QSettings()
        data_dir = user_data_dir()
        try:
            editor = make_editor(load_robot(robot_spec), settings, data_dir)
        except BaseException:
            splash.close()
            raise
        window = MainWindow(editor, settings, data_dir)
        window.show()
        splash.finish(window)
    if editor.store_problem:
        from PySide6.QtWidgets import QMessageBox

        after = "" if editor.teaching.available else ("\n\nTouches are interpreted with what you teach in this "
                                                      "session only, and nothing is saved.")
        QMessageBox.warning(window, "Meaning database", f"{editor.store_problem}{after}")
    if motion_path:
        window.files.open_path(Path(motion_path))
    else:
        window.files.offer_recovery()
    if backend:
        from app.gui.robot_menu import connect

        connect(window, editor, backend)
    return app.exec()
