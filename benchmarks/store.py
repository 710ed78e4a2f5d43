"""The meaning store at 100k examples of vision4g (its 138 sensors, 24 context values, 22 joints),
as the editor uses it: the editor's Teaching with the robot's options (mirror images, opposite
faces, the joints each face moves, the push response), the ``default`` method.

Baseline, in the same process: a bare SQLite read of the same user's rows and their decoding into
the same arrays (touches dense, context and posture change side by side) with whole-array numpy:
what any loader of these rows must do at least.  Measures (each against it):

- start: opening the file (its integrity check) and loading the user's meanings, until the
  interpreter answers (a new Teaching: nothing cached);
- switch back: ``select_user`` to that user after another one, as the Users menu does;
- switch to a user not loaded in this session (the interpreter built from the pack);
- ``arrays()`` from the pack, and from the rows (after 1,000 or more new examples; it then
  writes the pack);
- the peak memory of a 100k import (JSON, and CSV) in a fresh process against a process that
  only imports the modules.
Goals (issues 11, 34): start <= 2 s, switch <= 0.5 s, a 100k import <= 300 MB.
BLAS runs on one thread, as ``main.py`` (the editor) sets it before numpy loads.

    .venv/bin/python benchmarks/store.py [--examples 100000] [--rows] [--quick]
"""

from __future__ import annotations

import argparse
import os
import sqlite3
import subprocess
import sys
import tempfile
import time
from pathlib import Path

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")  # before numpy, as main.py sets it for the editor

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from app.core.state import EditorState  # noqa: E402
from app.core.teaching import Teaching  # noqa: E402
from benchmarks.rows import Row, emit, median_s  # noqa: E402
from interpret.meaning_files import write_meanings  # noqa: E402
from interpret.store import Example, MeaningStore  # noqa: E402
from interpret.store_schema import SPARSE_PAIR  # noqa: E402
from robot.model import load_robot  # noqa: E402

PEAK_RSS = r"""
import sys
sys.path.insert(0, sys.argv[1])
from interpret.store import MeaningStore
if len(sys.argv) > 3:
    with MeaningStore(sys.argv[2]) as store:
        store.import_user(sys.argv[3], "imported")
with open("/proc/self/status") as status:  # VmHWM: this process's peak resident memory (ru_maxrss survives exec)
    print(next(int(line.split()[1]) for line in status if line.startswith("VmHWM:")) / 1024)
"""


def examples(robot, n_context: int, count: int, rng: np.random.Generator) -> list[Example]:
    n = robot.n_sensors
    touches = np.zeros((count, n))
    for row in range(count):
        pressed = rng.choice(n, size=int(rng.integers(1, 4)), replace=False)
        touches[row, pressed] = rng.uniform(0.1, 1.0, len(pressed))
    contexts = rng.normal(scale=0.3, size=(count, n_context))
    deltas = rng.normal(scale=0.1, size=(count, robot.n_joints))
    return [Example(t, c, d, robot.name, "walk", 1.0, 0.0) for t, c, d in zip(touches, contexts, deltas, strict=True)]


