"""``main.py analyze``: the thesis's analyses of recorded sessions, as CSV tables and PNG plots.

Per user (the session header's user): the teaching curve (Fig. 4.15), the sensor -> joint usage
matrix (Figs. 3.15-3.22), sensor-motor and motor-motor normalised mutual information
(Figs. 4.19-4.24), rules (Tables 4.3-4.6), the PCA reconstruction error of the taught responses,
of the motion's postures, and of the responses in the postures' subspace (Figs. 4.25-4.28).
Across users: the usage summed over users, the user distance and its 2-D MDS map (Fig. 3.25),
kernel vs ridge errors across datasets (Table 3.1), and C4.5 trees on the discretised outputs:
the tree level of each context feature and the class error rates (Tables 3.2-3.3).
"""

from __future__ import annotations

import argparse
import csv
import io
import sys
from pathlib import Path

import numpy as np

from robot.atomic import write_atomic
from robot.errors import InputError


def _csv(path: Path, header: list[str], rows) -> None:
    out = io.StringIO()
    writer = csv.writer(out, lineterminator="\n")
    writer.writerow(header)
    writer.writerows(rows)
    write_atomic(path, out.getvalue())


class Plots:
    """PNG plots through pyqtgraph's exporter, drawn offscreen."""

    def __init__(self) -> None:
        import os

        os.environ.setdefault("QT_QPA_PLATFORM", "offscreen")
        import pyqtgraph as pg
        from PySide6.QtWidgets import QApplication

        self.app = QApplication.instance() or QApplication(sys.argv[:1])
        self.pg = pg

    def _save(self, plot, path: Path) -> None:
        from pyqtgraph.exporters import ImageExporter

        plot.resize(900, 600)
        exporter = ImageExporter(plot.plotItem)
        exporter.parameters()["width"] = 900
        exporter.export(str(path))

    def curves(self, path: Path, title: str, x, curves: dict[str, np.ndarray], xlabel: str, ylabel: str) -> None:
        pg = self.pg
        plot = pg.PlotWidget(background="w", title=title)
        plot.addLegend()
        plot.setLabel("bottom", xlabel)
        plot.setLabel("left", ylabel)
        for k, (name, y) in enumerate(curves.items()):
            plot.plot(x, y, pen=pg.mkPen(pg.intColor(k, hues=max(3, len(curves))), width=2), name=name)
        self._save(plot, path)

    def matrix(self, path: Path, title: str, values: np.ndarray) -> None:
        pg = self.pg
        plot = pg.PlotWidget(background="w", title=title)
        image = pg.ImageItem(np.asarray(values, float).T)
        image.setColorMap(pg.colormap.get("viridis"))
        plot.addItem(image)
        plot.setLabel("bottom", "row (sensor or joint index)")
        plot.setLabel("left", "column (joint index)")
        self._save(plot, path)

    def points(self, path: Path, title: str, points: np.ndarray, labels: list[str]) -> None:
        pg = self.pg
        plot = pg.PlotWidget(background="w", title=title)
        plot.plot(points[:, 0], points[:, 1], pen=None, symbol="o", symbolSize=12, symbolBrush="#d62728")
        for (x, y), label in zip(points, labels, strict=True):
            text = pg.TextItem(label, color="k")
            text.setPos(x, y)
            plot.addItem(text)
        span = float(np.ptp(points, axis=0).max()) or 1.0
        plot.setXRange(points[:, 0].min() - 0.2 * span, points[:, 0].max() + 0.6 * span)
        plot.setYRange(points[:, 1].min() - 0.3 * span, points[:, 1].max() + 0.3 * span)
        self._save(plot, path)


