"""Latency τ = ρ t_s (notebook 06): symbolic identities, the ρ = 0 / ρ = 1 endpoints against
the thesis' models (2.22) / (2.21), and numeric checks against an explicit numpy matrix.

The explicit matrix here is written from the parabola x' = x + v h + f h²/(2m),
v' = v + f h/m over the two pieces of a period (lengths ρ t_s and (1 − ρ) t_s), with
m = t_s = 1; it is independent of the sympy derivation.
"""

from __future__ import annotations

import numpy as np
import pytest
import sympy as sp

import fricsym as fs
from fricsym.derive import ch3_sampled_oscillator as ch3
from fricsym.derive import ch5_viscous_friction as ch5
from fricsym.derive import ch6_latency as L

p, d, rho, psi = L.p, L.d, L.rho, L.psi
lam = L.lam
F = fs.formulas


def explicit_matrix(p_, d_, rho_):
    """Scaled state (x, v, f_{j-1}) with m = t_s = 1, built by hand from two parabola pieces."""

    def piece(h):  # (x, v, f) -> (x, v, f) after h with the force f held
        return np.array([[1.0, h, h * h / 2], [0.0, 1.0, h], [0.0, 0.0, 1.0]])

    new_force = np.array([-p_, -d_, 0.0])  # f_j = -p x_j - d v_j, from the sample
    middle = piece(rho_)  # the old force f_{j-1} acts first
    middle[2, :] = new_force  # then the new one replaces it
    M = piece(1.0 - rho_) @ middle
    return M


def test_map_is_the_explicit_two_piece_period(rng):
    for _ in range(20):
        p_, d_, rho_ = rng.uniform(0.01, 8), rng.uniform(0, 3), rng.uniform(0, 1)
        assert np.allclose(F.latency_map(p_, d_, rho_), explicit_matrix(p_, d_, rho_), rtol=0, atol=1e-14)


def test_characteristic_polynomial_identity_and_form():
    M, _ = L.derive_latency_map_scaled()
    assert sp.expand(M.charpoly(lam).as_expr() - L.derive_latency_characteristic_polynomial(True)) == 0
    poly = L.derive_latency_characteristic_polynomial()
    expected = lam**3 + (p * (1 - rho) ** 2 / 2 - 2) * lam**2 + (1 + p / 2 + p * rho * (1 - rho)) * lam + p * rho**2 / 2
    assert sp.expand(poly - expected) == 0


def test_endpoints_are_the_thesis_models():
    poly = L.derive_latency_characteristic_polynomial()
    # rho = 0: model (2.22), the quadratic of §3.1 times lambda (the held force is never used)
    assert sp.expand(poly.subs(rho, 0) - lam * ch3.derive_characteristic_polynomial()) == 0
    # rho = 1: model (2.21), the unit-delay cubic
    assert sp.expand(poly.subs(rho, 1) - ch3.derive_delayed_characteristic_polynomial()) == 0
    # with PD control, rho = 1 is the delayed PD cubic of §5.3 at delta = 0
    pd = L.derive_latency_characteristic_polynomial(True).subs(rho, 1)
    delayed = ch5.derive_pd_characteristic_polynomial(1)
    delta = sp.Symbol("delta", positive=True)
    assert sp.simplify(pd - sp.limit(delayed, delta, 0)) == 0


def test_fixed_point_is_the_thesis_centre():
    fixed = L.derive_latency_fixed_point()
    s = L.s
    assert sp.simplify(fixed[0] + s * psi / p) == 0 and fixed[1] == 0
    assert sp.simplify(fixed[2] - s * L.f_C.subs(L.f_C, psi * L.m / L.t_s**2)) == 0


def test_eigenvalues_match_numpy_of_explicit_matrix(rng):
    for _ in range(20):
        p_, rho_ = rng.uniform(0.01, 15), rng.uniform(0, 1)
        ours = F.latency_dominant_eigenvalue(p_, rho_)
        theirs = np.linalg.eigvals(explicit_matrix(p_, 0.0, rho_))
        best = theirs[np.argmax(np.abs(theirs) + 1e-12 * np.sign(theirs.imag))]
        assert abs(ours - best.real - 1j * abs(best.imag)) < 1e-12
        roots = np.roots(np.asarray(F.latency_characteristic_coefficients(p_, 0.0, rho_)))
        assert np.max(np.abs(roots)) == pytest.approx(abs(ours), rel=1e-12)


def test_dominant_eigenvalue_endpoints():
    p_ = np.array([0.01, 0.3, 2.0, 9.0, 15.0])
    at_zero = F.latency_dominant_eigenvalue(p_, 0.0)
    assert np.allclose(np.abs(at_zero), F.eigenvalue_modulus(p_), rtol=1e-13)
    assert np.allclose(np.angle(at_zero), F.dominant_angle(p_), rtol=1e-12)
    assert np.allclose(F.latency_dominant_eigenvalue(p_, 1.0), F.delayed_dominant_root(p_), rtol=1e-12)


