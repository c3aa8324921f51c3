"""The results of the fits: :class:`DecayFit` (the P-controlled decay) and :class:`FreeDecayFit`."""

from __future__ import annotations

from operator import attrgetter
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import NDArray

from ..results import result_dataclass

if TYPE_CHECKING:
    from ..simulation.continuous import DryFrictionOscillator
    from ..simulation.system import SampledOscillator

__all__ = ["DecayFit", "FreeDecayFit"]


def _rotation_names(field: str) -> tuple[property, property]:
    """Read-only second names of the estimate ``field`` and of its uncertainty ``field_std``:
    the rotation's symbols (thesis Eqs. 2.16, 2.21/2.22: tau_C, J, k_t)."""
    estimate, std = (
        property(attrgetter(name), doc=f"The same as ``{name}`` (the name for a rotation).")
        for name in (field, f"{field}_std")
    )
    return estimate, std


@result_dataclass
class _FitResult:
    """What every least-squares fit of a decay reports (see the subclasses)."""

    tau_C, tau_C_std = _rotation_names("f_C")  # the torque tau_C [N m]

    f_C: float
    f_C_std: float
    covariance: NDArray[np.float64]
    residual: NDArray[np.float64]
    residual_rms: float
    noise_floor: float
    n_fitted: int
    success: bool
    message: str
    nfev: int


@result_dataclass
class DecayFit(_FitResult):
    """Result of :func:`fit_decay`: the P-controlled decay's J (m), tau_C (f_C) and the rig's other effects.

    Every estimate has its standard (1-sigma) uncertainty ``*_std``; a parameter not fitted
    holds its known value with ``*_std`` 0.0 (and is listed in ``assumed_exact``).

    Attributes
    ----------
    m, m_std : float
        Mass m [kg] (inertia J [kg m^2], also ``.J``, ``.J_std``).
    f_C, f_C_std : float
        Coulomb friction f_C [N] (torque tau_C [N m], also ``.tau_C``, ``.tau_C_std``).
    b, b_std : float
        Viscous damping b [N s/m (N m s/rad)].
    k, k_std : float
        Stiffness k [N/m] (k_t [N m/rad], also ``.k_t``, ``.k_t_std``).
    f_S, f_S_std : float
        Static friction f_S >= f_C [N] (tau_S [N m], also ``.tau_S``, ``.tau_S_std``).
    offset, offset_std : float
        Target offset [m (rad)]: the loop regulates x - offset to 0.
    x0, x0_std : float
        Initial position [m (rad)] (the step).
    parameters : tuple of str
        The estimated parameters in the order of ``covariance`` (the fitted ones and "x0").
    covariance, correlation : ndarray, shape (n_par, n_par)
        Covariance and correlation matrix of ``parameters`` (physical units), the known
        inputs' stated uncertainties (``k_p_std``, ``t_s_std``) included.
    uncertainty_method : str
        How the bars were computed: "least-squares", "linearised bootstrap" or "parametric
        bootstrap" (see ``fit_decay``'s ``uncertainty``).
    assumed_exact : tuple of str
        The inputs taken as exact (no uncertainty propagated): e.g. ("k_p", "t_s", "delay",
        "k_d", "b", ...).
    residual : ndarray
        Measured minus simulated position at the fitted samples [m (rad)].
    residual_rms : float
        RMS of ``residual`` [m (rad)].
    noise_floor : float
        The RMS error the measurement alone leaves [m (rad)] (noise and rounding, at least
        quantum/sqrt(12)), estimated independently of the fit (``noise_floor_source``).
    noise_floor_source : str
        "the resting tail" (after the fitted window and the record's rest) or "the 4th differences".
    chi2 : float
        Reduced chi^2: the residual variance RSS/(n - n_par) over noise_floor² (about
        1 when the model fits).
    misfit : bool
        ``chi2 > MISFIT_CHI2`` (3; a correct model stays below 2 on the disk's records): the model
        does not explain the record.
    diagnosis : str
        What the goodness of fit says; on a misfit, the parameter that is probably missing.
    n_fitted : int
        Number of samples fitted (up to the fitted model's stop plus 3 with ``window="auto"``).
    half_cycles : int
        Confirmed reversals of the record (the start included).
    success : bool; message : str; nfev : int
        As reported by ``scipy.optimize.least_squares`` for the best start; ``nfev`` counts
        the simulations of all starts and refits.
    peak_estimate : tuple of float
        (m, f_C) from the reversal structure alone (the starting point).
    system : SampledOscillator
        The fitted loop.
    """

    J, J_std = _rotation_names("m")  # the inertia J [kg m^2]
    tau_S, tau_S_std = _rotation_names("f_S")  # the static friction torque tau_S [N m]
    k_t, k_t_std = _rotation_names("k")  # the stiffness k_t [N m/rad]

    m: float
    m_std: float
    b: float
    b_std: float
    k: float
    k_std: float
    f_S: float
    f_S_std: float
    offset: float
    offset_std: float
    x0: float
    x0_std: float
    parameters: tuple[str, ...]
    correlation: NDArray[np.float64]
    noise_floor_source: str
    chi2: float
    misfit: bool
    diagnosis: str
    uncertainty_method: str
    assumed_exact: tuple[str, ...]
    half_cycles: int
    peak_estimate: tuple[float, ...]
    system: SampledOscillator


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
    envelope_estimate: tuple[float, ...]
    oscillator: DryFrictionOscillator
