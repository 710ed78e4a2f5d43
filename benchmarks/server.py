"""The ASCII server as a user runs it (``main.py serve --port 0``, the model backend, its own
process) against a bare asyncio server that answers every ``;`` with the very reply ours gives to
``D JR -1;`` (all positions), also in a process of its own: the round-trip latency of ``D JR -1;``
and commands per second with 1 and 8 clients (each sends its next command when the reply came).
The clients run in a third process, so none shares an interpreter lock with a server.  The two
servers are measured in turns for ``--rounds`` rounds (the other one idle meanwhile), so the
machine's load falls on both alike; each figure is the median of its rounds.  Goal (issue 34):
commands per second at least 0.7 of the bare server's, with 1 and with 8 clients.

    .venv/bin/python benchmarks/server.py [--rows] [--quick] [--rounds 5]
"""

from __future__ import annotations

import argparse
import json
import socket
import statistics
import subprocess
import sys
import threading
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

COMMAND = b"D JR -1;"
ROUND_TRIPS = 300
RATE_S = 1.0

BARE = r"""
import asyncio, sys
reply = bytes.fromhex(sys.argv[1])

async def on_client(reader, writer):
    while data := await reader.read(65536):
        writer.write(reply * data.count(b";"))
        await writer.drain()

async def main():
    server = await asyncio.start_server(on_client, "127.0.0.1", 0)
    print(f"listening on 127.0.0.1:{server.sockets[0].getsockname()[1]}", flush=True)
    await asyncio.Event().wait()

asyncio.run(main())
"""


def _read_reply(sock: socket.socket, buffer: bytearray) -> None:
    while b";" not in buffer:
        data = sock.recv(65536)
        if not data:
            raise ConnectionError("closed")
        buffer.extend(data)
    del buffer[: buffer.index(b";") + 1]


def client_main(port: int, clients: int, seconds: float) -> None:
    """(In the child process) latency with one client, or the rate of ``clients`` clients."""
    def connect() -> socket.socket:
        sock = socket.create_connection(("127.0.0.1", port))
        sock.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
        return sock

    if clients == 0:
        sock, buffer, samples = connect(), bytearray(), []
        for _ in range(ROUND_TRIPS):
            start = time.perf_counter()
            sock.sendall(COMMAND)
            _read_reply(sock, buffer)
            samples.append(time.perf_counter() - start)
        print(json.dumps({"median_ms": 1000 * statistics.median(samples)}))
        return
    counts = [0] * clients
    end = time.perf_counter() + seconds

    def run(k: int) -> None:
        sock, buffer = connect(), bytearray()
        while time.perf_counter() < end:
            sock.sendall(COMMAND)
            _read_reply(sock, buffer)
            counts[k] += 1
        sock.close()
    threads = [threading.Thread(target=run, args=(k,)) for k in range(clients)]
    for thread in threads:
        thread.start()
    for thread in threads:
        thread.join()
    print(json.dumps({"per_s": sum(counts) / seconds}))


def measure(port: int, clients: int) -> float:
    """Median round trip (ms) with ``clients`` 0, else commands per second."""
    out = subprocess.run([sys.executable, __file__, "--client", str(port), str(clients), str(RATE_S)],
                         capture_output=True, text=True, check=True, timeout=120)
    result = json.loads(out.stdout)
    return result["median_ms"] if clients == 0 else result["per_s"]


def started(command: list[str]) -> tuple[subprocess.Popen, int]:
    """A server process and the port its first line names (``listening on HOST:PORT``)."""
    process = subprocess.Popen(command, cwd=ROOT, stdout=subprocess.PIPE, stderr=subprocess.DEVNULL, text=True)
    line = process.stdout.readline()
    if not line.startswith("listening on "):
        process.kill()
        sys.exit(f"{' '.join(command[:3])}: expected 'listening on HOST:PORT', found {line!r}")
    return process, int(line.rsplit(":", 1)[1])


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--rows", action="store_true", help="also print each row as ROW {json} (run_all.py)")
    parser.add_argument("--quick", action="store_true", help="two rounds")
    parser.add_argument("--rounds", type=int, help="rounds of each measure, in turns (default 5, 2 with --quick)")
    args = parser.parse_args()
    rounds = args.rounds or (2 if args.quick else 5)
    from benchmarks.rows import Row, emit

    ours_process, port = started([sys.executable, "main.py", "serve", "--port", "0"])
    try:
        with socket.create_connection(("127.0.0.1", port)) as sock:
            sock.sendall(COMMAND)
            sample = bytearray()
            while b";" not in sample:
                sample.extend(sock.recv(65536))
        bare_process, bare_port = started([sys.executable, "-c", BARE, bytes(sample).hex()])
        try:
            print(f"reply of {COMMAND.decode()} {len(sample)} bytes; the baseline answers the same bytes; "
                  f"{rounds} rounds in turns")
            for clients in (0, 1, 8):
                measure(port, clients), measure(bare_port, clients)  # warm-up
                pairs = [(measure(port, clients), measure(bare_port, clients)) for _ in range(rounds)]
                ours, bare = (statistics.median(p[k] for p in pairs) for k in (0, 1))
                if clients == 0:
                    emit(Row("server: D JR -1; round trip", ours, bare, "ms", "bare asyncio server, own process",
                             ours / bare, "-"), args.rows)
                else:
                    emit(Row(f"server: D JR -1; commands per second, {clients} client{'s' if clients > 1 else ''}",
                             ours, bare, "/s", "bare asyncio server, own process", ours / bare, ">= 0.7",
                             "ours / baseline (rate)"), args.rows)
        finally:
            bare_process.kill()
            bare_process.wait()
    finally:
        ours_process.terminate()
        ours_process.wait(timeout=10)


if __name__ == "__main__":
    if sys.argv[1:2] == ["--client"]:
        client_main(int(sys.argv[2]), int(sys.argv[3]), float(sys.argv[4]))
    else:
        main()
