"""Ch. 3 sampled sliding oscillator: symbolic identities, limits, and exact simulation.

The simulation checks use the tests' oracle (tests/oracle.py: an exact stepper written
from the model of §2.3, independent of the package's simulator) and its bisection of the
boundary between stopping and diverging.
"""

from __future__ import annotations

import numpy as np
import oracle
import pytest
import sympy as sp
from hypothesis import given, settings
from hypothesis import strategies as st

import fricsym as fs
from fricsym.derive import ch2_piecewise_map as ch2
from fricsym.derive import ch3_sampled_oscillator as ch3
from fricsym.derive.spec import sym

p, psi, t_s, m, k_p, f_C, d, phi0, A, omega = (
    sym(n) for n in ("p", "psi", "t_s", "m", "k_p", "f_C", "d", "phi0", "A", "omega")
)
lam = ch3.lam
F = fs.formulas
P_GRID = np.array([1e-3, 0.01, 0.1, 0.5, 1.0, 2.0, 3.0, 4.0, 6.0, 10.0, 15.0, 15.9])


def zero(expr):
    """Symbolic identity; log1p/expm1 (precision forms of the derivations) expanded first."""
    return sp.simplify(sp.expand_func(expr)) == 0


# --------------------------------------------------------------------------- stepper
def period_step(x, v, f_u, m_, f_c, ts):
    """One sampling period of m x'' + f_C sgn(x') = f_u on the oracle; returns (x, v, stopped)."""
    x_new, v_new, zeros = oracle.interval(oracle.Loop(m_, f_c, 1.0, ts), float(x), float(v), float(f_u), ts)
    return x_new, v_new, bool(zeros)


def run(x0, p_, psi_, *, delay=0, escape, max_steps=400_000):
    """The oracle from (x0, 0) (m = t_s = 1, k_p = p, f_C = psi, x_{-1} = x0) for each x0.

    Returns (status, velocity zeros): +1 at rest for good, -1 past ``escape``.
    """
    loop = oracle.dimensionless(p_, psi_, delay=delay)
    runs = [oracle.simulate(loop, float(x), n_samples=max_steps, escape=escape) for x in np.ravel(x0)]
    assert all(r.outcome != "running" for r in runs), "undecided runs: raise max_steps"
    status = np.array([1 if r.outcome == "stop" else -1 for r in runs])
    return status, np.array([r.zeros for r in runs])


def simulated_boundary(p_, psi_, guess, *, delay=0, spread=0.08, rtol=2e-5, points=14):
    """Critical x0 (v0 = 0): the oracle's bisection on a grid (asserts the bracket and monotonicity)."""
    stops = oracle.stops(oracle.dimensionless(p_, psi_, delay=delay), escape_factor=3.0)
    return oracle.critical_position(stops, guess, spread=spread, rtol=rtol, points=points)


def W_numeric(p_):
    return F.W(p_, 1.0)


# --------------------------------------------------------------------------- §3.1
def test_characteristic_polynomial_and_eigenvalues():
    W, _ = ch2.derive_map()
    assert zero(ch3.derive_characteristic_polynomial() - (lam**2 - (2 - p / 2) * lam + 1 + p / 2))
    real, imag = ch3.derive_eigenvalues()
    assert zero(real - (1 - p / 4)) and zero(imag**2 - p * (16 - p) / 16)
    assert zero(ch3.derive_eigenvalue_modulus() ** 2 - W.det())
    assert zero(W.det() - (1 + p / 2))
    lam_1 = real + sp.I * imag
    assert zero(sp.expand(ch3.derive_characteristic_polynomial().subs(lam, lam_1)))


def test_dominant_angle_and_modulus_match_numeric_eigenvalues():
    eig = np.linalg.eigvals(W_numeric(P_GRID))
    top = np.where(eig[:, :1].imag > 0, eig[:, :1], eig[:, 1:])[:, 0]
    assert np.allclose(F.dominant_angle(P_GRID), np.angle(top), rtol=1e-12)
    assert np.allclose(F.eigenvalue_modulus(P_GRID), np.abs(top), rtol=1e-12)
    assert np.all(F.eigenvalue_modulus(P_GRID) > 1)
    assert np.allclose(F.growth_rate(P_GRID, 0.01), np.log(np.abs(top)) / 0.01, rtol=1e-12)
    assert np.allclose(F.dominant_frequency(P_GRID, 0.01), np.angle(top) / 0.01, rtol=1e-12)
    # theta(p) = pi/2 at p = 4 and -> sqrt(p) as p -> 0
    assert F.dominant_angle(4.0) == pytest.approx(np.pi / 2, rel=1e-14)
    small = np.array([1e-8, 1e-6, 1e-4])
    assert np.allclose(F.dominant_angle(small) / np.sqrt(small), 1.0, rtol=1e-3)


