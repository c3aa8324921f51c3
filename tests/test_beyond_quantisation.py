"""The mid-riser quantiser and the rest set (notebook 06): the closed form against a brute-force
scan of the stick condition, its Δ -> 0 limit, and runs of an independent exact stepper
(m = t_s = 1, b = k = 0, P control on q(x_j), stiction f_S >= f_C) that must end inside it.
"""
from __future__ import annotations

import math

import numpy as np
import pytest
import sympy as sp

import fricsym as fs
from fricsym.derive import ch6_quantisation as Q

F = fs.formulas
RNG = np.random.default_rng(2000)


def quantise(x, delta):
    return delta * (math.floor(x / delta) + 0.5)


def run(x0, k_p, f_c, f_s, delta, n_max=20_000):
    """Exact motion of m x'' + friction = f_j (m = t_s = 1); returns (rest position or None, samples).

    Within a period the held force f is constant: the body slides with friction -s f_C; at a
    velocity zero it sticks for the rest of the period if |f| <= f_S, else slides on in the
    direction of f. At rest at a sample it breaks away if |f| > f_S.
    """
    x, v = x0, 0.0
    for j in range(n_max):
        f = -k_p * quantise(x, delta)
        if v == 0.0 and abs(f) <= f_s:
            # at rest, and the new force cannot move it: at rest for good (the sample repeats)
            return x, j
        left = 1.0
        while left > 0.0:
            s = math.copysign(1.0, v) if v != 0.0 else math.copysign(1.0, f)
            if v == 0.0 and abs(f) <= f_s:
                break  # stuck for the rest of the period
            a = f - s * f_c
            if s * a < 0 and -v / a < left:  # decelerating: stops inside the period
                t_stop = -v / a
                x, v, left = x + v * t_stop + 0.5 * a * t_stop**2, 0.0, left - t_stop
            else:
                x, v, left = x + v * left + 0.5 * a * left**2, v + a * left, 0.0
    return None, n_max


def test_quantiser_and_rest_cells():
    x, Delta = Q.x, Q.Delta
    assert Q.derive_quantiser() == Delta * (sp.floor(x / Delta) + sp.Rational(1, 2))
    c = Q.c
    n_min, n_max = Q.derive_rest_cells()
    assert n_min == sp.ceiling(-c - sp.Rational(1, 2)) and n_max == sp.floor(c - sp.Rational(1, 2))
    assert Q.derive_quantiser_magnitude_bound() == sp.Rational(1, 2)


@pytest.mark.parametrize("band_in_quanta", [0.3, 0.5, 0.51, 1.0, 1.49, 1.5, 2.2, 7.77])
def test_rest_set_against_brute_force_scan(band_in_quanta):
    """[-N Delta, N Delta) is exactly the set of x with |k_p q(x)| <= f_S (scan of every cell)."""
    delta, k_p = 0.01, 3.0
    f_s = band_in_quanta * k_p * delta
    half_width = float(F.quantised_rest_half_width(f_s, k_p, delta))
    x = (np.arange(-1200, 1200) + RNG.uniform(0, 1, 2400)) * delta / 50  # 48 points per cell
    rests = np.abs(k_p * delta * (np.floor(x / delta) + 0.5)) <= f_s
    assert np.array_equal(rests, (x >= -half_width) & (x < half_width))
    assert half_width == pytest.approx(delta * math.floor(band_in_quanta + 0.5), abs=1e-15)


def test_rest_width_limit():
    lower, upper = Q.derive_rest_width_error()
    assert sp.simplify(lower + Q.Delta / 2) == 0 and sp.simplify(upper - Q.Delta / 2) == 0
    f_s = RNG.uniform(0.001, 1.0, 200)
    k_p = RNG.uniform(0.5, 5.0, 200)
    for delta in (1e-2, 1e-4, 1e-6):
        error = F.quantised_rest_half_width(f_s, k_p, delta) - f_s / k_p
        assert np.all(error > -delta / 2 - 1e-15) and np.all(error <= delta / 2 + 1e-15)


@pytest.mark.parametrize("f_ratio", [1.0, 1.6])
def test_runs_end_inside_the_rest_set(f_ratio):
    """Exact runs (the independent stepper above) from below the critical position stop inside."""
    k_p, f_c, delta = 0.5, 0.02, 0.013  # p = 0.5, f0 = 0.04 = 3.08 quanta
    f_s = f_ratio * f_c
    half_width = float(F.quantised_rest_half_width(f_s, k_p, delta))
    ends = []
    x_crit = float(F.critical_initial_position(k_p, f_c))  # m = t_s = 1: p = k_p, psi = f_C
    for x0 in RNG.uniform(0.05, 0.8 * x_crit, 40):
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
