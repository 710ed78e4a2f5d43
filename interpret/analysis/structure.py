"""Structure in the taught meanings: rules sensor sets -> motor sets (Tables 4.3-4.6), the PCA
subspace of touch responses and postures (Figs. 4.25-4.28), and user distances with
multidimensional scaling (Fig. 3.25).  Qt-free."""

from __future__ import annotations

import itertools
import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from interpret.analysis.usage import SENSOR_ON, motor_classes


@dataclass(frozen=True)
class Rule:
    """Sigma -> Theta (Tables 4.3-4.6): whenever all of ``sensors`` are pressed, every joint of
    ``motors`` moves by more than 5 degrees (either way); no example contradicts it, no smaller
    sensor set implies the same motors, and ``motors`` is the largest such set.  ``new_motors``
    (Theta-bar) are those no rule on fewer of these sensors predicts; the rest are in parentheses
    in the thesis.  ``support``: the examples pressing the sensors (all of them move the motors)."""

    sensors: tuple[int, ...]
    motors: tuple[int, ...]
    new_motors: tuple[int, ...]
    support: int


def extract_rules(touches: np.ndarray, deltas: np.ndarray, max_sensors: int = 4, min_support: int = 2,
                  sensor_on: float = SENSOR_ON) -> list[Rule]:
    """Every minimal rule with up to ``max_sensors`` sensors, at least ``min_support`` examples
    and something of its own to say (Theta-bar not empty), most supported first.

    Theta(Sigma) is the intersection of the moved-joint sets of the examples pressing Sigma; it can
    only grow with Sigma, so a rule is minimal exactly when Theta-bar = Theta(Sigma) minus the
    Theta of its subsets one sensor smaller is not empty.
    """
    pressed = np.asarray(touches) > sensor_on
    moved = motor_classes(deltas) != 0
    theta: dict[tuple[int, ...], tuple[int, frozenset]] = {}  # sensor set -> (support, motors)

    def lookup(sensors: tuple[int, ...]) -> tuple[int, frozenset]:
        if sensors not in theta:
            rows = np.all(pressed[:, list(sensors)], axis=1)
            theta[sensors] = (int(rows.sum()), frozenset(np.flatnonzero(np.all(moved[rows], axis=0)).tolist()))
        return theta[sensors]

    candidates = set()
    for row in pressed:
        on = np.flatnonzero(row).tolist()
        for size in range(1, min(max_sensors, len(on)) + 1):
            candidates.update(itertools.combinations(on, size))
    rules = []
    for sensors in sorted(candidates, key=lambda c: (len(c), c)):
        support, motors = lookup(sensors)
        if support < min_support or not motors:
            continue
        below = set()
        for k in range(len(sensors) if len(sensors) > 1 else 0):
            below |= lookup(sensors[:k] + sensors[k + 1:])[1]
        new = motors - below
        if new:
            rules.append(Rule(tuple(sensors), tuple(sorted(motors)), tuple(sorted(new)), support))
    return sorted(rules, key=lambda r: (-r.support, len(r.sensors), r.sensors))


@dataclass(frozen=True)
class RuleGroup:
    """The rules that move the same motors, as one row of Tables 4.3-4.6: their sensor sets are
    alternatives; ``support`` counts the examples that press any of them."""

    sensor_sets: tuple[tuple[int, ...], ...]
    motors: tuple[int, ...]  # Theta-bar
    implied: tuple[int, ...]  # Theta minus Theta-bar: predicted by rules on fewer sensors (in parentheses)
    support: int


def group_rules(rules: list[Rule], touches: np.ndarray, sensor_on: float = SENSOR_ON) -> list[RuleGroup]:
    pressed = np.asarray(touches) > sensor_on
    groups: dict[tuple, list[Rule]] = {}
    for rule in rules:
        groups.setdefault((rule.new_motors, rule.motors), []).append(rule)
    out = []
    for (new, motors), members in groups.items():
        matched = np.zeros(len(pressed), dtype=bool)
        for rule in members:
            matched |= np.all(pressed[:, list(rule.sensors)], axis=1)
        implied = tuple(j for j in motors if j not in new)
        out.append(RuleGroup(tuple(r.sensors for r in members), new, implied, int(matched.sum())))
    return sorted(out, key=lambda g: (-g.support, min(len(s) for s in g.sensor_sets), g.sensor_sets))


def sensor_expression(sensor_sets: tuple[tuple[int, ...], ...], names: list[str]) -> str:
    """The alternatives as a propositional formula with the common sensors factored out, as the
    thesis writes them: {a, b, c} and {a, b, d} -> "a ∧ b ∧ (c ∨ d)"."""

    def factor(terms: list[frozenset]) -> tuple[str, bool]:
        """(formula, whether it is a disjunction at its top level)."""
        if len(terms) == 1:
            return " ∧ ".join(names[s] for s in sorted(terms[0])), False
        counts: dict[int, int] = {}
        for term in terms:
            for s in term:
                counts[s] = counts.get(s, 0) + 1
        best = min(counts, key=lambda s: (-counts[s], s))
        if counts[best] < 2:
            return " ∨ ".join(factor([t])[0] for t in sorted(terms, key=sorted)), True
        inside = [t - {best} for t in terms if best in t]
        outside = [t for t in terms if best not in t]
        if any(not t for t in inside):  # best alone is an alternative: it absorbs the others
            part = names[best]
        else:
            inner, disjunction = factor(inside)
            part = f"{names[best]} ∧ ({inner})" if disjunction else f"{names[best]} ∧ {inner}"
        if not outside:
            return part, False
        return f"{part} ∨ {factor(outside)[0]}", True

    return factor([frozenset(s) for s in sensor_sets])[0]


