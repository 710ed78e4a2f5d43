"""Hiwonder / LewanSoul LX bus servos: our codec against the protocol description's frames (no
maker's package exists), the emulator over a pty with our bus as the client, and the backend."""

import time

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from servo_clients import wait_for_cycles

from robot.emulators.pty_robot import EmulatedRobot, PtyEmulator
from robot.model import load_robot
from robot.serial import hiwonder as hw
from robot.serial import ticks
from robot.serial.errors import ChecksumError, ReplyTimeout
from robot.serial.hiwonder_backend import HiwonderBackend


def h(text):
    return bytes.fromhex(text)


def test_frames_of_the_protocol_description():
    """55 55, id, length (parameters + 3), command, parameters, ~(id + length + command + parameters)."""
    assert hw.move_time(1, 500, 1000) == h("55 55 01 07 01 f4 01 e8 03 16")  # to 500 in 1000 ms
    assert hw.read(1, hw.POS_READ) == h("55 55 01 03 1c df")
    assert hw.read(1, hw.ID_READ) == h("55 55 01 03 0e ed")
    assert hw.packet(1, hw.MOVE_STOP) == h("55 55 01 03 0c ef")
    assert hw.load(1, False) == h("55 55 01 04 1f 00 db") and hw.load(1, True) == h("55 55 01 04 1f 01 da")
    assert hw.read(1, hw.TEMP_READ) == h("55 55 01 03 1a e1") and hw.read(1, hw.VIN_READ) == h("55 55 01 03 1b e0")
    assert hw.parse(h("55 55 01 05 1c f4 01 e8")) == (1, hw.POS_READ, h("f4 01"))  # servo 1 is at 500
    assert hw.parse(h("55 55 01 05 1c fe ff e0"))[2] == (-2).to_bytes(2, "little", signed=True)
    assert hw.move_time(1, 1200, 40000) == hw.move_time(1, 1000, 30000)  # clamped to the ranges


@settings(max_examples=150, deadline=None)
@given(st.binary(max_size=200))
def test_random_bytes_never_crash_the_splitter(data):
    buffer = bytearray(data)
    for raw in hw.split_packets(buffer):
        assert hw.parse(raw)[0] == raw[2]


def test_a_damaged_packet_costs_one_packet():
    reply = hw.packet(1, hw.POS_READ, h("f4 01"))
    damaged = reply[:-1] + bytes([reply[-1] ^ 0x10])
    assert hw.split_packets(bytearray(b"\x55" + damaged + reply)) == [reply]
    with pytest.raises(ChecksumError):
        hw.parse(damaged)


@pytest.fixture()
def lx_robot():
    """vision4g with LX servos: 1000 ticks over 240 degrees."""
    robot = load_robot("vision4g")
    robot.sidecar.ticks_per_turn = hw.TICKS_PER_TURN
    return robot


@pytest.fixture()
def lx_bus(lx_robot):
    import serial

    with PtyEmulator(EmulatedRobot(lx_robot), protocol="hiwonder", baud=115_200) as server:
        port = serial.serial_for_url(server.device, baudrate=115_200, timeout=0.01)
        try:
            yield server, hw.HiwonderBus(port, timeout_s=0.2)
        finally:
            port.close()


def test_the_emulated_servos_answer_every_read(lx_bus, lx_robot):
    _server, bus = lx_bus
    servo = lx_robot.servos["LshoulderPitch"]
    start = ticks.to_ticks(lx_robot.default_posture[5], servo, hw.TICKS_PER_TURN, hw.CENTER)
    assert bus.position(servo.id) == start
    assert bus.request(servo.id, hw.ID_READ) == bytes([servo.id])
    assert bus.request(servo.id, hw.ANGLE_LIMIT_READ) == hw.u16(0) + hw.u16(1000)
    assert bus.request(servo.id, hw.VIN_READ) == hw.u16(7400)
    assert bus.request(servo.id, hw.LOAD_READ) == b"\x01"
    assert bus.request(servo.id, hw.MOVE_TIME_READ) == hw.u16(start) + hw.u16(0)
    with pytest.raises(ReplyTimeout):
        bus.request(99, hw.POS_READ)  # no servo 99: nothing answers


