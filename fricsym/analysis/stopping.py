"""The stopping set of one system and its infimum, the true critical initial position x0_crit.

:func:`stopping_set` returns the starts x0 (v0 fixed) whose motion comes to rest, as
intervals with every start evaluated; :func:`critical_initial_position` returns its
infimum only. Both run the refinement engine of :mod:`.refinement` (method, accuracy and
limits in its docstring) on one system; :mod:`.sweeps` does the same for many gains at once.

numpy only: no sympy, no formulas.
"""
from __future__ import annotations

import numpy as np

from .. import _validation as V
from ..simulation.batch import ENGINES
from .escape import check_system
from .refinement import SCAN_POINTS, SearchGroups, StoppingSet, stopping_sets, summarise, warn_if_horizon_short

__all__ = ["stopping_set", "critical_initial_position"]


def _search_one(sys, v0, *, x_max, rtol, x_min, n_samples, n_scan, engine, jumps, name) -> StoppingSet:
    """The checked arguments of :func:`stopping_set`, searched by the engine (one group)."""
    check_system(sys)
    v0 = V.check_scalar("v0", v0)
    rtol = V.check_rtol(rtol)
    horizon = None if n_samples is None else V.check_int("n_samples", n_samples, low=1)
    n_scan = V.check_int("n_scan", n_scan, low=4)
    V.check_choice("engine", engine, ENGINES)
    jumps = V.check_bool("jumps", jumps)
    x_min = sys.f_C / (sys.k_p + sys.k) if x_min is None else V.check_scalar("x_min", x_min)
    if x_max is not None:
        x_max = V.check_scalar("x_max", x_max)
        if not x_max > x_min:
            raise ValueError(f"x_max must be > x_min = {x_min!r}, got {x_max!r}")
    groups = SearchGroups(sys, np.array([sys.k_p]), np.array([sys.k_d]), v0, horizon, engine, jumps)
    state, lo, hi = stopping_sets(groups, x_min, x_max, rtol=rtol, n_scan=n_scan)
    result = summarise(groups, 0, state[0], lo[0], hi[0], rtol, 1.0)
    warn_if_horizon_short(groups, [result], name, stacklevel=4)
    return result


def stopping_set(sys, v0=0.0, *, x_max=None, rtol=1e-6, x_min=None, n_samples=None, n_scan=SCAN_POINTS,
                 engine="auto", jumps=True) -> StoppingSet:
    """The starts x0 (with v0) whose motion comes to rest: intervals, and their infimum x0_crit.

    Computed on the exact discrete-state evolution (the simulator's steps) for any gain,
    delay, damping b, stiffness k and derivative gain k_d; the method is that of
    :mod:`fricsym.analysis.refinement` (a scan refined at every change of outcome and at
    every peak of the decision time, down to rtol). Derived here for §3.3.

    Parameters
    ----------
    sys : SampledOscillator
        The system, f_C > 0, without the loop variants (f_S = f_C, k_i = 0, no latency, no
        quantum: for those use :func:`fricsym.analysis.stop_boundary`).
    v0 : float, optional
        Initial velocity v(0) [m/s] (finite); with delay=1 the held sample is (x0, v0).
    x_max : float, optional
        Top of the range [m]; default: where every start lies in the escape region
        (:func:`escape_radius`), so that nothing above it stops.
    rtol : float, optional
        Relative resolution of the interval ends; 1e-12 <= rtol < 0.1.
    x_min : float, optional
        Bottom of the range [m]; default f_C/(k_p + k), the edge of the stick band at rest
        (f0 for k = 0): for v0 = 0 every smaller x0 stays at rest.
    n_samples : int, optional
        Horizon [samples] after which an undecided run counts as not at rest; default
        2 ln(1e12)/ln|lambda| + 64 (``fricsym.analysis.stepping``).
    n_scan : int, optional
        Number of x0 in the first scan (>= 4).
    engine : {"auto", "numpy", "numba"}, optional
        Engine of the simulator's ``advance_periods``; both give the same outcomes.
    jumps : bool, optional
        On the numba engine, skip the sliding stretches of half cycles in closed form
        (default; the plain loop without delay, ``fricsym.core.jump``); False steps every
        period. Both give the same decisions (tests/test_evolve_compiled.py).

    Returns
    -------
    StoppingSet
        ``.critical`` [m], ``.intervals`` (n, 2) [m], ``.is_interval``, and every start
        evaluated with its outcome (``.x0``, ``.outcome``, ``.decided_at``).

    Raises
    ------
    ValueError
        Naming the argument: sys not a SampledOscillator or f_C = 0, non-finite v0, rtol
        outside [1e-12, 0.1), n_samples < 1, n_scan < 4, x_max <= x_min.
    TypeError
        jumps not True or False.

    Warns
    -----
    RuntimeWarning
        When runs reached a horizon shorter than the growth |lambda| needs to decide runs
        near the boundary: those count as not at rest, so the result may be too low.
    """
    return _search_one(sys, v0, x_max=x_max, rtol=rtol, x_min=x_min, n_samples=n_samples, n_scan=n_scan,
                       engine=engine, jumps=jumps, name="stopping_set")


def critical_initial_position(sys, v0=0.0, *, x_max=None, rtol=1e-6, x_min=None, n_samples=None,
                              n_scan=SCAN_POINTS, engine="auto", jumps=True) -> float:
    """The true critical initial position [m]: the infimum of the starts x0 that do not stop.

    Equal to ``stopping_set(sys, v0, ...).critical`` (same arguments, see
    :func:`stopping_set`, which also returns the details: the intervals and every start
    evaluated). ``x_min`` if x_min itself does not come to rest; ``inf`` when no start up
    to x_max fails to come to rest, in particular when the frictionless loop does not grow
    (|lambda| <= 1, e.g. damped systems with det W_b <= 1 or a stabilising PD gain).

    Returns
    -------
    x0_crit : float
        [m].
    """
    return float(_search_one(sys, v0, x_max=x_max, rtol=rtol, x_min=x_min, n_samples=n_samples, n_scan=n_scan,
                             engine=engine, jumps=jumps, name="critical_initial_position").critical)
