"""Generalised Maxwell-slip friction (fricsym.friction.GeneralizedMaxwellSlip).

Checks: steady sliding gives the Stribeck curve (plus sigma_2 v); the scalar fast path of
the state equation equals the array kernel; one element is a Maxwell (elastic, then
slipping) element and N elements start with the stiffness sum k_i; the pre-sliding
hysteresis obeys the Masing rules, its loops close and an inner loop returns to the outer
loop (non-local memory, which LuGre lacks); stiff elements give the Coulomb loop;
invalid parameters are named.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st
from scipy.integrate import solve_ivp

from fricsym.friction import Coulomb, GeneralizedMaxwellSlip, LuGre, Stribeck
from fricsym.simulation import SampledOscillator
from fricsym.simulation.friction_loop import simulate_friction_loop

# Three elements with slip displacements alpha_i f_C / k_i = 0.5, 1, 2 (x 1e-4 m).
F_C = 1.0
WEIGHTS = np.array([0.5, 0.3, 0.2])
SLIP = np.array([0.5e-4, 1e-4, 2e-4])
STIFFNESS = WEIGHTS * F_C / SLIP


def coulomb_elements(switch_width=1e-3, **kwargs):
    """f_S = f_C: a constant slip limit, the setting of the Masing rules."""
    return GeneralizedMaxwellSlip(
        STIFFNESS, WEIGHTS, F_C, F_C, v_S=0.01, C=kwargs.pop("C", 1e3), switch_width=switch_width, **kwargs
    )


def impose(law, waypoints, speed=1e-5, points=201, z0=None):
    """Drive x(t) through ``waypoints`` (from x = 0) at constant |v|; returns per segment
    (x, F) sampled at ``points`` points, and the final state."""
    z = np.zeros(law.n_states) if z0 is None else np.asarray(z0, float)
    x_start, segments = 0.0, []
    for x_end in waypoints:
        v = speed * math.copysign(1.0, x_end - x_start)
        duration = abs(x_end - x_start) / speed
        t = np.linspace(0.0, duration, points)
        sol = solve_ivp(
            lambda _t, state, v=v: np.atleast_1d(law.state_derivative(v, state)),
            (0.0, duration),
            z,
            method="LSODA",
            t_eval=t,
            rtol=1e-11,
            atol=1e-14 * law.state_scale,
        )
        assert sol.success
        states = sol.y.T if isinstance(law, GeneralizedMaxwellSlip) else sol.y[0]  # LuGre: one scalar state
        segments.append((x_start + v * t, np.asarray(law.force(v, states))))
        z, x_start = sol.y[:, -1], x_end
    return segments, z


def virgin_force(x):
    """Elastic-perfectly-slipping elements in parallel: sum_i min(k_i |x|, alpha_i f_C) sgn(x)."""
    x = np.asarray(x, float)[..., None]
    return np.sum(np.minimum(STIFFNESS * np.abs(x), WEIGHTS * F_C), axis=-1) * np.sign(x[..., 0])


# ---------------------------------------------------------------- steady sliding


@given(
    n=st.integers(1, 5),
    seed=st.integers(0, 2**31 - 1),
    f_C=st.floats(0.01, 100.0),
    ratio=st.floats(1.0, 3.0),
    v_S=st.floats(1e-3, 1.0),
    delta_S=st.floats(0.5, 3.0),
    sigma_2=st.floats(0.0, 10.0),
    v=st.floats(-10.0, 10.0).filter(lambda v: abs(v) > 1e-6),
)
def test_steady_sliding_gives_the_stribeck_curve(n, seed, f_C, ratio, v_S, delta_S, sigma_2, v):
    rng = np.random.default_rng(seed)
    weights = rng.uniform(0.1, 1.0, n)
    weights /= weights.sum()
    law = GeneralizedMaxwellSlip(
        10 ** rng.uniform(2, 7, n),
        weights,
        f_C,
        ratio * f_C,
        v_S,
        delta_S=delta_S,
        C=10 ** rng.uniform(-1, 4),
        sigma=rng.uniform(0, 100, n),
        sigma_2=sigma_2,
    )
    stribeck = Stribeck(f_C, ratio * f_C, v_S, delta_S=delta_S, b=sigma_2)
    z_ss = law.steady_state_state(v)
    assert z_ss.shape == (n,)
    assert law.steady_state_force(v) == pytest.approx(stribeck.force(v), rel=1e-14)
    # dz/dt vanishes at the steady state (to rounding of the loading ratio 1) ...
    rates = np.asarray(law.state_derivative(v, z_ss))
    rate_rounding = 1e-14 * (abs(v) + law.C * weights / np.asarray(law.stiffness))
    assert np.all(np.abs(rates) <= rate_rounding)
    # ... so the force there, micro-damping included, is the steady-state force (up to sigma_i
    # times that rounding).
    assert law.force(v, z_ss) == pytest.approx(
        stribeck.force(v), abs=1e-15 * ratio * f_C + np.sum(np.asarray(law.sigma) * rate_rounding)
    )


@pytest.mark.parametrize("v", [-0.05, 0.002, 0.3])
def test_sliding_from_relaxed_elements_reaches_the_steady_state(v):
    law = GeneralizedMaxwellSlip(
        STIFFNESS, WEIGHTS, F_C, 1.5 * F_C, v_S=0.01, C=50.0, sigma=[0.1, 0.0, 0.2], sigma_2=0.4
    )
    # Sticking takes alpha_i s(v)/(k_i |v|) <= 2e-4 * 1.5 / 0.002 = 0.15 s; the slip law then relaxes at
    # C/s(v) >= 33 /s: 2 s is many time constants.
    sol = solve_ivp(
        lambda _t, z: law.state_derivative(v, z), (0.0, 2.0), np.zeros(3), method="LSODA", rtol=1e-11, atol=1e-15
    )
    z_end = sol.y[:, -1]
    np.testing.assert_allclose(z_end, law.steady_state_state(v), rtol=5e-13)  # measured 4.8e-14
    assert law.force(v, z_end) == pytest.approx(float(law.steady_state_force(v)), rel=5e-13)  # measured 4.2e-14


# ---------------------------------------------------------------- kernels and shapes


def test_scalar_fast_path_equals_the_array_kernel_and_shapes_broadcast():
    law = GeneralizedMaxwellSlip(
        [1e4, 3e3, 1e3, 500.0],
        [0.4, 0.3, 0.2, 0.1],
        1.0,
        1.25,
        0.1,
        C=100.0,
        switch_width=0.05,
        sigma=[1.0, 0.0, 2.0, 0.5],
    )
    rng = np.random.default_rng(7)
    limits = np.asarray(law.slip_displacements(0.0))
    v = np.concatenate(([0.0, -0.0], rng.normal(0.0, 0.3, 500)))
    z = rng.uniform(-1.1, 1.1, (v.size, 4)) * limits  # stick, layer, slip and past-limit states
    batch = law.state_derivative(v, z)
    single = np.array([law.state_derivative(float(vi), zi) for vi, zi in zip(v, z, strict=False)])
    assert batch.shape == (v.size, 4)
    np.testing.assert_allclose(single, batch, rtol=1e-13, atol=1e-16)
    assert np.all(batch[:2] == 0.0)  # at rest every element sticks
    forces = law.force(v, z)
    assert forces.shape == v.shape
    np.testing.assert_allclose([law.force(float(vi), zi) for vi, zi in zip(v, z, strict=False)], forces, rtol=1e-14)
    undamped = GeneralizedMaxwellSlip(
        [1e4, 3e3, 1e3, 500.0], [0.4, 0.3, 0.2, 0.1], 1.0, 1.25, 0.1, C=100.0, sigma_2=0.7
    )
    np.testing.assert_allclose(
        [undamped.force(float(vi), zi) for vi, zi in zip(v, z, strict=False)], undamped.force(v, z), rtol=1e-13
    )
    # broadcasting: one state for many velocities, and a grid of velocities x states
    assert law.force(v, z[0]).shape == v.shape
    assert law.state_derivative(v[:, None], z[None, :7]).shape == (v.size, 7, 4)
    assert isinstance(law.force(0.1, z[0]), float) and law.steady_state_state([0.1, -0.2]).shape == (2, 4)
    one = GeneralizedMaxwellSlip(2e3, 1.0, 1.0, 1.0, 0.1, C=10.0)
    assert one.n_states == 1 and one.force(0.0, 1e-4) == pytest.approx(0.2, rel=1e-15)  # scalar z for N = 1


# ---------------------------------------------------------------- pre-sliding


@pytest.mark.parametrize("speed", [1e-5, 1e-2])
def test_one_element_is_a_maxwell_element(speed):
    k, f = 1e4, 2.0
    law = GeneralizedMaxwellSlip(k, 1.0, f, f, v_S=0.01, C=1e3)
    ((x, force),) = impose(law, [3 * f / k], speed=speed, points=301)[0]
    elastic = x <= (1 - law.switch_width) * f / k
    # Sticking is integrated exactly: F = k x, the spring of a Maxwell element ...
    np.testing.assert_allclose(force[elastic], k * x[elastic], rtol=1e-14, atol=1e-16 * f)  # measured 6e-16
    # ... and past the slip displacement f/k the element slides at the slip force f.
    np.testing.assert_allclose(force, np.minimum(k * x, f), rtol=0, atol=law.switch_width * f)
    assert np.all(force <= f * (1 + 1e-12)) and force[-1] == pytest.approx(f, rel=2e-13)  # measured 2.2e-14


def test_presliding_stiffness_is_the_sum_of_the_element_stiffnesses():
    sigma = np.array([0.3, 0.0, 1.2])
    law = GeneralizedMaxwellSlip(STIFFNESS, WEIGHTS, F_C, 1.5 * F_C, v_S=0.01, C=10.0, sigma=sigma)
    speed = 1e-5
    ((x, force),) = impose(law, [0.9 * SLIP[0]], speed=speed)[0]
    assert law.presliding_stiffness == pytest.approx(STIFFNESS.sum(), rel=1e-15)
    # Below the smallest slip displacement every element sticks: F = (sum k_i) x + (sum sigma_i) v.
    np.testing.assert_allclose(force, STIFFNESS.sum() * x + sigma.sum() * speed, rtol=1e-14)  # measured 5.9e-16
    # and the slope drops to sum_{i >= 2} k_i once the first element slips
    slip = np.asarray(law.slip_displacements(speed))  # alpha_i s(v)/k_i, about 1.5 SLIP here (v << v_S)
    ((x2, force2),) = impose(law, [slip[1]], speed=speed)[0]
    between = (x2 > 1.1 * slip[0]) & (x2 < 0.9 * slip[1])  # element 1 slips, elements 2 and 3 stick
    slope = np.polyfit(x2[between], force2[between], 1)[0]
    assert slope == pytest.approx(STIFFNESS[1:].sum(), rel=1e-6)


# ---------------------------------------------------------------- hysteresis


def test_virgin_curve_and_masing_reversal_branch():
    law = coulomb_elements()
    amplitude = 1.5e-4  # the first two elements slip, the third does not
    (x_up, f_up), (x_down, f_down) = impose(law, [amplitude, -amplitude])[0]
    # The knees are rounded over switch_width f_C, but no sample of this path falls in a knee
    # layer: the branches match to the integrator's accuracy (measured 1.6e-14 f_C).
    tolerance = 2e-13 * F_C
    np.testing.assert_allclose(f_up, virgin_force(x_up), rtol=0, atol=tolerance)
    # Masing: the branch after a reversal at A is the virgin curve, doubled in both axes.
    masing = f_up[-1] - 2 * virgin_force((amplitude - x_down) / 2)
    np.testing.assert_allclose(f_down, masing, rtol=0, atol=tolerance)
    # which really is hysteresis: at x = 0 the two branches differ by more than 10 % of f_C
    middle = len(x_down) // 2
    assert abs(x_down[middle]) < 1e-12 and f_down[middle] - float(virgin_force(0.0)) < -0.1 * F_C


def test_outer_loop_closes_and_an_inner_loop_returns_to_it():
    law = coulomb_elements()
    # Reversal points away from the knees; in the inner loop b -> c the first element slips.
    amplitude, b, c = 1.5e-4, 0.3e-4, -0.9e-4
    # The outer ascending branch is split at c (same direction, so the same motion) to sample
    # its part c -> A on the grid of the inner loop's last segment; b lies on that grid.
    outer, z_outer = impose(law, [amplitude, -amplitude, c, amplitude])
    with_inner, z_inner = impose(law, [amplitude, -amplitude, b, c, amplitude])
    closing, _ = impose(law, [amplitude, -amplitude, amplitude, -amplitude])
    f_top_first = outer[0][1][-1]
    # the outer loop closes: the same force at +A on every pass, and the loop is odd-symmetric
    assert closing[2][1][-1] == pytest.approx(f_top_first, abs=5e-15 * F_C)  # measured 3.3e-16 f_C
    assert closing[3][1][-1] == pytest.approx(-f_top_first, abs=5e-15 * F_C)
    # return-point memory: back at b after the inner loop b -> c -> b the force is the one at b
    # before, and the motion on to +A follows the outer branch as if the inner loop had not happened
    (x_outer, f_outer), (x_last, f_last) = outer[-1], with_inner[-1]
    np.testing.assert_allclose(x_last, x_outer, rtol=0, atol=1e-15)
    at_b = int(np.argmin(np.abs(x_last - b)))
    assert abs(x_last[at_b] - b) < 1e-15 and abs(with_inner[2][0][-1] - b) < 1e-15
    assert with_inner[2][1][-1] == pytest.approx(f_outer[at_b], abs=5e-15 * F_C)  # at b on the way up
    np.testing.assert_allclose(f_last[at_b:], f_outer[at_b:], rtol=0, atol=1e-14 * F_C)  # measured 6.7e-16
    np.testing.assert_allclose(z_inner, z_outer, rtol=0, atol=1e-13 * SLIP.min())  # measured 8.1e-15
    # Non-local memory: moving up through x = 0 the force depends on the past reversal points
    # (here by k_1 (2 SLIP_1 + c) = 0.1 f_C: the first element has not slipped again yet).
    at_zero = int(np.argmin(np.abs(x_last)))
    assert abs(x_last[at_zero]) < 1e-15
    assert f_outer[at_zero] - f_last[at_zero] == pytest.approx(STIFFNESS[0] * (2 * SLIP[0] + c), abs=1e-14 * F_C)


def test_lugre_has_no_return_point_memory():
    """Contrast: LuGre's single bristle drifts off the outer branch after an inner loop."""
    sigma_0 = F_C / 1e-4
    law = LuGre(sigma_0, 0.0, 0.0, F_C, F_C, v_S=0.01)
    amplitude, b, c = 1.5e-4, 0.3e-4, -0.9e-4
    outer, _ = impose(law, [amplitude, -amplitude, c, amplitude])
    with_inner, _ = impose(law, [amplitude, -amplitude, b, c, amplitude])
    at_b = int(np.argmin(np.abs(with_inner[-1][0] - b)))
    mismatch = abs(with_inner[-1][1][at_b] - outer[-1][1][at_b])
    assert mismatch > 0.05 * F_C


