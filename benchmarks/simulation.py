"""Simulation speed (issues 5, 17, 34): ``main.py simulate`` of the walk for 20 s on the flat floor
and on the rough tiles (``--env rough``: seed 0), single thread, headless, with the full sensor set
(touch, IMU, centre of mass), against a bare loop doing the same physics.

Baseline, in the same process: a bare Python loop of ``mj_step`` calls on the very model ours
simulates (the same compiled copy: the same tiles, sites and sensors), from the same state after
the same reset, for the same settling and duration, driven by the same servo targets per control
tick (those ``run_policy`` samples), with MuJoCo's sensors computed as ours computes them (on the
last physics step of each tick): the same work in C with no Python around it.  Its final state
is checked to be ours to the last bit (the same trajectory: the same contacts and solver work).
Ours is ``run_policy`` as ``main.py simulate`` calls it, which also samples the targets and resets
(the baseline gets both for free).  The two run in turns for ``--rounds`` rounds;
each figure is the median of the rounds' process CPU times (single-threaded work, so its cost
without the waits for a core on a shared machine); the ratio is the bare loop's time over ours
(ours runs at that share of the bare loop's speed).

Batched rollouts (``sim.rollouts.run_rollouts``, not with ``--quick``): ``N_ROLLOUTS`` walks on
rough terrain of different seeds on one thread and on ``THREADS`` threads, alternating, best of
``ROLLOUT_ROUNDS``; the figure is the speed-up of the threaded batch over the one-thread batch.
Both reuse the environments' compiled models (``sim.environment.compiled_model`` keeps them for
the process, as an experiment's later batches do), which a warm-up builds first: the figure is
the threading of the rollouts themselves (one ``mujoco.rollout`` call on MuJoCo's threads).
Goals: ours >= 0.9 of the bare loop (issue 34), >= 20x real time (issue 5), rollouts on K threads
>= 0.8 K times one thread (issue 17).  Beside it, the machine's own ceiling: ``THREADS`` bare
``mj_step`` loops on as many threads against the same loops one after the other (two cores that
slow each other down show there, and no batch of physics on threads beats it).

    .venv/bin/python benchmarks/simulation.py [--rows] [--quick]
"""

from __future__ import annotations

import argparse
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

from benchmarks.rows import Row, emit  # noqa: E402
from robot.formats.motion_io import load_motion  # noqa: E402
from robot.model import load_robot  # noqa: E402
from sim.environment import parse_environment  # noqa: E402
from sim.rollouts import run_rollouts  # noqa: E402
from sim.run import CONTROL_PERIOD_S, run_policy, tick_targets  # noqa: E402
from sim.simulation import Simulation  # noqa: E402

SETTLE_S = 0.5  # run_policy's default, as main.py simulate uses it
N_ROLLOUTS = 4
THREADS = 2
ROLLOUT_ROUNDS = 5
ROLLOUT_SECONDS = 3.0


def bare_cpu_s(sim: Simulation, walk, duration_s: float) -> tuple[float, mujoco.MjData]:
    """(CPU time, final data) of the bare loop: ``sim``'s model and its state after ``run_policy``'s
    reset, the same settling, the same targets per tick, the sensors on each tick's last step."""
    sim.reset(walk.sample(0.0), walk.start)
    model = copy.copy(sim.model)
    data = mujoco.MjData(model)
    data.qpos[:], data.qvel[:], data.ctrl[:], data.time = sim.data.qpos, sim.data.qvel, sim.data.ctrl, sim.data.time
    mujoco.mj_forward(model, data)
    steps = max(1, round(CONTROL_PERIOD_S / sim.timestep_s))
    _, targets = tick_targets(sim, walk, duration_s, steps * sim.timestep_s)
    settle_ticks = round(SETTLE_S / sim.timestep_s / steps)
    actuator, option, sensor_off = sim.actuator, model.opt, int(mujoco.mjtDisableBit.mjDSBL_SENSOR)
    cpu = time.process_time()
    for k in range(settle_ticks + len(targets)):
        if k >= settle_ticks:
            data.ctrl[actuator] = targets[k - settle_ticks]
        option.disableflags |= sensor_off
        mujoco.mj_step(model, data, steps - 1)
        option.disableflags &= ~sensor_off
        mujoco.mj_step(model, data)
    return time.process_time() - cpu, data


