"""The design sweep: the answers of :func:`design` gain by gain (``fricsym.design``).

Every gain is one pure task (:func:`answer_gain` on a :class:`GainTask`, run through
``fricsym.parallel``): the boundary search for the largest step that settles, the derived
formula beside it, the frictionless loop's stability, and one exact settling run (with
integral action lengthened until its hunting cycle is decided), and with a ramp the exact ramp
run and the critical velocity (``fricsym.analysis.tracking``). The answers come back as a
:class:`GainAnswers` and :func:`design` gathers them into a :class:`DesignResult`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np

from .. import _validation as V
from ..analysis.tracking import MAX_SETTLING_HORIZON as MAX_HORIZON
from ..analysis.tracking import MIN_SETTLING_HORIZON as MIN_HORIZON
from ..analysis.tracking import settling_horizon
from .limits import error_band, gain_limits, loop_eigenvalues
from .result import DesignResult

if TYPE_CHECKING:
    from numpy.typing import ArrayLike

    from ..analysis.hunting import HuntingCycle
    from ..simulation.system import SampledOscillator

__all__ = ["design", "GainTask", "GainAnswers", "answer_gain", "MIN_HORIZON", "MAX_HORIZON", "MAX_HUNTING_HORIZON"]

#: hunting runs (integral action) are doubled from the settling horizon up to this many periods
MAX_HUNTING_HORIZON = 1_600_000


@dataclass(frozen=True)
class GainTask:
    """One gain of a design sweep: the loop at that gain and how to run it.

    Attributes
    ----------
    system : SampledOscillator
        The loop at this gain (k_p, k_d, k_i and the fixed parameters).
    step : float or None
        Step for the settling run [m (rad)]; None: half the largest step that settles.
    n_samples : int or None
        Horizon of the runs [samples]; None: ~20 half cycles per f0 of step, within
        [MIN_HORIZON, MAX_HORIZON].
    rtol : float
        Relative accuracy of the boundary search.
    largest_step : float or None
        The plain loop's critical initial position [m (rad)] when already searched (all
        gains of a sweep in one search, :func:`design`); None: searched by the task.
    pd_stable : float or None
        ``fs.formulas.pd_stable`` of the gain (1.0/0.0) when already evaluated (all gains at
        once, :func:`design`); None: evaluated by the task where it applies.
    ramp : float or None
        The ramp's speed V [m/s (rad/s)] of the tracking answers; None: no ramp run.
    """

    system: SampledOscillator
    step: float | None
    n_samples: int | None
    rtol: float
    largest_step: float | None = None
    pd_stable: float | None = None
    ramp: float | None = None


@dataclass(frozen=True)
class GainAnswers:
    """The answers for one gain: one entry of each per-gain array of :class:`DesignResult` (same names)."""

    largest_step: float
    largest_step_formula: float
    formula: str
    linear_stable: bool
    linear_stable_formula: float
    step: float
    settled: bool
    diverged: bool
    settling_time: float
    final_error: float
    hunting: bool = False
    hunting_period: float = math.inf
    hunting_frequency: float = 0.0
    hunting_amplitude: float = 0.0
    hunting_cycles: int = 0
    hunting_state: str = ""
    tracking_error: float = math.nan
    tracking_state: str = ""
    critical_velocity: float = math.nan


def design(
    m: float | None = None,
    f_C: float | None = None,
    *,
    J: float | None = None,
    tau_C: float | None = None,
    t_s: float,
    k_p: ArrayLike,
    k_d: ArrayLike = 0.0,
    f_S: float | None = None,
    tau_S: float | None = None,
    delay: int = 0,
    latency: float = 0.0,
    b: float = 0.0,
    k: float = 0.0,
    k_i: ArrayLike = 0.0,
    quantum: float = 0.0,
    ramp: float | None = None,
    compensation: float = 0.0,
    step: float | None = None,
    n_samples: int | None = None,
    rtol: float = 1e-6,
    progress: bool = False,
    workers: int = 1,
    client: Any = None,
) -> DesignResult:
    """Per-gain design answers in physical units (``fricsym.design``): safe step, settling, accuracy.

    Model: m x'' + b x' + k x + f_C sgn(x') = f_u,j on [t_j, t_j + t_s) (thesis Eqs. 2.16,
    2.21, 2.22, 2.28 with damping), f_u,j = -k_p x_{j-d} - k_d v_{j-d}.

    Parameters
    ----------
    m, f_C : float
        Mass [kg] and Coulomb friction [N] (a slide), m > 0, f_C > 0; or
    J, tau_C : float
        Inertia [kg m^2] and friction torque [N m] (a rotation: positions in rad).
    t_s : float
        Sampling time [s], > 0.
    k_p : float or array_like, 1-D
        Proportional gains [N/m (N m/rad)], each > 0; at least one.
    k_d : float or array_like, optional
        Derivative gains [N s/m], >= 0: a number for all k_p, or one per k_p.
    f_S (tau_S) : float, optional
        Static friction [N (N m)] >= f_C (needs the core's stiction; the band uses it anyway).
    delay : {0, 1}, optional
        Samples of delay (Eq. 2.21: 1).
    latency : float, optional
        Computation latency [s], 0 <= latency <= t_s (needs the core's latency).
    b, k : float, optional
        Viscous damping [N s/m] and physical stiffness [N/m] (k_t of the pendulum), >= 0.
    k_i : float or array_like, optional
        Integral gain [N/(m s) (N m/(rad s))] on I_j = t_s sum y_i, >= 0: a number for all
        k_p, or one per k_p. The PID loop is stable without friction for p/2 < d < 2 and
        p_i = k_i t_s^3/m < 2p(2d - p)/(p + 4 - 2d) (PI alone never); k_i > 0 adds the
        hunting columns.
    quantum : float, optional
        Encoder resolution [m (rad)], >= 0 (2 pi/2000 for 2000 counts/rev); widens the
        band by k_p quantum/2/(k_p + k) (loop quantisation needs the core's ``quantum``).
    ramp : float, optional
        Speed V [m/s (rad/s)] of a ramp r(t) = V t to follow, 0 < V < inf: adds per gain the
        tracking answers of one exact run from rest (``fs.analysis.ramp_response``: the
        tracking error r - x at its end, and whether it slides smoothly or stick-slips) and
        the critical velocity (``fs.analysis.critical_velocity`` at ``rtol``, at most 1e-3).
        Default None: no tracking answers (NaN and "").
    compensation : float, optional
        Friction compensation f_hat_C [N (N m)], 0 <= f_hat_C < inf, added as f_hat_C sgn(v)
        by the controller (``SampledOscillator(compensation=...)``) in every answer; 0
        (default) leaves the loop as it is. With compensation the largest step is the stop
        boundary of the variants (``fs.analysis.stop_boundary``) and no formula applies.
    step : float, optional
        Step [m (rad)] for the settling runs, > 0; default half of each gain's largest
        safe step (0.5 rad/m where every step settles).
    n_samples : int, optional
        Horizon of the settling runs [samples]; default ~20 half cycles per f0 of step,
        within [1000, 200000].
    rtol : float, optional
        Relative accuracy of the boundary search (``fs.analysis.critical_initial_position``),
        1e-12 <= rtol < 0.1; 1e-3 is three times faster where the loop grows slowly (a stiff
        pendulum, |lambda| close to 1).
    progress : bool, optional
        Show a tqdm progress bar over the gains (if tqdm is installed).
    workers, client : optional
        Spread the gains over worker processes (``workers``, -1 = every core) or a Dask cluster
        (``client``), see ``fricsym.parallel``; the result is the same whichever runs it.

    Returns
    -------
    DesignResult

    Raises
    ------
    ValueError
        Naming the argument (both or neither of m/J, non-positive or no gains, f_S < f_C, a
        k_d array of another length, ...); ``TypeError`` for a string given as a number.
    """
    from ..simulation import SampledOscillator

    mass, rotation = _pick("m", m, "J", J)
    fric, rot_f = _pick("f_C", f_C, "tau_C", tau_C)
    if rot_f != rotation:
        raise ValueError("give m with f_C (a slide) or J with tau_C (a rotation)")
    mass = V.check_scalar("J" if rotation else "m", mass, V.check_positive)
    fric = V.check_scalar("tau_C" if rotation else "f_C", fric, V.check_positive)
    static, static_by_tau = _pick("f_S", f_S, "tau_S", tau_S, required=False)
    if static is not None:
        static_name, fric_name = ("tau_S", "tau_C") if static_by_tau else ("f_S", "f_C")  # the caller's names
        static = V.check_scalar(static_name, static, V.check_positive)
        if static < fric:
            raise ValueError(f"{static_name} (static friction) must be >= {fric_name} = {fric:g}, got {static:g}")
    t_s = V.check_scalar("t_s", t_s, V.check_positive)
    gains = _gains("k_p", k_p)
    V.check_positive("k_p", gains)
    kd = _per_gain("k_d", k_d, gains)
    delay = V.check_int("delay", delay, 0, 1)
    latency = V.check_scalar("latency", latency, V.check_nonnegative)
    if latency > t_s:
        raise ValueError(f"latency must satisfy 0 <= latency <= t_s = {t_s:g} s, got {latency:g}")
    b = V.check_scalar("b", b, V.check_nonnegative)
    k = V.check_scalar("k", k, V.check_nonnegative)
    ki = _per_gain("k_i", k_i, gains)
    quantum = V.check_scalar("quantum", quantum, V.check_nonnegative)
    if ramp is not None:
        ramp = V.check_scalar("ramp", ramp, V.check_positive)
    compensation = V.check_scalar("compensation", compensation, V.check_nonnegative)
    if step is not None:
        step = V.check_scalar("step", step, V.check_positive)
    if n_samples is not None:
        n_samples = V.check_int("n_samples", n_samples, 1)
    rtol = V.check_scalar("rtol", rtol, V.check_positive)
    V.check_bool("progress", progress)
    # the newer core's parameters only when asked for: today's core works, a newer one is used
    extra: dict[str, Any] = {
        name: value
        for name, value, default in (
            ("f_S", static, None),
            ("latency", latency, 0.0),
            ("quantum", quantum, 0.0),
            ("compensation", compensation, 0.0),
        )
        if value != default
    }

    systems = [
        SampledOscillator(
            mass,
            fric,
            float(kp),
            t_s,
            b=b,
            k=k,
            k_d=float(kdd),
            delay=delay,
            **extra,
            **_integral(kii),
        )
        for kp, kdd, kii in zip(gains, kd, ki, strict=False)
    ]
    n = gains.size
    answers: list = [None] * n
    bar = None
    if progress:
        try:
            from tqdm import tqdm

            bar = tqdm(total=n, desc="gains", unit="gain")
        except ImportError:  # the bar is a convenience: the sweep runs without it
            pass

    def store(i: int, answer: object) -> None:
        answers[i] = answer
        if bar is not None:
            bar.update(1)

    from ..parallel import run_chunks

    tasks = [
        GainTask(sys, step, n_samples, rtol, largest, pd, ramp)
        for sys, largest, pd in zip(systems, _plain_boundaries(systems, rtol), _pd_stable_column(systems), strict=False)
    ]
    try:
        run_chunks(answer_gain, tasks, store, workers=workers, client=client)
    finally:
        if bar is not None:
            bar.close()

    def column(name: str, dtype: Any) -> np.ndarray:
        return np.array([getattr(answer, name) for answer in answers], dtype=dtype)

    band = np.asarray(error_band(gains, fric, f_S=static, quantum=quantum, k=k))
    formula_hunt = np.array([_hunting_formula(sys) for sys in systems]).reshape(n, 2)
    floats = {
        name: column(name, float)
        for name in (
            "largest_step",
            "largest_step_formula",
            "step",
            "settling_time",
            "final_error",
            "linear_stable_formula",
            "hunting_period",
            "hunting_frequency",
            "hunting_amplitude",
            "tracking_error",
            "critical_velocity",
        )
    }
    flags = {name: column(name, bool) for name in ("settled", "diverged", "linear_stable", "hunting")}
    return DesignResult(
        system=systems[0],
        rotation=rotation,
        k_p=gains,
        k_d=kd,
        k_i=ki,
        p=gains * t_s**2 / mass,
        d=kd * t_s / mass,
        p_i=ki * t_s**3 / mass,
        **floats,
        **flags,
        formula=column("formula", object).astype(str),
        error_band=band,
        hunting_cycles=column("hunting_cycles", np.int64),
        hunting_state=column("hunting_state", object).astype(str),
        hunting_frequency_formula=formula_hunt[:, 0],
        hunting_amplitude_formula=formula_hunt[:, 1],
        limits=gain_limits(mass, t_s, b, k, delay, extra),
        ramp=ramp,
        tracking_state=column("tracking_state", object).astype(str),
    )


def answer_gain(task: GainTask) -> GainAnswers:
    """Pure task: the answers of :func:`design` for one gain (the boundary search and one exact run)."""
    from .. import formulas
    from ..analysis import critical_initial_position, hunting_cycle, stop_boundary
    from ..analysis.hunting import TOO_SHORT
    from ..analysis.tracking import critical_velocity, ramp_response
    from ..simulation import SampledOscillator, simulate

    sys, step, n_samples, rtol = task.system, task.step, task.n_samples, task.rtol
    k_i, k, delay, t_s, has_latency = sys.k_i, sys.k, sys.delay, sys.t_s, sys.latency != 0.0
    integral_action = k_i > 0.0
    stable = False
    if not integral_action or (delay == 0 and not has_latency):  # what loop_eigenvalues covers
        stable = bool(np.max(np.abs(loop_eigenvalues(sys))) < 1.0 - 1e-12)
    if integral_action or sys.has_variants:
        plain = SampledOscillator(
            sys.m, sys.f_C, sys.k_p, t_s, b=sys.b, k=sys.k, k_d=sys.k_d, delay=1 if sys.latency > 0.5 * t_s else delay
        )
    if integral_action:
        # no run stops for good off y = 0 (the integral breaks it loose), so "settles" means
        # "does not diverge": every step with a stable frictionless loop (friction is a bounded
        # input), else the first diverging start of a scan (a lower bound, see _divergence_boundary)
        largest = math.inf
        if not stable:
            plain_crit = critical_initial_position(plain, rtol=1e-3)
            top = 4.0 * plain_crit if math.isfinite(plain_crit) else 1e3 * plain.f0
            horizon = n_samples if n_samples is not None else settling_horizon(plain, top)
            largest = _divergence_boundary(sys, 1.001 * plain.f0, top, horizon, max(rtol, 1e-6))
    elif sys.has_variants:
        # stiction, latency or a quantiser: no escape-region proof, so the boundary is the
        # first start in (f0, 4 x the plain loop's boundary] that does not stop within a
        # horizon long enough for the plain loop's growth (a lower bound, see stop_boundary)
        top = 4.0 * critical_initial_position(plain, rtol=1e-3)
        largest = math.inf
        if math.isfinite(top):
            horizon = n_samples if n_samples is not None else settling_horizon(plain, top)
            largest = stop_boundary(sys, 1.001 * plain.f0, top, n_samples=horizon, rtol=max(rtol, 1e-6))
    elif task.largest_step is not None:
        largest = task.largest_step
    else:
        largest = critical_initial_position(sys, rtol=rtol)
    formula_value, formula_name = _formula_step(sys)
    stable_formula = math.nan
    if task.pd_stable is not None:
        stable_formula = task.pd_stable
    elif k == 0.0 and not has_latency and not integral_action:
        stable_formula = float(formulas.pd_stable(sys.p, sys.d, delay=delay, delta=sys.delta))
    elif integral_action and k == 0.0 and sys.b == 0.0 and delay == 0 and not has_latency:
        # the Jury region of the sampled PID loop (fricsym.derive.ch6_integral)
        stable_formula = float(
            sys.p / 2 < sys.d < 2.0 and sys.p_i < float(formulas.pid_integral_gain_limit(sys.p, sys.d))
        )
    x0 = step if step is not None else (0.5 * largest if math.isfinite(largest) else 0.5)
    horizon = n_samples if n_samples is not None else settling_horizon(sys, x0)
    tr = simulate(sys, x0, 0.0, n_samples=horizon)
    hunt: dict[str, Any] = {}
    if integral_action:
        cycle = hunting_cycle(tr)
        if n_samples is None and cycle.state == TOO_SHORT:
            cycle = _slow_windup_cycle(sys) or cycle
        # the steady state is the run's second half: lengthen the run until it is decided
        while n_samples is None and cycle.state == TOO_SHORT and horizon < MAX_HUNTING_HORIZON:
            horizon = min(2 * horizon, MAX_HUNTING_HORIZON)
            tr = simulate(sys, x0, 0.0, n_samples=horizon)
            cycle = hunting_cycle(tr)
        hunt = dict(
            hunting=cycle.hunting,
            hunting_period=cycle.period,
            hunting_frequency=cycle.frequency,
            hunting_amplitude=cycle.amplitude,
            hunting_cycles=cycle.n_cycles,
            hunting_state=cycle.state,
        )
    settling, final = math.inf, math.nan
    if tr.stopped:
        settling = float(tr.stop_index) * t_s
        final = abs(float(tr.x[-1]))
    tracking: dict[str, Any] = {}
    if task.ramp is not None:
        response = ramp_response(sys, task.ramp)
        tracking = dict(
            tracking_error=response.tracking_error,
            tracking_state=response.state,
            critical_velocity=critical_velocity(sys, rtol=min(rtol, 1e-3)).value,
        )
    return GainAnswers(
        largest_step=largest,
        largest_step_formula=formula_value,
        formula=formula_name,
        linear_stable=stable,
        linear_stable_formula=stable_formula,
        step=x0,
        settled=bool(tr.stopped),
        diverged=bool(tr.diverged),
        settling_time=settling,
        final_error=final,
        **hunt,
        **tracking,
    )


def _plain_boundaries(systems: list[SampledOscillator], rtol: float) -> list[float | None]:
    """x0_crit [m] of every gain of the plain loop (no integral action, no variants), in one search; None elsewhere.

    The same starts and decisions as ``critical_initial_position`` gain by gain
    (``fricsym.analysis.stopping.stopping_sets_over_gains``): every batch of runs serves all gains.
    """
    from ..analysis.stopping import stopping_sets_over_gains

    plain = [i for i, sys in enumerate(systems) if sys.k_i == 0.0 and not sys.has_variants]
    out: list = [None] * len(systems)
    if plain:
        k_p = np.array([systems[i].k_p for i in plain])
        k_d = np.array([systems[i].k_d for i in plain])
        sets = stopping_sets_over_gains(systems[plain[0]], k_p, k_d, rtol=V.check_rtol(rtol))
        for i, found in zip(plain, sets, strict=False):
            out[i] = float(found.critical)
    return out


def _slow_windup_cycle(sys: SampledOscillator) -> HuntingCycle | None:
    """The quasi-static cycle (``fs.analysis.hunting.quasi_static_cycle``) where the wind-up is slow; else None.

    Where a slip lasts at most QUASI_STATIC_MAX_RATIO of a wind-up (its error is then
    about 0.13 % at most), the cycle is decided from one exact slip (under Coulomb friction
    without compensation: the creep to the target, ``"settling"``) instead of a run of
    >= 10 cycles (which there needs more than MAX_HUNTING_HORIZON samples and ends
    ``too_short``); elsewhere (or outside its validity: delay, latency, spring, quantiser)
    the run is lengthened as before.
    """
    from ..analysis.hunting import QUASI_STATIC_MAX_RATIO, SETTLING, quasi_static_cycle

    if not (_static(sys) >= sys.f_C and sys.k == 0.0 and sys.quantum == 0.0 and sys.delay == 0 and sys.latency == 0.0):
        return None
    found = quasi_static_cycle(sys)
    decided = found.cycle.hunting or found.cycle.state == SETTLING  # a cycle, or the creep of Coulomb friction
    return found.cycle if decided and found.ratio <= QUASI_STATIC_MAX_RATIO else None


def _pd_stable_column(systems: list[SampledOscillator]) -> list[float | None]:
    """``fs.formulas.pd_stable`` (1.0/0.0) of every gain where it applies (k = 0, no latency, k_i = 0), at once.

    None elsewhere.
    """
    from .. import formulas

    where = [i for i, sys in enumerate(systems) if sys.k == 0.0 and sys.latency == 0.0 and sys.k_i == 0.0]
    out: list = [None] * len(systems)
    if where:
        ref = systems[where[0]]  # delay and delta are those of the sweep
        p = np.array([systems[i].p for i in where])
        d = np.array([systems[i].d for i in where])
        for i, value in zip(
            where, np.atleast_1d(formulas.pd_stable(p, d, delay=ref.delay, delta=ref.delta)), strict=False
        ):
            out[i] = float(value)
    return out


def _hunting_formula(sys: SampledOscillator) -> tuple[float, float]:
    """(frequency [Hz], amplitude [m]) of the quasi-static hunting cycle; NaN where it does not apply."""
    from .. import formulas

    if sys.k_i == 0.0 or _static(sys) <= sys.f_C or sys.k != 0.0:
        return math.nan, math.nan
    args = (sys.p, sys.d, sys.delta)
    ratio = _static(sys) / sys.f_C
    try:
        if sys.compensation > 0.0:  # the slip against f_C - f_hat_C (the break-away still at f_S)
            psi_hat = sys.compensation * sys.t_s**2 / sys.m
            period = float(formulas.hunting_period_compensated(*args, sys.p_i, sys.psi, psi_hat, ratio)) * sys.t_s
            amplitude = float(formulas.hunting_amplitude_compensated(*args, sys.psi, psi_hat, ratio))
        else:
            period = float(formulas.hunting_period_quasi_static(*args, sys.p_i, ratio)) * sys.t_s
            amplitude = float(formulas.hunting_amplitude_quasi_static(*args, sys.psi, ratio))
    except ValueError:  # overdamped slip (zeta >= 1): no overshoot, the formula has no real value
        return math.nan, math.nan
    return 1.0 / period, amplitude


def _divergence_boundary(sys: SampledOscillator, lo: float, hi: float, horizon: int, rtol: float) -> float:
    """The smallest start at rest in [lo, hi] [m] that diverges within ``horizon`` samples.

    A scan of 32 log-spaced starts with ``simulate_batch`` (its divergence flag: 1e3 times
    the start), then bisection of the first bracket to ``rtol`` with ``simulate``
    (``fricsym.analysis.search``); ``inf`` if no scanned start diverges. Like
    ``stop_boundary``: a lower bound that tightens with the horizon.
    """
    from ..analysis.search import first_failure
    from ..simulation import simulate, simulate_batch

    def diverges(starts: np.ndarray) -> np.ndarray:
        return np.array([simulate(sys, float(x), 0.0, n_samples=horizon).diverged for x in starts])

    return first_failure(
        diverges,
        np.geomspace(lo, hi, 32),
        rtol=rtol,
        scan_fails=lambda starts: simulate_batch(sys, starts, n_samples=horizon).diverged,
    )


def _integral(k_i: float) -> dict[str, Any]:
    """The integral gain as a system keyword where it acts (k_i > 0): today's core without it otherwise."""
    return {"k_i": float(k_i)} if k_i > 0.0 else {}


def _static(sys: SampledOscillator) -> float:
    """f_S [N] (the system sets it to f_C when not given)."""
    return sys.f_C if sys.f_S is None else sys.f_S


def _pick(name_a: str, a: Any, name_b: str, b: Any, required: bool = True) -> tuple[Any, bool]:
    if a is not None and b is not None:
        raise ValueError(f"give {name_a} or {name_b}, not both")
    if a is None and b is None:
        if required:
            raise ValueError(f"{name_a} (or {name_b}) is required")
        return None, False
    return (a, False) if a is not None else (b, True)


def _gains(name: str, value: ArrayLike) -> np.ndarray:
    if isinstance(value, (str, bytes)):
        raise ValueError(f"{name} must be a real number or an array of real numbers, got the string {value!r}")
    arr = np.atleast_1d(V.as_float_array(name, value)).astype(float)
    if arr.ndim != 1:
        raise ValueError(f"{name} must be a number or a 1-D array, got shape {arr.shape}")
    if arr.size == 0:
        raise ValueError(f"{name} must hold at least one gain (a number or a non-empty 1-D array), got an empty array")
    return arr


def _per_gain(name: str, value: ArrayLike, gains: np.ndarray) -> np.ndarray:
    """A gain >= 0 given as one number for all k_p or one per k_p, as an array like ``gains``."""
    arr = _gains(name, value)
    V.check_nonnegative(name, arr)
    if arr.size == 1:
        return np.full(gains.shape, arr[0])
    if arr.shape != gains.shape:
        raise ValueError(f"{name} must be one number or one per k_p ({gains.size}), got {arr.size}")
    return arr


def _formula_step(sys: SampledOscillator) -> tuple[float, str]:
    """(value [m], name) of the derived critical position where a formula applies."""
    from .. import formulas
    from ..formulas.ch3 import STICKING_ORBIT_RANGE

    plain = sys.k == 0.0 and sys.k_d == 0.0 and sys.f_C > 0.0 and not _extras_of(sys)
    if not plain:
        return math.nan, ""
    p, psi = sys.p, sys.psi
    try:
        if sys.delay == 1:
            if sys.b == 0.0 and p < 16.0:
                return float(formulas.critical_initial_position_delayed(p, psi)), "delayed"
            return math.nan, ""
        if sys.b > 0.0:
            return float(formulas.critical_initial_position_damped(p, psi, sys.delta)), "damped"
        if p < STICKING_ORBIT_RANGE[0]:
            return float(formulas.critical_initial_position(p, psi)), "peak_map"
        if p <= STICKING_ORBIT_RANGE[1]:
            return float(formulas.critical_initial_position(p, psi, method="sticking_orbit")), "sticking_orbit"
    except ValueError:  # outside a formula's validity (e.g. real eigenvalues of W_b)
        pass
    return math.nan, ""


def _extras_of(sys: SampledOscillator) -> dict[str, Any]:
    """The parameters of a newer core that no derived formula covers, when set."""
    out = {}
    for name, default in (("latency", 0.0), ("quantum", 0.0), ("k_i", 0.0), ("compensation", 0.0)):
        if getattr(sys, name, default) != default:
            out[name] = getattr(sys, name)
    if getattr(sys, "f_S", None) not in (None, getattr(sys, "f_C", None)):
        out["f_S"] = sys.f_S
    return out
