"""Any humanoid's MJCF (or URDF) becomes a robot to touch and teach: a fitted cuboid skin, joint
groups and mirror pairs inferred, position servos added, the camera framed from the extent."""

import itertools
import json
import subprocess
import sys
import tomllib

import mujoco
import numpy as np
import pytest
from generated_robots import (
    ARM_JOINTS,
    HUMANOID_JOINTS,
    URDF_JOINTS,
    capsule_humanoid_xml,
    mesh_free_arm_xml,
    urdf_biped,
    write,
)

from conftest import MOTIONS, ROOT
from interpret.interpreter import TouchInterpreter
from interpret.teachers import DirectTeacher
from robot.faces import FACES
from robot.formats.motion_io import load_motion, save_motion
from robot.model import load_robot
from robot.motion import Keyframe, KeyframeMotion
from robot.skin_fit import geom_reach
from sim.render import CAMERA_PRESETS, Overlays, RobotRenderer
from sim.simulation import Simulation

HUMANOID_BODIES = [
    "torso", "head", "waist_lower", "pelvis", "thigh_right", "shin_right", "foot_right", "thigh_left", "shin_left",
    "foot_left", "upper_arm_right", "lower_arm_right", "hand_right", "upper_arm_left", "lower_arm_left", "hand_left",
]


@pytest.fixture(scope="module")
def humanoid_file(tmp_path_factory):
    return write(tmp_path_factory.mktemp("humanoid"), "humanoid.xml", capsule_humanoid_xml())


@pytest.fixture(scope="module")
def humanoid(humanoid_file):
    return load_robot(humanoid_file)


@pytest.fixture(scope="module")
def arm(tmp_path_factory):
    return load_robot(write(tmp_path_factory.mktemp("arm"), "arm.xml", mesh_free_arm_xml()))


@pytest.fixture(scope="module")
def biped(tmp_path_factory):
    return load_robot(write(tmp_path_factory.mktemp("biped"), "biped.urdf", urdf_biped()))


# -- the skin ------------------------------------------------------------------------------------

def test_every_body_of_a_capsule_humanoid_gets_six_face_sensors(humanoid):
    assert humanoid.joint_names == HUMANOID_JOINTS
    assert [p.body for p in humanoid.parts] == HUMANOID_BODIES
    assert all(p.fitted for p in humanoid.parts)
    assert [s.name for s in humanoid.sensors] == [f"{b}{f}" for b in HUMANOID_BODIES for f in FACES]


def test_the_skin_adds_no_mass_and_leaves_the_users_file_alone(humanoid_file, humanoid):
    before = humanoid_file.read_text()
    raw = mujoco.MjModel.from_xml_path(str(humanoid_file))
    assert humanoid.total_mass_kg() == pytest.approx(float(np.sum(raw.body_mass)))
    humanoid.model_spec().compile()
    assert humanoid_file.read_text() == before


def test_a_fitted_cuboid_encloses_its_geoms_and_is_tight(humanoid):
    m = humanoid.mj_model
    directions = np.concatenate((np.eye(3), -np.eye(3)))
    for part in humanoid.parts:
        geoms = [g for g in range(m.ngeom) if m.geom_bodyid[g] == part.body_id and g != part.geom_id]
        rotation = m.geom_quat[part.geom_id]
        frame = np.zeros(9)
        mujoco.mju_quat2Mat(frame, rotation)
        frame = frame.reshape(3, 3)
        # how far the body's geoms reach along the box's own axes, from the box centre
        reach = np.max([geom_reach(m, g, directions @ frame.T) for g in geoms], axis=0)
        centre = np.concatenate((frame.T @ m.geom_pos[part.geom_id], -(frame.T @ m.geom_pos[part.geom_id])))
        from_centre = reach - centre
        half = np.tile(part.half_size_m, 2)
        assert np.all(from_centre <= half + 1e-9), part.name  # inside
        assert np.all(from_centre >= half - 0.003), part.name  # touching every face (pad 2 mm)


def test_a_mesh_free_arm_and_a_urdf_get_skins_too(arm, biped):
    assert arm.joint_names == ARM_JOINTS
    assert {"baseUp", "upperFront", "foreLeft", "gripperFront"} <= {s.name for s in arm.sensors}
    assert biped.joint_names == URDF_JOINTS
    assert {"l_thighFront", "r_shinBack"} <= {s.name for s in biped.sensors}
    upper = arm.parts[arm.part_index["upper_skin"]]
    assert 2 * upper.half_size_m == pytest.approx([0.064, 0.064, 0.364], abs=1e-6)  # capsule r 3 cm, 30 cm long


