"""Robot -> Set up servos...: the servo setup assistant (robot/servo_setup.py) in a dialog.  The
dialog only asks and shows; each step is a ServoSetup method, run on a worker thread (the bus is
slow: a scan pings 253 ids, a wiggle takes 1.6 s) so the window never waits on the port.

Signals: ``step_done(str)`` after a step finished (its name), for tests and the status line.
"""

from __future__ import annotations

import threading
from collections.abc import Callable
from pathlib import Path

from PySide6.QtCore import QObject, Signal
from PySide6.QtWidgets import QDialog, QGridLayout, QLabel, QLineEdit, QListWidget, QPushButton, QVBoxLayout

from app.core.backends import bus_spec, open_bus
from robot.backend import BackendError
from robot.model import RobotModel
from robot.serial.errors import SerialError
from robot.servo_setup import ServoSetup


class _Worker(QObject):
    """Runs one function off the GUI thread and hands its result (or error) back in the GUI thread."""

    finished = Signal(str, object, object)  # step, result, error message (None: it worked)

    def run(self, step: str, work: Callable[[], object]) -> None:
        def target():
            try:
                self.finished.emit(step, work(), None)
            except (SerialError, ValueError, KeyError) as exc:
                self.finished.emit(step, None, f"{type(exc).__name__}: {exc}")

        threading.Thread(target=target, name=f"servo setup: {step}", daemon=True).start()


class ServoSetupDialog(QDialog):
    step_done = Signal(str)

    def __init__(self, robot: RobotModel, toml: Path, bus_spec: str = "", parent=None):
        super().__init__(parent)
        self.setWindowTitle("Set up servos")
        self.robot, self.toml = robot, Path(toml)
        self.setup: ServoSetup | None = None
        self.scan_ids: range = range(0, 253)
        self.protocol, self.baud = "", 0
        self._worker = _Worker(self)
        self._worker.finished.connect(self._on_finished)
        column = QVBoxLayout(self)
        self.spec = QLineEdit(bus_spec)
        self.spec.setPlaceholderText("feetech:/dev/ttyUSB0@1000000 (dynamixel, feetech or hiwonder)")
        column.addWidget(self.spec)
        grid = QGridLayout()
        self.servos, self.joints = QListWidget(), QListWidget()
        self.joints.addItems(robot.joint_names)
        grid.addWidget(QLabel("Servos on the bus"), 0, 0)
        grid.addWidget(QLabel("Joints of the robot"), 0, 1)
        grid.addWidget(self.servos, 1, 0)
        grid.addWidget(self.joints, 1, 1)
        column.addLayout(grid)
        self.buttons: dict[str, QPushButton] = {}
        for name, text, slot in [
            ("scan", "1. Scan the bus", self._on_scan_clicked),
            ("wiggle", "2. Wiggle the selected servo", self._on_wiggle_clicked),
            ("assign", "   …it moved the selected joint", self._on_assign_clicked),
            ("release", "3. Go limp (pose the robot in its default posture)", self._on_release_clicked),
            ("capture", "   …the robot is posed: read the zeros", self._on_capture_clicked),
            ("probe", "4. Turn the selected joint a little", self._on_probe_clicked),
            ("same", "   …it turned the way its slider's + goes", lambda: self._on_direction_told(True)),
            ("opposite", "   …it turned the other way", lambda: self._on_direction_told(False)),
            ("limits", "5. Write the model's joint ranges into the servos", self._on_limits_clicked),
            ("save", f"6. Write {self.toml.name}", self._on_save_clicked),
        ]:
            button = QPushButton(text)
            button.clicked.connect(slot)
            column.addWidget(button)
            self.buttons[name] = button
        self.status = QLabel("Disconnect the robot first: the assistant opens the port itself.")
        self.status.setWordWrap(True)
        column.addWidget(self.status)
        self._turned: dict[str, int] = {}

    # -- slots: each starts a step ------------------------------------------------------------

    def _run(self, step: str, work: Callable[[], object]) -> None:
        if self.setup is None and step != "scan":
            self.status.setText("Scan the bus first.")
            return
        for button in self.buttons.values():
            button.setEnabled(False)
        self.status.setText(f"{step}…")
        self._worker.run(step, work)

    def _selected_servo(self) -> int | None:
        item = self.servos.currentItem()
        return None if item is None else int(item.text().split()[0])

    def _selected_joint(self) -> str | None:
        item = self.joints.currentItem()
        return None if item is None else item.text()

    def _on_scan_clicked(self) -> None:
        text = self.spec.text()
        self._run("scan", lambda: self._scan(text))

    def _on_wiggle_clicked(self) -> None:
        servo_id = self._selected_servo()
        self._run("wiggle", lambda: self.setup.wiggle(servo_id))

    def _on_assign_clicked(self) -> None:
        servo_id, joint = self._selected_servo(), self._selected_joint()
        self._run("assign", lambda: self.setup.assign(servo_id, joint))

    def _on_release_clicked(self) -> None:
        self._run("release", lambda: self.setup.release())

    def _on_capture_clicked(self) -> None:
        self._run("capture", lambda: self.setup.capture_reference())

    def _on_probe_clicked(self) -> None:
        joint = self._selected_joint()
        self._run("probe", lambda: self._turned.__setitem__(joint, self.setup.probe_direction(joint)))

    def _on_direction_told(self, same: bool) -> None:
        joint = self._selected_joint()
        self._run("direction", lambda: self.setup.set_direction(joint, same, self._turned.get(joint, 1)))

    def _on_limits_clicked(self) -> None:
        self._run("limits", lambda: self.setup.write_limits())

    def _on_save_clicked(self) -> None:
        self._run("save", lambda: self.setup.write_toml(self.toml, self.protocol, self.baud))

    # -- the work, off the GUI thread ------------------------------------------------------------

    def _scan(self, text: str):
        try:
            spec = bus_spec(text)
        except BackendError as exc:
            raise ValueError(str(exc)) from None
        if self.setup is not None:
            self.setup.bus.port.close()
        self.protocol, self.baud = spec.kind, spec.baud
        self.setup = ServoSetup(self.robot, open_bus(spec, self.robot))
        return self.setup.scan(self.scan_ids)

    # -- back in the GUI thread --------------------------------------------------------------------

    def _on_finished(self, step: str, result, error: str | None) -> None:
        for button in self.buttons.values():
            button.setEnabled(True)
        if error is not None:
            self.status.setText(f"{step} failed: {error}")
        else:
            self.status.setText(f"{step}: done")
            self._show_servos()
        self.step_done.emit(step)

    def _show_servos(self) -> None:
        if self.setup is None:
            return
        row = self.servos.currentRow()
        self.servos.clear()
        for servo in self.setup.found:
            joint = self.setup.joint_of.get(servo.servo_id, "?")
            way = {1: "", -1: ", reversed"}.get(self.setup.directions.get(joint, 0), "")
            self.servos.addItem(f"{servo.servo_id} ({servo.model}) → {joint}{way}")
        self.servos.setCurrentRow(max(0, row))

    def done(self, result: int) -> None:
        if self.setup is not None:
            self.setup.bus.port.close()
            self.setup = None
        super().done(result)