def test_growth_rate_symbolic():
    assert zero(ch3.derive_growth_rate() - sp.log(1 + p / 2) / (2 * t_s))
    theta = ch3.derive_dominant_angle()
    assert zero(sp.cos(theta) - (1 - p / 4) / sp.sqrt(1 + p / 2))


def test_delayed_map_and_cubic():
    M, friction = ch3.derive_delayed_map()
    cubic = ch3.derive_delayed_characteristic_polynomial()
    # the characteristic cubic of the delayed loop (thesis Eq. 2.21), written out here: constant term +p/2
    assert zero(cubic - (lam**3 - 2 * lam**2 + (1 + p / 2) * lam + p / 2))
    # numeric: the delayed map reproduces the exact stepper over a period without reversal
    p_, psi_ = 0.3, 0.01
    Mn = np.array(M.subs({p: p_, t_s: 1}).tolist(), dtype=float)
    fn = np.array(friction.subs({psi: psi_, t_s: 1}).tolist(), dtype=float)[:, 0]
    state = np.array([0.7, 2.0, 0.5])  # fast motion: no reversal in this period
    x1, v1, stopped = period_step(state[0], state[1], -p_ * state[2], 1.0, psi_, 1.0)
    assert not stopped
    assert np.allclose(Mn @ state - fn * 1.0, [x1, v1, state[0]], rtol=1e-13)


def test_delayed_loop_unstable_for_every_gain():
    margins, stable = ch3.derive_delayed_instability()
    assert stable == sp.EmptySet
    assert zero(margins[0] - (1 - p**2 / 4))
    # the product of the roots (−p/2) alone leaves 0 < p < 2 open: the second margin closes it
    assert (
        sp.solve_univariate_inequality(
            margins[1].subs(p, sp.Symbol("u", real=True)) > 0, sp.Symbol("u", real=True), relational=False
        ).intersect(sp.Interval.open(0, 2))
        == sp.EmptySet
    )
    roots = np.array([np.roots(F.delayed_characteristic_coefficients(x)) for x in P_GRID])
    assert np.all(np.abs(roots).max(axis=1) > 1)


def test_pd_stability_region():
    result = ch3.derive_pd_stability()
    assert zero(ch3.derive_pd_characteristic_polynomial() - (lam**2 - (2 - p / 2 - d) * lam + 1 - d + p / 2))
    assert zero(result["P(1)"] - p)
    assert result["d_bounds"] == {"P(-1)=0": [2], "P(0)=1": [p / 2], "P(0)=-1": [p / 2 + 2]}
    # numeric: eigenvalues inside the unit disk iff p/2 < d < 2 (points off the boundary)
    rng = np.random.default_rng(3)
    pp, dd = rng.uniform(0.01, 6, 4000), rng.uniform(-0.5, 3, 4000)
    keep = (np.abs(dd - pp / 2) > 1e-3) & (np.abs(dd - 2) > 1e-3)
    pp, dd = pp[keep], dd[keep]
    W_pd = np.array(ch3.derive_pd_map().subs(t_s, 1).tolist())
    f = sp.lambdify((p, d), sp.Matrix(W_pd), "numpy")  # test-only evaluation of the derived matrix
    mats = np.moveaxis(np.array(f(pp, dd), dtype=float), (0, 1), (-2, -1))
    stable = np.abs(np.linalg.eigvals(mats)).max(axis=-1) < 1
    assert np.array_equal(stable, (pp / 2 < dd) & (dd < 2))
    assert not np.any(stable & (pp >= 4))


# --------------------------------------------------------------------------- §3.2
def test_energy_change_per_period():
    change, step = ch3.derive_energy_change()
    s = ch3.s
    assert zero(change - (k_p / 2 * step**2 - s * f_C * step))
    # numeric: a period without reversal, E = m v^2/2 + k_p x^2/2
    p_, psi_ = 0.2, 0.01
    x0, v0 = 0.4, 1.5
    x1, v1, stopped = period_step(x0, v0, -p_ * x0, 1.0, psi_, 1.0)
    assert not stopped
    energy = lambda xx, vv: vv**2 / 2 + p_ * xx**2 / 2  # noqa: E731
    assert energy(x1, v1) - energy(x0, v0) == pytest.approx(p_ / 2 * (x1 - x0) ** 2 - psi_ * abs(x1 - x0), rel=1e-12)


