"""The product tried as a hostile user would: seeded random hostile input of each class thrown at
the real code, and for each class how many inputs were tried and how many survived.

An input survives when it gets a clear refusal (an ``E ...;`` reply, or a ValueError/OSError-style
error whose message names the file, field or byte) or a correct result, and nothing else goes
wrong: no traceback, ``internal error`` or exception of another type, no hang (each input has
``--timeout`` seconds; one that holds its process longer is killed and the class goes on with the
next input), no joint commanded beyond its limits and no number that is not finite reaching the
robot (a spy on the model-only backend's ``command``, under the safety layer), the server still
answering a good client afterwards, and nothing already saved lost.

The classes (``--only`` takes their names):

- ``server_bytes``: random byte chunks at the AsciiServer (app/server), started in a thread with
  the model-only backend as tests/test_server.py does, then ``HP;``: every reply line ends with
  ``;``, none says ``internal error``, the log has no traceback, a good client is answered and the
  robot's positions are finite and within the limits;
- ``server_commands``: command lines made of the server's own command words (its parsers' tables)
  and absurd numbers (NaN, inf, 1e308, 5000-digit integers, negative zero, hex, underscores): an
  ``E`` reply or a right one (no ``nan`` or ``inf`` in one that is not an error); a command that
  runs on (a move of 600 s, a play forever) must be listed by ``HP`` and killed by ``K``;
- ``server_clients``: connect-and-drop, resets, wrong and partial tokens, silent squatters, slow
  loris, bursts and crowds against a server with a token: an unauthenticated connection is never
  answered anything but an error, and a good client is answered within 5 s meanwhile and after;
- ``editor_api``: absurd numbers through the Qt-free Editor (joints, postures, cursor, keyframe
  times, retiming, speed, touches, presses, ticks, oscillators) and through ``main.py``'s number
  flags (each a child process): the document stays one that is saved and read again, its
  numbers finite; refusals are ValueErrors that say what was expected;
- ``motion_files``: bundled motions as JSON, Webots, CSV and MuJoCo keys (motion_exchange) with
  bytes flipped, cut short, nasty pieces put in and JSON fields given wrong types, read by
  robot/formats/motion_io.py: a MotionFileError naming the file, or a motion whose numbers are
  finite, that is written and read again, and that the editor opens and plays on the robot;
- ``cpg_files``: the same for the bundled ``.cpg.json`` files (robot/formats/cpg_file.py), which
  are then played for two seconds;
- ``robot_files``: the bundled robots' robot.toml and robot.xml damaged, loaded by
  robot/model.py (robot/description.py): a RobotDescriptionError naming the file, or a robot
  whose limits and default posture are finite and in order, commanded through an editor;
- ``session_logs``: a recorded session's lines damaged and replayed (app/core/session_log.py, and
  ``main.py replay --headless`` in this process): an InputError naming the file, or a replay
  result (matching or not);
- ``meaning_dbs``: meaning databases of acknowledged examples (closed; with a loader's pack; copied
  while open, as a crash leaves them, their last examples in the write-ahead log, with and
  without a reader holding the checkpoint back), the database or its log with bytes flipped,
  pages zeroed or swapped, cut short, opened by interpret/store.py (``MeaningStore`` and
  ``open_or_memory``) and read by ``examples()`` and the editor's loader (``arrays``, which must
  agree): no example lost or changed unless the damage is reported, and a damaged file never
  written over (left as it was, or kept beside and named; rows reported unreadable stay); and
  exported meanings files (JSON, CSV) imported damaged: refused naming the file with nothing
  added, or added whole;
- ``full_disk``: saves onto a 256 KiB tmpfs (``mount -t tmpfs``, as root: 64 KiB does not hold the
  meaning database's log and index; else a file size limit, RLIMIT_FSIZE) filled to a random free
  space, and onto /dev/full: motions, CPGs, the editor's save, the session log, meanings taught
  and exported: each either done or refused naming the file, and what was saved before still
  reads back the same.

Each class runs in a child process of its own (a crash or a hang kills only that child; the
class goes on from the next input), one after the other.  The inputs of a class are drawn from
``random.Random(f"{seed}/{class}/{index}")``, so ``--seed`` and ``--count`` give the same inputs
again.  Nothing is written outside a temporary folder.

    .venv/bin/python benchmarks/hostile.py     # every class, 300 inputs a weight: about 3 minutes on 2 cores
    .venv/bin/python benchmarks/hostile.py --count 20 --seed 7 --only server_bytes,meaning_dbs
"""

from __future__ import annotations

import argparse
import contextlib
import dataclasses
import hashlib
import io
import json
import math
import os
import random
import re
import resource
import shutil
import signal
import socket
import subprocess
import sys
import tempfile
import time
import traceback
from collections.abc import Callable
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))
os.environ.setdefault("QT_QPA_PLATFORM", "offscreen")
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import numpy as np  # noqa: E402

DEFAULT_COUNT = 300
DEFAULT_TIMEOUT_S = 10.0
LABEL_CHARS = 110
TOKEN = "hostile-token"


class Failed(Exception):
    """The input did not survive; ``str()`` says what went wrong."""


class Hang(BaseException):
    """The input's time ran out (raised by the alarm in the main thread)."""


def shorten(text: str, limit: int = LABEL_CHARS) -> str:
    text = text.replace("\n", "\\n")
    return text if len(text) <= limit else text[:limit - 3] + "..."


def show_value(value) -> str:
    """An absurd value as a short label (a 5001-digit integer as ``a 5001-digit integer``)."""
    if isinstance(value, int) and not isinstance(value, bool) and abs(value) > 10**30:
        digits = int(abs(value).bit_length() * math.log10(2)) + 1
        return f"{'-' if value < 0 else ''}a {digits}-digit integer"
    if isinstance(value, str) and len(value) > 30:
        return repr(value[:12]) + f"... ({len(value)} chars)"
    if isinstance(value, np.ndarray):
        return f"array[{', '.join(show_value(v) for v in value[:3].tolist())}, ...]"
    return repr(value)


def unexpected(exc: BaseException) -> str:
    """What an exception of a type no refusal has is, with where it came from."""
    frames = traceback.extract_tb(exc.__traceback__)
    where = ""
    for frame in reversed(frames):
        if "benchmarks/hostile.py" not in frame.filename:
            name = frame.filename
            where = f" at {Path(name).relative_to(ROOT) if name.startswith(str(ROOT)) else name}:{frame.lineno}"
            break
    return f"unexpected {type(exc).__name__}: {shorten(str(exc), 160)}{where}"


def refusal(exc: BaseException, kinds: tuple[type, ...], names: list[str], what: str) -> None:
    """Failed unless ``exc`` is one of ``kinds`` and its message names one of ``names``."""
    if not isinstance(exc, kinds):
        raise Failed(unexpected(exc)) from None
    message = str(exc)
    if not message.strip():
        raise Failed(f"{type(exc).__name__} with no message") from None
    if names and not any(name and name in message for name in names):
        raise Failed(f"{type(exc).__name__} naming no {what}: {shorten(message, 160)}") from None


# -- absurd numbers ---------------------------------------------------------------------------

HUGE_DIGITS = "9" * 5000
ABSURD_WORDS = ["nan", "NaN", "-nan", "inf", "-inf", "Infinity", "-Infinity", "1e308", "-1e308", "1e309",
                "1e-320", "5e-324", "-0", "-0.0", "0", "0x1F", "0X7fffffff", "0b101", "0o17", "1_000", "1__0", "_1",
                "1_0.5", HUGE_DIGITS, "-" + HUGE_DIGITS, "9" * 64, "9" * 65, "2147483647", "2147483648",
                "-2147483648", "4294967296", "18446744073709551616", "1e3", "+1", "1.", ".5", "e", "--1", "0.1e",
                "1e+", "0.5", "-1", "3600", "600000", "1e-7", "3.14159", "-3.2"]
ABSURD_NUMBERS = [math.nan, -math.nan, math.inf, -math.inf, 1e308, -1e308, 5e-324, -5e-324, -0.0, 0.0,
                  10**5000, -(10**5000), 2**63, -(2**63), 2**31, 1e16, -1e16, 1e-320, 3600.0, 86400.0 * 2,
                  1e7, -1.0, 1.0, 0.5, 2.0, 99.0, np.float32("nan"), np.float64("inf"), np.int64(2**62),
                  np.float64(1e300), True, 7]


def absurd(rng: random.Random):
    return rng.choice(ABSURD_NUMBERS)


# -- the robot spy ------------------------------------------------------------------------------

class RobotSpy:
    """Every command the model-only backend (the robot) is given, checked: the joints' count, every
    angle finite and within its joint's limits, the duration finite and not negative."""

    def __init__(self):
        self.problems: list[str] = []
        self.commands = 0

    def install(self) -> RobotSpy:
        from robot.backend import ModelOnlyBackend

        original = ModelOnlyBackend.command
        spy = self

        def command(backend, posture, duration_s):
            spy.look(backend.robot, posture, duration_s)
            return original(backend, posture, duration_s)

        ModelOnlyBackend.command = command
        return self

    def look(self, robot, posture, duration_s) -> None:
        self.commands += 1
        try:
            values = np.asarray(posture, dtype=float)
        except (TypeError, ValueError) as exc:
            self.problems.append(f"the robot was commanded {type(posture).__name__} ({exc})")
            return
        if values.shape != (robot.n_joints,):
            self.problems.append(f"the robot was commanded {values.shape} angles, not {robot.n_joints}")
            return
        bad = ~np.isfinite(values)
        if bad.any():
            k = int(np.flatnonzero(bad)[0])
            self.problems.append(f"the robot was commanded {robot.joint_names[k]} = {values[k]}")
            return
        beyond = (values < robot.lower_rad - 1e-9) | (values > robot.upper_rad + 1e-9)
        if beyond.any():
            k = int(np.flatnonzero(beyond)[0])
            self.problems.append(f"the robot was commanded {robot.joint_names[k]} = {values[k]:.4g} rad, beyond "
                                 f"its limits [{robot.lower_rad[k]:.4g}, {robot.upper_rad[k]:.4g}]")
        try:
            duration = float(duration_s)
        except (TypeError, ValueError, OverflowError):
            duration = math.nan
        if not (math.isfinite(duration) and duration >= 0):
            self.problems.append(f"the robot was commanded a move of {duration_s!r} s")

    def check(self) -> None:
        if self.problems:
            problems, self.problems = self.problems, []
            raise Failed(problems[0] + (f" (and {len(problems) - 1} more)" if len(problems) > 1 else ""))


# -- inputs and classes -----------------------------------------------------------------------

@dataclasses.dataclass
class Case:
    label: str
    payload: object = None


def model_editor():
    """An Editor of vision4g with the model-only robot connected."""
    from app.core.editor import Editor

    editor = Editor("vision4g")
    editor.connect("model")
    return editor


class HostileClass:
    """One class of hostile input: ``setup`` once, then ``make(rng)`` an input and ``check`` it
    (raise Failed when it did not survive); ``reset`` after a failure."""

    name = ""
    weight = 1.0  # inputs per --count
    uses_robot = False

    def __init__(self, workdir: Path, timeout_s: float):
        self.workdir = workdir
        self.timeout_s = timeout_s
        self.spy = RobotSpy()
        self.stats: dict[str, int] = {}  # how the inputs that survived ended, for the table's notes

    def count(self, what: str) -> None:
        self.stats[what] = self.stats.get(what, 0) + 1

    def setup(self) -> None:
        pass

    def open_editor(self, spied: bool = True) -> None:
        """``self.editor`` on vision4g with the model-only robot (``spied``: its commands checked),
        and ``self.robot``."""
        if spied:
            self.spy.install()
        self.editor = model_editor()
        self.robot = self.editor.robot

    def make(self, rng: random.Random) -> Case:
        raise NotImplementedError

    def check(self, case: Case) -> None:
        raise NotImplementedError

    def reset(self) -> None:
        pass

    def teardown(self) -> None:
        pass