# ---------------------------------------------------------------- Coulomb limit and the loop

M, K_P, T_S, X0 = 1.0, 10.0, 0.1, 0.5
LOOP = SampledOscillator(m=M, f_C=F_C, k_p=K_P, t_s=T_S)  # the loop; its friction comes from law=


def test_stiff_elements_give_the_coulomb_loop():
    reference = simulate_friction_loop(LOOP, X0, law=Coulomb(F_C), n_samples=40)
    v_scale = X0 * math.sqrt(K_P / M)
    errors = []
    for stiffness in (1e3, 1e4, 1e5):
        law = GeneralizedMaxwellSlip(stiffness * np.array([0.7, 0.3]), [0.6, 0.4], F_C, F_C, v_S=1.0, C=1e3)
        result = simulate_friction_loop(LOOP, X0, law=law, n_samples=40, rtol=1e-8)
        # |k_i z_i| <= alpha_i f_S is invariant
        assert result.z.shape == (41, 2)
        assert np.all(np.abs(result.z * law.stiffness) <= np.array(law.weights) * F_C * (1 + 1e-8))  # measured 2e-9
        errors.append(max(np.abs(result.x - reference.x).max() / X0, np.abs(result.v - reference.v).max() / v_scale))
    # measured: 0.057, 0.019, 0.0062 -- about 1/sqrt(stiffness)
    assert errors[0] > errors[1] > errors[2] and errors[2] < 0.007 and errors[0] / errors[2] > 8


