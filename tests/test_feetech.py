"""FEETECH STS/SCS: our packets against FEETECH's own SDK (feetech-servo-sdk, ``scservo_sdk``)
byte for byte, the SDK as the client of ``main.py emulate --protocol feetech`` over a pty, and the
backend against the emulator."""

import time

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from servo_clients import emulate, first_packet

from robot.emulators.pty_robot import EmulatedRobot, PtyEmulator
from robot.serial import feetech as ft
from robot.serial import ticks
from robot.serial.errors import ChecksumError
from robot.serial.feetech_backend import FeetechBackend

sdk = pytest.importorskip("scservo_sdk")


def h(text):
    return bytes.fromhex(text)


def sdk_bytes(send, end: int = 0) -> bytes:
    return first_packet(sdk.PacketHandler(end), send)


def test_packets_match_the_protocol_examples():
    assert ft.ping(1) == h("ff ff 01 02 01 fb")
    assert ft.read(1, 56, 2) == h("ff ff 01 04 02 38 02 be")
    assert ft.packet(1, 0, h("00 08")) == h("ff ff 01 04 00 00 08 f2")  # a status: 2048 at rest
    assert ft.checksum(h("01 02 01")) == 0xFB


def test_our_packets_are_the_sdks_byte_for_byte():
    assert ft.ping(3) == sdk_bytes(lambda ph, port: ph.ping(port, 3))
    assert ft.read(3, ft.PRESENT_POSITION, 2) == sdk_bytes(lambda ph, port: ph.readTx(port, 3, 56, 2))
    assert ft.torque(7, False) == sdk_bytes(lambda ph, port: ph.write1ByteTxOnly(port, 7, 40, 0))
    assert ft.write(1, ft.GOAL_POSITION, ft.word(2100)) == sdk_bytes(
        lambda ph, port: ph.write2ByteTxOnly(port, 1, 42, 2100))
    assert ft.sync_read(56, 2, [1, 2, 5]) == sdk_bytes(lambda ph, port: ph.syncReadTx(port, 56, 2, [1, 2, 5], 3))
    goals = {1: ft.goal(150, speed=300), 2: ft.goal(4095, time_ms=500)}
    params = [b for servo_id, data in goals.items() for b in [servo_id, *data]]
    assert ft.sync_write(42, 6, goals) == sdk_bytes(
        lambda ph, port: ph.syncWriteTxOnly(port, 42, 6, params, len(params)))
    # SCS servos store words big endian: the same write through the SDK set to SCS
    assert ft.write(1, 42, ft.word(500, big_endian=True)) == sdk_bytes(
        lambda ph, port: ph.write2ByteTxOnly(port, 1, 42, 500), end=1)
    sdk.PacketHandler(0)  # the SDK keeps the byte order in a module global: back to STS


@settings(max_examples=100, deadline=None)
@given(st.integers(0, 253), st.integers(0, 70), st.binary(min_size=1, max_size=20))
def test_any_write_is_the_sdks_packet(servo_id, address, data):
    assert ft.write(servo_id, address, data) == sdk_bytes(
        lambda ph, port: ph.writeTxOnly(port, servo_id, address, len(data), list(data)))


@settings(max_examples=100, deadline=None)
@given(st.integers(-32767, 32767))
def test_signed_words_are_the_sdks_sign_and_magnitude(value):
    raw = int.from_bytes(ft.word(value), "little")
    assert raw == sdk.SCS_TOSCS(value, 15) and ft.from_word(ft.word(value)) == sdk.SCS_TOHOST(raw, 15) == value


def test_a_damaged_packet_costs_one_packet():
    status = ft.packet(1, 0, h("00 08"))
    damaged = status[:-1] + bytes([status[-1] ^ 1])
    buffer = bytearray(b"\x00\xff" + damaged + status)
    assert ft.split_packets(buffer) == [status]
    with pytest.raises(ChecksumError):
        ft.parse(damaged)