def test_modified_energy_is_scaled_by_det_W():
    H, P = ch3.derive_modified_energy()
    x, v = ch3.x, ch3.v
    assert zero(H - (m * v**2 / 2 + k_p * x**2 / 2 - k_p * t_s / 4 * x * v))
    W, _ = ch2.derive_map()
    W_phys = W.subs({p: k_p * t_s**2 / m})
    assert (W_phys.T * P * W_phys - (1 + k_p * t_s**2 / (2 * m)) * P).applyfunc(sp.simplify) == sp.zeros(2, 2)
    # numeric: H_{j+1} = (1 + p/2) H_j along the frictionless map
    rng = np.random.default_rng(1)
    for p_ in (0.05, 1.0, 7.0, 15.0):
        Wn = W_numeric(p_)

        def h(z, p_=p_):
            return z[1] ** 2 / 2 + p_ * z[0] ** 2 / 2 - p_ / 4 * z[0] * z[1]

        z = rng.normal(size=2)
        assert h(Wn @ z) == pytest.approx((1 + p_ / 2) * h(z), rel=1e-12)
    # positive definite iff p < 16
    assert sp.solve(sp.Eq(P.det().subs(k_p, p * m / t_s**2), 0), p) == [16]


def test_effective_viscous_damping():
    assert zero(ch3.derive_effective_viscous_damping() - 4 * f_C / (sp.pi * omega * A))
    tt = np.linspace(0.0, 2 * np.pi / 3.0, 200_001)
    vel = -0.7 * 3.0 * np.sin(3.0 * tt)
    coulomb = 0.2 * np.trapezoid(np.abs(vel), tt)
    b_eq = F.effective_viscous_damping(0.2, 3.0, 0.7)
    assert b_eq * np.trapezoid(vel**2, tt) == pytest.approx(coulomb, rel=1e-8)


def test_zoh_negative_damping():
    exact = ch3.derive_zoh_negative_damping()
    assert zero(exact - m / t_s * sp.log(1 + k_p * t_s**2 / (2 * m)))
    assert zero(ch3.derive_zoh_negative_damping_colgate() - k_p * t_s / 2)
    # exact value reproduces the sampled growth rate: sigma = b/(2m)
    for ts in (1e-3, 0.01, 0.1):
        b = F.zoh_negative_damping(0.04, 15.5e-3, ts)
        assert b / (2 * 0.04) == pytest.approx(F.growth_rate(15.5e-3 * ts**2 / 0.04, ts), rel=1e-12)
    ratios = F.zoh_negative_damping(1.0, 2.0, np.array([0.1, 0.01, 0.001])) / F.zoh_negative_damping_colgate(
        2.0, np.array([0.1, 0.01, 0.001])
    )
    assert np.all(np.diff(np.abs(ratios - 1)) < 0) and abs(ratios[-1] - 1) < 1e-6


def test_passivity_bounds():
    f0 = psi / p
    assert zero(ch3.derive_passivity_bound() - 8 * f_C / (sp.pi * omega * k_p * t_s))
    assert zero(ch3.derive_critical_position_passivity() - 8 * f0 / (sp.pi * sp.sqrt(p)))
    assert zero(ch3.derive_critical_position_dominant_frequency() - 8 * f0 / (sp.pi * ch3.derive_dominant_angle()))
    psi_ = 0.05 * P_GRID
    f0n = psi_ / P_GRID
    assert np.allclose(
        fs.formulas.critical_initial_position(P_GRID, psi_, method="passivity"),
        8 * f0n / (np.pi * np.sqrt(P_GRID)),
        rtol=1e-12,
        atol=0,
    )
    assert np.allclose(
        fs.formulas.critical_initial_position(P_GRID, psi_, method="dominant_frequency"),
        8 * f0n / (np.pi * F.dominant_angle(P_GRID)),
        rtol=1e-12,
        atol=0,
    )


# --------------------------------------------------------------------------- §3.3
def test_half_cycle_growth():
    q = ch3.derive_half_cycle_growth()
    theta = ch3.derive_dominant_angle()
    log_q = sp.expand_log(sp.log(q), force=True)
    assert zero(log_q - sp.pi * sp.log(1 + p / 2) / (2 * theta))
    # = e^{sigma T_half}, T_half = pi t_s/theta
    assert zero(log_q - ch3.derive_growth_rate() * sp.pi * t_s / theta)
    assert F.half_cycle_growth(4.0) == pytest.approx(3.0, rel=1e-14)  # |lambda|^2 = 3, two samples


def test_peak_map_sequence_and_fixed_point():
    q = ch3.q
    step = ch3.derive_peak_map()
    f0 = psi / p
    assert zero(step - (q * (A - f0) - f0))
    seq = ch3.derive_peak_sequence()
    n = ch3.n
    assert zero(seq.subs(n, 0) - phi0)
    assert zero(seq.subs(n, n + 1) - step.subs(A, seq))
    a_star = ch3.derive_limit_cycle_in_q()
    assert zero(a_star - f0 * (q + 1) / (q - 1))
    assert zero(step.subs(A, a_star) - a_star)


