"""The analysis against a plain C bisection of the exact map and against a baseline revision, one run.

Baseline 1, *C bisection*: the exact map of the plain loop (b = k = 0, no delay; per period
the held force f = -k_p x, the parabola, the velocity zero inside the period, then a stick
|f| <= f_C within the engines' tolerance or a reversal), written in C here, compiled with the
system C compiler (``cc -O2``) at benchmark time and called through ctypes. A start fails
when its run does not rest within the analysis' default horizon (2 ln(1e12)/ln|lambda| + 64
samples) or leaves |x|, |v|/omega <= 1e3 max(x0, f0); the bisection starts from the bracket
+-25 % around the peak-map formula (``fs.formulas.critical_initial_position``) and halves it
until high - low <= rtol high (rtol = 1e-6), one run per step. It certifies nothing: it
assumes that the stopping set is an interval and that the bracket holds its end.

Baseline 2, *baseline*: the package at a git revision (default ``main``), unpacked into a
temporary folder and timed in its own process, as *current* (this tree) is.

Workloads (each timed warm, after a first call, best of a few calls):
* ``critical_initial_position(disk)``: the thesis' disk at 100 Hz (p = 0.0359);
* ``stopping_set(disk)``;
* ``fs.design`` over 20 gains (J = 431e-7 kg m^2, tau_C = 1.48e-3 N m, t_s = 0.01 s,
  k_p = 5 ... 50 mN m/rad): against the 20 C bisections (the boundaries only; design also
  runs one settling simulation per gain and the formulas);
* ``critical_initial_position_over_f0`` for 100 gains p in [0.02, 4]: against 100 C bisections;
* ``fs.design`` with slow integral action (the disk, PID with d = 0.1 and k_p at p = 0.0359),
  per gain, against the goal of 0.1 s per gain (no C baseline: a hunting cycle, not a boundary):
  stiction (tau_S = 1.5 tau_C) at k_i = 1e-3 and 1e-6 p_i,max (decided from one exact slip, the
  quasi-static cycle), Coulomb friction at 1e-3 and 1e-7 p_i,max (the quasi-static verdict
  "settling") and stiction at 0.05 p_i,max (an exact run of the hunting cycle).

Run:  python benchmarks/bench_analysis.py [--baseline REV] [--quick] [--output benchmarks/RESULTS_analysis.md]
Not part of the test suite.
"""

from __future__ import annotations

import argparse
import ctypes
import json
import os
import platform
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np
from _timing import LINES, ROOT, emit, extract_package, timed  # noqa: E402 (run as a script from benchmarks/)

C_SOURCE = r"""
#include <math.h>
#include <stdint.h>
static int sticks(double f, double f_C) { return fabs(f) <= f_C + 1e-12 * (f_C + fabs(f)); }
/* 1 if the run from rest at x0 rests for good within n_samples, 0 if not (diverged or undecided) */
static int stops(double x0, int64_t n_samples, double k_p, double m, double f_C, double t_s, double factor)
{
    const double half = 0.5 * t_s * t_s, omega = sqrt(k_p / m), f0 = f_C / k_p;
    const double bound = factor * (fabs(x0) > f0 ? fabs(x0) : f0);
    double x = x0, v = 0.0;
    for (int64_t j = 0; j <= n_samples; ++j) {
        const double f = -k_p * x;
        if (v == 0.0 && sticks(f, f_C)) return 1;
        if (j == n_samples) return 0;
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
        if (!(fabs(x) <= bound && fabs(v) / omega <= bound)) return 0;
    }
    return 0;
}
void bisect(int64_t n, const double *low, const double *high, const double *k_p, const int64_t *n_samples,
            double m, double f_C, double t_s, double rtol, double factor, double *out)
{
    for (int64_t i = 0; i < n; ++i) {
        double lo = low[i], hi = high[i];
        while (hi - lo > rtol * fabs(hi)) {
            const double mid = 0.5 * (lo + hi);
            if (stops(mid, n_samples[i], k_p[i], m, f_C, t_s, factor)) lo = mid; else hi = mid;
        }
        out[i] = 0.5 * (lo + hi);
    }
}
"""

