"""Emergency stop and watchdog of the ASCII server (app/server) while other clients run slow or
hostile commands, against the same server idle in the same run; and the throughput of 8 normal
clients with and without a hostile client beside them.  Loopback only.

- stop: ``ZMO STOP`` sent to its ``OK`` received (the OK is sent once the safety layer has held the
  robot), then ``ZMO RESUME``; p50 and p100 over ``--tries`` per load.
- watchdog: the server plays (``L 0 1 -1 &``), the robot's clock stops; the time from then to the
  stop, beyond the watchdog's own ``watchdog_s`` (set to 0.2 s here), p50 and p100.
- throughput: 8 clients each sending ``R JR 0 <angle>;`` and ``D JR 0;`` for ``--seconds``; with a
  hostile client, the share of the rate they keep.  ``spinner`` is a process that only takes a
  core, no client: on a machine of few cores, what the hostile client's own CPU costs the others.
  ``storm``: clients that never authenticate (the server has a token): connect-and-drop, wrong
  tokens, idle squatters, slow loris and megabyte lines, all at once.

The server runs in this process with the model-only robot; the clients run in child processes,
so they do not share its interpreter lock.

    python benchmarks/estop_latency.py            # 100 tries per load
    python benchmarks/estop_latency.py --tries 10 --seconds 2
"""

from __future__ import annotations

import argparse
import dataclasses
import gc
import json
import os
import random
import socket
import subprocess
import sys
import tempfile
import threading
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

WATCHDOG_S = 0.2
LOADS = ("idle", "spinner", "open", "open_huge", "save", "cpg", "frames", "garbage", "storm")
TOKEN = "bench"  # every client but the storm's authenticates
BIG_KEYFRAMES = 10000  # a 7 MB motion file
FRAMES = 500  # S with this many frames of one joint


def _connect(port: int, authenticate: bool = True) -> socket.socket:
    sock = socket.create_connection(("127.0.0.1", port), timeout=120)
    sock.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
    if authenticate:
        answer = _call(sock, bytearray(), f"ZSRV AUTH {TOKEN};".encode())
        assert answer == b"OK;", answer
    return sock


def _reply(sock: socket.socket, buffer: bytearray) -> bytes:
    """The next untagged reply line."""
    while True:
        while b"\n" not in buffer:
            data = sock.recv(65536)
            if not data:
                raise ConnectionError("closed")
            buffer.extend(data)
        end = buffer.index(b"\n")
        line = bytes(buffer[:end])
        del buffer[: end + 1]
        if not (line[:1] == b"&" and line[1:2].isdigit()):
            return line


def _call(sock, buffer, command: bytes) -> bytes:
    sock.sendall(command)
    return _reply(sock, buffer)


# -- the child processes -----------------------------------------------------------------------------

def hostile_main(port: int, load: str, folder: str) -> None:
    """(A child) one hostile client doing ``load`` over and over until killed; ``spinner`` is no
    client, only a process taking a core (the control: what the CPU it takes costs by itself)."""
    while load == "spinner":
        pass
    if load == "storm":
        _storm(port)
    rng = random.Random(1)
    sock, buffer = _connect(port), bytearray()
    big = os.path.join(folder, "big.json")
    if load == "save":
        _call(sock, buffer, f"ZED OPEN {big};".encode())
    frames = " ".join(f"{0.01 * k:.2f} 0.1" for k in range(FRAMES))
    junks = [bytes(rng.randrange(256) for _ in range(rng.randrange(1, 2000))) for _ in range(50)]
    while True:
        if load == "open":
            _call(sock, buffer, f"ZED OPEN {big};".encode())
        elif load == "open_huge":
            _call(sock, buffer, f"ZED OPEN {os.path.join(folder, 'huge.json')};".encode())
        elif load == "save":
            _call(sock, buffer, f"ZED SAVE {os.path.join(folder, 'saved.json')};".encode())
        elif load == "cpg":
            _call(sock, buffer, b"Y SC;")
            _call(sock, buffer, b"S neck 3600 0.1;")
        elif load == "frames":
            _call(sock, buffer, b"ZED NEW;")
            _call(sock, buffer, f"S neck {frames};".encode())
        elif load == "garbage":
            junk = rng.choice(junks)
            with _connect(port) as other:
                other.sendall(junk + b";H;")
            sock.sendall(b"L 0 1 " + b"9" * 400 + b";" + junk.replace(b";", b"") + b";")
            _reply(sock, buffer)
            _reply(sock, buffer)


