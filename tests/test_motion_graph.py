"""The motion graph (thesis 6.1): building from recorded runs (nodes, edges, time histograms) on
synthetic data, Algorithm 1 of the graph player, and the graph file (round trip, damaged files)."""

from __future__ import annotations

import json
from types import SimpleNamespace

import numpy as np
import pytest

from robot.errors import InputError
from robot.motion_graph import Edge, MotionGraph, build_graph, graph_path, load_graph, save_graph
from robot.motion_graph_noise import SpeedNoise
from robot.motion_graph_player import GraphPlayer

JOINTS = ["a", "b"]
SCALES = {"angle_scale_rad": 0.1, "touch_scale": 0.5, "time_scale_s": 0.05}  # delta 2: 0.2 rad, 1.0, 0.1 s


def run(angles_a, touch=None, tick_s=0.01, start_s=0.0):
    """A synthetic run: joint a follows ``angles_a``, joint b stays at 0, one touch sensor."""
    angles_a = np.asarray(angles_a, float)
    times = start_s + tick_s * np.arange(len(angles_a))
    postures = np.column_stack((angles_a, np.zeros(len(angles_a))))
    touch = np.zeros((len(angles_a), 1)) if touch is None else np.asarray(touch, float).reshape(-1, 1)
    return times, postures, touch


def test_nodes_are_hypercubes_and_edges_count_transitions_with_dwell_histograms():
    # joint a: 0 for 5 ticks, then 0.5 for 3 ticks, then 1.0 for 2 ticks (time stays within 0.1 s)
    first = run([0.0] * 5 + [0.5] * 3 + [1.0] * 2, tick_s=0.001)
    second = run([0.05] * 4 + [0.55] * 3 + [1.0] * 3, tick_s=0.001)  # within delta of the same nodes
    graph = build_graph([first, second], JOINTS, 1, period_s=1.0, tick_s=0.001, **SCALES)
    assert graph.n_nodes == 3 and graph.runs == 2
    assert graph.angles[:, 0] == pytest.approx([0.0, 0.5, 1.0])  # centred on the state that made them
    assert set(graph.edges) == {(0, 1), (1, 2)}
    assert graph.edges[(0, 1)].weight == 2
    assert graph.edges[(0, 1)].dwell_ticks == {5: 1, 4: 1}
    assert graph.edges[(1, 2)].dwell_ticks == {3: 2}
    heads, durations = graph.best_edges()
    assert heads.tolist() == [1, 2, -1]
    assert durations[:2] == pytest.approx([0.004, 0.003])  # the mode (the shorter one on a tie)


def test_a_state_farther_than_delta_makes_a_new_node_and_a_return_is_an_edge_back():
    # the same posture, but samples 0.25 s apart in the cycle are more than delta (0.1 s) apart
    times = np.array([0.0, 0.05, 0.3, 0.35, 0.0])
    postures = np.zeros((5, 2))
    graph = build_graph([(times, postures, np.zeros((5, 1)))], JOINTS, 1, 1.0, 0.05, **SCALES)
    assert graph.n_nodes == 2
    assert graph.times_s.tolist() == [0.0, 0.3]
    assert graph.edges[(0, 1)].weight == 1 and graph.edges[(1, 0)].weight == 1
    assert graph.edges[(0, 1)].dwell_ticks == {2: 1}
    assert not any(a == b for a, b in graph.edges)  # no self loops
    with pytest.raises(ValueError, match="expected 2 joint angles and 1 touch"):
        build_graph([(times, np.zeros((5, 3)), np.zeros((5, 1)))], JOINTS, 1, 1.0, 0.05)


def chain_graph(period_s=1.0):
    """Five nodes along joint a (0, 0.5, 1.0, 1.5, 2.0 rad) at times 0, 0.2, ..., 0.8 s, each to
    the next, and the last back to the first; dwell modes 0.03 s (3 ticks of 10 ms)."""
    graph = MotionGraph(JOINTS, 1, period_s, 0.01, **SCALES,
                        angles=np.column_stack((np.arange(5) * 0.5, np.zeros(5))),
                        touch=np.zeros((5, 1)), times_s=np.arange(5) * 0.2)
    for k in range(5):
        graph.edges[(k, (k + 1) % 5)] = Edge(3, {3: 2, 7: 1})
    graph.edges[(1, 3)] = Edge(1, {5: 1})  # a lighter edge: never taken
    return graph


