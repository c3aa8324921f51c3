"""One sampling period of m x'' + b x' + k x + f_C sgn(x') = f_u, exactly, for one run.

Within one sampling period the held force f_u is constant, so the motion is a sequence
of closed-form pieces of::

    m x'' + b x' + k x = f_u - s f_C,   s = sgn(x') = +-1,      or rest (x' = 0),

(the piecewise analytical solution of thesis §2.3, Eqs. 2.30-2.33, generalised to
b, k >= 0), with the discrete-state evolution of thesis §2.3.2:

1. at rest the body stays at rest for the period if |f_u - k x| <= f_C, else it starts
   with s = sgn(f_u - k x);
2. moving with sign s, the first velocity zero in the remaining period is found in
   closed form (every zero is found: after each one the next piece starts afresh);
3. at a zero it sticks for the rest of the period if |f_u - k x*| <= f_C (held force),
   otherwise it moves on with s = sgn(f_u - k x*) (a reversal);
4. it rests for good from sample j when v_j = 0 and the state is a fixed point (with the
   unit delay the held sample must pass the stick test as well).

Every piece is evaluated through g(tau) (impulse response of y'' + 2 alpha y' +
omega_0^2 y = 0, g(0) = 0, g'(0) = 1), g'(tau) and G(tau) = integral of g, so that
x(tau) = x0 + v0 g + c G and v(tau) = v0 g' + c g with c = (f - k x0)/m. They are
computed without cancellation in every regime: a Taylor series when alpha tau <= 1 and
omega_0 tau <= 1, expm1-type forms with the characteristic roots when over- or
critically damped, e^{-alpha tau} sin/cos forms when underdamped. The first velocity
zero is the first positive root of v e^{alpha tau} = v0 C + (c - alpha v0) tau S with
C, S = cosh, sinh/x (overdamped), 1, 1 (critical) or cos, sin/x (underdamped), in
closed form with atan/log1p: accurate to a few ulps, no iteration, no missed zero.

Why this module looks the way it does: these functions are the *only* implementation
of the period logic. ``fricsym.simulation.simulate`` calls them as plain Python, and
``fricsym.engines.numba_engine`` compiles the very same function objects with
``numba.njit`` (so only floats, ints, bools, named tuples and float arrays, and only
``math``). The recording (pieces and velocity zeros for ``Trajectory``) goes into a
caller-given float array ``rec`` of rows ``(kind, t, x, v, c)`` when the argument
``record`` is True; the compiled kernels pass False (a literal: their machine code holds no
record path), so the compiled batch path and the recording scalar path run the same step.

The loop variants beyond the thesis live here too, in the same functions (every
simulator follows them):

* stiction f_S >= f_C: the stick tests (at rest, at a velocity zero) compare with f_S,
  the sliding friction stays f_C (``step_interval``'s ``f_stick``);
* integral action k_i: I_j = I_{j-1} + t_s y_j, f_u,j = -k_p y_j - k_d v_j - k_i I_j
  (``controller_forces``);
* computation latency tau in [0, t_s] (delay 0): f_u,j acts on [t_j + tau, t_{j+1} + tau),
  so a period is two sub-intervals, the old force f_u,{j-1} on [t_j, t_j + tau) and the
  new one after it (``advance_sample``); tau = t_s is the unit delay;
* the mid-riser quantiser y = q(x) = Delta (floor(x/Delta) + 1/2) on the sampled position,
  the held pre-start sample included (``quantise``, the package's one quantiser);
* a reference r_j = r_0 + V t_j (a ramp; a constant target for V = 0), friction
  compensation f_hat_C sgn(v_hat) and the velocity estimate v_hat (the measured v_j, or the
  difference (y_j - y_{j-1})/t_s): e_j = r_j - y_j, f_u,j = k_p e_j + k_d (V - v_hat_j) +
  k_i I_j + f_hat_C sgn(v_hat_j) (``control_law``). The integral the step carries is
  I_y = t_s sum (y_i - r_i) = -I_e (the sign of the thesis' f_u = -k_p y - ...), and the
  held sample carries its velocity *estimate* (v_held = v_hat_{j-1}).

The constants of a system travel in two named tuples: ``PeriodConstants`` (the plant and
the flow coefficients of a whole period) and ``VariantConstants`` (f_S, k_i, Delta, tau and
the flow coefficients of the two sub-intervals of a latency, the compensation, the velocity
estimate and the reference). With f_S = f_C, k_i = 0, Delta = 0, tau = 0, no compensation,
the measured velocity and the target 0 every operation of the loop is that of the thesis' plain loop (bit for
bit): the plain loop is not a second code path.

Imports nothing of fricsym, no numpy, no sympy (``typing.NamedTuple`` only, which numba
compiles as a tuple with names).
"""

