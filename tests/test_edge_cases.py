"""Edge cases of the exact simulator: divergence guard, ties on sampling instants and on the
stick boundary, the limits p -> 0 and p -> 16, extreme scales, long runs, stiff springs."""

import math

import numpy as np
import pytest

import fricsym as fs
from fricsym.core.period import first_velocity_zero
from fricsym.engines.numpy_engine import first_velocity_zero_array
from fricsym.formulas import (
    critical_initial_position,
    dominant_angle,
    half_cycle_growth,
    number_of_half_cycles_to_stop,
    peak_map_next,
    sliding_oscillator_envelope,
    special_subset_gain,
)
from fricsym.simulation import SampledOscillator, simulate, simulate_batch, simulate_reference
from fricsym.simulation.batch import DIVERGENCE_FACTOR, NOT_REACHED


def _size(traj):
    return np.maximum(np.abs(traj.x), np.abs(traj.v) / traj.system.omega_loop)


# ------------------------------------------------------------------ divergence: the contract of simulate
def test_long_unstable_run_keeps_every_sample_flags_the_bound_and_nans_only_the_overflow():
    """n_samples + 1 entries always; diverged at simulate_batch's bound; NaN only where it would overflow."""
    disk = fs.parameters.disk_model(1.48e-3)
    n = 200_000
    traj = simulate(disk, 1.4, n_samples=n)
    assert traj.x.shape == traj.v.shape == traj.t.shape == (n + 1,) and traj.control_force.shape == (n,)
    assert traj.n_samples == n and traj.diverged and not traj.stopped and traj.stop_index == NOT_REACHED
    j = traj.diverge_index
    bound = DIVERGENCE_FACTOR * max(1.4, disk.f0)
    size = _size(traj)
    assert 0 < j < n and size[j] > bound and np.all(size[:j] <= bound)
    finite = np.isfinite(traj.x) & np.isfinite(traj.v)
    last = int(np.flatnonzero(finite)[-1])
    assert last > j and np.all(finite[: last + 1]) and np.all(np.isnan(traj.x[last + 1 :]))
    # only the samples that would overflow are NaN: the last finite one is within a few
    # periods' growth of the largest double
    assert size[last] > 1e300
    # past the bound the motion is still the exact one: restarting from sample j gives the same samples
    restart = simulate(disk, float(traj.x[j]), float(traj.v[j]), n_samples=200)
    np.testing.assert_array_equal(restart.x, traj.x[j : j + 201])
    # the dense output covers [0, t_end]
    x_mid, _ = traj.dense([traj.t[j]])
    assert x_mid[0] == pytest.approx(traj.x[j], rel=1e-12)


@pytest.mark.parametrize("delay", [0, 1])
def test_divergence_index_and_state_equal_simulate_batch_with_the_same_default(delay):
    """Same default factor (1e3), same bound, same sample; the batch's frozen state is simulate's sample there
    (stepped: half-cycle jumps agree to rounding only, tests/test_jumps.py)."""
    disk = fs.parameters.disk_model(1.48e-3, delay=delay)
    x0 = np.array([0.3, 1.0, 1.25, 1.32, 1.4, -1.5, 2.0, 4.0])
    res = simulate_batch(disk, x0, n_samples=6000, jumps=False)
    assert res.diverged.any() and res.stopped.any()
    for i, start in enumerate(x0):
        traj = simulate(disk, float(start), n_samples=6000)
        assert traj.diverged == res.diverged[i] and traj.stopped == res.stopped[i]
        assert traj.diverge_index == res.diverge_index[i] and traj.stop_index == res.stop_index[i]
        k = traj.diverge_index if traj.diverged else -1
        assert traj.x[k] == pytest.approx(res.x[i], rel=1e-12, abs=1e-15)
        assert traj.v[k] == pytest.approx(res.v[i], rel=1e-12, abs=1e-15)
        if traj.diverged:
            assert _size(traj)[k] > res.divergence_bound[i] >= _size(traj)[:k].max()


