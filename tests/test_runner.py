"""The experiment runner gives the same results in order whether it runs the tasks here, on a local
process pool or on a Dask cluster (a LocalCluster on loopback), and stops when cancelled."""

from __future__ import annotations

import os

import numpy as np
import pytest

from sim.runner import Cancelled, Runner, RunnerError, results_of, run_tasks, shared_runner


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


def gated_pid(gate: str) -> int:
    """A task that cannot end before the file ``gate`` exists (or fails after 30 s: its caller
    waited for it instead of going on to open the gate)."""
    import time
    from pathlib import Path

    deadline = time.monotonic() + 30.0
    while not Path(gate).exists():
        if time.monotonic() > deadline:
            raise TimeoutError("the gate was never opened: the caller waited for this task")
        time.sleep(0.01)
    return os.getpid()


def test_a_batch_is_handed_over_at_once_and_later_batches_queue_behind_it(tmp_path):
    """``submit`` returns before its tasks end, so the caller works meanwhile (an experiment builds
    its motion graph while the open-loop runs go on); each batch's results come in its own order,
    whichever is asked for first."""
    gate = tmp_path / "gate"
    with Runner(workers=2) as runner:
        first = runner.submit(gated_pid, [str(gate)] * 2)  # returns though its tasks cannot end yet
        second = runner.submit(draw, SEEDS)
        gate.touch()
        assert second.results() == EXPECTED and len(set(first.results())) == 2
    for workers in (1, 2):
        with Runner(workers=workers) as runner:
            batches = [runner.submit(draw, SEEDS[:3]), runner.submit(draw, SEEDS[3:])]
            assert batches[1].results() + batches[0].results() == EXPECTED[3:] + EXPECTED[:3]


def test_a_batch_on_a_dask_cluster_gives_the_same_results():
    from distributed import LocalCluster

    with LocalCluster(n_workers=1, threads_per_worker=1, host="127.0.0.1", processes=True,
                      dashboard_address=None) as cluster, Runner(scheduler=cluster.scheduler_address) as runner:
        batches = [runner.submit(draw, SEEDS[:2]), runner.submit(draw, []), runner.submit(draw, SEEDS[2:])]
        assert [r for batch in batches for r in batch.results()] == EXPECTED


def test_the_pool_is_forked_only_from_a_process_with_no_other_thread():
    """A command-line experiment's workers start as copies of it (nothing to import again); a
    process with other threads (the editor's, a renderer's, BLAS's) has its workers spawned afresh."""
    import sys
    import threading

    from sim.runner import start_method

    release = threading.Event()
    other = threading.Thread(target=release.wait)
    other.start()
    try:
        assert start_method() == "spawn"
    finally:
        release.set()
        other.join()
    from sim.runner import threads_running

    if threads_running() == 1:  # (pytest's process may hold threads: BLAS's, earlier tests')
        assert start_method() == ("fork" if sys.platform == "linux" else "spawn")


def test_the_results_of_several_batches_come_batch_after_batch_with_progress_over_all():
    seen = []
    with Runner(workers=2) as runner:
        batches = [runner.submit(draw, SEEDS[:2]), runner.submit(draw, SEEDS[2:])]
        assert results_of(batches, lambda done, total: seen.append((done, total))) == [EXPECTED[:2], EXPECTED[2:]]
    assert seen[-1] == (6, 6) and all(total == 6 for _, total in seen)
    assert [done for done, _ in seen] == sorted(done for done, _ in seen)
    with Runner(workers=1) as runner:  # in this process: run once, however often the results are asked
        batch = runner.submit(counted, SEEDS[:2])
        assert batch.results() == batch.results() == SEEDS[:2] and COUNTED == [0, 1]


COUNTED: list[int] = []


def counted(seed: int) -> int:
    COUNTED.append(seed)
    return seed
