"""Readings the server answers as it reads them (``D JR <joint>``, app/server/server.py ``_now``):
the same bytes as the runner's way, in order with the client's other commands, and never ahead
of another client's emergency stop."""

from __future__ import annotations

import asyncio
import socket
import struct

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from app.core.editor import Editor
from app.server.link import reply
from app.server.position_replies import PositionReplies, position_reply
from app.server.server import AsciiServer, Context, ServerConfig
from tests.test_server import read_lines, serving

N = 22  # vision4g's joints


@given(st.lists(st.floats(allow_nan=False, allow_infinity=False, width=64), min_size=1, max_size=30))
def test_the_position_reply_is_the_bytes_of_reply(angles_rad):
    posture = np.array(angles_rad, float)
    assert position_reply(-1, posture) == reply("JR", -1, *(float(a) for a in posture))
    assert position_reply(0, posture) == reply("JR", 0, float(posture[0]))


@pytest.mark.parametrize("angle", [0.0, -0.0, 5e-7, -5e-7, 4e-7, -4e-7, 0.0000015, -2.5, 1e6, 123456.0000004,
                                   np.pi, -np.pi, 1e-300, 2.0**52])
def test_the_position_reply_formats_edge_numbers_as_reply_does(angle):
    posture = np.full(3, angle)
    assert position_reply(-1, posture) == reply("JR", -1, *(float(a) for a in posture))


def test_a_non_finite_angle_is_refused_as_reply_refuses_it():
    for value in (np.nan, np.inf, -np.inf):
        with pytest.raises(ValueError, match="finite") as got:
            position_reply(-1, np.array([0.1, value]))
        with pytest.raises(ValueError) as expected:
            reply("JR", -1, 0.1, float(value))
        assert str(got.value) == str(expected.value)


def test_the_kept_reply_follows_the_posture_and_the_joint():
    replies = PositionReplies()
    posture = np.linspace(-1, 1, N)
    assert replies(-1, posture) == position_reply(-1, posture)
    assert replies(3, posture) == position_reply(3, posture)
    posture[3] += 1e-9  # a change below the format's 6 decimals is still a new posture
    moved = replies(3, posture)
    assert moved == position_reply(3, posture)
    posture[3] = 0.25
    assert replies(3, posture) == b"JR 3 0.25;"


@pytest.fixture
def model_editor():
    editor = Editor("vision4g")
    editor.connect("model")
    yield editor
    editor.calls.adopt()
    editor.close()


@pytest.mark.parametrize("words", [("JR", "-1"), ("JR", "0"), ("JR", "21"), ("JR", "99"), ("JR", "x"),
                                   ("JI", "0"), ("JR",), ("JR", "-1", "1")])
def test_the_reading_at_once_is_the_runners_reply_or_leaves_it_to_the_runner(model_editor, words):
    server = AsciiServer(model_editor, ServerConfig())
    command = server._by_name["ZMO"].commands["D"]
    posture = np.array([0.1 * k - 1.0 for k in range(N)]) + 1e-7
    state = server.link.state()
    server.link.state = lambda: type(state)(state.time_s, posture, state.powered, state.touch,
                                           state.orientation)
    context = Context(server, None, server.link)
    try:
        now = command.now(context, words)
    except ValueError as exc:  # the server then leaves it to the runner, which tells the same
        now = exc
    try:
        later = asyncio.run(command.run(context, words))
    except ValueError as exc:
        later = exc
    if isinstance(now, bytes):
        assert now == later
    elif isinstance(now, ValueError):
        assert isinstance(later, ValueError) and str(now) == str(later)
    else:
        assert now is None  # not a single reading: the runner does it


def test_readings_answer_in_order_between_commands_the_runner_does():
    with serving("model") as server, socket.create_connection(server.address, timeout=10) as sock:
        sock.sendall(b"D JR -1; R JR 0 0.2; D JR 0 1; D JR 0; HP; D JR nope; ZMO FR; D JR 1;")
        lines = read_lines(sock, 8)
        assert lines[0].startswith("JR -1 ") and len(lines[0].split()) == 2 + N
        assert lines[1] == "OK;"
        assert lines[2].startswith("JR 0 ") and lines[3].startswith("JR 0 ")
        assert lines[4] == "HP;"
        assert lines[5].startswith("E joint 'nope'")
        assert lines[6] == "OK;"
        assert lines[7].startswith("JR 1 ")


def test_readings_at_once_take_the_process_ids_the_runner_would():
    with serving("model") as server, socket.create_connection(server.address, timeout=10) as sock:
        sock.sendall(b"D JR -1; D JR 0; D JR 0 1; D JR 0 &;")
        lines = read_lines(sock, 4)
        assert lines[3] == "& 4;"


