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
        dialog.servos.setCurrentRow(1)
        click(qtbot, dialog, "wiggle")
        dialog.joints.setCurrentRow(model.joint_index["neckYaw"])
        click(qtbot, dialog, "assign")
        assert dialog.servos.item(1).text().endswith("→ neckYaw")
        click(qtbot, dialog, "release")
        click(qtbot, dialog, "capture")
        click(qtbot, dialog, "probe")
        # the emulated servo turns the joint its own way: a watching user says so
        click(qtbot, dialog, "same" if dialog._turned["neckYaw"] == 1 else "opposite")
        click(qtbot, dialog, "save")
        dialog.close()
    written = load_robot(folder)
    assert written.sidecar.protocol == "feetech"
    assert (written.servos["neckYaw"].id, written.servos["neckYaw"].direction) == (1, 1)
    assert abs(written.servos["neckYaw"].offset_rad) < 0.003
