"""Exact event-driven simulation of the sampled-data oscillator with Coulomb friction.

``simulate`` follows one run through the scalar core ``fricsym.core.period`` (the
closed-form pieces of thesis §2.3, Eqs. 2.30-2.33, generalised to b, k >= 0, and the
discrete-state evolution of thesis §2.3.2; see that module's docstring), recording the
pieces for dense output and the velocity zeros. It is the project's ground truth;
``simulate_batch`` runs the same core over many runs.

The contract of a trajectory: it always has n_samples + 1 samples. ``diverged`` /
``diverge_index`` flag the first sample j with max(|x_j|, |v_j|/omega_loop) >
divergence_factor * max(|x0|, |v0|/omega_loop, f0) (omega_loop = sqrt((k_p + k)/m); the
held sample included with delay=1), with the default bound of ``simulate_batch``
(``DIVERGENCE_FACTOR`` = 1e3), so both give the same flags run by run; with a reference
the test is on the deviation (x_j - r_j, v_j - V). The motion is
followed past the bound, since it is still exact; only samples that would overflow (a
non-finite state, after ~1e308) and everything after them are NaN.

Tolerances: ``STICK_RTOL`` (the stick test) and ``SNAP_RTOL`` (a velocity zero that falls
on a sampling instant), defined once in ``fricsym.core.period``. No sympy here.
"""

from __future__ import annotations

import math
from typing import overload

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .._validation import check_initial, check_int, check_positive, check_scalar
from ..core.period import (
    DIVERGENCE_FACTOR,
    MAX_PIECES,
    REC_EVENT_STUCK,
    REC_PIECE,
    REC_WIDTH,
    SNAP_RTOL,
    STICK_RTOL,
    PeriodConstants,
    VariantConstants,
    advance_sample,
    controller_forces,
    escaped,
    quantise,
    reference_at,
    rests_for_good,
    splits_period,
)
from ..engines.numpy_engine import flow_coefficients_array
from ..results import NOT_REACHED, Trajectory
from .system import Ramp, SampledOscillator, check_reference, check_system

__all__ = [
    "DIVERGENCE_FACTOR",
    "NOT_REACHED",
    "STICK_RTOL",
    "SNAP_RTOL",
    "Trajectory",
    "simulate",
]


class _ExactPieces:
    """The stored closed-form pieces of one exact run, evaluated for ``Trajectory.dense``."""

    def __init__(self, pc: PeriodConstants, starts: ArrayLike, x0: ArrayLike, v0: ArrayLike, c: ArrayLike) -> None:
        self.pc = pc
        self.starts = np.asarray(starts, dtype=float)
        self.x0 = np.asarray(x0, dtype=float)
        self.v0 = np.asarray(v0, dtype=float)
        self.c = np.asarray(c, dtype=float)

    def __call__(self, t: NDArray[np.float64]) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        shape = t.shape
        times = t.ravel()
        idx = np.clip(np.searchsorted(self.starts, times, side="right") - 1, 0, len(self.starts) - 1)
        tau = np.maximum(times - self.starts[idx], 0.0)
        alpha, w2, beta2 = self.pc.alpha, self.pc.w2, self.pc.beta2
        g, gp, big_g = flow_coefficients_array(alpha, w2, beta2, tau)
        x = self.x0[idx] + self.v0[idx] * g + self.c[idx] * big_g
        v = self.v0[idx] * gp + self.c[idx] * g
        return x.reshape(shape), v.reshape(shape)


@overload
def divergence_bound(
    sys: SampledOscillator,
    divergence_factor: float,
    x0: float,
    v0: float,
    x_held: float,
    v_held: float,
    reference: Ramp | None = None,
) -> float: ...
@overload
def divergence_bound(
    sys: SampledOscillator,
    divergence_factor: float,
    x0: float | NDArray[np.float64],
    v0: float | NDArray[np.float64],
    x_held: float | NDArray[np.float64],
    v_held: float | NDArray[np.float64],
    reference: Ramp | None = None,
) -> float | NDArray[np.float64]: ...
def divergence_bound(
    sys: SampledOscillator,
    divergence_factor: float,
    x0: float | NDArray[np.float64],
    v0: float | NDArray[np.float64],
    x_held: float | NDArray[np.float64],
    v_held: float | NDArray[np.float64],
    reference: Ramp | None = None,
) -> float | NDArray[np.float64]:
    """divergence_factor * max(|x0|, |v0|/omega_loop, f0[, |x_held|, |v_held|/omega_loop]) [m].

    Scalars or arrays (the bound of ``simulate`` and ``simulate_batch``). With a ``reference``
    (a ``Ramp``) the states are its deviations x - r, v - V (r = r(-t_s) for the held sample):
    a tracking run diverges when its error grows, not when it follows the ramp away.
    """
    divergence_factor = check_scalar("divergence_factor", divergence_factor, check_positive)
    if reference is not None and (reference.start != 0.0 or reference.velocity != 0.0):
        x0, v0 = x0 - reference.start, v0 - reference.velocity
        x_held, v_held = x_held - reference(-sys.t_s), v_held - reference.velocity
    omega_loop = sys.omega_loop
    scale = np.maximum(np.maximum(np.abs(x0), np.abs(v0) / omega_loop), sys.f0)
    if sys.holds_previous_sample:
        scale = np.maximum(scale, np.maximum(np.abs(x_held), np.abs(v_held) / omega_loop))
    bound = divergence_factor * scale
    return float(bound) if np.ndim(bound) == 0 else bound


