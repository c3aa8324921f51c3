"""Half-cycle jumps give the results of stepping every period (both engines)."""

import math

import numpy as np
import pytest

import fricsym as fs
from fricsym.core.jump import MIN_HALF_CYCLE_SAMPLES
from fricsym.engines.numpy_engine import NUMPY_MIN_HALF_CYCLE_SAMPLES


def _both(sys, x0, v0=0.0, n_samples=4000, divergence_factor=fs.DIVERGENCE_FACTOR, engine="numba"):
    kwargs = dict(n_samples=n_samples, engine=engine, divergence_factor=divergence_factor)
    stepped = fs.simulate_batch(sys, x0, v0, jumps=False, **kwargs)
    jumped = fs.simulate_batch(sys, x0, v0, jumps=True, **kwargs)
    return stepped, jumped


def _integral_error(stepped, jumped, sys):
    """Largest |I difference| over t_s (max|x| at the start, f0): the integral per sample's size."""
    scale = sys.t_s * max(float(np.max(stepped.divergence_bound)) / fs.DIVERGENCE_FACTOR, sys.f0)
    return float(np.max(np.abs(stepped.integral - jumped.integral))) / scale


def _assert_same(stepped, jumped, sys, rtol):
    assert np.array_equal(stepped.stop_index, jumped.stop_index)
    assert np.array_equal(stepped.diverge_index, jumped.diverge_index)
    scale = np.maximum(np.maximum(np.abs(stepped.x), np.abs(stepped.v) / sys.omega_loop), sys.f0)
    assert np.max(np.abs(stepped.x - jumped.x) / scale) <= rtol
    assert np.max(np.abs(stepped.v - jumped.v) / sys.omega_loop / scale) <= rtol
    # the integral I = t_s sum x_j counts the skipped samples (position_sum)
    assert _integral_error(stepped, jumped, sys) <= rtol


def _random_system(rng):
    p = 10 ** rng.uniform(-4, math.log10(0.02))  # below 1e-4 the boundary search needs more than its horizon
    t_s = 10 ** rng.uniform(-4, -1)
    m = 10 ** rng.uniform(-2, 1)
    k_p = p * m / t_s**2
    kind = rng.integers(3)
    b = m / t_s * 0.2 * math.sqrt(p) * rng.uniform(0.0, 1.0) if kind == 1 else 0.0  # below the NS limit
    k_d = m / t_s * rng.uniform(0.0, 0.5) * p if kind == 2 else 0.0
    return fs.SampledOscillator(m, 1e-3 * k_p * rng.uniform(0.5, 2.0), k_p, t_s, b=b, k_d=k_d)


def test_random_systems_stop_and_diverge_at_the_same_samples(engine):
    rng = np.random.default_rng(18)
    worst_short, worst_rest, worst_integral = 0.0, 0.0, 0.0
    for _ in range(12 if engine == "numba" else 4):  # the numpy engine steps ~100x slower: the first 4
        sys = _random_system(rng)
        crit = fs.analysis.critical_initial_position(sys, rtol=1e-4) if sys.b == 0 and sys.k_d == 0 else None
        top = 2.0 * crit if crit is not None else 200 * sys.f0
        x0 = np.concatenate([np.linspace(1.01, top / sys.f0, 300) * sys.f0, -np.linspace(1.2, 30, 50) * sys.f0])
        v0 = np.concatenate([np.zeros(300), rng.normal(0, 5, 50) * sys.f0 * sys.omega_loop])
        half_cycle = math.pi / math.sqrt(sys.p)
        # 40 half cycles: every state agrees to rounding
        stepped, jumped = _both(sys, x0, v0, n_samples=int(40 * half_cycle), engine=engine)
        _assert_same(stepped, jumped, sys, rtol=1e-9)
        scale = np.maximum(np.abs(stepped.x), sys.f0)
        worst_short = max(worst_short, float(np.max(np.abs(stepped.x - jumped.x) / scale)))
        worst_integral = max(worst_integral, _integral_error(stepped, jumped, sys))
        # 300 half cycles with a low bound (the jumps' divergence guard is exercised): the same
        # decisions; rest positions agree to rounding. Moving states are not compared: near the
        # unstable orbit a rounding difference grows like q^n, in stepping as much as in jumps.
        stepped, jumped = _both(
            sys, x0, v0, n_samples=min(int(300 * half_cycle), 200_000), divergence_factor=3.0, engine=engine
        )
        assert np.array_equal(stepped.stop_index, jumped.stop_index)
        assert np.array_equal(stepped.diverge_index, jumped.diverge_index)
        rest = stepped.stopped
        worst_rest = max(worst_rest, float(np.max(np.abs(stepped.x[rest] - jumped.x[rest])) / sys.f0))
        if crit is not None:
            assert stepped.stopped.any() and stepped.diverged.any()  # both outcomes are exercised
    # rest positions after up to 300 half cycles: runs just below the boundary spend many half
    # cycles near the unstable orbit
    # measured (numba, 12 systems; numpy, the first 4): 2.6e-11, 4.0e-12 (40 half cycles), 5.0e-9,
    # 1.6e-9 f0 (rest positions), 2.0e-12, 1.7e-12 (integral, in t_s max(|x0|, f0))
    assert worst_short < 1e-10 and worst_rest < 1e-8 and worst_integral < 1e-11


