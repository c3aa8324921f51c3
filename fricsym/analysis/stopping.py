"""The stopping set of one system and its infimum, the true critical initial position x0_crit.

:func:`stopping_set` returns the starts x0 (v0 fixed) whose motion comes to rest, as
intervals with every start evaluated; :func:`critical_initial_position` returns its
infimum only. Both run the refinement engine of :mod:`.refinement` (method, accuracy and
limits in its docstring) on one system; :mod:`.sweeps` does the same for many gains at once.

numpy only: no sympy, no formulas.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
from numpy.typing import ArrayLike

from .. import _validation as V
from ..simulation.batch import ENGINES
from ..simulation.system import SampledOscillator
from .escape import check_system
from .interval import METHODS
from .refinement import SCAN_POINTS, SearchGroups, StoppingSet, stopping_sets, summarise, warn_if_horizon_short

__all__ = ["stopping_set", "critical_initial_position", "stopping_sets_over_gains", "highest_gain_for_step"]


def _search_one(
    sys: SampledOscillator,
    v0: float,
    *,
    x_max: float | None,
    rtol: float,
    x_min: float | None,
    n_samples: int | None,
    n_scan: int,
    engine: str,
    jumps: bool,
    method: str,
    name: str,
) -> StoppingSet:
    """The checked arguments of :func:`stopping_set`, searched by the engine (one group)."""
    check_system(sys)
    v0 = V.check_scalar("v0", v0)
    rtol = V.check_rtol(rtol)
    horizon = None if n_samples is None else V.check_int("n_samples", n_samples, low=1)
    n_scan = V.check_int("n_scan", n_scan, low=4)
    V.check_choice("engine", engine, ENGINES)
    jumps = V.check_bool("jumps", jumps)
    V.check_choice("method", method, METHODS)
    stick_band = sys.f_C / (sys.k_p + sys.k)
    from_rest_in_band = x_min is None and v0 == 0.0  # every start in [0, stick_band] stays at rest
    x_min = stick_band if x_min is None else V.check_scalar("x_min", x_min)
    if x_max is not None:
        x_max = V.check_scalar("x_max", x_max)
        if not x_max > x_min:
            raise ValueError(f"x_max must be > x_min = {x_min!r}, got {x_max!r}")
    groups = SearchGroups(sys, np.array([sys.k_p]), np.array([sys.k_d]), v0, horizon, engine, jumps)
    state, lo, hi = stopping_sets(groups, x_min, x_max, rtol=rtol, n_scan=n_scan, method=method)
    result = summarise(groups, 0, state[0], lo[0], hi[0], rtol, 1.0)
    warn_if_horizon_short(groups, [result], name, stacklevel=4)
    if from_rest_in_band and result.intervals.size and result.intervals[0, 0] == x_min:
        # the search starts at the band's edge; the starts below it rest at once: report them
        intervals = result.intervals.copy()
        intervals[0, 0] = 0.0
        result = dataclasses.replace(result, intervals=intervals)
    return result


def stopping_set(
    sys: SampledOscillator,
    v0: float = 0.0,
    *,
    x_max: float | None = None,
    rtol: float = 1e-6,
    x_min: float | None = None,
    n_samples: int | None = None,
    n_scan: int = SCAN_POINTS,
    engine: str = "auto",
    jumps: bool = True,
    method: str = "auto",
) -> StoppingSet:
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
        Bottom of the searched range [m]; default f_C/(k_p + k), the edge of the stick band at
        rest (f0 for k = 0). For v0 = 0 every smaller x0 stays at rest, so with the default the
        first stopping interval is reported from 0 (the stick band included).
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
    method : {"auto", "full"}, optional
        "auto" (default): for p = k_p t_s^2/m <= 4 the interval path of
        :mod:`fricsym.analysis.interval` (the scan, then k-sections of its first change of
        outcome, certified by the outcomes changing once; the full search where they do
        not), which gives x0_crit within rtol of the full search's at the cost of a few
        k-sections; the full search above p = 4. "full": the full search everywhere.

    Returns
    -------
    StoppingSet
        ``.critical`` [m], ``.intervals`` (n, 2) [m], ``.is_interval``, and every start
        evaluated with its outcome (``.x0``, ``.outcome``, ``.decided_at``).

    Raises
    ------
    ValueError
        Naming the argument: sys not a SampledOscillator or f_C = 0, non-finite v0, rtol
        outside [1e-12, 0.1), n_samples < 1, n_scan < 4, x_max <= x_min, method not
        "auto" or "full".
    TypeError
        jumps not True or False.

    Warns
    -----
    RuntimeWarning
        When runs reached a horizon shorter than the growth |lambda| needs to decide runs
        near the boundary: those count as not at rest, so the result may be too low.
    """
    return _search_one(
        sys,
        v0,
        x_max=x_max,
        rtol=rtol,
        x_min=x_min,
        n_samples=n_samples,
        n_scan=n_scan,
        engine=engine,
        jumps=jumps,
        method=method,
        name="stopping_set",
    )


