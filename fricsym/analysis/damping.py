"""Viscous damping with dry friction (Ch. 5): the checks of the derived formulas on the exact simulator.

The formulas of :mod:`fricsym.formulas.ch5` are derived with sympy; the functions here give
the independent numbers they are compared with in the Ch. 5 notebook and in the tests:

* :func:`neimark_sacker_damping` — δ_NS(p), the damping at which gain p is frictionlessly
  marginal (the root of p_NS(δ) = p);
* :func:`frictionless_loop_matrix`, :func:`frictionless_spectral_radius` — the one-period loop
  matrix from ``scipy.linalg.expm`` of the augmented system (x, v, f_u), independent of the
  derivation;
* :func:`frictionless_decay` — a frictionless exact run long enough to tell decay from growth;
* :func:`one_period_with_reversal` — one exact period with a reversal inside it, against the
  prediction of the complex jump factor e(φ) (§5.2);
* :func:`proven_divergent` — a run that enters the escape region (a proof that it never rests);
* :func:`damped_boundary_ratios` — the closed-form critical positions over the simulated
  boundary on a grid of (p, δ/δ_NS(p)).

Everything is dimensionless: m = t_s = 1, so k_p = p, b = δ and k_d = d.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt
import scipy.linalg as sl
from scipy.optimize import brentq

from .. import _validation as V
from ..formulas import ch5
from ..simulation import SampledOscillator, simulate
from .charts import basin_of_attraction
from .stepping import DIVERGED
from .sweeps import critical_over_f0_cached

__all__ = [
    "neimark_sacker_damping",
    "frictionless_loop_matrix",
    "frictionless_spectral_radius",
    "FrictionlessDecay",
    "frictionless_decay",
    "one_period_with_reversal",
    "proven_divergent",
    "damped_boundary_ratios",
]

#: the bracket of the root search of δ_NS: p_NS(60) ≈ 3540 covers every gain of the chapter
_DELTA_BRACKET = (1e-9, 60.0)


def _ns_damping(p: float) -> float:
    low, high = min(_DELTA_BRACKET[0], p / 4.0), _DELTA_BRACKET[1]  # p_NS(δ) ≈ 2δ: p/4 lies below the root
    while float(ch5.neimark_sacker_gain(high)) < p:  # p_NS grows like δ²: double until it brackets p
        high *= 2.0
    return float(brentq(lambda delta: float(ch5.neimark_sacker_gain(delta)) - p, low, high, xtol=1e-14))


def neimark_sacker_damping(p: npt.ArrayLike) -> float | np.ndarray:
    """δ_NS(p): the damping δ = b t_s/m at which p = p_NS(δ) (det W_b = 1), derived here for §5.2.

    Without friction, damping δ > δ_NS(p) stabilises gain p (below the flip boundary); with
    friction the critical initial position x0_crit(δ) grows to infinity as δ → δ_NS(p).
    p_NS(δ) = δ²(e^δ − 1)/(e^δ − 1 − δ) is increasing, so the root is unique; it is found by
    Brent's method to 1e-14 absolute. δ_NS ≈ p/2 − p²/24 for small p.

    Parameters
    ----------
    p : float or array_like
        Dimensionless gain k_p t_s²/m [1]; 0 < p < inf.

    Returns
    -------
    float or ndarray
        δ_NS [1], of the shape of ``p``.
    """
    p = V.check_positive("p", p)
    out = np.array([_ns_damping(float(value)) for value in np.ravel(p)]).reshape(np.shape(p))
    return V.as_result(out)


def frictionless_loop_matrix(p: float, delta: float, *, d: float = 0.0, delay: int = 0) -> np.ndarray:
    """The one-period loop matrix of frictionless sampled PD control, from the matrix exponential.

    Independent of the derivation of §5.1/§5.3: the held force is a constant state, so
    (x, v, f_u) obeys x' = v, v' = −δ v + f_u, f_u' = 0 (m = t_s = 1) and Φ = expm(M) over one
    period gives the plant's response (A = Φ_xv, B = Φ_f). Without delay the loop matrix is
    A + B (−p, −d) (2 x 2, z = (x, v)); with the unit delay the held force is a third state
    (3 x 3, z = (x, v, f_u)).

    Parameters
    ----------
    p : float
        Gain k_p t_s²/m [1], 0 <= p < inf.
    delta : float
        Damping b t_s/m [1], 0 <= delta < inf.
    d : float, optional
        Derivative gain k_d t_s/m [1], 0 <= d < inf.
    delay : {0, 1}, optional
        Samples of delay of the control law.

    Returns
    -------
    ndarray, shape (2, 2) or (3, 3)
    """
    p = V.check_scalar("p", p, V.check_nonnegative)
    delta = V.check_scalar("delta", delta, V.check_nonnegative)
    d = V.check_scalar("d", d, V.check_nonnegative)
    delay = V.check_int("delay", delay, 0, 1)
    generator = np.array([[0.0, 1.0, 0.0], [0.0, -delta, 1.0], [0.0, 0.0, 0.0]])
    phi = sl.expm(generator)
    plant, force = phi[:2, :2], phi[:2, 2]
    gains = np.array([-p, -d])
    if delay == 0:
        return plant + np.outer(force, gains)
    return np.block([[plant, force[:, None]], [gains[None, :], np.zeros((1, 1))]])


def frictionless_spectral_radius(
    p: npt.ArrayLike, delta: npt.ArrayLike, *, d: npt.ArrayLike = 0.0, delay: int = 0
) -> float | np.ndarray:
    """max |λ| of :func:`frictionless_loop_matrix`, element by element over broadcast arrays.

    The frictionless loop is stable iff the radius is below 1 (§5.1 for d = 0, §5.3).

    Parameters
    ----------
    p, delta, d : float or array_like
        As in :func:`frictionless_loop_matrix`; broadcast together.
    delay : {0, 1}, optional

    Returns
    -------
    float or ndarray
        The spectral radius [1], of the broadcast shape.
    """
    p = V.check_nonnegative("p", p)
    delta = V.check_nonnegative("delta", delta)
    d = V.check_nonnegative("d", d)
    delay = V.check_int("delay", delay, 0, 1)
    arrays = np.broadcast_arrays(np.asarray(p, dtype=float), np.asarray(delta, dtype=float), np.asarray(d, dtype=float))
    flat = [a.ravel() for a in arrays]
    radii = [
        float(np.abs(np.linalg.eigvals(frictionless_loop_matrix(a, b, d=c, delay=delay))).max())
        for a, b, c in zip(*flat, strict=True)
    ]
    return V.as_result(np.array(radii).reshape(arrays[0].shape))


@dataclass(frozen=True)
class FrictionlessDecay:
    """A frictionless exact run from x0 = 1, v0 = 0 (m = t_s = 1): does it decay or grow?

    Attributes
    ----------
    radius : float
        Spectral radius r of the loop (:func:`frictionless_spectral_radius`) [1].
    n_samples : int
        ceil(ln 100/|ln r|) + 10: long enough for the amplitude to change by a factor 100.
    amplitude : float
        max |x_j| over the last ``last`` samples of the simulated run [1, units of x0].
    """

    radius: float
    n_samples: int
    amplitude: float

    @property
    def decays(self) -> bool:
        """The amplitude has shrunk below x0/2."""
        return self.amplitude < 0.5

    @property
    def grows(self) -> bool:
        """The amplitude has grown beyond 2 x0."""
        return self.amplitude > 2.0


def frictionless_decay(p: float, delta: float, *, d: float = 0.0, delay: int = 0, last: int = 10) -> FrictionlessDecay:
    """Simulate frictionless sampled PD control (``fs.simulate``, f_C = 0) from x0 = 1 for a telling horizon.

    The horizon comes from the spectral radius r of :func:`frictionless_loop_matrix`
    (independent of the derived formulas): ceil(ln 100/|ln r|) + 10 samples, so a stable loop
    has decayed below x0/2 and an unstable one grown beyond 2 x0 (the last ``last`` samples
    cover an oscillation's peaks).

    Parameters
    ----------
    p : float
        Gain k_p t_s²/m [1], 0 < p < inf.
    delta : float
        Damping b t_s/m [1], 0 <= delta < inf.
    d : float, optional
        Derivative gain k_d t_s/m [1], 0 <= d < inf.
    delay : {0, 1}, optional
    last : int, optional
        Samples at the end over which the amplitude is taken, 1 <= last.

    Returns
    -------
    FrictionlessDecay

    Raises
    ------
    ValueError
        If the radius is within 1e-3 of 1: the loop is too close to its boundary to tell.
    """
    p = V.check_scalar("p", p, V.check_positive)
    last = V.check_int("last", last, 1)
    radius = float(frictionless_spectral_radius(p, delta, d=d, delay=delay))
    if abs(radius - 1.0) < 1e-3:
        raise ValueError(f"(p, delta, d) = ({p}, {delta}, {d}) has spectral radius {radius:.6f}: too close to 1")
    n_samples = max(int(math.ceil(math.log(100.0) / abs(math.log(radius)))) + 10, last)
    system = SampledOscillator(m=1.0, f_C=0.0, k_p=p, t_s=1.0, b=delta, k_d=d, delay=delay)
    run = simulate(system, 1.0, 0.0, n_samples=n_samples)
    return FrictionlessDecay(radius, n_samples, float(np.abs(run.x[-last:]).max()))


def one_period_with_reversal(p: float, delta: float, phase: float, *, radius: float = 7.0) -> tuple[complex, complex]:
    """One exact period with a reversal inside it, and the prediction of the jump factor (§5.2).

    In the complex coordinate Z = y_x + γ y_v about the centre (−f0, 0) (f0 = 1, m = t_s = 1),
    the start is placed so that the frictionless spiral λ_b^τ Z_j crosses the axis v = 0 at
    −``radius`` after ``phase`` of the period. ``fs.simulate`` runs one period; the derived
    prediction about the new centre (+f0, 0) is Z_{j+1} = −λ_b^{1−φ} (R − 2 f0 e(φ)) with the
    complex jump factor e(φ) of :func:`fricsym.formulas.reversal_jump_factor`.

    Parameters
    ----------
    p : float
        Gain k_p t_s²/m [1], with complex eigenvalues of W_b (0 < p, below the real-eigenvalue
        region of large damping).
    delta : float
        Damping b t_s/m [1], 0 <= delta.
    phase : float
        Crossing phase φ, 0 < phase < 1 (fraction of the period).
    radius : float, optional
        R, the distance to the old centre at the crossing, in units of f0; R > 2 (the body
        moves on after the reversal).

    Returns
    -------
    (complex, complex)
        Z_{j+1} from the simulation and from the jump factor [units of f0].
    """
    p = V.check_scalar("p", p, V.check_positive)
    delta = V.check_scalar("delta", delta, V.check_nonnegative)
    phase = V.check_scalar("phase", phase, lambda n, v: V.check_open_interval(n, v, 0.0, 1.0))
    radius = V.check_scalar("radius", radius, lambda n, v: V.check_open_interval(n, v, 2.0, math.inf))
    W = ch5.W_damped(p, delta, 1.0)
    eigenvalues = np.linalg.eigvals(W)
    lam = eigenvalues[np.argmax(eigenvalues.imag)]
    if lam.imag <= 0.0:
        raise ValueError(f"(p, delta) = ({p}, {delta}): W_b has real eigenvalues, the motion does not turn")
    gamma = (lam - W[0, 0]) / W[1, 0]  # (1, γ) W_b = λ_b (1, γ)
    z_start = radius * abs(lam) ** (-phase) * np.exp(1j * (np.pi - np.angle(lam) * phase))
    y_v = z_start.imag / gamma.imag
    y_x = z_start.real - gamma.real * y_v
    system = SampledOscillator(m=1.0, f_C=p, k_p=p, t_s=1.0, b=delta)  # f0 = f_C/k_p = 1
    run = simulate(system, y_x + 1.0, y_v, n_samples=1)
    simulated = (run.x[1] + 1.0) + gamma * run.v[1]
    predicted = -(lam ** (1 - phase)) * (radius - 2 * ch5.reversal_jump_factor(p, delta, phase))
    return complex(simulated), complex(predicted)


def proven_divergent(system: SampledOscillator, x0: float, v0: float = 0.0) -> bool:
    """The exact run from (x0, v0) enters the escape region of :mod:`fricsym.analysis.escape`.

    A True is a proof that the motion never comes to rest (it grows without bound); False means
    it stopped or was not decided within :data:`fricsym.analysis.MAX_HORIZON`.

    Parameters
    ----------
    system : SampledOscillator
    x0 : float
        Initial position [m].
    v0 : float, optional
        Initial velocity [m/s].
    """
    basin = basin_of_attraction(system, [x0], [v0])
    return int(basin.outcome[0, 0]) == DIVERGED


def damped_boundary_ratios(
    p_values: npt.ArrayLike,
    fractions: npt.ArrayLike,
    *,
    methods: Sequence[str] = ("phase_resolved", "peak_map"),
    rtol: float = 1e-6,
) -> dict[str, np.ndarray]:
    """Closed-form over simulated critical initial position on a (p, δ/δ_NS(p)) grid (§5.2).

    For each gain p and each fraction, δ = fraction · δ_NS(p) (:func:`neimark_sacker_damping`),
    so det W_b > 1 everywhere on the grid; the simulated boundary is
    :func:`fricsym.analysis.critical_over_f0_cached` (v0 = 0, memoised), the closed forms are
    :func:`fricsym.formulas.critical_initial_position_damped` with each method.

    Parameters
    ----------
    p_values : sequence of float
        Gains p = k_p t_s²/m [1], each > 0.
    fractions : sequence of float
        δ/δ_NS(p), each in [0, 1).
    methods : sequence of str, optional
        Methods of ``critical_initial_position_damped``.
    rtol : float, optional
        Relative resolution of the boundary search.

    Returns
    -------
    dict
        method -> ndarray of shape (len(p_values), len(fractions)) of the ratios [1].
    """
    gains = np.ravel(V.check_positive("p_values", p_values))
    shares = np.ravel(V.check_closed_interval("fractions", fractions, 0.0, 1.0))
    if np.any(shares >= 1.0):
        raise ValueError(f"fractions must be below 1 (delta < delta_NS), got {shares.max()!r}")
    for method in methods:
        V.check_choice("methods", method, ("phase_resolved", "peak_map", "passivity"))
    ratios = {method: np.empty((gains.size, shares.size)) for method in methods}
    for i, p in enumerate(gains):
        d_ns = float(neimark_sacker_damping(p))
        for j, fraction in enumerate(shares):
            delta = float(fraction) * d_ns
            simulated = critical_over_f0_cached(float(p), delta, rtol=rtol)
            for method in methods:
                closed_form = ch5.critical_initial_position_damped(p, p, delta, method=method)
                ratios[method][i, j] = float(closed_form) / simulated
    return ratios
