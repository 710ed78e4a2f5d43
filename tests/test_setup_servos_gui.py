"""Robot -> Set up servos…: the dialog drives the assistant on the FEETECH emulator, step by step."""

import shutil
from pathlib import Path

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
        assert dialog.status.text().startswith("Found 3 servos (ids 0, 1, 2)")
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
