"""The cost of the self-collision check along a move's path (robot.collision.SelfCollision.sweep)
for a typical edit, a big jump and one 20 ms playback step, compared with a bare ``mj_collision``
call on the same model in the same run.  A GUI frame is ~16 ms: a check must stay well below."""

from __future__ import annotations

import statistics
import sys
import time
from pathlib import Path

import mujoco
import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from robot.collision import SelfCollision
from robot.formats.motion_io import load_motion
from robot.model import load_robot

ROOT = Path(__file__).resolve().parent.parent


def median_s(work, repeats: int = 200) -> float:
    samples = []
    for _ in range(repeats):
        start = time.perf_counter()
        work()
        samples.append(time.perf_counter() - start)
    return statistics.median(samples)


def main() -> None:
    robot = load_robot("vision4g")
    checker = SelfCollision(robot)
    data = mujoco.MjData(robot.mj_model)
    data.qpos[:] = robot.qpos(robot.default_posture)
    mujoco.mj_kinematics(robot.mj_model, data)
    bare = median_s(lambda: mujoco.mj_collision(robot.mj_model, data), 2000)
    print(f"bare mj_collision: {1e6 * bare:.1f} us (baseline)")

    start = robot.default_posture
    edit = start.copy()
    edit[robot.joint_index["RelbowRoll"]] += np.radians(30)  # a touch edit: one joint, 30 degrees
    jump = start.copy()
    jump[robot.joint_index["RshoulderPitch"]] = -2.36  # the largest jump of one shoulder
    motion = load_motion(ROOT / "resources" / "motions" / "walk.json", robot.joint_names)
    step = (motion.sample(1.0), motion.sample(1.02))  # one 20 ms playback step
    cases = {"typical edit (30 deg, one joint)": (start, edit),
             "big jump (2.36 rad)": (start, jump),
             "20 ms playback step (walk)": step}
    for name, (a, b) in cases.items():
        seconds = median_s(lambda a=a, b=b: checker.sweep(a, b))
        checks = checker.sweep(a, b).checks
        print(f"{name:34s}: {1e3 * seconds:6.3f} ms, {checks:3d} postures checked, "
              f"{seconds / bare:6.1f}x a bare mj_collision")


if __name__ == "__main__":
    main()
