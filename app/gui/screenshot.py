"""``main.py screenshot``: render the whole editor window offscreen to a PNG."""

from __future__ import annotations

import argparse
import os
import sys
import tempfile
import time
from pathlib import Path
from typing import TYPE_CHECKING

from robot.errors import InputError

if TYPE_CHECKING:
    from PySide6.QtGui import QImage


def take_screenshot(args: argparse.Namespace) -> int:
    os.environ.setdefault("QT_QPA_PLATFORM", "offscreen")
    from app.gui.launch import collector_paused

    with collector_paused():  # from before Qt and MuJoCo are imported
        image = _window_image(args)
    out = Path(args.output)
    if out.parent and not out.parent.exists():
        out.parent.mkdir(parents=True)
    if not image.save(str(out), "PNG"):
        print(f"error: {out}: could not write the PNG", file=sys.stderr)
        return 1
    print(f"wrote {out} ({image.width()}x{image.height()})")
    return 0


def _window_image(args: argparse.Namespace) -> QImage:
    """The editor window of ``args`` drawn with its touches on show."""
    from PySide6.QtCore import QSettings

    from app.gui.launch import make_app
    from app.gui.main_window import MainWindow, make_editor
    from robot.model import load_robot

    app = make_app()
    robot = load_robot(args.robot)
    with tempfile.TemporaryDirectory() as scratch:
        # A fresh layout and no user data: not the user's remembered ones.
        settings = QSettings(str(Path(scratch) / "settings.ini"), QSettings.Format.IniFormat)
        editor = make_editor(robot, settings, Path(scratch))
        if args.motion:
            editor.open(args.motion)
        state = editor.state
        window = MainWindow(editor, settings=settings, data_dir=Path(scratch), record_session=False)
        window.resize(*args.size)
        window.set_ticking(False)  # the pressed faces stay on show, not yet applied
        window.show()
        state.set_cursor(args.time)
        now = time.monotonic()
        for item in args.touch:
            name, _, level = item.partition("=")
            if name not in robot.sensor_index:
                raise InputError(None, f"--touch {item}", f"unknown sensor {name!r} of robot {robot.name}")
            try:
                intensity = float(level or 1.0)
            except ValueError:
                raise InputError(None, f"--touch {item}", "expected SENSOR=INTENSITY with a number") from None
            sensor = robot.sensor_index[name]
            state.press([sensor], now - intensity * state.touch.full_scale_s)
            state.release(now, [sensor])
        window.view.render_frame()  # the finished (multisampled) frame, as the view shows once still
        for _ in range(3):
            app.processEvents()
        image = window.grab().toImage()
        editor.history.set_clean()
        editor.state.discard_touch()
        window.close()
    return image
