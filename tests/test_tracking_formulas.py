"""Tracking a ramp, stick-slip and friction compensation: the formulas of ``fricsym.derive.ch7_tracking``.

Each result is checked three ways, each with its measured tolerance stated where it is asserted:
a symbolic identity (against an expression written out here or another derivation), a known
limit (no damping, t_s -> 0, small damping), and simulation (``fs.simulate``, the exact
event-driven simulator, and the tests' own oracle and its reference bisection). Units: m = 1,
t_s = 1 unless stated, so k_p = p, f_C = psi, k_d = d, b = delta and f0 = psi/p.
"""

import math

import numpy as np
import oracle
import pytest
import sympy as sp
from scipy.integrate import solve_ivp

import fricsym as fs
from fricsym.derive import ch5_viscous_friction as ch5
from fricsym.derive import ch7_tracking as ch7
from fricsym.derive.spec import sym
from fricsym.formulas import ch7 as numeric7

F = fs.formulas
p, psi, psi_hat, delta, d, V, t_s, r_S = (sym(n) for n in ("p", "psi", "psi_hat", "delta", "d", "V", "t_s", "r_S"))


def system(p_, psi_, *, d_=0.0, delta_=0.0, r_S_=1.0, psi_hat_=0.0, **extra):
    """The dimensionless system with m = t_s = 1."""
    return fs.SampledOscillator(1.0, psi_, p_, 1.0, f_S=r_S_ * psi_, k_d=d_, b=delta_, compensation=psi_hat_, **extra)


def ramp_run(sys, speed, n_samples, x0=0.0, v0=0.0):
    return fs.simulate(sys, x0, v0, n_samples=n_samples, reference=fs.Ramp(0.0, speed))


def sticks_again(sys, speed, n_samples=3000):
    """Stick-slip: a velocity zero after the break-away (the start at rest is not one)."""
    return len(ramp_run(sys, speed, n_samples).reversal_times) > 0


# -- 1. the steady tracking error --------------------------------------------------------------
def test_tracking_error_is_the_fixed_point_of_the_error_map():
    expected = (psi - psi_hat + delta * V * t_s) / p  # (f_C - f_hat_C + b V)/k_p in the groups
    assert sp.simplify(ch7.derive_tracking_error() - expected) == 0
    assert sp.simplify(ch7.derive_tracking_error_delayed() - expected) == 0  # the unit delay: the same
    assert sp.simplify(F.ramp_tracking_error.expr - expected) == 0  # what the generated code evaluates
    e_ss, force = ch7.derive_tracking_error_integral()
    assert e_ss == 0  # integral action: no steady error, the integral carries the force
    assert sp.simplify(force - (sym("f_C") + sym("b") * V - ch7.f_hat)) == 0


def test_tracking_error_limits():
    # no damping, no compensation: the friction offset f0 = f_C/k_p; V -> 0 keeps it (it does not vanish)
    assert sp.simplify(ch7.derive_tracking_error().subs({delta: 0, psi_hat: 0}) - psi / p) == 0
    assert sp.limit(ch7.derive_tracking_error(), V, 0) == (psi - psi_hat) / p
    # exact compensation without damping: no error
    assert sp.simplify(ch7.derive_tracking_error().subs({delta: 0, psi_hat: psi})) == 0


@pytest.mark.parametrize(
    "p_, d_, delta_, psi_hat_, delay",
    [
        (0.3, 0.5, 0.0, 0.0, 0),
        (0.3, 0.5, 0.2, 0.0, 0),
        (1.0, 1.2, 0.05, 0.15, 0),  # under-compensation
        (0.3, 0.5, 0.0, 0.3, 0),  # exact
        (0.3, 0.5, 0.1, 0.45, 0),  # over-compensation: the body runs ahead of the ramp
        (0.1, 0.3, 0.0, 0.05, 1),  # the unit delay (stable: p < 1/4)
    ],
)
def test_tracking_error_against_simulation(p_, d_, delta_, psi_hat_, delay):
    psi_ = 0.3
    sys = system(p_, psi_, d_=d_, delta_=delta_, psi_hat_=psi_hat_, delay=delay)
    assert F.pd_stable(p_, d_, delay=delay, delta=delta_)
    speed = 5.0 * psi_ / p_  # fast enough that the velocity never reverses
    run = ramp_run(sys, speed, 3000, x0=0.0, v0=speed)  # from zero error at the ramp speed
    assert len(run.reversal_times) == 0
    error = speed * run.t - run.x
    e_ss = F.ramp_tracking_error(p_, psi_, psi_hat_, delta_, speed, 1.0)
    # measured: the transient has decayed to rounding (below 1e-13 f0) after 3000 samples
    assert np.max(np.abs(error[-100:] - e_ss)) <= 1e-11 * psi_ / p_
    assert abs(error[0] - e_ss) > 1e-3 * abs(e_ss) or e_ss == 0.0  # the run did start away from it


