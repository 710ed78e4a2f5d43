"""Preferences: the virtual skin's full-scale hold time and idle gap, the pedal key and device, and
the current user's interpreter method, kept in QSettings."""

from __future__ import annotations

from PySide6.QtCore import QSettings
from PySide6.QtGui import QKeySequence
from PySide6.QtWidgets import (
    QCheckBox,
    QComboBox,
    QDialog,
    QDialogButtonBox,
    QDoubleSpinBox,
    QFormLayout,
    QKeySequenceEdit,
    QLabel,
    QLineEdit,
    QWidget,
)

from app.core.teaching import DEFAULT_METHOD
from interpret.methods import METHODS
from robot.pedal import check_device
from robot.touch import DEFAULT_FULL_SCALE_S, DEFAULT_IDLE_GAP_S, TouchAccumulator

METHOD_TITLES = {
    "default": "default (ours: local meanings, superposition, symmetry)",
    "kernel": "kernel (the thesis)",
    "ridge": "ridge regression (the thesis's baseline)",
    "nadaraya-watson": "Nadaraya-Watson (Gaussian average)",
}


def load_touch_settings(settings: QSettings, touch: TouchAccumulator) -> None:
    """Apply the remembered touch timing to ``touch`` (defaults 1.5 s and 0.7 s)."""
    touch.full_scale_s = _positive(settings.value("touch/full_scale_s"), DEFAULT_FULL_SCALE_S)
    touch.idle_gap_s = _positive(settings.value("touch/idle_gap_s"), DEFAULT_IDLE_GAP_S)


def _positive(value, default: float) -> float:
    try:
        number = float(value)
    except (TypeError, ValueError):
        return default
    return number if 0.05 <= number <= 30 else default


class PreferencesDialog(QDialog):
    def __init__(self, settings: QSettings, touch: TouchAccumulator, parent: QWidget | None = None,
                 method: str = DEFAULT_METHOD):
        super().__init__(parent)
        self.setWindowTitle("Preferences")
        self.settings = settings
        self.touch = touch
        form = QFormLayout(self)
        self.full_scale = self._spin(touch.full_scale_s, "hold time that presses a face at full intensity")
        self.idle_gap = self._spin(touch.idle_gap_s, "time with nothing pressed after which a touch is applied")
        form.addRow("Touch full scale", self.full_scale)
        form.addRow("Touch idle gap", self.idle_gap)
        self.method = QComboBox()
        self.method.setObjectName("interpreter_method")
        for name in METHODS:
            self.method.addItem(METHOD_TITLES.get(name, name), name)
        self.method.setCurrentIndex(max(0, self.method.findData(method)))
        self.method.setToolTip("How this user's touches are interpreted; the same taught meanings serve every "
                               "method, so switching is immediate")
        form.addRow("Interpreter (this user)", self.method)
        self.ask_when_unsure = QCheckBox("When the interpreter is not sure, enter teach mode by itself")
        self.ask_when_unsure.setChecked(settings.value("teach/ask_when_unsure", False) in (True, "true"))
        form.addRow("", self.ask_when_unsure)
        self.pedal_device = QLineEdit(str(settings.value("teach/pedal_device", "") or ""))
        key_name = str(settings.value("teach/pedal_key", "F9") or "F9")
        self.pedal_device.setPlaceholderText(f"/dev/input/by-id/…-event-kbd  (empty: the {key_name} key)")
        self.pedal_device.setToolTip("A foot pedal read directly from a Linux input device (evdev)")
        self.pedal_key = QKeySequenceEdit(QKeySequence(str(settings.value("teach/pedal_key", "F9") or "F9")))
        self.pedal_key.setMaximumSequenceLength(1)
        self.pedal_key.setObjectName("pedal_key")
        self.pedal_key.setToolTip("The key the foot pedal sends (most USB pedals send a key; F9 by default)")
        form.addRow("Pedal key", self.pedal_key)
        form.addRow("Pedal device", self.pedal_device)
        self.pedal_problem = QLabel()
        self.pedal_problem.setObjectName("pedal_problem")
        self.pedal_problem.setWordWrap(True)
        self.pedal_problem.setStyleSheet("color: #b00020")
        form.addRow("", self.pedal_problem)
        self.pedal_device.textChanged.connect(self._on_pedal_device_changed)
        self._on_pedal_device_changed(self.pedal_device.text())
        buttons = QDialogButtonBox(QDialogButtonBox.StandardButton.Ok | QDialogButtonBox.StandardButton.Cancel)
        buttons.accepted.connect(self.accept)
        buttons.rejected.connect(self.reject)
        form.addRow(buttons)

    def chosen_method(self) -> str:
        return str(self.method.currentData())

    def _on_pedal_device_changed(self, text: str) -> None:
        self.pedal_problem.setText(check_device(text.strip()) if text.strip() else "")

    def _spin(self, value: float, tip: str) -> QDoubleSpinBox:
        spin = QDoubleSpinBox()
        spin.setRange(0.1, 10.0)
        spin.setDecimals(2)
        spin.setSingleStep(0.1)
        spin.setSuffix(" s")
        spin.setValue(value)
        spin.setToolTip(tip)
        return spin

    def accept(self) -> None:
        self.settings.setValue("touch/full_scale_s", self.full_scale.value())
        self.settings.setValue("touch/idle_gap_s", self.idle_gap.value())
        self.settings.setValue("teach/pedal_device", self.pedal_device.text().strip())
        self.settings.setValue("teach/ask_when_unsure", self.ask_when_unsure.isChecked())
        key = self.pedal_key.keySequence().toString()
        self.settings.setValue("teach/pedal_key", key or "F9")
        load_touch_settings(self.settings, self.touch)
        super().accept()
