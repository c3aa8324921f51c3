"""The fits: :func:`fit_decay` (the P-controlled sampled loop) and :func:`fit_free_decay` (Fig. 2.5).

Method, robustness and measured accuracy: the docstring of ``fricsym.identification``.
"""
from __future__ import annotations

import math

import numpy as np

from .. import _validation as V
from .results import DecayFit, FreeDecayFit
from .signal import MIN_SAMPLES, check_record, find_peaks_hysteresis, peak_threshold, refine_peak_times, rest_start

__all__ = ["fit_decay", "fit_free_decay"]

_F_C_STARTS = (1.0, 0.5, 2.0)  # starting friction, relative to the reversal-structure estimate
_TIME_RTOL = 1e-3  # a CSV export prints rounded times: a spacing within 0.1 % of t_s is t_s


def _loop_system(m, f_C, k_p, t_s, delay, b, k, k_d, extra):
    from ..simulation import SampledOscillator

    return SampledOscillator(m, f_C, k_p, t_s, b=b, k=k, k_d=k_d, delay=delay, **extra)


def _frictionless_eigenvalue(sys):
    """The dominant complex eigenvalue of the frictionless loop (``fricsym.core.loop.loop_eigenvalues``), or None."""
    from ..core.loop import loop_eigenvalues

    eig = loop_eigenvalues(sys)
    complex_ = eig[np.abs(eig.imag) > 1e-12]
    if complex_.size == 0:
        return None
    return complex_[np.argmax(np.abs(complex_))]


def _peak_estimate(t, x, *, t_s, k_p, delay, b, k, k_d, threshold, extra):
    """(m, f_C) from the reversal structure: peak spacing -> theta -> m; peak map -> f_C."""
    from scipy.optimize import brentq

    idx = find_peaks_hysteresis(x, threshold)
    if idx.size < 3:
        raise ValueError(f"x: the record shows {idx.size} confirmed reversal(s) (retreat > {threshold:.3g}); "
                         "a decay to identify needs at least 3 (start from a larger step, or lower the noise)")
    times = refine_peak_times(t, x, idx)
    half = float(np.median(np.diff(times)))
    theta = math.pi * t_s / half  # angle turned per sample
    if not 0.0 < theta < math.pi:
        raise ValueError(f"x: the peaks are {half:.3g} s apart, less than one sample t_s = {t_s:g} s")
    m_cont = (k_p + k) / (theta / t_s) ** 2  # continuous estimate, O(p) off

    def angle(m):
        lam = _frictionless_eigenvalue(_loop_system(m, 0.0, k_p, t_s, delay, b, k, k_d, extra))
        return math.pi if lam is None else abs(math.atan2(lam.imag, lam.real))

    lo, hi = m_cont / 4.0, m_cont * 4.0
    try:
        m_est = brentq(lambda m: angle(m) - theta, lo, hi, xtol=1e-10 * m_cont)
    except ValueError:
        m_est = m_cont  # no bracket (e.g. near the edge of oscillation): the continuous value
    lam = _frictionless_eigenvalue(_loop_system(m_est, 0.0, k_p, t_s, delay, b, k, k_d, extra))
    peaks = np.abs(x[idx])
    if lam is None:
        q = 1.0
    else:
        q = abs(lam) ** (math.pi / abs(math.atan2(lam.imag, lam.real)))  # growth per half cycle (§3.3)
    # A_{n+1} = q (A_n - f0') - f0'  =>  f0' (q + 1) = q A_n - A_{n+1}, f0' = f_C/(k_p + k)
    f0 = float(np.mean(q * peaks[:-1] - peaks[1:])) / (q + 1.0)
    if not f0 > 0.0:
        f0 = float(np.min(peaks)) / 2.0
    return m_est, f0 * (k_p + k)


