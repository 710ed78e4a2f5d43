"""The simulated user on its feet: a quick plan raises a joint's frequency multiple before it
changes its amplitude, every press through the protocol; a steady stance scores above a swaying
one and far above a fall; the experiment and the sample files share the user's settings."""

from __future__ import annotations

import pytest

from robot.cpg import CpgMotion
from sim.cpg_trials import Trial
from sim.cpg_user import GOALS, SETTINGS, TouchPlan, perform, score, steady_score
from sim.run import RunResult


def test_a_quick_plan_double_taps_then_presses(vision4g):
    motion = CpgMotion.resting(vision4g.joint_names)
    edited, texts = perform(vision4g, motion, TouchPlan("RfootRight", "quick", 0.0, repeats=3))
    ankle = vision4g.joint_index["RankleRoll"]
    assert [t.split()[1] for t in texts] == ["frequency"] * 3 + ["amplitude"]
    assert edited.oscillators[ankle].multiple == 4 and edited.oscillators[ankle].amplitude > 0
    assert [o for j, o in enumerate(edited.oscillators) if j != ankle] == \
        [o for j, o in enumerate(motion.oscillators) if j != ankle]


def _trial(roll, pitch, fell=False, speed=0.0, across=0.0):
    fields = {name: 0.0 for name in RunResult.__dataclass_fields__}
    fields.update(roll_range_deg=roll, pitch_range_deg=pitch, fell=fell)
    return Trial(RunResult(**fields), speed, False, across)


def test_steady_prefers_less_sway_and_no_fall():
    assert steady_score(_trial(1.0, 2.0)) > steady_score(_trial(3.0, 4.0)) > steady_score(_trial(0.5, 0.5, fell=True))


def test_every_goal_has_settings_and_only_goals_on_their_feet_stand_first():
    assert set(SETTINGS) == set(GOALS)
    assert not GOALS["crawl"].steady_first and not GOALS["crawl"].quick_steps
    assert all(GOALS[n].steady_first and GOALS[n].start == "standing" for n in ("sidestep", "walk"))


def test_a_side_step_askew_scores_less_than_a_straight_one():
    straight, askew = _trial(5.0, 5.0, speed=0.015), _trial(5.0, 5.0, speed=0.015, across=0.02)
    assert score(straight, GOALS["sidestep"]) == pytest.approx(1.5)
    assert score(askew, GOALS["sidestep"]) == pytest.approx(1.5 - 2.0)
    assert score(askew, GOALS["crawl"]) == score(straight, GOALS["crawl"])  # the crawl's user minds speed only
