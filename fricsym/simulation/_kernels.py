"""Compiled (numba) kernels of the exact sampled-data simulator: one loop per run.

This module imports numba at its top and is itself imported only when the ``numba``
engine of ``simulate_batch`` is used (``batch._load_kernels``), so that the package
works without numba and ``import fricsym`` does not pay for it.

The kernels are scalar ports of ``exact`` (``flow_coefficients``,
``first_velocity_zero``, ``sticks``, ``_advance_period``, ``_is_permanent_stop``):
the same closed forms, branches, tolerances and order of floating-point operations,
so that they equal ``simulate`` to rounding (libm vs numba's intrinsics: ulps). Each
run is advanced sample by sample in registers until it stops, diverges or reaches
n_samples, so a run costs nothing after its decision and memory stays O(runs).

One addition that does not change any result: (g, g', G) at the full period t_s is
computed once per call instead of once per period (``flow_coefficients`` is a pure
function of tau, and a period without a velocity zero is a single piece of length
exactly t_s).

Compiled with ``cache=True``: numba stores the machine code next to this file in
``__pycache__`` when that is writable, and otherwise in the user-wide cache directory
(or ``NUMBA_CACHE_DIR``); it never needs write access to a read-only install.
No sympy here.
"""
from __future__ import annotations

import math

import numpy as np
from numba import njit

from .exact import _SERIES_TERMS, SNAP_RTOL, STICK_RTOL

__all__ = ["simulate_runs", "simulate_runs_dry", "advance_runs", "MAX_PIECES_PER_PERIOD", "LANES"]

MAX_PIECES_PER_PERIOD = 100_000
"""More velocity zeros than this in one period means a bug; the kernels then report failure."""

LANES = 16
"""Runs advanced side by side: their dependency chains interleave in the CPU's pipeline
(one run alone is latency-bound: each period waits for the previous one)."""

_BLOCK = 512  # runs per block of advance_runs: 4 states x 8 bytes x 512 = 16 KiB

_OPTIONS = dict(nogil=True, error_model="numpy")


def _jit(function):
    """njit with numba's on-disk cache; in memory only when no cache location is writable."""
    try:
        return njit(cache=True, **_OPTIONS)(function)
    except RuntimeError:  # numba found neither the source tree nor a user cache dir writable
        return njit(cache=False, **_OPTIONS)(function)


@_jit
def _sign(value):
    if value > 0.0:
        return 1.0
    if value < 0.0:
        return -1.0
    return 0.0


@_jit
def _sticks(f_u, x, k, f_C):
    kx = k * x
    return abs(f_u - kx) <= f_C + STICK_RTOL * (f_C + abs(f_u) + abs(kx))


@_jit
def _phi1(z):
    if z != 0.0:
        return math.expm1(z) / z
    return 1.0


@_jit
def _flow(alpha, w2, beta2, tau):
    """``exact.flow_coefficients``: (g, g', G) at elapsed time tau."""
    if alpha == 0.0 and w2 == 0.0:
        return tau, 1.0, 0.5 * tau * tau
    a_tau = alpha * tau
    if a_tau <= 1.0 and w2 * tau * tau <= 1.0:
        two_a_tau = 2.0 * a_tau
        b_tau2 = w2 * tau * tau
        rho_prev = 0.0
        rho = 1.0
        sum_g = 1.0
        sum_gp = 1.0
        sum_big_g = 0.5
        for n in range(2, _SERIES_TERMS + 2):
            rho_prev, rho = rho, -(two_a_tau * rho / n + b_tau2 * rho_prev / (n * (n - 1)))
            sum_g += rho
            sum_gp += n * rho
            sum_big_g += rho / (n + 1)
        return tau * sum_g, sum_gp, tau * tau * sum_big_g
    if beta2 >= 0.0:
        beta = math.sqrt(beta2)
        r2 = -(alpha + beta)
        r1 = -w2 / (alpha + beta)
        g = math.exp(r1 * tau) * tau * _phi1(-2.0 * beta * tau)
        e2 = math.exp(r2 * tau)
        gp = e2 + r1 * g
        h = e2 - r2 * g
        if h <= 0.5 or beta * tau < 0.5:
            big_g = (1.0 - h) / w2
        else:
            big_g = tau * (_phi1(r1 * tau) - _phi1(r2 * tau)) / (2.0 * beta)
        return g, gp, big_g
    omega = math.sqrt(-beta2)
    decay = math.exp(-a_tau)
    sine_over_omega = math.sin(omega * tau) / omega
    cosine = math.cos(omega * tau)
    g = decay * sine_over_omega
    gp = decay * (cosine - alpha * sine_over_omega)
    h = decay * (cosine + alpha * sine_over_omega)
    return g, gp, (1.0 - h) / w2


