"""Simulation speed (issues 5, 17): real-time factor of the 22-DOF robot walking, single thread,
headless, with the full sensor set (touch, IMU, centre of mass), on the flat floor and on the
rough tiles.

Baseline, in the same process: a bare loop of single ``mj_step`` calls of the same model with
MuJoCo's sensors switched off, driven by the same precomputed servo targets (so it walks the same
way and meets the same contacts): pure physics.  Ours is ``run_policy`` (sensors computed in C on
the last step of each control tick, the IMU filter updated every tick), and the same loop reading
the whole ``RobotState`` (touch, IMU, CoM) every tick, as the simulated backend does.  The machine
is shared, so the runs alternate for ``ROUNDS`` rounds and each figure is the median.

Batched rollouts (``sim.rollouts.run_rollouts``): ``N_ROLLOUTS`` walks on rough terrain of
different seeds on one thread and on ``THREADS`` threads, alternating, best of ``ROUNDS``; the
figure is the speed-up of the threaded batch over the one-thread batch, printed with the load
average (the machine's other users take cores too).
Targets: >= 20x real time (issue 5); >= 0.8x the bare physics loop, rollouts on K threads
>= 0.8 K times one thread (issue 17)."""

from __future__ import annotations

import copy
import os
import statistics
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

import mujoco  # noqa: E402
import numpy as np  # noqa: E402

from robot.model import load_robot  # noqa: E402
from robot.motion_io import load_motion  # noqa: E402
from sim.environment import parse_environment  # noqa: E402
from sim.rollouts import run_rollouts  # noqa: E402
from sim.run import CONTROL_PERIOD_S, run_policy, sample_postures  # noqa: E402
from sim.simulation import Simulation  # noqa: E402

SIM_SECONDS = 5.0
ROUNDS = 5
N_ROLLOUTS = 4
THREADS = 2
ROLLOUT_SECONDS = 3.0


def bare_seconds(sim: Simulation, targets: np.ndarray, steps: int) -> float:
    """Wall time of the bare physics loop of ``sim``'s model (sensors off) over ``targets``."""
    model = copy.copy(sim.model)
    model.opt.disableflags |= mujoco.mjtDisableBit.mjDSBL_SENSOR
    data = mujoco.MjData(model)
    data.qpos[:], data.ctrl[:] = sim.data.qpos, sim.data.ctrl
    mujoco.mj_forward(model, data)
    actuator = sim.actuator
    start = time.perf_counter()
    for target in targets:
        data.ctrl[actuator] = target
        for _ in range(steps):
            mujoco.mj_step(model, data)
    return time.perf_counter() - start


def state_every_tick_seconds(sim: Simulation, targets: np.ndarray, steps: int) -> float:
    start = time.perf_counter()
    for target in targets:
        sim.set_targets(target, clamp=False)
        sim.step(steps)
        sim.state()
    return time.perf_counter() - start


def main() -> None:
    robot = load_robot("vision4g")
    walk = load_motion(ROOT / "resources" / "motions" / "walk.json", robot.joint_names)
    for env_name in ("flat", "rough:1"):
        sim = Simulation(robot, parse_environment(env_name))
        steps = max(1, round(CONTROL_PERIOD_S / sim.timestep_s))
        ticks = round(SIM_SECONDS / (steps * sim.timestep_s))
        times = [walk.playback_time(k * steps * sim.timestep_s) for k in range(ticks)]
        targets = robot.clamp(sample_postures(walk, times))
        ours, full, bare, result = [], [], [], None
        for _ in range(ROUNDS):
            result = run_policy(sim, walk, SIM_SECONDS)
            ours.append(result.sim_time_s / result.wall_time_s)
            sim.reset(walk.sample(0.0))
            bare.append(SIM_SECONDS / bare_seconds(sim, targets, steps))
            full.append(SIM_SECONDS / state_every_tick_seconds(sim, targets, steps))
        ours_x, full_x, bare_x = (statistics.median(v) for v in (ours, full, bare))
        print(f"{env_name:8s}: run_policy {ours_x:5.1f}x real time ({result.forward_m:+.2f} m in "
              f"{SIM_SECONDS:g} s, fell={result.fell}); with the whole RobotState every tick {full_x:5.1f}x; "
              f"bare mj_step loop {bare_x:5.1f}x; ratios {ours_x / bare_x:.2f} and {full_x / bare_x:.2f} "
              f"(target >= 0.8)")

    envs = [parse_environment(f"rough:{seed}") for seed in range(N_ROLLOUTS)]
    run_rollouts(robot, walk, envs[:1], 0.1)  # warm up
    walls: dict[int, list[float]] = {1: [], THREADS: []}
    for _ in range(ROUNDS):
        for threads in walls:
            start = time.perf_counter()
            run_rollouts(robot, walk, envs, ROLLOUT_SECONDS, threads=threads)
            walls[threads].append(time.perf_counter() - start)
    one, many = min(walls[1]), min(walls[THREADS])
    print(f"rollouts: {N_ROLLOUTS} x {ROLLOUT_SECONDS:g} s walks on rough terrain in {one:.2f} s on one thread, "
          f"{many:.2f} s on {THREADS} threads: speed-up {one / many:.2f}, ratio to {THREADS} threads "
          f"{one / many / THREADS:.2f} (target >= 0.8; {os.cpu_count()} cores, load average "
          f"{os.getloadavg()[0]:.1f})")


if __name__ == "__main__":
    main()