def test_robot_toml_can_still_place_skin_patches_on_fitted_cuboids(tmp_path):
    write(tmp_path, "robot.xml", capsule_humanoid_xml())
    write(tmp_path, "robot.toml", '[sensors]\nkind = "skin"\nskin = [\n'
          '  { id = 3, name = "palm", part = "hand_right_skin", face = "Front", at = [0, 0] },\n]\n')
    robot = load_robot(tmp_path)
    assert [(s.id, s.name, s.part, s.face) for s in robot.sensors] == [(3, "palm", "hand_right_skin", "Front")]


# -- picking, reddening, touch in simulation --------------------------------------------------

@pytest.fixture(scope="module")
def renderer(humanoid):
    r = RobotRenderer(humanoid, 480, 640)
    yield r
    r.close()


def _centre(robot, name):
    return robot.sensor_frames(robot.default_posture, grounded=True)[0][robot.sensor_index[name]]


@pytest.mark.parametrize("name", ["hand_rightFront", "hand_leftFront", "headFront", "torsoFront", "shin_leftFront"])
def test_a_pick_on_the_humanoid_gives_the_face_under_the_mouse(renderer, humanoid, name):
    renderer.set_preset("front")
    x, y = renderer.project(_centre(humanoid, name))
    hit = renderer.pick(x, y, humanoid.grounded_qpos(humanoid.default_posture))
    assert hit is not None
    part = humanoid.parts[hit.part]
    assert f"{part.body}{hit.face}" == name


def test_a_pressed_hand_face_turns_red(renderer, humanoid):
    renderer.set_preset("front")
    qpos = humanoid.grounded_qpos(humanoid.default_posture)
    x, y = (round(v) for v in renderer.project(_centre(humanoid, "hand_rightFront")))
    intensities = np.zeros(humanoid.n_sensors)
    plain = renderer.render(qpos, Overlays(intensities=intensities))[y, x].astype(int)
    intensities[humanoid.sensor_index["hand_rightFront"]] = 1.0
    pressed = renderer.render(qpos, Overlays(intensities=intensities))[y, x].astype(int)
    assert pressed[0] - (pressed[1] + pressed[2]) / 2 > plain[0] - (plain[1] + plain[2]) / 2 + 60


def test_standing_in_simulation_presses_the_soles(humanoid):
    sim = Simulation(humanoid)
    sim.reset()
    sim.step(int(0.3 / sim.timestep_s))
    touch = sim.touch()
    pressed = {humanoid.sensors[k].name for k in np.flatnonzero(touch > 0.05)}
    assert {"foot_rightDown", "foot_leftDown"} <= pressed
    assert not pressed & {"headUp", "torsoFront", "hand_rightFront"}


# -- groups and mirroring -----------------------------------------------------------------------

def test_groups_and_mirror_pairs_are_inferred_for_the_humanoid(humanoid):
    assert humanoid.inferred == ["groups", "mirror"]
    assert humanoid.layout.groups == {
        "torso": ["abdomen_z", "abdomen_y", "abdomen_x"],
        "right_arm": ["shoulder1_right", "shoulder2_right", "elbow_right"],
        "left_arm": ["shoulder1_left", "shoulder2_left", "elbow_left"],
        "right_leg": ["hip_x_right", "hip_z_right", "hip_y_right", "knee_right", "ankle_y_right", "ankle_x_right"],
        "left_leg": ["hip_x_left", "hip_z_left", "hip_y_left", "knee_left", "ankle_y_left", "ankle_x_left"],
    }
    signs = {right: sign for right, _, sign in humanoid.mirror_pairs}
    # the file mirrors the hip and ankle axes itself (same angle, mirrored motion) but not the arms'
    assert signs == {"hip_x_right": 1, "hip_z_right": 1, "hip_y_right": 1, "knee_right": 1, "ankle_y_right": 1,
                     "ankle_x_right": 1, "shoulder1_right": -1, "shoulder2_right": -1, "elbow_right": -1}
    assert humanoid.layout.mirror_negate == ["abdomen_z", "abdomen_x"]