def sensed(angle_a, touch=0.0, com=None):
    return SimpleNamespace(posture=np.array([angle_a, 0.0]), touch=np.array([touch]), com=com)


def tracking(player, times, posture=None):
    """Play ``player`` on a robot that reaches each target by the next tick; the targets."""
    posture = np.zeros(2) if posture is None else np.asarray(posture, float)
    targets = []
    for t in times:
        posture = player.act(t, SimpleNamespace(posture=posture, touch=np.zeros(1), com=np.zeros(3)))
        targets.append(posture)
    return np.array(targets)


def test_on_a_known_node_the_player_moves_linearly_to_the_head_over_the_mode():
    player = GraphPlayer(chain_graph())
    assert player.start_posture.tolist() == [0.0, 0.0]
    targets = tracking(player, [0.0, 0.01, 0.02])
    assert targets[:, 0] == pytest.approx([0.0, 0.5 / 3, 1.0 / 3])  # node 0 -> node 1 over the mode, 30 ms
    assert player.aim == 1 and player.virtual_time_s == pytest.approx(0.2) and player.unknown_commands == 0
    assert player.clock_s == pytest.approx(0.2 * 2 / 3)  # the state's time moves to t* over the command
    # on node 1 the next command is node 1's heaviest edge (to node 2, not the lighter one to node 3)
    assert player.act(0.03, sensed(0.5))[0] == pytest.approx(0.5)
    assert player.known and player.aim == 2 and player.virtual_time_s == pytest.approx(0.4)
    assert player.act(0.045, sensed(0.5))[0] == pytest.approx(0.75)


def test_toward_an_unknown_state_the_player_goes_to_the_closest_later_node_over_t_c():
    player = GraphPlayer(chain_graph())
    player.act(0.0, sensed(0.0))  # node 0 -> node 1, t* = 0.2 s, until 0.03 s
    # far from every node (joint b pushed away): the nearest node later than now (0.2 s) is node 2
    state = SimpleNamespace(posture=np.array([0.9, 0.6]), touch=np.array([0.0]), com=None)
    assert player.act(0.03, state) == pytest.approx([0.9, 0.6])  # from the sensed angles ...
    assert not player.known and player.aim == 2 and player.unknown_commands == 1
    assert player.act(0.055, state) == pytest.approx([0.95, 0.3])  # ... halfway after 25 ms ...
    assert player.act(0.075, state) == pytest.approx([0.99, 0.06])  # ... near node 2 at 45 of T_C = 50 ms
    assert player.virtual_time_s == pytest.approx(0.4) and player.clock_s == pytest.approx(0.38)
    assert player.commands == 2  # a state that is unknown during a command does not interrupt it
    player.act(0.08, state)  # the command is over and the state still unknown: the next aim
    assert player.commands == 3 and player.aim == 3


def test_past_theta_of_the_period_the_player_restarts_the_cycle():
    far = SimpleNamespace(posture=np.array([2.0, 0.3]), touch=np.array([0.0]), com=None)  # nearest: node 4

    def unknown_at(clock_s):
        player = GraphPlayer(chain_graph())
        player._command, player.virtual_time_s = (0.0, np.zeros(2), np.zeros(2), 0.0), clock_s
        player.act(0.0, far)
        assert not player.known and player.clock_s == pytest.approx(clock_s)
        return player.aim

    assert unknown_at(0.85) == 4  # no node later, node 0 only 0.85 s earlier: nothing qualifies, the nearest
    assert unknown_at(0.95) == 0  # node 0 is more than Theta = 0.9 s earlier: the cycle restarts
    player = GraphPlayer(chain_graph())
    player._command, player.virtual_time_s = (0.0, np.zeros(2), np.zeros(2), 0.0), 0.8
    player.act(0.0, sensed(2.0))  # on node 4: its edge goes back to node 0, and t* to its time
    assert player.known and player.aim == 0 and player.virtual_time_s == 0.0


