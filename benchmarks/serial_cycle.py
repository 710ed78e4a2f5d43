"""One control cycle over the serial line against the emulator on a pty, with the wire time of
115200 and 1,000,000 baud modelled (10 bits per byte):

- the ASCII protocol: write 22 targets, read 22 positions, read 90 touch values, compared with
  the thesis's 110 ms for a scan of the 90 sensors and with the same cycle with no wire time;
- each bus servo protocol: write 20 targets and read 20 positions with its backend's own code
  (``_write_goals``, ``_read_ticks``: DYNAMIXEL and FEETECH one SYNC WRITE and one SYNC READ;
  Hiwonder a MOVE_TIME_WRITE and a POS_READ per servo) against ``main.py emulate --protocol ...
  --baud ...`` in its own process, compared with the wire-time limit computed in the same run:
  the bytes that crossed the port both ways at 10 bits a byte (the servos' return delays set to
  0, as a tuned robot has them); the goal is at most 1.5x that limit.  A request/reply takes a
  turnaround besides its bytes (the host's write, the servo's answer, the host's wake-up), which
  the wire-time limit does not count: ``turn ms`` is the median round trip of one POS_READ-sized
  request with no wire time, and ``+turns`` the limit with one turnaround per request that waits
  for a reply (1 for a SYNC READ, 20 for Hiwonder's reads).  Hiwonder servos speak 115200 baud
  only; their 1 Mbaud row is the protocol's cost, not a robot's.

    .venv/bin/python benchmarks/serial_cycle.py [--cycles N] [--rows]
"""

from __future__ import annotations

import argparse
import contextlib
import json
import statistics
import subprocess
import sys
import time
from dataclasses import asdict
from pathlib import Path

import numpy as np
import serial

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from rows import Row

from robot.emulators.pty_robot import EmulatedRobot, PtyEmulator
from robot.model import load_robot
from robot.serial import ascii_protocol as ap
from robot.serial import dynamixel as dx
from robot.serial import feetech as ft
from robot.serial import hiwonder as hw
from robot.serial.ascii_backend import AsciiLink
from robot.serial.dynamixel_backend import DynamixelBackend
from robot.serial.feetech_backend import FeetechBackend
from robot.serial.hiwonder_backend import HiwonderBackend

ROOT = Path(__file__).resolve().parent.parent
THESIS_SCAN_MS = 110.0
BUS_SERVOS = 20
GOAL_RATIO = 1.5
BUS_BACKENDS = {"dynamixel": DynamixelBackend, "feetech": FeetechBackend, "hiwonder": HiwonderBackend}


def cycle_ms(robot, baud: int | None, cycles: int = 30) -> tuple[float, int]:
    with PtyEmulator(EmulatedRobot(robot, scan_s=0.0), baud=baud) as server:
        port = serial.serial_for_url(server.device, baudrate=baud or 115200, timeout=0.01)
        link = AsciiLink(port, timeout_s=2.0)
        target = robot.default_posture.copy()
        samples, wire_bytes = [], 0
        for k in range(cycles):
            target[2] = -0.5 * np.sin(k / 5)
            commands = [ap.move_all(20, target), ap.read_joint(), ap.read_touch()]
            start = time.perf_counter()
            ap.expect_ok(link.request(commands[0]))
            ap.parse_positions(link.request(commands[1]), robot.n_joints)
            ap.parse_touch(link.request(commands[2]), robot.n_sensors)
            samples.append(time.perf_counter() - start)
            wire_bytes = sum(len(c) for c in commands)
        port.close()
    return 1000 * statistics.median(samples), wire_bytes


def bus_robot(ticks_per_turn: int):
    """vision4g's first 20 joints as the 20 servos of a small humanoid (ids from robot.toml)."""
    robot = load_robot("vision4g")
    robot.sidecar.ticks_per_turn = ticks_per_turn
    return robot, [robot.servos[j] for j in robot.joint_names[:BUS_SERVOS]]


def _read_all(port, buffer: bytearray, split, count: int) -> list[bytes]:
    found: list[bytes] = []
    deadline = time.monotonic() + 2.0
    while len(found) < count:
        if time.monotonic() > deadline:
            raise TimeoutError(f"{len(found)} of {count} replies")
        buffer.extend(port.read(max(1, port.in_waiting)))
        found += split(buffer)
    return found


class CountingPort:
    """A pyserial port that counts the bytes written and read (the wire-time limit's bytes)."""

    def __init__(self, port):
        self.port = port
        self.bytes = 0

    def write(self, data: bytes) -> int:
        self.bytes += len(data)
        return self.port.write(data)

    def read(self, size: int = 1) -> bytes:
        data = self.port.read(size)
        self.bytes += len(data)
        return data

    @property
    def in_waiting(self) -> int:
        return self.port.in_waiting

    def reset_input_buffer(self) -> None:
        self.port.reset_input_buffer()


@contextlib.contextmanager
def emulated_bus(protocol: str, baud: int | None):
    """``main.py emulate --protocol PROTOCOL`` in its own process, as the servos are not in the
    host's; yields the pty path."""
    command = [sys.executable, str(ROOT / "main.py"), "emulate", "--protocol", protocol, "--robot", "vision4g"]
    process = subprocess.Popen(command + (["--baud", str(baud)] if baud else []), stdout=subprocess.PIPE,
                               stderr=subprocess.DEVNULL, text=True)
    try:
        yield process.stdout.readline().strip()
    finally:
        process.terminate()
        process.wait(10)