def fit_decay(t, x, *, t_s, k_p, delay=0, quantum=0.0, b=0.0, k=0.0, k_d=0.0, quantised_loop=False,
              window="auto"):
    """Estimate m (J) and f_C (tau_C) from a measured decay of the P-controlled sampled loop.

    Model (thesis Eqs. 2.21/2.22, 2.16 with k): m x'' + b x' + k x + f_C sgn(x') = f_u,j,
    f_u,j = -k_p x_{j-d} - k_d v_{j-d} held over [t_j, t_j + t_s), the body at rest at x0
    when the record starts (the step), and with d = 1 the held sample x_{-1} = x0. Method
    and robustness: the docstring of ``fricsym.identification``.

    Parameters
    ----------
    t : array_like, shape (n,)
        Sample times [s], spaced by t_s (within 0.1 %), n >= 8; t[0] is the step.
    x : array_like, shape (n,)
        Measured positions [m (rad)] (e.g. encoder readings), finite.
    t_s : float
        Sampling time [s], > 0.
    k_p : float
        Proportional gain [N/m (N m/rad)], > 0 (known: it is the controller's setting).
    delay : {0, 1}, optional
        Samples between measuring and applying (Eq. 2.21: 1, Eq. 2.22: 0).
    quantum : float, optional
        Measurement resolution [m (rad)], >= 0 (2 pi/2000 for 2000 counts/rev); sets the
        noise floor quantum/sqrt(12) and the rest detection.
    b, k, k_d : float, optional
        Known viscous damping [N s/m], stiffness [N/m] (k_t, Eq. 2.16) and derivative gain
        [N s/m], >= 0.
    quantised_loop : bool, optional
        Also quantise the controller's reading in the model (needs ``SampledOscillator``'s
        ``quantum``, a parameter of the simulator core still to come).
    window : {"auto", "all"}, optional
        ``"auto"`` fits the samples up to the detected rest plus 3 (the resting tail would
        repeat one and the same quantisation error and make the error bars too small);
        ``"all"`` fits every sample.

    Returns
    -------
    DecayFit
        ``.m``, ``.f_C`` (``.J``, ``.tau_C``), ``.m_std``, ``.f_C_std``, ``.residual``, ...

    Raises
    ------
    ValueError
        Naming the argument: bad t, x (NaN, length, spacing other than t_s), t_s, k_p,
        delay, quantum, b, k, k_d, window; a record with fewer than three reversals.
    """
    from ..simulation import simulate

    t, x = check_record(t, x)
    t_s = V.check_scalar("t_s", t_s, V.check_positive)
    k_p = V.check_scalar("k_p", k_p, V.check_positive)
    delay = V.check_int("delay", delay, 0, 1)
    quantum = V.check_scalar("quantum", quantum, V.check_nonnegative)
    b = V.check_scalar("b", b, V.check_nonnegative)
    k = V.check_scalar("k", k, V.check_nonnegative)
    k_d = V.check_scalar("k_d", k_d, V.check_nonnegative)
    V.check_choice("window", window, ("auto", "all"))
    V.check_bool("quantised_loop", quantised_loop)
    spacing = np.diff(t)
    off = np.abs(spacing - t_s) > _TIME_RTOL * t_s
    if np.any(off):
        j = int(np.argmax(off))
        raise ValueError(f"t must be spaced by t_s = {t_s:g} s (within {_TIME_RTOL:.0e} relative): "
                         f"t[{j + 1}] - t[{j}] = {spacing[j]:g} s")
    extra = {"quantum": quantum} if quantised_loop and quantum > 0 else {}

    span = float(np.max(x) - np.min(x))
    rest, noise = rest_start(x, quantum)
    moving = max(rest, MIN_SAMPLES)  # the peaks are looked for before the rest only
    m0, f_C0 = _peak_estimate(t[:moving], x[:moving], t_s=t_s, k_p=k_p, delay=delay, b=b, k=k, k_d=k_d,
                              threshold=peak_threshold(x, quantum, noise), extra=extra)
    n_fit = x.size if window == "all" else min(x.size, max(rest, MIN_SAMPLES) + 3)
    y = x[:n_fit]
    scale = max(span, 1e-300)

    def model(params):
        m, f_C, x0 = math.exp(params[0]), math.exp(params[1]), params[2]
        sys = _loop_system(m, f_C, k_p, t_s, delay, b, k, k_d, extra)
        tr = simulate(sys, x0, 0.0, n_samples=n_fit - 1)
        out = tr.x
        if out.size < n_fit:  # diverged (truncated): hold the last state, a large residual
            out = np.concatenate([out, np.full(n_fit - out.size, out[-1])])
        # a run that overflowed is far off: a large finite residual keeps least_squares going
        return np.where(np.isfinite(out), out, 1e6 * scale)

    def residual(params):
        return (model(params) - y) / scale

    # the cost has local minima (a decay that stops a half cycle earlier or later): start
    # from the reversal-structure estimate and from f_C halved and doubled, keep the best
    starts = [np.array([math.log(m0), math.log(f_C0 * factor), float(x[0])]) for factor in _F_C_STARTS]
    sol, stats = _solve(residual, starts, np.array([1.0, 1.0, max(abs(x[0]), scale)]), scale)
    m_hat, f_hat, x0_hat = math.exp(sol.x[0]), math.exp(sol.x[1]), float(sol.x[2])
    cov, std = stats(np.array([m_hat, f_hat, 1.0]))  # d(m, f_C, x0)/d(ln m, ln f_C, x0)
    corr = float(cov[0, 1] / (std[0] * std[1])) if std[0] > 0 and std[1] > 0 else 0.0
    return DecayFit(
        m=m_hat, f_C=f_hat, m_std=float(std[0]), f_C_std=float(std[1]), x0=x0_hat, x0_std=float(std[2]),
        correlation=corr, peak_estimate=(m0, f_C0),
        system=_loop_system(m_hat, f_hat, k_p, t_s, delay, b, k, k_d, extra), **_common(sol, scale, quantum, cov),
    )


