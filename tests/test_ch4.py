"""Ch. 4: the continuous damped oscillator with dry friction, and its use for the sampled system.

Symbolic identities (the model of docs/model.md, Ch. 4), the closed-form event-driven simulator against an
independent solve_ivp integrator, the peak map / limit cycle / stop count / equivalent peak
against the simulator, and the equivalent continuous models against the exact sampled map.
"""

import math

import numpy as np
import oracle
import pytest
import sympy as sp
from hypothesis import assume, given
from hypothesis import strategies as st

import fricsym as fs
from fricsym.derive import ch4_damped_oscillator as ch4
from fricsym.derive.spec import sym
from fricsym.simulation.continuous import DryFrictionOscillator, simulate_continuous, simulate_continuous_reference

F = fs.formulas
zeta, omega_n, f0, A, p, psi = (sym(n) for n in ("zeta", "omega_n", "f0", "A", "p", "psi"))


# -- symbolic ----------------------------------------------------------------------------------
def test_arc_solves_the_equation_of_motion_with_either_sign_of_damping():
    x_arc, v_arc = ch4.derive_arc()
    s, t = ch4.s, ch4.t
    for sign, roots in ((-1, ch4.NEGATIVE_DAMPING), (+1, ch4.POSITIVE_DAMPING)):
        m, c = sp.symbols("m c", positive=True)
        c_value = 2 * m * zeta * omega_n
        # m x'' ∓ c x' + k x + f_C s = 0 with k = m ω_n², f_C = k f0
        residual = m * x_arc.diff(t, 2) + sign * c_value * x_arc.diff(t) + m * omega_n**2 * (x_arc + s * f0)
        assert sp.simplify(residual.subs(roots)) == 0
    assert sp.simplify(v_arc - x_arc.diff(t)) == 0
    assert sp.simplify(x_arc.subs(t, 0) - ch4.x0) == 0 and sp.simplify(v_arc.subs(t, 0) - ch4.v0) == 0


def test_half_cycle_map_limit_cycle_and_stick_band():
    A_next, half_period = ch4.derive_half_cycle_map()
    q_neg = sp.exp(sp.pi * zeta / sp.sqrt(1 - zeta**2))
    assert sp.simplify(ch4.derive_half_cycle_growth(True) - q_neg) == 0
    assert sp.simplify(ch4.derive_half_cycle_growth(False) - 1 / q_neg) == 0
    assert sp.simplify(A_next.subs(ch4.NEGATIVE_DAMPING) - (q_neg * (A - f0) - f0)) == 0
    assert half_period == sp.pi / ch4.omega_d
    fixed, in_zeta = ch4.derive_limit_cycle(True)
    assert sp.simplify((in_zeta - f0 * sp.coth(sp.pi * zeta / (2 * sp.sqrt(1 - zeta**2)))).rewrite(sp.exp)) == 0
    assert sp.simplify(fixed - f0 * (ch4.q + 1) / (ch4.q - 1)) == 0
    assert ch4.derive_stick_band() == sp.Interval(-f0, f0)


def test_peak_sequence_and_half_cycles_to_stop():
    sequence = ch4.derive_peak_sequence()
    n, q = ch4.n, ch4.q
    A_star = f0 * (q + 1) / (q - 1)
    assert sp.simplify(sequence.subs(n, n + 1) - (q * (sequence - f0) - f0)) == 0
    assert sp.simplify(sequence - (A_star + q**n * (ch4.A0 - A_star))) == 0
    n_s = ch4.derive_half_cycles_to_stop()
    assert sp.simplify(n_s - sp.log((ch4.A_star - f0) / (ch4.A_star - ch4.A0)) / sp.log(q)) == 0
    linear, n_linear = ch4.derive_undamped_peak_sequence()
    assert sp.expand(linear - (ch4.A0 - 2 * n * f0)) == 0
    assert sp.simplify(n_linear - (ch4.A0 - f0) / (2 * f0)) == 0


