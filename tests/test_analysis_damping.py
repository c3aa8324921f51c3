"""fricsym.analysis.damping: the Ch. 5 checks on the exact simulator, against independent quantities."""

import numpy as np
import pytest

import fricsym as fs
from fricsym.analysis import damping

F = fs.formulas


@pytest.mark.parametrize("p", [1e-3, 0.5, 2.0, 4.0, 30.0, 5000.0])
def test_neimark_sacker_damping_is_the_root_of_p_ns(p):
    delta = damping.neimark_sacker_damping(p)
    assert F.neimark_sacker_gain(delta) == pytest.approx(p, rel=1e-13)


def test_neimark_sacker_damping_follows_the_inverted_series_for_small_gains():
    # p = 2δ + δ²/3 + O(δ³) inverts to δ = p/2 − p²/24 + O(p³)
    p = np.array([1e-4, 1e-3])
    np.testing.assert_allclose(damping.neimark_sacker_damping(p), p / 2 - p**2 / 24, rtol=1e-6)


@pytest.mark.parametrize("bad", [0.0, -1.0, np.nan])
def test_neimark_sacker_damping_rejects_a_gain_outside_its_range(bad):
    with pytest.raises(ValueError, match="p"):
        damping.neimark_sacker_damping(bad)


@pytest.mark.parametrize("p", [0.3, 2.0, 3.9])
def test_loop_matrix_without_damping_is_the_map_of_eq_2_35(p):
    # x1 = x + v + f/2, v1 = v + f over one period with f = −p x (m = t_s = 1)
    expected = np.array([[1 - p / 2, 1.0], [-p, 1.0]])
    np.testing.assert_allclose(damping.frictionless_loop_matrix(p, 0.0), expected, rtol=0, atol=1e-14)


@pytest.mark.parametrize("delta", [0.05, 0.5, 3.0, 20.0])
def test_loop_matrix_from_expm_equals_the_derived_damped_map(delta):
    np.testing.assert_allclose(
        damping.frictionless_loop_matrix(1.7, delta), F.W_damped(1.7, delta, 1.0), rtol=1e-12, atol=1e-14
    )


def test_loop_matrix_with_the_unit_delay_holds_the_force_as_a_third_state():
    matrix = damping.frictionless_loop_matrix(0.4, 0.0, d=0.7, delay=1)
    assert matrix.shape == (3, 3)
    np.testing.assert_allclose(matrix[2], [-0.4, -0.7, 0.0])
    np.testing.assert_allclose(matrix[:2, :2], [[1.0, 1.0], [0.0, 1.0]], atol=1e-15)  # the free double integrator
    np.testing.assert_allclose(matrix[:2, 2], [0.5, 1.0], atol=1e-15)  # a unit force for one period


def test_spectral_radius_broadcasts_and_is_one_on_the_neimark_sacker_boundary():
    deltas = np.array([0.1, 0.5, 2.0])
    radius = damping.frictionless_spectral_radius(F.neimark_sacker_gain(deltas), deltas)
    assert radius.shape == (3,)
    np.testing.assert_allclose(radius, 1.0, rtol=0, atol=1e-12)
    grid = damping.frictionless_spectral_radius(np.array([[0.5], [1.0]]), np.array([0.1, 0.6, 0.9]))
    assert grid.shape == (2, 3)
    assert isinstance(damping.frictionless_spectral_radius(0.5, 0.3), float)


@pytest.mark.parametrize("factor, decays", [(0.97, True), (1.03, False)])
def test_frictionless_decay_tells_decay_from_growth_across_the_boundary(factor, decays):
    run = damping.frictionless_decay(factor * F.neimark_sacker_gain(0.5), 0.5)
    assert (run.radius < 1) is decays
    assert run.decays is decays and run.grows is not decays
    assert run.n_samples >= 10


def test_frictionless_decay_refuses_a_loop_on_its_boundary():
    with pytest.raises(ValueError, match="too close to 1"):
        damping.frictionless_decay(F.neimark_sacker_gain(0.5), 0.5)


@pytest.mark.parametrize("p, fraction", [(1.0, 0.0), (3.5, 0.75)])
@pytest.mark.parametrize("phase", [0.1, 0.7])
def test_one_period_with_a_reversal_follows_the_jump_factor(p, fraction, phase):
    delta = fraction * damping.neimark_sacker_damping(p)
    simulated, predicted = damping.one_period_with_reversal(p, delta, phase)
    assert abs(simulated / predicted - 1) < 1e-10


@pytest.mark.parametrize(
    "kwargs, message",
    [
        (dict(p=1.0, delta=3.0, phase=0.5), "real eigenvalues"),
        (dict(p=1.0, delta=0.0, phase=1.0), "phase"),
        (dict(p=1.0, delta=0.0, phase=0.5, radius=1.5), "radius"),
    ],
)
def test_one_period_with_a_reversal_rejects_what_has_no_reversal(kwargs, message):
    with pytest.raises(ValueError, match=message):
        damping.one_period_with_reversal(**kwargs)


def test_proven_divergent_above_the_critical_position_only():
    system = fs.SampledOscillator(m=1.0, f_C=0.5, k_p=0.5, t_s=1.0)  # f0 = 1, x0_crit ≈ 3.92 f0 (§3.3)
    assert damping.proven_divergent(system, 6.0)
    assert not damping.proven_divergent(system, 3.0)


def test_boundary_ratios_at_the_special_gain_are_one():
    # p = 4, δ = 0: the reversals fall on sampling instants and x0_crit = 2 f0 exactly (§3.3.2)
    ratios = damping.damped_boundary_ratios([4.0], [0.0], methods=("phase_resolved",))
    assert ratios["phase_resolved"].shape == (1, 1)
    assert abs(ratios["phase_resolved"][0, 0] - 1) < 2e-6  # the search resolves x0_crit to rtol 1e-6
    assert fs.analysis.critical_over_f0_cached(4.0, 0.0) == pytest.approx(2.0, rel=2e-6)


@pytest.mark.parametrize(
    "kwargs, message",
    [
        (dict(p_values=[1.0], fractions=[1.0]), "fractions"),
        (dict(p_values=[0.0], fractions=[0.5]), "p_values"),
        (dict(p_values=[1.0], fractions=[0.5], methods=("exact",)), "methods"),
    ],
)
def test_boundary_ratios_reject_a_grid_outside_their_range(kwargs, message):
    with pytest.raises(ValueError, match=message):
        damping.damped_boundary_ratios(**kwargs)