def critical_initial_position(
    sys: SampledOscillator,
    v0: float = 0.0,
    *,
    x_max: float | None = None,
    rtol: float = 1e-6,
    x_min: float | None = None,
    n_samples: int | None = None,
    n_scan: int = SCAN_POINTS,
    engine: str = "auto",
    jumps: bool = True,
    method: str = "auto",
) -> float:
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
    return float(
        _search_one(
            sys,
            v0,
            x_max=x_max,
            rtol=rtol,
            x_min=x_min,
            n_samples=n_samples,
            n_scan=n_scan,
            engine=engine,
            jumps=jumps,
            method=method,
            name="critical_initial_position",
        ).critical
    )


def stopping_sets_over_gains(
    sys: SampledOscillator,
    k_p: ArrayLike,
    k_d: ArrayLike,
    *,
    rtol: float = 1e-6,
    method: str = "auto",
    engine: str = "auto",
    jumps: bool = True,
) -> list[StoppingSet]:
    """``stopping_set(sys.with_(k_p=k_p[i], k_d=k_d[i]))`` for every i, v0 = 0, in one search.

    The gains of one system (``fs.design``'s sweep) are groups of one search, so every batch
    of runs serves all of them: the same starts and decisions as one search per gain
    (default x_min, x_max and horizon of :func:`stopping_set`), in a few compiled calls.

    Parameters
    ----------
    sys : SampledOscillator
        The fixed parameters (m, f_C, t_s, b, k, delay), as for :func:`stopping_set`.
    k_p, k_d : array_like, 1-D
        Proportional gains [N/m], > 0, and derivative gains [N s/m], >= 0, one per entry.
    rtol, method, engine, jumps
        As in :func:`stopping_set`.

    Returns
    -------
    list of StoppingSet
        One per gain, positions in metres.
    """
    check_system(sys)
    k_p = np.atleast_1d(V.check_positive("k_p", k_p)).astype(float)
    k_d = np.atleast_1d(V.check_nonnegative("k_d", k_d)).astype(float)
    if k_p.ndim != 1 or k_p.shape != k_d.shape:
        raise ValueError(f"k_p and k_d must be 1-D arrays of one length, got shapes {k_p.shape} and {k_d.shape}")
    rtol = V.check_rtol(rtol)
    V.check_choice("method", method, METHODS)
    V.check_choice("engine", engine, ENGINES)
    jumps = V.check_bool("jumps", jumps)
    groups = SearchGroups(sys, k_p, k_d, 0.0, None, engine, jumps)
    state, lo, hi = stopping_sets(groups, sys.f_C / (k_p + sys.k), None, rtol=rtol, n_scan=SCAN_POINTS, method=method)
    sets = [summarise(groups, i, st, lo[i], hi[i], rtol, 1.0) for i, st in enumerate(state)]
    warn_if_horizon_short(groups, sets, "stopping_sets_over_gains", stacklevel=3)
    return sets


def highest_gain_for_step(
    sys: SampledOscillator, step: float, k_p_min: float, k_p_max: float, *, xtol: float = 1e-6
) -> float:
    """The largest k_p in [k_p_min, k_p_max] whose critical initial position is still >= ``step`` [N/m].

    The critical initial position (:func:`critical_initial_position`, the exact boundary
    search) falls with the gain (like k_p^(-3/2) for the plain loop, thesis §3.3), so the root
    of x0_crit(k_p) = step is found by ``scipy.optimize.brentq`` on log k_p, to ``xtol`` in
    log k_p; the other parameters are those of ``sys``.

    Parameters
    ----------
    sys : SampledOscillator
        The loop (its k_p is replaced).
    step : float
        Required step [m (rad)], > 0.
    k_p_min, k_p_max : float
        Bracket of the gain [N/m (N m/rad)], 0 < k_p_min < k_p_max; x0_crit - step must change
        sign over it.
    xtol : float
        Tolerance of the root in log k_p, > 0.
    """
    from scipy.optimize import brentq  # lazily: importing fricsym loads no scipy

    check_system(sys)
    step = V.check_scalar("step", step, V.check_positive)
    k_p_min = V.check_scalar("k_p_min", k_p_min, V.check_positive)
    k_p_max = V.check_scalar("k_p_max", k_p_max, V.check_positive)
    if not k_p_min < k_p_max:
        raise ValueError(f"k_p_min must be below k_p_max, got {k_p_min!r} >= {k_p_max!r}")
    xtol = V.check_scalar("xtol", xtol, V.check_positive)

    def excess(log_k_p: float) -> float:
        return critical_initial_position(sys.with_(k_p=math.exp(log_k_p))) - step

    return math.exp(brentq(excess, math.log(k_p_min), math.log(k_p_max), xtol=xtol))
