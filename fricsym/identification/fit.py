"""The fits: :func:`fit_decay` (the P-controlled sampled loop) and :func:`fit_free_decay` (Fig. 2.5).

Method, robustness and measured accuracy: the docstring of ``fricsym.identification``.
"""

from __future__ import annotations

import math
import warnings
from collections.abc import Callable, Iterable, Mapping, Sequence
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .. import _validation as V
from .results import DecayFit, FreeDecayFit
from .signal import MIN_SAMPLES, check_record, find_peaks_hysteresis, peak_threshold, refine_peak_times, rest_start

if TYPE_CHECKING:
    from scipy.optimize import OptimizeResult

    from ..results import Trajectory
    from ..simulation import SampledOscillator

#: a fit's residual: the scaled misfit of the model with the internal parameters u
Residual = Callable[[NDArray[np.float64]], NDArray[np.float64]]
#: the bounds (lower, upper) of the internal parameters
Bounds = tuple[NDArray[np.float64], NDArray[np.float64]]

__all__ = ["FITTABLE", "MISFIT_CHI2", "fit_decay", "fit_free_decay"]

_F_C_STARTS = (1.0, 0.5, 2.0)  # starting friction, relative to the reversal-structure estimate
_TIME_RTOL = 1e-3  # a CSV export prints rounded times: a spacing within 0.1 % of t_s is t_s


def _loop_system(
    m: float, f_C: float, k_p: float, t_s: float, delay: int, b: float, k: float, k_d: float, extra: dict[str, Any]
) -> SampledOscillator:
    from ..simulation import SampledOscillator

    return SampledOscillator(m, f_C, k_p, t_s, b=b, k=k, k_d=k_d, delay=delay, **extra)


def _frictionless_eigenvalue(sys: SampledOscillator) -> complex | None:
    """The dominant complex eigenvalue of the frictionless loop (``fricsym.core.loop.loop_eigenvalues``), or None."""
    from ..core.loop import loop_eigenvalues

    eig = loop_eigenvalues(sys)
    complex_ = eig[np.abs(eig.imag) > 1e-12]
    if complex_.size == 0:
        return None
    return complex_[np.argmax(np.abs(complex_))]


def _peak_estimate(
    t: NDArray[np.float64],
    x: NDArray[np.float64],
    *,
    t_s: float,
    k_p: float,
    delay: int,
    b: float,
    k: float,
    k_d: float,
    threshold: float,
    extra: dict[str, Any],
) -> tuple[float, float]:
    """(m, f_C) from the reversal structure: peak spacing -> theta -> m; peak map -> f_C."""
    from scipy.optimize import brentq

    idx = find_peaks_hysteresis(x, threshold)
    if idx.size < 3:
        raise ValueError(
            f"x: the record shows {idx.size} confirmed reversal(s) (retreat > {threshold:.3g}); "
            "a decay to identify needs at least 3 (start from a larger step, or lower the noise)"
        )
    times = refine_peak_times(t, x, idx)
    half = float(np.median(np.diff(times)))
    theta = math.pi * t_s / half  # angle turned per sample
    if not 0.0 < theta < math.pi:
        raise ValueError(f"x: the peaks are {half:.3g} s apart, less than one sample t_s = {t_s:g} s")
    m_cont = (k_p + k) / (theta / t_s) ** 2  # continuous estimate, O(p) off

    def angle(m: float) -> float:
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


#: the parameters ``fit_decay(..., fit=...)`` can estimate, in the rotation's names
FITTABLE = ("J", "tau_C", "b", "tau_S", "k", "offset")
#: reduced chi^2 (residual variance over the independent noise floor) above which the model does not fit
MISFIT_CHI2 = 3.0
_N_LINEAR_BOOTSTRAP = 256  # error vectors of the linearised bootstrap (a 1/sqrt(2 B) = 4 % spread of the std)
_MIN_HALF_CYCLES = 4  # fewer confirmed reversals: the full parametric bootstrap (the linearisation is poor)
_REST_MARGIN = 3  # samples fitted after the model's stop (the stop itself is in the data)
_WHAT_IT_MODELS = {
    "b": "viscous damping b (the decrement shrinks with the amplitude)",
    "offset": "a target offset (the decay settles around a point other than 0)",
    "tau_S": "stiction tau_S > tau_C (the body sticks earlier than Coulomb friction allows)",
    "k": "a stiffness k (a restoring torque besides the controller)",
}


