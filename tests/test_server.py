"""The ASCII server over loopback (app/server): the command table against the model and the
simulated robot, processes, streams, several clients, and a server that survives bad clients."""

from __future__ import annotations

import json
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
from app.server.server import AsciiServer, ServerConfig

N = 22  # vision4g's joints


@contextmanager
def serving(backend: str = "model", tick_editor: bool = True, **config):
    editor = Editor("vision4g")
    editor.connect(backend)
    logs: list[str] = []
    server = AsciiServer(editor, ServerConfig(**config), tick_editor=tick_editor, log=logs.append)
    server.start_in_thread()
    try:
        yield server
    finally:
        server.stop_thread()
        editor.calls.adopt()
        editor.close()


@pytest.fixture(scope="module")
def model_server():
    with serving("model") as server:
        yield server


def client_of(server, **kw) -> AsciiClient:
    return AsciiClient(port=server.address[1], **kw)


def raw(server, data: bytes, lines: int, timeout_s: float = 5.0) -> list[str]:
    """Send bytes on a fresh connection; the first ``lines`` reply lines."""
    with socket.create_connection(server.address, timeout=timeout_s) as sock:
        sock.sendall(data)
        return read_lines(sock, lines)


def read_lines(sock, lines: int, untagged: bool = False) -> list[str]:
    """The next ``lines`` reply lines (only the untagged ones: not a process's ``&<pid>`` lines)."""
    buffer, got = b"", []
    while len(got) < lines:
        chunk = sock.recv(65536)
        if not chunk:
            break
        buffer += chunk
        *complete, buffer = buffer.split(b"\n")
        got += [line.decode() for line in complete
                if line and not (untagged and line[:1] == b"&" and line[1:2].isdigit())]
    return got[:lines]


def still_answers(server) -> None:
    with client_of(server) as client:
        assert client.call("H")[0] == "H"


ZEROS = " ".join(["0"] * N)

# (command, the reply's first words) against the model-only backend
MODEL_TABLE = [
    ("H;", "H ZSRV"),
    ("HP;", "HP"),
    ("P -1 1;", "OK"),
    ("ZMO P 3 0;", "OK"),
    ("P 3 1;", "OK"),
    ("R JR 0 0.1;", "OK"),
    ("ZMO FR;", "OK"),
    ("R JR 0 0.1;", "OK"),
    ("D JR 0;", "JR 0"),
    ("D JR -1;", "JR -1"),
    ("D JR 0 2;", "JR 0"),
    ("TD;", "OK"),
    ("ZMO TD;", "OK"),
    ("ZSM TD;", "OK"),
    ("R JI 0 512;", "E not supported by model only"),
    ("D JI 0;", "E not supported by model only"),
    ("O 0 0 1023 512;", "E not supported by model only"),
    ("ZSM PID 0 1 2 3 4;", "E not supported by model only"),
    ("ZSM VG 0 10 2;", "E not supported by model only"),
    ("ZSM VS 0 10 2 7;", "E not supported by model only"),
    ("ZSM FR;", "OK"),
    ("UI;", "E not supported by model only"),
    ("UNC;", "E not supported by model only"),
    ("TU;", "OK"),
    ("GR;", "E not supported by model only"),
    ("GIC;", "E not supported by model only"),
    ("TG;", "OK"),
    ("Y SS;", "OK"),
    ("Y PS 0 0.05 2;", "OK"),
    ("Y G;", "Y S"),
    ("L 0 4 1;", "OK"),
    ("Y SF;", "OK"),
    ("Y PC 0 0 0 0 1;", "E Y PC: the document is not a CPG motion"),
    ("Y SC;", "OK"),
    ("Y G;", "Y C"),
    ("ZED STATE;", f"STATE cpg {N} duration"),
    ("ZED SET 0 0.1;", "OK"),  # the offsets move so that the posture at the cursor is this one
    ("ZED POSTURE;", "POSTURE 0.1 "),
    (f"ZED POSTURE {ZEROS};", f"POSTURE {ZEROS};"),
    ("ZED KEY;", "E ZED KEY: the document is a CPG motion"),
    ("S neck 3600 0.1;", "E S: the document is a CPG motion, which has no frames"),
    ("Y PC 0 0.1 0.05 0.5 1;", "OK"),
    ("Y PC W 6.28;", "OK"),
    ("Y PC W 0;", "E expected Y PC W"),
    ("Y PC 0 1e308 0.05 0.5 1;", "E offset"),
    ("Y PC W 1e308;", "E base_frequency"),
    ("Y PC 0 0.1 0.05;", "E expected Y PC <joint>"),
    ("L 0 4 1;", "OK"),
    ("ZED NEW;", "OK"),
    ("Y G;", "Y F"),
    ("S 0 0 0.1 0.5 0.2;", "OK"),
    ("L 0 5 1;", "OK"),
    ("T;", "OK"),
    (f"RS 50 {ZEROS};", "OK"),
    (f"ZPP RSZ 20 20 {ZEROS};", "OK"),
    (f"ZMP R 30 9 {ZEROS};", "R 9"),
    ("VG MU;", "E not supported by model only"),
    ("VS MU 0.5;", "E not supported by model only"),
    ("ZMO STOP test;", "OK"),
    ("R JR 0 0.2;", "E the robot is stopped (test)"),
    ("ZMO RESUME;", "OK"),
    ("K 12345;", "E no process 12345"),
    (f"L 0 1 {'9' * 400};", "E iterations: expected a whole number from -2147483647 to 2147483647, found '9999"),
    (f"K {'9' * 5000};", "E K <pid> (HP lists them): expected a whole number from"),
    (f"R JR {'9' * 5000} 0;", "E joint '9999"),
    (f"R JR 0 {'9' * 400};", "E angle (rad): expected a number of at most 64 characters"),
    (f"ZED SET {'9' * 400} 0;", "E joint: expected a whole number from"),
    ("nonsense;", "E unknown command 'nonsense'"),
    ("R JR 0 nan;", "E angle (rad): expected a finite number"),
    ("R JR 99 0;", "E joint 99"),
    (f"RS 50 {ZEROS} 1;", "E expected RS <ms>"),
    ("ZXX H;", "E unknown command 'ZXX'"),
    (f"RS 1e300 {ZEROS};", "E expected durations from 0 to 600000 ms"),
    ("S 0 1e308 0.1;", "E time-position: expected times from 0 to 3600 s"),
    ("ZED NEW;", "OK"),
    ("ZED UNDO;", "E nothing to undo"),
    ("ZMO NOPE;", "E ZMO: unknown action"),
]


