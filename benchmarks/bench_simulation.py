"""Throughput of the simulators, as ratios against baselines measured in the same run.

The machine is shared and noisy, so every number that matters is a ratio between two
timings of the same run (each timing the best of a few repeats); absolute rates are
printed for orientation only.

Simulators compared, per sample-step:

* ``simulate_reference`` — scipy solve_ivp (DOP853, rtol 1e-12) restarted at every
  velocity zero and sampling instant: what a user would otherwise write (baseline 1);
* ``simulate_rk4`` with t_s/100 (never sticks, so it never stops);
* ``simulate`` — the exact scalar simulator (pure Python);
* ``simulate_batch`` with ``engine="numpy"`` and ``engine="numba"``;
* a plain compiled loop: a numba ``njit`` loop of the exact parabolic map (b = k = 0,
  no delay) with reversal, stick, stop and divergence handling, one run after the other,
  as a user would write it (baseline 2: the target is parity).

Throughput is reported in *nominal* sample-steps (runs x n_samples per second) and in
*active* ones (the periods before each run stops or diverges: a decided run costs
nothing afterwards, except in RK4). Workloads:

* ``goal-1``: p = 0.1, b = k = 0, no delay, 2e4 initial positions from 1.05 f0 to
  8.15 f0 at rest (all below x0_crit = 8.2 f0: every run stops, within ~11-212 samples),
  600 samples;
* ``sustained``: the same system, x0 from 8.3 f0 to 12 f0 (above x0_crit: the motion
  grows like 1.025^j) with divergence_factor 1e300, so every run is active for all of
  its 10^4 samples: the true per-step speed;
* the model variants (unit delay, damping and stiffness, PD) on the goal-1 positions.

Further: a 500 x 500 basin of attraction (x0, v0 grid through simulate_batch), the
boundary search of ``fricsym.analysis`` for 100 gains, the time of ``import fricsym``,
numba's first-call time with a cold and a warm on-disk cache, and the peak memory of a
10^6-run batch.

Run:  python benchmarks/bench_simulation.py [--quick] [--output benchmarks/RESULTS.md]
Not part of the test suite.
"""

from __future__ import annotations

import argparse
import math
import os
import platform
import subprocess
import sys
import tempfile
import time
import tracemalloc

import numpy as np

from fricsym.simulation import SampledOscillator, simulate, simulate_reference, simulate_rk4
from fricsym.simulation.batch import simulate_batch

try:
    from fricsym.results import NOT_REACHED
except ImportError:  # before the results module existed
    from fricsym.simulation.batch import NOT_REACHED

LINES: list[str] = []


def emit(text=""):
    print(text, flush=True)
    LINES.append(text)


def timed(function, repeat=1):
    """Best wall time of ``repeat`` calls [s] and the last result."""
    best = math.inf
    result = None
    for _ in range(repeat):
        start = time.perf_counter()
        result = function()
        best = min(best, time.perf_counter() - start)
    return best, result


# --------------------------------------------------------------------------- baseline 2
def plain_compiled_loop():
    """A plain numba loop of the exact map for b = k = 0, no delay (compiled on first use).

    What a user would write: one run after the other; per period the held force
    f = -k_p x, the parabola, the velocity zero t* = -v/c inside the period, then a stick
    (|f| <= f_C) or a reversal; a run ends when it rests inside the band or leaves the
    divergence bound. No tolerances and no generality beyond that.
    """
    from numba import njit

    @njit(cache=False, error_model="numpy")
    def run(x0, v0, n_samples, k_p, m, f_C, t_s, bound, x_out, v_out, stop_out, diverge_out):
        half = 0.5 * t_s * t_s
        omega_n = math.sqrt(k_p / m)
        for i in range(x0.shape[0]):
            x = x0[i]
            v = v0[i]
            stop = -1
            diverge = -1
            for j in range(n_samples + 1):
                f = -k_p * x
                if v == 0.0 and abs(f) <= f_C:
                    stop = j
                    break
                if j == n_samples:
                    break
                if v > 0.0:
                    s = 1.0
                elif v < 0.0:
                    s = -1.0
                else:
                    s = 1.0 if f > 0.0 else -1.0
                c = (f - s * f_C) / m
                v_new = v + c * t_s
                if v != 0.0 and v_new * s <= 0.0:  # a velocity zero inside the period
                    t_zero = -v / c
                    x = x + v * t_zero + c * 0.5 * t_zero * t_zero
                    if abs(f) <= f_C:
                        v = 0.0
                    else:
                        c_back = (f - math.copysign(f_C, f)) / m
                        rest = t_s - t_zero
                        x = x + c_back * 0.5 * rest * rest
                        v = c_back * rest
                else:
                    x = x + v * t_s + c * half
                    v = v_new
                if not (abs(x) <= bound[i] and abs(v) / omega_n <= bound[i]):
                    diverge = j + 1
                    break
            x_out[i] = x
            v_out[i] = v
            stop_out[i] = stop
            diverge_out[i] = diverge

    def simulate_plain(sys, x0, v0, n_samples, divergence_factor):
        x0 = np.ascontiguousarray(x0, dtype=float)
        v0 = np.broadcast_to(np.asarray(v0, dtype=float), x0.shape).copy()
        bound = divergence_factor * np.maximum(np.maximum(np.abs(x0), np.abs(v0) / sys.omega_n), sys.f0)
        out = (np.empty_like(x0), np.empty_like(x0), np.empty(x0.shape, np.int64), np.empty(x0.shape, np.int64))
        run(x0, v0, n_samples, sys.k_p, sys.m, sys.f_C, sys.t_s, bound, *out)
        for index in out[2:]:
            index[index < 0] = NOT_REACHED  # the package's "never happened"
        return out

    return simulate_plain


