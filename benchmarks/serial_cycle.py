"""One control cycle over the serial line against the emulator on a pty, with the wire time of
115200 and 1,000,000 baud modelled (10 bits per byte):

- the ASCII protocol: write 22 targets, read 22 positions, read 90 touch values, compared with
  the thesis's 110 ms for a scan of the 90 sensors and with the same cycle with no wire time;
- each bus servo protocol: write 20 targets and read 20 positions the way its backend does
  (DYNAMIXEL and FEETECH: one SYNC WRITE and one SYNC READ; Hiwonder: a MOVE_TIME_WRITE and a
  POS_READ per servo) against ``main.py emulate --protocol ... --baud ...`` in its own process,
  compared with the wire-time limit computed in the same run: the bytes both ways at 10 bits a
  byte (the servos' return delays set to 0, as a tuned robot has them); the goal is at most 1.5x
  that limit.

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

from robot.emulator import EmulatedRobot, PtyEmulator
from robot.model import load_robot
from robot.serial import ascii_protocol as ap
from robot.serial import dynamixel as dx
from robot.serial import feetech as ft
from robot.serial import hiwonder as hw
from robot.serial import ticks
from robot.serial.ascii_backend import AsciiLink

ROOT = Path(__file__).resolve().parent.parent
THESIS_SCAN_MS = 110.0
BUS_SERVOS = 20
GOAL_RATIO = 1.5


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


def bus_cycle_ms(protocol: str, baud: int | None, cycles: int) -> tuple[float, float]:
    """(median measured cycle, wire-time limit) in ms for ``protocol`` at ``baud`` (None: no wire
    time modelled, the software's own cost)."""
    ticks_per_turn = hw.TICKS_PER_TURN if protocol == "hiwonder" else 4096
    robot, servos = bus_robot(ticks_per_turn)
    ids = [s.id for s in servos]
    with emulated_bus(protocol, baud) as device:
        port = serial.serial_for_url(device, baudrate=baud or 1_000_000, timeout=0.005)
        _no_return_delay(port, protocol, ids)
        buffer, samples, wire_bytes = bytearray(), [], 0
        for k in range(cycles):
            angles = robot.default_posture[:BUS_SERVOS] + 0.2 * np.sin(k / 5)
            goals = {s.id: ticks.to_ticks(a, s, ticks_per_turn, hw.CENTER if protocol == "hiwonder" else None)
                     for s, a in zip(servos, angles, strict=True)}
            start = time.perf_counter()
            if protocol == "dynamixel":
                out = [dx.sync_write(dx.GOAL_POSITION, 4, goals), dx.sync_read(dx.PRESENT_POSITION, 4, ids)]
                port.write(out[0] + out[1])
                replies = _read_all(port, buffer, dx.split_packets, len(ids))
            elif protocol == "feetech":
                out = [ft.sync_write(ft.GOAL_POSITION, 6, {i: ft.goal(t) for i, t in goals.items()}),
                       ft.sync_read(ft.PRESENT_POSITION, 6, ids)]
                port.write(out[0] + out[1])
                replies = _read_all(port, buffer, ft.split_packets, len(ids))
            else:
                out = [hw.move_time(i, t, 20) for i, t in goals.items()]
                port.write(b"".join(out))
                replies = []
                for servo_id in ids:
                    request = hw.read(servo_id, hw.POS_READ)
                    out.append(request)
                    port.write(request)
                    replies += _read_all(port, buffer, hw.split_packets, 1)
            samples.append(time.perf_counter() - start)
            wire_bytes = sum(map(len, out)) + sum(map(len, replies))
        port.close()
    return 1000 * statistics.median(samples), 1000 * wire_bytes * 10 / (baud or 1_000_000)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--cycles", type=int, default=30)
    parser.add_argument("--rows", action="store_true", help="also print each bus row as ROW {json} (make bench)")
    args = parser.parse_args()
    print(f"bus servos: write {BUS_SERVOS} targets + read {BUS_SERVOS} positions, median of {args.cycles} cycles")
    print(f"{'protocol':<10} {'baud':>9} {'cycle ms':>9} {'wire ms':>8} {'ratio':>6}  goal <= {GOAL_RATIO}x   "
          "(software only: the same cycle, no wire time)")
    for protocol in ("dynamixel", "feetech", "hiwonder"):
        software, _ = bus_cycle_ms(protocol, None, args.cycles)
        for baud in (1_000_000, 115_200):
            measured, wire = bus_cycle_ms(protocol, baud, args.cycles)
            verdict = "ok" if measured <= GOAL_RATIO * wire else "over"
            print(f"{protocol:<10} {baud:>9,} {measured:>9.2f} {wire:>8.2f} {measured / wire:>6.2f}  {verdict:<4}"
                  f"        ({software:.2f} ms)")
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