def test_the_noise_perturbs_each_command_with_eta_of_the_speed():
    quiet = GraphPlayer(chain_graph())
    noisy = quiet.with_noise(seed=3)
    assert noisy.noise == SpeedNoise() and quiet.noise is None
    times = [0.0, 0.01, 0.02]
    plain, a = tracking(quiet, times), tracking(noisy, times)
    noisy.reset()
    assert tracking(noisy, times) == pytest.approx(a)  # the same seed, the same noise
    difference = np.abs(a - plain).max()
    assert 0 < difference < 5 * 0.035  # eta at rest (no speed): alpha = 0.035 rad


def test_a_graph_file_round_trips_and_sits_beside_its_motion(tmp_path):
    graph = chain_graph()
    graph.start, graph.motion_digest, graph.runs = "prone", "ab" * 32, 7
    path = graph_path(tmp_path / "walk.json")
    assert path == tmp_path / "walk.graph.json"
    save_graph(graph, path)
    back = load_graph(path, JOINTS)
    assert back.angles == pytest.approx(graph.angles) and back.times_s == pytest.approx(graph.times_s)
    assert back.edges == graph.edges
    assert (back.start, back.motion_digest, back.runs, back.delta) == ("prone", "ab" * 32, 7, 2.0)
    assert back.angle_scale_rad == 0.1 and back.best_edges()[0].tolist() == graph.best_edges()[0].tolist()


@pytest.mark.parametrize(("damage", "message"), [
    (lambda doc: b"\xff\xfe", r"byte 0: expected UTF-8"),
    (lambda doc: b'{"format": ', r"line 1 column \d+: expected JSON"),
    (lambda doc: {**doc, "format": "touchmotion.keyframes"}, r"format: expected 'touchmotion.motion_graph'"),
    (lambda doc: {**doc, "version": 9}, r"version: expected 1 or 2 \(this program's\), found 9"),
    (lambda doc: {k: v for k, v in doc.items() if k != "tick_s"}, r"tick_s: missing"),
    (lambda doc: {**doc, "delta": "2"}, r"delta: expected a whole number or a number, found str"),
    (lambda doc: {**doc, "delta": -1}, r"delta: expected a positive number"),
    (lambda doc: {**doc, "nodes": {**doc["nodes"], "touch": [[0.0]] * 4}},
     r"nodes: 5 angle rows, 4 touch rows and 5 times"),
    (lambda doc: {**doc, "nodes": {**doc["nodes"], "angles_rad": [[0, "x"]] * 5}}, r"nodes\.angles_rad: expected rows"),
    (lambda doc: {**doc, "edges": [{"from": 0, "to": 9, "weight": 1, "dwell_ticks": {"1": 1}}]},
     r"edges\[0\]: expected two different node indices below 5, found 0 -> 9"),
    (lambda doc: {**doc, "edges": [{"from": 0, "to": 1, "weight": 1, "dwell_ticks": {"x": 1}}]},
     r"edges\[0\]\.dwell_ticks: expected whole numbers"),
    (lambda doc: {**doc, "edges": [{"from": 0, "to": 1, "weight": 0, "dwell_ticks": {"1": 1}}]},
     r"edges\[0\]: expected a weight >= 1"),
    (lambda doc: {**doc, "edges": doc["edges"][:1] * 2}, r"edges\[1\]: the edge 0 -> 1 is listed twice"),
    (lambda doc: {**doc, "joints": ["b", "a"]}, r"joints: expected this robot's 2 joints"),
])
def test_a_damaged_graph_file_is_one_clear_error(tmp_path, damage, message):
    path = tmp_path / "walk.graph.json"
    save_graph(chain_graph(), path)
    damaged = damage(json.loads(path.read_text()))
    path.write_bytes(damaged if isinstance(damaged, bytes) else json.dumps(damaged).encode())
    with pytest.raises(InputError, match=message) as error:
        load_graph(path, JOINTS)
    assert str(path) in str(error.value)


def test_a_missing_graph_file_says_to_build_it(tmp_path):
    with pytest.raises(InputError, match="not found \\(build the motion graph first\\)"):
        load_graph(tmp_path / "walk.graph.json")