class _DecayModel:
    """The exact loop as a function of the internal parameters u (log J, log tau_C, linear others, x0).

    ``values(u)`` gives the physical (m, f_C, b, k, f_S, offset, x0); ``samples(u, n)`` the
    simulated positions x_0..x_{n-1}; ``to_physical(u)`` the Jacobian d(fitted physical)/du.
    """

    def __init__(
        self,
        fit: Sequence[str],
        known: Mapping[str, Any],
        *,
        k_p: float,
        t_s: float,
        delay: int,
        k_d: float,
        extra: dict[str, Any],
        units: dict[str, float],
    ) -> None:
        self.fit, self.known, self.units = tuple(fit), dict(known), units
        self.k_p, self.t_s, self.delay, self.k_d, self.extra = k_p, t_s, delay, k_d, extra
        self.names = self.fit + ("x0",)

    def values(self, u: NDArray[np.float64]) -> dict[str, float]:
        v = dict(self.known)
        for name, ui in zip(self.names, u, strict=False):
            if name in ("J", "tau_C"):
                v[name] = math.exp(ui)
            elif name == "tau_S":
                v["tau_S_excess"] = ui * self.units[name]
            else:
                v[name] = ui * self.units[name]
        f_C = v["tau_C"]
        f_S = f_C + v["tau_S_excess"] if "tau_S" in self.fit else max(v.get("tau_S") or f_C, f_C)
        return dict(m=v["J"], f_C=f_C, b=v["b"], k=v["k"], f_S=f_S, offset=v["offset"], x0=v["x0"])

    def system(
        self, values: Mapping[str, float], k_p: float | None = None, t_s: float | None = None
    ) -> SampledOscillator:
        from ..simulation import SampledOscillator

        f_S = values["f_S"] if values["f_S"] > values["f_C"] else None
        return SampledOscillator(
            values["m"],
            values["f_C"],
            self.k_p if k_p is None else k_p,
            self.t_s if t_s is None else t_s,
            f_S=f_S,
            b=values["b"],
            k=values["k"],
            k_d=self.k_d,
            delay=self.delay,
            **self.extra,
        )

    def run(
        self, u: NDArray[np.float64], n: int, *, k_p: float | None = None, t_s: float | None = None
    ) -> tuple[NDArray[np.float64], Trajectory]:
        """(positions x_0..x_{n-1}, the trajectory) of the loop with the parameters u."""
        from ..simulation import simulate

        v = self.values(u)
        offset = v["offset"]
        tr = simulate(self.system(v, k_p, t_s), v["x0"] - offset, 0.0, n_samples=n - 1)
        out = tr.x + offset
        if out.size < n:  # diverged (truncated): hold the last state, a large residual
            out = np.concatenate([out, np.full(n - out.size, out[-1])])
        return out, tr

    def to_physical(self, u: NDArray[np.float64]) -> NDArray[np.float64]:
        """d(the fitted physical parameters, x0)/du: diagonal except tau_S = tau_C + excess."""
        v = self.values(u)
        g = np.zeros((len(self.names), len(self.names)))
        for i, name in enumerate(self.names):
            if name == "J":
                g[i, i] = v["m"]
            elif name == "tau_C":
                g[i, i] = v["f_C"]
            else:
                g[i, i] = self.units[name]
        if "tau_S" in self.fit and "tau_C" in self.fit:
            g[self.names.index("tau_S"), self.names.index("tau_C")] = v["f_C"]
        return g

    def physical(self, u: NDArray[np.float64]) -> NDArray[np.float64]:
        """The fitted physical parameters and x0, in the order of ``names``."""
        v = self.values(u)
        key = {"J": "m", "tau_C": "f_C", "b": "b", "k": "k", "tau_S": "f_S", "offset": "offset", "x0": "x0"}
        return np.array([v[key[name]] for name in self.names])


def _check_fit(fit: str | Iterable[str]) -> tuple[str, ...]:
    if isinstance(fit, str):
        fit = (fit,)
    try:
        fit = tuple(fit)
    except TypeError:
        raise TypeError(f"fit must be a tuple of parameter names from {FITTABLE}, got {fit!r}") from None
    for name in fit:
        if name not in FITTABLE:
            raise ValueError(f"fit: unknown parameter {name!r}; choose any of {FITTABLE}")
    if len(set(fit)) != len(fit) or not fit:
        raise ValueError(f"fit must name each parameter once and at least one, got {fit!r}")
    return tuple(name for name in FITTABLE if name in fit)  # one order: the covariance's


