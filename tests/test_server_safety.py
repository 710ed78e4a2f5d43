"""Nothing a client does holds up the emergency stop or the watchdog (app/server), authentication
has one deadline, and hostile input gets ``E`` lines, never a traceback.  No timing is asserted:
each test holds a slow command on an Event and shows the stop is done before it is let go."""

from __future__ import annotations

import asyncio
import dataclasses
import socket
import threading
import time
from contextlib import contextmanager

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from app.core.editor import Editor
from app.server.client import AsciiClient, ServerError
from app.server.files import MAX_OPEN_BYTES, MotionFiles
from app.server.server import AsciiServer, ServerConfig
from robot.backend import ModelOnlyBackend

WAIT_S = 10.0  # the bound of every wait here: a test never hangs, and never times anything


class RecordingBackend(ModelOnlyBackend):
    """The model-only robot, recording its commands; ``freeze()`` stops its clock (a lost link)."""

    def __init__(self, robot):
        super().__init__(robot)
        self.commands: list[tuple[np.ndarray, float]] = []
        self.frozen_at: float | None = None

    def command(self, posture, duration_s):
        self.commands.append((np.array(posture, float), float(duration_s)))
        super().command(posture, duration_s)

    def freeze(self) -> None:
        self.frozen_at = self.latest_state().time_s

    def latest_state(self):
        state = super().latest_state()
        return state if self.frozen_at is None else dataclasses.replace(state, time_s=self.frozen_at)


class HeldFiles(MotionFiles):
    """Motion files whose load and save wait for ``release`` (a slow disk, a huge file)."""

    def __init__(self):
        super().__init__()
        self.started = threading.Event()
        self.release = threading.Event()

    async def _held(self):
        self.started.set()
        await asyncio.to_thread(self.release.wait, WAIT_S)

    async def load(self, path, robot):
        await self._held()
        return await super().load(path, robot)

    async def save(self, motion, path, robot=None):
        await self._held()
        await super().save(motion, path, robot)


@contextmanager
def serving(tick_editor: bool = True, **config):
    editor = Editor("vision4g")
    backend = RecordingBackend(editor.robot)
    editor.robot_session.connect_backend(backend)
    logs: list[str] = []
    server = AsciiServer(editor, ServerConfig(**config), tick_editor=tick_editor, log=logs.append)
    held = server.files = HeldFiles()
    server.logs = logs
    server.start_in_thread()
    try:
        yield server, backend
    finally:
        held.release.set()
        server.stop_thread()
        editor.calls.adopt()
        editor.close()


def client_of(server, **kw) -> AsciiClient:
    return AsciiClient(port=server.address[1], timeout_s=WAIT_S, **kw)


def wait_until(condition) -> bool:
    deadline = time.monotonic() + WAIT_S
    while not condition():
        if time.monotonic() > deadline:
            return False
        time.sleep(0.005)
    return True


def held_still(backend, safety) -> bool:
    """The robot is stopped and its last command holds it where it is (duration 0)."""
    posture, duration = backend.commands[-1]
    return safety.stopped and duration == 0.0 and np.allclose(posture, backend.latest_state().posture)


@pytest.fixture
def motion_file(tmp_path):
    path = tmp_path / "m.json"
    editor = Editor("vision4g")
    editor.save(path)
    editor.close()
    return path


def test_a_stop_is_done_while_another_clients_open_is_held(motion_file):
    with serving() as (server, backend):
        safety = server.editor.robot_session.safety
        with client_of(server) as slow, client_of(server) as stopper:
            slow.send("ZED", "OPEN", motion_file)
            assert server.files.started.wait(WAIT_S)
            assert stopper.call("ZMO", "STOP", "test") == ["OK"]
            assert held_still(backend, safety) and not server.files.release.is_set()
            with pytest.raises(ServerError, match="the robot is stopped"):
                stopper.call("R", "JR", 0, 0.2)
            server.files.release.set()
            assert slow.reply() == "OK"


def test_a_stop_is_done_while_the_editor_thread_is_busy():
    """A slow edit (a long S, an undo of a huge motion) on the editor's thread: the stop and the
    robot's reading do not wait for it; the session's own stop follows."""
    with serving() as (server, backend):
        safety = server.editor.robot_session.safety
        busy, release = threading.Event(), threading.Event()
        server.editor.calls.submit(lambda: (busy.set(), release.wait(3 * WAIT_S)))  # beyond the client's wait
        assert busy.wait(WAIT_S)
        with client_of(server) as stopper:
            assert stopper.call("ZMO", "STOP") == ["OK"]
            assert held_still(backend, safety) and not release.is_set()
            assert stopper.call("D", "JR", 0)[0] == "JR"
            release.set()
            assert stopper.call("ZMO", "RESUME") == ["OK"]