CHILD = r"""
import json, sys, time
import numpy as np
import fricsym as fs
from fricsym import analysis as an

repeat = int(sys.argv[1])
disk = fs.parameters.disk_model(tau_C=1.48e-3)
gains = np.linspace(5e-3, 50e-3, 20)
p = np.linspace(0.02, 4.0, 100)
jobs = {
    "critical": lambda: an.critical_initial_position(disk),
    "stopping_set": lambda: an.stopping_set(disk).critical,
    "design": lambda: fs.design(J=431e-7, tau_C=1.48e-3, t_s=0.01, k_p=gains).largest_step.tolist(),
    "over_f0": lambda: an.critical_initial_position_over_f0(p).tolist(),
}
J, tau_C, t_s = 431e-7, 1.48e-3, 0.01
k_p, k_d = float(fs.parameters.proportional_gain(0.5)), 0.1 * J / t_s
p_i_max = float(fs.formulas.pid_integral_gain_limit(k_p * t_s**2 / J, 0.1)) * J / t_s**3
pid = dict(J=J, tau_C=tau_C, t_s=t_s, k_d=k_d)
slow = {
    "slow_stiction": (np.array([1e-3, 1e-6]), 1.5 * tau_C),
    "slow_coulomb": (np.array([1e-3, 1e-7]), None),
    "hunting_stiction": (np.array([0.05]), 1.5 * tau_C),
}
for name, (fraction, tau_S) in slow.items():
    def job(fraction=fraction, tau_S=tau_S):
        result = fs.design(k_p=np.full(fraction.size, k_p), k_i=fraction * p_i_max, tau_S=tau_S, **pid)
        return np.asarray(result.hunting_period, dtype=float).tolist()

    jobs[name] = job
out = {}
for name, job in jobs.items():
    try:
        value = job()  # first call: compiles or loads the kernels
    except (TypeError, ValueError, AttributeError):  # a baseline without this workload's arguments
        out[name] = None
        continue
    best = float("inf")
    for _ in range(repeat if name in ("critical", "stopping_set") else max(1, repeat // 2)):
        start = time.perf_counter()
        value = job()
        best = min(best, time.perf_counter() - start)
    if name in slow:
        best /= slow[name][0].size  # per gain
    out[name] = [best, value]
print(json.dumps(out))
"""


def c_bisection():
    """Compile the C bisection once (a temporary folder) and return (caller, compiler line)."""
    folder = Path(tempfile.mkdtemp(prefix="fricsym-bench-"))
    (folder / "bisect.c").write_text(C_SOURCE)
    library = folder / "bisect.so"
    subprocess.run(["cc", "-O2", "-shared", "-fPIC", "-o", str(library), str(folder / "bisect.c"), "-lm"], check=True)
    lib = ctypes.CDLL(str(library))
    dp = np.ctypeslib.ndpointer(dtype=np.float64, flags="C_CONTIGUOUS")
    ip = np.ctypeslib.ndpointer(dtype=np.int64, flags="C_CONTIGUOUS")
    lib.bisect.argtypes = [
        ctypes.c_int64,
        dp,
        dp,
        dp,
        ip,
        ctypes.c_double,
        ctypes.c_double,
        ctypes.c_double,
        ctypes.c_double,
        ctypes.c_double,
        dp,
    ]
    lib.bisect.restype = None
    compiler = subprocess.run(["cc", "--version"], capture_output=True, text=True).stdout.splitlines()[0]

    def bisect(m, f_C, t_s, k_p, rtol=1e-6):
        import fricsym as fs
        from fricsym.analysis.escape import default_horizon

        k_p = np.ascontiguousarray(np.atleast_1d(k_p), dtype=float)
        p, psi = k_p * t_s**2 / m, f_C * t_s**2 / m
        guess = np.asarray(fs.formulas.critical_initial_position(p, psi), dtype=float)
        horizon = np.ascontiguousarray(default_horizon(np.sqrt(1.0 + p / 2.0)), dtype=np.int64)
        out = np.empty_like(k_p)
        lib.bisect(
            k_p.size,
            np.ascontiguousarray(0.75 * guess),
            np.ascontiguousarray(1.25 * guess),
            k_p,
            horizon,
            m,
            f_C,
            t_s,
            rtol,
            fs.simulation.DIVERGENCE_FACTOR,
            out,
        )
        return out

    return bisect, compiler


def child(tree: Path, repeat: int) -> dict:
    env = {k: v for k, v in os.environ.items() if k != "PYTHONPATH"}
    env["PYTHONPATH"] = str(tree)
    run = subprocess.run(
        [sys.executable, "-c", CHILD, str(repeat)], check=True, capture_output=True, text=True, env=env, cwd=tree
    )
    return json.loads(run.stdout.strip().splitlines()[-1])


