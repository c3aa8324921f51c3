"""Reference integrators of the sampled-data oscillator, independent of the exact simulator.

None of them uses the closed-form pieces of ``exact``; they share only the parameter
object and the ``Trajectory`` container.

* ``simulate_reference`` — ``scipy.integrate.solve_ivp`` (DOP853) as a mode machine:
  one smooth piece at a time, a terminal event at v = 0 (approached from the moving
  side), a stop at every sampling instant, the stick test, restart. This is how the
  thesis' Mathematica simulation (NDSolveValue with event handlers, §2.2) was built.
* ``simulate_rk4`` — fixed-step RK4 on sgn(v) with sgn(0) = 0, as in the thesis' Matlab
  runs (step t_s/100, §2.1, Fig. 2.7). Deliberately naive: it never sticks, so near the
  stop it chatters about v = 0 and creeps instead of resting.
* ``simulate_smooth`` — the same system with tanh(v/epsilon) friction, integrated
  period by period; a regularised model that cannot stick either (it creeps with the
  effective viscosity f_C/epsilon).

No sympy here.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from typing import Any, cast

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.integrate import solve_ivp

from .._validation import (
    check_choice,
    check_initial,
    check_int,
    check_nonnegative,
    check_open_interval,
    check_positive,
    check_scalar,
)
from ..core.period import DIVERGENCE_FACTOR, escaped, quantise
from ..results import NOT_REACHED, Trajectory
from .exact import divergence_bound
from .system import Ramp, SampledOscillator, check_reference, check_system

__all__ = ["simulate_reference", "simulate_rk4", "simulate_smooth"]

_SOLVE_IVP_METHODS = ("RK45", "RK23", "DOP853", "Radau", "BDF", "LSODA")

#: ``hold(t, t_end, x, v, f)``: (x, v) at t_end after the constant force f [N] acted from (x, v) at t
Hold = Callable[[float, float, float, float, float], tuple[float, float]]
#: (xs, vs, forces, integrals, stop_index, diverge_index) of ``_sample_loop``
SampleLoop = tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64], NDArray[np.float64], int, int]
#: one piece's dense output: (x(t), v(t)) at the times t
PieceEvaluator = Callable[[NDArray[np.float64]], tuple[NDArray[np.float64], NDArray[np.float64]]]


def _initial(
    sys: SampledOscillator, x0: float, v0: float, x_prev: float | None, v_prev: float | None
) -> tuple[float, float, float, float]:
    check_system(sys)
    return check_initial(sys, x0, v0, x_prev, v_prev)


def _finite(x: float, v: float) -> bool:
    return math.isfinite(x) and math.isfinite(v)


def _sample_loop(
    sys: SampledOscillator,
    x0: float,
    v0: float,
    x_held: float,
    v_held: float,
    n_samples: int,
    bound: float,
    hold: Hold,
    sticks: Callable[[float, float], bool] | None = None,
    reference: float | Ramp | None = None,
) -> SampleLoop:
    """The sampled loop shared by the reference integrators: the controller, the held forces, the checks.

    Written here from the model, not taken from the core: y_j = q(x_j) (y = x without a
    quantiser), the reference r_j = r_0 + V t_j (``reference``, a ``Ramp``; default the target
    0), e_j = r_j - y_j, I_j = I_{j-1} + t_s e_j (I = 0 before t_0), the velocity estimate
    v_hat_j (v_j, or (y_j - y_{j-1})/t_s with y_{-1} = q(x_prev)) and u_j = k_p e_j +
    k_d (V - v_hat_j) + k_i I_j + f_hat_C sgn(v_hat_j). The unit delay holds u_{j-1} on
    [t_j, t_{j+1}); a latency tau holds u_{j-1} on [t_j, t_j + tau) and u_j on
    [t_j + tau, t_{j+1}); the force before t_0 is that of (x_prev, v_prev) (v_prev its
    velocity estimate) with zero integral and r_{-1} = r(-t_s). ``hold(t, t_end, x, v, f)``
    integrates one interval under the constant force f and returns (x, v). With
    ``sticks(f, x)`` the run rests for good at sample j when v_j = 0, V = 0, every force still
    to come passes it, (k_i > 0) e_j = 0 and (difference) v_hat_j = 0. The run goes on past
    the divergence bound (``diverge_index`` flags the first sample past it); a state that would
    overflow ends it, its samples and the later ones staying NaN. Returns (xs, vs, forces,
    integrals, stop_index, diverge_index) with integrals = -I_j = t_s sum (y_i - r_i), the
    convention of ``simulate``.
    """
    k_p, k_d, k_i, quantum, tau, t_s = sys.k_p, sys.k_d, sys.k_i, sys.quantum, sys.latency, sys.t_s
    compensation, difference = sys.compensation, sys.velocity == "difference"
    ramp = check_reference(reference)
    rate = ramp.velocity

    def law(y: float, v_hat: float, integral: float, r: float) -> float:
        sgn = 1.0 if v_hat > 0.0 else (-1.0 if v_hat < 0.0 else 0.0)
        return k_p * (r - y) + k_d * (rate - v_hat) + k_i * integral + compensation * sgn

    xs, vs, forces = np.full(n_samples + 1, np.nan), np.full(n_samples + 1, np.nan), np.full(n_samples, np.nan)
    integrals = np.full(n_samples + 1, np.nan)
    x, v = x0, v0
    xs[0], vs[0] = x, v
    y_previous = quantise(x_held, quantum)
    f_previous = law(y_previous, v_held, 0.0, ramp.start + rate * -t_s)  # the force before t_0
    integral = 0.0
    stop_index = diverge_index = NOT_REACHED
    old_first = sys.delay == 1 or tau > 0.0  # the previous force acts first (unit delay, latency)
    for j in range(n_samples + 1):
        y = quantise(x, quantum)
        r = ramp.start + rate * (j * t_s)
        v_hat = (y - y_previous) / t_s if difference else v
        integral_j = integral + t_s * (r - y)
        integrals[j] = -integral_j
        f_j = law(y, v_hat, integral_j, r)
        applied = f_previous if sys.delay == 1 else f_j  # f_u of this sample, as ``simulate`` reports it
        first = f_previous if old_first else f_j  # the force that acts first
        f_rest = law(y, 0.0, integral_j, r)  # every later sample's force at rest
        if (
            sticks is not None
            and v == 0.0
            and rate == 0.0
            and (k_i == 0.0 or y == r)
            and v_hat == 0.0
            and sticks(first, x)
            and sticks(f_rest, x)
        ):
            stop_index = j
            xs[j:], vs[j:] = x, 0.0
            integrals[j:] = -integral_j + t_s * (y - r) * np.arange(n_samples + 1 - j)
            forces[j:] = f_rest
            if j < n_samples:
                forces[j] = applied
            break
        if j == n_samples:
            break
        forces[j] = applied
        t, t_next = j * t_s, (j + 1) * t_s
        if sys.delay == 1 or tau >= t_s:
            x, v = hold(t, t_next, x, v, f_previous)
        elif tau > 0.0:
            x, v = hold(t, t + tau, x, v, f_previous)
            x, v = hold(t + tau, t_next, x, v, f_j)
        else:
            x, v = hold(t, t_next, x, v, f_j)
        f_previous, integral, y_previous = f_j, integral_j, y
        if not _finite(x, v):  # would overflow: this sample and the later ones stay NaN
            diverge_index = min(diverge_index, j + 1)
            break
        xs[j + 1], vs[j + 1] = x, v
        if diverge_index == NOT_REACHED and escaped(
            x - (ramp.start + rate * ((j + 1) * t_s)), v - rate, bound, sys.omega_loop
        ):
            diverge_index = j + 1
    return xs, vs, forces, integrals, stop_index, diverge_index


def _trajectory(
    sys: SampledOscillator,
    method: str,
    loop: SampleLoop,
    reversal_times: Sequence[float],
    reversal_positions: Sequence[float],
    reversal_sticks: ArrayLike,
    dense: _PiecewiseDense | None,
) -> Trajectory:
    xs, vs, forces, integrals, stop_index, diverge_index = loop
    return Trajectory(
        system=sys,
        t=np.arange(len(xs), dtype=np.float64) * sys.t_s,
        x=xs,
        v=vs,
        control_force=forces,
        stopped=stop_index != NOT_REACHED,
        stop_index=stop_index,
        reversal_times=np.asarray(reversal_times, dtype=float),
        reversal_positions=np.asarray(reversal_positions, dtype=float),
        reversal_sticks=np.asarray(reversal_sticks, dtype=bool),
        method=method,
        diverged=diverge_index != NOT_REACHED,
        diverge_index=diverge_index,
        integral=integrals,
        _dense=dense,
    )


def _plain_only(sys: SampledOscillator, name: str) -> None:
    """rk4 and smooth model the thesis' loop only (no stiction, integral action, latency, quantiser,
    compensation or differenced velocity; a reference is part of the controller and allowed)."""
    if sys.has_variants:
        raise ValueError(
            f"{name} simulates the plain loop (f_S = f_C, k_i = 0, latency = 0, quantum = 0, "
            f"compensation = 0, velocity='measured'); use simulate or simulate_reference for {sys!r}"
        )


def _fastest_rate(sys: SampledOscillator) -> float:
    """Largest natural rate of the pieces [1/s]: resolves their oscillation and decay."""
    return max(math.sqrt((sys.k_p + sys.k) / sys.m), sys.b / sys.m, 1.0 / sys.t_s)


class _PiecewiseDense:
    """Dense output assembled from per-piece callables (solve_ivp OdeSolution or constants)."""

    def __init__(self) -> None:
        self.starts: list[float] = []
        self.evaluators: list[PieceEvaluator] = []

    def add(self, t_start: float, evaluator: PieceEvaluator) -> None:
        self.starts.append(t_start)
        self.evaluators.append(evaluator)

    def __call__(self, t: NDArray[np.float64]) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        shape = t.shape
        times = t.ravel()
        idx = np.clip(np.searchsorted(np.asarray(self.starts), times, side="right") - 1, 0, len(self.starts) - 1)
        x = np.empty_like(times)
        v = np.empty_like(times)
        for piece in np.unique(idx):
            sel = idx == piece
            x[sel], v[sel] = self.evaluators[piece](times[sel])
        return x.reshape(shape), v.reshape(shape)


def _at_rest(x_rest: float) -> PieceEvaluator:
    return lambda t: (np.full_like(t, x_rest), np.zeros_like(t))


def _from_solution(solution: Callable[[NDArray[np.float64]], NDArray[np.float64]]) -> PieceEvaluator:
    def evaluate(t: NDArray[np.float64]) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        y = solution(t)
        return y[0], y[1]

    return evaluate


def simulate_reference(
    sys: SampledOscillator,
    x0: float,
    v0: float = 0.0,
    *,
    n_samples: int,
    reference: float | Ramp | None = None,
    x_prev: float | None = None,
    v_prev: float | None = None,
    rtol: float = 1e-12,
    atol: ArrayLike | None = None,
    method: str = "DOP853",
    stick_rtol: float = 1e-10,
    divergence_factor: float = DIVERGENCE_FACTOR,
) -> Trajectory:
    """Reference solution by ``solve_ivp`` run as a mode machine (no closed forms).

    Each smooth piece m x'' + b x' + k x = f - s f_C (s fixed, f the force acting) is
    integrated until the end of the interval on which f is held or a terminal event v = 0
    crossed from the moving side; at the event (and at the start of an interval at rest)
    the stick test |f - k x| <= f_S (the static level; f_C for Coulomb friction) decides
    between rest for the rest of the interval and a restart with s = sgn(f - k x). Every
    variant of the system (stiction, integral action, latency, quantiser, compensation, velocity
    estimate) and the reference are supported; the
    controller and the rest test are written from the model (``_sample_loop``), not taken
    from the core.

    Parameters
    ----------
    sys : SampledOscillator
    x0, v0 : float
        Initial state [m], [m/s].
    n_samples : int
        Number of sampling periods, >= 0.
    reference : None, float or Ramp, optional
        The reference r_j, as in ``simulate`` (default the target 0).
    x_prev, v_prev : float, optional
        With delay=1 (or a latency) the sample held before t_0, with the differenced velocity
        y_{-1} = q(x_prev); default (x0, v0).
    rtol : float, optional
        Relative tolerance of solve_ivp, 0 < rtol < 1.
    atol : float, optional
        Absolute tolerance; default rtol times the initial scale max(|x0|, |v0|/omega, f0)
        for x and that times the fastest rate for v.
    method : str, optional
        solve_ivp method, one of RK45, RK23, DOP853, Radau, BDF, LSODA.
    stick_rtol : float, optional
        Tolerance of the stick test relative to f_S + |f| + |k x| (the event state is
        only accurate to about rtol), >= 0.
    divergence_factor : float, optional
        As in ``simulate``: ``diverged``/``diverge_index`` flag the first sample with
        max(|x|, |v|/omega_loop) above divergence_factor times the initial scale; the run
        goes on (samples that would overflow are NaN); > 0, default 1e3.

    Returns
    -------
    Trajectory
        ``method="reference"``; ``dense`` evaluates solve_ivp's dense output; ``integral``
        holds I_j.
    """
    n_samples = check_int("n_samples", n_samples, 0)
    x0, v0, x_held, v_held = _initial(sys, x0, v0, x_prev, v_prev)
    bound = divergence_bound(sys, divergence_factor, x0, v0, x_held, v_held, check_reference(reference))
    rtol = check_open_interval("rtol", check_scalar("rtol", rtol), 0.0, 1.0)
    check_choice("method", method, _SOLVE_IVP_METHODS)
    stick_rtol = check_scalar("stick_rtol", stick_rtol, check_nonnegative)
    rate = _fastest_rate(sys)
    scale = max(abs(x0), abs(v0) / rate, abs(x_held), abs(v_held) / rate, sys.f0) or 1.0
    atol = rtol * np.array([scale, scale * rate]) if atol is None else check_positive("atol", atol)
    max_step = min(sys.t_s, math.pi / rate) / 4.0  # never two velocity zeros within one step
    snap = 1e-10 * sys.t_s
    m, b, k, f_C = sys.m, sys.b, sys.k, sys.f_C
    f_S = cast(float, sys.f_S)  # __post_init__ resolves the default None to f_C

    def sticks(f: float, x: float) -> bool:
        return abs(f - k * x) <= f_S + stick_rtol * (f_S + abs(f) + abs(k * x))

    dense = _PiecewiseDense()
    events: list[tuple[float, float, bool]] = []

    def hold(t: float, t_end: float, x: float, v: float, f: float) -> tuple[float, float]:
        while True:
            if v == 0.0:
                if sticks(f, x):
                    dense.add(t, _at_rest(x))
                    return x, v
                s = math.copysign(1.0, f - k * x)
            else:
                s = math.copysign(1.0, v)
            force = f - s * f_C

            def rhs(_t: float, y: NDArray[np.float64], force: float = force) -> list[float]:
                return [y[1], (force - b * y[1] - k * y[0]) / m]

            def velocity_zero(_t: float, y: NDArray[np.float64]) -> float:
                return y[1]

            # solve_ivp reads these attributes off the event function; mypy allows no function attributes
            velocity_zero.terminal = True  # type: ignore[attr-defined]
            velocity_zero.direction = -s  # type: ignore[attr-defined]
            sol = solve_ivp(
                rhs,
                (t, t_end),
                [x, v],
                method=method,
                rtol=rtol,
                atol=atol,
                events=velocity_zero,
                dense_output=True,
                max_step=max_step,
            )
            if not sol.success:
                raise RuntimeError(f"solve_ivp failed at t = {t!r}: {sol.message}")
            dense.add(t, _from_solution(sol.sol))
            if sol.status != 1:
                return float(sol.y[0, -1]), float(sol.y[1, -1])
            t_zero = float(sol.t_events[0][0])
            x, v = float(sol.y_events[0][0][0]), 0.0
            events.append((t_zero, x, sticks(f, x)))
            if t_end - t_zero <= snap:  # the body reaches the end of the interval at rest
                return x, v
            t = t_zero

    loop = _sample_loop(sys, x0, v0, x_held, v_held, n_samples, bound, hold, sticks, reference)
    if loop[4] != NOT_REACHED:
        dense.add(loop[4] * sys.t_s, _at_rest(loop[0][loop[4]]))
    ev: Sequence[Sequence[Any]] = list(zip(*events, strict=False)) if events else ([], [], [])
    return _trajectory(sys, "reference", loop, ev[0], ev[1], ev[2], dense)


def simulate_rk4(
    sys: SampledOscillator,
    x0: float,
    v0: float = 0.0,
    *,
    n_samples: int,
    reference: float | Ramp | None = None,
    steps_per_sample: int = 100,
    x_prev: float | None = None,
    v_prev: float | None = None,
    divergence_factor: float = DIVERGENCE_FACTOR,
) -> Trajectory:
    """Naive fixed-step RK4 on m x'' + b x' + k x + f_C sgn(x') = f_u with sgn(0) = 0.

    The thesis' Matlab simulation (step t_s/100, §2.1). The held force is updated at
    every sampling instant (steps_per_sample steps per period); nothing else is special:
    the friction force is evaluated as f_C sgn(v) at the RK stages, so the body never
    sticks. Near the stop the velocity chatters about 0 with an amplitude of about
    f_C h/m and the position creeps; ``stopped`` is therefore always False.

    Parameters
    ----------
    sys, x0, v0, n_samples, reference, x_prev, v_prev
        As in ``simulate_reference`` (the plain loop only; a reference is allowed).
    steps_per_sample : int, optional
        RK4 steps per period, >= 1 (h = t_s/steps_per_sample).
    divergence_factor : float, optional
        As in ``simulate_reference``.

    Returns
    -------
    Trajectory
        ``method="rk4"``; reversal times are the linearly interpolated sign changes of v
        between steps; no dense output.
    """
    n_samples = check_int("n_samples", n_samples, 0)
    steps_per_sample = check_int("steps_per_sample", steps_per_sample, 1)
    x0, v0, x_held, v_held = _initial(sys, x0, v0, x_prev, v_prev)
    _plain_only(sys, "simulate_rk4")
    bound = divergence_bound(sys, divergence_factor, x0, v0, x_held, v_held, check_reference(reference))
    m, b, k, f_C = sys.m, sys.b, sys.k, sys.f_C
    h = sys.t_s / steps_per_sample
    reversal_times: list[float] = []
    reversal_positions: list[float] = []

    def accel(x_: float, v_: float, f_u: float) -> float:
        friction = f_C if v_ > 0.0 else (-f_C if v_ < 0.0 else 0.0)
        return (f_u - friction - b * v_ - k * x_) / m

    def period(t: float, _t_end: float, x: float, v: float, f_u: float) -> tuple[float, float]:
        # always a whole period here (the plain loop)
        for i in range(steps_per_sample):
            a1 = accel(x, v, f_u)
            x2, v2 = x + 0.5 * h * v, v + 0.5 * h * a1
            a2 = accel(x2, v2, f_u)
            x3, v3 = x + 0.5 * h * v2, v + 0.5 * h * a2
            a3 = accel(x3, v3, f_u)
            x4, v4 = x + h * v3, v + h * a3
            a4 = accel(x4, v4, f_u)
            x_new = x + h / 6.0 * (v + 2.0 * v2 + 2.0 * v3 + v4)
            v_new = v + h / 6.0 * (a1 + 2.0 * a2 + 2.0 * a3 + a4)
            if v != 0.0 and (v_new == 0.0 or (v_new > 0.0) != (v > 0.0)):
                fraction = v / (v - v_new)
                reversal_times.append(t + (i + fraction) * h)
                reversal_positions.append(x + fraction * (x_new - x))
            x, v = x_new, v_new
        return x, v

    loop = _sample_loop(sys, x0, v0, x_held, v_held, n_samples, bound, period, reference=reference)
    return _trajectory(
        sys, "rk4", loop, reversal_times, reversal_positions, np.zeros(len(reversal_times), dtype=bool), None
    )


def simulate_smooth(
    sys: SampledOscillator,
    x0: float,
    v0: float = 0.0,
    *,
    n_samples: int,
    epsilon: float,
    reference: float | Ramp | None = None,
    x_prev: float | None = None,
    v_prev: float | None = None,
    rtol: float = 1e-10,
    atol: ArrayLike | None = None,
    method: str = "LSODA",
    divergence_factor: float = DIVERGENCE_FACTOR,
) -> Trajectory:
    """The sampled-data oscillator with smooth Coulomb friction f_C tanh(v/epsilon).

    m x'' + b x' + k x + f_C tanh(x'/epsilon) = f_u,j, integrated by solve_ivp over one
    sampling period at a time (the held force jumps at the sampling instants). Small
    epsilon makes the equation stiff near v = 0 (slope f_C/(m epsilon)): the default
    LSODA switches to a stiff method there. The regularised body never sticks; it creeps
    with the effective viscosity f_C/epsilon, so ``stopped`` is always False.

    Parameters
    ----------
    sys, x0, v0, n_samples, reference, x_prev, v_prev
        As in ``simulate_reference`` (the plain loop only; a reference is allowed).
    epsilon : float
        Velocity scale of the tanh regularisation [m/s], > 0.
    rtol, atol : float, optional
        solve_ivp tolerances, 0 < rtol < 1, atol > 0 (default rtol times the initial scales).
    method : str, optional
        solve_ivp method.
    divergence_factor : float, optional
        As in ``simulate_reference``.

    Returns
    -------
    Trajectory
        ``method="smooth"``; reversal times are the velocity zeros (events); dense output
        from solve_ivp.
    """
    n_samples = check_int("n_samples", n_samples, 0)
    epsilon = check_scalar("epsilon", epsilon, check_positive)
    rtol = check_open_interval("rtol", check_scalar("rtol", rtol), 0.0, 1.0)
    check_choice("method", method, _SOLVE_IVP_METHODS)
    x0, v0, x_held, v_held = _initial(sys, x0, v0, x_prev, v_prev)
    _plain_only(sys, "simulate_smooth")
    bound = divergence_bound(sys, divergence_factor, x0, v0, x_held, v_held, check_reference(reference))
    rate = _fastest_rate(sys)
    scale = max(abs(x0), abs(v0) / rate, abs(x_held), abs(v_held) / rate, sys.f0) or 1.0
    atol = rtol * np.array([scale, min(scale * rate, epsilon)]) if atol is None else check_positive("atol", atol)
    m, b, k, f_C = sys.m, sys.b, sys.k, sys.f_C
    dense = _PiecewiseDense()
    reversal_times: list[float] = []
    reversal_positions: list[float] = []

    def velocity_zero(_t: float, y: NDArray[np.float64]) -> float:
        return y[1]

    def period(t: float, t_end: float, x: float, v: float, f_u: float) -> tuple[float, float]:
        def rhs(_t: float, y: NDArray[np.float64]) -> list[float]:
            return [y[1], (f_u - f_C * math.tanh(y[1] / epsilon) - b * y[1] - k * y[0]) / m]

        def jac(_t: float, y: NDArray[np.float64]) -> list[list[float]]:
            slope = f_C / epsilon / math.cosh(y[1] / epsilon) ** 2 if abs(y[1] / epsilon) < 350 else 0.0
            return [[0.0, 1.0], [-k / m, -(b + slope) / m]]

        options: dict[str, Callable[[float, NDArray[np.float64]], list[list[float]]]] = (
            {} if method in ("RK45", "RK23", "DOP853") else {"jac": jac}
        )
        sol = solve_ivp(
            rhs,
            (t, t_end),
            [x, v],
            method=method,
            rtol=rtol,
            atol=atol,
            events=velocity_zero,
            dense_output=True,
            **options,
        )
        if not sol.success:
            raise RuntimeError(f"solve_ivp failed at t = {t!r}: {sol.message}")
        dense.add(t, _from_solution(sol.sol))
        reversal_times.extend(sol.t_events[0])
        reversal_positions.extend(y[0] for y in sol.y_events[0])
        return float(sol.y[0, -1]), float(sol.y[1, -1])

    loop = _sample_loop(sys, x0, v0, x_held, v_held, n_samples, bound, period, reference=reference)
    if not dense.starts:
        dense.add(0.0, lambda t: (np.full_like(t, x0), np.full_like(t, v0)))
    return _trajectory(
        sys, "smooth", loop, reversal_times, reversal_positions, np.zeros(len(reversal_times), dtype=bool), dense
    )