def test_coth_form_equals_fixed_point_form():
    theta_symbol = sp.Symbol("Theta", positive=True)
    coth_form = ch3.derive_critical_position_coth()
    (angle,) = coth_form.atoms(sp.atan2)
    assert angle == ch3.derive_dominant_angle()  # theta = atan2(Im lambda, Re lambda)
    assert zero(sp.cos(angle).rewrite(sp.sqrt) - (1 - p / 4) / sp.sqrt(1 + p / 2))
    a = ch3.derive_critical_position().subs(angle, theta_symbol)
    b = coth_form.subs(angle, theta_symbol)
    assert zero((a - b).rewrite(sp.exp))
    assert zero(b - psi / p * sp.coth(sp.pi * sp.log(1 + p / 2) / (4 * theta_symbol)))


def test_envelope_and_its_continuous_limit():
    envelope = ch3.derive_envelope()
    a_star = ch3.derive_critical_position()
    t = ch3.t
    ratio = (envelope - a_star) / (phi0 - a_star)
    assert zero(sp.expand_log(sp.log(ratio), force=True) - ch3.derive_growth_rate() * t)
    # Thesis Eq. (2.26): Phi(t) = phi0 - 2 f0 omega_n t/pi, f0 = f_C/k_p, omega_n = sqrt(k_p/m)
    linear = phi0 - 2 * (f_C / k_p) * sp.sqrt(k_p / m) * t / sp.pi
    assert zero(ch3.derive_envelope_continuous_limit() - linear)


def test_half_cycles_to_stop_symbolic_and_limits():
    n_real = ch3.derive_half_cycles_to_stop()
    seq = ch3.derive_peak_sequence()
    assert zero(sp.expand_log(seq.subs(ch3.n, n_real) - psi / p, force=True))
    F_n = F.number_of_half_cycles_to_stop
    # the numeric count is the ceiling of the derived n_real
    for p_, psi_, x0 in ((0.1, 0.005, 0.2), (1.0, 0.3, 0.5), (3.0, 0.3, 0.15)):
        n_exact = float(n_real.subs(ch3.q, ch3.derive_half_cycle_growth()).subs({p: p_, psi: psi_, phi0: x0}))
        assert F_n(x0, p_, psi_) == max(np.ceil(n_exact), 1)
    p_, psi_ = 0.1, 0.005
    crit = F.critical_initial_position(p_, psi_)
    f0 = psi_ / p_
    assert F_n(0.9 * f0, p_, psi_) == 0
    assert F_n(1.01 * crit, p_, psi_) == np.inf
    counts = F_n(np.linspace(1.01 * f0, 0.999 * crit, 50), p_, psi_)
    assert np.all(np.diff(counts) >= 0) and counts[0] >= 1
    # the rounded count satisfies A_{k} <= f0 < A_{k-1} along the peak map
    for x0, k in zip(
        np.linspace(1.5 * f0, 0.99 * crit, 7), F_n(np.linspace(1.5 * f0, 0.99 * crit, 7), p_, psi_), strict=False
    ):
        peaks = [x0]
        for _ in range(int(k)):
            peaks.append(F.peak_map_next(peaks[-1], p_, psi_))
        assert peaks[-1] <= f0 < peaks[-2]


def test_special_subset_gains_exact():
    gain = ch3.derive_special_subset_gain()
    N = ch3.N
    assert zero(gain.subs(N, 2) - 4)
    assert zero(gain.subs(N, 3) - (5 - sp.sqrt(13)))
    assert zero(gain.subs(N, 4) - (6 - 2 * sp.sqrt(7)))
    c = sp.Symbol("c", nonnegative=True)  # cos(pi/N) >= 0 for N >= 2
    assert zero(gain.subs(sp.cos(sp.pi / N), c) - 4 * ((1 + c**2) - sp.sqrt(c**4 + 3 * c**2)))
    Ns = np.arange(2, 30)
    assert np.allclose(F.dominant_angle(F.special_subset_gain(Ns)), np.pi / Ns, rtol=1e-12)
    with pytest.raises(ValueError, match="N"):
        F.special_subset_gain(1)


def test_special_subset_gain_without_cancellation():
    """The conjugate form is the same expression and stays within 2 ulp where the plain one cancels."""
    gain, accurate = ch3.derive_special_subset_gain(), ch3.derive_special_subset_gain_accurate()
    assert zero(accurate - gain)
    Ns = [2, 3, 4, 5, 7, 10, 31, 100, 1000, 10**4, 10**6]
    exact = np.array([float(sp.N(gain.subs(ch3.N, n), 40)) for n in Ns])
    np.testing.assert_allclose(F.special_subset_gain(np.array(Ns)), exact, rtol=4.5e-16, atol=0)
    assert F.special_subset_gain(2) == 4.0  # the sticking-orbit range starts exactly here


