"""Ch. 5: viscous damping and dry friction in the sampled oscillator.

Three ways: symbolic identities against expressions of Ch. 5 written out independently here,
limits and closed forms against ``scipy.linalg.expm`` of the augmented continuous system, and
the critical initial position against the tests' oracle (tests/oracle.py, an exact stepper).
"""

import math

import numpy as np
import oracle
import pytest
import scipy.linalg as sl
import sympy as sp
from hypothesis import assume, given, settings
from hypothesis import strategies as st
from scipy.optimize import brentq

import fricsym as fs
from fricsym.derive import ch2_piecewise_map as ch2
from fricsym.derive import ch5_viscous_friction as ch5
from fricsym.derive.spec import sym

F = fs.formulas
p, psi, delta, t_s, d = (sym(n) for n in ("p", "psi", "delta", "t_s", "d"))


# -- the damped sampled system on the tests' oracle (m = t_s = 1: k_p = p, f_C = psi, b = delta) --
def sampled_run(p_, psi_, delta_, x0, n_max=400_000, escape=4.0, final_state=False):
    """'stop', 'diverge' (past escape |x0|) or (after n_max samples) 'running', from (x0, 0)."""
    run = oracle.simulate(oracle.dimensionless(p_, psi_, delta=delta_), x0, n_samples=n_max, escape=escape * abs(x0))
    return (run.outcome, run.x[-1], run.v[-1]) if final_state else run.outcome


def sampled_boundary(p_, psi_, delta_, guess, rtol=2e-5):
    stops = oracle.stops(oracle.dimensionless(p_, psi_, delta=delta_), escape_factor=4.0)
    return oracle.critical_position(stops, guess, rtol=rtol, widen=True)


def _expm_map(m_, b_, k_p_, f_C_, t_s_):
    """W_b, w_b from the matrix exponential of the augmented system (x, v, f)."""
    M = np.array([[0.0, 1.0, 0.0], [0.0, -b_ / m_, 1.0 / m_], [0.0, 0.0, 0.0]])
    Phi = sl.expm(M * t_s_)
    A, B = Phi[:2, :2], Phi[:2, 2]
    return A - np.outer(B, [k_p_, 0.0]), B * f_C_, A, B


# -- symbolic identities -----------------------------------------------------------------------
def test_damped_map_matches_the_reconstruction():
    W_b, w_b = ch5.derive_damped_map()
    E = sp.exp(-delta)
    W_model = sp.Matrix(
        [[1 - p * (delta - 1 + E) / delta**2, t_s * (1 - E) / delta], [-(p / t_s) * (1 - E) / delta, E]]
    )
    w_model = sp.Matrix([psi * (delta - 1 + E) / delta**2, (psi / t_s) * (1 - E) / delta])
    assert (W_b - W_model).applyfunc(sp.simplify) == sp.zeros(2, 2)
    assert (w_b - w_model).applyfunc(sp.simplify) == sp.zeros(2, 1)


def test_small_damping_limit_is_the_map_of_eq_2_35():
    W_lim, w_lim = ch5.derive_undamped_limit()
    W, w = ch2.derive_map()
    assert (W_lim - W).applyfunc(sp.simplify) == sp.zeros(2, 2)
    assert (w_lim - w).applyfunc(sp.simplify) == sp.zeros(2, 1)


def test_fixed_point_is_the_shifted_centre():
    s = ch5.s
    assert sp.simplify(ch5.derive_fixed_point() - sp.Matrix([-s * psi / p, 0])) == sp.zeros(2, 1)


def test_accurate_forms_are_identities():
    W_b, w_b = ch5.derive_damped_map()
    closed = [F.formula(f"{name}_closed_form").expr for name in ("W_damped", "w_damped", "neimark_sacker_gain")]
    for exact, accurate in zip((W_b, w_b, ch5.derive_neimark_sacker_gain()), closed, strict=False):
        difference = sp.Matrix([exact]) - sp.Matrix([accurate])
        assert difference.applyfunc(lambda e: sp.simplify(e.rewrite(sp.exp))) == sp.zeros(*difference.shape)


