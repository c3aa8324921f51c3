"""Beyond the thesis (notebook 06): numeric functions that combine the generated formulas of
``fricsym.derive.ch6_latency`` (the dominant eigenvalue of the latency map, picked
numerically, and the peak-map critical position with latency).

Each is a :class:`~fricsym._numeric.Formula` (``.latex()`` gives its equation); generated
formulas come from :func:`fricsym.formulas.formula`.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike

from .. import _validation as V
from .._numeric import Accuracy, Relation, formula_function
from ._table import formula as _formula

__all__ = ["latency_dominant_eigenvalue", "critical_initial_position_latency", "pd_latency_stable"]

_EIGVALS = "no closed form: the eigenvalues of the latency map by numpy.linalg.eigvals"


@formula_function(
    Relation(
        r"\lambda_d(p, \rho)",
        r"\arg\max_{\lambda \in \operatorname{eig} \mathbf{M}_\rho(p, d, \rho),\; "
        r"\operatorname{Im}\lambda \ge 0} |\lambda|",
        _EIGVALS,
        accuracy=Accuracy(note="a numerical eigenvalue (numpy.linalg.eigvals), to rounding"),
    )
)
def latency_dominant_eigenvalue(p: ArrayLike, rho: ArrayLike, *, d: ArrayLike = 0.0) -> V.ComplexOrArray:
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
    return V.as_result(np.take_along_axis(eigenvalues, order[..., :1], axis=-1)[..., 0])


@formula_function(
    methods={
        "peak_map": Relation(
            r"x_{0,\mathrm{crit}}^{\rho}(p, \psi, \rho)",
            r"f_0 \frac{q + 1}{q - 1},\; q = |\lambda_d|^{\pi/\theta_d},\; \theta_d = \arg \lambda_d",
            _EIGVALS,
            accuracy=Accuracy(checks=("06: latency peak map vs the simulated boundary",)),
        ),
        "passivity": _formula("critical_initial_position_latency_passivity"),
    }
)
def critical_initial_position_latency(
    p: ArrayLike, psi: ArrayLike, rho: ArrayLike, *, method: str = "peak_map"
) -> V.FloatOrArray:
    """Critical initial position x0_crit with latency τ = ρ t_s (v0 = 0).

    ``method="peak_map"`` (default): the peak map of §3.3 with the dominant eigenvalue λ_d of the latency map:
    q = |λ_d|^{π/θ_d}, θ_d = arg λ_d, x0_crit = f0 (q + 1)/(q − 1), f0 = psi/p. The centre
    of the map for fixed s is still (−s f0, 0, s f_C) (``derive_latency_fixed_point``), so the
    shift per reversal is the same as without latency. ρ = 0 is
    ``critical_initial_position(method="peak_map")``, ρ = 1 ``critical_initial_position_delayed``
    (to rounding; tests). v0 = 0 and the force before t_0 is −k_p x0. Derived here (beyond
    the thesis); its accuracy against the exact simulation is measured in notebook 06.

    ``method="passivity"``: the passivity estimate 8 f0/(π √p (1 + 2ρ)) (derived here, beyond
    the thesis).

    Parameters
    ----------
    p : float or array_like
        Dimensionless gain [1]; 0 < p < 16.
    psi : float or array_like
        Dimensionless friction f_C t_s²/m [m (rad)]; psi > 0.
    rho : float or array_like
        Latency fraction τ/t_s [1]; 0 <= rho <= 1.
    method : {"peak_map", "passivity"}
        ``critical_initial_position_latency.methods`` holds both formulas.

    Returns
    -------
    x0_crit : float or ndarray
        [m (rad)].
    """
    V.check_choice("method", method, tuple(critical_initial_position_latency.methods))
    if method == "passivity":
        return critical_initial_position_latency.branch("passivity")(p, psi, rho)
    psi = V.check_positive("psi", psi)
    root = np.asarray(latency_dominant_eigenvalue(p, rho))
    if np.any(root.imag <= 0):
        raise ValueError("p: the dominant eigenvalue of the latency map is not complex (valid range: 0 < p < 16)")
    growth = np.abs(root) ** (np.pi / np.angle(root))
    return V.as_result(np.asarray(psi, float) / np.asarray(p, float) * (growth + 1.0) / (growth - 1.0))


@formula_function(
    Relation(
        r"\mathrm{stable}(p, d, \rho)",
        r"\min \mathbf{J}_\rho(p, d, \rho) > 0",
        "no closed form of its own: all six Jury margins of the latency cubic positive",
        accuracy=Accuracy(note="the signs of six exact closed forms"),
    )
)
def pd_latency_stable(p: ArrayLike, d: ArrayLike, rho: ArrayLike) -> V.BoolOrArray:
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
    return V.as_result(np.all(margins > 0, axis=-1))
