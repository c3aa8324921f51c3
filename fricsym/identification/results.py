"""The results of the fits: :class:`DecayFit` (the P-controlled decay) and :class:`FreeDecayFit`."""
from __future__ import annotations

from operator import attrgetter

import numpy as np

from ..results import result_dataclass

__all__ = ["DecayFit", "FreeDecayFit"]


def _rotation_names(field: str) -> tuple[property, property]:
    """Read-only second names of the estimate ``field`` and of its uncertainty ``field_std``:
    the rotation's symbols (thesis Eqs. 2.16, 2.21/2.22: tau_C, J, k_t)."""
    return tuple(property(attrgetter(name), doc=f"The same as ``{name}`` (the name for a rotation).")
                 for name in (field, f"{field}_std"))


@result_dataclass
class _FitResult:
    """What every least-squares fit of a decay reports (see the subclasses)."""

    tau_C, tau_C_std = _rotation_names("f_C")  # the torque tau_C [N m]

    f_C: float
    f_C_std: float
    covariance: np.ndarray
    residual: np.ndarray
    residual_rms: float
    noise_floor: float
    n_fitted: int
    success: bool
    message: str
    nfev: int


@result_dataclass
class DecayFit(_FitResult):
    """Result of :func:`fit_decay`: the P-controlled decay's m (J) and f_C (tau_C).

    Attributes
    ----------
    f_C, f_C_std : float
        Estimated Coulomb friction f_C [N] (torque tau_C [N m], also ``.tau_C``) and its
        standard (1-sigma) uncertainty, from the linearised least-squares problem.
    covariance : ndarray, shape (3, 3)
        Covariance of (m, f_C, x0).
    residual : ndarray
        Measured minus simulated position at the fitted samples [m (rad)].
    residual_rms : float
        RMS of ``residual`` [m (rad)].
    noise_floor : float
        quantum/sqrt(12) [m (rad)]: the RMS residual the rounding alone would leave.
    n_fitted : int
        Number of samples fitted (the record up to its rest, see ``fit_decay``).
    success : bool; message : str; nfev : int
        As reported by ``scipy.optimize.least_squares`` for the best start; ``nfev`` counts
        the simulations of all starts.
    m, m_std : float
        Estimated mass m [kg] (inertia J [kg m^2], also ``.J``) and its uncertainty.
    x0, x0_std : float
        Estimated initial position [m (rad)] (the step) and its uncertainty.
    correlation : float
        Correlation coefficient of the m and f_C estimates.
    peak_estimate : tuple of float
        (m, f_C) from the reversal structure alone (the starting point).
    system : SampledOscillator
        The fitted loop (known k_p, t_s, delay, b, k, k_d; estimated m, f_C).
    """

    J, J_std = _rotation_names("m")  # the inertia J [kg m^2]

    m: float
    m_std: float
    x0: float
    x0_std: float
    correlation: float
    peak_estimate: tuple
    system: object


@result_dataclass
class FreeDecayFit(_FitResult):
    """Result of :func:`fit_free_decay`: stiffness k (k_t) and friction f_C (tau_C).

    Attributes
    ----------
    f_C, f_C_std, residual, residual_rms, noise_floor, n_fitted, success, message, nfev
        As in :class:`DecayFit`.
    covariance : ndarray, shape (4, 4)
        Covariance of (k, f_C, x0, v0).
    k, k_std : float
        Stiffness k [N/m] (k_t [N m/rad], also ``.k_t``) and its uncertainty.
    x0, v0 : float
        Fitted state at the first sample [m, m/s].
    envelope_estimate : tuple of float
        (k, f_C) from the peak spacing and the linear envelope's slope (Eq. 2.26).
    oscillator : DryFrictionOscillator
        The fitted model.
    """

    k_t, k_t_std = _rotation_names("k")  # the torsional stiffness k_t [N m/rad]

    k: float
    k_std: float
    x0: float
    v0: float
    envelope_estimate: tuple
    oscillator: object