def test_the_servo_targets_of_the_runs_are_kept_per_node_and_played(tmp_path):
    times, postures, touch = run([0.0] * 3 + [0.5] * 3, tick_s=0.001)
    commands = postures + 0.1  # the open loop commanded 0.1 rad more than the servos reached
    graph = build_graph([(times, postures, touch, commands)], JOINTS, 1, 1.0, 0.001, **SCALES)
    assert graph.commands[:, 0] == pytest.approx([0.1, 0.6])
    save_graph(graph, tmp_path / "g.graph.json")
    back = load_graph(tmp_path / "g.graph.json", JOINTS)
    assert back.commands == pytest.approx(graph.commands)
    player = GraphPlayer(back)
    assert player.targets == "commands" and player.start_posture[0] == pytest.approx(0.1)
    assert player.act(0.0, sensed(0.0))[0] == pytest.approx(0.1)  # node 0's target, toward node 1's
    assert GraphPlayer(back, targets="angles").start_posture[0] == pytest.approx(0.0)  # the thesis's choice
    with pytest.raises(ValueError, match="servo targets with every run or with none"):
        build_graph([(times, postures, touch, commands), (times, postures, touch)], JOINTS, 1, 1.0, 0.001)


def test_the_pruned_graph_goes_forward_in_time_past_a_heavier_chatter_edge_back():
    graph = chain_graph()
    graph.edges[(2, 1)] = Edge(9, {1: 9})  # the runs chattered across the border of nodes 1 and 2
    graph.edges[(4, 3)] = Edge(9, {1: 9})
    heads, durations = graph.best_edges()
    assert heads.tolist() == [1, 2, 3, 4, 0]  # 4 -> 0 is forward: on to the next cycle
    assert durations == pytest.approx([0.03] * 5)
    del graph.edges[(2, 3)]  # a node with only an edge back keeps it
    assert graph.best_edges()[0][2] == 1


# -- fall statistics (version 2) -------------------------------------------------------------------

def test_the_graph_counts_where_its_runs_fell_per_node_and_per_degree_of_inclination(tmp_path):
    # joint a: 0 for 50 ticks (node 0), then 0.5 for 150 ticks (node 1); 10 ms ticks, horizon 1 s
    times, postures, touch = run([0.0] * 50 + [0.5] * 150, tick_s=0.01)
    times = times % 0.1  # both nodes within one 0.1 s of the cycle: only joint a tells them apart
    upright = np.radians(np.full(200, 2.5))
    tipping = np.radians(np.r_[np.full(100, 2.5), np.linspace(3, 80, 100)])
    graph = build_graph([(times, postures, touch, postures, upright, None),
                         (times, postures, touch, postures, tipping, 180)], JOINTS, 1, 1.0, 0.01, **SCALES)
    assert graph.has_fall_statistics and graph.n_nodes == 2
    assert graph.visits.tolist() == [2, 2] and graph.falls.tolist() == [0, 1]  # node 0 left 1.8 s before the fall
    assert graph.fall_risk() == pytest.approx([0.0, 0.5])
    # per degree: the upright run's 200 samples and the tipping run's first 100 at 2.5 degrees; of
    # those the 20 within 1 s of the fall (samples 80..99) were followed by it; the rest all tipping
    assert graph.inclination_visits[2] == 300 and graph.inclination_falls[2] == 20
    assert graph.inclination_visits.sum() == 400 and graph.inclination_falls.sum() == 120
    risk = graph.inclination_risk(min_samples=50)
    assert risk[2] == pytest.approx(20 / 300) and np.isnan(risk[40])  # too few samples at 40 degrees
    save_graph(graph, tmp_path / "g.graph.json")
    doc = json.loads((tmp_path / "g.graph.json").read_text())
    assert doc["version"] == 2 and doc["fall_statistics"]["falls"] == [0, 1]
    back = load_graph(tmp_path / "g.graph.json", JOINTS)
    assert back.visits.tolist() == [2, 2] and back.inclination_falls.tolist() == graph.inclination_falls.tolist()
    with pytest.raises(ValueError, match="inclinations with every run or with none"):
        build_graph([(times, postures, touch, postures, upright, None), (times, postures, touch, postures)],
                    JOINTS, 1, 1.0, 0.01)


