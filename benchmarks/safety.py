"""The safety layer on the live simulated robot, in real time: the largest joint speed actually
commanded (the servo targets the physics thread sets, against simulated time) over a random session
of commands, and the latency of an emergency stop (hold and limp) while physics steps are slow.

    python benchmarks/safety.py [--minutes M] [--seed S]

The session: random joints sent to random angles in random bursts, reversals, a fast sine and
several writers taking turns, at random gaps of 0-60 ms, through the safety layer with its
self-collision sweep, as the editor thread sends them.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from robot.collision import SelfCollision
from robot.model import load_robot
from robot.safety import SafetyLayer
from sim.backend import MujocoBackend


class TargetLog:
    """Every servo target the physics thread sets, with the simulated time it is set at."""

    def __init__(self, backend: MujocoBackend):
        self.times: list[float] = []
        self.targets: list[np.ndarray] = []
        sim, original = backend.sim, backend.sim.set_targets

        def set_targets(posture, clamp=True):
            self.times.append(sim.time_s)
            self.targets.append(backend.robot.clamp(posture))
            original(posture, clamp)
        sim.set_targets = set_targets

    def max_speed_rad_s(self) -> float:
        times, targets = np.array(self.times), np.array(self.targets)
        dt = np.diff(times)
        keep = dt > 0
        return float(np.max(np.max(np.abs(np.diff(targets, axis=0)), axis=1)[keep] / dt[keep], initial=0.0))


def random_session(robot, layer: SafetyLayer, seconds: float, rng: np.random.Generator) -> int:
    """Random commands for ``seconds`` of wall time; returns how many were sent."""
    joints = np.arange(robot.n_joints)
    posture = robot.default_posture.copy()
    sent, end, start = 0, time.monotonic() + seconds, time.monotonic()
    while time.monotonic() < end:
        kind = rng.integers(4)
        joint = int(rng.choice(joints))
        for k in range(int(rng.integers(1, 30))):
            target = posture.copy()
            if kind == 0:  # jumps anywhere in range
                target[joint] = rng.uniform(robot.lower_rad[joint], robot.upper_rad[joint])
            elif kind == 1:  # reversals
                target[joint] = robot.upper_rad[joint] if k % 2 else robot.lower_rad[joint]
            elif kind == 2:  # a sine faster than the limit
                target[joint] = 0.6 * np.sin(9.0 * (time.monotonic() - start))
            else:  # writers taking turns
                target[joint] = [-0.6, 0.6, -0.3, 0.45][k % 4]
            layer.command(robot.clamp(target), float(rng.choice([0.0, 0.02, 0.05])))
            sent += 1
            time.sleep(float(rng.uniform(0.0, 0.06)))
        posture = layer.last_command[0].copy() if layer.last_command else posture
        if rng.random() < 0.1:
            posture = robot.default_posture.copy()
    return sent


def stop_latencies(robot, mode: str, tries: int, slow_step_s: float) -> np.ndarray:
    """Seconds from ``emergency_stop`` called to returned, physics steps held ``slow_step_s``."""
    backend = MujocoBackend(robot, realtime=True, fixed_base=True)
    step = backend.sim.step

    def slow(count=1):
        time.sleep(slow_step_s)
        step(count)
    backend.sim.step = slow
    layer = SafetyLayer(backend, robot, stop_mode=mode)
    layer.connect()
    out = []
    try:
        for _ in range(tries):
            layer.resume()
            time.sleep(0.005)
            start = time.perf_counter()
            layer.emergency_stop("benchmark")
            out.append(time.perf_counter() - start)
    finally:
        layer.close()
    return np.array(out)


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--minutes", type=float, default=1.0)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--robot", default="vision4g")
    args = parser.parse_args()
    robot = load_robot(args.robot)
    backend = MujocoBackend(robot, realtime=True, fixed_base=True)
    log = TargetLog(backend)
    layer = SafetyLayer(backend, robot, self_collision=SelfCollision(robot))
    layer.connect()
    try:
        layer.command(robot.default_posture, 0.0)
        time.sleep(2.2)  # the soft start
        sent = random_session(robot, layer, 60 * args.minutes, np.random.default_rng(args.seed))
    finally:
        layer.close()
    print(f"random session: {sent} commands over {args.minutes:g} min, {len(log.times)} control periods; "
          f"largest speed commanded {log.max_speed_rad_s():.6f} rad/s (limit {layer.max_speed_rad_s:g})")
    for mode in ("hold", "limp"):
        latencies = stop_latencies(robot, mode, 100, slow_step_s=0.03)
        print(f"emergency stop ({mode}) while each physics step takes 30 ms: 100 tries, "
              f"median {1000 * np.median(latencies):.3f} ms, p100 {1000 * latencies.max():.3f} ms")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