from __future__ import annotations

import math
from typing import NamedTuple

__all__ = [
    "DIVERGENCE_FACTOR",
    "MAX_PIECES",
    "REC_EVENT",
    "REC_EVENT_STUCK",
    "REC_PIECE",
    "REC_WIDTH",
    "SERIES_TERMS",
    "SNAP_RTOL",
    "STICK_RTOL",
    "PeriodConstants",
    "VariantConstants",
    "advance_sample",
    "controller_forces",
    "control_law",
    "escaped",
    "first_velocity_zero",
    "flow_coefficients",
    "period_constants",
    "quantise",
    "reference_at",
    "rests_for_good",
    "sign",
    "splits_period",
    "step_interval",
    "sticks",
    "variant_constants",
    "velocity_estimate",
]

STICK_RTOL = 1e-12
"""Relative tolerance of the stick test |f_u - k x| <= f_C + STICK_RTOL (f_C + |f_u| + |k x|).

Exact ties (a start exactly on the stick boundary, x0 = f0) then stick, as the
set-valued Coulomb law says, despite rounding in f_u and k x."""

SNAP_RTOL = 1e-12
"""A velocity zero within SNAP_RTOL * t_s of the period end is placed on the sampling instant."""

MAX_PIECES = 100_000
"""More velocity zeros than this in one period means a bug (a stiff spring gives about
omega_0 t_s/pi of them); the step then reports failure."""

DIVERGENCE_FACTOR = 1e3
"""Default divergence bound of ``simulate`` and ``simulate_batch``: a run has diverged once
max(|x_j|, |v_j|/omega_loop) > DIVERGENCE_FACTOR * max(|x0|, |v0|/omega_loop, f0)."""

SERIES_TERMS = 26
"""Terms of the Taylor series of (g, g', G): |terms| <= 2^n/n! there, 2^26/26! < 1e-18."""

REC_WIDTH = 5
"""Columns of a record row: (kind, t [s], x [m], v [m/s], c [m/s^2])."""
REC_PIECE = 0.0
"""Record kind: a closed-form piece starting at t from (x, v) with constant c."""
REC_EVENT = 1.0
"""Record kind: a velocity zero at (t, x) after which the body moves on."""
REC_EVENT_STUCK = 2.0
"""Record kind: a velocity zero at (t, x) at which the held force cannot move the body."""


def sign(value):
    """sgn(value) as a float, sgn(0) = 0."""
    if value > 0.0:
        return 1.0
    if value < 0.0:
        return -1.0
    return 0.0


def sticks(f_u, x, k, f_C):
    """Stick test at rest: |f_u - k x| <= f_C within ``STICK_RTOL`` (steps 1, 3 and 4).

    With stiction the callers pass the static level f_S as ``f_C``."""
    kx = k * x
    return abs(f_u - kx) <= f_C + STICK_RTOL * (f_C + abs(f_u) + abs(kx))


def _phi1(z):
    """phi_1(z) = (e^z - 1)/z, phi_1(0) = 1, without cancellation."""
    if z != 0.0:
        return math.expm1(z) / z
    return 1.0