def test_a_stop_is_done_while_the_window_does_not_tick():
    """Robot → Serve: the editor's calls wait for the window's timer; here nobody runs them (a
    window busy saving), and the stop is still done."""
    with serving(tick_editor=False) as (server, backend), client_of(server) as stopper:
        assert stopper.call("ZMO", "STOP") == ["OK"]
        assert held_still(backend, server.editor.robot_session.safety)
        server.editor.calls.drain()  # the window's tick comes: the session's own stop follows
        assert server.editor.robot_session.safety.stopped


def test_a_stop_jumps_its_own_clients_queue(motion_file):
    """The stop acts as soon as it is read, even behind its own client's slow command; the
    replies keep their order."""
    with serving() as (server, backend):
        safety = server.editor.robot_session.safety
        with client_of(server) as client:
            client.send("ZED", "OPEN", motion_file)
            client.send("ZMO", "STOP", "mine")
            assert server.files.started.wait(WAIT_S)
            assert wait_until(lambda: safety.stopped)
            assert held_still(backend, safety) and not server.files.release.is_set()
            server.files.release.set()
            assert client.reply() == "OK" and client.reply() == "OK"
            assert safety.stop_reason == "mine"


def test_the_watchdog_fires_while_the_editor_thread_is_busy():
    """The server plays (L), the robot stops answering and the editor's thread is busy: the
    server's loop still runs the watchdog."""
    with serving() as (server, backend):
        safety = server.editor.robot_session.safety
        with client_of(server) as client:
            client.submit("L", 0, 1, -1)
            assert wait_until(lambda: len(backend.commands) > 2)
            busy, release = threading.Event(), threading.Event()
            server.editor.calls.submit(lambda: (busy.set(), release.wait(3 * WAIT_S)))  # beyond the client's wait
            assert busy.wait(WAIT_S)
            backend.freeze()
            assert wait_until(lambda: safety.stopped)
            assert "stopped answering" in safety.stop_reason and not release.is_set()
            release.set()


def test_editing_goes_on_while_a_save_is_written_and_an_edit_meanwhile_stays_unsaved(tmp_path):
    with serving() as (server, _):
        path = tmp_path / "saved.json"
        with client_of(server) as saver, client_of(server) as editor:
            saver.send("ZED", "SAVE", path)
            assert server.files.started.wait(WAIT_S)
            editor.set_joint("neck", 0.3)  # the editor's thread is free while the file is written
            server.files.release.set()
            assert saver.reply() == f"OK {path}"
            assert editor.editor_state()["dirty"] == "1" and path.exists()
            assert editor.save() == str(path) and editor.editor_state()["dirty"] == "0"


def test_a_motion_file_over_the_cap_is_refused_by_its_size_before_it_is_read(tmp_path):
    huge = tmp_path / "huge.json"
    with open(huge, "wb") as f:
        f.truncate(MAX_OPEN_BYTES + 1)  # sparse: nothing of it is on the disk
    with serving() as (server, _):
        server.files = MotionFiles()
        with client_of(server) as client, pytest.raises(ServerError) as refused:
            client.open(huge)
        assert str(refused.value) == (f"{huge}: {MAX_OPEN_BYTES + 1} bytes, larger than the {MAX_OPEN_BYTES} "
                                      "bytes a motion file may have here: not opened")
        with client_of(server) as client, pytest.raises(ServerError, match=r"huge\.cpg\.json: \d+ bytes, larger"):
            huge.rename(tmp_path / "huge.cpg.json")
            client.call("Y", "SC", tmp_path / "huge.cpg.json")


def test_a_bad_motion_file_is_told_from_the_child_process(tmp_path):
    bad = tmp_path / "bad.json"
    bad.write_text('{"version": 1, "keyframes": 3}')
    with serving() as (server, _):
        server.files = MotionFiles()
        with client_of(server) as client:
            with pytest.raises(ServerError, match=r"bad\.json"):
                client.open(bad)
            with pytest.raises(ServerError, match=r"nowhere"):
                client.save(str(tmp_path / "nowhere" / "x.json"))
            assert client.call("H")[0] == "H"


