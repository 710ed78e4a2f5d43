"""``main.py experiment thesis``: every part runs (at the tiny size) and the report carries the
measured numbers beside the thesis's; the particle and wheeled models behave as their figures say
where the setting is unambiguous."""

from __future__ import annotations

import argparse
import json

import numpy as np
import pytest

from app.cli.experiment import add_experiment_parser, cmd_experiment
from sim import particles, wheeled
from sim.thesis_runs import windowed_speed


def test_the_thesis_command_writes_the_report_with_our_numbers_beside_the_thesis(tmp_path, capsys):
    parser = argparse.ArgumentParser()
    add_experiment_parser(parser.add_subparsers(dest="command"))
    out = tmp_path / "thesis-results.md"
    args = parser.parse_args(["experiment", "thesis", "--tiny", "--workers", "1", "--json", "--out", str(out)])
    assert cmd_experiment(args) == 0
    parts = {row["part"]: row for row in map(json.loads, capsys.readouterr().out.splitlines())}
    assert set(parts) == {"robust", "chemotaxis", "particles", "wheeled", "cpg", "table3_1"}
    text = out.read_text()
    robust = parts["robust"]
    assert [r["condition"] for r in robust["rows"]] == ["flat", "friction:0.1", "mass:0.5", "slope:20", "rough",
                                                        "rough+noise"]
    flat = robust["rows"][0]
    assert f"| flat | 5.25 / 7.86 | 150% | {flat['open_loop_cm_s']:.2f} | {flat['literal_graph_cm_s']:.2f} |" in text
    assert f"{robust['nodes']} nodes, {robust['edges']} edges (thesis: 66 and 158)" in text
    chem = parts["chemotaxis"]["rows"]
    assert {(r["env"], r["player"]) for r in chem} == {("flat", "open_loop"), ("flat", "v2"), ("rough", "open_loop"),
                                                       ("rough", "v2")}
    assert f"| rough | v2 | 6 | 0.005 | {chem[3]['mean_distance_m']:.3f} |" in text
    ga = parts["cpg"]["rows"][0]
    assert f"| ga | 0 | {ga['speed_cm_s']:.2f} | {ga['roll_range_deg']:.1f} |" in text
    rows = parts["table3_1"]["teachers"]["primitive"]["rows"]
    assert {(r["train"], r["test"]) for r in rows} == {(a, b) for a in ("walk", "kick", "squat_and_stand", "combined")
                                                       for b in ("walk", "kick", "squat_and_stand", "combined")}
    walk = next(r for r in rows if (r["train"], r["test"]) == ("walk", "kick"))
    assert f"| walk | kick | {walk['ridge']:.4f} | {walk['kernel']:.4f} |" in text
    assert "`main.py experiment thesis --size tiny --only robust` (tiny size, " in text
    saved = json.loads(out.with_suffix(".json").read_text())
    assert saved["parts"]["robust"]["rows"] == robust["rows"]
    again = parser.parse_args(["experiment", "thesis", "--tiny", "--only", "wheeled", "--workers", "1",
                               "--out", str(out)])
    assert cmd_experiment(again) == 0  # one part again: the others keep what they measured
    assert f"{robust['nodes']} nodes, {robust['edges']} edges (thesis: 66 and 158)" in out.read_text()


def test_windowed_speed_is_the_distance_between_window_means_over_t():
    tick_s = 0.1
    com = np.column_stack((0.02 * tick_s * np.arange(200), np.zeros(200), np.zeros(200)))  # 2 cm/s along x
    assert windowed_speed(com, tick_s, window_s=4.0) == pytest.approx(0.02)
    assert np.isnan(windowed_speed(com[:80], tick_s, window_s=4.0))  # not longer than 2T


def test_v2_still_approaches_the_goal_behind_a_strong_low_pass_filter():
    rows = particles.low_pass([0.0, 3.0], count=30, steps=400)
    assert rows[0]["v2_mean"] > rows[1]["v2_mean"] > 0  # the filter slows it down, but it still gets closer


def test_the_wheeled_robot_reaches_the_target_only_with_the_bias_and_the_camera_lost_sector_hides_pixels():
    assert wheeled.reaching("none", 1, alpha=0.15, beta=0.05, duration_s=6000.0, targets=8)["reached"] > 0
    assert wheeled.reaching("none", 1, alpha=0.0, beta=0.05, duration_s=1000.0, targets=8)["reached"] == 0
    target = np.array([[0.0, -10.0]])  # straight to the robot's right, inside the black sector
    seen = wheeled.red_pixels(np.zeros((1, 2)), np.zeros(1), target, "none")
    hidden = wheeled.red_pixels(np.zeros((1, 2)), np.zeros(1), target, "camera")
    assert seen[0] > 0 and hidden[0] == 0
