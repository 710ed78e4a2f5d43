"""The ASCII protocol byte for byte, the emulator, and the serial backend over a real pty."""

import contextlib
import math
import time

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from robot.emulators.pty_robot import EmulatedRobot, PtyEmulator
from robot.safety import SafetyLayer
from robot.serial import ascii_protocol as ap
from robot.serial.ascii_backend import AsciiSerialBackend
from robot.serial.errors import MalformedReply
from robot.skin import Calibration, TouchSegmenter, limb_joints, limbs_held


def test_commands_byte_for_byte():
    assert ap.power(3, False) == b"P 3 0;"
    assert ap.power(ap.ALL, True) == b"P -1 1;"
    assert ap.move_joint(4, 0.5) == b"R JR 4 0.5;"
    assert ap.move_joint(0, -1.2345678) == b"R JR 0 -1.234568;"
    assert ap.move_all(250, [0.0, -0.25, 1.0]) == b"RS 250 0 -0.25 1;"
    assert ap.read_joint() == b"D JR -1;"
    assert ap.read_joint(7) == b"D JR 7;"
    assert ap.read_touch() == b"U I;"
    assert ap.stream_touch() == b"UC I;" and ap.stop_touch_stream() == b"TU;"
    assert ap.read_orientation() == b"G R;" and ap.read_imu() == b"G I;"
    assert ap.help_command() == b"H;"
    with pytest.raises(ValueError):
        ap.move_joint(0, math.nan)


def test_replies_are_parsed_and_checked():
    assert ap.parse_positions(ap.decode(b"JR -1 0.1 -0.2 0"), 3) == [0.1, -0.2, 0.0]
    with pytest.raises(MalformedReply, match="expected 3 joint angles, found 2"):
        ap.parse_positions(ap.decode(b"JR -1 0.1 0.2"), 3)
    with pytest.raises(MalformedReply, match="numbers"):
        ap.parse_touch(ap.decode(b"U 1 x 3"), 3)
    with pytest.raises(MalformedReply, match="not ASCII"):
        ap.decode(b"JR \xff")
    assert ap.parse_orientation(ap.decode(b"G 0 0.1 -0.2")) == [0.0, 0.1, -0.2]


def test_reader_splits_at_terminators_and_survives_floods():
    reader = ap.MessageReader()
    assert reader.feed(b"OK;JR 1 0.") == [b"OK"]
    assert reader.feed(b"5;U") == [b"JR 1 0.5"]
    assert reader.feed(b"x" * 5000) == []
    assert reader.dropped > 4000
    assert reader.feed(b"OK;") == [b"OK"]


@settings(max_examples=200, deadline=None)
@given(st.binary(max_size=300))
def test_random_bytes_never_crash_the_reader_or_the_decoder(data):
    reader = ap.MessageReader()
    for message in reader.feed(data):
        with contextlib.suppress(MalformedReply):
            ap.decode(message)


@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(st.binary(max_size=120))
def test_the_emulator_answers_garbage_with_an_error_and_goes_on(vision4g, data):
    robot = EmulatedRobot(vision4g, scan_s=0.0)
    for message in ap.MessageReader().feed(data + b";"):
        reply, _ = robot.answer(message, time.monotonic())
        assert reply.endswith(b";")
        decoded = ap.decode(reply[:-1])
        assert decoded.name in ("E", "OK", "JR", "U", "G", "H")
    reply, _ = robot.answer(b"D JR -1", time.monotonic())
    assert len(ap.parse_positions(ap.decode(reply[:-1]), 22)) == 22


# -- end to end over a pseudo-terminal -------------------------------------------------------------

@pytest.fixture
def emulator(vision4g):
    with PtyEmulator(EmulatedRobot(vision4g, scan_s=0.005)) as server:
        yield server


@pytest.fixture
def serial_backend(vision4g, emulator):
    backend = AsciiSerialBackend(vision4g, emulator.device, timeout_s=0.3, cycle_s=0.01)
    backend.connect()
    deadline = time.monotonic() + 5
    while backend.cycles < 2 and time.monotonic() < deadline:
        time.sleep(0.01)
    yield backend
    backend.close()