def _storm(port: int) -> None:
    """Clients that never authenticate, each kind on its threads until killed: connect-and-drop as
    fast as it goes, wrong tokens, 16 that connect and wait, 4 that trickle a byte every 50 ms (slow
    loris) and 2 that send megabyte lines."""
    def forever(attack) -> None:
        while True:
            try:
                with socket.create_connection(("127.0.0.1", port), timeout=30) as sock:
                    attack(sock)
            except OSError:
                time.sleep(0.001)

    def drop(sock) -> None:
        pass

    def wrong_token(sock) -> None:
        sock.sendall(b"ZSRV AUTH wrong;")
        sock.recv(1024)

    def squat(sock) -> None:
        while sock.recv(1024):
            pass

    def trickle(sock) -> None:
        while True:
            sock.sendall(b"R")
            time.sleep(0.05)

    def huge(sock) -> None:
        line = b"9" * (1 << 20)
        while True:
            sock.sendall(line)
    attacks = [drop, wrong_token, *[squat] * 16, *[trickle] * 4, huge, huge]
    threads = [threading.Thread(target=forever, args=(attack,), daemon=True) for attack in attacks]
    for thread in threads:
        thread.start()
    for thread in threads:
        thread.join()


def stopper_main(port: int, tries: int) -> None:
    """(A child) ``tries`` emergency stops; their latencies (s) as JSON."""
    sock, buffer, samples = _connect(port), bytearray(), []
    for _ in range(tries):
        start = time.perf_counter()
        answer = _call(sock, buffer, b"ZMO STOP bench;")
        samples.append(time.perf_counter() - start)
        assert answer == b"OK;", answer
        _call(sock, buffer, b"ZMO RESUME;")
        time.sleep(0.01)
    print(json.dumps(samples))


def normal_main(port: int, clients: int, seconds: float) -> None:
    """(A child) ``clients`` normal clients for ``seconds``: their commands per second as JSON."""
    counts = [0] * clients
    end = time.perf_counter() + seconds

    def run(k: int) -> None:
        sock, buffer, angle = _connect(port), bytearray(), 0.1
        while time.perf_counter() < end:
            angle = -angle
            _call(sock, buffer, f"R JR {k} {angle};".encode())
            _call(sock, buffer, f"D JR {k};".encode())
            counts[k] += 2
        sock.close()
    threads = [threading.Thread(target=run, args=(k,)) for k in range(clients)]
    for thread in threads:
        thread.start()
    for thread in threads:
        thread.join()
    print(json.dumps(sum(counts) / seconds))


def _child(*args: str, timeout_s: float = 600) -> str:
    return subprocess.run([sys.executable, __file__, *args], capture_output=True, text=True, check=True,
                          timeout=timeout_s).stdout


# -- the server side ---------------------------------------------------------------------------------

def _freezable(robot):
    from robot.backend import ModelOnlyBackend

    class Freezable(ModelOnlyBackend):
        """The model-only robot whose clock ``frozen`` stops (a lost link)."""

        frozen: float | None = None

        def latest_state(self):
            state = super().latest_state()
            return state if self.frozen is None else dataclasses.replace(state, time_s=self.frozen)
    return Freezable(robot)


def _files(folder: str, robot) -> None:
    import numpy as np

    from robot.formats.motion_io import save_motion
    from robot.motion import Keyframe, KeyframeMotion

    rng = np.random.default_rng(0)
    keyframes = [Keyframe(0.01 * (k + 1), rng.uniform(-0.1, 0.1, robot.n_joints)) for k in range(BIG_KEYFRAMES)]
    save_motion(KeyframeMotion(list(robot.joint_names), keyframes, robot=robot.name), os.path.join(folder, "big.json"))
    with open(os.path.join(folder, "huge.json"), "wb") as f:
        f.truncate(2 << 30)  # 2 GB, sparse


