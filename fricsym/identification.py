"""Identify inertia and Coulomb friction from a measured decay (the thesis' Figs. 2.5, 2.9-2.11).

Two experiments, both in physical units (metres or radians, seconds):

* :func:`fit_decay` — the **P-controlled** sampled loop (thesis Eqs. 2.16, 2.21, 2.22):
  after a step the position decays with a concave envelope and stops in finite time.
  It estimates the mass m (the inertia J) and the friction f_C (the torque tau_C), with
  standard uncertainties and the residual.
* :func:`fit_free_decay` — the **uncontrolled** decay with a physical stiffness (thesis
  Fig. 2.5, Eqs. 2.23-2.26): J phi'' + k_t phi + tau_C sgn(phi') = 0, whose peaks lie on a
  straight line. Knowing J it estimates k_t and tau_C.
* :func:`read_decay_csv` reads a two-column (time, position) CSV file — the shape a Simulink
  or oscilloscope export gives — in one call.

Method (both fits)
------------------
1. *Reversal structure* (a starting point in closed form). The record's peaks are found with
   a hysteresis of a few quanta, their spacing gives the frequency and their decrement the
   friction: for the sampled loop the peak map A_{n+1} = q (A_n - f0) - f0 with the growth
   q = |lambda|^(pi/theta) of the frictionless loop's dominant eigenvalue lambda (derived
   for §3.3; here lambda is computed from the exact simulator's one-period map, so delay,
   damping, stiffness and a derivative gain are covered); for the free decay the linear
   envelope of slope -2 f0 omega_n/pi (Eq. 2.26).
2. *Exact simulation* (the estimate). ``scipy.optimize.least_squares`` adjusts (ln m,
   ln f_C, x0) — (ln k_t, ln tau_C, x0, v0) for the free decay — so that the exact
   simulator (``fs.simulate``, ``simulate_continuous``) reproduces every recorded sample.
   The standard uncertainties are those of the linearised least-squares problem,
   s^2 (J^T J)^-1 with s^2 = RSS/(n - n_par): honest when the residuals are independent,
   which is why the resting tail of the record is cut off (see below).

Why the fit is robust to the discontinuity at the stop
------------------------------------------------------
What jumps at the stop is the *stop time* (a whole number of samples) and the number of
reversals; the *positions* do not jump. With Coulomb friction, a parameter change that
turns "sticks at sample j" into "moves on" starts a motion whose size is proportional to
the excess of the held force over f_C, so every sampled position x_j is a continuous
(piecewise smooth) function of m, f_C and x0. The fit therefore compares positions, never
stop times or counts of reversals, and the cost is a continuous function with only kinks,
on which a trust-region least-squares step is well defined. The model is *not* quantised:
quantising the simulated positions would make the cost piecewise constant (zero gradient
almost everywhere); the encoder's rounding is instead treated as measurement noise of
variance quantum^2/12. Finally, the reversal-structure estimate starts the search in the
right basin (an oscillatory decay has many local minima one half cycle apart).

Quantisation in the loop
------------------------
The encoder also quantises what the *controller* sees. ``fit_decay(..., quantised_loop=True)``
passes ``quantum`` to ``SampledOscillator``, which models that once the simulator core has
its ``quantum`` parameter (before then ``SampledOscillator`` raises ``TypeError``). The default
models only the measurement's quantisation; a loop quantum moves the held force by at most
k_p quantum/2, small against f_C when quantum << f_C/k_p (the disk: 3.1 mrad against 96 mrad).

Accuracy (measured with the cases of ``tests/test_identification.py``: the thesis disk,
tau_C = 1.48 mNm, 2000 counts/rev mid-riser quantisation, 30 encoder offsets): without noise
J within 0.031 % and tau_C within 0.11 % (steps 1.0 and 1.25 rad without delay, 0.4 rad with
the unit delay; worst with the delay); with Gaussian noise of 1-5 mrad before the rounding
the 1-sigma bars contain the true value in 63-87 % and the 2-sigma bars in 87-100 % of the
seeds (nominal 68 % and 95 %). The free decay (the Ch. 2 pendulum, J = 1e-3 kg m^2,
k_t = 0.1 N m/rad, tau_C = 2.3 mN m, 2 ms samples) gives k_t within 0.018 % and tau_C within
0.10 % without noise; the linear-envelope start alone is up to 4 % off. Without noise the
rounding errors of neighbouring slow samples are correlated, so the bars are then only
indicative (free decay: 1-sigma coverage 40-80 %).
"""
from __future__ import annotations

