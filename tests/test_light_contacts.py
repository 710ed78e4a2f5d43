"""Light side contacts and the proportions a set of faces was pressed in (interpret.spilled_faces,
items 12 and 13 of interpret.local_meaning): a hand that spills onto the neighbouring face of the
part it presses means nothing by it, once the user's own examples show it, and two faces taught
with one pressed firmer say nothing of the other pressed firmer."""

import numpy as np
import pytest

from interpret.methods import make
from interpret.spilled_faces import LIGHT_SHARE, SpillEvidence, light_faces, share_meant

A, B, C, D = 0, 1, 2, 3  # A, B, C: faces of one part (the same joints move them); D elsewhere
SENSOR_JOINTS = np.array([[1, 1, 0], [1, 1, 0], [1, 1, 0], [0, 0, 1]], dtype=bool)
MEANS = {A: [0.3, 0.0, 0.0], B: [0.0, 0.3, 0.0], C: [0.0, -0.3, 0.0], D: [0.0, 0.0, 0.3]}
CONTEXT = np.zeros(5)


def _touch(**pressed):
    touch = np.zeros(4)
    for name, value in pressed.items():
        touch["ABCD".index(name)] = value
    return touch


def _taught_alone():
    interpreter = make("default", 4, 3, sensor_joints=SENSOR_JOINTS)
    for face, delta in MEANS.items():
        interpreter.teach(np.eye(4)[face], CONTEXT, np.array(delta))
    return interpreter


def test_a_light_face_is_one_at_most_half_as_hard_as_a_firmer_face_of_its_part():
    neighbours = [[1, 2], [0, 2], [0, 1], []]
    assert light_faces(_touch(A=1.0, B=LIGHT_SHARE), neighbours).tolist() == [False, True, False, False]
    assert not light_faces(_touch(A=1.0, B=0.6), neighbours).any()  # a second firm press
    assert not light_faces(_touch(A=1.0, D=0.2), neighbours).any()  # another part: a touch of its own


def test_a_user_whose_light_side_contacts_mean_nothing_gets_only_the_firm_face_s_meaning():
    interpreter, thesis = _taught_alone(), _taught_alone()
    for _ in range(4):  # A pressed with C spilling over, meaning A's change alone
        interpreter.teach(_touch(A=1.0, C=0.4), CONTEXT, np.array(MEANS[A]))
    weight = interpreter._spill.weight()
    assert interpreter._spill.count == 4 and weight == pytest.approx(0.2)
    answer = interpreter.interpret(_touch(A=1.0, B=0.4), CONTEXT)  # B spilling over: never taught so
    assert answer == pytest.approx([0.3, weight * 0.12, 0.0], abs=1e-9)
    assert thesis.interpret(_touch(A=1.0, B=0.4), CONTEXT) == pytest.approx([0.3, 0.12, 0.0], abs=1e-9)


def test_a_user_whose_light_side_contacts_mean_theirs_keeps_the_sum():
    interpreter = _taught_alone()
    for _ in range(4):  # C light beside A, meaning both: the thesis's superposition
        interpreter.teach(_touch(A=1.0, C=0.4), CONTEXT, np.array(MEANS[A]) + 0.4 * np.array(MEANS[C]))
    assert interpreter._spill.weight() == pytest.approx(1.0)
    assert interpreter.interpret(_touch(A=1.0, B=0.4), CONTEXT) == pytest.approx([0.3, 0.12, 0.0], abs=1e-9)


def test_two_faces_taught_with_the_first_firmer_say_nothing_of_the_second_firmer():
    interpreter = _taught_alone()
    for _ in range(3):
        interpreter.teach(_touch(A=1.0, B=0.3), CONTEXT, np.array(MEANS[A]))
    assert interpreter.interpret(_touch(A=1.0, B=0.3), CONTEXT) == pytest.approx(MEANS[A], abs=1e-9)
    answer = interpreter.interpret(_touch(A=0.3, B=1.0), CONTEXT)  # B firmer: what B means, A's spill at its share
    assert answer[1] == pytest.approx(0.3, abs=1e-9) and 0 <= answer[0] < 0.3 * 0.3 * 0.5


def test_a_load_measures_light_contacts_as_teaching_one_by_one_did():
    one_by_one = _taught_alone()
    rng = np.random.default_rng(3)
    touches, deltas = [], []
    for _ in range(12):
        firm, light = rng.choice([A, B, C], 2, replace=False)
        touch = np.zeros(4)
        touch[firm], touch[light] = 1.0, float(rng.choice([0.2, 0.3, 0.4]))
        touches.append(touch)
        deltas.append(np.array(MEANS[firm]))
        one_by_one.teach(touch, CONTEXT, deltas[-1])
    batch = make("default", 4, 3, sensor_joints=SENSOR_JOINTS)
    alone = [np.eye(4)[face] for face in MEANS]
    batch.teach_many(np.array(alone + touches), np.zeros((4 + 12, 5)),
                     np.array([MEANS[f] for f in MEANS] + deltas))
    assert batch._spill == one_by_one._spill and one_by_one._spill.count > 0
    query = _touch(B=1.0, A=0.25)
    assert batch.interpret(query, CONTEXT) == pytest.approx(one_by_one.interpret(query, CONTEXT), abs=1e-12)


def test_the_share_meant_is_told_only_by_changes_large_enough():
    assert share_meant(np.zeros(3), np.zeros(3), np.ones(3)) is None
    assert share_meant(np.array([0.3, 0, 0]), np.array([0.3, 0, 0]), np.array([0, 1e-4, 0])) is None
    assert share_meant(np.array([0.6, 0, 0]), np.array([0.3, 0, 0]), None) == 0.0  # harder: along the firm face
    assert share_meant(np.array([0.3, 0.3, 0]), np.array([0.3, 0, 0]), None) == 1.0
    assert SpillEvidence().weight() == 1.0
