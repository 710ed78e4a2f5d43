"""Other people's robots as their files come: a mesh humanoid with no floor, light or sky gets the
editor's (in the compiled model only), its ``*_act`` position servos are its joints' servos (gains
and force range kept), its fitted skin shows the legend's side colours, and a Menagerie-style
scene.xml that includes it gives the robot on that scene's floor under its lights."""

from __future__ import annotations

import itertools

import mujoco
import numpy as np
import pytest
from mesh_humanoid import FORCE_NM, JOINTS, KP, write_mesh_humanoid

from robot.model import load_robot
from robot.scenery import PREFIX
from sim.environment import build_model
from sim.render import CAMERA_PRESETS, SKIN_LEFT, SKIN_RIGHT, Overlays, RobotRenderer
from sim.simulation import Simulation


@pytest.fixture(scope="module")
def files(tmp_path_factory):
    return write_mesh_humanoid(tmp_path_factory.mktemp("mesh_op3"))


@pytest.fixture(scope="module")
def robot(files):
    return load_robot(files[0])


def _names(m: mujoco.MjModel, kind: mujoco.mjtObj, count: int) -> list[str]:
    return [mujoco.mj_id2name(m, kind, k) or "" for k in range(count)]


def _stage(m: mujoco.MjModel) -> tuple[list[str], list[str], bool]:
    floors = [mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_GEOM, g) or "" for g in range(m.ngeom)
              if m.geom_bodyid[g] == 0 and m.geom_type[g] == mujoco.mjtGeom.mjGEOM_PLANE]
    lights = _names(m, mujoco.mjtObj.mjOBJ_LIGHT, m.nlight)
    sky = any(m.tex_type[t] == mujoco.mjtTexture.mjTEXTURE_SKYBOX for t in range(m.ntex))
    return floors, lights, sky


def test_a_robot_without_floor_light_or_sky_gets_the_editor_s_in_memory_only(files, robot):
    text = files[0].read_text()
    for m in (robot.mj_model, build_model(robot)):
        floors, lights, sky = _stage(m)
        assert floors == [PREFIX + "floor"]
        assert lights == [PREFIX + "key", PREFIX + "fill"]
        assert sky
    assert files[0].read_text() == text  # the user's file is not written
    own = mujoco.MjModel.from_xml_path(str(files[0]))
    assert _stage(own) == ([], [], False)


def test_the_view_of_such_a_robot_is_not_black(robot):
    renderer = RobotRenderer(robot, 160, 120)
    try:
        frame = renderer.render(robot.grounded_qpos(robot.default_posture), Overlays())
    finally:
        renderer.close()
    dark = np.mean(frame.max(axis=2) < 40)
    assert dark < 0.2  # the sky and the floor fill what is not the robot


@pytest.mark.parametrize("which", [0, 1])
def test_every_camera_preset_frames_the_robot_alone_or_in_its_scene(files, which):
    robot = load_robot(files[which])
    renderer = RobotRenderer(robot, 320, 240)
    xpos, xmat = robot.geom_poses(robot.default_posture, robot.grounded_qpos(robot.default_posture))
    signs = np.array(list(itertools.product([-1, 1], repeat=3)))
    corners = np.concatenate([xpos[p.geom_id] + (signs * p.half_size_m) @ xmat[p.geom_id].T for p in robot.parts])
    try:
        for preset in CAMERA_PRESETS:
            renderer.set_preset(preset)
            pixels = np.array([renderer.project(c) for c in corners])
            assert np.all(pixels >= 0) and np.all(pixels[:, 0] < 320) and np.all(pixels[:, 1] < 240), preset
            if preset == "front":  # and fills a good part of the view, the added floor or not
                assert pixels[:, 1].max() - pixels[:, 1].min() > 0.5 * 240
    finally:
        renderer.close()


def test_the_robot_stands_on_the_added_floor_in_the_simulation(robot):
    simulation = Simulation(robot)
    simulation.reset(robot.default_posture)
    simulation.step(int(0.5 / simulation.timestep_s))
    base_z = simulation.base_qpos()[2]
    assert 0.1 < base_z < 0.5  # neither fallen through nor left in the air


def test_position_actuators_named_otherwise_are_the_joints_servos(robot):
    m = robot.mj_model
    assert robot.additions.servos == () and robot.describe()["servos_added"] == []
    assert m.nu == len(JOINTS)
    for model in (m, build_model(robot)):
        for joint in JOINTS:
            actuator = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_ACTUATOR, joint)
            assert actuator >= 0, joint
            assert model.actuator_trnid[actuator, 0] == mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, joint)
            assert model.actuator_gainprm[actuator, 0] == pytest.approx(KP)
            assert list(model.actuator_forcerange[actuator]) == pytest.approx([-FORCE_NM, FORCE_NM])
    # the file's sensor on a renamed servo still reads it
    sensor = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_SENSOR, "r_knee_torque")
    assert m.sensor_objid[sensor] == mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_ACTUATOR, "r_knee")
    Simulation(robot)  # finds every joint's servo by its name


def test_the_fitted_skin_over_dark_meshes_shows_the_legend_s_side_colours(robot):
    renderer = RobotRenderer(robot, 320, 240)
    renderer.set_preset("front")
    qpos = robot.grounded_qpos(robot.default_posture)
    try:
        frame = renderer.render(qpos, Overlays()).astype(float)
        xpos, _ = robot.geom_poses(robot.default_posture, qpos)
        seen = {}
        for side in ("r_shin", "l_shin"):
            part = next(p for p in robot.parts if p.body == side)
            x, y = (round(float(v)) for v in renderer.project(xpos[part.geom_id]))
            seen[side] = frame[y - 2:y + 3, x - 2:x + 3].mean(axis=(0, 1))
    finally:
        renderer.close()
    right, left = seen["r_shin"], seen["l_shin"]
    assert right[2] > right[0] + 30  # blue, as the legend's right side
    assert left[0] > left[2] + 30  # orange, as its left side
    assert SKIN_RIGHT[2] > SKIN_RIGHT[0] and SKIN_LEFT[0] > SKIN_LEFT[2]


def test_a_scene_file_gives_the_robot_on_its_floor_under_its_lights(files, robot):
    scene = load_robot(files[1])
    assert scene.joint_names == robot.joint_names
    assert scene.name == files[1].parent.name and scene.title == "mesh_op3 scene"
    floors, lights, sky = _stage(scene.mj_model)
    assert floors == ["floor"] and lights == ["scene_light"] and sky
    assert not scene.additions.scenery
    actuator = mujoco.mj_name2id(scene.mj_model, mujoco.mjtObj.mjOBJ_ACTUATOR, "l_knee")
    assert scene.mj_model.actuator_gainprm[actuator, 0] == pytest.approx(KP)
    simulation = Simulation(scene)
    simulation.reset(scene.default_posture)
    simulation.step(int(0.3 / simulation.timestep_s))
    assert simulation.base_qpos()[2] > 0.1