def flow_coefficients(alpha, w2, beta2, tau):
    """Return (g, g', G) of y'' + 2 alpha y' + w2 y = 0 at elapsed time tau >= 0.

    g is the impulse response (g(0) = 0, g'(0) = 1) and G its integral from 0. A piece of
    m x'' + b x' + k x = f starting at (x0, v0) is x = x0 + v0 g + c G, v = v0 g' + c g
    with c = f/m - w2 x0. Accurate to a few ulps of the natural scales (tau, 1, tau^2)
    in every regime.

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
        rho_prev = 0.0
        rho = 1.0  # rho_n = d_n tau^(n-1)/n!, d_n the Taylor coefficients of g
        sum_g = 1.0
        sum_gp = 1.0
        sum_big_g = 0.5
        for n in range(2, SERIES_TERMS + 2):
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


def first_velocity_zero(v0, c, alpha, beta2, horizon=math.inf):
    """First time tau > 0 at which v(tau) = v0 g'(tau) + c g(tau) vanishes (inf if never).

    ``horizon`` [s]: the caller only needs zeros up to this time; a zero that certainly
    lies beyond it may be returned as inf (the parabolic and critical case then skip the
    division: |v0| > |c + r1 v0| horizon (1 + 1e-11) puts tau = rho past it for certain,
    the rounding of either side being ~1e-16).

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
        r1 = 0.0
        if alpha + beta > 0.0:
            r1 = -max(alpha * alpha - beta2, 0.0) / (alpha + beta)  # omega_0^2 = alpha^2 - beta2
        denominator = c + r1 * v0
        if denominator == 0.0:
            return math.inf
        if (v0 > 0.0) == (denominator > 0.0):
            return math.inf  # rho = -v0/denominator <= 0: the exponentials never balance
        if beta == 0.0:
            if abs(v0) > abs(denominator) * horizon * (1.0 + 1e-11):
                return math.inf
            return -v0 / denominator
        rho = -v0 / denominator
        y = 2.0 * beta * rho
        if y > 1e15:  # log1p(y) = log(y) to rounding; in logs so that rho may overflow
            return (math.log(2.0 * beta) + math.log(abs(v0)) - math.log(abs(denominator))) / (2.0 * beta)
        if y > 1.0:
            return math.log1p(y) / (2.0 * beta)
        if y != 0.0:
            return rho * math.log1p(y) / y
        return rho
    omega = math.sqrt(-beta2)
    q = c - alpha * v0
    if v0 == 0.0:
        if q != 0.0:
            return math.pi / omega
        return math.inf
    if q == 0.0:
        return 0.5 * math.pi / omega
    u = omega * (-v0 / q)  # may overflow to +-inf: atan(+-inf) = +-pi/2 is the right limit
    # decide the quarter by the signs, not by u: for a subnormal v0, u underflows to 0 and
    # the first zero (at ~0, the speed only falls) must not become the next one at pi/omega
    if (v0 > 0.0) != (q > 0.0):
        return math.atan(u) / omega
    return (math.pi + math.atan(u)) / omega


class PeriodConstants(NamedTuple):
    """The per-system constants every step takes (``period_constants``)."""

    m: float  # mass [kg]
    f_C: float  # Coulomb (sliding) friction [N]
    k: float  # physical stiffness [N/m]
    t_s: float  # sampling time [s]
    alpha: float  # b/(2m) [1/s]
    w2: float  # omega_0^2 = k/m [1/s^2]
    beta2: float  # alpha^2 - omega_0^2 [1/s^2]
    g: float  # g(t_s) [s]
    gp: float  # g'(t_s) [1]
    big_g: float  # G(t_s) [s^2]


class VariantConstants(NamedTuple):
    """The per-system constants of the loop variants (``variant_constants``)."""

    f_S: float  # static friction, the stick level [N] (f_C without stiction)
    k_i: float  # integral gain [N/(m s)]
    quantum: float  # quantum Delta of the mid-riser quantiser [m] (0: exact samples)
    latency: float  # tau [s], in [0, t_s]
    g_a: float  # g, g', G at tau: the first sub-interval of a latency period
    gp_a: float
    big_g_a: float
    g_b: float  # g, g', G at t_s - tau: the second sub-interval
    gp_b: float
    big_g_b: float
    compensation: float  # f_hat_C [N] >= 0 of the term f_hat_C sgn(v_hat) (0: none)
    difference: float  # 1.0: v_hat_j = (y_j - y_{j-1})/t_s; 0.0: v_hat_j = v_j (measured)
    r_start: float  # reference r_j = r_start + r_velocity t_j [m] (0, 0: the target 0)
    r_velocity: float  # [m/s]; also the reference's rate r'_j in the D term


