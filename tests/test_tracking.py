"""Tracking a reference, friction compensation and the velocity estimate against the oracle.

The oracle (tests/oracle.py) writes u_j = k_p e_{j-d} + k_d (r'_{j-d} - v_hat_{j-d}) + k_i I_{j-d}
+ f_hat_C sgn(v_hat_{j-d}) from the equations; ``simulate``, both engines of ``simulate_batch`` and
``simulate_reference`` must agree with it on random systems with every variant.
"""

from __future__ import annotations

import math

import numpy as np
import oracle
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from strategies import references, systems

import fricsym as fs
from fricsym.simulation import simulate_reference, simulate_rk4

AGREEMENT = 1e-10  # of the run's scale max(|x - r|, |x|, f0) (and that times omega_loop for v)
N_SAMPLES = 60


def _start(sys, draw):
    x0 = draw(st.floats(-20.0, 20.0)) * sys.f0
    v0 = draw(st.floats(-2.0, 2.0)) * sys.f0 * sys.omega_n if draw(st.booleans()) else 0.0
    x_prev = draw(st.floats(-20.0, 20.0)) * sys.f0 if sys.holds_previous_sample and draw(st.booleans()) else None
    return x0, v0, x_prev


@st.composite
def cases(draw):
    sys = draw(systems(kappa=st.one_of(st.just(0.0), st.floats(1e-6, 2.0)), variants=True, tracking=True))
    return sys, draw(references(sys)), *_start(sys, draw)


def _scale(traj):
    return max(float(np.max(np.abs(traj.x))), traj.system.f0)


@settings(settings.get_profile("costly"))
@given(case=cases())
def test_simulate_equals_the_oracle(case):
    sys, reference, x0, v0, x_prev = case
    traj = fs.simulate(sys, x0, v0, n_samples=N_SAMPLES, reference=reference, x_prev=x_prev)
    run = oracle.simulate(sys, x0, v0, n_samples=N_SAMPLES, reference=reference, x_prev=x_prev)
    assert run.stop_index == (traj.stop_index if traj.stopped else None)
    n = len(run.x)
    scale = _scale(traj)
    assert np.max(np.abs(traj.x[:n] - run.x)) <= AGREEMENT * scale
    assert np.max(np.abs(traj.v[:n] - run.v)) <= AGREEMENT * scale * sys.omega_loop
    np.testing.assert_allclose(
        traj.integral[:n], run.integral, rtol=0, atol=AGREEMENT * scale * sys.t_s * (N_SAMPLES + 1)
    )


@pytest.mark.parametrize("engine", ["numpy", "numba"])
@settings(settings.get_profile("costly"))
@given(case=cases())
def test_both_engines_equal_the_oracle(engine, case):
    sys, reference, x0, v0, x_prev = case
    run = oracle.simulate(sys, x0, v0, n_samples=N_SAMPLES, reference=reference, x_prev=x_prev)
    batch = fs.simulate_batch(
        sys, [x0], v0, n_samples=N_SAMPLES, reference=reference, x_prev=x_prev, divergence_factor=1e300, engine=engine
    )
    last = run.stop_index if run.stop_index is not None else N_SAMPLES
    assert (int(batch.stop_index[0]) if batch.stopped[0] else None) == run.stop_index
    scale = max(float(np.max(np.abs(run.x))), sys.f0)
    assert abs(float(batch.x[0]) - run.x[last]) <= AGREEMENT * scale
    assert abs(float(batch.v[0]) - run.v[last]) <= AGREEMENT * scale * sys.omega_loop
    assert abs(float(batch.integral[0]) - run.integral[last]) <= AGREEMENT * scale * sys.t_s * (N_SAMPLES + 1)


@settings(settings.get_profile("slowest"))
@given(case=cases())
def test_simulate_reference_equals_the_oracle(case):
    sys, reference, x0, v0, x_prev = case
    n = 20  # solve_ivp is slow; its own tolerance (rtol 1e-12) bounds the agreement
    traj = simulate_reference(sys, x0, v0, n_samples=n, reference=reference, x_prev=x_prev)
    run = oracle.simulate(sys, x0, v0, n_samples=n, reference=reference, x_prev=x_prev)
    if run.stop_index is None or traj.stopped:
        m = min(len(run.x), len(traj.x))
        scale = _scale(traj)
        assert np.max(np.abs(traj.x[:m] - run.x[:m])) <= AGREEMENT * scale * 10 ** (len(run.zero_times) > 30)


