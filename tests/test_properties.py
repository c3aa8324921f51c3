"""Property-based invariants of the exact simulator over the whole parameter space.

What tests/test_simulation_exact.py and tests/test_simulation_batch.py already cover is not
repeated here (the affine fixed point and the energy identity for b = k = k_d = 0 without
delay, the mirror symmetry x0 -> -x0, batch = scalar without divergence). Added:

* the affine fixed point c = (-s f_C/(k_p + k), 0) of every sliding period for any b, k,
  k_d and delay (the held sample shifted too);
* the work-energy identity per period with a spring, derivative gain and delay (b = 0:
  exact), and with viscous damping (the dissipated b * integral of v^2 by quadrature);
* the stick condition at every stop: inside a period, and at every sampling instant at rest;
* time reversal of each sliding period (b = 0): friction acts as a constant force along a
  piece, so running back from (x_{j+1}, -v_{j+1}) under f_u - 2 s f_C retraces it;
* invariance under the scaling (m, f_C, k_p, t_s, x) -> (p, psi): systems with the same
  dimensionless groups and x0/f0 have the same dimensionless trajectory;
* batch = scalar for the divergence flags, indices and frozen final states.
"""

import math

import numpy as np
import strategies
from hypothesis import assume, given, settings
from hypothesis import strategies as st
from strategies import log_uniform

from fricsym.simulation import SampledOscillator, simulate, simulate_batch
from fricsym.simulation.batch import DIVERGENCE_FACTOR


def systems(damping=True, frictionless=False):
    return strategies.systems(
        f0=st.just(0.0) if frictionless else log_uniform(-4.0, 0.0),
        delta=st.one_of(st.just(0.0), st.floats(1e-6, 2.0)) if damping else st.just(0.0),
        kappa=st.one_of(st.just(0.0), st.floats(1e-6, 2.0), st.floats(40.0, 400.0)),
        t_s=log_uniform(-4.0, 0.0),
        m=log_uniform(-4.0, 3.0),
    )


def _start(draw, sys):
    scale = sys.f0 if sys.f0 > 0 else 1.0
    x0 = scale * draw(st.floats(-30.0, 30.0))
    v0 = scale * sys.omega_n * draw(st.one_of(st.just(0.0), st.floats(-2.0, 2.0)))
    return x0, v0


def _rate(sys):
    """Largest natural rate of the pieces [1/s] (converts position errors to velocity errors)."""
    return max(math.sqrt((sys.k_p + sys.k) / sys.m), sys.b / sys.m, 1.0 / sys.t_s)


def _events_in(traj, j):
    """Velocity zeros in [t_j, t_{j+1}] (absolute times carry a rounding of eps * t).

    A zero on t_j itself belongs to the previous period; it leaves v_j = 0, and the tests
    that need a clean sliding period skip v_j = 0 anyway.
    """
    t0, t1 = traj.t[j], traj.t[j + 1]
    slack = 1e-12 * traj.system.t_s + 4e-16 * t1
    return (traj.reversal_times >= t0 - slack) & (traj.reversal_times <= t1 + slack)


def _held(traj, j, x0, v0):
    """The sample (x, v) held on [t_j, t_{j+1})."""
    if traj.system.delay == 0:
        return traj.x[j], traj.v[j]
    return (x0, v0) if j == 0 else (traj.x[j - 1], traj.v[j - 1])


