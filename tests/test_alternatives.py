"""Issue 29: the first touch of an empty user, the ranked alternatives of a wrong answer, picking
one in the editor (session log and replay), the action counts, and the new simulated teachers."""

import numpy as np
import pytest

from app.core.editor import Editor
from app.core.session_log import Replayer, SessionRecorder, read_session
from interpret.action_sessions import run_action_session
from interpret.alternatives import AlternativeRanks, Candidate
from interpret.compared_sessions import probes_of, teachers
from interpret.everyday_teachers import BothSidesTeacher, ClumsyTeacher, MindChangeTeacher
from interpret.methods import make
from interpret.protocol import session_targets
from interpret.push_prior import PRIOR_PEAK_RAD
from interpret.robot_options import grounded_push_responses, robot_options, standing_parts


@pytest.fixture(scope="module")
def options(vision4g):
    return robot_options(vision4g)


def default(robot, options):
    return make("default", robot.n_sensors, robot.n_joints, **options)


def press(robot, **faces):
    touch = np.zeros(robot.n_sensors)
    for name, value in faces.items():
        touch[robot.sensor_index[name]] = value
    return touch


def chest_relative_to_foot(robot, posture):
    centres, _ = robot.sensor_frames(posture)
    xpos, xmat = robot.geom_poses(posture)
    foot = robot.parts[robot.part_index["Rfoot"]].geom_id
    return xmat[foot].T @ (centres[robot.sensor_index["bodyFront"]] - xpos[foot])


def test_the_robot_stands_on_its_feet(vision4g):
    assert standing_parts(vision4g) == ["Rfoot", "Lfoot"]


def test_a_push_on_the_torso_gives_way_in_the_legs(vision4g):
    push = grounded_push_responses(vision4g)
    chest, hand = vision4g.sensor_index["bodyFront"], vision4g.sensor_index["RhandFront"]
    responses = push(vision4g.default_posture, [chest, hand])
    assert np.allclose(responses[1], vision4g.push_responses(vision4g.default_posture, [hand])[0])
    arms = [vision4g.joint_index[n] for n in ("RshoulderPitch", "LshoulderPitch", "neck")]
    assert np.allclose(responses[0, arms], 0) and np.abs(responses[0]).max() > 0


def test_a_new_users_first_press_on_the_chest_leans_the_robot_back(vision4g, options):
    interpreter = default(vision4g, options)
    posture = vision4g.default_posture
    touch = press(vision4g, bodyFront=0.5)
    change, confidence = interpreter.interpret_with_confidence(touch, interpreter.context(posture))
    moved = chest_relative_to_foot(vision4g, posture + change) - chest_relative_to_foot(vision4g, posture)
    assert moved[0] < -0.01  # the chest goes back (its outward normal is +x) over the feet
    assert np.abs(change).max() <= 0.5 * PRIOR_PEAK_RAD + 1e-12  # a half press: at most half the prior's peak
    assert confidence == 0.0  # a prior, not a meaning: the editor may still say "not sure"


def test_the_push_prior_steps_aside_when_the_first_example_disagrees(vision4g, options):
    interpreter = default(vision4g, options)
    posture = vision4g.default_posture
    context = interpreter.context(posture)
    neck = vision4g.joint_index["neck"]
    meant = np.zeros(vision4g.n_joints)
    meant[neck] = 0.3  # this user's chest press nods the head
    interpreter.teach(press(vision4g, bodyFront=0.5), context, meant)
    assert interpreter.interpret(press(vision4g, bodyFront=0.5), context) == pytest.approx(meant)
    hand = interpreter.interpret(press(vision4g, RhandFront=0.5), context)  # never taught: not the push
    pushed = vision4g.push_responses(posture, [vision4g.sensor_index["RhandFront"]])[0]
    assert abs(hand @ pushed) < 0.2 * np.linalg.norm(hand) * np.linalg.norm(pushed) + 1e-9


