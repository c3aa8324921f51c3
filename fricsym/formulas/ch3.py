"""Ch. 3 numeric functions that combine the generated formulas of
``fricsym.derive.ch3_sampled_oscillator`` (a ``method=`` dispatcher, the dominant root of
the unit-delay cubic picked numerically, the rounded stop count, the special subset).

Each function is a :class:`~fricsym._numeric.Formula`: ``.latex()`` gives its equation, a
dispatcher's branches are in ``.methods``. Generated formulas come from
:func:`fricsym.formulas.formula`.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike

from .. import _validation as V
from .._numeric import Accuracy, Bound, Relation, formula_function
from ._phase_resolved import delayed_phase_resolved_critical_position
from ._table import formula as _formula

__all__ = [
    "critical_initial_position",
    "critical_initial_position_delayed",
    "delayed_dominant_root",
    "number_of_half_cycles_to_stop",
    "special_subset_gain",
    "STICKING_ORBIT_RANGE",
    "DELAYED_PHASE_RESOLVED_MAX_P",
]

#: gains p for which the two-sample sticking orbit is the critical position (both ends included;
#: the upper end measured by bisection on the true boundary, ``test_sticking_orbit_range``)
STICKING_ORBIT_RANGE = (4.0, 10.687)

#: largest p for ``critical_initial_position_delayed(..., method="phase_resolved")`` (checked against
#: the boundary search up to there, ``tests/test_formula_accuracy.py``; its
#: orbit settles on a 0.01 grid of 2 <= p <= 7 except near p = 2.43, ``test_delayed_phase_resolved_settles``)
DELAYED_PHASE_RESOLVED_MAX_P = 6.0

_X0_CRIT = r"x_{0,\mathrm{crit}}(p, \psi)"

# relative errors against the true boundaries, (p_low, p_high, min, max), measured on the grid of
# tests/test_formula_accuracy.py; |error| ~ 1e-8 is the search's resolution at rtol = 1e-7
_PHASE_RESOLVED_ACCURACY = Accuracy(
    "boundary",
    tuple(
        Bound("p", *b)
        for b in ((0, 0.1, -6.3e-9, 6.3e-9), (0, 1, -7e-9, 7e-9), (0, 2, -8.1e-9, 8.1e-9), (0, 4, -3.3e-5, 3.3e-5))
    )
    + (Bound("p", 4, 10.69, -3.2e-2, 8.6e-2),),
)
_DELAYED_PEAK_MAP_ACCURACY = Accuracy(
    "delayed boundary",
    tuple(
        Bound("p", *b)
        for b in (
            (0, 0.01, -4.8e-7, 4.8e-7),
            (0.01, 0.1, -8e-5, 8e-5),
            (0.1, 0.5, 2e-4, 4.0e-3),
            (0.5, 1, 1.0e-2, 1.12e-2),
            (1, 2, 1.7e-2, 1.78e-2),
            (2, 16, 1.7e-2, 2.26e-2),
        )
    ),
)
_DELAYED_PHASE_RESOLVED_ACCURACY = Accuracy("delayed boundary", (Bound("p", 0, 6, -6e-9, 6e-9),))
_ROOT_ACCURACY = Accuracy(note="a numerical root (numpy.linalg.eigvals), to rounding")
_NUMERIC_ROOT = "no closed form: the root of the cubic by numpy.linalg.eigvals"

#: the phase-resolved peak recursion (§5.2), shared by the undelayed and the delayed loop
_PHASE_RESOLVED = (
    r"f_0 \left(1 + 2 \sum_{n \ge 1} D_n\, q^{-n}\right),\; "
    r"R_{n+1} = q \left(R_n - 2 f_0 D_n\right)"
)


@formula_function(
    methods={
        "peak_map": _formula("critical_initial_position_peak_map"),
        "dominant_frequency": _formula("critical_initial_position_dominant_frequency"),
        "passivity": _formula("critical_initial_position_passivity"),
        "phase_resolved": Relation(
            _X0_CRIT,
            _PHASE_RESOLVED,
            "no closed form: the peak recursion with phase-resolved decrements, summed over the reversals (delta = 0)",
            accuracy=_PHASE_RESOLVED_ACCURACY,
        ),
        "sticking_orbit": _formula("critical_initial_position_sticking_orbit"),
    }
)
def critical_initial_position(p: ArrayLike, psi: ArrayLike, *, method: str = "peak_map") -> V.FloatOrArray:
    """Critical initial position x0_crit of the sampled sliding oscillator (v0 = 0, no delay).

    Below x0_crit the motion stops in finite time, above it grows without bound.

    Parameters
    ----------
    p : float or array_like
        Dimensionless gain k_p t_s²/m [1]; 0 < p < 16.
    psi : float or array_like
        Dimensionless friction f_C t_s²/m [m (rad)]; psi > 0.
    method : {"peak_map", "dominant_frequency", "passivity", "phase_resolved", "sticking_orbit"}
        ``"peak_map"``: the unstable limit cycle f0 (q + 1)/(q − 1) of the peak map
        A_{n+1} = q (A_n − f0) − f0, q = (1 + p/2)^{π/(2θ)} (derived here for §3.3);
        ``"dominant_frequency"``: the passivity bound at ω = θ/t_s, 8 f0/(π θ);
        ``"passivity"``: the passivity bound at ω = ω_n, 8 f0/(π √p) (§3.2.2);
        ``"phase_resolved"``: the peak recursion with each reversal's friction decrement
        resolved in where it falls inside its sampling period (derived here for §5.2, the
        δ = 0 case of ``critical_initial_position_damped``);
        ``"sticking_orbit"``: f0 p²/(p² − 4p + 8), the unstable orbit whose half cycles last
        two samples and end at rest (``derive_sticking_orbit``, derived here for §3.3); the
        true boundary for p in ``STICKING_ORBIT_RANGE`` (a ValueError elsewhere).

    Returns
    -------
    x0_crit : float or ndarray
        Critical initial position [m (rad)], f0 = psi/p.

    Raises
    ------
    ValueError
        If ``method`` is unknown, or p, psi are out of range.

    Notes
    -----
    The relative error of each method against the true boundary (``fs.analysis``, v0 = 0) is
    stated in ``critical_initial_position.methods[method].accuracy`` (the formula reference
    shows it) and re-measured by ``tests/test_formula_accuracy.py`` on 24 log-spaced p in
    [1e-3, 4], 11 evenly spaced in (4, 10.68] and p = 11, 12, 13, 14, 15, 15.9. In short:
    ``peak_map`` is within −0.089 % ... +0.145 % for p <= 2 (exact at the special gains p_N)
    and drifts above p = 4; the passivity estimates are low (by up to 14 % for p <= 1);
    ``phase_resolved`` is at the search's resolution (~1e-8) for p <= 2; ``sticking_orbit`` is
    the true boundary for 4 <= p <= 10.68, and it stays the boundary up to p = 10.68704
    (bisection on p; the ends of ``STICKING_ORBIT_RANGE`` are checked in
    ``test_sticking_orbit_range``). For 9.95 < p < 10.69 the starts that stop do not form an
    interval: thin slivers of diverging starts begin at the orbit (``fs.analysis.stopping_set``;
    Ch. 3 notebook). Above the window the set is an interval again (x0_crit = 1.59078 f0 at
    p = 11, 1.52886 f0 at p = 12), not at p = 15.
    """
    V.check_choice("method", method, tuple(critical_initial_position.methods))
    if method == "sticking_orbit":
        p_ = V.check_finite("p", p)
        if np.any((np.asarray(p_) < STICKING_ORBIT_RANGE[0]) | (np.asarray(p_) > STICKING_ORBIT_RANGE[1])):
            raise ValueError(
                f"p must satisfy {STICKING_ORBIT_RANGE[0]} <= p <= {STICKING_ORBIT_RANGE[1]} for "
                "method='sticking_orbit' (two samples per half cycle, ending at rest; outside "
                "it the orbit is not the boundary)"
            )
        return critical_initial_position.branch("sticking_orbit")(p, psi)
    if method == "phase_resolved":
        from .ch5 import critical_initial_position_damped

        V.check_open_interval("p", p, 0.0, 16.0)
        V.check_positive("psi", psi)
        return critical_initial_position_damped(p, psi, 0.0, method="phase_resolved")
    return critical_initial_position.branch(method)(p, psi)


@formula_function(
    Relation(
        r"\lambda_d(p)",
        r"\arg\max_{\lambda^3 - 2\lambda^2 + (1 + p/2)\lambda + p/2 = 0,\; "
        r"\operatorname{Im}\lambda > 0} |\lambda|",
        _NUMERIC_ROOT,
        accuracy=_ROOT_ACCURACY,
    )
)
def delayed_dominant_root(p: ArrayLike) -> V.ComplexOrArray:
    """Dominant root λ_d of the unit-delay cubic λ³ − 2λ² + (1 + p/2)λ + p/2 = 0.

    The coefficients come from the generated formula
    ``delayed_characteristic_coefficients``; the roots are the eigenvalues of the
    companion matrices (``numpy.linalg.eigvals``, vectorised over p). For every
    0 < p < 16 the dominant root is the complex pair (|λ_d| > 1 > |real root|); the one
    with Im λ > 0 is returned.

    Parameters
    ----------
    p : float or array_like
        Dimensionless gain [1]; 0 < p < 16.

    Returns
    -------
    lambda_d : complex or ndarray of complex
    """
    coefficients = np.asarray(_formula("delayed_characteristic_coefficients")(p))
    shape = coefficients.shape[:-1]
    a = coefficients.reshape(-1, 4)
    companion = np.zeros((a.shape[0], 3, 3))
    companion[:, 0, :] = -a[:, 1:] / a[:, :1]
    companion[:, 1, 0] = companion[:, 2, 1] = 1.0
    roots = np.linalg.eigvals(companion)
    # largest modulus first; of the conjugate pair the one with Im >= 0
    order = np.lexsort((-roots.imag, -np.abs(roots)), axis=-1)
    dominant = np.take_along_axis(roots, order[:, :1], axis=-1)[:, 0]
    if np.any(dominant.imag <= 0):
        raise ValueError(
            "p: the dominant root of the delayed cubic is not complex for some p (valid range: 0 < p < 16)"
        )
    return V.as_result(dominant.reshape(shape))


@formula_function(
    methods={
        "peak_map": Relation(
            r"x_{0,\mathrm{crit}}^{(1)}(p, \psi)",
            r"f_0 \frac{q_d + 1}{q_d - 1},\; q_d = |\lambda_d|^{\pi/\theta_d},\; "
            r"\theta_d = \arg \lambda_d",
            _NUMERIC_ROOT,
            accuracy=_DELAYED_PEAK_MAP_ACCURACY,
        ),
        "phase_resolved": Relation(
            r"x_{0,\mathrm{crit}}^{(1)}(p, \psi)",
            _PHASE_RESOLVED,
            "no closed form: the phase-resolved recursion on the unit-delay map, "
            "repeated until the orbit's radii are self-consistent",
            accuracy=_DELAYED_PHASE_RESOLVED_ACCURACY,
        ),
    }
)
def critical_initial_position_delayed(p: ArrayLike, psi: ArrayLike, *, method: str = "peak_map") -> V.FloatOrArray:
    """Critical initial position with one sample delay (held force −k_p x_{j−1}).

    ``method="peak_map"`` (default): the peak map of §3.3 with the dominant root λ_d of
    the unit-delay cubic in place of the eigenvalue of W: q_d = |λ_d|^{π/θ_d},
    θ_d = arg λ_d, x0_crit = f0 (q_d + 1)/(q_d − 1). The fixed point of the delayed map
    with fixed s is still (−s f0, 0), so the centre shift is the same. Derived here for
    §3.3 (delayed variant, cf. Thesis Eq. (2.21)).

    ``method="phase_resolved"``: x0_crit = f0 (1 + 2 Σ_{n≥1} D_n q_d^{−n}), the damped
    loop's phase-resolved recursion (``critical_initial_position_damped``, §5.2) on the
    3-D delayed map (derived here for §3.3): at each reversal the exact reversal period
    (``derive_delayed_reversal``: the body slides through v = 0, or, when the held sample
    is inside the band, |x_{j−1}| <= f0, rests there for the rest of the period — or for
    two periods if |x_j| <= f0 too) acts on the dominant mode and on the decaying real
    mode of the delayed map, and the radii of the orbit are made consistent with its
    decrements (``fricsym.formulas._phase_resolved.bounded_orbit_excess``). For
    0 < p <= ``DELAYED_PHASE_RESOLVED_MAX_P`` (= 6); a ValueError above, and in the narrow
    band 2.427 < p < 2.433 where the orbit does not settle (the reversal phases nearly lock;
    measured on a 0.002 grid). For p <= ``DELAYED_SMALL_GAIN`` (= 1e-4) it is its small-p
    closed form f0 (q_d + 1)/(q_d − 1) with the eigenvalues computed without cancellation.

    Parameters
    ----------
    p : float or array_like
        Dimensionless gain [1]; 0 < p < 16 (``phase_resolved``: 0 < p <= 6, not 2.427 < p < 2.433).
    psi : float or array_like
        Dimensionless friction [m (rad)]; psi > 0.
    method : {"peak_map", "phase_resolved"}

    Returns
    -------
    x0_crit : float or ndarray
        [m (rad)], v0 = 0 and x_{−1} = x0.

    Notes
    -----
    The relative error against the true delayed boundary (``fs.analysis``, delay=1) is stated
    in ``.methods[method].accuracy`` and re-measured by ``tests/test_formula_accuracy.py``:
    ``peak_map`` is within 8e-5 for p <= 0.1 and high by 1.7 % ... 2.26 % above p = 1. As p → 0 it tends to
    8 f0/(3π√p): the delay triples the ZOH's negative damping (k_p t_s/2 + k_p t_s).

    ``phase_resolved``: at the search's resolution (rtol = 1e-7) for p <= 6 (its ``.accuracy``), and
    within the 5e-9 resolution of a bisection with an independent exact stepper at p = 0.64
    and 1.1 (``tests/test_ch3_formulas.py::test_delayed_phase_resolved_on_the_stepper``).
    A single pass on the fixed radius R* (the first-order approximation that the damped
    method uses) is +0.20 % off at p = 0.64 (same test): where reversals stick, the radius
    of the orbit varies too much from one reversal to the next. As p → 0 the recursion
    tends to the closed form f0 (q_d + 1)/(q_d − 1), by 0.0039 p² (3.9e-11 at p = 1e-4;
    ``test_delayed_phase_resolved_small_gain``), which is used for p <= 1e-4; its
    eigenvalues come from the shifted cubic u³ + u² + (p/2)u + p = 0, u = λ_d − 1, and the
    eigenvectors of the delayed map written in u, so it keeps full precision as p → 0
    (1e-15 against 50 digits down to p = 1e-12; the default ``peak_map``, whose root is a
    numerical eigenvalue, is off by 3.5e-8 at p = 1e-8 and 2.6e-4 at 1e-12). For
    1e-4 < p <= 0.03 no reversal sticks and one pass on R* is the value (the radii are
    consistent to 9.2e-12), its reversals evaluated all at once (Newton's method on their
    phases); above, the passes go reversal by reversal and repeat until the radii settle.
    Cost per call (``benchmarks/bench_formulas.py``): 0.2 ms for p <= 1e-4, 1–2.5 ms for
    1e-4 < p <= 0.03, 25–55 ms for 0.03 < p <= 6.
    """
    V.check_choice("method", method, ("peak_map", "phase_resolved"))
    p = V.check_open_interval("p", p, 0.0, 16.0)
    psi = V.check_positive("psi", psi)
    p_b, psi_b = np.broadcast_arrays(np.asarray(p, float), np.asarray(psi, float))
    if method == "phase_resolved":
        if np.any(p_b > DELAYED_PHASE_RESOLVED_MAX_P):
            raise ValueError(
                f"p must satisfy 0 < p <= {DELAYED_PHASE_RESOLVED_MAX_P} for method='phase_resolved' "
                "(the range checked against the boundary search)"
            )
        return V.as_result(delayed_phase_resolved_critical_position(p_b, psi_b))
    root = np.asarray(delayed_dominant_root(p_b))
    growth = np.abs(root) ** (np.pi / np.angle(root))
    return V.as_result(psi_b / p_b * (growth + 1.0) / (growth - 1.0))


@formula_function(
    Relation(
        r"n_s(\varphi_0, p, \psi)",
        r"\left\lceil \frac{\ln\left((A^* - f_0)/(A^* - \varphi_0)\right)}{\ln q} \right\rceil,\; "
        r"A^* = f_0 \frac{q + 1}{q - 1}",
        "no closed form: rounded up; 0 inside the stick band, infinite above the boundary",
        accuracy=Accuracy(checks=("03: number of half cycles to stop: peak map = exact motion",)),
    )
)
def number_of_half_cycles_to_stop(phi0: ArrayLike, p: ArrayLike, psi: ArrayLike) -> V.FloatOrArray:
    """Number of half cycles (reversals) until the motion stops, by the peak map.

    ⌈n_real⌉ with n_real = ln((A* − f0)/(A* − φ0))/ln q: the first k ≥ 1 with the signed
    peak A_k ≤ f0, i.e. the first reversal inside the stick band (derived here for
    §3.3). 0 if φ0 ≤ f0 (the body never moves), ``inf`` if φ0 ≥ x0_crit (it never stops).
    For the sampled system this is the peak-map count; the true count can differ by one
    near the boundary or when the last reversal falls close to the band edge (the stick
    test there uses the held force −k_p x_j).

    Parameters
    ----------
    phi0 : float or array_like
        Initial position x0 [m (rad)] (v0 = 0); phi0 > 0.
    p : float or array_like
        [1]; 0 < p < 16.
    psi : float or array_like
        [m (rad)]; psi > 0.

    Returns
    -------
    n_s : float or ndarray
        Whole number of half cycles (float so that ``inf`` can be returned).
    """
    phi0 = V.check_positive("phi0", phi0)
    p = V.check_open_interval("p", p, 0.0, 16.0)
    psi = V.check_positive("psi", psi)
    phi0_b, p_b, psi_b = np.broadcast_arrays(*(np.asarray(a, float) for a in (phi0, p, psi)))
    a_star = np.asarray(_formula("critical_initial_position_peak_map")(p_b, psi_b))
    growth = np.asarray(_formula("half_cycle_growth")(p_b))
    f0 = psi_b / p_b
    out = np.where(phi0_b <= f0, 0.0, np.inf)
    moving = (phi0_b > f0) & (phi0_b < a_star)
    # n_real of derive_half_cycles_to_stop, written with the generated A* and q: its log
    # argument is positive only for f0 < phi0 < A*, so it cannot be a FormulaSpec of its own
    unrounded = np.log((a_star[moving] - f0[moving]) / (a_star[moving] - phi0_b[moving])) / np.log(growth[moving])
    out[moving] = np.maximum(np.ceil(unrounded), 1.0)
    return V.as_result(out)


@formula_function(_formula("special_subset_gain_accurate"))
def special_subset_gain(N: ArrayLike) -> V.FloatOrArray:
    """Gain p_N for which θ = π/N: N samples per half cycle, reversals on sampling instants.

    p_N = 4[(1 + c²) − √(c⁴ + 3c²)], c = cos(π/N) (derived here for §3.3.2); N = 2 → 4,
    N = 3 → 5 − √13, N = 4 → 6 − 2√7. Evaluated in the derived form without cancellation,
    4 sin²(π/N)/(2 − sin²(π/N) + cos(π/N) √(4 − sin²(π/N))), within 2 ulp of the exact value
    for 2 <= N <= 10⁶ (``tests/test_ch3_formulas.py``).

    Parameters
    ----------
    N : int or array_like of int
        Samples per half cycle; N >= 2.

    Returns
    -------
    p_N : float or ndarray
    """
    values = np.asarray(N)
    flat = [V.check_int("N", item, low=2) for item in values.reshape(-1).tolist()]
    out = _formula("special_subset_gain_accurate")(np.array(flat, dtype=float)).reshape(values.shape)
    return V.as_result(out)
