"""Robot -> Set up servos...: the servo setup assistant (robot/servo_setup.py) in a dialog.  The
dialog only asks and shows; each step is a ServoSetup method, run on a worker thread (the bus is
slow: a scan pings 253 ids, a wiggle takes 1.6 s) so the window never waits on the port.

It stands at the right of its window, so the robot in the view stays in sight, and the view shows
what the user is asked about: the posture to pose the robot in, and the way a joint's slider +
goes while its servo turns.  After a step it says what was found or done and what comes next, and
offers what comes next (the next servo to wiggle, the joint robot.toml says it drives, the next
joint whose direction is to check).  Once robot.toml is written, the robot model in memory uses it
and the editor can connect to the servos set up.

Signals: ``step_done(str)`` after a step finished (its name), for tests and the status line.
"""

from __future__ import annotations

import math
import threading
from collections.abc import Callable
from pathlib import Path

import numpy as np
from PySide6.QtCore import QObject, Qt, Signal
from PySide6.QtWidgets import (
    QDialog,
    QGridLayout,
    QLabel,
    QLineEdit,
    QListWidget,
    QListWidgetItem,
    QMessageBox,
    QPushButton,
    QVBoxLayout,
)

from app.core.backends import bus_spec, open_bus
from robot.backend import BackendError
from robot.model import RobotModel
from robot.servo_setup import PROBE_RAD, ServoSetup, make_user_copy

JOINT = Qt.ItemDataRole.UserRole  # a joint list item's joint name, a servo list item's id
PING_S = 0.02  # ServoSetup.scan's wait for each id
STATUS_LINES = 4  # the status keeps this height, so the buttons never move under the pointer


class _Worker(QObject):
    """Runs one function off the GUI thread and hands its result (or error) back in the GUI thread."""

    finished = Signal(str, object, object)  # step, result, error message (None: it worked)

    def run(self, step: str, work: Callable[[], object]) -> None:
        def target():
            try:
                result = work()
            except Exception as exc:  # any failure is told and gives the buttons back
                self.finished.emit(step, None, str(exc) or type(exc).__name__)
            else:
                self.finished.emit(step, result, None)

        threading.Thread(target=target, name=f"servo setup: {step}", daemon=True).start()


def _show_on(window) -> Callable[[np.ndarray | None], None] | None:
    """How to show a posture in ``window``'s robot view (None: no such view)."""
    state = getattr(window, "state", None)
    return getattr(state, "set_preview", None)


def _connect_on(window) -> Callable[[str], None] | None:
    """How ``window`` connects its robot to a backend spec (None: it cannot)."""
    connector = getattr(getattr(window, "robot_menu", None), "connector", None)
    if connector is None:
        return None

    def connect(spec: str) -> None:
        bar = window.statusBar()
        try:
            connector.connect(spec)
        except BackendError as exc:
            bar.showMessage(str(exc), 8000)
            return
        bar.showMessage(f"Connecting {spec}… (Esc cancels)")

    return connect


