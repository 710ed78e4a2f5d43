"""Starting from other users' meanings: the prior answers what the user has not taught, steps aside
where the user teaches otherwise, is never the user's own, is remembered, and the nearest users are
the ones whose meanings predict the user's best."""

import numpy as np
import pytest

from app.core import Editor
from interpret.methods import make
from interpret.robot_options import robot_options
from interpret.shared_meanings import NEAREST_MIN_EXAMPLES, PriorChoice, PriorMeanings, prediction_error_deg
from interpret.store import Example, MeaningStore

SENSORS = ("RhandFront", "LhandFront", "bodyFront")
MEANINGS = {  # user -> sensor -> (joint, change in rad per unit of intensity)
    "ana": {"RhandFront": ("RshoulderPitch", -0.4), "LhandFront": ("LshoulderPitch", -0.4), "bodyFront": ("neck", 0.3)},
    "cy": {"RhandFront": ("RelbowRoll", 0.5), "LhandFront": ("LelbowRoll", -0.5), "bodyFront": ("LhipPitch", -0.3)},
}


def _meant(robot, user: str, sensor: str, intensity: float) -> np.ndarray:
    joint, rad = MEANINGS[user][sensor]
    delta = np.zeros(robot.n_joints)
    delta[robot.joint_index[joint]] = rad * intensity
    return delta


def _examples(robot, user: str, per_sensor: int, seed: int) -> list[Example]:
    """``per_sensor`` examples of each of SENSORS, in postures near the default, meant as ``user`` means."""
    rng = np.random.default_rng(seed)
    n_context = make("default", robot.n_sensors, robot.n_joints).n_context
    out = []
    for sensor in SENSORS:
        for _ in range(per_sensor):
            touch = np.zeros(robot.n_sensors)
            intensity = float(rng.uniform(0.4, 0.9))
            touch[robot.sensor_index[sensor]] = intensity
            context = np.zeros(n_context)
            context[:robot.n_joints] = robot.default_posture + rng.normal(scale=0.05, size=robot.n_joints)
            out.append(Example(touch, context, _meant(robot, user, sensor, intensity), robot.name, "walk", 1.0))
    return out


@pytest.fixture
def meanings_file(vision4g, tmp_path):
    path = tmp_path / "meanings.sqlite"
    with MeaningStore(path) as store:
        for user, seed in (("ana", 1), ("cy", 2)):
            for example in _examples(vision4g, user, 8, seed):
                store.add_example(user, example)
        store.create_user("bea")
    return path


def _build(robot, examples=()):
    interpreter = make("default", robot.n_sensors, robot.n_joints, **robot_options(robot))
    if examples:
        interpreter.teach_many(np.array([e.touch for e in examples]), np.array([e.context for e in examples]),
                               np.array([e.delta for e in examples]))
    return interpreter


def _stored(path, user, robot):
    with MeaningStore(path) as store:
        return store.examples(user, robot.name)


def _touch(robot, sensor: str, intensity: float = 0.6) -> np.ndarray:
    touch = np.zeros(robot.n_sensors)
    touch[robot.sensor_index[sensor]] = intensity
    return touch


def _start(editor: Editor, choice: PriorChoice | None) -> None:
    assert editor.teaching.choose_prior(choice)
    editor.select_user(editor.teaching.user)


def _teach(editor: Editor, robot, sensor: str, joint: str, rad: float) -> None:
    """Touch ``sensor``, step on the pedal and show ``joint`` moved by ``rad`` from before the touch."""
    editor.touch({sensor: 0.6})
    assert editor.pedal_down()
    posture = editor.posture()
    posture[robot.joint_index[joint]] += rad
    editor.set_posture(posture, "Sliders")
    editor.pedal_up()


def test_a_new_user_starting_from_another_gets_their_answers_and_none_of_their_examples(vision4g, meanings_file,
                                                                                      tmp_path):
    editor = Editor(vision4g, meanings_file, "bea")
    try:
        _start(editor, PriorChoice("user", ("ana",)))
        interpreter = editor.teaching.interpreter
        assert isinstance(interpreter, PriorMeanings)
        assert interpreter.n_examples == 0 and interpreter.n_prior_examples == 24
        ana = _build(vision4g, _stored(meanings_file, "ana", vision4g))
        context = editor.context()
        for sensor in SENSORS:
            delta, confidence = interpreter.interpret_with_confidence(_touch(vision4g, sensor), context)
            expected, expected_confidence = ana.interpret_with_confidence(_touch(vision4g, sensor), context)
            assert delta.tobytes() == expected.tobytes() and confidence == expected_confidence
        change = editor.touch({"RhandFront": 0.6})
        assert change[vision4g.joint_index["RshoulderPitch"]] < -0.1  # ana's meaning, with nothing taught
        with MeaningStore(meanings_file) as store:
            assert store.count("bea") == 0
            assert store.export_user("bea", tmp_path / "bea.json") == 0
    finally:
        editor.close()


