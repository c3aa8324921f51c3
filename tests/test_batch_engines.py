"""The engines of simulate_batch (numpy, numba) equal the scalar exact simulator run by run.

Every engine is checked against ``simulate`` (the ground truth) on random systems:
delay 0/1, damping b, stiffness k, derivative gain k_d and p from 1e-4 to 15.9, with
runs that stop, stop exactly on a sampling instant, or diverge. numba compiles once
per process (and is loaded from its on-disk cache afterwards). No wall-clock asserts.
"""

import math
import os
import subprocess
import sys as _sys

import numpy as np
import pytest
import strategies
from hypothesis import given, settings
from hypothesis import strategies as st

from fricsym.core.period import flow_coefficients
from fricsym.engines import choose
from fricsym.simulation import SampledOscillator, batch, simulate, simulate_batch
from fricsym.simulation.batch import NOT_REACHED, advance_periods

ENGINES = ("numpy", "numba")
RTOL = 1e-12


def _expected(sys, traj, bound):
    """What simulate_batch must return for one run: (x, v, stop, diverge, x_scale, v_scale).

    The run is frozen at the first sample k >= 1 whose max(|x_k|, |v_k|/omega_loop) exceeds
    the bound (non-finite included); otherwise it ends as the scalar trajectory does.
    """
    amplitude = np.maximum(np.abs(traj.x), np.abs(traj.v) / sys.omega_loop)
    over = np.flatnonzero(~(amplitude[1:] <= bound)) + 1
    if over.size:
        k = int(over[0])
        return traj.x[k], traj.v[k], NOT_REACHED, k, np.abs(traj.x[: k + 1]).max(), np.abs(traj.v[: k + 1]).max()
    stop = traj.stop_index
    return traj.x[-1], traj.v[-1], stop, NOT_REACHED, np.abs(traj.x).max(), np.abs(traj.v).max()


def _assert_engines_equal_scalar(sys, x0, v0, n_samples, divergence_factor=1e300, x_prev=None):
    """Both engines equal ``simulate`` run by run; returns (number stopped, number diverged)."""
    v_prev = None if x_prev is None else np.zeros_like(x0)
    results = {
        e: simulate_batch(
            sys,
            x0,
            v0,
            n_samples=n_samples,
            divergence_factor=divergence_factor,
            x_prev=x_prev,
            v_prev=v_prev,
            engine=e,
        )
        for e in ENGINES
    }
    n_stopped = n_diverged = 0
    for i in range(len(x0)):
        kwargs = {} if x_prev is None else dict(x_prev=float(x_prev[i]), v_prev=0.0)
        traj = simulate(sys, float(x0[i]), float(v0[i]), n_samples=n_samples, **kwargs)
        scale = max(abs(x0[i]), abs(v0[i]) / sys.omega_loop, sys.f0, 0.0 if x_prev is None else abs(x_prev[i]))
        x_end, v_end, stop, diverge, x_scale, v_scale = _expected(sys, traj, divergence_factor * scale)
        x_scale = max(x_scale, sys.f0)
        v_scale = max(v_scale, sys.f0 * sys.omega_n)
        for engine, res in results.items():
            label = (engine, i, sys, float(x0[i]), float(v0[i]))
            assert res.divergence_bound[i] == divergence_factor * scale
            assert abs(res.x[i] - x_end) <= RTOL * x_scale, (label, res.x[i], x_end)
            assert abs(res.v[i] - v_end) <= RTOL * v_scale, (label, res.v[i], v_end)
            assert res.stop_index[i] == stop, (label, res.stop_index[i], stop)
            assert res.diverge_index[i] == diverge, (label, res.diverge_index[i], diverge)
            assert res.stopped[i] == (stop != NOT_REACHED) and res.diverged[i] == (diverge != NOT_REACHED)
        n_stopped += stop != NOT_REACHED
        n_diverged += diverge != NOT_REACHED
    return n_stopped, n_diverged


def _zero_on_first_sample(sys, x0):
    """v0 such that the velocity's first zero falls on t_s exactly (delay 0), or None.

    v(t_s) = v0 g' + c g with c = (f_u - s f_C)/m - k x0/m and f_u = -k_p x0 - k_d v0 is
    linear in v0 for a given direction s; the root is kept when its sign is s and the
    velocity does not vanish earlier in the period.
    """
    alpha, w2, beta2 = sys.period_constants[4:7]
    g, gp, _ = flow_coefficients(alpha, w2, beta2, sys.t_s)
    denominator = sys.m * gp - sys.k_d * g
    if denominator == 0.0:
        return None
    for s in (1.0, -1.0):
        v0 = g * ((sys.k_p + sys.k) * x0 + s * sys.f_C) / denominator
        if v0 != 0.0 and np.sign(v0) == s:
            traj = simulate(sys, x0, v0, n_samples=1)
            if traj.v[1] == 0.0 and len(traj.reversal_times) == 1:
                return v0
    return None


