"""The frictionless sampled loop, written once: one-period flow, loop matrices, eigenvalues, state names.

Without friction the sampled loop of ``fricsym.core.period`` is linear. Over one period the
plant m x'' + b x' + k x = f_u (f_u held) maps z = (x, v) to

    z_{j+1} = A z_j + B f_u,    A = [[1 - omega_0^2 G, g], [-omega_0^2 g, g']],  B = (G, g)/m,

with g, g', G at t_s (``period.flow_coefficients``; W of thesis Eq. 2.35 once the
controller f_u = -k_p x - k_d v closes it). The friction force, |F| <= f_C at every
instant, adds -e with e in the box |e_x| <= (f_C/m) int_0^t_s |g|, |e_v| <= (f_C/m)
int_0^t_s |g'| (``friction_box``). With the unit delay the state is
z = (x_j, v_j, x_{j-1}, v_{j-1}) (``state_names``).

The loop matrix is built in two ways, and both stay:

* ``loop_matrices``: the closed form above, vectorised over many gains (the escape region of
  ``fricsym.analysis``, the python-control bridge): the plain loop with or without delay;
* ``stepped_loop_matrix``: the columns are one-period steps of the simulator's own core
  (``period.advance_sample``) from unit states, so every loop structure the step
  knows (integral action; later ones with it) is covered without a formula
  (``loop_eigenvalues``, the design and identification).

They agree to rounding (``tests/test_simulation_system.py`` pins them equal), not bit for
bit: the step sums the same terms in another order. Each keeps the operations, and so the
bits, of the results it has always given.

Unlike the other core modules this one imports numpy (the matrices over many gains and their
eigenvalues) and is never compiled by numba; the architecture test states the exception.
Its functions take a system (a ``SampledOscillator``, checked by the caller), read its
fields and its ``period_constants``, and import nothing else of fricsym.
"""

from __future__ import annotations

import math

import numpy as np

from .period import (
    REC_WIDTH,
    advance_sample,
    flow_coefficients,
    period_constants,
    rests_for_good,
    splits_period,
    variant_constants,
)

__all__ = [
    "STATE_NAMES",
    "friction_box",
    "loop_eigenvalues",
    "loop_matrices",
    "one_period_flow",
    "state_names",
    "stepped_loop_matrix",
]

STATE_NAMES = ("x", "v", "x_prev", "v_prev")
"""Names of the loop state z = (x_j [m], v_j [m/s], x_{j-1} [m], v_{j-1} [m/s]), in state order."""

_NO_RECORDS = np.zeros((0, REC_WIDTH))  # the stepped matrix records nothing


def state_names(delay: int) -> tuple:
    """Names of the loop state in state order: (x, v), and (x_prev, v_prev) with the unit delay."""
    return STATE_NAMES[:2] if delay == 0 else STATE_NAMES


def _sign_changes(alpha, w2, beta2, t_s):
    """Sign changes of g and of g' in (0, t_s): two sorted lists of tau [s].

    Underdamped: omega tau = n pi (g) and omega tau = atan2(omega, alpha) + n pi (g');
    critically/overdamped: g > 0, and g' vanishes once, at tau = ln((alpha + beta)/omega_0)/beta
    (1/alpha at beta = 0).
    """
    if beta2 >= 0.0:  # over- or critically damped: g > 0; g' vanishes at most once
        if w2 == 0.0:
            return [], []  # g' = e^{-2 alpha tau} > 0
        beta = math.sqrt(beta2)
        omega0 = math.sqrt(w2)
        tau = 1.0 / alpha if beta == 0.0 else math.log((alpha + beta) / omega0) / beta
        return [], ([tau] if tau < t_s else [])
    omega = math.sqrt(-beta2)
    g_zeros = [n * math.pi / omega for n in range(1, int(omega * t_s / math.pi) + 2)]
    first = math.atan2(omega, alpha)
    gp_zeros = [(first + n * math.pi) / omega for n in range(0, int(omega * t_s / math.pi) + 2)]
    return [t for t in g_zeros if t < t_s], [t for t in gp_zeros if t < t_s]