# --------------------------------------------------------------------------- numeric
def test_validation_messages():
    for bad in (0.0, -1.0, 16.0, 20.0, np.nan):
        with pytest.raises(ValueError, match="p"):
            F.dominant_angle(bad)
        with pytest.raises(ValueError, match="p"):
            F.critical_initial_position_delayed(bad, 0.1)
    with pytest.raises(ValueError, match=r"method.*peak_map.*dominant_frequency.*passivity"):
        F.critical_initial_position(1.0, 0.1, method="describing_function")
    with pytest.raises(ValueError, match="psi"):
        F.critical_initial_position(1.0, 0.0)
    with pytest.raises(ValueError, match="phi0"):
        F.number_of_half_cycles_to_stop(-1.0, 1.0, 0.1)


def test_small_gain_limits_agree():
    small = np.array([1e-8, 1e-6, 1e-4])
    psi_ = small * 0.01
    for method in ("peak_map", "dominant_frequency", "passivity"):
        scaled = F.critical_initial_position(small, psi_, method=method) * np.sqrt(small) / 0.01
        assert np.allclose(scaled, 8 / np.pi, rtol=2e-4)
    assert F.critical_initial_position_delayed(1e-6, 1e-8) * 1e-3 / 0.01 == pytest.approx(
        8 / np.pi / 3, rel=3e-6
    )  # delay triples the ZOH's negative damping at leading order (measured 1.2e-6)


@settings(settings.get_profile("light"))
@given(st.floats(1e-4, 15.9), st.floats(1e-3, 10.0))
def test_methods_ordered_and_linear_in_psi(p_, f0):
    values = [
        F.critical_initial_position(p_, f0 * p_, method=m) for m in ("passivity", "dominant_frequency", "peak_map")
    ]
    assert values[0] < values[1] < values[2]
    assert F.critical_initial_position(p_, 2 * f0 * p_) == pytest.approx(2 * values[2], rel=1e-12)
    delayed = F.critical_initial_position_delayed(p_, f0 * p_)
    assert f0 < delayed < values[2]


def test_vectorised_shapes():
    grid_p = np.array([[0.1], [1.0]])
    grid_psi = np.array([0.01, 0.02, 0.03])
    for method in ("peak_map", "dominant_frequency", "passivity"):
        assert F.critical_initial_position(grid_p, grid_psi, method=method).shape == (2, 3)
    out = F.critical_initial_position_delayed(grid_p, grid_psi)
    assert out.shape == (2, 3)
    assert out[1, 2] == pytest.approx(F.critical_initial_position_delayed(1.0, 0.03), rel=1e-14)


# --------------------------------------------------------------------------- simulation
@pytest.mark.parametrize(
    "p_, tolerance", [(0.01, 5e-3), (0.1, 5e-3), (0.5, 5e-3), (1.0, 5e-3), (2.0, 5e-3), (3.0, 1.5e-2), (4.0, 1.5e-2)]
)
def test_peak_map_boundary_against_simulation(p_, tolerance):
    psi_ = p_  # f0 = 1
    formula = F.critical_initial_position(p_, psi_)
    simulated = simulated_boundary(p_, psi_, formula)
    assert abs(formula / simulated - 1) < tolerance


@pytest.mark.parametrize("N", [3, 4, 6])
def test_peak_map_exact_on_special_subset(N):
    p_ = F.special_subset_gain(N)
    formula = F.critical_initial_position(p_, p_)
    assert abs(formula / simulated_boundary(p_, p_, formula, spread=0.02, rtol=2e-6) - 1) < 1e-5


@pytest.mark.parametrize("p_", [0.01, 0.1, 0.5, 1.0])
def test_delayed_boundary_against_simulation(p_):
    formula = F.critical_initial_position_delayed(p_, p_)
    simulated = simulated_boundary(p_, p_, formula, delay=1)
    assert abs(formula / simulated - 1) < 1.5e-2


@pytest.mark.parametrize("p_, share_equal", [(0.1, 1.0), (1.0, 0.95), (3.0, 0.9), (4.0, 1.0)])
def test_half_cycles_to_stop_against_simulation(p_, share_equal):
    """Velocity zeros of the exact motion = peak-map count (exact at p = 4, N = 2), else ±1."""
    crit = F.critical_initial_position(p_, p_)
    x0 = np.linspace(1.05, 0.98 * crit, 120)
    status, zeros = run(x0, p_, p_, escape=3 * crit)
    assert np.all(status == 1)
    predicted = F.number_of_half_cycles_to_stop(x0, p_, p_)
    assert np.max(np.abs(zeros - predicted)) <= 1
    assert np.mean(zeros == predicted) >= share_equal


# -- few samples per half cycle: the two-sample sticking orbit ---------------------------------
# -- the unit delay, phase resolved: the reversal period and the bounded orbit ---------------
def _reversal_map(name, p_, sigma_):
    """The generated [A | b] of a delayed reversal period at one (p, sigma)."""
    return F.formula(name)(p_, sigma_)


