"""Following a ramp (fs.analysis.tracking): the critical velocity, the stick-slip cycle, the P-only loop and
the largest safe compensation, checked against the independent stepper of tests/oracle.py.

The oracle reports the velocity zeros and the samples: a stick phase that begins inside a period
leaves v = 0 exactly at the next sample (the held force cannot move the body for the rest of the
period), a reversal does not, so "sticks in the window" is ``v_j == 0`` at a sample of the window.
"""

from __future__ import annotations

import math

import numpy as np
import oracle
import pytest

import fricsym as fs
from fricsym.analysis import tracking

P, RATIO = 0.3, 2.0  # the issue's loop: p = 0.3, f_S = 2 f_C


def _loop(d, *, ratio=RATIO, p=P, psi=0.01, **extra):
    """The dimensionless loop (m = t_s = 1): k_p = p, f_C = psi, k_d = d."""
    return fs.SampledOscillator(1.0, psi, p, 1.0, f_S=ratio * psi, k_d=d, **extra)


def _oracle_window(sys, velocity, n_samples, window=0.5):
    """(velocity zeros in the window, samples of the window at rest, the run) of the oracle's ramp run from rest."""
    run = oracle.simulate(sys, 0.0, 0.0, n_samples=n_samples, reference=fs.Ramp(0.0, velocity))
    t = np.arange(len(run.x)) * sys.t_s
    begin = (1.0 - window) * t[-1]
    zeros = np.array(run.zero_times)
    return int(np.count_nonzero(zeros >= begin)), int(np.count_nonzero(run.v[t >= begin] == 0.0)), run


@pytest.fixture(scope="module")
def critical():
    return {d: tracking.critical_velocity(_loop(d), rtol=1e-4) for d in (0.2, 0.5)}


@pytest.mark.parametrize(("d", "lo", "hi"), [(0.2, 0.2, 1.0), (0.5, 0.05, 0.2)])
def test_critical_velocity_of_the_issue(critical, d, lo, hi):
    found = critical[d]
    f0_per_ts = _loop(d).f0 / _loop(d).t_s
    # the issue's quick run: V_c in (0.2, 1) f0/t_s at d = 0.2, (0.05, 0.2) at d = 0.5 (measured 0.545, 0.113)
    assert lo < found.value / f0_per_ts < hi
    assert found.low < found.value < found.high and found.high - found.low <= found.rtol * found.high
    assert found.rtol == 1e-4 and found.above == tracking.SMOOTH and found.smooth_above


@pytest.mark.parametrize("d", [0.2, 0.5])
def test_critical_velocity_bracket_against_the_oracle(critical, d):
    sys, found = _loop(d), critical[d]
    # just above the bracket: no velocity zero in the window of the package's horizon
    n = tracking.ramp_horizon(sys, found.high, 10)
    zeros, resting, _ = _oracle_window(sys, found.high * (1.0 + 1e-6), n)
    assert zeros == 0 and resting == 0
    # just below it: the body sticks again and again (a short run suffices: the cycle is ~12 samples)
    zeros, resting, _ = _oracle_window(sys, found.low * (1.0 - 1e-6), 200)
    assert zeros >= 4 and resting >= 4


def test_critical_velocity_is_the_top_of_the_stick_slip_islands():
    # the disk with k_d = 0.05 J/t_s, f_S = 2 f_C: stick-slip up to 1.32 rad/s, smooth at 1.34, stick-slip again at
    # 1.40, smooth above ~1.425 (a scan of 71 speeds, 0.9-1.6 rad/s, measured with ramp_response): the first change
    # of the verdict is not the boundary above which the loop slides
    disk = fs.parameters.disk_model(tau_C=1.48e-3, delay=0)
    sys = disk.with_(k_d=0.05 * disk.m / disk.t_s, f_S=2.0 * disk.f_C)
    assert tracking.ramp_response(sys, 1.34).state == tracking.SMOOTH
    assert tracking.ramp_response(sys, 1.40).state == tracking.STICK_SLIP
    found = tracking.critical_velocity(sys)
    assert 1.40 < found.low < found.value < found.high and found.above == tracking.SMOOTH
    # the oracle agrees on both sides of the bracket
    zeros, resting, _ = _oracle_window(sys, found.low * (1.0 - 1e-6), tracking.ramp_horizon(sys, found.low, 10))
    assert zeros >= 4 and resting >= 4
    zeros, resting, _ = _oracle_window(sys, found.high * (1.0 + 1e-6), tracking.ramp_horizon(sys, found.high, 10))
    assert zeros == 0 and resting == 0