def fit_decay(
    t: ArrayLike,
    x: ArrayLike,
    *,
    t_s: float,
    k_p: float,
    delay: int = 0,
    quantum: float = 0.0,
    fit: str | Sequence[str] = ("J", "tau_C"),
    J: float | None = None,
    tau_C: float | None = None,
    b: float = 0.0,
    k: float = 0.0,
    k_d: float = 0.0,
    tau_S: float | None = None,
    offset: float = 0.0,
    k_p_std: float = 0.0,
    t_s_std: float = 0.0,
    uncertainty: str = "auto",
    n_bootstrap: int = 40,
    seed: int = 0,
    quantised_loop: bool = False,
    window: str = "auto",
) -> DecayFit:
    """Estimate J (m), tau_C (f_C) and, on request, b, tau_S, k and a target offset from a measured decay.

    Model (thesis Eqs. 2.21/2.22, 2.16 with k): J phi'' + b phi' + k phi + tau_C sgn(phi') =
    tau_u,j with tau_u,j = -k_p (phi_{j-d} - offset) - k_d omega_{j-d} held over [t_j, t_j + t_s)
    (ZOH), stiction tau_S >= tau_C at rest, the body at rest at phi_0 when the record starts
    (the step), and with d = 1 the held sample phi_{-1} = phi_0. Valid for a record that starts
    at the step, is sampled at t_s and oscillates (at least three reversals). Method: the
    docstring of ``fricsym.identification``.

    Parameters
    ----------
    t : array_like, shape (n,)
        Sample times [s], spaced by t_s (within 0.1 %), n >= 8; t[0] is the step.
    x : array_like, shape (n,)
        Measured positions [m (rad)] (e.g. encoder readings), finite.
    t_s : float
        Sampling time [s], > 0.
    k_p : float
        Proportional gain [N/m (N m/rad)], > 0 (known: the controller's setting; the exact
        value, e.g. ``fs.parameters.disk_model(...).k_p``).
    delay : {0, 1}, optional
        Samples between measuring and applying (Eq. 2.21: 1, Eq. 2.22: 0).
    quantum : float, optional
        Measurement resolution [m (rad)], >= 0 (2 pi/2000 for 2000 counts/rev); its rounding
        is part of the error model (variance quantum^2/12, correlated where the motion is slow).
    fit : tuple of str, optional
        The parameters to estimate, any non-empty subset of ``FITTABLE`` = ("J", "tau_C", "b",
        "tau_S", "k", "offset"); the initial position x0 is always estimated.
    J, tau_C : float, optional
        Known inertia [kg m^2] (mass [kg]) and friction [N m] (N), > 0: required when not in
        ``fit``; ignored (the reversal structure starts the search) when in it.
    b, k, tau_S, offset : float, optional
        Known (or, when in ``fit``, starting) viscous damping [N m s/rad] >= 0, stiffness
        [N m/rad] >= 0, static friction [N m] >= tau_C (default tau_C: Coulomb) and target
        offset [rad] (any sign).
    k_d : float, optional
        Known derivative gain [N m s/rad], >= 0.
    k_p_std, t_s_std : float, optional
        Standard uncertainties of k_p and t_s, >= 0: their effect on the estimates (exact
        linear propagation through the fit's sensitivity) is added to the reported bars.
        With 0 (the default) they are listed in ``assumed_exact``.
    uncertainty : {"auto", "least-squares", "linearised bootstrap", "parametric bootstrap"}, optional
        How the bars are computed (``DecayFit.uncertainty_method`` says which was used):
        ``"least-squares"``: s^2 (J^T J)^-1, Gaussian independent errors;
        ``"linearised bootstrap"``: the fit's linear response to error vectors drawn from the
        encoder's rounding with a random sub-count offset plus the Gaussian noise left in the
        residual (honest where neighbouring rounding errors are correlated);
        ``"parametric bootstrap"``: ``n_bootstrap`` refits of records simulated from the fitted
        model (honest where the linearisation is not: few half cycles). ``"auto"``: the full
        bootstrap with fewer than four confirmed reversals, else the linearised bootstrap when
        quantum > 0, else least squares.
    n_bootstrap : int, optional
        Refits of the parametric bootstrap, >= 10.
    seed : int, optional
        Seed of the bootstrap's random draws (the result is reproducible), >= 0.
    quantised_loop : bool, optional
        Also quantise the controller's reading in the model (``SampledOscillator(quantum=...)``).
    window : {"auto", "all"}, optional
        ``"auto"`` fits the samples up to the fitted model's own stop plus 3 (the resting tail
        repeats one rounding error and would make the bars too small; it gives the noise floor
        instead); ``"all"`` fits every sample.

    Returns
    -------
    DecayFit
        ``.J``, ``.tau_C``, ``.b``, ``.tau_S``, ``.k``, ``.offset`` with ``*_std``,
        ``.correlation``, ``.chi2``, ``.misfit`` and ``.diagnosis``, ``.uncertainty_method``,
        ``.assumed_exact``, ...

    Raises
    ------
    ValueError, TypeError
        Naming the argument: bad t, x (NaN, length, spacing other than t_s), t_s, k_p, delay,
        quantum, fit, J, tau_C, b, k, k_d, tau_S, offset, k_p_std, t_s_std, uncertainty,
        n_bootstrap, seed, window; a record with fewer than three reversals.
    """
    t, x = check_record(t, x)
    t_s = V.check_scalar("t_s", t_s, V.check_positive)
    k_p = V.check_scalar("k_p", k_p, V.check_positive)
    delay = V.check_int("delay", delay, 0, 1)
    quantum = V.check_scalar("quantum", quantum, V.check_nonnegative)
    fit = _check_fit(fit)
    known: dict[str, Any] = {  # a number, or None for an estimate without a known value
        "J": None if J is None else V.check_scalar("J", J, V.check_positive),
        "tau_C": None if tau_C is None else V.check_scalar("tau_C", tau_C, V.check_positive),
        "b": V.check_scalar("b", b, V.check_nonnegative),
        "k": V.check_scalar("k", k, V.check_nonnegative),
        "tau_S": None if tau_S is None else V.check_scalar("tau_S", tau_S, V.check_positive),
        "offset": V.check_scalar("offset", offset),
        "tau_S_excess": 0.0,
    }
    for name in ("J", "tau_C"):
        if name not in fit and known[name] is None:
            raise ValueError(f"{name}: not in fit={fit}, so its known value is needed (pass {name}=...)")
    if known["tau_S"] is not None and known["tau_C"] is not None and known["tau_S"] < known["tau_C"]:
        raise ValueError(f"tau_S must be >= tau_C = {known['tau_C']:g}, got {known['tau_S']!r}")
    k_d = V.check_scalar("k_d", k_d, V.check_nonnegative)
    k_p_std = V.check_scalar("k_p_std", k_p_std, V.check_nonnegative)
    t_s_std = V.check_scalar("t_s_std", t_s_std, V.check_nonnegative)
    V.check_choice(
        "uncertainty", uncertainty, ("auto", "least-squares", "linearised bootstrap", "parametric bootstrap")
    )
    n_bootstrap = V.check_int("n_bootstrap", n_bootstrap, 10)
    seed = V.check_int("seed", seed, 0)
    V.check_choice("window", window, ("auto", "all"))
    V.check_bool("quantised_loop", quantised_loop)
    spacing = np.diff(t)
    off = np.abs(spacing - t_s) > _TIME_RTOL * t_s
    if np.any(off):
        j = int(np.argmax(off))
        raise ValueError(
            f"t must be spaced by t_s = {t_s:g} s (within {_TIME_RTOL:.0e} relative): "
            f"t[{j + 1}] - t[{j}] = {spacing[j]:g} s"
        )
    # Any: mypy checks a ** dict against every keyword of SampledOscillator
    extra: dict[str, Any] = {"quantum": quantum} if quantised_loop and quantum > 0 else {}

    # 1. a first window (robust rest detection) and the reversal structure (the starting point)
    rest, noise = rest_start(x, quantum)
    moving = max(rest, MIN_SAMPLES)
    threshold = peak_threshold(x[:moving], quantum, noise)
    m0, f_C0 = _peak_estimate(
        t[:moving],
        x[:moving] - known["offset"],
        t_s=t_s,
        k_p=k_p,
        delay=delay,
        b=known["b"],
        k=known["k"],
        k_d=k_d,
        threshold=threshold,
        extra=extra,
    )
    half_cycles = find_peaks_hysteresis(x[:moving], threshold).size
    m_start = m0 if "J" in fit else known["J"]
    f_start = f_C0 if "tau_C" in fit else known["tau_C"]
    known["J"], known["tau_C"] = m_start, f_start
    scale = max(float(np.max(x) - np.min(x)), 1e-300)
    units = {"b": m_start / t_s * 1e-2, "k": k_p, "tau_S": f_start, "offset": f_start / k_p, "x0": scale}
    model = _DecayModel(fit, known, k_p=k_p, t_s=t_s, delay=delay, k_d=k_d, extra=extra, units=units)

    def start(f_factor: float = 1.0) -> NDArray[np.float64]:
        u: list[float] = []
        for name in model.names:
            if name == "J":
                u.append(math.log(m_start))
            elif name == "tau_C":
                u.append(math.log(f_start * f_factor))
            elif name == "tau_S":
                excess = 0.0 if known["tau_S"] is None else known["tau_S"] - f_start
                u.append(max(excess / units[name], 1e-3))
            elif name == "x0":
                u.append(float(x[0]) / scale)
            else:
                u.append(known[name] / units[name] + (1e-3 if name in ("b", "k") else 0.0))
        return np.array(u)

    lower = np.array([0.0 if name in ("b", "k", "tau_S") else -np.inf for name in model.names])
    bounds = (lower, np.full(lower.size, np.inf))
    n_fit = x.size if window == "all" else min(x.size, moving + _REST_MARGIN)

    def solve(starts: Sequence[NDArray[np.float64]], n: int) -> OptimizeResult:
        y = x[:n]
        sol: OptimizeResult = None  # the best of the starts (at least one)
        nfev = 0
        for u0 in starts:
            trial = _least_squares(lambda u: (model.run(u, n)[0] - y) / scale, u0, bounds)
            nfev += trial.nfev
            if sol is None or trial.cost < sol.cost:
                sol = trial
        sol.nfev = nfev
        return sol

    # 2. the exact fit; the cost has local minima a half cycle apart: three friction starts
    factors = _F_C_STARTS if "tau_C" in fit else (1.0,)
    sol = solve([start(f) for f in factors], n_fit)
    nfev = sol.nfev
    # 3. the rest from the fitted model itself: refit on the samples up to its stop (+ margin)
    for _ in range(3):
        if window == "all":
            break
        _, tr = model.run(sol.x, x.size)
        wanted = min(x.size, max(tr.stop_index + 1 + _REST_MARGIN, MIN_SAMPLES)) if tr.stopped else x.size
        if wanted == n_fit:
            break
        n_fit = wanted
        sol = solve([sol.x], n_fit)
        nfev += sol.nfev
    u_hat = sol.x
    y_hat_all, tr = model.run(u_hat, x.size)
    residual = x[:n_fit] - y_hat_all[:n_fit]
    n_par = u_hat.size
    s2 = float(np.sum(residual**2)) / max(n_fit - n_par, 1)
    floor, floor_source = _noise_floor(x, n_fit, rest, tr, quantum)
    chi2 = s2 / floor**2 if floor > 0 else math.inf
    jac = sol.jac * scale  # d(model)/du [rad]

    # 4. the uncertainty
    if uncertainty == "auto":
        if half_cycles < _MIN_HALF_CYCLES:
            method = "parametric bootstrap"
        else:
            method = "linearised bootstrap" if quantum > 0 else "least-squares"
    else:
        method = uncertainty
    rng = np.random.default_rng(seed)
    sigma_noise = math.sqrt(max(s2 - quantum**2 / 12.0, 0.0)) if quantum > 0 else math.sqrt(s2)
    pinv = np.linalg.pinv(jac)  # the fit's linear response du = pinv (dy)
    if method == "least-squares":
        cov_u = s2 * pinv @ pinv.T
    elif method == "linearised bootstrap":
        errors = _measurement_errors(y_hat_all[:n_fit], quantum, sigma_noise, _N_LINEAR_BOOTSTRAP, rng)
        du = pinv @ errors
        cov_u = du @ du.T / errors.shape[1]
    else:
        draws: list[NDArray[np.float64]] = []
        for _ in range(n_bootstrap):
            record = y_hat_all + _measurement_errors(y_hat_all, quantum, sigma_noise, 1, rng)[:, 0]
            y_b = record[:n_fit]

            def misfit_of_draw(u: NDArray[np.float64], y_b: NDArray[np.float64] = y_b) -> NDArray[np.float64]:
                return (model.run(u, n_fit)[0] - y_b) / scale

            trial = _least_squares(misfit_of_draw, u_hat, bounds)
            nfev += trial.nfev
            draws.append(trial.x)
        du = np.array(draws) - u_hat
        cov_u = du.T @ du / len(draws)
    # the end of a decay can be ambiguous: a last small motion within the noise makes the model
    # stop a few samples later, on another branch of the cost, at a friction several linear
    # sigmas away. The profile likelihood of tau_C at +-3 and +-5 sigma finds such a branch
    # (its chi^2 rises less than the Gaussian's c^2) and widens the bars along it
    if "tau_C" in fit and method != "parametric bootstrap":
        g0 = model.to_physical(u_hat)
        i_tau = model.names.index("tau_C")
        sd = math.sqrt(max(float((g0 @ cov_u @ g0.T)[i_tau, i_tau]), 0.0)) / float(g0[i_tau, i_tau])
        widened, nfev_profile = _profile_widening(model, u_hat, i_tau, sd, x[:n_fit], scale, s2, fit)
        nfev += nfev_profile
        if widened is not None:
            d, weight = widened
            cov_u = cov_u + weight * np.outer(d, d)
            method += ", widened by the profile likelihood of tau_C"
    # 5. the known inputs' uncertainty: the fit's exact linear response to k_p and t_s
    assumed_exact: list[str] = []
    for name, value, value_std in (("k_p", k_p, k_p_std), ("t_s", t_s, t_s_std)):
        if value_std == 0.0:
            assumed_exact.append(name)
            continue
        h = 1e-6 * value
        plus = model.run(u_hat, n_fit, **{name: value + h})[0]
        minus = model.run(u_hat, n_fit, **{name: value - h})[0]
        sens = -pinv @ ((plus - minus) / (2 * h))  # du/d(value)
        cov_u = cov_u + np.outer(sens, sens) * value_std**2
    assumed_exact += ["delay", "k_d"] + [name for name in ("b", "k", "tau_S", "offset") if name not in fit]
    if "J" not in fit:
        assumed_exact.insert(0, "J")
    if "tau_C" not in fit:
        assumed_exact.insert(0, "tau_C")
    g = model.to_physical(u_hat)
    cov = g @ cov_u @ g.T
    std = np.sqrt(np.clip(np.diag(cov), 0.0, None))
    with np.errstate(invalid="ignore", divide="ignore"):
        corr = np.where(np.outer(std, std) > 0, cov / np.outer(std, std), 0.0)
    np.fill_diagonal(corr, 1.0)

    # 6. goodness of fit: the residual against the independent noise floor
    misfit = chi2 > MISFIT_CHI2
    diagnosis = (
        "the model fits: residual within the noise floor"
        if not misfit
        else _diagnose(model, u_hat, x, n_fit, scale, bounds, s2, floor, fit)
    )
    if misfit:
        warnings.warn(f"fit_decay: {diagnosis}", UserWarning, stacklevel=2)
    v = model.values(u_hat)
    est = dict(zip(model.names, model.physical(u_hat), strict=False))
    err = dict(zip(model.names, std, strict=False))
    res = residual
    return DecayFit(
        m=v["m"],
        f_C=v["f_C"],
        m_std=float(err.get("J", 0.0)),
        f_C_std=float(err.get("tau_C", 0.0)),
        b=v["b"],
        b_std=float(err.get("b", 0.0)),
        k=v["k"],
        k_std=float(err.get("k", 0.0)),
        f_S=v["f_S"],
        f_S_std=float(err.get("tau_S", 0.0)),
        offset=v["offset"],
        offset_std=float(err.get("offset", 0.0)),
        x0=float(est["x0"]),
        x0_std=float(err["x0"]),
        parameters=model.names,
        covariance=cov,
        correlation=corr,
        residual=res,
        residual_rms=float(np.sqrt(np.mean(res**2))),
        noise_floor=floor,
        noise_floor_source=floor_source,
        chi2=float(chi2),
        misfit=bool(misfit),
        diagnosis=diagnosis,
        uncertainty_method=method,
        assumed_exact=tuple(assumed_exact),
        n_fitted=int(n_fit),
        half_cycles=int(half_cycles),
        success=bool(sol.success),
        message=str(sol.message),
        nfev=int(nfev),
        peak_estimate=(m0, f_C0),
        system=model.system(v),
    )