def test_neimark_sacker_and_flip_gains():
    p_ns = ch5.derive_neimark_sacker_gain()
    p_flip = ch5.derive_flip_gain()
    assert sp.simplify(p_ns - delta**2 * (sp.exp(delta) - 1) / (sp.exp(delta) - 1 - delta)) == 0
    assert sp.simplify((p_flip - 2 * delta**2 / (delta - 2 * sp.tanh(delta / 2))).rewrite(sp.exp)) == 0
    series = ch5.derive_neimark_sacker_series()
    assert sp.Poly(series, delta).coeff_monomial(delta) == 2
    assert sp.Poly(series, delta).coeff_monomial(delta**2) == sp.Rational(1, 3)
    assert sp.expand(ch5.derive_flip_gain_series() * delta).subs(delta, 0) == 24
    p_leading, b_min = ch5.derive_colgate_condition()
    assert p_leading == 2 * delta
    assert sp.simplify(b_min - sym("k_p") * sym("t_s") / 2) == 0


def test_schur_margins_reduce_to_neimark_sacker_and_flip():
    one_minus_det, at_one, at_minus_one = ch5.derive_schur_margins()
    # P(1) > 0 for every p, delta > 0 (p (1 - e^{-delta})/delta)
    assert sp.simplify(at_one - p * (1 - sp.exp(-delta)) / delta) == 0
    assert sp.simplify(one_minus_det.subs(p, ch5.derive_neimark_sacker_gain())) == 0
    assert sp.simplify(at_minus_one.subs(p, ch5.derive_flip_gain()).rewrite(sp.exp)) == 0


def test_boundary_crossing():
    crossing = float(ch5.derive_boundary_crossing())
    assert crossing == pytest.approx(3.72075399626792, abs=1e-12)
    assert F.neimark_sacker_gain(crossing) == pytest.approx(F.flip_gain(crossing), rel=1e-12)
    below, above = crossing - 0.01, crossing + 0.01
    assert F.neimark_sacker_gain(below) < F.flip_gain(below)
    assert F.neimark_sacker_gain(above) > F.flip_gain(above)
    assert F.stability_limit_gain(above) == F.flip_gain(above)


def test_passivity_estimate():
    expr = ch5.derive_critical_position_damped_passivity()
    model = 8 * (psi / p) / (sp.pi * sp.sqrt(p) * (1 - 2 * delta / p))
    assert sp.simplify(expr - model) == 0
    assert ch5.derive_effective_viscous_damping() == 4 * sym("f_C") / (sp.pi * sym("omega") * sym("A"))


def test_delayed_p_control_polynomial_without_damping():
    lam = ch5.lam
    cubic = ch5.derive_pd_characteristic_polynomial(1).subs(d, 0)
    undamped = sp.limit(cubic, delta, 0)
    assert sp.expand(undamped - (lam**3 - 2 * lam**2 + (1 + p / 2) * lam + p / 2)) == 0


def test_pd_without_delay_and_damping_is_the_band_p_half_to_two():
    quadratic = sp.limit(ch5.derive_pd_characteristic_polynomial(0), delta, 0)
    lam = ch5.lam
    W, _ = ch2.derive_map()
    # b = 0, no delay: W with the extra column -d (t_s phi2, phi1) = -d (t_s/2, 1)
    W_pd = W + sp.Matrix([[0, -d * t_s / 2], [0, -d]])
    assert sp.expand(quadratic - (lam * sp.eye(2) - W_pd).det()) == 0


# -- numerics: closed forms, series, and the matrix exponential ---------------------------------
@pytest.mark.parametrize(
    "m_, b_, t_s_", [(1.0, 0.3, 0.01), (0.0431, 0.002, 0.01), (2.0, 50.0, 0.2), (0.5, 1e-7, 0.05), (1.0, 8.0, 1.0)]
)
def test_damped_map_matches_matrix_exponential(m_, b_, t_s_):
    k_p_, f_C_ = 7.0, 0.3
    W_ref, w_ref, _, _ = _expm_map(m_, b_, k_p_, f_C_, t_s_)
    p_, psi_, delta_ = k_p_ * t_s_**2 / m_, f_C_ * t_s_**2 / m_, b_ * t_s_ / m_
    np.testing.assert_allclose(F.W_damped(p_, delta_, t_s_), W_ref, rtol=1e-12, atol=1e-14 * np.abs(W_ref).max())
    np.testing.assert_allclose(F.w_damped(psi_, delta_, t_s_), w_ref, rtol=1e-12)