def bare_read_decode(path: Path, robot: str, sizes: tuple[int, int, int]) -> tuple[np.ndarray, np.ndarray]:
    """(touches (E, n), context and delta (E, c + m)) of ana's rows: one query, whole-array decoding."""
    n, c, m = sizes
    db = sqlite3.connect(path)
    rows = db.execute("SELECT e.touch, CAST(e.context || e.delta AS BLOB) FROM examples e "
                      "JOIN users u ON u.id = e.user_id WHERE u.name = 'ana' AND e.robot = ? ORDER BY e.id",
                      (robot,)).fetchall()
    db.close()
    vectors = np.frombuffer(b"".join([row[1] for row in rows]), "<f8").reshape(len(rows), c + m)
    blobs = [row[0] for row in rows]  # sparse: b"S", the sensor count, (sensor, value) pairs
    pairs = np.frombuffer(b"".join([blob[3:] for blob in blobs]), SPARSE_PAIR)
    owner = np.repeat(np.arange(len(blobs)), (np.fromiter(map(len, blobs), np.int64, len(blobs)) - 3) // 10)
    touches = np.zeros((len(rows), n))
    touches[owner, pairs["sensor"]] = pairs["value"]
    return touches, vectors


def peak_rss_mb(*args: str) -> float:
    done = subprocess.run([sys.executable, "-c", PEAK_RSS, str(ROOT), *args], capture_output=True, text=True,
                          check=True)
    return float(done.stdout.strip())


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--examples", type=int)
    parser.add_argument("--rows", action="store_true", help="also print each row as ROW {json} (run_all.py)")
    parser.add_argument("--quick", action="store_true", help="10k examples, fewer repeats, no CSV import")
    args = parser.parse_args()
    count = args.examples or (10_000 if args.quick else 100_000)
    repeat = 2 if args.quick else 3
    robot = load_robot("vision4g")
    state = EditorState(robot)
    rng = np.random.default_rng(0)
    with tempfile.TemporaryDirectory() as folder:
        folder = Path(folder)
        path = folder / "meanings.sqlite"
        with MeaningStore(path) as store:
            n_context = Teaching(state, store, load=False).interpreter.n_context
        sizes = (robot.n_sensors, n_context, robot.n_joints)
        data = examples(robot, n_context, count, rng)
        source_json, source_csv = folder / "ana.json", folder / "ana.csv"
        write_meanings(source_json, "ana", data, {})
        if not args.quick:
            write_meanings(source_csv, "ana", data, {})
        del data
        start = time.perf_counter()
        with MeaningStore(path) as store:
            store.import_user(source_json, "ana")
            for example in examples(robot, n_context, 200, rng):  # another user to switch from
                store.add_example("bea", example)
        import_s = time.perf_counter() - start
        with MeaningStore(path) as store:
            store.arrays("ana", robot.name, sizes)  # the first load writes the pack
        size_mb = path.stat().st_size / 1e6
        print(f"{count} examples of {robot.name} (sizes {sizes}); database {size_mb:.0f} MB; import (JSON, one "
              f"transaction) {import_s:.2f} s; load average {os.getloadavg()[0]:.1f}")

        bare_s, (touches, _) = median_s(lambda: bare_read_decode(path, robot.name, sizes), repeat)
        assert touches.shape == (count, robot.n_sensors)

        def started() -> Teaching:
            store = MeaningStore(path)
            teaching = Teaching(state, store, "ana")  # loads ana, as the editor's start does
            assert teaching.interpreter.n_examples == count
            return teaching

        start_s, teaching = median_s(started, repeat)
        teaching.select_user("bea")

        def switch_back() -> float:
            began = time.perf_counter()
            teaching.select_user("ana")
            took = time.perf_counter() - began
            assert teaching.interpreter.n_examples == count
            teaching.select_user("bea")
            return took

        back_s = float(np.median([switch_back() for _ in range(repeat)]))
        teaching.store.close()

        def switch_new() -> float:
            store = MeaningStore(path)
            fresh = Teaching(state, store, "bea")
            began = time.perf_counter()
            fresh.select_user("ana")
            took = time.perf_counter() - began
            store.close()
            return took

        new_s = float(np.median([switch_new() for _ in range(repeat)]))
        store = MeaningStore(path)
        pack_s, packed = median_s(lambda: store.arrays("ana", robot.name, sizes), repeat)
        assert np.array_equal(packed.touch, touches)

        def from_rows():
            store._db.execute("DELETE FROM example_packs")  # as after 1,000 or more new examples
            return store.arrays("ana", robot.name, sizes)

        rows_s, loaded = median_s(from_rows, repeat)
        assert loaded.touch.shape == (count, robot.n_sensors) and not loaded.skipped
        store.close()

        base_mb = peak_rss_mb()
        json_mb = peak_rss_mb(str(folder / "import-json.sqlite"), str(source_json))
        csv_mb = None if args.quick else peak_rss_mb(str(folder / "import-csv.sqlite"), str(source_csv))

    label = f"{count // 1000}k examples"
    baseline = "SQLite read + decode"
    for row in (
            Row(f"store: start (open + load the user), {label}", start_s, bare_s, "s", baseline, start_s / bare_s,
                "<= 2 s"),
            Row(f"store: switch user back, {label}", back_s, bare_s, "s", baseline, back_s / bare_s, "<= 0.5 s"),
            Row(f"store: switch to a user not loaded yet, {label}", new_s, bare_s, "s", baseline, new_s / bare_s,
                "<= 0.5 s"),
            Row(f"store: arrays() from the pack, {label}", pack_s, bare_s, "s", baseline, pack_s / bare_s, "-"),
            Row(f"store: arrays() from the rows (+ pack), {label}", rows_s, bare_s, "s", baseline, rows_s / bare_s,
                "-"),
            Row(f"store: peak memory of a {label} JSON import", json_mb, base_mb, "MB", "modules only",
                json_mb / base_mb, "<= 300 MB")):
        emit(row, args.rows)
    if csv_mb is not None:
        emit(Row(f"store: peak memory of a {label} CSV import", csv_mb, base_mb, "MB", "modules only",
                 csv_mb / base_mb, "<= 300 MB"), args.rows)


if __name__ == "__main__":
    main()