def test_a_version_1_graph_file_is_still_read_and_has_no_fall_statistics(tmp_path):
    path = tmp_path / "walk.graph.json"
    save_graph(chain_graph(), path)
    doc = json.loads(path.read_text())
    assert "fall_statistics" not in doc
    path.write_text(json.dumps({**doc, "version": 1}))
    graph = load_graph(path, JOINTS)
    assert not graph.has_fall_statistics and graph.fall_risk().tolist() == [0.0] * 5
    assert not GraphPlayer(graph).caution
    with pytest.raises(ValueError, match="no fall statistics"):
        GraphPlayer(graph, caution=True)


def with_falls(graph, risky_from_deg=6, risky_nodes=()):
    """``graph`` with fall statistics: inclinations from ``risky_from_deg`` fell within the horizon
    in 1 of 10 samples (fewer below), and the nodes ``risky_nodes`` fell after every pass."""
    visits = np.full(graph.n_nodes, 10)
    graph.visits, graph.falls = visits, np.where(np.isin(np.arange(graph.n_nodes), risky_nodes), 10, 0)
    graph.inclination_visits = np.full(90, 100)
    graph.inclination_falls = np.where(np.arange(90) >= risky_from_deg, 10, 1)
    graph.__post_init__()
    return graph


@pytest.mark.parametrize(("damage", "message"), [
    (lambda stats: {**stats, "falls": [20, 0, 0, 0, 0]}, r"fall_statistics: expected 0 <= falls <= visits"),
    (lambda stats: {**stats, "visits": [10] * 4}, r"fall_statistics\.visits: expected 5 counts, found 4"),
    (lambda stats: {**stats, "inclination_falls": [0.5] * 90}, r"fall_statistics\.inclination_falls: expected whole"),
    (lambda stats: {**stats, "inclination_bin_deg": 2}, r"fall_statistics\.inclination_bin_deg: expected 1"),
    (lambda stats: {**stats, "inclination_visits": [1e300] * 90}, r"inclination_visits: expected counts"),
    (lambda stats: {**stats, "falls": [-1] * 5}, r"fall_statistics\.falls: expected counts from 0"),
    (lambda stats: {k: v for k, v in stats.items() if k != "horizon_s"}, r"fall_statistics\.horizon_s: missing"),
])
def test_damaged_fall_statistics_are_one_clear_error(tmp_path, damage, message):
    path = tmp_path / "walk.graph.json"
    save_graph(with_falls(chain_graph()), path)
    doc = json.loads(path.read_text())
    path.write_text(json.dumps({**doc, "fall_statistics": damage(doc["fall_statistics"])}))
    with pytest.raises(InputError, match=message) as error:
        load_graph(path, JOINTS)
    assert str(path) in str(error.value)


def inclined(angle_a, inclination_deg):
    return SimpleNamespace(posture=np.array([angle_a, 0.0]), touch=np.array([0.0]), com=None,
                           orientation=np.array([np.radians(inclination_deg), 0.0]))


def test_where_falls_begin_the_player_slows_its_own_time_for_a_while():
    graph = with_falls(chain_graph(), risky_from_deg=6)
    player = GraphPlayer(graph, slow_tempo=0.5, caution_s=0.05)
    assert player.caution and player.risky_inclination_rad == pytest.approx(np.radians(6))
    plain = GraphPlayer(graph, caution=False)
    for p in (player, plain):
        p.act(0.0, inclined(0.0, 2))  # node 0 -> node 1 over 30 ms
    assert player.act(0.01, inclined(0.0, 3))[0] == pytest.approx(plain.act(0.01, inclined(0.0, 3))[0])
    # inclined past 6 degrees: from the next tick the command runs at half the clock's pace
    assert player.act(0.02, inclined(0.0, 7))[0] == pytest.approx(0.5 * 1.5 / 3)
    assert plain.act(0.02, inclined(0.0, 7))[0] == pytest.approx(1.0 / 3)
    assert player.cautions == 1 and "tempo where falls begin" in player.status()
    # upright again: still slow for caution_s (50 ms) after the last risky tick (its own time falls
    # behind by half of each of those ticks), then at the clock's pace
    lags = []
    for t in (0.03, 0.04, 0.05, 0.06, 0.07, 0.08):
        player.act(t, inclined(0.0, 2))
        lags.append(player._lag_s)
    assert lags == pytest.approx([0.01, 0.015, 0.02, 0.025, 0.025, 0.025])
    assert player.cautions == 1 and player.careful_ticks == 5 and "tempo" not in player.status()
    holding = GraphPlayer(graph, slow_tempo=0.0, caution_s=0.05)
    holding.act(0.0, inclined(0.0, 2))
    first = holding.act(0.01, inclined(0.0, 7)).copy()
    assert holding.act(0.02, inclined(0.0, 7)) == pytest.approx(first)  # tempo 0: it holds still
    with pytest.raises(ValueError, match="slow_tempo: expected a number from 0 to 1"):
        GraphPlayer(graph, slow_tempo=2)