def ours_cpu_s(sim: Simulation, walk, duration_s: float):
    cpu = time.process_time()
    result = run_policy(sim, walk, duration_s, walk.start, settle_s=SETTLE_S)
    return time.process_time() - cpu, result, (sim.data.qpos.copy(), sim.data.sensordata.copy())


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--rows", action="store_true", help="also print each row as ROW {json} (run_all.py)")
    parser.add_argument("--quick", action="store_true", help="5 s walks, one round, no batched rollouts")
    parser.add_argument("--duration", type=float, help="seconds walked (default 20, 5 with --quick)")
    parser.add_argument("--rounds", type=int, help="paired rounds (default 3, 1 with --quick)")
    args = parser.parse_args()
    duration = args.duration or (5.0 if args.quick else 20.0)
    rounds = args.rounds or (1 if args.quick else 3)
    robot = load_robot("vision4g")
    walk = load_motion(ROOT / "resources" / "motions" / "walk.json", robot.joint_names)
    print(f"walk for {duration:g} s (+ {SETTLE_S:g} s settling), {rounds} rounds; load average "
          f"{os.getloadavg()[0]:.1f}")
    for env_name in ("flat", "rough"):
        sim = Simulation(robot, parse_environment(env_name))
        ours, bare, result = [], [], None
        for _ in range(rounds):
            cpu, result, (qpos, sensordata) = ours_cpu_s(sim, walk, duration)
            ours.append(cpu)
            bare_s, data = bare_cpu_s(sim, walk, duration)
            bare.append(bare_s)
            if not (np.array_equal(data.qpos, qpos) and np.array_equal(data.sensordata, sensordata)):
                sys.exit(f"{env_name}: the bare loop did not simulate the same trajectory: not a baseline for ours")
        ours_s, bare_s = statistics.median(ours), statistics.median(bare)
        print(f"  {env_name}: {result.forward_m:+.2f} m, fell={result.fell}; "
              f"{(SETTLE_S + duration) / ours_s:.1f}x real time per CPU second")
        emit(Row(f"simulation: main.py simulate walk {duration:g} s, {env_name} (CPU)", ours_s, bare_s, "s",
                 "bare mj_step loop, same model, sensors, state and targets", bare_s / ours_s, ">= 0.9",
                 "baseline / ours"), args.rows)
    if args.quick:
        return
    envs = [parse_environment(f"rough:{seed}") for seed in range(N_ROLLOUTS)]
    run_rollouts(robot, walk, envs, 0.1)  # warm up: compiles each environment's model
    walls: dict[int, list[tuple[float, float]]] = {1: [], THREADS: []}
    for _ in range(ROLLOUT_ROUNDS):
        for threads in walls:
            wall, cpu = time.perf_counter(), time.process_time()
            run_rollouts(robot, walk, envs, ROLLOUT_SECONDS, threads=threads)
            walls[threads].append((time.perf_counter() - wall, time.process_time() - cpu))
    (one, one_cpu), (many, many_cpu) = min(walls[1]), min(walls[THREADS])
    print(f"  rollouts: cores this process got (CPU time / wall time): {one_cpu / one:.2f} on one thread, "
          f"{many_cpu / many:.2f} on {THREADS} ({os.cpu_count()} cores, load average {os.getloadavg()[0]:.1f})")
    emit(Row(f"simulation: {N_ROLLOUTS} rollouts of {ROLLOUT_SECONDS:g} s on rough, {THREADS} threads vs 1", many, one,
             "s", "the same batch on one thread", one / many, f">= {0.8 * THREADS:g}x", "speed-up"), args.rows)
    parallel, serial = thread_ceiling(robot, envs[0])
    emit(Row(f"machine: {THREADS} bare mj_step loops on {THREADS} threads vs one after the other", parallel, serial,
             "s", "the loops on one thread", serial / parallel, "- (the ceiling of the row above)", "speed-up"),
         args.rows)


def thread_ceiling(robot, env, steps: int = 1500) -> tuple[float, float]:
    """(``THREADS`` bare ``mj_step`` loops of ``steps`` on as many threads at once, the same loops one
    after the other on this thread): the best wall times of ``ROLLOUT_ROUNDS`` alternating rounds,
    each loop from the model's reset state (MuJoCo lets go of the interpreter lock while it steps)."""
    import threading

    from sim.environment import compiled_model

    model = compiled_model(robot, env)

    def loop() -> None:
        mujoco.mj_step(model, mujoco.MjData(model), steps)

    loop()  # warm-up
    both, serial = [], []
    for _ in range(ROLLOUT_ROUNDS):
        start = time.perf_counter()
        for _ in range(THREADS):
            loop()
        serial.append(time.perf_counter() - start)
        threads = [threading.Thread(target=loop) for _ in range(THREADS)]
        start = time.perf_counter()
        for thread in threads:
            thread.start()
        for thread in threads:
            thread.join()
        both.append(time.perf_counter() - start)
    return min(both), min(serial)


if __name__ == "__main__":
    main()
