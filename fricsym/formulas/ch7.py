"""Beyond the thesis (notebook 10): tracking a ramp, stick-slip and friction compensation.

Composites of the formulas generated from :mod:`fricsym.derive.ch7_tracking`:

* :func:`critical_velocity_continuous` — the classic spring–block critical velocity of
  stick-slip (mass m, spring k_p, damper k_d pulled at V, static f_S, kinetic f_C, damping b),
  from the root of its derived phase condition, or its small-damping asymptote;
* :func:`critical_velocity_sampled` — the same boundary for the sampled PD loop started at
  rest, from the derived sampled velocities after the break-away (exact, no simulation);
* :func:`critical_initial_position_compensated`, :func:`largest_safe_compensation` — P control
  with friction compensation: the peak map about the shifted centre (f_C − f̂_C)/k_p.

The steady tracking error is the generated ``ramp_tracking_error``; the stability of smooth
sliding is that of the frictionless PD loop, ``pd_stable``. Each is a
:class:`~fricsym._numeric.Formula` (``.latex()`` gives its equation).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from .. import _validation as V
from .._numeric import Accuracy, Relation, formula_function
from ._table import formula as _formula
from .ch3 import critical_initial_position
from .ch5 import W_damped, pd_stable, w_damped

__all__ = [
    "critical_velocity_continuous",
    "critical_velocity_sampled",
    "critical_initial_position_compensated",
    "largest_safe_compensation",
]

#: bisection steps on the phase chi in (pi, 2 pi): the bracket shrinks to rounding
_PHASE_STEPS = 64
#: the sampled velocities are followed until the loop map's powers fall below this (relative)
_DECAYED = 1e-17
#: speeds sampled per branch of the break-away sample before the bisection
_BRANCH_POINTS = 32
#: halvings of the break phase towards 0 after the uniform points of a branch
_REFINE = 20
#: most branches (break-away samples) scanned before giving up
_MAX_BRANCHES = 20_000


def _check_stiction(r_S: ArrayLike) -> np.ndarray:
    arr = V.as_float_array("r_S", r_S)
    if np.any(arr < 1.0):
        raise ValueError(f"r_S must be >= 1 (valid range: 1 <= r_S < inf; r_S = f_S/f_C), got {r_S!r}")
    return arr


@formula_function(
    methods={
        "exact": Relation(
            r"V_c(p, \psi, d, r_S)",
            r"\frac{f_S - f_C}{k_p} \frac{\omega_d e^{-c \chi^*}}{-\sin \chi^*},\; "
            r"\cos \chi^* - c \sin \chi^* = e^{-c \chi^*},\; \chi^* \in (\pi, 2\pi),\; c = \zeta/\sqrt{1 - \zeta^2}",
            "no closed form in zeta: the phase chi* is the root of the derived condition (bisection)",
            accuracy=Accuracy(note="the phase chi* by bisection of the derived condition, to rounding"),
        ),
        "small_damping": _formula("critical_velocity_continuous_small_damping"),
    }
)
def critical_velocity_continuous(
    p: ArrayLike,
    psi: ArrayLike,
    d: ArrayLike,
    r_S: ArrayLike,
    t_s: ArrayLike,
    *,
    delta: ArrayLike = 0.0,
    method: str = "exact",
) -> Any:
    """Critical velocity V_c of the continuous spring–block (beyond the thesis, derived here).

    Mass m pulled at V through a spring k_p and a damper k_d (on V − ẋ), viscous damping b,
    static friction f_S and kinetic f_C, at rest when the pull starts: below V_c it sticks
    again after the break-away (stick-slip), above it slides smoothly. With
    ζ = (k_d + b)/(2√(k_p m)) = (d + δ)/(2√p), ω_d = √(k_p/m) √(1 − ζ²) and c = ζ/√(1 − ζ²),
    V_c = (f_S − f_C)/k_p · ω_d e^{−cχ*}/(−sin χ*), χ* ∈ (π, 2π) the root of
    cos χ − c sin χ = e^{−cχ} (``derive_continuous_critical_velocity``; the phase of the next
    velocity minimum). ζ ≥ 1: 0 (no velocity minimum after the break-away); ζ = 0: inf.
    ``method="small_damping"``: (f_S − f_C)/√(4π ζ k_p m), its leading term as ζ → 0 (relative
    error measured in tests: 3.1 ζ for ζ <= 0.01, 31 % at ζ = 0.1, 72 % at ζ = 0.2).

    Valid while k_d V_c < f_S (the body is stuck when the pull starts). t_s only sets the
    units of the groups: the continuous model has no sampling.

    Parameters
    ----------
    p : float or array_like
        k_p t_s²/m [1], p > 0.
    psi : float or array_like
        f_C t_s²/m [m (rad)], psi > 0.
    d : float or array_like
        k_d t_s/m [1], d >= 0.
    r_S : float or array_like
        f_S/f_C [1], r_S >= 1.
    t_s : float or array_like
        The time unit of the groups [s], t_s > 0.
    delta : float or array_like
        b t_s/m [1], delta >= 0.
    method : {"exact", "small_damping"}

    Returns
    -------
    V_c : float or ndarray
        [m/s (rad/s)].
    """
    V.check_choice("method", method, tuple(critical_velocity_continuous.methods))
    p = V.as_float_array("p", V.check_positive("p", p))
    psi = V.as_float_array("psi", V.check_positive("psi", psi))
    d = V.as_float_array("d", V.check_nonnegative("d", d))
    r_S = _check_stiction(r_S)
    t_s = V.as_float_array("t_s", V.check_positive("t_s", t_s))
    delta = V.as_float_array("delta", V.check_nonnegative("delta", delta))
    p, psi, d, r_S, t_s, delta = np.broadcast_arrays(p, psi, d, r_S, t_s, delta)
    zeta = (d + delta) / (2.0 * np.sqrt(p))
    out = np.zeros(p.shape)
    out[zeta == 0.0] = math.inf
    inside = (zeta > 0.0) & (zeta < 1.0) & (r_S > 1.0)
    if np.any(inside):
        args = [a[inside] for a in (p, psi, d, r_S, delta, t_s)]
        if method == "small_damping":
            out[inside] = critical_velocity_continuous.branch("small_damping")(*args)
        else:
            residual = _formula("stick_slip_phase_residual")
            low = np.full(args[0].shape, math.pi)  # residual(pi) = -1 - e^{-c pi} < 0
            high = np.full(args[0].shape, 2.0 * math.pi)  # residual(2 pi) = 1 - e^{-2 pi c} > 0
            z = zeta[inside]
            for _ in range(_PHASE_STEPS):
                middle = 0.5 * (low + high)
                negative = np.asarray(residual(middle, z)) < 0.0
                low = np.where(negative, middle, low)
                high = np.where(negative, high, middle)
            out[inside] = _formula("critical_velocity_continuous_at_phase")(*args, 0.5 * (low + high))
    out[(r_S == 1.0) & (zeta > 0.0)] = 0.0
    return V.as_result(out)


def _sampled_velocities(p: float, d: float, delta: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(a_n, c_n, g_n), n = 1, 2, ...: the (2, 2) and (2, 1) entries of N^n in the scaled state
    (x, t_s v) and the second entry of N^{n−1} times the response to a unit held force
    (``derive_sampled_sliding_velocity``), until N^n has decayed."""
    # the PD loop map in the scaled state (x, t_s v), as pd_stable builds it: the open loop from
    # the accurate W_b (its p-free entries) and the response w_b to a unit held force, closed by K
    open_loop = np.asarray(W_damped(1.0, delta, 1.0), dtype=float)
    force = np.asarray(w_damped(1.0, delta, 1.0), dtype=float)  # (x, t_s v) after a unit psi over t_s
    A = np.array([[1.0, open_loop[0, 1]], [0.0, open_loop[1, 1]]])
    M = A + np.outer(force, [-p, -d])
    radius = float(np.max(np.abs(np.linalg.eigvals(M))))
    count = int(min(max(math.log(_DECAYED) / math.log(radius), 8.0), 2_000_000)) + 8
    a, c, g = np.empty(count), np.empty(count), np.empty(count)
    power, pushed = np.eye(2), force.copy()
    for n in range(count):
        g[n] = pushed[1]
        power = M @ power
        pushed = M @ pushed
        a[n], c[n] = power[1, 1], power[1, 0]
    return a, c, g


