"""Half-cycle jumps against step-by-step loops, as ratios measured in one run.

Baseline: a plain C loop of the exact map (b = k = 0, no delay), compiled here with the
system C compiler (``cc -O2``) and called through ctypes, one run after the other; per
period the held force f = -k_p x, the parabola, the velocity zero t* = -v/c inside the
period, then a stick (|f| <= f_C within the engines' tolerance) or a reversal; a run ends
when it rests for good or leaves the divergence bound — as the engines end theirs. It
returns what ``simulate_batch`` returns: final x, v, the integral I = t_s sum x_j of
``BatchResult.integral``, the stop and divergence indices (checked equal below). Compared
with it, per workload:
``simulate_batch(engine="numba", jumps=False)`` (the step-by-step engine) and
``jumps=True`` (the default: whole sliding stretches in closed form for the runs with
enough samples per half cycle, steps otherwise). Each timing is the best of a few rounds
(of up to 40 where a round is short: about 0.5 s of C loop), the simulators taking turns
within a round; the machine is shared and noisy, so only same-run ratios are quoted.

Workloads (issue: performance beyond a step-by-step loop):
* ``disk at 1 kHz``: the thesis' disk (Table 2.3, tau_C = 1.48 mNm) sampled at 1 kHz,
  p = 3.59e-4, 2e4 starts from 1.05 f0 to 120 f0 (x0_crit ~ 134 f0), 30000 samples;
* ``disk at 100 Hz``: p = 0.0359, 2e4 starts from 1.05 f0 to 13.4 f0, 3000 samples;
* ``p = 0.1``: 2e4 starts from 1.05 f0 to 8.15 f0, 600 samples.
Then the boundary search (``fs.analysis.critical_initial_position_over_f0``) for 100 gains
and a 500 x 500 basin (``fs.analysis.basin_of_attraction``), each with the runs advanced in
slices by ``advance_periods`` (the analysis before), by one compiled call until decided
stepping every period (``jumps=False``), and by that call with jumps (the default; the sliced
loop through ``fricsym.analysis.stepping.evolve(..., loop="slices")``);
and the cost per run against p from 1e-6 to 3 at a fixed number of half cycles (a figure).

Run:  python benchmarks/bench_jumps.py [--quick] [--output benchmarks/RESULTS_jumps.md] [--figure FILE]
Not part of the test suite.
"""

from __future__ import annotations

import argparse
import ctypes
import functools
import math
import os
import pathlib
import platform
import subprocess
import tempfile
from sys import modules as loaded_modules

import numpy as np
from _timing import LINES, emit, timed  # noqa: E402 (run as a script from benchmarks/)

import fricsym as fs

C_SOURCE = r"""
#include <math.h>
#include <stdint.h>
/* the engines' stick test: |f| <= f_C within STICK_RTOL (exact ties stick) */
static int sticks(double f, double f_C) { return fabs(f) <= f_C + 1e-12 * (f_C + fabs(f)); }
void run(int64_t n, const double *x0, const double *v0, int64_t n_samples, double k_p, double m,
         double f_C, double t_s, const double *bound, double *x_out, double *v_out, double *integral_out,
         int64_t *stop_out, int64_t *diverge_out, int64_t not_reached)
{
    const double half = 0.5 * t_s * t_s, omega = sqrt(k_p / m);
    for (int64_t i = 0; i < n; ++i) {
        double x = x0[i], v = v0[i], integral = 0.0;  /* I_j = t_s sum_{i<=j} x_i, as BatchResult.integral */
        int64_t stop = not_reached, diverge = not_reached;
        for (int64_t j = 0; j <= n_samples; ++j) {
            const double f = -k_p * x;
            integral = integral + t_s * x;
            if (v == 0.0 && sticks(f, f_C)) { stop = j; break; }
            if (j == n_samples) break;
            const double s = v > 0.0 ? 1.0 : (v < 0.0 ? -1.0 : (f > 0.0 ? 1.0 : -1.0));
            const double c = (f - s * f_C) / m, v_new = v + c * t_s;
            if (v != 0.0 && v_new * s <= 0.0) {
                const double t_zero = -v / c;
                x = x + v * t_zero + c * 0.5 * t_zero * t_zero;
                if (sticks(f, f_C)) { v = 0.0; }
                else {
                    const double c_back = (f - copysign(f_C, f)) / m, rest = t_s - t_zero;
                    x = x + c_back * 0.5 * rest * rest;
                    v = c_back * rest;
                }
            } else { x = x + v * t_s + c * half; v = v_new; }
            if (!(fabs(x) <= bound[i] && fabs(v) / omega <= bound[i])) {
                diverge = j + 1; integral = integral + t_s * x; break;
            }
        }
        x_out[i] = x; v_out[i] = v; integral_out[i] = integral; stop_out[i] = stop; diverge_out[i] = diverge;
    }
}
"""


