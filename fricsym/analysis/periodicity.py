"""The period, in samples, of a sampled motion that has settled on a periodic orbit.

A quantised loop without friction and with a stabilising derivative gain does not come to
rest: the mid-riser quantiser never reports 0, so a residual motion remains, and because
the loop map is the same contraction in every quantiser cell it settles on a periodic
orbit (derived here for the encoder quantisation of §2.1). :func:`period_in_samples`
finds that period from the samples. numpy only.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike

from .._validation import as_float_array, check_int, check_nonnegative, check_scalar

__all__ = ["period_in_samples"]


def period_in_samples(
    x: ArrayLike, v: ArrayLike, *, atol_x: float, atol_v: float, max_period: int | None = None
) -> int | None:
    """The smallest P >= 1 with x_{j+P} = x_j and v_{j+P} = v_j (to atol) over the samples given, or None.

    The comparison is over every j of the arrays passed, so pass the tail of a run, after
    the transient (e.g. the last 2000 samples), and tolerances that say what "the same
    state" means (absolute; e.g. 1e-9 of a quantum for x, 1e-9 quantum/t_s for v).

    Parameters
    ----------
    x, v : array_like, 1-D, one length n
        Sampled positions x_j [m] and velocities v_j [m/s].
    atol_x, atol_v : float >= 0
        Absolute tolerances [m] and [m/s].
    max_period : int, 1 <= max_period < n, optional
        Largest period tried [samples]; default n // 2, so that the motion is seen to repeat
        at least once in full.

    Returns
    -------
    int or None
        The period [samples], or None if no P <= max_period repeats the motion.
    """
    x, v = as_float_array("x", x), as_float_array("v", v)
    if x.ndim != 1 or v.shape != x.shape:
        raise ValueError(f"x and v must be 1-D arrays of one length, got shapes {x.shape} and {v.shape}")
    atol_x = check_scalar("atol_x", atol_x, check_nonnegative)
    atol_v = check_scalar("atol_v", atol_v, check_nonnegative)
    max_period = x.size // 2 if max_period is None else check_int("max_period", max_period, 1, x.size - 1)
    for period in range(1, max_period + 1):
        if np.allclose(x[period:], x[:-period], rtol=0, atol=atol_x) and np.allclose(
            v[period:], v[:-period], rtol=0, atol=atol_v
        ):
            return period
    return None