def test_a_move_takes_the_time_it_is_given(lx_bus, lx_robot):
    _server, bus = lx_bus
    servo = lx_robot.servos["LshoulderPitch"]
    start = bus.position(servo.id)
    goal = start - 150  # 36 degrees
    bus.send(hw.move_time(servo.id, goal, 600))
    time.sleep(0.25)
    halfway = bus.position(servo.id)
    assert goal < halfway < start  # still on its way
    deadline = time.monotonic() + 2
    while bus.position(servo.id) != goal and time.monotonic() < deadline:
        time.sleep(0.02)
    assert bus.position(servo.id) == goal
    bus.send(hw.angle_limits(servo.id, goal - 20, 1000))
    bus.send(hw.move_time(servo.id, 0, 0))  # below the limit: stops at it
    deadline = time.monotonic() + 2
    while bus.position(servo.id) != goal - 20 and time.monotonic() < deadline:
        time.sleep(0.02)
    assert bus.position(servo.id) == goal - 20
    bus.send(hw.packet(servo.id, hw.OFFSET_ADJUST, (10).to_bytes(1, "little", signed=True)))
    assert bus.position(servo.id) == goal - 30  # the offset shifts what the position reads


def test_unloaded_servos_can_be_moved_by_hand(lx_bus, lx_robot):
    server, bus = lx_bus
    servo = lx_robot.servos["LshoulderPitch"]
    bus.send(hw.load(servo.id, False))
    assert bus.request(servo.id, hw.LOAD_READ) == b"\x00"
    server.robot.by_hand(5, -0.3)
    assert bus.position(servo.id) == ticks.to_ticks(-0.3, servo, hw.TICKS_PER_TURN, hw.CENTER)
    bus.send(hw.packet(servo.id, hw.MOVE_TIME_WAIT_WRITE, hw.u16(500) + hw.u16(0)))
    assert bus.request(servo.id, hw.LOAD_READ) == b"\x00"  # waits for MOVE_START
    bus.send(hw.packet(servo.id, hw.MOVE_START))
    assert bus.request(servo.id, hw.LOAD_READ) == b"\x01"  # a move loads the servo


def test_the_backend_drives_the_emulated_bus(lx_robot):
    with PtyEmulator(EmulatedRobot(lx_robot), protocol="hiwonder", baud=115_200) as server:
        backend = HiwonderBackend(lx_robot, server.device, timeout_s=0.2, cycle_s=0.01)
        backend.connect()
        try:
            wait_for_cycles(backend)
            assert backend.identity.startswith(f"{lx_robot.servos[lx_robot.joint_names[0]].id}:LX[0-1000]")
            tick_rad = 2 * np.pi / hw.TICKS_PER_TURN
            assert backend.latest_state().posture == pytest.approx(lx_robot.default_posture, abs=tick_rad)
            joint = lx_robot.joint_index["LshoulderPitch"]
            target = lx_robot.default_posture.copy()
            target[joint] = -0.8
            backend.command(target, 0.4)
            deadline = time.monotonic() + 3
            while abs(backend.latest_state().posture[joint] + 0.8) > tick_rad and time.monotonic() < deadline:
                time.sleep(0.01)
            assert backend.latest_state().posture[joint] == pytest.approx(-0.8, abs=tick_rad)
            mask = np.ones(lx_robot.n_joints, dtype=bool)
            mask[joint] = False
            backend.set_power(mask)
            deadline = time.monotonic() + 2
            while server.robot.powered[joint] and time.monotonic() < deadline:
                time.sleep(0.01)
            assert not server.robot.powered[joint]
        finally:
            backend.close()
