"""The exact period step vectorised over runs with numpy: the engine that needs nothing else.

The same closed forms, branches, tolerances and order of floating-point operations as the
scalar core ``fricsym.core.period`` (``flow_coefficients``, ``first_velocity_zero``,
``sticks``, ``step_interval``), regime by regime over arrays, so it equals the core run by
run to rounding (numpy's vs libm's transcendental functions: ulps; the parabolic case
b = k = 0 bit for bit). One step serves every model class: for b = k = 0 the pieces are
parabolas and there is at most one velocity zero per period, which the same loop
handles in one extra pass. No sympy here.

With ``jumps`` the runs of the plain loop skip their sliding stretches in closed form as in
the numba engine (``core.jump``, the same generated kernels evaluated over arrays,
``sliding_jump_array``): each run then keeps its own sample index.

One source where the core's code is branch-free per value: the stick test is
``core.period.sticks`` itself (``abs`` and arithmetic work on arrays), and the quantiser and
the controller are the core's ``quantise`` and ``controller_forces`` run over arrays (their
code objects with numpy's ``floor``). Two forms stay where the scalar core branches per run
(which regime, how many velocity zeros, early returns): ``flow_coefficients_array``,
``first_velocity_zero_array``, ``step_period_array``, ``advance_sample_array`` and
``rests_for_good_array`` follow the core's branches as masks. A per-run Python call of the
scalar core would cost ~100x the vectorised pass; the tests pin both forms equal
(``tests/test_simulation_batch.py``, ``tests/test_batch_engines.py``: bit for bit for
b = k = 0, to libm-vs-numpy ulps otherwise).
"""

from __future__ import annotations

import math
import types
from typing import Literal, cast

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .._validation import FloatArray, FloatOrArray
from ..core import _generated_jump, period
from ..core.jump import JUMP_MARGIN, MIN_DEVIATION, half_cycle_samples, jumps_apply
from ..core.period import MAX_PIECES, SERIES_TERMS, SNAP_RTOL, PeriodConstants, VariantConstants

__all__ = [
    "flow_coefficients_array",
    "first_velocity_zero_array",
    "sticks_array",
    "step_period_array",
    "quantise_array",
    "controller_forces_array",
    "advance_sample_array",
    "rests_for_good_array",
    "sliding_jump_array",
    "run_chunk",
    "advance_arrays",
    "NUMPY_MIN_HALF_CYCLE_SAMPLES",
]

NUMPY_MIN_HALF_CYCLE_SAMPLES = 8.0
"""Runs whose half cycle lasts fewer samples are stepped by this engine. Its cost is per
iteration of the Python loop (a period for all runs at once), and a jump takes the place of
the periods up to JUMP_MARGIN + 1 before the reversal: the measured crossover is 7-8 samples
per half cycle (0.96x at 7, 1.09x at 8, 1.36x at 10; the numba engine's, per run, is
``core.jump.MIN_HALF_CYCLE_SAMPLES`` = 20)."""


def flow_coefficients_array(
    alpha: float, w2: float, beta2: float, tau: ArrayLike
) -> tuple[FloatArray, FloatArray, FloatArray]:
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
        for n in range(2, SERIES_TERMS + 2):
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


def _phi1_array(z: FloatArray) -> FloatArray:
    out = np.ones_like(z)
    nonzero = z != 0.0
    out[nonzero] = np.expm1(z[nonzero]) / z[nonzero]
    return out


def first_velocity_zero_array(v0: ArrayLike, c: ArrayLike, alpha: float, beta2: float) -> FloatArray:
    """Vectorised ``first_velocity_zero`` (same closed forms, same branches)."""
    v0 = np.asarray(v0, dtype=float)
    c = np.asarray(c, dtype=float)
    v0, c = np.broadcast_arrays(v0, c)
    with np.errstate(over="ignore", under="ignore"):  # overflow to inf = "no zero in reach"
        return _first_velocity_zero_array(v0, c, alpha, beta2)


def _first_velocity_zero_array(v0: FloatArray, c: FloatArray, alpha: float, beta2: float) -> FloatArray:
    out = np.full(v0.shape, np.inf)
    moving = v0 != 0.0
    if beta2 >= 0.0:
        beta = math.sqrt(beta2)
        r1 = -max(alpha * alpha - beta2, 0.0) / (alpha + beta) if alpha + beta > 0.0 else 0.0
        denominator = c + r1 * v0
        ok = moving & (denominator != 0.0) & ((v0 > 0.0) != (denominator > 0.0))
        rho = -v0[ok] / denominator[ok]
        tz = rho.copy()
        if beta > 0.0:
            y = 2.0 * beta * rho
            huge = y > 1e15
            tz[huge] = (math.log(2.0 * beta) + np.log(np.abs(v0[ok][huge])) - np.log(np.abs(denominator[ok][huge]))) / (
                2.0 * beta
            )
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