# -- the server ---------------------------------------------------------------------------------

class LineReader:
    def __init__(self, sock: socket.socket):
        self.sock = sock
        self.buffer = b""
        self.closed = False

    def line(self, timeout_s: float) -> str | None:
        """The next reply line; None when the connection closed; TimeoutError when none came."""
        deadline = time.monotonic() + timeout_s
        while b"\n" not in self.buffer:
            if self.closed:
                return None
            left = deadline - time.monotonic()
            if left <= 0:
                raise TimeoutError
            self.sock.settimeout(left)
            try:
                chunk = self.sock.recv(65536)
            except TimeoutError:
                raise
            except ConnectionError:
                chunk = b""
            if not chunk:
                self.closed = True
                if not self.buffer:
                    return None
                self.buffer += b"\n"
            self.buffer += chunk
        line, self.buffer = self.buffer.split(b"\n", 1)
        return line.decode("ascii", "replace")


def connect(address, timeout_s: float = 5.0) -> socket.socket:
    sock = socket.create_connection(address, timeout=timeout_s)
    sock.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
    return sock


class ServedEditor:
    """An AsciiServer in a thread, driving an Editor with the model-only backend."""

    def __init__(self, **config):
        from app.server.server import AsciiServer, ServerConfig

        self.editor = model_editor()
        self.robot = self.editor.robot
        self.logs: list[str] = []
        self.config = ServerConfig(**config)
        self.server = AsciiServer(self.editor, self.config, tick_editor=True, log=self.logs.append)
        self.address = self.server.start_in_thread()
        self._seen_logs = 0

    def bad_logs(self) -> list[str]:
        new = self.logs[self._seen_logs:]
        self._seen_logs += len(new)
        return [line for line in new if "Traceback" in line or "failed:" in line or "internal error" in line]

    def check_logs(self) -> None:
        bad = self.bad_logs()
        if bad:
            last = [line for line in bad[0].splitlines() if line.strip()]
            raise Failed("the server logged: " + shorten(" | ".join(last[:1] + last[-2:]), 220))

    def good_client(self, timeout_s: float = 5.0, more: tuple[str, ...] = ()) -> dict[str, str]:
        """A good client's ``H`` answered (and ``more`` commands); Failed otherwise.  Returns the replies."""
        start = time.monotonic()
        try:
            with connect(self.address, timeout_s) as sock:
                reader = LineReader(sock)
                if self.config.token:
                    sock.sendall(f"ZSRV AUTH {self.config.token};".encode())
                    answer = reader.line(timeout_s)
                    if answer != "OK;":
                        raise Failed(f"a good client's ZSRV AUTH was answered {answer!r}")
                sock.sendall(b"H;")
                answer = reader.line(timeout_s)
                if answer is None or not answer.startswith("H ZSRV"):
                    raise Failed(f"a good client's H was answered {shorten(repr(answer), 80)}")
                replies = {}
                for command in more:
                    sock.sendall(command.encode() + b";")
                    while True:
                        answer = reader.line(timeout_s)
                        if answer is None or not answer.startswith("&"):
                            break
                    if answer is None:
                        raise Failed(f"the server closed a good client's connection after {command}")
                    replies[command] = answer
                return replies
        except (TimeoutError, ConnectionError, OSError) as exc:
            raise Failed(f"a good client was not answered within {timeout_s:g} s "
                         f"({type(exc).__name__} after {time.monotonic() - start:.1f} s)") from None

    def check_robot(self) -> None:
        """The robot's positions (``D JR -1``) finite and within the limits, the stop released."""
        replies = self.good_client(more=("ZMO RESUME", "T", "D JR -1"))
        words = replies["D JR -1"].rstrip(";").split()
        if words[:2] != ["JR", "-1"] or len(words) != 2 + self.robot.n_joints:
            raise Failed(f"D JR -1 answered {shorten(replies['D JR -1'], 80)}")
        try:
            values = np.array([float(w) for w in words[2:]])
        except ValueError:
            raise Failed(f"D JR -1 answered {shorten(replies['D JR -1'], 80)}") from None
        if not np.all(np.isfinite(values)) or np.any(values < self.robot.lower_rad - 1e-4) \
                or np.any(values > self.robot.upper_rad + 1e-4):
            raise Failed(f"the robot is at {shorten(replies['D JR -1'], 120)}")

    def check_no_processes(self, wait_s: float = 3.0) -> None:
        """No command or process outlives the client that started it (HP lists none)."""
        deadline = time.monotonic() + wait_s
        while True:
            listed = self.good_client(more=("HP",))["HP"]
            if listed == "HP;":
                return
            if time.monotonic() > deadline:
                raise Failed(f"processes outlived their clients: {shorten(listed, 100)}")
            time.sleep(0.05)

    def close(self) -> None:
        self.server.stop_thread()
        self.editor.calls.adopt()
        self.editor.close()


def read_until(reader: LineReader, done: Callable[[str], bool], timeout_s: float) -> tuple[list[str], str]:
    """Reply lines until one ``done`` accepts; (the lines, why it ended: "done", "closed", "timeout")."""
    lines = []
    deadline = time.monotonic() + timeout_s
    while True:
        try:
            line = reader.line(max(0.0, deadline - time.monotonic()))
        except TimeoutError:
            return lines, "timeout"
        if line is None:
            return lines, "closed"
        lines.append(line)
        if done(line):
            return lines, "done"


def check_reply_lines(lines: list[str]) -> None:
    for line in lines:
        if not line.endswith(";"):
            raise Failed(f"a reply line does not end with ';': {shorten(repr(line), 80)}")
        if "internal error" in line:
            raise Failed(f"the reply {shorten(line, 160)}")


NON_FINITE_WORD = re.compile(r"(?<![\w'])[-+]?(nan|inf|infinity)(?![\w'])", re.IGNORECASE)


class ServerBytes(HostileClass):
    name = "server_bytes"
    weight = 2.0
    uses_robot = True
    WORDS = (b"H", b"HP", b"K", b"R", b"JR", b"JI", b"D", b"P", b"S", b"L", b"T", b"Y", b"RS", b"ZED", b"ZMO", b"ZSM",
             b"ZPP", b"ZSRV", b"AUTH", b"STOP", b"U", b"UI", b"G", b"GR", b"-1", b"0", b"1e308", b"nan", b"&", b";",
             b"\x00", b"\xff\xfe", b"\r\n", b" ", b"\t", b"\x1b[2J", b"neck", b"bodyFront")

    def setup(self) -> None:
        self.spy.install()
        # faults are not paced here (each input would wait for the ones before it): the pacing is
        # server_clients' and benchmarks/estop_latency.py's storm
        self.served = ServedEditor(fault_burst=1e12, faults_per_s=1e12)

    def make(self, rng: random.Random) -> Case:
        kind = rng.choice(["random", "random", "ascii", "words", "words", "long", "many", "control"])
        if kind == "random":
            data = rng.randbytes(rng.randint(0, 400))
        elif kind == "ascii":
            alphabet = b"abcdefghijklmnopqrstuvwxyzHPRJDSLTYKEZMO0123456789 ;&-.+e\r\n"
            data = bytes(rng.choice(alphabet) for _ in range(rng.randint(1, 300)))
        elif kind == "words":
            data = b"".join(rng.choice(self.WORDS) + rng.choice([b" ", b"", b";", b"  "])
                            for _ in range(rng.randint(1, 40)))
        elif kind == "long":
            data = rng.choice([b"R JR 0 ", b"", b"ZED OPEN "]) + bytes([rng.choice(b"19 a")]) * rng.randint(
                60_000, 300_000) + rng.choice([b"", b";", b" tail;H;"])
        elif kind == "many":
            data = rng.choice([b";", b" ;", b"x;", b"&;", b"\n"]) * rng.randint(100, 900)
        else:
            data = bytes(rng.randrange(0, 32) for _ in range(rng.randint(1, 200)))
        cuts = sorted(rng.randint(0, len(data)) for _ in range(rng.randint(0, 3)))
        pieces = [data[a:b] for a, b in zip([0, *cuts], [*cuts, len(data)], strict=True)]
        return Case(f"{kind}: {shorten(repr(data), LABEL_CHARS - 10)}", pieces)

    def check(self, case: Case) -> None:
        served = self.served
        with connect(served.address) as sock:
            for piece in case.payload:
                sock.sendall(piece)
            sock.sendall(b";HP;")
            reader = LineReader(sock)
            lines, end = read_until(reader, lambda line: line.startswith("HP"), self.timeout_s * 0.6)
        check_reply_lines(lines)
        if end == "timeout":
            raise Failed(f"no HP reply within {self.timeout_s * 0.6:g} s ({len(lines)} lines before)")
        if end == "closed":
            time.sleep(0.05)
            reasons = [line for line in served.logs[-20:] if "disconnected:" in line]
            if not any("did not read its replies" in line or "too long" in line for line in reasons):
                raise Failed(f"the server closed the connection before the HP reply ({len(lines)} lines); "
                             f"log: {shorten(' | '.join(reasons[-2:]), 100)}")
            self.count("dropped for not reading its replies")
        else:
            self.count("answered")
        self.stats["E lines"] = self.stats.get("E lines", 0) + sum(line.startswith("E ") for line in lines)
        served.check_logs()
        served.check_robot()
        served.check_no_processes()
        served.check_logs()
        self.spy.check()

    def teardown(self) -> None:
        self.served.close()


