"""Robot -> Set up servos…: the dialog drives the assistant on the FEETECH emulator, step by step."""

import shutil
from pathlib import Path

import numpy as np
from PySide6.QtWidgets import QApplication, QDialog, QMainWindow, QWidget

from app.gui.servo_setup_dialog import ServoSetupDialog
from robot.emulators.pty_robot import EmulatedRobot, PtyEmulator
from robot.model import load_robot

VISION4G = Path(__file__).resolve().parent.parent / "resources" / "robots" / "vision4g"


def click(qtbot, dialog, name):
    with qtbot.waitSignal(dialog.step_done, timeout=10000):
        dialog.buttons[name].click()
    assert "failed" not in dialog.status.text(), dialog.status.text()


def test_the_dialog_sets_up_a_servo(qtbot, tmp_path, vision4g):
    folder = tmp_path / "robot"
    shutil.copytree(VISION4G, folder)
    model = load_robot(folder)
    with PtyEmulator(EmulatedRobot(vision4g), protocol="feetech") as server:
        dialog = ServoSetupDialog(model, folder / "robot.toml", f"feetech:{server.device}")
        qtbot.addWidget(dialog)
        dialog.scan_ids = range(0, 3)
        click(qtbot, dialog, "scan")
        assert dialog.servos.count() == 3 and dialog.servos.item(0).text().startswith("0 (STS3215)")
        assert dialog.status.text() == ("Found 3 servos (ids 0, 1, 2). Wiggle each to tell which joint it "
                                        "drives: servo 0 first (robot.toml says neck: selected).")
        assert dialog._selected_servo() == 0 and dialog._selected_joint() == "neck"
        dialog.servos.setCurrentRow(1)
        click(qtbot, dialog, "wiggle")
        dialog.joints.setCurrentRow(model.joint_index["neckYaw"])
        click(qtbot, dialog, "assign")
        assert dialog.servos.item(1).text().endswith("→ neckYaw")
        assert "Servo 1 drives neckYaw (1 of" in dialog.status.text()
        click(qtbot, dialog, "release")
        click(qtbot, dialog, "capture")
        click(qtbot, dialog, "probe")
        # the emulated servo turns the joint its own way: a watching user says so
        click(qtbot, dialog, "same" if dialog._turned["neckYaw"] == 1 else "opposite")
        assert "Zeros read" not in dialog.status.text()
        click(qtbot, dialog, "save")
        assert "Wrote" in dialog.status.text()
        dialog.close()
    written = load_robot(folder)
    assert written.sidecar.protocol == "feetech"
    assert (written.servos["neckYaw"].id, written.servos["neckYaw"].direction) == (1, 1)
    assert abs(written.servos["neckYaw"].offset_rad) < 0.003


def test_an_empty_bus_is_asked_for_and_closing_asks_before_dropping_work(qtbot, tmp_path, vision4g, monkeypatch):
    from PySide6.QtWidgets import QMessageBox

    folder = tmp_path / "robot"
    shutil.copytree(VISION4G, folder)
    model = load_robot(folder)
    dialog = ServoSetupDialog(model, folder / "robot.toml", "")
    qtbot.addWidget(dialog)
    with qtbot.waitSignal(dialog.step_done, timeout=10000):
        dialog.buttons["scan"].click()
    assert dialog.status.text().startswith("scan failed: type the bus first")
    with PtyEmulator(EmulatedRobot(vision4g), protocol="feetech") as server:
        dialog.spec.setText(f"feetech:{server.device}")
        dialog.scan_ids = range(0, 2)
        click(qtbot, dialog, "scan")
        dialog.servos.setCurrentRow(0)
        dialog.joints.setCurrentRow(model.joint_index["neck"])
        click(qtbot, dialog, "assign")
        asked = []
        cancel = QMessageBox.StandardButton.Cancel
        monkeypatch.setattr(QMessageBox, "question", lambda *a, **k: asked.append(a) or cancel)
        dialog.reject()
        assert asked and dialog.setup is not None  # still open, the assignment kept
        monkeypatch.setattr(QMessageBox, "question", lambda *a, **k: QMessageBox.StandardButton.Discard)
        dialog.reject()
        assert dialog.setup is None


