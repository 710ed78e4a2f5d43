"""AsciiServer: the multi-client TCP server of the thesis's pplayer (appendix A.3.4).  Qt-free.

Replies: one line per command, ending with ``;`` (and a newline, for telnet); errors are
``E <message>;``.  A command ending with ``&`` (and every continuous reading) runs as a process:
the reply at once is ``& <pid>;``, and the process's lines come tagged ``&<pid> <reply>;`` — a
command's one reply when it ends (``&<pid> E killed;`` when killed), or a stream's readings and
then ``&<pid> END <why>;``.  Untagged lines answer the client's commands in order.  HP lists
every command running (its client waiting, or in the background); K kills one.

Robustness: every client has its own reader, its own command runner and its own write queue of at
most ``max_queued`` lines (app/server/connection.py); a client that does not read its replies is
disconnected when its queue is full, so it never holds up the others, the editor or the robot loop.
A command with a ``now`` form (``D JR <joint>``: a reading of the latest state) is answered by the
reader as it reads it when the client's runner has nothing before it and the client is not paced:
the same reply, without the hand-over to the runner (at most ``max_pending`` before the others'
turn).  A line longer than ``max_line_bytes`` without ``;`` is answered ``E line too long ...;`` and
dropped up to its ``;``.
At most ``max_clients`` at once.  A connection becomes a client when it is admitted
(app/server/admission.py): at its first byte, or with a token once its first command,
``ZSRV AUTH <token>;``, came within ``auth_timeout_s`` of connecting; those waiting share a pool of
``max_unauthenticated`` where a new one takes the place of the oldest, so they never keep the
token holder out, and a storm of refused ones is held back by its own connections.  A client that
goes away has its processes killed: moves and plays it started hold the robot where it is
(through the safety layer).

Work for nothing is paced by the client's address (app/server/faults.py): each ``E`` reply to a
line that names no command (garbage), a line too long, a failed authentication and a connection
that went without one good reply is a fault (a command refused for its words or the robot's state
is not).  An address owing more than its burst of faults waits: a client of it that made a fault
in the last ``FAULT_MEMORY_S`` runs its next command, and reads more, only when the address is
paid up again (the sender is held back by TCP), and its disconnections are logged at most every
few seconds.  Other clients are never paced, so a hostile client beside good ones on the same
host costs them little.  A connect-and-drop costs only its accept and transport.  A client paced
for its faults reads its own ``ZMO STOP`` only in its turn; every other client's is read at once.

Nothing a client does holds up the emergency stop or the watchdog.  The loop only reads, parses
and answers; ``ZMO STOP`` acts as soon as its line is read (before the client's earlier commands
are done; its reply keeps its place), on the safety layer itself, and the watchdog runs on the
loop while the server moves the robot.  Editor work runs on the editor's thread; motion files are
read and written in a child process (app/server/files.py), users' meanings are loaded and
backends opened on worker threads.  A client's commands still run one after the other.

The threads: ``serve`` runs in the caller's asyncio loop and, with ``tick_editor``, gives the editor
a thread of its own that ticks it every ``tick_s`` and runs the calls handed to it at once
(``main.py serve``); ``start_in_thread`` runs the loop on its own thread and, without
``tick_editor``, leaves the ticking to the window's timer, which drains those calls.
"""

from __future__ import annotations

import asyncio
import contextlib
import itertools
import sys
import threading
import time
import traceback
from dataclasses import dataclass

from app.core.editor import Editor
from app.server.admission import READ_CHUNK, Admission
from app.server.connection import Client
from app.server.editor_commands import editor_parser
from app.server.faults import FaultBudget
from app.server.files import MotionFiles
from app.server.link import EDITOR_TIME, EditorTime, RobotLink, error, reply
from app.server.parsing import CommandError, CommandParser, Request, parse_request
from app.server.play_commands import Playing, play_parser, superseding_parser
from app.server.robot_commands import imu_parser, motor_parser, raw_parser, stop_now, touch_parser
from app.server.server_commands import server_parser
from app.server.sim_commands import sim_parser
from robot.serial import ascii_protocol as ap
from robot.serial.errors import MalformedReply