def simulate(
    sys: SampledOscillator,
    x0: float,
    v0: float = 0.0,
    *,
    n_samples: int,
    reference: float | Ramp | None = None,
    x_prev: float | None = None,
    v_prev: float | None = None,
    divergence_factor: float = DIVERGENCE_FACTOR,
) -> Trajectory:
    """Exact piecewise-analytical simulation of the sampled-data oscillator (the ground truth).

    m x'' + b x' + k x + f_C sgn(x') = f_u,j on [t_j, t_j + t_s), f_u,j = -k_p x_{j-d}
    - k_d v_{j-d} (thesis Eqs. 2.21/2.22/2.28 with damping, stiffness and PD gain), with
    the discrete-state evolution of thesis §2.3.2 (``fricsym.core.period``), and the
    variants of the system: stiction f_S, integral action k_i, latency, quantum, friction
    compensation, velocity estimate, and the reference (``reference``): then f_u,j =
    k_p e_{j-d} + k_d (r'_{j-d} - v_hat_{j-d}) + k_i I_{j-d} + f_hat_C sgn(v_hat_{j-d}),
    e_j = r_j - y_j (``fricsym.simulation.system``). A ramp (V != 0) never rests for good.

    When a run rests for good (``stopped``): the body is at rest at a sample and no force
    still to come can move it, i.e. |f - k x_j| <= f_S for the force of that sample at rest
    (all later samples repeat it) and, with the unit delay or a latency, for the previous
    force that still acts first. With integral action the forces repeat only if the
    quantised sample is exactly 0 (otherwise the integral grows until it breaks the body
    loose): with k_i > 0 a run stops for good only at y_j = 0, never with a quantiser.

    Parameters
    ----------
    sys : SampledOscillator
        The system (any p, delay, b, k, k_d).
    x0 : float
        Initial position x(0) [m], finite.
    v0 : float, optional
        Initial velocity v(0) [m/s], finite.
    n_samples : int
        Number of sampling periods to simulate, >= 0 (keyword-only).
    reference : None, float or Ramp, optional
        The reference r_j: None (default) the target 0, a number a constant target [m],
        ``Ramp(start, velocity)`` the ramp r_j = start + velocity t_j.
    x_prev, v_prev : float, optional
        With delay=1: the sample (x_{-1}, v_{-1}) held on [0, t_s); with a latency: the
        sample whose force acts on [0, tau) (with zero integral; v_prev is its velocity
        estimate); with the differenced velocity y_{-1} = q(x_prev); default (x0, v0).
    divergence_factor : float, optional
        ``diverged``/``diverge_index`` flag the first sample with max(|x_j|,
        |v_j|/omega_loop) > divergence_factor * max(|x0|, |v0|/omega_loop, f0) (held sample
        included with delay=1 or a latency); 0 < divergence_factor < inf, default
        ``DIVERGENCE_FACTOR`` (1e3, as ``simulate_batch``). The run goes on past the bound.

    Returns
    -------
    Trajectory
        Arrays of shape (n_samples + 1,) (NaN only from a sample that would overflow on),
        the integral t_s sum_{i<=j} (y_i - r_i) (= -I_j of e = r - y; t_s sum y_i for the
        target 0), velocity zeros, stop and divergence flags and indices
        (``NOT_REACHED`` if none), dense output.
    """
    check_system(sys)
    n_samples = check_int("n_samples", n_samples, 0)
    x0, v0, x_held, v_held = check_initial(sys, x0, v0, x_prev, v_prev)
    ramp = check_reference(reference)
    bound = divergence_bound(sys, divergence_factor, x0, v0, x_held, v_held, ramp)
    pc = sys.period_constants
    vc = sys.tracking_constants(ramp)
    k_p, k_d, delay, k, t_s = sys.k_p, sys.k_d, sys.delay, sys.k, sys.t_s
    split = splits_period(delay, sys.latency, t_s)
    omega_loop = sys.omega_loop
    xs = np.full(n_samples + 1, np.nan)
    vs = np.full(n_samples + 1, np.nan)
    integrals = np.full(n_samples + 1, np.nan)
    forces = np.full(n_samples, np.nan)
    rec = np.empty((min(4 * n_samples + 8, 4096), REC_WIDTH))
    n_rec = 0
    x, v = x0, v0
    integral = 0.0  # I_{j-1}: the pre-start sample carries no integral
    xs[0], vs[0] = x, v
    stop_index = diverge_index = NOT_REACHED
    for j in range(n_samples + 1):
        if rests_for_good(x, v, x_held, v_held, integral, k_p, k_d, delay, k, vc):
            stop_index = j
            _fill_rest(sys, vc, j, x, x_held, v_held, integral, xs, vs, integrals, forces)
            rec, n_rec = _append(rec, n_rec, j * t_s, x)
            break
        if j == n_samples:
            integrals[j] = integral + t_s * (
                quantise(x, sys.quantum) - reference_at(j * t_s, vc.r_start, vc.r_velocity)
            )
            break
        while True:  # the record buffer grows and the period is redone (the step is deterministic)
            step = advance_sample(
                x, v, x_held, v_held, integral, k_p, k_d, delay, j * t_s, pc, vc, split, True, rec, n_rec
            )
            if step[6] <= rec.shape[0]:
                break
            rec = _grown(rec, step[6])
        x_next, v_next, x_held, v_held, integral, forces[j], n_next, ok = step
        integrals[j] = integral
        if not ok:
            raise RuntimeError(f"more than {MAX_PIECES} velocity zeros in one period for {sys!r}")
        if not (math.isfinite(x_next) and math.isfinite(v_next)):
            # the state would overflow: this sample and every later one are NaN
            diverge_index = min(diverge_index, j + 1)
            break
        x, v, n_rec = x_next, v_next, n_next
        xs[j + 1], vs[j + 1] = x, v
        if diverge_index == NOT_REACHED and escaped(
            x - reference_at((j + 1) * t_s, vc.r_start, vc.r_velocity), v - vc.r_velocity, bound, omega_loop
        ):
            diverge_index = j + 1
    if n_rec == 0:
        rec, n_rec = _append(rec, n_rec, 0.0, x0, v0)
    rows = rec[:n_rec]
    pieces = rows[rows[:, 0] == REC_PIECE]
    events = rows[rows[:, 0] != REC_PIECE]
    return Trajectory(
        system=sys,
        t=np.arange(n_samples + 1, dtype=np.float64) * t_s,
        x=xs,
        v=vs,
        control_force=forces,
        stopped=stop_index != NOT_REACHED,
        stop_index=stop_index,
        reversal_times=events[:, 1].copy(),
        reversal_positions=events[:, 2].copy(),
        reversal_sticks=events[:, 0] == REC_EVENT_STUCK,
        method="exact",
        diverged=diverge_index != NOT_REACHED,
        diverge_index=diverge_index,
        integral=integrals,
        _dense=_ExactPieces(pc, pieces[:, 1], pieces[:, 2], pieces[:, 3], pieces[:, 4]),
    )


