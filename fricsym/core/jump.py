"""Skip whole sliding stretches of a half cycle in closed form (plain Python, compiled by numba;
the numpy engine evaluates the same generated kernels over arrays, ``numpy_engine.sliding_jump_array``).

While the body slides in one direction the sampled loop is affine (thesis Eq. 2.34), so n
periods are one closed-form step (``fricsym.derive.beyond_jump``, generated into
``_generated_jump``). ``sliding_jump`` is called once per half cycle, right after a
reversal: it finds the sample n* of the next reversal from the phase angle, skips to
n* − 1 − JUMP_MARGIN, and leaves the last periods and the reversal period itself to the
exact period step. The result equals stepping period by period to rounding (the states
differ by a few ulps of the amplitude per jump; tests pin it). The skipped samples' sum
x_j + ... + x_{j+n-1} (``position_sum``, from the two ends of the jump) keeps the
integral t_s sum x_i that ``simulate_batch`` reports.

Where it applies: no delay, no physical spring (k = 0: the velocity inside a period under
a constant force is monotone, so no sample can hide a reversal), no integral action,
latency or quantiser (they break the affine map), complex eigenvalues of the sliding map.
Damping b and the derivative gain k_d are allowed; stiction only acts at zero velocity and
so does not change a sliding stretch.

The divergence test of the engines is per sample, max(|x_j|, |v_j|/omega_loop) > bound. A
jump is taken only if no skipped sample can pass the bound: x is monotone within a
half cycle (v keeps its sign), so |x| is largest at an end, and |v| is below the derived
envelope. Otherwise the stretch is stepped, and the sample of divergence is the stepped one.
"""

from __future__ import annotations

import math

from ._generated_jump import half_cycle_samples, jump_state, position_sum, samples_to_reversal, velocity_envelope

__all__ = [
    "JUMP_MARGIN",
    "MIN_HALF_CYCLE_SAMPLES",
    "MIN_DEVIATION",
    "half_cycle_samples",
    "jumps_apply",
    "sliding_jump",
]

JUMP_MARGIN = 3
"""Periods stepped before the predicted reversal: covers rounding of the phase near ties."""

MIN_HALF_CYCLE_SAMPLES = 20.0
"""Runs whose half cycle lasts fewer samples are stepped: a jump costs about fifteen steps (measured
crossover at 17-22 samples per half cycle, benchmarks/bench_jumps.py)."""

MIN_DEVIATION = 1e-9
"""Jump only while the distance to the centre exceeds this fraction of f0: below, the stretch
is rounding noise about the band edge and stepping decides it as before."""


def jumps_apply(delay, pc, vc):
    """True for the model classes whose sliding stretches the jump may skip (see the module
    docstring): no delay, no physical spring, no integral action, quantiser, latency, reference,
    compensation or differenced velocity estimate (the closed form is that of f_u = -k_p x - k_d v).

    ``pc``, ``vc``: ``core.period.PeriodConstants`` and ``VariantConstants`` (a latency
    tau = t_s counts as the unit delay: no jumps either). Whether a run's gains give enough
    samples per half cycle is decided per run (``half_cycle_samples``).
    """
    return (
        delay == 0
        and pc.k == 0.0
        and vc.k_i == 0.0
        and vc.quantum == 0.0
        and vc.latency == 0.0
        and vc.compensation == 0.0
        and vc.difference == 0.0
        and vc.r_start == 0.0
        and vc.r_velocity == 0.0
    )


def sliding_jump(x, v, n_left, g, big_g, alpha, kp_m, kd_m, fc_m, omega_loop, bound):
    """Skip the sliding periods before the next reversal; return (x, v, n_skipped, position_sum).

    Parameters are the sample (x [m], v [m/s], v != 0), the number of periods left in the
    horizon, the flow coefficients g [s], G [s^2] at t_s of the piece y'' + 2 alpha y' = 0,
    alpha = b/(2m) [1/s], the gains per unit mass k_p/m [1/s^2], k_d/m [1/s], f_C/m
    [m/s^2], omega_loop [rad/s] and the divergence bound [m] of the run. n_skipped is 0
    when no jump is safe (too close to the reversal, the bound within reach, or the
    stretch at rounding level); then (x, v) are returned unchanged. position_sum [m] is
    x_j + ... + x_{j+n-1}, the skipped samples' share of the integral t_s sum x_i (0 without
    a jump).
    """
    s = 1.0 if v > 0.0 else -1.0
    f0 = fc_m / kp_m
    if abs(x + s * f0) + abs(v) / omega_loop <= MIN_DEVIATION * f0:
        return x, v, 0, 0.0
    n_star = samples_to_reversal(g, big_g, alpha, kp_m, kd_m, fc_m, s, x, v)
    if not n_star < 1e15:  # NaN or beyond reach: step
        return x, v, 0, 0.0
    n = min(int(math.ceil(n_star)) - 1 - JUMP_MARGIN, n_left)
    if n < 2:
        return x, v, 0, 0.0
    x_new, v_new = jump_state(g, big_g, alpha, kp_m, kd_m, fc_m, s, x, v, float(n))
    if not (v_new * s > 0.0):  # the phase estimate overshot (cannot happen but near ties): step
        return x, v, 0, 0.0
    if max(abs(x), abs(x_new)) > bound:
        return x, v, 0, 0.0
    if velocity_envelope(g, big_g, alpha, kp_m, kd_m, fc_m, s, x, v, float(n)) / omega_loop > bound:
        return x, v, 0, 0.0
    return x_new, v_new, n, position_sum(g, big_g, alpha, kp_m, kd_m, fc_m, s, x, v, x_new, v_new, float(n))