def dialog_on(qtbot, tmp_path, emulated, parent=None, protocol="feetech", **kwargs):
    """The dialog for a copy of vision4g (its robot.toml names vision4g's ids), scanned on the
    emulator of ``emulated`` (an EmulatedRobot) ids 0-4; the caller stops the server."""
    folder = tmp_path / "robot"
    shutil.copytree(VISION4G, folder)
    model = load_robot(folder)
    server = PtyEmulator(emulated, protocol=protocol).start()
    dialog = ServoSetupDialog(model, folder / "robot.toml", f"{protocol}:{server.device}", parent, **kwargs)
    qtbot.addWidget(dialog)
    dialog.scan_ids = range(0, 5)
    click(qtbot, dialog, "scan")
    return dialog, model, server


def choose(dialog, servo_id=None, joint=None):
    if servo_id is not None:
        dialog.servos.setCurrentRow([s.servo_id for s in dialog.setup.found].index(servo_id))
    if joint is not None:
        dialog.joints.setCurrentRow(dialog.robot.joint_index[joint])


def test_a_step_with_nothing_selected_says_what_to_select_and_nothing_hangs(qtbot, tmp_path, vision4g):
    """No joint selected was a TypeError on the worker: the dialog stayed with every button
    disabled for good.  Now it says what to select; a step that fails in any way says so and gives
    the buttons back."""
    dialog, _, server = dialog_on(qtbot, tmp_path, EmulatedRobot(vision4g))
    try:
        dialog.joints.setCurrentRow(-1)
        dialog.buttons["assign"].click()
        qtbot.wait(300)
        assert all(b.isEnabled() for b in dialog.buttons.values())
        assert dialog.status.text().startswith("Select the joint servo 0 moved")
        assert dialog.setup.joint_of == {}

        def broken(servo_id):
            raise TypeError("something unexpected")

        dialog.setup.wiggle = broken
        with qtbot.waitSignal(dialog.step_done, timeout=10000):
            dialog.buttons["wiggle"].click()
        assert dialog.status.text() == "wiggle failed: something unexpected"
        assert all(b.isEnabled() for b in dialog.buttons.values())
    finally:
        dialog.done(0)
        server.stop()


def test_the_buttons_stay_put_whatever_the_status_says(qtbot, tmp_path, vision4g):
    """The status grew from one line to two and back after each step, and every button moved
    under the pointer by a line: a click meant for one step hit the next."""
    dialog = ServoSetupDialog(load_robot("vision4g"), tmp_path / "robot.toml", "")
    qtbot.addWidget(dialog)
    dialog.show()
    qtbot.waitExposed(dialog)
    tops = []
    for text in ["Short.", "A status long enough to take four lines of the dialog at its width, as the one "
                 "said after writing robot.toml does: which file, how many joints, how many reversed, which "
                 "directions were not checked, which joints keep the servo the file named before, and "
                 "what comes next, the connection of the editor to these servos."]:
        dialog.status.setText(text)
        QApplication.processEvents()
        tops.append({name: b.geometry().top() for name, b in dialog.buttons.items()})
    assert tops[0] == tops[1]


def test_the_dialog_stands_at_the_right_of_its_window(qtbot, vision4g, tmp_path):
    """It opened centred on the window, over the robot in the view."""
    window = QMainWindow()
    window.setCentralWidget(QWidget())
    qtbot.addWidget(window)
    window.setGeometry(0, 0, 790, 760)
    window.show()
    qtbot.waitExposed(window)
    dialog = ServoSetupDialog(load_robot("vision4g"), tmp_path / "robot.toml", "", window)
    qtbot.addWidget(dialog)
    dialog.show()
    qtbot.waitExposed(dialog)
    screen = window.screen().availableGeometry()
    assert dialog.frameGeometry().right() == min(window.frameGeometry().right(), screen.right())
    assert window.frameGeometry().top() <= dialog.frameGeometry().top()
    dialog.close()