def period_constants(m, f_C, b, k, t_s):
    """The ``PeriodConstants`` of a system: (m, f_C, k, t_s, alpha, w2, beta2, g, g', G at t_s).

    alpha = b/(2m), w2 = omega_0^2 = k/m and beta2 = alpha^2 - w2, factorised as
    (alpha - omega_0)(alpha + omega_0) to avoid cancellation near the critical case.
    (g, g', G) at the full period are computed once: a period without a velocity zero is
    a single piece of length exactly t_s.
    """
    alpha = b / (2.0 * m)
    w2 = k / m
    omega0 = math.sqrt(w2)
    beta2 = (alpha - omega0) * (alpha + omega0)
    g_ts, gp_ts, big_g_ts = flow_coefficients(alpha, w2, beta2, t_s)
    return PeriodConstants(m, f_C, k, t_s, alpha, w2, beta2, g_ts, gp_ts, big_g_ts)


def _record(rec, n_rec, kind, t, x, v, c):
    """Write one record row if it fits; always count it (the caller grows ``rec`` and redoes)."""
    if n_rec < rec.shape[0]:
        rec[n_rec] = (kind, t, x, v, c)
    return n_rec + 1


def step_interval(x, v, f_u, t_start, duration, g_d, gp_d, big_g_d, f_stick, pc, record, rec, n_rec):
    """Advance (x, v) exactly over ``duration`` [s] under the constant force f_u [N].

    The discrete-state evolution of the module docstring on [t_start, t_start + duration):
    sliding with the kinetic level f_C, sticking at rest while |f_u - k x| <= ``f_stick``
    (f_S; f_C for Coulomb friction). (g_d, gp_d, big_g_d) are ``flow_coefficients`` at
    ``duration``, precomputed: an interval without a velocity zero is one piece (for a whole
    period: ``pc.t_s, pc.g, pc.gp, pc.big_g``). A velocity zero within ``SNAP_RTOL`` t_s of
    the end is placed on it.

    Parameters
    ----------
    x, v : float
        State at t_start [m], [m/s].
    f_u : float
        Held force [N].
    t_start : float
        Time of the start [s] (only for the records).
    pc : PeriodConstants
        The system's ``period_constants``.
    record : bool
        Record the pieces and velocity zeros into ``rec`` (False: ``rec`` is not touched).
    rec : float array, shape (capacity, REC_WIDTH)
        Record buffer: rows (kind, t, x, v, c); with zero rows nothing is recorded.
    n_rec : int
        Rows already used.

    Returns
    -------
    x, v : float
        State at t_start + duration (v exactly 0 where the body is at rest).
    n_rec : int
        Rows used now; more than ``rec.shape[0]`` means the buffer was too small (redo).
    ok : bool
        False after ``MAX_PIECES`` velocity zeros in the interval.
    """
    m, f_C, k, t_s, alpha, w2, beta2, _, _, _ = pc
    record = record and rec.shape[0] > 0
    snap = SNAP_RTOL * t_s
    remaining = duration
    elapsed = 0.0
    s = sign(v)
    for _ in range(MAX_PIECES):
        if s == 0.0:
            v = 0.0
            if sticks(f_u, x, k, f_stick):
                if record:
                    n_rec = _record(rec, n_rec, REC_PIECE, t_start + elapsed, x, 0.0, 0.0)
                return x, 0.0, n_rec, True
            s = sign(f_u - k * x)
        c = (f_u - s * f_C) / m - w2 * x
        if record:
            n_rec = _record(rec, n_rec, REC_PIECE, t_start + elapsed, x, v, c)
        t_zero = first_velocity_zero(v, c, alpha, beta2, remaining + snap)
        if t_zero >= remaining - snap:  # the next zero is beyond (or snaps onto) the end of the interval
            if elapsed == 0.0:  # remaining == duration exactly
                g, gp, big_g = g_d, gp_d, big_g_d
            else:
                g, gp, big_g = flow_coefficients(alpha, w2, beta2, remaining)
            x_new = x + v * g + c * big_g
            v_new = v * gp + c * g
            if t_zero <= remaining + snap:  # the zero falls on the end of the interval
                v_new = 0.0
                if record:
                    kind = REC_EVENT_STUCK if sticks(f_u, x_new, k, f_stick) else REC_EVENT
                    n_rec = _record(rec, n_rec, kind, t_start + duration, x_new, 0.0, 0.0)
            return x_new, v_new, n_rec, True
        g, gp, big_g = flow_coefficients(alpha, w2, beta2, t_zero)
        x = x + v * g + c * big_g
        v = 0.0
        elapsed += t_zero
        remaining = duration - elapsed
        stuck = sticks(f_u, x, k, f_stick)
        if record:
            n_rec = _record(rec, n_rec, REC_EVENT_STUCK if stuck else REC_EVENT, t_start + elapsed, x, 0.0, 0.0)
        if stuck:
            s = 0.0
        else:
            s = sign(f_u - k * x)
    return x, v, n_rec, False