def test_invariant_and_equivalent_peak():
    invariant, at_zero = ch4.derive_invariant()
    sigma, omega_d = ch4.sigma, ch4.omega_d
    y0 = ch4.x0 + ch4.s * f0
    Z0_squared = y0**2 + (ch4.v0 - sigma * y0) ** 2 / omega_d**2
    assert sp.simplify(sp.expand(invariant - Z0_squared).subs(ch4.s**2, 1)) == 0
    y = sp.Symbol("y", real=True)
    assert sp.simplify(at_zero - y**2 * (sigma**2 + omega_d**2) / omega_d**2) == 0
    _, _, Y = ch4.derive_equivalent_peak()
    Z0_at = ch4.y0**2 + (ch4.v0 - sigma * ch4.y0) ** 2 / omega_d**2
    assert sp.simplify(Y**2 - Z0_at * omega_d**2 / (sigma**2 + omega_d**2)) == 0


def test_equivalent_models_of_the_sampled_system():
    growth, frequency, _, theta = ch4.derive_eigenvalue_model()
    t_s = sym("t_s")
    assert sp.simplify(sp.expand_func(growth) - sp.log(1 + p / 2) / (2 * t_s)) == 0  # log1p: ln(1 + u)
    theta_model = sp.acos((1 - p / 4) / sp.sqrt(1 + p / 2))
    for value in (0.1, 1.0, 5.0, 15.0):
        assert float(theta.subs(p, value)) == pytest.approx(float(theta_model.subs(p, value)), rel=1e-14)
    assert ch4.derive_colgate_model() == sp.sqrt(p) / 4
    colgate = ch4.derive_critical_position_colgate_model()
    # small p: the passivity estimate 8 f0/(π √p), f0 = psi/p
    assert sp.limit(colgate.subs(psi, f0 * p) * sp.sqrt(p), p, 0) == 8 * f0 / sp.pi
    eigen = ch4.derive_critical_position_eigenvalue_model()
    expected = (psi / p) / sp.tanh(sp.pi * sp.log(1 + p / 2) / (4 * theta_model))
    for value in (0.05, 1.0, 3.0, 10.0):
        assert float(eigen.subs({p: value, psi: 0.1})) == pytest.approx(
            float(expected.subs({p: value, psi: 0.1})), rel=2e-15
        )


# -- the continuous simulator ------------------------------------------------------------------
CASES = [(True, 0.05), (True, 0.2), (False, 0.0), (False, 0.1), (False, 0.6)]


@pytest.mark.parametrize("negative, zeta_", CASES)
def test_closed_form_simulation_agrees_with_solve_ivp(negative, zeta_):
    osc = DryFrictionOscillator.from_ratios(2 * math.pi, zeta_, 0.05, negative_damping=negative, m=0.7)
    for x0, v0 in ((1.0, 0.0), (-0.4, 2.5), (0.03, -0.2)):
        exact = simulate_continuous(osc, x0, v0, max_half_cycles=8)
        reference = simulate_continuous_reference(osc, x0, v0, max_half_cycles=8)
        assert exact.half_cycles == reference.half_cycles and exact.stopped == reference.stopped
        scale = max(1.0, np.abs(exact.peak_positions).max(initial=abs(x0)))
        # measured 1.6e-12 s and 2.0e-12 scale: the reference's rtol 1e-12, accumulated over 8 arcs
        np.testing.assert_allclose(exact.peak_times, reference.peak_times, rtol=0, atol=2e-11)
        np.testing.assert_allclose(exact.peak_positions, reference.peak_positions, rtol=0, atol=2e-11 * scale)
        t_end = min(exact.peak_times[-1], reference.peak_times[-1]) if exact.half_cycles else 1.0
        # past the last computed velocity zero only a run at rest has a defined motion
        grid = np.linspace(0, (1.1 if exact.stopped else 1.0) * t_end, 97)
        for a, b in zip(exact.dense(grid), reference.dense(grid), strict=False):
            np.testing.assert_allclose(a, b, rtol=0, atol=4e-11 * scale * max(1.0, osc.omega_n))  # measured 3.8e-12