def wait_for(predicate, seconds=3.0):
    deadline = time.monotonic() + seconds
    while time.monotonic() < deadline:
        if predicate():
            return True
        time.sleep(0.01)
    return False


def test_the_serial_backend_reads_and_moves_the_emulated_robot(vision4g, emulator, serial_backend):
    assert serial_backend.cycles >= 2, serial_backend.last_problem
    state = serial_backend.latest_state()
    assert state.posture == pytest.approx(vision4g.default_posture, abs=1e-5)
    target = vision4g.default_posture.copy()
    target[vision4g.joint_index["RshoulderPitch"]] = -1.0
    serial_backend.command(target, 0.2)
    assert wait_for(lambda: abs(serial_backend.latest_state().posture[2] + 1.0) < 0.01)


def test_the_skin_is_calibrated_and_touches_are_reported(vision4g, emulator, serial_backend):
    robot = emulator.robot
    serial_backend.calibration = Calibration(robot.touch_offset.copy(), robot.touch_range.copy())
    sensor = vision4g.sensor_index["bodyFront"]
    robot.press(sensor, 0.6)
    assert wait_for(lambda: serial_backend.latest_state().touch[sensor] > 0.5)
    assert serial_backend.latest_state().touch[sensor] == pytest.approx(0.6, abs=0.01)
    robot.press(sensor, 0.1)  # below 20 % of the range: no touch
    assert wait_for(lambda: serial_backend.latest_state().touch[sensor] == 0.0)


def test_a_powered_off_joint_moved_by_hand_is_read_back_and_held(vision4g, emulator, serial_backend):
    joint = vision4g.joint_index["LelbowRoll"]
    mask = np.ones(22, dtype=bool)
    mask[joint] = False
    serial_backend.set_power(mask)
    assert wait_for(lambda: not emulator.robot.powered[joint])
    emulator.robot.by_hand(joint, -0.9)
    assert wait_for(lambda: abs(serial_backend.latest_state().posture[joint] + 0.9) < 1e-4)
    serial_backend.set_power(np.ones(22, dtype=bool))
    assert wait_for(lambda: emulator.robot.powered[joint])
    time.sleep(0.1)
    assert serial_backend.latest_state().posture[joint] == pytest.approx(-0.9, abs=1e-3)


def test_a_vanished_port_is_reported_and_the_watchdog_stops(vision4g, emulator):
    backend = AsciiSerialBackend(vision4g, emulator.device, timeout_s=0.1, cycle_s=0.01)
    layer = SafetyLayer(backend, vision4g, watchdog_s=0.3)
    layer.connect()
    try:
        assert wait_for(lambda: backend.cycles > 2)
        assert layer.check()
        problems = backend.problems
        emulator.stop()  # the cable is pulled
        assert wait_for(lambda: backend.problems > problems)
        assert any(word in str(backend.last_problem) for word in ("PortLost", "ReplyTimeout"))
        assert not backend.last_problem.fatal
        assert wait_for(lambda: not layer.check(), seconds=3)
        assert "stopped answering" in layer.stop_reason
    finally:
        layer.close()


def test_a_port_that_does_not_exist_never_blocks(vision4g):
    backend = AsciiSerialBackend(vision4g, "/dev/does-not-exist")
    start = time.monotonic()
    backend.connect()
    backend.command(vision4g.default_posture, 0.1)
    backend.latest_state()
    assert time.monotonic() - start < 0.2
    assert wait_for(lambda: "cannot open" in str(backend.last_problem))
    backend.close()


# -- calibration and segmentation ----------------------------------------------------------------

def test_calibration_from_rest_and_pressed_samples():
    rest = np.array([[100, 50], [104, 54]])
    pressed = np.array([[700, 54], [702, 460]])
    cal = Calibration.from_samples(rest, pressed)
    assert cal.offset == pytest.approx([102, 52]) and cal.range == pytest.approx([600, 408])
    assert cal.normalise([402, 52]) == pytest.approx([0.5, 0.0])
    assert cal.normalise([200, 52])[0] == 0.0  # 16 % of the range: below the 20 % threshold