def _sampled_one(p: float, psi: float, d: float, r_S: float, t_s: float, delta: float, psi_hat: float) -> float:
    """critical_velocity_sampled for one system (scalars).

    In the groups (m = 1 units): q = (r_S psi − d V t_s)/(p V t_s) samples to the break-away,
    j_b = max(⌊q⌋ + 1, 0), θ = j_b − q. For a fixed j_b = J the speeds form a branch on which
    1/V is linear in q, and θ runs over (0, 1] (over (0, d/p) for J = 0, V > r_S psi/(d t_s)).
    The branches are scanned from the fastest down, each on a grid uniform in q, until a
    sampled velocity reaches 0; the boundary is then bisected.
    """
    if not pd_stable(p, d, delta=delta):
        return math.inf  # the sliding state itself is unstable: it never slides smoothly
    a, c, g = _sampled_velocities(p, d, delta)
    drop = (r_S - 1.0) * psi + psi_hat  # (f_S − f_C + f̂_C) t_s²/m
    numerator = c * drop + p * psi_hat * g  # p t_s v_n = V t_s D_n(θ) − numerator

    def denominator(theta: float) -> np.ndarray:
        return p * (1.0 - a) + c * (d + delta - p * theta)

    def speed_at(q: float) -> float:
        """V t_s [m] at which the break-away comes q samples after the start."""
        return r_S * psi / (p * q + d)

    def lowest(q: float, breaks: int) -> float:
        """min_n p t_s v_n [m] after the break-away at the sample ``breaks``, q samples after the start."""
        return float(np.min(speed_at(q) * denominator(breaks - q) - numerator))

    # as V -> inf, theta -> d/p (d > 0: the damper alone breaks the body loose) or 1 (d = 0)
    theta_fast = d / p if d > 0.0 else 1.0
    if np.any(denominator(theta_fast) < 0.0):
        return math.inf  # it sticks again at arbitrarily high speeds
    theta_most = max(1.0, d / p)
    # D_n is linear in theta: >= 0 at both ends is > 0 inside (theta = 0 itself is never reached)
    if np.all(numerator <= 0.0) and np.all(denominator(0.0) >= 0.0) and np.all(denominator(theta_most) >= 0.0):
        return 0.0  # every sampled velocity is > 0 at every speed and break phase: always smooth
    # the fastest branch: J = 0 (d > 0, theta in (0, d/p)) or J = 1 (d = 0, theta in (0, 1)), V = inf excluded
    breaks, theta_top, bounded = (0, d / p, False) if d > 0.0 else (1, 1.0, False)
    positive = (denominator(0.0) > 0.0) & (denominator(theta_most) > 0.0)
    if np.all(positive | (numerator < 0.0)):
        # above sup_n V_n(theta) for both ends of theta (V_n is linear-fractional in theta) every
        # break phase is smooth: start the scan there
        top = max(float(np.max(numerator[positive] / denominator(t)[positive], initial=0.0)) for t in (0.0, theta_most))
        q = (r_S * psi / (top * (1.0 + 1e-9)) - d) / p
        if q >= 0.0:
            breaks = math.floor(q) + 1
            theta_top, bounded = breaks - q, True
    for _ in range(_MAX_BRANCHES):
        # from the fastest speed down: theta from its top towards 0, refined geometrically near 0
        uniform = theta_top * (1.0 - np.arange(_BRANCH_POINTS) / _BRANCH_POINTS)
        thetas = np.concatenate([uniform if bounded else uniform[1:], uniform[-1] * 0.5 ** np.arange(1, _REFINE + 1)])
        previous = None
        for theta in thetas:
            q = breaks - float(theta)
            if lowest(q, breaks) <= 0.0:
                if previous is None:
                    return speed_at(q) / t_s  # at the branch's fastest end (theta = 1)
                fast, slow = previous, q  # smooth at q = fast, sticks at q = slow
                while slow - fast > 1e-15 * max(abs(slow), 1.0):
                    middle = 0.5 * (fast + slow)
                    if lowest(middle, breaks) <= 0.0:
                        slow = middle
                    else:
                        fast = middle
                return speed_at(slow) / t_s
            previous = q
        breaks, theta_top, bounded = breaks + 1, 1.0, True
    raise RuntimeError(f"critical_velocity_sampled: no stick-slip found within {_MAX_BRANCHES} break-away samples")