def friction_box(alpha, w2, beta2, t_s):
    """(int_0^t_s |g|, int_0^t_s |g'|) [s^2, s], exactly from G and g at their sign changes.

    alpha = b/(2m) [1/s], w2 = omega_0^2 = k/m [1/s^2], beta2 = alpha^2 - w2 [1/s^2] (as in
    ``period.period_constants``), t_s [s] > 0: int |g| = sum |G(tau_{k+1}) - G(tau_k)| and
    int |g'| = sum |g(tau_{k+1}) - g(tau_k)| over the pieces between the sign changes.
    """
    g_zeros, gp_zeros = _sign_changes(alpha, w2, beta2, t_s)
    values = {tau: flow_coefficients(alpha, w2, beta2, tau) for tau in [0.0, t_s, *g_zeros, *gp_zeros]}
    nodes_g = [0.0, *g_zeros, t_s]
    nodes_gp = [0.0, *gp_zeros, t_s]
    int_g = sum(abs(values[b][2] - values[a][2]) for a, b in zip(nodes_g, nodes_g[1:], strict=False))
    int_gp = sum(abs(values[b][0] - values[a][0]) for a, b in zip(nodes_gp, nodes_gp[1:], strict=False))
    return int_g, int_gp


def one_period_flow(system):
    """(A, B, E_x, E_v) of the plant over one period: z_{j+1} = A z_j + B f_u - e, |e_x| <= E_x, |e_v| <= E_v.

    A (2, 2) [1, s; 1/s, 1], B (2,) [m/N, m/(N s)] the response of (x, v) to a force held over
    t_s, E_x [m] and E_v [m/s] the friction box of f_C (module docstring).
    """
    pc = system.period_constants
    m, w2, g, gp, big_g = pc.m, pc.w2, pc.g, pc.gp, pc.big_g
    A = np.array([[1.0 - w2 * big_g, g], [-w2 * g, gp]])
    B = np.array([big_g / m, g / m])
    int_g, int_gp = friction_box(pc.alpha, w2, pc.beta2, pc.t_s)
    return A, B, system.f_C * int_g / m, system.f_C * int_gp / m


def loop_matrices(system, delay, k_p, k_d):
    """Frictionless loop matrices M, shape (n, dim, dim), for the gains k_p[i] [N/m], k_d[i] [N s/m].

    The plant of ``system`` (m, b, k, t_s) closed with f_u = -k_p x_{j-d} - k_d v_{j-d}, d =
    ``delay`` in {0, 1} (dim 2 or 4, ``state_names``); returns (M, E_x, E_v) with the friction
    box of ``one_period_flow``. ``k_p``, ``k_d``: float arrays of shape (n,).
    """
    A, B, e_x, e_v = one_period_flow(system)
    gains = np.stack([k_p, k_d], axis=-1)  # (n, 2)
    feedback = -B[None, :, None] * gains[:, None, :]  # B (-k_p, -k_d): (n, 2, 2)
    n = k_p.shape[0]
    if delay == 0:
        M = A[None] + feedback
    else:
        M = np.zeros((n, 4, 4))
        M[:, :2, :2] = A
        M[:, :2, 2:] = feedback
        M[:, 2, 0] = M[:, 3, 1] = 1.0
    return M, e_x, e_v


def _frictionless_steps(system, x, v, x_held, v_held, n_periods):
    """The states after each of n_periods periods of the loop of ``system`` without friction or
    quantiser, from (x, v) with the held sample (x_held, v_held) and I_{-1} = 0.

    Returns lists of x_j, v_j (j = 1..n_periods) and of I_{j-1} after each period (the integral
    the step carries), the operations of ``fricsym.simulate`` on that system: a sample at which
    the run rests for good stays at (x, 0) with I growing by t_s y.
    """
    pc = period_constants(system.m, 0.0, system.b, system.k, system.t_s)
    vc = variant_constants(pc, 0.0, system.k_i, 0.0, system.latency)  # f_S = f_C = 0, no quantiser
    k_p, k_d, delay, t_s = system.k_p, system.k_d, system.delay, system.t_s
    split = splits_period(delay, system.latency, t_s)
    xs, vs, integrals = [], [], []
    integral = 0.0
    for j in range(n_periods):
        if rests_for_good(x, v, x_held, v_held, integral, k_p, k_d, delay, pc.k, vc):
            y = x  # no quantiser: y = x
            for i in range(j, n_periods):
                xs.append(x)
                vs.append(0.0)
                integrals.append(integral + t_s * y * (i - j + 1))
            break
        x, v, x_held, v_held, integral, _, _, _ = advance_sample(
            x, v, x_held, v_held, integral, k_p, k_d, delay, j * t_s, pc, vc, split, False, _NO_RECORDS, 0
        )
        if not (math.isfinite(x) and math.isfinite(v)):
            x = v = math.nan
        xs.append(x)
        vs.append(v)
        integrals.append(integral)
    return xs, vs, integrals


