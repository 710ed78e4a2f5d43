"""``main.py analyze``: the thesis's analyses of recorded sessions, as CSV tables and PNG figures.

Per user (the session header's user), with one dataset per motion (the header's motion name):
the teaching curve (Fig. 4.15), the sensor -> joint usage matrix (Figs. 3.15-3.22), sensor-motor
and motor-motor normalised mutual information (Figs. 4.19-4.24), rules (Tables 4.3-4.6), the
online subspace errors (Figs. 4.25-4.28), every level of each context feature in pruned C4.5
trees (Table 3.2), and Tables 3.1 and 3.3 over the user's motions and their union.  Across
users: the usage summed over users, the user distance and its 2-D MDS map (Fig. 3.25), kernel vs
ridge trained on one user and tested on another.  ``--report`` prints the thesis's findings beside
these numbers.  Method and file list: docs/analyses.md.
"""

from __future__ import annotations

import argparse
import csv
import io
import sys
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from robot.errors import InputError
from robot.formats.atomic import write_atomic

TOP_SENSORS = 40  # matrices show at most this many sensor rows (the most used), the rest summed


def _csv(path: Path, header: list[str], rows) -> None:
    out = io.StringIO()
    writer = csv.writer(out, lineterminator="\n")
    writer.writerow(header)
    writer.writerows(rows)
    write_atomic(path, out.getvalue())


@dataclass
class UserData:
    """What the analyses need of one user: touches in order, taught examples by motion, and for
    each example the postures reached before it was taught."""

    interpreter: object
    taught: list[bool] = field(default_factory=list)
    activated: list[int] = field(default_factory=list)
    examples: list = field(default_factory=list)  # in the order they were taught
    posture_sets: list[np.ndarray] = field(default_factory=list)  # one per example, same order
    motions: dict[str, list] = field(default_factory=dict)  # motion name -> its examples, in order

    def add(self, motion: str, examples: list, posture_sets: list[np.ndarray]) -> None:
        self.examples += examples
        self.posture_sets += posture_sets
        self.motions.setdefault(motion, []).extend(examples)


def _postures_before_each_example(replay, examples, n_joints: int) -> list[np.ndarray]:
    """Postures the user brought the robot to before teaching each example: the posture after each
    earlier touch, the taught postures of earlier examples and the posture the example's touch was
    given at."""
    taught_at = [k for k, flag in enumerate(replay.taught_flags) if flag]
    out = []
    for e, example in enumerate(examples):
        k = taught_at[e] if e < len(taught_at) else len(replay.postures)
        rows = [*replay.postures[:k], *(x.context[:n_joints] + x.delta for x in examples[:e]),
                example.context[:n_joints]]
        out.append(np.array(rows))
    return out


def _postures_from_examples(examples, n_joints: int) -> list[np.ndarray]:
    """Without a touch history (a meaning database): the taught postures before e and e's own."""
    return [np.array([*(x.context[:n_joints] + x.delta for x in examples[:e]), example.context[:n_joints]])
            for e, example in enumerate(examples)]


