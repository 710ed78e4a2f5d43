"""``main.py experiment robust``: open loop against the motion-graph player (thesis 6.1.4) over
environments.  No Qt.

The graph is built once, on the reference floor (flat; ``--graph-env`` another, ``rough``: tiles of
its own per run) from ``--graph-runs`` open-loop runs with the noise of 6.1.4.3, as the thesis
builds it on the floor it was made for; then both players run
``--runs`` times on every environment, all on one ``sim.runner.Runner`` (the same results on one
process, a local pool or a Dask cluster): the open-loop runs are handed to it behind the graph's,
so its workers run them while the graph is built.  Run k of an environment has the same seed for both
players (``rough`` without a seed gets a terrain of its own per run, the same for both), and the
seeds come from ``--seed`` alone.  One JSON line per environment with ``--json``, else a table.
``--fall-risk``: the graph also counts where its runs fell, and its player slows down there
(``robot.motion_graph``, ``robot.motion_graph_player``).
"""

from __future__ import annotations

import argparse
import json
import math
import statistics
import sys
import time
from dataclasses import replace

from app.cli.experiment import positive, simulated_seconds
from robot.errors import InputError

DEFAULT_ENVS = "flat,friction:0.1,mass:0.5,slope:20,rough"


def add_parser(sub: argparse._SubParsersAction, common: argparse.ArgumentParser) -> None:
    parser = sub.add_parser("robust", parents=[common], help="open loop vs motion-graph playback (thesis 6.1.4)",
                            description="Build the motion graph of a motion on the reference floor, then run "
                                        "open loop and graph playback on each environment and compare speeds.")
    parser.add_argument("--motion", required=True, metavar="FILE", help="the motion file (e.g. crawl.json)")
    parser.add_argument("--robot", help="robot name or folder (default: the motion's robot, else vision4g)")
    parser.add_argument("--env", default=DEFAULT_ENVS, metavar="ENV,ENV,...",
                        help="environments, comma separated (default %(default)s; see simulate --env)")
    parser.add_argument("--runs", type=positive(int, "whole number"), default=10, metavar="N",
                        help="runs per player and environment")
    parser.add_argument("--graph-runs", type=positive(int, "whole number"), default=30, metavar="M",
                        help="open-loop runs the graph is built from (default %(default)s)")
    parser.add_argument("--duration", type=simulated_seconds, default=20.0, metavar="S",
                        help="seconds per run (default %(default)s)")
    parser.add_argument("--graph-duration", type=simulated_seconds, default=10.0, metavar="S",
                        help="seconds per graph-building run (default %(default)s)")
    parser.add_argument("--graph-env", default="flat", metavar="ENV",
                        help="the environment the graph is built on (default %(default)s, the reference floor; "
                             "rough: tiles of its own for each run, none of them a test run's)")
    parser.add_argument("--graph", metavar="FILE", help="use this motion graph instead of building one")
    parser.add_argument("--fall-risk", action="store_true",
                        help="the graph also counts where its runs fell (build it on rough to have falls), and the "
                             "graph player slows down where falls begin")
    parser.add_argument("--noise", action="store_true",
                        help="play both players with the speed-dependent servo noise of thesis 6.1.4.3")
    parser.set_defaults(func=cmd_robust)


def run_seed(seed: int, env_index: int, run: int) -> int:
    """The seed of run ``run`` on environment ``env_index``, from the experiment's ``seed`` alone."""
    import numpy as np

    return int(np.random.SeedSequence([seed, env_index, run]).generate_state(1)[0])


def fresh_rough(text: str) -> bool:
    """Whether the environment ``text`` is ``rough`` without a seed: new tiles for every run."""
    return "rough" in [item.strip() for item in text.split("+")]


