"""The experiment runner: every experiment that runs many independent rollouts (robust playback,
chemotaxis, the CPG genetic algorithm) hands them to ``run_tasks``.  Qt-free.

A task is one call ``fn(task)`` of a module-level function on a picklable argument; the results
come back in the order of the tasks.  Where they run:

- ``workers=1``: in this process, one after the other (what tests and a debugger want);
- ``workers=K`` (default: the CPU count): a local pool of K processes;
- ``scheduler="tcp://HOST:PORT"``: a Dask distributed cluster (``dask scheduler`` on one machine,
  ``dask worker tcp://HOST:PORT`` on each of the others, started from a checkout of this project or
  with it installed), so a lab runs the same experiment on all its machines unchanged.

The runner adds no randomness: a task carries its own seed, so the results are identical for a
given seed whichever way they run.  ``progress(done, total)`` is called as tasks finish, and
``cancelled()`` (checked between results) stops the run with ``Cancelled``.
"""

from __future__ import annotations

import multiprocessing
import os
from collections.abc import Callable, Sequence
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
from typing import Any


class Cancelled(Exception):
    """The run was cancelled before all its tasks finished."""


class RunnerError(Exception):
    """The cluster named by ``--scheduler`` cannot be reached, or a task failed there."""


def default_workers() -> int:
    return max(1, len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count() or 1)


def run_tasks(fn: Callable[[Any], Any], tasks: Sequence[Any], workers: int | None = None,
              scheduler: str | None = None, progress: Callable[[int, int], None] | None = None,
              cancelled: Callable[[], bool] | None = None, timeout_s: float = 10.0) -> list:
    """``[fn(task) for task in tasks]``, run in this process, on a local process pool or on the
    Dask cluster at ``scheduler`` (``timeout_s`` to connect to it)."""
    tasks = list(tasks)
    if workers is not None and workers < 1:
        raise ValueError(f"workers: expected at least 1, found {workers}")
    if scheduler:
        return _on_cluster(fn, tasks, scheduler, progress, cancelled, timeout_s)
    workers = min(workers or default_workers(), max(1, len(tasks)))
    if workers == 1:
        results = []
        for task in tasks:
            _check(cancelled)
            results.append(fn(task))
            _report(progress, len(results), len(tasks))
        return results
    # spawn, not fork: the caller may hold threads (the editor's workers, MuJoCo's renderer)
    with ProcessPoolExecutor(max_workers=workers, mp_context=multiprocessing.get_context("spawn")) as pool:
        futures = [pool.submit(fn, task) for task in tasks]
        try:
            _wait_all(futures, progress, cancelled)
        except BaseException:
            for future in futures:
                future.cancel()
            raise
        return [future.result() for future in futures]


def _wait_all(futures: list, progress, cancelled) -> None:
    pending = set(futures)
    while pending:
        done, pending = wait(pending, timeout=0.2, return_when=FIRST_COMPLETED)
        for future in done:
            future.result()  # a failed task fails the run at once
        _check(cancelled)
        if done:
            _report(progress, len(futures) - len(pending), len(futures))


def _on_cluster(fn, tasks: list, scheduler: str, progress, cancelled, timeout_s: float) -> list:
    from distributed import Client, as_completed  # imported only when a cluster is asked for

    try:
        client = Client(scheduler, timeout=timeout_s, set_as_default=False)
    except (OSError, TimeoutError) as error:
        raise RunnerError(f"--scheduler {scheduler}: cannot connect to a Dask scheduler there ({error})") from None
    try:
        # pure=False: two tasks with equal arguments are still two rollouts
        futures = client.map(fn, tasks, pure=False)
        for done, future in enumerate(as_completed(futures, loop=client.loop), start=1):
            if future.status == "error":
                future.result()  # raises the task's own exception
            _report(progress, done, len(futures))
            if cancelled is not None and cancelled():
                client.cancel(futures)
                raise Cancelled
        return client.gather(futures)
    finally:
        client.close()


def _check(cancelled) -> None:
    if cancelled is not None and cancelled():
        raise Cancelled


def _report(progress, done: int, total: int) -> None:
    if progress is not None:
        progress(done, total)
