"""The chemotaxis player closed loop in the simulation, and ``main.py experiment chemotaxis``:
tiny runs, the same JSON whether the rollouts run here or on two worker processes."""

from __future__ import annotations

import json
import subprocess
import sys

import numpy as np

from conftest import MOTIONS, ROOT
from robot.formats.motion_io import load_motion
from robot.model import load_robot
from sim.chemotaxis import ChemotaxisPlayer
from sim.run import run_policy
from sim.simulation import Simulation


class Recording(ChemotaxisPlayer):
    """The player, keeping the distance A it measured at each tick, the goal it aimed at and the
    offset of its targets from the motion."""

    def reset(self):
        super().reset()
        self.distances, self.goals, self.offsets = [], [], []

    def act(self, t_s, state):
        targets = super().act(t_s, state)
        self.distances.append(self._distance)
        self.goals.append(self.goal(t_s))
        self.offsets.append(targets - np.clip(self.motion.sample(self.motion.playback_time(t_s)),
                                              self.lower_rad, self.upper_rad))
        return targets


def test_a_short_closed_loop_run_follows_the_motion_and_repeats_for_a_seed():
    robot = load_robot("vision4g")
    crawl = load_motion(MOTIONS / "crawl.json", robot.joint_names)
    player = Recording(crawl, robot.lower_rad, robot.upper_rad, version=2, k=4, eta=0.005, seed=3)
    first = run_policy(Simulation(robot), player, 1.0, crawl.start)
    assert len(player.distances) == 100  # asked at every 10 ms tick
    tracking = np.mean(player.distances)
    # holding the first posture would leave the sensed joints this far from the goals
    holding = np.mean([np.linalg.norm(player.start_posture - goal) for goal in player.goals])
    assert tracking < 0.7 * holding
    offsets = np.abs(player.offsets)
    assert offsets.max() <= 0.1 + 1e-12 and np.count_nonzero(offsets.max(axis=1)) > 50  # the walk bends it
    again = run_policy(Simulation(robot), player, 1.0, crawl.start)
    assert {**first.as_dict(), "wall_time_s": 0} == {**again.as_dict(), "wall_time_s": 0}


def run(*args):
    return subprocess.run([sys.executable, "main.py", "experiment", "chemotaxis", *args], cwd=ROOT,
                          capture_output=True, text=True, timeout=240)


def test_experiment_json_is_the_same_on_one_or_two_workers():
    tiny = ["--runs", "2", "--duration", "0.5", "--env", "flat,rough", "--seed", "7", "--json"]
    here = run(*tiny, "--workers", "1")
    assert here.returncode == 0, here.stderr
    pooled = run(*tiny, "--workers", "2")
    assert pooled.returncode == 0, pooled.stderr
    assert here.stdout == pooled.stdout
    rows = [json.loads(line) for line in here.stdout.splitlines()]
    assert [(r["env"], r["player"]) for r in rows] == [(e, p) for e in ("flat", "rough")
                                                      for p in ("open_loop", "v1", "v2")]
    by = {(r["env"], r["player"]): r for r in rows}
    assert by["flat", "open_loop"]["thesis_distance_m"] == 5.40
    assert by["rough", "v2"]["thesis_distance_m"] == 2.07 and by["rough", "v2"]["t_q_ms"] == 192.0
    assert all(r["runs"] == 2 and r["duration_s"] == 0.5 for r in rows)
    # the players really play: chemotaxis moves the robot differently from open loop
    assert by["flat", "v2"]["mean_distance_m"] != by["flat", "open_loop"]["mean_distance_m"]
    assert by["flat", "open_loop"]["std_distance_m"] == 0.0  # flat and open loop: deterministic
    assert by["rough", "open_loop"]["std_distance_m"] > 0.0  # each run on its own tiles


def test_a_sweep_over_k_and_the_table():
    result = run("--runs", "1", "--duration", "0.2", "--env", "flat", "--version", "2", "--k", "0-1",
                 "--eta", "0.01,0.005", "--workers", "1")
    assert result.returncode == 0, result.stderr
    lines = result.stdout.splitlines()
    assert "1 runs of 0.2 s" in lines[0] and "thesis m" in lines[1]
    assert len(lines) == 3 + 1 + 4  # title, header, rule; open loop and 2 x 2 configurations


def test_bad_options_are_clear_errors():
    result = run("--k", "x")
    assert result.returncode == 2 and "--k" in result.stderr and "0-9" in result.stderr
    result = run("--env", "flat,bumpy", "--runs", "1", "--duration", "0.1")
    assert result.returncode == 2 and "bumpy" in result.stderr and "Traceback" not in result.stderr
    result = run("--motion", "nosuch.json", "--runs", "1")
    assert result.returncode == 2 and "nosuch.json" in result.stderr
