"""The tests' oracle (tests/oracle.py) against the package's simulator, on every variant.

The oracle is written from the model's equations alone; the package's ``simulate`` is the
ground truth the rest of the suite checks against it. Both are exact, so they agree to
rounding: the tolerance below is pinned to the measured error.
"""

from __future__ import annotations

import math

import numpy as np
import oracle
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from strategies import systems

import fricsym as fs

# measured worst error (positions and velocities, relative to the run's largest |x| and that
# times omega_loop): 1.8e-14 on the examples below, 2.9e-12 on 200 random variant systems of
# the same ranges run for 200 samples; tolerance 3.5x the larger
AGREEMENT = 1e-11


@settings(settings.get_profile("costly"))
@given(
    sys=systems(kappa=st.one_of(st.just(0.0), st.floats(1e-6, 2.0), st.floats(50.0, 200.0)), variants=True),
    start=st.tuples(st.floats(-20.0, 20.0), st.floats(-2.0, 2.0), st.booleans(), st.floats(-20.0, 20.0)),
)
def test_oracle_equals_simulate_on_every_variant(sys, start):
    x0_f0, v0_rate, moving, x_prev_f0 = start
    x0 = x0_f0 * sys.f0
    v0 = v0_rate * sys.f0 * sys.omega_n if moving else 0.0
    x_prev = x_prev_f0 * sys.f0 if sys.holds_previous_sample else None
    n = 120
    traj = fs.simulate(sys, x0, v0, n_samples=n, x_prev=x_prev)
    run = oracle.simulate(sys, x0, v0, n_samples=n, x_prev=x_prev)
    assert run.stop_index == (traj.stop_index if traj.stopped else None)
    samples = len(run.x)
    scale = max(np.max(np.abs(traj.x)), sys.f0)
    assert np.max(np.abs(traj.x[:samples] - run.x)) <= AGREEMENT * scale
    assert np.max(np.abs(traj.v[:samples] - run.v)) <= AGREEMENT * scale * sys.omega_loop
    np.testing.assert_allclose(
        traj.integral[:samples], run.integral, rtol=0, atol=AGREEMENT * scale * sys.t_s * (n + 1)
    )


def test_velocity_zeros_are_the_reversals():
    sys = fs.SampledOscillator.from_dimensionless(0.4, 0.04, t_s=0.01, delta=0.1, kappa=0.3)
    traj = fs.simulate(sys, 0.25, n_samples=400)
    run = oracle.simulate(sys, 0.25, n_samples=400)
    assert traj.stopped and run.stop_index == traj.stop_index and run.zeros == 3
    np.testing.assert_allclose(run.zero_times, traj.reversal_times, rtol=1e-12)


def test_interval_of_a_stiff_spring_finds_every_zero():
    """Many velocity zeros in one period (k t_s^2/m = 900): the cell grid misses none."""
    loop = oracle.Loop(m=1.0, f_C=0.01, k_p=1.0, t_s=1.0, k=900.0)
    x, v, zeros = oracle.interval(loop, 1.0, 0.0, 0.0, 1.0)
    # free decay of m x'' + k x + f_C sgn(x') = 0: each half cycle (pi/30 s) loses 2 f_C/k
    half = math.pi / 30.0
    expected = [half * (n + 1) for n in range(int(1.0 / half))]
    assert len(zeros) == len(expected)
    np.testing.assert_allclose(zeros, expected, rtol=1e-12)
    # the closed form of thesis Eq. (2.24) about the centres (-1)^n f0, f0 = f_C/k
    f0, n = 0.01 / 900.0, len(zeros)
    phase = 30.0 * (1.0 - n * half)
    amplitude = 1.0 - (2 * n + 1) * f0
    assert x == pytest.approx((-1) ** n * (f0 + amplitude * math.cos(phase)), rel=1e-12)
    assert v == pytest.approx(-((-1) ** n) * 30.0 * amplitude * math.sin(phase), rel=1e-11)


def test_critical_position_brackets_and_checks_the_interval():
    with pytest.raises(AssertionError, match="not bracketed"):
        oracle.critical_position(lambda x0: x0 < 0.5, 2.0)
    with pytest.raises(AssertionError, match="not an interval"):
        oracle.critical_position(lambda x0: x0 < 0.95 or 0.99 < x0 < 1.0, 1.0, points=16)
    assert oracle.critical_position(lambda x0: x0 < 0.7, 0.75, widen=True, rtol=1e-9) == pytest.approx(0.7, rel=1e-9)
