"""The command line: help for every command, `info`, `convert`, and the messages for bad input."""

import json
import subprocess
import sys

import pytest

from conftest import MOTIONS, ROOT

COMMANDS = ["edit", "info", "convert", "emulate", "replay", "analyze", "simulate", "screenshot"]


def run(*args, timeout=120):
    return subprocess.run([sys.executable, "main.py", *args], cwd=ROOT, capture_output=True, text=True,
                          timeout=timeout)


def test_help_lists_every_command():
    result = run("--help")
    assert result.returncode == 0
    for command in COMMANDS:
        assert command in result.stdout


def test_the_command_line_offers_the_protocols_the_emulator_speaks():
    """app.cli.main keeps its own list so that parsing the command line does not load MuJoCo."""
    from app.cli.main import PROTOCOLS
    from robot.emulators.pty_robot import PROTOCOLS as EMULATED

    assert list(PROTOCOLS) == list(EMULATED)


@pytest.mark.parametrize("command", COMMANDS)
def test_every_command_has_help(command):
    result = run(command, "--help")
    assert result.returncode == 0 and "usage:" in result.stdout


def test_info_json_lists_the_thesis_joints_and_face_sensors():
    result = run("info", "vision4g", "--json")
    assert result.returncode == 0, result.stderr
    info = json.loads(result.stdout)
    assert len(info["joints"]) == 22
    assert set(info["joints"][0]) >= {"name", "min_rad", "max_rad", "group"}
    assert info["joints"][0]["name"] == "neck"
    names = {s["name"] for s in info["sensors"]}
    assert {"bodyFront", "RhandLeft", "LkneeUp"} <= names
    assert set(info["sensors"][0]) >= {"id", "name", "part", "face"}
    assert len(info["parts"]) == 23


def test_info_text_and_a_path():
    result = run("info", str(ROOT / "resources" / "robots" / "neony"))
    assert result.returncode == 0
    assert "90 touch sensors (skin)" in result.stdout and "HeadtopC" in result.stdout


def test_info_unknown_robot_is_a_clear_error():
    result = run("info", "nosuch")
    assert result.returncode == 2
    assert result.stderr.startswith("error: nosuch") and "vision4g" in result.stderr
    assert "Traceback" not in result.stderr


def test_convert_to_webots_and_back(tmp_path):
    out = tmp_path / "walk.motion"
    assert run("convert", str(MOTIONS / "walk.json"), str(out)).returncode == 0
    assert out.read_text().startswith("#WEBOTS_MOTION,V1.0,neck,")
    back = tmp_path / "walk.csv"
    result = run("convert", str(out), str(back))
    assert result.returncode == 0 and "8 keyframes" in result.stdout


def test_convert_a_bad_file_names_it(tmp_path):
    bad = tmp_path / "bad.json"
    bad.write_text('{"format": "touchmotion.keyframes", "version": 1, "joints": ["neck"], "keyframes": []}')
    result = run("convert", str(bad), str(tmp_path / "out.csv"))
    assert result.returncode == 2
    assert "bad.json: joints: the file was made for other joints" in result.stderr
    assert not (tmp_path / "out.csv").exists()


def test_simulate_json_reports_the_walk(tmp_path):
    video = tmp_path / "walk.mp4"
    result = run("simulate", str(MOTIONS / "walk.json"), "--duration", "3", "--json", "--video", str(video))
    assert result.returncode == 0, result.stderr
    report = json.loads(result.stdout)
    assert set(report) >= {"sim_time_s", "wall_time_s", "distance_m", "mean_speed_m_s", "roll_range_deg",
                           "pitch_range_deg", "fell"}
    assert report["sim_time_s"] == pytest.approx(3.0, abs=0.02)
    assert report["fell"] is False and report["distance_m"] > 0.05
    assert report["physics_problems"] == 0 and "last_physics_problem" not in report and not result.stderr.strip()
    import cv2

    capture = cv2.VideoCapture(str(video))
    assert int(capture.get(cv2.CAP_PROP_FRAME_COUNT)) >= 85
    assert (capture.get(cv2.CAP_PROP_FRAME_WIDTH), capture.get(cv2.CAP_PROP_FRAME_HEIGHT)) == (640, 480)


def test_simulate_bad_environment_is_a_clear_error():
    result = run("simulate", str(MOTIONS / "walk.json"), "--env", "moon")
    assert result.returncode == 2 and "--env moon" in result.stderr and "Traceback" not in result.stderr


def test_simulate_shows_progress_only_on_a_terminal():
    result = run("simulate", str(MOTIONS / "stand.json"), "--duration", "1")
    assert result.returncode == 0, result.stderr
    assert "\r" not in result.stderr and "did not fall" in result.stdout


def test_edit_without_a_display_says_so_in_one_line():
    import os

    env = {k: v for k, v in os.environ.items() if k not in ("DISPLAY", "WAYLAND_DISPLAY", "QT_QPA_PLATFORM")}
    result = subprocess.run([sys.executable, "main.py", "edit"], cwd=ROOT, capture_output=True, text=True,
                            timeout=60, env=env)
    assert result.returncode == 2
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1 and "no display found" in lines[0] and "xvfb-run" in lines[0]


def test_simulate_says_when_the_simulation_diverged(monkeypatch, capsys):
    """A run whose physics blew up (the robot put back at rest) is not a result: the JSON says how
    often and what, and a warning on stderr names the motion."""
    from app.cli.main import main
    from sim.simulation import Simulation

    step = Simulation.step
    calls = []

    def unstable_once(self, count=1):
        calls.append(count)
        if len(calls) == 80:  # during the run: what an unstable step leaves
            self.data.qvel[:] = 1e12
        step(self, count)

    monkeypatch.setattr(Simulation, "step", unstable_once)
    assert main(["simulate", str(MOTIONS / "walk.json"), "--duration", "1", "--json"]) == 0
    out, err = capsys.readouterr()
    report = json.loads(out)
    assert report["physics_problems"] >= 1 and "unstable" in report["last_physics_problem"]
    assert "walk.json" in err and "diverged" in err
