"""The report of ``main.py experiment thesis``: ``docs/thesis-results.md``, the thesis's numbers
beside ours, the command that measured each, and what differs in how ours were made.  No Qt.

Every number of ours in the file comes from ``results`` (what the run measured); the notes say
what is known about the method whatever the run measured (the robot, the constants the thesis
does not give, what was tried).
"""

from __future__ import annotations

import math
from pathlib import Path

from app.cli.experiment_cpg import THESIS as THESIS_CPG
from robot.formats.atomic import write_atomic
from sim.chemotaxis_experiment import OPEN_LOOP, THESIS_MEAN_DISTANCE_M
from sim.thesis_robust import THESIS_GRAPH, THESIS_ROLL_VARIANCE_RAD2


def _fmt(value, digits: int = 2) -> str:
    if value is None or (isinstance(value, float) and not math.isfinite(value)):
        return "-"
    return f"{value:.{digits}f}"


def _ratio(a, b) -> str:
    return "-" if a is None or b in (None, 0) else f"{a / b:.0%}"


def _table_head(*columns: str) -> list[str]:
    """A markdown table's header row and the separator row under it."""
    return ["| " + " | ".join(columns) + " |", "|" + "---|" * len(columns)]


def _command(size: str, part: str, wall_s: float) -> str:
    flag = "" if size == "full" else f" --size {size}"
    return f"`main.py experiment thesis{flag} --only {part}` ({size} size, {wall_s:g} s)"


STATED = {"rough": " (stated: 249%)"}  # the thesis's own percentage where it differs from its speeds' ratio


def robust_section(out: dict, size: str) -> list[str]:
    s = out["size"]
    lines = ["## 6.1.4 Motion graph: the keyframe crawl, open loop and replayed from its graph", "",
             f"Command: {_command(size, 'robust', out['wall_s'])}. Graph from {out['graph_runs']} plain "
             f"open-loop runs of {s['graph_duration_s']:g} s on the flat floor (thesis: {THESIS_GRAPH['runs']}): "
             f"{out['nodes']} nodes, {out['edges']} edges (thesis: {THESIS_GRAPH['nodes']} and "
             f"{THESIS_GRAPH['edges']}). Runs of {s['duration_s']:g} s (thesis: 4 minutes), "
             f"{s['runs']} per player and condition ({s['noisy_runs']} with noise; thesis: 30), speed = the mean "
             f"of v(t) over T = 4 s of the centre of mass, as 6.1.4 defines it.", "",
             *_table_head("condition", "thesis open / graph cm/s", "thesis ratio", "ours open loop",
                          "Algorithm 1 as written", "ratio", "improved player", "ratio",
                          "falls (open / written / improved)")]
    for r in out["rows"]:
        lines.append(
            f"| {r['condition']} | {_fmt(r['thesis_open_loop_cm_s'])} / {_fmt(r['thesis_graph_cm_s'])} | "
            f"{_ratio(r['thesis_graph_cm_s'], r['thesis_open_loop_cm_s'])}{STATED.get(r['condition'], '')} | "
            f"{_fmt(r['open_loop_cm_s'])} | "
            f"{_fmt(r['literal_graph_cm_s'])} | {_ratio(r['literal_graph_cm_s'], r['open_loop_cm_s'])} | "
            f"{_fmt(r['improved_graph_cm_s'])} | {_ratio(r['improved_graph_cm_s'], r['open_loop_cm_s'])} | "
            f"{r['open_loop_falls']} / {r['literal_graph_falls']} / {r['improved_graph_falls']} |")
    flat = next((r for r in out["rows"] if r["condition"] == "flat"), None)
    if flat:
        thesis_open, thesis_graph = THESIS_ROLL_VARIANCE_RAD2
        lines += ["", f"Roll variance on the flat floor (6.1.4.1), rad^2: thesis {thesis_open:g} open loop, "
                      f"{thesis_graph:g} graph; ours {_fmt(flat['open_loop_roll_var_rad2'], 4)} open loop, "
                      f"{_fmt(flat['literal_graph_roll_var_rad2'], 4)} as written, "
                      f"{_fmt(flat['improved_graph_roll_var_rad2'], 4)} improved."]
    if out.get("variants"):
        lines += ["", "Algorithm 1 as written with one thing changed at a time, one run on the floor (what was "
                      "tried), cm/s (roll variance rad^2):", ""]
        lines += [f"- {v['variant']}: {_fmt(v['cm_s'])} ({_fmt(v['roll_var_rad2'], 4)}){', fell' if v['fell'] else ''}"
                  for v in out["variants"]]
    lines += ["", "Why ours differ:", "",
              "- The robot is the bundled vision4g model in MuJoCo, not the thesis's M3-Neony in its own "
              "simulator, and the crawl is our keyframe crawl (`resources/motions/crawl.json`), not its.",
              "- Our simulation is deterministic: plain open-loop runs on the flat floor are identical (the "
              "thesis's differed through its simulator's contact generation), so each graph run starts with a "
              f"random horizontal push of {100 * out['start_push_m_s']:g} cm/s (standard deviation) of its own. "
              "The runs still pass through nearly the same states: the graph has the nodes of about one run.",
              "- Algorithm 1 as written follows the heaviest edge whichever way it goes: in this graph the "
              f"node pairs {out['loops'] or 'none'} have their heaviest edges pointing at each other (the runs "
              "chattered across the border of two nodes more often than they left it), and the player, once "
              "there, goes back and forth between them.",
              "- Algorithm 1 as written commands the nodes' sensed angles; our servos sag under load, so "
              "from a node the robot may never reach the next node's angles, and the same command is issued "
              "again from there (the variants above: forward edges alone or servo targets alone still stall; "
              "both together crawl). Deciding at every tick (`every_tick=True`) makes t*, which jumps to each "
              "aim's time, race through the cycle. The improved player (the default) keeps the edge forward, "
              "commands the motion's own servo targets and moves the state's time toward t* over the command "
              "(robot/motion_graph_player.py).",
              "- Slope 20 degrees: our crawl slides back down the slope or falls whichever player plays it, and "
              "v(t), a norm, counts sliding down as speed.", ""]
    return lines