@_jit
def _first_velocity_zero(v0, c, alpha, beta2):
    """``exact.first_velocity_zero``: first tau > 0 with v(tau) = 0, inf if none."""
    if beta2 >= 0.0:
        if v0 == 0.0:
            return math.inf
        beta = math.sqrt(beta2)
        if alpha + beta > 0.0:
            r1 = -max(alpha * alpha - beta2, 0.0) / (alpha + beta)
        else:
            r1 = 0.0
        denominator = c + r1 * v0
        if denominator == 0.0:
            return math.inf
        if (v0 > 0.0) == (denominator > 0.0):
            return math.inf
        rho = -v0 / denominator
        if beta == 0.0:
            return rho
        y = 2.0 * beta * rho
        if y > 1e15:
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
    u = omega * (-v0 / q)
    if (v0 > 0.0) != (q > 0.0):  # by the signs, as in exact: u may underflow to 0
        return math.atan(u) / omega
    return (math.pi + math.atan(u)) / omega


@_jit
def _advance_period(x, v, f_u, m, f_C, k, t_s, alpha, w2, beta2, g_ts, gp_ts, big_g_ts):
    """``exact._advance_period`` without the records: the state at the end of the period.

    Returns (x, v, ok); ok is False after MAX_PIECES_PER_PERIOD velocity zeros.
    """
    snap = SNAP_RTOL * t_s
    remaining = t_s
    elapsed = 0.0
    s = _sign(v)
    for _ in range(MAX_PIECES_PER_PERIOD):
        if s == 0.0:
            v = 0.0
            if _sticks(f_u, x, k, f_C):
                return x, 0.0, True
            s = _sign(f_u - k * x)
        c = (f_u - s * f_C) / m - w2 * x
        t_zero = _first_velocity_zero(v, c, alpha, beta2)
        if t_zero >= remaining - snap:
            if elapsed == 0.0:  # remaining == t_s exactly: the precomputed coefficients
                g, gp, big_g = g_ts, gp_ts, big_g_ts
            else:
                g, gp, big_g = _flow(alpha, w2, beta2, remaining)
            x_new = x + v * g + c * big_g
            v_new = v * gp + c * g
            if t_zero <= remaining + snap:
                v_new = 0.0
            return x_new, v_new, True
        g, gp, big_g = _flow(alpha, w2, beta2, t_zero)
        x = x + v * g + c * big_g
        v = 0.0
        elapsed += t_zero
        remaining = t_s - elapsed
        if _sticks(f_u, x, k, f_C):
            s = 0.0
        else:
            s = _sign(f_u - k * x)
    return x, v, False


@_jit
def _period_dry(x, v, f_u, m, f_C, t_s, half_ts2, snap, ts_margin):
    """``_advance_period`` for b = k = 0 (parabolic pieces, at most one velocity zero).

    Thesis Eqs. (2.30)-(2.33): the zero at t* = -m v/(f_u - s f_C), then a stick or a
    reversal with s = sgn(f_u); the operations of ``batch.step_period_dry_mass``.
    """
    if v == 0.0:
        if _sticks(f_u, x, 0.0, f_C):
            return x, 0.0
        c = (f_u - _sign(f_u) * f_C) / m
        return x + v * t_s + c * half_ts2, v + c * t_s
    c = (f_u - _sign(v) * f_C) / m
    t_zero = math.inf
    # |v| > |c| t_s (1 + 1e-11) puts t* = -v/c beyond t_s + snap for certain (the rounding
    # of either side is ~1e-16): the division, and t* itself, are only needed below that
    if c != 0.0 and (v > 0.0) != (c > 0.0) and not abs(v) > abs(c) * ts_margin:
        t_zero = -v / c
    if t_zero >= t_s - snap:
        x_new = x + v * t_s + c * half_ts2
        if t_zero <= t_s + snap:
            return x_new, 0.0
        return x_new, v + c * t_s
    x_zero = x + v * t_zero + c * (0.5 * t_zero * t_zero)
    if _sticks(f_u, x_zero, 0.0, f_C):
        return x_zero, 0.0
    remaining = t_s - t_zero
    c_back = (f_u - _sign(f_u) * f_C) / m
    return x_zero + c_back * (0.5 * remaining * remaining), c_back * remaining