def test_the_next_servo_and_the_joint_robot_toml_names_are_offered(qtbot, tmp_path, vision4g):
    """After a servo is named, the next servo without a joint is selected, and the joint robot.toml
    says it drives (if that joint has no servo yet); naming a joint again says whose it was."""
    dialog, model, server = dialog_on(qtbot, tmp_path, EmulatedRobot(vision4g))
    try:
        choose(dialog, 0, "neck")
        click(qtbot, dialog, "assign")
        assert dialog._selected_servo() == 1 and dialog._selected_joint() == "neckYaw"
        assert dialog.status.text() == ("Servo 0 drives neck (1 of 22 joints have a servo). Next: wiggle "
                                        "servo 1 (robot.toml says neckYaw: selected).")
        assert dialog.joints.item(model.joint_index["neck"]).text() == "neck ← 0"
        choose(dialog, 1, "neck")
        click(qtbot, dialog, "assign")
        assert dialog.setup.joint_of == {1: "neck"}
        assert "(servo 0 no longer drives neck)" in dialog.status.text()
        assert dialog._selected_servo() == 2  # the next one without a joint
        for _ in (2, 3, 4):  # the rest as offered
            click(qtbot, dialog, "assign")
        assert dialog.setup.joint_of == {1: "neck", 2: "RshoulderPitch", 3: "RshoulderRoll", 4: "RelbowRoll"}
        assert dialog._selected_servo() == 0 and dialog._selected_joint() is None  # neck has a servo now
        assert dialog.status.text().endswith("Next: wiggle servo 0.")
    finally:
        dialog.done(0)
        server.stop()


def test_answers_out_of_order_are_refused(qtbot, tmp_path, vision4g):
    """A direction told with no probe was taken as if the servo had turned its + way, and Write
    before the zeros wrote nothing and said 'Wrote ... (0 joints)'."""
    dialog, model, server = dialog_on(qtbot, tmp_path, EmulatedRobot(vision4g))
    try:
        before = (dialog.toml.stat().st_mtime_ns, dialog.toml.read_text())
        choose(dialog, 1, "neckYaw")
        click(qtbot, dialog, "assign")
        dialog.buttons["save"].click()
        assert dialog.status.text().startswith("Read the zeros first (step 3)")
        assert (dialog.toml.stat().st_mtime_ns, dialog.toml.read_text()) == before
        click(qtbot, dialog, "release")
        click(qtbot, dialog, "capture")
        assert dialog._selected_joint() == "neckYaw"  # the joint to check is offered
        dialog.buttons["same"].click()
        assert dialog.status.text() == "Turn neckYaw first (step 4), then say which way it turned."
        assert dialog.setup.directions == {}
        click(qtbot, dialog, "probe")
        click(qtbot, dialog, "same" if dialog._turned["neckYaw"] == 1 else "opposite")
        assert dialog.status.text().startswith("neckYaw turns as the model (1 of 1 checked).")
        assert dialog.joints.item(model.joint_index["neckYaw"]).text() == "neckYaw ← 1 ✓"
    finally:
        dialog.done(0)
        server.stop()


def test_the_view_shows_the_pose_and_the_plus_way(qtbot, tmp_path, vision4g):
    """Posing the limp robot, the view shows the posture to pose it in; turning a joint, the way
    its slider's + goes; closing, the motion again."""
    from robot.servo_setup import PROBE_RAD

    shown = []
    dialog, model, server = dialog_on(qtbot, tmp_path, EmulatedRobot(vision4g), show=shown.append)
    try:
        choose(dialog, 1, "neckYaw")
        click(qtbot, dialog, "assign")
        click(qtbot, dialog, "release")
        assert np.allclose(shown[-1], model.default_posture)
        assert "pose the robot by hand as the view shows" in dialog.status.text()
        click(qtbot, dialog, "capture")
        choose(dialog, joint="neckYaw")
        click(qtbot, dialog, "probe")
        turned = model.default_posture.copy()
        turned[model.joint_index["neckYaw"]] += PROBE_RAD
        assert np.allclose(shown[-1], turned)
        assert dialog.buttons["same"].text() == "   …it turned the way the view shows"
        click(qtbot, dialog, "same" if dialog._turned["neckYaw"] == 1 else "opposite")
        assert np.allclose(shown[-1], model.default_posture)
    finally:
        dialog.done(0)
        server.stop()
    assert shown[-1] is None