def test_p_control_never_stable():
    in_w, at_0, at_2 = L.derive_latency_p_control_unstable()
    assert sp.expand(at_0 - (4 * rho + 2)) == 0 and sp.expand(at_2 - 8 * rho) == 0
    # numerically: spectral radius > 1 on a dense grid, also where the proof's two margins switch
    P, R = np.meshgrid(np.geomspace(1e-3, 15.9, 160), np.linspace(0, 1, 81))
    radius = np.max(np.abs(np.linalg.eigvals(F.latency_map(P, 0.0, R))), axis=-1)
    assert np.all(radius > 1.0)
    margins = F.latency_jury_margins(P, 0.0, R)
    assert not np.any(np.all(margins > 0, axis=-1))


def test_small_gain_modulus_and_negative_damping():
    assert sp.expand(L.derive_latency_small_gain_modulus() - (1 + (sp.Rational(1, 2) + rho) * p)) == 0
    k_p, t_s = L.k_p, L.t_s
    assert sp.expand(L.derive_latency_negative_damping() - k_p * (t_s / 2 + rho * t_s)) == 0
    # rho = 0 is Colgate's k_p t_s/2 (§3.2)
    assert sp.expand(L.derive_latency_negative_damping().subs(rho, 0) - ch3.derive_zoh_negative_damping_colgate()) == 0
    # numerically the O(p) term is the slope: | |lambda|^2 - 1 - (1/2 + rho) p | = O(p^2)
    for rho_ in (0.0, 0.3, 0.7, 1.0):
        for p_ in (1e-4, 1e-3):
            modulus2 = abs(F.latency_dominant_eigenvalue(p_, rho_)) ** 2
            assert abs(modulus2 - 1 - (0.5 + rho_) * p_) < 1.3 * p_**2  # measured: 1.25 p^2 at rho = 1


def test_passivity_estimate_endpoints():
    estimate = L.derive_critical_position_latency_passivity()
    assert sp.simplify(estimate.subs(rho, 0) - ch3.derive_critical_position_passivity()) == 0
    assert sp.simplify(estimate.subs(rho, 1) - 8 * (psi / p) / (3 * sp.pi * sp.sqrt(p))) == 0


def test_peak_map_critical_position_endpoints():
    p_ = np.array([0.01, 0.1, 1.0, 3.0, 10.0])
    psi_ = 0.02 * p_
    assert np.allclose(
        F.critical_initial_position_latency(p_, psi_, 0.0), F.critical_initial_position(p_, psi_), rtol=1e-12
    )
    assert np.allclose(
        F.critical_initial_position_latency(p_, psi_, 1.0), F.critical_initial_position_delayed(p_, psi_), rtol=1e-11
    )
    # monotone in the latency: more lag, more negative damping, a smaller critical position
    grid = F.critical_initial_position_latency(0.5, 0.01, np.linspace(0, 1, 11))
    assert np.all(np.diff(grid) < 0)
    # the small-gain limit is the passivity estimate (leading order)
    small = F.critical_initial_position_latency(1e-6, 1e-8, 0.4)
    assert small == pytest.approx(F.critical_initial_position_latency(1e-6, 1e-8, 0.4, method="passivity"), rel=1e-6)


def test_pd_gain_limit_closed_form():
    limit = L.derive_pd_latency_gain_limit()
    assert sp.simplify(limit["corner"].subs(rho, 0) - 4) == 0
    assert sp.simplify(limit["tangency"].subs(rho, 1) - sp.Rational(1, 4)) == 0
    assert float(limit["switch"]) == pytest.approx(0.1423873807824548, rel=1e-14)
    # the unit-delay endpoint is §5.3's limit without damping
    assert F.pd_latency_gain_limit(1.0) == pytest.approx(F.pd_delayed_gain_limit(0.0)[0], rel=1e-14)
    # the two branches meet at the switch (continuity)
    rc = float(limit["switch"])
    assert float(limit["corner"].subs(rho, rc)) == pytest.approx(float(limit["tangency"].subs(rho, rc)), rel=1e-12)


@pytest.mark.parametrize("rho_", [0.0, 0.05, 0.1, 0.1424, 0.2, 0.35, 0.5, 0.75, 1.0])
def test_pd_gain_limit_against_spectral_radius(rho_):
    """Below p_max some d is stable, above it none (d on a fine grid; explicit numpy matrix)."""
    p_max = float(F.pd_latency_gain_limit(rho_))
    d_grid = np.linspace(0.0, 6.0, 6001)

    def some_stable(p_):
        matrices = np.stack([explicit_matrix(p_, d_, rho_) for d_ in d_grid])
        return np.any(np.max(np.abs(np.linalg.eigvals(matrices)), axis=-1) < 1.0)

    assert some_stable(p_max * (1 - 2e-3))
    assert not some_stable(p_max * (1 + 2e-3))
    # the Jury margins agree: some d is stable just below p_max, none just above
    assert np.any(F.pd_latency_stable(p_max * (1 - 2e-3), d_grid, rho_))
    assert not np.any(F.pd_latency_stable(p_max * (1 + 2e-3), d_grid, rho_))


def test_validation():
    with pytest.raises(ValueError, match="rho"):
        F.latency_map(1.0, 0.0, 1.5)
    with pytest.raises(ValueError, match="rho"):
        F.critical_initial_position_latency(1.0, 0.1, -0.1)
    with pytest.raises(ValueError, match="p"):
        F.critical_initial_position_latency(16.5, 0.1, 0.5)