def test_a_loop_without_stiction_slides_at_every_speed():
    found = tracking.critical_velocity(_loop(0.2, ratio=1.0))
    assert found.value == 0.0 and found.low == 0.0 and found.smooth_above
    assert found.high == pytest.approx(1e-3 * _loop(0.2).f0, rel=1e-12)  # the lowest scanned speed
    # the oracle at that speed: no velocity zero after the transient
    sys = _loop(0.2, ratio=1.0)
    zeros, resting, _ = _oracle_window(sys, found.high, tracking.ramp_horizon(sys, found.high, 10))
    assert zeros == 0 and resting == 0


def test_not_reached_when_every_speed_stick_slips():
    sys = _loop(0.2)
    found = tracking.critical_velocity(sys, v_low=0.01 * sys.f0, v_high=0.1 * sys.f0, n_scan=3)
    assert found.value == math.inf and found.high == math.inf and found.above == "" and not found.smooth_above
    assert found.low == pytest.approx(0.1 * sys.f0)


def test_stick_slip_cycle_against_the_oracle():
    sys = _loop(0.2)
    velocity = 0.1 * sys.f0  # well below V_c = 0.545 f0/t_s
    cycle = tracking.stick_slip_cycle(sys, velocity)
    assert cycle.stick_slip and cycle.state == tracking.STICK_SLIP and cycle.n_cycles >= 10
    n = tracking.ramp_horizon(sys, velocity, 20)
    run = oracle.simulate(sys, 0.0, 0.0, n_samples=n, reference=fs.Ramp(0.0, velocity))
    zeros = np.array(run.zero_times)
    zeros = zeros[zeros >= 0.5 * n * sys.t_s]
    after = np.floor(zeros / sys.t_s).astype(int) + 1  # the sample after each zero: at rest where it stuck
    assert np.all(run.v[after] == 0.0)  # every velocity zero of this cycle begins a stick phase
    stuck_at = run.x[after]
    period = (zeros[-1] - zeros[0]) / (zeros.size - 1)
    amplitude = 0.5 * (stuck_at[-1] - stuck_at[0]) / (zeros.size - 1)
    assert cycle.n_cycles == zeros.size - 1
    assert cycle.period == pytest.approx(period, rel=1e-10, abs=0.0)
    assert cycle.amplitude == pytest.approx(amplitude, rel=1e-10, abs=0.0)
    assert cycle.frequency == pytest.approx(1.0 / period, rel=1e-10)
    assert cycle.stick_error == pytest.approx(np.mean(velocity * zeros - stuck_at), rel=1e-9)
    # the body advances V T per cycle on average
    assert 2.0 * cycle.amplitude == pytest.approx(velocity * cycle.period, rel=1e-3)


def test_no_cycle_above_the_critical_velocity(critical):
    cycle = tracking.stick_slip_cycle(_loop(0.2), 2.0 * critical[0.2].high)
    assert not cycle.stick_slip and cycle.state == tracking.SMOOTH
    assert cycle.period == math.inf and cycle.frequency == 0.0 and cycle.amplitude == 0.0 and cycle.n_cycles == 0


