"""The offline phase of thesis 6.1 in simulation: N open-loop runs of a motion (with the noise of
6.1.4.3 by default, so that the runs differ), their sensed states recorded at every control tick,
and the motion graph built from them (``robot.motion_graph``).  Qt-free; the runs are tasks of
``sim.runner.run_tasks`` (in process, on a process pool or on a Dask cluster).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np

from robot.formats.motion_io import load_motion, motion_document
from robot.motion_graph import MotionGraph, build_graph, motion_digest
from sim.environment import Environment
from sim.rollouts import RolloutTask, prepared
from sim.run import RunResult, run_policy
from sim.runner import run_tasks

GRAPH_RUNS = 30
GRAPH_RUN_S = 10.0


@dataclass(frozen=True)
class RecordedRun:
    """One run's measurement and its sensed states after every control tick: ``cycle_times_s``
    (T,) the motion time in the cycle, ``postures`` (T, m) rad and ``touch`` (T, n); ``commands``
    (T, m) rad, the servo targets of the motion (without the noise) at those times; ``inclination_rad``
    (T,) the torso's inclination from the vertical, as its IMU estimates it."""

    result: RunResult
    cycle_times_s: np.ndarray
    postures: np.ndarray
    touch: np.ndarray
    commands: np.ndarray
    inclination_rad: np.ndarray

    def fall_index(self) -> int | None:
        """The first sample past the fall (None: the run did not fall); samples are one per tick."""
        if not self.result.fell:
            return None
        return max(0, round(self.result.fall_time_s / self.result.sim_time_s * len(self.cycle_times_s)) - 1)


@dataclass(frozen=True)
class RecordingTask(RolloutTask):
    """A ``RolloutTask`` whose run may start with a small random push: ``start_push_m_s``, the
    standard deviation of a horizontal velocity given to the base after the first tick (drawn
    from the run's seed).  Our simulation is deterministic, so plain runs of a motion on the floor
    are identical; the thesis's differed ("numerical approximations, random generation of the
    contact points ... prevents the various executions from being identical", 6.1.4), and a push
    of a few mm/s is how its 100 plain runs are made to differ here."""

    start_push_m_s: float = 0.0


def recorded_rollout(task: RolloutTask) -> RecordedRun:
    """Run ``task`` (an open-loop motion, with or without noise) and record what it sensed."""
    sim, policy, start = prepared(task)
    times, postures, touch, commands, inclinations = [], [], [], [], []
    push = getattr(task, "start_push_m_s", 0.0)
    pushed = push <= 0

    # the servo target of the motion itself at the recorded time, without the noise that makes
    # the runs differ: a node's command is then the motion's, not one run's noisy draw frozen in
    nominal = getattr(policy, "policy", policy)

    def record(simulation, t):
        nonlocal pushed
        if not pushed:
            pushed = True
            simulation.data.qvel[:2] += np.random.default_rng([task.seed, 614]).normal(0.0, push, 2)
        motion_time = policy.playback_time(t)
        times.append(motion_time)
        postures.append(simulation.posture())
        touch.append(simulation.touch())
        commands.append(simulation.robot.clamp(nominal.sample(motion_time)))
        inclinations.append(simulation.orientation()[0])  # the IMU estimate alone

    tick_s = max(1, round(0.01 / sim.timestep_s)) * sim.timestep_s
    result = run_policy(sim, policy, task.duration_s, start, task.settle_s, on_step=record, frame_every_s=tick_s)
    return RecordedRun(result, np.array(times), np.array(postures, dtype=np.float32),
                       np.array(touch, dtype=np.float32), np.array(commands, dtype=np.float32),
                       np.array(inclinations, dtype=np.float32))


GRAPH_TERRAIN_TAG = 6143  # keeps the terrains of the graph's runs apart from those of the runs it is tested on


def graph_tasks(robot: str, motion_path: str | Path, env: Environment, runs: int, duration_s: float, seed: int,
                noise: bool = True, fresh_terrain: bool = False, start_push_m_s: float = 0.0) -> list[RolloutTask]:
    """The ``runs`` recorded runs of the offline phase, seeds ``seed``, ``seed + 1``, ...;
    ``fresh_terrain``: each run on rough tiles of its own (``terrain_seed``); ``start_push_m_s``:
    each run starts with a small push of its own (``RecordingTask``)."""
    base = RecordingTask(robot, str(motion_path), env, duration_s, noise=noise, start_push_m_s=start_push_m_s)
    return [replace(base, seed=seed + k, env=replace(env, rough_seed=terrain_seed(seed, k)) if fresh_terrain else env)
            for k in range(runs)]


