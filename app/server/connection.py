"""Client: one admitted connection of the AsciiServer (app/server/server.py).  Qt-free.

It has a queue of the commands read but not run yet (``pending``: at most ``max_pending``) and one of
the reply lines not written yet (``lines``: at most ``max_queued``; more and it is disconnected, so a
client that does not read its replies never holds up the others).  A reply is written at once when
nothing is queued before it and the socket takes it (the transport holds nothing and is not closing);
otherwise it is queued for the write loop, which waits for the socket to drain.  Either way lines go
out in order.
"""

from __future__ import annotations

import asyncio
import contextlib
import time

from app.server.parsing import Request


class Client:
    """An admitted connection of ``server`` (an AsciiServer): what the server knows of it, and the
    way its replies go out."""

    def __init__(self, server, number: int, writer: asyncio.StreamWriter, address: str):
        self.server = server
        self.name = f"c{number}"
        self.writer = writer
        self.transport = writer.transport
        self.address = address  # the peer's host: faults are counted by it
        self.faults = 0  # work it made the server do for nothing (FaultBudget)
        self.answered = False  # it got one reply that is not an error
        self.held_back = False  # its next command waits for its address's faults to be paid
        self.fault_s = float("-inf")  # when it made its last fault
        self.connected_s = time.monotonic()
        self.paced_until = 0.0  # its next command waits until then (it held the editor's thread long)
        self.force_rotate = False
        self.closed = False
        self.finishing = False  # its last line is queued: nothing more is sent or read
        self.close_reason = ""
        self.lines: asyncio.Queue[bytes | None] = asyncio.Queue(server.config.max_queued)
        # ("run", message or its Request) or ("say", reply line); None: the client sent its last byte
        self.pending: asyncio.Queue[tuple[str, bytes | Request] | None] = asyncio.Queue(server.config.max_pending)
        self.busy = False  # its runner is at a command (or waits to start it)
        self.tasks: list[asyncio.Task] = []

    def send(self, line: bytes) -> None:
        if self.closed or self.finishing:
            return
        if not self.answered and line[:2] != b"E ":
            self.answered = True
        transport = self.transport
        if self.lines.empty() and not transport.get_write_buffer_size() and not transport.is_closing():
            transport.write(line + b"\n")  # nothing waits before it: what the write loop would do
            return
        try:
            self.lines.put_nowait(line)
        except asyncio.QueueFull:
            self.close(f"it did not read its replies ({self.lines.maxsize} waiting)")

    def finish(self, line: bytes, reason: str) -> None:
        """Send ``line`` (and what is queued before it), then disconnect."""
        self.send(line)
        self.finishing = True
        with contextlib.suppress(asyncio.QueueFull):
            self.lines.put_nowait(None)
        self.close_reason = reason

    async def write_loop(self) -> None:
        try:
            while (line := await self.lines.get()) is not None:
                self.writer.write(line + b"\n")
                await self.writer.drain()
        except ConnectionError:
            pass
        self.close(self.close_reason or "the connection broke")

    def close(self, reason: str = "") -> None:
        """Disconnect now: its processes and its command in progress are cancelled (moves hold)."""
        if self.closed:
            return
        self.closed = True
        self.close_reason = reason
        self.server.client_gone(self)
        for task in self.tasks:
            if task is not asyncio.current_task():
                task.cancel()
        self.transport.abort()
