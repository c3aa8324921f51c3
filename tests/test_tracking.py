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
from hypothesis import assume, given, settings
from hypothesis import strategies as st
from strategies import references, systems, systems_with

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


#: The variant sets of the numba engine's draws: (delay, b = k = 0, variants). The engine compiles
#: one kernel per delay, flat plant and set of variants present (``lanes.variant_flags``), each
#: the same source with the absent variants' entries frozen to literals, ~10 s of compile apiece:
#: random sets would compile a new kernel for nearly every example. In this palette every variant
#: is present in two sets or more and absent from two or more, so that each bit's freezing is
#: checked both ways, on both plants and both delays; the numpy engine and ``simulate`` above
#: take every combination.
NUMBA_PALETTE = [
    (0, False, {"reference", "compensation", "difference"}),
    (1, False, {"reference", "integral", "quantum"}),
    (0, True, {"reference", "latency", "difference"}),
    (0, False, {"integral", "latency", "quantum", "compensation"}),
    (1, True, {"compensation", "difference", "quantum"}),
]


@st.composite
def palette_cases(draw):
    delay, flat, present = draw(st.sampled_from(NUMBA_PALETTE))
    plant = dict(delta=st.just(0.0), kappa=st.just(0.0)) if flat else dict(kappa=st.floats(1e-6, 2.0))
    stiction = {"stiction"} if draw(st.booleans()) else set()  # f_S is the stick level: no kernel of its own
    sys = draw(systems_with(sorted((present - {"reference"}) | stiction), delay=st.just(delay), **plant))
    reference = None
    if "reference" in present:
        start = draw(st.sampled_from([-1.0, 1.0])) * draw(st.floats(1e-3, 10.0)) * sys.f0
        reference = draw(st.sampled_from([start, fs.Ramp(start, draw(st.floats(-3.0, 3.0)) * sys.f0 / sys.t_s)]))
    return sys, reference, *_start(sys, draw)


def test_the_numba_palette_covers_every_variant_both_ways():
    for name in ("latency", "integral", "quantum", "reference", "compensation", "difference"):
        assert sum(name in present for *_, present in NUMBA_PALETTE) >= 2, name
        assert sum(name not in present for *_, present in NUMBA_PALETTE) >= 2, name
    assert {delay for delay, *_ in NUMBA_PALETTE} == {0, 1} and {flat for _, flat, _ in NUMBA_PALETTE} == {True, False}


def _check_batch_against_the_oracle(engine, case):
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


@settings(settings.get_profile("costly"))
@given(case=cases())
def test_the_numpy_engine_equals_the_oracle(case):
    _check_batch_against_the_oracle("numpy", case)


@pytest.mark.requires_numba
@settings(settings.get_profile("costly"))
@given(case=palette_cases())
def test_the_numba_engine_equals_the_oracle(case):
    from fricsym.engines import lanes

    sys, reference = case[:2]
    flags = lanes.variant_flags(sys.delay, sys.period_constants, sys.tracking_constants(reference))
    names = {lanes.LATENCY: "latency", lanes.INTEGRAL: "integral", lanes.QUANTUM: "quantum"}
    names.update({lanes.REFERENCE: "reference", lanes.COMPENSATION: "compensation", lanes.DIFFERENCE: "difference"})
    drawn = (sys.delay, sys.b == 0.0 and sys.k == 0.0, {name for bit, name in names.items() if flags & bit})
    # a magnitude that rounds to 0, or a latency of a whole period (the unit delay's kernel), leaves the palette
    assume(drawn in NUMBA_PALETTE)
    _check_batch_against_the_oracle("numba", case)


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