def _no_return_delay(port, protocol: str, ids: list[int]) -> None:
    """Set the DYNAMIXELs' return delay to 0 (its factory 500 us), as a tuned robot has it."""
    if protocol != "dynamixel":
        return  # FEETECH: 0 from the factory; Hiwonder: none to set
    bus = dx.DynamixelBus(port, 0.5)
    for servo_id in ids:
        bus.send(dx.torque(servo_id, False), [servo_id])
        bus.send(dx.write(servo_id, 9, b"\x00"), [servo_id])
        bus.send(dx.torque(servo_id, True), [servo_id])


def host_backend(protocol: str, robot, servos):
    """The protocol's backend, not connected, driving ``servos`` only (its cycle's own code)."""
    backend = BUS_BACKENDS[protocol](robot, "/dev/null")
    backend.servos, backend.ids = list(servos), [s.id for s in servos]
    return backend


def bus_cycle_ms(protocol: str, baud: int | None, cycles: int) -> tuple[float, float, int]:
    """(median measured cycle, wire-time limit, requests that wait for a reply) in ms for
    ``protocol`` at ``baud`` (None: no wire time modelled, the software's own cost)."""
    robot, servos = bus_robot(hw.TICKS_PER_TURN if protocol == "hiwonder" else 4096)
    backend = host_backend(protocol, robot, servos)
    with emulated_bus(protocol, baud) as device:
        port = CountingPort(serial.serial_for_url(device, baudrate=baud or 1_000_000, timeout=0.005))
        _no_return_delay(port, protocol, backend.ids)
        bus = backend._bus(port)
        samples, wire_bytes = [], 0
        for k in range(cycles):
            angles = robot.default_posture[:BUS_SERVOS] + 0.2 * np.sin(k / 5)
            goals = {s.id: backend._to_ticks(a, s) for s, a in zip(servos, angles, strict=True)}
            port.bytes = 0
            start = time.perf_counter()
            backend._write_goals(bus, goals, 0.02)
            backend._read_ticks(bus)
            samples.append(time.perf_counter() - start)
            wire_bytes = port.bytes
        port.port.close()
    waits = BUS_SERVOS if protocol == "hiwonder" else 1
    return 1000 * statistics.median(samples), 1000 * wire_bytes * 10 / (baud or 1_000_000), waits


def turnaround_ms(protocol: str, cycles: int) -> float:
    """The median round trip of one short request and its reply with no wire time modelled."""
    robot, servos = bus_robot(hw.TICKS_PER_TURN if protocol == "hiwonder" else 4096)
    servo_id = servos[0].id
    with emulated_bus(protocol, None) as device:
        port = serial.serial_for_url(device, baudrate=1_000_000, timeout=0.005)
        _no_return_delay(port, protocol, [servo_id])
        bus = host_backend(protocol, robot, servos)._bus(port)
        ask = {"dynamixel": lambda: bus.send(dx.ping(servo_id), [servo_id]),
               "feetech": lambda: bus.send(ft.ping(servo_id), [servo_id]),
               "hiwonder": lambda: bus.position(servo_id)}[protocol]
        samples = []
        for _ in range(cycles):
            start = time.perf_counter()
            ask()
            samples.append(time.perf_counter() - start)
        port.close()
    return 1000 * statistics.median(samples)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--cycles", type=int, default=30)
    parser.add_argument("--rows", action="store_true", help="also print each bus row as ROW {json} (make bench)")
    args = parser.parse_args()
    print(f"bus servos: write {BUS_SERVOS} targets + read {BUS_SERVOS} positions, median of {args.cycles} cycles")
    print(f"{'protocol':<10} {'baud':>9} {'cycle ms':>9} {'wire ms':>8} {'ratio':>6}  goal <= {GOAL_RATIO}x  "
          f"{'turn ms':>7} {'+turns':>7} {'ratio':>6}   (software only: the same cycle, no wire time)")
    for protocol in ("dynamixel", "feetech", "hiwonder"):
        software, _, _ = bus_cycle_ms(protocol, None, args.cycles)
        turn = turnaround_ms(protocol, args.cycles)
        for baud in (1_000_000, 115_200):
            measured, wire, waits = bus_cycle_ms(protocol, baud, args.cycles)
            verdict = "ok" if measured <= GOAL_RATIO * wire else "over"
            with_turns = wire + waits * turn
            print(f"{protocol:<10} {baud:>9,} {measured:>9.2f} {wire:>8.2f} {measured / wire:>6.2f}  "
                  f"{verdict:<4}        {turn:>7.2f} {with_turns:>7.2f} {measured / with_turns:>6.2f}   "
                  f"({software:.2f} ms)")
            if args.rows:
                print("ROW " + json.dumps(asdict(Row(
                    f"{protocol} cycle, {BUS_SERVOS} writes + {BUS_SERVOS} reads at {baud} baud", measured, wire,
                    "ms", "wire-time limit", measured / wire, f"<= {GOAL_RATIO}"))), flush=True)
    print()
    ascii_cycles()


def ascii_cycles() -> None:
    robot = load_robot("neony")
    base, _ = cycle_ms(robot, None)
    print(f"no wire time (software only): {base:.2f} ms per cycle")
    for baud in (115_200, 1_000_000):
        ms, sent = cycle_ms(robot, baud)
        print(f"{baud:>9,} baud: {ms:6.2f} ms per cycle ({sent} bytes out + replies); "
              f"{ms / base:.1f}x the software-only cycle; {ms / THESIS_SCAN_MS:.2f}x the thesis's 110 ms skin scan")


if __name__ == "__main__":
    main()