def test_mujoco_keyframes_are_saved_and_opened_for_the_robot(tmp_path):
    """.xml keyframes need the robot model, which the child process lacks: they are written here."""
    path = tmp_path / "keys.xml"
    with serving() as (server, _):
        server.files = MotionFiles()
        with client_of(server) as client:
            client.editor("CURSOR", 1.0)
            client.editor("KEY")
            assert client.save(str(path)) == str(path)
            client.editor("NEW")
            client.open(path)
            assert client.editor_state()["keyframes"] == "2"


def test_a_client_trickling_bytes_is_dropped_at_its_one_auth_deadline():
    with serving(token="s3cret", auth_timeout_s=0.5) as (server, _):
        with socket.create_connection(server.address, timeout=WAIT_S) as sock:
            got = b""
            deadline = time.monotonic() + WAIT_S
            while b"\n" not in got and time.monotonic() < deadline:
                try:
                    sock.sendall(b" ")  # a byte now and then: each read restarted the old timeout
                    sock.settimeout(0.1)
                    got += sock.recv(1024)
                except TimeoutError:
                    continue
                except OSError:
                    break
        assert got.startswith(b"E authenticate first"), got


def test_clients_that_never_authenticate_do_not_keep_the_token_holder_out():
    with serving(token="s3cret", max_clients=2, max_unauthenticated=3, auth_timeout_s=WAIT_S) as (server, _):
        squatters = [socket.create_connection(server.address, timeout=WAIT_S) for _ in range(12)]
        try:
            with client_of(server, token="s3cret") as first, client_of(server, token="s3cret") as second:
                assert first.call("H")[0] == "H" and second.call("HP")[0] == "HP"
                with socket.create_connection(server.address, timeout=WAIT_S) as third:
                    assert third.recv(1024).startswith(b"E too many clients (at most 2)")
            assert wait_until(lambda: len(server.admission.waiting) <= 3 and not server.clients)  # the two left
        finally:
            for sock in squatters:
                sock.close()


def test_a_stop_reason_with_escape_codes_reaches_no_one_raw():
    with serving() as (server, _), client_of(server) as stopper, client_of(server) as other:
        stopper.send("ZMO", "STOP", "\x1b[2J\x1b]0;owned\x07" + "x" * 1000)
        assert stopper.reply() == "OK"
        with pytest.raises(ServerError) as refused:
            other.call("R", "JR", 0, 0.3)
        told = str(refused.value)
        assert "\x1b" not in told and "\x07" not in told and all(" " <= c <= "~" for c in told)
        assert "?[2J?]0" in told and len(server.editor.robot_session.safety.stop_reason) <= 203


# -- fuzzing: every line gets an answer, none an internal error ------------------------------------

WORDS = ["H", "HP", "K", "P", "R", "JR", "JI", "D", "TD", "FR", "U", "UI", "UNC", "TU", "G", "GO", "GIC", "TG",
         "Y", "SF", "SS", "SC", "PS", "PC", "PF", "W", "G", "L", "T", "S", "RS", "RSZ", "ZMP", "ZMO", "ZSM", "ZTS",
         "ZGY", "ZPP", "ZED", "ZSIM", "ZSRV", "VG", "VS", "MU", "STATE", "SET", "POSTURE", "KEY", "CURSOR", "UNDO",
         "REDO", "NEW", "TOUCH", "PEDAL", "REMEMBER", "USER", "PLAY", "PAUSE", "STOP", "RESUME", "neck",
         "bodyFront", "-1", "0", "1", "3", "21", "22", "&"]
NUMBERS = st.one_of(
    st.integers(-10**6, 10**6).map(str), st.floats(allow_nan=True, allow_infinity=True).map(repr),
    st.integers(1, 5000).map(lambda n: "9" * n), st.integers(1, 400).map(lambda n: "1e" + "9" * n),
    st.sampled_from(["-0", "0x10", "1_000", "1e-400", "-1e308", "4.0e+38", ".5", "5."]))
LINES = st.lists(st.one_of(st.sampled_from(WORDS), NUMBERS), min_size=1, max_size=8).map(" ".join)