import csv
import math
from operator import attrgetter
from pathlib import Path

import numpy as np

from . import _validation as V
from .results import result_dataclass

__all__ = [
    "DecayFit", "FreeDecayFit", "DecayRecord", "fit_decay", "fit_free_decay", "read_decay_csv",
    "find_peaks_hysteresis", "quantise",
]

_MIN_SAMPLES = 8
_F_C_STARTS = (1.0, 0.5, 2.0)  # starting friction, relative to the reversal-structure estimate
_TIME_RTOL = 1e-3  # a CSV export prints rounded times: a spacing within 0.1 % of t_s is t_s


# ---------------------------------------------------------------------------------------
# Results
# ---------------------------------------------------------------------------------------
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


@result_dataclass
class DecayRecord:
    """A measured record read by :func:`read_decay_csv`: times t [s] and positions x [m (rad)]."""

    t: np.ndarray
    x: np.ndarray
    time_name: str
    position_name: str

    def __iter__(self):  # t, x = read_decay_csv(...)
        return iter((self.t, self.x))


# ---------------------------------------------------------------------------------------
# Measurement helpers
# ---------------------------------------------------------------------------------------
def quantise(x, quantum):
    """Mid-riser quantiser: quantum (floor(x/quantum) + 1/2), the reading of an encoder.

    Parameters
    ----------
    x : array_like
        Positions [m (rad)], finite.
    quantum : float
        Resolution [m (rad)], > 0 (2 pi/2000 for 2000 counts/rev).
    """
    from .engines.numpy_engine import quantise_array  # the core's quantiser over arrays

    x = V.as_float_array("x", x)
    quantum = V.check_scalar("quantum", quantum, V.check_positive)
    return quantise_array(x, quantum)


def find_peaks_hysteresis(x, threshold):
    """Indices of the alternating extrema of ``x``, each confirmed by a retreat > threshold.

    A zig-zag detector: a running maximum (minimum) is recorded as a peak once the signal
    has fallen (risen) more than ``threshold`` below (above) it, so that quantisation steps
    and noise smaller than the threshold never count as reversals. The last, unconfirmed
    extreme (a stop) is not returned.
    """
    x = V.as_float_array("x", x)
    threshold = V.check_scalar("threshold", threshold, V.check_positive)
    peaks = []
    i_ext = 0
    direction = 0  # +1 tracking a maximum, -1 a minimum, 0 undecided
    for i in range(1, x.size):
        if direction == 0:
            if abs(x[i] - x[0]) > threshold:
                direction = 1 if x[i] < x[0] else -1  # moving away from x[0]: x[0] was an extreme
                peaks.append(0)
                i_ext = i
            continue
        if direction == 1:  # after a maximum: tracking the next minimum
            if x[i] < x[i_ext]:
                i_ext = i
            elif x[i] - x[i_ext] > threshold:
                peaks.append(i_ext)
                direction, i_ext = -1, i
        else:
            if x[i] > x[i_ext]:
                i_ext = i
            elif x[i_ext] - x[i] > threshold:
                peaks.append(i_ext)
                direction, i_ext = 1, i
    return np.array(peaks, dtype=np.int64)


def _refine_peak_times(t, x, idx):
    """Peak times refined by a parabola through the three samples around each extreme."""
    out = t[idx].astype(float)
    for n, i in enumerate(idx):
        if 0 < i < len(x) - 1:
            y0, y1, y2 = x[i - 1], x[i], x[i + 1]
            denom = y0 - 2.0 * y1 + y2
            if denom != 0.0:
                shift = 0.5 * (y0 - y2) / denom
                if abs(shift) <= 1.0:
                    out[n] = t[i] + shift * 0.5 * (t[i + 1] - t[i - 1])
    return out