def run_table(sock, table) -> list[str]:
    """Send the table's commands, in pieces that end before each ZMO STOP: a stop acts as soon as it
    is read, so the moves sent before it in the same piece would be refused."""
    replies, piece = [], []
    for command, _ in [*table, ("", "")]:
        if command.startswith("ZMO STOP") or not command:
            sock.sendall("".join(piece).encode())
            replies += read_lines(sock, len(piece), untagged=True)
            piece = []
        piece.append(command)
    return replies


def test_every_command_of_the_table_against_the_model(model_server):
    with socket.create_connection(model_server.address, timeout=20) as sock:
        replies = run_table(sock, MODEL_TABLE)
    assert len(replies) == len(MODEL_TABLE)
    for (command, expected), got in zip(MODEL_TABLE, replies, strict=True):
        assert got.startswith(expected), (command, got)


SIM_DIFFERENT = {  # what the simulated robot answers where the model-only backend cannot
    "UI;": "U 0 0", "UNC;": "& ", "GR;": "G ", "GIC;": "& ", "VG MU;": "V MU 0.9", "VS MU 0.5;": "OK",
}


def test_every_command_of_the_table_against_the_simulation():
    table = [(command, SIM_DIFFERENT.get(command, expected.replace("model only", "simulation")))
             for command, expected in MODEL_TABLE]
    with serving("sim:flat,stand") as server, socket.create_connection(server.address, timeout=30) as sock:
        replies = run_table(sock, table)
    assert len(replies) == len(table)
    for (command, expected), got in zip(table, replies, strict=True):
        assert got.startswith(expected), (command, got)


