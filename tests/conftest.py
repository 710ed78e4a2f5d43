"""Test set-up: headless Qt and MuJoCo, isolated user data, shared fixtures.

The environment is set here, before anything imports Qt or MuJoCo.
"""

from __future__ import annotations

import os
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))
os.environ["QT_QPA_PLATFORM"] = "offscreen"
os.environ.setdefault("XDG_RUNTIME_DIR", "/tmp")

from sim.gl_backend import choose_gl_backend  # noqa: E402

choose_gl_backend()

import numpy as np  # noqa: E402
import pytest  # noqa: E402

from robot.backend import ModelOnlyBackend  # noqa: E402
from robot.model import load_robot  # noqa: E402

MOTIONS = ROOT / "resources" / "motions"


@pytest.fixture(scope="session", autouse=True)
def _scratch_user_data_home(tmp_path_factory):
    """Recorded runs of bundled motions go to the user's data folder (robot/recording.py): a scratch
    one for the tests, never the real home's."""
    with pytest.MonkeyPatch.context() as patch:
        patch.setenv("XDG_DATA_HOME", str(tmp_path_factory.mktemp("data-home")))
        yield


@pytest.fixture(scope="session")
def vision4g():
    return load_robot("vision4g")


@pytest.fixture(scope="session")
def neony():
    return load_robot("neony")


@pytest.fixture(scope="session")
def qapp_args():
    return ["touchmotion-tests"]


@pytest.fixture
def isolated_paths(tmp_path, monkeypatch):
    """QSettings and QStandardPaths pointed at a temporary folder."""
    from PySide6.QtCore import QSettings, QStandardPaths

    QStandardPaths.setTestModeEnabled(True)
    settings = QSettings(str(tmp_path / "settings.ini"), QSettings.Format.IniFormat)
    return settings, tmp_path / "data"



class CountingBackend(ModelOnlyBackend):
    """No robot (the state is the commanded posture), keeping every posture it is sent in ``sent``."""

    def __init__(self, robot):
        super().__init__(robot)
        self.sent = []

    def command(self, posture, duration_s):
        self.sent.append(np.array(posture))
        super().command(posture, duration_s)
