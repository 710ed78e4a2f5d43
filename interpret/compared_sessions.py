"""The sessions benchmarks/interpreters.py compares the interpreters on, as runner tasks.  Qt-free.

A task names everything a session needs, so it runs the same in this process, in a local worker
process or on a Dask worker (which imports this module from the project; the robot is loaded there).
"""

from __future__ import annotations

import functools

from interpret.action_sessions import ActionCurve, run_action_session
from interpret.everyday_teachers import everyday_teachers
from interpret.hard_teachers import hard_teachers
from interpret.methods import make
from interpret.protocol import Curve, probe_set, run_session, session_targets
from interpret.robot_options import robot_options
from interpret.teachers import TEACHERS
from robot.model import RobotModel, load_robot


def teachers(robot: RobotModel, seed: int, skipped: dict[str, str] | None = None) -> dict:
    """Every simulated teacher the robot has the sensors for, by name (the hard ones seeded);
    ``skipped`` gets the name of each one it has not, and why."""
    out = {}
    for name, cls in TEACHERS.items():
        try:
            out[name] = cls(robot)
        except ValueError as error:  # the primitive teacher needs sensors only some robots have
            if skipped is not None:
                skipped[name] = str(error)
    out.update(hard_teachers(robot, seed))
    out.update(everyday_teachers(robot, seed))
    return out


def probes_of(robot: RobotModel, name: str, seed: int, n_probes: int):
    """The never-taught probes of teacher ``name`` for session ``seed``: its final meanings (a
    teacher who changes their mind is asked after the change)."""
    teacher = teachers(robot, 1000 + seed)[name]
    if hasattr(teacher, "settle"):
        teacher.settle()
    return probe_set(teacher, n_probes, 1000 + seed, robot.n_joints + 2)


def session(task: tuple) -> tuple[Curve, list[tuple[float, bool]]]:
    """One seeded session: (robot, teacher name, seed, method, edits, probes, score every) ->
    (its Curve, the (confidence, accepted) of each touch when the method is default).  The robot
    is a bundled name or an absolute path, so a worker elsewhere finds the same one."""
    spec, name, seed, method, edits, n_probes, score_every = task
    robot = robot_of(spec)
    probes = probes_of(robot, name, seed, n_probes)
    teacher = teachers(robot, seed)[name]
    interpreter = make(method, robot.n_sensors, robot.n_joints, **robot_options(robot))
    calibration: list[tuple[float, bool]] = []
    log = (lambda t, c, ok, conf: calibration.append((conf, ok))) if method == "default" else None
    curve = run_session(teacher, interpreter, session_targets(teacher, edits, seed), probes, edits, score_every,
                        on_touch=log)
    return curve, calibration


def action_session(task: tuple) -> ActionCurve:
    """One seeded session counting the user's actions (interpret.action_sessions): (robot, teacher
    name, seed, method ("perfect": answers what the teacher means), edits, probes, score every,
    picks) -> its ActionCurve."""
    spec, name, seed, method, edits, n_probes, score_every, picks = task
    robot = robot_of(spec)
    probes = probes_of(robot, name, seed, n_probes)
    teacher = teachers(robot, seed)[name]
    interpreter = None if method == "perfect" else make(method, robot.n_sensors, robot.n_joints,
                                                        **robot_options(robot))
    return run_action_session(teacher, interpreter, session_targets(teacher, edits, seed), probes, edits,
                              score_every, picks)


@functools.lru_cache(maxsize=4)
def robot_of(spec: str) -> RobotModel:
    """The robot ``spec`` (a bundled name, folder or file) names, loaded once per process."""
    return load_robot(spec)