class ServerCommands(HostileClass):
    name = "server_commands"
    weight = 2.0
    uses_robot = True

    def setup(self) -> None:
        self.spy.install()
        self.served = ServedEditor(fault_burst=1e12, faults_per_s=1e12)
        self.table = [(parser.name, command.action, command.shortcut)
                      for parser in self.served.server.parsers for command in parser.commands.values()]
        self.names = list(self.served.robot.joint_names[:4]) + [s.name for s in self.served.robot.sensors[:4]]
        self.files = self.hostile_files()
        self.done = 0

    def hostile_files(self) -> list[str]:
        """Files for ZED OPEN, ZED SAVE and Y PF to be given: damaged, huge-angled, a folder, a FIFO, a device."""
        motion = json.loads((ROOT / "resources" / "motions" / "kick.json").read_text())
        for key in motion["keyframes"]:
            key["posture"] = {joint: 99.0 for joint in key["posture"]}
        (self.workdir / "far.json").write_text(json.dumps(motion))
        (self.workdir / "cut.json").write_bytes((ROOT / "resources" / "motions" / "kick.json").read_bytes()[:300])
        cpg = json.loads((ROOT / "resources" / "motions" / "crawl.cpg.json").read_text())
        for oscillator in cpg["oscillators"].values():
            oscillator["amplitude"], oscillator["multiple"] = 1.0, 8
        cpg["base_frequency_rad_s"] = 60.0
        (self.workdir / "wild.cpg.json").write_text(json.dumps(cpg))
        (self.workdir / "folder.json").mkdir()
        os.mkfifo(self.workdir / "fifo.json")
        return ["far.json", "cut.json", "wild.cpg.json", "folder.json", "fifo.json", "/dev/zero", "missing.json",
                "out.csv", "out.motion", "out.xml", "out.yaml", "out.cpg.json", "x" * 300 + ".json",
                "missing/out.json", "/dev/full"]

    def make(self, rng: random.Random) -> Case:
        parser, action, shortcut = rng.choice(self.table)
        head = action if shortcut and rng.random() < 0.6 else f"Z{parser} {action}"
        if parser == "SRV" and action == "AUTH":
            head = "ZSRV AUTH"
        words = []
        many = rng.random() < 0.08  # a line of thousands of words (under the 64 KiB a line may have)
        for _ in range(rng.randint(200, 6000) if many else rng.choice([0, 1, 1, 2, 2, 3, 3, 4, 5, 6, 22, 23, 24, 25])):
            pick = rng.random()
            words.append(rng.choice(ABSURD_WORDS[:-2] if many else ABSURD_WORDS) if pick < 0.75 else
                         rng.choice(self.names) if pick < 0.85 else rng.choice(self.files) if pick < 0.92 else
                         rng.choice(["JR", "JI", "I", "N", "D", "U", "MU", "S", "F", "PS", "PF", "W", "SF", "SS"]))
        if action in ("OPEN", "SAVE") and rng.random() < 0.8:
            words[:1] = [rng.choice(self.files)]
        elif action == "Y" and rng.random() < 0.4:
            words[:2] = ["PF", rng.choice(self.files)]
        line = " ".join([head, *words]) + (rng.choice([" &", "&"]) if rng.random() < 0.08 else "")
        return Case(shorten(line), line)

    def check(self, case: Case) -> None:
        served = self.served
        line: str = case.payload
        wait_s = self.timeout_s * 0.3
        with connect(served.address) as sock:
            reader = LineReader(sock)
            sock.sendall(line.encode() + b";")
            lines, end = read_until(reader, lambda reply: not (reply.startswith("&") and reply[1:2].isdigit()), wait_s)
            if end == "timeout":  # still running: it must be listed, and killed
                listed = served.good_client(more=("HP",))["HP"]
                entries = [e.strip().split(" ", 2) for e in listed[3:].rstrip(";").split(",") if e.strip()]
                mine = [pid for pid, _, text in (e for e in entries if len(e) == 3)
                        if text.split()[:2] == line.split()[:2]]
                if not mine:
                    raise Failed(f"no reply within {wait_s:g} s, and HP does not list it ({shorten(listed, 80)})")
                killed = served.good_client(more=tuple(f"K {pid}" for pid in mine))
                if any(answer != "OK;" for answer in killed.values()):
                    raise Failed(f"K answered {killed}")
                lines, end = read_until(reader, lambda reply: not (reply.startswith("&") and reply[1:2].isdigit()),
                                        wait_s)
                if end != "done" or lines[-1] != "E killed;":
                    raise Failed(f"killed while it ran, it answered {shorten(repr(lines[-1:]), 80)} ({end})")
                self.count("ran on, listed and killed")
            elif end == "closed":
                raise Failed(f"the server closed the connection without a reply ({lines})")
        check_reply_lines(lines)
        reply = lines[-1]
        names_a_file = line.split()[:2] in (["ZED", "SAVE"], ["ZED", "OPEN"])  # its OK names the file (nan.json)
        if not reply.startswith("E ") and not names_a_file and NON_FINITE_WORD.search(reply):
            raise Failed(f"the reply has a number that is not finite: {shorten(reply, 120)}")
        if reply.startswith("E ") and len(reply) < 5:
            raise Failed(f"an error that says nothing: {reply!r}")
        if reply != "E killed;":
            self.count("refused (E)" if reply.startswith("E ") else "done")
        state = served.good_client(more=("ZED STATE", "ZED POSTURE"))
        for answer in state.values():
            numbers = answer.split(" path ")[0]  # the path is the file's name: "nan" is a name there
            if NON_FINITE_WORD.search(numbers) or answer.startswith("E "):
                raise Failed(f"after it, the editor says {shorten(answer, 120)}")
        served.check_logs()
        served.check_robot()
        served.check_no_processes()
        served.check_logs()
        self.spy.check()
        self.done += 1
        if self.done % 25 == 0:
            served.good_client(more=("ZED NEW", "ZMO P -1 1"))

    def teardown(self) -> None:
        self.served.close()


class ServerClients(HostileClass):
    name = "server_clients"
    weight = 0.6
    uses_robot = True
    BEHAVIOURS = ("drop", "reset", "partial_token", "wrong_token", "unauthenticated", "no_terminator", "idle",
                  "auth_then_drop", "burst", "crowd", "slow_loris", "garbage_then_auth")

    def setup(self) -> None:
        self.spy.install()
        self.served = ServedEditor(token=TOKEN, auth_timeout_s=0.5, max_clients=16)

    def make(self, rng: random.Random) -> Case:
        behaviour = rng.choice(self.BEHAVIOURS)
        n = rng.randint(10, 120) if behaviour in ("burst", "crowd") else 1
        cut = rng.randint(0, len(f"ZSRV AUTH {TOKEN};") - 1)
        wrong = rng.choice(["", "x", TOKEN[:-1], TOKEN + "x", TOKEN.upper(), "9" * 2000, "\x00" * 5, "nan"])
        return Case(f"{behaviour}" + (f" x{n}" if n > 1 else "") + (f" cut at {cut}" if behaviour == "partial_token"
                                                                     else f" {shorten(repr(wrong), 40)}"
                                                                     if behaviour == "wrong_token" else ""),
                    (behaviour, n, cut, wrong, rng.random()))

    def _never_answered(self, reader: LineReader, timeout_s: float, allowed=("E ",)) -> None:
        lines, _ = read_until(reader, lambda line: False, timeout_s)
        for line in lines:
            if not line.startswith(allowed):
                raise Failed(f"an unauthenticated connection was answered {shorten(line, 80)}")

    def check(self, case: Case) -> None:
        behaviour, n, cut, wrong, r = case.payload
        served = self.served
        address = served.address
        auth = f"ZSRV AUTH {TOKEN};".encode()
        if behaviour == "drop":
            connect(address).close()
        elif behaviour == "reset":
            sock = connect(address)
            sock.setsockopt(socket.SOL_SOCKET, socket.SO_LINGER, b"\x01\x00\x00\x00\x00\x00\x00\x00")
            if r < 0.5:
                sock.sendall(auth[:cut] if cut else b"ZSRV")
            sock.close()
        elif behaviour == "partial_token":
            with connect(address) as sock:
                sock.sendall(auth[:cut])
                if r < 0.5:
                    self._never_answered(LineReader(sock), 0.8)
        elif behaviour == "wrong_token":
            with connect(address) as sock:
                sock.sendall(f"ZSRV AUTH {wrong};H;".encode())
                self._never_answered(LineReader(sock), 0.8)
        elif behaviour == "unauthenticated":
            with connect(address) as sock:
                sock.sendall(rng_command(r).encode())
                self._never_answered(LineReader(sock), 0.8)
        elif behaviour == "no_terminator":
            with connect(address) as sock:
                with contextlib.suppress(ConnectionError):
                    sock.sendall(b"ZSRV AUTH " + b"A" * int(1000 + 3000 * r))
                self._never_answered(LineReader(sock), 0.8)
        elif behaviour == "idle":
            with connect(address) as sock:
                self._never_answered(LineReader(sock), 0.8)
        elif behaviour == "auth_then_drop":
            sock = connect(address)
            sock.sendall(auth + (b"D JR -1 -1;" if r < 0.5 else b"RS 3000 " + b"0.3 " * 22 + b";"))
            time.sleep(0.02)
            sock.close()
        elif behaviour == "burst":
            for _ in range(n):
                with contextlib.suppress(OSError):
                    connect(address, 2.0).close()
        elif behaviour == "crowd":
            crowd = []
            try:
                for _ in range(n):
                    with contextlib.suppress(OSError):
                        crowd.append(connect(address, 2.0))
                served.good_client()  # while they squat
            finally:
                for sock in crowd:
                    sock.close()
        elif behaviour == "slow_loris":
            with connect(address) as sock, contextlib.suppress(ConnectionError):
                for k in range(12):
                    sock.sendall(auth[k:k + 1])
                    time.sleep(0.06)
        elif behaviour == "garbage_then_auth":
            with connect(address) as sock:
                sock.sendall(bytes(random.Random(r).randbytes(60)).replace(b";", b"") + b";" + auth + b"H;")
                self._never_answered(LineReader(sock), 0.8)
        served.good_client()
        served.check_logs()
        served.check_robot()
        served.check_no_processes()
        self.spy.check()
        self.count(behaviour)

    def teardown(self) -> None:
        self.served.close()


def rng_command(r: float) -> str:
    return ["H;", "HP;", "R JR 0 0.5;", "ZMO STOP;", "ZED SAVE x.json;", "D JR -1 -1;", "K 1;"][int(r * 7)]


# -- the editor API and the command line ---------------------------------------------------------

def check_document(editor, where: str = "") -> None:
    """The editor's document is one that is saved and read again, every number finite."""
    from app.core.documents import document_of, parse_document

    motion = editor.motion
    cursor = editor.cursor_s
    if not math.isfinite(cursor):
        raise Failed(f"{where}the cursor is at {cursor!r}")
    posture = editor.posture()
    if posture.shape != (editor.robot.n_joints,) or not np.all(np.isfinite(posture)):
        raise Failed(f"{where}the posture at the cursor is not finite: {show_value(posture)}")
    doc = document_of(motion)
    try:
        text = json.dumps(doc, allow_nan=False)
    except ValueError:
        raise Failed(f"{where}the document holds a number that is not finite") from None
    try:
        parse_document(editor.robot, json.loads(text), Path("document"), "document")
    except ValueError as exc:
        raise Failed(f"{where}the document would not be read again: {shorten(str(exc), 140)}") from None


EDITOR_OPERATIONS = ["set_joint", "preview_joint", "cursor", "move_keyframe", "touch", "press_release", "tick",
                     "set_speed", "retime", "set_posture", "play_tick", "duplicate", "oscillator",
                     "base_frequency", "step", "cli"]
STAND = str(ROOT / "resources" / "motions" / "stand.json")
CLI_FORMS = [
    ("simulate", lambda v: ["simulate", STAND, "--duration", v]),
    ("simulate-env", lambda v: ["simulate", STAND, "--duration", "0.2", "--env",
                                f"friction:{v}"]),
    ("simulate-slope", lambda v: ["simulate", STAND, "--duration", "0.2", "--env",
                                  f"slope:{v}"]),
    ("simulate-mass", lambda v: ["simulate", STAND, "--duration", "0.2", "--env",
                                 f"mass:{v}"]),
    ("simulate-rough", lambda v: ["simulate", STAND, "--duration", "0.2", "--env",
                                  f"rough:{v}"]),
    ("serve-port", lambda v: ["serve", "--port", v]),
    ("serve-clients", lambda v: ["serve", "--port", "0", "--max-clients", v]),
    ("emulate-scan", lambda v: ["emulate", "--scan-ms", v]),
    ("emulate-baud", lambda v: ["emulate", "--baud", v]),
    ("experiment-seed", lambda v: ["experiment", "cpg-touch", "--seed", v, "--workers", "1", "--json"]),
    ("experiment-workers", lambda v: ["experiment", "cpg-touch", "--workers", v, "--json"]),
    ("replay-speed", lambda v: ["replay", "SESSION", "--headless", "--speed", v]),
    ("edit-baud", lambda v: ["edit", "--port", "/dev/null-hostile", "--baud", v]),
    ("screenshot-time", lambda v: ["screenshot", "shot.png", "--time", v, "--size", "64x64"]),
    ("screenshot-size", lambda v: ["screenshot", "shot.png", "--size", f"{v}x{v}"]),
    ("screenshot-touch", lambda v: ["screenshot", "shot.png", "--size", "64x64", "--touch", f"bodyFront={v}"]),
]
# they serve until stopped, or run as long as they were asked (an experiment, an hour simulated): alive
# without a traceback when their time is up is a right result
LONG_RUNNING = ("serve", "emulate", "edit", "experiment", "simulate", "screenshot")
# files that are not what a command expects: a device, a pipe, a folder, nothing, a never-ending device
SPECIAL_PATHS = ["/dev/zero", "/dev/null", "/dev/full", "fifo.json", "folder.json", "missing.json", "/proc/self/mem",
                 "/", "", "-", "\x1b[2J.json", "x" * 300 + ".json"]
PATH_FORMS = [
    ("convert-in", lambda p: ["convert", p, "out.json"]),
    ("convert-out", lambda p: ["convert", STAND, p]),
    ("info", lambda p: ["info", p]),
    ("replay", lambda p: ["replay", p, "--headless"]),
    ("simulate-motion", lambda p: ["simulate", p, "--duration", "0.1"]),
    ("serve-motion", lambda p: ["serve", "--port", "0", "--motion", p]),
    ("serve-store", lambda p: ["serve", "--port", "0", "--store", p]),
    ("simulate-video", lambda p: ["simulate", STAND, "--duration", "0.1", "--video", p]),
]


