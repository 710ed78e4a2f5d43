"""DYNAMIXEL Protocol 2.0: packets against the e-manual's examples, CRC, stuffing, the backend
against the emulator over a pty."""

import contextlib
import time

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from servo_clients import emulate, first_packet, wait_for_cycles

from robot.emulators.pty_robot import EmulatedRobot, PtyEmulator
from robot.serial import dynamixel as dx
from robot.serial.dynamixel_backend import DynamixelBackend
from robot.serial.errors import ChecksumError, MalformedReply


def h(text):
    return bytes.fromhex(text)


def test_packets_match_the_published_examples():
    assert dx.ping(1) == h("ff ff fd 00 01 03 00 01 19 4e")
    assert dx.packet(1, dx.STATUS, h("00 06 04 26")) == h("ff ff fd 00 01 07 00 55 00 06 04 26 65 5d")
    assert dx.write(1, 116, (512).to_bytes(4, "little")) == h("ff ff fd 00 01 09 00 03 74 00 00 02 00 00 ca 89")
    assert dx.sync_write(116, 4, {1: 150, 2: 170}) == h(
        "ff ff fd 00 fe 11 00 83 74 00 04 00 01 96 00 00 00 02 aa 00 00 00 82 87")
    assert dx.sync_read(132, 4, [1, 2]) == h("ff ff fd 00 fe 09 00 82 84 00 04 00 01 02 ce fa")
    assert dx.crc16(b"123456789") == 0xFEE8  # the standard check value of this CRC


def test_status_is_parsed_and_damage_detected():
    status = dx.parse_status(h("ff ff fd 00 01 07 00 55 00 06 04 26 65 5d"))
    assert (status.servo_id, status.error, status.parameters) == (1, 0, h("06 04 26"))
    with pytest.raises(ChecksumError):
        dx.parse_status(h("ff ff fd 00 01 07 00 55 00 06 04 27 65 5d"))
    with pytest.raises(MalformedReply):
        dx.parse_status(h("ff ff fd 00 01 09 00 55 00"))


@settings(max_examples=100, deadline=None)
@given(st.binary(max_size=40), st.integers(0, 252))
def test_byte_stuffing_round_trips_any_parameters(params, servo_id):
    raw = dx.packet(servo_id, dx.WRITE, params)
    assert b"\xff\xff\xfd" not in raw[4:].replace(b"\xff\xff\xfd\xfd", b"")
    assert dx.parse(raw) == (servo_id, dx.WRITE, params)


@settings(max_examples=150, deadline=None)
@given(st.binary(max_size=200))
def test_random_bytes_never_crash_the_splitter(data):
    buffer = bytearray(data)
    for raw in dx.split_packets(buffer):
        with contextlib.suppress(ChecksumError, MalformedReply):
            dx.parse(raw)


def test_tick_conversion_uses_offset_and_direction(vision4g):
    from robot.description import ServoSpec

    servo = ServoSpec("x", 3, offset_rad=0.1, direction=-1)
    assert dx.to_ticks(0.0, servo) == round(2048 + 0.1 * 4096 / (2 * np.pi))
    assert dx.from_ticks(dx.to_ticks(0.7, servo), servo) == pytest.approx(0.7, abs=2 * np.pi / 4096)
    assert dx.to_ticks(0.0, servo, 1024) == round(512 + 0.1 * 1024 / (2 * np.pi))  # a coarser servo


def test_the_backend_drives_the_emulated_bus(vision4g):
    with PtyEmulator(EmulatedRobot(vision4g), protocol="dynamixel") as server:
        backend = DynamixelBackend(vision4g, server.device, timeout_s=0.2, cycle_s=0.005)
        backend.connect()
        try:
            wait_for_cycles(backend)
            assert backend.latest_state().posture == pytest.approx(vision4g.default_posture, abs=0.003)
            target = vision4g.default_posture.copy()
            target[vision4g.joint_index["LshoulderPitch"]] = -0.8
            backend.command(target, 0.2)
            deadline = time.monotonic() + 3
            while abs(backend.latest_state().posture[5] + 0.8) > 0.005 and time.monotonic() < deadline:
                time.sleep(0.01)
            assert backend.latest_state().posture[5] == pytest.approx(-0.8, abs=0.005)
            mask = np.ones(22, dtype=bool)
            mask[5] = False
            backend.set_power(mask)
            deadline = time.monotonic() + 2
            while server.robot.powered[5] and time.monotonic() < deadline:
                time.sleep(0.01)
            assert not server.robot.powered[5]
        finally:
            backend.close()