def terrain_seed(seed: int, run: int) -> int:
    """The rough terrain of the graph's run ``run`` (from the experiment's ``seed`` alone)."""
    return int(np.random.SeedSequence([seed, GRAPH_TERRAIN_TAG, run]).generate_state(1)[0]) % 2**31


def build_motion_graph(robot, motion_path: str | Path, env: Environment | None = None, runs: int = GRAPH_RUNS,
                       duration_s: float = GRAPH_RUN_S, seed: int = 0, noise: bool = True, workers: int | None = None,
                       scheduler: str | None = None, progress: Callable[[int, int], None] | None = None,
                       cancelled: Callable[[], bool] | None = None, fresh_terrain: bool = False,
                       fall_statistics: bool = False, start_push_m_s: float = 0.0, **options) -> MotionGraph:
    """The motion graph of the motion file ``motion_path`` for ``robot`` (a ``RobotModel``; its
    name or folder is what the workers load) from ``runs`` recorded runs of ``duration_s`` on
    ``env`` (the reference floor by default; ``fresh_terrain``: rough tiles of its own for each
    run), through ``run_tasks``; ``fall_statistics``: with the runs' inclinations and falls, so that the
    graph knows where falls begin (version 2); ``start_push_m_s``: see ``RecordingTask``.
    ``options``: delta and the scales of ``MotionGraph``."""
    tasks = graph_tasks(robot_spec(robot), motion_path, env or Environment(), runs, duration_s, seed, noise,
                        fresh_terrain, start_push_m_s)
    recorded = run_tasks(recorded_rollout, tasks, workers=workers, scheduler=scheduler, progress=progress,
                         cancelled=cancelled)
    return graph_of_runs(robot, motion_path, recorded, fall_statistics, **options)


def submit_motion_graph(runner, robot, motion_path: str | Path, env: Environment | None = None,
                        runs: int = GRAPH_RUNS, duration_s: float = GRAPH_RUN_S, seed: int = 0, noise: bool = True,
                        fresh_terrain: bool = False, fall_statistics: bool = False, start_push_m_s: float = 0.0,
                        **options) -> Callable[..., MotionGraph]:
    """``build_motion_graph`` in two steps: its recorded runs handed to ``runner`` (a
    ``sim.runner.Runner``) now; the function returned (``progress``, ``cancelled``) waits for
    them and builds the graph, so the caller can hand the runner other tasks meanwhile."""
    batch = runner.submit(recorded_rollout, graph_tasks(robot_spec(robot), motion_path, env or Environment(), runs,
                                                        duration_s, seed, noise, fresh_terrain, start_push_m_s))

    def built(progress: Callable[[int, int], None] | None = None,
              cancelled: Callable[[], bool] | None = None) -> MotionGraph:
        return graph_of_runs(robot, motion_path, batch.results(progress, cancelled), fall_statistics, **options)

    return built


def graph_of_runs(robot, motion_path: str | Path, recorded: list[RecordedRun], fall_statistics: bool = False,
                  **options) -> MotionGraph:
    """The motion graph of ``recorded`` runs of the motion file ``motion_path`` (the rest as
    ``build_motion_graph``)."""
    motion = load_motion(motion_path, robot.joint_names)
    falls = [(r.inclination_rad, r.fall_index()) if fall_statistics else () for r in recorded]
    samples = [(r.cycle_times_s, r.postures, r.touch, r.commands, *f) for r, f in zip(recorded, falls, strict=True)]
    return build_graph(samples, robot.joint_names,
                       robot.n_sensors, motion.duration_s, 0.01, start=motion.start,
                       motion_digest=motion_digest(motion_document(motion)), **options)


def robot_spec(robot) -> str:
    """What a worker process loads ``robot`` from: its bundled name (the same on every machine of a
    cluster), or its model file."""
    from robot.model import bundled_robots, resolve_robot_files

    if robot.name in bundled_robots() and resolve_robot_files(robot.name)[0] == Path(robot.model_file):
        return robot.name
    return str(robot.model_file)