class EditorApi(HostileClass):
    name = "editor_api"
    weight = 2.0
    uses_robot = True

    def setup(self) -> None:

        self.open_editor()
        self.session = self.workdir / "cli.jsonl"
        self._record_session()
        (self.workdir / "folder.json").mkdir()
        os.mkfifo(self.workdir / "fifo.json")
        self.done = 0

    def _record_session(self) -> None:
        from app.core.editor import Editor
        from app.core.session_log import SessionRecorder

        editor = Editor(self.robot)
        recorder = SessionRecorder(self.session, editor)
        editor.touch({"bodyFront": 0.5})
        editor.set_joint("neck", 0.2)
        recorder.close()
        editor.close()

    def make(self, rng: random.Random) -> Case:
        op = rng.choice(EDITOR_OPERATIONS)
        if rng.random() < 0.15:  # a child process each: about one input in seven
            op = "cli"
        elif op == "cli":
            op = rng.choice(EDITOR_OPERATIONS[:-1])
        values = [absurd(rng) for _ in range(3)]
        if op == "move_keyframe":  # an index: a whole number, absurd or not
            values[1] = rng.choice([0, 1, -1, 2, 10**9, -(2**63), 2**63, 10**5000, np.int64(3)])
        joint = rng.choice(self.robot.joint_names + [0, -1, 10**5000, 21, 22])
        sensors = rng.sample([s.name for s in self.robot.sensors], rng.randint(1, 3))
        if op == "cli":
            if rng.random() < 0.3:
                form, make = rng.choice(PATH_FORMS)
                argv = make(rng.choice(SPECIAL_PATHS))
            else:
                form, make = rng.choice(CLI_FORMS)
                argv = make(rng.choice(ABSURD_WORDS))
            return Case(f"main.py {shorten(' '.join(argv), LABEL_CHARS - 8)}", ("cli", form, argv))
        label = {"set_joint": f"set_joint({show_value(joint)}, {show_value(values[0])})",
                 "preview_joint": f"preview_joint({show_value(joint)}, {show_value(values[0])})",
                 "cursor": f"cursor_s = {show_value(values[0])}",
                 "move_keyframe": f"move_keyframe({show_value(values[1])}, {show_value(values[0])})",
                 "touch": f"touch({{{', '.join(sensors)}: {show_value(values[0])}}})",
                 "press_release": f"press({sensors}, {show_value(values[0])}); release({show_value(values[1])}); "
                                  f"tick({show_value(values[2])})",
                 "tick": f"tick({show_value(values[0])})",
                 "set_speed": f"set_speed({show_value(values[0])})",
                 "retime": f"retime({', '.join(map(show_value, values))})",
                 "set_posture": f"set_posture(one joint {show_value(values[0])})",
                 "play_tick": f"play({show_value(values[0])}); tick({show_value(values[1])})",
                 "duplicate": f"cursor_s = {show_value(values[0])}; duplicate_keyframe()",
                 "oscillator": f"new_cpg; set_oscillator({show_value(joint)}, "
                               f"{rng.choice(['offset', 'amplitude', 'phase', 'multiple'])}="
                               f"{show_value(values[0])})",
                 "base_frequency": f"new_cpg; set_base_frequency({show_value(values[0])})",
                 "step": f"cursor_s = {show_value(values[0])}; step(1)"}[op]
        field = label.split("(")[0].split("=")[-1].strip() if op == "oscillator" else ""
        if op == "oscillator":
            field = label.split(", ")[-1].split("=")[0]
        return Case(label, (op, joint, values, sensors, field, rng.random()))

    def check(self, case: Case) -> None:
        if case.payload[0] == "cli":
            self.check_cli(*case.payload[1:])
            return
        op, joint, values, sensors, field, r = case.payload
        editor = self.editor
        a, b, c = values
        names = ["expected", "joint", "sensor", "time", "cursor", "speed", "angle", "posture", "finite", "offset",
                 "amplitude", "phase", "multiple", "frequency", "keyframe", "index"]
        try:
            if op == "set_joint":
                editor.set_joint(joint, a)
            elif op == "preview_joint":
                editor.preview_joint(joint, a)
                editor.tick(time.monotonic())
            elif op == "cursor":
                editor.cursor_s = a
            elif op == "move_keyframe":
                editor.add_keyframe()
                editor.move_keyframe(b, a)
            elif op == "touch":
                editor.touch({name: a for name in sensors})
            elif op == "press_release":
                editor.press([self.robot.sensor_index[name] for name in sensors], a)
                editor.release(b)
                editor.tick(c)
                editor.discard_touch()
            elif op == "tick":
                editor.tick(a)
            elif op == "set_speed":
                editor.set_speed(a)
            elif op == "retime":
                editor.retime(a, b, c)
            elif op == "set_posture":
                posture = list(editor.posture())  # a list: a float array cannot hold a 5001-digit integer
                posture[int(r * len(posture))] = a
                editor.set_posture(posture)
            elif op == "play_tick":
                editor.play(a)
                editor.tick(b)
                editor.pause()
            elif op == "duplicate":
                editor.cursor_s = a
                editor.add_keyframe()
                editor.duplicate_keyframe()
            elif op == "oscillator":
                editor.new_cpg()
                key = {"offset": "offset", "amplitude": "amplitude", "phase": "phase", "multiple": "multiple"}[field]
                editor.set_oscillator(joint, **{key: a})
                editor.play(time.monotonic())
                editor.tick(time.monotonic() + 0.05)
                editor.pause()
            elif op == "base_frequency":
                editor.new_cpg()
                editor.set_base_frequency(a)
                editor.play(time.monotonic())
                editor.tick(time.monotonic() + 0.05)
                editor.pause()
            elif op == "step":
                editor.cursor_s = a
                editor.step(1)
        except Hang:
            raise
        except Exception as exc:
            refusal(exc, (ValueError,), names, "field")
            self.count("refused")
        else:
            self.count("done")
        finally:
            with contextlib.suppress(Exception):
                editor.pause()
        check_document(editor)
        self.spy.check()
        self.done += 1
        if self.done % 10 == 0 or op in ("oscillator", "base_frequency"):
            editor.new()

    def check_cli(self, form: str, argv: list[str]) -> None:
        argv = [str(self.session) if word == "SESSION" else word for word in argv]
        long_running = argv[0] in LONG_RUNNING
        env = dict(os.environ, QT_QPA_PLATFORM="offscreen")
        proc = subprocess.Popen([sys.executable, str(ROOT / "main.py"), *argv], cwd=str(self.workdir),
                                stdout=subprocess.PIPE, stderr=subprocess.PIPE, env=env,
                                start_new_session=True)
        limit = 6.0 if long_running else self.timeout_s * 0.8
        try:
            out, err = proc.communicate(timeout=limit)
        except subprocess.TimeoutExpired:
            os.killpg(proc.pid, signal.SIGKILL)
            out, err = proc.communicate()
            text = err.decode("utf-8", "replace")
            if "Traceback" in text:
                raise Failed("a traceback: " + last_lines(text)) from None
            if long_running:
                self.count("main.py serving")
                return  # it serves, as asked
            raise Failed(f"still running after {limit:g} s") from None
        text = err.decode("utf-8", "replace")
        if "Traceback" in text or "Fatal Python error" in text:
            raise Failed(f"exit {proc.returncode}, a traceback: " + last_lines(text))
        if proc.returncode < 0:
            raise Failed(f"killed by signal {-proc.returncode}: {last_lines(text)}")
        if proc.returncode == 2:
            last = [line for line in text.splitlines() if line.strip()][-1:] or [""]
            if "error" not in last[0]:
                raise Failed(f"exit 2 without an error line: {shorten(text, 120)}")
            self.count("main.py refused")
            return
        if proc.returncode not in (0, 1):
            raise Failed(f"exit {proc.returncode}: {last_lines(text)}")
        if argv[0] == "simulate" and b"nan" in out.lower():
            raise Failed(f"printed a number that is not finite: {shorten(out.decode(), 120)}")
        self.count("main.py done")

    def reset(self) -> None:
        with contextlib.suppress(Exception):
            self.editor.new()

    def teardown(self) -> None:
        self.editor.close()


def run_main(argv: list[str], names: list[str], hostile: HostileClass) -> None:
    """``main.py ARGV`` in this process: exit 0 or 1 (done), or 2 with one line naming one of ``names``."""
    from app.cli.main import main as cli_main

    err = io.StringIO()
    with contextlib.redirect_stdout(io.StringIO()), contextlib.redirect_stderr(err):
        try:
            code = cli_main(argv)
        except Hang:
            raise
        except SystemExit as exc:
            code = exc.code
        except Exception as exc:
            raise Failed(f"main.py {argv[0]}: {unexpected(exc)}") from None
    text = err.getvalue()
    if code == 2:
        if not any(name in text for name in names):
            raise Failed(f"main.py {argv[0]} exit 2, naming no file: {shorten(text, 160)}")
        hostile.count(f"main.py {argv[0]} refused")
    elif code in (0, 1):
        hostile.count(f"main.py {argv[0]} done")
    else:
        raise Failed(f"main.py {argv[0]} exit {code}: {shorten(text, 160)}")


def last_lines(text: str, n: int = 2) -> str:
    lines = [line.strip() for line in text.splitlines() if line.strip()]
    return shorten(" | ".join(lines[-n:]), 200)


# -- damaged files ----------------------------------------------------------------------------

NASTY = ["1e306", "-1e306", "NaN", "Infinity", "-Infinity", "-0", "1" + "0" * 400, HUGE_DIGITS, "[" * 3000,
         "{" * 3000, '"\\ud800"', "\x00", "\r", "\n", '"', ",", "*", ":", "true", "null", "[]", "{}", "\xff", "é",
         "1e-400", "0x10", "1_0", "<", ">", "&amp;", "<!DOCTYPE x>", "</key>", "\ufeff"]
JSON_ODD = [None, True, False, 0, -1, 1e308, -1e308, 10**400, math.nan, math.inf, -math.inf, "", "x" * 300, [],
            {}, [1, 2], {"a": 1}, "nan", "1e308", -0.0, 2**64, [[[[[]]]]], "\ud800", 86400 * 2, 1e-320]


def mutate_bytes(raw: bytes, rng: random.Random) -> tuple[bytes, str]:
    """``raw`` with a few random edits: bytes flipped, cut short, nasty pieces put in; (the bytes, what was done)."""
    data = bytearray(raw)
    done = []
    for _ in range(rng.randint(1, 4)):
        kind = rng.choice(["flip", "flip", "cut", "insert", "replace", "delete"])
        at = rng.randint(0, max(0, len(data) - 1))
        if kind == "flip" and data:
            bit = rng.randint(1, 255)
            data[at] ^= bit
            done.append(f"byte {at} ^= {bit:#x}")
        elif kind == "cut":
            del data[at:]
            done.append(f"cut at {at}")
        elif kind == "delete":
            n = rng.randint(1, 40)
            del data[at:at + n]
            done.append(f"{n} bytes deleted at {at}")
        else:
            piece = rng.choice(NASTY).encode("utf-8", "surrogatepass")
            n = rng.randint(0, 8) if kind == "replace" else 0
            data[at:at + n] = piece
            done.append(f"{shorten(repr(piece), 20)} put at {at}")
    return bytes(data), ", ".join(done)


EXTREME_NUMBERS = ["99.999", "-99.999", "100", "-100", "0", "-0", "1e-300", "-1e-300", "5e-324", "86399.999", "86400",
                   "1e-06", "0.000001", "3.141592653589793", "1e2", "-0.0", "2", "12", "100.0", "99"]
NUMBER = re.compile(rb"(?<![\w.\"])-?\d+(\.\d+)?([eE][-+]?\d+)?(?![\w.\"])")


