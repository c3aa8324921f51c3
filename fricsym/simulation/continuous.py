"""Exact event-driven simulation of the continuous damped oscillator with dry friction (Ch. 4).

m ẍ + c ẋ + k x + f_C sgn(ẋ) = 0, c of either sign (c < 0: the negative damping of the
thesis' m ẍ ∓ c ẋ, upper sign), static = kinetic friction (Thesis Eq. 2.12).

Between two velocity zeros the direction s = sgn(ẋ) is fixed and the motion is a linear
vibration about the centre −s f0 (f0 = f_C/k), so each arc is evaluated in closed form
(``fricsym.derive.ch4_damped_oscillator.derive_arc``) and the next velocity zero is found
in closed form too (an angle, no root finding). At each zero the stick test |k x| <= f_C
decides between stopping for good and reversing.

* ζ = |c|/(2 m ω_n) < 1 (positive, zero or negative damping): arcs are (growing or decaying)
  sinusoids; every arc ends at a velocity zero after at most π/ω_d.
* ζ >= 1 (over- or critically damped): the arc is a sum of real exponentials, with at most
  one velocity zero. Without one, positive damping creeps onto the centre −s f0 (the edge
  of the stick band) without reaching it in finite time (``settles=True``, ``stop_time =
  inf``) and negative damping runs away (``diverged=True``).

Result vocabulary (``fricsym.results.TrajectoryProtocol``, as ``fricsym.simulation.Trajectory``):
``t``, ``x``, ``v`` are the start and the velocity zeros (the events of the motion),
``stop_index``/``diverge_index`` index them (``NOT_REACHED`` when it did not happen);
``reversal_times``, ``reversal_positions`` and ``reversal_sticks`` list every velocity zero;
a stop that never happens has ``stop_time = inf``; ``dense(t)`` is the exact motion.

:func:`simulate_continuous_reference` is an independent hybrid solution with
``scipy.integrate.solve_ivp`` (a terminal event at v = 0 per arc, stick test, restart), for
tests; :func:`discrepancy_from_reference` compares the two. :func:`peak_envelope` is the
peak sequence through the velocity zeros, and :func:`eigenvalue_matched_model` the
oscillator matched to the sampled map W (Ch. 4.3). numpy/scipy only.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import KW_ONLY, dataclass, field
from typing import Any, NamedTuple, cast

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .. import _validation as V
from ..results import NOT_REACHED, result_dataclass

__all__ = [
    "DryFrictionOscillator",
    "ContinuousTrajectory",
    "simulate_continuous",
    "simulate_continuous_reference",
    "OVERFLOW_GUARD_FACTOR",
    "discrepancy_from_reference",
    "peak_envelope",
    "EquivalentOscillator",
    "eigenvalue_matched_model",
]

OVERFLOW_GUARD_FACTOR = 1e100
"""A run also ends as ``diverged`` once a peak exceeds this times max(|x0|, |v0|/omega_n, f0),
whatever ``amplitude_limit`` is: the peaks of a negatively damped motion never overflow to inf."""


@dataclass(frozen=True)
class DryFrictionOscillator:
    """m ẍ + c ẋ + k x + f_C sgn(ẋ) = 0.

    Parameters
    ----------
    m : float
        Mass m [kg] (or second moment of inertia [kg m²]); > 0.
    k : float
        Stiffness k [N/m (N m/rad)]; > 0.
    f_C : float
        Coulomb friction force f_C [N (N m)]; >= 0.
    c : float, optional
        Viscous damping coefficient [N s/m]; any sign, c < 0 is negative damping
        (default 0; keyword only).
    """

    m: float
    k: float
    f_C: float
    _: KW_ONLY
    c: float = 0.0

    def __post_init__(self) -> None:
        for name, check in (
            ("m", V.check_positive),
            ("k", V.check_positive),
            ("f_C", V.check_nonnegative),
            ("c", V.check_finite),
        ):
            object.__setattr__(self, name, V.check_scalar(name, getattr(self, name), check))

    @classmethod
    def from_ratios(
        cls, omega_n: float, zeta: float, f0: float, *, negative_damping: bool = False, m: float = 1.0
    ) -> DryFrictionOscillator:
        """Build from ω_n [rad/s], ζ >= 0 [1], f0 = f_C/k [m]; ``negative_damping`` flips c."""
        omega_n = V.check_scalar("omega_n", omega_n, V.check_positive)
        zeta = V.check_scalar("zeta", zeta, V.check_nonnegative)
        f0 = V.check_scalar("f0", f0, V.check_nonnegative)
        negative_damping = V.check_bool("negative_damping", negative_damping)
        m = V.check_scalar("m", m, V.check_positive)
        k = m * omega_n**2
        c = 2 * m * omega_n * zeta * (-1.0 if negative_damping else 1.0)
        return cls(m=m, k=k, f_C=f0 * k, c=c)

    @property
    def omega_n(self) -> float:
        """Undamped natural angular frequency √(k/m) [rad/s]."""
        return math.sqrt(self.k / self.m)

    @property
    def zeta(self) -> float:
        """Damping ratio |c|/(2 m ω_n) [1] (its sign is in :attr:`sigma`)."""
        return abs(self.c) / (2 * self.m * self.omega_n)

    @property
    def sigma(self) -> float:
        """Growth rate −c/(2m) [1/s] (> 0 for negative damping)."""
        return -self.c / (2 * self.m)

    @property
    def f0(self) -> float:
        """Half-width of the stick band f_C/k [m]."""
        return self.f_C / self.k

    @property
    def omega_d(self) -> float:
        """Damped angular frequency ω_n √(1 − ζ²) [rad/s] (0 for ζ >= 1)."""
        return self.omega_n * math.sqrt(max(0.0, 1 - self.zeta**2))


def _arc(
    osc: DryFrictionOscillator, y0: float, v0: float, tau: float | NDArray[np.float64]
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """(y, v) after tau on an arc, y = x − centre (closed form; tau may be an array)."""
    sigma, wn2 = osc.sigma, osc.omega_n**2
    growth = np.exp(sigma * tau)
    if osc.zeta < 1:
        wd = osc.omega_d
        cos, sin_over = np.cos(wd * tau), np.sin(wd * tau) / wd
    else:
        mu = math.sqrt(max(0.0, sigma**2 - wn2))
        cos = np.cosh(mu * tau)
        sin_over = np.sinh(mu * tau) / mu if mu > 0 else np.asarray(tau, dtype=float)
    return (
        growth * (y0 * cos + (v0 - sigma * y0) * sin_over),
        growth * (v0 * cos + (sigma * v0 - wn2 * y0) * sin_over),
    )


def _next_velocity_zero(osc: DryFrictionOscillator, y0: float, v0: float) -> float:
    """First tau > 0 with v(tau) = 0 on the arc (inf if there is none)."""
    sigma, wn2 = osc.sigma, osc.omega_n**2
    if osc.zeta < 1:
        wd = osc.omega_d
        if v0 == 0.0:
            return math.pi / wd
        # v ∝ v0 cos ω_dτ + D sin ω_dτ: tan ω_dτ = −v0/D; written with atan2 of magnitudes so
        # that a tiny |v0| gives a tiny (not a rounded-off half-period) angle
        D = (sigma * v0 - wn2 * y0) / wd
        angle = math.atan2(abs(v0), abs(D))
        if (D > 0) == (v0 > 0) and D != 0.0:
            angle = math.pi - angle  # the speed grows first
        return angle / wd
    mu = math.sqrt(max(0.0, sigma**2 - wn2))
    slope = sigma * v0 - wn2 * y0  # v ∝ v0 cosh μτ + slope sinh(μτ)/μ
    if v0 == 0.0 or slope == 0.0 or (slope > 0) == (v0 > 0):
        return math.inf
    if mu == 0:
        return -v0 / slope
    ratio = -v0 * mu / slope
    return math.atanh(ratio) / mu if ratio < 1 else math.inf


@result_dataclass
class ContinuousTrajectory:
    """Result of :func:`simulate_continuous` (or of the reference integrator).

    Attributes
    ----------
    system : DryFrictionOscillator
        The simulated oscillator.
    x0, v0 : float
        Initial position [m] and velocity [m/s].
    f0 : float
        Half-width f_C/k of the stick band [m].
    peak_times, peak_positions : ndarray
        Times [s] and positions [m] of every velocity zero after t = 0 (the last one is
        the stop if ``stopped``); also available as ``reversal_times`` and
        ``reversal_positions``.
    stopped : bool
        Came to rest for good (|x| <= f0 at a velocity zero, or at t = 0).
    stop_time : float
        When it rests [s]: ``inf`` when the stop is never reached (an asymptotic settling,
        a run that diverged or was not followed that far).
    stop_position : float
        Where it rests [m] (the centre for an asymptotic settling; NaN if it neither
        stopped nor settled, as there is no such position).
    settles : bool
        Over-damped approach onto the edge of the stick band, reached only as t → inf.
    diverged : bool
        Exceeded ``amplitude_limit`` or, with negative over-damping, runs away.

    The protocol's ``t``, ``x``, ``v``, ``stop_index`` and ``diverge_index`` are properties
    over the start and the velocity zeros (see :class:`fricsym.results.TrajectoryProtocol`).
    """

    system: DryFrictionOscillator
    x0: float
    v0: float
    f0: float
    peak_times: NDArray[np.float64]
    peak_positions: NDArray[np.float64]
    stopped: bool
    stop_time: float
    stop_position: float
    settles: bool = False
    diverged: bool = False
    # the arcs: (start, end, centre, y0, v0) closed-form, (start, end, dense solution) of the reference
    _pieces: list[tuple[Any, ...]] = field(default_factory=list, repr=False)
    _evaluate: DenseEvaluator | None = field(default=None, repr=False)

    @property
    def t(self) -> np.ndarray:
        """The recorded instants [s]: the start t = 0 and every velocity zero (``peak_times``)."""
        return np.concatenate(([0.0], self.peak_times))

    @property
    def x(self) -> np.ndarray:
        """Positions [m] at ``t``: x0, then ``peak_positions``."""
        return np.concatenate(([self.x0], self.peak_positions))

    @property
    def v(self) -> np.ndarray:
        """Velocities [m/s] at ``t``: v0, then 0 at every velocity zero."""
        return np.concatenate(([self.v0], np.zeros(len(self.peak_times))))

    @property
    def stop_index(self) -> int:
        """Index of ``t`` at which the body rests for good (``stop_time``); ``NOT_REACHED`` unless ``stopped``."""
        return len(self.peak_times) if self.stopped else NOT_REACHED

    @property
    def diverge_index(self) -> int:
        """Index of ``t`` of the peak past ``amplitude_limit``, or of the start of the arc that runs
        away (negative over-damping); ``NOT_REACHED`` unless ``diverged``."""
        return len(self.peak_times) if self.diverged else NOT_REACHED

    @property
    def reversal_times(self) -> np.ndarray:
        """Every velocity zero after t = 0 [s] (as ``Trajectory.reversal_times``; = ``peak_times``)."""
        return self.peak_times

    @property
    def reversal_positions(self) -> np.ndarray:
        """Positions [m] at the velocity zeros (= ``peak_positions``)."""
        return self.peak_positions

    @property
    def reversal_sticks(self) -> np.ndarray:
        """True at the velocity zero where the body sticks for good (the last one if ``stopped``)."""
        sticks = np.zeros(len(self.peak_times), dtype=bool)
        if self.stopped and len(sticks) and self.peak_times[-1] == self.stop_time:
            sticks[-1] = True
        return sticks

    @property
    def peaks(self) -> np.ndarray:
        """Peak amplitudes |x| at the velocity zeros [m]."""
        return np.abs(self.peak_positions)

    @property
    def half_cycles(self) -> int:
        """Number of arcs travelled (the half cycles to the stop when ``stopped``)."""
        return len(self.peak_times)

    def dense(self, t: ArrayLike) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """Exact (x(t), v(t)) for t >= 0 [s] (arrays of the shape of t).

        Raises ``ValueError`` for times past the computed motion of a run that did not
        come to rest (after a stop the body stays at ``stop_position``).
        """
        times = np.asarray(V.check_nonnegative("t", t), dtype=float)
        x, v = cast(DenseEvaluator, self._evaluate)(self, times)  # both simulators set it
        if np.any(np.isnan(x)):
            end = float(self.peak_times[-1]) if len(self.peak_times) else 0.0
            raise ValueError(
                f"t must lie within the computed motion, 0 <= t <= {end:g} s (the run was "
                f"not followed further: raise t_end or max_half_cycles), got t = {float(np.max(times)):g}"
            )
        return x, v


DenseEvaluator = Callable[[ContinuousTrajectory, NDArray[np.float64]], tuple[NDArray[np.float64], NDArray[np.float64]]]
"""(x(t), v(t)) of a run at the times t: the dense output of ``ContinuousTrajectory``."""

#: the end of one arc: its velocity zero (t, x), or the result fields that say why the run ends in it
ArcEnd = tuple[float, float] | dict[str, Any]


def _dense_closed_form(osc: DryFrictionOscillator) -> DenseEvaluator:
    def evaluate(traj: ContinuousTrajectory, t: NDArray[np.float64]) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        x = np.full(t.shape, np.nan)
        v = np.full(t.shape, np.nan)
        starts = np.array([piece[0] for piece in traj._pieces] + [np.inf])
        for i, (start, end, centre, y0, v0) in enumerate(traj._pieces):
            inside = (t >= start) & (t <= end) & (t < starts[i + 1])
            if np.any(inside):
                y, vel = _arc(osc, y0, v0, t[inside] - start)
                x[inside], v[inside] = centre + y, vel
        if traj.stopped:
            rest = t >= traj.stop_time
            x[rest], v[rest] = traj.stop_position, 0.0
        return x, v

    return evaluate


def _check_run(
    osc: object, x0: float, v0: float, t_end: float, max_half_cycles: int, amplitude_limit: float
) -> tuple[float, float, float, int, float]:
    if not isinstance(osc, DryFrictionOscillator):
        raise TypeError(f"sys must be a DryFrictionOscillator, got {type(osc).__name__}")
    x0 = V.check_scalar("x0", x0)
    v0 = V.check_scalar("v0", v0)
    t_end = _positive_or_inf("t_end", t_end)
    max_half_cycles = V.check_int("max_half_cycles", max_half_cycles, 1)
    amplitude_limit = _positive_or_inf("amplitude_limit", amplitude_limit)
    # overflow guard (as fricsym.simulation.simulate): a growing motion ends as diverged
    # long before its peaks overflow to inf
    scale = max(abs(x0), abs(v0) / osc.omega_n, osc.f0)
    amplitude_limit = min(amplitude_limit, OVERFLOW_GUARD_FACTOR * scale) if scale > 0 else amplitude_limit
    return x0, v0, t_end, max_half_cycles, amplitude_limit


def _positive_or_inf(name: str, value: float) -> float:
    """A single number in (0, inf]; inf means "no limit"."""
    if isinstance(value, (str, bytes)) or np.ndim(value) != 0:
        raise ValueError(f"{name} must be a single real number in (0, inf], got {value!r}")
    try:
        number = float(value)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be a real number in (0, inf], got {value!r}") from None
    if not number > 0:  # also rejects NaN
        raise ValueError(f"{name} must be > 0 (valid range: 0 < {name} <= inf), got {value!r}")
    return number


def _direction(osc: DryFrictionOscillator, x: float, v: float) -> float | None:
    """s for the next arc, or None if the body sticks (v = 0 and |k x| <= f_C)."""
    if v != 0.0:
        return math.copysign(1.0, v)
    if osc.k * abs(x) <= osc.f_C:
        return None
    return -math.copysign(1.0, x)


def _follow_arcs(
    osc: DryFrictionOscillator,
    x0: float,
    v0: float,
    max_half_cycles: int,
    amplitude_limit: float,
    arc: Callable[[float, float, float, float], ArcEnd],
    **dense: Any,
) -> ContinuousTrajectory:
    """The motion from (x0, v0) at t = 0, arc by arc: the loop both simulators share.

    ``arc(t, x, v, s)`` follows one arc of direction s from (x, v) at time t and returns its
    velocity zero ``(t, x)``, or, where the run ends inside the arc, a dict of the result
    fields that say why (empty: not followed further). ``dense`` holds the trajectory's
    ``_pieces`` and ``_evaluate``.
    """
    t, x, v = 0.0, x0, v0
    times: list[float] = []
    positions: list[float] = []
    ending: dict[str, Any] = {"stopped": False, "stop_time": math.inf, "stop_position": math.nan}
    for _ in range(max_half_cycles + 1):
        s = _direction(osc, x, v)
        if s is None:
            ending = {"stopped": True, "stop_time": t, "stop_position": x}
            break
        if len(times) == max_half_cycles:
            break
        zero = arc(t, x, v, s)
        if isinstance(zero, dict):
            ending.update(zero)
            break
        t, x, v = *zero, 0.0
        times.append(t)
        positions.append(x)
        if abs(x) > amplitude_limit:
            ending["diverged"] = True
            break
    return ContinuousTrajectory(
        system=osc,
        x0=x0,
        v0=v0,
        f0=osc.f0,
        peak_times=np.array(times),
        peak_positions=np.array(positions),
        **ending,
        **dense,
    )


def simulate_continuous(
    sys: DryFrictionOscillator,
    x0: float,
    v0: float = 0.0,
    *,
    t_end: float = math.inf,
    max_half_cycles: int = 10_000,
    amplitude_limit: float = math.inf,
) -> ContinuousTrajectory:
    """Exact piecewise-analytical solution from (x0, v0) at t = 0.

    Parameters
    ----------
    sys : DryFrictionOscillator
    x0, v0 : float
        Initial position [m] and velocity [m/s].
    t_end : float
        Stop following the motion after this time [s] (default: until it stops).
    max_half_cycles : int
        At most this many arcs (a growing motion never stops).
    amplitude_limit : float
        Flag ``diverged`` and stop once a peak exceeds this [m], 0 < amplitude_limit <= inf;
        at most ``OVERFLOW_GUARD_FACTOR`` times the initial scale max(|x0|, |v0|/omega_n, f0).

    Returns
    -------
    ContinuousTrajectory
    """
    x0, v0, t_end, max_half_cycles, amplitude_limit = _check_run(sys, x0, v0, t_end, max_half_cycles, amplitude_limit)
    pieces: list[tuple[Any, ...]] = []

    def arc(t: float, x: float, v: float, s: float) -> ArcEnd:
        centre = -s * sys.f0
        y0 = x - centre
        tau = _next_velocity_zero(sys, y0, v)
        if math.isinf(tau):
            pieces.append((t, math.inf, centre, y0, v))
            return {"settles": True, "stop_position": centre} if sys.sigma < 0 else {"diverged": True}
        if t + tau > t_end:
            pieces.append((t, t_end, centre, y0, v))
            return {}
        pieces.append((t, t + tau, centre, y0, v))
        y, _ = _arc(sys, y0, v, tau)
        return t + tau, centre + float(y)

    return _follow_arcs(
        sys, x0, v0, max_half_cycles, amplitude_limit, arc, _pieces=pieces, _evaluate=_dense_closed_form(sys)
    )


def simulate_continuous_reference(
    sys: DryFrictionOscillator,
    x0: float,
    v0: float = 0.0,
    *,
    t_end: float = math.inf,
    max_half_cycles: int = 10_000,
    amplitude_limit: float = math.inf,
    rtol: float = 1e-12,
    atol: float = 1e-13,
    method: str = "DOP853",
) -> ContinuousTrajectory:
    """Hybrid ``solve_ivp`` solution (terminal event at v = 0 per arc, stick test, restart).

    Same arguments and result as :func:`simulate_continuous` plus the integrator's ``rtol``,
    ``atol`` and ``method``; an independent check of the closed-form simulator. An arc
    without a velocity zero (ζ >= 1) is followed until ``t_end`` (which must then be finite).
    """
    from scipy.integrate import solve_ivp

    x0, v0, t_end, max_half_cycles, amplitude_limit = _check_run(sys, x0, v0, t_end, max_half_cycles, amplitude_limit)
    m, c, k, f_C = sys.m, sys.c, sys.k, sys.f_C
    period_bound = 2 * math.pi / sys.omega_d if sys.zeta < 1 else math.inf
    solutions: list[tuple[Any, ...]] = []

    def arc(t: float, x: float, v: float, s: float) -> ArcEnd:
        def rhs(_t: float, z: NDArray[np.float64]) -> list[float]:
            return [z[1], -(c * z[1] + k * z[0] + f_C * s) / m]

        def velocity_zero(_t: float, z: NDArray[np.float64]) -> float:
            return z[1]

        # solve_ivp reads these attributes off the event function; mypy allows no function attributes
        velocity_zero.terminal = True  # type: ignore[attr-defined]
        velocity_zero.direction = -s  # type: ignore[attr-defined]
        horizon = min(t_end, t + period_bound)
        if not math.isfinite(horizon):
            raise ValueError("t_end must be finite for an arc without a velocity zero (zeta >= 1)")
        sol = solve_ivp(
            rhs, (t, horizon), [x, v], method=method, rtol=rtol, atol=atol, events=velocity_zero, dense_output=True
        )
        solutions.append((t, sol.t[-1], sol.sol))
        if sol.status != 1:  # no event before the horizon
            return {}
        return float(sol.t_events[0][0]), float(sol.y_events[0][0][0])

    def evaluate(
        traj: ContinuousTrajectory, tq: NDArray[np.float64]
    ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        xq = np.full(tq.shape, np.nan)
        vq = np.full(tq.shape, np.nan)
        for start, end, dense in solutions:
            inside = (tq >= start) & (tq <= end)
            if np.any(inside):
                z = dense(tq[inside])
                xq[inside], vq[inside] = z[0], z[1]
        if traj.stopped:
            rest = tq >= traj.stop_time
            xq[rest], vq[rest] = traj.stop_position, 0.0
        return xq, vq

    return _follow_arcs(sys, x0, v0, max_half_cycles, amplitude_limit, arc, _pieces=solutions, _evaluate=evaluate)


def discrepancy_from_reference(
    sys: DryFrictionOscillator, x0: float, v0: float = 0.0, *, max_half_cycles: int, rtol: float = 1e-12
) -> tuple[bool, dict[str, float]]:
    """How far :func:`simulate_continuous` is from :func:`simulate_continuous_reference`.

    Both run from (x0, v0) for at most ``max_half_cycles`` arcs; the reference integrates
    the ODE with ``solve_ivp`` (DOP853, ``rtol``). A run that did not stop is compared only
    up to its last computed velocity zero, on 400 instants (to 1.05 times the last zero for
    a run that stopped). Positions are relative to max(1, the largest |peak|, |x0|) [m],
    velocities to ω_n times that.

    Parameters
    ----------
    sys : DryFrictionOscillator
    x0, v0 : float
        Initial state [m], [m/s].
    max_half_cycles : int
        Arcs to follow, >= 1.
    rtol : float, optional
        The reference's relative tolerance, > 0.

    Returns
    -------
    same_events : bool
        Both have the same number of half cycles and the same stop/no-stop outcome.
    errors : dict
        ``"peak times"`` [s] and the relative ``"peak positions"``, ``"dense x"``, ``"dense v"``.
    """
    exact = simulate_continuous(sys, x0, v0, max_half_cycles=max_half_cycles)
    reference = simulate_continuous_reference(sys, x0, v0, max_half_cycles=max_half_cycles, rtol=rtol)
    same = exact.half_cycles == reference.half_cycles and exact.stopped == reference.stopped
    n = min(exact.half_cycles, reference.half_cycles)
    if n == 0:
        return same, {"peak times": math.nan, "peak positions": math.nan, "dense x": math.nan, "dense v": math.nan}
    scale = max(1.0, float(np.abs(exact.peak_positions).max(initial=abs(exact.x[0]))))
    t_last = min(exact.peak_times[n - 1], reference.peak_times[n - 1])
    grid = np.linspace(0.0, 1.05 * t_last if exact.stopped and same else t_last, 400)
    (xe, ve), (xr, vr) = exact.dense(grid), reference.dense(grid)
    return same, {
        "peak times": float(np.abs(exact.peak_times[:n] - reference.peak_times[:n]).max()),
        "peak positions": float(np.abs(exact.peak_positions[:n] - reference.peak_positions[:n]).max() / scale),
        "dense x": float(np.abs(xe - xr).max() / scale),
        "dense v": float(np.abs(ve - vr).max() / (scale * sys.omega_n)),
    }


def peak_envelope(
    n: ArrayLike, A0: float, f0: float, zeta: float, *, negative_damping: bool
) -> float | NDArray[np.float64]:
    """A_n [m]: the peak after n half cycles from the peak A0, n continuous (derived here for §4.2).

    The half-cycle map A_{n+1} = q (A_n - f0) - f0 of the damped oscillator with dry friction
    solved by ``rsolve``: ``fricsym.formulas.continuous_peak_sequence`` with q =
    ``continuous_half_cycle_growth(zeta)`` for negative damping and 1/q for positive damping,
    and its limit A0 - 2 n f0 (``continuous_peak_sequence_undamped``) for ζ = 0. At integer n
    these are the simulated peaks while the motion lasts (A_n > f0 before the stop); at
    n = ω_d t/π, the envelope Φ(t) through them (Thesis Fig. 2.4).

    Parameters
    ----------
    n : float or array_like
        Half cycles, >= 0.
    A0, f0 : float
        First peak and f_C/k [m], > 0.
    zeta : float
        Damping ratio ζ, 0 <= ζ < 1.
    negative_damping : bool
        The sign of the damping (irrelevant for ζ = 0).

    Returns
    -------
    float or ndarray
    """
    from .. import formulas as F

    zeta = V.check_scalar("zeta", zeta, lambda name, value: V.check_closed_interval(name, value, 0.0, 1.0))
    if zeta == 1.0:
        raise ValueError("zeta must be < 1 (a half cycle needs an oscillation), got 1.0")
    if zeta == 0:
        return F.continuous_peak_sequence_undamped(n, A0, f0)
    q = F.continuous_half_cycle_growth(zeta)
    return F.continuous_peak_sequence(n, q if negative_damping else 1.0 / q, A0, f0)


class EquivalentOscillator(NamedTuple):
    """The continuous oscillator matched to the eigenvalues of the sampled map W (§4.3)."""

    omega_n: float
    """Natural frequency |σ + iω_d| [rad/s]."""
    zeta: float
    """Negative damping ratio σ/ω_n [-]."""
    q: float
    """Growth of the distance to the centre per half cycle, e^{πσ/ω_d} [-]."""
    samples_per_half_cycle: float
    """π/θ with θ = arg λ = ω_d t_s: sampling periods per half cycle [-]."""


def eigenvalue_matched_model(p: float, t_s: float = 1.0) -> EquivalentOscillator:
    """The continuous model e^{(σ ± iω_d) t_s} = λ, λ the eigenvalues of W(p, t_s) (derived here for §4.3).

    Between two velocity reversals the sampled sliding oscillator (thesis Eq. 2.28) is the
    linear map W of Eq. (2.35) about a shifted centre; the continuous oscillator with
    negative damping whose flow over t_s has W's eigenvalues grows by the same factor per
    half cycle. The eigenvalues come from ``numpy.linalg.eigvals`` of ``fricsym.formulas.W``;
    ``fricsym.derive.ch4_damped_oscillator.derive_eigenvalue_model`` gives the closed form.

    Parameters
    ----------
    p : float
        Dimensionless gain k_p t_s²/m, 0 < p < 16 (complex eigenvalues).
    t_s : float, optional
        Sampling period [s], > 0.

    Returns
    -------
    EquivalentOscillator
    """
    from .. import formulas as F

    p = V.check_scalar("p", p, lambda name, value: V.check_open_interval(name, value, 0.0, 16.0))
    t_s = V.check_scalar("t_s", t_s, V.check_positive)
    eigenvalues = np.linalg.eigvals(F.W(p, t_s))
    lam = eigenvalues[np.argmax(eigenvalues.imag)]
    sigma, omega_d = math.log(abs(lam)) / t_s, float(np.angle(lam)) / t_s
    omega_n = math.hypot(sigma, omega_d)
    return EquivalentOscillator(
        omega_n, sigma / omega_n, math.exp(math.pi * sigma / omega_d), math.pi / (omega_d * t_s)
    )
