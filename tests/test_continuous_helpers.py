"""The Ch. 4 helpers of fricsym.simulation.continuous, against independent closed forms."""

import math

import numpy as np
import pytest

from fricsym.simulation.continuous import (
    DryFrictionOscillator,
    discrepancy_from_reference,
    eigenvalue_matched_model,
    peak_envelope,
    simulate_continuous,
)

OMEGA_N, F0 = 2 * math.pi, 0.05


def _iterated_peaks(A0, f0, zeta, negative, n):
    """A_{k+1} = q (A_k - f0) - f0 by hand, q = exp(+-pi zeta/sqrt(1 - zeta^2))."""
    q = math.exp((1 if negative else -1) * math.pi * zeta / math.sqrt(1 - zeta**2))
    peaks = [A0]
    for _ in range(n):
        peaks.append(q * (peaks[-1] - f0) - f0)
    return np.array(peaks)


@pytest.mark.parametrize("zeta, negative", [(0.02, True), (0.3, True), (0.05, False), (0.6, False), (0.0, False)])
def test_peak_envelope_is_the_iterated_half_cycle_map(zeta, negative):
    n = np.arange(6)
    np.testing.assert_allclose(
        peak_envelope(n, 1.0, 0.04, zeta, negative_damping=negative),
        _iterated_peaks(1.0, 0.04, zeta, negative, 5),
        rtol=1e-12,
    )


def test_peak_envelope_passes_through_the_simulated_peaks():
    osc = DryFrictionOscillator.from_ratios(OMEGA_N, 0.02, 0.04, negative_damping=True)
    traj = simulate_continuous(osc, 1.0, 0.0)
    n = np.arange(1, traj.half_cycles + 1)
    np.testing.assert_allclose(
        np.abs(traj.peak_positions[:-1]), peak_envelope(n[:-1], 1.0, 0.04, 0.02, negative_damping=True), rtol=1e-10
    )
    with pytest.raises(ValueError, match="zeta"):
        peak_envelope(1, 1.0, 0.04, 1.0, negative_damping=True)


@pytest.mark.parametrize("zeta, negative", [(0.05, True), (0.0, False), (0.6, False)])
def test_closed_form_and_reference_agree_and_a_coarse_reference_shows(zeta, negative):
    osc = DryFrictionOscillator.from_ratios(OMEGA_N, zeta, F0, negative_damping=negative)
    same, errors = discrepancy_from_reference(osc, -0.4, 2.5, max_half_cycles=6)
    assert same and max(errors.values()) < 1e-9
    _, coarse = discrepancy_from_reference(osc, -0.4, 2.5, max_half_cycles=6, rtol=1e-4)
    assert coarse["dense x"] > 1e3 * errors["dense x"]


@pytest.mark.parametrize("p", [1e-3, 0.1, 1.0, 4.0, 8.0, 15.0])
def test_eigenvalue_matched_model_matches_the_eigenvalues_of_w_in_closed_form(p):
    # W = [[1 - p/2, t_s], [-p/t_s, 1]]: |lambda|^2 = det W = 1 + p/2, cos(theta) = trace/(2 |lambda|)
    t_s = 0.01
    model = eigenvalue_matched_model(p, t_s)
    sigma = math.log(1 + p / 2) / (2 * t_s)
    theta = math.acos((2 - p / 2) / (2 * math.sqrt(1 + p / 2)))
    omega_d = theta / t_s
    assert model.omega_n == pytest.approx(math.hypot(sigma, omega_d), rel=1e-12)
    assert model.zeta == pytest.approx(sigma / math.hypot(sigma, omega_d), rel=1e-10)
    assert model.q == pytest.approx(math.exp(math.pi * sigma / omega_d), rel=1e-10)
    assert model.samples_per_half_cycle == pytest.approx(math.pi / theta, rel=1e-12)


@pytest.mark.parametrize("n, p", [(2, 4.0), (3, 5 - math.sqrt(13)), (4, 6 - 2 * math.sqrt(7))])
def test_special_gains_have_n_samples_per_half_cycle(n, p):
    assert eigenvalue_matched_model(p).samples_per_half_cycle == pytest.approx(n, rel=1e-12)


def test_eigenvalue_matched_model_refuses_real_eigenvalues():
    with pytest.raises(ValueError, match=r"p must lie in the open interval \(0, 16\)"):
        eigenvalue_matched_model(16.0)
    with pytest.raises(ValueError, match="t_s"):
        eigenvalue_matched_model(1.0, 0.0)