# --------------------------------------------------------------------------- rows
def active_steps(stop_index, diverge_index, n_samples):
    stop_index = np.asarray(stop_index)
    diverge_index = np.asarray(diverge_index)

    def reached(index):
        return (index >= 0) & (index < NOT_REACHED)  # -1 is the plain loop's "never"

    return int(
        np.where(reached(stop_index), stop_index, np.where(reached(diverge_index), diverge_index, n_samples)).sum()
    )


def trajectory_indices(trajs):
    stop = [NOT_REACHED if t.stop_index is None else t.stop_index for t in trajs]
    diverge = [getattr(t, "diverge_index", None) for t in trajs]
    diverge = [NOT_REACHED if d is None else d for d in diverge]
    return stop, diverge


class Table:
    """Rows of (name, runs, seconds, nominal steps, active steps), ratios to chosen rows."""

    def __init__(self, title, n_samples):
        self.title, self.n_samples, self.rows = title, n_samples, []

    def add(self, name, runs, seconds, nominal, active):
        self.rows.append((name, runs, seconds, nominal / seconds, active / seconds))
        return self.rows[-1]

    def rate(self, name):
        return next(r for r in self.rows if r[0] == name)

    def show(self, reference, plain=None):
        ref = self.rate(reference)
        emit(f"### {self.title}")
        emit()
        head = "| simulator | runs | time [s] | nominal steps/s | vs solve_ivp | active steps/s | vs solve_ivp |"
        sep = "|---|---:|---:|---:|---:|---:|---:|"
        if plain:
            head += " vs plain loop (active) |"
            sep += "---:|"
        emit(head)
        emit(sep)
        base = self.rate(plain) if plain else None
        for name, runs, seconds, nominal, active in self.rows:
            line = (
                f"| {name} | {runs} | {seconds:.4g} | {nominal:.3g} | {nominal / ref[3]:.3g} | "
                f"{active:.3g} | {active / ref[4]:.3g} |"
            )
            if plain:
                line += f" {active / base[4]:.3g} |"
            emit(line)
        emit()


