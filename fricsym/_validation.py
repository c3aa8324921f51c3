"""Argument checks shared by every public entry point.

Each check raises ``ValueError`` that names the argument and its valid range, so a
user never gets a silent NaN or a plausible wrong number. No sympy here.
"""
from __future__ import annotations

import math
from numbers import Real

import numpy as np

__all__ = [
    "as_float_array",
    "check_finite",
    "check_positive",
    "check_nonnegative",
    "check_open_interval",
    "check_choice",
    "check_int",
]


def as_float_array(name: str, value) -> np.ndarray:
    """Return ``value`` as a float array; reject non-numeric and non-finite entries."""
    try:
        arr = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be a real number or an array of real numbers, got {value!r}") from None
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"{name} must be finite (no NaN or inf), got {_show(arr, ~np.isfinite(arr))}")
    return arr


def check_finite(name: str, value):
    """Finite real number or array; returns a float (scalar) or float array."""
    arr = as_float_array(name, value)
    return _unwrap(arr)


def check_positive(name: str, value):
    """Finite and > 0."""
    arr = as_float_array(name, value)
    bad = arr <= 0
    if np.any(bad):
        raise ValueError(f"{name} must be > 0 (valid range: 0 < {name} < inf), got {_show(arr, bad)}")
    return _unwrap(arr)


def check_nonnegative(name: str, value):
    """Finite and >= 0."""
    arr = as_float_array(name, value)
    bad = arr < 0
    if np.any(bad):
        raise ValueError(f"{name} must be >= 0 (valid range: 0 <= {name} < inf), got {_show(arr, bad)}")
    return _unwrap(arr)


def check_open_interval(name: str, value, low: float, high: float):
    """Finite and strictly inside (low, high)."""
    arr = as_float_array(name, value)
    bad = (arr <= low) | (arr >= high)
    if np.any(bad):
        raise ValueError(f"{name} must lie in the open interval ({low:g}, {high:g}), got {_show(arr, bad)}")
    return _unwrap(arr)


def check_closed_interval(name: str, value, low: float, high: float):
    """Finite and inside [low, high] (both ends included)."""
    arr = as_float_array(name, value)
    bad = (arr < low) | (arr > high)
    if np.any(bad):
        raise ValueError(f"{name} must lie in the closed interval [{low:g}, {high:g}], got {_show(arr, bad)}")
    return _unwrap(arr)


def check_choice(name: str, value, choices):
    """``value`` must be one of ``choices``."""
    if value not in choices:
        listed = ", ".join(repr(c) for c in choices)
        raise ValueError(f"{name} must be one of {{{listed}}}, got {value!r}")
    return value


def check_int(name: str, value, low: int | None = None, high: int | None = None) -> int:
    """An integer (bools rejected) inside [low, high]."""
    if isinstance(value, (bool, np.bool_)):  # True is an int to Python, not a count to a user
        raise ValueError(f"{name} must be an integer, got {value!r}")
    if not isinstance(value, (int, np.integer)):
        if isinstance(value, Real) and math.isfinite(float(value)) and float(value).is_integer():
            value = int(value)
        else:
            raise ValueError(f"{name} must be an integer, got {value!r}")
    value = int(value)
    if (low is not None and value < low) or (high is not None and value > high):
        lo = "-inf" if low is None else str(low)
        hi = "inf" if high is None else str(high)
        raise ValueError(f"{name} must be an integer in [{lo}, {hi}], got {value}")
    return value


def _unwrap(arr: np.ndarray):
    return float(arr) if arr.ndim == 0 else arr


def _show(arr: np.ndarray, bad: np.ndarray) -> str:
    if arr.ndim == 0:
        return repr(float(arr))
    return f"{arr[bad].flat[0]!r} in an array of shape {arr.shape}"