def _profile_widening(
    model: _DecayModel,
    u_hat: NDArray[np.float64],
    i_tau: int,
    sd: float,
    y: NDArray[np.float64],
    scale: float,
    s2: float,
    fit: tuple[str, ...],
) -> tuple[tuple[NDArray[np.float64], float] | None, int]:
    """((direction du, weight), nfev) that widen the bars to the profile likelihood of tau_C, or (None, nfev).

    At tau_C = hat * exp(c sd) (c = -5, -3, 3, 5, sd the linear sigma of ln tau_C) the other
    parameters are refitted; the profile's sigma there is |c| sd / sqrt(max(dchi^2, 1)) with
    dchi^2 = (RSS_c - RSS)/s^2 (c^2 for a Gaussian). The largest one sets the
    variance along the profile's path when it exceeds sd.
    """
    if not sd > 0.0:
        return None, 0
    rest_fit = tuple(name for name in fit if name != "tau_C")
    keep = [i for i in range(u_hat.size) if i != i_tau]
    rss = s2 * max(y.size - u_hat.size, 1)
    worst: tuple[float, NDArray[np.float64]] | None = None
    nfev = 0
    for c in (-5.0, -3.0, 3.0, 5.0):
        u_tau = u_hat[i_tau] + c * sd
        known = dict(model.known, tau_C=math.exp(u_tau))
        fixed = _DecayModel(
            rest_fit,
            known,
            k_p=model.k_p,
            t_s=model.t_s,
            delay=model.delay,
            k_d=model.k_d,
            extra=model.extra,
            units=model.units,
        )
        lower = np.array([0.0 if n in ("b", "k", "tau_S") else -np.inf for n in fixed.names])

        def misfit_at_tau(u: NDArray[np.float64], fixed: _DecayModel = fixed) -> NDArray[np.float64]:
            return (fixed.run(u, y.size)[0] - y) / scale

        sol = _least_squares(misfit_at_tau, u_hat[keep], (lower, np.full(lower.size, np.inf)))
        nfev += sol.nfev
        dchi2 = (float(np.sum((sol.fun * scale) ** 2)) - rss) / s2
        sigma = abs(c) * sd / math.sqrt(max(dchi2, 1.0))
        if sigma > sd and (worst is None or sigma > worst[0]):
            d = np.insert(sol.x - u_hat[keep], i_tau, c * sd)
            worst = (sigma, d)
    if worst is None:
        return None, nfev
    sigma, d = worst
    return (d, (sigma**2 - sd**2) / d[i_tau] ** 2), nfev