def chemotaxis_section(out: dict, size: str) -> list[str]:
    s = out["size"]
    lines = ["## 6.2.7 Chemotaxis on the humanoid: the touch-made CPG crawl at a 3 ms tick", "",
             f"Command: {_command(size, 'chemotaxis', out['wall_s'])}. The player of `sim/chemotaxis.py` "
             f"(v2, eta fixed) every 3 ms of simulated time (physics at 1 ms), T_q = 2^k * 3 ms, the reference "
             f"the CPG crawl made by touches (`resources/motions/crawl.cpg.json`); {s['runs']} runs of "
             f"{s['duration_s']:g} s per setting (thesis: 50 runs of 5 minutes). Distance = how far the base "
             f"moved on the floor; the thesis's distances are for 5 minutes, ours for the run's length, so "
             f"compare the ratios to open loop.", "",
             *_table_head("env", "player", "k", "eta", "ours m", "ours / open loop", "thesis m (5 min)",
                          "thesis / open loop")]
    open_loop = {r["env"]: r["mean_distance_m"] for r in out["rows"] if r["player"] == "open_loop"}
    for r in out["rows"]:
        thesis = THESIS_MEAN_DISTANCE_M.get((r["env"], r["player"], r["k"], r["eta"]))
        thesis_open = THESIS_MEAN_DISTANCE_M[(r["env"], OPEN_LOOP, None, None)]
        eta = "-" if r["eta"] is None else f"{r['eta']:g}"
        lines.append(f"| {r['env']} | {r['player']} | {'-' if r['k'] is None else r['k']} | {eta} | "
                     f"{_fmt(r['mean_distance_m'], 3)} | {_ratio(r['mean_distance_m'], open_loop.get(r['env']))} | "
                     f"{_fmt(thesis)} | {_ratio(thesis, thesis_open) if thesis else '-'} |")
    lines += ["", "Why ours differ: the thesis does not say what the humanoid's command u is; here it is an "
                  "offset of at most 0.1 rad on the motion's targets (sim/chemotaxis.py says what else was tried). "
                  "The crawl is ours (vision4g, made by the simulated touch user), not the thesis's 1162 ms crawl.", ""]
    return lines


