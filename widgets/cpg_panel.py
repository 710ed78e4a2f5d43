"""CpgPanel: the slider view of a CPG motion, the joint panel of a CPG document: the base
frequency, and per joint its oscillator's offset (°), amplitude (mu, rad²: the joint swings about
√mu either side), phase (°) and frequency multiple (× the base frequency ω0).

Each value typed (Return or leaving the box) or stepped (arrow keys, wheel) is one change through
the editor (one undo step); the boxes follow the document, touches and undo included.
"""

from __future__ import annotations

import math

from PySide6.QtWidgets import QGridLayout, QGroupBox, QLabel, QScrollArea, QSpinBox, QVBoxLayout, QWidget

from robot.cpg import MAX_AMPLITUDE, MAX_BASE_FREQUENCY, MAX_MULTIPLE
from widgets.fine_controls import NumberBox
from widgets.models import OscillatorEdits, Shown
from widgets.qt_utils import signals_blocked

COLUMNS = ("offset", "amplitude", "phase", "multiple")
HEADERS = ("offset °", "μ", "phase °", "× ω0")
HEADER_TIPS = ("the angle the joint oscillates around", "amplitude μ (rad²): the joint swings about √μ either side",
               "the joint's lead over the clock", "frequency multiple: the joint runs at this many times ω0")


def _box(low: float, high: float, decimals: int, step: float, suffix: str = "") -> NumberBox:
    box = NumberBox()
    box.setRange(low, high)
    box.setDecimals(decimals)
    box.setSingleStep(step)
    box.setSuffix(suffix)
    box.setButtonSymbols(NumberBox.ButtonSymbols.NoButtons)  # arrow keys and the wheel still step
    box.setMaximumWidth(64)
    return box


class CpgPanel(QScrollArea):
    def __init__(self, state: Shown, edits: OscillatorEdits, parent=None):
        super().__init__(parent)
        self.editor = edits
        self.state = state
        robot = state.robot
        body = QWidget()
        column = QVBoxLayout(body)
        column.setContentsMargins(4, 4, 4, 4)
        clock = QGroupBox("Clock")
        row = QGridLayout(clock)
        self.base_frequency = _box(0.05, MAX_BASE_FREQUENCY, 3, 0.1, " rad/s")
        self.base_frequency.setMaximumWidth(100)
        self.base_frequency.setObjectName("cpg_base_frequency")
        self.base_frequency.setToolTip("ω0, the base frequency every joint's multiple multiplies; a double "
                                       "tap on the torso changes it by 1 rad/s")
        self.period = QLabel()
        self.period.setObjectName("cpg_period")
        row.addWidget(QLabel("base frequency"), 0, 0)
        row.addWidget(self.base_frequency, 0, 1)
        row.addWidget(self.period, 0, 2)
        column.addWidget(clock)
        joints = QGroupBox("Oscillators")
        grid = QGridLayout(joints)
        grid.setVerticalSpacing(2)
        grid.setHorizontalSpacing(4)
        for k, (text, tip) in enumerate(zip(HEADERS, HEADER_TIPS, strict=True)):
            header = QLabel(f"<b>{text}</b>")
            header.setToolTip(tip)
            grid.addWidget(header, 0, k + 1)
        self.boxes: dict[tuple[int, str], NumberBox | QSpinBox] = {}
        for j, name in enumerate(robot.joint_names):
            grid.addWidget(QLabel(name), j + 1, 0)
            limits = (math.degrees(robot.lower_rad[j]), math.degrees(robot.upper_rad[j]))
            offset = _box(*limits, 1, 1.0)
            offset.setToolTip(f"{name}: the angle it oscillates around; a long press moves it by 15°")
            amplitude = _box(0.0, MAX_AMPLITUDE, 3, 0.05)
            amplitude.setToolTip(f"{name}: μ, the squared swing (rad²): it swings about √μ either side; "
                                 "a medium press changes it by π/12")
            phase = _box(-360.0, 360.0, 1, 5.0)
            phase.setToolTip(f"{name}: its lead over the clock; a tap puts the swing's extreme at the push")
            multiple = QSpinBox()
            multiple.setRange(1, MAX_MULTIPLE)
            multiple.setKeyboardTracking(False)
            multiple.setMaximumWidth(52)
            multiple.setToolTip(f"{name}: it oscillates at this many times the base frequency; a double tap "
                                "changes it by one")
            for k, (field, box) in enumerate(zip(COLUMNS, (offset, amplitude, phase, multiple), strict=True)):
                box.setObjectName(f"cpg_{field}_{name}")
                box.valueChanged.connect(lambda value, joint=j, f=field: self._on_value_changed(joint, f, value))
                grid.addWidget(box, j + 1, k + 1)
                self.boxes[(j, field)] = box
        column.addWidget(joints)
        column.addStretch(1)
        self.setWidget(body)
        self.setWidgetResizable(True)
        self.setMinimumWidth(380)
        self.base_frequency.valueChanged.connect(self._on_base_frequency_changed)
        state.document_changed.connect(self._on_document_changed)
        self._on_document_changed()

    def _on_value_changed(self, joint: int, field: str, value: float) -> None:
        self.editor.set_oscillator(joint, **{field: self._to_model(field, value)})

    def _on_base_frequency_changed(self, value: float) -> None:
        self.editor.set_base_frequency(value)

    @staticmethod
    def _to_model(field: str, value: float) -> float | int:
        if field in ("offset", "phase"):
            return math.radians(value)
        return int(value) if field == "multiple" else float(value)

    @staticmethod
    def _to_view(field: str, value: float) -> float:
        if field == "phase":
            return math.degrees(math.remainder(value, 2 * math.pi))
        return math.degrees(value) if field == "offset" else value

    def _on_document_changed(self) -> None:
        try:
            motion = self.state.document.oscillators().motion
        except ValueError:
            return  # a document with no oscillators: the joint panel is on show
        with signals_blocked(self.base_frequency):
            self.base_frequency.setValue(motion.base_frequency)
        self.period.setText(f"period {motion.period_s:.2f} s")
        for (j, field), box in self.boxes.items():
            value = self._to_view(field, getattr(motion.oscillators[j], field))
            if abs(box.value() - value) > 1e-9:
                with signals_blocked(box):
                    box.setValue(value)