def test_starts_on_reversal_ties_and_at_the_horizon(engine):
    """Reversals that fall just on a sampling instant, and horizons that end inside a jump."""
    sys = fs.SampledOscillator(1.0, 1e-6, 1e-4, 1.0)  # p = 1e-4: 314 samples per half cycle
    # velocity zero exactly at a sample: start at rest (the first period starts the motion)
    x0 = np.linspace(1.001, 150.0, 2001) * sys.f0
    for n in (1, 7, 313, 314, 315, 5000):
        stepped, jumped = _both(sys, x0, n_samples=n, engine=engine)
        _assert_same(stepped, jumped, sys, rtol=1e-9)


def test_systems_that_cannot_jump_give_identical_bits(engine):
    short = 0.1 if engine == "numba" else 0.3  # below the engine's threshold of samples per half cycle
    assert math.pi / math.sqrt(short) < (MIN_HALF_CYCLE_SAMPLES if engine == "numba" else NUMPY_MIN_HALF_CYCLE_SAMPLES)
    for sys in (
        fs.SampledOscillator(1.0, 1e-5, 1e-4, 1.0, delay=1),
        fs.SampledOscillator(1.0, 1e-5, 1e-4, 1.0, k=2e-4),
        fs.SampledOscillator(1.0, 1e-2 * short, short, 1.0),
    ):
        x0 = np.linspace(1.1, 20, 200) * sys.f0
        stepped, jumped = _both(sys, x0, n_samples=3000, engine=engine)
        assert np.array_equal(stepped.x, jumped.x) and np.array_equal(stepped.stop_index, jumped.stop_index)
        assert np.array_equal(stepped.integral, jumped.integral)


def test_the_numpy_engine_jumps_short_half_cycles_exactly():
    """The numpy engine jumps from 8 samples per half cycle on (its loop costs per period for
    all runs): there JUMP_MARGIN leaves only a few periods to skip, and ties are frequent."""
    rng = np.random.default_rng(8)
    worst = 0.0
    for p in np.geomspace((math.pi / 19.5) ** 2, (math.pi / NUMPY_MIN_HALF_CYCLE_SAMPLES) ** 2, 6):
        sys = fs.SampledOscillator(1.0, 1e-2 * p * rng.uniform(0.5, 2.0), p, 1.0)
        crit = fs.analysis.critical_initial_position(sys, rtol=1e-4)
        x0 = np.concatenate([np.linspace(1.01 * sys.f0, 3.0 * crit, 300), -np.linspace(1.2, 8, 40) * sys.f0])
        v0 = np.concatenate([np.zeros(300), rng.normal(0, 3, 40) * sys.f0 * sys.omega_loop])
        stepped, jumped = _both(sys, x0, v0, n_samples=int(40 * math.pi / math.sqrt(p)), engine="numpy")
        assert not np.array_equal(stepped.x, jumped.x)  # other roundings: the runs did jump
        assert stepped.stopped.any() and (~stepped.stopped).any()  # both sides of the boundary
        _assert_same(stepped, jumped, sys, rtol=1e-10)
        scale = np.maximum(np.abs(stepped.x), sys.f0)
        worst = max(worst, float(np.max(np.abs(stepped.x - jumped.x) / scale)), _integral_error(stepped, jumped, sys))
    assert worst <= 1e-10  # measured 5.5e-11 (states and integral, 6 gains from 8 to 19.5 samples per half cycle)