def _percentiles(samples: list[float]) -> tuple[float, float]:
    ordered = sorted(samples)
    return 1000 * ordered[len(ordered) // 2], 1000 * ordered[-1]


class Hostile:
    def __init__(self, port: int, load: str, folder: str):
        self.load = load
        self.process = None if load == "idle" else subprocess.Popen(
            [sys.executable, __file__, "--hostile", str(port), load, folder],
            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        time.sleep(0.0 if self.process is None else 1.5)  # it is under way (the save opens its file first)

    def __enter__(self):
        return self

    def __exit__(self, *exc) -> None:
        if self.process is not None:
            self.process.kill()
            self.process.wait()


def _watchdog_samples(server, backend, port: int, tries: int) -> list[float]:
    safety = server.editor.robot_session.safety
    samples = []
    with _connect(port) as sock:
        buffer = bytearray()
        for _ in range(tries):
            backend.frozen = None
            _call(sock, buffer, b"ZMO RESUME;")
            _call(sock, buffer, b"L 0 1 -1 &;")
            deadline = time.perf_counter() + 10
            while server.playing.stop_requested is None and time.perf_counter() < deadline:
                time.sleep(0.001)  # the play is under way (it waits for the editor's thread first)
            time.sleep(0.05)
            backend.frozen = backend.latest_state().time_s
            frozen_at = time.perf_counter()
            while not safety.stopped and time.perf_counter() - frozen_at < 10:
                time.sleep(0.0005)
            samples.append(time.perf_counter() - frozen_at - WATCHDOG_S)
            _call(sock, buffer, b"T;")
        backend.frozen = None
        _call(sock, buffer, b"ZMO RESUME;")
    return samples


def main() -> None:
    from app.core.editor import Editor
    from app.server.server import AsciiServer, ServerConfig

    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--tries", type=int, default=100, help="stops and watchdog firings per load (default 100)")
    parser.add_argument("--seconds", type=float, default=5.0, help="of each throughput run (default 5)")
    parser.add_argument("--repeats", type=int, default=1,
                        help="throughput runs per load, the median reported (default 1; a shared machine drifts)")
    parser.add_argument("--loads", default=",".join(LOADS),
                        help=f"the other client's loads, comma separated (default {','.join(LOADS)}; "
                        "idle is always run)")
    parser.add_argument("--only", choices=("stop", "throughput"),
                        help="only the stop and watchdog, or only the throughput")
    args = parser.parse_args()
    loads = ["idle", *(load for load in args.loads.split(",") if load and load != "idle")]
    unknown = set(loads) - set(LOADS)
    if unknown:
        parser.error(f"unknown loads {', '.join(sorted(unknown))}; expected some of {', '.join(LOADS)}")

    editor = Editor("vision4g")
    backend = _freezable(editor.robot)
    editor.robot_session.connect_backend(backend)
    editor.robot_session.safety.watchdog_s = WATCHDOG_S
    server = AsciiServer(editor, ServerConfig(token=TOKEN, max_clients=32), log=lambda text: None)
    gc.freeze()  # as main.py serve does
    _, port = server.start_in_thread()
    print(f"{os.cpu_count()} cores; {args.tries} tries per load; the machine may be shared (figures are noisy)")
    with tempfile.TemporaryDirectory() as folder:
        _files(folder, editor.robot)
        if args.only != "throughput":
            _latencies(server, backend, port, folder, loads, args.tries)
        if args.only != "stop":
            _throughputs(port, folder, loads, args.seconds, args.repeats)
    server.stop_thread()
    editor.calls.adopt()
    editor.close()


def _latencies(server, backend, port: int, folder: str, loads: list[str], tries: int) -> None:
    stop, watch = {}, {}
    for load in loads:
        with Hostile(port, load, folder):
            stop[load] = _percentiles(json.loads(_child("--stopper", str(port), str(tries))))
            watch[load] = _percentiles(_watchdog_samples(server, backend, port, tries))
    print(f"{'another client runs':<22}{'stop p50':>10}{'p100':>9}{'x idle':>8}   "
          f"{'watchdog late p50':>18}{'p100':>9}{'x idle':>8}")
    for load in loads:
        print(f"{load:<22}{stop[load][0]:8.2f}ms{stop[load][1]:7.2f}ms{stop[load][1] / stop['idle'][1]:7.2f}x   "
              f"{watch[load][0]:16.2f}ms{watch[load][1]:7.2f}ms"
              f"{watch[load][1] / max(watch['idle'][1], 1e-3):7.2f}x")


def _throughputs(port: int, folder: str, loads: list[str], seconds: float, repeats: int) -> None:
    print("8 normal clients, commands/s: alone before and after (the machine's load drifts), beside a hostile one"
          + (f"; the median of {repeats} runs" if repeats > 1 else ""))

    def rate() -> float:
        return json.loads(_child("--normal", str(port), "8", str(seconds)))
    after = rate()
    for load in loads[1:]:
        runs = []
        for _ in range(repeats):
            before = after
            with Hostile(port, load, folder):
                beside = rate()
            after = rate()
            runs.append((beside / ((before + after) / 2), before, after, beside))
        kept, before, after, beside = sorted(runs)[len(runs) // 2]
        print(f"  {load:<10} alone {before:6.0f} / {after:6.0f}   beside {beside:6.0f}   kept {100 * kept:5.1f} %"
              + (f"  (runs {', '.join(f'{100 * run[0]:.0f}' for run in runs)} %)" if repeats > 1 else ""))


if __name__ == "__main__":
    if sys.argv[1:2] == ["--hostile"]:
        hostile_main(int(sys.argv[2]), sys.argv[3], sys.argv[4])
    elif sys.argv[1:2] == ["--stopper"]:
        stopper_main(int(sys.argv[2]), int(sys.argv[3]))
    elif sys.argv[1:2] == ["--normal"]:
        normal_main(int(sys.argv[2]), int(sys.argv[3]), float(sys.argv[4]))
    else:
        main()