# -- the SDK as the client of the emulated bus ---------------------------------------------------

@pytest.fixture()
def sdk_bus(monkeypatch):
    """(SDK port, SDK packet handler) on ``main.py emulate --protocol feetech`` at 1 Mbaud."""
    # the SDK waits 2 x LATENCY_TIMER + 2 ms for a status (the USB adapter's latency timer, 16 ms by
    # default); an emulator on a machine shared by many processes is given the latency of a slow one
    monkeypatch.setattr(sdk.port_handler, "LATENCY_TIMER", 100)
    with emulate("--protocol", "feetech", "--robot", "vision4g") as device:
        port = sdk.PortHandler(device)
        assert port.openPort() and port.setBaudRate(1_000_000)
        try:
            yield port, sdk.PacketHandler(0)
        finally:
            port.closePort()


def ok(result):
    *value, comm, error = result if isinstance(result, tuple) else (result,)
    assert (comm, error) == (sdk.COMM_SUCCESS, 0), (comm, error)
    return value[0] if value else None


def test_the_sdk_pings_reads_and_writes(sdk_bus, vision4g):
    port, ph = sdk_bus
    ids = [vision4g.servos[j].id for j in vision4g.joint_names]
    for servo_id in ids:
        assert ok(ph.ping(port, servo_id)) == 777  # STS3215
    assert ph.ping(port, 99)[1] == sdk.COMM_RX_TIMEOUT  # no servo 99: nothing answers
    servo = vision4g.servos["LshoulderPitch"]
    start = ticks.to_ticks(vision4g.default_posture[5], servo, 4096)
    assert ok(ph.read2ByteTxRx(port, servo.id, 56)) == start
    assert ok(ph.read1ByteTxRx(port, servo.id, 5)) == servo.id
    assert ok(ph.read1ByteTxRx(port, servo.id, 40)) == 1
    assert ok(ph.read1ByteTxRx(port, servo.id, 62)) == 74  # 7.4 V
    ok(ph.write2ByteTxRx(port, servo.id, 46, 1000))  # goal speed: 1000 steps/s
    goal = ticks.to_ticks(-0.6, servo, 4096)
    ok(ph.write2ByteTxRx(port, servo.id, 42, goal))
    assert ok(ph.read1ByteTxRx(port, servo.id, 66)) == 1  # moving
    assert ok(ph.read2ByteTxRx(port, servo.id, 58)) & 0x7FFF == 1000  # at its goal speed
    deadline = time.monotonic() + 3
    while ok(ph.read2ByteTxRx(port, servo.id, 56)) != goal and time.monotonic() < deadline:
        time.sleep(0.01)
    assert ok(ph.read2ByteTxRx(port, servo.id, 56)) == goal
    assert ok(ph.read1ByteTxRx(port, servo.id, 66)) == 0


def test_what_the_servo_does_not_take_changes_nothing(sdk_bus, vision4g):
    port, ph = sdk_bus
    servo_id = vision4g.servos[vision4g.joint_names[2]].id
    ok(ph.write2ByteTxRx(port, servo_id, 56, 100))  # read only: answered, not written
    assert ok(ph.read2ByteTxRx(port, servo_id, 56)) != 100
    ok(ph.write1ByteTxRx(port, servo_id, 7, 50))  # EEPROM while locked
    assert ok(ph.read1ByteTxRx(port, servo_id, 7)) == 0
    ok(ph.write1ByteTxRx(port, servo_id, 55, 0))  # unlock
    limit = ok(ph.read2ByteTxRx(port, servo_id, 56)) + 60  # within the joint's own range
    ok(ph.write2ByteTxRx(port, servo_id, 11, limit))  # max angle limit
    assert ok(ph.read2ByteTxRx(port, servo_id, 11)) == limit
    ok(ph.write2ByteTxRx(port, servo_id, 42, limit + 200))  # beyond it: clamped
    deadline = time.monotonic() + 3
    while ok(ph.read2ByteTxRx(port, servo_id, 56)) != limit and time.monotonic() < deadline:
        time.sleep(0.01)
    assert ok(ph.read2ByteTxRx(port, servo_id, 56)) == limit
    ok(ph.write1ByteTxRx(port, servo_id, 40, 128))  # this position is the middle now
    assert ok(ph.read2ByteTxRx(port, servo_id, 56)) == 2048
    ok(ph.write1ByteTxRx(port, servo_id, 40, 0))
    assert ok(ph.read1ByteTxRx(port, servo_id, 40)) == 0