def test_frictionless_growth_is_flagged_at_the_bound_and_followed_to_the_overflow():
    sys = SampledOscillator.from_dimensionless(3.9, 0.0, 0.1)
    short = simulate(sys, 1.0, n_samples=40)  # grows ~1e8: past the default bound 1e3
    assert short.diverged and 0 < short.diverge_index < 40 and short.n_samples == 40
    assert np.all(np.isfinite(short.x))
    long = simulate(sys, 1.0, n_samples=100_000)
    assert long.diverged and long.diverge_index == short.diverge_index and long.x.shape == (100_001,)
    assert np.isnan(long.x[-1]) and np.nanmax(np.abs(long.x)) > 1e300
    assert np.array_equal(long.x[:41], short.x)
    wide = simulate(sys, 1.0, n_samples=40, divergence_factor=1e100)  # a wider bound is not passed
    assert not wide.diverged and wide.diverge_index == NOT_REACHED


def test_stable_and_stopping_runs_are_never_flagged():
    disk = fs.parameters.disk_model(1.48e-3)
    for x0 in (1.288, 0.05, 0.0):
        traj = simulate(disk, x0, n_samples=3000, divergence_factor=1.5)
        assert traj.stopped and not traj.diverged and traj.n_samples == 3000
    # frictionless at the origin: the initial scale is 0 and nothing ever moves
    rest = simulate(SampledOscillator(1.0, 0.0, 1.0, 0.1), 0.0, n_samples=50, divergence_factor=1.0)
    assert rest.stopped and not rest.diverged


# ------------------------------------------------------------------ velocity zeros
def test_subnormal_velocity_sticks_at_once_instead_of_skipping_a_half_cycle():
    """Regression: -v0/q underflowing to 0 used to return the *second* velocity zero (pi/omega)."""
    assert first_velocity_zero(5e-324, -2.0, 0.0, -40.0) <= 5e-324
    assert first_velocity_zero(-5e-324, 2.0, 0.3, -40.0) <= 5e-324
    assert np.all(first_velocity_zero_array([5e-324, -5e-324], [-2.0, 2.0], 0.0, -40.0) <= 5e-324)
    # a genuine "speed grows first" start is still a near-half-cycle
    assert first_velocity_zero(5e-324, 2.0, 0.0, -40.0) == pytest.approx(math.pi / math.sqrt(40.0))
    sys = SampledOscillator(m=1.0, f_C=2.0, k_p=2.0, t_s=1.0, k=40.0)
    traj = simulate(sys, 0.0, 5e-324, n_samples=8)
    ref = simulate_reference(sys, 0.0, 5e-324, n_samples=8)
    assert np.all(traj.x == 0.0) and traj.stop_index == 1 == ref.stop_index
    assert np.all(traj.reversal_positions == 0.0) and traj.reversal_sticks.all()
    batch = simulate_batch(sys, [0.0, 0.0], [5e-324, -5e-324], n_samples=8)
    assert np.all(batch.x == 0.0) and np.all(batch.stop_index == 1)


# ------------------------------------------------------------------ ties on sampling instants
@pytest.mark.parametrize("N", [2, 3, 20, 200])
def test_special_gains_put_every_reversal_on_a_sampling_instant_and_follow_the_peak_map(N):
    """At p_N (theta = pi/N) each half cycle is N samples and ends with v = 0 exactly on an instant.

    Started 1e-6 below the (then exact) peak-map limit cycle, the motion leaves it slowly: a long
    run near the limit cycle (N = 200: 1120 half cycles, 224000 samples) whose every peak and
    whose half-cycle count are those of the peak map (derived here for §3.3).
    """
    p = special_subset_gain(N)
    psi = 0.01 * p
    sys = SampledOscillator.from_dimensionless(p, psi, 1.0)
    x_crit = critical_initial_position(p, psi)
    x0 = x_crit * (1 - 1e-6)
    traj = simulate(sys, x0, n_samples=300_000)
    count = number_of_half_cycles_to_stop(x0, p, psi)
    assert traj.stopped and len(traj.reversal_times) == count
    half_cycles = np.arange(1, len(traj.reversal_times) + 1)
    assert np.array_equal(traj.reversal_times, half_cycles * N * sys.t_s)  # snapped onto the instants
    assert np.all(traj.v[half_cycles * N] == 0.0) and traj.stop_index == count * N
    peaks = [x0]
    for _ in half_cycles:
        peaks.append(float(peak_map_next(peaks[-1], p, psi)))
    # |signed peak|: the last one lands inside the stick band (negative in the peak map's convention).
    # The formula's q = (1 + p/2)^(pi/(2 theta)) is within ~5e-15 of (1 + p/2)^(N/2), and the
    # unstable cycle amplifies that by q^n ~ 1e6 over the run: hence 1e-6, not 1e-15.
    deviation = np.abs(np.abs(traj.reversal_positions) - np.abs(peaks[1:])).max()
    assert deviation <= 1e-6 * x_crit