@formula_function(
    Relation(
        r"V_c^{\mathrm{s}}(p, \psi, d, r_S)",
        r"\sup\{V : \min_{n \ge 1} v_n(V) \le 0\},\; "
        r"t_s v_n = V t_s (1 - a_n) + c_n \xi_0 - \hat\psi g_n,\; "
        r"p \xi_0 = (d + \delta - \theta p) V t_s - (r_S - 1) \psi - \hat\psi",
        "no closed form: the largest speed at which a sampled velocity after the break-away reaches 0, "
        "from the derived sampled velocities, whose coefficients are entries of the powers of the PD loop map",
        accuracy=Accuracy(checks=("10: the derived V_c (no stick after the break-away) bounds the persistent one",)),
    )
)
def critical_velocity_sampled(
    p: ArrayLike,
    psi: ArrayLike,
    d: ArrayLike,
    r_S: ArrayLike,
    t_s: ArrayLike,
    *,
    delta: ArrayLike = 0.0,
    psi_hat: ArrayLike = 0.0,
) -> Any:
    """Critical velocity of stick-slip of the sampled PD loop started at rest (derived here).

    PD control u_j = k_p e_j + k_d (V − v_j) + f̂_C sgn(v_j) on the ramp r_j = V t_j, the body at
    rest at x = 0 (measured velocity, no delay, k = 0, no quantiser). The largest V at which a
    sampled velocity after the break-away reaches 0 (it sticks again: stick-slip); above it
    the motion slides smoothly into the steady state of ``ramp_tracking_error``. Within a
    period the velocity is monotone, so the sampled velocities decide; each is linear in V
    given the break phase θ = j_b − q (``derive_sampled_sliding_velocity``), and the boundary
    is found over the branches of the break-away sample j_b, from the fastest down: a scan of
    32 break phases per branch (with 20 halvings towards θ → 0), then bisection to rounding; a
    window of stick-slip narrower than the scan's step could be missed (none was in the tests,
    which check smooth sliding at 40 speeds up to 3 V_c on eight systems).
    Smooth sliding at some speeds below it is possible (the set of smooth speeds is not an
    interval: θ changes with V). Unstable frictionless PD loop (``pd_stable`` false): inf.
    As t_s → 0 at fixed ζ it tends to ``critical_velocity_continuous`` (measured in tests).

    Parameters
    ----------
    p : float or array_like
        k_p t_s²/m [1], p > 0.
    psi : float or array_like
        f_C t_s²/m [m (rad)], psi > 0.
    d : float or array_like
        k_d t_s/m [1], d >= 0.
    r_S : float or array_like
        f_S/f_C [1], r_S >= 1.
    t_s : float or array_like
        Sampling time [s], t_s > 0.
    delta : float or array_like
        b t_s/m [1], delta >= 0.
    psi_hat : float or array_like
        Compensation f̂_C t_s²/m [m (rad)], psi_hat >= 0.

    Returns
    -------
    V_c : float or ndarray
        [m/s (rad/s)].
    """
    arrays = [
        V.as_float_array("p", V.check_positive("p", p)),
        V.as_float_array("psi", V.check_positive("psi", psi)),
        V.as_float_array("d", V.check_nonnegative("d", d)),
        _check_stiction(r_S),
        V.as_float_array("t_s", V.check_positive("t_s", t_s)),
        V.as_float_array("delta", V.check_nonnegative("delta", delta)),
        V.as_float_array("psi_hat", V.check_nonnegative("psi_hat", psi_hat)),
    ]
    broadcast = np.broadcast_arrays(*arrays)
    out = np.empty(broadcast[0].shape)
    for index in np.ndindex(out.shape):
        out[index] = _sampled_one(*(float(a[index]) for a in broadcast))
    return V.as_result(out)