systems = strategies.systems(p=strategies.ALL_GAINS)


@settings(settings.get_profile("costly"))
@given(sys=systems, seed=st.integers(0, 2**32 - 1))
def test_every_engine_equals_the_scalar_simulator_on_random_systems(sys, seed):
    rng = np.random.default_rng(seed)
    n = 8
    x0 = sys.f0 * rng.uniform(-20.0, 20.0, size=n)
    v0 = sys.f0 * sys.omega_n * rng.uniform(-2.0, 2.0, size=n) * (rng.random(n) < 0.6)
    x0[0], v0[0] = sys.f0, 0.0  # on the stick boundary
    x0[1], v0[1] = 0.3 * sys.f0, 0.0  # at rest in the band: stops at sample 0
    x0[2], v0[2] = 500.0 * sys.f0, 0.0  # far out: diverges where unstable
    if sys.delay == 0:
        on_sample = _zero_on_first_sample(sys, 0.5 * sys.f0)
        if on_sample is not None:
            x0[3], v0[3] = 0.5 * sys.f0, on_sample  # reaches sample 1 exactly at rest
    x_prev = sys.f0 * rng.uniform(-20.0, 20.0, size=n) if sys.delay == 1 else None
    _assert_engines_equal_scalar(sys, x0, v0, 40, divergence_factor=30.0, x_prev=x_prev)


def test_runs_that_stop_exactly_on_a_sampling_instant():
    """The velocity zero lands on t_s: v_1 = 0 and the run rests for good from sample 1."""
    sys = SampledOscillator.from_dimensionless(0.1, 0.001, 0.01)  # b = k = 0
    x0 = np.array([-0.5, 0.0, 0.5, 0.9]) * sys.f0
    v0 = np.array([_zero_on_first_sample(sys, float(x)) for x in x0])
    assert _assert_engines_equal_scalar(sys, x0, v0, 50) == (4, 0)
    for engine in ENGINES:
        res = simulate_batch(sys, x0, v0, n_samples=50, engine=engine)
        assert np.all(res.stop_index == 1) and np.all(res.v == 0.0), engine
    damped = sys.with_(b=0.3 * sys.m / sys.t_s, k=0.2 * sys.k_p, k_d=0.1 * sys.m / sys.t_s)
    v0 = np.array([_zero_on_first_sample(damped, float(x)) for x in x0])
    assert all(v is not None for v in v0)
    _assert_engines_equal_scalar(damped, x0, v0, 50)
    for engine in ENGINES:
        res = simulate_batch(damped, x0, v0, n_samples=50, engine=engine)
        assert np.all(res.stopped) and np.count_nonzero(res.stop_index == 1) >= 3, engine


@pytest.mark.parametrize(
    "changes", [dict(), dict(delay=1), dict(b=3.0, k=40.0), dict(k_d=2.0), dict(b=0.5, k_d=1.0, delay=1)]
)
def test_engines_agree_on_a_large_batch_of_stopping_and_diverging_runs(changes):
    sys = SampledOscillator.from_dimensionless(0.8, 0.008, 0.01).with_(**changes)
    rng = np.random.default_rng(7)
    x0 = sys.f0 * rng.uniform(-12.0, 12.0, 3000)
    v0 = sys.f0 * sys.omega_n * rng.uniform(-3.0, 3.0, 3000) * (rng.random(3000) < 0.5)
    a, b = (simulate_batch(sys, x0, v0, n_samples=400, divergence_factor=20.0, engine=e) for e in ENGINES)
    scale = np.maximum(a.divergence_bound, 1e-300)
    assert np.all(np.abs(a.x - b.x) <= RTOL * scale)
    assert np.all(np.abs(a.v - b.v) <= RTOL * scale * sys.omega_n)
    assert np.array_equal(a.stop_index, b.stop_index) and np.array_equal(a.diverge_index, b.diverge_index)
    assert a.stopped.any() and (a.diverged.any() or a.bounded.any())


