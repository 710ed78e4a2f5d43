"""Which connections become clients of the ASCII server, and what one that does not costs.  Qt-free.

Nothing is set up for a connection (no client, no tasks of its own) until it is admitted: without
a token at its first byte; with a token once its first command, ``ZSRV AUTH <token>;``, is read in
full and right, within ``auth_timeout_s`` of connecting however its bytes trickle in.  A first
line longer than ``MAX_AUTH_BYTES`` cannot be one, and is refused as soon as it is that long, not
buffered.  The connections waiting to be admitted share one pool of ``max_unauthenticated``: a new
one takes the place of the oldest, so a crowd of them never keeps the token holder out.

A refused connection (another command first, a wrong token, a line too long, too slow) is two
faults of its address (app/server/faults.py: the refusal, and a connection that went without one
good reply); one that goes before it is admitted (a connect-and-drop) is one.  When its address
owes more than its burst, a refused connection is held, unread and not yet answered, for the
address's wait (at most ``HOLD_MAX_S``, at most ``MAX_HELD`` held at once) before it gets its answer
and is closed.  A client that retries at once is held back by its own connection, so a storm of
them costs the server about ``faults_per_s`` refusals a second, whatever they send, and the
clients admitted before it are not paced at all.
"""

from __future__ import annotations

import asyncio
import contextlib
import hmac
import time
from collections.abc import Callable

from app.server.faults import FaultBudget
from app.server.link import error
from app.server.parsing import CommandError
from robot.serial.errors import MalformedReply

READ_CHUNK = 65536
MAX_AUTH_BYTES = 1024  # a first line longer than this cannot be ZSRV AUTH <token>
HOLD_MAX_S = 2.0  # a refused connection waits at most this for its address's faults
MAX_HELD = 256  # refused connections held at once; more are answered and closed at once
AUTH_FIRST = "authenticate first: ZSRV AUTH <token>"


class Admission:
    """The connections not yet clients of one server (``waiting``, oldest first)."""

    def __init__(self, token: str | None, auth_timeout_s: float, pool: int, faults: FaultBudget,
                 parse: Callable, log: Callable[[str], None]):
        if pool < 1:
            raise ValueError(f"max_unauthenticated: expected at least 1 connection, found {pool}")
        self.token = token
        self.auth_timeout_s = auth_timeout_s
        self.pool = pool
        self.faults = faults
        self.parse = parse  # bytes -> Request, or CommandError / MalformedReply
        self.log = log
        self.waiting: dict[asyncio.StreamWriter, None] = {}
        self.held = 0

    async def admit(self, reader: asyncio.StreamReader, writer: asyncio.StreamWriter, address: str,
                    connected_s: float, full: Callable[[], str | None]) -> bytes | None:
        """What the connection sent after its admission (b"": nothing more yet), or None when it was
        refused or went (it is closed).  With a token, ``OK;`` is sent for its ZSRV AUTH, unless
        ``full()`` gives the reason the clients are full."""
        if len(self.waiting) >= self.pool:
            oldest = next(iter(self.waiting))
            del self.waiting[oldest]  # its own admit sees the end later
            told = (f"{AUTH_FIRST} (another client came)" if self.token is not None
                    else "another client came: a connection that sent nothing yet made room for it")
            with contextlib.suppress(RuntimeError):
                oldest.write(error(told) + b"\n")
            oldest.transport.abort()
        self.waiting[writer] = None
        try:
            buffer, timed_out = await self._first(reader, connected_s)
        except asyncio.CancelledError:  # the server stops
            writer.transport.abort()
            raise
        finally:
            self.waiting.pop(writer, None)
        if self.token is None:
            if buffer:
                return buffer
            return self._gone(writer, address)
        end = buffer.find(b";")
        if timed_out:
            return await self._refuse(writer, address, AUTH_FIRST, "it did not authenticate in time")
        if not 0 <= end <= MAX_AUTH_BYTES:
            if len(buffer) <= MAX_AUTH_BYTES:  # it went before ending its first line
                return self._gone(writer, address)
            return await self._refuse(writer, address, f"a first line of more than {MAX_AUTH_BYTES} bytes, "
                                      f"{AUTH_FIRST}", "its first line was too long")
        try:
            request = self.parse(buffer[:end])
        except (CommandError, MalformedReply) as exc:
            return await self._refuse(writer, address, f"{exc}, {AUTH_FIRST}", "it did not authenticate")
        if request.command.action != "AUTH" or request.parser.name != "SRV":
            return await self._refuse(writer, address, AUTH_FIRST, "it did not authenticate")
        if len(request.words) != 1 or not hmac.compare_digest(request.words[0].encode(), self.token.encode()):
            return await self._refuse(writer, address, "wrong token", "wrong token")
        if (refusal := full()) is not None:
            writer.write(error(refusal) + b"\n")
            writer.close()
            return None
        writer.write(b"OK;\n")
        return buffer[end + 1:]

    async def _first(self, reader: asyncio.StreamReader, connected_s: float) -> tuple[bytes, bool]:
        """(what the connection sent before its admission can be judged, whether its deadline came):
        its first chunk without a token; with one, up to its first ``;`` or MAX_AUTH_BYTES."""
        buffer = bytearray()
        if self.token is None:
            with contextlib.suppress(ConnectionError):
                buffer += await reader.read(READ_CHUNK)
            return bytes(buffer), False
        deadline = asyncio.get_running_loop().time() + connected_s + self.auth_timeout_s - time.monotonic()
        try:
            async with asyncio.timeout_at(deadline):  # one deadline, however the bytes trickle in
                while b";" not in buffer and len(buffer) <= MAX_AUTH_BYTES:
                    data = await reader.read(READ_CHUNK)
                    if not data:
                        break
                    buffer += data
        except ConnectionError:
            return b"", False
        except TimeoutError:
            return bytes(buffer), True
        return bytes(buffer), False

    def _gone(self, writer: asyncio.StreamWriter, address: str) -> None:
        """The connection went before it was admitted: one fault of its address."""
        self.faults.charge(address, time.monotonic())
        writer.close()
        return None

    async def _refuse(self, writer: asyncio.StreamWriter, address: str, message: str, reason: str) -> None:
        """Two faults of ``address``; held while it owes more than its burst, then told and closed."""
        now = time.monotonic()
        self.faults.charge(address, now, 2.0)
        hold = min(self.faults.wait_s(address, now), HOLD_MAX_S)
        if hold > 0 and self.held < MAX_HELD:
            self.held += 1
            try:
                writer.transport.pause_reading()
                await asyncio.sleep(hold)
            except asyncio.CancelledError:  # the server stops
                writer.transport.abort()
                raise
            finally:
                self.held -= 1
        logged, skipped = self.faults.should_log(address, time.monotonic())
        if logged:
            more = f" ({skipped} more from {address} not logged)" if skipped else ""
            self.log(f"a connection from {address} disconnected before it was admitted: {reason}{more}")
        with contextlib.suppress(RuntimeError):
            writer.write(error(message) + b"\n")
        writer.close()
        return None

    def close_all(self) -> None:
        """The server stops: every connection waiting is closed."""
        for writer in list(self.waiting):
            writer.transport.abort()
