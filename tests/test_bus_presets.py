"""The FEETECH STS3215 and Hiwonder LX-16A / HTD-45H humanoid presets (untested on hardware): their
files are what their generators write, their servos answer on the emulated bus at the preset's
rate, and a joint angle reaches the servo as the tick the makers' units say."""

import importlib.util
import math
import time
from pathlib import Path

import numpy as np
import pytest
from servo_clients import wait_for_cycles

from robot.emulators.pty_robot import EmulatedRobot, PtyEmulator
from robot.model import load_robot
from robot.serial import feetech as ft
from robot.serial.feetech_backend import FeetechBackend
from robot.serial.hiwonder_backend import HiwonderBackend
from robot.serial.ticks import resolution

ROBOTS = Path(__file__).resolve().parent.parent / "resources" / "robots"
# preset: (backend, baud, ticks per turn, centre tick, half the travel in degrees)
PRESETS = {"sts3215_humanoid": (FeetechBackend, 1_000_000, 4096, 2048, 180),
           "lx16a_humanoid": (HiwonderBackend, 115_200, 1500, 500, 120)}


def generator(name):
    spec = importlib.util.spec_from_file_location(f"{name}_generate", ROBOTS / name / "generate.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


@pytest.mark.parametrize("name", list(PRESETS))
def test_the_preset_files_are_what_the_generator_writes(name):
    preset = generator(name).PRESET
    from bus_humanoid import robot_toml, robot_xml  # the generator put resources/robots on sys.path

    assert (ROBOTS / name / "robot.xml").read_text() == robot_xml(preset)
    assert (ROBOTS / name / "robot.toml").read_text() == robot_toml(preset)


@pytest.mark.parametrize("name", list(PRESETS))
def test_the_preset_units_are_the_makers(name):
    backend_class, baud, ticks_per_turn, center, travel_deg = PRESETS[name]
    robot = load_robot(name)
    assert robot.n_joints == 20 and sorted(s.id for s in robot.servos.values()) == list(range(1, 21))
    assert robot.sidecar.protocol == backend_class.kind and robot.sidecar.baud == baud
    assert "UNTESTED ON HARDWARE" in robot.sidecar.title
    assert resolution(robot.sidecar, backend_class.kind, None) == ticks_per_turn  # what setup-servos uses
    assert np.all(np.degrees(robot.upper_rad) <= travel_deg + 1e-9)
    assert np.all(np.degrees(robot.lower_rad) >= -travel_deg - 1e-9)
    backend = backend_class(robot, "/dev/null")
    servo = robot.servos["r_knee"]
    assert backend._to_ticks(0.0, servo) == center
    assert backend._to_ticks(math.radians(60), servo) == center + round(ticks_per_turn / 6)


@pytest.mark.parametrize("name", list(PRESETS))
def test_the_preset_drives_its_emulated_bus(name):
    backend_class, baud, ticks_per_turn, center, _ = PRESETS[name]
    robot = load_robot(name)
    with PtyEmulator(EmulatedRobot(robot), protocol=backend_class.kind, baud=baud) as server:
        backend = backend_class(robot, server.device, baud=baud, timeout_s=0.2, cycle_s=0.01)
        backend.connect()
        try:
            wait_for_cycles(backend)
            joint = robot.joint_index["r_knee"]
            target = robot.default_posture.copy()
            target[joint] = math.radians(-60)
            backend.command(target, 0.2)
            deadline = time.monotonic() + 3
            while abs(backend.latest_state().posture[joint] - target[joint]) > 0.01 and time.monotonic() < deadline:
                time.sleep(0.01)
            expected_tick = center - round(ticks_per_turn / 6)
            if backend_class is FeetechBackend:
                held = ft.from_sign_magnitude(server.bus.tables[joint].get("goal_position"))
            else:
                held = server.bus.state[joint].last_move[0]
            assert held == expected_tick
            told = backend.latest_state().target[joint]
            assert told == pytest.approx(target[joint], abs=2 * math.pi / ticks_per_turn)
        finally:
            backend.close()
