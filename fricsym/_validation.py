"""Argument checks shared by every public entry point.

Each check raises ``ValueError`` that names the argument and its valid range, so a
user never gets a silent NaN or a plausible wrong number; a value that is not a number
at all (a string, bytes, None, a complex number, a bool, an arbitrary object) raises
``TypeError`` naming the argument. Strings are never taken as numbers, not even "1.2";
a complex number is never cut to its real part; True is not 1. Every input check of the
package lives here. No sympy here.
"""

from __future__ import annotations

import math
import os
from collections.abc import Callable, Collection
from numbers import Real
from typing import Any, Literal, Protocol, TypeVar, overload

import numpy as np
from numpy.typing import ArrayLike, DTypeLike, NDArray

__all__ = [
    "as_float_array",
    "as_result",
    "check_finite",
    "check_positive",
    "check_nonnegative",
    "check_open_interval",
    "check_choice",
    "check_int",
    "check_scalar",
    "check_initial",
    "check_rtol",
    "check_text",
    "check_path",
]

#: a float array, the numeric type of the package's vectorised inputs and results
FloatArray = NDArray[np.float64]
#: what a vectorised check or formula returns: a float for a scalar input, a float array otherwise
FloatOrArray = float | FloatArray
#: a complex result (an eigenvalue): a complex for a scalar input, a complex array otherwise
ComplexOrArray = complex | NDArray[np.complex128]
#: a yes/no result (a stability test): a bool for a scalar input, a bool array otherwise
BoolOrArray = bool | NDArray[np.bool_]

_T = TypeVar("_T")


class _HeldSampleSystem(Protocol):
    """What ``check_initial`` reads of a system (``fricsym.simulation.System``; no import: lowest layer)."""

    @property
    def holds_previous_sample(self) -> bool: ...
    @property
    def delay(self) -> int: ...
    @property
    def latency(self) -> float: ...


def as_float_array(name: str, value: object) -> FloatArray:
    """Return ``value`` as a float array; reject non-numbers (TypeError) and non-finite entries (ValueError)."""
    arr = _as_float(name, value)
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"{name} must be finite (no NaN or inf), got {_show(arr, ~np.isfinite(arr))}")
    return arr


def _as_float(name: str, value: object) -> FloatArray:
    """``value`` as a float array, or TypeError: strings, bytes, complex numbers, bools and
    non-numeric objects are not real numbers."""

    def not_a_number() -> TypeError:  # the message only on failure: repr of a large array costs more than the check
        return TypeError(f"{name} must be a real number or an array of real numbers, got {value!r}")

    if value is None or isinstance(value, (str, bytes, bytearray, bool, np.bool_, complex, np.complexfloating)):
        raise not_a_number()
    try:
        raw = np.asarray(value)
    except (TypeError, ValueError):  # ragged nesting
        raise not_a_number() from None
    if isinstance(value, (list, tuple)) and raw.dtype.kind == "f":  # numpy takes True in [1.0, True] as 1.0
        if any(isinstance(item, (bool, np.bool_)) for item in np.asarray(value, dtype=object).flat):
            raise not_a_number()
    # text, bytes, records, dates, complex, bool: numpy would parse text, drop the imaginary part, take True as 1
    if raw.dtype.kind in "USVMmcb":
        raise not_a_number()
    if raw.dtype.kind == "O" and any(item is None or isinstance(item, _NOT_REAL) for item in raw.flat):
        raise not_a_number()
    try:
        return np.asarray(raw, dtype=float)
    except (TypeError, ValueError):
        raise not_a_number() from None


#: Python and numpy scalars that numpy would turn into a float although they are no real number
_NOT_REAL = (str, bytes, bytearray, bool, np.bool_, complex, np.complexfloating)


@overload
def as_result(out: ArrayLike, dtype: type[float]) -> FloatOrArray: ...
@overload
def as_result(out: ArrayLike, dtype: None = None) -> Any: ...  # the scalar's kind follows out's dtype


def as_result(out: ArrayLike, dtype: DTypeLike | None = None) -> Any:
    """A computed result as the caller gets it: a 0-d array as a Python scalar of its kind
    (float, complex or bool), any other array as it is (converted to ``dtype`` if given)."""
    out = np.asarray(out, dtype=dtype)
    return out.item() if out.ndim == 0 else out


