"""A user's own capsule humanoid in simulation, at any size and mass: the added servos stay stable,
a simulation that does diverge says so and is put back at rest, the start heights come from its
geometry, and fitted skins feel the rough tiles."""

import math
import time

import mujoco
import numpy as np
import pytest
from generated_robots import capsule_humanoid_xml, write

from robot.model import load_robot
from robot.motion import Keyframe, KeyframeMotion
from sim.backend import MujocoBackend
from sim.run import run_policy
from sim.simulation import Simulation

VARIANTS = {  # name -> capsule_humanoid_xml arguments
    "1.5 m": {},
    "0.5 m": {"scale": 0.35},
    "0.3 m, no armature": {"scale": 0.2, "armature": 0},
    "0.3 m, its own armature dwarfing its links": {"scale": 0.2},
    "heavier": {"density": 4000},
    "lighter limbs": {"limb_density": 50},
    "0.5 m, light limbs, no armature or damping": {"scale": 0.35, "limb_density": 30, "armature": 0, "damping": 0},
    "2 m, heavy, light limbs, no armature": {"scale": 1.3, "density": 5000, "limb_density": 30, "armature": 0,
                                             "damping": 0},
    "RK4 at 10 ms": {"integrator": "RK4", "timestep": 0.01},
    "0.5 m, RK4, no armature": {"scale": 0.35, "integrator": "RK4", "armature": 0, "damping": 0},
}


def humanoid_file(folder, **variant):
    integrator = variant.pop("integrator", None)
    text = capsule_humanoid_xml(**variant)
    if integrator:
        text = text.replace("<option ", f'<option integrator="{integrator}" ')
    return write(folder, "humanoid.xml", text)


def unstable_warnings(sim):
    return sum(sim.data.warning[int(k)].number for k in (mujoco.mjtWarning.mjWARN_BADQACC,
                                                         mujoco.mjtWarning.mjWARN_BADQVEL,
                                                         mujoco.mjtWarning.mjWARN_BADQPOS))


def wave(robot):
    """A motion over the waist, an arm, a shoulder and a knee, there and back twice in 1.2 s."""
    rest = robot.default_posture
    out = rest.copy()
    for name, angle in (("elbow_right", 0.8), ("shoulder1_right", 0.5), ("shoulder2_left", -1.0),
                        ("abdomen_z", 0.5), ("abdomen_y", -0.5), ("knee_right", -1.5)):
        out[robot.joint_index[name]] = angle
    return KeyframeMotion(robot.joint_names, [Keyframe(t, p) for t, p in
                                              zip((0, 0.3, 0.6, 0.9, 1.2), (rest, out, rest, out, rest), strict=True)])


@pytest.mark.parametrize("variant", VARIANTS)
def test_the_added_servos_stay_stable_on_any_capsule_humanoid(tmp_path, variant):
    """A motion for 3 s, standing and held by the torso, then targets jumping between random
    postures of the whole range (limbs slammed into each other) for 3 s: no MuJoCo instability."""
    robot = load_robot(humanoid_file(tmp_path, **VARIANTS[variant]))
    rng = np.random.default_rng(0)
    for fixed_base in (False, True):
        sim = Simulation(robot, fixed_base=fixed_base)
        run_policy(sim, wave(robot), 3.0)
        assert sim.problems == 0 and unstable_warnings(sim) == 0, sim.last_problem
        steps = max(1, round(0.01 / sim.timestep_s))
        for tick in range(300):
            if tick % 30 == 0:
                sim.set_targets(rng.uniform(robot.lower_rad, robot.upper_rad))
            sim.step(steps)
        assert sim.problems == 0 and unstable_warnings(sim) == 0, (fixed_base, sim.last_problem)
        assert np.isfinite(sim.data.qpos).all()


def test_the_servos_follow_a_motion_on_a_small_and_a_large_humanoid(tmp_path):
    for variant in ("0.5 m", "1.5 m"):
        robot = load_robot(humanoid_file(tmp_path, **VARIANTS[variant]))
        sim = Simulation(robot, fixed_base=True)
        motion = wave(robot)
        run_policy(sim, motion, 0.3)  # at the far posture at the end
        elbow = robot.joint_index["elbow_right"]
        assert sim.posture()[elbow] == pytest.approx(0.8, abs=math.radians(8)), variant


# -- divergence is detected, told and undone -------------------------------------------------------

@pytest.fixture(scope="module")
def small_humanoid(tmp_path_factory):
    return load_robot(humanoid_file(tmp_path_factory.mktemp("small"), scale=0.35))