def cmd_analyze(args: argparse.Namespace) -> int:
    from app.core.session_log import Replayer, read_session
    from interpret.analysis.structure import (
        classical_mds,
        extract_rules,
        pca_reconstruction_error,
        subspace_error,
        user_distances,
    )
    from interpret.analysis.tree import attribute_levels, build_tree, class_error_rates, output_classes
    from interpret.analysis.usage import motor_motor_nmi, sensor_motor_nmi, teaching_curve, usage_matrix
    from interpret.baselines import RidgeInterpreter
    from interpret.evaluate import Dataset, error_table
    from interpret.interpreter import TouchInterpreter
    from interpret.store import MeaningStore
    from robot.model import load_robot

    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    plots = Plots()
    users: dict[str, dict] = {}
    robot = None
    for k, name in enumerate(args.sources):
        path = Path(name)
        if path.suffix == ".sqlite":  # a meaning database: every user's taught examples (no touch history)
            with MeaningStore(path) as store:
                for user in store.users():
                    if args.user and user not in args.user:
                        continue
                    examples = store.examples(user)
                    if not examples:
                        continue
                    robot = robot or load_robot(args.robot or examples[0].robot)
                    kept = [e for e in examples if e.robot == robot.name]
                    interpreter = TouchInterpreter(robot.n_sensors, robot.n_joints)
                    for e in kept:
                        interpreter.add(e.touch, e.context, e.delta)
                    entry = users.setdefault(user, {"taught": [], "activated": [], "examples": [], "postures": [],
                                                    "interpreter": interpreter})
                    entry["examples"] += kept
                    entry["postures"] += [e.context[:robot.n_joints] for e in kept]
            continue
        events = read_session(path)
        robot = robot or load_robot(args.robot or events[0].get("robot"))
        user = events[0].get("user") or path.stem
        if args.user and user not in args.user:
            continue
        replay = Replayer(events, robot, path)
        replay.run()
        entry = users.setdefault(user, {"taught": [], "activated": [], "examples": [], "postures": [],
                                        "interpreter": replay.interpreter})
        entry["taught"] += replay.taught_flags
        entry["activated"] += replay.activated
        entry["examples"] += replay.result.examples
        entry["postures"] += [kf.posture for kf in replay.state.motion.keyframes]
        sys.stderr.write(f"\r[{'#' * (k + 1)}{' ' * (len(args.sources) - k - 1)}] replayed {path.name}")
    sys.stderr.write("\n")
    if not users:
        raise InputError(None, "sessions", "no session of the chosen users")
    names = [s.name for s in robot.sensors]
    usage_all = np.zeros((robot.n_sensors, robot.n_joints), dtype=int)
    datasets = []
    for user, data in users.items():
        tag = user.replace("/", "_")
        if data["taught"]:  # sessions know every touch; a meaning database only the taught ones
            curve = teaching_curve(np.array(data["taught"]), np.array(data["activated"]))
            x = np.arange(1, len(data["taught"]) + 1)
            _csv(out / f"teaching_curve_{tag}.csv", ["touch", *curve], zip(x, *curve.values(), strict=True))
            plots.curves(out / f"teaching_curve_{tag}.png", f"Teaching curve: {user}", x, curve, "touches", "ratio")
        examples = data["examples"]
        if not examples:
            continue
        touches = np.array([e.touch for e in examples])
        deltas = np.array([e.delta for e in examples])
        contexts = np.array([e.context for e in examples])
        datasets.append(Dataset(user, touches, contexts, deltas))
        usage = usage_matrix(touches, deltas)
        usage_all += usage
        _csv(out / f"usage_{tag}.csv", ["sensor", *robot.joint_names],
             ([names[s], *usage[s]] for s in range(len(names))))
        plots.matrix(out / f"usage_{tag}.png", f"Sensor -> joint usage: {user}", usage)
        nmi = sensor_motor_nmi(touches, deltas)
        _csv(out / f"nmi_sensor_motor_{tag}.csv", ["sensor", *robot.joint_names],
             ([names[s], *np.round(nmi[s], 4)] for s in range(len(names))))
        plots.matrix(out / f"nmi_sensor_motor_{tag}.png", f"NMI sensor - motor: {user}", nmi)
        mm = motor_motor_nmi(deltas)
        _csv(out / f"nmi_motor_motor_{tag}.csv", ["joint", *robot.joint_names],
             ([robot.joint_names[j], *np.round(mm[j], 4)] for j in range(robot.n_joints)))
        rules = extract_rules(touches, deltas)
        _csv(out / f"rules_{tag}.csv", ["sensors", "motors", "support"],
             ([" + ".join(names[s] for s in r.sensors),
               " ".join(f"{robot.joint_names[j]}{'+' if d > 0 else '-'}" for j, d in r.motors), r.support]
              for r in rules))
        posture_set = np.array(data["postures"])
        responses = pca_reconstruction_error(deltas, 12)
        postures = pca_reconstruction_error(posture_set, 12)
        q = np.arange(max(len(responses), len(postures)))
        responses, postures = (np.pad(a, (0, len(q) - len(a)), constant_values=np.nan) for a in (responses, postures))
        # do the touch responses lie in the subspace of the motion's own postures? (thesis 4.3)
        in_postures = np.array([subspace_error(deltas, posture_set, int(k)) for k in q])
        _csv(out / f"pca_{tag}.csv", ["q", "responses_inf_err_rad", "postures_inf_err_rad",
                                      "responses_in_posture_subspace_inf_err_rad"],
             zip(q, responses, postures, in_postures, strict=True))
        plots.curves(out / f"pca_{tag}.png", f"PCA reconstruction: {user}", q,
                     {"touch responses": responses, "motion postures": postures,
                      "responses in the postures' subspace": in_postures}, "components q", "max error (rad)")
    context_names = [*robot.joint_names, "inclination", "heading"]
    for data_set in datasets:
        tag = data_set.name.replace("/", "_")
        x = np.hstack([data_set.touches, data_set.contexts])
        classes = output_classes(data_set.deltas)
        tree = build_tree(x, classes)
        levels = attribute_levels(tree, x.shape[1])[robot.n_sensors:]
        _csv(out / f"tree_levels_{tag}.csv", ["context_feature", "tree_level"],
             ([name, int(level)] for name, level in zip(context_names, levels, strict=True)))
        others = [d for d in datasets if d is not data_set]
        own = class_error_rates(tree, x, classes)
        rows = [["own", str(c), round(r, 4)] for c, r in own.items()]
        if others:
            ox = np.vstack([np.hstack([d.touches, d.contexts]) for d in others])
            oy = np.concatenate([output_classes(d.deltas) for d in others])
            rows += [["other users", str(c), round(r, 4)] for c, r in class_error_rates(tree, ox, oy).items()]
        _csv(out / f"class_errors_{tag}.csv", ["tested_on", "class", "error_rate"], rows)
    _csv(out / "usage_all.csv", ["sensor", *robot.joint_names], ([names[s], *usage_all[s]] for s in range(len(names))))
    plots.matrix(out / "usage_all.png", "Sensor -> joint usage, all users", usage_all)
    if len(datasets) >= 2:
        interpreters = [users[d.name]["interpreter"].interpret for d in datasets]
        queries = [(t, c) for d in datasets for t, c in zip(d.touches, d.contexts, strict=True)]
        distance = user_distances(interpreters, queries)
        labels = [d.name for d in datasets]
        _csv(out / "user_distance.csv", ["user", *labels], ([labels[i], *np.round(distance[i], 4)]
                                                             for i in range(len(labels))))
        plots.points(out / "user_mds.png", "Users (MDS of -log|mean cosine|)", classical_mds(distance), labels)
        table = error_table({"kernel": TouchInterpreter, "ridge": RidgeInterpreter}, datasets)
        _csv(out / "kernel_vs_ridge.csv", ["method", "trained_on", "tested_on", "mean_l2_error_rad"],
             ([m, a, b, round(v, 5)] for (m, a, b), v in table.items()))
    written = sorted(p.name for p in out.iterdir())
    print(f"wrote {len(written)} files to {out}: {', '.join(written[:6])}{' ...' if len(written) > 6 else ''}")
    return 0