# ---------------------------------------------------------------------------------------
@settings(settings.get_profile("moderate"))
@given(sys=systems(), data=st.data())
def test_sliding_periods_are_the_frictionless_map_about_the_affine_fixed_point(sys, data):
    """z_{j+1} - c = Phi_0 (z_j - c) on a period with one sliding piece of sign s, c = (-s f_C/(k_p+k), 0)."""
    x0, v0 = _start(data.draw, sys)
    traj = simulate(sys, x0, v0, n_samples=30)
    frictionless = sys.with_(f_C=0.0)
    checked = 0
    for j in range(traj.n_samples):
        if _events_in(traj, j).any() or traj.v[j] == 0.0 or traj.v[j + 1] == 0.0:
            continue
        s = math.copysign(1.0, traj.v[j])
        centre = -s * sys.f_C / (sys.k_p + sys.k)
        x_held, v_held = _held(traj, j, x0, v0)
        held = dict(x_prev=x_held - centre, v_prev=v_held) if sys.delay == 1 else {}
        step = simulate(frictionless, traj.x[j] - centre, traj.v[j], n_samples=1, **held)
        x_scale = max(abs(traj.x[j]), abs(traj.x[j + 1]), abs(x_held), abs(centre))
        v_scale = max(abs(traj.v[j]), abs(traj.v[j + 1]), abs(v_held)) + x_scale * _rate(sys)
        assert abs(step.x[1] + centre - traj.x[j + 1]) <= 1e-12 * (x_scale + v_scale * sys.t_s)
        assert abs(step.v[1] - traj.v[j + 1]) <= 1e-12 * v_scale
        checked += 1
    assume(checked > 0)


def _breakpoints(traj, j):
    inside = traj.reversal_times[_events_in(traj, j) & (traj.reversal_times < traj.t[j + 1])]
    return np.concatenate([[traj.t[j]], inside, [traj.t[j + 1]]])


_NODES, _WEIGHTS = np.polynomial.legendre.leggauss(24)


def _dissipation_integral(traj, points):
    """integral of v^2 dt over [points[0], points[-1]], Gauss-Legendre on each smooth piece."""
    total = 0.0
    for a, b in zip(points[:-1], points[1:], strict=False):
        if b <= a:
            continue
        t = 0.5 * (b - a) * _NODES + 0.5 * (a + b)
        _, v = traj.dense(t)
        total += 0.5 * (b - a) * np.dot(_WEIGHTS, v * v)
    return total


@settings(settings.get_profile("moderate"))
@given(sys=systems(), data=st.data())
def test_work_energy_identity_per_period_with_spring_damping_gain_and_delay(sys, data):
    """Delta(m v^2/2 + k x^2/2) = f_u,j (x_{j+1} - x_j) - f_C L_j - b * integral of v^2 over each period."""
    x0, v0 = _start(data.draw, sys)
    # stiff springs: fewer periods (many velocity zeros per period)
    traj = simulate(sys, x0, v0, n_samples=25 if sys.kappa < 10 else 6)
    energy = 0.5 * sys.m * traj.v**2 + 0.5 * sys.k * traj.x**2
    scale = max(energy.max(), 0.5 * sys.m * (traj.v**2).max() + 0.5 * (sys.k_p + sys.k) * (traj.x**2).max())
    assume(scale > 0)
    for j in range(traj.n_samples):
        points = _breakpoints(traj, j)
        x, _ = traj.dense(points)
        path = np.abs(np.diff(x)).sum()  # x is monotone between consecutive velocity zeros
        work = traj.control_force[j] * (traj.x[j + 1] - traj.x[j]) - sys.f_C * path
        if sys.b > 0:
            work -= sys.b * _dissipation_integral(traj, points)
        # positions are known to eps |x|: a path shorter than that is lost in the subtraction
        position_rounding = 1e-13 * len(points) * (abs(traj.control_force[j]) + sys.f_C) * np.abs(x).max()
        tolerance = (1e-11 if sys.b == 0 else 1e-9) * scale + position_rounding
        assert abs(energy[j + 1] - energy[j] - work) <= tolerance, (j, energy[j + 1] - energy[j], work)