def test_delayed_reversal_maps_symbolic():
    fraction, slide, stick, stick_two = ch3.derive_delayed_reversal()
    y_v, y_prev, sigma = ch3.y_v, ch3.y_prev, ch3.sigma
    assert zero(fraction - y_v / (p * y_prev))  # τ*/t_s: the held force minus friction is −k_p f0 y_prev
    M_unit = ch3.derive_delayed_map()[0].subs(t_s, 1)
    assert zero(sp.Matrix(slide[:, :3] + M_unit).norm())  # friction leaves the linear part alone
    b0, b1 = slide[:, 3].subs(sigma, 0), slide[:, 3].subs(sigma, 1)
    assert b0 == sp.Matrix([-2, 0, -2])  # −2 c/f0, c = (f0, 0, f0): derive_delayed_fixed_point
    assert ch3.derive_delayed_fixed_point() == sp.Matrix([-ch3.s * psi / p, 0, -ch3.s * psi / p])
    # a left eigenvector of M sees the jump 1 at σ = 0 and λ at σ = 1 (b1 = M b0), for every p
    assert zero(sp.Matrix(b1 - M_unit * b0).norm())
    assert stick_two[1, :] == sp.zeros(1, 4) and stick_two[0, :] == stick_two[2, :]  # (x*, 0, x*)


@pytest.mark.parametrize(
    "x_prev_, x_j_, name",
    [
        (-1.8, -1.9, "delayed_reversal_slide"),  # held sample outside the band: slides on
        (-0.6, -1.5, "delayed_reversal_stick"),  # inside: rests for the rest of the period
        (-0.6, -0.9, "delayed_reversal_stick_two"),  # and the next held sample too: two periods
    ],
)
def test_delayed_reversal_maps_on_the_stepper(x_prev_, x_j_, name):
    """The generated maps against this file's exact stepper over the reversal period(s)."""
    p_ = 0.8  # f0 = 1 (psi = p), m = t_s = 1; moving left about the centre +1
    y = np.array([x_j_ - 1, 0.0, x_prev_ - 1])
    y[1] = p_ * y[2] * 0.37  # velocity that vanishes at τ* = 0.37 of the period
    x, v = x_j_, y[1]
    x1, v1, stopped = period_step(np.array(x), np.array(v), -p_ * x_prev_, 1.0, p_, 1.0)
    assert stopped
    after = [float(x1), float(v1), x_j_]
    if name == "delayed_reversal_stick_two":
        x2, v2, _ = period_step(x1, v1, -p_ * x_j_, 1.0, p_, 1.0)
        after = [float(x2), float(v2), float(x1)]
    expected = -(np.array(after) - np.array([-1.0, 0.0, -1.0]))  # about the new centre −1, flipped
    maps = _reversal_map(name, p_, 1 - 0.37)
    assert np.allclose(maps[:, :3] @ y + maps[:, 3], expected, rtol=0, atol=1e-13)


@pytest.mark.parametrize("p_", [0.64, 1.1])
def test_delayed_phase_resolved_on_the_stepper(p_):
    """Against this file's independent stepper; a single pass on R* is off where reversals stick."""
    from fricsym.formulas._phase_resolved import DelayedSpiral, _reversal_pass

    formula = F.critical_initial_position_delayed(p_, p_, method="phase_resolved")
    simulated = simulated_boundary(p_, p_, formula, delay=1, spread=2e-4, rtol=5e-9)
    assert abs(formula / simulated - 1) <= 5e-9  # the bisection's resolution (measured: inside it)
    spiral = DelayedSpiral(np.array([p_]))
    q, r_star = spiral.growth()
    single = 1 + _reversal_pass(spiral, q, r_star)[0][0]
    if p_ == 0.64:  # the worst single pass measured on a dense grid in [0.3, 1]
        assert 1.9e-3 < single / simulated - 1 < 2.1e-3


def test_delayed_shifted_cubic():
    """The cubic in u = λ − 1 that the delayed eigenvalues are polished on (no cancellation as p → 0)."""
    u = sp.Symbol("u")
    cubic = lam**3 - 2 * lam**2 + (1 + p / 2) * lam + p / 2
    assert sp.expand(cubic.subs(lam, 1 + u) - (u**3 + u**2 + p / 2 * u + p)) == 0


