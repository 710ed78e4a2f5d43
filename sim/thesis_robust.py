"""Thesis 6.1.4 as written: the crawl's motion graph built from ``graph_runs`` plain open-loop runs
(no added servo noise; each starts with a push of ~1 cm/s of its own, since our simulation is
deterministic and the thesis's runs differed) on the flat floor, then open loop, Algorithm 1 as
written (``GraphPlayer(..., algorithm="thesis")``) and our improved player on the six conditions
of 6.1.4.1-6.1.4.3, each run measured as the thesis does (``sim.thesis_runs``: the mean of v(t) over T = 4 s, the roll's
variance).  Qt-free; every run is a task of ``sim.runner.run_tasks``.

Conditions: ``flat``, ``friction:0.1``, ``mass:0.5``, ``slope:20``, ``rough`` (tiles of their
own per run, the same for every player) and ``rough+noise`` (the rough tiles with the eta(v) of
6.1.4.3 on every player; open loop is then the thesis's noisy linear-transition player).
"""

from __future__ import annotations

import math
import statistics
from dataclasses import dataclass, replace

import numpy as np

CONDITIONS = ("flat", "friction:0.1", "mass:0.5", "slope:20", "rough", "rough+noise")
PLAYERS = ("open_loop", "literal_graph", "improved_graph")
# 6.1.4.1-6.1.4.3 (crawl, simulated M3-Neony): cm/s open loop, graph
THESIS_SPEED_CM_S = {"flat": (5.25, 7.86), "friction:0.1": (4.84, 8.12), "mass:0.5": (4.62, 7.22),
                     "slope:20": (2.81, 5.79), "rough": (0.54, 1.37), "rough+noise": (1.2, 1.9)}
THESIS_ROLL_VARIANCE_RAD2 = (0.0084, 0.0047)  # flat, open loop / graph
THESIS_GRAPH = {"runs": 100, "nodes": 66, "edges": 158}
VARIANTS = {  # Algorithm 1 as written, with one change each
    "as written": {},
    "deciding every tick": {"every_tick": True},
    "the heaviest edge forward in time": {"prefer_forward": True},
    "the motion's servo targets for the nodes' angles": {"targets": "commands"},
    "both of those": {"prefer_forward": True, "targets": "commands"},
}


@dataclass(frozen=True)
class Settings:
    graph_runs: int = 100
    graph_duration_s: float = 20.0
    runs: int = 10
    duration_s: float = 240.0  # "measured over 4 minutes"
    noisy_runs: int = 30  # 6.1.4.3: 30 runs
    start_push_m_s: float = 0.01  # each graph run starts with a push of its own (sim.motion_graph_runs.RecordingTask)
    seed: int = 0
    conditions: tuple[str, ...] = CONDITIONS


def run_seed(seed: int, condition: int, run: int) -> int:
    return int(np.random.SeedSequence([seed, 61, condition, run]).generate_state(1)[0])


