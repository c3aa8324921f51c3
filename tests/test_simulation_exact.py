"""The exact event-driven simulator: kernels, invariants, ties, the thesis disk example."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.linalg import expm

from fricsym.core.period import first_velocity_zero, flow_coefficients
from fricsym.engines.numpy_engine import first_velocity_zero_array, flow_coefficients_array
from fricsym.simulation import STICK_RTOL, SampledOscillator, simulate


def _factored_beta2(alpha, w2):
    omega0 = math.sqrt(w2)
    return (alpha - omega0) * (alpha + omega0)


def _expm_coefficients(alpha, w2, tau):
    """(g, g', G) from the 3x3 matrix exponential of (y, y', integral of y)."""
    a = np.array([[0.0, 1.0, 0.0], [-w2, -2.0 * alpha, 0.0], [1.0, 0.0, 0.0]])
    e = expm(a * tau)
    return e[0, 1], e[1, 1], e[2, 1]


# regimes: parabola, series, overdamped, near-critical, underdamped, heavy overdamping
_KERNEL_CASES = [
    (0.0, 0.0),
    (1e-9, 0.0),
    (0.3, 0.0),
    (40.0, 0.0),
    (0.0, 1e-8),
    (0.0, 4.0),
    (0.0, 900.0),
    (2.0, 4.0),
    (2.0, 4.0 * (1 + 1e-13)),
    (2.0, 4.0 * (1 - 1e-13)),
    (2.0, 4.0 * (1 + 1e-7)),
    (2.0, 3.0),
    (5.0, 1.0),
    (300.0, 2.0),
    (0.05, 2500.0),
    (1e-7, 1e-3),
    (7.0, 49.5),
]


@pytest.mark.parametrize("alpha, w2", _KERNEL_CASES)
def test_flow_coefficients_match_matrix_exponential(alpha, w2):
    beta2 = _factored_beta2(alpha, w2)
    taus = np.concatenate([np.geomspace(1e-6, 3.0, 60), [0.0]])
    g_arr, gp_arr, big_g_arr = flow_coefficients_array(alpha, w2, beta2, taus)
    for i, tau in enumerate(taus):
        g, gp, big_g = flow_coefficients(alpha, w2, beta2, tau)
        g_ref, gp_ref, big_g_ref = _expm_coefficients(alpha, w2, tau)
        # the reference expm loses accuracy with the norm of A tau, our phase with omega_0 tau
        phase = 1.0 + (math.sqrt(w2) + 2.0 * alpha) * tau
        scale = max(tau, 1e-300)
        assert abs(g - g_ref) <= 1e-14 * phase * scale
        assert abs(gp - gp_ref) <= 1e-14 * phase
        assert abs(big_g - big_g_ref) <= 1e-14 * phase * max(scale * scale, 1e-300)
        # the array version uses the same formulas
        assert abs(g_arr[i] - g) <= 4e-16 * scale
        assert abs(gp_arr[i] - gp) <= 4e-16
        assert abs(big_g_arr[i] - big_g) <= 4e-16 * scale * scale


@settings(settings.get_profile("trivial"))
@given(
    alpha=st.one_of(st.just(0.0), st.floats(1e-6, 50.0)),
    w2=st.one_of(st.just(0.0), st.floats(1e-6, 3000.0)),
    v0=st.floats(-1.0, 1.0).filter(lambda v: abs(v) > 1e-6),
    c=st.floats(-30.0, 30.0),
)
def test_first_velocity_zero_is_the_first_and_exact(alpha, w2, v0, c):
    """No sign change is missed before the returned zero, and v vanishes there to rounding."""
    beta2 = _factored_beta2(alpha, w2)
    t_zero = first_velocity_zero(v0, c, alpha, beta2)
    t_zero_array = first_velocity_zero_array(np.array([v0]), np.array([c]), alpha, beta2)[0]
    assert t_zero_array == t_zero or abs(t_zero_array - t_zero) <= 1e-15 * t_zero  # libm vs numpy ulps
    horizon = min(t_zero, 5.0)
    grid = np.linspace(0.0, horizon, 4001)[1:-1]
    g, gp, _ = flow_coefficients_array(alpha, w2, beta2, grid)
    v = v0 * gp + c * g
    assert np.all(np.sign(v) == np.sign(v0)), "a velocity zero before the returned one"
    if math.isfinite(t_zero):
        g, gp, _ = flow_coefficients(alpha, w2, beta2, t_zero)
        v_scale = abs(v0) + abs(c) * t_zero
        assert abs(v0 * gp + c * g) <= 1e-13 * v_scale * (1.0 + math.sqrt(w2) * t_zero)
    else:
        # no zero: then v keeps its sign for ever; check a long stretch
        g, gp, _ = flow_coefficients_array(alpha, w2, beta2, np.linspace(5.0, 50.0, 2000))
        assert np.all(np.sign(v0 * gp + c * g) * np.sign(v0) >= 0)


def test_first_velocity_zero_from_rest_is_half_a_cycle():
    # from rest, an undamped piece reverses after pi/omega; overdamped/critical never do
    assert first_velocity_zero(0.0, 1.0, 0.0, -4.0) == pytest.approx(math.pi / 2.0, rel=1e-15)
    assert first_velocity_zero(0.0, 1.0, 0.5, 0.25) == math.inf
    assert first_velocity_zero(0.0, 1.0, 0.0, 0.0) == math.inf
    # b = k = 0: the thesis' stop time t* = -m v/(f_u - s f_C)
    assert first_velocity_zero(2.0, -0.5, 0.0, 0.0) == 4.0


def _zoh_matrices(sys):
    """Phi, Gamma of the frictionless piece over one period, from the matrix exponential."""
    a = np.array([[0.0, 1.0, 0.0], [-sys.k / sys.m, -sys.b / sys.m, 1.0 / sys.m], [0.0, 0.0, 0.0]])
    e = expm(a * sys.t_s)
    return e[:2, :2], e[:2, 2]


systems_frictionless = st.builds(
    lambda p, delta, kappa, d, delay, t_s: SampledOscillator.from_dimensionless(
        p, 0.0, t_s, m=1.7, delta=delta, kappa=kappa, d=d, delay=delay
    ),
    p=st.floats(0.01, 3.0),
    delta=st.one_of(st.just(0.0), st.floats(1e-8, 3.0)),
    kappa=st.one_of(st.just(0.0), st.floats(1e-6, 2.0), st.floats(50.0, 900.0)),
    d=st.one_of(st.just(0.0), st.floats(0.0, 1.5)),
    delay=st.sampled_from([0, 1]),
    t_s=st.floats(1e-4, 1.0),
)


@settings(settings.get_profile("light"))
@given(sys=systems_frictionless, x0=st.floats(-5.0, 5.0), v0=st.floats(-5.0, 5.0))
def test_frictionless_samples_follow_the_zoh_map(sys, x0, v0):
    """With f_C = 0 every velocity zero is passed through: z_{j+1} = Phi z_j + Gamma f_u,j exactly."""
    v0 = v0 * sys.omega_n
    traj = simulate(sys, x0, v0, n_samples=25)
    phi, gamma = _zoh_matrices(sys)
    z = np.stack([traj.x, traj.v])
    held = z[:, :-1] if sys.delay == 0 else np.concatenate([z[:, :1], z[:, :-2]], axis=1)
    assert np.allclose(traj.control_force, -sys.k_p * held[0] - sys.k_d * held[1], rtol=1e-15, atol=0)
    predicted = phi @ z[:, :-1] + np.outer(gamma, traj.control_force)
    scale = np.maximum(np.abs(z[:, 1:]).max(axis=1), 1e-300)[:, None] + np.array([[abs(x0)], [abs(v0)]])
    assert np.all(np.abs(predicted - z[:, 1:]) <= 1e-12 * scale)


@pytest.mark.parametrize("p", [0.05, 0.5, 2.0, 3.9])
def test_frictionless_p_control_is_powers_of_w_and_grows_by_one_plus_p_half(p):
    t_s = 0.02
    sys = SampledOscillator.from_dimensionless(p, 0.0, t_s)
    traj = simulate(sys, 1.0, 0.3, n_samples=40)
    w = np.array([[1 - p / 2, t_s], [-p / t_s, 1.0]])  # thesis Eq. (2.35)
    for j in (1, 7, 40):
        expected = np.linalg.matrix_power(w, j) @ np.array([1.0, 0.3])
        got = np.array([traj.x[j], traj.v[j]])
        assert np.allclose(got, expected, rtol=1e-12, atol=1e-12 * np.abs(expected).max())
    # modified energy H = m v^2/2 + k_p x^2/2 - (k_p t_s/4) x v grows by det W = |lambda|^2
    h = 0.5 * sys.m * traj.v**2 + 0.5 * sys.k_p * traj.x**2 - 0.25 * sys.k_p * t_s * traj.x * traj.v
    assert np.allclose(h[1:] / h[:-1], 1 + p / 2, rtol=1e-12)
    assert np.linalg.det(w) == pytest.approx(1 + p / 2, rel=1e-14)


@pytest.mark.parametrize("p", [0.1, 1.0, 3.0])
def test_periods_without_reversal_follow_the_affine_map_about_the_shifted_centre(p):
    """z_{j+1} = W z_j - w s, i.e. z_{j+1} - c = W (z_j - c) with the fixed point c = (-s f0, 0)."""
    t_s = 0.05
    sys = SampledOscillator.from_dimensionless(p, 0.01 * p, t_s)
    traj = simulate(sys, 37.0 * sys.f0, 0.0, n_samples=200)
    w_mat = np.array([[1 - p / 2, t_s], [-p / t_s, 1.0]])
    w_vec = np.array([sys.psi / 2, sys.psi / t_s])
    checked = 0
    for j in range(traj.n_samples):
        inside = (traj.reversal_times > traj.t[j]) & (traj.reversal_times <= traj.t[j + 1])
        if traj.v[j] == 0.0 or inside.any():
            continue
        s = math.copysign(1.0, traj.v[j])
        z, z_next = np.array([traj.x[j], traj.v[j]]), np.array([traj.x[j + 1], traj.v[j + 1]])
        centre = np.array([-s * sys.f0, 0.0])
        assert np.all(np.abs(w_mat @ centre - w_vec * s - centre) <= 1e-14 * np.array([sys.f0, sys.f0 / t_s]))
        amplitude = max(abs(z[0]), abs(z[1]) * t_s, 37.0 * sys.f0)
        scale = np.array([amplitude, amplitude / t_s])
        assert np.all(np.abs(z_next - (w_mat @ z - w_vec * s)) <= 1e-12 * scale)
        assert np.all(np.abs((z_next - centre) - w_mat @ (z - centre)) <= 1e-12 * scale)
        checked += 1
    assert checked > 20


def _path_length_per_period(traj):
    lengths = np.empty(traj.n_samples)
    for j in range(traj.n_samples):
        t0, t1 = traj.t[j], traj.t[j + 1]
        inner = traj.reversal_times[(traj.reversal_times > t0) & (traj.reversal_times < t1)]
        x, _ = traj.dense(np.concatenate([[t0], inner, [t1]]))
        lengths[j] = np.abs(np.diff(x)).sum()  # monotone between consecutive velocity zeros
    return lengths


@settings(settings.get_profile("costly"))
@given(p=st.floats(0.01, 3.5), ratio=st.floats(1.0, 40.0), v0=st.floats(-2.0, 2.0), sign=st.sampled_from([-1.0, 1.0]))
def test_energy_identity_per_period(p, ratio, v0, sign):
    """No delay, b = k = k_d = 0: Delta E_j = (k_p/2)(x_{j+1} - x_j)^2 - f_C L_j (derived in the test doc)."""
    # Work-energy over one period with f_u = -k_p x_j held: Delta(m v^2/2) = f_u (x_{j+1} - x_j)
    # - f_C L_j; adding Delta(k_p x^2/2) gives (k_p/2)(x_{j+1} - x_j)^2 - f_C L_j.
    sys = SampledOscillator.from_dimensionless(p, 0.02 * p, 0.1, m=0.3)
    traj = simulate(sys, sign * ratio * sys.f0, v0 * sys.f0 * sys.omega_n, n_samples=60)
    energy = 0.5 * sys.m * traj.v**2 + 0.5 * sys.k_p * traj.x**2
    expected = 0.5 * sys.k_p * np.diff(traj.x) ** 2 - sys.f_C * _path_length_per_period(traj)
    scale = energy.max()
    assert np.all(np.abs(np.diff(energy) - expected) <= 1e-12 * scale)


systems_general = st.builds(
    lambda p, f0, delta, kappa, d, delay, t_s, m: SampledOscillator.from_dimensionless(
        p, p * f0, t_s, m=m, delta=delta, kappa=kappa, d=d, delay=delay
    ),
    p=st.floats(0.01, 3.0),
    f0=st.floats(1e-3, 1.0),
    delta=st.one_of(st.just(0.0), st.floats(1e-9, 2.0)),
    kappa=st.one_of(st.just(0.0), st.floats(1e-6, 2.0), st.floats(50.0, 900.0)),
    d=st.one_of(st.just(0.0), st.floats(0.0, 1.5)),
    delay=st.sampled_from([0, 1]),
    t_s=st.floats(1e-4, 1.0),
    m=st.floats(1e-4, 1e3),
)


@settings(settings.get_profile("light"))
@given(sys=systems_general, ratio=st.floats(-30.0, 30.0), v_ratio=st.floats(-3.0, 3.0))
def test_stick_and_reversal_decisions_and_final_rest(sys, ratio, v_ratio):
    x0 = ratio * sys.f0
    traj = simulate(sys, x0, v_ratio * sys.f0 * sys.omega_n, n_samples=80)
    # dense() takes absolute times, which carry a rounding of eps * t_end
    time_rounding = 4e-16 * traj.t_end * (np.abs(traj.v).max() + sys.f0 * sys.omega_n)
    dense_x, dense_v = traj.dense(traj.reversal_times)
    assert np.allclose(dense_x, traj.reversal_positions, rtol=1e-13, atol=1e-13 * sys.f0 + time_rounding)
    j_of_event = np.minimum((traj.reversal_times / sys.t_s * (1 + 1e-13)).astype(int), traj.n_samples - 1)
    for t_event, x_event, stuck, j in zip(
        traj.reversal_times, traj.reversal_positions, traj.reversal_sticks, j_of_event, strict=False
    ):
        net = abs(traj.control_force[j] - sys.k * x_event)
        if t_event < traj.t[j + 1] * (1 - 1e-12):
            assert stuck == (net <= sys.f_C * (1 + 1e-9)) or abs(net - sys.f_C) < 1e-9 * sys.f_C
    # the sampled state agrees with the stored pieces
    xs, vs = traj.dense(traj.t)
    assert np.allclose(xs, traj.x, rtol=1e-13, atol=1e-13 * sys.f0 + time_rounding)
    if traj.stopped:
        j = traj.stop_index
        assert np.all(traj.x[j:] == traj.x[j]) and np.all(traj.v[j:] == 0.0)
        x_rest = traj.x[j]
        assert abs((sys.k_p + sys.k) * x_rest) <= sys.f_C * (1 + 1e-11)
        if sys.delay == 1:
            x_held = x0 if j == 0 else traj.x[j - 1]
            v_held = traj.v[0] if j == 0 else traj.v[j - 1]
            assert abs(-sys.k_p * x_held - sys.k_d * v_held - sys.k * x_rest) <= sys.f_C * (1 + 1e-11)
        if j > 0:  # it was not a fixed point one sample earlier
            assert (
                traj.v[j - 1] != 0.0 or abs((sys.k_p + sys.k) * traj.x[j - 1]) > sys.f_C * (1 - 1e-11) or sys.delay == 1
            )


@settings(settings.get_profile("moderate"))
@given(sys=systems_general, ratio=st.floats(0.0, 30.0), v_ratio=st.floats(-3.0, 3.0))
def test_mirror_symmetry(sys, ratio, v_ratio):
    v0 = v_ratio * sys.f0 * sys.omega_n
    a = simulate(sys, ratio * sys.f0, v0, n_samples=50)
    b = simulate(sys, -ratio * sys.f0, -v0, n_samples=50)
    assert np.array_equal(a.x, -b.x) and np.array_equal(a.v, -b.v)
    assert a.stop_index == b.stop_index
    assert np.array_equal(a.reversal_times, b.reversal_times)


def test_several_reversals_within_one_period_with_a_stiff_spring():
    # omega_0 t_s = 20: about six half cycles per period before the friction band catches it
    sys = SampledOscillator(m=1.0, f_C=0.02, k_p=1.0, t_s=1.0, b=0.01, k=400.0)
    traj = simulate(sys, 1.0, 0.0, n_samples=3)
    in_first = traj.reversal_times[traj.reversal_times < sys.t_s]
    assert len(in_first) >= 5
    assert not traj.reversal_sticks[: len(in_first) - 1].any()
    # successive turning points alternate about the moving centre (f_u -+ f_C)/k
    f_u = traj.control_force[0]
    deviations = traj.reversal_positions[: len(in_first)] - f_u / sys.k
    assert np.all(np.diff(np.sign(deviations[:-1])) != 0)


def test_start_exactly_on_the_stick_boundary_sticks():
    sys = SampledOscillator(m=1.0, f_C=0.3, k_p=0.7, t_s=0.1)
    on_boundary = simulate(sys, sys.f0, n_samples=5)
    assert on_boundary.stop_index == 0 and np.all(on_boundary.x == sys.f0)
    outside = simulate(sys, sys.f0 * (1 + 1e-9), n_samples=5)
    assert not outside.stopped or outside.stop_index > 0
    assert outside.x[1] < outside.x[0]
    assert STICK_RTOL < 1e-9


def test_velocity_zero_exactly_at_a_sampling_instant():
    # m = t_s = 1, k_p = 1, f_C = 0.5, x0 = 0.25: f_u - f_C = -0.75, so v0 = 0.75 stops at t = 1
    sys = SampledOscillator(m=1.0, f_C=0.5, k_p=1.0, t_s=1.0)
    traj = simulate(sys, 0.25, 0.75, n_samples=4)
    assert traj.v[1] == 0.0 and traj.x[1] == pytest.approx(0.25 + 0.75 - 0.375, rel=1e-15)
    assert traj.reversal_times[0] == pytest.approx(1.0, rel=1e-15)
    # x1 = 0.625 > f0 = 0.5: from rest it starts back with a = (-0.625 + 0.5)/1
    assert traj.x[2] == pytest.approx(0.625 - 0.5 * 0.125, rel=1e-14)
    # and a zero on the instant that lands exactly on the band edge (double tie) stops there
    # (f_C = 0.75, x0 = 0.25, v0 = 1: a = -1, t* = 1, x1 = 0.75 = f0)
    sys = SampledOscillator(m=1.0, f_C=0.75, k_p=1.0, t_s=1.0)
    traj = simulate(sys, 0.25, 1.0, n_samples=4)
    assert traj.x[1] == pytest.approx(0.75, rel=1e-15) and traj.v[1] == 0.0
    assert traj.stop_index == 1


def test_pieces_are_continuous_and_satisfy_the_equation_of_motion():
    sys = SampledOscillator(m=0.5, f_C=0.05, k_p=2.0, t_s=0.1, b=0.3, k=1.0, k_d=0.1, delay=1)
    traj = simulate(sys, 1.0, 0.0, n_samples=30)
    t = np.linspace(0.0, traj.t_end, 20001)
    x, v = traj.dense(t)
    # continuity of x and of v (v jumps only through zero, never: it is continuous too)
    assert np.max(np.abs(np.diff(x))) < 1e-3 and np.max(np.abs(np.diff(v))) < 1e-2
    # the integral of v is x
    integral = np.concatenate([[0.0], np.cumsum(0.5 * (v[1:] + v[:-1]) * np.diff(t))])
    assert np.allclose(x - x[0], integral, atol=1e-8)


@pytest.mark.parametrize("x0, stops", [(1.090, True), (1.150, True), (1.288, True), (1.301, False), (1.382, False)])
def test_thesis_disk_example_table_2_3(x0, stops):
    """Fig. 2.10: with tau_C = 1.48 mNm (no delay) 1.288 rad stops and 1.301 rad grows."""
    disk = SampledOscillator(m=4.31e-5, f_C=1.48e-3, k_p=15.46e-3, t_s=0.01)
    traj = simulate(disk, x0, n_samples=3000)
    assert traj.stopped == stops
    if stops:
        assert abs(traj.x[-1]) <= disk.f0 * (1 + 1e-12)
        assert np.all(np.abs(traj.reversal_positions) <= x0)  # concave decay, never above x0
    else:
        assert np.abs(traj.x).max() > 100 * x0


@pytest.mark.parametrize("tau_c, x0, stops", [(1.468e-3, 1.288, False), (1.490e-3, 1.301, True)])
def test_thesis_disk_split_brackets_the_friction_torque(tau_c, x0, stops):
    """Outside tau_C in (1.4712, 1.4860) mNm the 1.288/1.301 rad split of Fig. 2.10 is lost."""
    disk = SampledOscillator(m=4.31e-5, f_C=tau_c, k_p=15.46e-3, t_s=0.01)
    assert simulate(disk, x0, n_samples=6000).stopped == stops


def test_delay_uses_the_held_sample():
    sys = SampledOscillator(m=1.0, f_C=0.01, k_p=1.0, t_s=0.1, k_d=0.2, delay=1)
    traj = simulate(sys, 1.0, 0.0, n_samples=3, x_prev=2.0, v_prev=-1.0)
    assert traj.control_force[0] == -1.0 * 2.0 - 0.2 * -1.0
    assert traj.control_force[1] == -1.0 * traj.x[0] - 0.2 * traj.v[0]
    default = simulate(sys, 1.0, 0.0, n_samples=3)
    assert default.control_force[0] == -1.0


@pytest.mark.parametrize(
    "kwargs, name",
    [
        (dict(x0=math.nan), "x0"),
        (dict(v0=math.inf), "v0"),
        (dict(n_samples=-1), "n_samples"),
        (dict(n_samples=2.5), "n_samples"),
        (dict(x_prev=1.0), "x_prev"),
        (dict(x0=np.array([1.0, 2.0])), "x0"),
    ],
)
def test_simulate_rejects_bad_arguments(kwargs, name):
    args = dict(x0=1.0, n_samples=3)
    args.update(kwargs)
    sys = SampledOscillator(1.0, 0.1, 1.0, 0.1)
    with pytest.raises(ValueError, match=name):
        simulate(sys, **args)


def test_simulate_rejects_non_finite_held_sample_and_non_system():
    sys = SampledOscillator(1.0, 0.1, 1.0, 0.1, delay=1)
    with pytest.raises(ValueError, match="v_prev"):
        simulate(sys, 1.0, n_samples=3, v_prev=math.nan)
    with pytest.raises(TypeError, match="sys"):
        simulate({"m": 1.0}, 1.0, n_samples=3)
    traj = simulate(sys, 1.0, n_samples=0)
    assert traj.x.shape == (1,) and traj.control_force.shape == (0,)
    with pytest.raises(ValueError, match="t must lie"):
        traj.dense([0.5])


def test_not_reached_is_one_marker_for_scalar_and_batch_results():
    """NOT_REACHED = int64 max: compares above every index, cannot index an array, same in both results."""
    import fricsym as fs

    assert fs.NOT_REACHED == np.iinfo(np.int64).max and isinstance(fs.NOT_REACHED, int)
    sys = SampledOscillator.from_dimensionless(0.1, 0.001, 0.01)
    bounded = simulate(sys, 5.0 * sys.f0, 0.3, n_samples=3)  # neither stops nor diverges in 3 samples
    assert not bounded.stopped and bounded.stop_index == fs.NOT_REACHED and bounded.stop_time == math.inf
    assert not bounded.diverged and bounded.diverge_index == fs.NOT_REACHED
    assert type(bounded.stop_index) is int and bounded.stop_index > 10**18
    with pytest.raises(IndexError):
        bounded.x[bounded.stop_index]
    stops = simulate(sys, 5.0 * sys.f0, n_samples=300)
    assert stops.stopped and stops.stop_index < fs.NOT_REACHED and type(stops.stop_index) is int
    assert stops.stop_time == stops.stop_index * sys.t_s
    res = fs.simulate_batch(sys, [5.0 * sys.f0, 5.0 * sys.f0], [0.3, 0.0], n_samples=3)
    assert res.stop_index.dtype == np.int64 and np.all(res.stop_index == fs.NOT_REACHED)
    assert np.all(res.stop_time == math.inf)
    # results holding arrays compare by identity (eq=False): == never raises
    assert stops == stops and not (stops == bounded) and res == res


def test_control_force_has_one_name():
    sys = SampledOscillator.from_dimensionless(0.1, 0.001, 0.01)
    traj = simulate(sys, 5.0 * sys.f0, n_samples=20)
    assert not hasattr(traj, "force")  # the removed alias of control_force
    assert traj.control_force[0] == -sys.k_p * traj.x[0]
