"""Exact event-driven simulation of the sampled-data oscillator with Coulomb friction.

Within one sampling period the held force f_u is constant, so the motion is a sequence
of closed-form pieces of::

    m x'' + b x' + k x = f_u - s f_C,   s = sgn(x') = +-1,      or rest (x' = 0),

(the piecewise analytical solution of thesis §2.3, Eqs. 2.30-2.33, generalised to
b, k >= 0). The discrete-state evolution of §2.3.2 (reconstructed in MODEL.md §2.3):

1. at rest the body stays at rest for the period if |f_u - k x| <= f_C, else it starts
   with s = sgn(f_u - k x);
2. moving with sign s, the first velocity zero in the remaining period is found in
   closed form (every zero is found: after each one the next piece starts afresh);
3. at a zero it sticks for the rest of the period if |f_u - k x*| <= f_C (held force),
   otherwise it moves on with s = sgn(f_u - k x*) (a reversal);
4. it rests for good from sample j when v_j = 0 and the state is a fixed point (with the
   unit delay the held sample must pass the stick test as well).

Numerics
--------
Every piece is evaluated through three functions of the elapsed time tau,

    g(tau)   impulse response of y'' + 2 alpha y' + omega_0^2 y = 0 (g(0)=0, g'(0)=1),
    g'(tau)  and  G(tau) = integral of g from 0 to tau,

so that x(tau) = x0 + v0 g + c G and v(tau) = v0 g' + c g with c = (f - k x0)/m.
They are computed without cancellation in every regime: a Taylor series when
alpha tau <= 1 and omega_0 tau <= 1 (this covers b = k = 0, tiny b, and the
near-critical case at small tau), expm1-type forms with the characteristic roots for
over- and critically damped pieces, and e^{-alpha tau} sin/cos forms when underdamped.
The first velocity zero is the first positive root of
v e^{alpha tau} = v0 C + (c - alpha v0) tau S with C, S = cosh, sinh/x (overdamped),
1, 1 (critical) or cos, sin/x (underdamped), solved in closed form with atan/log1p; it
is accurate to a few ulps, so no iteration is needed, and the closed form cannot miss
a zero.

Divergence guard: an unstable run (above the critical initial position, or a gain
outside the stable range) grows geometrically and, over a long horizon, would overflow
to inf and then NaN. ``simulate`` therefore ends a run at the first sample j with
max(|x_j|, |v_j|/omega_loop) > divergence_factor * max(|x0|, |v0|/omega_loop, f0)
(omega_loop = sqrt((k_p + k)/m); the held sample included with delay=1), or with a
non-finite state: for the same factor, the same
bound and the same sample as ``simulate_batch`` (``BatchResult.diverge_index``). The
Trajectory is then *truncated* at that sample (``diverged=True``, ``diverge_index = j``,
arrays of length j + 1, the last entry the first state past the bound, which is
``simulate_batch``'s frozen final state): it never holds a number that is not the exact
state, and a caller expecting n_samples + 1 entries fails loudly instead of reading
padding. The defaults differ on purpose: ``simulate_batch`` keeps only final states and
classifies (``DIVERGENCE_FACTOR = 1e3``), ``simulate`` keeps the motion and by default
only stops before overflow (``TRAJECTORY_DIVERGENCE_FACTOR = 1e100``).

Tolerances (both documented in ``STICK_RTOL`` and ``SNAP_RTOL``): the stick test
accepts |f_u - k x| <= f_C + STICK_RTOL (f_C + |f_u| + |k x|), so that exact ties (a
start exactly on the stick boundary, x0 = f0) stick as the set-valued law says; a
velocity zero within SNAP_RTOL t_s of a sampling instant is taken to fall on it (the
body reaches the sample at rest).

No sympy here.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from .._validation import as_float_array, check_finite, check_int, check_positive
from .system import SampledOscillator

__all__ = [
    "STICK_RTOL",
    "TRAJECTORY_DIVERGENCE_FACTOR",
    "SNAP_RTOL",
    "Trajectory",
    "simulate",
    "flow_coefficients",
    "flow_coefficients_array",
    "first_velocity_zero",
    "first_velocity_zero_array",
]

STICK_RTOL = 1e-12
"""Relative tolerance of the stick test |f_u - k x| <= f_C + STICK_RTOL (f_C + |f_u| + |k x|)."""

SNAP_RTOL = 1e-12
"""A velocity zero within SNAP_RTOL * t_s of the period end is placed on the sampling instant."""

TRAJECTORY_DIVERGENCE_FACTOR = 1e100
"""Default ``divergence_factor`` of ``simulate``: an overflow guard, not a classification.

