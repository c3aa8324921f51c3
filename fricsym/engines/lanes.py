"""The per-run loop of the compiled engine, written for numba: plain Python over the scalar core.

``run_lanes`` is the only compiled loop: it serves ``simulate_batch`` (with the stop and
divergence decisions), ``advance_periods`` (without them) and the analysis' runs until
decided (``fricsym.analysis.stepping.evolve``: the stop test and the escape region in
place of the divergence bound, ``FIXED_ESCAPE``). Each run is advanced sample
by sample through ``core.period.advance_sample`` until it is decided or reaches
n_samples, so a decided run costs nothing afterwards and memory stays O(runs).
``LANES`` runs are in flight at once: their dependency chains interleave in the CPU's
pipeline (one run alone is latency-bound: each period waits for the previous one), and a
lane whose run is decided takes the next run. A run's state lives in its lane's entries
(indexed by the lane, with no index arithmetic per sample) and goes back to the caller's
arrays when the run ends.

``numba_engine`` compiles this function unchanged; it also runs as Python (slowly).
No sympy here.
"""

from __future__ import annotations

import math

import numpy as np

from ..core.jump import MIN_HALF_CYCLE_SAMPLES, half_cycle_samples, sliding_jump
from ..core.period import (
    REC_WIDTH,
    PeriodConstants,
    VariantConstants,
    advance_sample,
    escaped,
    reference_at,
    rests_for_good,
    splits_period,
)

__all__ = ["JUMP_LANES", "LANES", "run_lanes", "speed_bound", "variant_flags"]

LANES = 4
"""Runs advanced side by side by ``run_lanes`` when it steps every period. Two already fill the
core where neighbouring runs take the same branches; more lanes interleave runs further apart
in phase, whose branches the CPU predicts worse. Measured on the p = 0.1 workload of
``benchmarks/bench_jumps.py`` (step path, best of 40; ``benchmarks/bench_lanes.py``,
``RESULTS_lanes.md``): 5.62 ms with 4 lanes, 5.88 with 8, 6.37 with 16, 6.64 with 2 (the C
loop 7.5-7.6 ms in the same processes); the results are the same bits."""

JUMP_LANES = 16
"""Runs side by side in the kernels with the half-cycle jumps (``FIXED_JUMP``): a jump is a long
chain of closed-form functions, whose latency more runs in flight hide; from 8 lanes on the
count hardly matters (disk at 1 kHz with jumps: 136 ms with 8 and 16 lanes, 134 with 32,
``benchmarks/bench_lanes.py``, ``RESULTS_lanes.md``)."""

FIXED_DELAY = -1
"""-1: ``run_lanes`` takes ``delay`` from its argument. ``numba_engine`` compiles the same
function once per delay with this global frozen to 0 or 1 (numba treats globals as
compile-time constants), so that the compiler drops the branches of the other case."""

FIXED_DECIDE = -1
"""As ``FIXED_DELAY``, for the ``decide`` argument (0 or 1 when frozen)."""

FIXED_VARIANTS = -1
"""-1: the loop variants are read from ``vc`` (``VariantConstants``) at run time. ``numba_engine`` compiles one
kernel per set of variants present, with this global frozen to a bit mask (1: latency,
2: integral action, 4: quantiser, 8: a reference other than 0, 16: friction compensation,
32: the differenced velocity estimate); an absent variant's entry of ``vc`` is replaced by the
literal 0.0, so that the compiler drops its branches (the same operations on the same
values: the plain loop keeps its bits). Stiction needs no flag: f_S is just the stick level."""

LATENCY, INTEGRAL, QUANTUM, REFERENCE, COMPENSATION, DIFFERENCE = 1, 2, 4, 8, 16, 32
"""Bits of ``FIXED_VARIANTS``."""

FIXED_PARABOLIC = 0
"""1 in the variant compiled for b = k = 0: the constants k, alpha, omega_0^2 and beta2 of
``pc`` (``PeriodConstants``; exactly 0.0 there) are replaced by the literal 0.0, so that the compiler folds the
general pieces of the core into the parabolas of thesis Eq. (2.30) (same operations on
the same values: the same bits)."""