def _least_squares(residual: Residual, u0: NDArray[np.float64], bounds: Bounds) -> OptimizeResult:
    from scipy.optimize import least_squares

    u0 = np.clip(u0, bounds[0], bounds[1])
    return least_squares(residual, u0, bounds=bounds, diff_step=1e-7, xtol=1e-12, ftol=1e-12, gtol=1e-12, max_nfev=400)


def _measurement_errors(
    y: NDArray[np.float64], quantum: float, sigma: float, n_draws: int, rng: np.random.Generator
) -> NDArray[np.float64]:
    """(n, n_draws) errors of records of the noise-free y: Gaussian noise sigma, then the encoder's
    rounding with a random sub-count offset (the rounding error is then uniform, variance quantum^2/12)."""
    noise = sigma * rng.standard_normal((y.size, n_draws))
    if quantum == 0.0:
        return noise
    offset = rng.uniform(0.0, quantum, n_draws)
    exact = y[:, None] + offset + noise
    return quantum * (np.floor(exact / quantum) + 0.5) - offset - y[:, None]


def _noise_floor(x: NDArray[np.float64], n_fit: int, rest: int, tr: Trajectory, quantum: float) -> tuple[float, str]:
    """(the RMS error the measurement alone leaves [rad], where it was measured), independent of the fit.

    From the resting tail (the samples after both the fitted window and the record's own rest,
    >= 10): their mean square deviation from their mean, at least quantum^2/12 (a noise-free
    tail repeats one rounding error). Otherwise from the 4th differences of the record
    (robust: their median absolute deviation; var(4th difference) = 70 sigma^2).
    """
    q2 = quantum**2 / 12.0
    tail = x[max(n_fit, rest + 1) :]
    if tr.stopped and tail.size >= 10:
        return math.sqrt(max(float(np.var(tail)), q2)), "the resting tail"
    d4 = np.diff(x[:n_fit], 4)
    sigma = 1.4826 * float(np.median(np.abs(d4 - np.median(d4)))) / math.sqrt(70.0)
    return math.sqrt(max(sigma**2, q2)), "the 4th differences"