sticks_array = period.sticks
"""``core.period.sticks`` itself: |f_u - k x| <= f_C + STICK_RTOL (f_C + |f_u| + |k x|), also over arrays."""


def step_period_array(
    x: ArrayLike,
    v: ArrayLike,
    f_u: ArrayLike,
    pc: PeriodConstants,
    duration: float | None = None,
    f_stick: float | None = None,
) -> tuple[FloatArray, FloatArray]:
    """One sampling period of m x'' + b x' + k x + f_C sgn(x') = f_u, exactly, for arrays.

    ``core.period.step_interval`` over arrays (without records): every run is advanced piece
    by piece (closed-form pieces, closed-form first velocity zero, stick test with the held
    force) until it reaches the sampling instant; runs with more velocity zeros take more
    passes.

    Parameters
    ----------
    x, v, f_u : ndarray
        Sampled state (x_j [m], v_j [m/s]) and held force f_u,j [N], one entry per run.
    pc : PeriodConstants
        ``core.period.period_constants`` of the system.
    duration : float, optional
        Length of the interval [s] (``core.period.step_interval``); default the period t_s.
    f_stick : float, optional
        Stick level [N] (the static friction f_S); default f_C.

    Returns
    -------
    x_next, v_next : ndarray
        The state at the end of the interval (new arrays).
    """
    m, f_C, k, t_s, alpha, w2, beta2, _, _, _ = pc
    duration = t_s if duration is None else duration
    f_stick = f_C if f_stick is None else f_stick
    snap = SNAP_RTOL * t_s
    x = np.array(x, dtype=float)
    v = np.array(v, dtype=float)
    f_u = np.asarray(f_u, dtype=float)
    s = np.sign(v)
    elapsed = np.zeros_like(x)
    remaining = np.full_like(x, duration)
    live = np.flatnonzero(np.ones(x.shape, dtype=bool))
    for _ in range(MAX_PIECES):
        if live.size == 0:
            return x, v
        xi, vi, si, fi = x[live], v[live], s[live], f_u[live]
        at_rest = si == 0.0
        vi[at_rest] = 0.0
        stays = at_rest & sticks_array(fi, xi, k, f_stick)
        v[live[stays]] = 0.0
        starts = at_rest & ~stays
        si[starts] = np.sign(fi[starts] - k * xi[starts])
        moving = ~stays
        live, xi, vi, si, fi = live[moving], xi[moving], vi[moving], si[moving], fi[moving]
        rem = remaining[live]
        c = (fi - si * f_C) / m - w2 * xi
        t_zero = first_velocity_zero_array(vi, c, alpha, beta2)
        done = t_zero >= rem - snap  # the next zero is beyond (or snaps onto) the sampling instant
        tau = np.where(done, rem, t_zero)
        g, gp, big_g = flow_coefficients_array(alpha, w2, beta2, tau)
        x_new = xi + vi * g + c * big_g
        v_new = np.where(done & (t_zero > rem + snap), vi * gp + c * g, 0.0)
        x[live] = x_new
        v[live] = v_new
        cont = ~done
        live = live[cont]
        x_zero, f_zero = x_new[cont], fi[cont]
        elapsed[live] += t_zero[cont]
        remaining[live] = duration - elapsed[live]
        stuck = sticks_array(f_zero, x_zero, k, f_stick)
        s[live] = np.where(stuck, 0.0, np.sign(f_zero - k * x_zero))
    raise RuntimeError(f"more than {MAX_PIECES} velocity zeros in one period")


def _over_arrays(name: str, **names: object) -> types.FunctionType:
    """The core function ``name`` (``core.period``) over arrays: its code object, with ``math.floor``
    looked up as numpy's and the core functions it calls replaced by ``names``."""
    function = getattr(period, name)
    namespace = dict(vars(period), math=types.SimpleNamespace(floor=np.floor), **names)
    return types.FunctionType(function.__code__, namespace, f"{name}_array")


quantise_array = _over_arrays("quantise")
"""``core.period.quantise`` over arrays: y = Delta (floor(x/Delta) + 1/2), y = x for Delta = 0."""