FIXED_ESCAPE = 0
"""1 in the variant that decides divergence by the escape region of ``fricsym.analysis.escape``
(|u^T z_j| > R, tested at every sample before its period, j = 0 included, as the analysis
tests it) instead of the divergence bound after each period; ``bound`` then holds R and
``u`` the eigenvectors."""

ESCAPE_JUMP_MARGIN = 1.0 - 1e-9
"""With the escape test a jump never skips a sample in the escape region, so that the sample of
entry is a stepped one: while sliding, y = u^T z obeys y_{j+1} = lambda y_j + u^T e_s (the
affine sliding map; u a left eigenvector), so |y_j| <= Y + |lambda|^j (|y_0| + Y) with Y >=
|u^T e_s|/|1 - lambda| the centre's bound; a jump is limited to the n periods for which that
stays below R times this margin (the roundings of y)."""

FIXED_JUMP = 0
"""1 in the variant compiled with half-cycle jumps (``core.jump``; the plain loop without delay
and k = 0): once per half cycle, right after a reversal, the sliding periods before the next
reversal are skipped in closed form. 0: every period is stepped."""


NO_RECORDS = np.zeros((0, REC_WIDTH))
NO_RECORDS.flags.writeable = False
"""The empty record buffer of ``run_lanes`` (it never records). A module global, not a local
``np.zeros``: numba freezes a global array into a constant without a reference count, so the
inlined core passes it around for free. A local array was reference-counted at every inlined
call, and with the two intervals of a latency period the compiler kept an atomic incref/decref
pair (and the register spills around the calls) in every period: latency ran at 0.28-0.39x the
plain loop's throughput, 0.62x without (``benchmarks/bench_variants.py``)."""


