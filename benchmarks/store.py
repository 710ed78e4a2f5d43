"""The meaning store at 100k examples (n = 90 sensors, 24 context values, m = 22 joints).

Prints: opening the file (the read-only quick_check included), count(), the array loader from the
rows (which then writes the pack) and from the pack, switching user (loader + interpreter), each
with its ratio to a bare sqlite read of the same rows run in the same process; the old JSON-row
loading for reference; and the peak memory of a 100k import (JSON and CSV) in a fresh process
against that of a process that only imports the modules.
Targets (issue 11): start <= 2 s, switch <= 0.5 s, a 100k import <= 300 MB.

    .venv/bin/python benchmarks/store.py [--examples 100000]
"""

from __future__ import annotations

import argparse
import json
import sqlite3
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from interpret.meaning_files import write_meanings  # noqa: E402
from interpret.methods import make  # noqa: E402
from interpret.store import Example, MeaningStore  # noqa: E402

N_SENSORS, N_CONTEXT, N_JOINTS = 90, 24, 22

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


def examples(count: int, rng: np.random.Generator) -> list[Example]:
    touches = np.zeros((count, N_SENSORS))
    for row in range(count):
        pressed = rng.choice(N_SENSORS, size=int(rng.integers(1, 4)), replace=False)
        touches[row, pressed] = rng.uniform(0.1, 1.0, len(pressed))
    contexts = rng.normal(size=(count, N_CONTEXT))
    deltas = rng.normal(scale=0.1, size=(count, N_JOINTS))
    return [Example(t, c, d, "vision4g", "walk", 1.0, 0.0) for t, c, d in zip(touches, contexts, deltas, strict=True)]


def timed(function, repeat: int = 3) -> tuple[float, object]:
    best, result = float("inf"), None
    for _ in range(repeat):
        start = time.perf_counter()
        result = function()
        best = min(best, time.perf_counter() - start)
    return best, result


def bare_read(path: Path) -> list:
    db = sqlite3.connect(path)
    rows = db.execute("SELECT e.touch, e.context, e.delta FROM examples e JOIN users u ON u.id = e.user_id "
                      "WHERE u.name = 'ana' AND e.robot = 'vision4g' ORDER BY e.id").fetchall()
    db.close()
    return rows


def peak_rss_mb(*args: str) -> float:
    done = subprocess.run([sys.executable, "-c", PEAK_RSS, str(ROOT), *args], capture_output=True, text=True,
                          check=True)
    return float(done.stdout.strip())


