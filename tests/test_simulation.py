"""The MuJoCo simulation: servo response, touch forces, powered-off limbs, environments, IMU,
and the sample motions in physics."""

import math

import numpy as np
import pytest

from conftest import MOTIONS
from robot.formats.motion_io import load_motion
from robot.imu import ComplementaryFilter
from sim.environment import parse_environment
from sim.run import run_policy
from sim.simulation import Simulation


def test_servo_step_response_matches_the_vs_sv410(vision4g):
    """Thesis 4.1: 0.14 s per 60 degrees without load; a 90 degree step should settle cleanly."""
    sim = Simulation(vision4g, fixed_base=True)
    joint = vision4g.joint_index["neckYaw"]  # vertical axis: no gravity load
    target = vision4g.default_posture.copy()
    target[joint] = math.radians(90)
    sim.set_targets(target)
    angles, times = [], []
    for _ in range(300):
        sim.step(1)
        angles.append(sim.posture()[joint])
        times.append(sim.time_s)
    angles = np.degrees(angles)
    t60 = times[int(np.argmax(angles >= 60))]
    assert 0.12 <= t60 <= 0.22  # the servo's 0.14 s plus the time to accelerate the head
    assert angles.max() < 95  # no big overshoot
    assert abs(angles[-1] - 90) < 2  # settled after 0.6 s


def test_standing_robot_feels_its_soles_and_pressed_faces(vision4g):
    sim = Simulation(vision4g)
    sim.reset()
    sim.step(300)
    touch = sim.touch()
    soles = [vision4g.sensor_index["RfootDown"], vision4g.sensor_index["LfootDown"]]
    assert np.all(touch[soles] > 0.3)  # ~15 N each
    others = np.delete(touch, soles)
    assert np.all(others < 0.05)


def test_neony_skin_patches_feel_the_floor(neony):
    sim = Simulation(neony)
    sim.reset()
    sim.step(300)
    touch = sim.touch()
    pressed = {neony.sensors[k].name for k in np.flatnonzero(touch > 0.02)}
    assert pressed and all("Fpalm" in name for name in pressed)


def test_a_powered_off_limb_can_be_moved_and_is_held_when_powered_on(vision4g):
    sim = Simulation(vision4g, fixed_base=True)
    arm = [vision4g.joint_index[n] for n in ("RshoulderPitch", "RshoulderRoll", "RelbowRoll")]
    mask = np.ones(22, dtype=bool)
    mask[arm] = False
    sim.set_power(mask)
    start = sim.posture()[arm].copy()
    hand = vision4g.parts[vision4g.part_index["Rhand"]]
    centre = sim.data.geom_xpos[mujoco_geom(sim, "Rhand")]
    sim.push(hand.name, centre, np.array([4.0, 0.0, 0.0]))  # pull the hand forward
    sim.step(400)
    sim.release_pushes()
    moved = sim.posture()[arm]
    assert moved[0] < start[0] - math.radians(20)  # the shoulder swung the arm forward
    sim.set_power(np.ones(22, dtype=bool))
    sim.step(500)
    assert sim.posture()[arm] == pytest.approx(moved, abs=math.radians(4))


def mujoco_geom(sim, name):
    import mujoco

    return mujoco.mj_name2id(sim.model, mujoco.mjtObj.mjOBJ_GEOM, name)


def test_environments_change_the_model(vision4g):
    flat = Simulation(vision4g)
    slippery = Simulation(vision4g, parse_environment("friction:0.1"))
    heavy = Simulation(vision4g, parse_environment("mass:0.5"))
    slope = Simulation(vision4g, parse_environment("slope:20"))
    rough = Simulation(vision4g, parse_environment("rough:3"))
    assert slippery.model.geom_friction[0, 0] == pytest.approx(0.1 * flat.model.geom_friction[0, 0])
    assert heavy.model.body_mass.sum() == pytest.approx(0.5 * flat.model.body_mass.sum())
    assert math.degrees(math.atan2(-slope.model.opt.gravity[0], -slope.model.opt.gravity[2])) == pytest.approx(20)
    tiles = rough.model.ngeom - flat.model.ngeom
    assert tiles > 50
    again = Simulation(vision4g, parse_environment("rough:3"))
    assert np.array_equal(again.model.geom_pos, rough.model.geom_pos)  # the seed decides the terrain


def test_bad_environment_is_a_clear_error():
    from robot.errors import InputError

    with pytest.raises(InputError, match="slope:DEG"):
        parse_environment("moon")


def test_imu_sees_the_tilt_against_gravity(vision4g):
    """Held upright on a stand (fixed base) while gravity is tilted 15 degrees (a slope)."""
    sim = Simulation(vision4g, parse_environment("slope:15"), fixed_base=True)
    sim.reset()
    for _ in range(100):
        sim.step(10)
    inclination, heading = sim.state().orientation
    assert math.degrees(inclination) == pytest.approx(15, abs=2)
    assert abs(heading) < 0.05