@_jit
def simulate_runs(x, v, x_held, v_held, k_p, k_d, bound, n_samples, delay,
                  m, f_C, k, t_s, alpha, w2, beta2, stop_index, diverge_index):
    """Run every initial condition to n_samples, its permanent stop or its divergence.

    x, v, x_held, v_held (float64, shape (n,)) are updated in place to the final state;
    k_p, k_d (float64, shape (n,) or (1,)) are per-run gains [N/m], [N s/m]; bound is the
    per-run divergence bound [m]; stop_index and diverge_index (int64, shape (n,), filled
    with -1 by the caller) receive the sample indices. Per run, the loop of
    ``simulate_batch``'s numpy engine: stop test, held force, one period, divergence
    test. ``LANES`` runs are in flight at once; a lane whose run is decided takes the
    next run (compaction: decided runs cost nothing). Returns the number of runs that
    hit MAX_PIECES_PER_PERIOD (0 unless something is wrong).
    """
    n = x.shape[0]
    dry = alpha == 0.0 and w2 == 0.0
    g_ts, gp_ts, big_g_ts = _flow(alpha, w2, beta2, t_s)
    half_ts2 = 0.5 * t_s * t_s
    snap = SNAP_RTOL * t_s
    ts_margin = t_s * (1.0 + 1e-11)
    kp_stride = 1 if k_p.shape[0] > 1 else 0
    kd_stride = 1 if k_d.shape[0] > 1 else 0
    lane_run = np.full(LANES, -1, dtype=np.int64)
    lane_j = np.zeros(LANES, dtype=np.int64)
    lane_x = np.zeros(LANES)
    lane_v = np.zeros(LANES)
    lane_xh = np.zeros(LANES)
    lane_vh = np.zeros(LANES)
    lane_omega_loop = np.ones(LANES)
    next_run = 0
    live = 0
    for lane in range(LANES):
        if next_run < n:
            lane_run[lane] = next_run
            lane_x[lane] = x[next_run]
            lane_v[lane] = v[next_run]
            lane_xh[lane] = x_held[next_run]
            lane_vh[lane] = v_held[next_run]
            lane_omega_loop[lane] = math.sqrt(k_p[next_run * kp_stride] / m + w2)  # omega_loop
            next_run += 1
            live += 1
    failures = 0
    while live > 0:
        for lane in range(LANES):
            i = lane_run[lane]
            if i < 0:
                continue
            kp = k_p[i * kp_stride]
            kd = k_d[i * kd_stride]
            xi = lane_x[lane]
            vi = lane_v[lane]
            xh = lane_xh[lane]
            vh = lane_vh[lane]
            j = lane_j[lane]
            done = False
            if vi == 0.0 and _sticks(-kp * xi - kd * 0.0, xi, k, f_C) and (
                    delay == 0 or _sticks(-kp * xh - kd * vh, xi, k, f_C)):
                stop_index[i] = j
                done = True
            elif j == n_samples:
                done = True
            else:
                if delay == 0:
                    f_u = -kp * xi - kd * vi
                else:
                    f_u = -kp * xh - kd * vh
                    xh = xi
                    vh = vi
                if dry:
                    xi, vi = _period_dry(xi, vi, f_u, m, f_C, t_s, half_ts2, snap, ts_margin)
                else:
                    xi, vi, ok = _advance_period(xi, vi, f_u, m, f_C, k, t_s, alpha, w2, beta2,
                                                 g_ts, gp_ts, big_g_ts)
                    if not ok:
                        failures += 1
                        done = True
                j += 1
                limit = bound[i]
                if not (abs(xi) <= limit and abs(vi) / lane_omega_loop[lane] <= limit):
                    diverge_index[i] = j
                    done = True
            if done:
                x[i] = xi
                v[i] = vi
                x_held[i] = xh
                v_held[i] = vh
                if next_run < n:
                    lane_run[lane] = next_run
                    lane_j[lane] = 0
                    lane_x[lane] = x[next_run]
                    lane_v[lane] = v[next_run]
                    lane_xh[lane] = x_held[next_run]
                    lane_vh[lane] = v_held[next_run]
                    lane_omega_loop[lane] = math.sqrt(k_p[next_run * kp_stride] / m + w2)  # omega_loop
                    next_run += 1
                else:
                    lane_run[lane] = -1
                    live -= 1
            else:
                lane_x[lane] = xi
                lane_v[lane] = vi
                lane_xh[lane] = xh
                lane_vh[lane] = vh
                lane_j[lane] = j
    return failures


