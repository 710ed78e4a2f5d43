"""Interpreters built from the meaning store, kept so that switching back to a user costs one
look-up instead of a rebuild.  Qt-free, thread-safe (a load runs on a worker thread).

An entry holds an interpreter exactly as ``teach_many`` built it from a read of the store, with
the ``examples_version`` of the rows read (``StoredArrays.version``; a tuple of them for an
interpreter built from several users' rows, such as one that starts from other users'
meanings).  ``get`` gives it back only while the store's version of those examples is still
that one: any change to them, by this program or another, through any connection, makes it
stale, and a stale entry is dropped, never used.  An interpreter taught since it was built (the
user taught in this session) is no longer what a fresh build gives, so its owner ``forget``s it
when it teaches.  The newest ``size`` entries are kept: an interpreter of 100k examples holds
about 100 MB.
"""

from __future__ import annotations

import threading
from collections import OrderedDict
from collections.abc import Hashable
from typing import NamedTuple


class Built(NamedTuple):
    """An interpreter built from the rows of one version, and what the load reported."""

    version: Hashable  # examples_version of the rows read, or a tuple of those of several users
    interpreter: object
    skipped: list


class InterpreterCache:
    """Interpreters by key (the user first: ``forget`` drops a user's), newest last."""

    def __init__(self, size: int = 2):
        if size < 0:
            raise ValueError(f"size: expected 0 or more entries, found {size}")
        self.size = size
        self._entries: OrderedDict[tuple, Built] = OrderedDict()
        self._lock = threading.Lock()

    def __len__(self) -> int:
        return len(self._entries)

    def get(self, key: tuple, version: Hashable) -> Built | None:
        """The entry of ``key`` when it was built from the rows of ``version``; else None (and a
        stale entry is dropped)."""
        with self._lock:
            built = self._entries.get(key)
            if built is None:
                return None
            if built.version != version:
                del self._entries[key]
                return None
            self._entries.move_to_end(key)
            return built

    def put(self, key: tuple, built: Built) -> None:
        with self._lock:
            self._entries[key] = built
            self._entries.move_to_end(key)
            while len(self._entries) > self.size:
                self._entries.popitem(last=False)

    def forget(self, user: Hashable) -> None:
        """Drop every entry of ``user`` (the first item of its key)."""
        with self._lock:
            for key in [key for key in self._entries if key[0] == user]:
                del self._entries[key]