def test_imu_follows_a_falling_robot(vision4g):
    sim = Simulation(vision4g, parse_environment("slope:15"))  # standing still on a slope: it falls
    sim.reset()
    for _ in range(300):
        sim.step(10)
    estimated = math.degrees(sim.state().orientation[0])
    true_against_gravity = math.degrees(sim.true_orientation()[0]) + 15
    assert estimated == pytest.approx(true_against_gravity, abs=8)


def test_complementary_filter_integrates_the_gyro():
    imu = ComplementaryFilter(time_constant_s=1e9)  # gyro only
    for _ in range(100):
        imu.update(np.array([0, 0, 9.81]), np.array([0, 0, 0.5]), 0.01)
    assert imu.orientation()[1] == pytest.approx(0.5, abs=1e-3)


def test_the_orientation_is_the_same_whether_read_every_tick_or_once(vision4g, monkeypatch):
    """The IMU readings are filtered when the orientation is read: every one, in order."""
    import sim.simulation

    monkeypatch.setattr(sim.simulation, "IMU_BACKLOG", 37)  # also filtered when the backlog is full
    motion = load_motion(MOTIONS / "walk.json", vision4g.joint_names)
    every, once = Simulation(vision4g), Simulation(vision4g)
    read = []
    for simulation in (every, once):
        simulation.reset(motion.sample(0.0))
        for k in range(150):
            simulation.set_targets(motion.sample(0.01 * k))
            simulation.step(5)
            if simulation is every:
                read.append(simulation.state().orientation)
    assert np.array_equal(once.state().orientation, read[-1])
    assert len(set(np.round(np.array(read)[:, 0], 6))) > 10  # it did change over the walk


@pytest.mark.parametrize(("name", "seconds"), [("walk", 12.0), ("crawl", 12.0)])
def test_sample_gaits_move_forward_without_falling(vision4g, name, seconds):
    motion = load_motion(MOTIONS / f"{name}.json", vision4g.joint_names)
    result = run_policy(Simulation(vision4g), motion, seconds, motion.start)
    assert not result.fell
    assert result.forward_m > 0.05
    assert abs(result.forward_m) > 0.6 * result.distance_m  # mostly straight ahead


@pytest.mark.parametrize("name", ["stand", "kick", "squat_and_stand"])
def test_other_samples_keep_the_robot_up(vision4g, name):
    motion = load_motion(MOTIONS / f"{name}.json", vision4g.joint_names)
    assert not run_policy(Simulation(vision4g), motion, motion.duration_s + 1.0, motion.start).fell


def contact_mapped_forces(sim):
    """The readings as computed before the MJCF touch sensors (the reference): every contact's
    normal force goes to the face of the part facing the other body, and there to the patch
    nearest to the contact point.  Newtons, not normalised."""
    import mujoco

    from robot.faces import face_facing

    m, d, robot = sim.model, sim.data, sim.robot
    geom_part = {mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_GEOM, p.name): k for k, p in enumerate(robot.parts)}
    force, wrench = np.zeros(robot.n_sensors), np.zeros(6)
    for i in range(d.ncon):
        contact = d.contact[i]
        for geom, outward in ((contact.geom1, contact.frame[:3]), (contact.geom2, -contact.frame[:3])):
            part = geom_part.get(int(geom))
            if part is None:
                continue
            rotation = d.geom_xmat[geom].reshape(3, 3)
            local = rotation.T @ (contact.pos - d.geom_xpos[geom])
            sensor = robot.sensor_at(robot.parts[part].name, face_facing(rotation.T @ outward), local, reach_m=np.inf)
            if sensor is not None:
                mujoco.mj_contactForce(m, d, i, wrench)
                force[sensor] += abs(wrench[0])
    return force


def touch_runs(robot, name, seconds):
    """(MJCF touch readings, reference readings) at every control tick of ``seconds`` of a sample
    motion, after the 0.5 s the robot is given to settle (a prone start begins deep in the floor)."""
    from sim.simulation import TOUCH_FULL_SCALE_N

    motion = load_motion(MOTIONS / f"{name}.json", robot.joint_names)
    sim = Simulation(robot)
    sim.reset(motion.sample(0.0), motion.start)
    sim.step(250)
    ours, reference = [], []
    for k in range(round(seconds / 0.01)):
        sim.set_targets(motion.sample(motion.playback_time(k * 0.01)))
        sim.step(5)
        ours.append(sim.touch())
        reference.append(np.clip(contact_mapped_forces(sim) / TOUCH_FULL_SCALE_N, 0, 1))
    return np.array(ours), np.array(reference)


TOUCH_TOLERANCE = 0.01  # of full scale (0.2 N)