@overload
def check_finite(name: str, value: float) -> float: ...
@overload
def check_finite(name: str, value: object) -> FloatOrArray: ...


def check_finite(name: str, value: object) -> FloatOrArray:
    """Finite real number or array; returns a float (scalar) or float array."""
    arr = as_float_array(name, value)
    return as_result(arr)


@overload
def check_positive(name: str, value: float) -> float: ...
@overload
def check_positive(name: str, value: object) -> FloatOrArray: ...


def check_positive(name: str, value: object) -> FloatOrArray:
    """Finite and > 0."""
    arr = as_float_array(name, value)
    bad = arr <= 0
    if np.any(bad):
        raise ValueError(f"{name} must be > 0 (valid range: 0 < {name} < inf), got {_show(arr, bad)}")
    return as_result(arr)


@overload
def check_nonnegative(name: str, value: float) -> float: ...
@overload
def check_nonnegative(name: str, value: object) -> FloatOrArray: ...


def check_nonnegative(name: str, value: object) -> FloatOrArray:
    """Finite and >= 0."""
    arr = as_float_array(name, value)
    bad = arr < 0
    if np.any(bad):
        raise ValueError(f"{name} must be >= 0 (valid range: 0 <= {name} < inf), got {_show(arr, bad)}")
    return as_result(arr)


@overload
def check_open_interval(name: str, value: float, low: float, high: float) -> float: ...
@overload
def check_open_interval(name: str, value: object, low: float, high: float) -> FloatOrArray: ...


def check_open_interval(name: str, value: object, low: float, high: float) -> FloatOrArray:
    """Finite and strictly inside (low, high)."""
    arr = as_float_array(name, value)
    bad = (arr <= low) | (arr >= high)
    if np.any(bad):
        raise ValueError(f"{name} must lie in the open interval ({low:g}, {high:g}), got {_show(arr, bad)}")
    return as_result(arr)


@overload
def check_closed_interval(name: str, value: float, low: float, high: float) -> float: ...
@overload
def check_closed_interval(name: str, value: object, low: float, high: float) -> FloatOrArray: ...


def check_closed_interval(name: str, value: object, low: float, high: float) -> FloatOrArray:
    """Finite and inside [low, high] (both ends included)."""
    arr = as_float_array(name, value)
    bad = (arr < low) | (arr > high)
    if np.any(bad):
        raise ValueError(f"{name} must lie in the closed interval [{low:g}, {high:g}], got {_show(arr, bad)}")
    return as_result(arr)


def check_scalar(
    name: str, value: object, check: Callable[[str, Any], FloatOrArray] | None = None, *, hint: str = ""
) -> float:
    """One real number (not an array): ``check(name, value)`` (default ``check_finite``) as a float.

    The one "must be a single number" test of the package; ``hint`` is appended to the
    message (e.g. "use simulate_batch for arrays").
    """
    value = (check or check_finite)(name, value)
    if not isinstance(value, float):
        extra = f" ({hint})" if hint else ""
        raise ValueError(f"{name} must be a single real number{extra}, got an array of shape {value.shape}")
    return value


_Names = tuple[str, str, str, str]


@overload
def check_initial(
    sys: _HeldSampleSystem,
    x0: object,
    v0: object,
    x_prev: object,
    v_prev: object,
    scalar: Literal[True] = True,
    names: _Names = ...,
) -> tuple[float, float, float, float]: ...
@overload
def check_initial(
    sys: _HeldSampleSystem,
    x0: object,
    v0: object,
    x_prev: object,
    v_prev: object,
    scalar: Literal[False],
    names: _Names = ...,
) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray]: ...
@overload
def check_initial(
    sys: _HeldSampleSystem,
    x0: object,
    v0: object,
    x_prev: object,
    v_prev: object,
    scalar: bool,
    names: _Names = ...,
) -> tuple[FloatOrArray, FloatOrArray, FloatOrArray, FloatOrArray]: ...