def test_editor_commands_make_teach_and_save_a_motion(model_server, tmp_path):
    path = tmp_path / "taught.json"
    with client_of(model_server) as client:
        client.editor("NEW")
        first = client.editor_touch({"bodyFront": 0.8})  # nothing taught yet: the push prior bends the legs
        index = model_server.editor.robot.joint_index
        assert abs(first[index["RanklePitch"]]) > 0.01 and first[index["RshoulderPitch"]] == 0.0
        client.pedal_down()
        assert client.editor_state()["teaching"] == "1"
        client.set_joint("RshoulderPitch", 0.5)
        assert client.pedal_up()
        client.editor("CURSOR", 1.0)
        client.editor("KEY")
        client.undo()
        client.redo()
        assert client.save(str(path)) == str(path)
        state = client.editor_state()
        assert state["dirty"] == "0" and state["keyframes"] == "2" and state["path"] == str(path)
        delta = client.editor_touch({"bodyFront": 0.8})  # the taught meaning now moves the shoulder
        assert delta[model_server.editor.robot.joint_index["RshoulderPitch"]] > 0.2  # (to its limit)
        with pytest.raises(ServerError, match="sensor 'noSuchFace'"):
            client.editor_touch({"noSuchFace": 0.5})
        with pytest.raises(ServerError, match="no-such-folder"):
            client.save(str(tmp_path / "no-such-folder" / "x.json"))
    document = json.loads(path.read_text())
    assert len(document["keyframes"]) == 2
    angle = document["keyframes"][0]["posture"]["RshoulderPitch"]
    assert angle == pytest.approx(0.5)


def settled_positions(client, timeout_s=3.0):
    """The robot's positions once two readings 50 ms apart agree (or after ``timeout_s``)."""
    deadline = time.monotonic() + timeout_s
    last = client.positions()
    while time.monotonic() < deadline:
        time.sleep(0.05)
        now = client.positions()
        if now == pytest.approx(last, abs=1e-9):
            return now
        last = now
    return last


def test_a_background_move_is_listed_and_killed_and_the_robot_holds(model_server):
    with client_of(model_server) as client:
        start = client.positions()
        pid = client.submit("RS", 3000, *([0.3] * N))
        listed = client.processes()
        assert [(p, command.split()[0]) for p, _, command in listed] == [(pid, "RS")]
        time.sleep(0.2)
        client.kill(pid)
        with pytest.raises(ServerError, match="killed"):
            client.result(pid)
        assert client.processes() == []
        held = settled_positions(client)  # a loaded machine may take a few ticks to hold
        time.sleep(0.15)
        assert client.positions() == pytest.approx(held, abs=1e-6)  # stopped where it was
        assert held != pytest.approx([0.3] * N, abs=0.01) and held != pytest.approx(start, abs=1e-3)


def test_a_client_that_goes_during_its_move_leaves_the_robot_holding(model_server):
    client = client_of(model_server)
    client.submit("RS", 3000, *([-0.3] * N))
    time.sleep(0.2)
    client._socket.close()  # gone, mid-move
    time.sleep(0.2)
    with client_of(model_server) as other:
        assert other.processes() == []
        held = other.positions()
        time.sleep(0.15)
        assert other.positions() == pytest.approx(held, abs=1e-6)


def test_continuous_readings_stream_until_stopped_and_two_clients_at_once(model_server):
    with client_of(model_server) as first, client_of(model_server) as second:
        readings = first.stream_positions()
        joint = second.stream("D", "JR", 2, -1)
        got = []
        for words in readings:
            got.append(words)
            assert second.call("D", "JR", 1)[:2] == ["JR", "1"]  # the other client is answered meanwhile
            if len(got) == 3:
                break
        assert all(w[:2] == ["JR", "-1"] and len(w) == N + 2 for w in got)
        assert next(iter(joint))[:2] == ["JR", "2"]
        assert len(first.processes()) == 2
        first.call("TD")  # stops the first client's readings only
        assert list(readings) == [] or all(w[0] == "JR" for w in readings)
        assert readings.ended and [p for p, c, _ in second.processes()] == [joint.pid]
        joint.stop()
        assert second.processes() == []


def test_a_client_killed_mid_stream_and_the_server_goes_on(model_server):
    sock = socket.create_connection(model_server.address)
    sock.sendall(b"D JR -1 -1;D JR 0 -1;")
    assert read_lines(sock, 1)[0].startswith("& ")
    time.sleep(0.1)
    sock.setsockopt(socket.SOL_SOCKET, socket.SO_LINGER, b"\x01\x00\x00\x00\x00\x00\x00\x00")
    sock.close()  # a reset, mid-stream
    time.sleep(0.2)
    with client_of(model_server) as client:
        assert client.processes() == []