def pca_reconstruction_error(vectors: np.ndarray, max_components: int | None = None) -> np.ndarray:
    """Infinity-norm error of reconstructing every vector from the first q principal components,
    for q = 0 .. max_components (q = 0: the mean only)."""
    x = np.asarray(vectors, float)
    mean = x.mean(axis=0)
    centred = x - mean
    _, _, vt = np.linalg.svd(centred, full_matrices=False)
    limit = vt.shape[0] if max_components is None else min(max_components, vt.shape[0])
    errors = []
    for q in range(limit + 1):
        basis = vt[:q]
        rebuilt = centred @ basis.T @ basis
        errors.append(float(np.max(np.abs(centred - rebuilt))) if len(x) else 0.0)
    return np.array(errors)


def subspace_error(vectors: np.ndarray, subspace_of: np.ndarray, q: int) -> float:
    """Infinity-norm error of ``vectors`` projected on the first q principal directions of
    ``subspace_of`` (do touch responses lie in the subspace of the motion's own postures?)."""
    base = np.asarray(subspace_of, float)
    _, _, vt = np.linalg.svd(base - base.mean(axis=0), full_matrices=False)
    basis = vt[:q]
    x = np.asarray(vectors, float)
    return float(np.max(np.abs(x - x @ basis.T @ basis)))


def online_subspace_errors(responses: np.ndarray, postures_before: list[np.ndarray],
                           max_components: int) -> dict[str, np.ndarray]:
    """The online protocol of Figs. 4.25-4.28: for each taught example e (from the second on),
    the infinity-norm error of reconstructing M_e with the first q principal components of

    - ``responses_online``: the responses M_1 .. M_(e-1) (M_e minus their mean, projected);
    - ``postures_online``: ``postures_before[e]``, the postures reached before M_e was taught
      (M_e, a direction, projected as it is);

    averaged over e, for q = 0 .. max_components.  Where fewer components exist than q, all of
    them are used.  ``responses_full`` is the thesis's reference: PCA of all the responses
    (circular: it contains M_e).  ``examples``: how many e were averaged.
    """
    m = np.asarray(responses, float)
    qs = np.arange(max_components + 1)

    def residual(vector: np.ndarray, vt: np.ndarray, q: int) -> float:
        basis = vt[:q]
        return float(np.max(np.abs(vector - vector @ basis.T @ basis)))

    def directions(vectors: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        mean = vectors.mean(axis=0)
        _, values, vt = np.linalg.svd(vectors - mean, full_matrices=False)
        return mean, vt[values > 1e-9 * max(1.0, float(values.max(initial=0)))]

    online, in_postures = np.zeros(len(qs)), np.zeros(len(qs))
    used = 0
    for e in range(1, len(m)):
        mean, vt = directions(m[:e])
        base = np.asarray(postures_before[e], float)
        _, posture_vt = directions(base.reshape(-1, m.shape[1]))
        online += [residual(m[e] - mean, vt, q) for q in qs]
        in_postures += [residual(m[e], posture_vt, q) for q in qs]
        used += 1
    full = np.zeros(len(qs))
    if len(m):
        mean, vt = directions(m)
        full = np.array([np.mean([residual(row - mean, vt, q) for row in m]) for q in qs])
    scale = max(used, 1)
    return {"responses_online": online / scale if used else np.full(len(qs), np.nan),
            "postures_online": in_postures / scale if used else np.full(len(qs), np.nan),
            "responses_full": full, "examples": np.array(used)}


def user_distances(interpret: list[Callable[[np.ndarray, np.ndarray], np.ndarray]],
                   queries: list[tuple[np.ndarray, np.ndarray]]) -> np.ndarray:
    """dist(u1, u2) = -log |mean_i cos(M_i,u1, M_i,u2)| over all users' queries (thesis 3.5)."""
    answers = np.array([[f(touch, context) for touch, context in queries] for f in interpret])  # (U, Q, m)
    users = len(interpret)
    out = np.zeros((users, users))
    for a, b in itertools.combinations(range(users), 2):
        cosines = []
        for x, y in zip(answers[a], answers[b], strict=True):
            nx, ny = np.linalg.norm(x), np.linalg.norm(y)
            cosines.append(0.0 if nx < 1e-12 or ny < 1e-12 else float(x @ y) / (nx * ny))
        correlation = abs(float(np.mean(cosines))) if cosines else 0.0
        out[a, b] = out[b, a] = -math.log(max(correlation, 1e-12))
    return out


def classical_mds(distances: np.ndarray, dims: int = 2) -> np.ndarray:
    """Points (n, dims) whose Euclidean distances approximate ``distances`` (Torgerson MDS)."""
    d2 = np.asarray(distances, float) ** 2
    n = d2.shape[0]
    centring = np.eye(n) - np.ones((n, n)) / n
    gram = -0.5 * centring @ d2 @ centring
    values, vectors = np.linalg.eigh(gram)
    order = np.argsort(values)[::-1][:dims]
    return vectors[:, order] * np.sqrt(np.maximum(values[order], 0))
