"""JointPanel: one slider and one spin box (degrees) per joint, generated from the robot
description and grouped by limb in collapsible boxes.

Dragging a slider previews the posture; releasing it (or finishing a spin-box edit) commits one
change through ``commit(joint, angle_rad)``, which the window wraps in an undo step.

With a robot connected, each row also has a power toggle: a joint switched off goes limp and can
be moved by hand; switched on, it holds where it was put.

Signals:
    joint_selected(int)   the user focused a joint's row (its curve is shown on the timeline)
    power_toggled(int, bool)  the user switched a joint's torque on or off
"""

from __future__ import annotations

import math

from PySide6.QtCore import QTimer, Signal
from PySide6.QtWidgets import (
    QCheckBox,
    QDoubleSpinBox,
    QGridLayout,
    QGroupBox,
    QLabel,
    QScrollArea,
    QSlider,
    QVBoxLayout,
    QWidget,
)

from widgets.fine_controls import AngleSpinBox, FineSlider
from widgets.models import JointEdits, Shown
from widgets.qt_utils import signals_blocked

STEPS_PER_DEGREE = 10
PLAYING_REFRESH_MS = 40


class JointPanel(QScrollArea):
    joint_selected = Signal(int)
    power_toggled = Signal(int, bool)

    def __init__(self, state: Shown, edits: JointEdits, parent=None):
        super().__init__(parent)
        self.editor = edits
        self.state = state
        self.sliders: dict[int, QSlider] = {}
        self.spins: dict[int, QDoubleSpinBox] = {}
        self.boxes: dict[str, QGroupBox] = {}
        self.power: dict[int, QCheckBox] = {}
        self._showing = False
        self._refresh = QTimer(self)  # while playing: the next redraw of the numbers
        self._refresh.setSingleShot(True)
        self._refresh.setInterval(PLAYING_REFRESH_MS)
        self._refresh.timeout.connect(self._on_refresh)
        body = QWidget()
        column = QVBoxLayout(body)
        column.setContentsMargins(4, 4, 4, 4)
        for group, names in state.robot.groups.items():
            column.addWidget(self._group_box(group, names))
        column.addStretch(1)
        self.setWidget(body)
        self.setWidgetResizable(True)
        self.setMinimumWidth(380)
        state.posture_changed.connect(self._on_posture_changed)
        state.live_changed.connect(self._on_live_changed)
        self._on_posture_changed()

    def _group_box(self, group: str, names: list[str]) -> QGroupBox:
        box = QGroupBox(group.replace("_", " "))
        box.setCheckable(True)
        box.setChecked(True)
        grid = QGridLayout(box)
        grid.setContentsMargins(6, 4, 6, 4)
        grid.setVerticalSpacing(2)
        rows: list[QWidget] = []
        for row, name in enumerate(names):
            joint = self.state.robot.joints[self.state.robot.joint_index[name]]
            label = QLabel(name)
            slider = FineSlider()
            slider.setRange(round(math.degrees(joint.min_rad) * STEPS_PER_DEGREE),
                            round(math.degrees(joint.max_rad) * STEPS_PER_DEGREE))
            slider.setObjectName(f"slider_{name}")
            slider.setSingleStep(1)  # 0.1° per arrow key or wheel notch
            slider.setPageStep(STEPS_PER_DEGREE)  # 1° per Page Up/Down
            slider.setToolTip(f"{name}: {math.degrees(joint.min_rad):.0f} .. {math.degrees(joint.max_rad):.0f}°; "
                              "hold Shift while dragging for 10× finer; arrow keys 0.1°, wheel 0.3°, Page Up/Down 1°")
            spin = AngleSpinBox()
            spin.setRange(math.degrees(joint.min_rad), math.degrees(joint.max_rad))
            spin.setObjectName(f"spin_{name}")
            index = joint.index
            slider.sliderMoved.connect(lambda value, j=index: self._on_slider_moved(j, value))
            slider.sliderReleased.connect(lambda j=index: self._on_slider_released(j))
            slider.valueChanged.connect(lambda value, j=index: self._on_slider_value_changed(j, value))
            spin.editingFinished.connect(lambda j=index: self._on_spin_finished(j))
            slider.sliderPressed.connect(lambda j=index: self.joint_selected.emit(j))
            power = QCheckBox()
            power.setChecked(True)
            power.setToolTip(f"Torque of {name}: off = limp, move it by hand")
            power.setVisible(False)
            power.toggled.connect(lambda on, j=index: self.power_toggled.emit(j, on))
            grid.addWidget(power, row, 0)
            grid.addWidget(label, row, 1)
            grid.addWidget(slider, row, 2)
            grid.addWidget(spin, row, 3)
            rows.extend([label, slider, spin])
            self.power[index] = power
            self.sliders[index] = slider
            self.spins[index] = spin
        box.toggled.connect(lambda on, widgets=rows: [w.setVisible(on) for w in widgets] and None)
        self.boxes[group] = box
        return box

    def show_power(self, visible: bool) -> None:
        """Show the power toggles (a robot is connected) or hide them."""
        for box in self.power.values():
            box.setVisible(visible)

    def _on_live_changed(self) -> None:
        live = self.state.live
        if live is None:
            return
        for joint, box in self.power.items():
            if box.isChecked() != bool(live.powered[joint]):
                with signals_blocked(box):
                    box.setChecked(bool(live.powered[joint]))

    @staticmethod
    def _to_rad(value: int) -> float:
        return math.radians(value / STEPS_PER_DEGREE)

    def _on_slider_moved(self, joint: int, value: int) -> None:
        self.editor.preview_joint(joint, self._to_rad(value))

    def _on_slider_released(self, joint: int) -> None:
        self.editor.set_joint(joint, self._to_rad(self.sliders[joint].value()))

    def _on_slider_value_changed(self, joint: int, value: int) -> None:
        if not self._showing and not self.sliders[joint].isSliderDown():  # keyboard / page steps: commit at once
            self.editor.set_joint(joint, self._to_rad(value))

    def _on_spin_finished(self, joint: int) -> None:
        self.editor.set_joint(joint, math.radians(self.spins[joint].value()))

    def _on_posture_changed(self) -> None:
        """Show the posture.  While a motion plays the numbers are redrawn at most every
        ``PLAYING_REFRESH_MS`` (nobody reads a number changing a hundred times a second; the last
        posture is always shown), and only the rows whose shown value changes are touched."""
        if self.editor.playing:
            if self._refresh.isActive():
                return
            self._refresh.start()
        self._show_posture()

    def _on_refresh(self) -> None:
        if self.editor.playing:
            self._show_posture()

    def _show_posture(self) -> None:
        posture = self.state.displayed_posture()
        self._showing = True  # the sliders' valueChanged is ours, not the user's
        try:
            for joint, slider in self.sliders.items():
                degrees = math.degrees(posture[joint])
                steps = round(degrees * STEPS_PER_DEGREE)
                if steps != slider.value() and not slider.isSliderDown():
                    slider.setValue(steps)
                spin = self.spins[joint]
                if round(degrees, 1) != spin.value():  # the spin box keeps one decimal
                    spin.setValue(degrees)
        finally:
            self._showing = False
