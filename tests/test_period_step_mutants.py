"""The core period step's documented constants, checked at their edges (what the mutation pass needs).

``tests/mutation.py`` changes one constant or comparison of ``fricsym/core/period.py`` at a
time; these cases fail when the stick tolerance, the snap tolerance or the piece budget is
not the documented value. Each is a hand-built motion whose exact answer is derived in the
test from the equations of motion, not from the package.
"""

import math

import numpy as np
import pytest

from fricsym.core import period

NO_RECORD = np.zeros((0, period.REC_WIDTH))


def _interval(x, v, f_u, plant, f_stick, duration=1.0):
    """One call of step_interval over ``duration`` on plant = (m, f_C, b, k, t_s), without records."""
    pc = period.period_constants(*plant)
    if duration == pc.t_s:
        g, gp, big_g = pc.g, pc.gp, pc.big_g
    else:
        g, gp, big_g = period.flow_coefficients(pc.alpha, pc.w2, pc.beta2, duration)
    x1, v1, _, ok = period.step_interval(x, v, f_u, 0.0, duration, g, gp, big_g, f_stick, pc, False, NO_RECORD, 0)
    return x1, v1, ok


@pytest.mark.parametrize("f_C", [1.0, 0.37, 250.0])
def test_the_stick_tolerance_is_1e_12_relative(f_C):
    """|f_u| <= f_C + 1e-12 (f_C + |f_u|) sticks (k = 0): the bound is f_C (1 + 2e-12) to first order."""
    assert period.sticks(f_C * (1 + 1.0e-12), 0.0, 0.0, f_C)  # inside the documented tolerance
    assert period.sticks(-f_C * (1 + 1.9e-12), 0.0, 0.0, f_C)
    assert not period.sticks(f_C * (1 + 2.2e-12), 0.0, 0.0, f_C)  # beyond it: slides
    assert not period.sticks(-f_C * (1 + 3e-12), 0.0, 0.0, f_C)
    # the spring term counts in the scale: with k x = 3 f_C the bound is f_u = k x + f_C (1 + 8e-12)
    kx = 3.0 * f_C
    assert period.sticks(kx + f_C * (1 + 4.5e-12), 1.0, kx, f_C)
    assert not period.sticks(kx + f_C * (1 + 9.5e-12), 1.0, kx, f_C)


# b = k = 0, m = 1, f_C = 1, f_u = 3: moving left (s = -1) the body decelerates at 4 m/s^2, so
# v(t) = v0 + 4 t vanishes at t* = -v0/4; it breaks away (|f_u| > f_C) and moves right at 2 m/s^2.
_BREAKAWAY = (1.0, 1.0, 0.0, 0.0, 1.0)


@pytest.mark.parametrize("gap", [1.5e-12, 3e-12, 1e-9])
def test_a_zero_more_than_1e_12_t_s_before_the_end_is_a_reversal_inside_the_period(gap):
    x1, v1, ok = _interval(0.0, -4.0 * (1.0 - gap), 3.0, _BREAKAWAY, 1.0)
    assert ok
    assert v1 == pytest.approx(2.0 * gap, rel=1e-3)  # the reversal's rest of the period: v = 2 gap
    assert x1 == pytest.approx(-2.0 * (1.0 - gap) ** 2, rel=1e-12)


@pytest.mark.parametrize("gap", [0.5e-12, 0.9e-12, -0.9e-12])
def test_a_zero_within_1e_12_t_s_of_the_end_is_placed_on_it(gap):
    x1, v1, ok = _interval(0.0, -4.0 * (1.0 - gap), 3.0, _BREAKAWAY, 1.0)
    assert ok and v1 == 0.0
    assert x1 == pytest.approx(-2.0, rel=1e-11)


@pytest.mark.parametrize("t_s", [0.01, 2.0])
def test_the_snap_window_scales_with_the_sampling_time(t_s):
    plant = (1.0, 1.0, 0.0, 0.0, t_s)
    _, v_in, _ = _interval(0.0, -4.0 * t_s * (1.0 - 0.5e-12), 3.0, plant, 1.0, duration=t_s)
    _, v_out, _ = _interval(0.0, -4.0 * t_s * (1.0 - 1.5e-12), 3.0, plant, 1.0, duration=t_s)
    assert v_in == 0.0
    assert v_out == pytest.approx(2.0 * 1.5e-12 * t_s, rel=1e-3)