# -- hostile input: resynchronise, report, go on ----------------------------------------------------

CORRUPT_HEADER = dx.HEADER + bytes([1, 0xFF, 0xFF])  # id 1, length 65535


def test_the_splitter_resynchronises_after_a_corrupt_length():
    status = dx.packet(1, dx.STATUS, h("00 06 04 26"))
    buffer = bytearray(CORRUPT_HEADER + b"\x03\x40" + status)
    assert dx.split_packets(buffer) == [status]
    small = dx.HEADER + bytes([1, 0x80, 0x00])  # a plausible length, but the next header came first
    buffer = bytearray(small + b"\x03" + status + status[:5])
    assert dx.split_packets(buffer) == [status]
    buffer.extend(status[5:])
    assert dx.split_packets(buffer) == [status]


def test_a_corrupt_header_costs_the_emulator_one_packet(vision4g):
    import serial

    with PtyEmulator(EmulatedRobot(vision4g), protocol="dynamixel") as server:
        port = serial.serial_for_url(server.device, timeout=0.01)
        try:
            servo_id = vision4g.servos[vision4g.joint_names[0]].id
            port.write(CORRUPT_HEADER + dx.ping(servo_id))
            buffer, found = bytearray(), []
            deadline = time.monotonic() + 0.5
            while not found and time.monotonic() < deadline:
                buffer.extend(port.read(64))
                found = dx.split_packets(buffer)
            assert found and dx.parse_status(found[0]).servo_id == servo_id
        finally:
            port.close()


def start_backend(vision4g, server):
    backend = DynamixelBackend(vision4g, server.device, timeout_s=0.1, cycle_s=0.005)
    backend.connect()
    wait_for_cycles(backend)
    return backend


def damage_sync_reads(server, damage, times=3):
    """The next ``times`` SYNC READ replies of the emulated bus pass through ``damage``."""
    answer, left = server.bus._answer, [times]

    def damaged(servo_id, instruction, params):
        replies = answer(servo_id, instruction, params)
        if instruction == dx.SYNC_READ and left[0] > 0:
            left[0] -= 1
            return damage(replies)
        return replies

    server.bus._answer = damaged
    return left


def one_byte(replies):
    raw = replies[0]
    return [dx.packet(raw[4], dx.STATUS, b"\x00\x07")] + replies[1:]


DAMAGE = {
    "unexpected id": lambda replies: [dx.packet(200, dx.STATUS, b"\x00" + bytes(4))] + replies,
    "duplicate id": lambda replies: replies[:1] + replies,
    "missing and duplicate": lambda replies: replies[:1] + replies[:-1],
    "1-byte status": one_byte,
    "corrupt header": lambda replies: [CORRUPT_HEADER] + replies,
}


@pytest.mark.parametrize("case", list(DAMAGE))
def test_damaged_status_packets_are_reported_and_the_backend_goes_on(vision4g, case):
    with PtyEmulator(EmulatedRobot(vision4g), protocol="dynamixel") as server:
        backend = start_backend(vision4g, server)
        try:
            problems = backend.problems
            left = damage_sync_reads(server, DAMAGE[case])
            postures = []
            deadline = time.monotonic() + 3
            while (left[0] or len(postures) < 20) and time.monotonic() < deadline:
                postures.append(backend.latest_state().posture)
                time.sleep(0.005)
            assert left[0] == 0 and backend.alive
            if case == "corrupt header":  # skipped within the cycle: nothing lost to report
                assert backend.problems == problems, backend.last_problem
            else:
                assert backend.problems > problems, "the damage went unnoticed"
            assert np.max(np.abs(np.array(postures) - vision4g.default_posture)) < 0.01  # never -180 deg
            cycles = backend.cycles
            deadline = time.monotonic() + 1
            while backend.cycles < cycles + 5 and time.monotonic() < deadline:
                time.sleep(0.01)
            assert backend.cycles >= cycles + 5, backend.last_problem  # within a few cycles all is well again
        finally:
            backend.close()