def load_users(sources: list[str], robot_name: str | None, only: list[str] | None):
    """Replays sessions and reads meaning databases; returns (robot, {user: UserData})."""
    from app.core.session_log import Replayer, read_session
    from app.core.session_log import robot_name as named_robot
    from interpret.interpreter import TouchInterpreter
    from interpret.store import MeaningStore
    from robot.model import load_robot

    users: dict[str, UserData] = {}
    robot = None
    for k, name in enumerate(sources):
        path = Path(name)
        if path.suffix == ".sqlite":  # a meaning database: every user's taught examples (no touch history)
            with MeaningStore.read_copy(path) as store:  # a copy in memory: the file is only read
                for user in store.users():
                    examples = store.examples(user)
                    if (only and user not in only) or not examples:
                        continue
                    robot = robot or load_robot(robot_name or named_robot(examples[0].robot, path,
                                                                          f"user {user}: robot"))
                    interpreter = TouchInterpreter(robot.n_sensors, robot.n_joints)
                    sizes = (robot.n_sensors, interpreter.n_context, robot.n_joints)
                    mine = [e for e in examples if e.robot == robot.name]
                    kept = [e for e in mine if (len(e.touch), len(e.context), len(e.delta)) == sizes]
                    if len(kept) < len(mine):  # taught with another description of the robot
                        print(f"{path}: {len(mine) - len(kept)} of {user}'s meanings do not fit {robot.name}'s "
                              "sensors and joints; left out", file=sys.stderr)
                    if not kept:
                        continue
                    for e in kept:
                        interpreter.add(e.touch, e.context, e.delta)
                    entry = users.setdefault(user, UserData(interpreter))
                    for e, postures in zip(kept, _postures_from_examples(kept, robot.n_joints), strict=True):
                        entry.add(e.motion or path.stem, [e], [postures])
            continue
        events = read_session(path)
        robot = robot or load_robot(robot_name or named_robot(events[0]["robot"], path, "line 1: robot"))
        user = events[0].get("user") or path.stem
        if only and user not in only:
            continue
        replay = Replayer(events, robot, path)
        replay.run()
        entry = users.setdefault(user, UserData(replay.interpreter))
        entry.taught += replay.taught_flags
        entry.activated += replay.activated
        entry.add(events[0].get("motion_name") or path.stem, replay.result.examples,
                  _postures_before_each_example(replay, replay.result.examples, robot.n_joints))
        if sys.stderr.isatty():  # a log or a pipe gets no carriage returns
            sys.stderr.write(f"\r[{'#' * (k + 1)}{' ' * (len(sources) - k - 1)}] replayed {path.name}")
    if sys.stderr.isatty():
        sys.stderr.write("\n")
    if not users:
        raise InputError(None, "sessions", "no session of the chosen users")
    return robot, users


def _top_rows(matrix: np.ndarray, names: list[str], groups: list[str], summed: bool):
    """The sensors used at all, at most TOP_SENSORS of them (the most used); the rest are summed
    into one row when ``summed`` (counts), else left out.  Returns (matrix, names, groups, note,
    the sensors kept)."""
    weight = matrix.sum(axis=1) if summed else matrix.max(axis=1, initial=0)
    used = np.flatnonzero(weight > (0 if summed else 0.01))
    if len(used) == 0:
        used = np.arange(min(1, len(names)))
    keep = used[np.argsort(-weight[used], kind="stable")][:TOP_SENSORS]
    keep = np.sort(keep)
    rest = np.setdiff1d(used, keep)
    values, labels, row_groups = matrix[keep], [names[s] for s in keep], [groups[s] for s in keep]
    note = ""
    if len(rest) and summed:
        values = np.vstack([values, matrix[rest].sum(axis=0)])
        labels.append(f"other {len(rest)} sensors")
        row_groups.append("other")
    elif len(rest):
        note = f"{len(rest)} further sensors with NMI > 0.01 not shown"
    return values, labels, row_groups, note, keep


