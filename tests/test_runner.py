"""The experiment runner gives the same results in order whether it runs the tasks here, on a local
process pool or on a Dask cluster (a LocalCluster on loopback), and stops when cancelled."""

from __future__ import annotations

import os

import numpy as np
import pytest

from sim.runner import Cancelled, Runner, RunnerError, run_tasks, shared_runner


def draw(seed: int) -> float:
    """A task whose result depends only on its seed, as a rollout's does."""
    return float(np.random.default_rng(seed).normal())


def fail(seed: int) -> float:
    if seed == 2:
        raise ValueError("task 2 failed")
    return float(seed)


def pid(_: int) -> int:
    return os.getpid()


SEEDS = list(range(6))
EXPECTED = [draw(s) for s in SEEDS]


def test_in_process_and_on_a_pool_agree_in_order():
    seen = []
    assert run_tasks(draw, SEEDS, workers=1, progress=lambda done, total: seen.append((done, total))) == EXPECTED
    assert seen[-1] == (6, 6)
    assert run_tasks(draw, SEEDS, workers=2) == EXPECTED
    assert run_tasks(draw, [], workers=2) == []


def test_a_failed_task_fails_the_run_with_its_own_error():
    with pytest.raises(ValueError, match="task 2 failed"):
        run_tasks(fail, SEEDS, workers=2)


def test_cancel_stops_the_run():
    with pytest.raises(Cancelled):
        run_tasks(draw, SEEDS, workers=1, cancelled=lambda: True)


def test_on_a_local_dask_cluster_the_results_are_the_same():
    distributed = pytest.importorskip("distributed")
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, host="127.0.0.1", processes=True,
                                  dashboard_address=None) as cluster:
        seen = []
        assert run_tasks(draw, SEEDS, scheduler=cluster.scheduler_address,
                         progress=lambda done, total: seen.append(done)) == EXPECTED
        assert seen[-1] == 6


def test_an_unreachable_scheduler_is_one_clear_error():
    with pytest.raises(RunnerError, match=r"tcp://127\.0\.0\.1:9"):
        run_tasks(draw, SEEDS, scheduler="tcp://127.0.0.1:9", timeout_s=1.0)


def test_one_runner_s_pool_serves_every_call_inside_it_in_chunks():
    many = list(range(100))
    with Runner(workers=2) as runner:
        seen = []
        assert run_tasks(draw, many, workers=2, progress=lambda done, total: seen.append((done, total))) == \
            [draw(s) for s in many]  # the entered runner's pool, in chunks, in order
        assert seen[-1] == (100, 100) and len(seen) < 100
        pids = {*run_tasks(pid, SEEDS, workers=2), *runner.map(pid, SEEDS), *run_tasks(pid, SEEDS, runner=runner)}
        assert os.getpid() not in pids and len(pids) <= 2  # the same two processes: started once
        with pytest.raises(ValueError, match="task 2 failed"):
            run_tasks(fail, SEEDS, workers=2)
        assert runner.map(draw, SEEDS) == EXPECTED  # a failed call stops the pool; the next starts another
    assert run_tasks(pid, SEEDS, workers=1) == [os.getpid()] * 6


def test_a_preloading_runner_starts_its_workers_on_entering_and_gives_the_same_results():
    with Runner(workers=2, preload=["numpy"]) as runner:
        assert runner.map(draw, SEEDS) == EXPECTED
        assert os.getpid() not in set(runner.map(pid, SEEDS))


def test_shared_runner_uses_the_runner_entered_for_the_same_workers_else_opens_its_own():
    with Runner(workers=2) as outer, shared_runner(2) as inner:
        assert inner is outer
    with shared_runner(2) as own:
        assert isinstance(own, Runner) and Runner.entered(2, None) is own
    assert Runner.entered(2, None) is None