def cmd_robust(args: argparse.Namespace) -> int:
    from robot.formats.motion_io import load_motion
    from robot.model import load_robot
    from robot.motion_graph import load_graph
    from robot.motion_graph_player import GraphPlayer
    from sim.environment import parse_environment
    from sim.motion_graph_runs import robot_spec, submit_motion_graph
    from sim.rollouts import RolloutTask, rollout_task
    from sim.runner import Cancelled, RunnerError, results_of, shared_runner

    motion = load_motion(args.motion)
    robot = load_robot(args.robot or motion.robot or "vision4g")
    motion = load_motion(args.motion, robot.joint_names)
    envs = [(text.strip(), parse_environment(text.strip())) for text in args.env.split(",") if text.strip()]
    if not envs:
        raise InputError(None, "--env", "expected at least one environment")
    progress = None if args.json or not sys.stderr.isatty() else _progress
    started = time.perf_counter()
    try:
        # one pool for the graph's runs and the players', its workers importing the rollouts meanwhile
        with shared_runner(args.workers, args.scheduler, preload=["sim.motion_graph_runs", "sim.rollouts"]) as runner:
            graph = load_graph(args.graph, robot.joint_names) if args.graph else None  # a bad file: said at once
            if graph is None:  # the graph's runs first, then the open-loop runs, which need no graph
                graph_built = submit_motion_graph(runner, robot, args.motion, parse_environment(args.graph_env),
                                                  runs=args.graph_runs, duration_s=args.graph_duration,
                                                  seed=args.seed, fresh_terrain=fresh_rough(args.graph_env),
                                                  fall_statistics=args.fall_risk)
            spec = robot_spec(robot)
            bases = []
            for e, (_, env) in enumerate(envs):
                for k in range(args.runs):
                    seed = run_seed(args.seed, e, k)
                    env_k = replace(env, rough_seed=seed % 2**31) if fresh_rough(envs[e][0]) else env
                    bases.append(RolloutTask(spec, str(args.motion), env_k, args.duration, motion.start, args.noise,
                                             seed))
            open_loop = runner.submit(rollout_task, bases)
            if graph is None:
                graph = graph_built(progress)  # built while the workers run the open-loop runs
            player = GraphPlayer(graph)
            played = runner.submit(rollout_task, [replace(base, motion=player, start=graph.start) for base in bases])
            results = [r for pair in zip(*results_of([open_loop, played], progress), strict=True) for r in pair]
    except (RunnerError, Cancelled) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    if progress is not None:
        sys.stderr.write("\n")
    rows = summarise(envs, results, args.runs)
    if args.json:
        for row in rows:
            print(json.dumps(row))
        return 0
    built_on = "the reference floor (flat)" if args.graph_env == "flat" else args.graph_env
    risk = ""
    if graph.has_fall_statistics:
        risk = (f", {int((graph.fall_risk() > player.max_risk).sum())} risky nodes, risky from "
                f"{math.degrees(player.risky_inclination_rad):.0f} deg of inclination")
    print(f"{motion.name or args.motion}: graph of {graph.n_nodes} nodes, {graph.n_edges} edges from {graph.runs} "
          f"runs on {built_on}{risk}; {args.runs} runs of {args.duration:g} s per player and environment"
          f"{', with noise' if args.noise else ''}; {time.perf_counter() - started:.0f} s")
    print(f"{'environment':<16}{'open loop cm/s':>16}{'graph cm/s':>12}{'ratio':>8}{'falls (open/graph)':>20}"
          f"{'along +x cm/s (open/graph)':>30}{'up for s (open/graph)':>24}")
    for row in rows:
        ratio = "-" if row["ratio"] is None else f"{row['ratio']:.0%}"
        print(f"{row['env']:<16}{100 * row['open_loop_speed_m_s']:>16.2f}{100 * row['graph_speed_m_s']:>12.2f}"
              f"{ratio:>8}{row['open_loop_falls']:>11d} / {row['graph_falls']:<6d}"
              f"{100 * row['open_loop_forward_m_s']:>20.2f} / {100 * row['graph_forward_m_s']:<7.2f}"
              f"{row['open_loop_upright_s']:>14.1f} / {row['graph_upright_s']:<7.1f}")
    return 0


def summarise(envs, results, runs: int) -> list[dict]:
    """One row per environment from the results in task order (per run: open loop, then graph)."""
    rows = []
    for e, (text, _) in enumerate(envs):
        mine = results[2 * runs * e: 2 * runs * (e + 1)]
        open_loop, graph = mine[0::2], mine[1::2]
        open_speed = statistics.fmean(r.mean_speed_m_s for r in open_loop)
        graph_speed = statistics.fmean(r.mean_speed_m_s for r in graph)
        rows.append({
            "env": text, "open_loop_speed_m_s": round(open_speed, 5), "graph_speed_m_s": round(graph_speed, 5),
            "ratio": round(graph_speed / open_speed, 4) if open_speed > 0 else None,
            "open_loop_falls": sum(r.fell for r in open_loop), "graph_falls": sum(r.fell for r in graph),
            "runs": runs,
            "open_loop_speed_sd_m_s": round(statistics.pstdev(r.mean_speed_m_s for r in open_loop), 5),
            "graph_speed_sd_m_s": round(statistics.pstdev(r.mean_speed_m_s for r in graph), 5),
            # the speed along +x (uphill on a slope), which sliding back down does not count as
            "open_loop_forward_m_s": round(statistics.fmean(r.forward_m / r.sim_time_s for r in open_loop), 5),
            "graph_forward_m_s": round(statistics.fmean(r.forward_m / r.sim_time_s for r in graph), 5),
            # how long the robot kept going before it fell (the whole run when it did not), and in
            # how many runs the graph player was the faster on the same seed and terrain
            "open_loop_upright_s": round(statistics.fmean(upright_s(r) for r in open_loop), 3),
            "graph_upright_s": round(statistics.fmean(upright_s(r) for r in graph), 3),
            "graph_faster_runs": sum(g.mean_speed_m_s > o.mean_speed_m_s
                                     for o, g in zip(open_loop, graph, strict=True)),
        })
    return rows


def upright_s(result) -> float:
    """Seconds a run went on before the robot fell (all of it when it did not)."""
    return result.fall_time_s if result.fell else result.sim_time_s


_last = [-1]


def _progress(done: int, total: int) -> None:
    if done == _last[0]:
        return
    _last[0] = done
    sys.stderr.write(f"\r{done}/{total} rollouts")
    sys.stderr.flush()