def test_a_megabyte_line_without_terminator_is_refused_and_dropped(model_server):
    with socket.create_connection(model_server.address, timeout=10) as sock:
        sock.sendall(b"R JR 0 " + b"1" * (1 << 20))
        sock.sendall(b" still the same line;H;")
        replies = read_lines(sock, 2)
    assert replies[0].startswith("E line too long (more than 65536 bytes")
    assert replies[1].startswith("H ZSRV")
    still_answers(model_server)


@settings(max_examples=15, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(st.binary(max_size=300))
def test_random_bytes_get_error_lines_and_the_server_goes_on(model_server, data):
    data = data.replace(b"&", b"").replace(b"Z", b"z")  # no background work, no parser by accident
    replies = raw(model_server, data + b";HP;", data.count(b";") + 2)
    assert replies[-1].startswith("HP"), replies[-3:]
    assert all(line.endswith(";") for line in replies)
    still_answers(model_server)


def test_a_client_has_at_most_max_processes():
    with serving("model", max_processes=3) as server, client_of(server) as client:
        pids = [client.submit("D", "JR", -1, -1) for _ in range(3)]
        with pytest.raises(ServerError, match="too many processes"):
            client.stream("D", "JR", 0, -1)
        client.kill(pids[0])
        client.stream("D", "JR", 0, -1).stop()


def test_a_client_that_does_not_read_is_dropped_and_others_go_on():
    with serving("model", max_queued=50, stream_period_s=0.001) as server:
        slow = socket.socket()
        slow.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, 4096)
        slow.connect(server.address)
        slow.sendall(b"D JR -1 -1;" * 20)
        with client_of(server) as client:
            assert client.call("H")[0] == "H"  # known to the server now
            deadline = time.monotonic() + 20
            while len(server.clients) > 1 and time.monotonic() < deadline:
                assert client.call("D", "JR", 0)[0] == "JR"
            assert len(server.clients) == 1 and server.processes == {}
        slow.close()


def test_a_token_is_asked_first_and_the_client_cap_holds():
    with serving("model", token="s3cret", max_clients=2) as server:
        assert raw(server, b"H;", 1)[0].startswith("E authenticate first")
        assert raw(server, b"ZSRV AUTH wrong;H;", 2) == ["E wrong token;"]
        with client_of(server, token="s3cret") as first, client_of(server, token="s3cret") as second:
            assert first.call("H")[0] == "H" and second.call("HP") == ["HP"]
            assert raw(server, b"", 1)[0].startswith("E too many clients (at most 2)")


def test_the_simulated_robot_answers_the_table():
    with serving("sim:flat,stand") as server, client_of(server) as client:
        assert len(client.positions()) == N
        assert len(client.touch("I")) == server.editor.robot.n_sensors
        assert len(client.touch("I", [0, "bodyFront"])) == 2
        assert client.touch("N") == []  # on a stand, nothing touches
        assert client.call("UP") == ["U", "P"]
        matrix = np.array(client.imu("R")).reshape(3, 4)
        assert matrix[:, :3] @ matrix[:, :3].T == pytest.approx(np.eye(3), abs=1e-6)
        accel_gyro = client.imu("I")
        assert len(accel_gyro) == 6 and 9 < np.linalg.norm(accel_gyro[:3]) < 10.6
        assert len(client.imu("O")) == 2
        with client.stream("GOC") as imu:
            assert len(next(iter(imu))) == 3
        with client.stream("UIC", 3) as touch:
            assert len(next(iter(touch))) == 2
        client.sim_set("MU", 0.4)
        assert client.sim_get("MU") == pytest.approx(0.4)
        with pytest.raises(ServerError, match="expected a friction coefficient"):
            client.sim_set("MU", -1)
        client.sim_set("SLOPE", 5)
        assert client.sim_get("SLOPE") == pytest.approx(5)
        with pytest.raises(ServerError, match="expected one of MU"):
            client.sim_get("WIND")
        client.rotate("neck", 0.3)
        client.rotate_slowly(300, [0.0] * N)
        client.call("Y", "SS")
        client.call("Y", "PS", -1, 0.05, 2)
        pid = client.play(0, 1, -1)
        time.sleep(0.2)
        client.stop()
        assert client.result(pid) == ["OK", "stopped"]
        for command in ("R JI 0 1", "O 0 1 2 3", "ZSM VG 0 1 2"):
            with pytest.raises(ServerError, match="not supported by simulation"):
                client.call(*command.split())