def test_small_delta_branches_agree_and_reach_eq_2_35():
    d_ = np.array([0.03, 0.06, 0.1, 0.14, 0.2])
    closed = F.formula("W_damped_closed_form")(0.7, d_, 0.01)
    series = F.formula("W_damped_series")(0.7, d_, 0.01)
    np.testing.assert_allclose(series, closed, rtol=2e-13)
    branches = {
        name: (F.formula(f"{name}_series"), F.formula(f"{name}_closed_form"))
        for name in ("w_damped", "neimark_sacker_gain", "flip_gain")
    }
    np.testing.assert_allclose(*(f(0.2, d_, 0.01) for f in branches["w_damped"]), rtol=2e-13)
    np.testing.assert_allclose(*(f(d_) for f in branches["neimark_sacker_gain"]), rtol=1e-13)
    np.testing.assert_allclose(*(f(d_) for f in branches["flip_gain"]), rtol=1e-12)
    np.testing.assert_array_equal(F.W_damped(0.7, 0.0, 0.01), F.W(0.7, 0.01))
    np.testing.assert_array_equal(F.w_damped(0.2, 0.0, 0.01), F.w(0.2, 0.01))
    # first-order approach of W (entries O(delta) away), in full precision at tiny delta
    tiny = 1e-9
    W_tiny = F.W_damped(0.7, tiny, 0.01)
    assert abs(W_tiny[0, 0] - (1 - 0.35 + 0.7 * tiny / 6)) < 1e-16
    assert abs(W_tiny[1, 1] - math.exp(-tiny)) < 1e-16


def test_neimark_sacker_gain_values():
    d_ = np.array([1e-9, 1e-4, 0.05, 0.5, 2.0, 10.0, 800.0])
    expected = [
        x**2 * math.expm1(x) / (math.expm1(x) - x) if x > 1e-3 else 2 * x + x**2 / 3 + x**3 / 18 for x in d_[:-1]
    ]
    np.testing.assert_allclose(F.neimark_sacker_gain(d_[:-1]), expected, rtol=1e-12)
    assert F.neimark_sacker_gain(800.0) == pytest.approx(800.0**2 / (1 - 801.0 * math.exp(-800.0)), rel=1e-12)
    assert F.neimark_sacker_gain(0.0) == 0.0
    with pytest.raises(ValueError, match="delta"):
        F.flip_gain(0.0)
    with pytest.raises(ValueError, match="delta"):
        F.neimark_sacker_gain(-1.0)


@settings(settings.get_profile("light"))
@given(st.floats(0.01, 20.0), st.floats(0.01, 30.0))
def test_frictionless_stability_region_against_expm(delta_, p_):
    limit = F.stability_limit_gain(delta_)
    assume(abs(p_ - limit) >= 1e-6 * limit)
    W_ref, _, _, _ = _expm_map(1.0, delta_, p_, 0.0, 1.0)
    radius = np.abs(np.linalg.eigvals(W_ref)).max()
    assert (radius < 1) == (p_ < limit)


@settings(settings.get_profile("light"))
@given(st.floats(0.05, 8.0), st.floats(0.0, 4.0), st.floats(0.0, 3.0), st.sampled_from([0, 1]))
def test_pd_stability_against_expm_and_jury_margins(p_, d_, delta_, delay):
    _, _, A, B = _expm_map(1.0, delta_, 0.0, 0.0, 1.0)
    K = np.array([-p_, -d_])
    if delay == 0:
        M = A + np.outer(B, K)
    else:
        M = np.block([[A, B[:, None]], [K[None, :], np.zeros((1, 1))]])
    radius = np.abs(np.linalg.eigvals(M)).max()
    assume(abs(radius - 1) >= 1e-7)
    assert F.pd_stable(p_, d_, delay=delay, delta=delta_) == (radius < 1)
    if delta_ > 0.05:
        margins = (F.pd_schur_margins if delay == 0 else F.pd_schur_margins_delayed)(p_, d_, delta_)
        if np.abs(margins).min() > 1e-9:
            assert bool(np.all(margins > 0)) == (radius < 1)


