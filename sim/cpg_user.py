"""A simulated user who develops a crawl, a side step or a walk from the resting CPG by touches
only (thesis 5.5), each touch interpreted by the fixed protocol (``robot.cpg_touch``).  Qt-free.

What the user does, round after round: watch the motion for a trial period (speed along the goal's
direction, roll and pitch ranges, a fall, parts drawn red), think of a few touches (a part and
the way to push it, and how: a long press, a medium press or a tap at some moment of the cycle, a
double tap; double taps on the torso), try each and watch again, undo all but the one that looked
best, and keep it if it looked better than before.  "Better" is speed along the goal's direction
(for the side step less any speed forward or back: a step askew is not a side step)
minus a smoothness price per degree of roll and pitch range beyond what the user minds (a person
finds a wobbling robot awkward; the genetic algorithm of ``sim.cpg_ga`` sees speed only).

On its feet (the side step, the walk) the user knows two things a person learns at once: a
robot that sways does not stand for long, so it first makes the robot stand steady (presses and
taps on the legs' pitch joints, watched for the least sway, until it stands within
``STEADY_DEG``; the resting network holds its offsets, so this may take no touch); and a slow
swing of the protocol's amplitude step (mu pi/12: about 29 degrees either side) throws it over,
while a quick one does not, so it may
double-tap a part a few times (a higher frequency multiple) before the medium press that makes
it swing (a ``quick`` plan).  The
user stops after a number of rounds without progress or at a touch budget, then watches the
result for longer and undoes the last touches while it falls, collides or makes no way there.
``touches`` counts the touches kept; ``tried`` every
touch tried (a person would have undone those).

The trials of one round run through ``sim.runner.run_tasks``, every round on one pool
(``sim.runner.shared_runner``); the user's choices come from a seeded generator, so a seed gives
the same motion however the trials run.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from robot.cpg import CpgMotion, CpgState
from robot.cpg_touch import THETA_A, THETA_O, CpgTouch, apply_cpg_touch, touched_joint
from robot.cpg_touch_output import apply_cpg_touch_on_output
from sim.cpg_trials import Trial, TrialSpec, run_trial
from sim.runner import run_tasks, shared_runner

LONG_PRESS = 1.2 * THETA_O  # phase advance of the user's presses (rad)
MEDIUM_PRESS = (THETA_A + THETA_O) / 2
TAP = THETA_A / 2
PUSH_MOMENTS = 8  # a press or tap starts at one of these fractions of the cycle
SETTLE_PERIODS = 3  # the user touches the motion once it has settled
FALL_PENALTY = 100.0
COLLISION_PENALTY = 50.0


@dataclass(frozen=True)
class Goal:
    """What the user is after.

    Parameters
    ----------
    name, start : the motion's name and how the robot starts (prone for the crawl)
    direction : forward or sideways (see ``sim.cpg_trials``)
    joints : the joints whose parts the user touches
    smoothness : cm/s of speed the user gives up for one degree less of roll plus pitch range,
        beyond ``wobble_deg`` of roll plus pitch range that the user does not mind
    trial_s : how long the user watches each try (a gait on its feet needs longer to show where
        it goes than a crawl)
    """

    name: str
    start: str
    direction: str
    joints: tuple[str, ...]
    smoothness: float
    wobble_deg: float
    trial_s: float = 4.0
    torso_taps: bool = True
    drift_price: float = 0.0  # cm/s of speed the user gives up for 1 cm/s less across the direction
    steady_first: bool = False  # on its feet: first make it stand steady (``steady_score``)
    quick_steps: int = 0  # up to this many frequency-multiple taps before an amplitude press (``quick``)
    speed_only: bool = False  # the score is the speed alone (``speed_only_goal``)
    on_output: bool = False  # medium presses and taps by the rules on m (``robot.cpg_touch_output``)


ARMS = ("RshoulderPitch", "RshoulderRoll", "RelbowRoll", "LshoulderPitch", "LshoulderRoll", "LelbowRoll")
LEGS = ("RhipPitch", "RhipRoll", "RkneePitch2", "RankleRoll", "RanklePitch",
        "LhipPitch", "LhipRoll", "LkneePitch2", "LankleRoll", "LanklePitch")
KNEES = ("RkneePitch1", "LkneePitch1")
GOALS = {
    "crawl": Goal("crawl", "prone", "forward", ARMS + LEGS + ("neck",), 0.1, 25.0),
    "sidestep": Goal("sidestep", "standing", "sideways", LEGS + KNEES + ("RshoulderRoll", "LshoulderRoll"),
                     0.05, 30.0, 8.0, drift_price=1.0, steady_first=True, quick_steps=8),
    "walk": Goal("walk", "standing", "forward", LEGS + KNEES + ("RshoulderPitch", "LshoulderPitch"),
                 0.05, 30.0, 8.0, steady_first=True, quick_steps=8),
}
# how long each user goes on (rounds of ``candidates`` touches tried): the sample motions in
# resources/motions/ and ``main.py experiment cpg-touch`` both use these
SETTINGS = {
    "crawl": {"rounds": 40, "candidates": 16},
    "sidestep": {"rounds": 50, "candidates": 12},
    "walk": {"rounds": 60, "candidates": 16},
}
STEADY_DEG = 6.0  # roll plus pitch range (deg) of a stance the user calls steady
STEADY_ROUNDS = 12
STEADY_JOINTS = ("RhipPitch", "RkneePitch1", "RkneePitch2", "RanklePitch",
                 "LhipPitch", "LkneePitch1", "LkneePitch2", "LanklePitch")


@dataclass(frozen=True)
class TouchPlan:
    """Touches the user means at once: press ``sensor`` in ``kind`` (long, medium, tap, double-up,
    double-down) starting at ``moment`` (a fraction of the settled cycle), ``repeats`` times
    ("more of that"), and with ``mirror`` the same on the mirrored part, at the same moment
    (``same``) or half a cycle later (``opposite``).  Each press counts as one touch.  ``quick``:
    ``repeats`` double taps that raise the joint's frequency multiple, then one medium press that
    changes its amplitude (a small quick swing: a standing robot falls over a slow swing of the
    protocol's amplitude step, but not over a quick one the servos only partly follow)."""

    sensor: str
    kind: str
    moment: float
    repeats: int = 1
    mirror: str = ""
    on_output: bool = False  # the protocol's rules on m (``Goal.on_output``)


@dataclass
class Development:
    goal: Goal
    motion: CpgMotion
    trial: Trial
    score: float
    touches: list[str] = field(default_factory=list)  # the descriptions of the touches kept, in order
    kinds: dict[str, int] = field(default_factory=dict)  # touches kept per edited parameter
    tried: int = 0
    undone_at_check: int = 0

    def as_dict(self) -> dict:
        return {"motion": self.goal.name, "touches": len(self.touches), "tried": self.tried,
                **self.trial.as_dict(), "touch_kinds": dict(self.kinds), "score": round(self.score, 3),
                "undone_at_check": self.undone_at_check}


def speed_only_goal(goal: Goal) -> Goal:
    """``goal`` for a user who, like the GA's fitness, sees the speed along the direction and a
    fall only: no price on wobbling or on drifting across; parts that would collide are not
    counted either, since every trial plays through the collision prevention (``sim.cpg_trials``)."""
    return dataclasses.replace(goal, smoothness=0.0, drift_price=0.0, speed_only=True)


def score(trial: Trial, goal: Goal) -> float:
    r = trial.result
    if goal.speed_only:
        return 100 * trial.speed_m_s - FALL_PENALTY * r.fell
    wobble = max(0.0, r.roll_range_deg + r.pitch_range_deg - goal.wobble_deg)
    value = 100 * (trial.speed_m_s - goal.drift_price * trial.across_m_s) - goal.smoothness * wobble
    return value - FALL_PENALTY * r.fell - COLLISION_PENALTY * trial.colliding


def sensors_for(robot, goal: Goal) -> dict[tuple[str, int], str]:
    """(joint, +1/-1) -> the sensor the user presses to turn that joint that way (the face that
    joint moves most along its normal, at the default posture)."""
    best: dict[tuple[str, int], tuple[str, float]] = {}
    for sensor in robot.sensors:
        found = touched_joint(robot, None, sensor.name, robot.default_posture)
        if found is None:
            continue
        j, rho = found
        key = (robot.joint_names[j], 1 if rho > 0 else -1)
        if robot.joint_names[j] in goal.joints and abs(rho) > best.get(key, ("", 0.0))[1]:
            best[key] = (sensor.name, abs(rho))
    return {key: name for key, (name, _) in best.items()}


def push_state(motion: CpgMotion, moment: float, step_s: float = 0.01) -> CpgState:
    """The running network at ``moment`` of the cycle after ``SETTLE_PERIODS`` periods."""
    state = CpgState(motion)
    t_push = (SETTLE_PERIODS + moment) * motion.period_s
    while state.time_s < t_push - 1e-9:
        state.step(motion, min(step_s, t_push - state.time_s))
    return state


def mirrored_sensor(robot, sensor: str) -> str | None:
    """The sensor on the mirrored part (RarmLeft <-> LarmRight), None on the torso or head."""
    if sensor[:1] not in ("R", "L"):
        return None
    side = {"R": "L", "L": "R"}[sensor[0]]
    name = side + sensor[1:]
    for face, other in (("Left", "Right"), ("Right", "Left")):
        if name.endswith(face):
            name = name[: -len(face)] + other
            break
    return name if name in robot.sensor_index else None


def press(robot, motion: CpgMotion, sensor: str, kind: str, moment: float,
          on_output: bool = False) -> tuple[CpgMotion, str]:
    """The motion after one press (through the protocol; ``on_output``: its amplitude and phase
    rules on m, ``robot.cpg_touch_output``) and the protocol's description."""
    state = push_state(motion, moment % 1.0)
    tau, second = {"long": (LONG_PRESS, None), "medium": (MEDIUM_PRESS, None), "tap": (TAP, None),
                   "double-up": (TAP, MEDIUM_PRESS), "double-down": (TAP, TAP)}[kind]
    posture = robot.clamp(state.output(motion))
    apply = apply_cpg_touch_on_output if on_output else apply_cpg_touch
    return apply(motion, robot, None, CpgTouch(sensor, tau, second, state), posture, state)


def perform(robot, motion: CpgMotion, plan: TouchPlan) -> tuple[CpgMotion, list[str]]:
    """The motion after the touches of ``plan``, and the description of each touch that changed it."""
    texts = []
    presses = [(plan.sensor, plan.moment)]
    other = mirrored_sensor(robot, plan.sensor) if plan.mirror else None
    if other is not None:
        presses.append((other, plan.moment + (0.5 if plan.mirror == "opposite" else 0.0)))
    kinds = ["double-up"] * plan.repeats + ["medium"] if plan.kind == "quick" else [plan.kind] * plan.repeats
    for sensor, moment in presses:
        for kind in kinds:
            edited, text = press(robot, motion, sensor, kind, moment, plan.on_output)
            if edited is not motion:
                motion = edited
                texts.append(text)
    return motion, texts


def candidate_plans(robot, goal: Goal, sensors: dict, rng: np.random.Generator, count: int) -> list[TouchPlan]:
    """``count`` touches to try; on its feet (``goal.quick_steps``) also quick ones (double taps
    before the press) and repeated double taps."""
    keys = sorted(sensors)
    kinds = ("long", "long", "medium", "medium", "tap", "tap", "double-up", "double-down")
    repeated = ("long", "medium")
    if goal.quick_steps:
        kinds, repeated = kinds + ("quick", "quick", "quick"), repeated + ("double-up",)
    plans = []
    for _ in range(count):
        moment = int(rng.integers(PUSH_MOMENTS)) / PUSH_MOMENTS
        if goal.torso_taps and rng.random() < 0.06:
            plans.append(TouchPlan("bodyBack", "double-up" if rng.random() < 0.5 else "double-down", moment,
                                   on_output=goal.on_output))
            continue
        joint_sign = keys[int(rng.integers(len(keys)))]
        kind = kinds[int(rng.integers(len(kinds)))]
        if kind == "quick":
            repeats = int(rng.integers(1, goal.quick_steps + 1))
        elif kind in repeated:
            repeats = int(rng.integers(1, 4))
        else:
            repeats = 1
        mirror = ("", "same", "opposite")[int(rng.integers(3))]
        plans.append(TouchPlan(sensors[joint_sign], kind, moment, repeats, mirror, goal.on_output))
    return plans


def steady_score(trial: Trial) -> float:
    """How steadily the robot stands: minus its roll plus pitch range, a fall or a collision far worse."""
    r = trial.result
    return -(r.roll_range_deg + r.pitch_range_deg) - FALL_PENALTY * r.fell - COLLISION_PENALTY * trial.colliding


def _kind(description: str) -> str:
    for word in ("offset", "amplitude", "phase", "multiple", "base frequency"):
        if word in description:
            return "frequency" if word in ("multiple", "base frequency") else word
    return "other"


def develop(robot, goal: Goal | str, rounds: int = 60, candidates: int = 12, patience: int = 6,
            trial_s: float | None = None, check_s: float = 15.0, seed: int = 0, workers: int | None = 1,
            scheduler: str | None = None, start_from: CpgMotion | None = None,
            progress: Callable[[int, Development], None] | None = None, speed_only: bool = False,
            on_output: bool = False) -> Development:
    """Develop ``goal`` from the resting CPG (or ``start_from``) by touches; see the module docstring.
    ``speed_only``: the user scores a try as the GA does (``speed_only_goal``); ``on_output``: the
    touches follow the amplitude and phase rules on m (``robot.cpg_touch_output``)."""
    goal = GOALS[goal] if isinstance(goal, str) else goal
    if speed_only:
        goal = speed_only_goal(goal)
    if on_output:
        goal = dataclasses.replace(goal, on_output=True)
    trial_s = goal.trial_s if trial_s is None else trial_s
    rng = np.random.default_rng(seed)
    sensors = sensors_for(robot, goal)
    motion = start_from or CpgMotion.resting(robot.joint_names, robot=robot.name, name=goal.name, start=goal.start)

    def trials(motions: list[CpgMotion], seconds: float) -> list[Trial]:
        specs = [TrialSpec(robot.name, m, seconds, goal.direction) for m in motions]
        return run_tasks(run_trial, specs, workers=workers, scheduler=scheduler)

    with shared_runner(workers, scheduler):  # one pool for every round and the check
        trial = trials([motion], trial_s)[0]
        dev = Development(goal, motion, trial, score(trial, goal))
        history: list[tuple[CpgMotion, Trial, float, list[str]]] = []
        done_rounds = 0
        if goal.steady_first:
            # first make it stand steady: presses and taps on the legs' pitch joints, watched for sway
            stance = dataclasses.replace(goal, joints=STEADY_JOINTS, torso_taps=False, quick_steps=0)
            stance_sensors = sensors_for(robot, stance)
            dev.score = steady_score(dev.trial)
            done_rounds = _improve(robot, dev, history,
                                   lambda: candidate_plans(robot, stance, stance_sensors, rng, candidates),
                                   trials, steady_score, trial_s, min(STEADY_ROUNDS, rounds), patience,
                                   lambda d: d.score >= -STEADY_DEG, progress, 0)
            dev.score = score(dev.trial, goal)
        _improve(robot, dev, history, lambda: candidate_plans(robot, goal, sensors, rng, candidates), trials,
                 lambda t: score(t, goal), trial_s, rounds - done_rounds, patience, None, progress, done_rounds)
        # watch for longer; undo the last touches while the motion falls, collides or goes nowhere there
        # (if every earlier state goes nowhere too, go back to the latest one that neither falls nor collides)
        undone: list[tuple[CpgMotion, Trial, float, list[str]]] = []
        fallback = None
        while True:
            long_trial = trials([dev.motion], check_s)[0]
            safe = not (long_trial.result.fell or long_trial.colliding)
            if safe and fallback is None:
                fallback = (len(undone), long_trial)
            if (safe and long_trial.speed_m_s > 0) or not history:
                break
            undone.append((dev.motion, dev.trial, dev.score, history[-1][3]))
            dev.motion, dev.trial, dev.score, _ = history.pop()
        if not (safe and long_trial.speed_m_s > 0) and fallback is not None:
            depth, long_trial = fallback
            while len(undone) > depth:
                motion_, trial_, score_, texts = undone.pop()
                history.append((dev.motion, dev.trial, dev.score, texts))
                dev.motion, dev.trial, dev.score = motion_, trial_, score_
    dev.undone_at_check = len(undone)
    dev.trial = long_trial
    dev.score = score(long_trial, goal)
    dev.touches = [text for *_, texts in history for text in texts]
    dev.kinds = {}
    for text in dev.touches:
        dev.kinds[_kind(text)] = dev.kinds.get(_kind(text), 0) + 1
    return dev


def _improve(robot, dev: Development, history: list, make_plans: Callable[[], list[TouchPlan]], trials, value,
             trial_s: float, rounds: int, patience: int, done: Callable[[Development], bool] | None,
             progress, first_round: int) -> int:
    """Rounds of trying touches, keeping the one that raises ``value`` most per touch; the rounds run."""
    idle = 0
    round_index = 0
    for round_index in range(rounds):
        if idle >= patience or (done is not None and done(dev)):
            return round_index
        seen: dict[CpgMotion, list[str]] = {}
        for plan in make_plans():
            edited, texts = perform(robot, dev.motion, plan)
            if texts and edited not in seen:
                seen[edited] = texts
        options = list(seen)
        dev.tried += sum(len(texts) for texts in seen.values())
        if not options:
            idle += 1
            continue
        results = trials(options, trial_s)
        # the best improvement per touch it takes (a person prefers the smaller change)
        scores = [value(t) for t in results]
        gains = [(v - dev.score) / len(seen[m]) for v, m in zip(scores, options, strict=True)]
        best = int(np.argmax(gains))
        if scores[best] > dev.score + 1e-6:
            history.append((dev.motion, dev.trial, dev.score, seen[options[best]]))
            dev.motion, dev.trial, dev.score = options[best], results[best], scores[best]
            idle = 0
        else:
            idle += 1
        if progress is not None:
            progress(first_round + round_index + 1, dev)
    return rounds


def resting_trial(robot, goal: Goal | str, seconds: float = 4.0) -> Trial:
    goal = GOALS[goal] if isinstance(goal, str) else goal
    motion = CpgMotion.resting(robot.joint_names, robot=robot.name, name=goal.name, start=goal.start)
    return run_trial(TrialSpec(robot.name, motion, seconds, goal.direction))