def test_a_robot_without_an_imu_and_the_unknown_aims_skip_risky_nodes():
    graph = with_falls(chain_graph(), risky_from_deg=6, risky_nodes=[2])
    player = GraphPlayer(graph)
    player.act(0.0, sensed(0.0))  # no orientation: the inclination is not looked at
    assert player.cautions == 0
    far = SimpleNamespace(posture=np.array([0.9, 0.6]), touch=np.array([0.0]), com=None)
    player.act(0.03, far)  # unknown: the nearest later node is node 2, a risky one; node 3 is the safe one
    assert not player.known and player.aim == 3
    assert GraphPlayer(graph, caution=False).aim is None
    plain = GraphPlayer(graph, caution=False)
    plain.act(0.0, sensed(0.0))
    plain.act(0.03, far)
    assert plain.aim == 2


def test_algorithm_1_as_written_takes_the_heaviest_edge_whichever_way_and_t_star_jumps():
    graph = chain_graph()
    graph.edges[(1, 0)] = Edge(5, {2: 1})  # heavier than 1 -> 2, and back in time
    player = GraphPlayer(graph, algorithm="thesis")
    assert player.targets == "angles" and not player.caution
    player.act(0.0, sensed(0.0))  # node 0 -> node 1 over the mode (30 ms); t* jumps to node 1's time
    assert player.aim == 1 and player.virtual_time_s == pytest.approx(0.2) and player.clock_s == 0.0
    assert player.act(0.02, sensed(0.0))[0] == pytest.approx(1.0 / 3)  # executed to its end
    assert player.commands == 1
    player.act(0.03, sensed(0.5))  # on node 1 (the state's time is t* = 0.2 s): its heaviest edge, back
    assert player.aim == 0 and player.virtual_time_s == 0.0 and player.commands == 2
    improved = GraphPlayer(graph)
    improved.act(0.0, sensed(0.0))
    improved.act(0.03, sensed(0.5))
    assert improved.aim == 2  # the improved player keeps the edge forward


def test_algorithm_1_as_written_aims_past_t_star_from_an_unknown_state_over_t_c():
    player = GraphPlayer(chain_graph(), algorithm="thesis")
    far = SimpleNamespace(posture=np.array([0.9, 0.6]), touch=np.array([0.0]), com=None)
    assert player.act(0.0, far) == pytest.approx([0.9, 0.6])  # from the sensed angles
    assert not player.known and player.aim == 1 and player.unknown_commands == 1  # later than t* = 0
    assert player.act(0.025, far) == pytest.approx([0.7, 0.3])  # halfway at 25 of T_C = 50 ms
    player.act(0.05, far)  # the command is over: the next aim is later than t* = 0.2 s
    assert player.aim == 2 and player.virtual_time_s == pytest.approx(0.4)
    every = GraphPlayer(chain_graph(), algorithm="thesis", every_tick=True)
    every.act(0.0, far)
    every.act(0.01, far)  # deciding every tick: t* has moved on, so the aim does at once
    assert every.aim == 2 and every.commands == 2
    with pytest.raises(ValueError, match="algorithm"):
        GraphPlayer(chain_graph(), algorithm="literal")
