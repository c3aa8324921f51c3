"""PI/PID control with the integral state I_j = t_s sum_{i<=j} x_i (notebook 06): symbolic
identities, limits (k_i -> 0 is §3.1's PD loop; latency rho = 0 / 1), and numeric checks
against the tests' oracle (an exact stepper) of the frictionless loop (m = t_s = 1).
"""

from __future__ import annotations

import numpy as np
import oracle
import sympy as sp

import fricsym as fs
from fricsym.derive import ch3_sampled_oscillator as ch3
from fricsym.derive import ch6_integral as I

p, d, p_i, rho, psi = I.p, I.d, I.p_i, I.rho, I.psi
lam = I.lam
F = fs.formulas


def run_explicit(x0, v0, p_, d_, pi_, n, rho_=0.0):
    """The frictionless PID loop on the tests' oracle (m = t_s = 1): I_j = I_{j-1} + x_j,
    f_j = -p x_j - d v_j - p_i I_j, held from t_j + rho to t_{j+1} + rho.

    Returns the rows (x_j, v_j, I_{j-1}, f_{j-1}) for j < n (f_{-1} from the pre-start sample
    (x0, v0) with I_{-1} = 0)."""
    run = oracle.simulate(oracle.dimensionless(p_, 0.0, d=d_, p_i=pi_, rho=rho_), x0, v0, n_samples=n - 1)
    assert run.stop_index is None and len(run.x) == n
    integral_before = np.concatenate([[0.0], run.integral[:-1]])
    force_before = np.concatenate([[-p_ * x0 - d_ * v0], run.force[:-1]])
    return np.column_stack([run.x, run.v, integral_before, force_before])


def test_characteristic_polynomial_form():
    expected = lam**3 + (d + p / 2 + p_i / 2 - 3) * lam**2 + (3 - 2 * d + p_i / 2) * lam + d - p / 2 - 1
    assert sp.expand(I.derive_pid_characteristic_polynomial() - expected) == 0


def test_zero_integral_gain_is_the_pd_loop():
    """k_i -> 0: the cubic is (lambda - 1) times the PD quadratic of §3.1 (the integral is a free sum)."""
    cubic = I.derive_pid_characteristic_polynomial().subs(p_i, 0)
    assert sp.expand(cubic - (lam - 1) * ch3.derive_pd_characteristic_polynomial()) == 0


def test_fixed_point_absorbs_friction_in_the_integral():
    fixed = I.derive_pid_fixed_point()
    assert fixed[0] == 0 and fixed[1] == 0
    # k_i I = -s f_C, i.e. I = -s f_C/k_i
    k_i, f_C = I.k_i, I.f_C
    physical = fixed[2].subs({psi: f_C * I.t_s**2 / I.m, p_i: k_i * I.t_s**3 / I.m})
    assert sp.simplify(physical + I.s * f_C / k_i) == 0


def test_stability_region_closed_form():
    region = I.derive_pid_stability_region()
    assert region["d_lower"] == p / 2 and region["d_upper"] == 2
    assert sp.simplify(region["p_i_upper"] - 2 * p * (2 * d - p) / (p + 4 - 2 * d)) == 0
    assert sp.simplify(region["p_i_supremum"] - 2 * (4 - p)) == 0
    # the p_i -> 0 edge of the region is the PD region p/2 < d < 2 of §3.1
    pd_bounds = ch3.derive_pd_stability()["d_bounds"]
    assert pd_bounds["P(-1)=0"] == [2] and pd_bounds["P(0)=1"] == [p / 2]


def test_region_agrees_with_spectral_radius_of_explicit_loop(rng):
    """Inside the closed-form region the loop (its map, checked against the explicit
    recursion below) is Schur stable, outside it is not."""
    inside = outside = 0
    for _ in range(400):
        p_ = rng.uniform(0.05, 4.5)
        d_ = rng.uniform(max(p_ / 2 - 0.3, 0.0), 2.3)
        pi_ = rng.uniform(0.0, 2.4 * max(4 - p_, 0.2))
        in_region = p_ / 2 < d_ < 2 and pi_ < float(F.pid_integral_gain_limit(p_, d_))
        M = np.asarray(F.pid_map(p_, d_, pi_))
        radius = np.max(np.abs(np.linalg.eigvals(M)))
        margin_ok = bool(np.all(np.asarray(F.pid_jury_margins(p_, d_, pi_)) > 0))
        assert margin_ok == in_region
        if abs(radius - 1) > 1e-9:
            assert (radius < 1) == in_region, (p_, d_, pi_, radius)
        inside += in_region
        outside += not in_region
    assert inside > 40 and outside > 40


def test_pi_control_is_never_stable():
    p_ = np.geomspace(1e-3, 15.9, 50)[:, None]
    pi_ = np.geomspace(1e-4, 10, 40)[None, :]
    radius = np.max(np.abs(np.linalg.eigvals(F.pid_map(p_, 0.0, pi_))), axis=-1)
    assert np.all(radius > 1)


def test_map_against_explicit_recursion(rng):
    for _ in range(10):
        p_, d_, pi_ = rng.uniform(0.1, 3), rng.uniform(0, 2), rng.uniform(0, 2)
        states = run_explicit(1.0, -0.3, p_, d_, pi_, 30)
        M = np.asarray(F.pid_map(p_, d_, pi_))
        z = states[0, :3]
        for k in range(1, 30):
            z = M @ z
            # measured |map - oracle| / max|state|: 9.0e-14 (200 draws); tolerance 3.3x
            np.testing.assert_allclose(z, states[k, :3], rtol=0, atol=3e-13 * np.max(np.abs(states[k, :3])))


def test_latency_quartic_endpoints(rng):
    quartic = I.derive_pid_latency_characteristic_polynomial()
    assert sp.expand(quartic.subs(rho, 0) - lam * I.derive_pid_characteristic_polynomial()) == 0
    # rho = 1: the unit-delay PID loop, f_u,j = -k_p x_{j-1} - k_d v_{j-1} - k_i I_{j-1}:
    # from the explicit recursion, the rho = 1 map reproduces the delayed loop
    for _ in range(5):
        p_, d_, pi_ = rng.uniform(0.05, 1), rng.uniform(0, 1), rng.uniform(0, 0.5)
        states = run_explicit(0.7, 0.2, p_, d_, pi_, 25, rho_=1.0)
        M = np.asarray(F.pid_latency_map(p_, d_, pi_, 1.0))
        z = states[1]  # from sample 1 on the held force is the previous sample's
        for k in range(2, 25):
            z = M @ z
            # measured |map - oracle| / max|state|: 1.9e-15 (200 draws); tolerance 5x
            np.testing.assert_allclose(z, states[k], rtol=0, atol=1e-14 * np.max(np.abs(states[k])))


def test_latency_map_against_explicit_recursion(rng):
    for _ in range(10):
        p_, d_, pi_, r_ = rng.uniform(0.1, 3), rng.uniform(0, 2), rng.uniform(0, 2), rng.uniform(0, 1)
        states = run_explicit(1.0, 0.4, p_, d_, pi_, 20, rho_=r_)
        M = np.asarray(F.pid_latency_map(p_, d_, pi_, r_))
        z = states[1]
        for k in range(2, 20):
            z = M @ z
            # measured |map - oracle| / max|state|: 1.6e-14 (200 draws); tolerance 3x
            np.testing.assert_allclose(z, states[k], rtol=0, atol=5e-14 * np.max(np.abs(states[k])))
