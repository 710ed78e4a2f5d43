"""File work of the editor core on one worker thread, its results handed back by the tick.  Qt-free.

Recorded runs are read and written here, so that the editor's thread (the window's GUI thread,
which also takes Esc and ticks the watchdog) never waits for a disk.  Jobs run one at a time in
the order asked, so a later write of a file is never overwritten by an earlier one and a read of
a file being written reads what was written.  ``poll`` (called by the tick, on the editor's thread)
runs the ``then`` of each job done, in the order asked; nothing else of a job touches the editor.
"""

from __future__ import annotations

from collections.abc import Callable
from concurrent.futures import Future, ThreadPoolExecutor, wait


class BackgroundFiles:
    def __init__(self) -> None:
        self._pool = ThreadPoolExecutor(max_workers=1, thread_name_prefix="core-files")
        self._pending: list[tuple[Future, Callable[[Future], None]]] = []

    @property
    def busy(self) -> bool:
        """Jobs asked whose ``then`` has not run yet."""
        return bool(self._pending)

    def submit(self, work: Callable[[], object], then: Callable[[Future], None]) -> Future:
        """Run ``work()`` on the worker after the jobs asked before; ``then(future)`` on the
        editor's thread (in ``poll``) once it is done, the future holding its result or error."""
        future = self._pool.submit(work)
        self._pending.append((future, then))
        return future

    def poll(self) -> int:
        """Run the ``then`` of the jobs done, oldest first (on the editor's thread); how many ran."""
        count = 0
        while self._pending and self._pending[0][0].done():
            future, then = self._pending.pop(0)
            then(future)
            count += 1
        return count

    def wait(self, timeout_s: float = 60.0) -> bool:
        """Block until every job asked is done and its ``then`` ran (the scripting API, closing);
        False when ``timeout_s`` passed first."""
        if self._pending:
            wait([future for future, _ in self._pending], timeout=timeout_s)
        self.poll()
        return not self._pending

    def close(self, timeout_s: float = 60.0) -> None:
        """Finish the jobs asked (their ``then`` run) and end the worker."""
        self.wait(timeout_s)
        self._pool.shutdown(wait=False)