def _frictionless_zeros(n_zeros):
    """m = 1, f_C = 0, b = 0, omega = pi (n + 1/2) / t_s, from rest at x = 1: zeros at j/(n + 1/2), j = 1..n."""
    omega = math.pi * (n_zeros + 0.5)
    return _interval(1.0, 0.0, 0.0, (1.0, 0.0, 0.0, omega**2, 1.0), 0.0)


def test_the_piece_budget_allows_max_pieces_minus_one_zeros():
    x1, v1, ok = _frictionless_zeros(99_999)
    assert ok
    # after n zeros and half a half-cycle more: x = (-1)^n cos(pi/2) = 0, v = -omega (-1)^n sin(pi/2)
    omega = math.pi * (99_999 + 0.5)
    assert abs(x1) < 1e-6 and v1 == pytest.approx(omega, rel=1e-9)


def test_the_piece_budget_fails_at_max_pieces_zeros():
    *_, ok = _frictionless_zeros(100_000)
    assert not ok


def test_the_default_divergence_bound_is_1e3_to_the_sample():
    """A run whose first sample beyond 1e3 x0 lies within 0.1 % of the bound is flagged there.

    The frictionless undamped loop (p = 0.6) is linear, z_j = W^j z_0, so the samples of a start
    (1, c omega) are those of (1, 0) plus c times those of (0, omega) (two runs with a far bound);
    c is picked on a fine grid so that the first sample beyond 1000 has a size below 1000.9, and
    the default run must stop exactly there (a bound of 1001 would flag a later sample).
    """
    import fricsym as fs

    sys = fs.SampledOscillator(m=1.0, f_C=0.0, k_p=0.6, t_s=1.0)  # f0 = 0: the scale is max(x0, |v0|/omega) = 1
    omega = sys.omega_loop
    from_x = fs.simulate(sys, 1.0, 0.0, n_samples=80, divergence_factor=1e12)
    from_v = fs.simulate(sys, 0.0, omega, n_samples=80, divergence_factor=1e12)
    c = np.linspace(0.0, 0.9, 4001)[:, None]
    sizes = np.maximum(np.abs(from_x.x + c * from_v.x), np.abs(from_x.v + c * from_v.v) / omega)
    first = np.argmax(sizes > 1000.0, axis=1)
    at_first = sizes[np.arange(c.size), first]
    close = np.flatnonzero((at_first > 1000.1) & (at_first < 1000.9))
    assert close.size, "no start on the grid puts the crossing within 0.1 % of the bound"
    pick = close[0]
    run = fs.simulate(sys, 1.0, float(c[pick, 0]) * omega, n_samples=80)
    assert run.diverged and run.diverge_index == first[pick]


@pytest.mark.parametrize("tau", [0.3, 1.0, 2.5])
def test_flow_coefficients_of_a_pure_damper_and_a_pure_spring_at_unit_rates(tau):
    """alpha = 1 with k = 0, and w2 = 1 with b = 0: the double-integrator shortcut must not take them.

    y'' + 2 y' = 0: g = (1 - e^{-2 tau})/2, g' = e^{-2 tau}, G = (2 tau - 1 + e^{-2 tau})/4;
    y'' + y = 0: g = sin tau, g' = cos tau, G = 1 - cos tau.
    """
    e = math.exp(-2.0 * tau)
    damper = period.flow_coefficients(1.0, 0.0, 1.0, tau)
    np.testing.assert_allclose(damper, ((1 - e) / 2, e, (2 * tau - 1 + e) / 4), rtol=1e-13)
    spring = period.flow_coefficients(0.0, 1.0, -1.0, tau)
    np.testing.assert_allclose(spring, (math.sin(tau), math.cos(tau), 1 - math.cos(tau)), rtol=1e-13)


def test_a_latency_run_records_its_pieces_at_their_times():
    """With latency the period is two intervals; the second starts at t_j + tau: the dense output
    must pass through every sample and the reversals lie in order inside the run."""
    import fricsym as fs

    sys = fs.SampledOscillator(m=1.0, f_C=0.1, k_p=1.0, t_s=1.0, latency=0.3)
    run = fs.simulate(sys, 3.0, 0.0, n_samples=30)
    x_dense, v_dense = run.dense(run.t)
    np.testing.assert_allclose(x_dense, run.x, rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(v_dense, run.v, rtol=1e-12, atol=1e-12)
    times = run.reversal_times
    assert times.size > 3 and np.all(np.diff(times) > 0) and 0.0 < times[0] and times[-1] <= run.t[-1]