def test_p_only_loop_stick_slips_boundedly_at_low_speed_and_grows_at_high_speed():
    sys = _loop(0.0)  # k_d = 0, b = 0: not stable without friction
    slow = tracking.ramp_response(sys, 0.05 * sys.f0)
    assert slow.state == tracking.STICK_SLIP and not slow.smooth
    # bounded: a run four times as long has the same largest lag in its window as the default one
    longer = tracking.ramp_response(sys, 0.05 * sys.f0, n_samples=4 * slow.n_samples)
    assert longer.state == tracking.STICK_SLIP
    assert longer.max_error <= 1.01 * slow.max_error and slow.max_error < 10.0 * sys.f0_static
    # the oracle over the same horizon: its lag stays within the same bound
    run = oracle.simulate(sys, 0.0, 0.0, n_samples=slow.n_samples, reference=fs.Ramp(0.0, 0.05 * sys.f0))
    lag = 0.05 * sys.f0 * np.arange(len(run.x)) - run.x
    assert np.max(np.abs(lag)) <= 1.01 * max(slow.max_error, np.max(np.abs(lag[: len(lag) // 2])))
    fast = tracking.ramp_response(sys, 20.0 * sys.f0)
    assert fast.state == tracking.DIVERGED_RAMP
    # the oracle grows past 1e3 times the scale as well
    scale = max(sys.f0, 20.0 * sys.f0 / sys.omega_loop)
    escaped = oracle.simulate(
        sys, 0.0, 0.0, n_samples=fast.n_samples, reference=fs.Ramp(0.0, 20.0 * sys.f0), escape=1e3 * scale
    )
    assert escaped.outcome == "diverge"
    found = tracking.critical_velocity(sys)
    assert found.above in (tracking.GROWING, tracking.DIVERGED_RAMP) and not found.smooth_above
    assert 0.05 < found.value / sys.f0 < 20.0


@pytest.mark.parametrize(("compensation", "b"), [(0.0, 0.0), (0.004, 0.0), (0.004, 0.05)])
def test_smooth_tracking_error(compensation, b):
    sys = _loop(0.5, b=b, compensation=compensation)
    velocity = 2.0 * sys.f0
    response = tracking.ramp_response(sys, velocity, n_samples=3000)
    assert response.smooth and response.state == tracking.SMOOTH and response.n_zeros == 0
    # the fixed point of sliding at V: k_p e + f_hat_C = f_C + b V (written here, not from fricsym.formulas)
    expected = (sys.f_C - compensation + b * velocity) / sys.k_p
    assert response.tracking_error == pytest.approx(expected, rel=1e-9, abs=1e-12 * sys.f0)
    run = oracle.simulate(sys, 0.0, 0.0, n_samples=3000, reference=fs.Ramp(0.0, velocity))
    assert response.tracking_error == pytest.approx(velocity * 3000 - run.x[-1], rel=1e-9)


def test_compensation_lowers_the_critical_velocity_of_a_coulomb_loop_from_zero():
    # with f_S = f_C the loop slides at every speed; compensation lowers the sliding friction
    # below the break-away force: the loop then stick-slips at low speed
    sys = _loop(0.2, ratio=1.0, compensation=0.005)
    found = tracking.critical_velocity(sys)
    assert found.value > 0.0 and found.smooth_above


def test_largest_safe_compensation_against_the_oracle():
    sys = _loop(0.0, ratio=1.0)  # the plain P loop: its safe region shrinks with compensation
    found = tracking.largest_safe_compensation(sys, rtol=1e-3)
    assert found.reached and found.value == found.low < found.high < 2.0 * sys.f_C
    assert found.high - found.low <= 1e-3 * found.high
    crit = fs.analysis.critical_initial_position(sys, rtol=1e-3)
    assert found.step == pytest.approx(0.5 * crit)
    band = sys.f_C / sys.k_p
    starts = np.linspace(band * (1.0 + 1e-9), found.step, 16)  # the stop boundary's scan
    horizon = tracking.settling_horizon(sys, found.step)

    def stops(c):
        loop = sys.with_(compensation=c)
        return [
            oracle.simulate(loop, float(x0), 0.0, n_samples=horizon, escape=1e3 * found.step).stop_index is not None
            for x0 in starts
        ]

    assert all(stops(found.low))
    assert not all(stops(found.high))


def test_largest_safe_compensation_not_reached_and_bad_step():
    sys = _loop(0.5, ratio=1.0)  # a stable PD loop
    found = tracking.largest_safe_compensation(sys, step=0.05, c_max=0.2 * sys.f_C, n_scan=3)
    assert not found.reached and found.high == math.inf and found.value == found.low == pytest.approx(0.2 * sys.f_C)
    with pytest.raises(ValueError, match="step"):
        tracking.largest_safe_compensation(sys, step=0.5 * sys.f0)
    unstable = _loop(0.0, ratio=1.0)
    with pytest.raises(ValueError, match="does not settle even without compensation"):
        tracking.largest_safe_compensation(unstable, step=10.0 * fs.analysis.critical_initial_position(unstable))


@pytest.mark.parametrize(
    ("call", "kind", "name"),
    [
        (lambda: tracking.ramp_response(_loop(0.2), 0.0), ValueError, "velocity"),
        (lambda: tracking.ramp_response(_loop(0.2), -1.0), ValueError, "velocity"),
        (lambda: tracking.ramp_response(_loop(0.2), math.nan), ValueError, "velocity"),
        (lambda: tracking.ramp_response(_loop(0.2), "1"), TypeError, "velocity"),
        (lambda: tracking.ramp_response(_loop(0.2), 1.0, window=0.0), ValueError, "window"),
        (lambda: tracking.ramp_response(_loop(0.2), 1.0, n_cycles=1), ValueError, "n_cycles"),
        (lambda: tracking.ramp_response("sys", 1.0), TypeError, "sys"),
        (lambda: tracking.critical_velocity(_loop(0.2), rtol=0.5), ValueError, "rtol"),
        (lambda: tracking.critical_velocity(_loop(0.2), v_low=1.0, v_high=0.5), ValueError, "v_high"),
        (lambda: tracking.critical_velocity(_loop(0.2), v_low=-1.0), ValueError, "v_low"),
        (lambda: tracking.critical_velocity(_loop(0.2, psi=0.0, ratio=1.0)), ValueError, "f_C"),
        (lambda: tracking.stick_slip_cycle(_loop(0.2), 1.0, min_cycles=0), ValueError, "min_cycles"),
        (lambda: tracking.largest_safe_compensation(_loop(0.2), c_max=-1.0), ValueError, "c_max"),
        (lambda: tracking.largest_safe_compensation(_loop(0.2), engine="x"), ValueError, "engine"),
    ],
)
def test_bad_input_names_the_argument(call, kind, name):
    with pytest.raises(kind, match=name):
        call()