def particles_section(out: dict, size: str) -> list[str]:
    s = out["size"]
    lines = ["## 6.2.2-6.2.7 Particle experiments (numpy)", "",
             f"Command: {_command(size, 'particles', out['wall_s'])}; {s['count']} particles per setting "
             f"(thesis: 10^4-10^5), {s['steps']} steps (Figs. 6.10, 6.19) and {s['long_steps']} (the others; "
             "thesis 10^4). The thesis shows these as figures without tables; what each shows is beside ours.", "",
             *_table_head("figure", "thesis shows", "ours")]
    bias = ", ".join(f"beta {b:g}: {d:.2f}" for b, d in out["bias_noise"])
    lines.append(f"| 6.10 v1, alpha 0.01, distance toward the goal in {s['steps']} steps from [10, 10] "
                 f"(thesis 1000) | a peak at beta about 0.66 (too little or too much noise is worse) | {bias} |")
    heading = ", ".join(f"eta {e:g}: psi {p:.2f}, var {v:.2f}" for e, p, v in out["heading_noise"])
    lines.append(f"| 6.19 v2 on a heading command: performance psi and the variance of u per eta | the best "
                 f"psi where the variance of u is least | {heading} |")
    nl = out["nonlinear"]
    lines.append(f"| 6.20 nonlinear f(u): distance toward the goal | v2 higher than v1 | v1 {nl['v1']:.3f}, "
                 f"v2 {nl['v2']:.3f} |")
    dead = ", ".join(f"d {r['d']}: v1 {r['v1_mean']:.2f}, v2 {r['v2_mean']:.2f}" for r in out["dead_time"])
    lines.append(f"| 6.21 dead time d | v1 drops at once for d >= 1, v2 degrades slowly and stays > 0 | {dead} |")
    low = ", ".join(f"rho {r['rho']:g}: v1 {r['v1_mean']:.2f}, v2 {r['v2_mean']:.2f}" for r in out["low_pass"])
    lines.append(f"| 6.22 low-pass filter rho | v1 near 0 by rho = 3; v2 better everywhere, rising past 2.4 | "
                 f"{low} |")
    dims = ", ".join(f"p {p}: {d:.3f}" for p, d in out["dimensions"])
    lines.append(f"| 6.24 v2 in p dimensions | reasonably high even for large p | {dims} |")
    lines += ["", "Why ours differ: the thesis does not give the bounds of u, the v1 coefficients of Figs. "
                  "6.20-6.22, nor v2's initial eta; ours are in sim/particles.py (alpha = s/3, beta = s/9, v2's "
                  "eta from s/10). With these our v1 goes nearly the largest possible distance (s per step and "
                  "axis: 2.83 from [100, 100] in 2000 steps; in a probe from [141, 0] it went 1.96 of 2.0 with "
                  "a dead time of 4), so the dead time and the filter hardly hurt it, unlike the thesis's; why "
                  "is not settled (the thesis's coefficients are unknown). Fig. 6.10's optimum (beta about "
                  "0.66) is not reproduced either: ours is best at the smallest beta, with the translation per "
                  "step bounded to ±0.1.", ""]
    return lines