def test_calibration_file_round_trip_and_bad_file(tmp_path):
    from robot.errors import InputError

    cal = Calibration(np.array([1.0, 2.0]), np.array([10.0, 20.0]))
    cal.save(tmp_path / "skin.json")
    assert Calibration.load(tmp_path / "skin.json", 2).range == pytest.approx([10, 20])
    with pytest.raises(InputError, match="expected 3 values"):
        Calibration.load(tmp_path / "skin.json", 3)


def test_segmenter_reports_peak_intensities_when_all_are_released():
    seg = TouchSegmenter(3)
    assert seg.feed([0, 0, 0], 0.0) is None
    assert seg.feed([0.3, 0, 0], 0.1) is None
    assert seg.feed([0.6, 0.4, 0], 0.2) is None
    assert seg.feed([0, 0.5, 0], 0.3) is None
    pattern = seg.feed([0, 0, 0], 0.4)
    assert pattern.intensities == pytest.approx([0.6, 0.5, 0])
    assert (pattern.started_s, pattern.ended_s) == (0.1, 0.4)
    assert not seg.active


def test_holding_both_sides_of_a_limb(neony):
    pressed = np.zeros(neony.n_sensors, dtype=bool)
    pressed[neony.sensor_index["rHandpalmT"]] = True
    assert limbs_held(neony, pressed) == []
    pressed[neony.sensor_index["rHandtopB"]] = True
    assert limbs_held(neony, pressed) == ["right arm"]
    assert [neony.joint_names[j] for j in limb_joints(neony, "right arm")] == [
        "RshoulderPitch", "RshoulderRoll", "RelbowRoll"]


# -- hostile input: the emulator and the backend thread go on --------------------------------------

def exchange(device, data, replies, seconds=2.0):
    """Write ``data`` to the emulator and read ``replies`` replies (fewer when none come in time)."""
    import serial

    port = serial.serial_for_url(device, timeout=0.01)
    reader, out = ap.MessageReader(), []
    try:
        port.write(data)
        deadline = time.monotonic() + seconds
        while len(out) < replies and time.monotonic() < deadline:
            out.extend(reader.feed(port.read(max(1, port.in_waiting))))
        time.sleep(0.05)
        out.extend(reader.feed(port.read(port.in_waiting)))  # nothing more must come
    finally:
        port.close()
    return out


def test_a_non_finite_angle_is_refused_and_the_emulator_keeps_working(emulator):
    for bad in (b"R JR 0 nan;", b"R JR 0 inf;", b"R JR 0 -inf;"):
        replies = exchange(emulator.device, bad + b"D JR 0;", 2)
        assert replies[0].startswith(b"E ") and "finite" in replies[0].decode()
        angle = ap.decode(replies[1]).numbers(1)[0]
        assert math.isfinite(angle)
    assert np.isfinite(emulator.robot.position).all() and np.isfinite(emulator.robot.target).all()


@pytest.mark.parametrize("garbage", [b"xyzzy", b"HELLO world", b"\x00\xff G \x12", b"x" * 5000],
                         ids=["letters", "words", "binary", "past the length cap"])
def test_garbage_without_a_terminator_gets_one_error_and_the_next_command_is_answered(emulator, garbage):
    replies = exchange(emulator.device, garbage + b"D JR -1;", 2)
    assert len(replies) == 2, replies
    assert replies[0].startswith(b"E ")
    assert len(ap.parse_positions(ap.decode(replies[1]), 22)) == 22


def wait_cycles(backend, more=3, seconds=3.0):
    start = backend.cycles
    return wait_for(lambda: backend.cycles >= start + more, seconds)


@pytest.mark.parametrize("case", ["NaN target", "infinite duration", "None", "wrong length"])
def test_the_backend_thread_reports_bad_commands_and_goes_on(vision4g, serial_backend, case):
    target = vision4g.default_posture.copy()
    bad = {"NaN target": (np.where(np.arange(22) == 2, np.nan, target), 0.2),
           "infinite duration": (target, math.inf),
           "None": (None, 0.2),
           "wrong length": (target[:5], 0.2)}[case]
    problems = serial_backend.problems
    serial_backend.command(*bad)
    assert wait_cycles(serial_backend), "the backend thread stopped"
    assert serial_backend.problems > problems and "UnsafeCommand" in str(serial_backend.last_problem)
    assert serial_backend.alive
    target[vision4g.joint_index["RshoulderPitch"]] = -1.0
    serial_backend.command(target, 0.1)
    assert wait_for(lambda: abs(serial_backend.latest_state().posture[2] + 1.0) < 0.01)
    assert np.isfinite(serial_backend.latest_state().posture).all()