def test_pd_band_without_delay_and_damping():
    p_ = np.array([0.4, 0.4, 0.4, 1.0, 1.0, 3.0])
    d_ = np.array([0.19, 0.21, 1.99, 0.49, 2.01, 1.6])
    np.testing.assert_array_equal(F.pd_stable(p_, d_), (p_ / 2 < d_) & (d_ < 2))


# -- the combined effect against the exact sampled simulation ----------------------------------
def _delta_at_neimark_sacker(p_):
    return brentq(lambda x: F.neimark_sacker_gain(x) - p_, 1e-9, 50.0, xtol=1e-14)


def test_reduces_to_undamped_peak_map():
    p_ = np.array([0.1, 1.0, 3.0])
    theta = np.arccos((1 - p_ / 4) / np.sqrt(1 + p_ / 2))
    expected = 0.01 / np.tanh(np.pi * np.log(1 + p_ / 2) / (4 * theta))
    np.testing.assert_allclose(
        F.critical_initial_position_damped(p_, 0.01 * p_, 0.0, method="peak_map"), expected, rtol=1e-12
    )


def test_peak_map_expression_matches_numeric_layer():
    expr = ch5.derive_critical_position_damped()
    for p_, delta_ in ((0.5, 0.1), (2.0, 0.4), (3.5, 1.2)):
        symbolic = float(expr.subs({p: p_, psi: 0.01 * p_, delta: delta_}).evalf(30))
        assert F.critical_initial_position_damped(p_, 0.01 * p_, delta_, method="peak_map") == pytest.approx(
            symbolic, rel=1e-12
        )


@pytest.mark.parametrize(
    "p_, fraction, tolerance",
    [
        (0.05, 0.0, 0.005),
        (0.05, 0.5, 0.005),
        (0.2, 0.0, 0.005),
        (0.2, 0.7, 0.005),
        (0.5, 0.0, 0.005),
        (0.5, 0.5, 0.005),
        (1.0, 0.3, 0.005),
        (1.0, 0.85, 0.005),
        (2.0, 0.5, 0.005),
        (2.0, 0.9, 0.005),
        (3.0, 0.5, 0.015),
        (4.0, 0.3, 0.015),
    ],
)
def test_peak_map_damped_against_simulation(p_, fraction, tolerance):
    delta_ = fraction * _delta_at_neimark_sacker(p_)
    f0 = 0.01
    predicted = F.critical_initial_position_damped(p_, f0 * p_, delta_, method="peak_map")
    simulated = sampled_boundary(p_, f0 * p_, delta_, predicted)
    assert abs(predicted / simulated - 1) < tolerance


# the peak map's worst points for 2 < p <= 4 (+2.0 %, -2.9 %, -2.6 %) are among these
@pytest.mark.parametrize(
    "p_, fraction",
    [
        (0.2, 0.7),
        (1.0, 0.85),
        (2.0, 0.0),
        (2.0, 0.9),
        (3.0, 0.5),
        (3.6, 0.85),
        (3.75, 0.95),
        (3.9, 0.75),
        (3.9, 0.85),
        (4.0, 0.25),
        (4.0, 0.75),
    ],
)
def test_phase_resolved_against_simulation(p_, fraction):
    delta_ = fraction * _delta_at_neimark_sacker(p_)
    f0 = 0.01
    predicted = F.critical_initial_position_damped(p_, f0 * p_, delta_)
    simulated = sampled_boundary(p_, f0 * p_, delta_, predicted)
    # issue goal: 0.5 % for p <= 2, 1.5 % above; measured: below 0.25 % everywhere for p <= 4
    assert abs(predicted / simulated - 1) < 0.005


# (p, δ/δ_NS, measured error of the first pass on R* alone, of the self-consistent radii)
# against the boundary search at rtol 1e-7 (Ch. 5 notebook grid; the docstring's figures)
RADIUS_ITERATION_POINTS = [
    (1.5, 0.32, -8.9e-6, 0.0),  # p <= 2: from 9e-6 to the search's resolution
    (2.0, 0.0, 3.55e-5, 2.09e-5),  # the worst entry for p <= 2
    (4.0, 0.3, -2.31e-3, -1.96e-3),  # the worst entry for 2 < p <= 4
    (4.0, 0.32, -2.37e-3, -1.37e-3),
]