def wheeled_section(out: dict, size: str) -> list[str]:
    s = out["size"]
    lines = ["## 6.2.3 and 6.2.6 The wheeled robot (numpy kinematics)", "",
             f"Command: {_command(size, 'wheeled', out['wall_s'])}; {s['targets']} target directions "
             f"(thesis 128), {s['duration_s']:g} simulated s (thesis 20000). Touching = fraction of the time "
             "spent against the target. Thesis (Fig. 6.14 f): the best alpha/beta is about 3 undamaged and "
             "with the camera obscured, 2 with the larger wheel, 2.5 with the turned axle, 5 with the "
             "uncontrollable wheel; Fig. 6.23: v2 reaches the target faster than the best v1 in most "
             "conditions, v1 better with the uncontrollable wheel.", "",
             *_table_head("damage", "v1 touching per alpha/beta", "best alpha/beta", "v2 touching",
                          "v2 median periods to touch")]
    for damage, sweep in out["sweeps"].items():
        cells = ", ".join(f"{r['alpha'] / r['beta']:.0f}: {r['touching_fraction']:.3f}" for r in sweep)
        best = max(sweep, key=lambda r: r["touching_fraction"])
        best_text = f"{best['alpha'] / best['beta']:.0f}" if best["touching_fraction"] > 0 else "-"
        v2 = out["v2"][damage]
        lines.append(f"| {damage} | {cells} | {best_text} | {v2['touching_fraction']:.3f} | "
                     f"{v2['median_periods_to_touch']:g} |")
    rising = [d for d, sweep in out["sweeps"].items()
              if len(sweep) > 1 and max(sweep, key=lambda r: r["touching_fraction"]) is sweep[-1]
              and sweep[-1]["touching_fraction"] > 0]
    if rising:
        lines += ["", f"For {', '.join(rising)} v1 still does better at the largest alpha/beta swept: our optimum "
                      "lies beyond it, where the thesis's was between 2 and 5 (presumably because the wheel commands "
                      "are clipped to their 0.5 rad/s box: a strong bias then holds both wheels at full speed "
                      "once the heading is right; not checked further)."]
    lines += ["", "Why ours differ: a kinematic model, not ODE; the wheel size, track, camera model and the "
                  "black sector are ours (sim/wheeled.py), and the thesis's alpha and beta axes are not given "
                  "numerically, so ours sweeps alpha/beta at beta = 0.05 rad/s.", ""]
    return lines


def cpg_section(out: dict, size: str) -> list[str]:
    s = out["size"]
    lines = ["## 5.5 CPG crawls: the genetic algorithm against touch", "",
             f"Command: {_command(size, 'cpg', out['wall_s'])}. GA: population {s['population']}, "
             f"{s['generations']} generations, fitness the speed over {s['trial_s']:g} s (thesis: 20, 60, one "
             "minute), roulette selection, no elitism, mutation probability 1. The simulated touch user of "
             "sim/cpg_user.py from the resting network"
             + (f", {s['rounds']} rounds of {s['candidates']} tries" if s["rounds"] else "")
             + f". Every trial through the collision prevention of 5.4; each crawl measured over {s['check_s']:g} s.",
             "", *_table_head("crawl", "touches", "speed cm/s", "roll range deg", "pitch range deg", "fell",
                              "would collide without prevention", "thesis roll / pitch")]
    ga, touch = THESIS_CPG["ga"], THESIS_CPG["touch"]
    thesis = {"ga": f"{ga['roll_range_deg']:g} / {ga['pitch_range_deg']:g}"}
    by_hand = (f"{touch['roll_range_deg']:g} / {touch['pitch_range_deg']:g} (a person, {touch['touches']} "
               "touches)")
    for r in out["rows"]:
        lines.append(f"| {r['maker']} | {r['touches']} | {_fmt(r['speed_cm_s'])} | {_fmt(r['roll_range_deg'], 1)} | "
                     f"{_fmt(r['pitch_range_deg'], 1)} | {'yes' if r['fell'] else 'no'} | "
                     f"{'yes' if r['colliding_without_prevention'] else 'no'} | "
                     f"{thesis.get(r['maker'], by_hand)} |")
    touch = [r for r in out["rows"] if r["maker"] != "ga"]
    if touch and all(r["speed_cm_s"] < 0.5 for r in touch):
        lines += ["", "At this size the simulated users kept few touches and their crawls barely move (the sample "
                      "crawl of resources/motions/ took 40 rounds of 16 tries), so the smoothness of the two is "
                      "not yet compared at a like speed."]
    lines += ["", "Why ours differ: the thesis's touch crawl was made by a person, who sees more than speed; "
                  "ours by a simulated user, scored either as the GA is (speed, falls) or with a price on "
                  "wobbling, so whether touch gives the smoother crawl is measured (the GA's row against the "
                  "speed-only user's), not built in. The last row's user presses by the rules on m = Re z + o "
                  "of Eq. 5.1 (robot/cpg_touch_output.py); the editor's protocol takes the medium press and the "
                  "tap on the swing Re z. The robot is vision4g, not M3-Neony.", ""]
    return lines


