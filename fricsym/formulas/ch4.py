"""Ch. 4 numeric functions: continuous damped oscillator with dry friction.

m ẍ ∓ c ẋ + k x + f_C sgn(ẋ) = 0 (upper sign: negative damping), ζ = c/(2 m ω_n) in [0, 1),
f0 = f_C/k. ``damping="negative"`` is the upper sign, ``"positive"`` the lower. Composites of
the formulas generated from :mod:`fricsym.derive.ch4_damped_oscillator`; each is a
:class:`~fricsym._numeric.Formula` (``.latex()`` gives its equation).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike

from .. import _validation as V
from .._numeric import Accuracy, Relation, formula_function
from ._table import formula as _formula

__all__ = [
    "continuous_peak_map",
    "continuous_half_cycles_to_stop",
    "continuous_equivalent_peak",
    "critical_initial_position_equivalent",
]

_DAMPING = ("negative", "positive")


def _growth(zeta: ArrayLike, damping: str) -> V.FloatArray:
    """q per half cycle (1 at ζ = 0)."""
    zeta = np.asarray(zeta, dtype=float)
    q = np.ones(zeta.shape)
    active = zeta > 0
    if np.any(active):
        q_neg = _formula("continuous_half_cycle_growth")(zeta[active])
        q[active] = q_neg if damping == "negative" else 1.0 / q_neg
    return q


def _check_zeta(zeta: ArrayLike) -> V.FloatOrArray:
    zeta = V.check_nonnegative("zeta", zeta)
    if np.any(np.asarray(zeta) >= 1):
        raise ValueError(f"zeta must lie in [0, 1) (underdamped), got {zeta!r}")
    return zeta


_GROWTH = r"q = e^{\pm \pi \zeta/\sqrt{1 - \zeta^2}}"
_PIECEWISE = "no closed form: evaluated piecewise, each sign of the damping and zeta = 0 apart"


@formula_function(
    Relation(
        r"A_{n+1}(A, f_0, \zeta)",
        r"q \left(A - f_0\right) - f_0,\; " + _GROWTH,
        _PIECEWISE,
        accuracy=Accuracy(checks=("04: simulated peaks = peak map",)),
    )
)
def continuous_peak_map(A: ArrayLike, f0: ArrayLike, zeta: ArrayLike, *, damping: str = "negative") -> V.FloatOrArray:
    """Next peak amplitude A_{n+1} = q (A_n − f0) − f0, q = exp(±πζ/√(1 − ζ²)) (derived here for §4.2).

    Peaks alternate sides; a result <= f0 (in absolute value) means the body stops there.
    Valid for A > f0 (for A <= f0 the body does not move: the stick band).

    Parameters
    ----------
    A : float or array_like
        Peak amplitude A_n [m]; > 0.
    f0 : float or array_like
        Stick-band half-width f_C/k [m]; >= 0.
    zeta : float or array_like
        Damping ratio [1]; 0 <= zeta < 1.
    damping : {"negative", "positive"}

    Returns
    -------
    A_next : float or ndarray
        Magnitude of the next peak [m]; a value <= f0 means the motion stops there.
    """
    V.check_choice("damping", damping, _DAMPING)
    A = V.check_positive("A", A)
    f0 = V.check_nonnegative("f0", f0)
    zeta = _check_zeta(zeta)
    return V.as_result(_growth(zeta, damping) * (np.asarray(A) - f0) - f0)


@formula_function(
    Relation(
        r"n_s(A_0, f_0, \zeta)",
        r"\left\lceil \frac{\ln\left((A^* - f_0)/(A^* - A_0)\right)}{\ln q} \right\rceil,\; "
        r"A^* = f_0 \frac{q + 1}{q - 1},\; " + _GROWTH,
        _PIECEWISE + "; rounded up",
        accuracy=Accuracy(checks=("04: half cycles to stop = ceil",)),
    )
)
def continuous_half_cycles_to_stop(
    A0: ArrayLike, f0: ArrayLike, zeta: ArrayLike, *, damping: str = "negative"
) -> V.FloatOrArray:
    """Number of half cycles from the peak A0 to the stop (derived here for §4.2).

    n_s = ⌈ln((A* − f0)/(A* − A0))/ln q⌉ with A* = f0 (q + 1)/(q − 1), for both signs of the
    damping; ζ = 0: ⌈(A0 − f0)/(2 f0)⌉. 0 if A0 <= f0; inf for negative damping with A0 >= A*.

    Parameters
    ----------
    A0 : float or array_like
        Initial peak amplitude [m]; > 0.
    f0 : float or array_like
        Stick-band half-width f_C/k [m]; > 0.
    zeta : float or array_like
        Damping ratio [1]; 0 <= zeta < 1.
    damping : {"negative", "positive"}

    Returns
    -------
    n_s : float or ndarray
        Integer-valued (or inf).
    """
    V.check_choice("damping", damping, _DAMPING)
    A0 = V.check_positive("A0", A0)
    f0 = V.check_positive("f0", f0)
    zeta = _check_zeta(zeta)
    A0, f0, zeta = np.broadcast_arrays(np.asarray(A0, float), np.asarray(f0, float), np.asarray(zeta, float))
    shape = A0.shape
    A0, f0, zeta = (np.atleast_1d(a).ravel() for a in (A0, f0, zeta))
    q = _growth(zeta, damping)
    n = np.zeros(A0.shape)
    moving = A0 > f0
    undamped = moving & (q == 1)
    n[undamped] = (A0[undamped] - f0[undamped]) / (2 * f0[undamped])
    damped = moving & (q != 1)
    with np.errstate(divide="ignore", invalid="ignore"):
        A_star = f0 * (q + 1) / (q - 1)
        grows_forever = damped & (q > 1) & (A0 >= A_star)
        finite = damped & ~grows_forever
        n[finite] = np.log((A_star[finite] - f0[finite]) / (A_star[finite] - A0[finite])) / np.log(q[finite])
    # a peak landing exactly on the band's edge sticks: do not round 2.0000000000000004 up
    n = np.ceil(n - 1e-12 * np.maximum(1.0, n))
    n[grows_forever] = np.inf
    return V.as_result(n.reshape(shape))


@formula_function(
    Relation(
        r"A_\mathrm{eq}(x_0, v_0, f_0, \omega_n, \zeta)",
        r"f_0 + |Z_0| \frac{\omega_d}{\omega_n} e^{-\sigma \tau},\; "
        r"\omega_d \tau = \operatorname{atan2}\left(s \omega_d v_0,\, "
        r"s (\sigma v_0 - \omega_n^2 y_0)\right)",
        "no closed form: the elapsed time from the two-argument arctangent",
        accuracy=Accuracy(checks=("04: first velocity zero from (x0, v0) = peak map of A_eq",)),
    )
)
def continuous_equivalent_peak(
    x0: ArrayLike,
    v0: ArrayLike,
    f0: ArrayLike,
    omega_n: ArrayLike,
    zeta: ArrayLike,
    *,
    damping: str = "negative",
) -> V.FloatOrArray:
    """Equivalent peak amplitude of an arbitrary state (x0, v0) (derived here for §4.2).

    The arc through (x0, v0) (direction s = sgn v0, centre −s f0) left its previous —
    possibly virtual — velocity zero, a peak x = −s A_eq, a time τ ago; through the invariant
    |Z| e^{−σt}, Z = y + i(v − σy)/ω_d, y = x + s f0:
    A_eq = f0 + |Z0| (ω_d/ω_n) e^{−στ}, ω_d τ = atan2(s ω_d v0, s(σ v0 − ω_n² y0)) ∈ [0, π].
    The peak map then applies from A_eq (e.g. the motion stops iff A_eq < A*).
    For v0 = 0 it is |x0|.

    Parameters
    ----------
    x0 : float or array_like
        Position [m].
    v0 : float or array_like
        Velocity [m/s].
    f0 : float or array_like
        Stick-band half-width f_C/k [m]; >= 0.
    omega_n : float or array_like
        Natural angular frequency √(k/m) [rad/s]; > 0.
    zeta : float or array_like
        Damping ratio [1]; 0 <= zeta < 1.
    damping : {"negative", "positive"}

    Returns
    -------
    A_eq : float or ndarray
        Peak magnitude of the (possibly virtual) velocity zero the arc came from [m].
    """
    V.check_choice("damping", damping, _DAMPING)
    x0 = V.check_finite("x0", x0)
    v0 = V.check_finite("v0", v0)
    f0 = V.check_nonnegative("f0", f0)
    omega_n = V.check_positive("omega_n", omega_n)
    zeta = _check_zeta(zeta)
    x0, v0, f0, omega_n, zeta = np.broadcast_arrays(*(np.asarray(a, float) for a in (x0, v0, f0, omega_n, zeta)))
    sigma = (1.0 if damping == "negative" else -1.0) * zeta * omega_n
    omega_d = omega_n * np.sqrt(1 - zeta**2)
    s = np.where(v0 != 0, np.sign(v0), -np.sign(x0))
    y0 = x0 + s * f0
    Y_sin = s * omega_d * v0 / omega_n**2
    Y_cos = s * (sigma * v0 - omega_n**2 * y0) / omega_n**2
    elapsed = np.arctan2(Y_sin, Y_cos) / omega_d
    A_eq = f0 + np.hypot(Y_sin, Y_cos) * np.exp(-sigma * elapsed)
    return V.as_result(np.where(v0 == 0, np.abs(x0), A_eq))


@formula_function(
    methods={
        "eigenvalue": _formula("critical_initial_position_eigenvalue_model"),
        "colgate": _formula("critical_initial_position_colgate_model"),
    }
)
def critical_initial_position_equivalent(p: ArrayLike, psi: ArrayLike, *, method: str = "eigenvalue") -> V.FloatOrArray:
    """x0_crit of the sampled system predicted by an equivalent continuous model (derived here for §4.3).

    ``method="eigenvalue"``: σ = ln(1 + p/2)/(2 t_s), ω_d = θ/t_s matched to the eigenvalues of
    W, giving f0 coth(π ln(1 + p/2)/(4θ)) (the same value as the §3.3 peak map).
    ``method="colgate"``: negative damping c = k_p t_s/2 with k = k_p, ζ = √p/4, giving
    f0 coth(π√p/(2√(16 − p))) ≈ 8 f0/(π√p) for small p. f0 = psi/p in both (the centres
    ±f_C/k_p of the sampled map).

    Parameters
    ----------
    p : float or array_like
        Dimensionless gain k_p t_s²/m [1]; 0 < p < 16.
    psi : float or array_like
        Dimensionless friction f_C t_s²/m [m]; >= 0.
    method : {"eigenvalue", "colgate"}
        The equivalent continuous model (``critical_initial_position_equivalent.methods``).

    Returns
    -------
    x0_crit : float or ndarray
        [m].
    """
    V.check_choice("method", method, tuple(critical_initial_position_equivalent.methods))
    return critical_initial_position_equivalent.branch(method)(p, psi)