def variant_constants(pc, f_S, k_i, quantum, latency, compensation=0.0, difference=False, r_start=0.0, r_velocity=0.0):
    """The ``VariantConstants`` of a system: (f_S, k_i, Delta, tau, g, g', G at tau,
    g, g', G at t_s - tau, f_hat_C, difference, r_0, V).

    f_S [N] static friction (>= f_C), k_i [N/(m s)] integral gain, Delta [m] quantum
    (0: no quantiser), tau [s] latency in [0, t_s], f_hat_C [N] >= 0 friction compensation,
    ``difference`` True for the differenced velocity estimate, r_0 [m] and V [m/s] the
    reference r_j = r_0 + V t_j. The flow coefficients of the two sub-intervals of a period
    with latency are computed once, like those of the period.
    """
    g_a, gp_a, big_g_a = flow_coefficients(pc.alpha, pc.w2, pc.beta2, latency)
    g_b, gp_b, big_g_b = flow_coefficients(pc.alpha, pc.w2, pc.beta2, pc.t_s - latency)
    return VariantConstants(
        f_S,
        k_i,
        quantum,
        latency,
        g_a,
        gp_a,
        big_g_a,
        g_b,
        gp_b,
        big_g_b,
        compensation,
        1.0 if difference else 0.0,
        r_start,
        r_velocity,
    )


def quantise(x, quantum):
    """y = q(x) = Delta (floor(x/Delta) + 1/2) [m], the mid-riser quantiser; y = x for Delta = 0.

    The package's one quantiser: the numpy engine evaluates this function over arrays
    (``engines.numpy_engine.quantise_array``), the reference integrators and the peers call it."""
    if quantum == 0.0:
        return x
    return quantum * (math.floor(x / quantum) + 0.5)


def reference_at(t, r_start, r_velocity):
    """r(t) = r_start + r_velocity t [m], the reference at time t [s] (the constant r_start when
    r_velocity = 0, without a product: the target 0 stays exactly 0)."""
    if r_velocity == 0.0:
        return r_start
    return r_start + r_velocity * t


def velocity_estimate(y, v, x_held, t_s, vc):
    """v_hat_j [m/s]: the measured v_j, or (``vc.difference``) (y_j - y_{j-1})/t_s with
    y_{j-1} = q(x_held), x_held the previous sample (x_prev before t_0)."""
    if vc.difference != 0.0:
        return (y - quantise(x_held, vc.quantum)) / t_s
    return v


