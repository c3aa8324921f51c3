"""Half-cycle jumps give the results of stepping every period (numba engine)."""
import math

import numpy as np
import pytest

import fricsym as fs
from fricsym.core.jump import MIN_HALF_CYCLE_SAMPLES

pytestmark = pytest.mark.requires_numba


def _both(sys, x0, v0=0.0, n_samples=4000, divergence_factor=fs.DIVERGENCE_FACTOR):
    kwargs = dict(n_samples=n_samples, engine="numba", divergence_factor=divergence_factor)
    stepped = fs.simulate_batch(sys, x0, v0, jumps=False, **kwargs)
    jumped = fs.simulate_batch(sys, x0, v0, jumps=True, **kwargs)
    return stepped, jumped


def _assert_same(stepped, jumped, sys, rtol):
    assert np.array_equal(stepped.stop_index, jumped.stop_index)
    assert np.array_equal(stepped.diverge_index, jumped.diverge_index)
    scale = np.maximum(np.maximum(np.abs(stepped.x), np.abs(stepped.v) / sys.omega_loop), sys.f0)
    assert np.max(np.abs(stepped.x - jumped.x) / scale) <= rtol
    assert np.max(np.abs(stepped.v - jumped.v) / sys.omega_loop / scale) <= rtol


def _random_system(rng):
    p = 10 ** rng.uniform(-4, math.log10(0.02))  # below 1e-4 the boundary search needs more than its horizon
    t_s = 10 ** rng.uniform(-4, -1)
    m = 10 ** rng.uniform(-2, 1)
    k_p = p * m / t_s**2
    kind = rng.integers(3)
    b = m / t_s * 0.2 * math.sqrt(p) * rng.uniform(0.0, 1.0) if kind == 1 else 0.0  # below the NS limit
    k_d = m / t_s * rng.uniform(0.0, 0.5) * p if kind == 2 else 0.0
    return fs.SampledOscillator(m, 1e-3 * k_p * rng.uniform(0.5, 2.0), k_p, t_s, b=b, k_d=k_d)


def test_random_systems_stop_and_diverge_at_the_same_samples():
    rng = np.random.default_rng(18)
    worst_short, worst_rest = 0.0, 0.0
    for _ in range(12):
        sys = _random_system(rng)
        crit = fs.analysis.critical_initial_position(sys, rtol=1e-4) if sys.b == 0 and sys.k_d == 0 else None
        top = 2.0 * crit if crit is not None else 200 * sys.f0
        x0 = np.concatenate([np.linspace(1.01, top / sys.f0, 300) * sys.f0, -np.linspace(1.2, 30, 50) * sys.f0])
        v0 = np.concatenate([np.zeros(300), rng.normal(0, 5, 50) * sys.f0 * sys.omega_loop])
        half_cycle = math.pi / math.sqrt(sys.p)
        # 40 half cycles: every state agrees to rounding
        stepped, jumped = _both(sys, x0, v0, n_samples=int(40 * half_cycle))
        _assert_same(stepped, jumped, sys, rtol=1e-9)
        scale = np.maximum(np.abs(stepped.x), sys.f0)
        worst_short = max(worst_short, float(np.max(np.abs(stepped.x - jumped.x) / scale)))
        # 300 half cycles with a low bound (the jumps' divergence guard is exercised): the same
        # decisions; rest positions agree to rounding. Moving states are not compared: near the
        # unstable orbit a rounding difference grows like q^n, in stepping as much as in jumps.
        stepped, jumped = _both(sys, x0, v0, n_samples=min(int(300 * half_cycle), 200_000), divergence_factor=3.0)
        assert np.array_equal(stepped.stop_index, jumped.stop_index)
        assert np.array_equal(stepped.diverge_index, jumped.diverge_index)
        rest = stepped.stopped
        worst_rest = max(worst_rest, float(np.max(np.abs(stepped.x[rest] - jumped.x[rest])) / sys.f0))
        if crit is not None:
            assert stepped.stopped.any() and stepped.diverged.any()  # both outcomes are exercised
    # measured 2.6e-11 (40 half cycles) and 5.0e-9 f0 (rest positions after up to 300 half cycles,
    # where runs just below the boundary spend many half cycles near the unstable orbit)
    assert worst_short < 1e-10 and worst_rest < 1e-8


def test_starts_on_reversal_ties_and_at_the_horizon():
    """Reversals that fall just on a sampling instant, and horizons that end inside a jump."""
    sys = fs.SampledOscillator(1.0, 1e-6, 1e-4, 1.0)  # p = 1e-4: 314 samples per half cycle
    # velocity zero exactly at a sample: start at rest (the first period starts the motion)
    x0 = np.linspace(1.001, 150.0, 2001) * sys.f0
    for n in (1, 7, 313, 314, 315, 5000):
        stepped, jumped = _both(sys, x0, n_samples=n)
        _assert_same(stepped, jumped, sys, rtol=1e-9)


def test_systems_that_cannot_jump_give_identical_bits():
    for sys in (fs.SampledOscillator(1.0, 1e-5, 1e-4, 1.0, delay=1),
                fs.SampledOscillator(1.0, 1e-5, 1e-4, 1.0, k=2e-4),
                fs.SampledOscillator(1.0, 1e-3, 0.1, 1.0)):  # p = 0.1: below MIN_HALF_CYCLE_SAMPLES
        x0 = np.linspace(1.1, 20, 200) * sys.f0
        stepped, jumped = _both(sys, x0, n_samples=3000)
        assert np.array_equal(stepped.x, jumped.x) and np.array_equal(stepped.stop_index, jumped.stop_index)
    assert math.pi / math.sqrt(0.1) < MIN_HALF_CYCLE_SAMPLES


def test_jumps_flag_is_checked():
    sys = fs.SampledOscillator(1.0, 1e-5, 1e-4, 1.0)
    with pytest.raises(TypeError, match="jumps"):
        fs.simulate_batch(sys, [2e-1], n_samples=10, jumps="yes")


@pytest.mark.parametrize("stiction_ratio", [1.5, 3.0])
def test_stiction_systems_jump_to_the_same_results(stiction_ratio):
    """Stiction f_S > f_C acts only at rest (the stick test at a reversal sample, which a jump
    never skips), so the jumps stay exact with it: the same samples and states as stepping."""
    sys = fs.SampledOscillator(1.0, 1e-3 * 0.005, 0.005, 1.0, f_S=stiction_ratio * 1e-3 * 0.005)  # p = 0.005
    assert math.pi / math.sqrt(sys.p) >= MIN_HALF_CYCLE_SAMPLES  # the runs do jump
    x0 = np.linspace(1.01, 60.0, 400) * sys.f0
    stepped, jumped = _both(sys, x0, n_samples=int(40 * math.pi / math.sqrt(sys.p)))
    assert stepped.stopped.any() and (~stepped.stopped).any()
    assert not np.array_equal(stepped.x, jumped.x)  # other roundings: the runs did jump
    _assert_same(stepped, jumped, sys, rtol=1e-10)  # measured 1.1e-11 (f_S = 1.5 f_C), 7.7e-12 (3 f_C)