def stepped_loop_matrix(system):
    """The frictionless loop's one-period map M, z_{j+1} = M z_j, from one-period steps of the core.

    Friction (stiction too) and the quantiser off, the loop is linear, so the columns of M are
    one-period runs from unit states: z = (x, t_s v) [m], with the unit delay (x_j, t_s v_j,
    x_{j-1}, t_s v_{j-1}). With integral action (k_i > 0, delay 0 and no latency only) z =
    (x, t_s v, I_{j-1}/t_s), the integral before the new sample (as
    ``fricsym.derive.ch6_integral``). A run starts with I_{-1} = 0, so the integral's column is
    read off the second period: from x_0 = 1 the first period ends with I_0 = t_s x_0 != 0, and
    M e_3 = (z_2 - M_{:,1} z_1[0] - M_{:,2} z_1[1])/z_1[2].

    Returns an ndarray of shape (2, 2), (3, 3) with integral action or (4, 4) with the delay.
    """
    t_s = system.t_s
    if system.velocity != "measured":
        raise ValueError(
            "loop_eigenvalues: the loop matrix models the measured velocity (velocity='measured'), got "
            f"velocity={system.velocity!r}"
        )
    if system.k_i:
        if system.delay != 0 or system.latency != 0.0:
            raise ValueError(
                "loop_eigenvalues: integral action (k_i > 0) is covered without delay and latency only "
                f"(delay=0, latency=0), got delay={system.delay}, latency={system.latency:g}"
            )

        def state(steps, j):  # z_j = (x_j, t_s v_j, I_{j-1}/t_s) of a run from (1, 0) or (0, 1/t_s)
            xs, vs, integrals = steps
            return np.array([xs[j - 1], vs[j - 1] * t_s, integrals[j - 1] / t_s])  # j >= 1

        from_x = _frictionless_steps(system, 1.0, 0.0, 1.0, 0.0, 2)
        from_v = _frictionless_steps(system, 0.0, 1.0 / t_s, 0.0, 1.0 / t_s, 1)
        col_x, col_v = state(from_x, 1), state(from_v, 1)
        z1, z2 = col_x, state(from_x, 2)
        col_i = (z2 - col_x * z1[0] - col_v * z1[1]) / z1[2]
        return np.column_stack([col_x, col_v, col_i])
    columns = []
    for unit in np.eye(2 if system.delay == 0 else 4):
        x0, v0 = float(unit[0]), float(unit[1] / t_s)
        if system.delay == 0:  # the held sample is the start (it acts during a latency)
            xs, vs, _ = _frictionless_steps(system, x0, v0, x0, v0, 1)
            columns.append((xs[0], vs[0] * t_s))
        else:
            xs, vs, _ = _frictionless_steps(system, x0, v0, float(unit[2]), float(unit[3] / t_s), 1)
            columns.append((xs[0], vs[0] * t_s, x0, v0 * t_s))
    return np.array(columns).T


def loop_eigenvalues(system):
    """Eigenvalues of the frictionless loop's one-period map (``stepped_loop_matrix``).

    |lambda| < 1 for all of them: the frictionless loop is stable. Returns an ndarray of
    complex, shape (2,), (3,) with integral action or (4,) with the unit delay.
    """
    return np.linalg.eigvals(stepped_loop_matrix(system))