def old_json_load(path: Path) -> int:
    """How the previous release loaded a user: JSON text rows, json.loads and np.array per row."""
    db = sqlite3.connect(path)
    rows = db.execute("SELECT touch, context, delta FROM examples").fetchall()
    loaded = [(np.array(json.loads(t)), np.array(json.loads(c)), np.array(json.loads(d))) for t, c, d in rows]
    db.close()
    return len(loaded)


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--examples", type=int, default=100_000)
    count = parser.parse_args().examples
    rng = np.random.default_rng(0)
    with tempfile.TemporaryDirectory() as folder:
        folder = Path(folder)
        data = examples(count, rng)
        source_json, source_csv = folder / "ana.json", folder / "ana.csv"
        write_meanings(source_json, "ana", data, {})
        write_meanings(source_csv, "ana", data, {})
        del data
        path = folder / "meanings.sqlite"
        start = time.perf_counter()
        with MeaningStore(path) as store:
            store.import_user(source_json, "ana")
            store.ensure_user("ben")
        import_s = time.perf_counter() - start
        size_mb = path.stat().st_size / 1e6

        bare_s, rows = timed(lambda: bare_read(path))
        assert len(rows) == count
        del rows
        open_s, _ = timed(lambda: MeaningStore(path).close())
        store = MeaningStore(path)
        count_s, counted = timed(lambda: store.count("ana", "vision4g"))
        assert counted == count
        sizes = (N_SENSORS, N_CONTEXT, N_JOINTS)

        def from_rows():
            store._db.execute("DELETE FROM example_packs")  # as after 1,000 or more new examples
            return store.arrays("ana", "vision4g", sizes)

        rows_s, loaded = timed(from_rows)  # reads every row, then writes the pack
        assert loaded.touch.shape == (count, N_SENSORS) and not loaded.skipped
        packed_mb = path.stat().st_size / 1e6
        load_s, packed = timed(lambda: store.arrays("ana", "vision4g", sizes))
        assert np.array_equal(packed.touch, loaded.touch) and np.array_equal(packed.delta, loaded.delta)

        # the option the editor passes for a robot with two sides: sensors and joints swapped in pairs
        mirror = (np.arange(N_SENSORS).reshape(-1, 2)[:, ::-1].ravel(),
                  np.arange(N_JOINTS).reshape(-1, 2)[:, ::-1].ravel(), np.ones(N_JOINTS))
        opposite = (np.arange(N_SENSORS) + N_SENSORS // 2) % N_SENSORS  # and opposite faces: another pairing

        def switch(method: str, load=lambda: store.arrays("ana", "vision4g", sizes), **options):
            store.ensure_user("ana")
            arrays = load()
            interpreter = make(method, N_SENSORS, N_JOINTS, **options)
            interpreter.teach_many(arrays.touch, arrays.context, arrays.delta)
            return interpreter

        switch_s, interpreter = timed(lambda: switch("kernel"))
        assert interpreter.n_examples == count
        default_s, interpreter = timed(lambda: switch("default"))
        assert interpreter.n_examples == count
        mirror_s, interpreter = timed(lambda: switch("default", mirror=mirror, opposite=opposite))
        assert interpreter.n_examples == count
        first_s, interpreter = timed(lambda: switch("default", from_rows))
        assert interpreter.n_examples == count
        store.close()

        old = folder / "old.sqlite"
        db = sqlite3.connect(old)
        db.execute("CREATE TABLE examples (touch TEXT, context TEXT, delta TEXT)")
        db.executemany("INSERT INTO examples VALUES (?, ?, ?)",
                       ((json.dumps(t.tolist()), json.dumps(c.tolist()), json.dumps(d.tolist()))
                        for t, c, d in zip(loaded.touch, loaded.context, loaded.delta, strict=True)))
        db.commit()
        db.close()
        old_s, _ = timed(lambda: old_json_load(old), repeat=1)

        base_mb = peak_rss_mb()
        json_mb = peak_rss_mb(str(folder / "import-json.sqlite"), str(source_json))
        csv_mb = peak_rss_mb(str(folder / "import-csv.sqlite"), str(source_csv))

    print(f"{count} examples; database {size_mb:.0f} MB; import (JSON, one transaction) {import_s:.2f} s")
    print(f"bare sqlite read of the rows      {bare_s * 1000:8.1f} ms  (baseline)")
    print(f"open (quick_check, start)         {open_s * 1000:8.1f} ms  ratio {open_s / bare_s:5.2f}  target <= 2 s")
    print(f"count()                           {count_s * 1000:8.1f} ms  ratio {count_s / bare_s:5.2f}")
    print(f"arrays() from the rows (+ pack)   {rows_s * 1000:8.1f} ms  ratio {rows_s / bare_s:5.2f}"
          f"  (after 1,000+ new examples; database then {packed_mb:.0f} MB)")
    print(f"arrays() from the pack            {load_s * 1000:8.1f} ms  ratio {load_s / bare_s:5.2f}")
    print(f"switch user (pack + kernel)       {switch_s * 1000:8.1f} ms  ratio {switch_s / bare_s:5.2f}"
          "  target <= 0.5 s")
    print(f"switch user (pack + default)      {default_s * 1000:8.1f} ms  ratio {default_s / bare_s:5.2f}"
          "  target <= 0.5 s (the editor's method)")
    print(f"switch user (pack + default, mirror) {mirror_s * 1000:5.1f} ms  ratio {mirror_s / bare_s:5.2f}"
          "  target <= 0.5 s (as the editor runs a two-sided robot: every example also answers mirrored,"
          " and opposite faces are compared)")
    print(f"switch user (rows + default)      {first_s * 1000:8.1f} ms  ratio {first_s / bare_s:5.2f}"
          "  (the first switch after 1,000+ new examples)")
    print(f"old JSON rows load (reference)    {old_s * 1000:8.1f} ms  ratio {old_s / bare_s:5.2f}")
    print(f"peak memory: modules only {base_mb:.0f} MB; 100k import JSON {json_mb:.0f} MB "
          f"(ratio {json_mb / base_mb:.2f}), CSV {csv_mb:.0f} MB (ratio {csv_mb / base_mb:.2f}); target <= 300 MB")


if __name__ == "__main__":
    main()
