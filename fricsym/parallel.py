"""Run a sweep's chunks on several cores (``workers=``) or on a Dask cluster (``client=``).

Every sweep of fricsym (stability charts, basins, the boundary search over many gains, the
design sweeps) splits its runs into chunks and hands them to :func:`run_chunks`, which
calls a *pure* task on each chunk and streams each result to the caller as it arrives:

* ``workers=1`` (default): in this process, one chunk after the other;
* ``workers=n`` (scipy's convention: an int >= 1, or -1 for every core this process may
  use): n worker processes forked from this one (on Linux; threads elsewhere), which inherit
  the loaded modules and compiled kernels and so start at once; results are bit-identical
  to ``workers=1`` because every run is computed by the same code on the same inputs,
  whichever process takes its chunk;
* ``client=`` a ``dask.distributed.Client``: the chunks are submitted as tasks, gathered
  as they complete and written into place by index, so the order of completion never
  changes the result. The tasks are pure functions of their arguments (no state, no side
  effects), so a task that is re-run — because the worker that held it died — gives the
  same bits, and Dask's rescheduling makes a sweep survive the loss of a worker.

Memory: a worker holds one chunk's inputs and outputs at a time; the caller keeps only
the per-run outcomes it asked for (``on_result`` writes them into its arrays).

Interruption (Ctrl-C): the pending chunks are cancelled (in-process: not started; on a
cluster: the futures are released, so the scheduler forgets them) and KeyboardInterrupt
propagates; chunks already running in threads finish their current chunk first. Nothing is
written anywhere: a sweep returns its result or nothing.
"""

from __future__ import annotations

import os
from collections.abc import Callable, Iterable
from concurrent.futures import FIRST_COMPLETED, Executor, Future, ThreadPoolExecutor, wait
from typing import TYPE_CHECKING, TypeVar

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ._validation import check_int

if TYPE_CHECKING:
    from dask.typing import Key
    from distributed import Client
    from distributed import Future as DaskFuture

    from .simulation import SampledOscillator

_Chunk = TypeVar("_Chunk")
_Result = TypeVar("_Result")

__all__ = ["resolve_workers", "chunk_slices", "row_chunk", "run_chunks", "simulate_chunk"]

CHUNK_RUNS = 1 << 17
"""Target number of runs of one chunk: a worker holds O(CHUNK_RUNS) states at a time."""

MIN_CHUNKS = 16
"""A sweep is split into at least this many chunks (when it has that many rows), so that
the chunks spread over the cores; the split never depends on ``workers`` or ``client``,
so every way of running it computes the same chunks and gives the same bits."""


def resolve_workers(workers: int) -> int:
    """The number of threads for ``workers`` (int >= 1, or -1 for all usable cores)."""
    if isinstance(workers, bool) or not isinstance(workers, int):
        raise TypeError(f"workers must be an int (>= 1, or -1 for all cores), got {workers!r}")
    if workers == -1:
        try:
            return len(os.sched_getaffinity(0))
        except AttributeError:  # not on Linux
            return os.cpu_count() or 1
    return check_int("workers", workers, 1)


def chunk_slices(n_runs: int, chunk_size: int) -> list[slice]:
    """Consecutive slices of at most ``chunk_size`` runs covering ``range(n_runs)``."""
    n_runs = check_int("n_runs", n_runs, 0)
    chunk_size = check_int("chunk_size", chunk_size, 1)
    return [slice(start, min(start + chunk_size, n_runs)) for start in range(0, n_runs, chunk_size)]


