"""Hunting: the stick-slip limit cycle of a sampled loop with integral action and stiction.

With integral action (k_i > 0) the body cannot rest off the target: while it sticks at
x != 0 the integral I_j = t_s sum y_i winds up until the held force breaks it away. With
static friction above the sliding level (f_S > f_C) the break-away overshoots to a stick on
the other side, and the loop *hunts*: stick, wind-up, slip, stick on the other side, for
ever (Olsson & Astrom 2001; shown for the sampled loop in notebook 06). With Coulomb
friction (f_S = f_C) the stick positions shrink geometrically instead and the loop settles.

:func:`hunting_cycle` measures the cycle on one exact run (``fs.simulate``), from its
velocity zeros (``reversal_times``, ``reversal_positions``, ``reversal_sticks``: the exact
instants and positions, not the samples):

* the **steady state** is the second half of the run, t >= t_end/2 (``window``);
* a **side entry** is a stick phase on the other side of x = 0 than the stick phase before
  it (several stick phases on one side count once);
* **period** T [s]: the time from the first side entry in the window to the last one of
  the same side, divided by the number n of whole cycles between them (two side entries
  per cycle); **frequency** 1/T [Hz];
* **amplitude** [m (rad)]: the mean over those n cycles of each cycle's half peak-to-peak
  of x(t), (max - min)/2 of the velocity zeros in it (every extremum of x(t) is a velocity
  zero, so these are the exact extremes, not the samples'). The sampled cycle need not be
  exactly periodic (the stick positions scatter by a few per cent): the mean over cycles
  converges with the run's length, the largest excursion would not.

The run hunts when it neither stopped nor diverged, has at least ``min_cycles`` whole
cycles in the window, the mean half peak-to-peak of the later half of them is at least
``sustain`` times that of the earlier half (a sustained, not a decaying, oscillation), and
the amplitude is above the round-off of x (1e-9 f_S/k_p). Otherwise, with the result
vocabulary's "never happened": ``hunting`` False, ``period`` = ``math.inf``,
``frequency`` = 0.0, ``amplitude`` = 0.0, ``n_cycles`` = 0, and ``state`` says why.

numpy only.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .. import _validation as V

__all__ = ["HuntingCycle", "hunting_cycle", "HUNTING", "SETTLING", "STOPPED_RUN", "DIVERGED_RUN", "TOO_SHORT"]

HUNTING, SETTLING, STOPPED_RUN, DIVERGED_RUN, TOO_SHORT = "hunting", "settling", "stopped", "diverged", "too_short"

#: stick positions below this fraction of f_S/k_p are round-off of x, not a cycle
ROUND_OFF = 1e-9
#: a run settles when each of its last two side changes is below this fraction of the one before
#: (Coulomb friction under sampled PID: every stick below half the previous one, notebook 06)
DECAY_RATIO = 0.5


@dataclass(frozen=True)
class HuntingCycle:
    """The hunting limit cycle of one run (module docstring for the definitions).

    Attributes
    ----------
    hunting : bool
        A sustained stick-slip cycle around the target was measured.
    period : float
        Mean period T [s] of the cycle in the window; ``math.inf`` without hunting.
    frequency : float
        1/T [Hz]; 0.0 without hunting.
    amplitude : float
        Mean half peak-to-peak of x(t) per cycle [m (rad)]; 0.0 without hunting.
    amplitude_spread : float
        Standard deviation of the single cycles' half peak-to-peak [m (rad)]; 0.0 without hunting.
    n_cycles : int
        Whole cycles measured (0 without hunting).
    period_spread : float
        Standard deviation of the single cycles' periods [s] (the sampled cycle need not
        be exactly periodic); 0.0 without hunting.
    state : str
        ``"hunting"``; or why not: ``"stopped"`` (the run rests for good), ``"diverged"``,
        ``"settling"`` (the stick positions shrink: each of the last two side changes below
        half the previous, or at round-off), ``"too_short"`` (fewer than ``min_cycles``
        cycles in the window, or not sustained: a longer run may decide).
    """

    hunting: bool
    period: float
    frequency: float
    amplitude: float
    amplitude_spread: float
    n_cycles: int
    period_spread: float
    state: str


def _no_hunting(state):
    return HuntingCycle(False, math.inf, 0.0, 0.0, 0.0, 0, 0.0, state)


def hunting_cycle(run, *, window=0.5, min_cycles=10, sustain=0.5):
    """Period, frequency and amplitude of the hunting cycle of an exact run (module docstring).

    Parameters
    ----------
    run : Trajectory
        A run of ``fs.simulate`` (its velocity zeros are used); any system, any units.
    window : float, optional
        Fraction of the run, at its end, taken as the steady state, 1e-12 <= window <= 1.
    min_cycles : int, optional
        Whole cycles the window must hold, >= 1.
    sustain : float, optional
        Least ratio of the later half's to the earlier half's half peak-to-peak, 1e-12 <= sustain <= 1.

    Returns
    -------
    HuntingCycle
    """
    from ..results import Trajectory

    if not isinstance(run, Trajectory):
        raise ValueError(f"run must be a Trajectory of fs.simulate, got {type(run).__name__}")
    window = V.check_scalar("window", window, lambda n, v: V.check_closed_interval(n, v, 1e-12, 1.0))
    min_cycles = V.check_int("min_cycles", min_cycles, 1)
    sustain = V.check_scalar("sustain", sustain, lambda n, v: V.check_closed_interval(n, v, 1e-12, 1.0))
    if run.stopped:
        return _no_hunting(STOPPED_RUN)
    if run.diverged:
        return _no_hunting(DIVERGED_RUN)
    sys = run.system
    floor = ROUND_OFF * sys.f_S / (sys.k_p + sys.k)
    sticks = run.reversal_sticks & (np.abs(run.reversal_positions) > floor)
    times, positions = run.reversal_times[sticks], run.reversal_positions[sticks]
    side = np.sign(positions)
    entry = np.flatnonzero(np.r_[True, side[1:] != side[:-1]])  # stick phases on a new side
    if entry.size >= 3:
        last = np.abs(positions[entry[-3:]])
        if np.all(last[1:] < DECAY_RATIO * last[:-1]):
            return _no_hunting(SETTLING)
    stuck_near_zero = run.reversal_sticks.any() and abs(run.reversal_positions[run.reversal_sticks][-1]) <= floor
    start = (1.0 - window) * run.t_end
    entry = entry[times[entry] >= start]
    n = (entry.size - 1) // 2
    if n < min_cycles:
        return _no_hunting(SETTLING if stuck_near_zero else TOO_SHORT)
    t_entry = times[entry[: 2 * n + 1]]
    bounds = t_entry[::2]  # n + 1 instants: the cycles lie between neighbours
    zeros = np.searchsorted(run.reversal_times, bounds)
    # each cycle's velocity zeros from its first side entry up to (not including) the next
    # cycle's: one stick phase on either side, so one maximum and one minimum per cycle
    halves = np.array([0.5 * float(np.ptp(run.reversal_positions[a:b])) for a, b in zip(zeros[:-1], zeros[1:])])
    amplitude = float(np.mean(halves))
    early, late = np.mean(halves[: n // 2]) if n >= 2 else amplitude, np.mean(halves[n // 2:])
    if amplitude <= floor or late < sustain * early:
        return _no_hunting(TOO_SHORT)
    periods = np.diff(bounds)
    period = float((bounds[-1] - bounds[0]) / n)
    return HuntingCycle(True, period, 1.0 / period, amplitude, float(np.std(halves)), int(n), float(np.std(periods)),
                        HUNTING)