def test_a_velocity_zero_within_the_snap_tolerance_of_an_instant_lands_on_it():
    # m = t_s = k_p = 1, f_C = 0.5, x0 = 0.25: deceleration 0.75, so v0 = 0.75 stops at t = t_s
    sys = SampledOscillator(m=1.0, f_C=0.5, k_p=1.0, t_s=1.0)
    on = simulate(sys, 0.25, 0.75 * (1 - 1e-13), n_samples=3)
    before = simulate(sys, 0.25, 0.75 * (1 - 1e-9), n_samples=3)
    after = simulate(sys, 0.25, 0.75 * (1 + 1e-9), n_samples=3)
    assert on.v[1] == 0.0 and on.reversal_times[0] == 1.0
    # 1e-9 t_s early: a genuine zero inside the period, where the held force -0.25 cannot move it
    assert before.reversal_times[0] < 1.0 and before.reversal_sticks[0] and before.v[1] == 0.0
    # 1e-9 t_s late: still moving at the instant
    assert after.v[1] > 0.0 and after.reversal_times[0] > 1.0
    # the motion is continuous across the tie: all three agree to O(1e-9) at every sample
    for other in (before, after):
        assert np.allclose(other.x, on.x, rtol=0, atol=1e-8) and np.allclose(other.v, on.v, rtol=0, atol=1e-8)
    assert simulate_batch(sys, 0.25, 0.75 * (1 - 1e-13), n_samples=1).v == 0.0


@pytest.mark.parametrize(
    "sys",
    [
        SampledOscillator(m=0.3, f_C=0.7, k_p=2.0, t_s=0.01),
        SampledOscillator(m=0.3, f_C=0.7, k_p=2.0, t_s=0.01, k=0.9, b=0.2),
        SampledOscillator(m=0.3, f_C=0.7, k_p=2.0, t_s=0.01, k=0.9, delay=1),
        SampledOscillator(m=3e-9, f_C=7e-3, k_p=1.1e5, t_s=1e-4, k_d=2.0),
    ],
    ids=["dry mass", "spring and damper", "delay", "micro"],
)
def test_starting_exactly_on_the_stick_boundary(sys):
    band = sys.f_C / (sys.k_p + sys.k)  # |(k_p + k) x| <= f_C holds the body
    for x0 in (band, -band):
        traj = simulate(sys, x0, n_samples=5)
        assert traj.stop_index == 0 and np.all(traj.x == x0) and len(traj.reversal_times) == 0
        res = simulate_batch(sys, x0, n_samples=5)
        assert res.stop_index == 0 and res.x == x0
        outside = simulate(sys, x0 * (1 + 1e-9), n_samples=5)
        assert outside.stop_index != 0 and abs(outside.x[1]) < abs(x0 * (1 + 1e-9))


# ------------------------------------------------------------------ the limits p -> 0, p -> 16
def test_sampled_envelope_tends_to_the_linear_envelope_as_t_s_shrinks():
    """Thesis Eq. (2.26): the continuous peaks lie on phi0 - 2 f0 omega_n t/pi (Fig. 2.12 values).

    At fixed k_p, m, f_C the sampled peaks (p = (omega_n t_s)^2 -> 0) approach it, the error
    shrinking in proportion to t_s (the ZOH's negative damping k_p t_s/2)."""
    fig = fs.parameters.FIG_2_12
    phi0, f0, omega_n = fig["phi0"], fig["f0"], fig["omega_n"]
    m = 1.0
    k_p = m * omega_n**2
    errors = []
    for t_s in (1e-2, 1e-3, 1e-4):
        traj = simulate(SampledOscillator(m, f0 * k_p, k_p, t_s), phi0, n_samples=int(round(6.0 / t_s)))
        envelope = sliding_oscillator_envelope(phi0, f0, omega_n, traj.reversal_times)
        n = 9  # the continuous motion has 10 half cycles; compare the first nine peaks
        errors.append(np.abs(np.abs(traj.reversal_positions[:n]) - envelope[:n]).max())
    assert errors[0] > errors[1] > errors[2]
    assert errors[1] < 0.15 * errors[0] and errors[2] < 0.15 * errors[1]
    assert errors[2] < 5e-3 * phi0


