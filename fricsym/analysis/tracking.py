"""Following a ramp: smooth sliding or stick-slip, the critical velocity, the stick-slip cycle, safe compensation.

A loop that follows the ramp r(t) = start + V t (``fs.Ramp``) from rest either **slides
smoothly** (after a transient the velocity stays positive and the error e = r - x settles) or
**stick-slips**: the body sticks, the held force k_p e + k_d V rises at k_p V per second until
it breaks the stiction f_S, the body overshoots and sticks again. Everything here is decided
on one exact run of ``fs.simulate`` (its exact velocity zeros, ``reversal_times`` and
``reversal_sticks``, not the samples): ``simulate_batch`` keeps only the final states, and
a stick phase may begin and end between two samples, so each candidate is one ``simulate``.

The run (:func:`ramp_response`): the body at rest at the reference's start, x0 = start,
v0 = 0 (the held sample the same), ``reference=fs.Ramp(start, V)``, V > 0 (the loop is
symmetric: -V behaves as V), for a horizon of ``n_cycles`` times the longest stick-slip
cycle the loop can have at that speed,

    n_cycle = ceil(2 f_S/(k_p V t_s)) + ceil(2 pi/(omega_loop t_s)) samples

(while it sticks the held force rises by k_p V t_s per sample, so a stick phase lasts at most
2 f_S/(k_p V) seconds; a slip lasts about one loop period 2 pi/omega_loop), clipped to
[``MIN_HORIZON``, ``MAX_HORIZON``]. Its **steady state** is the window t >= (1 - window)
t_end (default the second half). The verdict (``state``), in this order:

* ``"diverged"`` — the error passed the divergence bound of ``simulate`` (1e3 times the
  start's scale max(f0, V/omega_loop)): the motion grows;
* ``"stick-slip"`` — a stick phase begins in the window (a velocity zero at which the held
  force cannot move the body, ``reversal_sticks``), and the run did not diverge;
* ``"reversing"`` — velocity zeros in the window, none of them a stick: the motion
  reverses without sticking (an oscillation about the ramp larger than V);
* ``"growing"`` — no velocity zero in the window, but the sampled error's deviation from its
  last value is larger in the later half of the window than in the earlier half (beyond
  1e-9 of the error's scale): it has not settled, it grows;
* ``"smooth"`` — none of these: the body slides with v > 0 throughout the window and the
  error settles.

A loop that is not stable without friction (spectral radius of the frictionless loop >= 1,
e.g. the P-only loop k_d = 0, b = 0) cannot slide smoothly: friction opposes one direction
of motion only and adds no damping to it. At low speed such a loop stick-slips *boundedly*
(every stick phase restarts the motion from rest, so the growth never accumulates); above
its critical velocity the sliding motion grows (``"growing"``/``"diverged"``): for p = 0.3,
f_S = 2 f_C, k_d = 0 it stick-slips with a bounded error at V = 0.05 f0/t_s and diverges at
20 f0/t_s (tests/test_tracking_analysis.py).

:func:`critical_velocity` is the boundary V_c between stick-slip (below) and no stick-slip
(above) found by the package's one bracket search (a geometric scan of speeds, then
bisection of the first bracket, ``fricsym.analysis.search``); :func:`stick_slip_cycle`
measures the cycle below it; :func:`largest_safe_compensation` is the largest friction
compensation with which a regulation step still settles.

numpy only (no sympy, no formulas).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from .. import _validation as V
from ..simulation.system import check_system as check_system_type
from .search import narrow_bracket

if TYPE_CHECKING:
    from ..results import Trajectory
    from ..simulation.system import SampledOscillator

__all__ = [
    "SMOOTH",
    "STICK_SLIP",
    "REVERSING",
    "GROWING",
    "DIVERGED_RAMP",
    "TRACKING_STATES",
    "MIN_HORIZON",
    "MAX_HORIZON",
    "SETTLED",
    "REFINE_SPEEDS",
    "RampResponse",
    "CriticalVelocity",
    "StickSlipCycle",
    "SafeCompensation",
    "ramp_response",
    "ramp_horizon",
    "critical_velocity",
    "stick_slip_cycle",
    "largest_safe_compensation",
    "settling_horizon",
]

SMOOTH, STICK_SLIP, REVERSING, GROWING, DIVERGED_RAMP = "smooth", "stick-slip", "reversing", "growing", "diverged"
#: every verdict of :func:`ramp_response` (module docstring)
TRACKING_STATES = (SMOOTH, STICK_SLIP, REVERSING, GROWING, DIVERGED_RAMP)

#: ramp runs: at least and at most this many sampling periods
MIN_HORIZON, MAX_HORIZON = 1_000, 2_000_000
#: the error's deviation below this fraction of its scale is round-off, not growth
ROUND_OFF = 1e-9
#: a smooth run of the default horizon is doubled until its error moves by at most this fraction per period
SETTLED = 1e-13
#: speeds scanned inside the coarse scan's first bracket for its top stick-slipping speed (a spacing of
#: 3.16**(1/33) - 1 = 3.5 % at two scan speeds per decade)
REFINE_SPEEDS = 32
#: settling runs of a regulation step: this many sampling periods at least, and at most
MIN_SETTLING_HORIZON, MAX_SETTLING_HORIZON = 1_000, 200_000


@dataclass(frozen=True)
class RampResponse:
    """How one loop follows the ramp V from rest (:func:`ramp_response`; module docstring).

    Attributes
    ----------
    velocity : float
        The ramp's speed V [m/s (rad/s)].
    state : str
        The verdict: ``"smooth"``, ``"stick-slip"``, ``"reversing"``, ``"growing"`` or
        ``"diverged"`` (``TRACKING_STATES``).
    smooth : bool
        ``state == "smooth"``.
    tracking_error : float
        r(t_N) - x_N at the last sample [m (rad)]: with ``"smooth"`` the steady tracking error
        (exact to the transient left after the horizon, see ``error_change``); with k = 0 and
        PD control it is (f_C - f_hat_C + b V)/k_p, with integral action it tends to 0 (the
        derived e_ss is that of ``fricsym.formulas``); with a physical spring k > 0 it keeps
        growing with x. NaN where the run overflowed.
    error_change : float
        |e_N - e_{N-1}| [m (rad)]: how far the sampled error still moves at the end.
    max_error : float
        max |r(t_j) - x_j| over the samples of the window [m (rad)] (the stick-slip's largest lag).
    n_sticks, n_zeros : int
        Stick phases and velocity zeros in the window.
    n_samples : int
        The run's horizon [samples].
    """

    velocity: float
    state: str
    smooth: bool
    tracking_error: float
    error_change: float
    max_error: float
    n_sticks: int
    n_zeros: int
    n_samples: int


@dataclass(frozen=True)
class CriticalVelocity:
    """The boundary between stick-slip and no stick-slip of a loop following a ramp from rest.

    Attributes
    ----------
    value : float
        V_c [m/s (rad/s)]: the midpoint of the bracket, within rtol of it. ``math.inf``
        ("not reached") when every scanned speed up to ``v_high`` stick-slips; ``0.0`` when
        none from ``v_low`` on does (no stick-slip found, e.g. Coulomb friction f_S = f_C).
    low : float
        The largest speed found to stick-slip [m/s]; 0.0 when none did.
    high : float
        The smallest speed found not to stick-slip [m/s]; ``math.inf`` when none did.
    rtol : float
        The resolution: high - low <= rtol high for a bracket found inside the scan.
    above : str
        The verdict of :func:`ramp_response` at ``high`` (``"smooth"``, or for a loop
        unstable without friction ``"growing"``/``"diverged"``/``"reversing"``: above V_c it
        does not stick, but it does not slide smoothly either); ``""`` when not reached.
    smooth_above : bool
        ``above == "smooth"``: above V_c the ramp is followed smoothly.
    n_runs : int
        Exact runs made (scan and bisection).
    """

    value: float
    low: float
    high: float
    rtol: float
    above: str
    smooth_above: bool
    n_runs: int


@dataclass(frozen=True)
class StickSlipCycle:
    """The stick-slip cycle of a loop following a ramp, from the exact velocity zeros (:func:`stick_slip_cycle`).

    Attributes
    ----------
    stick_slip : bool
        The run stick-slips (``state == "stick-slip"``) with at least ``min_cycles`` cycles
        in the window.
    period : float
        Mean time between consecutive stick phases in the window, T [s]; ``math.inf`` without a cycle.
    frequency : float
        1/T [Hz]; 0.0 without a cycle.
    amplitude : float
        Half the mean distance slid per cycle, (x_{k+1} - x_k)/2 over consecutive stick
        positions x_k [m (rad)] (the half step of the position's staircase; the body advances
        2 amplitude = V T per cycle on average); 0.0 without a cycle.
    stick_error : float
        Mean lag r(t_k) - x_k at which the body sticks [m (rad)]; NaN without a cycle.
    period_spread, amplitude_spread : float
        Standard deviations of the single cycles' periods [s] and half slips [m] (a sampled
        cycle need not repeat exactly); 0.0 without a cycle.
    n_cycles : int
        Cycles measured (0 without a cycle).
    state : str
        The :func:`ramp_response` verdict of the run, or ``"too_short"`` when it stick-slips
        with fewer than ``min_cycles`` cycles in the window.
    """

    stick_slip: bool
    period: float
    frequency: float
    amplitude: float
    stick_error: float
    period_spread: float
    amplitude_spread: float
    n_cycles: int
    state: str


@dataclass(frozen=True)
class SafeCompensation:
    """The largest friction compensation with which a regulation step still settles (:func:`largest_safe_compensation`).

    Attributes
    ----------
    value : float
        The largest compensation f_hat_C found safe [N (N m)] (the bracket's low end: safe
        by construction); ``c_max`` when every scanned compensation is safe.
    low, high : float
        The largest safe and the smallest unsafe compensation found [N]; ``high`` is
        ``math.inf`` ("not reached") when no scanned compensation is unsafe.
    rtol : float
        The resolution: high - low <= rtol high for a bracket found inside the scan.
    step : float
        The regulation step that must settle [m (rad)].
    reached : bool
        An unsafe compensation was found (``high`` finite).
    """

    value: float
    low: float
    high: float
    rtol: float
    step: float
    reached: bool


def _static(sys: SampledOscillator) -> float:
    """f_S [N] (set to f_C by the system when not given)."""
    return sys.f_C if sys.f_S is None else sys.f_S


def _velocity(sys: SampledOscillator, velocity: float) -> float:
    value = V.check_scalar("velocity", velocity, V.check_positive)
    if value * sys.t_s == 0.0 or not math.isfinite(value * sys.t_s):
        raise ValueError(f"velocity must be > 0 and finite in units of the sampling, got {velocity!r}")
    return value


def ramp_horizon(sys: SampledOscillator, velocity: float, n_cycles: int) -> int:
    """Samples of a ramp run: ``n_cycles`` times the longest stick-slip cycle at V (module docstring).

    ceil(2 f_S/(k_p V t_s)) + ceil(2 pi/(omega_loop t_s)) samples per cycle, times n_cycles,
    within [MIN_HORIZON, MAX_HORIZON].
    """
    stick = 2.0 * _static(sys) / (sys.k_p * velocity * sys.t_s)
    slip = 2.0 * math.pi / (sys.omega_loop * sys.t_s)
    n = n_cycles * (math.ceil(min(stick, float(MAX_HORIZON))) + math.ceil(slip))
    return int(min(MAX_HORIZON, max(MIN_HORIZON, n)))


def _run(sys: SampledOscillator, velocity: float, start: float, n_samples: int | None, n_cycles: int) -> Trajectory:
    from ..simulation import Ramp, simulate

    horizon = ramp_horizon(sys, velocity, n_cycles) if n_samples is None else n_samples
    return simulate(sys, start, 0.0, n_samples=horizon, reference=Ramp(start, velocity))


def _verdict(run: Trajectory, velocity: float, start: float, window: float) -> RampResponse:
    """The verdict of one ramp run (module docstring)."""
    sys = run.system
    t_begin = (1.0 - window) * run.t_end
    in_window = run.reversal_times >= t_begin
    n_zeros = int(np.count_nonzero(in_window))
    n_sticks = int(np.count_nonzero(in_window & run.reversal_sticks))
    error = start + velocity * run.t - run.x
    samples = error[run.t >= t_begin]
    with np.errstate(invalid="ignore"):
        max_error = float(np.max(np.abs(samples))) if samples.size else math.nan
    last = float(error[-1])
    change = float(abs(error[-1] - error[-2])) if error.size > 1 else 0.0
    if run.diverged:
        state = DIVERGED_RAMP
    elif n_sticks:
        state = STICK_SLIP
    elif n_zeros:
        state = REVERSING
    else:
        deviation = np.abs(samples - last)
        half = samples.size // 2
        scale = max(max_error, sys.f0, velocity * sys.t_s)
        early = float(np.max(deviation[:half], initial=0.0))
        late = float(np.max(deviation[half:-1], initial=0.0))
        state = GROWING if late > early + ROUND_OFF * scale else SMOOTH
    return RampResponse(velocity, state, state == SMOOTH, last, change, max_error, n_sticks, n_zeros, run.n_samples)


def _checked(
    sys: SampledOscillator, velocity: float, start: float, n_samples: int | None, n_cycles: int, window: float
) -> tuple[float, float, int | None, int, float]:
    check_system_type(sys)
    velocity = _velocity(sys, velocity)
    start = V.check_scalar("start", start)
    if n_samples is not None:
        n_samples = V.check_int("n_samples", n_samples, low=2)
    n_cycles = V.check_int("n_cycles", n_cycles, low=2)
    window = V.check_scalar("window", window, lambda n, v: V.check_closed_interval(n, v, 1e-3, 1.0))
    return velocity, start, n_samples, n_cycles, window


def ramp_response(
    sys: SampledOscillator,
    velocity: float,
    *,
    start: float = 0.0,
    n_samples: int | None = None,
    n_cycles: int = 10,
    window: float = 0.5,
) -> RampResponse:
    """How ``sys`` follows the ramp r(t) = start + velocity t from rest: smooth, stick-slip, or growth.

    One exact run of ``fs.simulate`` from x0 = start, v0 = 0 with ``reference=fs.Ramp(start,
    velocity)``, decided on its steady window (the module docstring defines the horizon and
    the verdicts). Any loop (PD, PID, delay, latency, quantiser, compensation, either velocity
    estimate).

    Parameters
    ----------
    sys : SampledOscillator
        The loop.
    velocity : float
        The ramp's speed V [m/s (rad/s)], 0 < V < inf.
    start : float, optional
        r(0) = x0 [m (rad)], finite (default 0).
    n_samples : int, optional
        The horizon [samples], >= 2; default :func:`ramp_horizon` (``n_cycles`` cycles), and
        where that run is smooth, doubled (up to ``MAX_HORIZON``) until its error moves by at
        most ``SETTLED`` (1e-13) of max(|e|, f0) in the last period: ``tracking_error`` is
        then the steady error to about that accuracy (for a geometric decay not too slow).
    n_cycles : int, optional
        Longest stick-slip cycles the default horizon holds, >= 2 (default 10).
    window : float, optional
        Fraction of the run at its end taken as the steady state, 1e-3 <= window <= 1.

    Returns
    -------
    RampResponse
    """
    velocity, start, n_samples, n_cycles, window = _checked(sys, velocity, start, n_samples, n_cycles, window)
    response = _verdict(_run(sys, velocity, start, n_samples, n_cycles), velocity, start, window)
    horizon = response.n_samples
    # a smooth run's error converges geometrically: lengthen the default run until it has settled
    while n_samples is None and response.smooth and horizon < MAX_HORIZON and not _settled(sys, response):
        horizon = min(2 * horizon, MAX_HORIZON)
        response = _verdict(_run(sys, velocity, start, horizon, n_cycles), velocity, start, window)
    return response


def _settled(sys: SampledOscillator, response: RampResponse) -> bool:
    """The sampled error moves by at most SETTLED of its scale max(|e|, f0) in the last period."""
    return response.error_change <= SETTLED * max(abs(response.tracking_error), sys.f0)


def critical_velocity(
    sys: SampledOscillator,
    *,
    rtol: float = 1e-3,
    v_low: float | None = None,
    v_high: float | None = None,
    n_scan: int = 13,
    n_cycles: int = 10,
    window: float = 0.5,
) -> CriticalVelocity:
    """The critical velocity V_c of a loop following a ramp from rest: stick-slip below, none above.

    Each speed V is decided by :func:`ramp_response` (one exact run from rest at the ramp's
    start 0; "stick-slip": a stick phase begins in the steady window, the module docstring):
    a scan of ``n_scan`` speeds log-spaced in [v_low, v_high] finds the first bracket (the
    last speed that stick-slips below the first that does not); ``REFINE_SPEEDS`` speeds
    log-spaced inside it find its top stick-slipping speed, and the package's bracket search
    (``fricsym.analysis.search.narrow_bracket``, bisection) narrows the step above it until
    high - low <= rtol high. The refinement matters: near V_c the stick-slip speeds of a lightly
    damped sampled loop can form islands (the disk with k_d = 0.05 J/t_s, f_S = 2 f_C
    stick-slips up to 1.32 rad/s, slides at 1.33-1.35 and stick-slips again at 1.36-1.42 rad/s;
    tests/test_tracking_analysis.py), and the first change of the verdict is not the boundary
    above which the loop slides. Like every scan it assumes that no island lies above the
    result closer than the refined spacing, nor above the first bracket of the coarse scan.

    This is the boundary of *persistent* stick-slip. The derived
    ``fricsym.formulas.critical_velocity_sampled`` is the largest speed at which the body
    sticks again at least once after the break-away; between the two it sticks in the
    transient and then slides, so the formula bounds this value from above (the disk with
    k_d = 0.05-0.2 J/t_s, f_S = 2 f_C: by 0.3-3.4 % at 10 ms, 0.5 % at most at 1 ms;
    notebook 10).

    With stiction f_S > f_C a stable PD loop stick-slips below V_c and slides smoothly above
    (``above == "smooth"``; p = 0.3, f_S = 2 f_C: V_c = 0.545 f0/t_s at d = 0.2 and
    0.113 f0/t_s at d = 0.5, f0 = f_C/k_p). Without stiction (f_S = f_C) the break-away
    does not overshoot and the loop typically slides at every speed: the result is then
    ``value`` 0.0 ("no stick-slip from v_low on"). A loop unstable without friction (the P-only
    loop) stick-slips boundedly below V_c and grows above (``above`` ``"growing"`` or
    ``"diverged"``, ``smooth_above`` False): no speed is followed smoothly.

    Parameters
    ----------
    sys : SampledOscillator
        The loop, f_C > 0 (any variant: stiction, integral action, delay, latency, quantiser,
        compensation, either velocity estimate).
    rtol : float, optional
        Relative width of the final bracket, 1e-12 <= rtol < 0.1 (default 1e-3).
    v_low, v_high : float, optional
        The scanned speeds [m/s (rad/s)], 0 < v_low < v_high < inf; default 1e-3 and 1e3
        times f0/t_s.
    n_scan : int, optional
        Speeds of the scan, >= 2 (default 13: two per decade).
    n_cycles, window : optional
        The horizon and the steady window of each run, as in :func:`ramp_response`.

    Returns
    -------
    CriticalVelocity
    """
    check_system_type(sys)
    if not sys.f_C > 0.0:
        raise ValueError(f"sys.f_C must be > 0 for stick-slip (valid range: 0 < f_C < inf), got {sys.f_C!r}")
    rtol = V.check_rtol(rtol)
    unit = sys.f0 / sys.t_s
    lo = 1e-3 * unit if v_low is None else V.check_scalar("v_low", v_low, V.check_positive)
    hi = 1e3 * unit if v_high is None else V.check_scalar("v_high", v_high, V.check_positive)
    if not hi > lo:
        raise ValueError(f"v_high must be > v_low = {lo!r}, got {hi!r}")
    n_scan = V.check_int("n_scan", n_scan, low=2)
    _checked(sys, lo, 0.0, None, n_cycles, window)
    verdicts: dict[float, str] = {}

    def state(speed: float) -> str:
        if speed not in verdicts:
            run = _run(sys, speed, 0.0, None, n_cycles)  # the decision: one run of the default horizon
            verdicts[speed] = _verdict(run, speed, 0.0, window).state
        return verdicts[speed]

    def no_stick_slip(speeds: np.ndarray) -> np.ndarray:
        return np.array([state(float(speed)) != STICK_SLIP for speed in speeds])

    speeds = np.geomspace(lo, hi, n_scan)
    # the scan, lowest first: it stops at the first speed that does not stick-slip
    i = next((i for i, speed in enumerate(speeds) if state(float(speed)) != STICK_SLIP), None)
    if i is None:
        return CriticalVelocity(math.inf, float(hi), math.inf, rtol, "", False, len(verdicts))
    if i == 0:
        return CriticalVelocity(0.0, 0.0, float(lo), rtol, state(float(lo)), state(float(lo)) == SMOOTH, len(verdicts))
    # near V_c the stick-slip speeds of a lightly damped sampled loop can form islands (the
    # sample phase at break-away decides whether the first overshoot sticks): the refining scan
    # takes the top one, so that no refined speed above the result stick-slips
    refined = np.geomspace(float(speeds[i - 1]), float(speeds[i]), REFINE_SPEEDS + 2)
    top = max(k for k, speed in enumerate(refined[:-1]) if state(float(speed)) == STICK_SLIP)
    bracket = narrow_bracket(no_stick_slip, float(refined[top]), float(refined[top + 1]), rtol=rtol)
    above = state(bracket.high)
    return CriticalVelocity(bracket.midpoint, bracket.low, bracket.high, rtol, above, above == SMOOTH, len(verdicts))


def stick_slip_cycle(
    sys: SampledOscillator,
    velocity: float,
    *,
    start: float = 0.0,
    n_samples: int | None = None,
    n_cycles: int = 20,
    window: float = 0.5,
    min_cycles: int = 3,
) -> StickSlipCycle:
    """Period and amplitude of the stick-slip cycle of ``sys`` following the ramp ``velocity`` from rest.

    From the exact run of :func:`ramp_response` (same arguments): the stick phases that begin
    in the steady window (velocity zeros with ``reversal_sticks``, at their exact instants
    t_k and positions x_k) bound the cycles; the period is the mean of t_{k+1} - t_k, the
    amplitude half the mean of x_{k+1} - x_k, the stick error the mean of r(t_k) - x_k
    (:class:`StickSlipCycle`). Where the run does not stick-slip (or holds fewer than
    ``min_cycles`` cycles in the window) the "no cycle" values are returned and ``state``
    says why.

    Parameters
    ----------
    sys : SampledOscillator
    velocity : float
        The ramp's speed V [m/s (rad/s)], 0 < V < inf.
    start, n_samples, window
        As in :func:`ramp_response`.
    n_cycles : int, optional
        Longest cycles the default horizon holds, >= 2 (default 20: about 10 in the window).
    min_cycles : int, optional
        Cycles the window must hold, >= 1.

    Returns
    -------
    StickSlipCycle
    """
    velocity, start, n_samples, n_cycles, window = _checked(sys, velocity, start, n_samples, n_cycles, window)
    min_cycles = V.check_int("min_cycles", min_cycles, low=1)
    run = _run(sys, velocity, start, n_samples, n_cycles)
    verdict = _verdict(run, velocity, start, window)
    sticks = run.reversal_sticks & (run.reversal_times >= (1.0 - window) * run.t_end)
    times, positions = run.reversal_times[sticks], run.reversal_positions[sticks]
    n = times.size - 1
    if verdict.state != STICK_SLIP or n < min_cycles:
        state = verdict.state if verdict.state != STICK_SLIP else "too_short"
        return StickSlipCycle(False, math.inf, 0.0, 0.0, math.nan, 0.0, 0.0, 0, state)
    periods, halves = np.diff(times), 0.5 * np.diff(positions)
    period = float((times[-1] - times[0]) / n)
    amplitude = float(0.5 * (positions[-1] - positions[0]) / n)
    lag = float(np.mean(start + velocity * times - positions))
    return StickSlipCycle(
        True, period, 1.0 / period, amplitude, lag, float(np.std(periods)), float(np.std(halves)), int(n), STICK_SLIP
    )


def settling_horizon(sys: SampledOscillator, step: float) -> int:
    """Samples for a settling run from ``step`` [m]: ~20 half cycles per f0 of step, clipped (a horizon only).

    Within [MIN_SETTLING_HORIZON, MAX_SETTLING_HORIZON] (1000, 200000); the horizon of
    ``fs.design``'s settling runs and of :func:`largest_safe_compensation`.
    """
    theta = min(math.sqrt(sys.p), math.pi / 2)  # angle per sample, roughly; a horizon needs no more
    half = math.pi / theta
    f0 = sys.f_C / (sys.k_p + sys.k) if sys.f_C > 0 else step
    n = 20.0 * half * (step / f0 + 5.0)
    return int(min(MAX_SETTLING_HORIZON, max(MIN_SETTLING_HORIZON, math.ceil(n))))


def largest_safe_compensation(
    sys: SampledOscillator,
    *,
    step: float | None = None,
    c_max: float | None = None,
    rtol: float = 1e-3,
    n_scan: int = 11,
    n_starts: int = 16,
    n_samples: int | None = None,
    engine: str = "auto",
) -> SafeCompensation:
    """The largest friction compensation f_hat_C [N (N m)] with which every regulation step up to ``step`` settles.

    **Safe** means: with ``sys.with_(compensation=f_hat_C)`` every start at rest x0 in
    (f_S/(k_p + k), step] (the static band's edge to the step; the starts inside the band
    rest at once) comes to rest for good within ``n_samples``, i.e. the loop's critical
    initial position (``fs.analysis.stop_boundary``, the exact stop boundary of the loop with
    compensation, whose escape-region search ``critical_initial_position`` covers the plain
    loop only) exceeds ``step``. Compensation shrinks the friction the motion sees to
    f_C - f_hat_C while it slides, so the safe region of a loop that grows without friction
    shrinks with it, and over-compensation (f_hat_C > f_C) pushes the motion on: the safe
    region collapses. A scan of ``n_scan`` compensations in [0, c_max] finds the first unsafe
    one and the bracket search (``fricsym.analysis.search.narrow_bracket``, bisection)
    narrows the bracket to rtol; like every scan it assumes the safe compensations form an
    interval [0, f_hat_max] where it matters.

    Parameters
    ----------
    sys : SampledOscillator
        The loop (its own ``compensation`` is replaced), f_C > 0.
    step : float, optional
        The largest regulation step that must settle [m (rad)], > f_S/(k_p + k); default
        half the critical initial position of the loop without compensation, or 10
        f_S/(k_p + k) where every step settles without it.
    c_max : float, optional
        The largest compensation scanned [N], > 0; default 2 f_C.
    rtol : float, optional
        Relative width of the final bracket, 1e-12 <= rtol < 0.1.
    n_scan : int, optional
        Compensations of the scan (0 and c_max included), >= 2.
    n_starts : int, optional
        Starts per stop-boundary scan, >= 4.
    n_samples : int, optional
        Horizon of each settling run [samples], >= 1; default :func:`settling_horizon` of the step.
    engine : {"auto", "numpy", "numba"}, optional
        As in ``simulate_batch``.

    Returns
    -------
    SafeCompensation

    Raises
    ------
    ValueError
        Naming the argument; also when ``step`` does not settle even without compensation.
    """
    from ..simulation.batch import ENGINES
    from .boundary import stop_boundary
    from .stopping import critical_initial_position

    check_system_type(sys)
    if not sys.f_C > 0.0:
        raise ValueError(f"sys.f_C must be > 0 for friction compensation (valid range: 0 < f_C < inf), got {sys.f_C!r}")
    rtol = V.check_rtol(rtol)
    n_scan = V.check_int("n_scan", n_scan, low=2)
    n_starts = V.check_int("n_starts", n_starts, low=4)
    V.check_choice("engine", engine, ENGINES)
    top = 2.0 * sys.f_C if c_max is None else V.check_scalar("c_max", c_max, V.check_positive)
    if n_samples is not None:
        n_samples = V.check_int("n_samples", n_samples, low=1)
    band = _static(sys) / (sys.k_p + sys.k)
    uncompensated = sys.with_(compensation=0.0)
    if step is None:
        plain = not uncompensated.has_variants
        crit = (
            critical_initial_position(uncompensated, rtol=1e-3)
            if plain
            else _stop_boundary_or_inf(uncompensated, band, n_starts, engine)
        )
        step = 0.5 * crit if math.isfinite(crit) and 0.5 * crit > band else 10.0 * band
    else:
        step = V.check_scalar("step", step, V.check_positive)
        if not step > band:
            raise ValueError(f"step must be > the static band f_S/(k_p + k) = {band:g}, got {step!r}")
    horizon = settling_horizon(sys, step) if n_samples is None else n_samples
    x_min = band * (1.0 + 1e-9)  # just outside the band (inside it every start rests at once)

    def unsafe(compensations: np.ndarray) -> np.ndarray:
        return np.array(
            [
                math.isfinite(
                    stop_boundary(
                        sys.with_(compensation=float(c)), x_min, step, n_samples=horizon, n_scan=n_starts, engine=engine
                    )
                )
                for c in compensations
            ]
        )

    scan = np.linspace(0.0, top, n_scan)
    failing = np.flatnonzero(unsafe(scan))
    if failing.size == 0:
        return SafeCompensation(float(top), float(top), math.inf, rtol, float(step), False)
    first = int(failing[0])
    if first == 0:
        raise ValueError(f"step = {step:g} does not settle even without compensation: give a smaller step")
    bracket = narrow_bracket(unsafe, float(scan[first - 1]), float(scan[first]), rtol=rtol)
    return SafeCompensation(bracket.low, bracket.low, bracket.high, rtol, float(step), True)


def _stop_boundary_or_inf(sys: SampledOscillator, band: float, n_starts: int, engine: str) -> float:
    """The stop boundary of a loop with variants in (band, 4 x the plain loop's boundary]; inf where that is inf."""
    from ..simulation import SampledOscillator
    from .boundary import stop_boundary
    from .stopping import critical_initial_position

    plain = SampledOscillator(sys.m, sys.f_C, sys.k_p, sys.t_s, b=sys.b, k=sys.k, k_d=sys.k_d, delay=sys.delay)
    top = 4.0 * critical_initial_position(plain, rtol=1e-3)
    if not math.isfinite(top) or top <= band:
        return math.inf
    horizon = settling_horizon(plain, top)
    return stop_boundary(sys, band * (1.0 + 1e-9), top, n_samples=horizon, rtol=1e-3, n_scan=n_starts, engine=engine)