def test_the_defaults_are_the_target_zero():
    sys = fs.SampledOscillator(1.0, 0.2, 3000.0, 0.01, b=0.5, k_d=20.0, f_S=0.3)
    plain = fs.simulate(sys, 0.013, n_samples=300)
    for reference in (None, 0.0, fs.Ramp(0.0, 0.0), fs.Ramp()):
        traj = fs.simulate(sys, 0.013, n_samples=300, reference=reference)
        np.testing.assert_array_equal(traj.x, plain.x)
        np.testing.assert_array_equal(traj.integral, plain.integral)
        assert traj.stop_index == plain.stop_index


def test_a_ramp_never_rests_and_pd_tracks_with_the_steady_error():
    sys = fs.SampledOscillator(1.0, 0.2, 3000.0, 0.01, b=0.5, k_d=20.0)
    speed = 0.05
    traj = fs.simulate(sys, 0.0, n_samples=3000, reference=fs.Ramp(0.0, speed))
    assert not traj.stopped and not traj.diverged
    error = speed * traj.t[-1] - traj.x[-1]
    assert error == pytest.approx((sys.f_C + sys.b * speed) / sys.k_p, rel=1e-9)
    for engine in ("numpy", "numba"):
        batch = fs.simulate_batch(sys, [0.0], n_samples=3000, reference=fs.Ramp(0.0, speed), engine=engine)
        assert batch.stop_index[0] == fs.NOT_REACHED and not batch.diverged[0]
        assert float(batch.x[0]) == pytest.approx(traj.x[-1], rel=1e-12)


def test_a_constant_target_is_the_shifted_regulation():
    """r = c without integral action: x - c regulates as x about 0 (up to the rounding of the shift)."""
    sys = fs.SampledOscillator(1.0, 0.2, 3000.0, 0.01, k_d=10.0)
    shifted = fs.simulate(sys, 0.5 + 0.013, n_samples=200, reference=0.5)
    plain = fs.simulate(sys, 0.013, n_samples=200)
    np.testing.assert_allclose(shifted.x - 0.5, plain.x, rtol=0, atol=1e-12)
    assert shifted.stop_index == plain.stop_index


def test_rk4_accepts_a_reference_and_rejects_compensation():
    sys = fs.SampledOscillator(1.0, 0.2, 3000.0, 0.01, b=0.5, k_d=20.0)
    traj = simulate_rk4(sys, 0.0, n_samples=50, reference=fs.Ramp(0.0, 0.05))
    exact = fs.simulate(sys, 0.0, n_samples=50, reference=fs.Ramp(0.0, 0.05))
    assert np.max(np.abs(traj.x - exact.x)) < 1e-2 * np.max(np.abs(exact.x))
    with pytest.raises(ValueError, match="compensation"):
        simulate_rk4(sys.with_(compensation=0.1), 0.0, n_samples=5)


@pytest.mark.parametrize(
    "changes, error, match",
    [
        ({"compensation": -0.1}, ValueError, "compensation"),
        ({"compensation": math.inf}, ValueError, "compensation"),
        ({"velocity": "estimated"}, ValueError, "velocity"),
        ({"velocity": 1}, TypeError, "velocity"),
    ],
)
def test_bad_tracking_parameters(changes, error, match):
    with pytest.raises(error, match=match):
        fs.SampledOscillator(1.0, 0.2, 3000.0, 0.01, **changes)


@pytest.mark.parametrize(
    "reference, error", [(math.nan, ValueError), (math.inf, ValueError), ("ramp", TypeError), ([0.0, 1.0], TypeError)]
)
def test_bad_references(reference, error):
    sys = fs.SampledOscillator(1.0, 0.2, 3000.0, 0.01)
    with pytest.raises(error, match="reference"):
        fs.simulate(sys, 0.0, n_samples=3, reference=reference)
    with pytest.raises(ValueError, match="velocity"):
        fs.Ramp(0.0, math.inf)
