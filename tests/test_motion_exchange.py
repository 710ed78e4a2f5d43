"""MuJoCo <key> keyframes and ROS 2 play_motion2 YAML: what other tools read and write."""

import itertools
import subprocess
import sys
import xml.etree.ElementTree as ElementTree

import mujoco
import numpy as np
import pytest

from conftest import MOTIONS, ROOT
from robot.errors import MotionFileError
from robot.formats.motion_io import load_motion, save_motion


def test_mjcf_keys_round_trip_and_load_into_the_robot_model(vision4g, tmp_path):
    kick = load_motion(MOTIONS / "kick.json", vision4g.joint_names)
    keys = tmp_path / "kick.keys.xml"
    save_motion(kick, keys, vision4g)
    back = load_motion(keys, vision4g.joint_names, vision4g)
    assert [k.time_s for k in back.keyframes] == pytest.approx([k.time_s for k in kick.keyframes])
    for a, b in zip(kick.keyframes, back.keyframes, strict=True):
        assert b.posture == pytest.approx(np.where(a.mask, a.posture, kick.sample(a.time_s)), abs=1e-5)
        assert b.name.startswith(a.name)
    # the keys are MuJoCo's own: the robot's MJCF with them included compiles, one key per keyframe
    spec = mujoco.MjSpec.from_file(str(vision4g.model_file))
    for element in ElementTree.parse(keys).getroot().iter("key"):
        key = spec.add_key()
        key.name, key.time = element.get("name"), float(element.get("time"))
        key.qpos = [float(v) for v in element.get("qpos").split()]
    model = spec.compile()
    assert model.nkey == len(kick.keyframes)


def test_ros2_yaml_has_the_play_motion2_layout(vision4g, tmp_path):
    walk = load_motion(MOTIONS / "walk.json", vision4g.joint_names)
    out = tmp_path / "walk.yaml"
    save_motion(walk, out, vision4g)
    lines = out.read_text().splitlines()
    assert lines[:3] == ["/**:", "  ros__parameters:", "    motions:"]
    body = {line.strip().split(":", 1)[0]: line.split(":", 1)[1].strip() for line in lines[4:] if ":" in line}
    joints = body["joints"].strip("[]").split(", ")
    positions = [float(v) for v in body["positions"].strip("[]").split(", ")]
    times = [float(v) for v in body["times_from_start"].strip("[]").split(", ")]
    assert joints == vision4g.joint_names
    assert len(positions) == len(joints) * len(times) == len(joints) * len(walk.keyframes)
    assert all(b > a for a, b in itertools.pairwise(times)) and times[0] > 0


@pytest.mark.parametrize("text, expected", [
    ("<mujoco/>", "keyframe"),
    ("<mujoco><keyframe><key qpos='1 2'/></keyframe></mujoco>", "qpos"),
    ("<mujoco><keyframe><key qpos='x'/></keyframe></mujoco>", "numbers"),
    ("<mujoco><keyframe", "XML"),
    ("<!DOCTYPE x [<!ENTITY a 'aaaa'>]><mujoco/>", "DOCTYPE"),
])
def test_bad_mjcf_keys_name_what_was_expected(vision4g, tmp_path, text, expected):
    path = tmp_path / "bad.xml"
    path.write_text(text)
    with pytest.raises(MotionFileError, match=expected):
        load_motion(path, vision4g.joint_names, vision4g)


def test_convert_writes_keys_and_yaml(tmp_path):
    for out in (tmp_path / "kick.xml", tmp_path / "kick.yaml"):
        result = subprocess.run([sys.executable, "main.py", "convert", str(MOTIONS / "kick.json"), str(out)],
                                cwd=ROOT, capture_output=True, text=True, timeout=120)
        assert result.returncode == 0, result.stderr
        assert out.stat().st_size > 100