def read_all(fd):
    import os
    import select

    data = b""
    while select.select([fd], [], [], 0.05)[0]:
        data += os.read(fd, 4096)
    return data


def test_a_lost_robot_is_identified_before_writing_and_found_under_a_new_path(vision4g, tmp_path):
    import os
    import tty

    link = tmp_path / "robot"  # the path the user chose; after the loss a terminal owns it
    first = PtyEmulator(EmulatedRobot(vision4g, scan_s=0.002)).start()
    link.symlink_to(first.device)
    elsewhere: list[str] = []
    backend = AsciiSerialBackend(vision4g, str(link), timeout_s=0.2, cycle_s=0.01)
    backend.find_ports = lambda: elsewhere  # where else the robot may appear (a USB one: by serial number)
    terminal_master, terminal = os.openpty()
    tty.setraw(terminal)
    second = None
    backend.connect()
    try:
        assert wait_for(lambda: backend.cycles > 2), backend.last_problem
        first.stop()  # unplugged ...
        link.unlink()
        link.symlink_to(os.ttyname(terminal))  # ... and the old path now leads to a terminal
        wait_for(lambda: "not the robot" in str(backend.last_problem))
        written = read_all(terminal_master)
        assert written and set(written.split(b";")) <= {b"H", b""}, written[:80]  # only the handshake
        second = PtyEmulator(EmulatedRobot(vision4g, scan_s=0.002)).start()  # back, under a new path
        elsewhere.append(second.device)
        assert wait_for(lambda: backend.port_path == second.device, seconds=5), backend.last_problem
        assert wait_cycles(backend)
        target = vision4g.default_posture.copy()
        target[vision4g.joint_index["RshoulderPitch"]] = -1.0
        backend.command(target, 0.1)
        assert wait_for(lambda: abs(second.robot.position[2] + 1.0) < 0.01)
        assert set(read_all(terminal_master).split(b";")) <= {b"H", b""}
    finally:
        backend.close()
        for server in (first, second):
            if server is not None:
                server.stop()
        os.close(terminal_master)
        os.close(terminal)


def test_a_usb_robot_is_looked_for_by_its_serial_number_and_other_devices_are_not_opened(vision4g, monkeypatch):
    from types import SimpleNamespace

    from robot.serial import port_backend

    ports = [SimpleNamespace(device="/dev/ttyUSB0", serial_number="OTHER"),
             SimpleNamespace(device="/dev/ttyUSB3", serial_number="A9XK2")]
    monkeypatch.setattr(port_backend.list_ports, "comports", lambda: ports)
    opened = []

    def cannot_open(path, **_):
        opened.append(path)
        raise port_backend.serial.SerialException("busy")

    monkeypatch.setattr(port_backend.serial, "serial_for_url", cannot_open)
    backend = AsciiSerialBackend(vision4g, "/dev/ttyUSB0")
    backend.serial_number = "A9XK2"  # as recorded when the robot was first found on /dev/ttyUSB0
    assert backend._candidates() == ["/dev/ttyUSB0", "/dev/ttyUSB3"]
    backend._worker._stop.clear()  # as inside the running thread
    reported = []
    backend._fail = lambda exc: reported.append(str(exc))
    assert backend._open_robot() is None
    assert opened == ["/dev/ttyUSB3"]  # /dev/ttyUSB0 now holds another device: never opened
    assert "USB serial number OTHER, expected A9XK2" in reported[0]


@settings(max_examples=200, deadline=None)
@given(st.binary(max_size=60), st.sampled_from([b"D JR -1", b"RS 10 0", b"G R", b"H", b"TU", b"UC I"]))
def test_garbage_is_cut_off_before_the_next_command_and_nothing_else_is_lost(garbage, command):
    message = garbage + command
    cut, rest = ap.split_garbage(message)
    assert cut + rest in (message, message.lstrip())
    assert rest.endswith(command)  # the command is never swallowed by the garbage
