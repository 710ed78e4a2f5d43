"""Robot → Connect serial port… on bus servos: a whole backend spec is taken as typed, and a device
alone is spoken to as robot.toml's [hardware] says (protocol and baud rate), the dialog saying which."""

import shutil
import time
from pathlib import Path

import pytest

from app.core.backends import port_spec
from app.gui.robot_menu import ask_serial
from gui_helpers import make_window
from robot.emulators.pty_robot import EmulatedRobot, PtyEmulator
from robot.model import load_robot

VISION4G = Path(__file__).resolve().parent.parent / "resources" / "robots" / "vision4g"


def feetech_vision4g(folder: Path):
    """A copy of vision4g whose robot.toml says its servos are FEETECH ones at 1 Mbaud."""
    shutil.copytree(VISION4G, folder)
    toml = folder / "robot.toml"
    toml.write_text(toml.read_text().replace('protocol = "ascii"\nbaud = 115200',
                                             'protocol = "feetech"\nbaud = 1000000'))
    robot = load_robot(folder)
    assert robot.sidecar.protocol == "feetech"
    return robot


def test_a_device_alone_is_spoken_to_as_robot_toml_says_and_a_spec_as_typed(tmp_path, vision4g):
    feetech = feetech_vision4g(tmp_path / "robot")
    assert str(port_spec("/dev/pts/0", feetech)) == "feetech:/dev/pts/0@1000000"
    assert str(port_spec(" /dev/pts/0 ", vision4g)) == "serial:/dev/pts/0@115200"  # robot.toml: ascii
    assert str(port_spec("dynamixel:/dev/pts/0", feetech)) == "dynamixel:/dev/pts/0@1000000"
    assert str(port_spec("hiwonder:/dev/pts/0@57600", vision4g)) == "hiwonder:/dev/pts/0@57600"


def connected_by_menu(qtbot, window, typed):
    asked = []
    job = ask_serial(window, window.editor, ask=lambda title, text: (asked.append(text), (typed, True))[1])
    assert job is not None, window.statusBar().currentMessage()
    assert job.wait(10), job.error
    qtbot.waitUntil(lambda: window.state.live is not None, timeout=5000)
    return asked[0]


@pytest.mark.parametrize("protocol", ["dynamixel", "hiwonder"])
def test_a_whole_spec_typed_connects_that_bus(qtbot, isolated_paths, vision4g, protocol):
    """'dynamixel:/dev/pts/0' became serial:dynamixel:/dev/pts/0@115200, the ASCII protocol on a
    port of that name: PortLost."""
    window = make_window(qtbot, load_robot("vision4g"), time.monotonic, isolated_paths)
    with PtyEmulator(EmulatedRobot(vision4g), protocol=protocol) as server:
        try:
            connected_by_menu(qtbot, window, f"{protocol}:{server.device}")
            assert type(window.editor.robot_session.backend).__name__.lower().startswith(protocol)
        finally:
            window.robot_menu.connector.disconnect()
            window.robot_menu.connector.close()


def test_a_device_alone_connects_the_servos_robot_toml_names(qtbot, isolated_paths, tmp_path, vision4g):
    """A robot whose servos robot.toml says are FEETECH ones could not be connected from the menu at
    all: every device was spoken to in the project's ASCII protocol."""
    robot = feetech_vision4g(tmp_path / "robot")
    window = make_window(qtbot, robot, time.monotonic, isolated_paths)
    with PtyEmulator(EmulatedRobot(vision4g), protocol="feetech") as server:
        try:
            prompt = connected_by_menu(qtbot, window, server.device)
            assert "spoken to in FEETECH STS/SCS at 1000000 baud, as robot's robot.toml says" in prompt
            assert type(window.editor.robot_session.backend).__name__ == "FeetechBackend"
        finally:
            window.robot_menu.connector.disconnect()
            window.robot_menu.connector.close()