def workload(table, sys, x0_all, n, args, *, divergence_factor, plain=None, scalar=True, rk4=True, repeat=3):
    def pick(count):
        return x0_all[np.linspace(0, len(x0_all) - 1, count).round().astype(int)]

    x0_ref = pick(args.reference_runs)
    seconds, trajs = timed(lambda: [simulate_reference(sys, x0, n_samples=n) for x0 in x0_ref])
    stop, _ = trajectory_indices(trajs)
    diverge = [NOT_REACHED] * len(trajs)  # the reference integrates every sample of an unbounded run
    table.add(
        "solve_ivp reference (DOP853, rtol 1e-12)",
        len(x0_ref),
        seconds,
        len(x0_ref) * n,
        active_steps(stop, diverge, n),
    )
    if rk4:
        seconds, _ = timed(lambda: [simulate_rk4(sys, x0, n_samples=n, steps_per_sample=100) for x0 in x0_ref])
        table.add("RK4, t_s/100 (never stops)", len(x0_ref), seconds, len(x0_ref) * n, len(x0_ref) * n)
    if scalar:
        x0_scalar = pick(args.scalar_runs)
        kwargs = {"divergence_factor": divergence_factor} if _simulate_has_divergence_factor() else {}
        seconds, trajs = timed(lambda: [simulate(sys, x0, n_samples=n, **kwargs) for x0 in x0_scalar])
        stop, diverge = trajectory_indices(trajs)
        table.add(
            "simulate (exact, scalar Python)",
            len(x0_scalar),
            seconds,
            len(x0_scalar) * n,
            active_steps(stop, diverge, n),
        )
    results = {}
    for engine in ("numpy", "numba"):
        seconds, res = timed(
            lambda engine=engine: simulate_batch(
                sys, x0_all, n_samples=n, divergence_factor=divergence_factor, engine=engine
            ),
            repeat=repeat,
        )
        results[engine] = res
        table.add(
            f"simulate_batch, engine={engine}",
            len(x0_all),
            seconds,
            len(x0_all) * n,
            active_steps(res.stop_index, res.diverge_index, n),
        )
    if plain is not None:
        seconds, out = timed(lambda: plain(sys, x0_all, 0.0, n, divergence_factor), repeat=repeat)
        table.add(
            "plain compiled loop (numba njit, one run at a time)",
            len(x0_all),
            seconds,
            len(x0_all) * n,
            active_steps(out[2], out[3], n),
        )
        same = np.array_equal(out[2], results["numba"].stop_index) and np.array_equal(
            out[3], results["numba"].diverge_index
        )
        scale = np.maximum(np.abs(results["numba"].x), sys.f0)
        table.plain_agreement = (same, float(np.max(np.abs(out[0] - results["numba"].x) / scale)))
    a, b = results["numpy"], results["numba"]
    scale = np.maximum(np.abs(a.x), sys.f0)
    table.engine_agreement = (
        np.array_equal(a.stop_index, b.stop_index) and np.array_equal(a.diverge_index, b.diverge_index),
        float(np.max(np.abs(a.x - b.x) / scale)),
    )
    return results


def _simulate_has_divergence_factor():
    import inspect

    return "divergence_factor" in inspect.signature(simulate).parameters


# --------------------------------------------------------------------------- extras
def import_time(repeat):
    def wall(code):
        best = math.inf
        for _ in range(repeat):
            start = time.perf_counter()
            subprocess.run([sys.executable, "-c", code], check=True, env=_child_env())
            best = min(best, time.perf_counter() - start)
        return best

    return wall("pass"), wall("import fricsym"), wall("import fricsym; fricsym.simulate_batch")


def _child_env(**extra):
    env = dict(os.environ)
    here = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    env["PYTHONPATH"] = here + (os.pathsep + env["PYTHONPATH"] if env.get("PYTHONPATH") else "")
    env.update(extra)
    return env


def numba_first_call_times():
    """(cold, warm): first numba call of a fresh interpreter with an empty and a filled cache [s]."""
    code = (
        "import time, numpy as np\n"
        "from fricsym.simulation import SampledOscillator\n"
        "from fricsym.simulation.batch import simulate_batch\n"
        "s = SampledOscillator.from_dimensionless(0.1, 0.001, 0.01)\n"
        "t = time.perf_counter()\n"
        "simulate_batch(s, np.array([1.0]), n_samples=3, engine='numba')\n"
        "print(time.perf_counter() - t)\n"
    )
    with tempfile.TemporaryDirectory() as cache:
        env = _child_env(NUMBA_CACHE_DIR=cache)
        cold = float(
            subprocess.run([sys.executable, "-c", code], check=True, capture_output=True, text=True, env=env).stdout
        )
        warm = float(
            subprocess.run([sys.executable, "-c", code], check=True, capture_output=True, text=True, env=env).stdout
        )
    return cold, warm


def peak_memory(sys_, n_runs, n, engine):
    x0 = np.linspace(1.05, 12.0, n_runs) * sys_.f0
    tracemalloc.start()
    tracemalloc.reset_peak()
    base = tracemalloc.get_traced_memory()[0]
    start = time.perf_counter()
    res = simulate_batch(sys_, x0, n_samples=n, engine=engine)
    seconds = time.perf_counter() - start
    peak = tracemalloc.get_traced_memory()[1] - base
    tracemalloc.stop()
    del res
    return peak, seconds


