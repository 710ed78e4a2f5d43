"""Robot descriptions: the thesis joints and sensors, geometry, kinematics and validation."""

import math
import subprocess
import sys

import numpy as np
import pytest

from conftest import ROOT
from robot.errors import RobotDescriptionError
from robot.faces import FACES
from robot.model import bundled_robots, load_robot

THESIS_JOINTS = [
    "neck", "neckYaw", "RshoulderPitch", "RshoulderRoll", "RelbowRoll", "LshoulderPitch", "LshoulderRoll",
    "LelbowRoll", "RhipYaw", "RhipPitch", "RhipRoll", "RkneePitch1", "RkneePitch2", "RankleRoll",
    "RanklePitch", "LhipYaw", "LhipPitch", "LhipRoll", "LkneePitch1", "LkneePitch2", "LankleRoll",
    "LanklePitch",
]
# Virtual sensor names that appear in the thesis tables (SPEC.md section 6).
THESIS_FACE_SENSORS = [
    "bodyFront", "bodyLeft", "bodyBack", "bodyRight", "bodyUp", "neckBack", "headFront", "headLeft",
    "headRight", "RarmFront", "RarmBack", "RarmRight", "RshoulderFront", "RshoulderRight", "RhandFront",
    "RhandLeft", "RhandBack", "RhandRight", "LarmFront", "LarmLeft", "LshoulderLeft", "LhandFront",
    "RlowerLegFront", "RlowerLegBack", "RupperLegFront", "RupperLegBack", "RhipOuterFront", "RhipOuterRight",
    "RkneeFront", "RkneeBack", "RkneeUp", "RfootFront", "RfootUp", "RankleInnerBack", "RankleOuterFront",
    "RankleOuterUp", "LkneeUp", "LfootUp", "LankleInnerBack",
]
# M3-Neony skin ids and names seen in the thesis tables.
THESIS_SKIN = {
    0: "lHipB", 2: "lKnee", 3: "lLegupperL", 6: "lAnkleF", 8: "lLeglowerF", 15: "lFoottopR", 16: "lAnkleB",
    18: "rHipF", 19: "rHipB", 23: "rKnee", 31: "rAnkleB", 33: "rFoottopR", 36: "lShoulderT",
    37: "lShoulderL", 41: "lHandtopB", 42: "lHandtopT", 45: "lHandpalmB", 46: "lHandpalmT", 47: "rShoulderT",
    50: "rElbow", 57: "rHandpalmT", 59: "lSideC", 61: "BackupperL", 66: "BacklowerR", 73: "lRib",
    77: "ChinL", 78: "ChinR", 79: "rTemple", 84: "HeadtopC", 85: "Headback", 87: "lEar", 89: "rEar",
}


def test_bundled_robots_are_listed():
    assert {"vision4g", "neony"} <= set(bundled_robots())


def test_vision4g_has_the_thesis_joints_in_order(vision4g):
    assert vision4g.joint_names == THESIS_JOINTS


def test_joint_ranges_fit_a_180_degree_servo(vision4g):
    for joint in vision4g.joints:
        span = math.degrees(joint.max_rad - joint.min_rad)
        assert 0 < span <= 180.0 + 1e-6, joint.name
        assert joint.min_rad <= joint.default_rad <= joint.max_rad


def test_size_and_mass_are_those_of_a_small_humanoid(vision4g):
    assert 2.7 <= vision4g.total_mass_kg() <= 3.5
    centres, _ = vision4g.sensor_frames(vision4g.default_posture)
    qpos = vision4g.grounded_qpos(vision4g.default_posture)
    height = centres[:, 2].max() - centres[:, 2].min()
    assert 0.45 <= height <= 0.56
    assert qpos[2] > 0.3


def test_servo_actuators_behave_like_vs_sv410(vision4g):
    m = vision4g.mj_model
    assert m.nu == 22
    assert np.allclose(m.actuator_forcerange, [[-4.02, 4.02]] * 22)
    # Damping gives the no-load speed at stall torque: 0.14 s per 60 degrees.
    assert m.dof_damping[vision4g.dof_index] == pytest.approx(4.02 / (math.radians(60) / 0.14), rel=0.01)


def test_every_face_of_every_cuboid_is_a_sensor(vision4g):
    names = [s.name for s in vision4g.sensors]
    assert len(names) == 6 * len(vision4g.parts) == len(set(names))
    for name in THESIS_FACE_SENSORS:
        assert name in names, name
    sensor = vision4g.sensors[vision4g.sensor_index["RhandLeft"]]
    assert (sensor.part, sensor.face) == ("Rhand", "Left")