def run_lanes(
    x, v, x_held, v_held, integral, k_p, k_d, bound, n_samples, delay, pc, vc, decide, stop_index, diverge_index, u
):
    """Run every run to n_samples, or (``decide``) to its permanent stop or its divergence.

    Parameters
    ----------
    x, v, x_held, v_held : float64 arrays, shape (n,)
        States [m], [m/s] and held samples, updated in place to the final state.
    integral : float64 array, shape (n,)
        The controller's integral I_{j-1} = t_s sum_{i<j} y_i of each run (0 at the start),
        updated in place (the value before the sample a run ended at).
    k_p, k_d : float64 arrays, shape (n,) or (1,)
        Per-run (or common) gains [N/m], [N s/m].
    bound : float64 array, shape (n,) or (1,)
        Per-run divergence bound [m]; with ``FIXED_ESCAPE`` the escape radius R.
    n_samples : int64 array, shape (n,) or (1,)
        Number of sampling periods per run (or common).
    delay : int
        0 or 1.
    pc : PeriodConstants
        ``core.period.period_constants``.
    vc : VariantConstants
        ``core.period.variant_constants`` (stiction, integral gain, quantum, latency).
    decide : bool
        True: a run ends at its permanent stop (``stop_index``) or its divergence
        (``diverge_index``); False: every run advances n_samples periods.
    stop_index, diverge_index : int64 arrays, shape (n,)
        Filled by the caller with NOT_REACHED; receive the sample indices.
    u : float64 array, shape (n, 2 dim + 2) or (1, 2 dim + 2)
        With ``FIXED_ESCAPE``: the complex left eigenvector u of the escape region per run,
        real and imaginary parts interleaved (dim = 2, or 4 with the delay:
        z = (x_j, v_j, x_{j-1}, v_{j-1})), then Y and ln|lambda| of ``ESCAPE_JUMP_MARGIN``
        (read only with jumps); not read without ``FIXED_ESCAPE``.

    Returns
    -------
    int
        The number of runs that hit ``MAX_PIECES`` velocity zeros in a period (0 unless
        something is wrong); they are left where they failed.
    """
    if FIXED_DELAY >= 0:
        delay = FIXED_DELAY
    if FIXED_DECIDE >= 0:
        decide = FIXED_DECIDE == 1
    if FIXED_PARABOLIC == 1:  # k = alpha = omega_0^2 = beta2 = 0, and g'(t_s) = 1 exactly there
        pc = PeriodConstants(pc.m, pc.f_C, 0.0, pc.t_s, 0.0, 0.0, 0.0, pc.g, 1.0, pc.big_g)
    if FIXED_VARIANTS >= 0:  # an absent variant's entries become literals (VariantConstants field order)
        f_S, k_i, quantum, latency = vc.f_S, vc.k_i, vc.quantum, vc.latency
        g_a, gp_a, big_g_a, g_b, gp_b, big_g_b = vc.g_a, vc.gp_a, vc.big_g_a, vc.g_b, vc.gp_b, vc.big_g_b
        compensation, difference, r_start, r_velocity = vc.compensation, vc.difference, vc.r_start, vc.r_velocity
        if (FIXED_VARIANTS & LATENCY) == 0:
            latency, g_a, gp_a, big_g_a, g_b, gp_b, big_g_b = 0.0, 0.0, 1.0, 0.0, pc.g, pc.gp, pc.big_g
        if (FIXED_VARIANTS & INTEGRAL) == 0:
            k_i = 0.0
        if (FIXED_VARIANTS & QUANTUM) == 0:
            quantum = 0.0
        if (FIXED_VARIANTS & REFERENCE) == 0:
            r_start, r_velocity = 0.0, 0.0
        if (FIXED_VARIANTS & COMPENSATION) == 0:
            compensation = 0.0
        if (FIXED_VARIANTS & DIFFERENCE) == 0:
            difference = 0.0
        vc = VariantConstants(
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
            difference,
            r_start,
            r_velocity,
        )
    held = delay != 0 or vc.latency > 0.0 or vc.difference != 0.0  # the sample before: delay, latency, difference
    split = splits_period(delay, vc.latency, pc.t_s)
    if FIXED_VARIANTS >= 0:
        split = (FIXED_VARIANTS & LATENCY) != 0  # the engine passes 0 < tau < t_s here (tau = t_s: delay=1)
    n = x.shape[0]
    m, k = pc.m, pc.k
    no_records = NO_RECORDS
    escape = FIXED_ESCAPE == 1 and decide
    kp_stride = 1 if k_p.shape[0] > 1 else 0
    ns_stride = 1 if n_samples.shape[0] > 1 else 0
    u_stride = 1 if u.shape[0] > 1 else 0
    kd_stride = 1 if k_d.shape[0] > 1 else 0
    bound_stride = 1 if bound.shape[0] > 1 else 0
    n_lanes = JUMP_LANES if FIXED_JUMP == 1 else LANES  # a compile-time constant in the kernels
    lane_run = np.full(n_lanes, -1, dtype=np.int64)
    lane_j = np.zeros(n_lanes, dtype=np.int64)
    lane_x = np.zeros(n_lanes)  # the run's state, in the lanes' own arrays while it runs (written back at its end)
    lane_v = np.zeros(n_lanes)
    lane_x_held = np.zeros(n_lanes)
    lane_v_held = np.zeros(n_lanes)
    lane_integral = np.zeros(n_lanes)
    lane_omega_loop = np.ones(n_lanes)
    lane_kp = np.zeros(n_lanes)  # the run's gains and bound, read once per run (not by stride each sample)
    lane_kd = np.zeros(n_lanes)
    lane_bound = np.zeros(n_lanes)
    lane_speed_bound = np.zeros(n_lanes)  # |v| up to this passes escaped's speed test for certain (no division)
    lane_jump_bound = np.zeros(n_lanes)  # the bound a jump must respect (the escape region's, in that mode)
    lane_limit = np.zeros(n_lanes, dtype=np.int64)
    jumping = FIXED_JUMP == 1 and delay == 0 and k == 0.0  # the caller also checks: the plain loop only
    g_ts, big_g_ts, alpha = pc.g, pc.big_g, pc.alpha
    lane_can_jump = np.zeros(n_lanes, dtype=np.bool_)
    lane_sign = np.zeros(n_lanes)  # direction of the half cycle whose jump was tried
    common_can_jump = False
    if jumping and kp_stride == 0 and kd_stride == 0:  # one gain for all runs: decide once
        common_can_jump = half_cycle_samples(g_ts, big_g_ts, alpha, k_p[0] / m, k_d[0] / m) >= MIN_HALF_CYCLE_SAMPLES
    next_run = 0
    failures = 0
    unfinished = n  # runs not yet ended
    while unfinished > 0:
        for lane in range(n_lanes):
            i = lane_run[lane]
            if i < 0:
                if next_run >= n:
                    continue
                i = next_run
                next_run += 1
                lane_run[lane] = i
                lane_j[lane] = 0
                lane_x[lane] = x[i]  # the run's state into its lane (no helper call: see below)
                lane_v[lane] = v[i]
                lane_x_held[lane] = x_held[i]
                lane_v_held[lane] = v_held[i]
                lane_integral[lane] = integral[i]
                lane_kp[lane] = k_p[i * kp_stride]
                lane_kd[lane] = k_d[i * kd_stride]
                lane_bound[lane] = bound[i * bound_stride]
                lane_limit[lane] = n_samples[i * ns_stride]
                lane_omega_loop[lane] = math.sqrt((k_p[i * kp_stride] + k) / m)  # SampledOscillator.omega_loop
                lane_jump_bound[lane] = math.inf if escape else lane_bound[lane]  # escape: the periods are limited
                lane_speed_bound[lane] = speed_bound(lane_bound[lane], lane_omega_loop[lane])
                if jumping:  # jumps pay from about 20 samples per half cycle on
                    if kp_stride == 0 and kd_stride == 0:
                        lane_can_jump[lane] = common_can_jump
                    else:
                        lane_can_jump[lane] = (
                            half_cycle_samples(g_ts, big_g_ts, alpha, k_p[i * kp_stride] / m, k_d[i * kd_stride] / m)
                            >= MIN_HALF_CYCLE_SAMPLES
                        )
                    lane_sign[lane] = 0.0
            kp = lane_kp[lane]
            kd = lane_kd[lane]
            xi = lane_x[lane]
            vi = lane_v[lane]
            xh = 0.0
            vh = 0.0
            if (
                held
            ):  # the held sample only exists with the delay, a latency or the difference (constant for plain kernels)
                xh = lane_x_held[lane]
                vh = lane_v_held[lane]
            ii = lane_integral[lane]
            j = lane_j[lane]
            done = False
            outside = False  # in the escape region (escape mode; only tested where the run is not at rest)
            y_re = 0.0
            y_im = 0.0
            resting = decide and rests_for_good(xi, vi, xh, vh, ii, kp, kd, delay, k, vc)
            if escape and not resting:  # |u^T z_j| > R, in the order of operations of the analysis' numpy test
                r = i * u_stride
                y_re = u[r, 0] * xi + u[r, 2] * vi
                y_im = u[r, 1] * xi + u[r, 3] * vi
                if delay != 0:
                    y_re = y_re + u[r, 4] * xh
                    y_im = y_im + u[r, 5] * xh
                    y_re = y_re + u[r, 6] * vh
                    y_im = y_im + u[r, 7] * vh
                # |y| <= |Re y| + |Im y|: a sum (with room for the roundings) below R needs no hypot call
                if not (abs(y_re) + abs(y_im)) * (1.0 + 1e-15) <= lane_bound[lane]:
                    outside = not (math.hypot(y_re, y_im) <= lane_bound[lane])
            if resting:
                stop_index[i] = j
                done = True
            elif outside:
                diverge_index[i] = j
                done = True
            elif j >= lane_limit[lane]:
                done = True
            else:
                skipped = 0
                if jumping and lane_can_jump[lane] and vi != 0.0:
                    direction = 1.0 if vi > 0.0 else -1.0
                    if direction != lane_sign[lane]:  # a new half cycle: try its jump once
                        lane_sign[lane] = direction
                        room = lane_limit[lane] - j
                        if escape:  # at most the periods that cannot reach the escape region (ESCAPE_JUMP_MARGIN)
                            r = i * u_stride
                            centre = u[r, u.shape[1] - 2]
                            growth = u[r, u.shape[1] - 1]
                            ratio = (ESCAPE_JUMP_MARGIN * lane_bound[lane] - centre) / (abs(y_re) + abs(y_im) + centre)
                            if not ratio > 1.0:
                                room = 0
                            elif growth > 0.0 and math.log(ratio) < room * growth:
                                room = int(math.log(ratio) / growth * ESCAPE_JUMP_MARGIN) - 1
                        xi, vi, skipped, skipped_sum = sliding_jump(
                            xi,
                            vi,
                            room,
                            g_ts,
                            big_g_ts,
                            alpha,
                            kp / m,
                            kd / m,
                            pc.f_C / m,
                            lane_omega_loop[lane],
                            lane_jump_bound[lane],
                        )
                        j += skipped
                        ii = ii + pc.t_s * skipped_sum  # I_{j-1} counts the skipped samples (k_i = 0 here: output only)
                ok = True
                if skipped == 0:
                    xi, vi, xh, vh, ii, _, _, ok = advance_sample(
                        xi, vi, xh, vh, ii, kp, kd, delay, j * pc.t_s, pc, vc, split, False, no_records, 0
                    )  # never records
                    j += 1
                if not ok:
                    failures += 1
                    done = True
                elif (
                    decide
                    and not escape
                    and not (
                        abs(xi - reference_at(j * pc.t_s, vc.r_start, vc.r_velocity)) <= lane_bound[lane]
                        and abs(vi - vc.r_velocity) <= lane_speed_bound[lane]
                    )
                    and escaped(
                        xi - reference_at(j * pc.t_s, vc.r_start, vc.r_velocity),
                        vi - vc.r_velocity,
                        lane_bound[lane],
                        lane_omega_loop[lane],
                    )
                ):  # the deviation from the reference
                    diverge_index[i] = j
                    done = True
            # written here, not by a helper: an inlined call taking the arrays, with a run-time branch
            # (held), kept an atomic incref/decref of each array in every period (RESULTS_variants.md);
            # the held entries are written unconditionally, since a lane reads them only where held
            lane_x[lane] = xi
            lane_v[lane] = vi
            lane_x_held[lane] = xh
            lane_v_held[lane] = vh
            lane_integral[lane] = ii
            lane_j[lane] = j
            if done:  # the run's final state to its entries
                x[i] = xi
                v[i] = vi
                if held:  # the caller's held sample only exists with the delay, a latency or the difference
                    x_held[i] = xh
                    v_held[i] = vh
                integral[i] = ii
                lane_run[lane] = -1
                unfinished -= 1
    return failures