def _diagnose(
    model: _DecayModel,
    u_hat: NDArray[np.float64],
    x: NDArray[np.float64],
    n_fit: int,
    scale: float,
    bounds: Bounds,
    s2: float,
    floor: float,
    fit: tuple[str, ...],
) -> str:
    """The misfit's message: which parameter not fitted lowers the residual most when added."""
    y = x[:n_fit]
    best: str | None = None
    best_s2 = s2
    for name in ("b", "offset", "tau_S", "k"):
        if name in fit:
            continue
        trial_fit = _check_fit(fit + (name,))
        trial = _DecayModel(
            trial_fit,
            model.known,
            k_p=model.k_p,
            t_s=model.t_s,
            delay=model.delay,
            k_d=model.k_d,
            extra=model.extra,
            units=model.units,
        )
        base = dict(zip(model.names, u_hat, strict=False))
        u0 = np.array([base.get(n, 1e-2 if n in ("b", "k", "tau_S") else 0.0) for n in trial.names])
        lower = np.array([0.0 if n in ("b", "k", "tau_S") else -np.inf for n in trial.names])

        def misfit_with(u: NDArray[np.float64], trial: _DecayModel = trial) -> NDArray[np.float64]:
            return (trial.run(u, n_fit)[0] - y) / scale

        sol = _least_squares(misfit_with, u0, (lower, np.full(lower.size, np.inf)))
        trial_s2 = float(np.sum((sol.fun * scale) ** 2)) / max(n_fit - sol.x.size, 1)
        if trial_s2 < best_s2:
            best, best_s2 = name, trial_s2
    head = (
        f"the model does not fit: the residual RMS {math.sqrt(s2):.3g} is {math.sqrt(s2) / floor:.2g} x "
        f"the noise floor {floor:.3g}"
    )
    if best is None:
        return head + "; none of b, offset, tau_S, k helps: check delay, k_p, t_s and the friction law"
    return (
        head + f"; probably missing: {_WHAT_IT_MODELS[best]} - fit it with fit={fit + (best,)} "
        f"(residual RMS then {math.sqrt(best_s2):.3g})"
    )