def test_mirroring_a_posture_swaps_left_and_right(humanoid):
    posture = np.zeros(humanoid.n_joints)
    for name, angle in (("knee_right", -0.8), ("shoulder1_right", 0.3), ("abdomen_z", 0.2), ("abdomen_y", 0.1)):
        posture[humanoid.joint_index[name]] = angle
    mirrored = dict(zip(humanoid.joint_names, humanoid.mirror(posture), strict=True))
    assert mirrored["knee_left"] == pytest.approx(-0.8) and mirrored["knee_right"] == 0
    assert mirrored["shoulder1_left"] == pytest.approx(-0.3) and mirrored["shoulder1_right"] == 0
    assert mirrored["abdomen_z"] == pytest.approx(-0.2) and mirrored["abdomen_y"] == pytest.approx(0.1)
    # and the mirrored limb really sits where the original's mirror image is
    hand = humanoid.sensor_index["hand_rightFront"]
    other = humanoid.sensor_index["hand_leftFront"]
    arm = np.zeros(humanoid.n_joints)
    arm[humanoid.joint_index["shoulder1_right"]], arm[humanoid.joint_index["elbow_right"]] = 0.5, -0.7
    right = humanoid.sensor_frames(arm)[0][hand]
    left = humanoid.sensor_frames(humanoid.mirror(arm))[0][other]
    assert left == pytest.approx(right * [1, -1, 1], abs=1e-6)


def test_inference_finds_the_bundled_robots_own_sidecar(vision4g):
    assert vision4g.layout.groups == vision4g.sidecar.groups
    assert sorted(vision4g.layout.mirror_pairs) == sorted(vision4g.sidecar.mirror_pairs)
    assert vision4g.layout.mirror_negate == vision4g.sidecar.mirror_negate


def test_l_r_prefixes_pair_and_a_lone_arm_is_one_group(biped, arm):
    assert biped.mirror_pairs == [("r_hip", "l_hip", 1), ("r_knee", "l_knee", 1)]
    assert biped.groups == {"left_leg": ["l_hip", "l_knee"], "right_leg": ["r_hip", "r_knee"]}
    assert arm.groups == {"arm": ARM_JOINTS} and arm.mirror_pairs == []


def test_a_sidecar_that_gives_groups_wins(tmp_path):
    write(tmp_path, "robot.xml", capsule_humanoid_xml())
    write(tmp_path, "robot.toml", '[groups]\nbody = ["abdomen_z", "abdomen_y"]\n')
    robot = load_robot(tmp_path)
    assert robot.inferred == ["mirror"]
    assert robot.joints[0].group == "body" and robot.joints[5].group == "other"


# -- servos and the default posture ------------------------------------------------------------

def test_motors_are_replaced_by_position_servos_named_after_the_joints(humanoid):
    m = humanoid.mj_model
    assert m.nu == len(HUMANOID_JOINTS)
    for joint in HUMANOID_JOINTS:
        a = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_ACTUATOR, joint)
        assert m.actuator_biastype[a] == mujoco.mjtBias.mjBIAS_AFFINE
        assert m.actuator_biasprm[a, 1] == pytest.approx(-m.actuator_gainprm[a, 0]) and m.actuator_gainprm[a, 0] > 0
        assert m.actuator_biasprm[a, 2] < 0  # damped


@pytest.mark.parametrize("which", ["humanoid", "arm", "biped"])
def test_the_servos_hold_a_posture_in_simulation(which, request):
    robot = request.getfixturevalue(which)
    posture = robot.clamp(np.full(robot.n_joints, 0.25) * np.where(np.arange(robot.n_joints) % 2, 1, -1))
    sim = Simulation(robot, fixed_base=True)
    sim.reset(posture)
    sim.step(int(1.0 / sim.timestep_s))
    held = sim.posture()
    sim.step(int(0.5 / sim.timestep_s))
    assert np.degrees(np.abs(sim.posture() - held)).max() < 1.0  # settled, not sagging
    assert np.degrees(np.abs(held - posture)).max() < 8.0  # a hip holding a leg out gives ~5 degrees
    target = robot.clamp(posture + 0.2)
    sim.set_targets(target)
    sim.step(int(1.0 / sim.timestep_s))
    assert np.degrees(np.abs(sim.posture() - target)).max() < 8.0


