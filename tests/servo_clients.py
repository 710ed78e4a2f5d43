"""What the bus servo tests share: the servo makers' SDKs as clients, on a port that only keeps
what they write (their packets, byte for byte), and ``main.py emulate`` in its own process."""

import contextlib
import subprocess
import sys
import time
from pathlib import Path


class CapturePort:
    """A port for an SDK's packet handler (DYNAMIXEL's or FEETECH's) that keeps what it writes;
    nothing answers, so a request that waits for a status times out at once."""

    def __init__(self):
        self.is_using, self.written = False, []
        self.baudrate = 1_000_000

    def clearPort(self):  # the SDKs name their methods so
        pass

    def writePort(self, packet):
        self.written.append(bytes(packet))
        self.is_using = False
        return len(packet)

    def setPacketTimeout(self, length):
        pass

    def readPort(self, length):
        return b""

    def isPacketTimeout(self):
        return True


def first_packet(handler, send) -> bytes:
    """The first packet ``send(handler, port)`` writes."""
    port = CapturePort()
    send(handler, port)
    assert port.written, "the SDK wrote nothing"
    return port.written[0]


@contextlib.contextmanager
def emulate(*args: str):
    """``main.py emulate ARGS`` in its own process (a client busy-polling the port in this one
    would starve an emulator thread of the GIL); yields the pty path it prints first."""
    main = Path(__file__).resolve().parent.parent / "main.py"
    process = subprocess.Popen([sys.executable, str(main), "emulate", *args], stdout=subprocess.PIPE,
                               stderr=subprocess.DEVNULL, text=True)
    try:
        device = process.stdout.readline().strip()
        assert device.startswith("/dev/"), f"emulate printed {device!r}"
        yield device
    finally:
        process.terminate()
        process.wait(10)


def wait_for_cycles(backend, count: int = 3, timeout_s: float = 5.0) -> None:
    """Wait until a bus backend's thread has run ``count`` read-write cycles; fail naming its last
    problem when it has not within ``timeout_s``."""
    deadline = time.monotonic() + timeout_s
    while backend.cycles < count and time.monotonic() < deadline:
        time.sleep(0.01)
    assert backend.cycles >= count, backend.last_problem