def test_integral_action_tracks_without_steady_error():
    p_, d_, psi_ = 0.3, 0.6, 0.3
    sys = system(p_, psi_, d_=d_, k_i=0.01)
    speed = 5.0 * psi_ / p_
    run = ramp_run(sys, speed, 6000, x0=0.0, v0=speed)
    assert len(run.reversal_times) == 0
    error = speed * run.t - run.x
    assert np.max(np.abs(error)) > 0.5 * psi_ / p_  # it does pass through the error of PD control
    assert np.max(np.abs(error[-100:])) <= 1e-10 * psi_ / p_  # measured ~1e-14 f0


def test_with_stiffness_there_is_no_constant_tracking_error():
    p_, d_, psi_ = 0.3, 0.5, 0.3
    run = ramp_run(system(p_, psi_, d_=d_, k=0.05 * p_), 5.0 * psi_ / p_, 2000, x0=0.0, v0=5.0 * psi_ / p_)
    error = 5.0 * psi_ / p_ * run.t - run.x
    growth = np.diff(error[-200:])
    # the spring force k x grows along the ramp: the error keeps growing (k V t_s/(k_p + k) per sample)
    assert np.all(growth > 0.0)
    assert np.allclose(growth, 0.05 * p_ * 5.0 * psi_ / p_ / (p_ + 0.05 * p_), rtol=1e-6)


# -- 2. stability of smooth sliding -------------------------------------------------------------
def test_sliding_is_the_frictionless_pd_loop():
    poly = ch7.derive_sliding_stability()  # asserts N = A + B K internally
    assert sp.simplify(poly - ch5.derive_pd_characteristic_polynomial(0)) == 0
    N, _ = ch7.derive_tracking_error_map()
    A, B, _ = ch5.derive_one_period_map()
    assert (N - (A + B * sp.Matrix([[-sym("k_p"), -sym("k_d")]]))).applyfunc(sp.simplify) == sp.zeros(2, 2)
    # the constant part of the error map carries the friction: it vanishes for f_C = f_hat_C = b = 0
    _, n = ch7.derive_tracking_error_map()
    zero = {sym("f_C"): 0, ch7.f_hat: 0, sym("b"): 1e-30}
    assert all(abs(float(sp.N(entry.subs(zero).subs({sym("m"): 1, sym("t_s"): 1, V: 1})))) < 1e-20 for entry in n)


@pytest.mark.parametrize("p_, d_, stable", [(0.3, 0.5, True), (0.3, 0.1, False), (0.3, 0.0, False), (2.0, 1.5, True)])
def test_sliding_grows_exactly_when_the_pd_loop_is_unstable(p_, d_, stable):
    psi_ = 0.3
    assert F.pd_stable(p_, d_) == stable
    speed = 50.0 * psi_ / p_
    e_ss = F.ramp_tracking_error(p_, psi_, 0.0, 0.0, speed, 1.0)
    run = ramp_run(system(p_, psi_, d_=d_), speed, 300, x0=-e_ss + 1e-3 * psi_ / p_, v0=speed)
    deviation = np.abs(speed * run.t - run.x - e_ss)
    if stable:
        assert deviation[-1] < 1e-6 * deviation[0]
    else:
        assert deviation[-50:].max() > 1e3 * deviation[0]  # the sliding state is left, friction or not


def test_p_control_at_low_speed_stick_slips_boundedly_and_grows_at_high_speed():
    """Measured: P control (p = 0.3, f_S = f_C) follows 0.1 f0/t_s in a bounded stick-slip cycle
    (|e| <= 1.3 f0 over 3000 samples, 230 velocity zeros); at 20 f0/t_s the error grows (1e90 f0)."""
    sys = system(0.3, 0.3)
    slow = ramp_run(sys, 0.1, 3000)
    error = 0.1 * slow.t - slow.x
    assert np.max(np.abs(error)) < 1.5 and len(slow.reversal_times) > 100
    assert np.max(np.abs(error[-1000:])) > 0.9  # not settling either: a cycle
    fast = ramp_run(sys, 20.0, 3000)
    assert np.max(np.abs(20.0 * fast.t - fast.x)[-100:]) > 1e50


