"""Guided skin calibration (thesis 4.1): the offset of every sensor at rest, then its range while
the user presses each one; saved as ``skin-<robot>.json`` in the user data folder and used at once.
"""

from __future__ import annotations

import numpy as np
from PySide6.QtCore import QTimer
from PySide6.QtWidgets import QDialog, QDialogButtonBox, QLabel, QProgressBar, QPushButton, QVBoxLayout

from app.core.robot_session import RobotSession
from robot.skin import Calibration

SAMPLE_MS = 30
REST_SAMPLES = 40
PRESSED_ABOVE_RAW = 50  # a sensor counts as pressed once it rose this far above its rest value


class CalibrationDialog(QDialog):
    def __init__(self, link: RobotSession, parent=None):
        super().__init__(parent)
        self.setWindowTitle("Calibrate the skin")
        self.link = link
        self.backend = link.backend
        n = link.state.robot.n_sensors
        self.rest: list[np.ndarray] = []
        self.peak = np.zeros(n)
        self.step = "idle"
        column = QVBoxLayout(self)
        self.text = QLabel("1. Do not touch the robot, then click Start: the sensors are read at rest.")
        self.text.setWordWrap(True)
        column.addWidget(self.text)
        self.progress = QProgressBar()
        self.progress.setRange(0, n)
        column.addWidget(self.progress)
        self.start = QPushButton("Start")
        self.start.clicked.connect(self.start_rest)
        column.addWidget(self.start)
        self.buttons = QDialogButtonBox(QDialogButtonBox.StandardButton.Save | QDialogButtonBox.StandardButton.Cancel)
        self.buttons.button(QDialogButtonBox.StandardButton.Save).setEnabled(False)
        self.buttons.accepted.connect(self.finish)
        self.buttons.rejected.connect(self.reject)
        column.addWidget(self.buttons)
        self._timer = QTimer(self)
        self._timer.setInterval(SAMPLE_MS)
        self._timer.timeout.connect(self._on_sample)

    def start_rest(self) -> None:
        self.step = "rest"
        self.rest = []
        self.start.setEnabled(False)
        self.text.setText("Reading the sensors at rest… do not touch the robot.")
        self._timer.start()

    def _on_sample(self) -> None:
        raw = np.array(self.backend.raw_touch, dtype=float)
        if self.step == "rest":
            self.rest.append(raw)
            self.progress.setValue(len(self.rest) * self.progress.maximum() // REST_SAMPLES)
            if len(self.rest) >= REST_SAMPLES:
                self.step = "press"
                self.peak = np.mean(self.rest, axis=0)
                self.text.setText("2. Press every sensor firmly, one after another. Save when all are done.")
                self.buttons.button(QDialogButtonBox.StandardButton.Save).setEnabled(True)
        elif self.step == "press":
            self.peak = np.maximum(self.peak, raw)
            self.progress.setValue(int(np.count_nonzero(self.pressed())))

    def pressed(self) -> np.ndarray:
        return self.peak > np.mean(self.rest, axis=0) + PRESSED_ABOVE_RAW if self.rest else np.zeros(0, bool)

    def calibration(self) -> Calibration:
        """Sensors never pressed keep the default range (so they still work, uncalibrated)."""
        rest = np.array(self.rest)
        default = Calibration.default(self.link.state.robot)
        peak = np.where(self.pressed(), self.peak, np.mean(rest, axis=0) + default.range)
        return Calibration.from_samples(rest, peak[None], default.threshold)

    def finish(self) -> None:
        self._timer.stop()
        calibration = self.calibration()
        calibration.save(self.link.calibration_path)
        self.backend.calibration = calibration
        self.link.message.emit(f"Skin calibrated: {int(np.count_nonzero(self.pressed()))} of "
                               f"{len(self.peak)} sensors pressed; saved to {self.link.calibration_path}")
        self.accept()