def extreme_numbers(raw: bytes, rng: random.Random) -> tuple[bytes, str]:
    """``raw`` with one to three of its numbers replaced by extreme ones that a reader may still
    accept (angles at their bound, times at the day's end, the least speed, negative zero)."""
    spots = list(NUMBER.finditer(raw))
    if not spots:
        return raw, "no number to replace"
    done = []
    for spot in sorted(rng.sample(spots, min(len(spots), rng.randint(1, 3))), key=lambda m: -m.start()):
        value = rng.choice(EXTREME_NUMBERS)
        raw = raw[:spot.start()] + value.encode() + raw[spot.end():]
        done.append(f"{spot.group(0).decode()[:12]} -> {value} at {spot.start()}")
    return raw, ", ".join(done)


def replace_somewhere(doc, rng: random.Random) -> tuple[object, str]:
    """A copy of the JSON ``doc`` with one value anywhere in it replaced by an odd one, or deleted."""
    doc = json.loads(json.dumps(doc))
    if not isinstance(doc, (dict, list)) or not doc:
        return rng.choice(JSON_ODD), "the whole document replaced"
    node, where = doc, ""
    while True:
        keys = list(node.keys()) if isinstance(node, dict) else list(range(len(node)))
        key = rng.choice(keys)
        child = node[key]
        here = f"{where}.{key}" if isinstance(node, dict) else f"{where}[{key}]"
        if isinstance(child, (dict, list)) and child and rng.random() < 0.6:
            node, where = child, here
            continue
        if rng.random() < 0.8 or not isinstance(node, dict):
            value = rng.choice(JSON_ODD)
            node[key] = value
            return doc, f"{here} = {show_value(value)}"
        del node[key]
        return doc, f"{here} deleted"


def json_text(doc) -> bytes:
    return json.dumps(doc, allow_nan=True).encode("utf-8", "surrogatepass")


class MotionFiles(HostileClass):
    name = "motion_files"
    weight = 2.0
    uses_robot = True

    def setup(self) -> None:
        from robot.formats.motion_exchange import format_mjcf_keys
        from robot.formats.motion_io import format_json, load_motion, motion_formats

        self.open_editor()
        self.sources: list[tuple[str, str, bytes]] = []  # (name, suffix, bytes)
        for name in ("walk", "kick", "stand", "squat_and_stand", "crawl"):
            motion = load_motion(ROOT / "resources" / "motions" / f"{name}.json", self.robot.joint_names)
            self.sources += [(name, ".json", format_json(motion).encode()),
                             (name, ".motion", motion_formats.format_webots(motion).encode()),
                             (name, ".csv", motion_formats.format_csv(motion).encode()),
                             (name, ".xml", format_mjcf_keys(motion, self.robot).encode())]
        self.folder = self.workdir / "motions"
        self.folder.mkdir()

    def make(self, rng: random.Random) -> Case:
        name, suffix, raw = rng.choice(self.sources)
        pick = rng.random()
        if pick < 0.35:
            data, done = extreme_numbers(raw, rng)
        elif suffix == ".json" and pick < 0.7:
            doc, done = replace_somewhere(json.loads(raw), rng)
            data = json_text(doc)
        else:
            data, done = mutate_bytes(raw, rng)
        joints = rng.random() < 0.85
        cli = rng.random() < 0.15
        return Case(f"{name}{suffix}: {done}" + ("" if joints else " (no joints given)")
                    + (" (main.py convert)" if cli else ""), (suffix, data, joints, cli))

    def check(self, case: Case) -> None:
        from robot.errors import MotionFileError
        from robot.formats.motion_exchange import format_ros2_yaml
        from robot.formats.motion_io import load_motion, save_motion

        suffix, data, joints, cli = case.payload
        path = self.folder / f"damaged{suffix}"
        path.write_bytes(data)
        if cli:
            run_main(["convert", str(path), str(self.folder / "converted.csv")], [str(path)], self)
            return
        try:
            motion = load_motion(path, self.robot.joint_names if joints else None, self.robot)
        except Hang:
            raise
        except Exception as exc:
            refusal(exc, (MotionFileError,), [str(path)], "file")
            self.count("refused")
            return
        check_keyframes(motion)
        again = self.folder / "again.json"
        try:
            save_motion(motion, again)
            format_ros2_yaml(motion)
            load_motion(again, motion.joint_names)
        except Hang:
            raise
        except Exception as exc:
            raise Failed(f"read, but not written and read again: {unexpected(exc)}") from None
        if joints:
            self.play(motion, path)
        self.count("read, written again" + (", opened and played" if joints else ""))

    def play(self, motion, path: Path) -> None:
        editor = self.editor
        editor.open_loaded(path, motion)
        for t in np.linspace(0.0, max(motion.duration_s, 0.1), 5):
            editor.cursor_s = float(t)
        now = time.monotonic()
        editor.cursor_s = 0.0
        editor.play(now)
        for k in range(1, 8):
            editor.tick(now + 0.1 * k * max(motion.duration_s, 0.1))
        editor.pause()
        check_document(editor, "opened in the editor: ")
        self.spy.check()

    def teardown(self) -> None:
        self.editor.close()


def check_keyframes(motion) -> None:
    from robot.formats.file_fields import MAX_ANGLE_RAD, MAX_TIME_S

    times = np.array([key.time_s for key in motion.keyframes])
    if len(times) and (not np.all(np.isfinite(times)) or times.min() < 0 or times.max() > MAX_TIME_S
                       or np.any(np.diff(times) < 0)):
        raise Failed(f"read with keyframe times {show_value(times)}")
    for k, key in enumerate(motion.keyframes):
        if not np.all(np.isfinite(key.posture)) or np.max(np.abs(key.posture), initial=0) > MAX_ANGLE_RAD:
            raise Failed(f"read with keyframes[{k}].posture {show_value(key.posture)}")
    for name in ("duration_s", "speed"):
        if not math.isfinite(getattr(motion, name)):
            raise Failed(f"read with {name} {getattr(motion, name)!r}")
    for t in np.linspace(0.0, max(motion.duration_s, 0.0), 7):
        sample = motion.sample(float(t))
        if not np.all(np.isfinite(sample)):
            raise Failed(f"read, but its posture at {t:g} s is {show_value(sample)}")


class CpgFiles(HostileClass):
    name = "cpg_files"
    weight = 1.2
    uses_robot = True

    def setup(self) -> None:

        self.open_editor()
        self.sources = [(path.name, path.read_bytes()) for path in sorted((ROOT / "resources" / "motions").glob(
            "*.cpg.json"))]
        self.folder = self.workdir / "cpgs"
        self.folder.mkdir()

    def make(self, rng: random.Random) -> Case:
        name, raw = rng.choice(self.sources)
        pick = rng.random()
        if pick < 0.35:
            data, done = extreme_numbers(raw, rng)
        elif pick < 0.75:
            doc, done = replace_somewhere(json.loads(raw), rng)
            data = json_text(doc)
        else:
            data, done = mutate_bytes(raw, rng)
        return Case(f"{name}: {done}", data)

    def check(self, case: Case) -> None:
        from robot.errors import MotionFileError
        from robot.formats.cpg_file import format_cpg, load_cpg, parse_cpg

        path = self.folder / "damaged.cpg.json"
        path.write_bytes(case.payload)
        try:
            motion = load_cpg(path, self.robot.joint_names)
        except Hang:
            raise
        except Exception as exc:
            refusal(exc, (MotionFileError,), [str(path)], "file")
            self.count("refused")
            return
        try:
            parse_cpg(format_cpg(motion), path, self.robot.joint_names)
        except Hang:
            raise
        except Exception as exc:
            raise Failed(f"read, but not written and read again: {unexpected(exc)}") from None
        editor = self.editor
        editor.open_loaded(path, motion)
        now = time.monotonic()
        editor.play(now)
        for k in range(1, 101):
            editor.tick(now + 0.02 * k)
            posture = editor.posture()
            if not np.all(np.isfinite(posture)):
                raise Failed(f"played, its posture after {0.02 * k:.2f} s is {show_value(posture)}")
        editor.pause()
        check_document(editor, "played: ")
        self.spy.check()
        self.count("read, written again, played 2 s")

    def teardown(self) -> None:
        self.editor.close()


TOML_VALUES = ["nan", "inf", "-inf", "1e308", "-1e308", HUGE_DIGITS, "-0", "0x1F", "1_000", '"x"', "[]", "{}",
               "true", "[1, 2, 3]", "-99999", "1e-320", '"\\ud800"', "9223372036854775807", "0"]
XML_VALUES = ["nan", "inf", "-1e308 1e308", "1e308", "-0", "0x1F", "", "1 2 3 4 5 6 7", "-5 5", "5 -5", "nan nan",
              HUGE_DIGITS, "0 0 0", "1e-320", "a b", "&amp;"]


class RobotFiles(HostileClass):
    name = "robot_files"
    weight = 0.8
    uses_robot = True

    def setup(self) -> None:
        self.spy.install()
        base = ROOT / "resources" / "robots"
        self.robots = sorted(p.name for p in base.iterdir() if (p / "robot.xml").is_file())
        self.texts = {name: {f: (base / name / f).read_bytes() for f in ("robot.xml", "robot.toml")
                             if (base / name / f).is_file()} for name in self.robots}
        self.number = 0

    def make(self, rng: random.Random) -> Case:
        name = rng.choice(self.robots)
        which = rng.choice(list(self.texts[name]))
        raw = self.texts[name][which]
        pick = rng.random()
        if pick < 0.3:
            data, done = extreme_numbers(raw, rng)
        elif pick < 0.65:  # a value replaced: a TOML value after '=', or an XML attribute
            text = raw.decode()
            pattern = r"=\s*([^\n#]+)" if which == "robot.toml" else r'="([^"]*)"'
            spots = list(re.finditer(pattern, text))
            spot = rng.choice(spots)
            value = rng.choice(TOML_VALUES if which == "robot.toml" else XML_VALUES)
            replacement = f"= {value}" if which == "robot.toml" else f'="{value}"'
            data = (text[:spot.start()] + replacement + text[spot.end():]).encode("utf-8", "surrogatepass")
            done = f"{shorten(spot.group(0), 30)} -> {shorten(replacement, 30)} at {spot.start()}"
        else:
            data, done = mutate_bytes(raw, rng)
        cli = rng.random() < 0.2
        return Case(f"{name}/{which}: {done}" + (" (main.py info)" if cli else ""), (name, which, data, cli))

    def check(self, case: Case) -> None:
        from robot.errors import InputError
        from robot.model import load_robot

        name, which, data, cli = case.payload
        self.number += 1
        folder = self.workdir / f"robot{self.number}" / name
        folder.mkdir(parents=True)
        for file, raw in self.texts[name].items():
            (folder / file).write_bytes(data if file == which else raw)
        if cli:
            run_main(["info", str(folder)], [str(folder)], self)
            shutil.rmtree(folder.parent, ignore_errors=True)
            return
        try:
            robot = load_robot(folder)
        except Hang:
            raise
        except Exception as exc:
            refusal(exc, (InputError,), [str(folder / "robot.xml"), str(folder / "robot.toml"), str(folder)],
                    "file")
            self.count("refused")
            shutil.rmtree(folder.parent, ignore_errors=True)
            return
        lower, upper = robot.lower_rad, robot.upper_rad
        if not (np.all(np.isfinite(lower)) and np.all(np.isfinite(upper)) and np.all(lower <= upper)):
            raise Failed(f"loaded with joint limits {show_value(lower)} .. {show_value(upper)}")
        default = robot.default_posture
        if not np.all(np.isfinite(default)) or np.any(default < lower - 1e-9) or np.any(default > upper + 1e-9):
            raise Failed(f"loaded with the default posture {show_value(default)} outside its limits")
        self.command(robot)
        self.count("loaded, commanded")
        shutil.rmtree(folder.parent, ignore_errors=True)

    def command(self, robot) -> None:
        from app.core.editor import Editor

        editor = Editor(robot)
        try:
            editor.connect("model")
            editor.set_posture(np.full(robot.n_joints, 50.0))
            editor.set_posture(np.full(robot.n_joints, -50.0))
            editor.cursor_s = 0.5
            check_document(editor, "loaded, in the editor: ")
        finally:
            editor.close()
        self.spy.check()


