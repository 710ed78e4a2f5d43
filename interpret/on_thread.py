"""One call run on a thread of its own beside the caller's work.  Qt-free.

NumPy's matrix products let go of the interpreter lock, so a long one (the ridge moments of a
100k-example load) runs on the other core while the caller numbers sets in Python.
"""

from __future__ import annotations

import threading
from collections.abc import Callable
from typing import Any


class OnThread:
    """``fn(*args)`` started on a thread of its own; ``result()`` waits for it and returns its
    value, or raises what it raised."""

    def __init__(self, fn: Callable[..., Any], *args: Any):
        self._value: Any = None
        self._error: BaseException | None = None
        self._thread = threading.Thread(target=self._run, args=(fn, args), name="on-thread", daemon=True)
        self._thread.start()

    def _run(self, fn: Callable[..., Any], args: tuple) -> None:
        try:
            self._value = fn(*args)
        except BaseException as exc:  # handed to the caller in result()
            self._error = exc

    def result(self) -> Any:
        self._thread.join()
        if self._error is not None:
            raise self._error
        return self._value