def test_force_tends_to_coulomb_after_a_short_slide_for_stiff_elements():
    v, duration = 0.01, 2e-3
    errors = []
    for stiffness in (1e4, 1e5, 1e6, 1e7):
        law = GeneralizedMaxwellSlip(stiffness * np.array([0.5, 0.5]), [0.5, 0.5], F_C, F_C, v_S=0.01, C=1e3)
        ((_, force),) = impose(law, [v * duration], speed=v, points=2)[0]
        errors.append(abs(force[-1] - F_C))
    assert all(a > b for a, b in zip(errors, errors[1:], strict=False)) and errors[-1] < 1e-9


# ---------------------------------------------------------------- validation

GOOD = dict(stiffness=[1e4, 1e3], weights=[0.7, 0.3], f_C=1.0, f_S=1.5, v_S=0.01, C=10.0)


@pytest.mark.parametrize(
    "change, name",
    [
        (dict(stiffness=[1e4, -1.0]), "stiffness"),
        (dict(stiffness=[]), "stiffness"),
        (dict(stiffness=[[1e4, 1e3]]), "stiffness"),
        (dict(stiffness=[1e4, float("nan")]), "stiffness"),
        (dict(weights=[0.7, 0.2]), "weights"),  # sum 0.9
        (dict(weights=[1.0, 0.0]), "weights"),
        (dict(weights=[0.5, 0.3, 0.2]), "weights"),  # one weight per element
        (dict(f_C=0.0), "f_C"),
        (dict(f_S=0.5), "f_S"),
        (dict(v_S=0.0), "v_S"),
        (dict(delta_S=-2.0), "delta_S"),
        (dict(C=0.0), "C"),
        (dict(C=float("inf")), "C"),
        (dict(sigma=[1.0, -1.0]), "sigma"),
        (dict(sigma=[1.0, 2.0, 3.0]), "sigma"),
        (dict(sigma_2=-0.1), "sigma_2"),
        (dict(switch_width=0.0), "switch_width"),
        (dict(switch_width=1.0), "switch_width"),
    ],
)
def test_invalid_parameters_name_the_argument(change, name):
    with pytest.raises(ValueError, match=rf"^{name} must"):
        GeneralizedMaxwellSlip(**(GOOD | change))