def test_jumps_flag_is_checked():
    sys = fs.SampledOscillator(1.0, 1e-5, 1e-4, 1.0)
    with pytest.raises(TypeError, match="jumps"):
        fs.simulate_batch(sys, [2e-1], n_samples=10, jumps="yes")


@pytest.mark.parametrize("stiction_ratio", [1.5, 3.0])
def test_stiction_systems_jump_to_the_same_results(stiction_ratio, engine):
    """Stiction f_S > f_C acts only at rest (the stick test at a reversal sample, which a jump
    never skips), so the jumps stay exact with it: the same samples and states as stepping."""
    sys = fs.SampledOscillator(1.0, 1e-3 * 0.005, 0.005, 1.0, f_S=stiction_ratio * 1e-3 * 0.005)  # p = 0.005
    assert math.pi / math.sqrt(sys.p) >= MIN_HALF_CYCLE_SAMPLES  # the runs do jump
    x0 = np.linspace(1.01, 60.0, 400) * sys.f0
    stepped, jumped = _both(sys, x0, n_samples=int(40 * math.pi / math.sqrt(sys.p)), engine=engine)
    assert stepped.stopped.any() and (~stepped.stopped).any()
    assert not np.array_equal(stepped.x, jumped.x)  # other roundings: the runs did jump
    _assert_same(stepped, jumped, sys, rtol=1e-10)  # measured 1.1e-11 (f_S = 1.5 f_C), 7.7e-12 (3 f_C)


@pytest.mark.requires_numba
def test_both_engines_jump_alike_and_count_the_skipped_samples_in_the_integral():
    """The disk at 1 kHz (166 samples per half cycle): the numpy engine's jumps give the numba
    engine's samples and states, and BatchResult.integral = t_s sum x_j includes the samples a
    jump skipped (it once kept only the stepped ones: off by up to 100 %)."""
    base = fs.parameters.disk_model(tau_C=1.48e-3, delay=0)
    sys = fs.SampledOscillator(base.m, base.f_C, base.k_p, 1e-3)
    x0 = np.linspace(1.05, 120.0, 300) * sys.f0
    numba_stepped, numba_jumped = _both(sys, x0, n_samples=30000, engine="numba")
    numpy_stepped, numpy_jumped = _both(sys, x0, n_samples=30000, engine="numpy")
    assert numba_jumped.stopped.any() and not numba_jumped.diverged.any()
    for result in (numba_jumped, numpy_stepped, numpy_jumped):
        _assert_same(numba_stepped, result, sys, rtol=1e-9)
    # measured: numpy and numba jumps agree to 0 (the same kernels, the same roundings here)
    assert _integral_error(numba_jumped, numpy_jumped, sys) <= 1e-12
    assert np.max(np.abs(numba_jumped.x - numpy_jumped.x)) <= 1e-12 * sys.f0


@pytest.mark.requires_numba
def test_advance_periods_takes_the_jumps_keyword():
    """advance_periods (the analysis' building block) jumps on numba by default: to rounding of
    stepping; jumps=False gives the numpy engine's bits; the flag is checked."""
    from fricsym.simulation.batch import advance_periods

    base = fs.parameters.disk_model(tau_C=1.48e-3, delay=0)
    sys = fs.SampledOscillator(base.m, base.f_C, base.k_p, 1e-3)
    x = np.linspace(2.0, 100.0, 50) * sys.f0
    jumped = advance_periods(sys, x, 0.0, 5000, engine="numba")
    stepped = advance_periods(sys, x, 0.0, 5000, engine="numba", jumps=False)
    reference = advance_periods(sys, x, 0.0, 5000, engine="numpy")
    assert np.array_equal(stepped[0], reference[0]) and np.array_equal(stepped[1], reference[1])
    assert not np.array_equal(jumped[0], stepped[0])  # the runs did jump
    assert np.max(np.abs(jumped[0] - stepped[0])) <= 1e-10 * sys.f0  # measured 7.9e-12 f0
    with pytest.raises(TypeError, match="jumps must be True or False"):
        advance_periods(sys, x, 0.0, 5, jumps="no")