def test_numba_engine_is_available_here_and_auto_uses_it_for_large_jobs(monkeypatch):
    assert batch.numba_available()
    monkeypatch.setattr(choose, "_numba_used", False)
    assert choose.choose_engine("auto", 50) == "numpy"
    assert choose.choose_engine("auto", choose.AUTO_NUMBA_MIN_STEPS - 1) == "numpy"
    assert choose.choose_engine("auto", choose.AUTO_NUMBA_MIN_STEPS) == "numba"
    assert choose.choose_engine("numpy", choose.AUTO_NUMBA_MIN_STEPS) == "numpy"
    monkeypatch.setattr(choose, "_numba_used", True)  # once numba has run, it is free for any size
    assert choose.choose_engine("auto", 50) == "numba"
    # the same rule object is what simulate_batch and analysis import
    assert batch.choose_engine is choose.choose_engine and batch.AUTO_NUMBA_MIN_STEPS is choose.AUTO_NUMBA_MIN_STEPS


def test_auto_takes_numba_for_a_small_job_only_when_its_kernel_is_loaded(monkeypatch):
    """A small job never loads or compiles a kernel: once numba has run, "auto" takes numba for it
    only if the kernel of its variant is in memory; a large job takes numba regardless."""
    from fricsym.engines import numba_engine

    monkeypatch.setattr(choose, "_numba_used", True)
    assert choose.choose_engine("auto", 50, lambda: False) == "numpy"
    assert choose.choose_engine("auto", 50, lambda: True) == "numba"
    assert choose.choose_engine("auto", choose.AUTO_NUMBA_MIN_STEPS, lambda: False) == "numba"
    sys = SampledOscillator.from_dimensionless(0.3, 0.003, 0.01)
    loaded = batch._kernel_loaded(sys, np.array([sys.k_p]), np.array([sys.k_d]), True, True)
    delayed = sys.with_(delay=1)
    loaded_delayed = batch._kernel_loaded(delayed, np.array([delayed.k_p]), np.array([delayed.k_d]), True, True)
    monkeypatch.setattr(numba_engine, "_LOADED", set())  # as in a process that has loaded no kernel yet
    assert not loaded() and not loaded_delayed()
    assert choose.choose_engine("auto", 50, loaded) == "numpy"
    simulate_batch(sys, np.linspace(1, 8, 20) * sys.f0, n_samples=50, engine="numba")  # its kernel, not the delayed
    assert loaded() and not loaded_delayed()
    assert choose.choose_engine("auto", 50, loaded) == "numba"
    assert choose.choose_engine("auto", 50, loaded_delayed) == "numpy"


