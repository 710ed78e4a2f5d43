"""The ASCII server (app/server) against a bare asyncio server that answers every ``;`` with a fixed
line of the same length, in the same run: the round-trip latency of ``D JR -1;`` (all positions,
model backend) and commands per second with 1 and 8 clients (each sends its next command when the
reply came).  The clients run in a child process, so they do not share the servers' interpreter lock.

    python benchmarks/server.py
"""

from __future__ import annotations

import asyncio
import json
import socket
import statistics
import subprocess
import sys
import threading
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

COMMAND = b"D JR -1;"
ROUND_TRIPS = 400
RATE_S = 2.0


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
        samples.sort()
        print(json.dumps({"median_ms": 1000 * statistics.median(samples),
                          "p99_ms": 1000 * samples[int(0.99 * len(samples))]}))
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


def measure(port: int, clients: int) -> dict:
    out = subprocess.run([sys.executable, __file__, "--client", str(port), str(clients), str(RATE_S)],
                         capture_output=True, text=True, check=True, timeout=120)
    return json.loads(out.stdout)


def echo_server(reply: bytes) -> int:
    """A bare asyncio server on a thread: ``reply`` for every ``;``; returns its port."""
    ready, found = threading.Event(), []

    async def on_client(reader, writer) -> None:
        while data := await reader.read(65536):
            writer.write(reply * data.count(b";"))
            await writer.drain()

    async def main() -> None:
        server = await asyncio.start_server(on_client, "127.0.0.1", 0)
        found.append(server.sockets[0].getsockname()[1])
        ready.set()
        await asyncio.Event().wait()
    threading.Thread(target=lambda: asyncio.run(main()), daemon=True).start()
    ready.wait()
    return found[0]


def main() -> None:
    from app.core.editor import Editor
    from app.server.server import AsciiServer, ServerConfig

    editor = Editor("vision4g")
    editor.connect("model")
    server = AsciiServer(editor, ServerConfig())
    _, port = server.start_in_thread()
    with socket.create_connection(("127.0.0.1", port)) as sock:
        sock.sendall(COMMAND)
        sample = sock.recv(65536)
    baseline_port = echo_server(sample)
    print(f"reply of {COMMAND.decode()} {len(sample)} bytes; the baseline answers the same bytes")
    ours, bare = measure(port, 0), measure(baseline_port, 0)
    print(f"latency  server {ours['median_ms']:.3f} ms (p99 {ours['p99_ms']:.3f})  bare asyncio "
          f"{bare['median_ms']:.3f} ms (p99 {bare['p99_ms']:.3f})  ratio {ours['median_ms'] / bare['median_ms']:.2f}x")
    for clients in (1, 8):
        ours, bare = measure(port, clients), measure(baseline_port, clients)
        print(f"{clients} client{'s' if clients > 1 else ' '}  server {ours['per_s']:8.0f} commands/s  bare asyncio "
              f"{bare['per_s']:8.0f}/s  ratio {ours['per_s'] / bare['per_s']:.2f}x")
    server.stop_thread()
    editor.calls.adopt()
    editor.close()


if __name__ == "__main__":
    if sys.argv[1:2] == ["--client"]:
        client_main(int(sys.argv[2]), int(sys.argv[3]), float(sys.argv[4]))
    else:
        main()