def _solve(residual, starts, x_scale, scale):
    """least_squares from each start; the best solution and its covariance maker.

    The covariance of the internal parameters is s^2 (J^T J)^-1 with s^2 = RSS/(n - n_par)
    (J the finite-difference Jacobian at the solution); ``stats(d)`` maps it to physical
    parameters with the diagonal Jacobian d and returns (covariance, standard deviations).
    """
    from scipy.optimize import least_squares

    sol, nfev = None, 0
    for start in starts:
        trial = least_squares(residual, start, x_scale=x_scale, diff_step=1e-7, xtol=1e-12, ftol=1e-12,
                              gtol=1e-12, max_nfev=400)
        nfev += trial.nfev
        if sol is None or trial.cost < sol.cost:
            sol = trial
    sol.nfev = nfev
    n, n_par = sol.fun.size, sol.x.size
    s2 = float(np.sum((sol.fun * scale) ** 2)) / max(n - n_par, 1)
    internal = _covariance(sol.jac * scale, s2)

    def stats(to_physical):
        d = np.diag(to_physical)
        cov = d @ internal @ d
        return cov, np.sqrt(np.clip(np.diag(cov), 0.0, None))

    return sol, stats


def _common(sol, scale, quantum, covariance):
    """The _FitResult fields shared by both fits (f_C and its std are set by the caller)."""
    res = -sol.fun * scale  # measured - model
    return dict(covariance=covariance, residual=res, residual_rms=float(np.sqrt(np.mean(res**2))),
                noise_floor=quantum / math.sqrt(12.0), n_fitted=int(res.size), success=bool(sol.success),
                message=str(sol.message), nfev=int(sol.nfev))


def _covariance(jac, s2):
    """s^2 (J^T J)^-1 via the SVD (a pseudo-inverse if J is rank deficient)."""
    _, sv, vt = np.linalg.svd(jac, full_matrices=False)
    keep = sv > sv[0] * 1e-12 if sv.size else sv.astype(bool)
    inv = (vt[keep].T / sv[keep] ** 2) @ vt[keep]
    return s2 * inv