def test_a_paced_client_s_readings_wait_for_the_runner():
    """A client that made a fault lately is left to its runner (which pays its address's faults)."""
    with serving("model") as server, socket.create_connection(server.address, timeout=10) as sock:
        sock.sendall(b"garbage; D JR 0;")
        lines = read_lines(sock, 2)
        assert lines[0].startswith("E unknown command") and lines[1].startswith("JR 0 ")


def test_a_reading_sent_while_the_runner_is_at_a_command_is_answered_after_it():
    """The queue is empty once the runner took its command: the reading waits because the runner
    is busy, and the replies keep the order the commands came in."""
    import time

    with serving("model") as server, socket.create_connection(server.address, timeout=10) as sock:
        sock.sendall(b"D JR -1 3;")  # three readings that agree: the runner waits 20 ms or more
        time.sleep(0.005)
        sock.sendall(b"D JR 0;")
        lines = read_lines(sock, 2)
        assert lines[0].startswith("JR -1 ") and lines[1].startswith("JR 0 ")


def _spied_readings(server) -> list[tuple[str, ...]]:
    """The words of the readings the server answers as it reads them (``Command.now``)."""
    import dataclasses

    calls: list[tuple[str, ...]] = []
    parse = server._parse

    def spied(message: bytes):
        request = parse(message)
        now = request.command.now
        if now is None:
            return request

        def recorded(context, words):
            calls.append(tuple(words))
            return now(context, words)
        return dataclasses.replace(request, command=dataclasses.replace(request.command, now=recorded))

    server._parse = spied
    return calls


def test_a_client_that_made_a_fault_lately_has_its_readings_done_by_its_runner():
    with serving("model") as server:
        calls = _spied_readings(server)
        with socket.create_connection(server.address, timeout=10) as sock:
            sock.sendall(b"D JR 0;")
            assert read_lines(sock, 1)[0].startswith("JR 0 ")
            assert calls == [("JR", "0")]  # answered as read
            sock.sendall(b"garbage;")
            assert read_lines(sock, 1)[0].startswith("E unknown command")
            sock.sendall(b"D JR 0;")  # a packet of its own: nothing is queued before it
            assert read_lines(sock, 1)[0].startswith("JR 0 ")
            assert calls == [("JR", "0")]  # its runner did it (and paid the address's faults first)


def test_a_stop_is_read_between_another_clients_pipelined_readings(model_editor):
    """A client sending thousands of readings at once is answered max_pending at a time: another
    client's ZMO STOP, there before the server read either, is done before they are all answered."""
    count = 3000
    reads = []

    async def main() -> tuple[list[int], bytes]:
        server = AsciiServer(model_editor, ServerConfig(max_pending=8), tick_editor=False)
        host, port = await server.start()
        state = server.link.state

        def counted_state():
            reads.append(1)
            return state()
        server.link.state = counted_state
        stop = server.link.emergency_stop
        at_stop: list[int] = []

        def counted_stop(reason):
            at_stop.append(len(reads))
            return stop(reason)
        server.link.emergency_stop = counted_stop
        readings = await asyncio.open_connection(host, port)
        stopping = await asyncio.open_connection(host, port)
        readings[1].write(b"D JR -1;" * count)
        stopping[1].write(b"ZMO STOP test;")
        answer = await asyncio.wait_for(stopping[0].readuntil(b"\n"), 10)
        replies = 0
        while replies < count:
            replies += (await asyncio.wait_for(readings[0].read(65536), 10)).count(b"\n")
        for _, writer in (readings, stopping):
            writer.close()
        server.stop()
        await server._shutdown()
        return at_stop, answer

    at_stop, answer = asyncio.run(main())
    assert answer == b"OK;\n"
    assert at_stop and at_stop[0] < count


def test_a_client_that_resets_while_its_readings_are_answered_is_not_written_to_again(caplog):
    """Replies written at once stop when the connection is lost (asyncio would log each write)."""
    with serving("model") as server:
        for _ in range(3):
            sock = socket.create_connection(server.address, timeout=10)
            sock.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, 4096)
            sock.sendall(b"D JR -1;" * 20000)
            sock.setsockopt(socket.SOL_SOCKET, socket.SO_LINGER, struct.pack("ii", 1, 0))
            sock.close()
        with socket.create_connection(server.address, timeout=10) as sock:
            sock.sendall(b"D JR 0;")
            assert read_lines(sock, 1)[0].startswith("JR 0 ")
    assert "socket.send() raised exception" not in caplog.text