class ServoSetupDialog(QDialog):
    step_done = Signal(str)

    def __init__(self, robot: RobotModel, toml: Path, bus_spec: str = "", parent=None,
                 show: Callable[[np.ndarray | None], None] | None = None,
                 connect: Callable[[str], None] | None = None, user_copy: bool = False):
        super().__init__(parent)
        self.setWindowTitle("Set up servos")
        self.robot, self.toml = robot, Path(toml)
        self.user_copy = user_copy  # ``toml`` is the user's copy of a bundled robot (made on the first write)
        self.setup: ServoSetup | None = None
        self.scan_ids: range = range(0, 253)
        self.protocol, self.baud = "", 0
        self._show = show if show is not None else _show_on(parent)
        self._connect = connect if connect is not None else _connect_on(parent)
        self._worker = _Worker(self)
        self._worker.finished.connect(self._on_finished)
        self._turned: dict[str, int] = {}  # joint -> the way its last probe turned its servo
        self._checked: set[str] = set()  # joints whose direction the user told
        self._note = ""  # what the last step changed besides its own result
        self._subject: tuple[int | None, str | None] = (None, None)  # the servo and joint of the step running
        self._posing = False  # between going limp and reading the zeros: the view shows the pose
        self._saved = True  # nothing found or set up yet that Write would keep
        self._written = False
        self._placed = False
        self._spec_to_connect = ""

        column = QVBoxLayout(self)
        self.spec = QLineEdit(bus_spec)
        self.spec.setPlaceholderText("feetech:/dev/ttyUSB0@1000000 (dynamixel, feetech or hiwonder)")
        column.addWidget(self.spec)
        grid = QGridLayout()
        self.servos, self.joints = QListWidget(), QListWidget()
        for name in robot.joint_names:
            item = QListWidgetItem(name)
            item.setData(JOINT, name)
            self.joints.addItem(item)
        metrics = self.fontMetrics()
        for box, widest in ((self.servos, "21 (XM430-W350) → RkneePitch1, reversed"),
                            (self.joints, "RshoulderPitch ← 21 ✓ reversed")):
            box.setMinimumWidth(metrics.horizontalAdvance(widest) + 4 * metrics.averageCharWidth())
            box.setMinimumHeight(15 * metrics.lineSpacing())
        self.joints.currentRowChanged.connect(lambda _row: self._show_selected_joint())
        grid.addWidget(QLabel("Servos on the bus"), 0, 0)
        grid.addWidget(QLabel("Joints of the robot"), 0, 1)
        grid.addWidget(self.servos, 1, 0)
        grid.addWidget(self.joints, 1, 1)
        column.addLayout(grid, 1)
        shown = "the view shows" if self._show is not None else "its slider's + goes"
        self.buttons: dict[str, QPushButton] = {}
        for name, text, slot in [
            ("scan", "1. Scan the bus", self._on_scan_clicked),
            ("wiggle", "2. Wiggle the selected servo", self._on_wiggle_clicked),
            ("assign", "   …it moved the selected joint", self._on_assign_clicked),
            ("release", "3. Go limp (pose the robot in its default posture)", self._on_release_clicked),
            ("capture", "   …the robot is posed: read the zeros", self._on_capture_clicked),
            ("probe", "4. Turn the selected joint a little", self._on_probe_clicked),
            ("same", f"   …it turned the way {shown}", lambda: self._on_direction_told(True)),
            ("opposite", "   …it turned the other way", lambda: self._on_direction_told(False)),
            ("read_limits", "5. Read the servos' limits", self._on_read_limits_clicked),
            ("limits", "   …write the model's joint ranges into the servos", self._on_limits_clicked),
            ("save", f"6. Write {self.toml.name}", self._on_save_clicked),
            ("connect", "7. Connect the editor to these servos", self._on_connect_clicked),
        ]:
            button = QPushButton(text)
            button.clicked.connect(slot)
            column.addWidget(button)
            self.buttons[name] = button
        self.buttons["connect"].setVisible(self._connect is not None)
        self.status = QLabel("Type the bus (protocol:port@baud) and scan it. The assistant opens the port "
                             "itself: a robot connected on that port is disconnected first (Robot → Disconnect)."
                             + (f" {robot.name} is a robot the program ships: what is set up is written to your "
                                f"copy of it, {self.toml}." if user_copy else ""))
        self.status.setWordWrap(True)
        self.status.setAlignment(Qt.AlignmentFlag.AlignLeft | Qt.AlignmentFlag.AlignTop)
        self.status.setMinimumHeight(STATUS_LINES * metrics.lineSpacing() + 4)
        column.addWidget(self.status)
        self._enable()

    # -- where it stands ----------------------------------------------------------------------

    def showEvent(self, event) -> None:
        super().showEvent(event)
        if not self._placed:
            self._placed = True
            self._place()

    def _place(self) -> None:
        """At the right edge of the window (over its side panels), within its screen, so the robot
        in the view stays in sight."""
        window = self.parentWidget()
        if window is None:
            return
        frame, outer = self.frameGeometry(), window.window().frameGeometry()
        screen = (window.screen() or self.screen()).availableGeometry()
        x = min(outer.right(), screen.right()) - frame.width() + 1
        y = outer.top() + (outer.height() - frame.height()) // 2
        x = max(screen.left(), x)
        y = max(screen.top(), min(y, screen.bottom() - frame.height() + 1))
        self.move(x + (self.x() - frame.x()), y + (self.y() - frame.y()))

    # -- slots: each starts a step ------------------------------------------------------------

    def _run(self, step: str, work: Callable[[], object], doing: str,
             servo_id: int | None = None, joint: str | None = None) -> None:
        self._subject = (servo_id, joint)
        for button in self.buttons.values():
            button.setEnabled(False)
        self.status.setText(doing)
        self._worker.run(step, work)

    def _refuse(self, text: str) -> None:
        self.status.setText(text)

    def _selected_servo(self) -> int | None:
        item = self.servos.currentItem()
        return None if item is None else int(item.data(JOINT))

    def _selected_joint(self) -> str | None:
        item = self.joints.currentItem()
        return None if item is None else str(item.data(JOINT))

    def _on_scan_clicked(self) -> None:
        text = self.spec.text()
        ids = self.scan_ids
        about = max(1, round(len(ids) * PING_S))
        self._run("scan", lambda: self._scan(text),
                  f"Scanning ids {ids.start}–{ids.stop - 1} on {text.strip() or '…'} (about {about} s)…")

    def _on_wiggle_clicked(self) -> None:
        servo_id = self._selected_servo()
        if self.setup is None or servo_id is None:
            return self._refuse("Scan the bus first (step 1), then select a servo in the list on the left.")
        self._run("wiggle", lambda: self.setup.wiggle(servo_id),
                  f"Servo {servo_id} moves a little each way and back: watch which joint moves…", servo_id)

    def _on_assign_clicked(self) -> None:
        servo_id, joint = self._selected_servo(), self._selected_joint()
        if self.setup is None or servo_id is None:
            return self._refuse("Scan the bus first (step 1), then select a servo in the list on the left.")
        if joint is None:
            return self._refuse(f"Select the joint servo {servo_id} moved in the list on the right, then "
                                "“…it moved the selected joint”.")
        had = {j: i for i, j in self.setup.joint_of.items()}.get(joint)
        drove = self.setup.joint_of.get(servo_id)
        notes = []
        if had is not None and had != servo_id:
            notes.append(f"servo {had} no longer drives {joint}")
        if drove is not None and drove != joint:
            notes.append(f"{drove} has no servo now")
        self._note = f" ({'; '.join(notes)})" if notes else ""
        self._run("assign", lambda: self.setup.assign(servo_id, joint), "", servo_id, joint)

    def _on_release_clicked(self) -> None:
        if self.setup is None or not self.setup.joint_of:
            return self._refuse("Tell which joint each servo drives first (step 2): only those go limp.")
        self._show_posture(self._reference())
        self._run("release", lambda: self.setup.release(), "Switching the servos' torque off…")

    def _on_capture_clicked(self) -> None:
        if self.setup is None or not self.setup.joint_of:
            return self._refuse("Tell which joint each servo drives first (step 2).")
        self._run("capture", lambda: self.setup.capture_reference(), "Reading where each servo stands…")

    def _on_probe_clicked(self) -> None:
        joint = self._joint_with_zero()
        if joint is None:
            return
        self._show_turned(joint)
        self._run("probe", lambda: self._turned.__setitem__(joint, self.setup.probe_direction(joint)),
                  f"{joint} turns a little and back: watch which way it turns"
                  + (" (the view shows its slider's + way)…" if self._show is not None else "…"), joint=joint)

    def _on_direction_told(self, same: bool) -> None:
        joint = self._joint_with_zero()
        if joint is None:
            return
        if joint not in self._turned:
            return self._refuse(f"Turn {joint} first (step 4), then say which way it turned.")
        turned = self._turned.pop(joint)
        self._run("direction", lambda: self.setup.set_direction(joint, same, turned), "", joint=joint)

    def _on_read_limits_clicked(self) -> None:
        if self._needs_zeros("its limits as joint angles"):
            self._run("read_limits", lambda: self.setup.read_limits(), "Reading the servos' position limits…")

    def _on_limits_clicked(self) -> None:
        if self._needs_zeros("the model's joint ranges into them"):
            self._run("limits", lambda: self.setup.write_limits(), "Writing the joint ranges into the servos…")

    def _on_save_clicked(self) -> None:
        if self._needs_zeros(self.toml.name):
            self._run("save", lambda: self._save(), f"Writing {self.toml}…")

    def _on_connect_clicked(self) -> None:
        spec = self.spec.text().strip()
        if not self._written or not self._saved:
            return self._refuse(f"Write {self.toml.name} first (step 6): the editor connects with the servos "
                                "it names.")
        unset = [j for j in self.robot.joint_names if j not in self.robot.servos]
        if unset:
            return self._refuse(f"{', '.join(unset[:4])}{' …' if len(unset) > 4 else ''} "
                                f"{'has' if len(unset) == 1 else 'have'} no servo in {self.toml.name}: tell which "
                                "servo drives each (step 2) and write again, then connect.")
        self._spec_to_connect = spec
        self._run("hold", lambda: self.setup.hold(), "The servos take their torque again, where they stand…")

    def _joint_with_zero(self) -> str | None:
        """The joint selected, if its zero is read; else None, and the user is told what to do."""
        joint = self._selected_joint()
        if self.setup is None or not self.setup.reference_ticks:
            self._refuse("Read the zeros first (step 3): the joint then turns from where it stands.")
            return None
        if joint is None:
            self._refuse("Select a joint in the list on the right.")
            return None
        if joint not in self.setup.reference_ticks:
            self._refuse(f"{joint} has no servo with a zero read: tell which servo drives it (step 2) and "
                         "read the zeros (step 3).")
            return None
        return joint

    def _needs_zeros(self, what: str) -> bool:
        if self.setup is None or not self.setup.servo_specs():
            self._refuse(f"Read the zeros first (step 3): a servo's angle becomes a joint angle with its zero, "
                         f"before {what}.")
            return False
        return True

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
            self.setup = None
        self.protocol, self.baud = spec.kind, spec.baud
        self.setup = ServoSetup(self.robot, open_bus(spec, self.robot))
        return self.setup.scan(self.scan_ids, PING_S)

    def _save(self):
        if self.user_copy:
            make_user_copy(self.robot, self.toml)  # the program's own resources/ are never written
        specs = self.setup.write_toml(self.toml, self.protocol, self.baud)
        self.setup.adopt(self.toml)
        return specs

    # -- back in the GUI thread --------------------------------------------------------------------

    def _on_finished(self, step: str, result, error: str | None) -> None:
        if step == "hold" and error is None and self.setup is not None:
            self.step_done.emit(step)
            self.accept()  # lets go of the port
            self._connect(self._spec_to_connect)
            return
        if error is not None:
            self.status.setText(f"{step} failed: {error}")
        elif self.setup is not None:
            self._saved = step == "save" or (self._saved and step in ("scan", "wiggle", "probe", "read_limits"))
            self._written = self._written or step == "save"
            if step == "direction":
                self._checked.add(self._subject[1])
            self._posing = step == "release" or (self._posing and step not in ("capture", "scan"))
            self._show_servos()
            self._offer_next(step)
            self.status.setText(self._told(step, result))
            if step == "direction":
                self._show_posture(self._reference())
        self._note = ""
        self._enable()
        self.step_done.emit(step)

    def _enable(self) -> None:
        for button in self.buttons.values():
            button.setEnabled(True)

    def _offer_next(self, step: str) -> None:
        """Select what the next step works on."""
        setup = self.setup
        if step == "scan" and setup.found:
            self.servos.setCurrentRow(0)
            guess = self._guess(setup.found[0].servo_id)
            self.joints.setCurrentRow(-1 if guess is None else self.robot.joint_index[guess])
        if step == "assign":
            rows = [k for k in range(self.servos.count())
                    if int(self.servos.item(k).data(JOINT)) not in setup.joint_of]
            later = [k for k in rows if k > self.servos.currentRow()] or rows
            if later:
                self.servos.setCurrentRow(later[0])
                guess = self._guess(int(self.servos.item(later[0]).data(JOINT)))
                self.joints.setCurrentRow(-1 if guess is None else self.robot.joint_index[guess])
        if step in ("capture", "direction"):
            todo = self._unchecked()
            if todo:
                self.joints.setCurrentRow(self.robot.joint_index[todo[0]])

    def _guess(self, servo_id: int) -> str | None:
        """The joint robot.toml says ``servo_id`` drives, if that joint has no servo yet."""
        taken = set(self.setup.joint_of.values())
        named = [j for j, spec in self.robot.servos.items() if spec.id == servo_id and j not in taken]
        return named[0] if named else None

    def _unchecked(self) -> list[str]:
        """Joints with a zero read whose direction is still to check, in the robot's order."""
        return [j for j in self.robot.joint_names if j in self.setup.reference_ticks and j not in self._checked]

    def _told(self, step: str, result) -> str:
        """What a finished step found or did, and what comes next."""
        setup = self.setup
        assigned = len(setup.joint_of)
        if step == "scan":
            if not setup.found:
                return "No servo answered: check the cable, the servos' power, the protocol and the baud rate."
            ids = ", ".join(str(s.servo_id) for s in setup.found[:12]) + (" …" if len(setup.found) > 12 else "")
            guess = self._guess(setup.found[0].servo_id)
            hint = f" ({self.toml.name} says {guess}: selected)" if guess else ""
            return (f"Found {len(setup.found)} servos (ids {ids}). Wiggle each to tell which joint it drives: "
                    f"servo {setup.found[0].servo_id} first{hint}.")
        servo_id, joint = self._subject
        if step == "wiggle":
            return (f"Servo {servo_id} wiggled: select the joint that moved, then "
                    "“…it moved the selected joint” (Wiggle again if you missed it).")
        if step == "assign":
            said = (f"Servo {servo_id} drives {joint} ({assigned} of {self.robot.n_joints} joints have a "
                    f"servo){self._note}.")
            following = self._selected_servo()
            if following is not None and following not in setup.joint_of:
                guess = self._guess(following)
                hint = f" ({self.toml.name} says {guess}: selected)" if guess else ""
                return f"{said} Next: wiggle servo {following}{hint}."
            return f"{said} Every servo found drives a joint: next, step 3."
        if step == "release":
            where = " as the view shows" if self._show is not None else ""
            return (f"{assigned} servos are limp: pose the robot by hand{where} (its default posture), then "
                    "read the zeros.")
        if step == "capture":
            todo = self._unchecked()
            return (f"Zeros read for {len(result)} joints. Now check each joint's direction (step 4): "
                    f"{todo[0] if todo else 'a joint'} is selected.")
        if step == "probe":
            where = "the way the view shows" if self._show is not None else "the way its slider's + goes"
            return f"{joint} turned a little and back: did it turn {where}, or the other way?"
        if step == "direction":
            way = "reversed" if setup.directions.get(joint, 1) < 0 else "as the model"
            todo = self._unchecked()
            then = (f" Next: {todo[0]} (selected), step 4." if todo
                    else " Every direction is checked: next, step 5 or 6.")
            return f"{joint} turns {way} ({len(self._checked)} of {len(setup.reference_ticks)} checked).{then}"
        if step == "read_limits":
            return self._limits_told(result)
        if step == "limits":
            return (f"The model's joint ranges are written into {len(result)} servos: they now refuse to go "
                    "beyond them.")
        if step == "save":
            return self._saved_told(result)
        return f"{step}: done"

    def _limits_told(self, limits: dict[str, tuple[float, float]]) -> str:
        robot, travel = self.robot, self.setup.travel()
        narrow, by_travel = [], 0
        for joint, (low, high) in limits.items():
            k = robot.joint_index[joint]
            if low > robot.lower_rad[k] + 0.01 or high < robot.upper_rad[k] - 0.01:
                ends = (low > robot.lower_rad[k] + 0.01 and abs(low - travel[joint][0]) < 0.01) or \
                       (high < robot.upper_rad[k] - 0.01 and abs(high - travel[joint][1]) < 0.01)
                by_travel += ends
                narrow.append(f"{joint} {math.degrees(low):.0f}..{math.degrees(high):.0f}° (model "
                              f"{math.degrees(robot.lower_rad[k]):.0f}..{math.degrees(robot.upper_rad[k]):.0f}°"
                              + (", its travel)" if ends else ")"))
        for k in range(self.joints.count()):
            item = self.joints.item(k)
            joint = item.data(JOINT)
            if joint in limits:
                low, high = limits[joint]
                item.setToolTip(f"{joint}: its servo allows {math.degrees(low):.1f}..{math.degrees(high):.1f}°")
        if not narrow:
            wide = [joint for joint, (low, high) in limits.items()
                    if low < robot.lower_rad[robot.joint_index[joint]] - 0.01
                    or high > robot.upper_rad[robot.joint_index[joint]] + 0.01]
            if not wide:
                return f"The {len(limits)} servos allow their joints' ranges, no more."
            return (f"{len(wide)} of {len(limits)} servos allow more than their joint's range ({wide[0]} "
                    f"{math.degrees(limits[wide[0]][0]):.0f}..{math.degrees(limits[wide[0]][1]):.0f}°): write the "
                    "ranges into them to keep each within its joint's.")
        then = ("A servo cannot turn beyond its travel: the robot cannot reach those ends of the model's range."
                if by_travel == len(narrow) else "Writing the ranges widens those set narrower, within each travel.")
        return (f"{len(narrow)} of {len(limits)} servos allow less than the model's range: "
                + "; ".join(narrow[:2]) + (" …" if len(narrow) > 2 else "") + f". {then}")

    def _saved_told(self, specs) -> str:
        reversed_ = sum(1 for s in specs.values() if s.direction < 0)
        told = [f"Wrote {self.toml} ({len(specs)} joints, {reversed_} reversed)."]
        if self.user_copy:
            told.append(f"It is your copy of {self.robot.name} (the program's own files are never written): "
                        "the editor uses it from now on, in this session and the next.")
        unchecked = [j for j in specs if j not in self._checked]
        if unchecked:
            told.append(f"Direction not checked, taken as the model's: {', '.join(unchecked[:4])}"
                        + (" …" if len(unchecked) > 4 else "") + ".")
        unset = self.setup.unset
        if unset:
            told.append("No servo now for " + "; ".join(
                f"{j} (servo {i} drives {taker})" for j, (i, taker) in list(unset.items())[:3])
                + (" …" if len(unset) > 3 else "") + ": set them up before connecting.")
        missing = [j for j in self.robot.joint_names if j not in specs and j not in unset]
        if missing:
            told.append(f"{len(missing)} joints keep the servo the file named before ({', '.join(missing[:3])}"
                        + (" …" if len(missing) > 3 else "") + ").")
        spec = self.spec.text().strip()
        if self._connect is not None:
            told.append("Next: 7. Connect the editor to these servos.")
        else:
            told.append(f"Next: connect with main.py edit --robot {self.toml.parent} --backend {spec}.")
        return " ".join(told)

    # -- what the view shows ---------------------------------------------------------------------

    def _show_posture(self, posture: np.ndarray | None) -> None:
        if self._show is not None:
            self._show(None if posture is None else np.asarray(posture, dtype=float).copy())

    def _reference(self) -> np.ndarray:
        return self.setup.reference_rad if self.setup is not None else self.robot.default_posture

    def _show_turned(self, joint: str) -> None:
        """The reference posture with ``joint`` turned its slider's + way (as a probe turns it)."""
        posture = self._reference().copy()
        posture[self.robot.joint_index[joint]] += PROBE_RAD
        self._show_posture(posture)

    def _show_selected_joint(self) -> None:
        """The view shows the joint selected turned its slider's + way (which part it is, which way
        + goes), except while the robot is posed (the view shows the pose) or a step runs."""
        joint = self._selected_joint()
        if joint is not None and not self._posing and self.buttons["scan"].isEnabled():
            self._show_turned(joint)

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
            item = QListWidgetItem(f"{servo.servo_id} ({servo.model}) → {joint}{way}")
            item.setData(JOINT, servo.servo_id)
            self.servos.addItem(item)
        self.servos.setCurrentRow(max(0, row))
        id_of = {j: i for i, j in self.setup.joint_of.items()}
        for k in range(self.joints.count()):
            item = self.joints.item(k)
            joint = item.data(JOINT)
            text = joint
            if joint in id_of:
                text += f" ← {id_of[joint]}"
                if joint in self._checked:
                    text += " ✓ reversed" if self.setup.directions.get(joint, 1) < 0 else " ✓"
            item.setText(text)

    def done(self, result: int) -> None:
        if self.setup is not None:
            self.setup.bus.port.close()
            self.setup = None
        self._show_posture(None)
        super().done(result)