control_law_array = _over_arrays("control_law", sign=np.sign)
"""``core.period.control_law`` over arrays (sgn as numpy's)."""

velocity_estimate_array = _over_arrays("velocity_estimate", quantise=quantise_array)
"""``core.period.velocity_estimate`` over arrays."""

controller_forces_array = _over_arrays(
    "controller_forces",
    quantise=quantise_array,
    control_law=control_law_array,
    velocity_estimate=velocity_estimate_array,
)
"""``core.period.controller_forces`` over arrays: (f_old, f_new, I_j, v_hat_j)."""


def advance_sample_array(
    x: FloatArray,
    v: FloatArray,
    x_held: FloatArray,
    v_held: FloatArray,
    integral: FloatArray,
    k_p: FloatOrArray,
    k_d: FloatOrArray,
    delay: int,
    pc: PeriodConstants,
    vc: VariantConstants,
    t: float | NDArray[np.floating] = 0.0,
) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray, FloatArray]:
    """Vectorised ``core.period.advance_sample`` (without records); ``t``: t_j [s] (scalar or per run).

    Returns (x, v, x_held, v_held, I_j) after one sample: new arrays.
    """
    t_s = pc.t_s
    f_S, tau = vc.f_S, vc.latency
    f_old, f_new, integral, v_hat = controller_forces_array(x, v, x_held, v_held, integral, k_p, k_d, t, t_s, vc)
    if delay != 0 or tau >= t_s:
        x_next, v_next = step_period_array(x, v, f_old, pc, t_s, f_S)
    elif tau > 0.0:
        x_next, v_next = step_period_array(x, v, f_old, pc, tau, f_S)
        x_next, v_next = step_period_array(x_next, v_next, f_new, pc, t_s - tau, f_S)
    else:
        x_next, v_next = step_period_array(x, v, f_new, pc, t_s, f_S)
    if delay != 0 or tau > 0.0 or vc.difference != 0.0:
        x_held, v_held = x, (v if vc.difference == 0.0 else v_hat)
    return x_next, v_next, x_held, v_held, integral


def rests_for_good_array(
    x: FloatArray,
    v: FloatArray,
    x_held: FloatArray,
    v_held: FloatArray,
    integral: FloatArray,
    k_p: FloatOrArray,
    k_d: FloatOrArray,
    delay: int,
    k: float,
    vc: VariantConstants,
) -> NDArray[np.bool_]:
    """Vectorised ``core.period.rests_for_good``."""
    f_S, k_i, quantum, tau, r, compensation = vc.f_S, vc.k_i, vc.quantum, vc.latency, vc.r_start, vc.compensation
    y = quantise_array(x, quantum)
    fixed = v == 0.0
    if vc.r_velocity != 0.0:  # a ramp never rests
        fixed &= False
    f_rest = control_law_array(y, 0.0, integral, k_p, k_d, k_i, r, 0.0, compensation)
    if k_i != 0.0:
        fixed &= y - r == 0.0
    if vc.difference != 0.0:
        fixed &= y == quantise_array(x_held, quantum)
    fixed &= sticks_array(f_rest, x, k, f_S)
    if delay != 0 or tau > 0.0:
        f_old = control_law_array(
            quantise_array(x_held, quantum), v_held, integral, k_p, k_d, k_i, r, 0.0, compensation
        )
        fixed &= sticks_array(f_old, x, k, f_S)
    return fixed


def _array_kernel(name: str) -> types.FunctionType:
    """The generated jump kernel ``name`` (``core._generated_jump``) over arrays: the same code
    object, its ``math`` functions looked up as numpy's (``max`` of Max as the elementwise one)."""
    function = getattr(_generated_jump, name)
    namespace = dict(vars(_generated_jump), sqrt=np.sqrt, atan2=np.arctan2, sin=np.sin, cos=np.cos, max=np.maximum)
    return types.FunctionType(function.__code__, namespace, name)


_jump_state_array = _array_kernel("jump_state")
_samples_to_reversal_array = _array_kernel("samples_to_reversal")
_velocity_envelope_array = _array_kernel("velocity_envelope")
_position_sum_array = _array_kernel("position_sum")