@pytest.fixture(scope="module")
def fuzzed():
    with serving() as (server, _):
        server.files = MotionFiles(max_bytes=1 << 20)
        yield server


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(lines=st.lists(LINES, min_size=1, max_size=12))
def test_random_command_lines_get_answers_and_no_internal_error(fuzzed, lines):
    lines = [line for line in lines if "CONNECT" not in line]  # a simulated robot takes seconds to build
    with socket.create_connection(fuzzed.address, timeout=WAIT_S) as sock:
        sock.sendall("".join(f"{line};" for line in lines).encode() + b"HP;")
        got, buffer = [], b""
        while not any(line.startswith("HP") for line in got):
            chunk = sock.recv(65536)
            assert chunk, (lines, got)
            buffer += chunk
            *complete, buffer = buffer.split(b"\n")
            got += [line.decode() for line in complete]
    assert not [line for line in got if "internal error" in line], (lines, got)
    assert not [entry for entry in fuzzed.logs if "failed" in entry], fuzzed.logs
    with client_of(fuzzed) as client:
        client.call("ZMO", "RESUME")
        client.call("T")


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(data=st.binary(min_size=1, max_size=400))
def test_random_bytes_get_no_internal_error(fuzzed, data):
    with socket.create_connection(fuzzed.address, timeout=WAIT_S) as sock:
        sock.sendall(data + b";HP;")
        buffer = b""
        while b"\nHP" not in b"\n" + buffer and b"HP " not in buffer and b"HP;" not in buffer:
            chunk = sock.recv(65536)
            if not chunk:
                break
            buffer += chunk
    assert b"internal error" not in buffer, (data, buffer)
    assert not [entry for entry in fuzzed.logs if "failed" in entry], fuzzed.logs


def test_a_client_whose_command_held_the_editor_thread_long_is_paced_and_others_are_not():
    with serving() as (server, _):
        editor = server.editor
        new = editor.new
        editor.new = lambda: (time.sleep(0.05), new())  # a slow edit: 50 ms on the editor's thread
        with client_of(server) as slow, client_of(server) as other:
            assert slow.call("ZED", "NEW") == ["OK"] and other.call("D", "JR", 0)[0] == "JR"
            paced = {c.name: c.paced_until - time.monotonic() for c in server.clients}
        assert sorted(paced.values())[-1] > 0.1 and sorted(paced.values())[0] <= 0


def test_frames_set_by_s_reach_the_robot_once_not_one_by_one():
    with serving() as (server, backend), client_of(server) as client:
        client.call("ZED", "NEW")
        before = len(backend.commands)
        client.call("S", "neck", *[w for k in range(100) for w in (0.01 * (k + 1), 0.2 * (-1) ** k)])
        assert len(backend.commands) - before <= 2  # each frame swept the robot's path before
        assert client.editor_state()["keyframes"] == "101"


def test_user_and_connect_load_and_open_off_the_editor_thread_and_still_work():
    with serving() as (server, _), client_of(server) as client:
        assert client.editor("USER", "alice") == ["OK"]
        assert server.editor.teaching.user == "alice"
        assert client.editor("CONNECT", "model") == ["OK", "model", "only"]
        assert client.call("R", "JR", "neck", 0.2) == ["OK"]
        with pytest.raises(ServerError, match="nosuch"):
            client.editor("CONNECT", "nosuch:thing")
        assert client.call("D", "JR", 0)[0] == "JR"



class ClosingBackend(RecordingBackend):
    closed = False

    def close(self) -> None:
        self.closed = True
        super().close()


def test_a_connect_killed_while_the_backend_opens_closes_what_it_opened():
    with serving() as (server, backend), client_of(server) as client:
        session, opening, release, made = server.editor.robot_session, threading.Event(), threading.Event(), []

        def slow_maker(spec):
            def make():  # a port or a model that takes long to open
                opening.set()
                release.wait(WAIT_S)
                made.append(ClosingBackend(server.editor.robot))
                return made[-1]
            return make
        session._backend_maker = slow_maker
        pid = client.submit("ZED", "CONNECT", "model")
        assert opening.wait(WAIT_S)
        client.kill(pid)
        release.set()
        assert wait_until(lambda: made and made[0].closed and session.connecting is None)
        assert session.backend is backend


def test_a_stop_cancels_a_connect_under_way_when_no_robot_is_connected_yet():
    with serving() as (server, _), client_of(server) as client, client_of(server) as stopper:
        session, opening, release, made = server.editor.robot_session, threading.Event(), threading.Event(), []

        def slow_maker(spec):
            def make():
                opening.set()
                release.wait(WAIT_S)
                made.append(ClosingBackend(server.editor.robot))
                return made[-1]
            return make
        session._backend_maker = slow_maker
        server.editor.calls.submit(session.disconnect).result(WAIT_S)
        client.send("ZED", "CONNECT", "model")
        assert opening.wait(WAIT_S)
        with pytest.raises(ServerError, match="no robot connected"):
            stopper.call("ZMO", "STOP")
        release.set()
        assert client.reply() == "E connecting model was cancelled"
        assert wait_until(lambda: made and made[0].closed) and session.safety is None