def test_superseding_slow_moves(model_server):
    with client_of(model_server) as client:
        first = client.submit("ZMP", "R", 500, "a", *([0.1] * N))
        time.sleep(0.05)
        second = client.submit("ZMP", "R", 100, "b", *([0.0] * N))
        assert client.result(first) == ["R", "a", "superseded"]
        assert client.result(second) == ["R", "b"]


def test_the_window_thread_runs_the_editor_calls():
    """Robot → Serve: the server on its thread, the editor ticked by another (the GUI's) thread."""
    with serving("model", tick_editor=False) as server:
        editor = server.editor
        editor.calls.adopt()  # this test's thread plays the GUI thread
        done, result = threading.Event(), {}

        def script():
            with client_of(server) as client:
                client.set_joint("neck", 0.2)
                result["posture"] = client.editor_posture()
                result["reply"] = client.call("R", "JR", "neck", 0.1)
            done.set()
        threading.Thread(target=script).start()
        deadline = time.monotonic() + 10
        while not done.is_set() and time.monotonic() < deadline:
            editor.tick()
            time.sleep(0.016)
        assert done.is_set()
        assert result["posture"][0] == pytest.approx(0.2) and result["reply"] == ["OK"]
        assert editor.posture()[0] == pytest.approx(0.2)


def test_main_py_serve_prints_its_address_and_refuses_an_open_host_without_token():
    import subprocess
    import sys

    from conftest import ROOT

    refused = subprocess.run([sys.executable, "main.py", "serve", "--host", "0.0.0.0", "--port", "0"], cwd=ROOT,
                             capture_output=True, text=True, timeout=60)
    assert refused.returncode == 2 and "give a --token" in refused.stderr
    process = subprocess.Popen([sys.executable, "main.py", "serve", "--port", "0"], cwd=ROOT, text=True,
                               stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    try:
        first = process.stdout.readline().strip()
        assert first.startswith("listening on 127.0.0.1:")
        with AsciiClient(port=int(first.rsplit(":", 1)[1])) as client:
            assert client.call("D", "JR", -1)[:2] == ["JR", "-1"]
    finally:
        process.terminate()
        assert process.wait(timeout=10) == 0


def test_the_readme_client_example_runs(model_server, tmp_path):
    from conftest import ROOT

    readme = (ROOT / "README.md").read_text()
    section = readme.split("<!-- section: server (issue 16) -->", 1)[1]
    code = section.split("```python", 1)[1].split("```", 1)[0]
    code = code.replace("port=7650", f"port={model_server.address[1]}")
    code = code.replace('"taught.json"', repr(str(tmp_path / "taught.json")))
    with client_of(model_server) as client:
        client.editor("NEW")
    exec(compile(code, "README.md", "exec"), {})
    assert (tmp_path / "taught.json").exists()


def test_a_command_that_blocks_its_client_is_listed_and_killed_by_another(model_server):
    with client_of(model_server) as player, client_of(model_server) as other:
        player.call("Y", "SS")
        player.call("Y", "PS", -1, 0.1, 1)
        player.send("L", 0, 1, -1)  # forever, and synchronous: this client waits
        deadline = time.monotonic() + 5
        while not other.processes() and time.monotonic() < deadline:
            time.sleep(0.02)
        [(pid, name, command)] = other.processes()
        assert command == "L 0 1 -1" and name != "c0"
        other.kill(pid)
        with pytest.raises(ServerError, match="killed"):
            _checked_reply(player)
        player.call("Y", "SF")
        assert other.processes() == []


def _checked_reply(client):
    from app.server.client import _checked

    return _checked(client.reply())


def test_a_client_that_closes_its_side_still_gets_its_replies(model_server):
    with socket.create_connection(model_server.address, timeout=10) as sock:
        sock.sendall(b"D JR -1;" * 50 + b"ZED STATE;")
        sock.shutdown(socket.SHUT_WR)  # e.g. `printf '...' | nc -N`
        replies = read_lines(sock, 52)
    assert len(replies) == 51 and replies[-1].startswith("STATE keyframes")
