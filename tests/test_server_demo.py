"""examples/touch_state_machine.py against the serial robot: the device emulator on a pty, the
serial backend, the server, the demo's AsciiClient; the test presses the emulated skin."""

import importlib.util
import time

from app.core.editor import Editor
from app.server.client import AsciiClient
from app.server.server import AsciiServer, ServerConfig
from conftest import ROOT
from robot.emulators.pty_robot import EmulatedRobot, PtyEmulator


def load_demo():
    spec = importlib.util.spec_from_file_location("touch_state_machine", ROOT / "examples" / "touch_state_machine.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_the_demo_wakes_cries_laughs_and_sleeps_on_touches(neony):
    demo = load_demo()
    emulated = EmulatedRobot(neony, scan_s=0.0)
    with PtyEmulator(emulated) as device:
        editor = Editor(neony)
        editor.connect(f"serial:{device.device}")
        server = AsciiServer(editor, ServerConfig(), log=lambda text: None)
        server.start_in_thread()
        try:
            with AsciiClient(port=server.address[1]) as robot:
                said = []
                machine = demo.Machine(robot, say=said.append)

                def step_until(done, timeout_s=5.0):
                    deadline = time.monotonic() + timeout_s
                    while not done() and time.monotonic() < deadline:
                        machine.step()
                        time.sleep(0.02)

                def touch(sensor, until):
                    """As a person touches: held until the robot answers (a loaded machine's
                    cycle may take longer than a brisk tap), then let go until it feels so."""
                    emulated.press(neony.sensor_index[sensor], 1.0)
                    step_until(until)
                    emulated.press(neony.sensor_index[sensor], 0.0)
                    step_until(lambda: not machine.pressed([sensor]))

                assert machine.state.name == "sleeping"
                for _ in range(10):  # untouched, it sleeps on
                    machine.step()
                assert machine.state.name == "sleeping"
                touch("HeadtopC", until=lambda: machine.state.name == "crying")
                assert machine.state.name == "crying"
                assert [c.split()[0] for _, _, c in robot.processes()] == ["L"]  # the arms wave
                touch("BellyL", until=lambda: machine.state.name == "laughing")
                assert machine.state.name == "laughing"
                assert robot.processes() == []
                for n in range(1, 4):  # a laugh a touch; the touch that calmed it was none
                    touch("BellyR", until=lambda n=n: f"laugh {n}" in said)
                    assert [w for w in said if w.startswith("laugh ")] == [f"laugh {k}" for k in range(1, n + 1)]
                assert machine.state.name == "sleeping"
                assert said == ["sleeping", "crying", "laughing", "laugh 1", "laugh 2", "laugh 3", "sleeping"]
        finally:
            server.stop_thread()
            editor.calls.adopt()
            editor.close()