def test_a_device_that_does_not_answer_the_ping_gets_nothing_but_pings(vision4g):
    import os
    import select
    import tty

    master, slave = os.openpty()  # a terminal, say, where the bus was expected
    tty.setraw(slave)
    backend = DynamixelBackend(vision4g, os.ttyname(slave), timeout_s=0.05, cycle_s=0.005)
    backend.connect()
    try:
        deadline = time.monotonic() + 3
        while "not the robot" not in str(backend.last_problem) and time.monotonic() < deadline:
            time.sleep(0.01)
        written = bytearray()
        while select.select([master], [], [], 0.05)[0]:
            written += os.read(master, 4096)
        packets = dx.split_packets(written)
        assert packets and {dx.parse(raw)[1] for raw in packets} == {dx.PING}
        assert "not the robot" in str(backend.last_problem) and backend.cycles == 0
    finally:
        backend.close()
        os.close(master)
        os.close(slave)


# -- ROBOTIS's own dynamixel-sdk as the client: byte for byte, and over a pty ----------------------

sdk = pytest.importorskip("dynamixel_sdk")


def sdk_bytes(send) -> bytes:
    return first_packet(sdk.PacketHandler(2.0), send)


def test_our_packets_are_the_sdks_byte_for_byte():
    assert dx.ping(3) == sdk_bytes(lambda ph, port: ph.ping(port, 3))
    assert dx.read(3, 132, 4) == sdk_bytes(lambda ph, port: ph.readTx(port, 3, 132, 4))
    assert dx.torque(7, False) == sdk_bytes(lambda ph, port: ph.write1ByteTxOnly(port, 7, 64, 0))
    assert dx.write(1, 116, (2100).to_bytes(4, "little")) == sdk_bytes(
        lambda ph, port: ph.write4ByteTxOnly(port, 1, 116, 2100))
    assert dx.sync_read(132, 4, [1, 2, 5]) == sdk_bytes(
        lambda ph, port: ph.syncReadTx(port, 132, 4, [1, 2, 5], 3, False))
    values = {1: 150, 2: 4095, 9: 0}
    params = [b for sid, v in values.items() for b in [sid, *v.to_bytes(4, "little")]]
    assert dx.sync_write(116, 4, values) == sdk_bytes(
        lambda ph, port: ph.syncWriteTxOnly(port, 116, 4, params, len(params)))


@settings(max_examples=100, deadline=None)
@given(st.integers(0, 252), st.integers(0, 700), st.binary(min_size=1, max_size=30))
def test_any_write_is_the_sdks_packet(servo_id, address, data):
    data = data.replace(b"\xff\xff\xfd", b"\xff\xfe\xfd")
    assert dx.write(servo_id, address, data) == sdk_bytes(
        lambda ph, port: ph.writeTxOnly(port, servo_id, address, len(data), list(data)))


def test_a_header_in_the_data_is_stuffed_where_sdk_4_1_0_sends_it_bare():
    """The SDK's addStuffing returns the stuffed packet, but its txPacket drops the return value,
    so FF FF FD in a write goes out unstuffed; ours follows the e-manual (FF FF FD FD)."""
    data = b"\xff\xff\xfd\x00\x01"
    ours = dx.write(1, 224, data)
    theirs = sdk_bytes(lambda ph, port: ph.writeTxOnly(port, 1, 224, len(data), list(data)))
    assert ours[7:-2] == b"\x03\xe0\x00\xff\xff\xfd\xfd\x00\x01"
    assert theirs[7:-2] == ours[7:-2].replace(b"\xff\xff\xfd\xfd", b"\xff\xff\xfd")
    assert dx.parse(ours) == (1, dx.WRITE, b"\xe0\x00" + data)