@pytest.mark.parametrize("p_, fraction, first_pass, iterated", RADIUS_ITERATION_POINTS)
def test_phase_resolved_radius_iteration_against_the_search(p_, fraction, first_pass, iterated):
    """The radii made self-consistent are closer to the true boundary than the first pass on R*."""
    from fricsym.formulas._phase_resolved import Spiral, _reversal_pass

    delta_ = fraction * _delta_at_neimark_sacker(p_)
    true = fs.analysis.critical_initial_position_over_f0([p_], delta=delta_, rtol=1e-7)[0]
    error = F.critical_initial_position_damped(p_, p_, delta_) / true - 1
    spiral = Spiral(np.array([p_]), np.array([delta_]))
    single = (1 + _reversal_pass(spiral, *spiral.growth())[0][0]) / true - 1
    resolution = 1e-8  # the search's at rtol = 1e-7
    assert single == pytest.approx(first_pass, rel=0.02, abs=resolution)
    assert error == pytest.approx(iterated, rel=0.02, abs=resolution)
    assert abs(error) < abs(single)


def test_phase_resolved_falls_back_per_entry_where_the_radii_do_not_settle():
    """At δ = 0 for most 4 < p < 10.69 the radii do not settle: those entries keep the first pass."""
    from fricsym.formulas._phase_resolved import _DAMPED_MAX_PASSES, Spiral, _reversal_pass, bounded_orbit_excess

    p_ = np.array([1.0, 5.215, 8.251])
    zero = np.zeros_like(p_)
    _, settled = bounded_orbit_excess(Spiral(p_, zero), max_passes=_DAMPED_MAX_PASSES)
    assert settled.tolist() == [True, False, False]
    spiral = Spiral(p_[1:], zero[1:])
    single = 1 + _reversal_pass(spiral, *spiral.growth())[0]
    np.testing.assert_allclose(F.critical_initial_position_damped(p_[1:], p_[1:], 0.0), single, rtol=1e-15)
    assert np.all(np.isfinite(F.critical_initial_position_damped(p_, p_, 0.0)))
    # and up to p = 0.1 the first pass is the value (self-consistent to 4e-12, measured)
    small = np.array([0.01, 0.1])
    spiral = Spiral(small, 0.3 * small)
    np.testing.assert_allclose(
        F.critical_initial_position_damped(small, small, 0.3 * small),
        1 + _reversal_pass(spiral, *spiral.growth())[0],
        rtol=1e-15,
    )
    excess, settled = bounded_orbit_excess(spiral)
    assert settled.all()
    np.testing.assert_allclose(1 + excess, F.critical_initial_position_damped(small, small, 0.3 * small), rtol=4e-12)


# -- the phase-resolved peak map: its ingredients, three ways -----------------------------------
def test_jump_factor_identities_are_derived():
    at_one, at_zero = ch5.derive_jump_factor_at_samples()
    assert at_one == 0 and at_zero == 0
    total, fixed_point = ch5.derive_discounted_decrement_sum()
    assert sp.simplify(total - fixed_point) == 0
    assert ch5.derive_reversal_fraction_undamped() == ch5.eta


@pytest.mark.parametrize("p_, delta_", [(0.3, 0.0), (2.0, 0.05), (3.5, 1.0), (4.0, 0.9)])
def test_left_eigenvector_and_partial_period_response(p_, delta_):
    W = F.W_damped(p_, delta_, 1.0)
    lam = np.linalg.eigvals(W)
    lam = lam[np.argmax(lam.imag)]
    gamma = complex(
        sp.N(
            ch5.derive_left_eigenvector().subs(
                {sp.Symbol("W_11"): W[0, 0], sp.Symbol("W_21"): W[1, 0], sp.Symbol("lambda_b"): lam}
            )
        )
    )
    row = np.array([1.0, gamma])
    np.testing.assert_allclose(row @ W, lam * row, rtol=1e-12, atol=1e-14)
    # a whole period of friction is w_b; the series and closed forms agree where both apply
    np.testing.assert_allclose(
        F.partial_period_response(1.0, delta_) * 0.7 * np.array([1.0, 1.0]), F.w_damped(0.7, delta_, 1.0), rtol=1e-13
    )
    sigma = np.linspace(0.0, 1.0, 7)
    np.testing.assert_allclose(
        F.formula("partial_period_response_closed_form")(sigma, 0.09),
        F.formula("partial_period_response_series")(sigma, 0.09),
        rtol=1e-12,
        atol=1e-16,
    )


