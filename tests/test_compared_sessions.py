"""The interpreter comparison's sessions (interpret.compared_sessions) are runner tasks: the same
curves in this process, in a local pool and on a Dask cluster (a LocalCluster on loopback)."""

import numpy as np
import pytest

from interpret.compared_sessions import session
from sim.runner import run_tasks

TASKS = [("vision4g", "pairs", 3, "default", 20, 8, 10), ("vision4g", "direct", 3, "ridge", 20, 8, 10)]


def _figures(results):
    return [(curve.taught, [ok for _, ok in touches], curve.error_deg, [conf for conf, _ in touches])
            for curve, touches in results]


def _same(ours, theirs):
    """The same teaching exactly, the same errors and confidences but for the last bits a process's
    BLAS threads can change in ridge's solve."""
    assert [(taught, verdicts) for taught, verdicts, _, _ in ours] == [(t, v) for t, v, _, _ in theirs]
    for (_, _, errors, confidences), (_, _, their_errors, their_confidences) in zip(ours, theirs, strict=True):
        assert errors == pytest.approx(their_errors, rel=1e-9) and confidences == pytest.approx(their_confidences)


def test_the_compared_sessions_give_the_same_curves_in_a_pool_and_on_a_dask_cluster():
    distributed = pytest.importorskip("distributed")
    here = _figures(run_tasks(session, TASKS, workers=1))
    errors = here[0][2]
    assert len(errors) == 3 and np.isfinite(errors).all() and errors[-1] < errors[0]  # it learnt in 20 edits
    assert here[0][3] and not here[1][3]  # default's confidences are logged, ridge has none
    _same(_figures(run_tasks(session, TASKS, workers=2)), here)
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, host="127.0.0.1", processes=True,
                                  dashboard_address=None) as cluster:
        _same(_figures(run_tasks(session, TASKS, scheduler=cluster.scheduler_address)), here)