def test_delayed_phase_resolved_small_gain():
    """Full precision as p → 0, and the recursion meets its closed form to 1e-10 at the switch."""
    import mpmath as mp

    from fricsym.formulas._phase_resolved import DELAYED_SMALL_GAIN, DelayedSpiral, bounded_orbit_excess

    def closed_form(p_):  # f0 (q + 1)/(q − 1) over f0, the root of the cubic to 50 digits
        with mp.workdps(50):
            roots = mp.polyroots([1, -2, 1 + mp.mpf(p_) / 2, mp.mpf(p_) / 2], maxsteps=200, extraprec=200)
            root = max(roots, key=lambda r: (abs(r), mp.im(r)))
            q = abs(root) ** (mp.pi / mp.arg(root))
            return float((q + 1) / (q - 1))

    small = np.array([1e-12, 1e-10, 1e-8, 1e-6, DELAYED_SMALL_GAIN])
    resolved = F.critical_initial_position_delayed(small, small * 0.3, method="phase_resolved") / 0.3
    assert np.allclose(resolved, [closed_form(x) for x in small], rtol=1e-14, atol=0)
    # the recursion itself just above the switch and at twice it: 0.0039 p² from the closed form (measured)
    gains = np.array([DELAYED_SMALL_GAIN, 2 * DELAYED_SMALL_GAIN])
    excess, settled = bounded_orbit_excess(DelayedSpiral(gains))
    error = (1 + excess) / np.array([closed_form(x) for x in gains]) - 1
    assert settled.all() and abs(error[0]) < 1e-10 and 1.2e-10 < abs(error[1]) < 1.8e-10, error
    # up to p = 0.03 the first pass is the value: the radius iteration would change it by < 1e-11
    gains = np.array([1e-3, 0.01, 0.03])
    excess, settled = bounded_orbit_excess(DelayedSpiral(gains))
    np.testing.assert_allclose(
        F.critical_initial_position_delayed(gains, gains, method="phase_resolved"), 1 + excess, rtol=1e-11, atol=0
    )
    # both on the asymptote 8 f0/(3π√p), with a correction of order p
    assert np.allclose(resolved[-2:] * np.sqrt(small[-2:]) * 3 * np.pi / 8 - 1, 1.18 * small[-2:], rtol=0.01)


def test_delayed_phase_resolved_settles():
    """The orbit settles over 0 < p <= 6 (a 0.05 grid above 2) except in a narrow band at p = 2.43."""
    from fricsym.formulas.ch3 import DELAYED_PHASE_RESOLVED_MAX_P

    grid = np.concatenate([np.arange(2.0, DELAYED_PHASE_RESOLVED_MAX_P + 1e-9, 0.05), [2.42, 2.44]])
    values = F.critical_initial_position_delayed(grid, grid, method="phase_resolved")
    assert np.all(np.isfinite(values)) and np.all((values > 1) & (values < 1.3))
    with pytest.raises(ValueError, match="does not settle"):
        F.critical_initial_position_delayed(2.43, 2.43, method="phase_resolved")


def test_delayed_phase_resolved_validation_and_shapes():
    from fricsym.formulas.ch3 import DELAYED_PHASE_RESOLVED_MAX_P

    with pytest.raises(ValueError, match="p must satisfy"):
        F.critical_initial_position_delayed(DELAYED_PHASE_RESOLVED_MAX_P * 1.01, 1.0, method="phase_resolved")
    with pytest.raises(ValueError, match="method"):
        F.critical_initial_position_delayed(1.0, 1.0, method="phase")
    with pytest.raises(ValueError, match="psi"):
        F.critical_initial_position_delayed(1.0, -1.0, method="phase_resolved")
    grid_p = np.array([[0.1], [1.0]])
    grid_psi = np.array([0.01, 0.02, 0.03])
    out = F.critical_initial_position_delayed(grid_p, grid_psi, method="phase_resolved")
    assert out.shape == (2, 3)
    assert out[1, 2] == pytest.approx(
        F.critical_initial_position_delayed(1.0, 0.03, method="phase_resolved"), rel=1e-12
    )
    assert out[0, 1] == pytest.approx(2 * out[0, 0], rel=1e-12)  # linear in psi


def test_sticking_orbit_is_derived():
    from fricsym.derive import ch3_sampled_oscillator as ch3
    from fricsym.derive.spec import sym

    p_, psi_ = sym("p"), sym("psi")
    x0_crit, fraction, x1, slope = ch3.derive_sticking_orbit()
    assert sp.simplify(x0_crit - (psi_ / p_) * p_**2 / (p_**2 - 4 * p_ + 8)) == 0
    assert sp.solve(sp.Eq(fraction, 1), p_) == [4]  # the velocity zero reaches the sample at p = 4
    assert sp.simplify(x0_crit.subs(p_, 4) - ch3.derive_critical_position().subs(p_, 4)) == 0  # = 2 f0
    assert all(float(slope.subs(p_, v)) > 1 for v in (4.0, 6.0, 10.0))  # unstable orbit


