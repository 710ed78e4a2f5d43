"""One background thread that runs until it is told to stop: the serial backends, the simulated
robot, the device emulator and the pedal reader all own one.  Qt-free.

The thread's function loops ``while worker.running`` and sleeps with ``worker.wait(s)``, which
returns at once when ``stop`` is called, so stopping never waits out a sleep.

The threads are daemons (a window closed without ``stop`` still exits), and every worker still
running when the interpreter exits is stopped first (``atexit``): a daemon thread left inside C
code that released the GIL (a MuJoCo step) touches memory the interpreter's shutdown frees, and
the process dies of a segmentation fault instead of exiting.
"""

from __future__ import annotations

import atexit
import threading
import weakref
from collections.abc import Callable

_running: weakref.WeakSet[Worker] = weakref.WeakSet()


class Worker:
    def __init__(self, target: Callable[[], None], name: str, join_s: float = 3.0):
        self.target = target
        self.name = name
        self.join_s = join_s
        self._stop = threading.Event()
        self._stop.set()
        self._thread: threading.Thread | None = None

    def start(self) -> Worker:
        """Start the thread (no-op while it runs)."""
        if self.alive:
            return self
        self._stop.clear()
        self._thread = threading.Thread(target=self.target, name=self.name, daemon=True)
        _running.add(self)
        self._thread.start()
        return self

    def stop(self) -> None:
        """Tell the loop to end and wait for it (at most ``join_s``)."""
        self._stop.set()
        _running.discard(self)
        thread, self._thread = self._thread, None
        if thread is not None and thread is not threading.current_thread():
            thread.join(timeout=self.join_s)

    def end_here(self) -> None:
        """Called from the thread itself: the loop ends (a fatal error), without a join."""
        self._stop.set()

    @property
    def running(self) -> bool:
        """False once ``stop`` was called: the loop ends."""
        return not self._stop.is_set()

    @property
    def alive(self) -> bool:
        return self._thread is not None and self._thread.is_alive()

    def wait(self, seconds: float) -> bool:
        """Sleep up to ``seconds``; True (at once) when the worker is being stopped."""
        return self._stop.wait(max(0.0, seconds))


@atexit.register
def stop_all() -> None:
    """Stop every worker still running (see the module docstring): all are told first, then
    each is joined, so the waits overlap."""
    workers = list(_running)
    for worker in workers:
        worker._stop.set()
    for worker in workers:
        worker.stop()