def _emit_header(columns, with_baseline, baseline_columns):
    """A Markdown table's header and rule: workload, ``columns``, and with a baseline its
    ``baseline_columns`` and baseline / current."""
    columns = columns + (baseline_columns + ["baseline / current"] if with_baseline else [])
    emit("| workload | " + " | ".join(columns) + " |")
    emit("|---|" + "---:|" * len(columns))


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--baseline", default="main", help="git revision to compare with")
    parser.add_argument("--quick", action="store_true", help="fewer repeats, no baseline")
    parser.add_argument("--output", type=Path, default=None, help="write the Markdown report here")
    args = parser.parse_args(argv)
    import fricsym as fs

    repeat = 3 if args.quick else 7
    bisect, compiler = c_bisection()
    disk = fs.parameters.disk_model(tau_C=1.48e-3)
    gains = np.linspace(5e-3, 50e-3, 20)
    p = np.linspace(0.02, 4.0, 100)
    c_jobs = {
        "critical": lambda: bisect(disk.m, disk.f_C, disk.t_s, disk.k_p),
        "design": lambda: bisect(431e-7, 1.48e-3, 0.01, gains),
        "over_f0": lambda: bisect(1.0, 1.0, 1.0, p) * p,  # x0/f0 with f0 = 1/p
    }
    c_times, c_values = {}, {}
    for name, job in c_jobs.items():
        job()
        c_times[name], c_values[name] = timed(job, repeat=max(repeat, 20))
    c_times["stopping_set"], c_values["stopping_set"] = c_times["critical"], c_values["critical"]
    results = {"current": child(ROOT, repeat)}
    with tempfile.TemporaryDirectory() as folder:
        if not args.quick:  # the baseline compiles its kernels in its first (untimed) calls
            base = extract_package(args.baseline, Path(folder) / "baseline")
            results["baseline"] = child(base, 2)
    load = os.getloadavg()[0] if hasattr(os, "getloadavg") else float("nan")
    emit("# The analysis against a plain C bisection of the exact map")
    emit()
    emit(
        f"{platform.processor() or platform.machine()}; {os.cpu_count()} cores; load average {load:.1f} at the end. "
        f"Python {platform.python_version()}, numpy {np.__version__}; C: {compiler} (`-O2`)."
    )
    emit()
    emit(
        f"Command: `python benchmarks/bench_analysis.py`. *current*: this tree; *baseline*: revision "
        f"`{args.baseline}`; each in its own process, warm (after a first call), best of {repeat} "
        "(design and the sweep: of half as many; baseline: of 1-2). *C bisection*: the exact map of the plain loop "
        "in C, bisected from +-25 % around the peak-map formula to rtol 1e-6, one run per step (the module "
        "docstring). Ratios are of the same run; the machine is shared."
    )
    emit()
    labels = {
        "critical": "`critical_initial_position(disk)`",
        "stopping_set": "`stopping_set(disk)`",
        "design": "`fs.design`, 20 gains 5-50 mNm/rad",
        "over_f0": "`critical_initial_position_over_f0`, 100 p",
    }
    with_baseline = "baseline" in results
    _emit_header(["C bisection [ms]", "current [ms]", "current / C"], with_baseline, ["baseline [ms]", "baseline / C"])
    for name, label in labels.items():
        t_c, t_now = c_times[name], results["current"][name][0]
        row = f"| {label} | {1e3 * t_c:.3g} | {1e3 * t_now:.3g} | {t_now / t_c:.3g} |"
        if "baseline" in results:
            t_base = results["baseline"][name][0]
            row += f" {1e3 * t_base:.4g} | {t_base / t_c:.4g} | {t_base / t_now:.3g} |"
        emit(row)
    emit()
    slow_labels = {
        "slow_stiction": "stiction, k_i = 1e-3 and 1e-6 p_i,max (one exact slip: quasi-static)",
        "slow_coulomb": "Coulomb, k_i = 1e-3 and 1e-7 p_i,max (quasi-static: settling)",
        "hunting_stiction": "stiction, k_i = 0.05 p_i,max (an exact run of the cycle)",
    }
    emit("`fs.design` with slow integral action (the disk, PID, d = 0.1), time per gain; the goal is 100 ms:")
    emit()
    _emit_header(["current [ms per gain]", "current / goal"], with_baseline, ["baseline [ms per gain]"])
    for name, label in slow_labels.items():
        t_now = results["current"][name][0]
        row = f"| {label} | {1e3 * t_now:.3g} | {t_now / 0.1:.3g} |"
        if "baseline" in results and results["baseline"][name] is None:
            row += " (not in the baseline) | |"
        elif "baseline" in results:
            t_base = results["baseline"][name][0]
            row += f" {1e3 * t_base:.4g} | {t_base / t_now:.3g} |"
        emit(row)
    emit()
    emit("Largest relative difference of the boundaries found:")
    emit()
    for name, label in labels.items():
        now = np.atleast_1d(np.asarray(results["current"][name][1], dtype=float))
        text = f"* {label}: current vs C {np.max(np.abs(now / np.atleast_1d(c_values[name]) - 1)):.2g}"
        if "baseline" in results:
            base = np.atleast_1d(np.asarray(results["baseline"][name][1], dtype=float))
            text += f"; current vs baseline {np.max(np.abs(now / base - 1)):.2g}"
        emit(text)
    emit()
    if args.output is not None:
        args.output.write_text("\n".join(LINES) + "\n", encoding="utf-8")


if __name__ == "__main__":
    main()
