"""The thesis's qualitative findings beside the numbers ``main.py analyze`` measured (``--report``),
saying plainly which are reproduced, which are not and why.  Qt-free: text from numbers."""

from __future__ import annotations

import math

import numpy as np

from interpret.analysis.structure import classical_mds

# Thesis numbers (Tables 3.1 and 3.3, section 4.3, Fig. 3.25, Figs. 4.25-4.28).
THESIS_TABLE_3_1 = {("jump", "walk"): (0.5938, 13.717), ("walk", "jump"): (1.0198, 2.0567),
                    ("jump", "jump"): (0.1985, 0.2846), ("walk", "walk"): (0.0588, 0.0314),
                    ("combined", "combined"): (0.2028, 0.3522)}
THESIS_TAUGHT, THESIS_TOUCHES, THESIS_INSTRUCTIONS = 95.75, 867.5, 1181.2
COMPARABLE = 1.5  # "comparable" subspace errors: the postures' at most 1.5 times the responses'
BLOCK = 0.2  # the teaching ratio is compared over the first and the last 20 % of the touches


def _kernel_vs_ridge(results: dict, across: dict) -> list[str]:
    lines = ["1. Kernel vs ridge across motions (Table 3.1, mean L2 error, rad)",
             "   thesis: JUMP->WALK kernel 0.594 vs ridge 13.7, WALK->JUMP 1.02 vs 2.06; kernel better on every",
             "   pair of different datasets; ridge better only within WALK (0.031 vs 0.059)."]
    measured = False
    for user, result in results.items():
        cross = [p for p in result.get("pairs", []) if p.train != p.test]
        if not cross:
            continue
        measured = True
        better = sum(p.kernel_error_rad < p.ridge_error_rad for p in cross)
        lines.append(f"   {user}: kernel better on {better} of {len(cross)} cross-dataset pairs")
        lines += [f"     {p.train}->{p.test}: kernel {p.kernel_error_rad:.3f} vs ridge {p.ridge_error_rad:.3f}"
                  for p in cross]
        verdict = "reproduced" if better == len(cross) else \
            "partly reproduced" if 2 * better >= len(cross) else "NOT reproduced"
        lines.append(f"     -> {verdict}")
        if better < len(cross):
            lines += _why_not(result["pairs"])
    if not measured:
        lines.append("   NOT measurable here: every user recorded a single motion (one session header motion"
                     " name each), so there is no motion to test on that was not trained on.")
    table = across.get("across_users")
    if table:
        pairs = [(a, b) for (m, a, b) in table if m == "kernel" and a != b]
        better = sum(table[("kernel", a, b)] < table[("ridge", a, b)] for a, b in pairs)
        ratio = np.median([table[("ridge", a, b)] / max(table[("kernel", a, b)], 1e-12) for a, b in pairs])
        lines.append(f"   across users instead (kernel_vs_ridge.csv): kernel better on {better} of {len(pairs)}"
                     f" pairs, median ridge/kernel error ratio {ratio:.2f}")
    return lines


def _why_not(pairs: list) -> list[str]:
    """Evidence for the two reasons the kernel can lose to ridge on these data."""
    lines = []
    tests = {p.test for p in pairs if p.test != "combined"}
    own = [p for p in pairs if p.train == p.test and p.test in tests]
    union = [p for p in pairs if p.train == "combined" and p.test in tests]
    own_error = np.mean([p.kernel_error_rad for p in own]) if own else np.nan
    union_error = np.mean([p.kernel_error_rad for p in union]) if union else np.nan
    if union_error > own_error:
        size_own = np.median([p.kernel_size_ratio for p in own])
        size_union = np.median([p.kernel_size_ratio for p in union])
        lines.append(f"     why: trained on the union the kernel errs more on each motion than trained on that motion"
                     f" alone ({union_error:.3f} vs {own_error:.3f} rad), and its changes are larger: median"
                     f" |predicted|/|taught| {size_union:.2f} vs {size_own:.2f}.")
        lines.append("     Its plain, un-normalised sum adds up every example that presses the same sensors, so more")
        lines.append("     examples overshoot more; and the simulated teachers' meanings do not depend on the")
        lines.append("     posture, the case a linear map fits (the thesis's ridge failed by extrapolating")
        lines.append("     posture-dependent meanings to another motion).")
    else:
        lines.append("     why: the simulated teachers' meanings do not depend on the posture, the case a linear map"
                     " fits; the thesis's ridge failed by extrapolating posture-dependent meanings.")
    return lines


