"""Throughput of the loop variants (stiction, integral action, latency, quantiser) on the numba
engine, as ratios against the plain model measured in the same run.

The target (issue "beyond the thesis"): every variant runs at no less than half the plain
model's throughput. Throughput is counted in *active* sample-steps per second (the periods
before each run stops or diverges), since the variants change when runs are decided; the
workload keeps every run active for most of its samples: p = 0.1, x0 from 1.05 f0 to
30 f0 at rest, 2000 samples, divergence factor 1e300 (runs above the critical position
grow without being cut off). Each timing is the best of a few repeats; the numpy engine
is shown for orientation.

Run:  python benchmarks/bench_variants.py [--quick] [--output benchmarks/RESULTS_variants.md]
Not part of the test suite.
"""

from __future__ import annotations

import argparse
import math

import numpy as np
from _timing import LINES, emit, timed  # noqa: E402 (run as a script from benchmarks/)

from fricsym.simulation import SampledOscillator
from fricsym.simulation.batch import simulate_batch


def active_steps(result, n_samples):
    last = np.minimum(np.minimum(result.stop_index, result.diverge_index), n_samples)
    return int(np.sum(last))


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="smaller workload, fewer repeats")
    parser.add_argument("--output", default=None, help="write the report to this file (its own: RESULTS_variants.md)")
    args = parser.parse_args(argv)
    repeat = 2 if args.quick else 5
    n_samples = 2000
    t_s = 0.01
    plain = SampledOscillator.from_dimensionless(0.1, 0.001, t_s)  # f0 = 0.01
    x0 = np.linspace(1.05, 30.0, 2000 if args.quick else 10_000) * plain.f0
    pid = plain.with_(k_d=0.1 * plain.m / t_s)
    cases = [
        ("plain (the thesis' model, Eq. 2.22)", plain),
        ("stiction f_S = 1.5 f_C", plain.with_(f_S=1.5 * plain.f_C)),
        ("latency tau = 0.4 t_s", plain.with_(latency=0.4 * t_s)),
        ("quantum Delta = f0/3", plain.with_(quantum=plain.f0 / 3)),
        ("PD (d = 0.1), the reference of the PID case", pid),
        ("PID (d = 0.1, p_i = 0.01)", pid.with_(k_i=0.01 * plain.m / t_s**3)),
        (
            "all four (f_S = 1.5 f_C, PID, tau = 0.4 t_s, Delta = f0/3)",
            pid.with_(f_S=1.5 * plain.f_C, k_i=0.01 * plain.m / t_s**3, latency=0.4 * t_s, quantum=plain.f0 / 3),
        ),
    ]
    for _, sys in cases:  # compile and load outside the timings
        simulate_batch(sys, x0[:2], n_samples=3, engine="numba")
    emit("# Loop variants on the numba engine (`python benchmarks/bench_variants.py`)")
    emit()
    emit(
        f"workload: {x0.size} runs, x0 from 1.05 f0 to 30 f0, {n_samples} samples, divergence factor 1e300; "
        f"best of {repeat} interleaved repeats"
    )
    emit()
    best = [math.inf] * len(cases)
    steps = [0] * len(cases)
    for _ in range(repeat):  # interleaved: a load change on the shared machine hits every case alike
        for i, (_, sys) in enumerate(cases):
            seconds, result = timed(
                lambda sys=sys: simulate_batch(sys, x0, n_samples=n_samples, divergence_factor=1e300, engine="numba"), 1
            )
            best[i] = min(best[i], seconds)
            steps[i] = active_steps(result, n_samples)
    emit("| model | numba [active steps/s] | ratio to plain | numpy [active steps/s] |")
    emit("|---|---:|---:|---:|")
    few = x0[::20]
    for i, (label, sys) in enumerate(cases):
        rate = steps[i] / best[i]
        np_seconds, np_result = timed(
            lambda sys=sys: simulate_batch(sys, few, n_samples=n_samples, divergence_factor=1e300, engine="numpy"), 1
        )
        np_rate = active_steps(np_result, n_samples) / np_seconds
        emit(f"| {label} | {rate:.3g} | {rate / (steps[0] / best[0]):.2f} | {np_rate:.3g} |")
    if args.output:
        with open(args.output, "w", encoding="utf-8") as out:
            out.write("\n".join(LINES) + "\n")


if __name__ == "__main__":
    main()