def test_without_numba_auto_falls_back_and_numba_is_refused(monkeypatch):
    monkeypatch.setattr(choose, "load_numba_engine", lambda: None)
    sys = SampledOscillator.from_dimensionless(0.3, 0.003, 0.01)
    x0 = np.linspace(-20, 20, 50) * sys.f0
    res = simulate_batch(sys, x0, n_samples=batch.AUTO_NUMBA_MIN_STEPS // 50, engine="auto")
    ref = simulate_batch(sys, x0, n_samples=batch.AUTO_NUMBA_MIN_STEPS // 50, engine="numpy")
    assert np.array_equal(res.x, ref.x) and np.array_equal(res.stop_index, ref.stop_index)
    with pytest.raises(ValueError, match="engine='numba' needs numba"):
        simulate_batch(sys, x0, n_samples=3, engine="numba")


def test_package_imports_and_simulates_with_numba_blocked():
    """A separate interpreter in which ``import numba`` fails: the package still works."""
    code = (
        "import sys; sys.modules['numba'] = None\n"
        "import numpy as np, fricsym as fs\n"
        "from fricsym.simulation import batch\n"
        "s = fs.SampledOscillator.from_dimensionless(0.1, 0.001, 0.01)\n"
        "r = fs.simulate_batch(s, np.linspace(1, 8, 20000) * s.f0, n_samples=600)\n"
        "assert not batch.numba_available() and r.stopped.all()\n"
        "print('ok', 'numba' in sys.modules and sys.modules['numba'] is not None)\n"
    )
    out = subprocess.run([_sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert out.returncode == 0, out.stderr
    assert out.stdout.split() == ["ok", "False"]


def test_import_and_small_batches_do_not_import_numba():
    code = (
        "import sys, fricsym as fs\n"
        "s = fs.SampledOscillator(1.0, 0.1, 1.0, 0.1)\n"
        "fs.simulate_batch(s, [1.0, 2.0], n_samples=10)\n"
        "print('numba' in sys.modules)\n"
    )
    out = subprocess.run([_sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert out.returncode == 0, out.stderr
    assert out.stdout.strip() == "False"


def test_a_cached_kernel_loads_without_numbas_target_set_up_and_numba_still_compiles_afterwards():
    """A fresh process loads the kernel from numba's disk cache without numba's implementation
    registries (nor the scipy.linalg its BLAS check imports); its results equal the numpy engine's,
    and numba compiles a user's function (with np.dot: BLAS) in the same process afterwards."""
    code = (
        "import sys, numpy as np, fricsym as fs\n"
        "s = fs.SampledOscillator.from_dimensionless(0.1, 0.001, 0.01)\n"
        "x0 = np.linspace(1.05, 8.15, 64) * s.f0\n"
        "a = fs.simulate_batch(s, x0, n_samples=600, engine='numba')\n"
        "skipped = [m not in sys.modules for m in ('numba.np.arraymath', 'scipy.linalg')]\n"
        "b = fs.simulate_batch(s, x0, n_samples=600, engine='numpy', jumps=False)\n"  # numba steps at p = 0.1 too
        "same = np.array_equal(a.x, b.x) and np.array_equal(a.v, b.v) and np.array_equal(a.stop_index, b.stop_index)\n"
        "import numba\n"
        "dot = numba.njit(lambda u, w: np.dot(u, w))\n"
        "print(*skipped, same, dot(np.arange(3.0), np.arange(3.0)) == 5.0)\n"
    )

    def run():
        return subprocess.run([_sys.executable, "-c", code], capture_output=True, text=True, timeout=600)

    first = run()  # compiles the kernel when the cache is empty, and stores it
    assert first.returncode == 0, first.stderr
    out = run()
    assert out.returncode == 0, out.stderr
    assert out.stdout.split() == ["True", "True", "True", "True"]


@pytest.mark.parametrize("engine", ENGINES)
@pytest.mark.parametrize("changes", [dict(), dict(delay=1), dict(b=2.0, k=30.0, k_d=0.5)])
def test_advance_periods_with_per_run_gains_equals_simulate(engine, changes):
    ref = SampledOscillator(m=1.0, f_C=0.02, k_p=1000.0, t_s=0.01).with_(**changes)
    p_values = np.array([0.01, 0.1, 1.0, 3.0, 8.0])
    k_p = p_values * ref.m / ref.t_s**2
    x = np.array([3.0, -5.0, 10.0, 0.2, 40.0]) * ref.f_C / k_p
    v = np.array([0.0, 0.1, -0.2, 0.0, 0.0])
    xh = x * 0.9 if ref.delay else None
    vh = np.zeros(5) if ref.delay else None
    out = advance_periods(ref, x, v, 30, x_held=xh, v_held=vh, k_p=k_p, engine=engine)
    for i in range(5):
        sys = ref.with_(k_p=float(k_p[i]))
        kwargs = dict(x_prev=float(xh[i]), v_prev=0.0) if ref.delay else {}
        traj = simulate(sys, float(x[i]), float(v[i]), n_samples=30, **kwargs)
        scale = max(np.abs(traj.x).max(), sys.f0)
        assert abs(out[0][i] - traj.x[-1]) <= RTOL * scale
        assert abs(out[1][i] - traj.v[-1]) <= RTOL * scale * sys.omega_n
        if ref.delay:
            assert abs(out[2][i] - traj.x[-2]) <= RTOL * scale
    assert out[0].shape == (5,)


def test_engine_and_advance_arguments_are_validated():
    sys = SampledOscillator(1.0, 0.1, 1.0, 0.1)
    with pytest.raises(ValueError, match="engine"):
        simulate_batch(sys, [1.0], n_samples=3, engine="fortran")
    with pytest.raises(ValueError, match="n_periods"):
        advance_periods(sys, [1.0], [0.0], -1)
    with pytest.raises(ValueError, match="k_p"):
        advance_periods(sys, [1.0], [0.0], 3, k_p=[0.0])
    with pytest.raises(ValueError, match="x_held"):
        advance_periods(sys, [1.0], [0.0], 3, x_held=[0.0])
    with pytest.raises(ValueError, match="broadcast"):
        advance_periods(sys, [1.0, 2.0], [0.0, 0.0, 0.0], 3)


def test_stiff_spring_motion_is_not_flagged_diverged():
    """With k >> k_p the bounded motion oscillates near sqrt(k/m): velocities are scaled by
    omega_loop = sqrt((k_p + k)/m) in the divergence test, not by omega_n = sqrt(k_p/m)."""
    # k t_s^2/m = 1e-4, well damped: the sampled loop is stable and every run decays
    sys = SampledOscillator(m=1.0, f_C=1e-9, k_p=1.0, t_s=1e-6, b=50.0, k=1e8)
    assert sys.omega_loop == pytest.approx(math.sqrt(1e8 + 1.0))
    x0 = np.array([1e-3, -2e-3, 5e-4])
    for engine in ENGINES:
        res = simulate_batch(sys, x0, n_samples=2000, engine=engine)
        # |v| reaches about omega_loop * x0 = 1e4 x0: with omega_n it would pass 1e3 x0 at once
        assert not res.diverged.any(), engine
        assert np.all(np.abs(res.x) < np.abs(x0)), engine
    traj = simulate(sys, 1e-3, n_samples=2000, divergence_factor=batch.DIVERGENCE_FACTOR)
    assert not traj.diverged and np.max(np.abs(traj.v)) > 1e3 * 1e-3 * sys.omega_n


@pytest.mark.requires_numba
def test_kernel_compiles_copy_an_inlined_functions_blocks_with_one_scope_and_restore_numba():
    """While a kernel compiles, numba's inliner copies the blocks of one function's IR with one memo: the
    copies share one scope (as the original blocks do), two copies of the IR share nothing, and plain
    numba (one scope copy per block) is back afterwards, also after an error."""
    import copy

    from numba.core import inline_closurecall, ir
    from numba.core.compiler import run_frontend

    from fricsym.engines import numba_engine

    def branchy(x):
        y = 0.0
        for i in range(3):
            if x > i:
                y += x
            else:
                y -= i
        return y

    function_ir = run_frontend(branchy)
    assert len(function_ir.blocks) > 3 and len({id(b.scope) for b in function_ir.blocks.values()}) == 1

    def copy_blocks():  # what numba's InlineWorker.inline_ir does to the callee's IR
        function_ir.copy()
        return [inline_closurecall.copy.deepcopy(block) for block in function_ir.blocks.values()]

    plain_copy = ir.FunctionIR.copy
    assert len({id(b.scope) for b in copy_blocks()}) == len(function_ir.blocks)  # numba alone: one per block
    with numba_engine._one_scope_copies():
        first, second = copy_blocks(), copy_blocks()
    for blocks in (first, second):
        assert len({id(b.scope) for b in blocks}) == 1
    assert first[0].scope is not second[0].scope and first[0].scope is not function_ir.blocks[0].scope
    assert first[0].scope == function_ir.blocks[0].scope  # the same variables
    assert inline_closurecall.copy is copy and ir.FunctionIR.copy is plain_copy
    with pytest.raises(RuntimeError, match="a failed compile"), numba_engine._one_scope_copies():
        raise RuntimeError("a failed compile")
    assert inline_closurecall.copy is copy and ir.FunctionIR.copy is plain_copy


@pytest.mark.requires_numba
def test_the_numba_engine_runs_as_python_under_numbas_debugging_switch():
    """NUMBA_DISABLE_JIT=1 (numba's switch for debugging in Python) makes ``njit`` return the Python
    functions: the numba engine then runs its loop uncompiled, with the compiled loop's results."""
    code = (
        "import numpy as np, fricsym as fs\n"
        "s = fs.SampledOscillator.from_dimensionless(0.3, 0.01, 0.01, delay=1)\n"
        "x0 = np.linspace(1.2, 6.0, 5) * s.f0\n"
        "a = fs.simulate_batch(s, x0, n_samples=300, engine='numba')\n"
        "b = fs.simulate_batch(s, x0, n_samples=300, engine='numpy', jumps=False)\n"
        "from fricsym.engines import numba_engine\n"
        "print(type(numba_engine.run_lanes_variant(1, True)).__name__,\n"
        "      np.array_equal(a.x, b.x) and np.array_equal(a.v, b.v) and np.array_equal(a.stop_index, b.stop_index))\n"
    )
    env = {**os.environ, "NUMBA_DISABLE_JIT": "1"}
    out = subprocess.run([_sys.executable, "-c", code], capture_output=True, text=True, timeout=600, env=env)
    assert out.returncode == 0, out.stderr
    assert out.stdout.split() == ["function", "True"]