def test_dense_solution_satisfies_the_equation_and_the_stick_test():
    osc = DryFrictionOscillator(m=2.0, k=50.0, f_C=1.5, c=-0.4)
    traj = simulate_continuous(osc, 0.5, 0.0)
    assert traj.stopped and abs(traj.stop_position) <= osc.f0
    assert all(abs(x) > osc.f0 for x in traj.peak_positions[:-1])  # reverses only outside the band
    assert np.all(np.diff(np.sign(traj.peak_positions[:-1])) != 0)  # peaks alternate sides
    # residual of m x'' + c x' + k x + f_C sgn(x') inside the arcs (central differences)
    h = 1e-5
    mids = 0.5 * (np.concatenate([[0.0], traj.peak_times[:-1]]) + traj.peak_times)
    x_m, _ = traj.dense(mids - h)
    x_c, v_c = traj.dense(mids)
    x_p, _ = traj.dense(mids + h)
    acceleration = (x_p - 2 * x_c + x_m) / h**2
    residual = osc.m * acceleration + osc.c * v_c + osc.k * x_c + osc.f_C * np.sign(v_c)
    # the rounding of the second difference, 4 m eps |x|/h**2 = 8.9e-6 N, bounds it (measured 2.4e-7 N)
    assert np.abs(residual).max() < 4 * osc.m * np.finfo(float).eps * 0.5 / h**2


def test_over_damped_and_run_away_arcs():
    creeping = DryFrictionOscillator.from_ratios(3.0, 1.5, 0.02)
    traj = simulate_continuous(creeping, 1.0, 0.0)
    assert traj.settles and not traj.stopped and traj.half_cycles == 0
    assert traj.stop_position == pytest.approx(0.02)
    x_late, v_late = traj.dense(np.array([30.0]))
    assert abs(x_late[0] - 0.02) < 1e-14 and abs(v_late[0]) < 1e-14  # measured 1.3e-15, 1.5e-15
    overshoot = simulate_continuous(creeping, 1.0, -40.0)  # one velocity zero past the centre
    assert overshoot.half_cycles == 1 and overshoot.peak_positions[0] < -0.02 and overshoot.settles
    reference = simulate_continuous_reference(creeping, 1.0, -40.0, t_end=10.0, max_half_cycles=1)
    assert reference.peak_times[0] == pytest.approx(overshoot.peak_times[0], abs=1e-12)  # measured 4.9e-14
    assert reference.peak_positions[0] == pytest.approx(overshoot.peak_positions[0], abs=2e-12)  # measured 1.6e-13
    runaway = simulate_continuous(DryFrictionOscillator.from_ratios(3.0, 1.2, 0.02, negative_damping=True), 1.0)
    assert runaway.diverged and not runaway.stopped


# -- formulas against the simulator ------------------------------------------------------------
@given(st.one_of(st.just(0.0), st.floats(1e-3, 0.6)), st.booleans(), st.floats(1.05, 30.0))
def test_peak_map_and_stop_count_match_simulation(zeta_, negative, ratio):
    f0_ = 0.01
    damping = "negative" if negative else "positive"
    A_star = F.continuous_limit_cycle_amplitude(f0_, zeta_) if (negative and zeta_ > 0) else math.inf
    A0 = min(ratio * f0_, 0.999 * A_star) if negative else ratio * f0_
    osc = DryFrictionOscillator.from_ratios(5.0, zeta_, f0_, negative_damping=negative)
    traj = simulate_continuous(osc, A0, 0.0)
    assert traj.stopped
    predicted = [A0]
    for _ in range(traj.half_cycles):
        predicted.append(F.continuous_peak_map(predicted[-1], f0_, zeta_, damping=damping))
    np.testing.assert_allclose(traj.peaks, np.abs(predicted[1:]), rtol=1e-11, atol=1e-14)  # measured 1.1e-12
    n_s = F.continuous_half_cycles_to_stop(A0, f0_, zeta_, damping=damping)
    assert n_s == traj.half_cycles


