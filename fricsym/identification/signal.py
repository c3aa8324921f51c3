"""Signal helpers of a measured decay: checks of the record, its peaks, its rest, the encoder's quantiser."""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .. import _validation as V

__all__ = [
    "MIN_SAMPLES",
    "quantise",
    "encoder_reading",
    "find_peaks_hysteresis",
    "refine_peak_times",
    "check_record",
    "rest_start",
    "peak_threshold",
]

#: a decay record needs at least this many samples
MIN_SAMPLES = 8


def quantise(x: ArrayLike, quantum: float) -> NDArray[np.float64]:
    """Mid-riser quantiser: quantum (floor(x/quantum) + 1/2), the reading of an encoder.

    Parameters
    ----------
    x : array_like
        Positions [m (rad)], finite.
    quantum : float
        Resolution [m (rad)], > 0 (2 pi/2000 for 2000 counts/rev).
    """
    from ..engines.numpy_engine import quantise_array  # the core's quantiser over arrays

    x = V.as_float_array("x", x)
    quantum = V.check_scalar("quantum", quantum, V.check_positive)
    return quantise_array(x, quantum)


def find_peaks_hysteresis(x: ArrayLike, threshold: float) -> NDArray[np.int64]:
    """Indices of the alternating extrema of ``x``, each confirmed by a retreat > threshold.

    A zig-zag detector: a running maximum (minimum) is recorded as a peak once the signal
    has fallen (risen) more than ``threshold`` below (above) it, so that quantisation steps
    and noise smaller than the threshold never count as reversals. The last, unconfirmed
    extreme (a stop) is not returned.
    """
    x = V.as_float_array("x", x)
    threshold = V.check_scalar("threshold", threshold, V.check_positive)
    peaks: list[int] = []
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


def refine_peak_times(t: NDArray[np.float64], x: NDArray[np.float64], idx: NDArray[np.int64]) -> NDArray[np.float64]:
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


def check_record(t: ArrayLike, x: ArrayLike) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """(t, x) as 1-D float arrays of equal length >= MIN_SAMPLES, finite, t increasing (ValueError naming t or x)."""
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
    if t.size < MIN_SAMPLES:
        raise ValueError(f"x: a decay needs at least {MIN_SAMPLES} samples, got {t.size}")
    if np.any(np.diff(t) <= 0):
        j = int(np.argmax(np.diff(t) <= 0)) + 1
        raise ValueError(f"t must increase; t[{j}] = {float(t[j])!r} follows t[{j - 1}] = {float(t[j - 1])!r}")
    return t, x


def rest_start(x: NDArray[np.float64], quantum: float) -> tuple[int, float]:
    """(first sample of the rest, robust noise scale of the resting tail) of a record: a first window.

    The tail is the last 10 % (>= 10 samples), its centre the median and its noise scale
    sigma 1.4826 times the median absolute deviation (robust: a few outliers do not move it).
    The rest starts after the last pair of neighbouring samples both farther from the centre
    than one quantum plus 5 sigma (a Gaussian sample does so with probability 6e-7, two
    neighbours practically never), or at 0 when the record never leaves the band. ``fit_decay``
    then moves the window to the fitted model's own stop.
    """
    n = x.size
    n_tail = max(10, n // 10)
    tail = x[-n_tail:]
    centre = float(np.median(tail))
    sigma = 1.4826 * float(np.median(np.abs(tail - centre)))
    tol = quantum + 5.0 * sigma + 1e-12 * max(1.0, float(np.max(np.abs(x))))
    outside = np.abs(x - centre) > tol
    both = outside[:-1] & outside[1:]
    start = int(np.nonzero(both)[0][-1]) + 2 if both.any() else 0
    return start, sigma


def peak_threshold(x: NDArray[np.float64], quantum: float, noise: float) -> float:
    """Hysteresis of the peak detector: above rounding and noise, small against the motion."""
    span = float(np.max(x) - np.min(x))
    return max(10.0 * quantum, 8.0 * noise, 0.02 * span) if span > 0 else 1.0


# ---------------------------------------------------------------------------------------


def encoder_reading(x: ArrayLike, quantum: float, noise: float, rng: np.random.Generator) -> NDArray[np.float64]:
    """What an encoder records of the angles (positions) ``x``: x plus noise, then the quantiser.

    y = quantise(x + noise n, quantum) with n standard normal draws from ``rng`` (one per
    sample, in order): a synthetic measurement for the identification examples (notebook 07).

    Parameters
    ----------
    x : array_like
        True positions [m (rad)], finite.
    quantum : float
        Resolution [m (rad)], > 0.
    noise : float
        Standard deviation of the added noise [m (rad)], >= 0.
    rng : numpy.random.Generator
        Source of the noise draws.
    """
    x = V.as_float_array("x", x)
    noise = V.check_scalar("noise", noise, V.check_nonnegative)
    if not isinstance(rng, np.random.Generator):
        raise TypeError(f"rng must be a numpy.random.Generator, got {type(rng).__name__}")
    return quantise(x + noise * rng.standard_normal(np.shape(x)), quantum)
