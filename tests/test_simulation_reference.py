"""The exact simulator against independent integrators (solve_ivp mode machine, RK4, tanh)."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from fricsym.simulation import SampledOscillator, simulate, simulate_reference, simulate_rk4, simulate_smooth

DISK = SampledOscillator(m=4.31e-5, f_C=1.48e-3, k_p=15.46e-3, t_s=0.01)


@st.composite
def systems_and_states(draw):
    t_s = 10 ** draw(st.floats(-4.0, 0.0))
    m = 10 ** draw(st.floats(-6.0, 3.0))
    f0 = 10 ** draw(st.floats(-4.0, 0.0))  # [m]: micro to macro positioning
    p = draw(st.floats(0.01, 3.0))
    kappa = draw(st.one_of(st.just(0.0), st.floats(1e-6, 2.0), st.floats(40.0, 400.0)))
    sys = SampledOscillator.from_dimensionless(
        p,
        p * f0,
        t_s,
        m=m,
        delta=draw(st.one_of(st.just(0.0), st.floats(1e-8, 2.0))),
        kappa=kappa,
        d=draw(st.one_of(st.just(0.0), st.floats(0.0, 1.5))),
        delay=draw(st.sampled_from([0, 1])),
    )
    x0 = f0 * draw(st.floats(-30.0, 30.0))
    # no sub-ulp velocities (e.g. 1e-215 at x0 = f0): there the two simulators' stop samples
    # differ by rounding alone, which is not what this test is about
    v0 = f0 * sys.omega_n * draw(st.one_of(st.just(0.0), st.floats(-2.0, 2.0).filter(lambda r: abs(r) > 1e-9)))
    n_samples = 40 if kappa < 10 else 8  # a stiff spring: several reversals per period
    return sys, x0, v0, n_samples


def _compare(exact, ref, rtol):
    sys = exact.system
    x_scale = np.maximum.accumulate(np.maximum(np.abs(exact.x), sys.f0))
    v_scale = np.maximum.accumulate(np.maximum(np.abs(exact.v), sys.f0 * sys.omega_loop))  # v errors ~ omega x errors
    bounded = x_scale <= 1e4 * x_scale[0]  # compare while the motion is bounded
    assert np.all(np.abs(exact.x - ref.x)[bounded] <= rtol * x_scale[bounded])
    assert np.all(np.abs(exact.v - ref.v)[bounded] <= rtol * v_scale[bounded])
    return bounded


@settings(settings.get_profile("cheap"))
@given(case=systems_and_states())
def test_exact_matches_solve_ivp_mode_machine(case):
    sys, x0, v0, n_samples = case
    exact = simulate(sys, x0, v0, n_samples=n_samples)
    ref = simulate_reference(sys, x0, v0, n_samples=n_samples, rtol=1e-12)
    bounded = _compare(exact, ref, 1e-9)
    if bounded.all():
        assert exact.stop_index == ref.stop_index
        assert len(exact.reversal_times) == len(ref.reversal_times)
        assert np.allclose(exact.reversal_times, ref.reversal_times, rtol=0, atol=1e-9 * sys.t_s * n_samples)
        assert np.array_equal(exact.reversal_sticks, ref.reversal_sticks)


def test_several_reversals_per_period_match_the_reference():
    sys = SampledOscillator(m=1.0, f_C=0.02, k_p=1.0, t_s=1.0, b=0.01, k=400.0)
    exact = simulate(sys, 1.0, 0.0, n_samples=8)
    ref = simulate_reference(sys, 1.0, 0.0, n_samples=8)
    _compare(exact, ref, 1e-9)
    per_period = np.bincount((exact.reversal_times / sys.t_s).astype(int), minlength=8)
    assert per_period.max() >= 5
    assert np.allclose(exact.reversal_times, ref.reversal_times, rtol=0, atol=1e-9)
    # dense outputs agree between samples too
    t = np.linspace(0.0, exact.t_end, 777)
    assert np.allclose(exact.dense(t)[0], ref.dense(t)[0], rtol=0, atol=1e-9)


@pytest.mark.parametrize("x0, stops", [(1.288, True), (1.301, False)])
def test_reference_reproduces_the_thesis_disk_split(x0, stops):
    exact = simulate(DISK, x0, n_samples=700)
    ref = simulate_reference(DISK, x0, n_samples=700)
    _compare(exact, ref, 1e-9)
    assert exact.stopped == ref.stopped == stops
    assert exact.stop_index == ref.stop_index


def test_rk4_agrees_before_the_stop_and_chatters_and_creeps_after_it():
    x0 = 1.2
    exact = simulate(DISK, x0, n_samples=400)
    rk4 = simulate_rk4(DISK, x0, n_samples=400, steps_per_sample=100)
    j_stop = exact.stop_index
    assert j_stop is not None and not rk4.stopped
    before = np.abs(rk4.x - exact.x)[:j_stop].max()
    assert before < 1e-3 * x0
    h = DISK.t_s / 100
    after_v = np.abs(rk4.v[j_stop:])
    assert np.all(after_v > 0.0)  # never at rest
    assert after_v.max() <= 2.0 * DISK.f_C * h / DISK.m  # chattering of about f_C h/m about v = 0
    # the held force -k_p x_j < f_C cannot move the exact body, but RK4 ratchets along it:
    # the position creeps monotonically towards the target while the exact body rests
    assert np.all(np.sign(np.diff(rk4.x[j_stop:])) == np.sign(-exact.x[j_stop]))
    creep = np.abs(rk4.x[-1] - exact.x[-1])
    assert creep > 5.0 * before


def test_smooth_friction_converges_as_epsilon_shrinks_but_never_sticks():
    x0 = 1.2
    exact = simulate(DISK, x0, n_samples=250)
    v_scale = x0 * DISK.omega_n
    errors = []
    for eps_ratio in (1e-2, 1e-3):
        smooth = simulate_smooth(DISK, x0, n_samples=250, epsilon=eps_ratio * v_scale)
        errors.append(np.abs(smooth.x - exact.x)[: exact.stop_index].max())
        assert not smooth.stopped and np.abs(smooth.v[-20:]).max() > 0.0
    assert errors[1] < 0.5 * errors[0]
    assert errors[1] < 0.02 * x0


@pytest.mark.parametrize("func", [simulate_reference, simulate_rk4])
def test_references_reject_bad_arguments(func):
    with pytest.raises(ValueError, match="x0"):
        func(DISK, math.nan, n_samples=3)
    with pytest.raises(ValueError, match="n_samples"):
        func(DISK, 1.0, n_samples=-1)
    with pytest.raises(ValueError, match="x_prev"):
        func(DISK, 1.0, n_samples=3, x_prev=1.0)
    with pytest.raises(ValueError, match="steps_per_sample"):
        simulate_rk4(DISK, 1.0, n_samples=3, steps_per_sample=0)
    with pytest.raises(ValueError, match="epsilon"):
        simulate_smooth(DISK, 1.0, n_samples=3, epsilon=0.0)
    with pytest.raises(ValueError, match="rtol"):
        simulate_reference(DISK, 1.0, n_samples=3, rtol=-1.0)
    with pytest.raises(ValueError, match="method"):
        simulate_reference(DISK, 1.0, n_samples=3, method="Euler")
