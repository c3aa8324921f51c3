"""Half-swing peaks, envelope shapes and the friction work per half cycle; b* of the viscous loop.

The envelope tests use signals whose envelope is known; the friction work is checked on the
exact Coulomb simulator, where it must be f_C per unit path; b* against the spectral radius
of the damped one-period matrix computed with scipy's expm (not the formula p_NS).
"""

import numpy as np
import pytest
from scipy.linalg import expm

import fricsym as fs
from fricsym.friction import Coulomb
from fricsym.simulation.friction_loop import critical_viscous_damping, simulate_friction_loop
from fricsym.simulation.half_cycles import envelope_shape, friction_work_per_half_cycle, half_swing_peaks

T = np.linspace(0.0, 10.0, 200_001)  # contains every integer t


def _swings(envelope):
    """Half swings between the zeros t = n + 1/2 of cos(pi t), the n-th of amplitude envelope(n) at t = n."""
    return envelope(np.floor(T + 0.5)) * np.cos(np.pi * T)


DISK = fs.parameters.disk_model(1.48e-3, delay=0)


@pytest.mark.parametrize(
    "envelope, shape",
    [
        (lambda t: 1 - 0.09 * t, "linear"),
        (lambda t: np.exp(-0.3 * t), "convex"),
        (lambda t: 1 - 0.009 * t**2, "concave"),
        (lambda t: np.exp(0.05 * t), "grows"),
    ],
)
def test_envelope_shape_of_known_envelopes(envelope, shape):
    result = envelope_shape(T, _swings(envelope), 1.0)
    assert result.shape == shape
    n = np.arange(10)
    np.testing.assert_allclose(result.t, n, rtol=0, atol=1e-12)
    np.testing.assert_allclose(result.peaks, envelope(n), rtol=1e-12)


def test_concavity_index_is_the_mean_height_above_the_chord():
    result = envelope_shape(T, _swings(lambda n: 1 - 0.009 * n**2), 2.0)  # the index is in units of x0
    n = np.arange(10)
    a = 1 - 0.009 * n**2
    chord = a[0] + (a[-1] - a[0]) * n / 9
    assert result.index == pytest.approx(np.mean(a[1:-1] - chord[1:-1]) / 2.0, rel=1e-12)


def test_half_swing_peaks_skip_the_incomplete_last_swing_and_need_a_crossing():
    t_n, a_n = half_swing_peaks(T[T <= 2.7], np.cos(np.pi * T[T <= 2.7]))
    np.testing.assert_allclose(t_n, [0.0, 1.0, 2.0], atol=1e-4)
    assert half_swing_peaks(T, 1 + T)[0].size == 0
    assert envelope_shape(T, 1 + T, 1.0).shape == "too few swings"
    with pytest.raises(ValueError, match="x0"):
        envelope_shape(T, np.cos(T), 0.0)
    with pytest.raises(ValueError, match="t and x"):
        half_swing_peaks(T, T[:-1])


def test_friction_work_is_f_C_per_unit_path_for_coulomb_friction():
    exact = fs.simulate(DISK, 1.25, 0.0, n_samples=400)
    ratio = friction_work_per_half_cycle(DISK, exact.x, exact.v, -DISK.k_p * exact.x[:-1])
    assert ratio.size >= 8
    np.testing.assert_allclose(ratio, 1.0, rtol=0, atol=1e-9)
    loop = simulate_friction_loop(DISK, 1.25, law=Coulomb(DISK.f_C), n_samples=200)
    np.testing.assert_allclose(friction_work_per_half_cycle(DISK, loop.x, loop.v, loop.control_force), 1.0, atol=1e-8)


def test_friction_work_of_a_law_with_less_force_is_less():
    loop = simulate_friction_loop(DISK, 1.25, law=Coulomb(0.9 * DISK.f_C), n_samples=200)
    ratio = friction_work_per_half_cycle(DISK, loop.x, loop.v, loop.control_force)
    assert np.all(ratio < 0.95) and np.all(ratio > 0.85)


def test_friction_work_refuses_a_spring_a_damper_or_a_delay():
    run = fs.simulate(DISK, 1.0, 0.0, n_samples=20)
    for bad in (DISK.with_(k=1e-3), DISK.with_(b=1e-5), DISK.with_(delay=1)):
        with pytest.raises(ValueError, match="k = 0, b = 0 and delay = 0"):
            friction_work_per_half_cycle(bad, run.x, run.v, -DISK.k_p * run.x[:-1])
    with pytest.raises(ValueError, match="control_force"):
        friction_work_per_half_cycle(DISK, run.x, run.v, run.x)


def _spectral_radius(sys, b):
    """|lambda|_max of the one-period map of m x'' + b x' = -k_p x_j, from expm of the augmented flow."""
    m, k_p, t_s = sys.m, sys.k_p, sys.t_s
    flow = np.array([[0.0, 1.0, 0.0], [0.0, -b / m, 1.0 / m], [0.0, 0.0, 0.0]])  # state (x, v, f_u)
    E = expm(flow * t_s)
    W = E[:2, :2] + np.outer(E[:2, 2], [-k_p, 0.0])
    return max(abs(np.linalg.eigvals(W)))


@pytest.mark.parametrize("sys", [DISK, DISK.with_(m=10 * DISK.m), DISK.with_(t_s=0.05)])
def test_critical_viscous_damping_puts_the_frictionless_loop_on_the_unit_circle(sys):
    b_star = critical_viscous_damping(sys)
    assert _spectral_radius(sys, b_star) == pytest.approx(1.0, abs=1e-10)
    assert _spectral_radius(sys, 0.99 * b_star) > 1 > _spectral_radius(sys, 1.01 * b_star)


def test_critical_viscous_damping_bad_input():
    with pytest.raises(ValueError, match="delay"):
        critical_viscous_damping(DISK.with_(delay=1))
    with pytest.raises(ValueError, match="sys.b"):
        critical_viscous_damping(DISK.with_(b=1e-5))
    with pytest.raises(ValueError, match="sys.p must be below"):
        critical_viscous_damping(DISK.with_(k_p=DISK.k_p * 1e4))
