"""``main.py experiment robust``: one JSON line per environment, the same for a seed whether the
rollouts run in this process, on two worker processes or on a Dask cluster; clear errors."""

from __future__ import annotations

import json

import numpy as np
import pytest

from app.cli.main import main
from conftest import MOTIONS

TINY = ["experiment", "robust", "--motion", str(MOTIONS / "crawl.json"), "--env", "flat,rough", "--runs", "2",
        "--graph-runs", "2", "--duration", "0.3", "--graph-duration", "0.6", "--seed", "4", "--json"]


def lines(capsys, *extra):
    assert main([*TINY, *extra]) == 0
    return [json.loads(line) for line in capsys.readouterr().out.splitlines()]


def test_the_experiment_prints_one_line_per_environment_the_same_however_it_runs(capsys):
    here = lines(capsys, "--workers", "1")
    assert [row["env"] for row in here] == ["flat", "rough"]
    for row in here:
        assert {"env", "open_loop_speed_m_s", "graph_speed_m_s", "ratio", "open_loop_falls", "graph_falls",
                "runs"} <= set(row)
        assert row["runs"] == 2 and row["open_loop_speed_m_s"] > 0 and row["graph_speed_m_s"] > 0
        assert row["ratio"] == pytest.approx(row["graph_speed_m_s"] / row["open_loop_speed_m_s"], rel=1e-2)
        assert 0 <= row["graph_faster_runs"] <= 2
        assert 0 < row["open_loop_upright_s"] <= 0.3 + 1e-9 and 0 < row["graph_upright_s"] <= 0.3 + 1e-9
    # rough without a seed: every run its own terrain, so the two open-loop runs differ
    assert here[1]["open_loop_speed_sd_m_s"] > 0
    assert lines(capsys, "--workers", "2") == here
    distributed = pytest.importorskip("distributed")
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, host="127.0.0.1", processes=True,
                                  dashboard_address=None) as cluster:
        assert lines(capsys, "--scheduler", cluster.scheduler_address) == here
    other_seed = [*TINY[:-3], "--seed", "5", "--json", "--workers", "1"]
    assert main(other_seed) == 0
    assert [json.loads(line) for line in capsys.readouterr().out.splitlines()] != here


def test_the_table_for_people_and_a_saved_graph(tmp_path, capsys, vision4g):
    from robot.motion_graph import save_graph
    from sim.motion_graph_runs import build_motion_graph

    graph = build_motion_graph(vision4g, MOTIONS / "crawl.json", runs=1, duration_s=0.3, workers=1)
    save_graph(graph, tmp_path / "crawl.graph.json")
    args = [a for a in TINY if a != "--json"]
    assert main([*args, "--workers", "1", "--graph", str(tmp_path / "crawl.graph.json"), "--env", "flat"]) == 0
    out = capsys.readouterr().out
    assert f"graph of {graph.n_nodes} nodes" in out and "reference floor (flat)" in out
    assert "environment" in out and "flat" in out.splitlines()[-1]


def test_bad_input_is_a_clear_error(tmp_path, capsys):
    assert main([*TINY, "--env", "flat,icy"]) == 2
    assert "--env icy" in capsys.readouterr().err
    (tmp_path / "bad.graph.json").write_text("{}")
    assert main([*TINY, "--graph", str(tmp_path / "bad.graph.json")]) == 2
    assert "bad.graph.json: format: expected 'touchmotion.motion_graph'" in capsys.readouterr().err
    with pytest.raises(SystemExit):
        main([*TINY, "--runs", "0"])


def test_a_graph_built_on_rough_tiles_lays_new_tiles_for_each_run_none_a_test_runs(capsys):
    from app.cli.experiment_robust import run_seed
    from sim.environment import Environment
    from sim.motion_graph_runs import graph_tasks

    tasks = graph_tasks("vision4g", MOTIONS / "crawl.json", Environment(rough_seed=0), 4, 0.3, seed=4,
                        fresh_terrain=True)
    terrains = {task.env.rough_seed for task in tasks}
    assert len(terrains) == 4 and not terrains & {run_seed(4, 0, k) % 2**31 for k in range(4)}
    assert {t.env for t in graph_tasks("vision4g", MOTIONS / "crawl.json", Environment(), 3, 0.3, 4)} == {
        Environment()}  # the reference floor: the same floor for every run
    args = [a for a in TINY if a != "--json"]
    assert main([*args, "--workers", "1", "--env", "flat", "--graph-env", "rough"]) == 0
    assert "runs on rough;" in capsys.readouterr().out


def test_a_graph_that_knows_where_falls_begin_the_same_however_it_runs(capsys, vision4g):
    from sim.motion_graph_runs import build_motion_graph

    walk = ["--motion", str(MOTIONS / "walk.json"), "--graph-env", "rough", "--fall-risk"]
    here = lines(capsys, *walk, "--workers", "1")
    assert lines(capsys, *walk, "--workers", "2") == here
    args = [a for a in TINY if a != "--json"]
    assert main([*args, *walk, "--workers", "1", "--env", "flat"]) == 0
    assert "risky nodes, risky from" in capsys.readouterr().out
    graph = build_motion_graph(vision4g, MOTIONS / "walk.json", runs=2, duration_s=0.3, workers=1,
                               fall_statistics=True)
    assert graph.visits.sum() >= graph.n_nodes and graph.falls.sum() == 0  # two short walks on the floor
    assert graph.inclination_visits.sum() == 2 * 30  # a sample per 10 ms tick
    assert np.argmax(graph.inclination_visits) < 10  # standing: within a few degrees of upright


def test_the_command_as_a_user_runs_it_forks_its_pool_and_prints_the_same_lines(capsys):
    """``main.py experiment robust --workers 2`` in a process of its own, as a user runs it: a
    command-line process runs no other thread, so its pool is forked from it (each start of a pool
    says how, on stderr, here); the lines are those of the same experiment in one process."""
    import os
    import subprocess
    import sys

    from conftest import ROOT

    command = ("import os, sys; os.environ.setdefault('OPENBLAS_NUM_THREADS', '1'); sys.path.insert(0, sys.argv[1]); "
               "from sim.gl_backend import choose_gl_backend; choose_gl_backend(); import sim.runner as r; "
               "told = r.start_method; r.start_method = lambda: print('pool:', told(), file=sys.stderr) or told(); "
               "from app.cli.main import main; sys.exit(main(sys.argv[2:]))")
    env = {k: v for k, v in os.environ.items() if k != "OPENBLAS_NUM_THREADS"}
    done = subprocess.run([sys.executable, "-c", command, str(ROOT), *TINY, "--workers", "2"], capture_output=True,
                          text=True, env=env, timeout=300)
    assert done.returncode == 0, done.stderr
    started = [line.split()[1] for line in done.stderr.splitlines() if line.startswith("pool: ")]
    assert started == (["fork"] if sys.platform == "linux" else ["spawn"]), done.stderr
    assert [json.loads(line) for line in done.stdout.splitlines()] == lines(capsys, "--workers", "1")