class SessionLogs(HostileClass):
    name = "session_logs"
    weight = 1.2

    def setup(self) -> None:
        from robot.model import load_robot

        self.robot = load_robot("vision4g")
        keyframes, cpg = self.workdir / "keyframes.jsonl", self.workdir / "cpg.jsonl"
        self.record(keyframes)
        self.record_cpg(cpg)
        self.sessions = {path.name: path.read_bytes().splitlines(keepends=True) for path in (keyframes, cpg)}
        self.folder = self.workdir / "sessions"
        self.folder.mkdir()

    def record(self, path: Path) -> None:
        from app.core.editor import Editor
        from app.core.session_log import SessionRecorder

        editor = Editor(self.robot)
        recorder = SessionRecorder(path, editor)
        editor.open(ROOT / "resources" / "motions" / "kick.json")
        editor.cursor_s = 0.5
        editor.touch({"bodyFront": 0.6})
        editor.pedal_down()
        editor.set_joint("RshoulderPitch", 0.4)
        editor.pedal_up()
        editor.touch({"headFront": 0.7, "bodyFront": 0.2})
        editor.cursor_s = 1.0
        editor.add_keyframe()
        editor.set_joint("neck", -0.3)
        editor.touch({"bodyFront": 0.6})
        editor.remember()
        editor.undo()
        editor.set_speed(1.5)
        recorder.close()
        editor.close()

    def record_cpg(self, path: Path) -> None:
        """A CPG played and touched (long, medium and short presses on an arm), a field set."""
        from app.core.editor import Editor
        from app.core.session_log import SessionRecorder

        clock = [50.0]
        editor = Editor(self.robot, clock=lambda: clock[0])
        editor.open(ROOT / "resources" / "motions" / "crawl.cpg.json")
        recorder = SessionRecorder(path, editor)
        editor.play()

        def run(seconds: float) -> None:
            for _ in range(round(seconds / 0.02)):
                clock[0] += 0.02
                editor.tick()

        run(0.5)
        arm = [self.robot.sensor_index["RarmFront"]]
        for fraction in (0.6, 0.25, 0.04):
            editor.press(arm)
            run(fraction * editor.motion.period_s)
            editor.release(sensors=arm)
            run(0.4 * editor.motion.period_s)
        editor.set_oscillator("neck", offset=0.1)
        editor.pause()
        recorder.close()
        editor.close()

    def make(self, rng: random.Random) -> Case:
        name = rng.choice(sorted(self.sessions))
        lines = list(self.sessions[name])
        kind = rng.choice(["field", "field", "field", "bytes", "line", "cut"])
        k = rng.randrange(len(lines))
        if kind == "field":
            doc, done = replace_somewhere(json.loads(lines[k]), rng)
            lines[k] = json_text(doc) + b"\n"
            done = f"line {k + 1}: {done}"
        elif kind == "bytes":
            lines[k], done = mutate_bytes(lines[k], rng)
            done = f"line {k + 1}: {done}"
        elif kind == "line":
            j = rng.randrange(len(lines))
            action = rng.choice(["deleted", "doubled", "swapped"])
            if action == "deleted":
                del lines[k]
            elif action == "doubled":
                lines.insert(k, lines[k])
            else:
                lines[k], lines[j] = lines[j], lines[k]
            done = f"line {k + 1} {action}" + (f" with {j + 1}" if action == "swapped" else "")
        else:
            data = b"".join(lines)
            at = rng.randrange(len(data))
            return Case(f"{name}: cut at byte {at}", (data[:at], rng.random() < 0.3))
        return Case(f"{name}: {done}", (b"".join(lines), rng.random() < 0.3))

    def check(self, case: Case) -> None:
        from app.core.session_log import Replayer, read_session, robot_name
        from robot.errors import InputError

        data, through_cli = case.payload
        path = self.folder / "damaged.jsonl"
        path.write_bytes(data)
        if through_cli:
            run_main(["replay", str(path), "--headless"], [str(path)], self)
            return
        try:
            events = read_session(path)
            robot_name(events[0]["robot"], path, "line 1: robot")
            replayer = Replayer(events, self.robot, path)
            try:
                result = replayer.run()
            finally:
                replayer.close()
                replayer.editor.close()
        except Hang:
            raise
        except Exception as exc:
            refusal(exc, (InputError,), [str(path)], "file")
            self.count("refused")
            return
        check_document(replayer.editor, "replayed: ")
        if not all(np.all(np.isfinite(e.delta)) and np.all(np.isfinite(e.context)) for e in result.examples):
            raise Failed("replayed, an example taught holds a number that is not finite")
        self.count("replayed, " + ("matching" if result.matches_recording else "differing"))


