"""The particle experiments of thesis 6.2.2-6.2.7 in numpy: many robots (points) at once, each
steered toward the origin by the chemotaxis rules of ``sim.chemotaxis`` (batched: one row of
``u`` per particle, ``ΔA`` its own decrease of the distance to the goal).  Qt-free.

Each function returns plain numbers (the thesis's figures have no tables; what each figure shows
is said in its docstring, and ``docs/thesis-results.md`` puts ours beside it):

- ``bias_noise_sweep`` (Fig. 6.10): v1, holonomic, u the translation, from [10, 10], alpha 1e-2,
  beta swept: distance travelled toward the goal in 1000 steps;
- ``heading_noise_sweep`` (Fig. 6.19): v2 with a fixed eta, u the heading of a step of length s:
  performance psi = (|x0| - |x_N|) / (N s) and the variance of u, per eta;
- ``nonlinear`` (Fig. 6.20), ``dead_time`` (Fig. 6.21), ``low_pass`` (Fig. 6.22): v1 against v2;
- ``dimensions`` (Fig. 6.24): v2 in p dimensions from [-1, 0, ..., 0].
"""

from __future__ import annotations

import numpy as np

from sim.chemotaxis import ChemotaxisV1, ChemotaxisV2

BOX = 0.1  # Fig. 6.10: the translation per step is kept within ±BOX per axis (the thesis gives no bound)


def _walk(rule, x0: np.ndarray, steps: int, move) -> np.ndarray:
    """Run ``rule`` (batched) for ``steps``: ``move(x, u, t)`` gives the next positions; the
    final positions."""
    x = x0.copy()
    distance = np.linalg.norm(x, axis=-1)
    u = rule.u
    for t in range(steps):
        x = move(x, u, t)
        now = np.linalg.norm(x, axis=-1)
        u = rule.step(distance - now)  # ΔA: how much closer each particle got
        distance = now
    return x


def _start(x0, count: int) -> np.ndarray:
    return np.repeat(np.asarray(x0, float)[None], count, axis=0)


def bias_noise_sweep(betas, count: int = 1000, steps: int = 1000, alpha: float = 1e-2, seed: int = 0) -> list[float]:
    """Fig. 6.10: mean distance travelled toward the goal, per beta (v1, alpha/beta swept)."""
    out = []
    for beta in betas:
        rng = np.random.default_rng(seed)
        x0 = _start([10.0, 10.0], count)
        rule = ChemotaxisV1(rng.standard_normal(x0.shape) * alpha, alpha, beta, rng, -BOX, BOX)
        x = _walk(rule, x0, steps, lambda x, u, t: x + u)
        out.append(float(np.mean(np.linalg.norm(x0, axis=1) - np.linalg.norm(x, axis=1))))
    return out


def heading_noise_sweep(etas, count: int = 1000, steps: int = 1000, s: float = 1e-6,
                        seed: int = 0) -> list[tuple[float, float]]:
    """Fig. 6.19: (psi, variance of u) per eta, v2 with eta fixed, u in [-pi, pi] a heading."""
    out = []
    for eta in etas:
        rng = np.random.default_rng(seed)
        x0 = _start([10.0, 10.0], count)
        rule = ChemotaxisV2(rng.uniform(-np.pi, np.pi, (count, 1)), eta, rng, -np.pi, np.pi, adapt_eta=False)
        history = []

        def move(x, u, _t, history=history):
            history.append(u[:, 0].copy())
            return x + s * np.hstack((np.cos(u), np.sin(u)))

        x = _walk(rule, x0, steps, move)
        psi = float(np.mean(np.linalg.norm(x0, axis=1) - np.linalg.norm(x, axis=1)) / (steps * s))
        out.append((psi, float(np.mean(np.var(np.array(history), axis=0)))))
    return out


def _versions(x0, count, steps, move, low, high, seed, alpha=None, beta=None, eta=None, u_shape=None):
    """Distance travelled toward the goal per particle (count,) for v1 and for v2 (adaptive eta)."""
    results = {}
    for version in (1, 2):
        rng = np.random.default_rng(seed)
        start = _start(x0, count)
        shape = u_shape or start.shape
        u0 = rng.uniform(low, high, shape)
        if version == 1:
            rule = ChemotaxisV1(u0, alpha, beta, rng, low, high)
        else:
            rule = ChemotaxisV2(u0, eta, rng, low, high, adapt_eta=True)
        x = _walk(rule, start, steps, move(rng))
        results[f"v{version}"] = np.linalg.norm(start, axis=1) - np.linalg.norm(x, axis=1)
    return results