QUIET_ENDS = ("it went away", "the connection broke", "the server stops")  # not worth a log line
LINGER_S = 2.0  # a client that closed its side: how long its last commands may still run
PACE = 9.0  # a command that held the editor's thread for d s: the client's next one waits PACE * d
PACE_FROM_S = 0.005  # shorter holds are not paced
PACE_MAX_S = 3.0
WATCH_S = 0.005  # the watchdog's period while the robot moves: it fires within this of watchdog_s
FAULT_MEMORY_S = 10.0  # a client whose last fault is older is not paced for its address's faults
PARSED_BYTES = 64  # commands this short are remembered parsed (at most PARSED_MAX of them)
PARSED_MAX = 1024


@dataclass(frozen=True)
class ServerConfig:
    host: str = "127.0.0.1"
    port: int = 0
    token: str | None = None
    max_clients: int = 16
    max_line_bytes: int = 65536
    max_queued: int = 1000  # replies waiting for a client; more and it is disconnected
    max_pending: int = 64  # commands received but not yet run, per client
    max_processes: int = 32  # background commands and streams, per client
    stream_period_s: float = 0.02
    tick_s: float = 0.016
    auth_timeout_s: float = 10.0  # from connecting to ZSRV AUTH
    max_unauthenticated: int = 64  # connections not admitted yet (app/server/admission.py); a new one drops the oldest
    fault_burst: float = 100.0  # faults an address may owe before it is paced (app/server/faults.py)
    faults_per_s: float = 50.0  # faults an address pays back a second


@dataclass
class Process:
    pid: int
    client: Client
    text: str
    kind: str
    stream: bool
    task: asyncio.Task | None = None


@dataclass
class Context:
    """What a command's handler gets: the server, the client asking, and the way to the robot."""

    server: AsciiServer
    client: Client
    link: RobotLink