# ---------------------------------------------------------------------------------------
# The CSV reader
# ---------------------------------------------------------------------------------------
def read_decay_csv(path, *, time_column=0, position_column=1, delimiter=None, position_scale=1.0):
    """Read a measured decay (time, position) from a CSV file, e.g. a Simulink or scope export.

    Header lines (any non-numeric first rows, e.g. ``"Time (s)","Angle (rad)"``) and lines
    starting with ``#`` or ``%`` are skipped; the delimiter (``,``, ``;``, tab or blanks) is
    detected unless given.

    Parameters
    ----------
    path : str or Path
        The file.
    time_column, position_column : int or str, optional
        Column index (0-based) or header name of the time [s] and position columns.
    delimiter : str, optional
        Column separator; detected from the first data line by default.
    position_scale : float, optional
        Factor applied to the positions (e.g. pi/180 for degrees, 2 pi/2000 for counts).

    Returns
    -------
    DecayRecord
        (t [s], x [m (rad)], header names); unpacks as ``t, x = read_decay_csv(path)``.

    Raises
    ------
    ValueError
        Naming the line and column: a missing column, a non-numeric or NaN/inf entry after
        the header, times that do not increase, fewer than 8 samples, an unknown column name.
    """
    path = Path(path)
    position_scale = V.check_scalar("position_scale", position_scale, V.check_positive)
    try:
        text = path.read_text(encoding="utf-8-sig")
    except UnicodeDecodeError as exc:
        raise ValueError(f"{path.name}: not a text CSV file ({exc})") from None
    lines = text.splitlines()
    header = None
    rows = []  # (line number, fields)
    for number, raw in enumerate(lines, start=1):
        line = raw.strip()
        if not line or line[0] in "#%":
            continue
        if delimiter is None:
            delimiter = _detect_delimiter(line)
        fields = _split_fields(line, delimiter)
        if not rows and header is None and not _numeric_row(fields):
            header = [f.strip().strip('"') for f in fields]
            continue
        if not rows and header is not None and not _numeric_row(fields):
            header = [f.strip().strip('"') for f in fields]  # several header lines: keep the last
            continue
        rows.append((number, fields))
    if not rows:
        raise ValueError(f"{path.name}: no numeric data lines found")
    ti = _column_index("time_column", time_column, header, path.name)
    xi = _column_index("position_column", position_column, header, path.name)
    t = np.empty(len(rows))
    x = np.empty(len(rows))
    for n, (number, fields) in enumerate(rows):
        for col, out, what in ((ti, t, "time"), (xi, x, "position")):
            if col >= len(fields):
                raise ValueError(f"{path.name}, line {number}: has {len(fields)} column(s), the {what} "
                                 f"column {col + 1} is missing")
            entry = fields[col].strip().strip('"')
            try:
                value = float(entry)
            except ValueError:
                raise ValueError(f"{path.name}, line {number}, column {col + 1} ({what}): {entry!r} is not "
                                 "a number") from None
            if not math.isfinite(value):
                raise ValueError(f"{path.name}, line {number}, column {col + 1} ({what}): the sample is "
                                 f"{entry!r}; every sample must be finite (drop or repair it)")
            out[n] = value
    if len(rows) < _MIN_SAMPLES:
        raise ValueError(f"{path.name}: {len(rows)} data line(s); a decay needs at least {_MIN_SAMPLES}")
    step = np.diff(t)
    if np.any(step <= 0):
        bad = int(np.argmax(step <= 0)) + 1
        raise ValueError(f"{path.name}, line {rows[bad][0]}, column {ti + 1} (time): the time "
                         f"{float(t[bad])!r} does not increase (previous {float(t[bad - 1])!r})")
    names = header or []
    return DecayRecord(t=t, x=x * position_scale,
                       time_name=names[ti] if ti < len(names) else f"column {ti + 1}",
                       position_name=names[xi] if xi < len(names) else f"column {xi + 1}")


def _detect_delimiter(line):
    for candidate in (",", ";", "\t"):
        if candidate in line:
            return candidate
    return " "  # blanks (a whitespace-separated export)


def _split_fields(line, delimiter):
    if delimiter == " ":
        return line.split()
    return next(csv.reader([line], delimiter=delimiter))


def _numeric_row(fields):
    try:
        [float(f.strip().strip('"')) for f in fields]
    except ValueError:
        return False
    return True


def _column_index(name, column, header, filename):
    if isinstance(column, str):
        if header is None or column not in header:
            raise ValueError(f"{name}: {filename} has no column named {column!r} "
                             f"(header: {header if header else 'none'})")
        return header.index(column)
    return V.check_int(name, column, 0)