def test_invalid_states_and_velocities_are_named():
    law = GeneralizedMaxwellSlip(**GOOD)
    with pytest.raises(ValueError, match=r"^z must have its last axis of length 2"):
        law.force(0.1, [0.0, 0.0, 0.0])
    with pytest.raises(ValueError, match=r"^z must have its last axis of length 2"):
        law.state_derivative(0.1, 0.0)
    with pytest.raises(ValueError, match=r"^z must"):
        law.force(0.1, [0.0, float("nan")])
    with pytest.raises(ValueError, match=r"^v must"):
        law.state_derivative(float("inf"), [0.0, 0.0])
    with pytest.raises(ValueError, match=r"^z0 must hold 2 value"):
        simulate_friction_loop(LOOP, X0, law=law, n_samples=2, z0=0.0)
    with pytest.raises(TypeError):
        GeneralizedMaxwellSlip([1e4], [1.0], 1.0, 1.0, 0.01)  # C is required


def test_parameters_compare_and_hash_like_the_other_laws():
    a, b = GeneralizedMaxwellSlip(**GOOD), GeneralizedMaxwellSlip(**GOOD)
    assert a == b and hash(a) == hash(b) and a != GeneralizedMaxwellSlip(**(GOOD | dict(C=11.0)))
    assert a.parameters()["weights"] == (0.7, 0.3) and "GeneralizedMaxwellSlip(stiffness=" in repr(a)
