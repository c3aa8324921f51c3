"""Chapter 2: symbolic identities, known limits and numeric cross-checks of §2.1–§2.3."""

import numpy as np
import pytest
import scipy.linalg
import scipy.signal
import sympy as sp

import fricsym as fs
from fricsym.derive import ch2_dc_motor as motor
from fricsym.derive import ch2_piecewise_map as pmap
from fricsym.derive import ch2_sliding_oscillator as slide
from fricsym.derive.spec import sym


# --- §2.1 ---------------------------------------------------------------------------
def test_combined_equation_matches_eq_2_4():
    t = motor.t
    w, tf, tl, u = motor.omega(t), motor.tau_fr(t), motor.tau_L(t), motor.u0(t)
    L, R, J_r, K_m, K_e = (sym(n) for n in ("L", "R", "J_r", "K_m", "K_e"))
    eq_2_4 = (
        L * J_r * w.diff(t, 2)
        + R * J_r * w.diff(t)
        + K_m * K_e * w
        - (K_m * u - R * tf - L * tf.diff(t) - R * tl - L * tl.diff(t))
    )
    assert sp.simplify(motor.derive_combined_motor_equation() - eq_2_4) == 0


def test_characteristic_equation_eq_2_5_and_roots_eq_2_6():
    lam, t_e, t_m = motor.lam, sym("t_e"), sym("t_m")
    assert sp.expand(motor.derive_characteristic_equation().as_expr() - (t_e * t_m * lam**2 + t_m * lam + 1)) == 0
    for r in motor.derive_characteristic_roots():
        assert sp.simplify((t_e * t_m * lam**2 + t_m * lam + 1).subs(lam, r)) == 0
    ratio, ratio_motor = motor.derive_real_root_condition()
    assert sp.simplify(ratio - t_m / t_e) == 0
    R, J_r, K_m, K_e, L = (sym(n) for n in ("R", "J_r", "K_m", "K_e", "L"))
    assert sp.simplify(ratio_motor - R**2 * J_r / (K_m * K_e * L)) == 0


def test_roots_numerically_real_iff_ratio_at_least_4():
    t_e = 1e-3
    for ratio in (1.0, 3.9, 4.1, 10.0):
        roots = fs.formulas.motor_characteristic_roots(t_e, ratio * t_e)
        assert np.all(roots.real < 0)
        assert (np.max(np.abs(roots.imag)) < 1e-9) == (ratio >= 4)
        np.testing.assert_allclose(
            np.sort_complex(roots), np.sort_complex(np.roots([t_e * ratio * t_e, ratio * t_e, 1])), rtol=1e-12
        )


def test_loaded_equation_eq_2_9_and_reduction_eq_2_11():
    t, ph, tf, u = motor.t, motor.phi(motor.t), motor.tau_fr(motor.t), motor.u0(motor.t)
    L, R, J, K_m, K_e, k_t, b_R = (sym(n) for n in ("L", "R", "J", "K_m", "K_e", "k_t", "b_R"))
    eq_2_9 = (
        L * J * ph.diff(t, 3)
        + R * J * ph.diff(t, 2)
        + (K_m * K_e + L * k_t) * ph.diff(t)
        + R * k_t * ph
        - (K_m * u - R * tf - L * tf.diff(t))
    )
    assert sp.simplify(motor.derive_loaded_motor_equation() - eq_2_9) == 0
    eq_2_10, eq_2_11 = motor.derive_reduced_equation()
    assert sym("k_L") in eq_2_10.free_symbols and L not in eq_2_10.free_symbols
    assert sp.simplify(eq_2_10.subs({sym("k_L"): K_m * K_e / L, sym("b_R"): K_m * K_e / R}) - eq_2_9 / R) == 0
    tau_u = b_R * u / K_e  # = K_m u0 / R
    assert sp.simplify(eq_2_11 - (J * ph.diff(t, 2) + b_R * ph.diff(t) + k_t * ph - tau_u + tf)) == 0


def test_gain_conversion_eq_2_20():
    # thesis Eq. (2.20): kappa = 0.5 -> 15.5 mNm/rad (printed), kappa = 2.8 -> 86.6 mNm/rad
    kp = fs.parameters.proportional_gain(np.array([0.5, 2.8]))
    np.testing.assert_allclose(kp, [15.46e-3, 86.6e-3], rtol=1e-3)
    assert abs(kp[0] - 15.5e-3) / 15.5e-3 < 0.005


def test_table_2_1_reconstruction_and_time_constant_inconsistency():
    M = fs.parameters.MOTOR
    t_e = fs.formulas.electrical_time_constant(M.value("L"), M.value("R"))
    t_m = fs.formulas.mechanical_time_constant(M.value("R"), M.value("J_r"), M.value("K_m"), M.value("K_e"))
    np.testing.assert_allclose([t_e, t_m], [0.133e-3, 14.8e-3], rtol=5e-3)
    np.testing.assert_allclose(M.value("L"), 0.953e-3, rtol=1e-3)
    np.testing.assert_allclose(
        fs.formulas.effective_resistance_damping(M.value("K_m"), M.value("K_e"), M.value("R")), 0.296e-3, rtol=2e-3
    )
    # the printed time constants disagree with the table: ratios on opposite sides of 4
    assert M.value("t_m,printed") / M.value("t_e,printed") < 4 < t_m / t_e
    assert M["L"].status == "reconstructed" and M["J_r"].status == "printed"


