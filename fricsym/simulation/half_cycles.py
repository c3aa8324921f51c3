"""Per-half-cycle measures of a run: the peaks, the shape of their envelope, the friction work.

The thesis reads its experiments half cycle by half cycle: the envelope of the vibration
peaks is concave for the sampled loop with Coulomb friction (§2.2, Figs. 2.9–2.10), linear
for the continuous sliding oscillator (Eq. 2.26) and convex for viscous damping (Fig. 2.4).
These functions measure that from any run's arrays, whatever simulated it (the exact
simulator, the friction-law loop, a peer engine). numpy only.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .._validation import as_float_array, check_positive, check_scalar
from .system import SampledOscillator, check_system

__all__ = ["half_swing_peaks", "EnvelopeShape", "envelope_shape", "friction_work_per_half_cycle"]

CONCAVITY_THRESHOLD = 0.02
"""|concavity index| below this (a share of x0) counts as a linear envelope."""


def _check_curve(t: ArrayLike, x: ArrayLike) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    t, x = as_float_array("t", t), as_float_array("x", x)
    if t.ndim != 1 or t.shape != x.shape:
        raise ValueError(f"t and x must be 1-D arrays of one length, got shapes {t.shape} and {x.shape}")
    return t, x


def half_swing_peaks(t: ArrayLike, x: ArrayLike) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """(t_n [s], A_n [m]): the largest |x| of each complete half swing of a densely sampled x(t).

    A half swing runs between two sign changes of x (zero crossings of the position); the
    part before the first crossing is the first half swing (it starts at t[0], typically a
    start at rest at its peak), the part after the last crossing is incomplete and left out.
    The peaks are as accurate as the sampling of x resolves them.

    Parameters
    ----------
    t, x : array_like, 1-D, one length
        Times [s] and positions [m (rad)], e.g. a run's ``t_dense`` and ``x_dense``.

    Returns
    -------
    t_n, A_n : ndarray
        The time of each peak and its magnitude |x| (empty if x never changes sign).
    """
    t, x = _check_curve(t, x)
    crossings = np.flatnonzero(np.sign(x[1:]) * np.sign(x[:-1]) < 0) + 1
    bounds = np.concatenate(([0], crossings))
    at = [a + int(np.argmax(np.abs(x[a:b]))) for a, b in zip(bounds[:-1], bounds[1:], strict=False)]
    return t[at], np.abs(x[at])


class EnvelopeShape(NamedTuple):
    """The envelope of the half-swing peaks: its shape, concavity index and the peaks used."""

    shape: str
    """"concave", "convex", "linear", "grows" or "too few swings"."""
    # a field named like tuple.index, which it shadows (the public name is kept)
    index: float  # type: ignore[assignment]
    """Mean height of the interior peaks above the first-to-last chord, in units of x0 (NaN
    unless decaying with at least three peaks)."""
    t: NDArray[np.float64]
    peaks: NDArray[np.float64]


def envelope_shape(t: ArrayLike, x: ArrayLike, x0: float, *, threshold: float = CONCAVITY_THRESHOLD) -> EnvelopeShape:
    """Classify the envelope of the half-swing peaks of x(t) (concave as in thesis Fig. 2.9).

    The peaks of :func:`half_swing_peaks` above 1e-3 |x0| are compared with the straight
    chord from the first to the last: the concavity index is the mean height of the interior
    peaks above the chord, divided by |x0|. **concave** (the decay accelerates, as in the
    thesis' experiments) when the index exceeds ``threshold``, **convex** (exponential-like
    decay) below -``threshold``, **linear** in between (Coulomb friction alone, Eq. 2.26);
    **grows** when the last peak exceeds the first; "too few swings" below three peaks.

    Parameters
    ----------
    t, x : array_like, 1-D, one length
        Dense times [s] and positions [m (rad)] of one run.
    x0 : float
        Initial position [m (rad)], != 0: the unit of the index.
    threshold : float, optional
        > 0; default 0.02 (2 % of x0).

    Returns
    -------
    EnvelopeShape
    """
    x0 = check_scalar("x0", x0)
    if x0 == 0:
        raise ValueError("x0 must be nonzero (it is the unit of the concavity index), got 0.0")
    threshold = check_scalar("threshold", threshold, check_positive)
    t_n, a_n = half_swing_peaks(t, x)
    keep = a_n > 1e-3 * abs(x0)
    t_n, a_n = t_n[keep], a_n[keep]
    if a_n.size < 3:
        return EnvelopeShape("too few swings", float("nan"), t_n, a_n)
    if a_n[-1] > a_n[0]:
        return EnvelopeShape("grows", float("nan"), t_n, a_n)
    chord = a_n[0] + (a_n[-1] - a_n[0]) * (t_n - t_n[0]) / (t_n[-1] - t_n[0])
    index = float(np.mean((a_n[1:-1] - chord[1:-1]) / abs(x0)))
    shape = "concave" if index > threshold else "convex" if index < -threshold else "linear"
    return EnvelopeShape(shape, index, t_n, a_n)


def friction_work_per_half_cycle(
    sys: SampledOscillator, x: ArrayLike, v: ArrayLike, control_force: ArrayLike
) -> NDArray[np.float64]:
    """Friction work per whole half cycle of a sampled run, in units of f_C times the path [-].

    Over one sampling period the held force f_u,j is constant, so for m x'' = f_u - F (no
    spring, no damper) the friction does the work W_j = f_u,j (x_{j+1} - x_j)
    - m/2 (v_{j+1}² - v_j²) (the energy theorem, for any friction law F). A half cycle runs
    from the period after one velocity reversal to the period after the next; its path is
    |x* - x_first| + |x_last - x*| through the turning point x* = x_j - v_j²/(2a) inside the
    reversal period j, a = (f_u,j - sgn(v_j) f_C)/m the deceleration of Coulomb sliding
    (exact for Coulomb friction, an estimate for other laws). For Coulomb friction the
    result is 1 in every half cycle (thesis Eq. 2.12); a law that dissipates less gives less.

    Parameters
    ----------
    sys : SampledOscillator
        The loop (its m [kg] and f_C [N]); k = b = 0 and delay = 0 (the energy theorem above).
    x, v : array_like, shape (n + 1,)
        Sampled positions x_j [m] and velocities v_j [m/s].
    control_force : array_like, shape (n,)
        The held force f_u,j [N] on [t_j, t_{j+1}) (a run's ``control_force``).

    Returns
    -------
    ndarray
        One ratio per whole half cycle (between two reversals inside the run).
    """
    check_system(sys)
    if sys.k != 0 or sys.b != 0 or sys.delay != 0:
        raise ValueError(
            f"sys must have k = 0, b = 0 and delay = 0 (the work balance has no spring or damper), "
            f"got k = {sys.k!r}, b = {sys.b!r}, delay = {sys.delay!r}"
        )
    if not sys.f_C > 0:
        raise ValueError(f"sys.f_C must be > 0 (the unit of the work), got {sys.f_C!r}")
    x, v, force = as_float_array("x", x), as_float_array("v", v), as_float_array("control_force", control_force)
    if x.ndim != 1 or v.shape != x.shape or force.shape != (x.size - 1,):
        raise ValueError(
            f"x and v must have shape (n + 1,) and control_force (n,), got {x.shape}, {v.shape} and {force.shape}"
        )
    work = force * np.diff(x) - 0.5 * sys.m * np.diff(v**2)
    reversal = np.flatnonzero(np.sign(v[:-1]) != np.sign(v[1:]))  # the velocity changes sign in period j
    ratios: list[float] = []
    for j0, j1 in zip(reversal[:-1], reversal[1:], strict=False):
        deceleration = (force[j1] - np.sign(v[j1]) * sys.f_C) / sys.m
        turn = x[j1] - v[j1] ** 2 / (2 * deceleration)
        first, last = j0 + 1, j1 + 1
        path = abs(turn - x[first]) + abs(x[last] - turn)
        ratios.append(work[first:last].sum() / (sys.f_C * path))
    return np.array(ratios)
