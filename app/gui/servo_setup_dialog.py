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
from PySide6.QtWidgets import (
    QDialog,
    QGridLayout,
    QLabel,
    QLineEdit,
    QListWidget,
    QMessageBox,
    QPushButton,
    QVBoxLayout,
)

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
                self.finished.emit(step, None, str(exc) or type(exc).__name__)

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
        self.status = QLabel("Type the bus (protocol:port@baud) and scan it. The assistant opens the port "
                             "itself: a robot connected on that port is disconnected first (Robot → Disconnect).")
        self.status.setWordWrap(True)
        column.addWidget(self.status)
        self._turned: dict[str, int] = {}
        self._saved = True  # nothing found or set up yet that Write would keep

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
        if not text.strip():
            raise ValueError("type the bus first, e.g. feetech:/dev/ttyUSB0@1000000 "
                             "(dynamixel, feetech or hiwonder)")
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
            self.status.setText(self._told(step, result))
            self._saved = step == "save" or (self._saved and step in ("scan", "wiggle", "probe"))
            self._show_servos()
        self.step_done.emit(step)

    def _told(self, step: str, result) -> str:
        """What a finished step found or did, and what comes next."""
        setup = self.setup
        assigned = len(setup.joint_of) if setup is not None else 0
        if step == "scan":
            if not setup.found:
                return "No servo answered: check the cable, the servos' power, the protocol and the baud rate."
            ids = ", ".join(str(s.servo_id) for s in setup.found[:12]) + (" …" if len(setup.found) > 12 else "")
            return (f"Found {len(setup.found)} servos (ids {ids}). Select one and wiggle it to tell which "
                    "joint it drives.")
        if step == "wiggle":
            return (f"Servo {self._selected_servo()} wiggled: select the joint that moved, then "
                    "“…it moved the selected joint”.")
        if step == "assign":
            return (f"Servo {self._selected_servo()} drives {self._selected_joint()} ({assigned} of "
                    f"{self.robot.n_joints} joints have a servo).")
        if step == "release":
            return (f"{assigned} servos are limp: pose the robot in its default posture by hand, then read "
                    "the zeros.")
        if step == "capture":
            return f"Zeros read for {len(result)} joints. Now check each joint's direction (step 4)."
        if step == "probe":
            return f"{self._selected_joint()} turned a little: which way, against its slider's + ?"
        if step == "direction":
            joint = self._selected_joint()
            way = "reversed" if setup.directions.get(joint, 1) < 0 else "as the model"
            return f"{joint} turns {way}."
        if step == "limits":
            return f"The model's joint ranges are written into {len(result)} servos."
        if step == "save":
            return f"Wrote {self.toml} ({len(result)} joints): connect the robot to use it."
        return f"{step}: done"

    def reject(self) -> None:
        """Esc or Close: work not written to robot.toml is asked about before it is dropped."""
        if not self._saved and self.setup is not None and self.setup.joint_of:
            answer = QMessageBox.question(
                self, "Set up servos", f"{len(self.setup.joint_of)} servos are set up but not written to "
                f"{self.toml.name}. Close and drop them?",
                QMessageBox.StandardButton.Discard | QMessageBox.StandardButton.Cancel,
                QMessageBox.StandardButton.Cancel)
            if answer != QMessageBox.StandardButton.Discard:
                return
        super().reject()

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
