"""The thesis's baseline for CPG motions (5.5): a genetic algorithm over the same parameters the
touches edit, its fitness the forward speed alone.  Qt-free.

As in the thesis: population 20, 60 generations, real-valued encoding, roulette-wheel selection,
every child mutated (mutation probability 1), the fitness the average speed over one minute, no
elitism (each generation is all children), and every trial played through the self-collision
prevention of 5.4 (``sim.cpg_trials``).  Not given there, chosen here: uniform crossover of two
roulette-chosen parents, Gaussian mutation of every gene by ``MUTATION_SCALE`` of its range, and a
fall costing 1 m/s of fitness (a fallen robot is not crawling); ``elitism`` keeps that many best
individuals unchanged (an option; 0 as the thesis).  The result is the best individual any
generation evaluated.  The genes per joint are mu in [0, MAX_MU], phi in [0, 2 pi), the offset
within the joint's limits (at most ``MAX_OFFSET_RAD`` either way) and the frequency multiple p in
{1, .., MAX_MULTIPLE} (a real gene, floored); one more gene is omega_0.

Each generation's trials go through ``sim.runner.run_tasks`` (``sim.cpg_trials.run_trial``), all
generations on one pool (``sim.runner.shared_runner``); the generator lives in the calling
process, so a seed gives the same result for any ``workers``.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from robot.cpg import CpgMotion, Oscillator
from sim.cpg_trials import Trial, TrialSpec, run_trial
from sim.runner import run_tasks, shared_runner

MAX_MU = 0.8
MAX_OFFSET_RAD = 1.2
MAX_MULTIPLE = 2
BASE_FREQUENCY_RANGE = (0.5, 6.5)  # rad/s
MUTATION_SCALE = 0.05
FALL_COST_M_S = 1.0


@dataclass(frozen=True)
class GaSettings:
    population: int = 20
    generations: int = 60
    trial_s: float = 60.0  # "the average speed over one minute"
    seed: int = 0
    start: str = "prone"  # the thesis's GA made a crawl
    elitism: int = 0
    collision_prevention: bool = True

    def __post_init__(self) -> None:
        if self.population < 2:
            raise ValueError(f"population: expected at least 2, found {self.population}")
        if self.generations < 1:
            raise ValueError(f"generations: expected at least 1, found {self.generations}")
        if not 0 <= self.elitism < self.population:
            raise ValueError(f"elitism: expected 0 to {self.population - 1}, found {self.elitism}")
        if not self.trial_s > 0:
            raise ValueError(f"trial_s: expected a positive number of seconds, found {self.trial_s}")


@dataclass
class GaResult:
    motion: CpgMotion
    trial: Trial
    fitness: float
    best_per_generation: list[float] = field(default_factory=list)
    trials: int = 0


def gene_bounds(robot) -> tuple[np.ndarray, np.ndarray]:
    """(low, high) of every gene: per joint (mu, phi, offset, multiple), then omega_0."""
    low, high = [], []
    for k in range(robot.n_joints):
        lower = max(robot.lower_rad[k], -MAX_OFFSET_RAD)
        upper = min(robot.upper_rad[k], MAX_OFFSET_RAD)
        low += [0.0, 0.0, lower, 1.0]
        high += [MAX_MU, 2 * math.pi, upper, MAX_MULTIPLE + 1 - 1e-9]
    low.append(BASE_FREQUENCY_RANGE[0])
    high.append(BASE_FREQUENCY_RANGE[1])
    return np.array(low), np.array(high)


def decode(genes: np.ndarray, robot, start: str, name: str = "ga-crawl") -> CpgMotion:
    per_joint = np.asarray(genes[:-1]).reshape(robot.n_joints, 4)
    oscillators = tuple(Oscillator(offset=float(o), amplitude=float(mu), phase=float(phi), multiple=int(p))
                        for mu, phi, o, p in per_joint)
    return CpgMotion(tuple(robot.joint_names), oscillators, float(genes[-1]), robot=robot.name, name=name,
                     start=start)


def fitness(trial: Trial) -> float:
    return trial.speed_m_s - FALL_COST_M_S * trial.result.fell


def _roulette(rng: np.random.Generator, values: np.ndarray, count: int) -> np.ndarray:
    weights = values - values.min() + 1e-9
    return rng.choice(len(values), size=count, p=weights / weights.sum())


def evolve(robot, settings: GaSettings = GaSettings(), workers: int | None = None, scheduler: str | None = None,
           progress: Callable[[int, float], None] | None = None) -> GaResult:
    """Run the genetic algorithm; ``progress(generation, best fitness)`` after each generation."""
    rng = np.random.default_rng(settings.seed)
    low, high = gene_bounds(robot)
    span = high - low
    phase_genes = np.zeros(len(low), dtype=bool)
    phase_genes[1:-1:4] = True
    population = rng.uniform(low, high, size=(settings.population, len(low)))

    def evaluate(genomes: np.ndarray) -> list[Trial]:
        specs = [TrialSpec(robot.name, decode(g, robot, settings.start), settings.trial_s, "forward",
                           check_collisions=False, collision_prevention=settings.collision_prevention)
                 for g in genomes]
        return run_tasks(run_trial, specs, workers=workers, scheduler=scheduler)

    with shared_runner(workers, scheduler):  # one pool for every generation
        trials = evaluate(population)
        values = np.array([fitness(t) for t in trials])
        result = GaResult(decode(population[0], robot, settings.start), trials[0], -math.inf, trials=len(trials))
        for generation in range(settings.generations):
            best = int(np.argmax(values))
            if values[best] > result.fitness:
                result.motion, result.trial, result.fitness = decode(population[best], robot, settings.start), \
                    trials[best], float(values[best])
            result.best_per_generation.append(float(values[best]))
            if progress is not None:
                progress(generation + 1, float(values[best]))
            if generation == settings.generations - 1:
                break
            parents = _roulette(rng, values, 2 * (settings.population - settings.elitism)).reshape(-1, 2)
            take_first = rng.random((len(parents), len(low))) < 0.5
            children = np.where(take_first, population[parents[:, 0]], population[parents[:, 1]])
            children = children + rng.normal(0.0, MUTATION_SCALE, children.shape) * span
            children[:, phase_genes] %= 2 * math.pi
            children = np.clip(children, low, high)
            child_trials = evaluate(children)
            elite = np.argsort(-values, kind="stable")[:settings.elitism]
            population = np.vstack([population[elite], children])
            trials = [*(trials[i] for i in elite), *child_trials]
            values = np.array([fitness(t) for t in trials])
            result.trials += len(child_trials)
        return result