def test_the_sdks_group_sync_write_and_read(sdk_bus, vision4g):
    port, ph = sdk_bus
    servos = [vision4g.servos[j] for j in vision4g.joint_names]
    goals = {s.id: ticks.to_ticks(a, s, 4096) for s, a in zip(servos, vision4g.clamp(vision4g.default_posture + 0.1),
                                                               strict=True)}
    writer = sdk.GroupSyncWrite(port, ph, 42, 2)
    for servo_id, goal in goals.items():
        assert writer.addParam(servo_id, list(ft.word(goal)))
    assert writer.txPacket() == sdk.COMM_SUCCESS
    reader = sdk.GroupSyncRead(port, ph, 56, 2)
    for servo_id in goals:
        assert reader.addParam(servo_id)
    deadline = time.monotonic() + 3
    while time.monotonic() < deadline:
        assert reader.txRxPacket() == sdk.COMM_SUCCESS
        if {i: reader.getData(i, 56, 2) for i in goals} == goals:
            break
        time.sleep(0.01)
    assert {i: reader.getData(i, 56, 2) for i in goals} == goals


# -- the backend against the emulator ------------------------------------------------------------

def wait_for(condition, timeout_s=3.0):
    deadline = time.monotonic() + timeout_s
    while not condition() and time.monotonic() < deadline:
        time.sleep(0.01)
    return condition()


def test_the_backend_drives_the_emulated_bus(vision4g):
    with PtyEmulator(EmulatedRobot(vision4g), protocol="feetech") as server:
        backend = FeetechBackend(vision4g, server.device, timeout_s=0.2, cycle_s=0.005)
        backend.connect()
        try:
            assert wait_for(lambda: backend.cycles >= 3), backend.last_problem
            assert backend.identity.split()[0].endswith(":777")
            assert backend.latest_state().posture == pytest.approx(vision4g.default_posture, abs=0.003)
            joint = vision4g.joint_index["LshoulderPitch"]
            target = vision4g.default_posture.copy()
            target[joint] = -0.8
            backend.command(target, 0.3)
            assert wait_for(lambda: abs(backend.latest_state().posture[joint] + 0.8) < 0.003)
            mask = np.ones(vision4g.n_joints, dtype=bool)
            mask[joint] = False
            backend.set_power(mask)
            assert wait_for(lambda: not server.robot.powered[joint])
            server.robot.by_hand(joint, -0.2)
            assert wait_for(lambda: abs(backend.latest_state().posture[joint] + 0.2) < 0.003)
            servo_id = vision4g.servos["LshoulderPitch"].id
            server.bus.inject_fault(servo_id, 0x20)
            assert wait_for(lambda: "overload" in str(backend.last_problem)), backend.last_problem
            assert backend.alive and f"servo {servo_id}" in str(backend.last_problem)
        finally:
            backend.close()


def test_a_missing_servo_is_never_moved(vision4g):
    with PtyEmulator(EmulatedRobot(vision4g), protocol="feetech") as server:
        del server.bus.joint_of[vision4g.servos[vision4g.joint_names[-1]].id]  # unplugged
        backend = FeetechBackend(vision4g, server.device, timeout_s=0.05, cycle_s=0.005)
        backend.connect()
        try:
            assert wait_for(lambda: "not the robot" in str(backend.last_problem))
            assert backend.cycles == 0 and backend.identity is None
        finally:
            backend.close()
