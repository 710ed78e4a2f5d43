"""Calls handed to the editor's thread from other threads (the TCP server), run by ``Editor.tick``.
Qt-free: the window's timer already ticks the editor on the GUI thread, so draining there keeps
every call into the editor on that one thread without a Qt signal.

A call made on the owner thread itself (the headless server, whose asyncio loop also ticks the
editor) runs at once.
"""

from __future__ import annotations

import queue
import threading
from collections.abc import Callable
from concurrent.futures import Future


class CallQueue:
    def __init__(self) -> None:
        self.owner = threading.get_ident()
        self._calls: queue.SimpleQueue[tuple[Future, Callable[[], object]]] = queue.SimpleQueue()
        self._arrived = threading.Event()

    def adopt(self) -> None:
        """The calling thread drives the editor from now on (a server that ticks it on its own thread)."""
        self.owner = threading.get_ident()

    def submit(self, call: Callable[[], object]) -> Future:
        """Run ``call`` on the owner thread; the future holds its result or the exception it raised."""
        future: Future = Future()
        if threading.get_ident() == self.owner:
            _run(future, call)
        else:
            self._calls.put((future, call))
            self._arrived.set()
        return future

    def wait(self, timeout_s: float) -> None:
        """Block until a call is submitted or ``timeout_s`` passed; the owner thread calls it between
        drains (a call submitted after it returns wakes the next ``wait`` at once)."""
        self._arrived.wait(timeout_s)
        self._arrived.clear()

    def drain(self) -> int:
        """Run the calls waiting (on the owner thread); returns how many ran."""
        count = 0
        while True:
            try:
                future, call = self._calls.get_nowait()
            except queue.Empty:
                return count
            _run(future, call)
            count += 1


def _run(future: Future, call: Callable[[], object]) -> None:
    if not future.set_running_or_notify_cancel():
        return
    try:
        future.set_result(call())
    except BaseException as exc:  # handed to the caller, who waits on the future
        future.set_exception(exc)