@settings(settings.get_profile("moderate"))
@given(sys=systems(), data=st.data())
def test_stick_condition_at_every_stop_and_at_every_sample_at_rest(sys, data):
    x0, v0 = _start(data.draw, sys)
    traj = simulate(sys, x0, v0, n_samples=40 if sys.kappa < 10 else 8)
    t_s = sys.t_s
    # a velocity zero that sticks inside a period: at rest, at that position, until the period ends
    for t_event, x_event, stuck in zip(
        traj.reversal_times, traj.reversal_positions, traj.reversal_sticks, strict=False
    ):
        j = min(int(t_event / t_s * (1 + 1e-13)), traj.n_samples - 1)
        if stuck and t_event < traj.t[j + 1] * (1 - 1e-12):
            assert traj.v[j + 1] == 0.0 and traj.x[j + 1] == x_event
    # at rest at a sample: it moves during the period iff the held force beats the friction
    for j in range(traj.n_samples):
        if traj.v[j] != 0.0:
            continue
        x_held, v_held = _held(traj, j, x0, v0)
        net = abs(-sys.k_p * x_held - sys.k_d * v_held - sys.k * traj.x[j])
        moves = traj.x[j + 1] != traj.x[j] or traj.v[j + 1] != 0.0
        assert traj.control_force[j] == -sys.k_p * x_held - sys.k_d * v_held
        if net > sys.f_C * (1 + 1e-9) + 1e-300:
            assert moves, (j, net, sys.f_C)
        elif net < sys.f_C * (1 - 1e-9):
            assert not moves, (j, net, sys.f_C)


@settings(settings.get_profile("moderate"))
@given(sys=systems(damping=False), data=st.data())
def test_each_sliding_period_is_time_reversible_without_damping(sys, data):
    """b = 0: along one piece friction is the constant force -s f_C, so the piece runs backwards
    from (x_{j+1}, -v_{j+1}) under the held force f_u,j - 2 s f_C (friction then acts as +s f_C)."""
    x0, v0 = _start(data.draw, sys)
    traj = simulate(sys, x0, v0, n_samples=20)
    backwards = sys.with_(delay=1, k_d=0.0)  # the held sample (x_prev, 0) sets the force freely
    checked = 0
    for j in range(traj.n_samples):
        if _events_in(traj, j).any() or traj.v[j] == 0.0 or traj.v[j + 1] == 0.0:
            continue
        s = math.copysign(1.0, traj.v[j])
        reverse_force = traj.control_force[j] - 2.0 * s * sys.f_C
        back = simulate(
            backwards, traj.x[j + 1], -traj.v[j + 1], n_samples=1, x_prev=-reverse_force / sys.k_p, v_prev=0.0
        )
        x_scale = max(abs(traj.x[j]), abs(traj.x[j + 1]), abs(reverse_force) / sys.k_p)
        v_scale = max(abs(traj.v[j]), abs(traj.v[j + 1])) + x_scale * _rate(sys)
        # no velocity zero on the way back, except on the final instant when v_j is ~0 (snapped)
        assert np.all(back.reversal_times >= sys.t_s * (1 - 1e-12))
        assert abs(back.x[1] - traj.x[j]) <= 1e-11 * (x_scale + v_scale * sys.t_s)
        assert abs(back.v[1] + traj.v[j]) <= 1e-11 * v_scale
        checked += 1
    assume(checked > 0)