def test_a_diverged_simulation_is_put_back_at_rest_and_says_where(small_humanoid):
    robot = small_humanoid
    sim = Simulation(robot)
    posture = robot.default_posture.copy()
    posture[robot.joint_index["elbow_left"]] = 0.4
    sim.reset(posture)
    sim.step(20)
    rest_qpos = sim.data.qpos.copy()
    sim.data.qvel[robot.joints[robot.joint_index["knee_right"]].dof_address] = 1e12  # what an unstable step leaves
    sim.step(5)
    assert sim.problems == 1
    problem = sim.last_problem
    assert problem.diverged and "knee_right" in problem.message and "unstable" in problem.message
    assert problem.time_s == pytest.approx(0.125) and sim.time_s == pytest.approx(0.125)  # the clock goes on
    assert np.isfinite(sim.data.qpos).all() and np.isfinite(sim.data.qvel).all()
    assert sim.posture() == pytest.approx(posture)  # at rest where it last started, not at the model's qpos0
    assert sim.data.qpos[2] == pytest.approx(rest_qpos[2], abs=0.01)
    sim.step(100)
    assert sim.problems == 1  # and it runs on from there


def test_the_simulated_backend_reports_the_divergence_to_the_editor(small_humanoid, tmp_path):
    from app.core import Editor

    editor = Editor(small_humanoid, tmp_path / "m.sqlite")
    told = []
    editor.message.connect(told.append)
    backend = MujocoBackend(small_humanoid, realtime=False)
    editor.robot_session.connect_backend(backend)
    try:
        target = small_humanoid.default_posture.copy()
        target[small_humanoid.joint_index["elbow_right"]] = 0.8
        backend.command(target, 5.0)
        with backend._lock:
            backend.sim.data.qvel[:] = 1e12
        deadline = time.monotonic() + 10
        while backend.problems == 0 and time.monotonic() < deadline:
            time.sleep(0.01)
        assert backend.problems == 1 and not backend.last_problem.fatal
        assert backend.connected  # it runs on, at rest, with the move dropped
        assert np.isfinite(backend.latest_state().posture).all()
        editor.tick(0.1)
        assert any("simulation unstable" in m for m in told), told
    finally:
        editor.disconnect()


# -- start heights from the geometry ---------------------------------------------------------------

def ground_contacts(sim):
    m, d = sim.model, sim.data
    return [c for c in d.contact[:d.ncon] if (m.geom_bodyid[c.geom1] == 0) != (m.geom_bodyid[c.geom2] == 0)]


@pytest.mark.parametrize("scale", [0.35, 1.0, 1.3])
@pytest.mark.parametrize("start", ["standing", "prone"])
def test_a_robot_of_any_size_starts_on_the_floor_neither_above_nor_in_it(tmp_path, scale, start):
    robot = load_robot(humanoid_file(tmp_path, scale=scale))
    sim = Simulation(robot)
    sim.reset(None, start)
    m, floor = sim.model, mujoco.mj_name2id(sim.model, mujoco.mjtObj.mjOBJ_GEOM, "floor")
    solid = [g for g in range(m.ngeom) if m.geom_bodyid[g] != 0 and m.geom_contype[g] | m.geom_conaffinity[g]]
    gap = min(mujoco.mj_geomDistance(m, sim.data, g, floor, 0.5, None) for g in solid)
    assert abs(gap) < 0.001  # its lowest point on the floor: not above it, not in it
    start_z = sim.data.qpos[2]
    heights = []
    for _ in range(30):
        sim.step(round(0.01 / sim.timestep_s))
        heights.append(sim.data.qpos[2])
    assert np.ptp([start_z, *heights]) < 0.03 * 1.5 * scale  # it neither drops nor is thrown up
    assert sim.problems == 0
    down = sim.data.xmat[sim.torso].reshape(3, 3)[:, 0 if start == "prone" else 2]  # front down / up up
    assert down[2] == pytest.approx(-1.0 if start == "prone" else 1.0, abs=0.15)


# -- fitted skins on the rough tiles ---------------------------------------------------------------

@pytest.mark.parametrize("scale", [0.35, 1.0])
def test_lying_on_the_tiles_presses_the_fitted_faces_that_touch_them(tmp_path, scale):
    from sim.environment import Environment

    robot = load_robot(humanoid_file(tmp_path, scale=scale))
    sim = Simulation(robot, Environment(rough_seed=0))
    for start in ("standing", "prone"):  # tilted tiles stand proud of z = 0: the start is lifted clear
        sim.reset(None, start)
        assert min((c.dist for c in ground_contacts(sim)), default=0.0) > -0.001, start
    sim.step(round(0.5 / sim.timestep_s))
    touch = sim.touch()
    on = {face: {robot.sensors[k].name for k in np.flatnonzero(touch > 0.01) if robot.sensors[k].face == face}
          for face in ("Front", "Back")}
    assert len(on["Front"]) >= 3, on  # it lies on its front (hands and toes under it) ...
    assert on["Back"] == set()  # ... and nothing presses its back
    names = {mujoco.mj_id2name(sim.model, mujoco.mjtObj.mjOBJ_GEOM, int(g)) or ""
             for c in ground_contacts(sim) for g in (c.geom1, c.geom2)}
    assert any(n.startswith("tile_") for n in names) and not {n for n in names if n.endswith("_skin")} - {
        f"{b}_skin" for b in (p.body for p in robot.parts)}
    assert any(n.endswith("_skin") for n in names)  # the skins themselves lie on the tiles
