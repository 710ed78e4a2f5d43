"""The user's data folder: meanings.sqlite, sessions/, autosave/, robots/ (the user's copies of
robots set up), skin calibrations."""

from __future__ import annotations

import contextlib
from pathlib import Path

from PySide6.QtCore import QStandardPaths


def user_data_dir() -> Path:
    path = Path(QStandardPaths.writableLocation(QStandardPaths.StandardLocation.AppDataLocation))
    with contextlib.suppress(OSError):  # the meaning database and the session log report what they cannot write
        path.mkdir(parents=True, exist_ok=True)
    return path