def check_initial(
    sys: _HeldSampleSystem,
    x0: object,
    v0: object,
    x_prev: object,
    v_prev: object,
    scalar: bool = True,
    names: _Names = ("x0", "v0", "x_prev", "v_prev"),
) -> tuple[FloatOrArray, FloatOrArray, FloatOrArray, FloatOrArray]:
    """The initial state (x0 [m], v0 [m/s]) and the held sample (default: the initial state).

    Single numbers when ``scalar`` (for ``simulate``), float arrays otherwise. The held
    sample is only meaningful with ``sys.delay == 1`` or a latency; ``names`` are the caller's argument
    names, used in the messages.
    """

    def check(name: str, value: object) -> FloatOrArray:
        if scalar:
            return check_scalar(name, value, hint="use simulate_batch for arrays")
        return as_float_array(name, value)

    x_name, v_name, xp_name, vp_name = names
    x0 = check(x_name, x0)
    v0 = check(v_name, v0)
    if not sys.holds_previous_sample and (x_prev is not None or v_prev is not None):
        raise ValueError(
            f"{xp_name} and {vp_name} are the sample held before the first period and need "
            f"delay=1 or latency > 0; this system has delay={sys.delay}, latency={sys.latency}"
        )
    x_prev = x0 if x_prev is None else check(xp_name, x_prev)
    v_prev = v0 if v_prev is None else check(vp_name, v_prev)
    return x0, v0, x_prev, v_prev


def check_rtol(rtol: object, name: str = "rtol") -> float:
    """A relative tolerance of a search: one number in [1e-12, 0.1) (finer is below rounding)."""
    rtol = check_finite(name, rtol)
    if not isinstance(rtol, float) or not 1e-12 <= rtol < 0.1:
        raise ValueError(f"{name} must be a number in [1e-12, 0.1), got {rtol!r}")
    return rtol


def check_choice(name: str, value: _T, choices: Collection[_T]) -> _T:
    """``value`` must be one of ``choices``."""
    try:
        known = value in choices
    except (TypeError, ValueError):  # an array or an unhashable value: `in` compares element-wise or fails
        known = False
    if not known:
        listed = ", ".join(repr(c) for c in choices)
        raise ValueError(f"{name} must be one of {{{listed}}}, got {value!r}")
    return value


def check_text(name: str, value: object) -> str:
    """``value`` must be a string (a name, a delimiter); anything else is a TypeError naming it."""
    if not isinstance(value, str):
        raise TypeError(f"{name} must be a string, got {value!r}")
    return value


def check_path(name: str, value: object) -> str | os.PathLike[str]:
    """``value`` must name a file: a string or a path-like object (TypeError naming it otherwise)."""
    if not isinstance(value, (str, os.PathLike)):
        raise TypeError(f"{name} must be a file path (a str or a pathlib.Path), got {value!r}")
    return value


def check_bool(name: str, value: object) -> bool:
    """``value`` must be True or False (a bool or numpy bool; 0, 1 and strings are refused)."""
    if not isinstance(value, (bool, np.bool_)):
        raise TypeError(f"{name} must be True or False, got {value!r}")
    return bool(value)


def check_int(name: str, value: object, low: int | None = None, high: int | None = None) -> int:
    """An integer (bools rejected) inside [low, high]."""
    # True is an int to Python, not a count to a user
    if isinstance(value, (str, bytes, bytearray, bool, np.bool_, complex, np.complexfloating)) or value is None:
        raise TypeError(f"{name} must be an integer, got {value!r}")
    if not isinstance(value, (int, np.integer)):
        if isinstance(value, Real) and math.isfinite(float(value)) and float(value).is_integer():
            # the stubs' numbers.Real declares no __int__; every concrete Real (Fraction, numpy's floats) has one
            value = int(value)  # type: ignore[call-overload]
        else:
            raise ValueError(f"{name} must be an integer, got {value!r}")
    value = int(value)
    if (low is not None and value < low) or (high is not None and value > high):
        lo = "-inf" if low is None else str(low)
        hi = "inf" if high is None else str(high)
        raise ValueError(f"{name} must be an integer in [{lo}, {hi}], got {value}")
    return value


def _show(arr: FloatArray, bad: NDArray[np.bool_]) -> str:
    """The first offending entry, with its index, so a user finds it in a long array."""
    if arr.ndim == 0:
        return repr(float(arr))
    index = tuple(int(i) for i in np.argwhere(bad)[0])
    where = index[0] if len(index) == 1 else index
    return f"{arr[index]!r} at index {where} of an array of shape {arr.shape}"
