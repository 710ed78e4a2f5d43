"""Simulation speed (issues 5, 17): real-time factor of the 22-DOF robot walking, single thread,
headless, with the full sensor set (touch, IMU, centre of mass), on the flat floor and on the
rough tiles.

Baseline, in the same process: a bare loop of single ``mj_step`` calls of the same model with
MuJoCo's sensors switched off, driven by the same precomputed servo targets (so it walks the same
way and meets the same contacts): pure physics.  Ours is ``run_policy`` (sensors computed in C on
the last step of each control tick, the IMU filter updated every tick), and the same loop reading
the whole ``RobotState`` (touch, IMU, CoM) every tick, as the simulated backend does.  Each run
includes the 0.5 s of settling.  The machine is shared, so the runs alternate for ``ROUNDS``
rounds, each figure is the best round (the least disturbed), and time is the process's CPU time
(single-threaded work, so this is its cost without the waits for a core; wall-clock ratios are
printed too).

Batched rollouts (``sim.rollouts.run_rollouts``): ``N_ROLLOUTS`` walks on rough terrain of
different seeds on one thread and on ``THREADS`` threads, alternating, best of ``ROLLOUT_ROUNDS``; the
figure is the speed-up of the threaded batch over the one-thread batch, printed with the load
average (the machine's other users take cores too).
Targets: >= 20x real time (issue 5); >= 0.8x the bare physics loop, rollouts on K threads
>= 0.8 K times one thread (issue 17)."""

from __future__ import annotations

import copy
import os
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

SIM_SECONDS = 2.0
SETTLE_S = 0.5
ROUNDS = 15
N_ROLLOUTS = 4
THREADS = 2
ROLLOUT_ROUNDS = 5
ROLLOUT_SECONDS = 3.0


def bare_seconds(sim: Simulation, targets: np.ndarray, steps: int) -> tuple[float, float]:
    """(CPU, wall) time of the bare physics loop of ``sim``'s model (sensors off) over ``targets``,
    from ``sim``'s current state."""
    model = copy.copy(sim.model)
    model.opt.disableflags |= mujoco.mjtDisableBit.mjDSBL_SENSOR
    data = mujoco.MjData(model)
    data.qpos[:], data.ctrl[:] = sim.data.qpos, sim.data.ctrl
    mujoco.mj_forward(model, data)
    actuator = sim.actuator
    cpu, wall = time.process_time(), time.perf_counter()
    for target in targets:
        data.ctrl[actuator] = target
        for _ in range(steps):
            mujoco.mj_step(model, data)
    return time.process_time() - cpu, time.perf_counter() - wall


def state_every_tick_seconds(sim: Simulation, targets: np.ndarray, steps: int) -> tuple[float, float]:
    cpu, wall = time.process_time(), time.perf_counter()
    for target in targets:
        sim.set_targets(target, clamp=False)
        sim.step(steps)
        sim.state()
    return time.process_time() - cpu, time.perf_counter() - wall


def run_policy_seconds(sim: Simulation, policy, seconds: float) -> tuple[float, float, object]:
    cpu, wall = time.process_time(), time.perf_counter()
    result = run_policy(sim, policy, seconds, settle_s=SETTLE_S)
    return time.process_time() - cpu, time.perf_counter() - wall, result


def main() -> None:
    robot = load_robot("vision4g")
    walk = load_motion(ROOT / "resources" / "motions" / "walk.json", robot.joint_names)
    for env_name in ("flat", "rough:1"):
        sim = Simulation(robot, parse_environment(env_name))
        steps = max(1, round(CONTROL_PERIOD_S / sim.timestep_s))
        tick_s = steps * sim.timestep_s
        settle = np.repeat(robot.clamp(walk.sample(0.0))[None], round(SETTLE_S / tick_s), axis=0)
        times = [walk.playback_time(k * tick_s) for k in range(round(SIM_SECONDS / tick_s))]
        targets = np.concatenate((settle, robot.clamp(sample_postures(walk, times))))
        runs: dict[str, list[tuple[float, float]]] = {"ours": [], "full": [], "bare": []}
        result = None
        for _ in range(ROUNDS):
            *times_s, result = run_policy_seconds(sim, walk, SIM_SECONDS)
            runs["ours"].append(tuple(times_s))
            sim.reset(walk.sample(0.0))
            runs["bare"].append(bare_seconds(sim, targets, steps))
            sim.reset(walk.sample(0.0))
            runs["full"].append(state_every_tick_seconds(sim, targets, steps))
        simulated = SETTLE_S + SIM_SECONDS
        cpu = {k: simulated / min(c for c, _ in v) for k, v in runs.items()}
        # each round's runs follow one another, so they share the machine's state: the median of the
        # rounds' ratios is steadier on a shared machine than the ratio of the best runs
        paired = {k: float(np.median([b[0] / o[0] for o, b in zip(runs[k], runs["bare"], strict=True)]))
                  for k in ("ours", "full")}
        print(f"{env_name:8s} ({result.forward_m:+.2f} m in {SIM_SECONDS:g} s, fell={result.fell}), x real time "
              f"per CPU second (best of {ROUNDS}): run_policy {cpu['ours']:5.1f}x, reading the whole RobotState "
              f"every tick {cpu['full']:5.1f}x, bare mj_step loop {cpu['bare']:5.1f}x; ratios to bare, median of "
              f"the rounds: {paired['ours']:.2f} and {paired['full']:.2f} (target >= 0.8); of the best runs "
              f"{cpu['ours'] / cpu['bare']:.2f} and {cpu['full'] / cpu['bare']:.2f}")

    envs = [parse_environment(f"rough:{seed}") for seed in range(N_ROLLOUTS)]
    run_rollouts(robot, walk, envs[:1], 0.1)  # warm up
    walls: dict[int, list[tuple[float, float]]] = {1: [], THREADS: []}
    for _ in range(ROLLOUT_ROUNDS):
        for threads in walls:
            wall, cpu = time.perf_counter(), time.process_time()
            run_rollouts(robot, walk, envs, ROLLOUT_SECONDS, threads=threads)
            walls[threads].append((time.perf_counter() - wall, time.process_time() - cpu))
    (one, one_cpu), (many, many_cpu) = min(walls[1]), min(walls[THREADS])
    print(f"rollouts: {N_ROLLOUTS} x {ROLLOUT_SECONDS:g} s walks on rough terrain in {one:.2f} s on one thread, "
          f"{many:.2f} s on {THREADS} threads: speed-up {one / many:.2f}, ratio to {THREADS} threads "
          f"{one / many / THREADS:.2f} (target >= 0.8); cores this process got (CPU time / wall time): "
          f"{one_cpu / one:.2f} on one thread, {many_cpu / many:.2f} on {THREADS} ({os.cpu_count()} cores, load "
          f"average {os.getloadavg()[0]:.1f})")


if __name__ == "__main__":
    main()
