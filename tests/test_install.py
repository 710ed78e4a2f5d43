"""`pip install .` gives a `touchmotion` command that does what `main.py` does, with the bundled
robots and motions (run from outside the source tree, so only the installed copy is used)."""

import json
import os
import subprocess
import sys

from conftest import ROOT


def test_pip_install_gives_the_touchmotion_command(tmp_path):
    wheels, site = tmp_path / "wheels", tmp_path / "site"
    build = subprocess.run([sys.executable, "-m", "pip", "wheel", "-q", "--no-deps", "-w", str(wheels), str(ROOT)],
                           capture_output=True, text=True, timeout=300, cwd=tmp_path)
    assert build.returncode == 0, build.stderr
    wheel = next(wheels.glob("touchmotion-*.whl"))
    install = subprocess.run([sys.executable, "-m", "pip", "install", "-q", "--no-deps", "--target", str(site),
                              str(wheel)], capture_output=True, text=True, timeout=300, cwd=tmp_path)
    assert install.returncode == 0, install.stderr
    env = {**os.environ, "PYTHONPATH": str(site), "MUJOCO_GL": os.environ.get("MUJOCO_GL", "egl")}
    info = subprocess.run([str(site / "bin" / "touchmotion"), "info", "vision4g", "--json"], capture_output=True,
                          text=True, timeout=120, cwd=tmp_path, env=env)
    assert info.returncode == 0, info.stderr
    assert len(json.loads(info.stdout)["joints"]) == 22
    walk = site / "resources" / "motions" / "walk.json"
    simulate = subprocess.run([str(site / "bin" / "touchmotion"), "simulate", str(walk), "--duration", "0.5",
                               "--json"], capture_output=True, text=True, timeout=120, cwd=tmp_path, env=env)
    assert simulate.returncode == 0, simulate.stderr
    assert json.loads(simulate.stdout)["fell"] is False