def control_law(y, v_hat, integral, k_p, k_d, k_i, r, r_rate, compensation):
    """f = -k_p (y - r) - k_d (v_hat - r') - k_i I_y + f_hat_C sgn(v_hat) [N].

    The controller on a (quantised) sample y [m], a velocity estimate v_hat [m/s], the
    integral I_y = t_s sum (y_i - r_i) [m s] (= -I of e = r - y), the reference r [m] and its
    rate r' [m/s]: k_p e + k_d (r' - v_hat) + k_i I_e + f_hat_C sgn(v_hat). With r = r' = 0
    the subtractions are exact (y - 0 = y): the operations of f = -k_p y - k_d v - k_i I.
    """
    f = -k_p * (y - r) - k_d * (v_hat - r_rate)
    if k_i != 0.0:
        f -= k_i * integral
    if compensation != 0.0:
        f += compensation * sign(v_hat)
    return f


def controller_forces(x, v, x_held, v_held, integral, k_p, k_d, t, t_s, vc):
    """The controller at sample j (time t = t_j [s]): (f_old, f_new, I_j, v_hat_j).

    I_j = I_{j-1} + t_s (y_j - r_j) with y = q(x) (``integral`` is I_{j-1}; the pre-start sample
    has I = 0); f_new = f_u,j (``control_law`` on y_j, v_hat_j, I_j, r_j); f_old = f_u,{j-1}
    from the held sample (x_held, v_held = its velocity estimate) and r_{j-1} = r(t - t_s):
    the force of the unit delay, and the one still acting during a latency.
    """
    k_i, quantum, compensation, r_velocity = vc.k_i, vc.quantum, vc.compensation, vc.r_velocity
    y = quantise(x, quantum)
    r = reference_at(t, vc.r_start, r_velocity)
    v_hat = velocity_estimate(y, v, x_held, t_s, vc)
    integral_new = integral + t_s * (y - r)
    f_new = control_law(y, v_hat, integral_new, k_p, k_d, k_i, r, r_velocity, compensation)
    f_old = control_law(
        quantise(x_held, quantum),
        v_held,
        integral,
        k_p,
        k_d,
        k_i,
        reference_at(t - t_s, vc.r_start, r_velocity),
        r_velocity,
        compensation,
    )
    return f_old, f_new, integral_new, v_hat


def rests_for_good(x, v, x_held, v_held, integral, k_p, k_d, delay, k, vc):
    """Step 4: at sample j the body rests for good (``integral`` = I_{j-1}; ``vc``: VariantConstants).

    v_j = 0 and every force still to come passes the stick test |f - k x_j| <= f_S: the
    force of sample j at rest, f_rest = k_p (r - y_j) - k_i I_j (later samples repeat it), and,
    with the unit delay or a latency, the old force f_u,{j-1} that still acts first. With
    integral action the forces repeat only when y_j = r (otherwise the integral grows
    until it breaks the body loose): with k_i > 0 a run rests for good only at y_j = r,
    which a mid-riser quantiser (|y| >= Delta/2) never gives at r = 0. A ramp (V != 0)
    never rests; with the differenced estimate the sample must also repeat the previous
    one (v_hat_j = 0: later estimates are 0 at rest).
    """
    if v != 0.0:
        return False
    if vc.r_velocity != 0.0:
        return False
    f_S, k_i, quantum, tau, r, compensation = vc.f_S, vc.k_i, vc.quantum, vc.latency, vc.r_start, vc.compensation
    y = quantise(x, quantum)
    if k_i != 0.0 and y - r != 0.0:
        return False
    if vc.difference != 0.0 and y != quantise(x_held, quantum):
        return False
    # I_j = I_{j-1} + t_s * 0 = ``integral``
    if not sticks(control_law(y, 0.0, integral, k_p, k_d, k_i, r, 0.0, compensation), x, k, f_S):
        return False
    if delay == 0 and tau == 0.0:
        return True
    return sticks(
        control_law(quantise(x_held, quantum), v_held, integral, k_p, k_d, k_i, r, 0.0, compensation), x, k, f_S
    )


