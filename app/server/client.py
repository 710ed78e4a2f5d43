"""AsciiClient: the one client class of the server (thesis A.3.5), blocking calls with timeouts.
Qt-free and dependency-free (a socket), so any script or program can drive the robot and the editor.

    with AsciiClient(port=port) as robot:
        robot.rotate(3, 0.4)
        print(robot.positions())
        for posture in robot.stream_positions():   # continuous readings, until stopped
            ...
"""

from __future__ import annotations

import contextlib
import socket
import time
from collections import defaultdict, deque
from collections.abc import Iterator, Mapping, Sequence

from robot.serial import ascii_protocol as ap


class ServerError(RuntimeError):
    """The server answered ``E <message>``; ``str()`` is the message."""


class AsciiClient:
    def __init__(self, host: str = "127.0.0.1", port: int = 0, token: str | None = None, timeout_s: float = 5.0):
        self.timeout_s = timeout_s
        self._socket = socket.create_connection((host, port), timeout=timeout_s)
        self._socket.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
        self._reader = ap.MessageReader(max_bytes=1 << 24)
        self._replies: deque[str] = deque()
        self._tagged: dict[int, deque[str]] = defaultdict(deque)
        if token is not None:
            self.call("ZSRV", "AUTH", token)

    def close(self) -> None:
        with contextlib.suppress(OSError):
            self._socket.close()

    def __enter__(self) -> AsciiClient:
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    # -- the wire -------------------------------------------------------------------------------

    def send(self, *words: object) -> None:
        self._socket.sendall(ap.encode(*words))

    def _receive(self, deadline: float) -> None:
        """Read what has come, sorting lines into replies and process lines; TimeoutError at ``deadline``."""
        remaining = deadline - time.monotonic()
        if remaining <= 0:
            raise TimeoutError(f"no answer within {self.timeout_s:g} s")
        self._socket.settimeout(remaining)
        try:
            data = self._socket.recv(65536)
        except TimeoutError:
            raise TimeoutError(f"no answer within {self.timeout_s:g} s") from None
        if not data:
            raise ConnectionError("the server closed the connection")
        for message in self._reader.feed(data):
            line = message.decode("ascii", "replace").strip()
            if line.startswith("&") and line[1:2].isdigit():
                pid, _, rest = line[1:].partition(" ")
                self._tagged[int(pid)].append(rest)
            else:
                self._replies.append(line)

    def reply(self, timeout_s: float | None = None) -> str:
        """The next untagged reply (text without ``;``)."""
        deadline = time.monotonic() + (self.timeout_s if timeout_s is None else timeout_s)
        while not self._replies:
            self._receive(deadline)
        return self._replies.popleft()

    def call(self, *words: object, timeout_s: float | None = None) -> list[str]:
        """Send a command and wait for its reply; its words (ServerError for ``E``)."""
        self.send(*words)
        return _checked(self.reply(timeout_s))

    def submit(self, *words: object) -> int:
        """Run a command asynchronously (``&``); its process id."""
        answer = self.call(*words, "&")
        return _pid(answer)

    def result(self, pid: int, timeout_s: float | None = None) -> list[str]:
        """The reply of process ``pid`` (ServerError for ``E``, e.g. killed)."""
        return _checked(self._tagged_line(pid, timeout_s))

    def _tagged_line(self, pid: int, timeout_s: float | None) -> str:
        deadline = time.monotonic() + (self.timeout_s if timeout_s is None else timeout_s)
        while not self._tagged[pid]:
            self._receive(deadline)
        return self._tagged[pid].popleft()

    def stream(self, *words: object, timeout_s: float | None = None) -> Stream:
        """Start a continuous reading; iterate over the Stream for its readings (word lists)."""
        return Stream(self, _pid(self.call(*words)), timeout_s)

    # -- the robot ------------------------------------------------------------------------------

    def power(self, joint: int, on: bool) -> None:
        self.call("P", joint, 1 if on else 0)

    def rotate(self, joint: int | str, angle_rad: float) -> None:
        self.call("R", "JR", joint, float(angle_rad))

    def position(self, joint: int | str, times: int = 1) -> float:
        return float(self.call("D", "JR", joint, times)[2])

    def positions(self, times: int = 1) -> list[float]:
        return [float(v) for v in self.call("D", "JR", -1, times)[2:]]

    def stream_positions(self, joint: int = -1) -> Stream:
        return self.stream("D", "JR", joint, -1)

    def rotate_slowly(self, duration_ms: int, angles_rad: Sequence[float]) -> None:
        self.call("RS", int(duration_ms), *(float(a) for a in angles_rad),
                  timeout_s=self.timeout_s + duration_ms / 1000)

    def touch(self, mode: str = "I", sensors: Sequence[int | str] = ()) -> list[float]:
        """Raw values (I), or [id, value, id, value ...] of the sensors pressed (N)."""
        return [float(v) for v in self.call(f"U{mode}", *sensors)[1:]]

    def imu(self, mode: str = "O") -> list[float]:
        return [float(v) for v in self.call(f"G{mode}")[1:]]

    def play(self, start_s: float = 0.0, speed: float = 1.0, iterations: int = 1) -> int:
        """Play the current policy (asynchronously: its process id)."""
        return self.submit("L", float(start_s), float(speed), iterations)

    def stop(self) -> None:
        self.call("T")

    def processes(self) -> list[tuple[int, str, str]]:
        """(pid, client, command) of each running process."""
        words = self.call("HP")[1:]
        out = []
        for entry in " ".join(words).split(", "):
            if entry:
                pid, client, command = entry.split(" ", 2)
                out.append((int(pid), client, command))
        return out

    def kill(self, pid: int) -> None:
        self.call("K", pid)

    def sim_get(self, variable: str) -> float:
        return float(self.call("VG", variable)[2])

    def sim_set(self, variable: str, value: float) -> None:
        self.call("VS", variable, float(value))

    # -- the editor -----------------------------------------------------------------------------

    def editor(self, action: str, *words: object) -> list[str]:
        return self.call("ZED", action, *words)

    def editor_touch(self, intensities: Mapping[str, float]) -> list[float]:
        """A touch {sensor name: intensity}; the change it made (rad, joint order)."""
        words = [w for name, value in intensities.items() for w in (name, float(value))]
        return [float(v) for v in self.editor("TOUCH", *words)[1:]]

    def pedal_down(self) -> None:
        self.editor("PEDAL", "D")

    def pedal_up(self) -> bool:
        """True when a meaning was taught."""
        return self.editor("PEDAL", "U")[1:2] == ["taught"]

    def set_joint(self, joint: str | int, angle_rad: float) -> None:
        self.editor("SET", joint, float(angle_rad))

    def editor_posture(self) -> list[float]:
        return [float(v) for v in self.editor("POSTURE")[1:]]

    def save(self, path: str | None = None) -> str:
        return self.editor("SAVE", *([path] if path else []))[1]

    def open(self, path: str) -> None:
        self.editor("OPEN", path)

    def undo(self) -> None:
        self.editor("UNDO")

    def redo(self) -> None:
        self.editor("REDO")

    def cursor(self, time_s: float | None = None) -> float:
        return float(self.editor("CURSOR", *([] if time_s is None else [float(time_s)]))[1])

    def editor_state(self) -> dict[str, str]:
        words = self.editor("STATE")[1:]
        return dict(zip(words[::2], words[1::2], strict=False))


class Stream:
    """The readings of one continuous command, as word lists; ``stop`` (or leaving a ``with``) kills it."""

    def __init__(self, client: AsciiClient, pid: int, timeout_s: float | None):
        self.client = client
        self.pid = pid
        self.timeout_s = timeout_s
        self.ended = False

    def __iter__(self) -> Iterator[list[str]]:
        while not self.ended:
            line = self.client._tagged_line(self.pid, self.timeout_s)
            if line.startswith("END"):
                self.ended = True
                return
            yield _checked(line)

    def stop(self) -> None:
        """Kill the stream and drop the readings still on their way."""
        if self.ended:
            return
        with contextlib.suppress(ServerError):
            self.client.kill(self.pid)
        for _ in self:
            pass

    def __enter__(self) -> Stream:
        return self

    def __exit__(self, *exc) -> None:
        self.stop()


def _checked(line: str) -> list[str]:
    words = line.split()
    if words[:1] == ["E"]:
        raise ServerError(line[1:].strip())
    return words


def _pid(words: list[str]) -> int:
    if words[:1] != ["&"] or len(words) != 2:
        raise ServerError(f"expected '& <pid>', found {' '.join(words)!r}")
    return int(words[1])