# --- §2.2 ---------------------------------------------------------------------------
def test_closed_form_eq_2_24_is_the_thesis_expression():
    t, n = slide.t, slide.n
    phi0, f0, wn = sym("phi0"), sym("f0"), sym("omega_n")
    expected = (phi0 - f0 * (2 * n + 1)) * sp.cos(wn * t) + (-1) ** n * f0
    assert sp.simplify(slide.derive_closed_form() - expected) == 0


def test_closed_form_solves_ode_and_pieces_join():
    checks = slide.verify_closed_form()
    assert all(v == 0 for v in checks.values()), checks


def test_closed_form_against_numerical_integration():
    from scipy.integrate import solve_ivp

    phi0, f0, wn = 1.0, 0.05, 2 * np.pi
    expr = slide.derive_closed_form()
    f = sp.lambdify((slide.t, slide.n, sym("phi0"), sym("f0"), sym("omega_n")), expr)
    ts = np.linspace(0, 4.4, 500)
    closed = f(ts, np.floor(wn * ts / np.pi), phi0, f0, wn)
    # integrate half cycle by half cycle (sign fixed on each), restarting at each rest point
    x, v, t0, out = phi0, 0.0, 0.0, np.empty_like(ts)
    for _ in range(9):
        s = -1.0 if x > 0 else 1.0
        sol = solve_ivp(
            lambda t, y, s=s: [y[1], -(wn**2) * y[0] - f0 * wn**2 * s],
            (t0, t0 + np.pi / wn),
            [x, v],
            rtol=1e-12,
            atol=1e-14,
            dense_output=True,
        )
        sel = (ts >= t0) & (ts <= t0 + np.pi / wn)
        out[sel] = sol.sol(ts[sel])[0]
        t0, x, v = t0 + np.pi / wn, sol.y[0, -1], 0.0
    np.testing.assert_allclose(closed, out, atol=1e-9)


def test_envelopes_eq_2_25_2_26():
    staircase, linear = slide.derive_envelopes()
    t = slide.t
    phi0, f0, wn = sym("phi0"), sym("f0"), sym("omega_n")
    assert sp.simplify(linear - (phi0 - 2 * f0 * wn * t / sp.pi)) == 0
    assert sp.simplify(staircase - (phi0 - 2 * f0 * sp.floor(wn * t / sp.pi))) == 0
    np.testing.assert_allclose(
        fs.formulas.sliding_oscillator_envelope(1.0, 0.05, 2 * np.pi, [0.0, 0.5, 2.0]), [1.0, 0.9, 0.6], rtol=1e-12
    )
    assert fs.formulas.sliding_oscillator_half_cycles_to_stop(1.0, 0.05) == 10


# --- §2.3 ---------------------------------------------------------------------------
def test_specific_solution_eq_2_32():
    t, t_j, x_j, v_j, f_u, s = pmap.t, pmap.t_j, pmap.x_j, pmap.v_j, pmap.f_u, pmap.s
    m, f_C = sym("m"), sym("f_C")
    expected = (f_u - s * f_C) / (2 * m) * (t - t_j) ** 2 + v_j * (t - t_j) + x_j
    assert sp.simplify(pmap.derive_specific_solution() - expected) == 0


def test_map_eq_2_35_symbolic():
    p, t_s, psi = sym("p"), sym("t_s"), sym("psi")
    W, w = pmap.derive_map()
    assert sp.simplify(W - sp.Matrix([[1 - p / 2, t_s], [-p / t_s, 1]])) == sp.zeros(2, 2)
    assert sp.simplify(w - sp.Matrix([psi / 2, psi / t_s])) == sp.zeros(2, 1)


def test_fixed_point_is_shifted_centre():
    s = pmap.s
    z = pmap.derive_fixed_point()
    assert sp.simplify(z - sp.Matrix([-s * sym("psi") / sym("p"), 0])) == sp.zeros(2, 1)
    np.testing.assert_allclose(
        fs.formulas.W(0.3, 0.01) @ [-0.002, 0.0] - fs.formulas.w(0.3 * 0.002, 0.01) * 1.0, [-0.002, 0.0], atol=1e-15
    )


@pytest.mark.parametrize("t_s", [1e-4, 1e-3, 0.01, 0.1])
@pytest.mark.parametrize("p", [0.01, 0.3, 2.0, 15.0])
def test_W_equals_zoh_discretisation_of_double_integrator(p, t_s):
    m = 0.7
    k_p = p * m / t_s**2
    # ZOH of x'' = u/m, then close the loop u = -k_p x_j
    A = np.array([[0.0, 1.0], [0.0, 0.0]])
    B = np.array([[0.0], [1.0 / m]])
    M = scipy.linalg.expm(np.block([[A, B], [np.zeros((1, 3))]]) * t_s)
    Ad, Bd = M[:2, :2], M[:2, 2:]
    Ad2, Bd2, *_ = scipy.signal.cont2discrete((A, B, np.eye(2), np.zeros((2, 1))), t_s, method="zoh")
    np.testing.assert_allclose(Ad, Ad2, rtol=1e-12, atol=1e-14)
    closed = Ad + Bd @ np.array([[-k_p, 0.0]])
    np.testing.assert_allclose(fs.formulas.W(p, t_s), closed, rtol=1e-10, atol=1e-12)
    # friction enters like a constant input -f_C s: w = Bd f_C, in psi = f_C t_s^2/m
    f_C = 0.37
    np.testing.assert_allclose(fs.formulas.w(f_C * t_s**2 / m, t_s), Bd[:, 0] * f_C, rtol=1e-12)


def test_reversal_time():
    tstar = pmap.derive_reversal_time()
    m, f_C = sym("m"), sym("f_C")
    assert sp.simplify(tstar - (-m * pmap.v_j / (pmap.f_u - pmap.s * f_C))) == 0