def cmd_analyze(args: argparse.Namespace) -> int:
    from interpret.analysis import figures
    from interpret.analysis.regression import COMBINED, motion_tables
    from interpret.analysis.report import findings
    from interpret.analysis.structure import (
        classical_mds,
        extract_rules,
        group_rules,
        online_subspace_errors,
        sensor_expression,
        user_distances,
    )
    from interpret.analysis.tree import all_attribute_levels, build_tree, output_classes
    from interpret.analysis.usage import (
        motor_motor_nmi,
        sensor_motor_nmi,
        sensor_threshold,
        teaching_curve,
        usage_matrix,
    )
    from interpret.baselines import RidgeInterpreter
    from interpret.evaluate import Dataset, error_table
    from interpret.interpreter import TouchInterpreter

    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    robot, users = load_users(args.sources, args.robot, args.user)
    names = [s.name for s in robot.sensors]
    parts = [s.part for s in robot.sensors]
    joints = robot.joint_names
    joint_groups = [j.group for j in robot.joints]
    context_names = [*joints, "inclination", "heading"]
    sensor_on = sensor_threshold(robot.sidecar.sensor_kind)
    on_text = "sensor pressed: intensity > 0 (screen touch)" if sensor_on == 0 else \
        f"sensor pressed: > {sensor_on:.0%} of its range"
    usage_all = np.zeros((robot.n_sensors, robot.n_joints), dtype=int)
    user_sets, table_rows, results = [], [], {}
    for user, data in users.items():
        tag = user.replace("/", "_")
        result = results[user] = {"motions": list(data.motions)}
        if data.taught:  # sessions know every touch; a meaning database only the taught ones
            curve = teaching_curve(np.array(data.taught), np.array(data.activated))
            x = np.arange(1, len(data.taught) + 1)
            _csv(out / f"teaching_curve_{tag}.csv", ["touch", *curve], zip(x, *curve.values(), strict=True))
            figures.curves(out / f"teaching_curve_{tag}.png", x, {
                "meanings taught / touches": curve["taught_per_touch"],
                "meanings taught / instructions": curve["taught_per_instruction"],
                "meanings taught before the touch / all meanings taught": curve["taught_so_far"]},
                title=f"Touch meaning provision over time: {user}", xlabel="touches given (count)",
                ylabel="ratio (dimensionless)", ylim=(0, 1.05))
            result["curve"], result["taught_flags"] = curve, data.taught
            result["instructions"] = int(np.sum(np.maximum(data.activated, 0)) + np.sum(data.taught))
        examples = data.examples
        if not examples:
            continue
        touches = np.array([e.touch for e in examples])
        deltas = np.array([e.delta for e in examples])
        contexts = np.array([e.context for e in examples])
        user_sets.append(Dataset(user, touches, contexts, deltas))
        result["examples"] = len(examples)
        usage = usage_matrix(touches, deltas, sensor_on)
        usage_all += usage
        _csv(out / f"usage_{tag}.csv", ["sensor", *joints], ([names[s], *usage[s]] for s in range(len(names))))
        values, labels, groups, _, _ = _top_rows(usage, names, parts, summed=True)
        figures.heatmap(out / f"usage_{tag}.png", values, labels, joints, title=f"Sensor → joint usage: {user}",
                        row_title="touch sensor", col_title="joint", colour_label="taught examples (count)",
                        row_groups=groups, col_groups=joint_groups, integer=True, note=on_text + "; moved: > 5°",
                        hide_below=0, cell_counts=values)
        nmi = sensor_motor_nmi(touches, deltas, sensor_on)
        _csv(out / f"nmi_sensor_motor_{tag}.csv", ["sensor", *joints],
             ([names[s], *np.round(nmi[s], 4)] for s in range(len(names))))
        values, labels, groups, note, kept = _top_rows(nmi, names, parts, summed=False)
        figures.heatmap(out / f"nmi_sensor_motor_{tag}.png", values, labels, joints,
                        title=f"Normalised mutual information, sensor – motor: {user}", row_title="touch sensor",
                        col_title="joint (change −1 / 0 / +1 at ±5°)", colour_label="NMI  I / √(H_s H_m)",
                        row_groups=groups, col_groups=joint_groups, vmax=1.0, hide_below=0.01,
                        cell_counts=usage[kept],
                        note="; ".join(filter(None, [on_text, "values > 0.01 shown, with the examples in which the"
                                                     " sensor was pressed and the joint moved", note])))
        mm = motor_motor_nmi(deltas)
        _csv(out / f"nmi_motor_motor_{tag}.csv", ["joint", *joints],
             ([joints[j], *np.round(mm[j], 4)] for j in range(robot.n_joints)))
        figures.heatmap(out / f"nmi_motor_motor_{tag}.png", mm, joints, joints,
                        title=f"Normalised mutual information between joints: {user}", row_title="joint",
                        col_title="joint", colour_label="NMI  I / √(H_a H_b)", row_groups=joint_groups,
                        col_groups=joint_groups, vmax=1.0, hide_below=0.01)
        rules = extract_rules(touches, deltas, sensor_on=sensor_on)
        grouped = group_rules(rules, touches, sensor_on)
        _csv(out / f"rules_{tag}.csv", ["sensors", "motors", "implied_motors", "support", "rules"],
             ([sensor_expression(g.sensor_sets, names), " ".join(joints[j] for j in g.motors),
               " ".join(joints[j] for j in g.implied), g.support, len(g.sensor_sets)] for g in grouped))
        result["rules"] = grouped
        q_max = robot.n_joints
        subspace = online_subspace_errors(deltas, data.posture_sets, q_max)
        q = np.arange(q_max + 1)
        _csv(out / f"subspace_{tag}.csv", ["q", "responses_online_inf_err_rad", "postures_online_inf_err_rad",
                                           "responses_full_data_inf_err_rad"],
             zip(q, *(np.round(subspace[k], 6) for k in ("responses_online", "postures_online", "responses_full")),
                 strict=True))
        figures.curves(out / f"subspace_{tag}.png", q, {
            "subspace of the earlier responses M_1..M_e−1": subspace["responses_online"],
            "subspace of the postures reached before M_e": subspace["postures_online"],
            "subspace of all responses (reference, contains M_e)": subspace["responses_full"]},
            title=f"Reconstruction error of the taught responses: {user} ({int(subspace['examples'])} examples)",
            xlabel="principal components q (count)", ylabel="mean ∞-norm error of M_e (rad)", integer_x=True)
        result["subspace"] = subspace
        motion_sets = [Dataset(m, np.array([e.touch for e in ex]), np.array([e.context for e in ex]),
                               np.array([e.delta for e in ex])) for m, ex in data.motions.items() if ex]
        pairs = motion_tables(motion_sets)
        table_rows += [(user, p) for p in pairs]
        result["pairs"] = pairs
        columns = [d.name for d in motion_sets] + ([COMBINED] if len(motion_sets) > 1 else [])
        sets = {d.name: d for d in motion_sets}
        if len(motion_sets) > 1:
            sets[COMBINED] = Dataset(COMBINED, touches, contexts, deltas)
        levels = {}
        for name in columns:
            d = sets[name]
            tree = build_tree(np.hstack([d.touches, d.contexts]), output_classes(d.deltas))
            levels[name] = all_attribute_levels(tree, robot.n_sensors + len(context_names))[robot.n_sensors:]
        _csv(out / f"c45_{tag}.csv", ["context_feature", *columns],
             ([feature, *(" ".join(map(str, levels[c][k])) for c in columns)]
              for k, feature in enumerate(context_names)))
        result["c45"], result["context_names"] = levels, context_names
    _csv(out / "table3_1.csv", ["user", "train", "test", "kernel", "ridge"],
         ([u, p.train, p.test, round(p.kernel_error_rad, 5), round(p.ridge_error_rad, 5)] for u, p in table_rows))
    _csv(out / "table3_3.csv", ["user", "train", "test", "linear", "c45", "kernel"],
         ([u, p.train, p.test, round(p.linear_class_error, 4), round(p.c45_class_error, 4),
           round(p.kernel_class_error, 4)] for u, p in table_rows))
    _csv(out / "usage_all.csv", ["sensor", *joints], ([names[s], *usage_all[s]] for s in range(len(names))))
    values, labels, groups, _, _ = _top_rows(usage_all, names, parts, summed=True)
    figures.heatmap(out / "usage_all.png", values, labels, joints, title="Sensor → joint usage, all users",
                    row_title="touch sensor", col_title="joint", colour_label="taught examples (count)",
                    row_groups=groups, col_groups=joint_groups, integer=True, note=on_text + "; moved: > 5°",
                        hide_below=0, cell_counts=values)
    across = {}
    if len(user_sets) >= 2:
        interpreters = [users[d.name].interpreter.interpret for d in user_sets]
        queries = [(t, c) for d in user_sets for t, c in zip(d.touches, d.contexts, strict=True)]
        distance = user_distances(interpreters, queries)
        labels = [d.name for d in user_sets]
        _csv(out / "user_distance.csv", ["user", *labels], ([labels[i], *np.round(distance[i], 4)]
                                                             for i in range(len(labels))))
        note = ("with 3 users any distances embed exactly in 2-D: the map shows the distances, no more"
                if len(labels) <= 3 else "")
        figures.points(out / "user_mds.png", classical_mds(distance), labels,
                       title="Users' touch protocols, MDS of dist = −log|mean cosine|", note=note)
        table = error_table({"kernel": TouchInterpreter, "ridge": RidgeInterpreter}, user_sets)
        _csv(out / "kernel_vs_ridge.csv", ["method", "trained_on", "tested_on", "mean_l2_error_rad"],
             ([m, a, b, round(v, 5)] for (m, a, b), v in table.items()))
        across = {"distance": distance, "labels": labels, "across_users": table}
    if args.report:
        text = findings(results, across)
        write_atomic(out / "report.txt", text)
        print(text)
    written = sorted(p.name for p in out.iterdir())
    print(f"wrote {len(written)} files to {out}: {', '.join(written[:6])}{' ...' if len(written) > 6 else ''}")
    return 0