@_jit
def simulate_runs_dry(x, v, k_p, k_d, bound, n_samples, m, f_C, t_s, stop_index, diverge_index):
    """``simulate_runs`` for b = k = 0 without delay (the thesis' Eq. 2.28 loop), leaner.

    The same operations as ``simulate_runs`` (hence identical results) with only the state
    a lane needs: no held sample, no general pieces. Returns 0 (no failure mode).
    """
    n = x.shape[0]
    half_ts2 = 0.5 * t_s * t_s
    snap = SNAP_RTOL * t_s
    ts_margin = t_s * (1.0 + 1e-11)
    kp_stride = 1 if k_p.shape[0] > 1 else 0
    kd_stride = 1 if k_d.shape[0] > 1 else 0
    lane_run = np.full(LANES, -1, dtype=np.int64)
    lane_j = np.zeros(LANES, dtype=np.int64)
    lane_x = np.zeros(LANES)
    lane_v = np.zeros(LANES)
    lane_omega_loop = np.ones(LANES)
    next_run = 0
    live = 0
    for lane in range(LANES):
        if next_run < n:
            lane_run[lane] = next_run
            lane_x[lane] = x[next_run]
            lane_v[lane] = v[next_run]
            lane_omega_loop[lane] = math.sqrt(k_p[next_run * kp_stride] / m)  # omega_loop (k = 0)
            next_run += 1
            live += 1
    while live > 0:
        for lane in range(LANES):
            i = lane_run[lane]
            if i < 0:
                continue
            kp = k_p[i * kp_stride]
            kd = k_d[i * kd_stride]
            xi = lane_x[lane]
            vi = lane_v[lane]
            j = lane_j[lane]
            done = False
            if vi == 0.0 and _sticks(-kp * xi - kd * 0.0, xi, 0.0, f_C):
                stop_index[i] = j
                done = True
            elif j == n_samples:
                done = True
            else:
                xi, vi = _period_dry(xi, vi, -kp * xi - kd * vi, m, f_C, t_s, half_ts2, snap, ts_margin)
                j += 1
                limit = bound[i]
                if not (abs(xi) <= limit and abs(vi) / lane_omega_loop[lane] <= limit):
                    diverge_index[i] = j
                    done = True
            if done:
                x[i] = xi
                v[i] = vi
                if next_run < n:
                    lane_run[lane] = next_run
                    lane_j[lane] = 0
                    lane_x[lane] = x[next_run]
                    lane_v[lane] = v[next_run]
                    lane_omega_loop[lane] = math.sqrt(k_p[next_run * kp_stride] / m)  # omega_loop (k = 0)
                    next_run += 1
                else:
                    lane_run[lane] = -1
                    live -= 1
            else:
                lane_x[lane] = xi
                lane_v[lane] = vi
                lane_j[lane] = j
    return 0


@_jit
def advance_runs(x, v, x_held, v_held, k_p, k_d, n_periods, delay, m, f_C, k, t_s, alpha, w2, beta2):
    """Advance every run by n_periods sampling periods, in place (no stop or divergence test).

    A run at rest in its stick band stays put, so stepping it changes nothing.
    Arguments as in ``simulate_runs``. Runs are taken in blocks of ``_BLOCK`` and, within
    a block, period by period across the runs (independent chains side by side, the
    block's states in L1). Returns the number of failed runs (left where they failed).
    """
    n = x.shape[0]
    dry = alpha == 0.0 and w2 == 0.0
    g_ts, gp_ts, big_g_ts = _flow(alpha, w2, beta2, t_s)
    half_ts2 = 0.5 * t_s * t_s
    snap = SNAP_RTOL * t_s
    ts_margin = t_s * (1.0 + 1e-11)
    kp_stride = 1 if k_p.shape[0] > 1 else 0
    kd_stride = 1 if k_d.shape[0] > 1 else 0
    failed = np.zeros(n, dtype=np.bool_)
    for start in range(0, n, _BLOCK):
        stop = min(start + _BLOCK, n)
        for _ in range(n_periods):
            for i in range(start, stop):
                if failed[i]:
                    continue
                kp = k_p[i * kp_stride]
                kd = k_d[i * kd_stride]
                xi = x[i]
                vi = v[i]
                if delay == 0:
                    f_u = -kp * xi - kd * vi
                else:
                    f_u = -kp * x_held[i] - kd * v_held[i]
                    x_held[i] = xi
                    v_held[i] = vi
                if dry:
                    xi, vi = _period_dry(xi, vi, f_u, m, f_C, t_s, half_ts2, snap, ts_margin)
                else:
                    xi, vi, ok = _advance_period(xi, vi, f_u, m, f_C, k, t_s, alpha, w2, beta2,
                                                 g_ts, gp_ts, big_g_ts)
                    if not ok:
                        failed[i] = True
                x[i] = xi
                v[i] = vi
    return int(failed.sum())