def c_loop():
    """Compile the C baseline once (a temporary folder) and return a caller."""
    folder = pathlib.Path(tempfile.mkdtemp(prefix="fricsym-bench-"))
    source = folder / "loop.c"
    source.write_text(C_SOURCE)
    library = folder / "loop.so"
    subprocess.run(["cc", "-O2", "-shared", "-fPIC", "-o", str(library), str(source), "-lm"], check=True)
    lib = ctypes.CDLL(str(library))
    double_p = np.ctypeslib.ndpointer(dtype=np.float64, flags="C_CONTIGUOUS")
    int_p = np.ctypeslib.ndpointer(dtype=np.int64, flags="C_CONTIGUOUS")
    lib.run.argtypes = [
        ctypes.c_int64,
        double_p,
        double_p,
        ctypes.c_int64,
        ctypes.c_double,
        ctypes.c_double,
        ctypes.c_double,
        ctypes.c_double,
        double_p,
        double_p,
        double_p,
        double_p,
        int_p,
        int_p,
        ctypes.c_int64,
    ]
    lib.run.restype = None
    compiler = subprocess.run(["cc", "--version"], capture_output=True, text=True).stdout.splitlines()[0]

    def simulate_c(sys, x0, n_samples, divergence_factor=fs.simulation.DIVERGENCE_FACTOR):
        x0 = np.ascontiguousarray(x0, dtype=float)
        v0 = np.zeros_like(x0)
        bound = divergence_factor * np.maximum(np.abs(x0), sys.f0)
        out = (
            np.empty_like(x0),
            np.empty_like(x0),
            np.empty_like(x0),
            np.empty(x0.shape, np.int64),
            np.empty(x0.shape, np.int64),
        )
        lib.run(x0.shape[0], x0, v0, n_samples, sys.k_p, sys.m, sys.f_C, sys.t_s, bound, *out, fs.NOT_REACHED)
        return out

    return simulate_c, compiler


def disk(t_s):
    base = fs.parameters.disk_model(tau_C=1.48e-3, delay=0)
    return fs.SampledOscillator(base.m, base.f_C, base.k_p, t_s)


def workload(name, sys, x0, n_samples, simulate_c, repeat):
    def engine(jumps):
        return lambda: fs.simulate_batch(sys, x0, n_samples=n_samples, engine="numba", jumps=jumps)

    engine(True)(), engine(False)()  # compile outside the timing
    t_once, _ = timed(lambda: simulate_c(sys, x0, n_samples))
    rounds = max(repeat, min(40, int(0.5 / t_once)))  # a short workload takes more rounds: its best escapes the load
    t_c = t_step = t_jump = math.inf
    for _ in range(rounds):  # in turns: load from other processes hits all three alike
        t, ref = timed(lambda: simulate_c(sys, x0, n_samples))
        t_c = min(t_c, t)
        t, stepped = timed(engine(False))
        t_step = min(t_step, t)
        t, jumped = timed(engine(True))
        t_jump = min(t_jump, t)
    same_flags = np.array_equal(stepped.stop_index, jumped.stop_index) and np.array_equal(
        stepped.diverge_index, jumped.diverge_index
    )
    scale = np.maximum(np.abs(stepped.x), sys.f0)
    state_diff = float(np.max(np.abs(stepped.x - jumped.x) / scale))
    c_flags = np.array_equal(ref[3], stepped.stop_index) and np.array_equal(ref[4], stepped.diverge_index)
    c_integral = float(
        np.max(np.abs(ref[2] - stepped.integral) / np.maximum(np.abs(stepped.integral), sys.t_s * sys.f0))
    )
    emit(
        f"### {name}: p = {sys.p:.3g}, {x0.size} starts from {x0.min() / sys.f0:.3g} f0 to "
        f"{x0.max() / sys.f0:.3g} f0, {n_samples} samples (half cycle ~ {math.pi / math.sqrt(sys.p):.0f} samples)"
    )
    emit()
    emit("| simulator | time [s] | vs C loop (higher = faster) |")
    emit("|---|---:|---:|")
    emit(f"| plain C loop (cc -O2, ends runs at rest) | {t_c:.4g} | 1 |")
    emit(f"| simulate_batch numba, step by step (jumps=False) | {t_step:.4g} | {t_c / t_step:.3g} |")
    emit(f"| simulate_batch numba, half-cycle jumps (jumps=True) | {t_jump:.4g} | {t_c / t_jump:.3g} |")
    emit()
    emit(
        f"Jumps vs steps: identical stop and divergence indices: {same_flags}; max |x difference|/max(|x|, f0) = "
        f"{state_diff:.2g}. C loop vs steps: identical indices: {c_flags}, max relative integral difference "
        f"{c_integral:.2g}. Jumps vs steps speed-up: "
        f"{t_step / t_jump:.3g}x."
    )
    emit()
    return t_c / t_jump


