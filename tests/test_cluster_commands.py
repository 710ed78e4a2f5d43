"""The README's cluster, as written: ``.venv/bin/dask scheduler`` and ``.venv/bin/dask worker
tcp://HOST:PORT`` started as two separate processes (outside the checkout, so only what the venv can
import is used), an experiment run with ``--scheduler``, the same result as in one process."""

from __future__ import annotations

import json
import os
import socket
import subprocess
import sys
import time
from pathlib import Path

import pytest

from conftest import MOTIONS, ROOT

DASK = Path(sys.executable).parent / "dask"
EXPERIMENT = ["experiment", "robust", "--motion", str(MOTIONS / "crawl.json"), "--env", "flat", "--runs", "1",
              "--graph-runs", "2", "--duration", "0.3", "--graph-duration", "0.5", "--seed", "2", "--json"]


def _free_port() -> int:
    with socket.socket() as probe:
        probe.bind(("127.0.0.1", 0))
        return probe.getsockname()[1]


def _wait_for_port(port: int, process: subprocess.Popen, deadline_s: float) -> None:
    end = time.monotonic() + deadline_s
    while time.monotonic() < end:
        assert process.poll() is None, f"the scheduler exited with {process.returncode}"
        with socket.socket() as probe:
            if probe.connect_ex(("127.0.0.1", port)) == 0:
                return
        time.sleep(0.2)
    pytest.fail(f"no scheduler on port {port} after {deadline_s} s")


def _stop(process: subprocess.Popen) -> None:
    if process.poll() is None:
        process.terminate()
        try:
            process.wait(timeout=20)
        except subprocess.TimeoutExpired:
            process.kill()
            process.wait(timeout=10)


@pytest.mark.skipif(not DASK.exists(), reason="the venv has no dask command")
def test_the_readme_cluster_commands_run_an_experiment(tmp_path):
    # Not the test run's sys.path: the cluster sees only what the venv itself can import.
    env = {key: value for key, value in os.environ.items() if key != "PYTHONPATH"}
    port = _free_port()
    address = f"tcp://127.0.0.1:{port}"
    logs = {name: tmp_path / f"{name}.log" for name in ("scheduler", "worker")}
    scheduler = worker = None
    try:
        with logs["scheduler"].open("w") as log:
            scheduler = subprocess.Popen([str(DASK), "scheduler", "--host", "127.0.0.1", "--port", str(port),
                                          "--no-dashboard"], cwd=tmp_path, env=env, stdout=log, stderr=log)
        _wait_for_port(port, scheduler, deadline_s=60)
        with logs["worker"].open("w") as log:
            worker = subprocess.Popen([str(DASK), "worker", address, "--nworkers", "1", "--nthreads", "1",
                                       "--no-dashboard"], cwd=tmp_path, env=env, stdout=log, stderr=log)
        on_cluster = subprocess.run([sys.executable, str(ROOT / "main.py"), *EXPERIMENT, "--scheduler", address],
                                    cwd=tmp_path, env=env, capture_output=True, text=True, timeout=300)
        assert on_cluster.returncode == 0, on_cluster.stderr + logs["scheduler"].read_text()
        here = subprocess.run([sys.executable, str(ROOT / "main.py"), *EXPERIMENT, "--workers", "1"],
                              cwd=tmp_path, env=env, capture_output=True, text=True, timeout=300)
        assert here.returncode == 0, here.stderr
        rows = [json.loads(line) for line in on_cluster.stdout.splitlines()]
        assert [row["env"] for row in rows] == ["flat"]
        assert rows == [json.loads(line) for line in here.stdout.splitlines()]
    finally:
        for process in (worker, scheduler):
            if process is not None:
                _stop(process)
    assert "ModuleNotFoundError" not in logs["scheduler"].read_text() + logs["worker"].read_text()
