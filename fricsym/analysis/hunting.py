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
from typing import TYPE_CHECKING, cast

import numpy as np

from .. import _validation as V

if TYPE_CHECKING:
    from ..results import Trajectory
    from ..simulation import SampledOscillator

__all__ = [
    "HuntingCycle",
    "hunting_cycle",
    "QuasiStaticCycle",
    "quasi_static_cycle",
    "QUASI_STATIC_MAX_RATIO",
    "HUNTING",
    "SETTLING",
    "STOPPED_RUN",
    "DIVERGED_RUN",
    "TOO_SHORT",
    "QUASI_STATIC",
]

HUNTING, SETTLING, STOPPED_RUN, DIVERGED_RUN, TOO_SHORT = "hunting", "settling", "stopped", "diverged", "too_short"
QUASI_STATIC = "quasi_static"  # the cycle of a slow wind-up, decided from one slip (quasi_static_cycle)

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


def _no_hunting(state: str) -> HuntingCycle:
    return HuntingCycle(False, math.inf, 0.0, 0.0, 0.0, 0, 0.0, state)


def hunting_cycle(run: Trajectory, *, window: float = 0.5, min_cycles: int = 10, sustain: float = 0.5) -> HuntingCycle:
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
    floor = ROUND_OFF * cast(float, sys.f_S) / (sys.k_p + sys.k)  # f_S: resolved by __post_init__
    sticks = run.reversal_sticks & (np.abs(run.reversal_positions) > floor)
    times, positions = run.reversal_times[sticks], run.reversal_positions[sticks]
    side = np.sign(positions)
    entry = np.flatnonzero(np.r_[side.size > 0, side[1:] != side[:-1]])  # stick phases on a new side (none: none)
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
    halves = np.array(
        [0.5 * float(np.ptp(run.reversal_positions[a:b])) for a, b in zip(zeros[:-1], zeros[1:], strict=False)]
    )
    amplitude = float(np.mean(halves))
    early, late = np.mean(halves[: n // 2]) if n >= 2 else amplitude, np.mean(halves[n // 2 :])
    if amplitude <= floor or late < sustain * early:
        return _no_hunting(TOO_SHORT)
    periods = np.diff(bounds)
    period = float((bounds[-1] - bounds[0]) / n)
    return HuntingCycle(
        True, period, 1.0 / period, amplitude, float(np.std(halves)), int(n), float(np.std(periods)), HUNTING
    )


#: the quasi-static cycle is used where a slip lasts at most this fraction of a wind-up
#: (its period and amplitude are then within about 1.3 times that fraction of the exact run's)
QUASI_STATIC_MAX_RATIO = 1e-3


@dataclass(frozen=True)
class QuasiStaticCycle:
    """The hunting cycle in the limit of a slow wind-up, from one exact slip (:func:`quasi_static_cycle`).

    Attributes
    ----------
    cycle : HuntingCycle
        Period, frequency and amplitude of the limit (``state`` ``"quasi_static"``,
        ``n_cycles`` 0: no cycle was run); ``hunting`` False where the slip does not
        stick (state ``"diverged"``).
    ratio : float
        epsilon = n_slip/n_windup [1]: the slip's samples over the wind-up's; the relative
        error of the period and the amplitude is about 1.3 epsilon (measured on the disk,
        p = 0.0359, d = 0.1, f_S = 1.5 f_C: -0.62 %/-0.46 % at epsilon = 4.8e-3).
    """

    cycle: HuntingCycle
    ratio: float


def quasi_static_cycle(sys: SampledOscillator, *, max_slip_samples: int = 100_000) -> QuasiStaticCycle:
    """The stick-slip cycle of a slow integral action, from one exact slip of the PD loop.

    While the body sticks at x_s the integral winds up by t_s x_s per sample; as
    p_i = k_i t_s^3/m -> 0 it breaks loose when the held force reaches f_S exactly, and
    the slip that follows is that of the loop without integral action about a shifted
    target (the integral's force is constant to O(p_i) during the slip; translation
    invariant: k = 0 and no quantiser). So the cycle is decided by one exact slip
    (``fs.simulate`` of the PD loop with stiction, from x' = f_S/k_p (1 + 1e-9) at rest to
    its first stick x'_1):

    * the sticks lie at +-A, A = (x'_0 - x'_1)/2 (a symmetric cycle);
    * a wind-up takes n_w = 2 |f_S - k_p A|/(k_i t_s A) samples (the integral's force
      changes by k_i t_s A per sample, from breaking loose on one side to the other);
    * period T = 2 (n_w + n_slip) t_s; amplitude: the largest |x| of the cycle's velocity
      zeros (A, or a deeper first swing of the slip).

    With Coulomb friction (f_S = f_C) and no compensation the cycle has no force excess to swing
    on (a* = 0 in ``fs.formulas.hunting_amplitude_quasi_static``): each break-away moves the
    body by round-off and it creeps to the target as the integral winds up, x ~ exp(-k_i t/k_p),
    so the verdict is ``"settling"`` with epsilon = k_i t_s/k_p (the creep's rate per sample);
    the exact runs of the disk (d = 0.1) settle at 1e-3 and 0.05 p_i,max alike
    (tests/test_design_hunting.py). With compensation the excess is f_S - f_C + f_hat_C > 0.

    Valid for epsilon = n_slip/n_w -> 0 (error about 1.3 epsilon, :class:`QuasiStaticCycle`),
    plain loop without delay or latency, k = 0, quantum = 0, f_S >= f_C, k_i > 0. Derived
    here (the sampled counterpart of ``fs.formulas.hunting_period_quasi_static``, whose
    continuous-time slip is 5-7 % off on the disk at 100 Hz).

    Parameters
    ----------
    sys : SampledOscillator
        With k_i > 0 and f_S >= f_C, k = 0, quantum = 0, delay = 0, latency = 0; its friction
        compensation and velocity estimate act in the slip (the compensated cycle is measured in
        notebook 10, C4: within 2.65 % of the exact amplitude, 10.8 % of the period on the disk
        at exact compensation, p_i = 0.1 p_i,max).
    max_slip_samples : int, optional
        Horizon of the slip run [samples], >= 1.

    Returns
    -------
    QuasiStaticCycle
    """
    from ..simulation import SampledOscillator, simulate

    if not isinstance(sys, SampledOscillator):
        raise ValueError(f"sys must be a SampledOscillator, got {type(sys).__name__}")
    f_S = cast(float, sys.f_S)  # __post_init__ resolves the default None to f_C
    if not (
        sys.k_i > 0.0
        and f_S >= sys.f_C
        and sys.k == 0.0
        and sys.quantum == 0.0
        and sys.delay == 0
        and sys.latency == 0.0
    ):
        raise ValueError(
            f"quasi_static_cycle needs k_i > 0, f_S >= f_C, k = 0, quantum = 0, delay = 0 and latency = 0, got {sys!r}"
        )
    max_slip_samples = V.check_int("max_slip_samples", max_slip_samples, 1)
    if f_S - sys.f_C + sys.compensation == 0.0:  # Coulomb friction, no compensation: nothing to swing on
        return QuasiStaticCycle(_no_hunting(SETTLING), sys.k_i * sys.t_s / sys.k_p)
    slip_loop = sys.with_(k_i=0.0)  # the PD loop of the slip: all but the integral (compensation included)
    start = f_S / sys.k_p * (1.0 + 1e-9)  # just past the break-away force (the stick test's 1e-12 tolerance)
    slip = simulate(slip_loop, start, 0.0, n_samples=max_slip_samples)
    if not slip.stopped:
        return QuasiStaticCycle(_no_hunting(DIVERGED_RUN), math.inf)
    end = float(slip.x[-1])
    half_span = 0.5 * (start - end)
    centre = half_span - start  # the shifted target of the slip from +A
    extremes = np.abs(slip.reversal_positions + centre)
    amplitude = max(half_span, float(np.max(extremes, initial=0.0)))
    n_slip = float(slip.stop_index)
    n_windup = 2.0 * abs(f_S - sys.k_p * half_span) / (sys.k_i * sys.t_s * half_span)
    period = 2.0 * (n_windup + n_slip) * sys.t_s
    cycle = HuntingCycle(True, period, 1.0 / period, amplitude, 0.0, 0, 0.0, QUASI_STATIC)
    return QuasiStaticCycle(cycle, n_slip / n_windup)