class AsciiServer:
    def __init__(self, editor: Editor, config: ServerConfig | None = None, tick_editor: bool = True,
                 log=None):
        self.editor = editor
        self.config = config or ServerConfig()
        self.tick_editor = tick_editor
        self.link = RobotLink(editor)
        self.playing = Playing()
        self.log = log or (lambda text: print(text, file=sys.stderr, flush=True))
        self.parsers: list[CommandParser] = []
        self.clients: list[Client] = []
        self.processes: dict[int, Process] = {}
        self._pids = itertools.count(1)
        self._client_numbers = itertools.count(1)
        self._server: asyncio.base_events.Server | None = None
        self.address: tuple[str, int] | None = None
        self._loop: asyncio.AbstractEventLoop | None = None
        self._thread: threading.Thread | None = None
        self._stopped: asyncio.Event | None = None
        self._editor_thread: threading.Thread | None = None
        self._editor_stop = threading.Event()
        self.files = MotionFiles()
        self.faults = FaultBudget(self.config.fault_burst, self.config.faults_per_s)
        self.admission = Admission(self.config.token, self.config.auth_timeout_s, self.config.max_unauthenticated,
                                   self.faults, lambda message: parse_request(message, self.parsers, self._by_name),
                                   lambda text: self.log(text))
        self.help_replies: dict[str, bytes] = {}  # H's reply by the parser it names ("": all)
        self.register_parser(server_parser(self))
        motors = motor_parser()
        self._stop_command = motors.commands["STOP"].run
        for parser in (motors, raw_parser(), touch_parser(), imu_parser(), play_parser(),
                       superseding_parser(), sim_parser(), editor_parser()):
            self.register_parser(parser)

    def register_parser(self, parser: CommandParser, priority: int | None = None) -> None:
        """Add a parser to the chain; earlier parsers win a shortcut both export (thesis A.3.4)."""
        if any(p.name == parser.name for p in self.parsers):
            raise ValueError(f"a parser named Z{parser.name} is registered already")
        self.parsers.insert(len(self.parsers) if priority is None else priority, parser)
        self._by_name = {f"Z{p.name}": p for p in self.parsers}
        self.help_replies.clear()
        self._parsed: dict[bytes, Request] = {}

    def _parse(self, message: bytes) -> Request:
        """``parse_request`` (CommandError or MalformedReply alike), remembered for short messages:
        a client polling sends the same bytes again and again."""
        request = self._parsed.get(message)
        if request is None:
            request = parse_request(message, self.parsers, self._by_name)
            if len(message) <= PARSED_BYTES:
                if len(self._parsed) >= PARSED_MAX:
                    self._parsed.clear()
                self._parsed[message] = request
        return request

    # -- running -------------------------------------------------------------------------------

    async def start(self) -> tuple[str, int]:
        config = self.config
        self._loop = asyncio.get_running_loop()
        self._stopped = asyncio.Event()
        self._server = await asyncio.start_server(self._on_connect, config.host, config.port, limit=READ_CHUNK)
        host, port = self._server.sockets[0].getsockname()[:2]
        self.address = (host, port)
        if self.tick_editor:
            self._editor_stop.clear()
            self._editor_thread = threading.Thread(target=self._run_editor, name="ascii-server-editor",
                                                   daemon=True)
            self._editor_thread.start()
        self._watcher = asyncio.create_task(self._watch())
        return self.address

    async def serve(self, on_listening=None) -> None:
        """Start, tell ``on_listening(host, port)``, and serve until ``stop``."""
        address = await self.start()
        if on_listening is not None:
            on_listening(*address)
        try:
            await self._stopped.wait()
        finally:
            await self._shutdown()

    def stop(self) -> None:
        """From any thread: end ``serve``."""
        if self._loop is not None and self._stopped is not None:
            self._loop.call_soon_threadsafe(self._stopped.set)

    async def _shutdown(self) -> None:
        self.admission.close_all()
        for client in list(self.clients):
            client.close("the server stops")
        self._watcher.cancel()
        self._server.close()
        with contextlib.suppress(asyncio.TimeoutError):
            await asyncio.wait_for(self._server.wait_closed(), 1.0)
        await asyncio.sleep(0)  # let the cancelled processes hold the robot
        if self._editor_thread is not None:
            self._editor_stop.set()
            self.editor.calls.submit(lambda: None)  # wake it: it runs what is queued, then ends
            await asyncio.to_thread(self._editor_thread.join, 5.0)
            self._editor_thread = None
            self.editor.calls.adopt()  # the caller's thread drives the editor again
        self.files.close()

    def start_in_thread(self, timeout_s: float = 5.0) -> tuple[str, int]:
        """Serve on a thread of its own (the editor window); returns (host, port) once listening.
        OSError when the address cannot be bound."""
        ready = threading.Event()
        failure: list[BaseException] = []

        def run() -> None:
            async def main() -> None:
                try:
                    await self.serve(lambda host, port: ready.set())
                except OSError as exc:
                    failure.append(exc)
                    ready.set()
            asyncio.run(main())

        self._thread = threading.Thread(target=run, name="ascii-server", daemon=True)
        self._thread.start()
        if not ready.wait(timeout_s):
            raise OSError("the server did not start")
        if failure:
            raise failure[0]
        return self.address

    def stop_thread(self) -> None:
        self.stop()
        if self._thread is not None:
            self._thread.join(timeout=3.0)
            self._thread = None

    def _run_editor(self) -> None:
        """The editor's thread: a tick every ``tick_s``, and the calls handed to it as they come."""
        editor = self.editor
        editor.calls.adopt()
        next_tick = 0.0
        while not self._editor_stop.is_set():
            now = time.monotonic()
            try:
                if now >= next_tick:
                    editor.tick(now)
                    next_tick = now + self.config.tick_s
                else:
                    editor.calls.drain()
            except Exception:  # told, and the robot loop goes on
                self.log("editor tick failed:\n" + traceback.format_exc())
            editor.calls.wait(max(0.0, next_tick - time.monotonic()))
        editor.calls.drain()

    async def _watch(self) -> None:
        """The watchdog while the server or the editor moves the robot, on this loop: the editor's
        thread may be busy."""
        while True:
            await asyncio.sleep(WATCH_S)
            playing = self.playing
            if (self.link.moves or playing.stop_requested is not None or playing.slow_move is not None
                    or self.link.session.playing):
                try:
                    self.link.watchdog()
                except Exception:  # told, and the watch goes on
                    self.log("watchdog failed:\n" + traceback.format_exc())

    # -- clients ---------------------------------------------------------------------------------

    def fault(self, client: Client) -> None:
        """``client`` made the server work for nothing: its address owes one more fault."""
        client.faults += 1
        client.fault_s = time.monotonic()
        self.faults.charge(client.address, client.fault_s)

    async def _paid(self, client: Client) -> None:
        """Wait while ``client`` made a fault lately (FAULT_MEMORY_S) and its address owes too many."""
        now = time.monotonic()
        if now - client.fault_s < FAULT_MEMORY_S:
            delay = self.faults.wait_s(client.address, now)
            if delay > 0:
                client.held_back = True
                try:
                    await asyncio.sleep(delay)
                finally:
                    client.held_back = False

    def _full(self) -> str | None:
        """Why a new client cannot be admitted now (None: it can)."""
        if len(self.clients) >= self.config.max_clients:
            return f"too many clients (at most {self.config.max_clients})"
        return None

    async def _on_connect(self, reader: asyncio.StreamReader, writer: asyncio.StreamWriter) -> None:
        address, connected_s = _address(writer), time.monotonic()
        if (refusal := self._full()) is not None:
            self.faults.charge(address, connected_s)
            writer.write(error(refusal) + b"\n")
            with contextlib.suppress(ConnectionError, TimeoutError):
                await asyncio.wait_for(writer.drain(), 1.0)
            writer.transport.abort()
            return
        first = await self.admission.admit(reader, writer, address, connected_s, self._full)
        if first is None:
            return
        client = Client(self, next(self._client_numbers), writer, address)
        client.connected_s = connected_s
        client.answered = self.config.token is not None  # its ZSRV AUTH was answered OK
        self.clients.append(client)
        runner = asyncio.create_task(self._run_commands(client))
        client.tasks = [asyncio.create_task(client.write_loop()), runner]
        try:
            await self._read(client, reader, first)
        except asyncio.CancelledError:  # the server stops (it closed the client, maybe while it was paced)
            client.close("the server stops")
            return
        except ConnectionError:
            client.close("the connection broke")
        if client.closed:
            return
        now = time.monotonic()
        if now - client.fault_s < FAULT_MEMORY_S and self.faults.wait_s(address, now) > 0:
            client.close("it went away")  # what it sent last is not worth answering
            return
        # the client sent its last byte: answer what it sent before (at most LINGER_S), then close
        with contextlib.suppress(asyncio.QueueFull):
            client.pending.put_nowait(None)
        with contextlib.suppress(asyncio.CancelledError, TimeoutError):
            await asyncio.wait_for(asyncio.shield(runner), LINGER_S)
        client.close_reason = "it went away"
        with contextlib.suppress(asyncio.QueueFull):
            client.lines.put_nowait(None)  # the write loop sends what is queued, then closes
        with contextlib.suppress(asyncio.CancelledError, TimeoutError):
            await asyncio.wait_for(asyncio.shield(client.tasks[0]), LINGER_S)
        client.close("it went away")

    async def _read(self, client: Client, reader: asyncio.StreamReader, data: bytes) -> None:
        """Feed ``data`` (what the client sent first) and what it sends next to its runner."""
        messages = ap.MessageReader(self.config.max_line_bytes, skip_rest=True)
        if not data:  # admitted with nothing after its ZSRV AUTH yet
            data = await reader.read(READ_CHUNK)
        while data and not (client.closed or client.finishing):
            overflows = messages.overflows
            received = [self._urgent(client, message) for message in messages.feed(data)]
            answered = 0
            for item in received:
                if client.closed:
                    break  # its runner is cancelled: nothing more of it is run or answered
                if (item := self._now(client, item)) is not None:
                    await client.pending.put(item)
                elif (answered := answered + 1) % self.config.max_pending == 0:
                    await asyncio.sleep(0)  # no more at once than its runner takes: the others' turn
            if messages.overflows > overflows:
                self.fault(client)
                await client.pending.put(("say", error(f"line too long (more than {self.config.max_line_bytes} "
                                                       "bytes without ;), dropped")))
            if time.monotonic() - client.fault_s < FAULT_MEMORY_S:
                await self._paid(client)  # a line too long never reaches the runner: its reads wait here
            data = await reader.read(READ_CHUNK)

    def _urgent(self, client: Client, message: bytes) -> tuple[str, bytes]:
        """What the client's runner does with ``message``: an emergency stop is done now, as it is
        read (its reply waits for its turn); anything else is run in turn."""
        if b"STOP" in message.upper():
            try:
                request = self._parse(message)
            except (CommandError, MalformedReply):
                return ("run", message)
            if request.command.run is self._stop_command and not request.background:
                return ("say", stop_now(self.link, request.words))
        return ("run", message)

    def _now(self, client: Client, item: tuple[str, bytes]) -> tuple[str, bytes | Request] | None:
        """Answer ``item`` here, as it is read, when the client's runner has nothing before it and
        it is a reply to say or a command with a ``now`` form (a reading that neither waits nor
        changes anything), unpaced: the reply the runner would send, without handing it over
        (None).  Otherwise what the runner gets (with its Request, when it was parsed here)."""
        what, message = item
        if client.busy or client.finishing or not client.pending.empty():
            return item
        if what == "say":
            client.send(message)
            return None
        now = time.monotonic()
        if now < client.paced_until or now - client.fault_s < FAULT_MEMORY_S:
            return item
        try:
            request = self._parse(message)
        except (CommandError, MalformedReply):
            return item  # the runner tells it, and counts the fault
        at_once = request.command.now
        if at_once is None or request.background or request.streams:
            return ("run", request)
        try:
            answer = at_once(Context(self, client, self.link), request.words)
        except Exception:  # the runner runs the command again and tells its error
            answer = None
        if answer is None:
            return ("run", request)
        if request.command.listed:
            next(self._pids)  # the runner's would have taken a pid: the next process's is the same
        client.send(answer)
        return None

    async def _run_commands(self, client: Client) -> None:
        """The client's commands, one after the other (replies in order)."""
        while (item := await client.pending.get()) is not None:
            what, data = item
            client.busy = True
            try:
                if what == "say":
                    client.send(data)
                    continue
                await self._paid(client)
                await self._handle(client, data)
            except asyncio.CancelledError:
                if client.closed or self._stopped.is_set():
                    raise
                asyncio.current_task().uncancel()  # K killed the command in progress, not the client
                client.send(error("killed"))
            finally:
                client.busy = False

    async def _handle(self, client: Client, message: bytes | Request) -> None:
        try:
            request = message if isinstance(message, Request) else self._parse(message)
        except (CommandError, MalformedReply) as exc:
            self.fault(client)
            client.send(error(exc))
            return
        if (request.background or request.streams) and self._too_many_processes(client):
            client.send(error(f"too many processes (at most {self.config.max_processes} a client): K one of HP"))
            return
        if request.background:
            process = self._start_process(client, request)
            client.send(reply("&", process.pid))
            return
        if request.command.listed:
            answer = await self._run_listed(client, request)
        else:
            answer = await self._run(client, request)
        if request.streams and answer is not None and not isinstance(answer, bytes):
            process = self._start_process(client, request, answer)  # checked: now it streams
            client.send(reply("&", process.pid))
            return
        if answer is not None:
            client.send(answer)

    async def _run_listed(self, client: Client, request: Request):
        """``_run``, listed by HP while it runs; K cancels the client's runner task, which answers
        ``E killed`` and goes on with the next command (``_run_commands``)."""
        process = Process(next(self._pids), client, request.text, request.command.kind, False,
                          asyncio.current_task())
        self.processes[process.pid] = process
        try:
            return await self._run(client, request)
        finally:
            self.processes.pop(process.pid, None)

    async def _run(self, client: Client, request: Request):
        """The command's reply (bytes) or, for a stream, its async iterator of replies.  A client
        whose command held the editor's thread for long waits PACE times as long before its next
        one starts, so that no client takes more than about a tenth of that thread (the emergency
        stop is never paced)."""
        stop = request.command.run is self._stop_command
        delay = client.paced_until - time.monotonic()
        if delay > 0 and not stop:
            await asyncio.sleep(delay)
        spent = EditorTime()
        token = EDITOR_TIME.set(spent)
        try:
            return await request.command.run(Context(self, client, self.link), request.words)
        except asyncio.CancelledError:
            raise
        except ValueError as exc:  # CommandError, NotSupported, InputError, UnsafeCommand ...
            return error(exc)
        except Exception as exc:  # a server outlives a failing command; it is told
            self.log(f"{client.name} {request.text[:80]!r} failed:\n{traceback.format_exc()}")
            return error(f"internal error: {type(exc).__name__}: {exc}")
        finally:
            EDITOR_TIME.reset(token)
            if spent.seconds > PACE_FROM_S:
                client.paced_until = time.monotonic() + min(PACE * spent.seconds, PACE_MAX_S)

    # -- processes -------------------------------------------------------------------------------

    def _start_process(self, client: Client, request: Request, stream=None) -> Process:
        """A process running ``request`` (or the ``stream`` its command already returned)."""
        process = Process(next(self._pids), client, request.text, request.command.kind, request.streams)
        self.processes[process.pid] = process
        process.task = asyncio.create_task(self._process(process, request, stream))
        client.tasks.append(process.task)
        return process

    async def _process(self, process: Process, request: Request, stream=None) -> None:
        tag = b"&%d " % process.pid
        client = process.client
        ending = b"END done;"
        try:
            result = stream if stream is not None else await self._run(client, request)
            if isinstance(result, bytes):
                client.send(tag + result)
                return
            try:
                async for line in result:
                    client.send(tag + line)
            except ValueError as exc:
                ending = b"END " + error(exc)
            except Exception as exc:  # the stream ends; the client is told why
                self.log(f"{client.name} stream {request.text[:80]!r} failed:\n{traceback.format_exc()}")
                ending = b"END " + error(f"internal error: {type(exc).__name__}: {exc}")
            client.send(tag + ending)
        except asyncio.CancelledError:
            client.send(tag + (b"END killed;" if process.stream else b"E killed;"))
        finally:
            self.processes.pop(process.pid, None)
            with contextlib.suppress(ValueError):
                client.tasks.remove(process.task)

    def _too_many_processes(self, client: Client) -> bool:
        return sum(p.client is client for p in self.processes.values()) >= self.config.max_processes

    def kill(self, pid: int) -> bool:
        process = self.processes.get(pid)
        if process is None or process.task is None:
            return False
        process.task.cancel()
        del self.processes[pid]  # no longer listed (nor counted) while it is being cancelled
        return True

    def stop_streams(self, client: Client, kind: str) -> int:
        """End the client's continuous readings of ``kind`` ("position", "touch", "imu")."""
        chosen = [p for p in self.processes.values() if p.client is client and p.stream and p.kind == kind]
        for process in chosen:
            process.task.cancel()
        return len(chosen)

    def client_gone(self, client: Client) -> None:
        """A client closed: it and its processes (being cancelled) are no longer listed."""
        with contextlib.suppress(ValueError):
            self.clients.remove(client)
        for pid in [pid for pid, process in self.processes.items() if process.client is client]:
            del self.processes[pid]
        now = time.monotonic()
        if not client.answered:  # a connect-and-drop, garbage, no authentication ...
            self.fault(client)
        if client.close_reason in QUIET_ENDS:
            return
        logged, skipped = self.faults.should_log(client.address, now) if client.faults else (True, 0)
        if logged:
            more = f" ({skipped} more from {client.address} not logged)" if skipped else ""
            self.log(f"{client.name} disconnected: {client.close_reason}{more}")


def _address(writer: asyncio.StreamWriter) -> str:
    """The peer's host (a client's port changes with every connection: faults are counted by host)."""
    peer = writer.get_extra_info("peername")
    return str(peer[0]) if isinstance(peer, tuple) and peer else ""
