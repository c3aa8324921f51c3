"""Ch. 5 numeric functions: viscous damping with dry friction in the sampled oscillator.

Composites of the formulas generated from :mod:`fricsym.derive.ch5_viscous_friction`:

* :func:`W_damped`, :func:`w_damped`, :func:`neimark_sacker_gain`, :func:`flip_gain` evaluate
  the closed form for δ ≥ ``SMALL_DELTA`` and its derived Taylor/Laurent polynomial below it
  (each branch only on its own entries — no ``numpy.select``), so they keep full double
  precision as δ → 0, where δ − 1 + e^{−δ} and e^δ − 1 − δ cancel;
* :func:`stability_limit_gain` — the binding frictionless boundary min(p_NS, p_flip);
* :func:`partial_period_response`, :func:`reversal_fraction`, :func:`reversal_jump_factor` —
  the exact effect of a reversal inside a sampling period;
* :func:`critical_initial_position_damped` — the critical initial position with viscous
  damping: phase-resolved peak map (default), peak map, or passivity estimate;
* :func:`pd_stable` — PD control with viscous damping, with or without the unit delay;
  :func:`pd_delayed_gain_limit` — the largest gain PD control with the delay can stabilise.

Each is a :class:`~fricsym._numeric.Formula`: ``.latex()`` gives the equation of the closed
form it evaluates (or the defining relation, where there is none), ``.expr`` its derived
expression.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import overload

import numpy as np
from numpy.typing import ArrayLike

from .. import _validation as V
from .._numeric import Accuracy, Relation, formula_function
from ._phase_resolved import PHASE_RESOLVED_MAX_TERMS, Spiral, classify, phase_resolved_critical_position
from ._table import formula as _formula

__all__ = [
    "W_damped",
    "w_damped",
    "neimark_sacker_gain",
    "flip_gain",
    "stability_limit_gain",
    "partial_period_response",
    "reversal_fraction",
    "reversal_jump_factor",
    "critical_initial_position_damped",
    "pd_stable",
    "pd_delayed_gain_limit",
    "PHASE_RESOLVED_MAX_TERMS",
]

#: below this δ the derived polynomials replace the closed forms (both exact to ~1e-14 there)
SMALL_DELTA = 0.1


@overload
def _composite(
    name: str,
    *args: ArrayLike,
    delta_at: int = 0,
    trailing: tuple[()] = (),
    by: Callable[..., V.FloatArray] | None = None,
) -> V.FloatOrArray: ...
@overload
def _composite(  # a matrix or vector result: an array, whatever the shape of the arguments
    name: str,
    *args: ArrayLike,
    delta_at: int = 0,
    trailing: tuple[int, *tuple[int, ...]],
    by: Callable[..., V.FloatArray] | None = None,
) -> V.FloatArray: ...


def _composite(
    name: str,
    *args: ArrayLike,
    delta_at: int = 0,
    trailing: tuple[int, ...] = (),
    by: Callable[..., V.FloatArray] | None = None,
) -> V.FloatOrArray:
    """Formula ``name``: its ``_series`` where delta (or ``by(*args)``) < SMALL_DELTA, its ``_closed_form`` elsewhere.

    ``args`` in the formula's own order, delta at position ``delta_at``; each branch is
    evaluated only on its own entries.
    """
    arrays = np.broadcast_arrays(*(np.asarray(a, dtype=float) for a in args))
    shape = arrays[0].shape
    flat = [a.ravel() for a in arrays]
    small = (flat[delta_at] if by is None else by(*flat)) < SMALL_DELTA
    out = np.empty(flat[0].shape + tuple(trailing))
    for mask, branch in ((small, "series"), (~small, "closed_form")):
        if np.any(mask):
            out[mask] = _formula(f"{name}_{branch}")(*(a[mask] for a in flat))
    return V.as_result(out.reshape(shape + tuple(trailing)))


@formula_function(_formula("W_damped_closed_form"))
def W_damped(p: ArrayLike, delta: ArrayLike, t_s: ArrayLike) -> V.FloatArray:
    """Matrix W_b of the damped sampled map z_{j+1} = W_b z_j − w_b sgn(ẋ), z = (x, v).

    Derived here for §5.1 from the closed-form solution of m ẍ + b ẋ = f_u − s f_C over one
    period (``fricsym.derive.ch5_viscous_friction.derive_damped_map``). With E = e^{−δ}:
    W_b = [[1 − p(δ − 1 + E)/δ², t_s(1 − E)/δ], [−(p/t_s)(1 − E)/δ, E]]; δ = 0 gives W of
    Thesis Eq. (2.35).

    Parameters
    ----------
    p : float or array_like
        Dimensionless gain k_p t_s²/m [1]; 0 < p.
    delta : float or array_like
        Dimensionless damping δ = b t_s/m [1]; 0 <= delta.
    t_s : float or array_like
        Sampling time [s]; 0 < t_s.

    Returns
    -------
    W_b : ndarray, shape (..., 2, 2)
        Units [[1, s], [1/s, 1]].
    """
    p = V.check_positive("p", p)
    delta = V.check_nonnegative("delta", delta)
    t_s = V.check_positive("t_s", t_s)
    return _composite("W_damped", p, delta, t_s, delta_at=1, trailing=(2, 2))


@formula_function(_formula("w_damped_closed_form"))
def w_damped(psi: ArrayLike, delta: ArrayLike, t_s: ArrayLike) -> V.FloatArray:
    """Friction vector w_b of the damped sampled map (derived here for §5.1).

    w_b = [psi (δ − 1 + E)/δ², (psi/t_s)(1 − E)/δ], E = e^{−δ}; δ = 0 gives w of Thesis
    Eq. (2.35).

    Parameters
    ----------
    psi : float or array_like
        Dimensionless friction f_C t_s²/m [m (rad)]; 0 <= psi.
    delta : float or array_like
        Dimensionless damping b t_s/m [1]; 0 <= delta.
    t_s : float or array_like
        Sampling time [s]; 0 < t_s.

    Returns
    -------
    w_b : ndarray, shape (..., 2)
        Units [m (rad), m/s (rad/s)].
    """
    psi = V.check_nonnegative("psi", psi)
    delta = V.check_nonnegative("delta", delta)
    t_s = V.check_positive("t_s", t_s)
    return _composite("w_damped", psi, delta, t_s, delta_at=1, trailing=(2,))


@formula_function(_formula("neimark_sacker_gain_closed_form"))
def neimark_sacker_gain(delta: ArrayLike) -> V.FloatOrArray:
    """p_NS(δ) = δ²(e^δ − 1)/(e^δ − 1 − δ) ≈ 2δ + δ²/3: det W_b = 1 (derived here for §5.1).

    Without friction the damped sampled P control is stable iff p < min(p_NS, p_flip);
    p_NS binds for δ < 3.7208 (see :func:`flip_gain`).

    Parameters
    ----------
    delta : float or array_like
        Dimensionless damping b t_s/m [1]; 0 <= delta (p_NS(0) = 0).

    Returns
    -------
    p_NS : float or ndarray
        The gain p = k_p t_s²/m [1] at which det W_b = 1 (a complex pair on the unit circle).
    """
    return _composite("neimark_sacker_gain", V.check_nonnegative("delta", delta))


@formula_function(_formula("flip_gain_closed_form"))
def flip_gain(delta: ArrayLike) -> V.FloatOrArray:
    """p_flip(δ) = 2δ²/(δ − 2 tanh(δ/2)) ≈ 24/δ: an eigenvalue of W_b at −1 (derived here for §5.1).

    Binding (below p_NS) for δ > 3.72075399626792 (``derive_boundary_crossing``).

    Parameters
    ----------
    delta : float or array_like
        Dimensionless damping b t_s/m [1]; 0 < delta.

    Returns
    -------
    p_flip : float or ndarray
        The gain p = k_p t_s²/m [1] at which W_b has the eigenvalue −1.
    """
    return _composite("flip_gain", V.check_positive("delta", delta))


@formula_function(
    Relation(
        r"p_{\max}(\delta)",
        r"\min\left(p_{\mathrm{NS}}(\delta),\, p_{\mathrm{flip}}(\delta)\right)",
        "no closed form of its own: the smaller of two closed forms",
        accuracy=Accuracy(note="the smaller of two exact closed forms"),
    )
)
def stability_limit_gain(delta: ArrayLike) -> V.FloatOrArray:
    """min(p_NS(δ), p_flip(δ)): frictionless damped sampled P control is stable iff p below it.

    Derived here for §5.1 from the Jury conditions (``derive_schur_margins``: P(1) > 0 always).

    Parameters
    ----------
    delta : float or array_like
        Dimensionless damping b t_s/m [1]; 0 <= delta (at delta = 0 no gain is stable: p_max = 0).

    Returns
    -------
    p_max : float or ndarray
        [1].
    """
    delta = V.check_nonnegative("delta", delta)
    ns = neimark_sacker_gain(delta)
    flip = np.where(np.asarray(delta) > 0, flip_gain(np.where(np.asarray(delta) > 0, delta, 1.0)), np.inf)
    return V.as_result(np.minimum(ns, flip))


@formula_function(_formula("partial_period_response_closed_form"))
def partial_period_response(sigma: ArrayLike, delta: ArrayLike) -> V.FloatArray:
    """g(σ): state after σ t_s of a unit force per unit mass from rest, with viscous damping.

    Derived here for §5.2 (``derive_partial_period_response``):
    g = [(δσ − 1 + e^{−δσ})/δ², (1 − e^{−δσ})/δ] in units (t_s², t_s); σ = 1 gives w_b/psi,
    δ = 0 gives (σ²/2, σ). A reversal at t_j + τ* changes z_{j+1} by 2 s psi g(1 − τ*/t_s).
    g depends on δσ: the derived Taylor polynomial serves δσ < 0.1, the closed form the rest
    (both to 1e-10 relative against 50 digits, ``tests/test_precision.py``).

    Parameters
    ----------
    sigma : float or array_like
        Fraction of the sampling period [1]; 0 <= sigma <= 1.
    delta : float or array_like
        Dimensionless damping b t_s/m [1]; 0 <= delta.

    Returns
    -------
    g : ndarray, shape (..., 2)
        [1] (position per a t_s², velocity per a t_s).
    """
    sigma = V.check_nonnegative("sigma", sigma)
    if np.any(np.asarray(sigma) > 1):
        raise ValueError("sigma must satisfy 0 <= sigma <= 1 (a fraction of one sampling period)")
    delta = V.check_nonnegative("delta", delta)
    # g depends on δσ: the closed form cancels as δσ → 0, at any δ
    return _composite("partial_period_response", sigma, delta, delta_at=1, trailing=(2,), by=np.multiply)


@formula_function(_formula("reversal_fraction_damped"))
def reversal_fraction(delta: ArrayLike, eta: ArrayLike) -> V.FloatOrArray:
    """τ*/t_s = ln(1 + δη)/δ (η for δ = 0): where in the period the velocity vanishes.

    Derived here for §5.2 (``derive_reversal_fraction``) from the closed-form reversal time
    of the damped piece: about the current centre the held force minus friction is −k_p y_j,
    so τ* depends only on η = v_j t_s/(p y_j) (y_j = x_j − c_s). A reversal falls inside the
    period iff 0 < τ*/t_s <= 1 (η < 0, moving against the force).

    Parameters
    ----------
    delta : float or array_like
        Dimensionless damping b t_s/m [1]; 0 <= delta.
    eta : float or array_like
        v_j t_s/(p y_j) [1], finite; with δ > 0 it needs 1 + δη > 0 (otherwise the velocity
        never vanishes: the held force cannot overcome the damped motion).

    Returns
    -------
    fraction : float or ndarray
        τ*/t_s [1].
    """
    delta = V.check_nonnegative("delta", delta)
    eta = V.check_finite("eta", eta)
    delta_, eta_ = np.broadcast_arrays(np.asarray(delta, float), np.asarray(eta, float))
    if np.any(1 + delta_ * eta_ <= 0):
        raise ValueError("eta must satisfy 1 + delta*eta > 0: otherwise the velocity never vanishes")
    out = np.array(eta_, dtype=float)
    damped = delta_ > 0
    if np.any(damped):
        out[damped] = _formula("reversal_fraction_damped")(delta_[damped], eta_[damped])
    return V.as_result(out)


@formula_function(
    Relation(
        r"e(p, \delta, \varphi)",
        r"\frac{K(1 - \tau^*/t_s)}{\lambda_b^{1 - \varphi}},\; "
        r"K(\sigma) = 1 - p \left(g_x(\sigma) + \gamma g_v(\sigma)\right)",
        "no closed form: the eigenvalues of the damped map and the reversal time evaluated numerically",
        accuracy=Accuracy(checks=("05: one simulated period with a reversal = the jump-factor prediction",)),
    )
)
def reversal_jump_factor(p: ArrayLike, delta: ArrayLike, phase: ArrayLike) -> V.ComplexOrArray:
    """Complex jump factor e(φ) of a reversal inside a sampling period (derived here for §5.2).

    In Z = y_x + γ y_v (``derive_left_eigenvector``: (1, γ) W_b = λ_b (1, γ)) the frictionless
    sampled motion about the current centre is Z_{j+1} = λ_b Z_j, and v = 0 iff Z is real.
    If the spiral λ_b^τ Z_j crosses the axis at j + φ, the body reverses at t_j + τ* (exactly,
    :func:`reversal_fraction`) and the jump of Z at the crossing is 2 f0 e(φ) with
    e(φ) = K(1 − τ*/t_s)/λ_b^{1−φ}, K(σ) = 1 − p (g_x(σ) + γ g_v(σ))
    (``derive_reversal_jump_factor``). The peak map of §3.3/§5.2 takes e ≡ 1; exactly
    e(0) = e(1) = 1 (``derive_jump_factor_at_samples``).

    Parameters
    ----------
    p : float or array_like
        Dimensionless gain k_p t_s²/m [1]; 0 < p, with complex eigenvalues of W_b.
    delta : float or array_like
        Dimensionless damping b t_s/m [1]; 0 <= delta.
    phase : float or array_like
        φ [1], where in the period the crossing falls; 0 <= phase <= 1.

    Returns
    -------
    e : complex or ndarray of complex
        [1].
    """
    p = V.check_positive("p", p)
    delta = V.check_nonnegative("delta", delta)
    phase = V.check_nonnegative("phase", phase)
    if np.any(np.asarray(phase) > 1):
        raise ValueError("phase must satisfy 0 <= phase <= 1 (a fraction of one sampling period)")
    p_, delta_, phase_ = np.broadcast_arrays(np.asarray(p, float), np.asarray(delta, float), np.asarray(phase, float))
    spiral = Spiral(p_, delta_)
    if not np.all(spiral.complex_pair):
        raise ValueError(
            "reversal_jump_factor: W_b has real eigenvalues for some (p, delta) "
            "(no oscillation; valid: p < flip_gain(delta) and det W_b > tr(W_b)^2/4)"
        )
    return V.as_result(spiral.jump_factor(phase_))


def _damped_peak_map(p: V.FloatOrArray, psi: V.FloatOrArray, delta: V.FloatOrArray) -> V.FloatArray:
    spiral = Spiral(p, delta)
    growing = classify(spiral, p, delta)
    f0 = np.asarray(psi / p, dtype=float)
    out = np.full(np.shape(spiral.det), np.inf)
    with np.errstate(invalid="ignore", divide="ignore"):
        half_log_q = np.pi * np.log(spiral.det) / (4 * spiral.theta)  # ln q_b / 2, q_b = det^{π/(2θ)}
    out[growing] = np.broadcast_to(f0, out.shape)[growing] / np.tanh(half_log_q[growing])
    return out


_X0_CRIT_DAMPED = r"x_{0,\mathrm{crit}}(p, \psi, \delta)"


@formula_function(
    methods={
        "phase_resolved": Relation(
            _X0_CRIT_DAMPED,
            r"f_0 \left(1 + 2 \sum_{n \ge 1} D_n\, q_b^{-n}\right),\; "
            r"R_{n+1} = q_b \left(R_n - 2 f_0 D_n\right)",
            "no closed form: the decrements of the reversals, phase-resolved, summed numerically",
            accuracy=Accuracy(
                checks=(
                    "05: phase-resolved peak map within 0.0021 %",
                    "05: phase-resolved peak map within 0.20 %",
                )
            ),
        ),
        "peak_map": Relation(
            _X0_CRIT_DAMPED,
            r"f_0 \frac{q_b + 1}{q_b - 1},\; q_b = |\lambda_b|^{\pi/\theta_b}",
            "no closed form: the eigenvalues of the damped map evaluated numerically",
            accuracy=Accuracy(checks=("05: the plain peak map: within 0.46 %",)),
        ),
        "passivity": _formula("critical_initial_position_damped_passivity"),
    }
)
def critical_initial_position_damped(
    p: ArrayLike, psi: ArrayLike, delta: ArrayLike, *, method: str = "phase_resolved"
) -> V.FloatOrArray:
    """Critical initial position x0_crit (v0 = 0) of sampled P control with viscous damping.

    Derived here for §5.2. Below x0_crit the motion stops in finite time, above it grows
    without bound. Three estimates, all from the complex eigenvalues λ_b = |λ_b| e^{±iθ_b}
    of W_b (f0 = psi/p, q_b = |λ_b|^{π/θ_b}):

    ``method="phase_resolved"`` (default): x0_crit = f0 (1 + 2 Σ_{n≥1} D_n q_b^{−n}), the
    bounded solution of the peak recursion R_{n+1} = q_b (R_n − 2 f0 D_n) with the friction
    decrement D_n of each reversal resolved in the phase φ_n at which it falls inside its
    sampling period (complex jump factor e(φ), :func:`reversal_jump_factor`). D_n and the
    phase shift are first evaluated on the peak map's radius; for 0.1 < p <= 4 the radii R_n
    of the orbit are then made consistent with its decrements, as for the delayed loop
    (``fricsym.formulas._phase_resolved.bounded_orbit_excess``; below p = 0.1 the first pass
    is consistent to 4e-12; above p = 4 reversals stick, which this recursion does not
    model, and the radii rarely settle), per entry falling back to the first pass where they
    do not settle within 20 passes. All reversals of a pass are evaluated at once (Newton's
    method on their phases, ``_vector_pass``).
    ``derive_discounted_decrement_sum`` shows that D ≡ 1 gives back the peak map.

    ``method="peak_map"``: f0 (q_b + 1)/(q_b − 1), the fixed point of
    A_{n+1} = q_b (A_n − f0) − f0 (reversals treated as if they fell on the continuous
    spiral's crossing of v = 0; ``derive_critical_position_damped``).

    ``method="passivity"``: the describing-function estimate 8 f0/(π √p (1 − 2δ/p)) from
    b + 4 f_C/(π ω_n A) = k_p t_s/2.

    Where the frictionless map is already Schur stable (p < min(p_NS, p_flip); for the
    passivity estimate: δ >= p/2) every initial condition stops and the result is ``inf``.

    Parameters
    ----------
    p : float or array_like
        Dimensionless gain k_p t_s²/m [1]; 0 < p.
    psi : float or array_like
        Dimensionless friction f_C t_s²/m [m (rad)]; 0 <= psi.
    delta : float or array_like
        Dimensionless damping b t_s/m [1]; 0 <= delta.
    method : {"phase_resolved", "peak_map", "passivity"}

    Returns
    -------
    x0_crit : float or ndarray
        [m (rad)]; ``inf`` where every initial condition stops.

    Raises
    ------
    ValueError
        For bad arguments, and (``phase_resolved``, ``peak_map``) where W_b has real
        eigenvalues outside the unit circle (large p for the damping, e.g. p >= 16 at δ = 0):
        no oscillation, the formula does not apply.

    Notes
    -----
    Accuracy against the true boundary on the exact sampled simulation
    (``fs.analysis.critical_initial_position``), measured in the Chapter 5 notebook over
    13 gains 0.2 <= p <= 4 times δ = (0, 0.25, 0.3, 0.32, 0.5, 0.75, 0.85, 0.9) δ_NS(p):
    ``phase_resolved`` within 0.0021 % for p <= 2 (+0.0021 % at p = 2, δ = 0) and 0.20 % for
    2 < p <= 4 (−0.196 % at p = 4, δ = 0.3 δ_NS; −0.137 % at δ = 0.32 δ_NS, where the first
    pass on R* alone is −0.237 %); ``peak_map`` within 0.46 % for p <= 2 (−0.459 % at p = 1.5,
    δ = 0.32 δ_NS) and off by up to +2.03 % and −2.89 % for 2 < p <= 4, where damping moves
    θ_b off the special value π/2 at which reversals fall on sampling instants and the
    reversal phases lock or drift slowly. At δ = 0 on the 24 gains 1e-3 <= p <= 4 of
    ``tests/test_formula_accuracy.py`` ``phase_resolved`` is within 8.1e-9 for p <= 2 (the search's
    resolution; the first pass alone: 1.1e-5) and 3.3e-5 for p <= 4. For p > 4 both drift
    (``phase_resolved`` at δ = 0: −3.2 % ... +8.6 % for 4 < p < 10.69): use the simulated
    boundary there.
    ``phase_resolved`` sums about ln 10^12/ln q_b reversals (capped at
    ``PHASE_RESOLVED_MAX_TERMS``, then the tail is summed with the mean decrement) per pass,
    all at once, times the passes the radii need: about 1 ms per call for p <= 0.1, 2–3 ms
    at p = 1 to 4 without damping, up to 20–45 ms close to δ_NS for 2 < p <= 4, where q_b → 1
    (``benchmarks/bench_formulas.py``; the Ch. 5 notebook's grid: median 13 ms).
    """
    V.check_choice("method", method, tuple(critical_initial_position_damped.methods))
    p = V.check_positive("p", p)
    psi = V.check_nonnegative("psi", psi)
    delta = V.check_nonnegative("delta", delta)
    p_, psi_, delta_ = np.broadcast_arrays(np.asarray(p, float), np.asarray(psi, float), np.asarray(delta, float))
    if method == "phase_resolved":
        out = phase_resolved_critical_position(p_, psi_, delta_)
    elif method == "peak_map":
        out = _damped_peak_map(p_, psi_, delta_)
    else:
        out = np.full(p_.shape, np.inf)
        active = delta_ < p_ / 2
        if np.any(active):
            out[active] = critical_initial_position_damped.branch("passivity")(p_[active], psi_[active], delta_[active])
    return V.as_result(out)


def _pd_matrix(p: V.FloatOrArray, d: V.FloatOrArray, delta: V.FloatOrArray, delay: int) -> V.FloatArray:
    """Closed-loop matrix of PD control in the scaled state (x, t_s v[, t_s² f_u/m])."""
    # columns of the open-loop one-period map, from the derived W_b (p = 0 column) and w_b
    W0 = W_damped(1.0, delta, 1.0)
    w = w_damped(1.0, delta, 1.0)  # (φ2, φ1): response to a unit held force
    phi2, phi1 = w[..., 0], w[..., 1]
    E = W0[..., 1, 1]
    A = np.zeros(np.shape(E) + (2, 2))
    A[..., 0, 0] = 1.0
    A[..., 0, 1] = W0[..., 0, 1]
    A[..., 1, 1] = E
    B = np.stack([phi2, phi1], axis=-1)
    K = np.stack([-np.asarray(p, float) * np.ones_like(E), -np.asarray(d, float) * np.ones_like(E)], axis=-1)
    if delay == 0:
        return A + B[..., :, None] * K[..., None, :]
    M = np.zeros(np.shape(E) + (3, 3))
    M[..., :2, :2] = A
    M[..., :2, 2] = B
    M[..., 2, :2] = K
    return M


@formula_function(
    Relation(
        r"\mathrm{stable}(p, d)",
        r"\rho\left(\mathbf{M}_{\mathrm{PD}}\right) < 1",
        "no closed form: the spectral radius of the closed-loop map by numpy.linalg.eigvals",
        accuracy=Accuracy(note="the spectral radius by numpy.linalg.eigvals, to rounding"),
    )
)
def pd_stable(p: ArrayLike, d: ArrayLike, *, delay: int = 0, delta: ArrayLike = 0.0) -> V.BoolOrArray:
    """Whether frictionless sampled PD control f_u = −k_p x_{j−delay} − k_d v_{j−delay} is stable.

    Derived here for §5.3: the closed-loop map (with viscous damping δ) is Schur stable. The
    characteristic polynomials and their Jury margins are
    ``fricsym.derive.ch5_viscous_friction.derive_pd_characteristic_polynomial`` /
    ``derive_pd_schur_margins`` (formulas ``pd_schur_margins``, ``pd_schur_margins_delayed``);
    here the spectral radius is computed from the accurate W_b, w_b so that δ = 0 is included.
    Without delay and damping the region is p/2 < d < 2.

    Parameters
    ----------
    p : float or array_like
        Dimensionless proportional gain k_p t_s²/m [1]; 0 < p.
    d : float or array_like
        Dimensionless derivative gain k_d t_s/m [1]; 0 <= d.
    delay : {0, 1}
        Samples of delay of the control force.
    delta : float or array_like
        Dimensionless damping b t_s/m [1]; 0 <= delta.

    Returns
    -------
    stable : bool or ndarray of bool
        Spectral radius < 1 (boundary points count as unstable).
    """
    delay = V.check_int("delay", delay, 0, 1)
    p = V.check_positive("p", p)
    d = V.check_nonnegative("d", d)
    delta = V.check_nonnegative("delta", delta)
    p_, d_, delta_ = np.broadcast_arrays(np.asarray(p, float), np.asarray(d, float), np.asarray(delta, float))
    M = _pd_matrix(p_, d_, delta_, delay)
    radius = np.max(np.abs(np.linalg.eigvals(M)), axis=-1)
    return V.as_result(radius < 1 - 1e-12)


@formula_function(_formula("pd_delayed_gain_limit_closed_form"))
def pd_delayed_gain_limit(delta: ArrayLike) -> V.FloatArray:
    """(p_max, d*): the largest gain sampled PD control with the unit delay can stabilise.

    Derived here for §5.3 (``derive_pd_delayed_gain_limit``): the last Jury margin of the
    delayed cubic is a concave quadratic in d whose discriminant vanishes at
    p_max = δ (2e^δ − 1)² e^{−δ}/(4 (e^δ − 1)); there the stable band of d closes at d*.
    Without damping p_max = 1/4 at d* = 5/8 (k_p < m/(4 t_s²) whatever k_d); it grows
    with δ (0.617 at δ = 0.5). Without the delay the corresponding limit is p < 4
    (p/2 < d < 2, δ = 0).

    Parameters
    ----------
    delta : float or array_like
        Dimensionless damping b t_s/m [1]; 0 <= delta.

    Returns
    -------
    limit : ndarray, shape (..., 2)
        (p_max, d*) [1]: p = k_p t_s²/m, d = k_d t_s/m.
    """
    delta = V.check_nonnegative("delta", delta)
    return _composite("pd_delayed_gain_limit", delta, trailing=(2,))
