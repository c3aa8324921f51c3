"""Throughput of tracking a ramp with friction compensation on the numba engine, as ratios against the
plain loop measured in the same run.

The target (issue "tracking a moving target"): ramps and compensation run at no less than half the
plain loop's speed. Throughput is counted in *active* sample-steps per second (the periods before
a run stops or diverges; a ramp never rests, a regulation run stops), i.e. the inverse of the cost
per sample. The plain loop is timed with ``jumps=False`` (every period stepped, as a ramp must be)
and, for orientation, with its half-cycle jumps. Workload: the PD loop p = 0.1, d = 0.1 with
stiction f_S = 1.5 f_C, x0 from 1.05 f0 to 30 f0 at rest, 2000 samples; the ramps r = V t at
V = 0.05 and 2 f0/t_s (stick-slip and smooth sliding). Each timing is the best of a few
interleaved repeats.

Run:  python benchmarks/bench_tracking.py [--quick] [--output benchmarks/RESULTS_tracking.md]
Not part of the test suite.
"""

from __future__ import annotations

import argparse
import math

import numpy as np
from _timing import LINES, emit, timed  # noqa: E402 (run as a script from benchmarks/)

from fricsym.simulation import Ramp, SampledOscillator
from fricsym.simulation.batch import simulate_batch


def active_steps(result, n_samples):
    last = np.minimum(np.minimum(result.stop_index, result.diverge_index), n_samples)
    return int(np.sum(last))


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="smaller workload, fewer repeats")
    parser.add_argument("--output", default=None, help="write the report to this file (its own: RESULTS_tracking.md)")
    args = parser.parse_args(argv)
    repeat = 2 if args.quick else 5
    n_samples = 2000
    t_s = 0.01
    base = SampledOscillator.from_dimensionless(0.1, 0.001, t_s, d=0.1)  # f0 = 0.01
    plain = base.with_(f_S=1.5 * base.f_C)
    x0 = np.linspace(1.05, 30.0, 2000 if args.quick else 10_000) * plain.f0
    slow, fast = Ramp(0.0, 0.05 * plain.f0 / t_s), Ramp(0.0, 2.0 * plain.f0 / t_s)
    compensated = plain.with_(compensation=0.5 * plain.f_C)
    cases = [
        ("plain regulation, every period stepped (jumps=False): the reference", plain, None, False),
        ("plain regulation with its half-cycle jumps (orientation)", plain, None, True),
        ("ramp V = 0.05 f0/t_s (stick-slip)", plain, slow, True),
        ("ramp V = 2 f0/t_s (smooth)", plain, fast, True),
        ("ramp V = 0.05 f0/t_s, compensation 0.5 f_C", compensated, slow, True),
        ("ramp V = 2 f0/t_s, compensation 0.5 f_C", compensated, fast, True),
        (
            "ramp V = 2 f0/t_s, compensation 0.5 f_C, differenced velocity",
            compensated.with_(velocity="difference"),
            fast,
            True,
        ),
    ]

    def run(sys, reference, jumps, starts):
        return simulate_batch(
            sys, starts, n_samples=n_samples, reference=reference, divergence_factor=1e300, engine="numba", jumps=jumps
        )

    for _, sys, reference, jumps in cases:  # compile and load outside the timings
        run(sys, reference, jumps, x0[:2])
    emit("# Tracking a ramp with compensation on the numba engine (`python benchmarks/bench_tracking.py`)")
    emit()
    emit(
        f"workload: {x0.size} runs, p = 0.1, d = 0.1, f_S = 1.5 f_C, x0 from 1.05 f0 to 30 f0, {n_samples} samples, "
        f"divergence factor 1e300; best of {repeat} interleaved repeats"
    )
    emit()
    best = [math.inf] * len(cases)
    steps = [0] * len(cases)
    for _ in range(repeat):  # interleaved: a load change on the shared machine hits every case alike
        for i, (_, sys, reference, jumps) in enumerate(cases):
            seconds, result = timed(lambda sys=sys, reference=reference, jumps=jumps: run(sys, reference, jumps, x0))
            best[i] = min(best[i], seconds)
            steps[i] = active_steps(result, n_samples)
    reference_rate = steps[0] / best[0]
    emit("| model | numba [active steps/s] | cost per sample [ns] | ratio to the stepped plain loop |")
    emit("|---|---:|---:|---:|")
    for i, (label, *_) in enumerate(cases):
        rate = steps[i] / best[i]
        emit(f"| {label} | {rate:.3g} | {1e9 / rate:.1f} | {rate / reference_rate:.2f} |")
    if args.output:
        with open(args.output, "w", encoding="utf-8") as out:
            out.write("\n".join(LINES) + "\n")


if __name__ == "__main__":
    main()