def _solve(
    residual: Residual, starts: Sequence[NDArray[np.float64]], x_scale: NDArray[np.float64], scale: float
) -> tuple[OptimizeResult, Callable[[NDArray[np.float64]], tuple[NDArray[np.float64], NDArray[np.float64]]]]:
    """least_squares from each start; the best solution and its covariance maker.

    The covariance of the internal parameters is s^2 (J^T J)^-1 with s^2 = RSS/(n - n_par)
    (J the finite-difference Jacobian at the solution); ``stats(d)`` maps it to physical
    parameters with the diagonal Jacobian d and returns (covariance, standard deviations).
    """
    from scipy.optimize import least_squares

    sol: OptimizeResult = None  # the best of the starts (at least one)
    nfev = 0
    for start in starts:
        trial = least_squares(
            residual, start, x_scale=x_scale, diff_step=1e-7, xtol=1e-12, ftol=1e-12, gtol=1e-12, max_nfev=400
        )
        nfev += trial.nfev
        if sol is None or trial.cost < sol.cost:
            sol = trial
    sol.nfev = nfev
    n, n_par = sol.fun.size, sol.x.size
    s2 = float(np.sum((sol.fun * scale) ** 2)) / max(n - n_par, 1)
    internal = _covariance(sol.jac * scale, s2)

    def stats(to_physical: NDArray[np.float64]) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        d = np.diag(to_physical)
        cov = d @ internal @ d
        return cov, np.sqrt(np.clip(np.diag(cov), 0.0, None))

    return sol, stats