# ---------------------------------------------------------------------------------------
# Argument checks
# ---------------------------------------------------------------------------------------
def _check_record(t, x):
    for name, value in (("t", t), ("x", x)):
        if isinstance(value, (str, bytes)):
            raise ValueError(f"{name} must be an array of real numbers, got a string")
    try:
        t = np.asarray(t, dtype=float)
        x = np.asarray(x, dtype=float)
    except (TypeError, ValueError):
        raise ValueError("t and x must be arrays of real numbers") from None
    if t.ndim != 1 or x.ndim != 1 or t.shape != x.shape:
        raise ValueError(f"t and x must be 1-D arrays of equal length, got shapes {t.shape} and {x.shape}")
    for name, arr in (("t", t), ("x", x)):
        bad = ~np.isfinite(arr)
        if np.any(bad):
            raise ValueError(f"{name}[{int(np.argmax(bad))}] is {float(arr[bad][0])!r}; every sample must be finite")
    if t.size < _MIN_SAMPLES:
        raise ValueError(f"x: a decay needs at least {_MIN_SAMPLES} samples, got {t.size}")
    if np.any(np.diff(t) <= 0):
        j = int(np.argmax(np.diff(t) <= 0)) + 1
        raise ValueError(f"t must increase; t[{j}] = {float(t[j])!r} follows t[{j - 1}] = {float(t[j - 1])!r}")
    return t, x


def _rest(x, quantum):
    """(first sample of the rest, noise scale of the resting tail) of a record.

    The tail is the last 10 % (>= 5 samples) and its noise scale its standard deviation;
    the rest starts after the last sample farther from the tail's median than the tail's
    own spread plus one quantum (the whole record when it never settles).
    """
    n = x.size
    n_tail = max(5, n // 10)
    tail = x[-n_tail:]
    centre = float(np.median(tail))
    tol = float(np.max(np.abs(tail - centre))) + quantum + 1e-12 * max(1.0, float(np.max(np.abs(x))))
    outside = np.abs(x - centre) > tol
    start = int(np.nonzero(outside)[0][-1]) + 1 if outside.any() else 0
    return start, float(np.std(tail))


def _threshold(x, quantum, noise):
    """Hysteresis of the peak detector: above rounding and noise, small against the motion."""
    span = float(np.max(x) - np.min(x))
    return max(10.0 * quantum, 8.0 * noise, 0.02 * span) if span > 0 else 1.0


# ---------------------------------------------------------------------------------------
# fit_decay: the P-controlled sampled loop
# ---------------------------------------------------------------------------------------
def _loop_system(m, f_C, k_p, t_s, delay, b, k, k_d, extra):
    from .simulation import SampledOscillator

    return SampledOscillator(m, f_C, k_p, t_s, b=b, k=k, k_d=k_d, delay=delay, **extra)


def _frictionless_eigenvalue(sys):
    """The dominant complex eigenvalue of the frictionless loop (``fricsym.core.loop.loop_eigenvalues``), or None."""
    from .core.loop import loop_eigenvalues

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
    times = _refine_peak_times(t, x, idx)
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
    and robustness: module docstring.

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
    from .simulation import simulate

    t, x = _check_record(t, x)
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
    rest, noise = _rest(x, quantum)
    moving = max(rest, _MIN_SAMPLES)  # the peaks are looked for before the rest only
    m0, f_C0 = _peak_estimate(t[:moving], x[:moving], t_s=t_s, k_p=k_p, delay=delay, b=b, k=k, k_d=k_d,
                              threshold=_threshold(x, quantum, noise), extra=extra)
    n_fit = x.size if window == "all" else min(x.size, max(rest, _MIN_SAMPLES) + 3)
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
    from .simulation.continuous import DryFrictionOscillator, simulate_continuous

    t, x = _check_record(t, x)
    m = V.check_scalar("m", m, V.check_positive)
    quantum = V.check_scalar("quantum", quantum, V.check_nonnegative)
    V.check_choice("window", window, ("auto", "all"))
    span = float(np.max(x) - np.min(x))
    rest, noise = _rest(x, quantum)
    moving = max(rest, _MIN_SAMPLES)
    idx = find_peaks_hysteresis(x[:moving], _threshold(x, quantum, noise))
    if idx.size < 3:
        raise ValueError(f"x: the record shows {idx.size} confirmed reversal(s); the free decay needs at least 3")
    times = _refine_peak_times(t, x, idx)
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
