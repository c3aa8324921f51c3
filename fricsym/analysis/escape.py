"""The escape region of the sampled oscillator: |u^T z| > R proves that a motion never rests.

Write the loop as z_{j+1} = M z_j - e_j, where M is the frictionless sampled loop (W of
Thesis Eq. 2.35 for b = k = 0 without delay; the 4x4 companion form
(x_j, v_j, x_{j-1}, v_{j-1}) with the unit delay; any b, k, k_d) and e_j collects the
friction force F(t) over the period. |F| <= f_C at all times (sliding or stuck), so e_j
lies in a box |e_x| <= (f_C/m) int_0^t_s |g|, |e_v| <= (f_C/m) int_0^t_s |g'| (g the
impulse response of m x'' + b x' + k x). For a left eigenvector u of M with eigenvalue
|lambda| > 1, y_j = u^T z_j obeys |y_{j+1}| >= |lambda| |y_j| - |u^T e_j|, so once
|y_j| > R = max|u^T e|/(|lambda| - 1) the distance |y_j| - R grows at least like
|lambda|^j: the motion never comes to rest.

The two integrals are exact: g changes sign only at its zeros and g' only at its zeros,
both known in closed form (underdamped: omega tau = n pi and omega tau = atan2(omega,
alpha) + n pi; critically/overdamped: g > 0, and g' vanishes once, at
tau = ln((alpha + beta)/omega_0)/beta, 1/alpha at beta = 0), so
int |g| = sum |G(tau_{k+1}) - G(tau_k)| and int |g'| = sum |g(tau_{k+1}) - g(tau_k)| over
the pieces between them, with the simulator's own g, G (``fricsym.core.loop``: the loop
matrices and the friction box live there).

numpy only.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..core.loop import loop_matrices
from ..simulation.system import SampledOscillator
from ..simulation.system import check_system as system_type_check

__all__ = ["escape_radius"]

# On R: the integrals are exact, so this only covers rounding and the simulator's stick and
# snap tolerances (both 1e-12 relative), by a wide margin.
_RADIUS_MARGIN = 1.0 + 1e-9
_TOP_MARGIN = 1.05  # the top of a scan lies this far inside the escape region
_HORIZON_DECADES = 12.0  # the default horizon serves runs down to 1e-12 from the boundary

MAX_HORIZON = 400_000
"""Largest default horizon [samples]; p = 1e-3 needs about 2.2e5 (2 ln(1e12)/ln|lambda|)."""


class Escape(NamedTuple):
    """Escape data of many gains: ``u`` (n, dim), ``radius`` (n,) and ``modulus`` (n,)."""

    u: NDArray[np.complex128]  # complex left eigenvectors of the dominant eigenvalue
    radius: NDArray[np.float64]  # R; inf where |lambda| <= 1
    modulus: NDArray[np.float64]  # |lambda| of the dominant eigenvalue


def escape_data(ref: SampledOscillator, delay: int, k_p: NDArray[np.float64], k_d: NDArray[np.float64]) -> Escape:
    """:class:`Escape` for the reference system with gains k_p[i], k_d[i] (arrays)."""
    M, e_x, e_v = loop_matrices(ref, delay, k_p, k_d)
    eigenvalues, vectors = np.linalg.eig(np.swapaxes(M, -1, -2))  # u^T M = lambda u^T
    dominant = np.argmax(np.abs(eigenvalues), axis=-1)
    rows = np.arange(M.shape[0])
    modulus = np.abs(eigenvalues[rows, dominant])
    u = vectors[rows, :, dominant]
    with np.errstate(divide="ignore"):
        radius = np.where(
            modulus > 1.0,
            _RADIUS_MARGIN * (np.abs(u[:, 0]) * e_x + np.abs(u[:, 1]) * e_v) / np.maximum(modulus - 1.0, 1e-300),
            np.inf,
        )
    return Escape(u, radius, modulus)


def check_system(sys: SampledOscillator) -> None:
    """A SampledOscillator (TypeError otherwise) with f_C > 0 (a boundary between stopping and
    diverging motions) of the plain loop (ValueError otherwise)."""
    system_type_check(sys)
    if sys.f_C <= 0.0:
        raise ValueError(
            "sys.f_C must be > 0 for a boundary between stopping and diverging motions "
            f"(valid range: 0 < f_C < inf), got {sys.f_C!r}"
        )
    if sys.has_variants:  # its escape region and stop test are those of the plain loop
        raise ValueError(
            "the boundary search models the plain loop (f_S = f_C, k_i = 0, latency = 0, "
            f"quantum = 0); for {sys!r} use fs.analysis.stop_boundary"
        )


def escape_radius(sys: SampledOscillator) -> tuple[NDArray[np.complex128], float, float]:
    """The escape region of a system: (u, R, |lambda|) with |u^T z| > R => no rest, ever.

    z = (x, v) without delay and (x_j, v_j, x_{j-1}, v_{j-1}) with the unit delay; u is the
    left eigenvector of the dominant eigenvalue lambda of the frictionless loop matrix and
    R = max|u^T e|/(|lambda| - 1) over the friction box e (module docstring; derived here
    for §3.3). R = inf when |lambda| <= 1 (no motion can grow without bound).

    Parameters
    ----------
    sys : SampledOscillator
        Any system with f_C > 0.

    Returns
    -------
    u : ndarray of complex, shape (2,) or (4,)
    R : float
        Escape radius, in the units of u^T z.
    modulus : float
        |lambda| [1] (sqrt(1 + p/2) for b = k = k_d = 0 without delay).
    """
    check_system(sys)
    esc = escape_data(sys, sys.delay, np.array([sys.k_p]), np.array([sys.k_d]))
    return esc.u[0], float(esc.radius[0]), float(esc.modulus[0])


def scan_top(
    esc: Escape, delay: int, v0: float | NDArray[np.float64], x_min: float | NDArray[np.float64]
) -> NDArray[np.float64]:
    """Smallest x0 >= x_min beyond which every start lies in the escape region (times a margin)."""
    u = esc.u
    a = u[:, 0] + (u[:, 2] if delay else 0.0)
    c = v0 * (u[:, 1] + (u[:, 3] if delay else 0.0))
    target = _TOP_MARGIN * esc.radius
    # |a x + c| = target: |a|^2 x^2 + 2 Re(a conj c) x + |c|^2 - target^2 = 0, the larger root
    aa, ac, cc = np.abs(a) ** 2, np.real(a * np.conj(c)), np.abs(c) ** 2
    with np.errstate(invalid="ignore", over="ignore"):
        disc = ac * ac - aa * (cc - target * target)
        root = (-ac + np.sqrt(np.maximum(disc, 0.0))) / aa
    root = np.where(disc < 0.0, x_min, root)  # every x0 already escapes
    return np.maximum(root, x_min)


def needed_horizon(modulus: ArrayLike) -> NDArray[np.float64]:
    """2 ln(1e12)/ln|lambda| + 64 samples: what runs 1e-12 from a boundary need to be decided."""
    with np.errstate(divide="ignore"):
        log_growth = np.abs(np.log(np.asarray(modulus, dtype=float)))
        return np.where(log_growth > 0.0, 2.0 * _HORIZON_DECADES * math.log(10.0) / log_growth + 64.0, np.inf)


def default_horizon(modulus: ArrayLike) -> NDArray[np.int64]:
    """The needed horizon, capped at MAX_HORIZON."""
    return np.minimum(np.ceil(needed_horizon(modulus)), MAX_HORIZON).astype(np.int64)
