"""The numpy engine with and without half-cycle jumps, as ratios measured in one run.

``simulate_batch(engine="numpy", jumps=False)`` steps every period for all runs at once (a
Python loop over samples); ``jumps=True`` (the default) skips each sliding stretch in
closed form (``numpy_engine.sliding_jump_array``, the generated kernels of
``fricsym.core._generated_jump`` over arrays), so the Python loop runs over a few
iterations per half cycle instead of one per sample. The numba engine's step-by-step
path is timed beside them as a reference. Each timing is the best of a few rounds, the
simulators taking turns; the machine is shared and noisy, so only same-run ratios are quoted.

Workloads: the thesis' disk (Table 2.3, tau_C = 1.48 mNm) sampled at 1 kHz (p = 3.59e-4,
166 samples per half cycle), 2000 starts from 1.05 f0 to 120 f0, 30000 samples; at 100 Hz
(p = 0.0359, 17 samples per half cycle), 2000 starts from 1.05 f0 to 13.4 f0, 3000
samples; and p = 0.1 (10 samples per half cycle), 2000 starts from 1.05 f0 to 8.15 f0, 600
samples. The numpy engine jumps from NUMPY_MIN_HALF_CYCLE_SAMPLES (8) samples per half
cycle on; the numba engine from MIN_HALF_CYCLE_SAMPLES (20).

Run:  python benchmarks/bench_numpy_jumps.py [--quick] [--output benchmarks/RESULTS_numpy_jumps.md]
Not part of the test suite.
"""

from __future__ import annotations

import argparse
import math
import os
import platform

import numpy as np
from _timing import LINES, emit, timed  # noqa: E402 (run as a script from benchmarks/)

import fricsym as fs
from fricsym.engines.numpy_engine import NUMPY_MIN_HALF_CYCLE_SAMPLES


def disk(t_s):
    base = fs.parameters.disk_model(tau_C=1.48e-3, delay=0)
    return fs.SampledOscillator(base.m, base.f_C, base.k_p, t_s)


def workload(name, sys, x0, n_samples, repeat):
    def run(engine, jumps):
        return lambda: fs.simulate_batch(sys, x0, n_samples=n_samples, engine=engine, jumps=jumps)

    simulators = {
        "numpy, step by step (jumps=False)": run("numpy", False),
        "numpy, half-cycle jumps (jumps=True)": run("numpy", True),
        "numba, step by step (jumps=False)": run("numba", False),
    }
    simulators["numba, step by step (jumps=False)"]()  # compile (or load) outside the timing
    best = dict.fromkeys(simulators, math.inf)
    results = {}
    for _ in range(repeat):
        for label, simulate in simulators.items():
            t, results[label] = timed(simulate)
            best[label] = min(best[label], t)
    base_label = "numpy, step by step (jumps=False)"
    stepped, jumped = results[base_label], results["numpy, half-cycle jumps (jumps=True)"]
    same = np.array_equal(stepped.stop_index, jumped.stop_index) and np.array_equal(
        stepped.diverge_index, jumped.diverge_index
    )
    state = float(np.max(np.abs(stepped.x - jumped.x) / np.maximum(np.abs(stepped.x), sys.f0)))
    emit(
        f"### {name}: p = {sys.p:.3g}, {x0.size} starts from {x0.min() / sys.f0:.3g} f0 to "
        f"{x0.max() / sys.f0:.3g} f0, {n_samples} samples (half cycle ~ {math.pi / math.sqrt(sys.p):.0f} samples)"
    )
    emit()
    emit("| simulate_batch | time [s] | vs numpy step by step (higher = faster) |")
    emit("|---|---:|---:|")
    for label, t in best.items():
        emit(f"| {label} | {t:.4g} | {best[base_label] / t:.3g} |")
    emit()
    jumps = math.pi / math.sqrt(sys.p) >= NUMPY_MIN_HALF_CYCLE_SAMPLES
    emit(
        f"numpy jumps vs numpy steps: identical stop and divergence indices: {same}; "
        f"max |x difference|/max(|x|, f0) = {state:.2g}. "
        + (
            "The runs jump."
            if jumps
            else f"Fewer than NUMPY_MIN_HALF_CYCLE_SAMPLES = {NUMPY_MIN_HALF_CYCLE_SAMPLES:.0f} samples per half "
            "cycle: both numpy rows step, by the same code; their ratio is the machine's noise."
        )
    )
    emit()


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true")
    parser.add_argument("--output", default=None)
    args = parser.parse_args(argv)
    repeat = 2 if args.quick else 5
    n_runs = 500 if args.quick else 2000
    emit("# The numpy engine's half-cycle jumps: benchmark")
    emit()
    emit(
        f"CPU: {platform.processor() or platform.machine()}; {os.cpu_count()} cores; load average "
        f"{os.getloadavg()[0]:.1f} at start. Ratios are between timings of this one run."
    )
    emit()
    sys = disk(1e-3)
    workload("disk at 1 kHz", sys, np.linspace(1.05, 120.0, n_runs) * sys.f0, 30000, repeat)
    sys = disk(1e-2)
    workload("disk at 100 Hz", sys, np.linspace(1.05, 13.4, n_runs) * sys.f0, 3000, repeat)
    sys = fs.SampledOscillator(1.0, 10.0, 1000.0, 0.01)
    workload("p = 0.1", sys, np.linspace(1.05, 8.15, n_runs) * sys.f0, 600, repeat)
    if args.output:
        with open(args.output, "w", encoding="utf-8") as out:
            out.write("\n".join(LINES) + "\n")


if __name__ == "__main__":
    main()