def _common(sol: OptimizeResult, scale: float, quantum: float, covariance: NDArray[np.float64]) -> dict[str, Any]:
    """The _FitResult fields shared by both fits (f_C and its std are set by the caller)."""
    res = -sol.fun * scale  # measured - model
    return dict(
        covariance=covariance,
        residual=res,
        residual_rms=float(np.sqrt(np.mean(res**2))),
        noise_floor=quantum / math.sqrt(12.0),
        n_fitted=int(res.size),
        success=bool(sol.success),
        message=str(sol.message),
        nfev=int(sol.nfev),
    )


def _covariance(jac: NDArray[np.float64], s2: float) -> NDArray[np.float64]:
    """s^2 (J^T J)^-1 via the SVD (a pseudo-inverse if J is rank deficient)."""
    _, sv, vt = np.linalg.svd(jac, full_matrices=False)
    keep = sv > sv[0] * 1e-12 if sv.size else sv.astype(bool)
    inv = (vt[keep].T / sv[keep] ** 2) @ vt[keep]
    return s2 * inv


# ---------------------------------------------------------------------------------------
# fit_free_decay: the uncontrolled decay with stiffness (Fig. 2.5)
# ---------------------------------------------------------------------------------------
def fit_free_decay(t: ArrayLike, x: ArrayLike, *, m: float, quantum: float = 0.0, window: str = "auto") -> FreeDecayFit:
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

    def model(params: NDArray[np.float64]) -> NDArray[np.float64]:
        k, f_C, x0, v0 = math.exp(params[0]), math.exp(params[1]), params[2], params[3] * omega
        osc = DryFrictionOscillator(m=m, k=k, f_C=f_C)
        run = simulate_continuous(osc, x0, v0, t_end=tt[-1] * (1 + 1e-9) + 1e-12)
        return run.dense(tt)[0]

    def residual(params: NDArray[np.float64]) -> NDArray[np.float64]:
        return (model(params) - y) / scale

    # v0 is fitted in units of omega (a length), so that all four unknowns are of order one
    start = np.array([math.log(k0), math.log(f0_env * k0), float(x[0]), v_start / omega])
    sol, stats = _solve(residual, [start], np.array([1.0, 1.0, scale, scale]), scale)
    k_hat, f_hat = math.exp(sol.x[0]), math.exp(sol.x[1])
    cov, std = stats(np.array([k_hat, f_hat, 1.0, omega]))
    return FreeDecayFit(
        k=k_hat,
        f_C=f_hat,
        k_std=float(std[0]),
        f_C_std=float(std[1]),
        x0=float(sol.x[2]),
        v0=float(sol.x[3] * omega),
        envelope_estimate=(k0, f0_env * k0),
        oscillator=DryFrictionOscillator(m=m, k=k_hat, f_C=f_hat),
        **_common(sol, scale, quantum, cov),
    )