def test_reading_the_limits_tells_the_narrow_ones(qtbot, tmp_path, vision4g):
    dialog, model, server = dialog_on(qtbot, tmp_path, EmulatedRobot(vision4g))
    try:
        for servo_id, joint in ((0, "neck"), (1, "neckYaw")):
            choose(dialog, servo_id, joint)
            click(qtbot, dialog, "assign")
        click(qtbot, dialog, "release")
        click(qtbot, dialog, "capture")
        click(qtbot, dialog, "read_limits")
        assert dialog.status.text().startswith("2 of 2 servos allow more than their joint's range (neck ")
        dialog.setup.bus.set_limits(1, 1900, 2200)
        click(qtbot, dialog, "read_limits")
        assert dialog.status.text().startswith("1 of 2 servos allow less than the model's range: neckYaw -13..13° "
                                               "(model -90..90°).")
        assert dialog.joints.item(model.joint_index["neckYaw"]).toolTip() == "neckYaw: its servo allows -13.0..13.4°"
        click(qtbot, dialog, "limits")
        click(qtbot, dialog, "read_limits")
        assert dialog.status.text() == "The 2 servos allow their joints' ranges, no more."
    finally:
        dialog.done(0)
        server.stop()


def test_after_writing_the_editor_connects_to_the_servos_set_up(qtbot, tmp_path, neony):
    """The robot model in memory kept the servo ids robot.toml named when it was loaded, so a robot
    connected in this session drove the wrong servos; and the dialog said 'connect the robot' with no
    way to connect bus servos from the window.  Now the model takes what was written (read back with
    the project's loader) and step 7 connects the editor to the bus."""
    connected = []
    dialog, model, server = dialog_on(qtbot, tmp_path, EmulatedRobot(neony), connect=connected.append)
    try:
        assert model.servos["RshoulderRoll"].id == 3  # vision4g's file; neony's servo 4 drives it
        choose(dialog, 4, "RshoulderRoll")
        click(qtbot, dialog, "assign")
        click(qtbot, dialog, "release")
        click(qtbot, dialog, "capture")
        dialog.buttons["connect"].click()
        assert dialog.status.text().startswith("Write robot.toml first (step 6)") and not connected
        click(qtbot, dialog, "save")
        # the file gave servo 4 to RelbowRoll: two joints never share a servo
        assert "No servo now for RelbowRoll (servo 4 drives RshoulderRoll): set them up before connecting." \
            in dialog.status.text()
        assert "# RelbowRoll = { id = 4," in dialog.toml.read_text() and "RelbowRoll" not in model.servos
        dialog.buttons["connect"].click()
        assert dialog.status.text().startswith("RelbowRoll has no servo in robot.toml") and not connected
        choose(dialog, 3, "RelbowRoll")  # (servo 3 was RshoulderRoll's in the file: set up already)
        click(qtbot, dialog, "assign")
        click(qtbot, dialog, "capture")
        click(qtbot, dialog, "save")
        assert "Next: 7. Connect the editor to these servos." in dialog.status.text()
        assert "Direction not checked, taken as the model's: RshoulderRoll, RelbowRoll." in dialog.status.text()
        assert (model.servos["RshoulderRoll"].id, model.servos["RelbowRoll"].id, model.sidecar.protocol) == \
            (4, 3, "feetech")
        assert load_robot(dialog.toml.parent).servos["RshoulderRoll"].id == 4
        port = dialog.setup.bus.port
        assert not server.robot.powered[model.joint_index["RshoulderRoll"]]  # limp since step 3
        click(qtbot, dialog, "connect")
        assert connected == [f"feetech:{server.device}"] and not port.is_open
        assert dialog.result() == QDialog.DialogCode.Accepted
        assert server.robot.powered[model.joint_index["RshoulderRoll"]]  # it holds for the editor
    finally:
        dialog.done(0)
        server.stop()