def speed_bound(bound, omega_loop):
    """A speed below which |v|/omega_loop <= bound holds for certain: the product bound omega_loop,
    less 1e-14 relative for its two roundings (the division's test then never decides it
    otherwise); -1 where that is not safe (tiny, zero, negative or NaN product). ``run_lanes``
    tests |v| against it first, so that the division of ``core.period.escaped``, the last
    link of every period's chain, runs only near the bound (same decisions)."""
    speed = bound * omega_loop * (1.0 - 1e-14)
    if not speed >= 1e-290:
        return -1.0
    if speed > 1.7976931348623157e308:  # inf (an infinite |v| must still fail the test)
        return 1.7976931348623157e308
    return speed


def variant_flags(delay, pc, vc):
    """The ``FIXED_VARIANTS`` bit mask of ``VariantConstants`` (the latency bit only where it splits
    the period, ``core.period.splits_period``)."""
    return (
        (LATENCY if splits_period(delay, vc.latency, pc.t_s) else 0)
        | (INTEGRAL if vc.k_i != 0.0 else 0)
        | (QUANTUM if vc.quantum != 0.0 else 0)
        | (REFERENCE if vc.r_start != 0.0 or vc.r_velocity != 0.0 else 0)
        | (COMPENSATION if vc.compensation != 0.0 else 0)
        | (DIFFERENCE if vc.difference != 0.0 else 0)
    )
