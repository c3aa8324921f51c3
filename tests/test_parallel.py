"""workers= and client=: the same bits in one thread, in several, and on a real Dask cluster."""

import os
import signal
import time

import numpy as np
import pytest

import fricsym as fs
from fricsym.parallel import chunk_slices, resolve_workers, run_chunks, simulate_chunk

SYSTEM = fs.SampledOscillator(1.0, 10.0, 1000.0, 0.01)  # p = 0.1, f0 = 0.01
X0 = np.linspace(1.05, 12.0, 4000) * SYSTEM.f0


def _chunks(size):
    return [(SYSTEM, X0[s], 0.0, 2000, "numpy") for s in chunk_slices(X0.size, size)]


def _sweep(size, **where):
    chunks = _chunks(size)
    out = {k: np.empty(X0.size, dtype=d) for k, d in (("stop", np.int64), ("div", np.int64), ("x", float))}
    slices = chunk_slices(X0.size, size)

    def store(index, result):
        s = slices[index]
        out["stop"][s], out["div"][s], out["x"][s] = result[0], result[1], result[2]

    run_chunks(simulate_chunk, chunks, store, **where)
    return out


def _same(a, b):
    return all(np.array_equal(a[k], b[k]) for k in a)


def test_resolve_workers_follows_the_scipy_convention():
    assert resolve_workers(1) == 1 and resolve_workers(3) == 3
    assert resolve_workers(-1) == len(os.sched_getaffinity(0))
    for bad in (0, -2):
        with pytest.raises(ValueError, match="workers"):
            resolve_workers(bad)
    for bad in (2.0, "2", True, None):
        with pytest.raises(TypeError, match="workers"):
            resolve_workers(bad)


def test_chunks_cover_every_run_once():
    slices = chunk_slices(10, 3)
    assert [(s.start, s.stop) for s in slices] == [(0, 3), (3, 6), (6, 9), (9, 10)]
    assert chunk_slices(0, 5) == []


def test_threads_give_the_bits_of_one_thread():
    serial = _sweep(500)
    assert _same(serial, _sweep(500, workers=2))
    assert _same(serial, _sweep(300, workers=-1))
    whole = fs.simulate_batch(SYSTEM, X0, n_samples=2000, engine="numpy")
    assert np.array_equal(serial["stop"], whole.stop_index) and np.array_equal(serial["x"], whole.x)


def test_client_and_workers_are_exclusive_and_checked():
    with pytest.raises(TypeError, match="client"):
        _sweep(500, client="tcp://localhost:8786")
    with pytest.raises(ValueError, match="either workers"):
        _sweep(500, workers=2, client=object())


@pytest.fixture(scope="module")
def cluster_client():
    distributed = pytest.importorskip("distributed")
    with (
        distributed.LocalCluster(
            n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None, silence_logs=40
        ) as cluster,
        distributed.Client(cluster) as client,
    ):
        yield client


def test_a_dask_cluster_gives_the_bits_of_one_process(cluster_client):
    assert len(cluster_client.scheduler_info()["workers"]) == 2
    assert _same(_sweep(500), _sweep(500, client=cluster_client))


def test_a_killed_worker_does_not_change_the_result(cluster_client):
    serial = _sweep(200)
    pids = cluster_client.run(os.getpid)  # worker address -> process id
    victim = sorted(pids.values())[0]

    killed = False

    def store_and_kill(index, result):
        nonlocal killed
        if not killed:
            os.kill(victim, signal.SIGKILL)  # while the other chunks are queued or running
            killed = True

    chunks = _chunks(200)
    slices = chunk_slices(X0.size, 200)
    out = {k: np.empty(X0.size, dtype=d) for k, d in (("stop", np.int64), ("div", np.int64), ("x", float))}

    def store(index, result):
        store_and_kill(index, result)
        s = slices[index]
        out["stop"][s], out["div"][s], out["x"][s] = result[0], result[1], result[2]

    run_chunks(simulate_chunk, chunks, store, client=cluster_client)
    assert _same(serial, out)
    deadline = time.monotonic() + 30  # the nanny restarts the killed worker
    while len(cluster_client.scheduler_info()["workers"]) < 2 and time.monotonic() < deadline:
        time.sleep(0.2)
    assert victim not in cluster_client.run(os.getpid).values()