def _teaching(results: dict) -> list[str]:
    lines = ["2. Teaching ratio over time (Figs. 4.15-4.18)",
             f"   thesis: {THESIS_TAUGHT:.0f} meanings taught in {THESIS_TOUCHES:.0f} touches"
             f" ({THESIS_TAUGHT / THESIS_TOUCHES:.2f} per touch), {THESIS_INSTRUCTIONS:.0f} instructions"
             f" ({THESIS_INSTRUCTIONS / THESIS_TOUCHES:.2f} per touch); the ratio falls over time."]
    for user, result in results.items():
        curve = result.get("curve")
        if curve is None:
            lines.append(f"   {user}: no touch history (a meaning database): not measurable")
            continue
        ratio = curve["taught_per_touch"]
        taught = np.asarray(result["taught_flags"], float)
        n = len(taught)
        block = max(1, round(BLOCK * n))
        first, last = float(taught[:block].mean()), float(taught[-block:].mean())
        falls = last < first
        lines.append(f"   {user}: {n} touches, {round(taught.sum())} taught ({ratio[-1]:.2f} per touch),"
                     f" {result['instructions'] / n:.2f} instructions per touch; taught fraction first"
                     f" {block} touches {first:.2f}, last {block} {last:.2f}"
                     f" -> {'falls: reproduced' if falls else 'does NOT fall'}")
        if n < THESIS_TOUCHES / 2 and ratio[-1] > 2 * THESIS_TAUGHT / THESIS_TOUCHES:
            lines.append(f"     the final ratio is far above the thesis's {THESIS_TAUGHT / THESIS_TOUCHES:.2f}:"
                         f" {n} touches are far fewer than the thesis's ~{THESIS_TOUCHES:.0f}; the ratio has"
                         " not settled")
    return lines


def _separation(across: dict) -> list[str]:
    lines = ["3. Users' separation (Fig. 3.25, dist = -log|mean cosine|, classical MDS)",
             "   thesis: 6 users in three groups (B, D and A; C and F; E far from all)."]
    if not across:
        return [*lines, "   NOT measurable: fewer than two users."]
    labels, distance = across["labels"], across["distance"]
    pairs = [(labels[a], labels[b], distance[a, b]) for a in range(len(labels)) for b in range(a + 1, len(labels))]
    lines += [f"   {a} - {b}: {d:.2f}" for a, b, d in pairs]
    if len(labels) <= 3:
        lines.append(f"   with {len(labels)} users any distances embed exactly in 2-D, so the MDS map adds nothing"
                     " to these distances and cannot show groups: NOT a test of the finding (more users needed).")
    else:
        for a, label in enumerate(labels):
            others = [b for b in range(len(labels)) if b != a]
            nearest = min(others, key=lambda b: distance[a, b])
            lines.append(f"   nearest to {label}: {labels[nearest]} ({distance[a, nearest]:.2f})")
        points = classical_mds(distance)
        mapped = np.linalg.norm(points[:, None] - points[None], axis=2)
        stress = math.sqrt(float(np.sum((distance - mapped) ** 2) / max(float(np.sum(distance**2)), 1e-12)))
        lines.append(f"   2-D MDS stress (Kruskal's stress-1 of the map against the distances): {stress:.2f};"
                     " groups in user_mds.png")
    return lines


def _subspace(results: dict) -> list[str]:
    lines = ["4. Responses in the posture subspace (Figs. 4.25-4.28, online protocol, mean inf-norm error)",
             "   thesis: for q >= 5 the error in the subspace of the postures reached before e is comparable"
             " to the error in the subspace of the earlier responses."]
    for user, result in results.items():
        subspace = result.get("subspace")
        if subspace is None or int(subspace["examples"]) == 0:
            continue
        online, postures = subspace["responses_online"], subspace["postures_online"]
        qs = [q for q in range(5, min(11, len(online)))]
        ratios = [postures[q] / max(online[q], 1e-12) for q in qs]
        worst = max(ratios) if ratios else float("nan")
        values = ", ".join(f"q={q}: {postures[q]:.3f} vs {online[q]:.3f}" for q in qs[::2])
        verdict = "reproduced" if worst <= COMPARABLE else "NOT reproduced"
        lines.append(f"   {user}: postures vs responses {values}; largest ratio for q=5..10 {worst:.2f}"
                     f" -> {verdict} (comparable: ratio <= {COMPARABLE})")
    return lines


def _trees(results: dict) -> list[str]:
    lines = ["5. Context features in the C4.5 trees (Table 3.2)",
             "   thesis: joints near the torso split near the root; orientation and CoM velocity do not appear."]
    for user, result in results.items():
        levels, names = result.get("c45"), result.get("context_names")
        if not levels:
            continue
        for dataset, features in levels.items():
            used = sorted((min(v), k) for k, v in enumerate(features) if v)
            text = ", ".join(f"{names[k]} (level {level})" for level, k in used[:5]) or \
                "none (the pruned tree splits on touches only)"
            orientation = [k for k in (len(features) - 2, len(features) - 1) if features[k]]
            lines.append(f"   {user} / {dataset}: shallowest context features {text};"
                         f" orientation {'used' if orientation else 'not used'}")
    lines.append("   (root = level 0.  Sessions recorded in the editor without a simulator have zero orientation,"
                 " so it cannot appear; whether the shallow joints are those near the torso is for the reader.)")
    return lines


def findings(results: dict, across: dict) -> str:
    """The report, one section per finding; ``results`` per user from ``cmd_analyze``."""
    sections = [_kernel_vs_ridge(results, across), _teaching(results), _separation(across), _subspace(results),
                _trees(results)]
    return "\n\n".join("\n".join(s) for s in sections) + "\n"