def test_p_to_16_limits_of_the_formulas_and_of_the_simulator():
    """theta -> pi, q -> 3, x0_crit -> 2 f0 as p -> 16 (derived here for §3.1/§3.3); p >= 16 is rejected."""
    for p in (16.0 - 1e-6, 16.0 - 1e-10):
        assert dominant_angle(p) == pytest.approx(math.pi, rel=2 * math.sqrt(16.0 - p))
        assert half_cycle_growth(p) == pytest.approx(3.0, rel=2 * math.sqrt(16.0 - p))
        assert critical_initial_position(p, 0.1 * p) / 0.1 == pytest.approx(2.0, rel=2 * math.sqrt(16.0 - p))
    for p in (16.0, 16.5):
        with pytest.raises(ValueError, match=r"^p must lie in the open interval \(0, 16\)"):
            critical_initial_position(p, 0.1 * p)
    # the simulator has no such limit: det W = 1 + p/2 still sets the frictionless growth of H
    for p in (16.0 - 1e-9, 16.0, 20.0):
        sys = SampledOscillator.from_dimensionless(p, 0.0, 0.1)
        traj = simulate(sys, 1.0, 0.0, n_samples=30)
        h = 0.5 * sys.m * traj.v**2 + 0.5 * sys.k_p * traj.x**2 - 0.25 * sys.k_p * sys.t_s * traj.x * traj.v
        size = 0.5 * sys.m * traj.v**2 + 0.5 * sys.k_p * traj.x**2  # H is indefinite for p > 16
        assert np.all(np.abs(h[1:] - (1 + p / 2) * h[:-1]) <= 1e-12 * (size[1:] + size[:-1]))
        assert np.all(np.isfinite(traj.x)) and not traj.stopped


# ------------------------------------------------------------------ scales
_BASE = dict(m=0.7, f_C=0.5, k_p=40.0, t_s=0.05, b=0.03, k=0.4, k_d=0.01)


def _scaled(length, time, mass, delay=0):
    """(m, f_C, k_p, t_s, b, k, k_d) in units scaled by mass, length and time."""
    units = dict(
        m=mass,
        f_C=mass * length / time**2,
        k_p=mass / time**2,
        t_s=time,
        b=mass / time,
        k=mass / time**2,
        k_d=mass / time,
    )
    return SampledOscillator(**{name: value * units[name] for name, value in _BASE.items()}, delay=delay)


@pytest.mark.parametrize(
    "length, time, mass",
    [
        (2.0**-30, 1.0, 1.0),
        (2.0**30, 1.0, 1.0),
        (1.0, 2.0**-30, 1.0),
        (1.0, 2.0**30, 1.0),
        (1.0, 1.0, 2.0**-30),
        (1.0, 1.0, 2.0**30),
        (2.0**-30, 2.0**30, 2.0**-30),
        (2.0**30, 2.0**-30, 2.0**30),
    ],
)
@pytest.mark.parametrize("delay", [0, 1])
def test_binary_rescaling_by_two_to_the_thirty_is_bit_exact(length, time, mass, delay):
    """2^+-30 ~ 1e+-9: every operation of the simulator commutes with scaling by powers of two."""
    reference = simulate(_scaled(1.0, 1.0, 1.0, delay), 0.05, -0.1, n_samples=200)
    traj = simulate(_scaled(length, time, mass, delay), 0.05 * length, -0.1 * length / time, n_samples=200)
    assert np.array_equal(traj.x, reference.x * length)
    assert np.array_equal(traj.v, reference.v * length / time)
    assert np.array_equal(traj.t, reference.t * time)
    assert np.array_equal(traj.reversal_times, reference.reversal_times * time)
    assert np.array_equal(traj.reversal_sticks, reference.reversal_sticks)
    assert traj.stop_index == reference.stop_index and len(reference.reversal_times) >= 3
    assert reference.stopped or delay == 1  # without delay it sticks for good: the stick path is covered


