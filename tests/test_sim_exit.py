"""A process that exits while a simulated robot runs exits cleanly (it died of a segmentation
fault: the physics thread was still inside a MuJoCo step while the interpreter shut down)."""

import subprocess
import sys

import pytest

from conftest import ROOT

OPEN_AND_EXIT = """
import time
from app.core.backends import open_backend
from robot.model import load_robot
from sim.backend import MujocoBackend

robot = load_robot("vision4g")
backends = [MujocoBackend(robot, realtime=False), open_backend("sim", robot)]
for backend in backends:
    backend.connect()
while min(b.latest_state().time_s for b in backends) < 0.05:
    time.sleep(0.01)
print("running", flush=True)
"""


@pytest.mark.parametrize("attempt", range(2))
def test_a_process_exits_cleanly_while_a_simulated_robot_runs(attempt):
    done = subprocess.run([sys.executable, "-c", OPEN_AND_EXIT], cwd=ROOT, capture_output=True, text=True,
                          timeout=120)
    assert done.stdout.strip() == "running", done.stderr
    assert done.returncode == 0, done.stderr