def test_the_default_posture_is_the_first_keyframe(tmp_path):
    robot = load_robot(write(tmp_path, "robot.xml", capsule_humanoid_xml(with_keyframe=True)))
    default = dict(zip(robot.joint_names, robot.default_posture, strict=True))
    assert default["knee_left"] == pytest.approx(-0.5) and default["elbow_right"] == pytest.approx(0.4)
    assert default["knee_right"] == 0
    Simulation(robot, fixed_base=True)  # the keyframe does not stop the base from being welded


# -- the camera ---------------------------------------------------------------------------------

@pytest.mark.parametrize("which", ["humanoid", "arm", "vision4g"])
def test_every_camera_preset_sees_the_whole_robot(which, request):
    robot = request.getfixturevalue(which)
    renderer = RobotRenderer(robot, 320, 240)
    xpos, xmat = robot.geom_poses(robot.default_posture, robot.grounded_qpos(robot.default_posture))
    signs = np.array(list(itertools.product([-1, 1], repeat=3)))
    corners = np.concatenate([xpos[p.geom_id] + (signs * p.half_size_m) @ xmat[p.geom_id].T for p in robot.parts])
    try:
        for preset in CAMERA_PRESETS:
            renderer.set_preset(preset)
            pixels = np.array([renderer.project(c) for c in corners])
            assert np.all(pixels >= 0) and np.all(pixels[:, 0] < 320) and np.all(pixels[:, 1] < 240), preset
            if preset == "front":  # and fills a good part of the view
                assert pixels[:, 1].max() - pixels[:, 1].min() > 0.5 * 240
    finally:
        renderer.close()


# -- the command line ---------------------------------------------------------------------------

def run(*args):
    return subprocess.run([sys.executable, "main.py", *args], cwd=ROOT, capture_output=True, text=True, timeout=120)


def test_info_prints_the_inferred_layout_as_robot_toml(tmp_path, humanoid_file, humanoid):
    result = run("info", str(humanoid_file))
    assert result.returncode == 0, result.stderr
    toml_text = result.stdout[result.stdout.index("[groups]"):]
    assert tomllib.loads(toml_text)["mirror"]["negate"] == ["abdomen_z", "abdomen_x"]
    write(tmp_path, "robot.xml", humanoid_file.read_text())
    write(tmp_path, "robot.toml", toml_text)
    copied = load_robot(tmp_path)  # the printed tables, copied into a sidecar, give the same robot
    assert copied.inferred == []
    assert copied.groups == humanoid.groups and copied.mirror_pairs == humanoid.mirror_pairs
    assert np.array_equal(copied.mirror(np.arange(21.0) / 50), humanoid.mirror(np.arange(21.0) / 50))


def test_info_json_describes_a_capsule_humanoid(humanoid_file):
    result = run("info", str(humanoid_file), "--json")
    assert result.returncode == 0, result.stderr
    info = json.loads(result.stdout)
    assert len(info["sensors"]) == 6 * len(HUMANOID_BODIES)
    assert info["inferred"] == ["groups", "mirror"] and info["servos_added"] == HUMANOID_JOINTS
    assert all(p["fitted"] for p in info["parts"])
    assert info["model_name"] == "capsule_humanoid" and info["title"] == "capsule_humanoid"


def test_info_names_the_model_the_file_names(humanoid_file, biped, tmp_path):
    result = run("info", str(humanoid_file))
    assert result.returncode == 0, result.stderr
    lines = result.stdout.splitlines()
    assert lines[:2] == ["humanoid: capsule_humanoid", f"  model 'capsule_humanoid' in {humanoid_file}"]
    assert biped.model_name == "biped"  # a URDF's <robot name>
    unnamed = write(tmp_path, "plain.xml", mesh_free_arm_xml().replace('<mujoco model="arm">', "<mujoco>"))
    assert load_robot(unnamed).model_name == "" and load_robot(unnamed).title == "plain"


def test_simulate_plays_a_motion_on_the_humanoid_and_refuses_another_robots(tmp_path, humanoid_file, humanoid):
    raised = humanoid.default_posture.copy()
    raised[humanoid.joint_index["elbow_right"]] = 0.8
    motion = KeyframeMotion(humanoid.joint_names, [Keyframe(0.0, humanoid.default_posture), Keyframe(1.0, raised)])
    save_motion(motion, tmp_path / "wave.json")
    result = run("simulate", str(tmp_path / "wave.json"), "--robot", str(humanoid_file), "--json")
    assert result.returncode == 0, result.stderr
    report = json.loads(result.stdout)
    assert report["sim_time_s"] == pytest.approx(2.0) and report["fell"] is False  # it stands and waves
    result = run("simulate", str(MOTIONS / "stand.json"), "--robot", str(humanoid_file))
    assert result.returncode != 0
    assert "missing: abdomen_z" in result.stderr and "unknown to this robot: neck" in result.stderr
    with pytest.raises(ValueError, match="RshoulderPitch"):
        load_motion(MOTIONS / "stand.json", humanoid.joint_names)


