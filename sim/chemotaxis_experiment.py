"""The humanoid chemotaxis experiment (thesis 6.2.7): a motion played open loop and by the
chemotaxis player, many seeded runs per environment, the distance travelled by each.  Qt-free.

The thesis runs the crawl for 5 simulated minutes, 50 trials per setting, on the flat floor and on
the rough tiles, and reports the average distance travelled: 5.40 m (flat) and 1.16 m (rough) open
loop, 3.76 m and 2.07 m with chemotaxis v2 at ``eta = 0.005`` (fixed) and ``T_q = 2^6 * 3 ms``.
Here the distance of a run is how far the base moved on the floor (start to end, horizontal) in
the run's duration after the settling, as ``sim.run.run_policy`` measures it.

A run is one ``sim.rollouts.RolloutTask`` (run by ``sim.rollouts.rollout_task`` through
``sim.runner.run_tasks``) carrying its own seeds, so the results do not depend on where it ran.
On ``rough`` each run gets its own tile layout (seed + run index), the same for every player, so
the players are compared on the same terrains.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass

import numpy as np

from sim.chemotaxis import OFFSET_RANGE_RAD

OPEN_LOOP = "open_loop"
ROUGH_PER_RUN = "rough"  # an --env item: tiles laid out anew for each run
THESIS_MEAN_DISTANCE_M = {  # (env, player, k, eta) of 6.2.7 -> its average distance in 5 minutes
    ("flat", OPEN_LOOP, None, None): 5.40,
    ("rough", OPEN_LOOP, None, None): 1.16,
    ("flat", "v2", 6, 0.005): 3.76,
    ("rough", "v2", 6, 0.005): 2.07,
}


@dataclass(frozen=True)
class Configuration:
    env: str
    player: str
    k: int | None
    eta: float | None
    adapt_eta: bool = False
    offset_range_rad: float | None = None

    def thesis_distance_m(self) -> float | None:
        """The thesis's average distance in 5 minutes for this configuration, if it reports one."""
        if self.adapt_eta:  # the thesis's humanoid runs fix eta
            return None
        return THESIS_MEAN_DISTANCE_M.get((self.env, self.player, self.k, self.eta))

    def thesis_ratio_to_open_loop(self) -> float | None:
        thesis, open_loop = self.thesis_distance_m(), THESIS_MEAN_DISTANCE_M.get((self.env, OPEN_LOOP, None, None))
        return None if thesis is None or open_loop is None else round(thesis / open_loop, 4)


def configurations(envs: list[str], versions: list[int], ks: list[int], etas: list[float],
                   adapt_eta: bool = False, offset_range_rad: float = OFFSET_RANGE_RAD) -> list[Configuration]:
    """Open loop on each environment, then every (version, k, eta) of the chemotaxis player."""
    configs = []
    for env in envs:
        configs.append(Configuration(env, OPEN_LOOP, None, None))
        configs += [Configuration(env, f"v{v}", k, eta, adapt_eta, offset_range_rad)
                    for v in versions for k in ks for eta in etas]
    return configs


def tasks_for(configs: list[Configuration], robot_spec: str, motion_path: str, runs: int, duration_s: float,
              seed: int) -> list:
    """``runs`` rollouts (``sim.rollouts.RolloutTask``, run by ``sim.rollouts.rollout_task``) per
    configuration, in order; run ``i`` has the same terrain and seed in every configuration (a
    paired comparison), and its player carries that seed."""
    from robot.formats.motion_io import load_motion
    from robot.model import load_robot
    from sim.chemotaxis import ChemotaxisPlayer
    from sim.rollouts import RolloutTask

    robot = load_robot(robot_spec)
    motion = load_motion(motion_path, robot.joint_names)
    tasks = []
    for config in configs:
        for run in range(runs):
            run_seed = int(np.random.SeedSequence([seed, run]).generate_state(1)[0])
            if config.player == OPEN_LOOP:
                policy = motion_path
            else:
                policy = ChemotaxisPlayer(motion, robot.lower_rad, robot.upper_rad, version=int(config.player[1:]),
                                          k=config.k, eta=config.eta, seed=run_seed, adapt_eta=config.adapt_eta,
                                          offset_range_rad=config.offset_range_rad)
            tasks.append(RolloutTask(robot_spec, policy, environment_of(config.env, seed + run), duration_s,
                                     motion.start, seed=run_seed))
    return tasks


def environment_of(env: str, terrain_seed: int):
    """The ``Environment`` of an ``--env`` item; ``rough`` gets the tiles of ``terrain_seed``."""
    from sim.environment import Environment, parse_environment

    if env == ROUGH_PER_RUN:
        return Environment(rough_seed=terrain_seed)
    return parse_environment(env)


def summarise(configs: list[Configuration], results: list, runs: int, duration_s: float,
              thesis_motion: bool = True) -> list[dict]:
    """One row per configuration (results in the order of ``tasks_for``): the mean and spread of
    the distance, the falls, the ratio to open loop on the same environment, and the thesis's
    figures where it reports them (``thesis_motion``: the motion is its crawl)."""
    rows = []
    open_loop: dict[str, float] = {}
    for index, config in enumerate(configs):
        chunk = [r.as_dict() for r in results[index * runs:(index + 1) * runs]]
        distances = np.array([r["distance_m"] for r in chunk])
        mean = float(distances.mean()) if len(distances) else math.nan
        if config.player == OPEN_LOOP:
            open_loop[config.env] = mean
        base = open_loop.get(config.env)
        row = {**asdict(config),
               "t_q_ms": None if config.k is None else round(3.0 * 2 ** config.k, 3),
               "runs": runs, "duration_s": duration_s,
               "mean_distance_m": round(mean, 4),
               "std_distance_m": round(float(distances.std(ddof=1)), 4) if len(distances) > 1 else 0.0,
               "mean_forward_m": round(float(np.mean([r["forward_m"] for r in chunk])), 4),
               "falls": int(sum(r["fell"] for r in chunk)),
               "ratio_to_open_loop": round(mean / base, 4) if base else None,
               "thesis_distance_m": config.thesis_distance_m() if thesis_motion else None,
               "thesis_ratio_to_open_loop": config.thesis_ratio_to_open_loop() if thesis_motion else None}
        rows.append(row)
    return rows