_PEAK_RATIO = "the peak map of the critical initial position about the centre shifted by the compensation"


@formula_function(
    Relation(
        r"x_{0,\mathrm{crit}}^{\hat f}(p, \psi, \hat\psi)",
        r"\max\left(\frac{\psi - \hat\psi}{p} \frac{q + 1}{q - 1}, \frac{\psi}{p}\right),\; "
        r"q = |\lambda|^{\pi/\theta}",
        _PEAK_RATIO,
        accuracy=Accuracy(checks=("10: the derived compensated boundary follows the exact one",)),
    )
)
def critical_initial_position_compensated(p: ArrayLike, psi: ArrayLike, psi_hat: ArrayLike) -> Any:
    """Critical initial position of P control with friction compensation f̂_C (derived here).

    u_j = −k_p x_j + f̂_C sgn(v_j) (measured velocity, no delay, f_S = f_C, v0 = 0). While the
    body slides in direction s the centre is −s (f_C − f̂_C)/k_p (``derive_compensated_centre``),
    so the peak map of ``critical_initial_position`` holds with f0 replaced by
    (f_C − f̂_C)/k_p; a start inside the stick band |x0| <= f_C/k_p never moves (at rest the
    compensation is off, sgn 0 = 0), hence the max. Exact and over-compensation (f̂_C >= f_C):
    f_C/k_p. It underestimates the true boundary: after a reversal inside a period the held
    sign pushes against the new motion for the rest of the period (extra friction). Measured
    against the exact bisection (tests): relative error below 1 % at p = 0.05 and f̂_C <= f_C/2
    (2 % at f̂_C = 0.9 f_C); 4 % at p = 0.3, f̂_C = f_C/2; 16 % at p = 1, f̂_C = f_C/2.

    Parameters
    ----------
    p : float or array_like
        k_p t_s²/m [1], 0 < p < 4.
    psi : float or array_like
        f_C t_s²/m [m (rad)], psi > 0.
    psi_hat : float or array_like
        f̂_C t_s²/m [m (rad)], psi_hat >= 0.

    Returns
    -------
    x0_crit : float or ndarray
        [m (rad)].
    """
    p = V.as_float_array("p", V.check_open_interval("p", p, 0.0, 4.0))
    psi = V.as_float_array("psi", V.check_positive("psi", psi))
    psi_hat = V.as_float_array("psi_hat", V.check_nonnegative("psi_hat", psi_hat))
    p, psi, psi_hat = np.broadcast_arrays(p, psi, psi_hat)
    ratio = np.asarray(critical_initial_position(p, np.ones(p.shape))) * p  # (q + 1)/(q − 1)
    shifted = np.maximum(psi - psi_hat, 0.0) / p * ratio
    return V.as_result(np.maximum(shifted, psi / p))