@pytest.mark.parametrize("zeta_", [0.02, 0.1, 0.4])
def test_limit_cycle_separates_stop_from_growth(zeta_):
    f0_ = 0.05
    A_star = F.continuous_limit_cycle_amplitude(f0_, zeta_)
    osc = DryFrictionOscillator.from_ratios(2 * math.pi, zeta_, f0_, negative_damping=True)
    below = simulate_continuous(osc, A_star * (1 - 1e-6), 0.0)
    above = simulate_continuous(osc, A_star * (1 + 1e-6), 0.0, amplitude_limit=2 * A_star)
    assert below.stopped and above.diverged
    on_cycle = simulate_continuous(osc, A_star, 0.0, max_half_cycles=6)
    np.testing.assert_allclose(on_cycle.peaks, A_star, rtol=5e-14)  # measured 3.8e-15
    assert F.continuous_half_cycles_to_stop(A_star, f0_, zeta_) == math.inf
    expected_count = F.continuous_half_cycles_to_stop(A_star * (1 - 1e-6), f0_, zeta_)
    assert below.half_cycles == expected_count


@given(st.one_of(st.just(0.0), st.floats(1e-3, 0.5)), st.booleans(), st.floats(-0.3, 0.3), st.floats(-2.0, 2.0))
def test_equivalent_peak_predicts_the_next_peak(zeta_, negative, x0, v0):
    f0_, omega_n_ = 0.02, 4.0
    damping = "negative" if negative else "positive"
    osc = DryFrictionOscillator.from_ratios(omega_n_, zeta_, f0_, negative_damping=negative)
    traj = simulate_continuous(osc, x0, v0, max_half_cycles=3)
    A_eq = F.continuous_equivalent_peak(x0, v0, f0_, omega_n_, zeta_, damping=damping)
    assume(not (v0 == 0 and abs(x0) <= f0_))  # at rest in the stick band: test_rest_in_the_stick_band
    assert traj.half_cycles >= 1
    next_peak = F.continuous_peak_map(A_eq, f0_, zeta_, damping=damping)
    assert abs(traj.peak_positions[0]) == pytest.approx(abs(next_peak), rel=5e-14, abs=1e-16)  # measured 3.5e-15
    if v0 != 0:
        assert np.sign(traj.peak_positions[0]) == np.sign(v0) or abs(traj.peak_positions[0]) <= f0_


@pytest.mark.parametrize("x0", [0.0, 0.019, -0.02])
@pytest.mark.parametrize("negative", [False, True])
def test_rest_in_the_stick_band(x0, negative):
    """v0 = 0 and |x0| <= f0: the body never moves (no half cycle)."""
    osc = DryFrictionOscillator.from_ratios(4.0, 0.2, 0.02, negative_damping=negative)
    traj = simulate_continuous(osc, x0, 0.0, max_half_cycles=3)
    assert traj.half_cycles == 0 and traj.stopped


def test_equivalent_peak_matches_its_derivation():
    A_eq, _, _ = ch4.derive_equivalent_peak()
    zeta_, omega_n_, f0_ = 0.3, 2.0, 0.05
    for x0, v0 in ((0.4, 1.3), (-0.2, 0.7), (0.1, -2.0)):
        s = math.copysign(1.0, v0)
        values = {
            ch4.y0: x0 + s * f0_,
            ch4.v0: v0,
            ch4.s: s,
            f0: f0_,
            ch4.sigma: zeta_ * omega_n_,
            ch4.omega_d: omega_n_ * math.sqrt(1 - zeta_**2),
        }
        symbolic = float(A_eq.subs(values))
        assert F.continuous_equivalent_peak(x0, v0, f0_, omega_n_, zeta_) == pytest.approx(symbolic, rel=2e-15)