def run(robot, motion_path: str, settings: Settings, workers=None, scheduler=None, progress=None) -> dict:
    """Build the graph, play every player on every condition; a dict of the graph's size and
    one row per condition (``rows``)."""
    from robot.formats.motion_io import load_motion
    from robot.motion_graph_player import GraphPlayer
    from sim.environment import Environment, parse_environment
    from sim.motion_graph_runs import robot_spec, submit_motion_graph
    from sim.rollouts import RolloutTask
    from sim.runner import results_of, shared_runner
    from sim.thesis_runs import thesis_rollout

    motion = load_motion(motion_path, robot.joint_names)
    with shared_runner(workers, scheduler) as runner:  # one pool for the graph's runs and the players'
        graph_built = submit_motion_graph(runner, robot, motion_path, Environment(), runs=settings.graph_runs,
                                          duration_s=settings.graph_duration_s, seed=settings.seed, noise=False,
                                          start_push_m_s=settings.start_push_m_s)
        spec = robot_spec(robot)
        bases, counts = [], []
        for c, condition in enumerate(settings.conditions):
            noise = condition.endswith("+noise")
            text = condition.removesuffix("+noise")
            env = parse_environment(text)
            count = settings.noisy_runs if noise else settings.runs
            counts.append(count)
            for k in range(count):
                seed = run_seed(settings.seed, c, k)
                env_k = replace(env, rough_seed=seed % 2**31) if "rough" in text else env
                bases.append(RolloutTask(spec, str(motion_path), env_k, settings.duration_s, motion.start, noise,
                                         seed))
        open_loop = runner.submit(thesis_rollout, bases)  # run while the graph is built: they need none
        graph = graph_built(progress)
        literal, improved = GraphPlayer(graph, algorithm="thesis"), GraphPlayer(graph)
        variants = {name: GraphPlayer(graph, algorithm="thesis", **options) for name, options in VARIANTS.items()}
        tasks = [replace(base, motion=player, start=graph.start) for base in bases for player in (literal, improved)]
        # Algorithm 1 as written with one thing changed at a time, on the floor (what was tried)
        flat = RolloutTask(spec, str(motion_path), Environment(), settings.duration_s, graph.start, False,
                           run_seed(settings.seed, 99, 0))
        tasks += [replace(flat, motion=player) for player in variants.values()]
        base_results, played = results_of([open_loop, runner.submit(thesis_rollout, tasks)], progress)
        results = [r for k, base in enumerate(base_results) for r in (base, *played[2 * k:2 * k + 2])]
        results += played[2 * len(bases):]
    variant_rows = []
    for name, result in zip(VARIANTS, results[len(results) - len(VARIANTS):], strict=True):
        variant_rows.append({"variant": name, "cm_s": round(100 * result.speed_m_s, 3)
                             if math.isfinite(result.speed_m_s) else None,
                             "roll_var_rad2": round(result.roll_variance_rad2, 5), "fell": result.result.fell})
    rows, at = [], 0
    for condition, count in zip(settings.conditions, counts, strict=True):
        mine = results[at:at + 3 * count]
        at += 3 * count
        rows.append(summarise(condition, [mine[p::3] for p in range(3)]))
    return {"graph_runs": graph.runs, "nodes": graph.n_nodes, "edges": graph.n_edges,
            "duration_s": settings.duration_s, "graph_duration_s": settings.graph_duration_s,
            "start_push_m_s": settings.start_push_m_s, "loops": two_node_loops(graph), "rows": rows,
            "variants": variant_rows}


def two_node_loops(graph) -> list[list[int]]:
    """Pairs of nodes whose heaviest outgoing edges lead to each other (Algorithm 1 as written
    goes back and forth between them for ever)."""
    heads, _ = graph.best_edges(prefer_forward=False)
    return [[a, int(b)] for a, b in enumerate(heads) if b > a and heads[b] == a]


def summarise(condition: str, per_player: list[list]) -> dict:
    row = {"condition": condition, "runs": len(per_player[0])}
    for name, runs in zip(PLAYERS, per_player, strict=True):
        speeds = [r.speed_m_s for r in runs if math.isfinite(r.speed_m_s)]
        row[f"{name}_cm_s"] = round(100 * statistics.fmean(speeds), 3) if speeds else None
        row[f"{name}_sd_cm_s"] = round(100 * statistics.pstdev(speeds), 3) if len(speeds) > 1 else 0.0
        row[f"{name}_roll_var_rad2"] = round(statistics.fmean(r.roll_variance_rad2 for r in runs), 5)
        row[f"{name}_falls"] = sum(r.result.fell for r in runs)
    for name in PLAYERS[1:]:
        base, value = row["open_loop_cm_s"], row[f"{name}_cm_s"]
        row[f"{name}_ratio"] = round(value / base, 4) if base and value is not None else None
    thesis = THESIS_SPEED_CM_S.get(condition)
    row["thesis_open_loop_cm_s"], row["thesis_graph_cm_s"] = thesis if thesis else (None, None)
    row["thesis_ratio"] = round(thesis[1] / thesis[0], 4) if thesis else None
    return row