def splits_period(delay, tau, t_s):
    """True when a latency 0 < tau < t_s splits the period into two intervals (delay 0 only;
    tau = t_s is the unit delay)."""
    return delay == 0 and tau > 0.0 and tau < t_s


def advance_sample(x, v, x_held, v_held, integral, k_p, k_d, delay, t_start, pc, vc, split, record, rec, n_rec):
    """One sample of the loop, with its variants (stiction, integral, latency, quantiser, reference,
    compensation, velocity estimate).

    The controller (``control_law`` on y = q(x), v_hat and r_j = r(t_start)) gives f_old =
    f_u,{j-1}, f_new = f_u,j and I_j. Unit delay (or tau = t_s): f_old over the whole period.
    Latency (``split``, i.e. ``splits_period``): f_old on [t_j, t_j + tau), f_new on
    [t_j + tau, t_{j+1}). Otherwise f_new over the whole period. The stick level is f_S
    throughout. ``split`` is an argument so that the compiled kernels can freeze it, as
    ``record`` (``step_interval``). ``t_start`` = t_j [s] (the reference's time; the records').

    Returns (x, v, x_held, v_held, I_j, f_u, n_rec, ok): the state at t_{j+1}, the sample
    held for the next period (delay, latency or the differenced estimate: x_j and v_hat_j),
    the integral I_j, the control force f_u,j of this sample (the unit delay's applies
    f_u,{j-1}: that one is returned) [N], and as ``step_interval``.
    """
    t_s = pc.t_s
    f_S, k_i, quantum, tau = vc.f_S, vc.k_i, vc.quantum, vc.latency
    compensation, r_velocity = vc.compensation, vc.r_velocity
    y = quantise(x, quantum)
    r = reference_at(t_start, vc.r_start, r_velocity)
    v_hat = velocity_estimate(y, v, x_held, t_s, vc)
    integral_new = integral + t_s * (y - r)
    f_new = control_law(y, v_hat, integral_new, k_p, k_d, k_i, r, r_velocity, compensation)
    if split:  # latency: the old force f_u,{j-1} until t_j + tau, then the new one; first, so that a
        # compiled latency kernel (split frozen True) holds only this path
        f_old = control_law(
            quantise(x_held, quantum),
            v_held,
            integral,
            k_p,
            k_d,
            k_i,
            reference_at(t_start - t_s, vc.r_start, r_velocity),
            r_velocity,
            compensation,
        )
        x_held = x
        v_held = v_hat
        x, v, n_rec, ok = step_interval(
            x, v, f_old, t_start, tau, vc.g_a, vc.gp_a, vc.big_g_a, f_S, pc, record, rec, n_rec
        )
        if ok:
            x, v, n_rec, ok = step_interval(
                x, v, f_new, t_start + tau, t_s - tau, vc.g_b, vc.gp_b, vc.big_g_b, f_S, pc, record, rec, n_rec
            )
        return x, v, x_held, v_held, integral_new, f_new, n_rec, ok
    f_u = f_new
    if delay != 0 or tau > 0.0:  # the unit delay (2.21), or tau = t_s: the old force over the period
        f_u = control_law(
            quantise(x_held, quantum),
            v_held,
            integral,
            k_p,
            k_d,
            k_i,
            reference_at(t_start - t_s, vc.r_start, r_velocity),
            r_velocity,
            compensation,
        )  # f_u,{j-1}
    if delay != 0 or tau > 0.0 or vc.difference != 0.0:  # the sample the next period holds (or differences)
        x_held = x
        v_held = v_hat
    x, v, n_rec, ok = step_interval(x, v, f_u, t_start, t_s, pc.g, pc.gp, pc.big_g, f_S, pc, record, rec, n_rec)
    if delay != 0:
        return x, v, x_held, v_held, integral_new, f_u, n_rec, ok
    return x, v, x_held, v_held, integral_new, f_new, n_rec, ok


def escaped(x, v, bound, omega_loop):
    """Divergence test: max(|x|, |v|/omega_loop) > bound, or a non-finite state ("not <=" catches NaN)."""
    return not (abs(x) <= bound and abs(v) / omega_loop <= bound)