def sliding_jump_array(
    x: FloatArray,
    v: FloatArray,
    n_left: FloatArray,
    g: float,
    big_g: float,
    alpha: float,
    kp_m: FloatOrArray,
    kd_m: FloatOrArray,
    fc_m: float,
    omega_loop: FloatOrArray,
    bound: FloatOrArray,
) -> tuple[FloatArray, FloatArray, NDArray[np.int64], FloatArray]:
    """Vectorised ``core.jump.sliding_jump``: (x, v, n_skipped, position_sum) per run.

    The same tests in the same order, as masks: where no jump is safe n_skipped is 0 and
    (x, v) are returned unchanged (the run is stepped). ``x``, ``v`` (v != 0), ``n_left``
    are arrays over runs; the gains per unit mass, omega_loop and bound are scalars or
    arrays of the same length.
    """
    s = np.where(v > 0.0, 1.0, -1.0)
    f0 = fc_m / kp_m
    with np.errstate(all="ignore"):  # entries that cannot jump may give inf or NaN: masked out
        safe = ~(np.abs(x + s * f0) + np.abs(v) / omega_loop <= MIN_DEVIATION * f0)
        n_star = _samples_to_reversal_array(g, big_g, alpha, kp_m, kd_m, fc_m, s, x, v)
        safe &= n_star < 1e15
        n = np.minimum(np.ceil(np.where(safe, n_star, 0.0)) - 1.0 - JUMP_MARGIN, n_left)
        safe &= n >= 2.0
        n = np.where(safe, n, 0.0)
        x_new, v_new = _jump_state_array(g, big_g, alpha, kp_m, kd_m, fc_m, s, x, v, n)
        safe &= v_new * s > 0.0
        safe &= ~(np.maximum(np.abs(x), np.abs(x_new)) > bound)
        safe &= ~(_velocity_envelope_array(g, big_g, alpha, kp_m, kd_m, fc_m, s, x, v, n) / omega_loop > bound)
        total = _position_sum_array(g, big_g, alpha, kp_m, kd_m, fc_m, s, x, v, x_new, v_new, n)
    return (
        np.where(safe, x_new, x),
        np.where(safe, v_new, v),
        np.where(safe, n, 0.0).astype(np.int64),
        np.where(safe, total, 0.0),
    )


def _runs_that_jump(
    k_p: FloatOrArray, k_d: FloatOrArray, delay: int, pc: PeriodConstants, vc: VariantConstants
) -> Literal[True] | NDArray[np.bool_] | None:
    """None when no run may jump, else True or a per-run bool array: the model class admits
    jumps (``core.jump.jumps_apply``) and the run's gains give >= NUMPY_MIN_HALF_CYCLE_SAMPLES."""
    if not jumps_apply(delay, pc, vc):
        return None
    m, g, big_g, alpha = pc.m, pc.g, pc.big_g, pc.alpha
    if np.ndim(k_p) == 0 and np.ndim(k_d) == 0:
        return True if half_cycle_samples(g, big_g, alpha, k_p / m, k_d / m) >= NUMPY_MIN_HALF_CYCLE_SAMPLES else None
    samples = np.vectorize(lambda kp, kd: half_cycle_samples(g, big_g, alpha, kp / m, kd / m), otypes=[float])
    can = samples(k_p, k_d) >= NUMPY_MIN_HALF_CYCLE_SAMPLES
    return can if can.any() else None