def test_reversal_fraction_matches_exact_simulator():
    # a body moving left (v < 0) about the centre +f0 with the held force pushing right
    for delta_ in (0.0, 0.4):
        sys = fs.SampledOscillator(m=1.0, f_C=0.3, k_p=2.0, t_s=1.0, b=delta_)
        f0 = sys.f0
        x_j, v_j = -1.2, -0.9
        traj = fs.simulate(sys, x_j, v_j, n_samples=1)
        eta = v_j / (sys.p * (x_j - f0))
        assert traj.reversal_times[0] == pytest.approx(F.reversal_fraction(delta_, eta), rel=1e-12)


@pytest.mark.parametrize("p_, delta_", [(1.0, 0.0), (3.5, 1.0), (3.9, 1.26), (2.0, 0.3)])
def test_jump_factor_against_one_simulated_period(p_, delta_):
    """Exact period with a reversal: Z_{j+1} = λ^{1−φ} (R − 2 f0 e(φ)) about the new centre."""
    W = F.W_damped(p_, delta_, 1.0)
    lam = np.linalg.eigvals(W)
    lam = lam[np.argmax(lam.imag)]
    gamma = (lam - W[0, 0]) / W[1, 0]
    theta, modulus = np.angle(lam), abs(lam)
    f0, R = 1.0, 7.0
    sys = fs.SampledOscillator(m=1.0, f_C=p_ * f0, k_p=p_, t_s=1.0, b=delta_)
    for phase in (0.05, 0.3, 0.6, 0.95):
        Z_j = R * modulus ** (-phase) * np.exp(1j * (np.pi - theta * phase))  # crosses at -R, j + phase
        y_v = Z_j.imag / gamma.imag
        y_x = Z_j.real - gamma.real * y_v
        x_j = y_x + f0  # moving left (v < 0): centre +f0
        traj = fs.simulate(sys, x_j, y_v, n_samples=1)
        assert len(traj.reversal_times) == 1 and not traj.reversal_sticks[0]
        Z_next = (traj.x[1] - (-f0)) + gamma * traj.v[1]  # about the new centre -f0
        e = F.reversal_jump_factor(p_, delta_, phase)
        expected = -((modulus * np.exp(1j * theta)) ** (1 - phase)) * (R - 2 * f0 * e)  # mirrored back
        assert Z_next == pytest.approx(expected, rel=1e-10)


def test_jump_factor_limits():
    for p_, delta_ in ((0.5, 0.0), (3.0, 0.8), (4.0, 0.0)):
        assert F.reversal_jump_factor(p_, delta_, 0.0) == pytest.approx(1.0, abs=1e-12)
        assert F.reversal_jump_factor(p_, delta_, 1.0) == pytest.approx(1.0, abs=1e-12)
    # many samples per half cycle: the sub-sample effects vanish, e -> 1
    e = F.reversal_jump_factor(1e-4, 0.0, np.linspace(0, 1, 11))
    assert np.max(np.abs(e - 1)) < 1e-3


def test_phase_resolved_limits():
    # the special gain p = 4 (two samples per half cycle, reversals on sampling instants): 2 f0 exactly
    assert F.critical_initial_position_damped(4.0, 4.0, 0.0) == pytest.approx(2.0, rel=1e-9)
    # small p: reversals far apart in phase hardly matter, both estimates agree
    small = np.array([0.002, 0.01])
    np.testing.assert_allclose(
        F.critical_initial_position_damped(small, small, 0.0),
        F.critical_initial_position_damped(small, small, 0.0, method="peak_map"),
        rtol=2e-4,
    )
    # where the frictionless map is Schur stable every start stops
    assert F.critical_initial_position_damped(0.5, 0.5, 0.4) == math.inf
    # the Ch. 3 entry point is the same computation at delta = 0
    assert F.critical_initial_position(3.0, 0.3, method="phase_resolved") == pytest.approx(
        F.critical_initial_position_damped(3.0, 0.3, 0.0), rel=1e-14
    )
    # scales with f0, vectorises like the scalar calls
    p_ = np.array([1.0, 3.5, 3.9])
    d_ = np.array([0.2, 0.9, 1.1])
    vector = F.critical_initial_position_damped(p_, 0.02 * p_, d_)
    scalars = [F.critical_initial_position_damped(a, 0.01 * a, b) * 2 for a, b in zip(p_, d_, strict=False)]
    np.testing.assert_allclose(vector, scalars, rtol=1e-12)


