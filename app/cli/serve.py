"""``main.py serve``: the robot and editor server (app/server) without a window.  Qt-free.

First line on stdout: ``listening on HOST:PORT`` (flushed), so a script can start the server with
``--port 0`` and read the port the system chose.
"""

from __future__ import annotations

import argparse
import gc
import ipaddress
import signal
import sys

from robot.errors import InputError


def add_serve_parser(sub) -> None:
    serve = sub.add_parser("serve", help="a TCP server driving the robot and the editor with ASCII commands",
                           description="Serve the thesis's ASCII command set (appendix A) over TCP: `nc 127.0.0.1 "
                                       "PORT` and type `H;`.  Binds 127.0.0.1 unless --host; another host needs "
                                       "--token, and each client's first command is then ZSRV AUTH <token>;")
    serve.add_argument("--robot", default="vision4g", help="bundled robot name or path (default %(default)s)")
    serve.add_argument("--backend", default="model", metavar="SPEC",
                       help="model (default), sim[:ENV][,stand], serial:DEVICE[@BAUD], dynamixel:DEVICE[@BAUD]")
    serve.add_argument("--port", type=int, default=7650, help="TCP port (default %(default)s; 0: any free port)")
    serve.add_argument("--host", default="127.0.0.1", help="address to listen on (default %(default)s)")
    serve.add_argument("--token", help="clients must send ZSRV AUTH <token>; first (required off loopback)")
    serve.add_argument("--max-clients", type=int, default=16, help="clients at once (default %(default)s)")
    serve.add_argument("--store", help="meaning database (SQLite) for what is taught; default: this session only")
    serve.add_argument("--motion", help="motion file to open as the document")


def _is_loopback(host: str) -> bool:
    if host == "localhost":
        return True
    try:
        return ipaddress.ip_address(host).is_loopback
    except ValueError:
        return False


def cmd_serve(args: argparse.Namespace) -> int:
    import asyncio  # here, not at the top: every command builds this parser, only serve needs asyncio

    from app.core.backends import BackendError
    from app.core.editor import Editor
    from app.server.server import AsciiServer, ServerConfig

    if not 0 <= args.port <= 65535:
        raise InputError(None, "--port", f"expected 0 to 65535, found {args.port}")
    if args.max_clients < 1:
        raise InputError(None, "--max-clients", f"expected 1 or more, found {args.max_clients}")
    if not _is_loopback(args.host):
        if not args.token:
            raise InputError(None, "--host", f"{args.host} is not loopback: give a --token that clients must send")
        print(f"warning: serving on {args.host}: anyone who can reach it and knows the token drives the robot "
              "and writes files as this user", file=sys.stderr, flush=True)
    editor = Editor(args.robot, args.store)
    if editor.store_problem:  # a store that cannot be used, or was recovered: what is taught goes elsewhere
        print(f"warning: --store: {editor.store_problem}", file=sys.stderr, flush=True)
    if args.motion:
        editor.open(args.motion)
    try:
        name = editor.connect(args.backend)
    except BackendError as exc:
        raise InputError(None, "--backend", str(exc)) from None
    config = ServerConfig(host=args.host, port=args.port, token=args.token, max_clients=args.max_clients)
    server = AsciiServer(editor, config)

    def listening(host: str, port: int) -> None:
        print(f"listening on {host}:{port}", flush=True)
        print(f"{editor.robot.name} on {name}; `nc {host} {port}` and type H; for the commands; Ctrl+C stops",
              file=sys.stderr, flush=True)

    async def main() -> None:
        loop = asyncio.get_running_loop()
        for sig in (signal.SIGINT, signal.SIGTERM):
            loop.add_signal_handler(sig, server.stop)
        await server.serve(listening)

    # What is alive now (modules, the robot model, MuJoCo) leaves the cyclic collector: its full
    # collections hold the interpreter lock, and the server's loop (the emergency stop) with it.
    gc.freeze()
    try:
        asyncio.run(main())
    except OSError as exc:
        raise InputError(None, "--host/--port", f"cannot listen on {args.host}:{args.port} ({exc.strerror or exc})") \
            from None
    finally:
        editor.close()
    return 0