THESIS_TABLE3_1 = [("JUMP", "JUMP", 0.2846, 0.1985), ("JUMP", "WALK", 13.717, 0.5938),
                   ("JUMP", "COMBINED", 3.7272, 0.3006), ("WALK", "JUMP", 2.0567, 1.0198),
                   ("WALK", "WALK", 0.0314, 0.0588), ("WALK", "COMBINED", 1.5462, 0.7778),
                   ("COMBINED", "JUMP", 0.3626, 0.2223), ("COMBINED", "WALK", 0.3219, 0.1425),
                   ("COMBINED", "COMBINED", 0.3522, 0.2028)]


def table3_1_section(out: dict, size: str) -> list[str]:
    lines = ["## 3.4.1 Table 3.1: ridge against the kernel across one user's motions", "",
             f"Command: {_command(size, 'table3_1', out['wall_s'])}, i.e. `main.py analyze "
             "resources/sessions/three-motions/TEACHER-*.jsonl --out DIR` per teacher: sessions in which each "
             "simulated teacher (interpret/teachers.py) made the walk, the kick and the squat-and-stand in turn "
             "on one meaning store (`python resources/sessions/three-motions/generate.py`). Mean L2 error of the "
             "predicted posture change, rad.", "",
             "Thesis (one person, two motions):", "", *_table_head("train", "test", "ridge (linear)", "kernel")]
    lines += [f"| {a} | {b} | {r:g} | {k:g} |" for a, b, r, k in THESIS_TABLE3_1]
    for teacher, result in out["teachers"].items():
        lines += ["", f"Ours, the {teacher} teacher ({result['sessions']} sessions):", ""]
        if "error" in result:
            lines.append(f"The analysis failed: `{result['error']}`.")
            continue
        lines += _table_head("train", "test", "ridge", "kernel", "kernel better")
        lines += [f"| {r['train']} | {r['test']} | {r['ridge']:.4f} | {r['kernel']:.4f} | "
                  f"{'yes' if r['kernel'] < r['ridge'] else 'no'} |" for r in result["rows"]]
        across = [r for r in result["rows"] if r["train"] != r["test"] and "combined" not in (r["train"], r["test"])]
        better = sum(r["kernel"] < r["ridge"] for r in across)
        lines += ["", f"Across motions (train on one, test on another) the kernel is the better in {better} of "
                      f"{len(across)} pairs."]
    lines += ["", "Why ours differ: simulated teachers whose meanings are one fixed rule each (a sensor-to-joint "
                  "map, the physics of a push, a primitive per face) rather than a person; our ridge sees the raw "
                  "rows as the thesis's did (docs/analyses.md). Such rules are close to linear in the touch, and "
                  "our ridge does not blow up across motions as the thesis's did (13.7 rad JUMP to WALK).", ""]
    return lines


def write_report(results: dict, path: Path) -> None:
    lines = ["# The thesis's experiments, run as the thesis ran them", "",
             "Written by `main.py experiment thesis` (each section says the command and the size that measured "
             "it: **full** is the thesis's own, **medium**, **quick** and **tiny** are smaller and shorter and "
             "indicative only). The runs shared a 2-core machine with other work. The robot is vision4g in "
             "MuJoCo; the thesis's is M3-Neony in its own simulator.", ""]
    sections = {"robust": robust_section, "chemotaxis": chemotaxis_section, "particles": particles_section,
                "wheeled": wheeled_section, "cpg": cpg_section, "table3_1": table3_1_section}
    for part, out in results["parts"].items():
        lines += sections[part](out, out.get("size_name", "full"))
    write_atomic(path, "\n".join(lines).rstrip() + "\n")
