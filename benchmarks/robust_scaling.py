"""Scaling of the robust-playback experiment (issue 15): the wall time of one ``main.py experiment
robust`` (the graph's recorded runs, then open loop and graph playback on five environments) in
this process (``--workers 1``, the baseline), on a local pool of 2 worker processes, and on a
2-worker Dask ``LocalCluster`` on loopback, and the speed-up of each over the baseline.  The
results (the JSON lines) must be the same every way; the benchmark checks it.

Every way is timed end to end, as a user runs it (pool start-up and task pickling included; the
cluster is started before the clock runs, as a lab's cluster is).  The machine is shared: the
load average is printed beside the figures.  Target: close to 2x with 2 workers on an idle
2-core machine."""

from __future__ import annotations

import contextlib
import io
import os
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from sim.gl_backend import choose_gl_backend  # noqa: E402

choose_gl_backend()

from app.cli import main  # noqa: E402

ARGS = ["experiment", "robust", "--motion", str(ROOT / "resources" / "motions" / "crawl.json"),
        "--env", "flat,friction:0.1,mass:0.5,slope:20,rough", "--runs", "2", "--graph-runs", "4",
        "--duration", "5", "--graph-duration", "5", "--seed", "1", "--json"]


def timed(*extra: str) -> tuple[float, str]:
    out = io.StringIO()
    start = time.perf_counter()
    with contextlib.redirect_stdout(out):
        status = main([*ARGS, *extra])
    wall = time.perf_counter() - start
    if status != 0:
        raise SystemExit(f"experiment failed ({status}) with {' '.join(extra)}")
    return wall, out.getvalue()


def run() -> None:
    from distributed import LocalCluster

    load = os.getloadavg()[0]
    alone, expected = timed("--workers", "1")
    pool, lines = timed("--workers", "2")
    assert lines == expected, "a 2-process pool gave other results"
    with LocalCluster(n_workers=2, threads_per_worker=1, host="127.0.0.1", processes=True,
                      dashboard_address=None) as cluster:
        on_cluster, lines = timed("--scheduler", cluster.scheduler_address)
    assert lines == expected, "the cluster gave other results"
    print(f"robust experiment, {len(expected.splitlines())} environments x 2 runs x 2 players + 4 graph runs "
          f"(load average {load:.1f} at the start, {os.getloadavg()[0]:.1f} at the end):")
    print(f"  in process (--workers 1): {alone:6.1f} s   baseline")
    print(f"  2 worker processes:       {pool:6.1f} s   {alone / pool:4.2f}x")
    print(f"  2-worker LocalCluster:    {on_cluster:6.1f} s   {alone / on_cluster:4.2f}x")


if __name__ == "__main__":
    run()