def test_a_set_taught_otherwise_follows_the_user_and_the_others_still_follow_the_prior(vision4g, meanings_file):
    editor = Editor(vision4g, meanings_file, "bea")
    try:
        _start(editor, PriorChoice("user", ("ana",)))
        _teach(editor, vision4g, "RhandFront", "RkneePitch1", 0.3)  # ana lifts the arm: bea bends the knee
        interpreter = editor.teaching.interpreter
        assert isinstance(interpreter, PriorMeanings) and interpreter.n_examples == 1
        assert interpreter.n_prior_examples == 16  # ana's 8 of RhandFront are dropped
        context = editor.context()
        right = interpreter.interpret(_touch(vision4g, "RhandFront"), context)
        assert right[vision4g.joint_index["RkneePitch1"]] == pytest.approx(0.3, abs=0.05)
        assert abs(right[vision4g.joint_index["RshoulderPitch"]]) < 0.02
        assert not interpreter.from_prior(_touch(vision4g, "RhandFront"), context)
        kept = [e for e in _stored(meanings_file, "ana", vision4g) if e.touch[vision4g.sensor_index["RhandFront"]] == 0]
        ana_without = _build(vision4g, kept)
        for sensor in ("LhandFront", "bodyFront"):
            touch = _touch(vision4g, sensor)
            assert interpreter.from_prior(touch, context)
            assert interpreter.interpret(touch, context).tobytes() == ana_without.interpret(touch, context).tobytes()
        with MeaningStore(meanings_file) as store:
            assert store.count("bea") == 1 and store.count("ana") == 24
    finally:
        editor.close()


def test_a_set_taught_alike_keeps_the_prior_s_examples(vision4g, meanings_file):
    editor = Editor(vision4g, meanings_file, "bea")
    try:
        _start(editor, PriorChoice("user", ("ana",)))
        before = editor.posture()
        change = editor.touch({"RhandFront": 0.6})  # ana's answer, shown a little larger
        assert editor.pedal_down()
        editor.set_posture(before + 1.2 * change, "Sliders")
        editor.pedal_up()
        assert editor.teaching.interpreter.n_prior_examples == 24 and not editor.teaching.interpreter.dropped
    finally:
        editor.close()


def test_turning_it_off_gives_the_user_s_own_interpreter(vision4g, meanings_file):
    editor = Editor(vision4g, meanings_file, "bea")
    try:
        _start(editor, PriorChoice("user", ("ana",)))
        _teach(editor, vision4g, "RhandFront", "RkneePitch1", 0.3)
        _start(editor, None)
        interpreter = editor.teaching.interpreter
        assert not isinstance(interpreter, PriorMeanings) and editor.teaching.prior is None
        own = _build(vision4g, _stored(meanings_file, "bea", vision4g))
        context = editor.context()
        for sensor in SENSORS:
            touch = _touch(vision4g, sensor)
            assert interpreter.interpret(touch, context).tobytes() == own.interpret(touch, context).tobytes()
        left = interpreter.interpret(_touch(vision4g, "LhandFront"), context)  # bea's right hand, mirrored
        assert abs(left[vision4g.joint_index["LshoulderPitch"]]) < 0.02  # not ana's meaning any more
    finally:
        editor.close()


def test_the_choice_survives_reopening_the_store_and_goes_with_the_prior_user(vision4g, meanings_file):
    choice = PriorChoice("nearest", ("ana", "cy"), (2.5, 7.25))
    with MeaningStore(meanings_file) as store:
        store.set_prior_choice("bea", vision4g.name, choice)
        with pytest.raises(ValueError, match="their own"):
            store.set_prior_choice("bea", vision4g.name, PriorChoice("user", ("bea",)))
        with pytest.raises(ValueError, match="no user named 'zed'"):
            store.set_prior_choice("bea", vision4g.name, PriorChoice("user", ("zed",)))
    with MeaningStore(meanings_file) as store:
        assert store.prior_choice("bea", vision4g.name) == choice
        assert store.prior_choice("bea", "another robot") is None
    editor = Editor(vision4g, meanings_file, "bea")
    try:
        assert editor.teaching.prior == choice
        assert editor.teaching.interpreter.n_prior_examples == 48
        assert "ana (2.5°), cy (7.2°)" in editor.teaching.prior_note()
        editor.teaching.store.delete_user("cy")
    finally:
        editor.close()
    with MeaningStore(meanings_file) as store:
        assert store.prior_choice("bea", vision4g.name) == PriorChoice("nearest", ("ana",), (2.5,))


def test_the_nearest_users_are_ranked_by_their_error_on_the_user_s_examples(vision4g, meanings_file):
    editor = Editor(vision4g, meanings_file, "bea")
    try:
        teaching = editor.teaching
        rng = np.random.default_rng(5)
        for k in range(NEAREST_MIN_EXAMPLES):  # bea means what cy means, roughly
            sensor = SENSORS[k % len(SENSORS)]
            joint, rad = MEANINGS["cy"][sensor]
            assert not teaching.can_rank_nearest()
            _teach(editor, vision4g, sensor, joint, 0.6 * rad + float(rng.normal(scale=0.01)))
        assert teaching.can_rank_nearest()
        ranking = teaching.rank_nearest("bea", teaching.method)
        assert [n.user for n in ranking.ranked] == ["cy", "ana"]
        assert ranking.scored == NEAREST_MIN_EXAMPLES
        assert ranking.ranked[0].error_deg < ranking.nothing_error_deg <= ranking.ranked[1].error_deg
        bea = _stored(meanings_file, "bea", vision4g)
        arrays = [np.array([getattr(e, name) for e in bea]) for name in ("touch", "context", "delta")]
        for nearness in ranking.ranked:
            theirs = _build(vision4g, _stored(meanings_file, nearness.user, vision4g))
            assert nearness.error_deg == pytest.approx(prediction_error_deg(theirs, *arrays))
        assert ranking.choice() == PriorChoice("nearest", ("cy",), (round(ranking.ranked[0].error_deg, 2),))
        text = ranking.describe()
        assert f"cy {ranking.ranked[0].error_deg:.1f}°" in text and "Starting from cy" in text
        assert "answering nothing" in text and "each left out" in text
    finally:
        editor.close()
