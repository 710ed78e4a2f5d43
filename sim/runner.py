"""The experiment runner: every experiment that runs many independent rollouts (robust playback,
chemotaxis, the CPG genetic algorithm) hands them to ``run_tasks``.  Qt-free.

A task is one call ``fn(task)`` of a module-level function on a picklable argument; the results
come back in the order of the tasks.  Where they run:

- ``workers=1``: in this process, one after the other (what tests and a debugger want);
- ``workers=K`` (default: the CPU count): a local pool of K processes;
- ``scheduler="tcp://HOST:PORT"``: a Dask distributed cluster (``dask scheduler`` on one machine,
  ``dask worker tcp://HOST:PORT`` on each of the others, started from a checkout of this project or
  with it installed), so a lab runs the same experiment on all its machines unchanged.

One pool (or one Dask client) per experiment, not per call: ``with Runner(workers, scheduler) as
runner:`` around an experiment makes every ``run_tasks`` inside it with the same ``workers`` and
``scheduler`` (or given ``runner=runner``) use that one pool, whose processes start once and keep
what they loaded (the robot, its compiled models, the motions) from one call to the next.  Without
one, ``run_tasks`` makes a pool for its call alone.  ``with shared_runner(workers, scheduler):``
opens one only where none is entered yet, so an experiment run inside another (the GA inside
``main.py experiment thesis``) uses the outer one's pool.  ``runner.submit(fn, tasks)`` hands tasks
over without waiting (a ``Batch``): an experiment whose later tasks need the results of earlier
ones (the players of a motion graph built from recorded runs) submits the tasks that need nothing
beside the first ones, so the workers keep busy while it builds.  Small tasks go to the pool in chunks (about
``CHUNKS_PER_WORKER`` per worker), so a thousand short rollouts cost a few dozen round trips.

The runner adds no randomness: a task carries its own seed, so the results are identical for a
given seed whichever way they run.  ``progress(done, total)`` is called as tasks finish, and
``cancelled()`` (checked between results) stops the run with ``Cancelled``.
"""

from __future__ import annotations

import contextlib
import math
import multiprocessing
import os
import sys
import threading
from collections.abc import Callable, Sequence
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
from typing import Any

CHUNKS_PER_WORKER = 8  # chunks of tasks per worker and call: few round trips, still balanced


class Cancelled(Exception):
    """The run was cancelled before all its tasks finished."""


class RunnerError(Exception):
    """The cluster named by ``--scheduler`` cannot be reached, or a task failed there."""


def default_workers() -> int:
    return max(1, len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count() or 1)


