"""The mid-riser quantiser and the rest set (notebook 06): the closed form against a brute-force
scan of the stick condition, its Δ -> 0 limit, and runs of the tests' oracle (an independent exact
stepper, m = t_s = 1, b = k = 0, P control on q(x_j), stiction f_S >= f_C) that must end inside it.
"""

from __future__ import annotations

import math

import numpy as np
import oracle
import pytest
import sympy as sp

import fricsym as fs
from fricsym.derive import ch6_quantisation as Q

F = fs.formulas


def run(x0, k_p, f_c, f_s, delta, n_max=20_000):
    """The oracle's exact motion (m = t_s = 1); returns (rest position or None, samples)."""
    loop = oracle.Loop(1.0, f_c, k_p, 1.0, f_S=f_s, quantum=delta)
    result = oracle.simulate(loop, x0, n_samples=n_max)
    if result.stop_index is None:
        return None, n_max
    return result.x[result.stop_index], result.stop_index


def test_quantiser_and_rest_cells():
    x, Delta = Q.x, Q.Delta
    assert Q.derive_quantiser() == Delta * (sp.floor(x / Delta) + sp.Rational(1, 2))
    c = Q.c
    n_min, n_max = Q.derive_rest_cells()
    assert n_min == sp.ceiling(-c - sp.Rational(1, 2)) and n_max == sp.floor(c - sp.Rational(1, 2))
    assert Q.derive_quantiser_magnitude_bound() == sp.Rational(1, 2)


@pytest.mark.parametrize("band_in_quanta", [0.3, 0.5, 0.51, 1.0, 1.49, 1.5, 2.2, 7.77])
def test_rest_set_against_brute_force_scan(band_in_quanta, rng):
    """[-N Delta, N Delta) is exactly the set of x with |k_p q(x)| <= f_S (scan of every cell)."""
    delta, k_p = 0.01, 3.0
    f_s = band_in_quanta * k_p * delta
    half_width = float(F.quantised_rest_half_width(f_s, k_p, delta))
    x = (np.arange(-1200, 1200) + rng.uniform(0, 1, 2400)) * delta / 50  # 48 points per cell
    rests = np.abs(k_p * delta * (np.floor(x / delta) + 0.5)) <= f_s
    assert np.array_equal(rests, (x >= -half_width) & (x < half_width))
    assert half_width == pytest.approx(delta * math.floor(band_in_quanta + 0.5), abs=1e-15)


def test_rest_width_limit(rng):
    lower, upper = Q.derive_rest_width_error()
    assert sp.simplify(lower + Q.Delta / 2) == 0 and sp.simplify(upper - Q.Delta / 2) == 0
    f_s = rng.uniform(0.001, 1.0, 200)
    k_p = rng.uniform(0.5, 5.0, 200)
    for delta in (1e-2, 1e-4, 1e-6):
        error = F.quantised_rest_half_width(f_s, k_p, delta) - f_s / k_p
        assert np.all(error > -delta / 2 - 1e-15) and np.all(error <= delta / 2 + 1e-15)


@pytest.mark.parametrize("f_ratio", [1.0, 1.6])
def test_runs_end_inside_the_rest_set(f_ratio, rng):
    """Exact runs (the oracle) from below the critical position stop inside."""
    k_p, f_c, delta = 0.5, 0.02, 0.013  # p = 0.5, f0 = 0.04 = 3.08 quanta
    f_s = f_ratio * f_c
    half_width = float(F.quantised_rest_half_width(f_s, k_p, delta))
    ends = []
    x_crit = float(F.critical_initial_position(k_p, f_c))  # m = t_s = 1: p = k_p, psi = f_C
    for x0 in rng.uniform(0.05, 0.8 * x_crit, 40):
        rest, _ = run(float(x0), k_p, f_c, f_s, delta)
        assert rest is not None
        assert -half_width <= rest < half_width
        ends.append(rest)
    # the rest positions are spread over the band, not at one point
    assert np.ptp(ends) > half_width


def test_no_rest_when_the_band_is_below_half_a_quantum():
    """f_S/k_p < Delta/2: the rest set is empty, and the body keeps moving (residual motion)."""
    k_p, f_c, delta = 0.5, 0.002, 0.013
    assert F.quantised_rest_half_width(f_c, k_p, delta) == 0.0
    for x0 in (0.02, 0.05, 0.1):
        rest, _ = run(x0, k_p, f_c, f_c, delta, n_max=3000)
        assert rest is None