# --------------------------------------------------------------------------- the sweeps of fs.analysis
P_GRID = np.geomspace(5e-3, 0.5, 20)
X_GRID = np.linspace(1.01, 30.0, 60)


def test_stability_chart_with_threads_and_a_cluster_is_bit_identical(cluster_client):
    serial = fs.analysis.stability_chart(P_GRID, X_GRID, n_samples=3000, engine="numpy")
    for where in (dict(workers=2), dict(workers=-1), dict(client=cluster_client)):
        chart = fs.analysis.stability_chart(P_GRID, X_GRID, n_samples=3000, engine="numpy", **where)
        assert np.array_equal(chart.outcome, serial.outcome), where
    assert (serial.outcome == 1).any() and (serial.outcome == -1).any()


def test_basin_and_boundary_sweep_with_threads_and_a_cluster_are_bit_identical(cluster_client):
    sys = fs.SampledOscillator(1.0, 10.0, 1000.0, 0.01)
    x0 = np.linspace(-12, 12, 40) * sys.f0
    v0 = np.linspace(-3, 3, 30) * sys.f0 * sys.omega_loop
    basin = fs.analysis.basin_of_attraction(sys, x0, v0, n_samples=2000, engine="numpy")
    for where in (dict(workers=2), dict(client=cluster_client)):
        other = fs.analysis.basin_of_attraction(sys, x0, v0, n_samples=2000, engine="numpy", **where)
        assert np.array_equal(basin.outcome, other.outcome), where
    p = np.geomspace(0.2, 2.0, 5)  # five chunks of one gain
    crit = fs.analysis.critical_initial_position_over_f0(p, rtol=1e-4)
    for where in (dict(workers=2), dict(client=cluster_client)):
        assert np.array_equal(crit, fs.analysis.critical_initial_position_over_f0(p, rtol=1e-4, **where)), where
    # the sweep is the single-system search, gain by gain
    one = fs.analysis.critical_initial_position(fs.SampledOscillator(1.0, 1.0, p[3], 1.0), rtol=1e-4)
    assert abs(one / (1.0 / p[3]) - crit[3]) <= 1e-4 * crit[3]


def test_design_sweep_with_threads_is_bit_identical():
    kwargs = dict(J=431e-7, tau_C=1.48e-3, t_s=0.01, k_p=[8e-3, 1.5e-2, 3e-2], step=0.3, rtol=1e-4)
    serial, threads = fs.design(**kwargs), fs.design(workers=2, **kwargs)
    for name in ("largest_step", "settling_time", "final_error", "settled"):
        assert np.array_equal(getattr(serial, name), getattr(threads, name), equal_nan=name != "settled"), name


def test_a_sweep_holds_one_chunk_at_a_time_not_every_run(monkeypatch):
    """Memory is O(chunk): eight times the runs raise the peak only by the 1-byte outcomes."""
    import tracemalloc

    import fricsym.parallel

    monkeypatch.setattr(fricsym.parallel, "CHUNK_RUNS", 2000)
    x0 = np.linspace(1.01, 30.0, 250)

    def peak(n_gains):
        p = np.geomspace(0.01, 1.0, n_gains)
        tracemalloc.start()
        chart = fs.analysis.stability_chart(p, x0, n_samples=30, engine="numpy")
        _, top = tracemalloc.get_traced_memory()
        tracemalloc.stop()
        assert chart.outcome.shape == (n_gains, x0.size)
        return top

    small, large = peak(160), peak(1280)  # 4e4 and 3.2e5 runs, chunks of 2000
    # measured 1.5 bytes per extra run: the 1-byte outcome plus a few floats per gain (escape data);
    # holding every run's state would take 64 bytes per run
    assert large - small < 3.0 * (1280 - 160) * x0.size
    assert large < 1280 * x0.size * 8  # less than one float per run: the states are never all held
