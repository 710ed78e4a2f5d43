"""Robot → Serve: a script drives the window's own editor over TCP (calls run on the GUI thread)."""

import threading
import time

import pytest

from app.server.client import AsciiClient
from gui_helpers import make_window


def test_robot_serve_lets_a_script_teach_and_save_through_the_window(qtbot, vision4g, isolated_paths, tmp_path):
    win = make_window(qtbot, vision4g, time.monotonic, isolated_paths)
    serve = win.robot_menu.serve
    serve.action.setChecked(True)
    try:
        assert serve.server is not None and serve.label.text().startswith("Serving on 127.0.0.1:")
        port = serve.server.address[1]
        path = tmp_path / "from-script.json"
        outcome = {}

        def script():
            try:
                with AsciiClient(port=port) as client:
                    client.editor("CURSOR", 0.0)
                    client.editor_touch({"bodyFront": 0.8})
                    client.pedal_down()
                    client.set_joint("RshoulderPitch", 0.4)
                    outcome["taught"] = client.pedal_up()
                    outcome["saved"] = client.save(str(path))
            except Exception as exc:  # handed to the test thread
                outcome["error"] = exc
        thread = threading.Thread(target=script)
        thread.start()
        qtbot.waitUntil(lambda: not thread.is_alive(), timeout=15000)
        assert "error" not in outcome, outcome
        assert outcome["taught"] and path.exists()
        assert win.editor.teaching.counts.taught == 1
        assert win.editor.path == path and not win.isWindowModified()
        assert win.editor.posture()[vision4g.joint_index["RshoulderPitch"]] == pytest.approx(0.4)
    finally:
        serve.action.setChecked(False)
    assert serve.server is None and not serve.label.isVisible()