@pytest.mark.parametrize("robot_name", ["vision4g", "neony"])
def test_sensors_lie_on_their_faces(robot_name, request):
    robot = request.getfixturevalue(robot_name)
    for sensor in robot.sensors:
        part = robot.parts[robot.part_index[sensor.part]]
        axis, sign = FACES[sensor.face]
        assert sensor.centre_m[axis] == pytest.approx(sign * part.half_size_m[axis])
        assert np.all(np.abs(sensor.centre_m) <= part.half_size_m + 1e-12)
        assert np.dot(sensor.normal, sensor.normal) == pytest.approx(1.0)


def test_neony_has_90_numbered_skin_sensors(neony):
    assert [s.id for s in neony.sensors] == list(range(90))
    for sensor_id, name in THESIS_SKIN.items():
        assert neony.sensors[sensor_id].name == name
    head = [s for s in neony.sensors if s.part == "head"]
    assert len(head) == 15


def test_mirror_swaps_left_and_right(vision4g):
    posture = vision4g.default_posture.copy()
    posture[vision4g.joint_index["RshoulderRoll"]] = -0.5
    posture[vision4g.joint_index["RshoulderPitch"]] = -0.7
    posture[vision4g.joint_index["neckYaw"]] = 0.3
    mirrored = vision4g.mirror(posture)
    assert mirrored[vision4g.joint_index["LshoulderRoll"]] == pytest.approx(0.5)
    assert mirrored[vision4g.joint_index["LshoulderPitch"]] == pytest.approx(-0.7)
    assert mirrored[vision4g.joint_index["neckYaw"]] == pytest.approx(-0.3)
    assert np.allclose(vision4g.mirror(mirrored), posture)
    assert np.allclose(vision4g.mirror(vision4g.default_posture), vision4g.default_posture)


def test_mirrored_posture_is_a_mirror_image_in_space(vision4g):
    rng = np.random.default_rng(1)
    posture = vision4g.clamp(rng.uniform(vision4g.lower_rad, vision4g.upper_rad) * 0.5)
    mirrored = vision4g.mirror(posture)
    centres, _ = vision4g.sensor_frames(posture)
    centres_m, _ = vision4g.sensor_frames(mirrored)
    rhand = vision4g.sensor_index["RhandFront"]
    lhand = vision4g.sensor_index["LhandFront"]
    assert centres_m[lhand] == pytest.approx(centres[rhand] * [1, -1, 1], abs=1e-6)


def test_jacobian_matches_finite_differences(vision4g):
    posture = vision4g.default_posture.copy()
    point = np.array([0.0, 0.0, -0.05])
    jac = vision4g.jacobian(posture, "Rhand", point)
    sensor = vision4g.sensor_index["RhandDown"]
    eps = 1e-6
    for joint in ("RshoulderPitch", "RshoulderRoll", "RelbowRoll", "LhipPitch"):
        j = vision4g.joint_index[joint]
        plus, minus = posture.copy(), posture.copy()
        plus[j] += eps
        minus[j] -= eps
        # the hand's bottom face centre is (0, 0, -half z) in the part frame; compare the column norm
        numeric = (vision4g.sensor_frames(plus)[0][sensor] - vision4g.sensor_frames(minus)[0][sensor]) / (2 * eps)
        expected = vision4g.jacobian(posture, "Rhand", vision4g.sensors[sensor].centre_m)[:, j]
        assert numeric == pytest.approx(expected, abs=1e-5), joint
    assert np.allclose(jac[:, vision4g.joint_index["LhipPitch"]], 0.0)


def test_sensor_at_picks_the_face_or_nearest_patch(vision4g, neony):
    assert vision4g.sensors[vision4g.sensor_at("body", "Front", np.zeros(3))].name == "bodyFront"
    chin = neony.sensors[neony.sensor_index["ChinL"]]
    assert neony.sensor_at("head", "Down", chin.centre_m + [0.002, 0, 0]) == neony.sensor_index["ChinL"]
    assert neony.sensor_at("head", "Down", np.array([-0.04, 0.0, -0.04])) is None


def test_generated_files_are_up_to_date():
    for script in ("resources/robots/generate.py", "resources/motions/generate.py"):
        result = subprocess.run([sys.executable, script, "--check"], cwd=ROOT, capture_output=True, text=True)
        assert result.returncode == 0, result.stdout + result.stderr


# -- loading other descriptions and bad ones -----------------------------------------------------

