"""A foot pedal on a Linux input device (/dev/input/event*, the evdev interface): key down and
key up of the pedal's key call ``on_down`` / ``on_up`` from the reader's own thread.  Qt-free.

Each event is a ``struct input_event``: a timeval (two native longs), type (u16), code (u16) and
value (s32); key events have type EV_KEY = 1 and value 1 (down), 0 (up) or 2 (auto-repeat).
Reading /dev/input needs permission (on most distributions: membership of the ``input`` group).

The device is checked before it is read (``check_device``): a character device must answer the
evdev version request (so /dev/zero or a terminal is refused at once, not read in a loop); a FIFO
is accepted as an emulated pedal.  Whatever goes wrong (cannot open, not an input device, events
that are not input events, the device gone) ends the reader, is kept in ``error`` and is passed
once to ``on_error`` (from the reader's thread), so the window can show it.
"""

from __future__ import annotations

import fcntl
import os
import select
import stat
import struct
from collections.abc import Callable

from robot.worker import Worker

EVENT = struct.Struct("llHHi")
EV_KEY = 1
EV_MAX = 0x1F
EVIOCGVERSION = 0x80044501  # _IOR('E', 0x01, int): the evdev protocol version


def check_device(device: str) -> str:
    """Why ``device`` cannot be a pedal ("" when it can): not there, no permission, not an evdev
    input device."""
    try:
        mode = os.stat(device).st_mode
    except OSError as exc:
        return f"{device}: cannot open ({exc.strerror})"
    if stat.S_ISFIFO(mode):
        return ""  # an emulated pedal that writes input events
    if not stat.S_ISCHR(mode):
        return f"{device}: not an input device (expected a character device such as /dev/input/event3)"
    try:
        fd = os.open(device, os.O_RDONLY | os.O_NONBLOCK)
    except OSError as exc:
        hint = " (add yourself to the 'input' group)" if isinstance(exc, PermissionError) else ""
        return f"{device}: cannot open ({exc.strerror}){hint}"
    try:
        fcntl.ioctl(fd, EVIOCGVERSION, bytearray(4))
    except OSError:
        return f"{device}: not an input device (it does not answer the evdev version request)"
    finally:
        os.close(fd)
    return ""


class EvdevPedal:
    def __init__(self, device: str, on_down: Callable[[], None], on_up: Callable[[], None],
                 key_code: int | None = None, on_error: Callable[[str], None] | None = None):
        """``key_code``: only this key (evdev code) is the pedal; None: any key of the device.
        ``on_error(message)``: called once, from the reader's thread, when the reader stops on an error."""
        self.device = device
        self.on_down, self.on_up = on_down, on_up
        self.key_code = key_code
        self.on_error = on_error
        self.error = ""
        self._worker = Worker(self._read, "pedal", join_s=1.0)

    def start(self) -> EvdevPedal:
        self._worker.start()
        return self

    def stop(self) -> None:
        self._worker.stop()

    @property
    def reading(self) -> bool:
        return self._worker.alive

    def _fail(self, message: str) -> None:
        self.error = message
        if self.on_error is not None:
            self.on_error(message)

    def _read(self) -> None:
        problem = check_device(self.device)
        if problem:
            self._fail(problem)
            return
        try:
            fd = os.open(self.device, os.O_RDONLY | os.O_NONBLOCK)
        except OSError as exc:
            self._fail(f"{self.device}: cannot open ({exc.strerror})")
            return
        pending = b""
        try:
            while self._worker.running:
                ready, _, _ = select.select([fd], [], [], 0.05)
                if not ready:
                    continue
                try:
                    data = os.read(fd, EVENT.size * 64)
                except BlockingIOError:
                    continue
                if not data:  # the writer went away (a FIFO in tests, an unplugged pedal)
                    self._fail(f"{self.device}: closed")
                    break
                pending += data
                while len(pending) >= EVENT.size:
                    if not self.handle(pending[:EVENT.size]):
                        self._fail(f"{self.device}: sends something other than input events "
                                   f"(event type {EVENT.unpack(pending[:EVENT.size])[2]})")
                        return
                    pending = pending[EVENT.size:]
        except OSError as exc:
            self._fail(f"{self.device}: {exc.strerror}")
        finally:
            os.close(fd)

    def handle(self, raw: bytes) -> bool:
        """React to one event; False when it is not an input event at all."""
        _, _, kind, code, value = EVENT.unpack(raw)
        if kind > EV_MAX:
            return False
        if kind != EV_KEY or (self.key_code is not None and code != self.key_code):
            return True
        if value == 1:
            self.on_down()
        elif value == 0:
            self.on_up()
        return True


def key_event(code: int, value: int) -> bytes:
    """One EV_KEY input_event (for tests and for emulating a pedal)."""
    return EVENT.pack(0, 0, EV_KEY, code, value)