def machine():
    model = "unknown"
    try:
        with open("/proc/cpuinfo") as info:
            for line in info:
                if line.startswith("model name"):
                    model = line.split(":", 1)[1].strip()
                    break
    except OSError:
        pass
    import numba
    import scipy

    return (
        f"CPU: {model}; {os.cpu_count()} cores; load average {os.getloadavg()[0]:.1f} at start. "
        f"Python {platform.python_version()}, numpy {np.__version__}, scipy {scipy.__version__}, "
        f"numba {numba.__version__}."
    )


# --------------------------------------------------------------------------- main
def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="short run (smaller workloads, fewer repeats)")
    parser.add_argument("--output", help="also write the report (markdown) to this file")
    args = parser.parse_args(argv)
    quick = args.quick
    args.reference_runs = 2 if quick else 4
    args.scalar_runs = 40 if quick else 200
    repeat = 2 if quick else 3

    emit("# fricsym simulator benchmarks")
    emit()
    emit(machine())
    emit()
    emit(
        f"Command: `python benchmarks/bench_simulation.py{' --quick' if quick else ''}`. Ratios are between "
        "timings of this one run (best of a few repeats); absolute rates are for orientation only "
        "(the machine is shared)."
    )
    emit()

    t_s, p = 0.01, 0.1
    sys_ = SampledOscillator.from_dimensionless(p, 0.01 * p, t_s)  # f0 = 0.01
    plain = plain_compiled_loop()
    plain(sys_, np.array([1.0]) * sys_.f0, 0.0, 3, 1e3)  # compile outside the timings
    simulate_batch(sys_, np.array([1.0]), n_samples=3, engine="numba")

    n = 600
    x0_all = np.linspace(1.05, 8.15, 4000 if quick else 20_000) * sys_.f0
    table = Table(f"goal-1 workload: {sys_!r}, x0 from 1.05 f0 to 8.15 f0 at rest, {n} samples", n)
    workload(table, sys_, x0_all, n, args, divergence_factor=1e3, plain=plain, repeat=repeat)
    table.show("solve_ivp reference (DOP853, rtol 1e-12)", plain="plain compiled loop (numba njit, one run at a time)")
    emit(
        f"numpy vs numba engine: identical stop/divergence indices: {table.engine_agreement[0]}; "
        f"max |x difference|/max(|x|, f0) = {table.engine_agreement[1]:.2g}. Plain loop vs numba engine: "
        f"identical indices: {table.plain_agreement[0]}, max relative x difference {table.plain_agreement[1]:.2g}."
    )
    emit()

    n_long = 2000 if quick else 10_000
    x0_long = np.linspace(8.3, 12.0, 400 if quick else 2000) * sys_.f0
    table = Table(
        f"sustained workload: the same system, x0 from 8.3 f0 to 12 f0 (above x0_crit), "
        f"divergence_factor 1e300, {n_long} samples: every run is active for every sample",
        n_long,
    )
    workload(
        table, sys_, x0_long, n_long, args, divergence_factor=1e300, plain=plain, rk4=False, repeat=1 if quick else 2
    )
    table.show("solve_ivp reference (DOP853, rtol 1e-12)", plain="plain compiled loop (numba njit, one run at a time)")
    emit(
        f"numpy vs numba engine: identical indices: {table.engine_agreement[0]}; max relative x difference "
        f"{table.engine_agreement[1]:.2g}. Plain loop vs numba engine: identical indices: "
        f"{table.plain_agreement[0]}, max relative x difference {table.plain_agreement[1]:.2g} (the plain "
        "loop has no snap/stick tolerances)."
    )
    emit()

    variants = [
        ("unit delay (d = 1)", sys_.with_(delay=1)),
        ("damping and stiffness (delta = 0.01, k = k_p/2)", sys_.with_(b=0.01 * sys_.m / t_s, k=0.5 * sys_.k_p)),
        ("PD (d = k_d t_s/m = 0.05)", sys_.with_(k_d=0.05 * sys_.m / t_s)),
    ]
    for label, variant in variants:
        table = Table(f"variant {label}: x0 from 1.05 f0 to 8.15 f0, {n} samples", n)
        workload(table, variant, x0_all, n, args, divergence_factor=1e3, rk4=False, repeat=repeat)
        table.show("solve_ivp reference (DOP853, rtol 1e-12)")
        emit(
            f"numpy vs numba: identical indices: {table.engine_agreement[0]}; max relative x difference "
            f"{table.engine_agreement[1]:.2g}."
        )
        emit()

    emit("### Basin of attraction and boundary search")
    emit()
    side = 200 if quick else 500
    n_basin = 2000
    x0_grid, v0_grid = np.meshgrid(
        np.linspace(-12.0, 12.0, side) * sys_.f0, np.linspace(-12.0, 12.0, side) * sys_.f0 * sys_.omega_n
    )
    emit("| task | engine | wall time [s] |")
    emit("|---|---|---:|")
    basin = {}
    for engine in ("numba", "numpy"):
        seconds, res = timed(
            lambda engine=engine: simulate_batch(sys_, x0_grid, v0_grid, n_samples=n_basin, engine=engine)
        )
        basin[engine] = res
        emit(
            f"| {side} x {side} basin (x0, v0 in +-12 f0, +-12 f0 omega_n), {n_basin} samples | {engine} | "
            f"{seconds:.3g} |"
        )
    try:
        from fricsym import analysis
    except ImportError:
        analysis = None
    if analysis is not None and hasattr(analysis, "critical_initial_position_over_f0"):
        p_values = np.linspace(0.02, 2.0, 100)
        seconds, crit = timed(lambda: analysis.critical_initial_position_over_f0(p_values), repeat=1 if quick else 2)
        emit(
            f"| boundary search: analysis.critical_initial_position_over_f0, 100 p in [0.02, 2], rtol 1e-6 | "
            f"its own stepper | {seconds:.3g} |"
        )
        from fricsym import formulas

        formulas.critical_initial_position(p_values[:2], p_values[:2], method="phase_resolved")  # derive once
        for method in ("phase_resolved", "peak_map"):
            formula_seconds, values = timed(
                lambda method=method: formulas.critical_initial_position(p_values, p_values, method=method), repeat=3
            )
            worst = np.max(np.abs(values / crit - 1))
            emit(
                f"| the same 100 p from the formula `{method}` (max error {100 * worst:.2g} % vs the search) | "
                f"numpy | {formula_seconds:.3g} (search / formula = {seconds / formula_seconds:.3g}) |"
            )
    else:
        # HOOK: the boundary search for 100 p values goes here once fricsym.analysis exists
        emit("| boundary search for 100 p | fricsym.analysis not available | - |")
    emit()
    stopped = basin["numba"].stopped
    emit(
        f"Basin: {stopped.mean():.1%} of the grid comes to rest; engines agree on every stop index: "
        f"{np.array_equal(basin['numba'].stop_index, basin['numpy'].stop_index)}."
    )
    emit()

    emit("### Start-up")
    emit()
    bare, imported, attribute = import_time(3 if quick else 5)
    cold, warm = numba_first_call_times()
    emit("| what | time [s] |")
    emit("|---|---:|")
    emit(f"| `python -c pass` (interpreter alone) | {bare:.3g} |")
    emit(f'| `python -c "import fricsym"` | {imported:.3g} |')
    emit(f"| `import fricsym` alone (difference) | {imported - bare:.3g} |")
    emit(f"| `import fricsym; fricsym.simulate_batch` (difference) | {attribute - bare:.3g} |")
    emit(f"| first numba call, empty cache (import numba + compile) | {cold:.3g} |")
    emit(f"| first numba call, warm on-disk cache (import numba + load) | {warm:.3g} |")
    emit()

    emit("### Memory")
    emit()
    n_mem = 200_000 if quick else 1_000_000
    emit(f"| {n_mem}-run batch, 600 samples | peak traced memory [MB] | bytes per run | wall time [s] |")
    emit("|---|---:|---:|---:|")
    for engine in ("numba", "numpy"):
        peak, seconds = peak_memory(sys_, n_mem, 600, engine)
        emit(f"| engine={engine} | {peak / 1e6:.1f} | {peak / n_mem:.0f} | {seconds:.3g} |")
    emit()
    emit(
        "Peak traced memory: the numpy allocations during the call (tracemalloc), inputs included. "
        "The numba kernel itself allocates its lanes only (a few runs' state)."
    )
    emit()
    # the benchmarks with a results file of their own (this file is rewritten whole)
    emit("### numba start-up in a fresh process")
    emit()
    emit("Measured by `python benchmarks/bench_cold_start.py`: see [`RESULTS_cold_start.md`](RESULTS_cold_start.md).")
    emit()
    emit("### Loop variants on the numba engine")
    emit()
    emit("Measured by `python benchmarks/bench_variants.py`: see [`RESULTS_variants.md`](RESULTS_variants.md).")

    if args.output:
        with open(args.output, "w") as out:
            out.write("\n".join(LINES) + "\n")


if __name__ == "__main__":
    main()
