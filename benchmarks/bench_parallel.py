"""Scaling of the sweeps over cores (``workers=``) and a Dask cluster (``client=``), same-run ratios.

Workload (issue: sweeps that outgrow one core): ``fs.analysis.stability_chart`` of 96 gains p
from 5e-4 to 0.02 x 1500 starts x0/f0 from 1.01 to 120, over 40000 samples. Timed with
``workers=1``, ``workers=2`` and on a ``LocalCluster`` of 2 worker processes (1 thread each);
every result is checked bit-identical to ``workers=1``. Also: the cost of one chunk and the
scheduler's overhead per task, for an estimate of larger clusters.

Run:  python benchmarks/bench_parallel.py [--quick] [--output benchmarks/RESULTS_parallel.md]
Not part of the test suite.
"""

from __future__ import annotations

import argparse
import os
import pathlib
import time

import numpy as np
from _timing import LINES, emit, timed  # noqa: E402 (run as a script from benchmarks/)

import fricsym as fs


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true")
    parser.add_argument("--output", default=None)
    args = parser.parse_args(argv)
    n_p, n_x, n_samples, repeat = (24, 500, 20000, 1) if args.quick else (96, 1500, 40000, 2)
    p = np.geomspace(5e-4, 0.02, n_p)
    x0 = np.linspace(1.01, 120.0, n_x)

    def chart(**where):
        return fs.analysis.stability_chart(p, x0, n_samples=n_samples, engine="numba", **where).outcome

    chart(workers=1)  # compile and warm outside the timing
    emit("# Sweeps on several cores and on a Dask cluster")
    emit()
    emit(
        f"{os.cpu_count()} cores; load average {os.getloadavg()[0]:.1f} at start. stability_chart of {n_p} gains "
        f"(5e-4 to 0.02) x {n_x} starts (1.01 to 120 f0), {n_samples} samples, numba engine; best of {repeat}."
    )
    emit()
    t1, serial = timed(lambda: chart(workers=1), repeat)
    t2, threads = timed(lambda: chart(workers=2), repeat)
    from distributed import Client, LocalCluster

    with (
        LocalCluster(
            n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None, silence_logs=40
        ) as cluster,
        Client(cluster) as client,
    ):
        chart(client=client)  # workers load fricsym and numba's cache once
        td, dask = timed(lambda: chart(client=client), repeat)
        start = time.perf_counter()
        client.gather(client.map(abs, range(400), pure=False))
        overhead = (time.perf_counter() - start) / 400
    n_chunks = len(fs.parallel.chunk_slices(n_p, fs.parallel.row_chunk(n_p, n_x)))
    emit("| run | time [s] | speed-up vs workers=1 | bit-identical |")
    emit("|---|---:|---:|---|")
    emit(f"| workers=1 | {t1:.3g} | 1 | — |")
    emit(
        f"| workers=2 (processes forked from this one) | {t2:.3g} | {t1 / t2:.2f} | {np.array_equal(serial, threads)} |"
    )
    emit(f"| client= LocalCluster, 2 processes | {td:.3g} | {t1 / td:.2f} | {np.array_equal(serial, dask)} |")
    emit()
    per_chunk = t1 / n_chunks
    emit(
        f"{n_chunks} chunks: {per_chunk * 1e3:.0f} ms per chunk on one core; the scheduler costs "
        f"{overhead * 1e3:.2f} ms per task. On 64 cores the same chart would take about "
        f"{n_chunks * per_chunk / 64 + n_chunks * overhead:.3g} s (compute / 64 + one scheduling cost per "
        f"chunk), and the 1e12-sample-step atlas of the issue about "
        f"{1e12 / (n_p * n_x * n_samples / n_chunks) * (per_chunk / 64 + overhead) / 3600:.2g} h "
        "(nominal steps: an upper bound, decided runs cost nothing)."
    )
    if args.output:
        pathlib.Path(args.output).write_text("\n".join(LINES) + "\n", encoding="utf-8")


if __name__ == "__main__":
    main()