def test_no_initial_position_diverges_when_frictionless_map_is_stable():
    f0 = 0.01
    # complex eigenvalues inside the unit circle: the spiral reverses inside the stick band
    for p_, delta_ in ((0.5, 0.4), (2.0, 1.5)):
        assert F.stability_limit_gain(delta_) > p_
        assert F.critical_initial_position_damped(p_, f0 * p_, delta_) == math.inf
        for x0 in (0.05, 1.0, 30.0):
            assert sampled_run(p_, f0 * p_, delta_, x0) == "stop"
    # real eigenvalues (p = 1, delta = 3): no reversal; it creeps onto the band's edge x = f0
    p_, delta_ = 1.0, 3.0
    W = F.W_damped(p_, delta_, 1.0)
    assert np.trace(W) ** 2 > 4 * np.linalg.det(W)
    assert F.critical_initial_position_damped(p_, f0 * p_, delta_) == math.inf
    for x0 in (0.05, 1.0, 30.0):
        outcome, x, v = sampled_run(p_, f0 * p_, delta_, x0, n_max=2000, final_state=True)
        assert outcome == "running" and abs(x - f0) < 1e-9 * x0 and abs(v) < 1e-9 * x0


def test_passivity_variant_and_validity():
    assert F.critical_initial_position_damped(1.0, 0.02, 0.6, method="passivity") == math.inf
    value = F.critical_initial_position_damped(1.0, 0.02, 0.1, method="passivity")
    assert value == pytest.approx(8 * 0.02 / (math.pi * (1 - 0.2)))
    with pytest.raises(ValueError, match="real eigenvalues"):
        F.critical_initial_position_damped(17.0, 0.1, 0.0)
    with pytest.raises(ValueError, match="method"):
        F.critical_initial_position_damped(1.0, 0.1, 0.0, method="nope")
    with pytest.raises(ValueError, match="psi"):
        F.critical_initial_position_damped(1.0, -0.1, 0.0)


# -- PD control with the unit delay: the largest stabilisable gain -----------------------------
def test_pd_delayed_gain_limit_derivation_and_limits():
    p_max, d_star = ch5.derive_pd_delayed_gain_limit()
    assert sp.limit(p_max, delta, 0) == sp.Rational(1, 4) and sp.limit(d_star, delta, 0) == sp.Rational(5, 8)
    closed = sp.simplify(p_max - delta * (2 * sp.exp(delta) - 1) ** 2 * sp.exp(-delta) / (4 * (sp.exp(delta) - 1)))
    assert closed == 0
    np.testing.assert_allclose(F.pd_delayed_gain_limit(0.0), [0.25, 0.625], rtol=1e-15)
    # closed form and series agree where both are accurate; large damping: p_max -> delta, d* -> 1
    for name in ("closed_form", "series"):
        assert F.formula(f"pd_delayed_gain_limit_{name}")(0.08)[0] == pytest.approx(
            F.formula("pd_delayed_gain_limit_closed_form")(0.08)[0], rel=1e-12
        )
    p_big, d_big = F.pd_delayed_gain_limit(30.0)
    assert p_big == pytest.approx(30.0, rel=1e-9) and d_big == pytest.approx(1.0, rel=1e-6)


@pytest.mark.parametrize("delta_", [0.0, 0.05, 0.5, 2.0, 6.0])
def test_pd_delayed_gain_limit_against_the_spectral_radius(delta_):
    """Just below p_max the loop is stable at d*; just above it no d in [0, 20] is."""
    p_max, d_star = F.pd_delayed_gain_limit(delta_)
    assert F.pd_stable(p_max * (1 - 1e-3), d_star, delay=1, delta=delta_)
    assert not F.pd_stable(p_max * (1 + 1e-3), np.linspace(0.0, 20.0, 40001), delay=1, delta=delta_).any()