def test_limits_a_servo_cannot_reach_are_told_as_its_travel(qtbot, tmp_path, vision4g):
    """An LX servo turns 240°: RshoulderPitch's -135..45° is beyond its travel, and writing the
    model's range cannot widen it (it said it would)."""
    dialog, _, server = dialog_on(qtbot, tmp_path, EmulatedRobot(vision4g), protocol="hiwonder")
    try:
        choose(dialog, 2, "RshoulderPitch")
        click(qtbot, dialog, "assign")
        click(qtbot, dialog, "release")
        click(qtbot, dialog, "capture")
        click(qtbot, dialog, "read_limits")
        assert dialog.status.text() == ("1 of 1 servos allow less than the model's range: RshoulderPitch "
                                        "-120..120° (model -135..45°, its travel). A servo cannot turn beyond "
                                        "its travel: the robot cannot reach those ends of the model's range.")
    finally:
        dialog.done(0)
        server.stop()


def resources_snapshot():
    root = VISION4G.parent.parent
    return {str(p.relative_to(root)): (p.stat().st_size, p.stat().st_mtime_ns)
            for p in root.rglob("*") if p.is_file() and "__pycache__" not in p.parts}


def test_a_bundled_robot_is_set_up_in_the_users_copy_and_the_editor_uses_it(qtbot, isolated_paths, vision4g,
                                                                           monkeypatch):
    """Set up servos on the bundled vision4g (plain `make run`) wrote resources/robots/vision4g/robot.toml
    inside the program.  Now it writes the user's copy of the robot in the data folder, says where,
    and the editor uses that copy: in this session and in the next window."""
    import time

    from app.gui.robot_menu import setup_servos
    from gui_helpers import make_window

    before = resources_snapshot()
    opened = []
    monkeypatch.setattr(ServoSetupDialog, "exec", lambda self: opened.append(self) or 0)
    window = make_window(qtbot, load_robot("vision4g"), time.monotonic, isolated_paths)
    robot = window.state.robot
    setup_servos(window, window.editor)
    qtbot.waitUntil(lambda: bool(opened), timeout=5000)
    dialog = opened[0]
    copy = isolated_paths[1] / "robots" / "vision4g" / "robot.toml"
    assert dialog.toml == copy and f"written to your copy of it, {copy}." in dialog.status.text()
    with PtyEmulator(EmulatedRobot(vision4g), protocol="feetech") as server:
        dialog.spec.setText(f"feetech:{server.device}")
        dialog.scan_ids = range(0, 2)
        click(qtbot, dialog, "scan")
        choose(dialog, 1, "neckYaw")
        click(qtbot, dialog, "assign")
        click(qtbot, dialog, "release")
        click(qtbot, dialog, "capture")
        click(qtbot, dialog, "save")
        told = dialog.status.text()
        dialog.done(0)
    assert resources_snapshot() == before
    assert told.startswith(f"Wrote {copy} (1 joints, 0 reversed). It is your copy of vision4g (the program's "
                           "own files are never written): the editor uses it from now on, in this session and "
                           "the next.")
    assert (copy.parent / "robot.xml").is_file()
    assert load_robot(copy.parent).sidecar.protocol == "feetech"
    assert (robot.sidecar.path, robot.sidecar.protocol) == (copy, "feetech")  # this session
    window.close()

    again = make_window(qtbot, load_robot("vision4g"), time.monotonic, isolated_paths)  # the next session
    assert (again.state.robot.sidecar.path, again.state.robot.sidecar.protocol) == (copy, "feetech")
    assert f"vision4g: the servos of your copy, {copy} (Robot → Set up servos… wrote it)" in \
        [m.text for m in again.messages.messages]