@pytest.mark.parametrize("p_", [4.0, 4.3, 5.5, 7.0, 8.5, 10.0, 10.3, 10.6])
def test_sticking_orbit_is_the_true_boundary(p_):
    predicted = F.critical_initial_position(p_, 0.01 * p_, method="sticking_orbit")
    # in the window (p > 9.95) the search resolves every sliver down to rtol: keep rtol coarse there
    rtol = 1e-9 if p_ < 9.95 else 1e-6
    true = fs.analysis.critical_initial_position(fs.SampledOscillator.from_dimensionless(p_, 0.01 * p_), rtol=rtol)
    assert predicted == pytest.approx(true, rel=2 * rtol)


def test_sticking_orbit_one_half_cycle_on_the_simulator():
    """From x0 on the orbit: at rest on sample 2 at -x0, having stuck inside period 2."""
    p_ = 6.0
    x0 = F.critical_initial_position(p_, p_, method="sticking_orbit")  # f0 = 1: 9/5
    traj = fs.simulate(fs.SampledOscillator.from_dimensionless(p_, p_), x0, 0.0, n_samples=2)
    assert traj.x[2] == pytest.approx(-x0, rel=1e-12) and traj.v[2] == 0.0
    assert traj.reversal_sticks[0] and traj.reversal_times[0] == pytest.approx(1 + 2 / (p_ - 2), rel=1e-12)


def test_sticking_orbit_range():
    """The orbit is the true boundary at both ends of STICKING_ORBIT_RANGE and not just outside."""
    from fricsym.formulas.ch3 import STICKING_ORBIT_RANGE

    low, high = STICKING_ORBIT_RANGE
    # close below the upper end the slivers thin out: at 10.687 the search reports the first
    # sliver it resolves, 1.6e-5 above the orbit (measured); 10.68 is resolved
    for p_, on_orbit in ((low, True), (10.68, True), (low - 0.01, False), (high + 1e-4, False)):
        true = fs.analysis.critical_initial_position(fs.SampledOscillator.from_dimensionless(p_, p_))
        orbit = p_ * p_ / (p_ * p_ - 4 * p_ + 8)
        assert (abs(true / orbit - 1) < 2e-6) == on_orbit, (p_, true, orbit)
    with pytest.raises(ValueError, match="p must satisfy"):
        F.critical_initial_position(10.7, 10.7, method="sticking_orbit")
    # the dispatcher's range is closed: both ends give the orbit, the next floats outside raise
    for edge in (low, high):
        orbit = edge * edge / (edge * edge - 4 * edge + 8)  # f0 = psi/p = 1
        assert F.critical_initial_position(edge, edge, method="sticking_orbit") == pytest.approx(orbit, rel=1e-14)
    for outside in (np.nextafter(low, 0.0), np.nextafter(high, 20.0)):
        with pytest.raises(ValueError, match="p must satisfy"):
            F.critical_initial_position(outside, outside, method="sticking_orbit")


# -- full precision over the stated range (against the same expression at 50 digits) ---------
PRECISION_P = np.concatenate([[1e-12], np.geomspace(1e-12, 16.0, 60)[1:-1], [16 * (1 - 1e-9)]])
PRECISION_FORMULAS = [  # (name, arguments besides p, the range of p)
    ("eigenvalue_modulus", {}, (0, 16)),
    ("dominant_angle", {}, (0, 16)),
    ("dominant_frequency", {"t_s": 0.37}, (0, 16)),
    ("growth_rate", {"t_s": 0.37}, (0, 16)),
    ("half_cycle_growth", {}, (0, 16)),
    ("critical_initial_position_peak_map", {"psi": 0.37}, (0, 16)),
    ("critical_initial_position_dominant_frequency", {"psi": 0.37}, (0, 16)),
    ("critical_initial_position_passivity", {"psi": 0.37}, (0, 16)),
    ("critical_initial_position_sticking_orbit", {"psi": 0.37}, (2, 16)),
]


@pytest.mark.parametrize("name, others, p_range", PRECISION_FORMULAS)
def test_formula_precision_over_the_range(name, others, p_range):
    """1e-10 relative on 60 log-spaced p from 1e-12 to 16 (1 - 1e-9), ends of the range included."""
    formula = F.formula(name)
    expr = formula.expr
    p_values = PRECISION_P[(PRECISION_P > p_range[0]) & (PRECISION_P < p_range[1])]
    p_values = np.concatenate([p_values, [p_range[0] * (1 + 1e-9)] if p_range[0] else [], [p_range[1] * (1 - 1e-9)]])
    worst = 0.0
    for p_ in p_values:
        got = float(formula(p=p_, **others))
        exact = {p: sp.Float(repr(float(p_)), 60), **{sym(k): sp.Float(repr(v), 60) for k, v in others.items()}}
        reference = float(sp.N(expr.subs(exact), 50))
        worst = max(worst, abs(got / reference - 1))
    assert worst < 1e-10, worst