# -- 3. the critical velocity of stick-slip -----------------------------------------------------
def _w(t, speed, zeta, drop):
    """w = v - V after the break-away of the continuous spring-block (m = k_p = 1), written out."""
    omega_d = math.sqrt(1.0 - zeta**2)
    return np.exp(-zeta * t) * (-speed * np.cos(omega_d * t) + (drop - zeta * speed) / omega_d * np.sin(omega_d * t))


def test_continuous_phase_condition_is_the_velocity_minimum():
    """Identity: at V_c the next minimum of w(t) (written out here) is exactly -V_c."""
    for zeta in (0.05, 0.2, 0.5, 0.9):
        drop = 1.0  # f_S - f_C with m = k_p = 1: psi = 1, r_S = 2, p = 1
        v_c = F.critical_velocity_continuous(1.0, 1.0, 2.0 * zeta, 2.0, 1.0)
        omega_d = math.sqrt(1.0 - zeta**2)
        t = np.linspace(1e-9, 2.0 * math.pi / omega_d, 200_001)
        lowest = _w(t, v_c, zeta, drop).min()
        assert abs(lowest + v_c) <= 1e-9 * v_c  # measured 1e-12 (the grid's resolution of the minimum)
        assert _w(t, 0.999 * v_c, zeta, drop).min() < -0.999 * v_c
        assert _w(t, 1.001 * v_c, zeta, drop).min() > -1.001 * v_c


def _block_sticks_again(speed, k_d):
    """The spring-block (m = k_p = f_C = 1, f_S = 2) by scipy from the break-away: a velocity zero?"""
    t_1 = (2.0 - k_d * speed) / speed  # k_p V t_1 + k_d V = f_S

    def rhs(t, z):
        return [z[1], (speed * (t + t_1) - z[0]) + k_d * (speed - z[1]) - 1.0]

    def stop(t, z):
        return z[1]

    stop.terminal = True
    stop.direction = -1
    run = solve_ivp(rhs, (0.0, 40.0), [0.0, 0.0], events=stop, rtol=1e-12, atol=1e-14, first_step=1e-6)
    return len(run.t_events[0]) > 0


def test_continuous_critical_velocity_against_an_ode_solver():
    """Simulation: the spring-block integrated by scipy (rtol 1e-12) sticks again at 0.99 V_c, not at 1.01 V_c."""
    for zeta in (0.1, 0.3):
        v_c = F.critical_velocity_continuous(1.0, 1.0, 2.0 * zeta, 2.0, 1.0)
        assert _block_sticks_again(0.99 * v_c, 2.0 * zeta)
        assert not _block_sticks_again(1.01 * v_c, 2.0 * zeta)


def test_small_damping_limit_is_the_classic_formula():
    # symbolic: (f_S - f_C)/sqrt(4 pi zeta k_p m) in the groups
    zeta = sym("zeta")
    classic = (r_S - 1) * psi / sp.sqrt(4 * sp.pi * zeta * p) / t_s
    assert sp.simplify(ch7.derive_continuous_critical_velocity_small_damping() - classic) == 0
    # numeric: the relative error of the asymptote falls linearly in zeta (measured 3.14 zeta below
    # zeta = 0.01; 31 % at zeta = 0.1, 72 % at 0.2): the asymptote over-estimates
    errors = []
    for z in (1e-6, 1e-4, 1e-2):
        exact = F.critical_velocity_continuous(1.0, 1.0, 2 * z, 2.0, 1.0)
        small = F.critical_velocity_continuous(1.0, 1.0, 2 * z, 2.0, 1.0, method="small_damping")
        errors.append(small / exact - 1.0)
        assert 0.0 < errors[-1] <= 3.2 * z
    assert errors == sorted(errors)


def test_continuous_critical_velocity_ends():
    assert F.critical_velocity_continuous(1.0, 1.0, 0.0, 2.0, 1.0) == math.inf  # no damping: always stick-slip
    assert F.critical_velocity_continuous(1.0, 1.0, 2.0, 2.0, 1.0) == 0.0  # critically damped: never
    assert F.critical_velocity_continuous(1.0, 1.0, 0.5, 1.0, 1.0) == 0.0  # no stiction drop: never
    # the phase of the minimum: in (pi, 2 pi), tends to 2 pi as zeta -> 0 (decreasing)
    residual = F.formula("stick_slip_phase_residual")
    assert residual(math.pi, 0.3) < 0 < residual(2 * math.pi, 0.3)


