"""Boundaries and stability charts of the sampled oscillator, computed on the exact simulator.

The formulas of §3.3 (peak map), §3.2.2 (passivity) and Ch. 5 are approximations; the
functions here give the *true* answers of the exact discrete-state evolution (the
periods of ``fricsym.simulation.batch.advance_periods``, i.e. the same operations as
``fs.simulate`` and ``fs.simulate_batch``), vectorised over initial conditions and over
many gains at once. numpy only: no sympy.

Modules, one job each:

* :mod:`.escape` — the escape region |u^T z| > R, a proof that a motion never rests;
* :mod:`.stepping` — stepping runs until each is decided (STOPPED, DIVERGED, UNDECIDED);
* :mod:`.refinement` — the refinement engine: which starts stop, to rtol (:class:`StoppingSet`);
* :mod:`.interval` — the interval path for p <= 4 (``method="auto"``): k-sections of the scan's
  first change of outcome, certified by the outcomes changing once (else the full search);
* :mod:`.stopping` — one system's stopping set and its infimum x0_crit
  (:func:`stopping_set`, :func:`critical_initial_position`);
* :mod:`.sweeps` — the same for many gains at once, in units of f0
  (:func:`stopping_sets_over_f0`, :func:`critical_initial_position_over_f0`, memoised:
  :func:`critical_over_f0_cached`);
* :mod:`.search` — the one bracket search (scan, then k-sections or bisection);
* :mod:`.boundary` — :func:`stop_boundary`, the first start that does not stop within a
  horizon, for every loop variant;
* :mod:`.charts` — stability charts and basins of attraction;
* :mod:`.hunting` — the stick-slip limit cycle under integral action (:func:`hunting_cycle`).
* :mod:`.atlas` — one stability chart per (delta, d) pair, and the boundary read off a chart
  at its resolution (:func:`~.atlas.stability_atlas`, :func:`~.atlas.first_unstopped_start`);
* :mod:`.energy` — the energy the ZOH injects and friction removes in each period, §3.2
  (:func:`~.energy.energy_balance`, :func:`~.energy.path_per_period`);
* :mod:`.periodicity` — the period in samples of a settled motion (:func:`~.periodicity.period_in_samples`).
* :mod:`.tracking` — following a ramp: smooth or stick-slip (:func:`~.tracking.ramp_response`), the
  critical velocity, the stick-slip cycle, the largest safe friction compensation.
"""

from .boundary import stop_boundary
from .charts import BasinOfAttraction, StabilityChart, basin_of_attraction, stability_chart
from .escape import MAX_HORIZON, escape_radius
from .hunting import HuntingCycle, hunting_cycle
from .refinement import StoppingSet
from .stepping import DIVERGED, STOPPED, UNDECIDED
from .stopping import critical_initial_position, highest_gain_for_step, stopping_set
from .sweeps import critical_initial_position_over_f0, critical_over_f0_cached, stopping_sets_over_f0
from .tracking import (
    CriticalVelocity,
    RampResponse,
    SafeCompensation,
    StickSlipCycle,
    critical_velocity,
    largest_safe_compensation,
    ramp_response,
    stick_slip_cycle,
)

__all__ = [
    "STOPPED",
    "DIVERGED",
    "UNDECIDED",
    "MAX_HORIZON",
    "StoppingSet",
    "StabilityChart",
    "BasinOfAttraction",
    "HuntingCycle",
    "stopping_set",
    "critical_initial_position",
    "highest_gain_for_step",
    "stopping_sets_over_f0",
    "critical_initial_position_over_f0",
    "critical_over_f0_cached",
    "stop_boundary",
    "stability_chart",
    "basin_of_attraction",
    "escape_radius",
    "hunting_cycle",
    "RampResponse",
    "CriticalVelocity",
    "StickSlipCycle",
    "SafeCompensation",
    "ramp_response",
    "critical_velocity",
    "stick_slip_cycle",
    "largest_safe_compensation",
]


def __dir__() -> list[str]:
    return sorted(__all__)