def cost_against_p(repeat, quick):
    """Time per run against p at a fixed number of half cycles (steps: O(samples); jumps: O(half cycles))."""
    half_cycles = 20
    p_values = np.logspace(-6, math.log10(3.0), 8 if quick else 14)
    rows = []
    for p in p_values:
        sys = fs.SampledOscillator(1.0, 1e-3 * p, p, 1.0)  # t_s = 1, m = 1: k_p = p, f0 = 1e-3
        n = int(math.ceil(half_cycles * math.pi / math.sqrt(p)))
        x0 = np.linspace(0.5, 0.9, 50 if quick else 200) * fs.formulas.critical_initial_position(p, sys.psi)
        fs.simulate_batch(sys, x0[:2], n_samples=n, engine="numba", jumps=True)
        t_step, _ = timed(
            lambda sys=sys, x0=x0, n=n: fs.simulate_batch(sys, x0, n_samples=n, engine="numba", jumps=False), repeat
        )
        t_jump, _ = timed(
            lambda sys=sys, x0=x0, n=n: fs.simulate_batch(sys, x0, n_samples=n, engine="numba", jumps=True), repeat
        )
        rows.append((p, n, t_step / x0.size, t_jump / x0.size))
    return rows


def analysis_workloads(repeat, quick):
    """The boundary search over many gains and a basin of attraction with each way of advancing the runs."""
    from fricsym.analysis import stepping

    modes = (
        ("slices", "numba `advance_periods` in slices of `check_every` samples (before)"),
        ("steps", "numba, one compiled call until decided, step by step"),
        ("jumps", "numba, one compiled call until decided, half-cycle jumps (default)"),
    )
    n_p = 10 if quick else 100
    p_values = np.geomspace(3.59e-4, 0.03, n_p)  # the disk at 1 kHz ... the end of the jumps' range
    sys = disk(1e-3)
    n_grid = 60 if quick else 500
    top = 130.0 * sys.f0  # about x0_crit
    x0 = np.linspace(-top, top, n_grid)
    v0 = np.linspace(-top, top, n_grid) * sys.omega_loop
    jobs = (
        (
            f"boundary search: critical_initial_position_over_f0 for {n_p} gains p = {p_values[0]:.3g} ... "
            f"{p_values[-1]:.3g} (rtol 1e-6)",
            lambda jumps: fs.analysis.critical_initial_position_over_f0(p_values, engine="numba", jumps=jumps),
            lambda a, b: f"max relative difference of x0_crit {float(np.max(np.abs(a - b) / np.abs(b))):.2g}",
        ),
        (
            f"basin of attraction: {n_grid} x {n_grid} starts (x0, v0) of the disk at 1 kHz (p = {sys.p:.3g}), "
            f"|x0|, |v0|/omega <= {top / sys.f0:.0f} f0",
            lambda jumps: fs.analysis.basin_of_attraction(sys, x0, v0, engine="numba", jumps=jumps).outcome,
            lambda a, b: f"cells decided differently {int(np.count_nonzero(a != b))} of {a.size}",
        ),
    )
    evolve = stepping.evolve
    sliced = functools.partial(evolve, loop="slices")
    callers = [
        m
        for name, m in loaded_modules.items()  # the analysis modules that call evolve
        if name.startswith("fricsym.analysis") and m is not stepping and getattr(m, "evolve", None) is evolve
    ]

    def run(job, mode):  # the sliced loop: the callers' evolve bound to loop="slices" for this call
        if mode != "slices":
            return job(mode == "jumps")
        for module in callers:
            module.evolve = sliced
        try:
            return job(False)
        finally:
            for module in callers:
                module.evolve = evolve

    for title, job, compare in jobs:
        for mode, _ in modes:  # compile (or load) every kernel outside the timing
            run(job, mode)
        best, results = {}, {}
        for _ in range(repeat):
            for mode, _ in modes:
                t, results[mode] = timed(lambda job=job, mode=mode: run(job, mode))
                best[mode] = min(best.get(mode, math.inf), t)
        emit(f"### {title}")
        emit()
        emit("| runs advanced by | time [s] | vs step by step (higher = faster) |")
        emit("|---|---:|---:|")
        for mode, label in modes:
            emit(f"| {label} | {best[mode]:.4g} | {best['steps'] / best[mode]:.3g} |")
        emit()
        emit(
            f"Slices vs steps: {compare(results['slices'], results['steps'])}; jumps vs steps: "
            f"{compare(results['jumps'], results['steps'])}. Jumps vs slices speed-up: "
            f"{best['slices'] / best['jumps']:.3g}x."
        )
        emit()


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true")
    parser.add_argument("--output", default=None)
    parser.add_argument("--figure", default="benchmarks/jumps_cost_vs_p.png")
    args = parser.parse_args(argv)
    repeat = 3 if args.quick else 5
    simulate_c, compiler = c_loop()
    emit("# Half-cycle jumps: benchmark")
    emit()
    emit(
        f"CPU: {platform.processor() or platform.machine()}; {os.cpu_count()} cores; load average "
        f"{os.getloadavg()[0]:.1f} at start. {compiler}. Ratios are between timings of this one run."
    )
    emit()
    n_runs = 2000 if args.quick else 20000
    sys = disk(1e-3)
    workload(
        "disk at 1 kHz",
        sys,
        np.linspace(1.05, 120.0, n_runs) * sys.f0,
        3000 if args.quick else 30000,
        simulate_c,
        repeat,
    )
    sys = disk(1e-2)
    workload("disk at 100 Hz", sys, np.linspace(1.05, 13.4, n_runs) * sys.f0, 3000, simulate_c, repeat)
    sys = fs.SampledOscillator(1.0, 10.0, 1000.0, 0.01)
    workload("p = 0.1", sys, np.linspace(1.05, 8.15, n_runs) * sys.f0, 600, simulate_c, repeat)

    analysis_workloads(2 if args.quick else 3, args.quick)
    rows = cost_against_p(repeat, args.quick)
    emit("### Cost per run against p, 20 half cycles (0.5-0.9 of the critical position)")
    emit()
    emit("| p | samples | steps [µs/run] | jumps [µs/run] | steps / jumps |")
    emit("|---:|---:|---:|---:|---:|")
    for p, n, t_step, t_jump in rows:
        emit(f"| {p:.3g} | {n} | {t_step * 1e6:.3g} | {t_jump * 1e6:.3g} | {t_step / t_jump:.3g} |")
    emit()
    try:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt

        fig, ax = plt.subplots(figsize=(5.5, 3.6), dpi=100)
        p = [r[0] for r in rows]
        ax.loglog(p, [r[2] * 1e6 for r in rows], "o-", label="step by step")
        ax.loglog(p, [r[3] * 1e6 for r in rows], "s-", label="half-cycle jumps")
        ax.set_xlabel("p = k_p t_s^2 / m")
        ax.set_ylabel("time per run [µs] (20 half cycles)")
        ax.set_title("Cost of a run: O(samples) vs O(half cycles)")
        ax.grid(True, which="both", alpha=0.3)
        ax.legend()
        fig.tight_layout()
        fig.savefig(args.figure)
        emit(f"Figure: `{args.figure}`.")
    except ImportError:
        pass
    if args.output:
        pathlib.Path(args.output).write_text("\n".join(LINES) + "\n", encoding="utf-8")


if __name__ == "__main__":
    main()