@formula_function(
    Relation(
        r"\hat\psi_{\max}(p, \psi, x_0)",
        r"\psi - p x_0 \frac{q - 1}{q + 1}",
        _PEAK_RATIO + ", solved for the compensation",
        accuracy=Accuracy(checks=("10: the derived largest safe compensation is on the safe side",)),
    )
)
def largest_safe_compensation(p: ArrayLike, psi: ArrayLike, x0: ArrayLike) -> Any:
    """Largest compensation psi_hat = f̂_C t_s²/m for which P control still stops from x0 (derived here).

    ``critical_initial_position_compensated`` solved for psi_hat: psi − p x0 (q − 1)/(q + 1).
    inf where |x0| <= f_C/k_p (the body never moves); negative where even no compensation
    is unsafe (x0 beyond critical_initial_position). Conservative: the estimate of the
    critical position it inverts is low (see there), so the true largest safe compensation is
    larger (measured in tests). Same model and validity as
    ``critical_initial_position_compensated``.

    Parameters
    ----------
    p : float or array_like
        k_p t_s²/m [1], 0 < p < 4.
    psi : float or array_like
        f_C t_s²/m [m (rad)], psi > 0.
    x0 : float or array_like
        Initial position [m (rad)] (v0 = 0), finite.

    Returns
    -------
    psi_hat_max : float or ndarray
        [m (rad)].
    """
    p = V.as_float_array("p", V.check_open_interval("p", p, 0.0, 4.0))
    psi = V.as_float_array("psi", V.check_positive("psi", psi))
    x0 = np.abs(V.as_float_array("x0", V.check_finite("x0", x0)))
    p, psi, x0 = np.broadcast_arrays(p, psi, x0)
    ratio = np.asarray(critical_initial_position(p, np.ones(p.shape))) * p  # (q + 1)/(q − 1)
    out = np.where(x0 * p <= psi, math.inf, psi - p * x0 / ratio)
    return V.as_result(out)
