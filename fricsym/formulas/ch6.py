"""Beyond the thesis (notebook 06): numeric functions that combine the generated formulas of
``fricsym.derive.ch6_latency`` (the dominant eigenvalue of the latency map, picked
numerically, and the peak-map critical position with latency).

Generated formulas are fetched at call time with :func:`fricsym.formulas.formula`.
"""
from __future__ import annotations

import numpy as np

from .. import _validation as V

__all__ = ["latency_dominant_eigenvalue", "critical_initial_position_latency", "pd_latency_stable"]


def _formula(name):
    from . import formula

    return formula(name)


def latency_dominant_eigenvalue(p, rho, *, d=0.0):
    """Dominant eigenvalue λ_d of the frictionless latency map (Im λ_d >= 0).

    The eigenvalues of the generated 3×3 map ``latency_map(p, d, rho)``
    (``numpy.linalg.eigvals``, vectorised). With P control (d = 0) and 0 < p < 16 the
    dominant pair is complex for every ρ ∈ [0, 1]; ρ = 0 gives the eigenvalue of W
    (Thesis Eq. (2.35)), ρ = 1 the dominant root of the unit-delay cubic.

    Parameters
    ----------
    p : float or array_like
        Dimensionless gain k_p t_s²/m [1]; 0 < p < 16.
    rho : float or array_like
        Latency fraction τ/t_s [1]; 0 <= rho <= 1.
    d : float or array_like
        Dimensionless derivative gain k_d t_s/m [1]; d >= 0.

    Returns
    -------
    lambda_d : complex or ndarray of complex
    """
    p = V.check_open_interval("p", p, 0.0, 16.0)
    rho = V.check_closed_interval("rho", rho, 0.0, 1.0)
    d = V.check_nonnegative("d", d)
    matrices = np.asarray(_formula("latency_map")(p, d, rho), dtype=float)
    eigenvalues = np.linalg.eigvals(matrices)
    # largest modulus first; of a conjugate pair the one with Im >= 0
    order = np.lexsort((-eigenvalues.imag, -np.abs(eigenvalues)), axis=-1)
    dominant = np.take_along_axis(eigenvalues, order[..., :1], axis=-1)[..., 0]
    return complex(dominant) if dominant.ndim == 0 else dominant


def critical_initial_position_latency(p, psi, rho):
    """Critical initial position x0_crit with latency τ = ρ t_s, by the peak map.

    The peak map of §3.3 with the dominant eigenvalue λ_d of the latency map:
    q = |λ_d|^{π/θ_d}, θ_d = arg λ_d, x0_crit = f0 (q + 1)/(q − 1), f0 = psi/p. The centre
    of the map for fixed s is still (−s f0, 0, s f_C) (``derive_latency_fixed_point``), so the
    shift per reversal is the same as without latency. ρ = 0 is
    ``critical_initial_position_peak_map``, ρ = 1 ``critical_initial_position_delayed``
    (to rounding; tests). v0 = 0 and the force before t_0 is −k_p x0. Derived here (beyond
    the thesis); its accuracy against the exact simulation is measured in notebook 06.

    Parameters
    ----------
    p : float or array_like
        Dimensionless gain [1]; 0 < p < 16.
    psi : float or array_like
        Dimensionless friction f_C t_s²/m [m (rad)]; psi > 0.
    rho : float or array_like
        Latency fraction τ/t_s [1]; 0 <= rho <= 1.

    Returns
    -------
    x0_crit : float or ndarray
        [m (rad)].
    """
    psi = V.check_positive("psi", psi)
    root = np.asarray(latency_dominant_eigenvalue(p, rho))
    if np.any(root.imag <= 0):
        raise ValueError("p: the dominant eigenvalue of the latency map is not complex (valid range: 0 < p < 16)")
    growth = np.abs(root) ** (np.pi / np.angle(root))
    out = np.asarray(psi, float) / np.asarray(p, float) * (growth + 1.0) / (growth - 1.0)
    return float(out) if out.ndim == 0 else out


def pd_latency_stable(p, d, rho):
    """Whether frictionless PD control with latency ρ t_s is Schur stable (all six Jury
    margins of ``latency_jury_margins`` > 0; boundary points count as unstable).

    Parameters
    ----------
    p, d, rho : float or array_like
        p = k_p t_s²/m > 0, d = k_d t_s/m >= 0, rho = τ/t_s in [0, 1].

    Returns
    -------
    stable : bool or ndarray of bool
    """
    margins = np.asarray(_formula("latency_jury_margins")(p, d, rho))
    out = np.all(margins > 0, axis=-1)
    return bool(out) if out.ndim == 0 else out