def test_input_validation():
    with pytest.raises(ValueError, match="zeta"):
        F.continuous_peak_map(1.0, 0.1, 1.0)
    with pytest.raises(ValueError, match="damping"):
        F.continuous_peak_map(1.0, 0.1, 0.1, damping="neg")
    with pytest.raises(ValueError, match="method"):
        F.critical_initial_position_equivalent(1.0, 0.1, method="x")
    with pytest.raises(ValueError, match="p"):
        F.critical_initial_position_equivalent(16.0, 0.1)
    with pytest.raises(ValueError, match="k"):
        DryFrictionOscillator(m=1.0, k=-1.0, f_C=0.1)
    with pytest.raises(ValueError, match="x0"):
        simulate_continuous(DryFrictionOscillator(1.0, 1.0, 0.1), math.nan)


# -- application to the sampled system (b = k = 0, the tests' oracle) ---------------------------
@pytest.mark.parametrize(
    "p_, eigen_tol, colgate_low",
    [
        # measured |eigen/simulated - 1|: 3.1e-6 (the bisection's 1e-5), 3.1e-6, 6.6e-4, 1.2e-3, 6.4e-4, 8.6e-3;
        # 1 - colgate/simulated: 0.00166, 0.0162, 0.0726, 0.128, 0.207, 0.257 (about p/6 at small p)
        (0.01, 1e-5, (0.0016, 0.0017)),
        (0.1, 1e-5, (0.0157, 0.0167)),
        (0.5, 8e-4, (0.070, 0.075)),
        (1.0, 1.4e-3, (0.125, 0.132)),
        (2.0, 8e-4, (0.203, 0.211)),
        (3.0, 1e-2, (0.252, 0.263)),
    ],
)
def test_equivalent_models_against_sampled_boundary(p_, eigen_tol, colgate_low):
    f0_ = 0.01
    eigen = F.critical_initial_position_equivalent(p_, f0_ * p_, method="eigenvalue")
    colgate = F.critical_initial_position_equivalent(p_, f0_ * p_, method="colgate")
    stops = oracle.stops(oracle.dimensionless(p_, f0_ * p_), escape_factor=4.0, max_samples=200_000)
    simulated = oracle.critical_position(stops, eigen, rtol=1e-5, widen=True)
    assert abs(eigen / simulated - 1) < eigen_tol
    low, high = colgate_low
    assert low < 1 - colgate / simulated < high  # the Colgate model is low, increasingly with p


def test_dense_refuses_times_past_the_computed_motion():
    osc = DryFrictionOscillator.from_ratios(2 * math.pi, 0.1, 0.05, negative_damping=True, m=0.7)
    traj = simulate_continuous(osc, 1.0, 0.0, max_half_cycles=3)
    assert not traj.stopped
    traj.dense(traj.peak_times[-1])
    with pytest.raises(ValueError, match="t must lie within the computed motion"):
        traj.dense(traj.peak_times[-1] * 1.01)


def test_result_vocabulary():
    osc = DryFrictionOscillator.from_ratios(2 * math.pi, 0.1, 0.05, negative_damping=True)
    stops = simulate_continuous(osc, 0.3, 0.0)
    assert stops.stopped and stops.system is osc and stops.stop_time == stops.reversal_times[-1]
    assert stops.reversal_sticks.tolist() == [False] * (stops.half_cycles - 1) + [True]
    np.testing.assert_array_equal(stops.reversal_positions, stops.peak_positions)
    cut = simulate_continuous(osc, 0.3, 0.0, max_half_cycles=2)  # not followed to its stop
    assert not cut.stopped and cut.stop_time == math.inf and not cut.reversal_sticks.any()
    assert (stops == cut) is False and stops == stops  # identity comparison, never elementwise
    with pytest.raises(TypeError):
        DryFrictionOscillator(1.0, 1.0, 0.1, -0.2)  # the damping is keyword only