@pytest.mark.parametrize(("robot_name", "motion"), [("vision4g", "walk"), ("vision4g", "crawl"), ("neony", "walk")])
def test_touch_sensors_agree_with_the_contact_mapping(request, robot_name, motion):
    """Face sensors: the same face for every contact; skin patches on the feet while walking."""
    ours, reference = touch_runs(request.getfixturevalue(robot_name), motion, 1.5)
    assert reference.sum() > 100  # the run did touch the floor
    assert np.abs(ours - reference).max() <= TOUCH_TOLERANCE


def test_skin_touch_agrees_part_by_part_when_crawling(neony):
    """On a face without patches of its own a contact goes to the part's patch nearest the zone's
    cell rather than to the contact point, so at edges a neighbouring patch of the same part may
    get the load; the load on each part and in total agrees."""
    ours, reference = touch_runs(neony, "crawl", 1.5)
    part_of = np.array([neony.part_index[s.part] for s in neony.sensors])

    def per_part(readings):
        return np.stack([np.bincount(part_of, weights=row, minlength=len(neony.parts)) for row in readings])

    assert reference.sum() > 100
    assert np.abs(per_part(ours) - per_part(reference)).max() <= 2 * TOUCH_TOLERANCE
    assert ours.sum() == pytest.approx(reference.sum(), rel=0.01)


def test_imu_and_centre_of_mass_come_from_the_model_sensors(vision4g):
    import mujoco

    sim = Simulation(vision4g, accel_noise=0.0, gyro_noise=0.0)
    sim.reset()
    sim.step(300)  # standing still
    accel, gyro = sim.imu()
    up_in_torso = sim.data.xmat[sim.torso].reshape(3, 3).T @ [0, 0, 9.81]
    assert accel == pytest.approx(up_in_torso, abs=0.05)  # the specific force of gravity, torso frame
    assert np.abs(gyro).max() < 0.02
    com, velocity = sim.com()
    data = mujoco.MjData(sim.model)
    data.qpos[:], data.qvel[:] = sim.data.qpos, sim.data.qvel
    mujoco.mj_forward(sim.model, data)
    assert com == pytest.approx(data.subtree_com[sim.torso], abs=1e-4)
    assert np.linalg.norm(velocity) < 0.01
    assert sim.torso_quat() == pytest.approx(data.xquat[sim.torso], abs=1e-4)


def test_rollouts_give_the_same_results_on_any_number_of_threads(vision4g):
    from dataclasses import asdict

    from sim.rollouts import run_rollouts

    walk = load_motion(MOTIONS / "walk.json", vision4g.joint_names)
    envs = [parse_environment(text) for text in ("flat", "rough:1", "friction:0.5", "rough:1")]

    def measured(results):
        return [{k: v for k, v in asdict(r).items() if k != "wall_time_s"} for r in results]

    alone = measured(run_rollouts(vision4g, walk, envs, 1.0, threads=1))
    assert measured(run_rollouts(vision4g, walk, envs, 1.0, threads=3)) == alone
    assert alone[1] == alone[3] and alone[0] != alone[1]  # the environment decides, not the thread
    # the physics is run_policy's: the same ground covered
    played = run_policy(Simulation(vision4g, envs[1]), walk, 1.0)
    assert alone[1]["distance_m"] == pytest.approx(played.distance_m, abs=1e-9)
    assert alone[1]["roll_range_deg"] == pytest.approx(played.roll_range_deg, abs=0.5)
    assert alone[1]["fell"] == played.fell


def test_each_build_is_compiled_once_per_robot_and_environment(vision4g, monkeypatch):
    import threading

    from sim import environment

    environment.forget_compiled()
    builds = []
    real_build = environment.build_model

    def counted(robot, env=None, fixed_base=False):
        builds.append((env, fixed_base))
        return real_build(robot, env, fixed_base)

    monkeypatch.setattr(environment, "build_model", counted)
    rough, flat = parse_environment("rough:2"), parse_environment("flat")
    got = []
    threads = [threading.Thread(target=lambda: got.append(environment.compiled_model(vision4g, rough)))
               for _ in range(4)]
    for thread in threads:
        thread.start()
    for thread in threads:
        thread.join()
    assert len(builds) == 1 and all(model is got[0] for model in got)  # four asked, one built
    assert environment.compiled_model(vision4g, parse_environment("rough:2")) is got[0]
    assert environment.compiled_model(vision4g, flat) is not got[0]
    assert environment.compiled_model(vision4g, flat, fixed_base=True).nq == got[0].nq - 7
    assert len(builds) == 3
    # a simulation steps its own copy: the kept build is never changed by a run
    sim = Simulation(vision4g, rough, model=got[0])
    sim.model.opt.timestep = 0.001
    assert got[0].opt.timestep != 0.001
    # the oldest builds go past the limit
    monkeypatch.setattr(environment, "COMPILED_PER_ROBOT", 2)
    environment.compiled_model(vision4g, parse_environment("friction:0.5"))
    environment.compiled_model(vision4g, rough)
    assert len(builds) == 5  # rough:2 and flat went when friction:0.5 came: rough:2 is built again
    environment.forget_compiled()
