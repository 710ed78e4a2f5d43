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

                def run_until(name, timeout_s=5.0):
                    deadline = time.monotonic() + timeout_s
                    while machine.state.name != name and time.monotonic() < deadline:
                        machine.step()
                        time.sleep(0.02)
                    return machine.state.name

                def touch(sensor, seconds=0.15):
                    emulated.press(neony.sensor_index[sensor], 1.0)
                    end = time.monotonic() + seconds
                    while time.monotonic() < end:
                        machine.step()
                        time.sleep(0.02)
                    emulated.press(neony.sensor_index[sensor], 0.0)

                assert machine.state.name == "sleeping"
                for _ in range(10):  # untouched, it sleeps on
                    machine.step()
                assert machine.state.name == "sleeping"
                touch("HeadtopC")
                assert run_until("crying") == "crying"
                assert [c.split()[0] for _, _, c in robot.processes()] == ["L"]  # the arms wave
                touch("BellyL")
                assert run_until("laughing") == "laughing"
                assert robot.processes() == []
                for _ in range(3):
                    time.sleep(0.1)
                    touch("BellyR")
                assert run_until("sleeping") == "sleeping"
                assert said == ["sleeping", "crying", "laughing", "laugh 1", "laugh 2", "laugh 3", "sleeping"]
        finally:
            server.stop_thread()
            editor.calls.adopt()
            editor.close()