@settings(settings.get_profile("moderate"))
@given(
    p=st.floats(0.01, 3.0),
    delta=st.one_of(st.just(0.0), st.floats(1e-6, 2.0)),
    kappa=st.one_of(st.just(0.0), st.floats(1e-6, 2.0)),
    d=st.one_of(st.just(0.0), st.floats(0.0, 1.5)),
    delay=st.sampled_from([0, 1]),
    ratio=st.floats(-30.0, 30.0),
    v_ratio=st.floats(-2.0, 2.0),
    scales=st.tuples(*[st.floats(-6.0, 6.0)] * 6),
)
def test_same_dimensionless_groups_give_the_same_dimensionless_trajectory(
    p, delta, kappa, d, delay, ratio, v_ratio, scales
):
    """m x'' + b x' + k x + f_C sgn x' = -k_p x_j - k_d v_j in units of f0 and t_s depends on p, delta,
    kappa, d only: xi = x/f0, tau = t/t_s, xi' = v t_s/f0 (derived from the equation of motion)."""
    runs = []
    for m_exp, t_exp, f0_exp in (scales[:3], scales[3:]):
        m, t_s, f0 = 10.0**m_exp, 10.0**t_exp, 10.0**f0_exp
        sys = SampledOscillator.from_dimensionless(p, p * f0, t_s, m=m, delta=delta, kappa=kappa, d=d, delay=delay)
        traj = simulate(sys, ratio * f0, v_ratio * f0 / t_s, n_samples=40)
        runs.append((traj, sys))
    (a, sa), (b, sb) = runs
    xi_a, xi_b = a.x / sa.f0, b.x / sb.f0
    eta_a, eta_b = a.v * sa.t_s / sa.f0, b.v * sb.t_s / sb.f0
    scale = max(np.abs(xi_a).max(), np.abs(eta_a).max(), 1.0)
    assert np.allclose(xi_a, xi_b, rtol=0, atol=1e-11 * scale)
    assert np.allclose(eta_a, eta_b, rtol=0, atol=1e-11 * scale)
    # between the samples too: the motion of b at a's velocity zeros and mid-period instants
    tau = np.concatenate([a.reversal_times / sa.t_s, np.arange(a.n_samples) + 0.5])
    (xd_a, vd_a), (xd_b, vd_b) = a.dense(tau * sa.t_s), b.dense(np.minimum(tau * sb.t_s, b.t_end))
    assert np.allclose(xd_a / sa.f0, xd_b / sb.f0, rtol=0, atol=1e-11 * scale)
    assert np.allclose(vd_a * sa.t_s / sa.f0, vd_b * sb.t_s / sb.f0, rtol=0, atol=1e-11 * scale)
    # the discrete decisions agree unless the velocity is at rounding level: a PD loop, say,
    # creeps onto the band edge with |v t_s/f0| ~ 1e-16 and stops one sample earlier or later
    if a.stop_index != b.stop_index:
        assert a.stopped and b.stopped
        first, last = sorted((a.stop_index, b.stop_index))
        assert np.abs(eta_a[first : last + 1]).max() <= 1e-12 * scale
        assert np.abs(eta_b[first : last + 1]).max() <= 1e-12 * scale


@settings(settings.get_profile("costly"))
@given(
    p=st.floats(0.05, 6.0),
    f0=st.floats(1e-3, 1.0),
    delay=st.sampled_from([0, 1]),
    delta=st.one_of(st.just(0.0), st.floats(1e-6, 0.5)),
    factor=st.floats(1.5, DIVERGENCE_FACTOR),
    seed=st.integers(0, 2**32 - 1),
)
def test_batch_and_scalar_agree_on_divergence(p, f0, delay, delta, factor, seed):
    """Same factor: same diverged/stopped flags, same indices; the batch's frozen state is simulate's sample there."""
    sys = SampledOscillator.from_dimensionless(p, p * f0, 0.01, m=0.5, delta=delta, delay=delay)
    rng = np.random.default_rng(seed)
    x0 = f0 * rng.uniform(-60.0, 60.0, size=8)
    v0 = f0 * sys.omega_n * rng.uniform(-3.0, 3.0, size=8) * (rng.random(8) < 0.5)
    res = simulate_batch(sys, x0, v0, n_samples=80, divergence_factor=factor)
    for i in range(8):
        traj = simulate(sys, x0[i], v0[i], n_samples=80, divergence_factor=factor)
        assert traj.diverged == res.diverged[i] and traj.stopped == res.stopped[i]
        assert traj.diverge_index == res.diverge_index[i]
        assert traj.stop_index == res.stop_index[i]
        k = traj.diverge_index if traj.diverged else -1
        x_scale = max(np.abs(traj.x[: k + 1 or None]).max(), sys.f0)
        v_scale = max(np.abs(traj.v[: k + 1 or None]).max(), sys.f0 * sys.omega_n)
        assert abs(traj.x[k] - res.x[i]) <= 1e-12 * x_scale
        assert abs(traj.v[k] - res.v[i]) <= 1e-12 * v_scale