class Runner:
    """One local process pool or one Dask client, shared by the ``run_tasks`` calls of an experiment.

    The pool starts at the first call that needs it and stops at ``close`` (the end of the ``with``
    block); with ``preload`` (module names) it starts on entering the block, its processes importing
    those modules while the caller prepares its tasks.  ``workers=1`` runs in this process.  A
    cancelled or failed call stops the pool (a task still running cannot be taken back); the next
    call starts another.
    """

    _entered = threading.local()  # the Runners whose with blocks this thread is in, innermost last

    def __init__(self, workers: int | None = None, scheduler: str | None = None, timeout_s: float = 10.0,
                 preload: Sequence[str] = ()):
        if workers is not None and workers < 1:
            raise ValueError(f"workers: expected at least 1, found {workers}")
        self.workers = workers
        self.preload = tuple(preload)
        self.scheduler = scheduler
        self.timeout_s = timeout_s
        self._pool: ProcessPoolExecutor | None = None
        self._client = None

    def __enter__(self) -> Runner:
        Runner._stack().append(self)
        workers = self.workers or default_workers()
        if self.preload and not self.scheduler and workers > 1:
            pool = self._started_pool(workers)
            for _ in range(workers):  # a process per worker now: their start-up goes on while the caller works
                pool.submit(_import_modules, ())
        return self

    def _started_pool(self, workers: int) -> ProcessPoolExecutor:
        if self._pool is None:
            context = multiprocessing.get_context(start_method())
            self._pool = ProcessPoolExecutor(max_workers=workers, mp_context=context, initializer=_import_modules,
                                             initargs=(self.preload,))
        return self._pool

    def __exit__(self, *exc) -> None:
        stack = Runner._stack()
        if self in stack:
            stack.remove(self)
        self.close()

    @staticmethod
    def _stack() -> list[Runner]:
        if not hasattr(Runner._entered, "stack"):
            Runner._entered.stack = []
        return Runner._entered.stack

    @staticmethod
    def entered(workers: int | None, scheduler: str | None) -> Runner | None:
        """The innermost Runner this thread has entered for ``workers`` and ``scheduler``, if any."""
        for runner in reversed(Runner._stack()):
            if runner.workers == workers and runner.scheduler == scheduler:
                return runner
        return None

    def close(self) -> None:
        if self._pool is not None:
            self._pool.shutdown(wait=True, cancel_futures=True)
            self._pool = None
        if self._client is not None:
            self._client.close()
            self._client = None

    def map(self, fn: Callable[[Any], Any], tasks: Sequence[Any], progress: Callable[[int, int], None] | None = None,
            cancelled: Callable[[], bool] | None = None) -> list:
        """``[fn(task) for task in tasks]`` on this runner's pool, client or process."""
        return self.submit(fn, tasks).results(progress, cancelled)

    def submit(self, fn: Callable[[Any], Any], tasks: Sequence[Any]) -> Batch:
        """Hand ``tasks`` to the pool or cluster now, and return at once: the caller goes on with
        its own work (building a motion graph from earlier results) while they run, and more
        batches queue behind them; ``Batch.results`` waits for them.  In this process
        (``workers=1``) they run when their results are asked for."""
        tasks = list(tasks)
        if self.scheduler:
            if self._client is None:
                self._client = _connect(self.scheduler, self.timeout_s)
            # pure=False: two tasks with equal arguments are still two rollouts
            return Batch(self, fn, tasks, self._client.map(fn, tasks, pure=False) if tasks else [])
        workers = self.workers or default_workers()
        if workers == 1 or len(tasks) <= 1:
            return Batch(self, fn, tasks)
        pool = self._started_pool(workers)
        size = max(1, math.ceil(len(tasks) / (workers * CHUNKS_PER_WORKER)))
        chunks = [tasks[i:i + size] for i in range(0, len(tasks), size)]
        return Batch(self, fn, tasks, [pool.submit(_run_chunk, fn, chunk) for chunk in chunks],
                     [len(chunk) for chunk in chunks])

    def _abandon_pool(self) -> None:
        """After a failed or cancelled batch: stop the pool (a task still running cannot be taken
        back); the next batch starts another."""
        if self._pool is not None:
            self._pool.shutdown(wait=False, cancel_futures=True)
            self._pool = None


class Batch:
    """Tasks handed to a Runner (``Runner.submit``): their results, in the order of the tasks,
    from ``results``."""

    def __init__(self, runner: Runner, fn: Callable[[Any], Any], tasks: list, futures: list | None = None,
                 sizes: list[int] | None = None):
        self._runner, self._fn, self._tasks = runner, fn, tasks
        self._futures, self._sizes = futures, sizes
        self._results: list | None = None  # in this process: run once, kept

    def __len__(self) -> int:
        return len(self._tasks)

    def results(self, progress: Callable[[int, int], None] | None = None,
                cancelled: Callable[[], bool] | None = None) -> list:
        """Wait for every task (``progress(done, total)`` as they finish; ``cancelled()`` checked
        meanwhile): the first failure fails the batch at once, with the task's own exception."""
        if self._futures is None:
            if self._results is None:
                self._results = _in_process(self._fn, self._tasks, progress, cancelled)
            return list(self._results)
        if self._sizes is None:
            return self._on_cluster(progress, cancelled)
        futures = self._futures
        try:
            _wait_all(futures, self._sizes, progress, cancelled)
        except BaseException:
            for future in futures:
                future.cancel()
            self._runner._abandon_pool()
            raise
        return [result for future in futures for result in future.result()]

    def _on_cluster(self, progress, cancelled) -> list:
        from distributed import as_completed  # imported only when a cluster is asked for

        client, futures = self._runner._client, self._futures
        if not futures:
            return []
        for done, future in enumerate(as_completed(futures, loop=client.loop), start=1):
            if future.status == "error":
                future.result()  # raises the task's own exception
            _report(progress, done, len(futures))
            if cancelled is not None and cancelled():
                client.cancel(futures)
                raise Cancelled
        return client.gather(futures)