@pytest.fixture()
def sdk_bus(monkeypatch):
    """(SDK port, SDK packet handler) on ``main.py emulate --protocol dynamixel`` at 1 Mbaud."""
    # the SDK waits 2 x LATENCY_TIMER + 2 ms for a status (the USB adapter's latency timer, 16 ms by
    # default); an emulator on a machine shared by many processes is given the latency of a slow one
    monkeypatch.setattr(sdk.port_handler, "LATENCY_TIMER", 100)
    with emulate("--protocol", "dynamixel", "--robot", "vision4g") as device:
        port = sdk.PortHandler(device)
        assert port.openPort() and port.setBaudRate(1_000_000)
        try:
            yield port, sdk.PacketHandler(2.0)
        finally:
            port.closePort()


def ok(result):
    """The value of an SDK ...TxRx call that must succeed (comm result 0, error byte 0)."""
    *value, comm, error = result if isinstance(result, tuple) else (result,)
    assert (comm, error) == (sdk.COMM_SUCCESS, 0), (comm, error)
    return value[0] if value else None


def test_the_sdk_pings_and_reads_any_item_of_the_control_table(sdk_bus, vision4g):
    port, ph = sdk_bus
    ids = [vision4g.servos[j].id for j in vision4g.joint_names]
    for servo_id in ids:
        assert ok(ph.ping(port, servo_id)) == 1020  # XM430-W350
    assert ph.ping(port, 99)[1] == sdk.COMM_RX_TIMEOUT  # no servo 99: nothing answers
    assert sorted(ph.broadcastPing(port)[0]) == sorted(ids)
    servo = vision4g.servos[vision4g.joint_names[3]]
    expected = dx.to_ticks(vision4g.default_posture[3], servo)
    assert ok(ph.read4ByteTxRx(port, servo.id, 132)) == expected
    assert ok(ph.read4ByteTxRx(port, servo.id, 116)) == expected  # the goal is where it stands
    assert ok(ph.read2ByteTxRx(port, servo.id, 0)) == 1020
    assert ok(ph.read1ByteTxRx(port, servo.id, 7)) == servo.id
    assert ok(ph.read1ByteTxRx(port, servo.id, 64)) == 1
    assert ok(ph.read1ByteTxRx(port, servo.id, 9)) == 250  # return delay time, the factory default
    assert ok(ph.read2ByteTxRx(port, servo.id, 144)) == 120  # 12.0 V
    data = ok(ph.readTxRx(port, servo.id, 0, 147))  # the whole table in one READ
    assert len(data) == 147 and data[7] == servo.id
    assert int.from_bytes(bytes(data[132:136]), "little") == expected


def test_the_sdk_gets_the_servos_error_numbers(sdk_bus, vision4g):
    port, ph = sdk_bus
    servo_id = vision4g.servos[vision4g.joint_names[2]].id
    assert ph.write4ByteTxRx(port, servo_id, 132, 100) == (sdk.COMM_SUCCESS, 7)  # read only: access error
    assert ph.write1ByteTxRx(port, servo_id, 9, 0) == (sdk.COMM_SUCCESS, 7)  # EEPROM with torque on
    assert ph.write2ByteTxRx(port, servo_id, 116, 0) == (sdk.COMM_SUCCESS, 5)  # half of goal position
    assert ph.write1ByteTxRx(port, servo_id, 68, 3) == (sdk.COMM_SUCCESS, 4)  # status return level 0..2
    assert ph.readTxRx(port, servo_id, 660, 4)[1:] == (sdk.COMM_SUCCESS, 7)  # past the end of the table
    ok(ph.write1ByteTxRx(port, servo_id, 64, 0))
    assert ok(ph.read1ByteTxRx(port, servo_id, 64)) == 0
    ok(ph.write1ByteTxRx(port, servo_id, 9, 0))  # EEPROM with torque off
    ok(ph.write4ByteTxRx(port, servo_id, 48, 3000))  # max position limit
    assert ok(ph.read1ByteTxRx(port, servo_id, 9)) == 0
    ok(ph.write1ByteTxRx(port, servo_id, 64, 1))
    assert ph.write4ByteTxRx(port, servo_id, 116, 3500) == (sdk.COMM_SUCCESS, 6)  # beyond the limit