class MeaningDbs(HostileClass):
    name = "meaning_dbs"
    weight = 1.5
    VARIANTS = ("small", "small", "packed", "wal", "wal_reader", "wal_reader")

    def setup(self) -> None:
        self.folder = self.workdir / "dbs"
        self.folder.mkdir()
        self.rng = np.random.default_rng(1)
        self.bases: dict[str, tuple[dict[str, bytes], dict[int, tuple[str, np.ndarray, np.ndarray]]]] = {}
        self.bases["small"] = self.build("small", {"ana": 20, "ben": 20, "cy": 20})
        self.bases["packed"] = self.build("packed", {"ana": 1100, "ben": 20}, pack=True)
        self.bases["wal"] = self.build("wal", {"ana": 20, "ben": 20, "cy": 20}, open_with={"ana": 6, "cy": 6})
        self.bases["wal_reader"] = self.build("wal_reader", {"ana": 20, "ben": 20, "cy": 20},
                                              open_with={"ana": 6, "cy": 6}, reader=True)
        self.page = 4096
        self.number = 0
        from interpret.store import MeaningStore

        self.exports = {}  # ana's meanings exported, to be imported damaged
        folder = self.workdir / "exports"
        folder.mkdir()
        (folder / "small.sqlite").write_bytes(self.bases["small"][0]["small.sqlite"])
        with MeaningStore(folder / "small.sqlite") as store:
            for suffix in (".json", ".csv"):
                store.export_user("ana", folder / f"ana{suffix}")
                self.exports[suffix] = (folder / f"ana{suffix}").read_bytes()

    def build(self, name: str, users: dict[str, int], pack: bool = False, open_with: dict[str, int] | None = None,
              reader: bool = False):
        """({file name: bytes} of a database of acknowledged examples, the examples by row id).
        ``open_with``: more taught into it while it stays open, its files copied then, as a crash
        leaves them; with ``reader`` another connection holds an old snapshot meanwhile, so the
        last examples are in the write-ahead log alone (no checkpoint copies them into the file)."""
        from interpret.store import Example, MeaningStore

        path = self.workdir / f"{name}.sqlite"
        acknowledged = {}

        def teach(store, counts):
            for user, count in counts.items():
                for _ in range(count):
                    touch = np.zeros(138)
                    touch[self.rng.choice(138, 3, replace=False)] = self.rng.uniform(0.1, 1.0, 3)
                    example = Example(touch, self.rng.uniform(-1, 1, 24), self.rng.uniform(-0.5, 0.5, 22),
                                      "vision4g", "kick", float(len(acknowledged)))
                    acknowledged[store.add_example(user, example)] = (user, touch, example.delta)

        with MeaningStore(path) as store:
            store.register_robot("vision4g", [f"j{k}" for k in range(22)], [f"s{k}" for k in range(138)])
            teach(store, users)
            if pack:
                store.arrays("ana", "vision4g")  # the loader writes ana's pack
        files = {path.name: path.read_bytes()}
        if open_with:
            import sqlite3

            store = MeaningStore(path)
            snapshot = sqlite3.connect(path)
            if reader:
                snapshot.execute("BEGIN")
                snapshot.execute("SELECT count(*) FROM examples").fetchall()
            teach(store, open_with)
            files = {p.name: p.read_bytes() for p in (path, Path(f"{path}-wal")) if p.exists()}
            snapshot.close()
            store.close()
        return files, acknowledged

    def make(self, rng: random.Random) -> Case:
        if rng.random() < 0.15:
            return self.make_import(rng)
        variant = rng.choice(self.VARIANTS)
        files, _ = self.bases[variant]
        which = rng.choice(sorted(files)) if variant.startswith("wal") and rng.random() < 0.7 else sorted(files)[0]
        data = bytearray(files[which])
        page = self.page if not which.endswith("-wal") else self.page + 24
        pages = max(1, len(data) // page)
        kind = rng.choice(["flip", "flip", "flip_page", "zero_page", "swap_pages", "cut", "cut_page", "garbage",
                           "header"])
        if kind == "flip":
            spots = [rng.randrange(len(data)) for _ in range(rng.randint(1, 16))]
            for at in spots:
                data[at] ^= rng.randint(1, 255)
            done = f"{len(spots)} bytes flipped at {spots[:4]}..."
        elif kind == "flip_page":
            k = rng.randrange(pages)
            spots = [k * page + rng.randrange(page) for _ in range(rng.randint(1, 4))]
            for at in spots:
                if at < len(data):
                    data[at] ^= rng.randint(1, 255)
            done = f"page {k + 1}: bytes {spots} flipped"
        elif kind == "zero_page":
            k = rng.randrange(pages)
            data[k * page:(k + 1) * page] = bytes(len(data[k * page:(k + 1) * page]))
            done = f"page {k + 1} zeroed"
        elif kind == "swap_pages" and pages > 1:
            a, b = rng.sample(range(pages), 2)
            pa, pb = bytes(data[a * page:(a + 1) * page]), bytes(data[b * page:(b + 1) * page])
            data[a * page:(a + 1) * page], data[b * page:(b + 1) * page] = pb, pa
            done = f"pages {a + 1} and {b + 1} swapped"
        elif kind in ("cut", "swap_pages"):
            at = rng.randrange(len(data))
            del data[at:]
            done = f"cut at byte {at}"
        elif kind == "cut_page":
            at = rng.randrange(1, pages + 1) * page
            del data[at:]
            done = f"cut at page {at // page + 1}"
        elif kind == "garbage":
            extra = rng.randbytes(rng.randint(1, 3 * page))
            data += extra
            done = f"{len(extra)} bytes of garbage appended"
        else:
            at = rng.randrange(100 if not which.endswith("-wal") else 32)
            data[at] ^= rng.randint(1, 255)
            done = f"header byte {at} flipped"
        damaged = dict(files, **{which: bytes(data)})
        cut_log = which.endswith("-wal") and done.startswith("cut")
        return Case(f"{variant} {which}: {done}", (variant, damaged, rng.random() < 0.5, cut_log))

    def make_import(self, rng: random.Random) -> Case:
        suffix = rng.choice(sorted(self.exports))
        raw = self.exports[suffix]
        pick = rng.random()
        if pick < 0.3:
            data, done = extreme_numbers(raw, rng)
        elif suffix == ".json" and pick < 0.65:
            doc, done = replace_somewhere(json.loads(raw), rng)
            data = json_text(doc)
        else:
            data, done = mutate_bytes(raw, rng)
        return Case(f"import ana{suffix}: {done}", ("import", suffix, data))

    def check_import(self, suffix: str, data: bytes) -> None:
        """A damaged meanings file imported: refused naming it and nothing added, or added whole."""
        from interpret.store import MeaningStore, MeaningStoreError

        self.number += 1
        folder = self.folder / str(self.number)
        folder.mkdir()
        files, acknowledged = self.bases["small"]
        for file, raw in files.items():
            (folder / file).write_bytes(raw)
        source = folder / f"import{suffix}"
        source.write_bytes(data)
        with MeaningStore(folder / "small.sqlite") as store:
            try:
                _, count = store.import_user(source, "imported")
            except Hang:
                raise
            except Exception as exc:
                refusal(exc, (MeaningStoreError,), [str(source)], "file")
                if "imported" in store.users() and store.count("imported"):
                    raise Failed(f"refused, but {store.count('imported')} of its meanings were added") from None
                self.count("import refused, nothing added")
            else:
                found = store.examples("imported")
                if len(found) != count or store.last_skipped:
                    raise Failed(f"imported {count}, but {len(found)} read back ({len(store.last_skipped)} skipped)")
                self.count("import added whole")
            found, _ = self.read(store)
            self.compare(found, acknowledged, "after an import")
        shutil.rmtree(folder, ignore_errors=True)

    def check(self, case: Case) -> None:
        from interpret.store import MeaningStore, MeaningStoreError

        if case.payload[0] == "import":
            self.check_import(*case.payload[1:])
            return
        variant, files, plain, cut_log = case.payload
        self.number += 1
        folder = self.folder / str(self.number)
        folder.mkdir()
        for file, data in files.items():
            (folder / file).write_bytes(data)
        path = folder / f"{variant}.sqlite"
        digests = {name: hashlib.sha256(data).hexdigest() for name, data in files.items()}
        problem = None
        try:
            if plain:
                store = MeaningStore(path)
            else:
                store, problem = MeaningStore.open_or_memory(path)
        except Hang:
            raise
        except Exception as exc:
            refusal(exc, (MeaningStoreError,), [str(path)], "file")
            self.kept_or_unchanged(folder, digests, None)
            self.count("refused")
            return
        try:
            if problem is not None:
                refusal(problem, (MeaningStoreError,), [str(path)], "file")
            found, reported = self.read(store)
            if problem is None and not reported:
                self.compare(found, self.bases[variant][1], "opened without a word",
                             " (its log cut short while a reader held the checkpoint back: nothing in the files tells "
                             "this from a crash before it was taught)" if cut_log else "")
            if problem is not None:
                self.kept_or_unchanged(folder, digests, problem)
            from interpret.store import Example
            store.add_example("ana", Example(np.eye(138)[0], np.zeros(24), np.full(22, 0.1), "vision4g"))
            if problem is None and reported:  # a sound file with rows it cannot read: they stay as they were
                self.skipped_rows_kept(store, reported)
            self.count("recovered, reported" if problem is not None else "rows skipped, reported" if reported
                       else "opened, every example intact")
        except MeaningStoreError as exc:
            refusal(exc, (MeaningStoreError,), [str(path)], "file")
            self.count("refused when read")
        finally:
            with contextlib.suppress(Exception):
                store.close()
        shutil.rmtree(folder, ignore_errors=True)

    def read(self, store) -> tuple[dict[int, tuple[str, np.ndarray, np.ndarray]], set[int]]:
        """The examples as ``examples()`` and the editor's loader (``arrays``) read them; the rows
        reported skipped.  The loader's rows must be the same as examples()'."""
        found, reported = {}, set()
        for user in store.users():
            mine = {}
            for example in store.examples(user):
                mine[example.id] = (user, example.touch, example.delta)
            reported |= {row.id for row in store.last_skipped}
            arrays = store.arrays(user, "vision4g")
            reported |= {row.id for row in arrays.skipped}
            for k, row in enumerate(arrays.ids.tolist()):
                if row in mine and ((arrays.touch[k].shape == mine[row][1].shape
                                    and not np.allclose(arrays.touch[k], mine[row][1]))
                                    or (arrays.delta[k].shape == mine[row][2].shape
                                    and not np.allclose(arrays.delta[k], mine[row][2]))):
                    raise Failed(f"the loader and examples() read row {row} of {user} differently")
            found.update(mine)
        return found, reported

    def compare(self, found, acknowledged, how: str, why: str = "") -> None:
        for row, (user, touch, delta) in acknowledged.items():
            got = found.get(row)
            if got is None:
                raise Failed(f"{how}, example {row} of {user} is lost{why}")
            if got[0] != user:
                raise Failed(f"{how}, example {row} is {got[0]!r}'s, not {user!r}'s")
            if got[1].shape != touch.shape or not np.allclose(got[1], touch) or got[2].shape != delta.shape \
                    or not np.allclose(got[2], delta):
                raise Failed(f"{how}, example {row} of {user} changed")

    def skipped_rows_kept(self, store, skipped: set[int]) -> None:
        """The rows reported unreadable are still in the file, as they were: nothing wrote over them."""
        with store._sql("checking") as db:
            there = {row[0] for row in db.execute(f"SELECT id FROM examples WHERE id IN "
                                                  f"({', '.join(map(str, sorted(skipped)))})")}
        if there != skipped:
            raise Failed(f"rows reported unreadable were removed: {sorted(skipped - there)[:5]}")

    def kept_or_unchanged(self, folder: Path, digests: dict[str, str], problem) -> None:
        """Each damaged file is where it was, unchanged, or kept beside unchanged (and named)."""
        present = {p.name: hashlib.sha256(p.read_bytes()).hexdigest() for p in folder.iterdir() if p.is_file()}
        for name, digest in digests.items():
            if present.get(name) == digest:
                continue
            kept = [other for other, d in present.items() if d == digest and other != name]
            if not kept:
                raise Failed(f"the damaged {name} was written over and not kept")
            if problem is not None and not any(k.split("-wal")[0] in str(problem) for k in kept):
                raise Failed(f"the damaged {name} is kept as {kept[0]}, which the report does not name")


# -- a full disk ------------------------------------------------------------------------------

class FullDisk(HostileClass):
    name = "full_disk"
    weight = 0.6
    DISK_BYTES = 256 * 1024  # the meaning database (WAL, its index) and the saved files take about 150 KiB
    OPERATIONS = ("motion", "big_motion", "cpg", "editor_save", "session_log", "teach", "export", "webots",
                  "dev_full")

    def setup(self) -> None:
        from interpret.store import Example, MeaningStore
        from robot.formats.cpg_file import load_cpg, save_cpg
        from robot.formats.motion_io import load_motion, save_motion
        from robot.model import load_robot

        self.robot = load_robot("vision4g")
        self.disk = self.workdir / "disk"
        self.disk.mkdir()
        self.mounted = False
        if os.geteuid() == 0:
            done = subprocess.run(["mount", "-t", "tmpfs", "-o", f"size={self.DISK_BYTES // 1024}k", "tmpfs",
                                   str(self.disk)], capture_output=True)
            self.mounted = done.returncode == 0
        self.how = "a 256 KiB tmpfs" if self.mounted else "a file size limit (RLIMIT_FSIZE)"
        signal.signal(signal.SIGXFSZ, signal.SIG_IGN)
        self.kick = load_motion(ROOT / "resources" / "motions" / "kick.json", self.robot.joint_names)
        self.walk = load_motion(ROOT / "resources" / "motions" / "walk.json", self.robot.joint_names)
        self.cpg = load_cpg(ROOT / "resources" / "motions" / "walk.cpg.json", self.robot.joint_names)
        self.saved_motion = self.disk / "saved.json"
        save_motion(self.kick, self.saved_motion)
        self.saved_cpg = self.disk / "saved.cpg.json"
        save_cpg(self.cpg, self.saved_cpg)
        self.saved_bytes = {p: p.read_bytes() for p in (self.saved_motion, self.saved_cpg)}
        self.store_path = self.disk / "meanings.sqlite"
        self.acknowledged: list[int] = []
        rng = np.random.default_rng(2)
        self.store = MeaningStore(self.store_path)
        for _ in range(5):
            touch = np.zeros(138)
            touch[rng.choice(138, 2, replace=False)] = 0.5
            self.acknowledged.append(self.store.add_example(
                "ana", Example(touch, rng.uniform(-1, 1, 24), rng.uniform(-0.3, 0.3, 22), "vision4g")))
        self.filler = self.disk / "filler"

    def free_bytes(self) -> int:
        if not self.mounted:
            return 10**9
        info = os.statvfs(self.disk)
        return info.f_bavail * info.f_frsize

    def fill(self, leave: int) -> None:
        """Fill the disk to leave about ``leave`` bytes free (or, without tmpfs, limit file sizes to it)."""
        self.filler.unlink(missing_ok=True)
        if not self.mounted:
            resource.setrlimit(resource.RLIMIT_FSIZE, (max(leave, 1), resource.RLIM_INFINITY))
            return
        size = max(0, self.free_bytes() - leave)
        with open(self.filler, "wb") as f, contextlib.suppress(OSError):
            f.write(b"\0" * size)

    def free(self) -> None:
        if not self.mounted:
            resource.setrlimit(resource.RLIMIT_FSIZE, (resource.RLIM_INFINITY, resource.RLIM_INFINITY))
        self.filler.unlink(missing_ok=True)

    def make(self, rng: random.Random) -> Case:
        op = rng.choice(self.OPERATIONS)
        leave = rng.choice([0, 0, rng.randint(0, 512), rng.randint(0, 4096), rng.randint(0, 24_000)])
        return Case(f"{op} with {leave} bytes free ({self.how})", (op, leave, rng.random()))

    def check(self, case: Case) -> None:
        from interpret.store import Example, MeaningStoreError
        from robot.errors import MotionFileError
        from robot.formats.cpg_file import save_cpg
        from robot.formats.motion_io import load_motion, save_motion

        op, leave, r = case.payload
        target = {"motion": self.saved_motion, "big_motion": self.saved_motion, "cpg": self.saved_cpg,
                  "editor_save": self.disk / "edited.json", "session_log": self.disk / "session.jsonl",
                  "teach": self.store_path, "export": self.disk / "export.json",
                  "webots": self.disk / "saved.motion", "dev_full": Path("/dev/full")}[op]
        names = [str(target), target.name]
        self.fill(leave)
        acknowledged_now: list[int] = []
        try:
            try:
                if op in ("motion", "big_motion"):
                    save_motion(self.walk if op == "big_motion" else self.kick, target)
                elif op in ("webots", "dev_full"):  # /dev/full: a device whose every write fails, disk full
                    save_motion(self.walk, target)
                elif op == "cpg":
                    save_cpg(self.cpg, target)
                elif op == "editor_save":
                    self.editor_save(target, names)
                elif op == "session_log":
                    self.session_log(target)
                elif op == "teach":
                    rng = np.random.default_rng(int(r * 1e6))
                    for _ in range(3):
                        touch = np.zeros(138)
                        touch[rng.integers(138)] = 0.7
                        acknowledged_now.append(self.store.add_example(
                            "ana", Example(touch, np.zeros(24), rng.uniform(-0.3, 0.3, 22), "vision4g")))
                elif op == "export":
                    self.store.export_user("ana", target)
            except Hang:
                raise
            except Exception as exc:
                refusal(exc, (MotionFileError, MeaningStoreError, OSError, ValueError), names, "file")
                self.count("refused, naming the file")
            else:
                self.count("done" if op not in ("editor_save", "session_log") else "done or told")
        finally:
            self.free()
        self.acknowledged += acknowledged_now  # a meaning refused stays pending (and in the journal): not acknowledged
        for path, raw in self.saved_bytes.items():
            if path.read_bytes() != raw:
                if path == self.saved_motion and op in ("motion", "big_motion") and self._is(path, op):
                    self.saved_bytes[path] = path.read_bytes()  # written whole: the new content
                    continue
                raise Failed(f"{path.name}, saved before, now differs ({len(path.read_bytes())} bytes)")
        load_motion(self.saved_motion, self.robot.joint_names)
        self.check_store()
        leftovers = [p.name for p in self.disk.iterdir() if p.name.endswith(".tmp")]
        if leftovers:
            raise Failed(f"temporary files left behind: {leftovers}")

    def _is(self, path: Path, op: str) -> bool:
        from robot.formats.motion_io import format_json

        return path.read_bytes() == format_json(self.walk if op == "big_motion" else self.kick).encode()

    def editor_save(self, target: Path, names: list[str]) -> None:
        from app.core.editor import Editor

        editor = Editor(self.robot)
        try:
            editor.open(ROOT / "resources" / "motions" / "walk.json")
            editor.set_joint("neck", 0.3)
            try:
                editor.save(target)
            except (OSError, ValueError) as exc:
                refusal(exc, (OSError, ValueError), names, "file")
                if not editor.dirty:
                    raise Failed("the save failed, but the editor says the work is saved") from None
        finally:
            editor.close()

    def session_log(self, target: Path) -> None:
        from app.core.editor import Editor
        from app.core.session_log import SessionRecorder, read_session
        from robot.errors import InputError

        target.unlink(missing_ok=True)
        editor = Editor(self.robot)
        told: list[str] = []
        try:
            recorder = SessionRecorder(target, editor, on_failure=told.append)
            for k in range(30):
                editor.set_joint("neck", 0.01 * k)
            recorder.close()
        finally:
            editor.close()
        if recorder.failed and not told:
            raise Failed("the session log failed without telling")
        if told and str(target) not in told[0]:
            raise Failed(f"the session log's failure names no file: {told[0]}")
        self.free()
        try:
            read_session(target)
        except InputError as exc:
            if target.stat().st_size > 0:
                raise Failed(f"the session log written before the disk was full does not read: {exc}") from None

    def check_store(self) -> None:
        from interpret.store import MeaningStore

        with MeaningStore.read_copy(self.store_path) as copy:
            ids = {e.id for e in copy.examples("ana")}
        lost = [row for row in self.acknowledged if row not in ids]
        if lost:
            raise Failed(f"acknowledged meanings lost from the database: {lost[:5]}")

    def reset(self) -> None:
        self.free()

    def teardown(self) -> None:
        self.free()
        with contextlib.suppress(Exception):
            self.store.close()
        if self.mounted:
            subprocess.run(["umount", str(self.disk)], capture_output=True)


CLASSES: dict[str, type[HostileClass]] = {cls.name: cls for cls in (
    ServerBytes, ServerCommands, ServerClients, EditorApi, MotionFiles, CpgFiles, RobotFiles, SessionLogs,
    MeaningDbs, FullDisk)}


# -- running: a child process per class -----------------------------------------------------------

def inputs_of(name: str, count: int) -> int:
    return max(1, round(count * CLASSES[name].weight))


def worker(args: argparse.Namespace) -> int:
    """Run inputs ``--start`` .. of class ``--worker``, reporting each to ``--report`` (JSON lines)."""
    report = open(args.report, "a", buffering=1, encoding="utf-8")  # noqa: SIM115 - the whole run

    def emit(**fields) -> None:
        report.write(json.dumps(fields) + "\n")
        report.flush()

    def on_alarm(signum, frame):
        raise Hang

    signal.signal(signal.SIGALRM, on_alarm)
    workdir = Path(args.workdir)
    os.chdir(workdir)
    for variable, folder in (("XDG_DATA_HOME", "data-home"), ("HOME", "home"), ("TMPDIR", "tmp")):
        (workdir / folder).mkdir(exist_ok=True)  # runs, journals, temporary files of this run stay in it
        os.environ[variable] = str(workdir / folder)
    tempfile.tempdir = None
    hostile = CLASSES[args.worker](workdir, args.timeout)
    try:
        hostile.setup()
    except Exception as exc:
        emit(setup_error=f"{type(exc).__name__}: {exc}", trace=traceback.format_exc()[-1500:])
        return 1
    emit(ready=True, how=getattr(hostile, "how", ""))
    total = inputs_of(args.worker, args.count)
    for index in range(args.start, total):
        rng = random.Random(f"{args.seed}/{args.worker}/{index}")
        case = hostile.make(rng)
        emit(start=index, label=shorten(case.label))
        started = time.monotonic()
        signal.setitimer(signal.ITIMER_REAL, args.timeout)
        why = ""
        try:
            hostile.check(case)
        except Hang:
            why = f"no result within {args.timeout:g} s (hang)"
        except Failed as exc:
            why = str(exc)
        except Exception as exc:
            why = unexpected(exc)
        finally:
            signal.setitimer(signal.ITIMER_REAL, 0)
        emit(done=index, ok=not why, why=why, seconds=round(time.monotonic() - started, 3))
        if why:
            signal.setitimer(signal.ITIMER_REAL, args.timeout)
            try:
                hostile.reset()
            except (Exception, Hang):
                pass
            finally:
                signal.setitimer(signal.ITIMER_REAL, 0)
    try:
        hostile.teardown()
    except Exception:
        emit(teardown_error=traceback.format_exc()[-600:])
    stats = dict(hostile.stats)
    if hostile.uses_robot:
        stats["robot commands checked"] = hostile.spy.commands
    emit(finished=True, stats=stats)
    report.close()
    os._exit(0)  # threads of the code under test (a server, a file worker) are not waited for


@dataclasses.dataclass
class Outcome:
    name: str
    tried: int = 0
    survived: int = 0
    seconds: float = 0.0
    failures: list[tuple[str, str]] = dataclasses.field(default_factory=list)
    note: str = ""
    stats: dict[str, int] = dataclasses.field(default_factory=dict)


def run_class(name: str, args: argparse.Namespace, workdir: Path) -> Outcome:
    outcome = Outcome(name)
    total = inputs_of(name, args.count)
    folder = workdir / name
    folder.mkdir()
    report = folder / "report.jsonl"
    log = folder / "child.log"
    start, began = 0, time.monotonic()
    hard_s = args.timeout * 2 + 10
    while start < total:
        offset = report.stat().st_size if report.exists() else 0
        with open(log, "ab") as log_file:
            child = subprocess.Popen([sys.executable, __file__, "--worker", name, "--seed", str(args.seed),
                                      "--count", str(args.count), "--start", str(start), "--timeout",
                                      str(args.timeout), "--report", str(report), "--workdir", str(folder)],
                                     stdout=log_file, stderr=log_file, start_new_session=True)
        current: tuple[int, str, float] | None = None
        last_index = start - 1
        setup_began = time.monotonic()
        ready = False
        killed = ""
        while True:
            lines = []
            if report.exists():
                with open(report, encoding="utf-8") as f:
                    f.seek(offset)
                    chunk = f.read()
                complete = chunk[:chunk.rfind("\n") + 1]
                offset += len(complete.encode("utf-8"))
                lines = [json.loads(line) for line in complete.splitlines() if line.strip()]
            for event in lines:
                if "setup_error" in event:
                    outcome.note = f"setup failed: {event['setup_error']}"
                    print(event.get("trace", ""), file=sys.stderr)
                elif event.get("ready"):
                    ready = True
                    outcome.note = outcome.note or (f"saves onto {event['how']}" if event.get("how") else "")
                elif event.get("finished"):
                    for key, value in event.get("stats", {}).items():
                        outcome.stats[key] = outcome.stats.get(key, 0) + value
                elif "start" in event:
                    current = (event["start"], event["label"], time.monotonic())
                elif "done" in event:
                    outcome.tried += 1
                    if event["ok"]:
                        outcome.survived += 1
                    else:
                        outcome.failures.append((current[1] if current else "?", event["why"]))
                    last_index = event["done"]
                    current = None
            if child.poll() is not None and not lines:
                break
            now = time.monotonic()
            if current is not None and now - current[2] > hard_s:
                killed = f"held its process {hard_s:g} s: killed"
            elif not ready and now - setup_began > 120:
                killed = "the class's setup took more than 120 s: killed"
            if killed:
                with contextlib.suppress(ProcessLookupError):
                    os.killpg(child.pid, signal.SIGKILL)
                child.wait()
                break
            time.sleep(0.05)
        if outcome.note.startswith("setup failed") or (not ready and not killed):
            if not outcome.note:
                outcome.note = f"the child exited {child.returncode} before it was ready: " + tail(log)
            break
        if not ready:
            outcome.note = killed
            break
        if current is not None:  # it died or was killed on this input
            code = child.returncode
            why = killed or (f"the process died (signal {-code}: {signal.Signals(-code).name})" if code and code < 0
                             else f"the process exited {code}: {tail(log)}")
            outcome.tried += 1
            outcome.failures.append((current[1], why))
            last_index = current[0]
        start = last_index + 1
        if child.returncode not in (0, None) and current is None and start < total:
            outcome.note = f"the child exited {child.returncode} between inputs: {tail(log)}"
            break
    outcome.seconds = time.monotonic() - began
    return outcome


def tail(path: Path, n: int = 3) -> str:
    try:
        text = path.read_text(errors="replace")
    except OSError:
        return ""
    return last_lines(text, n)


def print_table(outcomes: list[Outcome], args: argparse.Namespace, seconds: float) -> None:
    print(f"hostile input, seed {args.seed}, --count {args.count}, --timeout {args.timeout:g} s "
          f"({seconds:.0f} s in all)")
    print(f"{'class':18s} {'tried':>6s} {'survived':>9s} {'failed':>7s} {'seconds':>8s}")
    for o in outcomes:
        print(f"{o.name:18s} {o.tried:6d} {o.survived:9d} {o.tried - o.survived:7d} {o.seconds:8.1f}"
              + (f"   {o.note}" if o.note else ""))
    print(f"{'all':18s} {sum(o.tried for o in outcomes):6d} {sum(o.survived for o in outcomes):9d} "
          f"{sum(o.tried - o.survived for o in outcomes):7d}")
    print("\nhow the inputs that survived ended:")
    for o in outcomes:
        if o.stats:
            print(f"  {o.name}: " + ", ".join(f"{key} {value}" for key, value in o.stats.items()))
    failures = [(o.name, label, why) for o in outcomes for label, why in o.failures]
    if failures:
        print("\nfailures:")
        for name, label, why in failures:
            print(f"  {name}: {label} -> {why}")


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--count", type=int, default=DEFAULT_COUNT,
                        help="inputs per class, scaled by the class's weight (default %(default)s)")
    parser.add_argument("--seed", type=int, help="random seed (default: a new one, printed)")
    parser.add_argument("--only", help="comma-separated classes: " + ", ".join(CLASSES))
    parser.add_argument("--timeout", type=float, default=DEFAULT_TIMEOUT_S,
                        help="seconds each input may take (default %(default)s)")
    parser.add_argument("--json", action="store_true", help="also print one JSON line with the table")
    parser.add_argument("--worker", help=argparse.SUPPRESS)
    parser.add_argument("--start", type=int, default=0, help=argparse.SUPPRESS)
    parser.add_argument("--report", help=argparse.SUPPRESS)
    parser.add_argument("--workdir", help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.worker:
        return worker(args)
    if args.seed is None:
        args.seed = random.SystemRandom().randrange(1, 10**6)
    names = list(CLASSES) if not args.only else [n.strip() for n in args.only.split(",") if n.strip()]
    unknown = [n for n in names if n not in CLASSES]
    if unknown:
        parser.error(f"unknown class {unknown[0]!r}; expected one of {', '.join(CLASSES)}")
    print(f"seed {args.seed}", flush=True)
    workdir = Path(tempfile.mkdtemp(prefix="touchmotion-hostile-"))
    began = time.monotonic()
    outcomes = []
    try:
        for name in names:
            outcome = run_class(name, args, workdir)
            outcomes.append(outcome)
            print(f"  {name}: {outcome.survived}/{outcome.tried} survived in {outcome.seconds:.1f} s"
                  + (f" ({outcome.note})" if outcome.note else ""), flush=True)
    finally:
        for mount in (workdir / "full_disk" / "disk",):
            if os.path.ismount(mount):
                subprocess.run(["umount", "-l", str(mount)], capture_output=True)
        shutil.rmtree(workdir, ignore_errors=True)
    print()
    print_table(outcomes, args, time.monotonic() - began)
    if args.json:
        print(json.dumps({"seed": args.seed, "count": args.count,
                          "classes": [dataclasses.asdict(o) for o in outcomes]}))
    return 0


if __name__ == "__main__":
    sys.exit(main())