def row_chunk(n_rows: int, n_cols: int) -> int:
    """Rows per chunk of an (n_rows, n_cols) sweep: at least MIN_CHUNKS chunks, at most CHUNK_RUNS runs each."""
    by_count = -(-n_rows // MIN_CHUNKS)
    by_size = max(1, CHUNK_RUNS // max(n_cols, 1))
    return max(1, min(by_count, by_size))


def _pool(n: int) -> Executor:
    """n worker processes forked from this one (they inherit the loaded modules and compiled
    kernels, so they start at once); threads where fork does not exist. Processes measure
    better than threads: the sweeps' bookkeeping between compiled calls holds the GIL."""
    import multiprocessing
    from concurrent.futures import ProcessPoolExecutor

    if "fork" in multiprocessing.get_all_start_methods():
        return ProcessPoolExecutor(max_workers=n, mp_context=multiprocessing.get_context("fork"))
    return ThreadPoolExecutor(max_workers=n, thread_name_prefix="fricsym-sweep")


def _check_client(client: object) -> Client:
    try:
        from distributed import Client
    except ImportError:
        raise TypeError("client= needs dask.distributed (the 'dask' extra: pip install fricsym[dask])") from None
    if not isinstance(client, Client):
        raise TypeError(f"client must be a dask.distributed.Client, got {type(client).__name__}")
    return client


def run_chunks(
    task: Callable[[_Chunk], _Result],
    chunks: Iterable[_Chunk],
    on_result: Callable[[int, _Result], None],
    *,
    workers: int = 1,
    client: Client | None = None,
) -> None:
    """Call ``task(chunk)`` for every chunk and ``on_result(index, result)`` for each result.

    ``task`` must be a pure, picklable (module-level) function; ``on_result`` runs in the
    calling thread, one result at a time, in the order of completion (write by index).
    ``workers`` and ``client`` are exclusive ways to spread the chunks (see the module).
    """
    if client is not None:
        if workers != 1:
            raise ValueError("give either workers= (cores of this process) or client= (a Dask cluster), not both")
        return _run_dask(task, chunks, on_result, _check_client(client))
    n_threads = resolve_workers(workers)
    if n_threads == 1:
        for index, chunk in enumerate(chunks):
            on_result(index, task(chunk))
        return None
    with _pool(n_threads) as pool:
        pending: dict[Future[_Result], int] = {}
        try:
            # at most 2 chunks per thread in flight: inputs and outputs stay O(chunk)
            queue = iter(enumerate(chunks))
            for index, chunk in queue:
                pending[pool.submit(task, chunk)] = index
                if len(pending) >= 2 * n_threads:
                    break
            while pending:
                done, _ = wait(pending, return_when=FIRST_COMPLETED)
                for future in done:
                    on_result(pending.pop(future), future.result())
                for index, chunk in queue:
                    pending[pool.submit(task, chunk)] = index
                    if len(pending) >= 2 * n_threads:
                        break
        except BaseException:
            for future in pending:
                future.cancel()
            raise
    return None


def _run_dask(
    task: Callable[[_Chunk], _Result],
    chunks: Iterable[_Chunk],
    on_result: Callable[[int, _Result], None],
    client: Client,
) -> None:
    from dask.base import tokenize
    from distributed import as_completed

    # a window of tasks in flight (a few per worker thread): inputs are made as they are
    # needed and results are released once stored, so the client holds O(window) chunks
    n_threads = sum(w.get("nthreads", 1) for w in client.scheduler_info()["workers"].values()) or 1
    window = 4 * n_threads
    queue = enumerate(chunks)
    index_of: dict[Key, int] = {}
    live: dict[Key, DaskFuture] = {}
    futures = as_completed(with_results=True)

    def submit_next() -> bool:
        for index, chunk in queue:
            # a deterministic key per chunk: a task re-run after a worker died is the same task
            key = f"fricsym-chunk-{tokenize(task, chunk)}-{index}"
            future = client.submit(task, chunk, key=key, pure=True)
            index_of[future.key] = index
            live[future.key] = future
            futures.add(future)
            return True
        return False

    try:
        for _ in range(window):
            if not submit_next():
                break
        for future, result in futures:
            on_result(index_of.pop(future.key), result)
            live.pop(future.key).release()
            submit_next()
    except BaseException:
        client.cancel(list(live.values()))
        raise
    return None


def simulate_chunk(
    spec: tuple[SampledOscillator, ArrayLike, ArrayLike, int, str],
) -> tuple[NDArray[np.int64], NDArray[np.int64], NDArray[np.float64], NDArray[np.float64]]:
    """A pure sweep task: ``(system, x0, v0, n_samples, engine)`` -> per-run outcomes.

    Returns ``(stop_index, diverge_index, x, v)`` of ``simulate_batch`` on the chunk; the
    same inputs give the same bits in any process.
    """
    from .simulation import simulate_batch

    system, x0, v0, n_samples, engine = spec
    result = simulate_batch(system, x0, v0, n_samples=n_samples, engine=engine)
    return result.stop_index, result.diverge_index, result.x, result.v


def best_wall_time(task: Callable[[], object], *, repeats: int = 2) -> float:
    """The shortest wall time [s] of ``repeats`` calls of ``task()`` (``time.perf_counter``).

    The minimum, not the mean: other work on the machine only ever adds time, so the
    shortest run is the best estimate of the task's own cost. For comparing ``workers=``
    and ``client=`` on one sweep; the numbers depend on the machine and its load.

    Parameters
    ----------
    task : callable
        Called without arguments (e.g. ``functools.partial(stability_chart, p, x0, workers=2)``).
    repeats : int >= 1, optional
        Number of calls (default 2).
    """
    import time

    if not callable(task):
        raise TypeError(f"task must be callable (called without arguments), got {type(task).__name__}")
    repeats = check_int("repeats", repeats, 1)
    best = float("inf")
    for _ in range(repeats):
        start = time.perf_counter()
        task()
        best = min(best, time.perf_counter() - start)
    return best


def scheduler_overhead(client: Client, *, n_tasks: int = 200) -> float:
    """The wall time [s] per task of ``n_tasks`` trivial tasks on a Dask cluster: the scheduler's cost per chunk.

    Each task is ``abs(i)``, submitted with ``pure=False`` (so none is taken from a cache),
    and gathered; the time is what a chunk costs beyond its computation. With it and the
    time of one chunk, the wall time of a sweep on a larger cluster can be estimated.

    Parameters
    ----------
    client : dask.distributed.Client
        The cluster to measure.
    n_tasks : int >= 1, optional
        Number of tasks (default 200).
    """
    import time

    client = _check_client(client)
    n_tasks = check_int("n_tasks", n_tasks, 1)
    start = time.perf_counter()
    client.gather(client.map(abs, range(n_tasks), pure=False))
    return (time.perf_counter() - start) / n_tasks


__all__ += ["best_wall_time", "scheduler_overhead"]
