"""DYNAMIXEL Protocol 2.0: packets against the e-manual's examples, CRC, stuffing, the backend
against the emulator over a pty."""

import contextlib
import time

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from robot.emulator import EmulatedRobot, PtyEmulator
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
            deadline = time.monotonic() + 5
            while backend.cycles < 3 and time.monotonic() < deadline:
                time.sleep(0.01)
            assert backend.cycles >= 3, backend.error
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
    deadline = time.monotonic() + 5
    while backend.cycles < 3 and time.monotonic() < deadline:
        time.sleep(0.01)
    assert backend.cycles >= 3, backend.error
    return backend


def damage_sync_reads(server, damage, times=3):
    """The next ``times`` SYNC READ replies of the emulated bus pass through ``damage``."""
    answer, left = server.dynamixel._answer, [times]

    def damaged(servo_id, instruction, params):
        replies = answer(servo_id, instruction, params)
        if instruction == dx.SYNC_READ and left[0] > 0:
            left[0] -= 1
            return damage(replies)
        return replies

    server.dynamixel._answer = damaged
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
            errors = backend.errors
            left = damage_sync_reads(server, DAMAGE[case])
            postures = []
            deadline = time.monotonic() + 3
            while (left[0] or len(postures) < 20) and time.monotonic() < deadline:
                postures.append(backend.latest_state().posture)
                time.sleep(0.005)
            assert left[0] == 0 and backend.alive
            if case == "corrupt header":  # skipped within the cycle: nothing lost to report
                assert backend.errors == errors, backend.error
            else:
                assert backend.errors > errors, "the damage went unnoticed"
            assert np.max(np.abs(np.array(postures) - vision4g.default_posture)) < 0.01  # never -180 deg
            cycles = backend.cycles
            deadline = time.monotonic() + 1
            while backend.cycles < cycles + 5 and time.monotonic() < deadline:
                time.sleep(0.01)
            assert backend.cycles >= cycles + 5, backend.error  # within a few cycles all is well again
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
        while "not the robot" not in getattr(backend, "last_error", "") and time.monotonic() < deadline:
            time.sleep(0.01)
        written = bytearray()
        while select.select([master], [], [], 0.05)[0]:
            written += os.read(master, 4096)
        packets = dx.split_packets(written)
        assert packets and {dx.parse(raw)[1] for raw in packets} == {dx.PING}
        assert "not the robot" in backend.last_error and backend.cycles == 0
    finally:
        backend.close()
        os.close(master)
        os.close(slave)
