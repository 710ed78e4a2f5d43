"""The request/reply transport the binary servo buses share (DYNAMIXEL, FEETECH, Hiwonder): an
open pyserial port, a receive buffer, a reply timeout, and the typed errors of a lost port and a
missing reply.  The packets themselves stay in each protocol's module, as pure encode/decode
functions; a bus hands its ``split_packets`` and ``parse_status`` in.  One thread uses a bus.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Iterator
from typing import Any

from robot.serial.errors import PORT_ERRORS, MalformedReply, PortLost, ReplyTimeout, StrayReply


class PacketBus:
    """Writes packets to ``port`` and collects the replies within ``timeout_s``."""

    def __init__(self, port, timeout_s: float):
        self.port = port
        self.timeout_s = timeout_s
        self._buffer = bytearray()

    def _write(self, data: bytes) -> None:
        try:
            self.port.write(data)
        except OSError as exc:
            raise PortLost(str(exc)) from None

    def _arrivals(self, split_packets: Callable[[bytearray], list[bytes]],
                  waiting_for: Callable[[], str]) -> Iterator[list[bytes]]:
        """The whole packets received, a batch per read of the port, until the caller stops;
        ReplyTimeout (saying ``no <waiting_for()>``) once ``timeout_s`` has passed."""
        deadline = time.monotonic() + self.timeout_s
        while True:
            if time.monotonic() > deadline:
                raise ReplyTimeout(f"no {waiting_for()} within {self.timeout_s:.2f} s")
            try:
                self._buffer.extend(self.port.read(max(1, self.port.in_waiting)))
            except OSError as exc:
                raise PortLost(str(exc)) from None
            yield split_packets(self._buffer)

    def _statuses(self, ids: list[int], split_packets: Callable[[bytearray], list[bytes]],
                  parse_status: Callable[[bytes], Any], check: Callable[[Any], None]) -> dict[int, Any]:
        """One status from each of ``ids``, each passed to ``check`` first; StrayReply for a status
        from another servo (a late one, or a damaged id), MalformedReply for a second one from the
        same servo (two servos sharing an id).  Every packet of the read that completes the set is checked too."""
        found: dict[int, Any] = {}

        def missing() -> str:
            return f"status from servo {', '.join(str(i) for i in ids if i not in found)}"

        arrivals = self._arrivals(split_packets, missing)
        while len(found) < len(ids):
            for raw in next(arrivals):
                status = parse_status(raw)
                if status.servo_id not in ids:
                    raise StrayReply(status.servo_id, f"status from servo {status.servo_id}, expected one of "
                                                      f"{', '.join(map(str, ids))}")
                if status.servo_id in found:
                    raise MalformedReply(f"a second status from servo {status.servo_id}")
                check(status)
                found[status.servo_id] = status
        return found

    def resync(self, quiet_s: float = 0.005, flush: bool = True) -> int:
        """After a bad or missing reply: wait for the rest of the replies (``quiet_s``), then drop
        everything received, so the next request's replies start clean.  Returns how many bytes
        were dropped (more than none after a timeout: a late reply, which a scan must not lose).
        ``flush=False`` drops only what was read or waiting (each byte counted), not what comes
        while it does: the next request then meets that as a stray reply, never loses it unseen."""
        time.sleep(quiet_s)
        dropped = len(self._buffer)
        self._buffer.clear()
        try:
            if flush:
                dropped += self.port.in_waiting
                self.port.reset_input_buffer()
            else:
                dropped += len(self.port.read(self.port.in_waiting))
        except PORT_ERRORS as exc:
            raise PortLost(str(exc)) from None
        return dropped