def _fill_rest(
    sys: SampledOscillator,
    vc: VariantConstants,
    j: int,
    x: float,
    x_held: float,
    v_held: float,
    integral: float,
    xs: NDArray[np.float64],
    vs: NDArray[np.float64],
    integrals: NDArray[np.float64],
    forces: NDArray[np.float64],
) -> None:
    """The samples from a permanent stop at sample j on: at rest at x, the controller repeats.

    The force of sample j is the one the loop applies there (the unit delay's from the held
    sample); every later sample sees (x, 0) and an integral that grows by t_s (y - r) per
    sample (it acts only when k_i > 0, and then y = r; a ramp never stops).
    """
    k_p, k_d, t_s = sys.k_p, sys.k_d, sys.t_s
    y = quantise(x, sys.quantum)
    steps = np.arange(len(xs) - j)
    integrals[j:] = integral + t_s * (y - vc.r_start) * (steps + 1)
    f_old, f_rest, _, _ = controller_forces(x, 0.0, x_held, v_held, integral, k_p, k_d, j * t_s, t_s, vc)
    if j < len(forces):
        forces[j] = f_old if sys.delay == 1 else f_rest
        forces[j + 1 :] = f_rest  # with k_i > 0 a stop needs y = 0: the integral is constant
    xs[j:] = x
    vs[j:] = 0.0


def _grown(rec: NDArray[np.float64], needed: int) -> NDArray[np.float64]:
    bigger = np.empty((max(2 * rec.shape[0], needed + 16), REC_WIDTH))
    bigger[: rec.shape[0]] = rec
    return bigger


def _append(
    rec: NDArray[np.float64], n_rec: int, t: float, x: float, v: float = 0.0
) -> tuple[NDArray[np.float64], int]:
    """A piece at rest (or, for an empty run, the initial state) starting at t."""
    if n_rec >= rec.shape[0]:
        rec = _grown(rec, n_rec + 1)
    rec[n_rec] = (REC_PIECE, t, x, v, 0.0)
    return rec, n_rec + 1