TINY_MJCF = """<mujoco model="arm">
  <worldbody>
    <body name="base"><geom name="base" type="box" size="0.05 0.05 0.02"/>
      <body name="link" pos="0 0 0.05"><joint name="shoulder" axis="0 1 0" range="-1 1"/>
        <geom name="link" type="box" size="0.02 0.02 0.1" pos="0 0 0.1"/></body></body>
  </worldbody>
</mujoco>
"""

TINY_URDF = """<robot name="bot">
  <link name="base"><visual><geometry><box size="0.1 0.1 0.04"/></geometry></visual>
    <collision><geometry><box size="0.1 0.1 0.04"/></geometry></collision>
    <inertial><mass value="1"/><inertia ixx="0.01" iyy="0.01" izz="0.01" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <link name="arm"><collision><geometry><box size="0.04 0.04 0.2"/></geometry></collision>
    <inertial><mass value="0.2"/><inertia ixx="0.001" iyy="0.001" izz="0.001" ixy="0" ixz="0" iyz="0"/></inertial>
  </link>
  <joint name="elbow" type="revolute"><parent link="base"/><child link="arm"/><axis xyz="0 1 0"/>
    <origin xyz="0 0 0.1"/><limit lower="-1.2" upper="0.8" effort="1" velocity="1"/></joint>
</robot>
"""


def test_a_users_own_mjcf_loads_without_a_sidecar(tmp_path):
    path = tmp_path / "arm.xml"
    path.write_text(TINY_MJCF)
    robot = load_robot(path)
    assert robot.joint_names == ["shoulder"]
    assert robot.joints[0].group == "arm"  # inferred from the name, as no sidecar gives groups
    assert {s.name for s in robot.sensors} >= {"baseUp", "linkFront"}


def test_a_urdf_loads(tmp_path):
    path = tmp_path / "bot.urdf"
    path.write_text(TINY_URDF)
    robot = load_robot(path)
    assert robot.joint_names == ["elbow"]
    assert robot.joints[0].min_rad == pytest.approx(-1.2)
    assert robot.n_sensors == 6 * len(robot.parts) > 0


def _sidecar_error(tmp_path, toml_text):
    (tmp_path / "robot.xml").write_text(TINY_MJCF)
    (tmp_path / "robot.toml").write_text(toml_text)
    with pytest.raises(RobotDescriptionError) as info:
        load_robot(tmp_path)
    return str(info.value)


def test_bad_toml_syntax_names_file_and_line(tmp_path):
    message = _sidecar_error(tmp_path, "[groups]\narm = [\"shoulder\",, ]\n[robot]\n")
    assert "robot.toml" in message and "line" in message


def test_unknown_joint_in_a_group_is_named(tmp_path):
    message = _sidecar_error(tmp_path, '[groups]\narm = ["shoulder", "elbow"]\n')
    assert "[groups].arm[1]" in message and "'elbow'" in message and "shoulder" in message


def test_default_posture_outside_the_range(tmp_path):
    message = _sidecar_error(tmp_path, "[default_posture_deg]\nshoulder = 120\n")
    assert "[default_posture_deg].shoulder" in message and "outside the joint range" in message


def test_skin_patch_on_an_unknown_part(tmp_path):
    message = _sidecar_error(tmp_path, '[sensors]\nkind = "skin"\nskin = [{ id = 0, name = "x", part = "hand", '
                                       'face = "Up" }]\n')
    assert "[sensors].skin[0].part" in message and "'hand'" in message


def test_bad_face_and_duplicate_id(tmp_path):
    assert "one of" in _sidecar_error(
        tmp_path, '[sensors]\nkind = "skin"\nskin = [{ id = 0, name = "x", part = "link", face = "Top" }]\n')
    assert "used twice" in _sidecar_error(
        tmp_path, '[sensors]\nkind = "skin"\nskin = [{ id = 0, name = "x", part = "link", face = "Up" }, '
                  '{ id = 0, name = "y", part = "link", face = "Up" }]\n')


def test_newer_sidecar_version_is_refused(tmp_path):
    assert "newer" in _sidecar_error(tmp_path, "[robot]\nformat_version = 9\n")


def test_broken_mjcf_names_the_file(tmp_path):
    path = tmp_path / "broken.xml"
    path.write_text("<mujoco><worldbody><body><joint type='hinge'/></worldbody></mujoco>")
    with pytest.raises(RobotDescriptionError) as info:
        load_robot(path)
    assert "broken.xml" in str(info.value)


def test_unknown_robot_lists_the_bundled_ones():
    with pytest.raises(RobotDescriptionError) as info:
        load_robot("nosuchrobot")
    assert "vision4g" in str(info.value)