def test_sampled_velocities_are_the_simulated_ones():
    """Identity: the sampled velocities after the break-away that the formula minimises equal
    the simulator's v_j (to 1e-12 f0/t_s, measured 1e-15), and the sympy V_n(theta) zeroes them."""
    p_, psi_, d_, delta_, r_S_, psi_hat_ = 0.3, 0.3, 0.4, 0.05, 2.0, 0.1
    speed = 0.37
    run = ramp_run(system(p_, psi_, d_=d_, delta_=delta_, r_S_=r_S_, psi_hat_=psi_hat_), speed, 400)
    breaks = int(np.argmax(run.v > 0.0)) - 1  # the sample at which the body breaks loose
    q = (r_S_ * psi_ - d_ * speed) / (p_ * speed)
    assert breaks == math.floor(q) + 1
    theta = breaks - q
    a, c, g = numeric7._sampled_velocities(p_, d_, delta_)
    n = np.arange(1, min(300, a.size + 1))
    drop = (r_S_ - 1) * psi_ + psi_hat_
    predicted = (p_ * speed * (1 - a) + c * ((d_ + delta_ - theta * p_) * speed - drop) - p_ * psi_hat_ * g) / p_
    assert np.max(np.abs(predicted[: n.size] - run.v[breaks + n])) <= 1e-12
    # the derived speed at which the n-th velocity vanishes, from the sympy expression
    expression = ch7.derive_sampled_sliding_velocity()
    for k in (3, 10, 40):
        values = {p: p_, psi: psi_, d: d_, delta: delta_, r_S: r_S_, psi_hat: psi_hat_, ch7.theta: theta}
        values.update({ch7.a_n: a[k - 1], ch7.c_n: c[k - 1], ch7.g_n: g[k - 1]})
        speed_k = float(expression.subs(values))
        velocity_k = p_ * speed_k * (1 - a[k - 1]) + c[k - 1] * ((d_ + delta_ - theta * p_) * speed_k - drop)
        assert abs(velocity_k - p_ * psi_hat_ * g[k - 1]) <= 1e-12


def test_issue_quick_numbers():
    """The issue's exact runs: p = 0.3, f_S = 2 f_C: V_c in (0.2, 1) f0/t_s at d = 0.2, (0.05, 0.2) at d = 0.5."""
    assert 0.2 < F.critical_velocity_sampled(0.3, 0.3, 0.2, 2.0, 1.0) < 1.0
    assert 0.05 < F.critical_velocity_sampled(0.3, 0.3, 0.5, 2.0, 1.0) < 0.2


SAMPLED_CASES = [
    # p, d, delta, r_S, psi_hat
    (0.3, 0.2, 0.0, 2.0, 0.0),
    (0.3, 0.5, 0.0, 2.0, 0.0),
    (0.1, 0.3, 0.0, 1.5, 0.0),
    (0.5, 0.6, 0.1, 3.0, 0.0),
    (1.0, 1.2, 0.0, 2.0, 0.0),
    (0.3, 0.4, 0.05, 2.0, 0.15),  # under-compensation
    (0.3, 0.4, 0.0, 2.0, 0.3),  # exact
    (0.3, 0.4, 0.0, 2.0, 0.4),  # over-compensation
]


@pytest.mark.parametrize("p_, d_, delta_, r_S_, psi_hat_", SAMPLED_CASES)
def test_sampled_critical_velocity_against_simulation(p_, d_, delta_, r_S_, psi_hat_):
    """Simulation: stick-slip at V_c (1 - 1e-9), smooth at V_c (1 + 1e-9) and at 40 speeds up to 3 V_c."""
    psi_ = 0.3
    sys = system(p_, psi_, d_=d_, delta_=delta_, r_S_=r_S_, psi_hat_=psi_hat_)
    v_c = F.critical_velocity_sampled(p_, psi_, d_, r_S_, 1.0, delta=delta_, psi_hat=psi_hat_)
    assert 0.0 < v_c < math.inf
    assert sticks_again(sys, v_c * (1 - 1e-9))
    assert not sticks_again(sys, v_c * (1 + 1e-9))
    for speed in np.linspace(1.0 + 1e-6, 3.0, 40) * v_c:
        assert not sticks_again(sys, float(speed))


def test_sampled_critical_velocity_against_the_reference_bisection():
    """The oracle's reference bisection (an independent exact stepper) near V_c finds it to 1e-9."""
    p_, psi_, d_, r_S_ = 0.3, 0.3, 0.2, 2.0
    v_c = F.critical_velocity_sampled(p_, psi_, d_, r_S_, 1.0)
    loop = oracle.dimensionless(p_, psi_, d=d_, f_S=r_S_ * psi_)

    def sticks(speed):
        run = oracle.simulate(loop, 0.0, n_samples=1500, reference=fs.Ramp(0.0, speed))
        return len(run.zero_times) > 0

    found = oracle.critical_position(sticks, v_c, spread=1e-4, rtol=1e-10)
    assert abs(found / v_c - 1.0) <= 1e-9


