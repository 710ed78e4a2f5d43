"""Scaling of the robust-playback experiment (issue 15): the wall time of one ``main.py experiment
robust`` (the graph's recorded runs, then open loop and graph playback on five environments) in
this process (``--workers 1``, the baseline), on a local pool of 2 worker processes, and on a
2-worker Dask ``LocalCluster`` on loopback, and the speed-up of each over the baseline.  The
results (the JSON lines) must be the same every way; the benchmark checks it.

Every way is timed end to end, as a user runs it (pool start-up and task pickling included; the
cluster is started before the clock runs, as a lab's cluster is).  The machine is shared: the
load average is printed beside the figures.  The command opens one pool for its graph runs and its
playback (``sim.runner.shared_runner``); a fourth way runs it inside a
``sim.runner.Runner(workers=2, preload=...)`` entered before the clock starts, which the command
then shares: the same work without the pool's start-up.  Each way starts from the same state of this
process: the command's modules imported (by an untimed small run first), nothing loaded (a pool
forked from this process inherits what it holds).  Goal (issue 34): >= 1.8x with 2 workers.

The machine's own ceiling is measured beside it (not with ``--quick``): the same bare ``mj_step``
loop of the robot on the rough tiles, two of them in two processes at once against the two one after
the other in one process.  No 2-worker run of physics can beat that speed-up on this machine: two
cores that slow each other down (shared caches and memory, a host's hyper-threads) show there.

    .venv/bin/python benchmarks/robust_scaling.py [--rows] [--quick]
"""

from __future__ import annotations

import argparse
import contextlib
import io
import os
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")  # before numpy, as main.py sets it for the command

from sim.gl_backend import choose_gl_backend  # noqa: E402

choose_gl_backend()

from app.cli.main import main  # noqa: E402
from benchmarks.rows import Row, emit  # noqa: E402
from sim.runner import Runner  # noqa: E402

ARGS = ["experiment", "robust", "--motion", str(ROOT / "resources" / "motions" / "crawl.json"),
        "--env", "flat,friction:0.1,mass:0.5,slope:20,rough", "--runs", "2", "--graph-runs", "4",
        "--duration", "5", "--graph-duration", "5", "--seed", "1", "--json"]


QUICK = ["--env", "flat,rough", "--duration", "3", "--graph-duration", "3"]


def forget_loaded() -> None:
    """Empty what this process keeps of earlier runs (the robot, its compiled models, the
    motions): each way is timed from the same start, and a pool forked from this process does
    not inherit what an earlier way loaded."""
    from sim import rollouts
    from sim.environment import forget_compiled

    for cached in (rollouts._robot, rollouts._motion):
        cached.cache_clear()
    forget_compiled()


def timed(*extra: str, quick: bool = False) -> tuple[float, str]:
    forget_loaded()
    out = io.StringIO()
    start = time.perf_counter()
    with contextlib.redirect_stdout(out):
        status = main([*ARGS, *(QUICK if quick else []), *extra])
    wall = time.perf_counter() - start
    if status != 0:
        raise SystemExit(f"experiment failed ({status}) with {' '.join(extra)}")
    return wall, out.getvalue()


CEILING_STEPS = 6000  # about 0.4-0.5 s of bare physics per loop on this machine


def bare_physics(steps: int = CEILING_STEPS) -> float:
    """Wall time of ``steps`` bare ``mj_step`` calls of vision4g on the rough tiles (in this process)."""
    import mujoco

    from robot.model import load_robot
    from sim.environment import build_model, parse_environment

    model = build_model(load_robot("vision4g"), parse_environment("rough"))
    data = mujoco.MjData(model)
    start = time.perf_counter()
    mujoco.mj_step(model, data, steps)
    return time.perf_counter() - start


def ceiling(rounds: int = 3) -> tuple[float, float]:
    """(two loops in two processes at once, the two one after the other in one process): the best
    wall times of ``rounds`` alternating rounds, each in fresh processes."""
    import concurrent.futures
    import multiprocessing

    context = multiprocessing.get_context("spawn")
    both, serial = [], []
    for _ in range(rounds):
        with concurrent.futures.ProcessPoolExecutor(1, mp_context=context) as one:
            one.submit(bare_physics, 10).result()  # started and imported before the clock
            start = time.perf_counter()
            one.submit(bare_physics).result(), one.submit(bare_physics).result()
            serial.append(time.perf_counter() - start)
        with concurrent.futures.ProcessPoolExecutor(2, mp_context=context) as two:
            list(two.map(bare_physics, [10, 10]))
            list(two.map(time.sleep, [0.2, 0.2]))  # both started
            start = time.perf_counter()
            list(two.map(bare_physics, [CEILING_STEPS] * 2))
            both.append(time.perf_counter() - start)
    return min(both), min(serial)


def run() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--rows", action="store_true", help="also print each row as ROW {json} (run_all.py)")
    parser.add_argument("--quick", action="store_true", help="two environments, 3 s runs, no LocalCluster")
    args = parser.parse_args()
    quick = args.quick
    load = os.getloadavg()[0]
    timed("--workers", "1", "--env", "flat", "--duration", "1", "--graph-duration", "1", "--graph-runs", "1")
    # ^ untimed: the modules the command imports when it first runs are imported for every way alike
    alone, expected = timed("--workers", "1", quick=quick)
    pool, lines = timed("--workers", "2", quick=quick)
    assert lines == expected, "a 2-process pool gave other results"
    with Runner(workers=2, preload=["sim.motion_graph_runs", "sim.rollouts"]) as runner:
        runner.map(time.sleep, [0.2] * 4)  # both workers up and their modules imported before the clock
        shared, lines = timed("--workers", "2", quick=quick)
    assert lines == expected, "one shared pool gave other results"
    on_cluster = None
    if not quick:
        from distributed import LocalCluster

        with LocalCluster(n_workers=2, threads_per_worker=1, host="127.0.0.1", processes=True,
                          dashboard_address=None) as cluster:
            on_cluster, lines = timed("--scheduler", cluster.scheduler_address)
        assert lines == expected, "the cluster gave other results"
    parallel, serial = (None, None) if quick else ceiling()  # the cluster gone: its processes take no core
    print(f"robust experiment, {len(expected.splitlines())} environments x 2 runs x 2 players + 4 graph runs "
          f"(load average {load:.1f} at the start, {os.getloadavg()[0]:.1f} at the end):")
    size = "small" if quick else "medium"
    baseline = "the same experiment, --workers 1"
    emit(Row(f"robust experiment ({size}), --workers 2 vs 1", pool, alone, "s", baseline, alone / pool, ">= 1.8x",
             "speed-up"), args.rows)
    emit(Row(f"robust experiment ({size}), --workers 2 in one Runner vs 1", shared, alone, "s", baseline,
             alone / shared, ">= 1.8x", "speed-up"), args.rows)
    if on_cluster is not None:
        emit(Row(f"robust experiment ({size}), 2-worker LocalCluster vs 1", on_cluster, alone, "s", baseline,
                 alone / on_cluster, "-", "speed-up"), args.rows)
    if parallel is not None:
        emit(Row("machine: two bare mj_step loops in 2 processes vs one after the other", parallel, serial, "s",
                 "the two loops in one process", serial / parallel, "- (the ceiling of the rows above)",
                 "speed-up"), args.rows)


if __name__ == "__main__":
    run()