def nonlinear(count: int = 200, steps: int = 1000, s: float = 1e-3, seed: int = 0) -> dict[str, float]:
    """Fig. 6.20: x_i += s f_i(u), f_i(x) = arctan(sin(2 pi x + xi_i)' Q_i sin(..) / sin(2 pi x +
    zeta_i)' P_i sin(..)) / pi with random Q, P, xi, zeta; six starts on a circle of radius 10.
    Mean distance toward the goal for v1 and v2."""
    rng = np.random.default_rng(seed + 1)
    q, p = rng.standard_normal((2, 2, 2)), rng.standard_normal((2, 2, 2))
    xi, zeta = rng.uniform(0, 2 * np.pi, (2, 2)), rng.uniform(0, 2 * np.pi, (2, 2))

    def f(u):
        out = []
        for i in range(2):
            a, b = np.sin(2 * np.pi * u + xi[i]), np.sin(2 * np.pi * u + zeta[i])
            num = np.einsum("ni,ij,nj->n", a, q[i], a)
            den = np.einsum("ni,ij,nj->n", b, p[i], b)
            out.append(np.arctan(num / np.where(den == 0, 1e-12, den)) / np.pi)
        return np.stack(out, axis=1)

    totals = {"v1": [], "v2": []}
    for k in range(6):
        x0 = 10 * np.array([np.sin(2 * k * np.pi / 6), np.cos(2 * k * np.pi / 6)])
        res = _versions(x0, count, steps, lambda _rng: (lambda x, u, t: x + s * f(u)), -1.0, 1.0, seed + k,
                        alpha=0.3, beta=0.1, eta=0.1)
        for name in totals:
            totals[name].append(res[name])
    return {name: float(np.mean(np.concatenate(v))) for name, v in totals.items()}


def dead_time(delays, count: int = 200, steps: int = 2000, s: float = 1e-3, seed: int = 0) -> list[dict]:
    """Fig. 6.21: x_{t+1} = x_t + u_{t-d}, |u_i| <= s, from [100, 100]: distance toward the
    goal (mean, 5 % and 95 % quantiles) per delay d, v1 and v2."""
    rows = []
    for d in delays:
        def move(_rng, d=d):
            queue: list[np.ndarray] = []

            def step(x, u, _t):
                queue.append(u.copy())
                return x + (queue.pop(0) if len(queue) > d else 0.0)
            return step

        res = _versions([100.0, 100.0], count, steps, move, -s, s, seed, alpha=s / 3, beta=s / 9, eta=s / 10)
        rows.append({"d": d, **{f"{k}_{q}": round(float(v), 5) for k, r in res.items()
                                for q, v in (("mean", r.mean()), ("q05", np.quantile(r, 0.05)),
                                             ("q95", np.quantile(r, 0.95)))}})
    return rows


def low_pass(rhos, count: int = 200, steps: int = 2000, s: float = 1e-3, seed: int = 0) -> list[dict]:
    """Fig. 6.22: x_{t+1} = x_t + v_t, v_t = (1 - 10^-rho) v_{t-1} + 10^-rho u_t, |u_i| <= s."""
    rows = []
    for rho in rhos:
        def move(_rng, rho=rho):
            state = {"v": 0.0}

            def step(x, u, _t):
                state["v"] = (1 - 10 ** -rho) * state["v"] + 10 ** -rho * u
                return x + state["v"]
            return step

        res = _versions([100.0, 100.0], count, steps, move, -s, s, seed, alpha=s / 3, beta=s / 9, eta=s / 10)
        rows.append({"rho": rho, **{f"{k}_mean": round(float(r.mean()), 5) for k, r in res.items()}})
    return rows


def dimensions(ps, count: int = 500, steps: int = 2000, s: float = 1e-4, eta: float = 0.1,
               seed: int = 0) -> list[tuple[int, float]]:
    """Fig. 6.24: v2 (adaptive eta) in p dimensions from [-1, 0, ..., 0], x += s u, u in
    [-1, 1]^p: mean distance toward the goal in ``steps``, per p."""
    out = []
    for p in ps:
        rng = np.random.default_rng(seed)
        x0 = _start(np.eye(p)[0] * -1.0, count)
        rule = ChemotaxisV2(rng.uniform(-1, 1, x0.shape), eta, rng, -1.0, 1.0, adapt_eta=True)
        x = _walk(rule, x0, steps, lambda x, u, t: x + s * u)
        out.append((p, float(np.mean(1.0 - np.linalg.norm(x, axis=1)))))
    return out