def run_chunk(
    x: FloatArray,
    v: FloatArray,
    x_held: FloatArray,
    v_held: FloatArray,
    integral: FloatArray,
    k_p: FloatOrArray,
    k_d: FloatOrArray,
    delay: int,
    pc: PeriodConstants,
    vc: VariantConstants,
    bound: FloatArray,
    omega_loop: FloatOrArray,
    n_samples: int,
    stop_index: NDArray[np.int64],
    diverge_index: NDArray[np.int64],
    jumps: bool = False,
) -> None:
    """The numpy engine of ``simulate_batch`` on one chunk of runs: every array is updated in place.

    Per sample: the permanent-stop test (step 4), the held force, one period for the runs
    still active, the divergence test; decided runs are frozen. k_p, k_d, omega_loop are
    scalars or per-run arrays; ``integral`` holds I_{j-1} of each run. ``jumps``: runs of
    the plain loop skip each sliding stretch in closed form once per half cycle
    (``sliding_jump_array``) where the numba engine does; each run keeps its own sample
    index, and the loop runs until every run is decided or at its horizon.
    """
    k, t_s, m = pc.k, pc.t_s, pc.m
    active = np.arange(x.shape[0])
    sample = np.zeros(x.shape[0], dtype=np.int64)  # each run's index j (runs that jumped are ahead)
    per_run = [np.ndim(a) > 0 for a in (k_p, k_d, omega_loop)]
    can_jump = _runs_that_jump(k_p, k_d, delay, pc, vc) if jumps else None
    tried = np.zeros(x.shape[0])  # direction of the half cycle whose jump each run tried (0: none yet)

    def pick(a: FloatOrArray, is_array: bool, idx: NDArray[np.intp]) -> FloatOrArray:
        # is_array (per_run) is np.ndim(a) > 0, which the checker cannot see
        return cast(FloatArray, a)[idx] if is_array else a

    while active.size:
        xa, va, xh, vh, ia = x[active], v[active], x_held[active], v_held[active], integral[active]
        kp, kd = pick(k_p, per_run[0], active), pick(k_d, per_run[1], active)
        fixed = rests_for_good_array(xa, va, xh, vh, ia, kp, kd, delay, k, vc)
        stop_index[active[fixed]] = sample[active[fixed]]
        keep = ~fixed & (sample[active] < n_samples)
        active = active[keep]
        if active.size == 0:
            break
        xa, va, xh, vh, ia = xa[keep], va[keep], xh[keep], vh[keep], ia[keep]
        kp, kd = pick(k_p, per_run[0], active), pick(k_d, per_run[1], active)
        omega = pick(omega_loop, per_run[2], active)
        stepped = None  # every active run steps this period unless some jumped
        if can_jump is not None:
            direction = np.sign(va)
            attempt = (va != 0.0) & (direction != tried[active])  # a new half cycle: try its jump once
            if can_jump is not True:
                attempt &= can_jump[active]
            at = np.flatnonzero(attempt)
            if at.size:
                runs = active[at]
                tried[runs] = direction[at]
                xj, vj, skipped, position_sum = sliding_jump_array(
                    xa[at],
                    va[at],
                    (n_samples - sample[runs]).astype(float),
                    pc.g,
                    pc.big_g,
                    pc.alpha,
                    pick(kp, per_run[0], at) / m,
                    pick(kd, per_run[1], at) / m,
                    pc.f_C / m,
                    pick(omega, per_run[2], at),
                    bound[runs],
                )
                took = skipped > 0
                if took.any():
                    jumped = at[took]
                    xa[jumped], va[jumped] = xj[took], vj[took]
                    ia[jumped] += t_s * position_sum[took]  # I_{j-1} counts the skipped samples
                    sample[active[jumped]] += skipped[took]
                    stepped = np.ones(active.size, dtype=bool)
                    stepped[jumped] = False
        if stepped is None:
            x_next, v_next, xh, vh, ia = advance_sample_array(
                xa, va, xh, vh, ia, kp, kd, delay, pc, vc, sample[active] * t_s
            )
            sample[active] += 1
        else:
            x_next, v_next = xa, va  # copies (fancy indexing): updated in place below
            sub = np.flatnonzero(stepped)
            x_next[sub], v_next[sub], xh[sub], vh[sub], ia[sub] = advance_sample_array(
                xa[sub],
                va[sub],
                xh[sub],
                vh[sub],
                ia[sub],
                pick(kp, per_run[0], sub),
                pick(kd, per_run[1], sub),
                delay,
                pc,
                vc,
                sample[active[sub]] * t_s,
            )
            sample[active[sub]] += 1
        x[active], v[active], x_held[active], v_held[active], integral[active] = x_next, v_next, xh, vh, ia
        x_dev = x_next - period.reference_at(sample[active] * t_s, vc.r_start, vc.r_velocity)  # x_j - r_j
        with np.errstate(invalid="ignore"):
            out = ~((np.abs(x_dev) <= bound[active]) & (np.abs(v_next - vc.r_velocity) / omega <= bound[active]))
        diverge_index[active[out]] = sample[active[out]]
        active = active[~out]


def advance_arrays(
    x: FloatArray,
    v: FloatArray,
    x_held: FloatArray,
    v_held: FloatArray,
    integral: FloatArray,
    k_p: FloatOrArray,
    k_d: FloatOrArray,
    delay: int,
    pc: PeriodConstants,
    vc: VariantConstants,
    n_periods: int,
) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray, FloatArray]:
    """Advance every run by n_periods periods (no stop or divergence test); returns new arrays
    (x, v, x_held, v_held, integral); the reference's time counts from 0."""
    for j in range(n_periods):
        x, v, x_held, v_held, integral = advance_sample_array(
            x, v, x_held, v_held, integral, k_p, k_d, delay, pc, vc, j * pc.t_s
        )
    return x, v, x_held, v_held, integral