# ---------------------------------------------------------------------------------------
# fit_free_decay: the uncontrolled decay with stiffness (Fig. 2.5)
# ---------------------------------------------------------------------------------------
def fit_free_decay(t, x, *, m, quantum=0.0, window="auto"):
    """Estimate k (k_t) and f_C (tau_C) from the uncontrolled decay with stiffness (Fig. 2.5).

    Model (thesis §2.2, Eqs. 2.23-2.26): m x'' + k x + f_C sgn(x') = 0 from the fitted state
    (x0, v0) at t[0], solved exactly (``simulate_continuous``); the positions alone fix
    omega_n = sqrt(k/m) and f0 = f_C/k, so m (J) must be known. The starting point is the
    thesis' own method: the peaks' spacing pi/omega_n and their straight envelope of slope
    -2 f0 omega_n/pi (Eq. 2.26).

    Parameters
    ----------
    t : array_like, shape (n,)
        Sample times [s], increasing (any spacing, e.g. a scope record), n >= 8.
    x : array_like, shape (n,)
        Measured positions [m (rad)].
    m : float
        Known mass [kg] (inertia J [kg m^2]), > 0.
    quantum : float, optional
        Measurement resolution [m (rad)], >= 0.
    window : {"auto", "all"}, optional
        As in :func:`fit_decay`.

    Returns
    -------
    FreeDecayFit
        ``.k``, ``.f_C`` (``.k_t``, ``.tau_C``), their uncertainties, the residual.

    Raises
    ------
    ValueError
        Naming the argument, as :func:`fit_decay`.
    """
    from ..simulation.continuous import DryFrictionOscillator, simulate_continuous

    t, x = check_record(t, x)
    m = V.check_scalar("m", m, V.check_positive)
    quantum = V.check_scalar("quantum", quantum, V.check_nonnegative)
    V.check_choice("window", window, ("auto", "all"))
    span = float(np.max(x) - np.min(x))
    rest, noise = rest_start(x, quantum)
    moving = max(rest, MIN_SAMPLES)
    idx = find_peaks_hysteresis(x[:moving], peak_threshold(x, quantum, noise))
    if idx.size < 3:
        raise ValueError(f"x: the record shows {idx.size} confirmed reversal(s); the free decay needs at least 3")
    times = refine_peak_times(t, x, idx)
    omega = math.pi / float(np.median(np.diff(times)))
    slope = np.polyfit(times, np.abs(x[idx]), 1)[0]
    f0_env = max(-slope * math.pi / (2.0 * omega), 1e-6 * span)  # Eq. (2.26)
    k0 = m * omega**2
    n_fit = x.size if window == "all" else min(x.size, moving + 3)
    tt, y = t[:n_fit] - t[0], x[:n_fit]
    scale = max(span, 1e-300)
    v_start = float((x[1] - x[0]) / (t[1] - t[0]))

    def model(params):
        k, f_C, x0, v0 = math.exp(params[0]), math.exp(params[1]), params[2], params[3] * omega
        osc = DryFrictionOscillator(m=m, k=k, f_C=f_C)
        run = simulate_continuous(osc, x0, v0, t_end=tt[-1] * (1 + 1e-9) + 1e-12)
        return run.dense(tt)[0]

    def residual(params):
        return (model(params) - y) / scale

    # v0 is fitted in units of omega (a length), so that all four unknowns are of order one
    start = np.array([math.log(k0), math.log(f0_env * k0), float(x[0]), v_start / omega])
    sol, stats = _solve(residual, [start], np.array([1.0, 1.0, scale, scale]), scale)
    k_hat, f_hat = math.exp(sol.x[0]), math.exp(sol.x[1])
    cov, std = stats(np.array([k_hat, f_hat, 1.0, omega]))
    return FreeDecayFit(
        k=k_hat, f_C=f_hat, k_std=float(std[0]), f_C_std=float(std[1]), x0=float(sol.x[2]),
        v0=float(sol.x[3] * omega), envelope_estimate=(k0, f0_env * k0),
        oscillator=DryFrictionOscillator(m=m, k=k_hat, f_C=f_hat), **_common(sol, scale, quantum, cov),
    )