A run ends as diverged once max(|x|, |v|/omega_loop) > TRAJECTORY_DIVERGENCE_FACTOR times
its initial scale (the bound of ``simulate_batch``). 1e100 follows a growing motion as
far as is useful while squares (energies) of the states stay far from overflow.
``simulate_batch`` keeps only final states and classifies with its own default
``DIVERGENCE_FACTOR = 1e3``; pass that factor to ``simulate`` to get the same flags."""

_SERIES_TERMS = 26  # |terms| <= 2^n/n! in the series region: 2^26/26! < 1e-18


# ---------------------------------------------------------------------------------------
# The linear piece m x'' + b x' + k x = f, written x'' + 2 alpha x' + w2 x = f/m.
# ---------------------------------------------------------------------------------------
@dataclass(frozen=True)
class _PieceConstants:
    """Constants of the linear pieces: alpha = b/(2m), w2 = omega_0^2 = k/m, beta2 = alpha^2 - w2."""

    alpha: float
    w2: float
    beta2: float

    @classmethod
    def of(cls, sys: SampledOscillator) -> "_PieceConstants":
        alpha = sys.b / (2.0 * sys.m)
        w2 = sys.k / sys.m
        omega0 = math.sqrt(w2)
        # factorised to avoid cancellation in alpha^2 - w2 near the critical case
        return cls(alpha, w2, (alpha - omega0) * (alpha + omega0))

    @property
    def trivial(self) -> bool:
        """b = k = 0: the pieces are parabolas (thesis Eq. 2.32)."""
        return self.alpha == 0.0 and self.w2 == 0.0


def _phi1(z: float) -> float:
    """phi_1(z) = (e^z - 1)/z, phi_1(0) = 1, without cancellation."""
    return math.expm1(z) / z if z != 0.0 else 1.0


def flow_coefficients(alpha: float, w2: float, beta2: float, tau: float):
    """Return (g, g', G) of y'' + 2 alpha y' + w2 y = 0 at elapsed time tau >= 0.

    g is the impulse response (g(0) = 0, g'(0) = 1) and G its integral from 0. A piece of
    m x'' + b x' + k x = f starting at (x0, v0) is x = x0 + v0 g + c G, v = v0 g' + c g
    with c = f/m - w2 x0. Accurate to a few ulps of the natural scales (tau, 1, tau^2)
    in every regime; see the module docstring.

    Parameters
    ----------
    alpha : float
        Decay rate alpha = b/(2m) [1/s], >= 0.
    w2 : float
        omega_0^2 = k/m [1/s^2], >= 0.
    beta2 : float
        alpha^2 - w2 [1/s^2] (pass it factorised, (alpha - omega_0)(alpha + omega_0)).
    tau : float
        Elapsed time [s], >= 0.
    """
    if alpha == 0.0 and w2 == 0.0:
        return tau, 1.0, 0.5 * tau * tau
    a_tau = alpha * tau
    if a_tau <= 1.0 and w2 * tau * tau <= 1.0:
        two_a_tau = 2.0 * a_tau
        b_tau2 = w2 * tau * tau
        rho_prev, rho = 0.0, 1.0  # rho_m = d_m tau^(m-1)/m!, d_m the Taylor coefficients of g
        sum_g, sum_gp, sum_big_g = 1.0, 1.0, 0.5
        for n in range(2, _SERIES_TERMS + 2):
            rho_prev, rho = rho, -(two_a_tau * rho / n + b_tau2 * rho_prev / (n * (n - 1)))
            sum_g += rho
            sum_gp += n * rho
            sum_big_g += rho / (n + 1)
        return tau * sum_g, sum_gp, tau * tau * sum_big_g
    if beta2 >= 0.0:  # over- or critically damped: roots r1 = -w2/(alpha+beta), r2 = -(alpha+beta)
        beta = math.sqrt(beta2)
        r2 = -(alpha + beta)
        r1 = -w2 / (alpha + beta)
        g = math.exp(r1 * tau) * tau * _phi1(-2.0 * beta * tau)
        e2 = math.exp(r2 * tau)
        gp = e2 + r1 * g
        h = e2 - r2 * g  # free response from rest, h(0) = 1; 1 - h = w2 G
        if h <= 0.5 or beta * tau < 0.5:
            big_g = (1.0 - h) / w2
        else:
            big_g = tau * (_phi1(r1 * tau) - _phi1(r2 * tau)) / (2.0 * beta)
        return g, gp, big_g
    omega = math.sqrt(-beta2)  # underdamped; here omega_0 tau > 1, so (1 - h)/w2 is safe
    decay = math.exp(-a_tau)
    sine_over_omega = math.sin(omega * tau) / omega
    cosine = math.cos(omega * tau)
    g = decay * sine_over_omega
    gp = decay * (cosine - alpha * sine_over_omega)
    h = decay * (cosine + alpha * sine_over_omega)
    return g, gp, (1.0 - h) / w2


def first_velocity_zero(v0: float, c: float, alpha: float, beta2: float) -> float:
    """First time tau > 0 at which v(tau) = v0 g'(tau) + c g(tau) vanishes (inf if never).

    Over- and critically damped (beta2 >= 0): v = A e^{r1 tau} + B e^{r2 tau} vanishes
    once at most, at tau = log1p(2 beta rho)/(2 beta) with rho = -v0/(c + r1 v0) > 0
    (tau = rho when beta = 0: for b = k = 0 the thesis' t* = -m v/(f_u - s f_C)).
    Underdamped: v e^{alpha tau} = v0 cos(omega tau) + q sin(omega tau)/omega with
    q = c - alpha v0, whose zeros solve tan(omega tau)/omega = -v0/q; the first positive
    one is taken in closed form. Both are accurate to a few ulps and cannot miss a zero.
    """
    if beta2 >= 0.0:
        if v0 == 0.0:
            return math.inf
        beta = math.sqrt(beta2)
        r1 = -_w2_from(alpha, beta2) / (alpha + beta) if alpha + beta > 0.0 else 0.0
        denominator = c + r1 * v0
        if denominator == 0.0:
            return math.inf
        if (v0 > 0.0) == (denominator > 0.0):
            return math.inf  # rho = -v0/denominator <= 0: the exponentials never balance
        rho = -v0 / denominator
        if beta == 0.0:
            return rho
        y = 2.0 * beta * rho
        if y > 1e15:  # log1p(y) = log(y) to rounding; in logs so that rho may overflow
            return (math.log(2.0 * beta) + math.log(abs(v0)) - math.log(abs(denominator))) / (2.0 * beta)
        if y > 1.0:
            return math.log1p(y) / (2.0 * beta)
        return rho * math.log1p(y) / y if y != 0.0 else rho
    omega = math.sqrt(-beta2)
    q = c - alpha * v0
    if v0 == 0.0:
        return math.pi / omega if q != 0.0 else math.inf
    if q == 0.0:
        return 0.5 * math.pi / omega
    u = omega * (-v0 / q)  # may overflow to +-inf: atan(+-inf) = +-pi/2 is the right limit
    # decide the quarter by the signs, not by u: for a subnormal v0, u underflows to 0 and
    # the first zero (at ~0, the speed only falls) must not become the next one at pi/omega
    if (v0 > 0.0) != (q > 0.0):
        return math.atan(u) / omega
    return (math.pi + math.atan(u)) / omega


def _w2_from(alpha: float, beta2: float) -> float:
    """omega_0^2 = alpha^2 - beta2 (exact when beta2 was formed as (alpha - omega_0)(alpha + omega_0))."""
    return max(alpha * alpha - beta2, 0.0)


# ---------------------------------------------------------------------------------------
# The same two functions over arrays of tau (and of v0, c), for simulate_batch and dense().
# ---------------------------------------------------------------------------------------
def flow_coefficients_array(alpha: float, w2: float, beta2: float, tau):
    """Vectorised ``flow_coefficients``: the same formulas, regime by regime, over an array tau."""
    tau = np.asarray(tau, dtype=float)
    if alpha == 0.0 and w2 == 0.0:
        return tau.copy(), np.ones_like(tau), 0.5 * tau * tau
    g = np.empty_like(tau)
    gp = np.empty_like(tau)
    big_g = np.empty_like(tau)
    series = (alpha * tau <= 1.0) & (w2 * tau * tau <= 1.0)
    if series.any():
        ts = tau[series]
        two_a_tau = 2.0 * alpha * ts
        b_tau2 = w2 * ts * ts
        rho_prev = np.zeros_like(ts)
        rho = np.ones_like(ts)
        sum_g = np.ones_like(ts)
        sum_gp = np.ones_like(ts)
        sum_big_g = np.full_like(ts, 0.5)
        for n in range(2, _SERIES_TERMS + 2):
            rho_prev, rho = rho, -(two_a_tau * rho / n + b_tau2 * rho_prev / (n * (n - 1)))
            sum_g += rho
            sum_gp += n * rho
            sum_big_g += rho / (n + 1)
        g[series] = ts * sum_g
        gp[series] = sum_gp
        big_g[series] = ts * ts * sum_big_g
    rest = ~series
    if rest.any():
        tr = tau[rest]
        if beta2 >= 0.0:
            beta = math.sqrt(beta2)
            r2 = -(alpha + beta)
            r1 = -w2 / (alpha + beta)
            z = -2.0 * beta * tr
            gr = np.exp(r1 * tr) * tr * _phi1_array(z)
            e2 = np.exp(r2 * tr)
            gpr = e2 + r1 * gr
            h = e2 - r2 * gr
            use_h = (h <= 0.5) | (beta * tr < 0.5)
            big_gr = np.empty_like(tr)
            big_gr[use_h] = (1.0 - h[use_h]) / w2 if w2 > 0.0 else 0.0
            other = ~use_h
            if other.any():
                to = tr[other]
                big_gr[other] = to * (_phi1_array(r1 * to) - _phi1_array(r2 * to)) / (2.0 * beta)
        else:
            omega = math.sqrt(-beta2)
            decay = np.exp(-alpha * tr)
            sine_over_omega = np.sin(omega * tr) / omega
            cosine = np.cos(omega * tr)
            gr = decay * sine_over_omega
            gpr = decay * (cosine - alpha * sine_over_omega)
            big_gr = (1.0 - decay * (cosine + alpha * sine_over_omega)) / w2
        g[rest] = gr
        gp[rest] = gpr
        big_g[rest] = big_gr
    return g, gp, big_g


def _phi1_array(z: np.ndarray) -> np.ndarray:
    out = np.ones_like(z)
    nonzero = z != 0.0
    out[nonzero] = np.expm1(z[nonzero]) / z[nonzero]
    return out


def first_velocity_zero_array(v0, c, alpha: float, beta2: float) -> np.ndarray:
    """Vectorised ``first_velocity_zero`` (same closed forms, same branches)."""
    v0 = np.asarray(v0, dtype=float)
    c = np.asarray(c, dtype=float)
    v0, c = np.broadcast_arrays(v0, c)
    with np.errstate(over="ignore", under="ignore"):  # overflow to inf = "no zero in reach"
        return _first_velocity_zero_array(v0, c, alpha, beta2)


def _first_velocity_zero_array(v0, c, alpha, beta2):
    out = np.full(v0.shape, np.inf)
    moving = v0 != 0.0
    if beta2 >= 0.0:
        beta = math.sqrt(beta2)
        r1 = -_w2_from(alpha, beta2) / (alpha + beta) if alpha + beta > 0.0 else 0.0
        denominator = c + r1 * v0
        ok = moving & (denominator != 0.0) & ((v0 > 0.0) != (denominator > 0.0))
        rho = -v0[ok] / denominator[ok]
        tz = rho.copy()
        if beta > 0.0:
            y = 2.0 * beta * rho
            huge = y > 1e15
            tz[huge] = (math.log(2.0 * beta) + np.log(np.abs(v0[ok][huge]))
                        - np.log(np.abs(denominator[ok][huge]))) / (2.0 * beta)
            large = (y > 1.0) & ~huge
            tz[large] = np.log1p(y[large]) / (2.0 * beta)
            small = (y <= 1.0) & (y != 0.0)
            tz[small] = rho[small] * np.log1p(y[small]) / y[small]
        out[ok] = tz
        return out
    omega = math.sqrt(-beta2)
    q = c - alpha * v0
    out[~moving & (q != 0.0)] = math.pi / omega
    no_q = moving & (q == 0.0)
    out[no_q] = 0.5 * math.pi / omega
    general = moving & ~no_q
    u = omega * (-v0[general] / q[general])
    falls_first = (v0[general] > 0.0) != (q[general] > 0.0)  # by the signs: u may underflow to 0
    tz = np.where(falls_first, np.arctan(u) / omega, (math.pi + np.arctan(u)) / omega)
    out[general] = tz
    return out


# ---------------------------------------------------------------------------------------
# The trajectory object
# ---------------------------------------------------------------------------------------
@dataclass(frozen=True, eq=False)
class Trajectory:
    """Sampled states of one run, its velocity zeros, and (for the exact simulator) its pieces.

    Attributes
    ----------
    system : SampledOscillator
        The simulated system.
    t : ndarray, shape (n_samples + 1,)
        Sampling instants t_j = j t_s [s].
    x, v : ndarray, shape (n_samples + 1,)
        Sampled position x_j [m] and velocity v_j [m/s] (z_j of thesis Eq. 2.29).
    force : ndarray, shape (n_samples,)
        Held control force f_u,j = -k_p x_{j-d} - k_d v_{j-d} [N] on [t_j, t_{j+1}).
    stopped : bool
        True when the body rests for good within the simulated horizon.
    stop_index : int or None
        First sample index j from which x stays x_j and v stays 0 forever (None if not).
    diverged : bool
        True when the run passed the divergence bound (see ``simulate``); the arrays then
        end at that sample, so ``n_samples`` is less than requested.
    diverge_index : int or None
        The sample index at which the bound was first exceeded (None if never); equal to
        ``simulate_batch``'s ``diverge_index`` for the same run and factor.
    reversal_times, reversal_positions : ndarray
        Every instant [s] and position [m] where a sliding phase ended with v = 0: a
        reversal of the motion, or the start of a stick phase (see ``reversal_sticks``).
    reversal_sticks : ndarray of bool
        True where the held force could not move the body at that velocity zero (it
        sticks for the rest of the period). For a zero that falls on a sampling instant
        the flag is the test with the force of the period that ends there; what happens
        next is decided by the next force (the body starts the next period at rest).
    method : str
        Which simulator produced it ("exact", "reference", "rk4", "smooth").
    """

    system: SampledOscillator
    t: np.ndarray
    x: np.ndarray
    v: np.ndarray
    force: np.ndarray
    stopped: bool
    stop_index: int | None
    reversal_times: np.ndarray
    reversal_positions: np.ndarray
    reversal_sticks: np.ndarray
    method: str = "exact"
    diverged: bool = False
    diverge_index: int | None = None
    _dense: object = field(default=None, repr=False)

    @property
    def n_samples(self) -> int:
        """Number of simulated periods: as requested, or ``diverge_index`` if it diverged."""
        return len(self.t) - 1

    @property
    def t_end(self) -> float:
        return float(self.t[-1])

    def dense(self, t):
        """Exact (x(t), v(t)) at arbitrary times t in [0, t_end] [s], for plots and checks.

        Returns arrays of the shape of ``t``. The exact simulator evaluates its stored
        closed-form pieces; reference integrators use their own dense output.
        """
        if self._dense is None:
            raise ValueError(f"dense output is not available for method={self.method!r}")
        t = as_float_array("t", t)
        if np.any((t < 0.0) | (t > self.t_end)):
            raise ValueError(f"t must lie in [0, t_end] = [0, {self.t_end:g}]")
        return self._dense(t)


class _ExactPieces:
    """The stored closed-form pieces of one exact run, evaluated for ``Trajectory.dense``."""

    def __init__(self, consts: _PieceConstants, starts, x0, v0, c):
        self.consts = consts
        self.starts = np.asarray(starts, dtype=float)
        self.x0 = np.asarray(x0, dtype=float)
        self.v0 = np.asarray(v0, dtype=float)
        self.c = np.asarray(c, dtype=float)

    def __call__(self, t: np.ndarray):
        shape = t.shape
        t = t.ravel()
        idx = np.clip(np.searchsorted(self.starts, t, side="right") - 1, 0, len(self.starts) - 1)
        tau = np.maximum(t - self.starts[idx], 0.0)
        cs = self.consts
        g, gp, big_g = flow_coefficients_array(cs.alpha, cs.w2, cs.beta2, tau)
        x = self.x0[idx] + self.v0[idx] * g + self.c[idx] * big_g
        v = self.v0[idx] * gp + self.c[idx] * g
        return x.reshape(shape), v.reshape(shape)


# ---------------------------------------------------------------------------------------
# The simulator
# ---------------------------------------------------------------------------------------
def _sign(value: float) -> float:
    return 1.0 if value > 0.0 else (-1.0 if value < 0.0 else 0.0)


def sticks(sys: SampledOscillator, f_u: float, x: float) -> bool:
    """Stick test at rest: |f_u - k x| <= f_C within ``STICK_RTOL`` (MODEL.md §2.3, steps 1 and 3)."""
    kx = sys.k * x
    return abs(f_u - kx) <= sys.f_C + STICK_RTOL * (sys.f_C + abs(f_u) + abs(kx))


def held_force(sys: SampledOscillator, x_held: float, v_held: float) -> float:
    """f_u = -k_p x_held - k_d v_held [N], held over one period (thesis Eq. 2.34, PD form)."""
    return -sys.k_p * x_held - sys.k_d * v_held


def _is_permanent_stop(sys, x, v, x_held, v_held) -> bool:
    """Step 4: v_j = 0 and every force still to come passes the stick test at x_j."""
    if v != 0.0:
        return False
    if not sticks(sys, held_force(sys, x, 0.0), x):
        return False
    return sys.delay == 0 or sticks(sys, held_force(sys, x_held, v_held), x)


def _advance_period(sys, consts, x, v, f_u, t_start, pieces, events):
    """Advance (x, v) exactly over one sampling period under the held force f_u.

    Appends the pieces (start time, x0, v0, c) and the velocity zeros (t, x, stuck) it
    passes to ``pieces`` and ``events``; returns the state at the end of the period.
    """
    t_s = sys.t_s
    snap = SNAP_RTOL * t_s
    remaining = t_s
    elapsed = 0.0
    s = _sign(v)
    while remaining > 0.0:
        if s == 0.0:
            v = 0.0
            if sticks(sys, f_u, x):
                pieces.append((t_start + elapsed, x, 0.0, 0.0))
                return x, 0.0
            s = _sign(f_u - sys.k * x)
        c = (f_u - s * sys.f_C) / sys.m - consts.w2 * x
        pieces.append((t_start + elapsed, x, v, c))
        t_zero = first_velocity_zero(v, c, consts.alpha, consts.beta2)
        if t_zero >= remaining - snap:
            g, gp, big_g = flow_coefficients(consts.alpha, consts.w2, consts.beta2, remaining)
            x, v = x + v * g + c * big_g, v * gp + c * g
            if t_zero <= remaining + snap:  # the zero falls on the sampling instant
                events.append((t_start + t_s, x, sticks(sys, f_u, x)))
                v = 0.0
            return x, v
        g, gp, big_g = flow_coefficients(consts.alpha, consts.w2, consts.beta2, t_zero)
        x, v = x + v * g + c * big_g, 0.0
        elapsed += t_zero
        remaining = t_s - elapsed
        stuck = sticks(sys, f_u, x)
        events.append((t_start + elapsed, x, stuck))
        s = 0.0 if stuck else _sign(f_u - sys.k * x)
    return x, v


def _check_scalar(name, value):
    value = check_finite(name, value)
    if not isinstance(value, float):
        raise ValueError(f"{name} must be a single real number (use simulate_batch for arrays), "
                         f"got an array of shape {value.shape}")
    return value


def _check_initial(sys, x0, v0, x_prev, v_prev, scalar=True):
    check = _check_scalar if scalar else as_float_array
    x0 = check("x0", x0)
    v0 = check("v0", v0)
    if sys.delay == 0 and (x_prev is not None or v_prev is not None):
        raise ValueError("x_prev and v_prev are the sample held before t_0 and need delay=1; "
                         f"this system has delay={sys.delay}")
    x_prev = x0 if x_prev is None else check("x_prev", x_prev)
    v_prev = v0 if v_prev is None else check("v_prev", v_prev)
    return x0, v0, x_prev, v_prev


def _check_system(sys):
    if not isinstance(sys, SampledOscillator):
        raise ValueError(f"sys must be a SampledOscillator, got {type(sys).__name__}")


def simulate(sys: SampledOscillator, x0, v0=0.0, *, n_samples, x_prev=None, v_prev=None,
             divergence_factor=TRAJECTORY_DIVERGENCE_FACTOR) -> Trajectory:
    """Exact piecewise-analytical simulation of the sampled-data oscillator (the ground truth).

    m x'' + b x' + k x + f_C sgn(x') = f_u,j on [t_j, t_j + t_s), f_u,j = -k_p x_{j-d}
    - k_d v_{j-d} (thesis Eqs. 2.21/2.22/2.28 with damping, stiffness and PD gain), with
    the discrete-state evolution of thesis §2.3.2 (see the module docstring).

    Parameters
    ----------
    sys : SampledOscillator
        The system (any p, delay, b, k, k_d).
    x0 : float
        Initial position x(0) [m], finite.
    v0 : float, optional
        Initial velocity v(0) [m/s], finite.
    n_samples : int
        Number of sampling periods to simulate, >= 0.
    x_prev, v_prev : float, optional
        With delay=1: the sample (x_{-1}, v_{-1}) held on [0, t_s); default (x0, v0).
    divergence_factor : float, optional
        The run ends as diverged at the first sample with max(|x_j|, |v_j|/omega_loop) >
        divergence_factor * max(|x0|, |v0|/omega_loop, f0) (held sample included with
        delay=1) or with a non-finite state; 0 < divergence_factor < inf. The bound of
        ``simulate_batch``; the default ``TRAJECTORY_DIVERGENCE_FACTOR`` (1e100) only
        guards against overflow, ``divergence_factor=DIVERGENCE_FACTOR`` (1e3, from
        ``fricsym.simulation``) gives ``simulate_batch``'s default flags run by run.

    Returns
    -------
    Trajectory
        Arrays of shape (n_samples + 1,) — or (diverge_index + 1,) for a run that
        diverged (``diverged=True``; nothing past the bound is kept) — velocity zeros,
        stop flag/index, dense output.
    """
    _check_system(sys)
    n_samples = check_int("n_samples", n_samples, 0)
    x0, v0, x_held, v_held = _check_initial(sys, x0, v0, x_prev, v_prev)
    bound = _divergence_bound(sys, divergence_factor, x0, v0, x_held, v_held)
    consts = _PieceConstants.of(sys)
    xs = np.empty(n_samples + 1)
    vs = np.empty(n_samples + 1)
    forces = np.empty(n_samples)
    pieces: list = []
    events: list = []
    x, v = x0, v0
    xs[0], vs[0] = x, v
    stop_index = None
    diverge_index = None
    omega_loop = sys.omega_loop
    for j in range(n_samples):
        if _is_permanent_stop(sys, x, v, x_held, v_held):
            stop_index = j
            forces[j] = held_force(sys, x, 0.0) if sys.delay == 0 else held_force(sys, x_held, v_held)
            forces[j + 1:] = held_force(sys, x, 0.0)
            xs[j:] = x
            vs[j:] = 0.0
            pieces.append((j * sys.t_s, x, 0.0, 0.0))
            break
        f_u = held_force(sys, x, v) if sys.delay == 0 else held_force(sys, x_held, v_held)
        forces[j] = f_u
        x_held, v_held = x, v
        x, v = _advance_period(sys, consts, x, v, f_u, j * sys.t_s, pieces, events)
        xs[j + 1], vs[j + 1] = x, v
        size = max(abs(x), abs(v) / omega_loop)
        if not size <= bound or size == math.inf:  # "not <=" also catches NaN
            diverge_index = j + 1
            break
    else:
        if _is_permanent_stop(sys, x, v, x_held, v_held):
            stop_index = n_samples
    n_kept = n_samples if diverge_index is None else diverge_index
    if not pieces:
        pieces.append((0.0, x0, 0.0, 0.0) if v0 == 0.0 else (0.0, x0, v0, 0.0))
    starts, px, pv, pc = (np.array(col, dtype=float) for col in zip(*pieces))
    ev = list(zip(*events)) if events else ([], [], [])
    return Trajectory(
        system=sys,
        t=np.arange(n_kept + 1) * sys.t_s,
        x=xs[:n_kept + 1],
        v=vs[:n_kept + 1],
        force=forces[:n_kept],
        stopped=stop_index is not None,
        stop_index=stop_index,
        reversal_times=np.array(ev[0], dtype=float),
        reversal_positions=np.array(ev[1], dtype=float),
        reversal_sticks=np.array(ev[2], dtype=bool),
        method="exact",
        diverged=diverge_index is not None,
        diverge_index=diverge_index,
        _dense=_ExactPieces(consts, starts, px, pv, pc),
    )


def _divergence_bound(sys, divergence_factor, x0, v0, x_held, v_held) -> float:
    """divergence_factor * max(|x0|, |v0|/omega_loop, f0[, |x_held|, |v_held|/omega_loop]) [m] (as simulate_batch)."""
    divergence_factor = check_positive("divergence_factor", divergence_factor)
    if not isinstance(divergence_factor, float):
        raise ValueError("divergence_factor must be a single real number "
                         f"(valid range: 0 < divergence_factor < inf), got an array of shape "
                         f"{divergence_factor.shape}")
    omega_loop = sys.omega_loop
    scale = max(abs(x0), abs(v0) / omega_loop, sys.f0)
    if sys.delay == 1:
        scale = max(scale, abs(x_held), abs(v_held) / omega_loop)
    return divergence_factor * scale
