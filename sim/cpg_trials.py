"""One trial of a CPG motion in the simulation, as the simulated user and the genetic algorithm
see it (thesis 5.5): speed along the goal's direction, roll and pitch ranges, a fall, and whether
the settled motion would drive parts into each other.  Qt-free.

Every trial plays the motion through the self-collision prevention of thesis 5.4
(``robot.collision_prevention``: each joint turned toward its target in 3 degree steps as far as
no collision occurs) unless ``collision_prevention`` is off; ``colliding`` still says whether the
motion itself would drive parts into each other (the parts the thesis draws red).

``run_trial(spec)`` is a module-level function on a picklable ``TrialSpec`` (the robot by name,
the motion itself), so ``sim.runner.run_tasks`` maps it over processes or a cluster; each process
keeps one robot model, simulation and collision checker per robot.  The physics is
``sim.run.run_policy``'s, and deterministic: a trial's result depends only on its spec.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from robot.collision_prevention import PreventedPolicy
from robot.cpg import CpgMotion
from sim.run import RunResult, run_policy

COLLISION_SAMPLES = 36  # postures checked over one settled period
_CACHE: dict[str, tuple] = {}


@dataclass(frozen=True)
class TrialSpec:
    robot: str
    motion: CpgMotion
    duration_s: float
    direction: str = "forward"  # forward: along world x (the way the robot faces, or its head points
    # when prone); sideways: across it, either way
    check_collisions: bool = True
    collision_prevention: bool = True  # thesis 5.4, inside the trial


@dataclass(frozen=True)
class Trial:
    result: RunResult
    speed_m_s: float  # along the spec's direction (m/s of motion time)
    colliding: bool
    across_m_s: float = 0.0  # across it (sideways for forward, forward or back for sideways)

    def as_dict(self) -> dict:
        return {"speed_m_s": round(self.speed_m_s, 4), "roll_range_deg": round(self.result.roll_range_deg, 2),
                "pitch_range_deg": round(self.result.pitch_range_deg, 2), "fell": self.result.fell,
                "colliding": self.colliding}


def _tools(robot_name: str):
    if robot_name not in _CACHE:
        from robot.collision import SelfCollision
        from robot.model import load_robot
        from sim.simulation import Simulation

        robot = load_robot(robot_name)
        _CACHE[robot_name] = (robot, Simulation(robot), SelfCollision(robot))
    return _CACHE[robot_name]


def settled_collision(robot_name: str, motion: CpgMotion) -> bool:
    """Whether any posture of the settled period (clamped to the joint limits) collides."""
    robot, _, checker = _tools(robot_name)
    postures = robot.clamp(motion.period_samples(COLLISION_SAMPLES))
    return any(checker.colliding(posture) for posture in postures)


def run_trial(spec: TrialSpec) -> Trial:
    """Run ``spec.motion`` from rest for ``spec.duration_s`` (after run_policy's settling)."""
    robot, sim, checker = _tools(spec.robot)
    policy = PreventedPolicy(spec.motion, robot, checker) if spec.collision_prevention else spec.motion
    result = run_policy(sim, policy, spec.duration_s, spec.motion.start)
    forward = result.forward_m
    lateral = math.sqrt(max(result.distance_m ** 2 - forward ** 2, 0.0))
    if spec.direction == "forward":
        along, across = forward, lateral
    elif spec.direction == "sideways":
        along, across = lateral, abs(forward)
    else:
        raise ValueError(f"direction: expected 'forward' or 'sideways', found {spec.direction!r}")
    speed, drift = ((along / result.sim_time_s, across / result.sim_time_s) if result.sim_time_s else (0.0, 0.0))
    colliding = settled_collision(spec.robot, spec.motion) if spec.check_collisions else False
    return Trial(result, float(np.round(speed, 12)), colliding, float(np.round(drift, 12)))