def test_a_face_taught_two_meanings_offers_the_other_one(vision4g, options):
    interpreter = default(vision4g, options)
    knee = vision4g.joint_index["RkneePitch1"]
    shoulder = vision4g.joint_index["RshoulderPitch"]
    bent, straight = vision4g.default_posture.copy(), vision4g.default_posture.copy()
    bent[knee] += 0.6
    touch = press(vision4g, RhandFront=0.5)
    nod, lift = np.zeros(vision4g.n_joints), np.zeros(vision4g.n_joints)
    nod[vision4g.joint_index["neck"]], lift[shoulder] = 0.3, -0.4
    for _ in range(3):
        interpreter.teach(touch, interpreter.context(straight), nod)
        interpreter.teach(touch, interpreter.context(bent), lift)
    answer = interpreter.interpret(touch, interpreter.context(straight))
    assert answer == pytest.approx(nod, abs=0.05)
    offered = interpreter.alternatives(touch, interpreter.context(straight), 3)
    assert 1 <= len(offered) <= 3
    assert any(np.allclose(alternative, lift, atol=0.05) for alternative in offered)


def test_the_hypothesis_the_user_keeps_picking_comes_first():
    ranks = AlternativeRanks()
    touch, context = np.array([0.5, 0.0]), np.zeros(3)
    right, wrong = np.array([0.3, 0.0, 0.0]), np.array([0.0, -0.3, 0.0])
    answer = np.zeros(3)
    first = ranks.ranked(answer, [Candidate("a", wrong), Candidate("b", right)], touch, context, 2)
    assert np.allclose(first[0], wrong)  # ties: in the order offered
    for _ in range(3):
        ranks.ranked(answer, [Candidate("a", wrong), Candidate("b", right)], touch, context, 2)
        ranks.credit(touch, context, right)
    assert ranks.records["b"].hits == 3 and ranks.records["a"].hits == 0
    offered = ranks.ranked(answer, [Candidate("a", wrong), Candidate("b", right)], touch, context, 2)
    assert len(offered) == 1 and np.allclose(offered[0], right)  # "a", right 1 time in 5, is not shown


def test_an_alternative_picked_in_the_editor_is_taught_logged_and_replayed(vision4g, tmp_path):
    editor = Editor(vision4g)
    log = SessionRecorder(tmp_path / "s.jsonl", editor)
    shoulder = vision4g.joint_index["RshoulderPitch"]
    editor.touch({"RhandFront": 0.6})
    editor.pedal_down()
    posture = editor.posture()
    posture[shoulder] += 0.3
    editor.set_posture(posture, "Sliders")
    editor.pedal_up()
    before = editor.posture()
    editor.touch({"RhandBack": 0.6})
    editor.next_alternative()
    teaching = editor.teaching
    assert teaching.active and teaching.offer_index == 0 and teaching.showing_alternative
    shown = editor.posture()
    editor.next_alternative()  # the next one, then back to the first
    while teaching.offer_index != 0:
        editor.next_alternative()
    assert editor.posture() == pytest.approx(shown)
    editor.press([vision4g.sensor_index["LhandFront"]], 50.0)  # touching on keeps the one on show
    assert not teaching.active and teaching.via == "pick" and teaching.actions.picks == 1
    assert teaching.counts.taught == 2
    assert editor.posture() == pytest.approx(shown) and not np.allclose(shown, before)
    taps = len(teaching.offer) + 1  # the pedal showed the first; a tap each after it, back to before, to it
    assert teaching.actions.taps == taps
    assert teaching.actions.by_touch == 2 + 2 + 1 + taps  # touches, pedal presses, one drag, taps
    log.close()
    events = read_session(tmp_path / "s.jsonl")
    assert [e["via"] for e in events if e["type"] == "taught"] == ["pedal", "pick"]
    assert sum(e["type"] == "alternative" for e in events) == taps + 1  # the first, shown by the pedal
    result = Replayer(events, vision4g).run()
    assert result.matches_recording, result.mismatches
    assert len(result.examples) == 2