def test_a_write_moves_the_servo_at_its_profile_velocity(sdk_bus, vision4g):
    port, ph = sdk_bus
    servo = vision4g.servos["LshoulderPitch"]
    goal = dx.to_ticks(-0.6, servo)
    ok(ph.write4ByteTxRx(port, servo.id, 112, 100))  # 100 x 0.229 rev/min = 2.4 rad/s
    ok(ph.write4ByteTxRx(port, servo.id, 116, goal))
    assert ok(ph.read1ByteTxRx(port, servo.id, 122)) == 1  # moving
    velocity = ok(ph.read4ByteTxRx(port, servo.id, 128))
    assert abs(int.from_bytes(velocity.to_bytes(4, "little"), "little", signed=True)) == 100
    deadline = time.monotonic() + 3
    while ok(ph.read4ByteTxRx(port, servo.id, 132)) != goal and time.monotonic() < deadline:
        time.sleep(0.01)
    assert ok(ph.read4ByteTxRx(port, servo.id, 132)) == goal
    assert ok(ph.read1ByteTxRx(port, servo.id, 122)) == 0
    assert ok(ph.read4ByteTxRx(port, servo.id, 116)) == goal


def test_the_sdks_group_sync_and_bulk_read_and_write(sdk_bus, vision4g):
    port, ph = sdk_bus
    servos = [vision4g.servos[j] for j in vision4g.joint_names]
    goals = {s.id: dx.to_ticks(a + 0.2, s) for s, a in zip(servos, vision4g.clamp(vision4g.default_posture - 0.2),
                                                            strict=True)}
    writer = sdk.GroupSyncWrite(port, ph, 116, 4)
    for servo_id, ticks in goals.items():
        assert writer.addParam(servo_id, list(ticks.to_bytes(4, "little")))
    assert writer.txPacket() == sdk.COMM_SUCCESS
    reader = sdk.GroupSyncRead(port, ph, 116, 4)
    for servo_id in goals:
        assert reader.addParam(servo_id)
    assert reader.txRxPacket() == sdk.COMM_SUCCESS
    assert {i: reader.getData(i, 116, 4) for i in goals} == goals
    positions = sdk.GroupSyncRead(port, ph, 132, 4)
    for servo_id in goals:
        positions.addParam(servo_id)
    deadline = time.monotonic() + 3
    while time.monotonic() < deadline:
        assert positions.txRxPacket() == sdk.COMM_SUCCESS
        if {i: positions.getData(i, 132, 4) for i in goals} == goals:
            break
        time.sleep(0.01)
    assert {i: positions.getData(i, 132, 4) for i in goals} == goals
    bulk = sdk.GroupBulkRead(port, ph)
    first, second = servos[0].id, servos[1].id
    assert bulk.addParam(first, 0, 2) and bulk.addParam(second, 132, 4)
    assert bulk.txRxPacket() == sdk.COMM_SUCCESS
    assert bulk.getData(first, 0, 2) == 1020 and bulk.getData(second, 132, 4) == goals[second]


def test_the_op3_preset_is_a_bus_of_ids_1_to_20():
    """The ROBOTIS OP3 preset (untested on hardware): its files are what its generator writes, and
    its 20 servos answer on the emulated bus with ROBOTIS's ids."""
    import importlib.util
    from pathlib import Path

    from robot.model import load_robot

    folder = Path(__file__).resolve().parent.parent / "resources" / "robots" / "op3"
    spec = importlib.util.spec_from_file_location("op3_generate", folder / "generate.py")
    generate = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(generate)
    assert (folder / "robot.xml").read_text() == generate.robot_xml()
    assert (folder / "robot.toml").read_text() == generate.robot_toml()
    op3 = load_robot("op3")
    assert op3.n_joints == 20 and sorted(s.id for s in op3.servos.values()) == list(range(1, 21))
    assert op3.sidecar.protocol == "dynamixel" and "UNTESTED ON HARDWARE" in op3.sidecar.title
    backend = None
    with PtyEmulator(EmulatedRobot(op3), protocol="dynamixel") as server:
        try:
            backend = DynamixelBackend(op3, server.device, timeout_s=0.2, cycle_s=0.005)
            backend.connect()
            wait_for_cycles(backend)
            assert backend.identity == " ".join(f"{op3.servos[j].id}:1020" for j in op3.joint_names)
        finally:
            backend.close()
