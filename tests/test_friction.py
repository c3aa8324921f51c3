"""Friction laws (fricsym.friction) and the sampled loop with any law (friction_loop).

Laws: limiting cases and steady states. Loop: the Coulomb mode machine against the
closed-form sampled map (thesis Eq. 2.34–2.35), the viscous loop against the exact ZOH
discretisation (matrix exponential), and convergence of the regularised laws (tanh,
Karnopp, stiff LuGre) to the Coulomb loop.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st
from scipy.integrate import solve_ivp
from scipy.linalg import expm

from fricsym.friction import (
    Coulomb,
    Dahl,
    Karnopp,
    LuGre,
    SmoothCoulomb,
    Stiction,
    Stribeck,
    Viscous,
)
from fricsym.simulation import SampledOscillator
from fricsym.simulation.friction_loop import (
    NOT_REACHED,
    FrictionLoopResult,
    critical_initial_position_friction_loop,
    friction_loop_grows,
    simulate_friction_loop,
)

forces = st.floats(0.01, 100.0)
velocities = st.floats(-10.0, 10.0)
nonzero_velocities = velocities.filter(lambda v: abs(v) > 1e-6)

# A loop that slides for ~40 periods and stops: p = k_p t_s²/m = 0.1, psi = 0.01.
M, K_P, T_S, F_C, X0 = 1.0, 10.0, 0.1, 1.0, 0.5
V_SCALE = X0 * math.sqrt(K_P / M)
LOOP = SampledOscillator(m=M, f_C=F_C, k_p=K_P, t_s=T_S)  # the loop; each test's friction comes from law=


def coulomb_reference(n_samples=60, delay=0, x0=X0):
    return simulate_friction_loop(LOOP.with_(delay=delay), x0, law=Coulomb(F_C), n_samples=n_samples)


# ---------------------------------------------------------------- static laws


def test_coulomb_is_set_valued_at_rest_and_vectorised():
    law = Coulomb(2.0)
    v = np.array([-3.0, 0.0, 0.0, 0.0, 1e-9])
    applied = np.array([5.0, 1.5, -7.0, 2.0, -9.0])
    np.testing.assert_array_equal(law.force(v, applied), [-2.0, 1.5, -2.0, 2.0, 2.0])
    assert law.force(v[:, None], applied[None, :]).shape == (5, 5)
    assert law.force(0.0, 0.3) == 0.3 and isinstance(law.force(0.0, 0.3), float)
    np.testing.assert_array_equal(law.steady_state_force([-1.0, 0.0, 4.0]), [-2.0, 0.0, 2.0])


@given(f_C=forces, ratio=st.floats(1.0, 5.0), applied=st.floats(-500.0, 500.0), v=nonzero_velocities)
def test_stiction_breakaway(f_C, ratio, applied, v):
    law = Stiction(f_C, ratio * f_C)
    at_rest = law.force(0.0, applied)
    if abs(applied) <= law.f_S:
        assert at_rest == applied
    else:
        assert at_rest == law.f_S * math.copysign(1.0, applied)
    assert law.force(v, applied) == f_C * math.copysign(1.0, v)  # kinetic force once sliding
    assert law.breakaway_force == law.f_S


@given(b=st.floats(0.0, 50.0), v1=velocities, v2=velocities, a=st.floats(-3, 3), c=st.floats(-3, 3))
def test_viscous_is_linear(b, v1, v2, a, c):
    law = Viscous(b)
    # equal up to the rounding of three products and a sum (measured: <= 3.2e-15 (1 + b))
    rounding = 8 * np.finfo(float).eps * b * (abs(a * v1) + abs(c * v2)) + 1e-300
    assert law.force(a * v1 + c * v2) == pytest.approx(a * law.force(v1) + c * law.force(v2), abs=rounding)
    assert law.force(v1, applied_force=123.0) == b * v1


@given(f_C=forces, v_S=st.floats(1e-3, 1.0), delta_S=st.floats(0.5, 3.0), v=velocities, applied=st.floats(-300, 300))
def test_stribeck_equals_coulomb_when_static_equals_kinetic(f_C, v_S, delta_S, v, applied):
    assert Stribeck(f_C, f_C, v_S, delta_S=delta_S).force(v, applied) == Coulomb(f_C).force(v, applied)  # bit for bit


def test_stribeck_curve_limits_and_viscous_term():
    law = Stribeck(f_C=1.0, f_S=1.5, v_S=0.01, delta_S=2.0, b=0.2)
    assert law.stribeck_curve(1e-12) == pytest.approx(1.5, rel=1e-15)
    assert law.stribeck_curve(1.0) == pytest.approx(1.0, rel=1e-15)  # exp(-1e4) underflows
    assert law.force(0.01, 0.0) == pytest.approx(1.0 + 0.5 * math.exp(-1.0) + 0.2 * 0.01, rel=1e-14)
    assert law.force(-0.01, 0.0) == pytest.approx(-law.force(0.01, 0.0), rel=1e-15)  # odd
    assert law.force(0.0, 1.4) == 1.4 and law.force(0.0, -1.6) == -1.5  # static limit at rest
    # Decreasing (Stribeck effect) up to the viscous minimum.
    v = np.linspace(1e-4, 0.02, 50)
    assert np.all(np.diff(Stribeck(1.0, 1.5, 0.01).steady_state_force(v)) < 0)


@pytest.mark.parametrize("v", [-2.0, -0.01, 0.003, 1.0])
def test_smooth_coulomb_tends_to_sign_pointwise(v):
    errors = [abs(SmoothCoulomb(3.0, eps).force(v) - 3.0 * np.sign(v)) for eps in (1e-1, 1e-2, 1e-3, 1e-4)]
    for eps, error in zip((1e-1, 1e-2, 1e-3, 1e-4), errors, strict=False):
        assert error <= 2 * 3.0 * math.exp(-2 * abs(v) / eps) + 1e-15  # 1 - tanh y <= 2 exp(-2y)
    assert errors[-1] < 1e-12 and all(a >= b for a, b in zip(errors, errors[1:], strict=False))
    assert SmoothCoulomb(3.0, 1e-4).force(0.0) == 0.0


def test_karnopp_stick_band():
    law = Karnopp(f_C=1.0, f_S=1.5, D_v=0.01, b=0.5)
    v = np.array([-0.0099, 0.0, 0.005, 0.0099, 0.01, -0.2])
    applied = np.array([1.2, -0.4, 3.0, -3.0, 9.0, 9.0])
    np.testing.assert_array_equal(law.in_stick_band(v), [True, True, True, True, False, False])
    np.testing.assert_allclose(law.force(v, applied), [1.2, -0.4, 1.5, -1.5, 1.0 + 0.005, -1.0 - 0.1], rtol=1e-15)


# ---------------------------------------------------------------- dynamic laws


def integrate_state(law, v, z0, t_end):
    sol = solve_ivp(
        lambda t, z: np.atleast_1d(law.state_derivative(v, z)),
        (0, t_end),
        [z0],
        method="LSODA",
        rtol=1e-10,
        atol=1e-14 * law.state_scale / 1e-6,
    )
    return sol.y[0, -1]


@pytest.mark.parametrize("alpha", [1.0, 2.0])
def test_dahl_steady_state_is_coulomb(alpha):
    law = Dahl(f_C=2.0, sigma_0=1e4, alpha=alpha)
    v = np.array([-1.0, -1e-3, 1e-3, 0.5])
    np.testing.assert_array_equal(law.steady_state_force(v), 2.0 * np.sign(v))
    np.testing.assert_allclose(law.state_derivative(v, law.steady_state_state(v)), 0.0, atol=1e-15)
    # From relaxed bristles the force reaches f_C sgn(v): exponentially (alpha = 1, rate
    # sigma_0 |v| / f_C = 50 /s here), algebraically for alpha = 2.
    z_end = integrate_state(law, 0.01, 0.0, 2.0)
    tolerance = 1e-13 if alpha == 1.0 else 2e-2  # measured 1.4e-14 and 9.9e-3
    assert law.force(0.01, z_end) == pytest.approx(2.0, rel=tolerance)
    if alpha == 1.0:
        z_half = integrate_state(law, 0.01, 0.0, 0.02)
        assert law.force(0.01, z_half) == pytest.approx(2.0 * (1 - math.exp(-1.0)), rel=5e-9)  # measured 8.7e-10


@given(
    f_C=forces,
    ratio=st.floats(1.0, 3.0),
    v_S=st.floats(1e-3, 1.0),
    delta_S=st.floats(0.5, 3.0),
    sigma_0=st.floats(1e2, 1e8),
    sigma_1=st.floats(0.0, 1e3),
    sigma_2=st.floats(0.0, 10.0),
    v=nonzero_velocities,
)
def test_lugre_steady_state_is_the_stribeck_curve(f_C, ratio, v_S, delta_S, sigma_0, sigma_1, sigma_2, v):
    lugre = LuGre(sigma_0, sigma_1, sigma_2, f_C, ratio * f_C, v_S, delta_S=delta_S)
    stribeck = Stribeck(f_C, ratio * f_C, v_S, delta_S=delta_S, b=sigma_2)
    z_ss = lugre.steady_state_state(v)
    assert abs(lugre.state_derivative(v, z_ss)) <= 1e-15 * abs(v)
    assert lugre.steady_state_force(v) == pytest.approx(stribeck.force(v), rel=1e-14)
    # The force given the steady state agrees up to sigma_1 times the rounding of dz/dt.
    assert lugre.force(v, z_ss) == pytest.approx(stribeck.force(v), abs=2e-15 * (ratio * f_C + sigma_1 * abs(v)))


def test_lugre_time_simulation_converges_to_steady_state():
    law = LuGre(sigma_0=1e5, sigma_1=300.0, sigma_2=0.4, f_C=1.0, f_S=1.5, v_S=0.01)
    for v in (-0.05, 0.002, 0.3):
        # Relaxation rate sigma_0 |v| / g(v) >= 1e5 * 0.002 / 1.5 = 133 /s: 0.3 s is ~40 time constants.
        z_end = integrate_state(law, v, 0.0, 0.3)
        assert law.force(v, z_end) == pytest.approx(float(law.steady_state_force(v)), rel=3e-11)  # measured 2.7e-12


def test_lugre_tends_to_coulomb_for_stiff_bristles():
    """f_S = f_C, sigma_2 = 0: the force after a fixed short sliding time tends to f_C."""
    v, t = 0.01, 2e-3
    errors = []
    for sigma_0 in (1e4, 1e5, 1e6, 1e7):
        law = LuGre(sigma_0, 2 * math.sqrt(sigma_0), 0.0, f_C=1.0, f_S=1.0, v_S=0.01)
        errors.append(abs(law.force(v, integrate_state(law, v, 0.0, t)) - 1.0))
    assert all(a > b for a, b in zip(errors, errors[1:], strict=False))
    assert errors[-1] < 1e-13  # measured 1.1e-14


# ---------------------------------------------------------------- validation


@pytest.mark.parametrize(
    "make, name",
    [
        (lambda: Coulomb(-1.0), "f_C"),
        (lambda: Coulomb(float("nan")), "f_C"),
        (lambda: Coulomb([1.0, 2.0]), "f_C"),
        (lambda: Stiction(2.0, 1.0), "f_S"),
        (lambda: Viscous(-0.1), "b"),
        (lambda: Stribeck(1.0, 1.5, 0.0), "v_S"),
        (lambda: Stribeck(1.0, 1.5, 0.1, delta_S=-1.0), "delta_S"),
        (lambda: Stribeck(1.0, 1.5, 0.1, b=float("inf")), "b"),
        (lambda: Karnopp(1.0, 1.5, 0.0), "D_v"),
        (lambda: SmoothCoulomb(1.0, 0.0), "epsilon"),
        (lambda: Dahl(0.0, 1e4), "f_C"),
        (lambda: Dahl(1.0, 1e4, alpha=0.5), "alpha"),
        (lambda: LuGre(-1.0, 1.0, 0.0, 1.0, 1.5, 0.01), "sigma_0"),
        (lambda: LuGre(1e5, -1.0, 0.0, 1.0, 1.5, 0.01), "sigma_1"),
        (lambda: LuGre(1e5, 1.0, 0.0, 1.0, 0.5, 0.01), "f_S"),
        (lambda: Coulomb(1.0).force([0.0, float("nan")]), "v"),
        (lambda: LuGre(1e5, 1.0, 0.0, 1.0, 1.5, 0.01).force(0.1, float("inf")), "z"),
    ],
)
def test_invalid_values_name_the_argument(make, name):
    with pytest.raises(ValueError, match=rf"^{name} must"):
        make()


@pytest.mark.parametrize(
    "kwargs, name",
    [
        ({"x0": float("inf")}, "x0"),
        ({"v0": float("nan")}, "v0"),
        ({"n_samples": 0}, "n_samples"),
        ({"rtol": 1.5}, "rtol"),
        ({"z0": 0.0}, "z0"),
        ({"dense_per_sample": 0}, "dense_per_sample"),
    ],
)
def test_loop_rejects_invalid_inputs(kwargs, name):
    args = dict(x0=X0, n_samples=5) | kwargs
    with pytest.raises(ValueError, match=rf"^{name} must|^{name} is only"):
        simulate_friction_loop(LOOP, law=Coulomb(F_C), **args)


def test_loop_rejects_a_non_law():
    with pytest.raises(TypeError, match="law"):
        simulate_friction_loop(LOOP, X0, law="coulomb", n_samples=5)


# ---------------------------------------------------------------- the loop


@pytest.mark.parametrize("delay", [0, 1])
def test_coulomb_loop_matches_the_closed_form_map_between_reversals(delay):
    x0 = X0 if delay == 0 else 0.2  # the delay lowers the critical start (the motion grows from 0.5)
    result = coulomb_reference(delay=delay, x0=x0)
    p, psi = K_P * T_S**2 / M, F_C * T_S**2 / M
    W = np.array([[1 - p / 2, T_S], [-p / T_S, 1]])
    w = np.array([psi / 2, psi / T_S])
    x_held = np.concatenate(([x0], result.x))  # x_{j-1} with x_{-1} = x0
    checked = 0
    for j in range(len(result.t) - 1):
        s = np.sign(result.v[j])
        if s == 0 or np.sign(result.v[j + 1]) != s:
            continue  # a stop or a reversal inside the period: the map does not apply
        z_j = np.array([result.x[j], result.v[j]])
        if delay == 0:
            z_next = W @ z_j - w * s
        else:  # thesis Eq. (2.33) with the held force -k_p x_{j-1}
            f_u = -K_P * x_held[j]
            z_next = np.array([[1, T_S], [0, 1]]) @ z_j + np.array([T_S**2 / (2 * M), T_S / M]) * (f_u - F_C * s)
        # measured 5.4e-16 V_SCALE: the mode machine's pieces are exact up to the integrator's rounding
        np.testing.assert_allclose([result.x[j + 1], result.v[j + 1]], z_next, rtol=0, atol=5e-15 * V_SCALE)
        checked += 1
    assert checked >= 10


def test_coulomb_loop_stops_with_the_stick_condition_satisfied():
    result = coulomb_reference()
    assert isinstance(result, FrictionLoopResult) and result.stopped
    rest = result.t >= result.stop_time
    assert 0 < result.stop_time < result.t[-1] and np.count_nonzero(rest) > 5
    # the rest for good is established at the first sampling instant of the rest
    assert result.stop_index == np.argmax(rest) and result.n_samples == 60
    assert np.all(result.v[rest] == 0.0) and np.all(result.x[rest] == result.x[-1])
    assert abs(K_P * result.x[-1]) <= F_C  # the held force is within the break-away force
    # the held force from the motion: on a period that slides one way, M (v_{j+1} - v_j)/t_s + s F_C
    # (measured 1.6e-15 of the largest force on the 36 such periods)
    s = np.sign(result.v[:-1])
    sliding = (s != 0) & (np.sign(result.v[1:]) == s)
    from_motion = M * np.diff(result.v) / T_S + s * F_C
    assert np.count_nonzero(sliding) > 30
    np.testing.assert_allclose(
        from_motion[sliding], result.control_force[sliding], rtol=0, atol=5e-15 * np.max(np.abs(result.control_force))
    )
    # Before the final rest, the body was moving at every sampling instant.
    assert np.all(result.v[(result.t < result.stop_time) & (result.t > 0)] != 0.0)
    # Dense history: sorted, consistent with the samples, zero velocity exactly at the stop.
    assert np.all(np.diff(result.t_dense) > 0)
    np.testing.assert_array_equal(np.interp(result.t, result.t_dense, result.x_dense), result.x)
    assert np.interp(result.stop_time, result.t_dense, result.v_dense) == 0.0


def test_stiction_loop_breakaway():
    law = Stiction(f_C=1.0, f_S=1.5)
    held = simulate_friction_loop(LOOP, 0.149, law=law, n_samples=20)
    assert held.stopped and held.stop_time == 0.0 and held.stop_index == 0 and np.all(held.x == 0.149)
    # The same start slides under Coulomb friction (1.49 > f_C) ...
    assert not coulomb_reference(n_samples=1, x0=0.149).stopped
    # ... and under stiction once the force exceeds f_S, then against the kinetic force f_C.
    moved = simulate_friction_loop(LOOP, 0.151, law=law, n_samples=1)
    assert moved.v[1] == pytest.approx(-(1.51 - 1.0) * T_S / M, rel=1e-15)  # measured 1.4e-16


def test_stribeck_with_equal_forces_reproduces_the_coulomb_loop():
    reference = coulomb_reference()
    result = simulate_friction_loop(LOOP, X0, law=Stribeck(F_C, F_C, v_S=0.05), n_samples=60)
    # f_S = f_C makes the Stribeck term exactly 0: the same arithmetic as Coulomb, bit for bit
    np.testing.assert_array_equal(result.x, reference.x)
    np.testing.assert_array_equal(result.v, reference.v)
    assert result.stopped and result.stop_time == reference.stop_time


def test_viscous_loop_matches_the_exact_zoh_discretisation():
    b = 0.7
    result = simulate_friction_loop(LOOP, X0, 0.3, law=Viscous(b), n_samples=30)
    # Augmented state (x, v, f_u) with f_u held: exp(A t_s) is the exact one-period map.
    A = np.array([[0.0, 1.0, 0.0], [0.0, -b / M, 1.0 / M], [0.0, 0.0, 0.0]])
    phi = expm(A * T_S)[:2]
    z = np.array([X0, 0.3])
    for j in range(30):
        z = phi @ np.array([z[0], z[1], -K_P * z[0]])
        np.testing.assert_allclose([result.x[j + 1], result.v[j + 1]], z, rtol=1e-8, atol=1e-10)
    assert not result.stopped and result.stop_time == math.inf and result.stop_index == NOT_REACHED
    assert result.z is None


def state_errors(result, reference):
    return max(np.abs(result.x - reference.x).max() / X0, np.abs(result.v - reference.v).max() / V_SCALE)


def test_tanh_loop_converges_to_the_coulomb_loop():
    reference = coulomb_reference()
    errors = [
        state_errors(
            simulate_friction_loop(LOOP, X0, law=SmoothCoulomb(F_C, eps * V_SCALE), n_samples=60, rtol=1e-8), reference
        )
        for eps in (1e-2, 1e-3, 1e-4)
    ]
    # measured 2.0e-2, 2.1e-3, 2.2e-4: first order in epsilon (a factor 9.2, 9.9 per decade)
    assert errors[2] < 2.5e-4 and all(8 < a / b < 12 for a, b in zip(errors, errors[1:], strict=False))


def test_karnopp_loop_converges_to_the_coulomb_loop_as_the_band_shrinks():
    reference = coulomb_reference()
    results = [
        simulate_friction_loop(LOOP, X0, law=Karnopp(F_C, F_C, D_v * V_SCALE), n_samples=60)
        for D_v in (1e-2, 1e-3, 1e-4)
    ]
    errors = [state_errors(r, reference) for r in results]
    # measured 1.26e-2, 1.26e-3, 1.26e-4: first order in D_v
    assert errors[2] < 1.5e-4 and all(9 < a / b < 11 for a, b in zip(errors, errors[1:], strict=False))
    assert all(r.stopped and abs(K_P * r.x[-1]) <= F_C for r in results)


def test_stiff_lugre_loop_approaches_the_coulomb_loop():
    reference = coulomb_reference(n_samples=40)
    errors = []
    for sigma_0 in (1e3, 1e4, 1e5):
        law = LuGre(sigma_0, 2 * math.sqrt(sigma_0 * M), 0.0, f_C=F_C, f_S=F_C, v_S=1.0)
        result = simulate_friction_loop(LOOP, X0, law=law, n_samples=40, rtol=1e-8)
        # the invariant |z| <= f_C/sigma_0 holds to the integrator's tolerance (measured 2.7e-9)
        assert result.z.shape == (41, 1) and np.all(np.abs(result.z) <= F_C / sigma_0 * (1 + 1e-8))
        errors.append(state_errors(result, reference))
    # measured 0.098, 0.033, 0.0104: about 1/sqrt(sigma_0) (a factor 3.0, 3.1 per decade)
    assert errors[2] < 0.012 and all(2.5 < a / b < 3.6 for a, b in zip(errors, errors[1:], strict=False))


# ---------------------------------------------------------------- the laws as values, the result vocabulary


def test_laws_are_frozen_dataclasses_compared_by_parameters():
    import dataclasses

    law = Stribeck(1.0, 1.5, 0.01, b=0.2)
    assert dataclasses.is_dataclass(law) and law == Stribeck(1.0, 1.5, 0.01, b=0.2) != Stribeck(1.0, 1.5, 0.01)
    assert hash(law) == hash(Stribeck(1.0, 1.5, 0.01, b=0.2)) and law != Karnopp(1.0, 1.5, 0.01, b=0.2)
    assert law.parameters() == dict(f_C=1.0, f_S=1.5, v_S=0.01, delta_S=2.0, b=0.2)
    with pytest.raises(dataclasses.FrozenInstanceError):
        law.f_C = 2.0
    with pytest.raises(ValueError, match="^f_S must"):
        dataclasses.replace(law, f_S=0.5)  # a variant is validated like a new law
    with pytest.raises(TypeError):
        Stribeck(1.0, 1.5, 0.01, 2.0)  # optional parameters are keyword only
    with pytest.raises(TypeError, match="^f_C must be a real number"):
        Coulomb("1.0")  # a string is not a number


@pytest.mark.parametrize("law", [Dahl(2.0, 1e4, alpha=2.0), LuGre(1e5, 300.0, 0.4, 1.0, 1.5, 0.01)])
def test_integrator_entry_point_equals_the_checked_methods(law):
    for v, z in ((0.3, 1e-5), (-0.01, 2e-5), (0.0, -1e-5)):
        rate, force = law.state_derivative_and_force(v, np.array([z]))
        assert rate.shape == (1,) and rate[0] == law.state_derivative(v, z) and force == law.force(v, z)


def test_loop_result_vocabulary_and_held_sample():
    run = simulate_friction_loop(LOOP.with_(delay=1), 0.2, law=Coulomb(F_C), n_samples=30, x_prev=0.25)
    assert run.x_prev == 0.25 and run.control_force[0] == -K_P * 0.25 and run.control_force[1] == -K_P * 0.2
    assert run.system == LOOP.with_(delay=1) and not run.diverged and run.diverge_index == NOT_REACHED
    again = simulate_friction_loop(LOOP.with_(delay=1), 0.2, law=Coulomb(F_C), n_samples=30, x_prev=0.25)
    np.testing.assert_array_equal(again.x, run.x)
    assert (run == again) is False and run != again  # identity comparison: arrays never compared elementwise


def test_critical_bracket_of_the_coulomb_loop_holds_the_exact_boundary():
    import fricsym as fs

    # p = 0.1, psi = 0.01: the exact boundary of the same sampled system
    system = fs.SampledOscillator(m=M, f_C=F_C, k_p=K_P, t_s=T_S)
    exact = fs.analysis.critical_initial_position(system, rtol=1e-9)
    low, high = critical_initial_position_friction_loop(
        LOOP, law=Coulomb(F_C), low=0.5 * exact, high=1.5 * exact, n_samples=400, steps=12
    )
    assert high - low == pytest.approx(exact / 2**12, rel=1e-12) and low <= exact <= high
    with pytest.raises(ValueError, match="^high must be a start that grows"):
        critical_initial_position_friction_loop(
            LOOP, law=Coulomb(F_C), low=0.5 * exact, high=0.9 * exact, n_samples=400, steps=1
        )
    assert not friction_loop_grows(LOOP, 0.9 * exact, law=Coulomb(F_C), n_samples=400)


@pytest.mark.parametrize(
    "kwargs, name",
    [
        ({"low": -0.1}, "low"),
        ({"low": "0.1"}, "low"),
        ({"high": 0.05}, "high"),
        ({"steps": -1}, "steps"),
        ({"steps": 2.5}, "steps"),
        ({"n_samples": 0}, "n_samples"),
        ({"sys": LOOP.with_(k_d=0.1)}, "sys.k_d"),
    ],
)
def test_critical_bracket_rejects_invalid_inputs(kwargs, name):
    args = dict(sys=LOOP, law=Coulomb(F_C), low=0.1, high=1.0, n_samples=50, steps=2) | kwargs
    with pytest.raises((TypeError, ValueError), match=rf"^{name} must"):  # TypeError for strings
        critical_initial_position_friction_loop(**args)