def test_actions_by_sliders_count_the_joints_each_keyframe_edit_changed(vision4g):
    editor = Editor(vision4g)
    editor.touch({"bodyFront": 1.0})  # the push prior: many leg joints at one keyframe
    actions = editor.teaching.actions
    assert actions.by_touch == 1
    assert actions.by_sliders >= 4  # the ankles, knees (two each side) moved by more than 4 degrees
    assert actions.saved() == actions.by_sliders - 1


def test_the_action_count_of_a_session(vision4g, options):
    teacher = teachers(vision4g, 0)["primitive"]
    interpreter = default(vision4g, options)
    probes = probes_of(vision4g, "primitive", 0, 5)
    curve = run_action_session(teacher, interpreter, session_targets(teacher, 40, 0), probes, 40, 10)
    assert len(curve.by_touch) == len(curve.by_sliders) == 40
    assert curve.by_touch[-1] >= 40  # one action a touch at least
    assert np.all(np.diff(curve.by_touch) >= 1)
    assert curve.action_ratio(40) < 1  # a tap means a whole movement: fewer actions than its sliders
    assert not any(curve.picked)  # without picks none is picked


def test_the_mind_change_teacher_means_something_else_after_its_switch(vision4g):
    teacher = MindChangeTeacher(vision4g, switch_after=2)
    early = teacher.meanings(vision4g.default_posture).copy()
    target = vision4g.default_posture.copy()
    target[vision4g.joint_index["RkneePitch1"]] += 0.5
    for _ in range(2):
        assert teacher.intent(vision4g.default_posture, target) is not None
    assert not np.allclose(teacher.meanings(vision4g.default_posture), early)
    fresh = MindChangeTeacher(vision4g, switch_after=2)
    fresh.settle()
    assert np.allclose(fresh.meanings(vision4g.default_posture), teacher.meanings(vision4g.default_posture))


def test_the_both_sides_teacher_moves_the_mirror_joints_too(vision4g):
    teacher = BothSidesTeacher(vision4g)
    table = teacher.meanings(vision4g.default_posture)
    right, left = vision4g.joint_index["RkneePitch1"], vision4g.joint_index["LkneePitch1"]
    rows = np.flatnonzero(np.abs(table[:, right]) > 0)
    assert len(rows) and np.allclose(np.abs(table[rows, left]), np.abs(table[rows, right]))


def test_the_clumsy_teacher_spills_onto_a_neighbouring_face_of_the_part(vision4g):
    teacher = ClumsyTeacher(vision4g, seed=3)
    target = vision4g.default_posture.copy()
    target[vision4g.joint_index["RelbowRoll"]] += 0.5
    spills = 0
    for _ in range(40):
        intent = teacher.intent(vision4g.default_posture, target)
        pressed = np.flatnonzero(intent.touch)
        parts = {vision4g.sensors[k].part for k in pressed}
        assert len(parts) == 1 and len(pressed) <= 2
        if len(pressed) == 2:
            spills += 1
            assert 0.2 - 1e-9 <= intent.touch[pressed].min() < intent.touch[pressed].max()
        assert np.count_nonzero(intent.delta) == 1  # the spill means nothing
    assert 5 <= spills <= 30


def test_a_short_pedal_press_is_a_tap_only_when_nothing_was_shown_by_hand(vision4g):
    """A tap shows the next alternative and stays in provision; a press as short during which a
    limb was moved by hand (powered off) leaves provision and takes what the hand showed."""
    editor = Editor(vision4g)
    editor.touch({"bodyFront": 0.5})
    editor.pedal_down()
    assert editor.pedal_released(0.1) is None and editor.teaching.active  # a tap: still in provision
    editor.pedal_up()
    editor.touch({"bodyFront": 0.5})
    editor.pedal_down()
    editor.robot_session.moved_by_hand[vision4g.joint_index["RshoulderPitch"]] = True
    editor.pedal_released(0.1)
    assert not editor.teaching.active
    editor.touch({"bodyFront": 0.5})
    editor.pedal_down()
    editor.pedal_released(1.0)  # a held press, nothing shown: provision ends, nothing taught
    assert not editor.teaching.active