@pytest.mark.parametrize(
    "length, time, mass",
    [
        (1e-9, 1.0, 1.0),
        (1e9, 1.0, 1.0),
        (1.0, 1e-9, 1.0),
        (1.0, 1e9, 1.0),
        (1.0, 1.0, 1e-9),
        (1.0, 1.0, 1e9),
        (1e-9, 1e-3, 1e-6),
        (1e6, 1e3, 1e9),
    ],
)
def test_decimal_rescaling_from_1e_minus_9_to_1e9_agrees_to_rounding(length, time, mass):
    reference = simulate(_scaled(1.0, 1.0, 1.0), 0.05, -0.1, n_samples=200)
    traj = simulate(_scaled(length, time, mass), 0.05 * length, -0.1 * length / time, n_samples=200)
    scale = np.abs(reference.x).max()
    assert np.allclose(traj.x / length, reference.x, rtol=0, atol=1e-12 * scale)
    assert np.allclose(traj.v * time / length, reference.v, rtol=0, atol=1e-11 * scale)
    assert np.allclose(traj.reversal_times / time, reference.reversal_times, rtol=1e-12)
    assert traj.stop_index == reference.stop_index


# ------------------------------------------------------------------ long runs
def test_a_million_frictionless_samples_keep_the_h_growth_identity_without_drift():
    """H = m v^2/2 + k_p x^2/2 - (k_p t_s/4) x v grows by det W = 1 + p/2 per sample (Thesis Eq. (2.35)).

    p = 1e-6: H grows by e^{1/2} over 10^6 samples. Each step holds to rounding; the whole run
    drifts by no more than ~1e-10 from (1 + p/2)^n, and the final state equals W^n z0."""
    sys = SampledOscillator.from_dimensionless(1e-6, 0.0, 1e-3, m=2.0)
    n = 1_000_000
    traj = simulate(sys, 1.0, 0.0, n_samples=n)
    assert not traj.diverged and traj.n_samples == n and len(traj.reversal_times) > 300
    h = 0.5 * sys.m * traj.v**2 + 0.5 * sys.k_p * traj.x**2 - 0.25 * sys.k_p * sys.t_s * traj.x * traj.v
    growth = 1 + sys.p / 2
    assert np.abs(h[1:] / h[:-1] - growth).max() <= 2e-15
    assert abs(h[-1] / (h[0] * growth**n) - 1) <= 1e-9
    z = np.linalg.matrix_power(fs.formulas.W(sys.p, sys.t_s), n) @ np.array([1.0, 0.0])
    amplitude = math.hypot(z[0], z[1] / sys.omega_n)
    assert abs(traj.x[-1] - z[0]) <= 1e-9 * amplitude
    assert abs(traj.v[-1] - z[1]) <= 1e-9 * amplitude * sys.omega_n


# ------------------------------------------------------------------ stiff springs
def test_twenty_reversals_per_period_match_the_solve_ivp_reference():
    """omega_0 t_s = 60 (k = 3600 k_p): ~19 velocity zeros in every period, none sticking."""
    sys = SampledOscillator(m=1.0, f_C=0.002, k_p=1.0, t_s=1.0, k=3600.0)
    traj = simulate(sys, 1.0, n_samples=4)
    ref = simulate_reference(sys, 1.0, n_samples=4)
    per_period = [np.sum((traj.reversal_times > j) & (traj.reversal_times <= j + 1)) for j in range(4)]
    assert min(per_period) >= 18 and not traj.reversal_sticks.any()
    assert len(ref.reversal_times) == len(traj.reversal_times)
    assert np.allclose(ref.reversal_times, traj.reversal_times, rtol=0, atol=1e-10)
    assert np.allclose(ref.reversal_positions, traj.reversal_positions, rtol=0, atol=1e-9)
    v_scale = np.abs(traj.v).max()
    assert np.allclose(ref.x, traj.x, rtol=0, atol=1e-9) and np.allclose(ref.v, traj.v, rtol=0, atol=1e-9 * v_scale)
    # and the vectorised simulator takes the same path
    res = simulate_batch(sys, [1.0, -1.0], n_samples=4)
    assert res.x.tolist() == pytest.approx([traj.x[-1], -traj.x[-1]], rel=1e-12, abs=1e-14)
