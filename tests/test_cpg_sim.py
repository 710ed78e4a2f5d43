"""CPG motions in the simulation: the bundled samples run without falling or colliding, the
collision guard, the simulated user's touches, the genetic algorithm's determinism across worker
counts, and the two experiment commands and `simulate` on a .cpg.json (tiny settings)."""

from __future__ import annotations

import json
import subprocess
import sys
from dataclasses import replace

import numpy as np
import pytest

from conftest import MOTIONS, ROOT
from robot.collision import CollisionGuard, SelfCollision
from robot.cpg import CpgMotion
from robot.formats.cpg_file import load_cpg
from sim.cpg_ga import GaSettings, decode, evolve, gene_bounds
from sim.cpg_trials import TrialSpec, run_trial
from sim.cpg_user import GOALS, TouchPlan, mirrored_sensor, perform

SAMPLES = ["crawl", "sidestep", "walk"]


def run(*args, timeout=300):
    return subprocess.run([sys.executable, "main.py", *args], cwd=ROOT, capture_output=True, text=True,
                          timeout=timeout)


@pytest.mark.parametrize("name", SAMPLES)
def test_the_sample_cpg_motions_make_way_without_falling_or_colliding(vision4g, name):
    motion = load_cpg(MOTIONS / f"{name}.cpg.json", vision4g.joint_names)
    assert motion.start == GOALS[name].start
    trial = run_trial(TrialSpec(vision4g.name, motion, 6.0, GOALS[name].direction))
    assert not trial.result.fell and not trial.colliding
    assert trial.speed_m_s > 0.01  # it makes way (forward, or sideways for the side step): more than 1 cm/s


def test_the_guard_never_commands_a_collision_and_names_the_parts(vision4g):
    elbow = vision4g.joint_index["RelbowRoll"]
    motion = CpgMotion.resting(vision4g.joint_names).with_oscillator(elbow, amplitude=0.5)  # swings +-0.7 rad
    checker = SelfCollision(vision4g)
    guard = CollisionGuard(checker, vision4g.clamp(motion.sample(0.0)))
    blocked = set()
    for target in vision4g.clamp(motion.sample_many(np.arange(0.0, 6.0, 0.01))):
        step = guard.step(target)
        assert checker.colliding(step.posture) == set()
        if not step.free:
            blocked |= {vision4g.parts[p].name for p in step.parts}
        else:
            assert np.array_equal(step.posture, target) and not step.parts
    assert "Rhand" in blocked  # the swinging forearm would hit the body: drawn red, never commanded


def test_the_simulated_user_touches_through_the_protocol(vision4g):
    motion = CpgMotion.resting(vision4g.joint_names, start="prone")
    assert mirrored_sensor(vision4g, "RarmLeft") == "LarmRight" and mirrored_sensor(vision4g, "bodyFront") is None
    edited, texts = perform(vision4g, motion, TouchPlan("RhandFront", "medium", 0.0, repeats=2, mirror="same"))
    right, left = vision4g.joint_index["RshoulderPitch"], vision4g.joint_index["LshoulderPitch"]
    assert len(texts) == 4 and all("amplitude" in t for t in texts)
    assert edited.oscillators[right].amplitude > 0 and edited.oscillators[left].amplitude > 0
    faster, texts = perform(vision4g, motion, TouchPlan("bodyBack", "double-up", 0.25))
    assert faster.base_frequency == pytest.approx(motion.base_frequency + 1) and texts[0].startswith("base")


def test_the_ga_gives_the_same_crawl_with_one_or_two_workers(vision4g):
    settings = GaSettings(population=3, generations=2, trial_s=0.4, seed=7)
    one = evolve(vision4g, settings, workers=1)
    two = evolve(vision4g, settings, workers=2)
    assert one.motion == two.motion and one.fitness == two.fitness
    assert one.best_per_generation == two.best_per_generation and one.trials == 3 + 3  # no elitism
    assert one.fitness == max(one.best_per_generation)  # the result is the best any generation met
    _, high = gene_bounds(vision4g)
    decoded = decode(high, vision4g, "prone")
    assert all(o.multiple == 2 for o in decoded.oscillators) and decoded.start == "prone"
    kept = evolve(vision4g, replace(settings, elitism=1), workers=1)
    assert kept.trials == 3 + 2 and kept.best_per_generation[1] >= kept.best_per_generation[0]  # the best is kept
    with pytest.raises(ValueError, match="elitism"):
        GaSettings(population=3, elitism=3)


def test_experiment_commands_print_one_json_line(tmp_path):
    out = tmp_path / "ga.cpg.json"
    result = run("experiment", "cpg-ga", "--population", "2", "--generations", "1", "--trial-seconds", "0.3",
                 "--check-seconds", "0.3", "--workers", "1", "--json", "--out", str(out))
    assert result.returncode == 0, result.stderr
    report = json.loads(result.stdout)
    assert report["touches"] == 0 and {"speed_m_s", "roll_range_deg", "pitch_range_deg", "fell"} <= set(report)
    assert load_cpg(out).start == "prone"
    result = run("experiment", "cpg-touch", "--motion", "crawl", "--rounds", "1", "--candidates", "2",
                 "--trial-seconds", "0.3", "--check-seconds", "0.3", "--workers", "1")
    assert result.returncode == 0, result.stderr
    assert "touches" in result.stdout and "pitch range" in result.stdout
    result = run("experiment", "cpg-touch", "--out", str(tmp_path / "x.json"))
    assert result.returncode != 0 and "--out" in result.stderr and ".cpg.json" in result.stderr


def test_simulate_runs_a_cpg_file():
    result = run("simulate", str(MOTIONS / "crawl.cpg.json"), "--duration", "1", "--json")
    assert result.returncode == 0, result.stderr
    report = json.loads(result.stdout)
    assert report["sim_time_s"] == pytest.approx(1.0) and not report["fell"]
