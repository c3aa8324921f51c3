"""Wall-time measurements of a sweep: the best of several calls, and the scheduler's cost per task."""

import math
import time

import pytest

from fricsym.parallel import best_wall_time, scheduler_overhead


def test_best_wall_time_is_the_shortest_call():
    delays = iter([0.05, 0.01, 0.03])
    calls = []

    def task():
        delay = next(delays)
        calls.append(delay)
        time.sleep(delay)

    best = best_wall_time(task, repeats=3)
    assert calls == [0.05, 0.01, 0.03]
    assert 0.01 <= best < 0.03  # the 10 ms call, not the mean (30 ms) nor the longest


def test_best_wall_time_rejects_bad_input():
    with pytest.raises(TypeError, match="task must be callable"):
        best_wall_time(1.0)
    with pytest.raises(ValueError, match=r"repeats must be an integer in \[1, inf\]"):
        best_wall_time(lambda: None, repeats=0)


def test_scheduler_overhead_on_a_cluster():
    distributed = pytest.importorskip("distributed")
    with (
        distributed.LocalCluster(
            n_workers=1, threads_per_worker=1, processes=False, dashboard_address=None, silence_logs=40
        ) as cluster,
        distributed.Client(cluster) as client,
    ):
        start = time.perf_counter()
        per_task = scheduler_overhead(client, n_tasks=50)
        elapsed = time.perf_counter() - start
        assert 0 < per_task and math.isfinite(per_task)
        assert 50 * per_task <= elapsed  # the time of the tasks, averaged: no more than the whole call
        with pytest.raises(ValueError, match="n_tasks"):
            scheduler_overhead(client, n_tasks=0)
    with pytest.raises(TypeError, match="client must be a dask.distributed.Client"):
        scheduler_overhead("tcp://scheduler:8786")