def test_sampled_tends_to_continuous_as_the_sampling_time_vanishes():
    """Limit: m = k_p = 1, f_S = 2 f_C: V_c(t_s) -> the continuous V_c; measured error 0.8 ... 2.8 omega t_s."""
    for zeta in (0.1, 0.3, 0.6):
        continuous = F.critical_velocity_continuous(1.0, 1.0, 2 * zeta, 2.0, 1.0)
        errors = []
        for step in (0.1, 0.03, 0.01):
            sampled = F.critical_velocity_sampled(step**2, step**2, 2 * zeta * step, 2.0, step)
            errors.append(abs(sampled / continuous - 1.0))
            assert errors[-1] <= 3.0 * step
        assert errors[0] > errors[1] > errors[2]


def test_unstable_sliding_has_no_critical_velocity():
    assert F.critical_velocity_sampled(0.3, 0.3, 0.1, 2.0, 1.0) == math.inf  # d < p/2: never smooth
    assert F.critical_velocity_sampled(0.3, 0.3, 0.5, 1.0, 1.0) == 0.0  # no stiction drop: always smooth


# -- 4. friction compensation in regulation -----------------------------------------------------
def test_compensation_shifts_the_centre():
    s = ch5.s
    assert sp.simplify(ch7.derive_compensated_centre() - (-s * (psi - psi_hat) / p)) == 0
    # limit: no compensation is the thesis' centre -s f0
    assert sp.simplify(ch7.derive_compensated_centre().subs(psi_hat, 0) - ch5.derive_fixed_point()[0]) == 0


@pytest.mark.parametrize(
    "p_, fraction, measured",
    [(1.0, 0.25, 0.053), (1.0, 0.5, 0.165), (0.3, 0.25, 0.0093)],
)
def test_compensated_critical_position_against_the_reference_bisection(p_, fraction, measured):
    """The centre-shift estimate is low by the stated measured amount (the held sign after a reversal)."""
    psi_ = p_  # f0 = 1
    estimate = F.critical_initial_position_compensated(p_, psi_, fraction * psi_)
    exact = oracle.critical_position(oracle.stops(system(p_, psi_, psi_hat_=fraction * psi_)), estimate, widen=True)
    assert estimate < exact
    assert abs(exact / estimate - 1.0) <= measured * 1.05


def test_compensated_critical_position_limits():
    # no compensation: the peak map of the thesis; exact or over-compensation: the stick band f0
    assert F.critical_initial_position_compensated(0.3, 0.01, 0.0) == pytest.approx(
        F.critical_initial_position(0.3, 0.01), rel=1e-15
    )
    assert F.critical_initial_position_compensated(0.3, 0.01, 0.01) == pytest.approx(0.01 / 0.3, rel=1e-15)
    assert F.critical_initial_position_compensated(0.3, 0.01, 0.02) == pytest.approx(0.01 / 0.3, rel=1e-15)


def test_largest_safe_compensation_is_conservative():
    p_, psi_ = 1.0, 1.0
    x0 = 0.9 * F.critical_initial_position(p_, psi_)
    psi_hat_max = F.largest_safe_compensation(p_, psi_, x0)
    assert 0.0 < psi_hat_max < psi_
    # the inverse of the estimate (identity)
    assert F.critical_initial_position_compensated(p_, psi_, psi_hat_max) == pytest.approx(x0, rel=1e-12)
    # simulation: it is safe, and the true largest safe compensation (bisection) is larger
    assert oracle.stops(system(p_, psi_, psi_hat_=psi_hat_max))(x0)
    assert not oracle.stops(system(p_, psi_, psi_hat_=psi_))(x0)
    assert F.largest_safe_compensation(p_, psi_, 0.5 * psi_ / p_) == math.inf  # inside the stick band


@pytest.mark.parametrize("fraction", [0.5, 1.0])
def test_final_error_band_with_compensation(fraction):
    """At rest the compensation is off (sgn 0 = 0): every run that stops rests within |x| <= f_S/k_p."""
    p_, psi_, d_, r_S_ = 0.3, 0.3, 0.3, 1.5
    sys = system(p_, psi_, d_=d_, r_S_=r_S_, psi_hat_=fraction * psi_)
    for x0 in np.linspace(-10.0, 10.0, 21):
        run = fs.simulate(sys, float(x0), n_samples=3000)
        assert run.stopped
        assert abs(run.x[-1]) <= r_S_ * psi_ / p_