def test_screenshot_renders_the_humanoid(tmp_path, humanoid_file):
    out = tmp_path / "shot.png"
    result = run("screenshot", str(out), "--robot", str(humanoid_file), "--size", "640x400",
                 "--touch", "hand_rightFront=0.8")
    assert result.returncode == 0, result.stderr
    assert out.stat().st_size > 10_000


def test_the_interpreter_learns_touches_on_the_fitted_skin(humanoid):
    teacher = DirectTeacher(humanoid)  # needs a sensor whose push turns each joint either way
    interpreter = TouchInterpreter(humanoid.n_sensors, humanoid.n_joints)
    current = humanoid.default_posture
    context = interpreter.context(current)
    intents = []
    for joint in range(humanoid.n_joints):
        target = current.copy()
        target[joint] += 0.1 if humanoid.upper_rad[joint] - current[joint] > 0.1 else -0.1
        intents.append(teacher.intent(current, target))
        interpreter.add(intents[-1].touch, context, intents[-1].delta)
    for intent in intents:
        assert interpreter.interpret(intent.touch, context) == pytest.approx(intent.delta, abs=1e-6)


def test_a_mesh_body_gets_the_box_of_its_vertices(tmp_path):
    corners = [(x, y, z) for x in (0.0, 0.12) for y in (-0.02, 0.02) for z in (0.0, 0.03)]
    vertices = " ".join(f"{v:g}" for corner in corners for v in corner)
    path = write(tmp_path, "robot.xml", f"""<mujoco>
  <asset><mesh name="wedge" vertex="{vertices}"/></asset>
  <worldbody><body name="link" pos="0 0 0.5"><joint name="pivot" axis="0 1 0"/>
    <geom type="mesh" mesh="wedge" pos="0.01 0 0"/></body></worldbody>
</mujoco>""")
    robot = load_robot(path)
    (part,) = robot.parts
    assert part.fitted and 2 * part.half_size_m == pytest.approx([0.124, 0.044, 0.034], abs=1e-6)
    centre = robot.mj_model.geom_pos[part.geom_id]
    assert centre == pytest.approx([0.07, 0.0, 0.015], abs=1e-6)


def test_the_editor_core_touches_teaches_mirrors_and_plays_a_capsule_humanoid(humanoid, tmp_path):
    """What a user does in the window, through the core the window drives."""
    from app.core import Editor

    editor = Editor(humanoid, tmp_path / "m.sqlite")
    hand = next(s.name for s in humanoid.sensors if s.name.startswith("hand_right"))
    start = editor.posture()
    first = editor.touch({hand: 0.6})  # a new user: the push prior, on the arm holding the hand only
    moved = np.flatnonzero(np.abs(first) > 1e-9)
    assert np.isfinite(first).all() and moved.size
    arm = {j for j in range(humanoid.n_joints) if "right" in humanoid.joint_names[j]}
    assert set(moved) <= arm, [humanoid.joint_names[j] for j in moved]
    assert editor.pedal_down()
    right, left = humanoid.mirror_pairs[0][:2]
    r = humanoid.joint_index[right]
    toward_middle = 1.0 if start[r] < (humanoid.lower_rad[r] + humanoid.upper_rad[r]) / 2 else -1.0
    target = start[r] + 0.15 * toward_middle  # room for the same change once more
    editor.set_joint(right, target)
    example = editor.pedal_up()
    assert example is not None and example.delta[r] == pytest.approx(target - start[r], abs=1e-6)
    assert editor.touch({hand: 0.6})[r] != 0  # the taught meaning answers the touch
    shown = editor.posture()
    editor.mirror()
    assert editor.posture() == pytest.approx(humanoid.clamp(humanoid.mirror(shown)))
    assert editor.posture()[humanoid.joint_index[left]] != pytest.approx(shown[humanoid.joint_index[left]])
    editor.connect("sim:flat")
    editor.cursor_s = 0.0
    editor.play(now_s=0.0)
    editor.tick(0.05)
    editor.disconnect()
