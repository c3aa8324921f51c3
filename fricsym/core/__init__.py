"""The scalar core of the sampled-data oscillator: the period logic, written once.

``fricsym.core.period`` holds plain-Python scalar functions (floats in, floats out, no
sympy, no numpy calls, nothing of fricsym): the closed-form flow (g, g', G), the first
velocity zero, the stick test, the held force, the permanent-stop test, the per-period
step with its velocity zeros and the per-sample advance. ``simulate`` runs them as
Python; the numba engine (``fricsym.engines.numba_engine``) compiles the *same function
objects* with ``numba.njit``. Tolerances and limits (``STICK_RTOL``, ``SNAP_RTOL``,
``MAX_PIECES``, ``DIVERGENCE_FACTOR``) are defined here, once.
"""

from . import period
from .period import *  # noqa: F401,F403 (the names of period.__all__)

__all__ = ["period", *period.__all__]