def results_of(batches: Sequence[Batch], progress: Callable[[int, int], None] | None = None,
               cancelled: Callable[[], bool] | None = None) -> list[list]:
    """Each batch's results, batch after batch; ``progress(done, total)`` counts over them all."""
    total, before, out = sum(len(batch) for batch in batches), 0, []
    for batch in batches:
        report = None if progress is None else (lambda done, _, before=before: progress(before + done, total))
        out.append(batch.results(report, cancelled))
        before += len(batch)
    return out


def run_tasks(fn: Callable[[Any], Any], tasks: Sequence[Any], workers: int | None = None,
              scheduler: str | None = None, progress: Callable[[int, int], None] | None = None,
              cancelled: Callable[[], bool] | None = None, timeout_s: float = 10.0,
              runner: Runner | None = None) -> list:
    """``[fn(task) for task in tasks]``, run in this process, on a local process pool or on the
    Dask cluster at ``scheduler`` (``timeout_s`` to connect to it): on ``runner``, else on the
    entered Runner of the same ``workers`` and ``scheduler``, else on a pool for this call."""
    if workers is not None and workers < 1:
        raise ValueError(f"workers: expected at least 1, found {workers}")
    runner = runner or Runner.entered(workers, scheduler)
    if runner is not None:
        return runner.map(fn, tasks, progress, cancelled)
    tasks = list(tasks)
    with Runner(None if scheduler else min(workers or default_workers(), max(1, len(tasks))), scheduler,
                timeout_s) as own:
        return own.map(fn, tasks, progress, cancelled)


def shared_runner(workers: int | None, scheduler: str | None = None,
                  preload: Sequence[str] = ()) -> contextlib.AbstractContextManager[Runner]:
    """For a ``with`` block around an experiment's body: the Runner already entered for ``workers``
    and ``scheduler`` (an experiment run inside another shares its pool), else a new one."""
    entered = Runner.entered(workers, scheduler)
    return contextlib.nullcontext(entered) if entered is not None else Runner(workers, scheduler, preload=preload)


def start_method() -> str:
    """How the pool's processes start: forked from this one where that is safe (Linux, and this
    process runs no other thread, native ones included: a command-line experiment), so they have
    what it imported (numpy, MuJoCo, the robot: 0.6-0.8 s of CPU a process to import again); else
    spawned, fresh.  A thread of the editor, of BLAS or of the software GL that drew a frame could
    hold a lock at the fork that no thread of the copy would ever release."""
    if sys.platform == "linux" and threads_running() == 1:
        return "fork"
    return "spawn"


def threads_running() -> int:
    """This process's threads as the OS counts them (native ones too); Python's count where the
    OS does not say."""
    try:
        return len(os.listdir("/proc/self/task"))
    except OSError:
        return max(threading.active_count(), 2)  # not known to be alone: not forked


def _import_modules(names: tuple[str, ...]) -> None:
    """In a worker: import ``names`` (its start-up work, done before the first task).  A forked
    worker forgets the Runners its parent had entered: they are the parent's, not its own."""
    import importlib

    Runner._entered.stack = []

    for name in names:
        importlib.import_module(name)


def _run_chunk(fn: Callable[[Any], Any], chunk: list) -> list:
    """One chunk of tasks, in a worker."""
    return [fn(task) for task in chunk]


def _in_process(fn, tasks: list, progress, cancelled) -> list:
    results = []
    for task in tasks:
        _check(cancelled)
        results.append(fn(task))
        _report(progress, len(results), len(tasks))
    return results


def _wait_all(futures: list, sizes: list[int], progress, cancelled) -> None:
    """Wait for every future (of ``sizes`` tasks each): the first failure fails the run at once."""
    total, size_of = sum(sizes), dict(zip(futures, sizes, strict=True))
    pending, done_tasks = set(futures), 0
    while pending:
        done, pending = wait(pending, timeout=0.2, return_when=FIRST_COMPLETED)
        for future in done:
            future.result()
            done_tasks += size_of[future]
        _check(cancelled)
        if done:
            _report(progress, done_tasks, total)


def _connect(scheduler: str, timeout_s: float):
    from distributed import Client

    try:
        return Client(scheduler, timeout=timeout_s, set_as_default=False)
    except (OSError, TimeoutError) as error:
        raise RunnerError(f"--scheduler {scheduler}: cannot connect to a Dask scheduler there ({error})") from None


def _check(cancelled) -> None:
    if cancelled is not None and cancelled():
        raise Cancelled


def _report(progress, done: int, total: int) -> None:
    if progress is not None:
        progress(done, total)
