"""Boundaries and stability charts of the sampled oscillator, computed on the exact simulator.

The formulas of §3.3 (peak map), §3.2.2 (passivity) and Ch. 5 are approximations; the
functions here give the *true* answers of the exact discrete-state evolution (the
periods of ``fricsym.simulation.batch.advance_periods``, i.e. the same operations as
``fs.simulate`` and ``fs.simulate_batch``), vectorised over initial conditions and over
many gains at once. numpy only: no sympy, no formulas.

Modules, one job each:

* :mod:`.escape` — the escape region |u^T z| > R, a proof that a motion never rests;
* :mod:`.stepping` — stepping runs until each is decided (STOPPED, DIVERGED, UNDECIDED);
* :mod:`.stopping` — the set of starts that stop, its infimum x0_crit
  (:func:`stopping_set`, :func:`critical_initial_position`);
* :mod:`.charts` — stability charts and basins of attraction;
* :mod:`.hunting` — the stick-slip limit cycle under integral action (:func:`hunting_cycle`).
"""
from __future__ import annotations

from .charts import BasinOfAttraction, StabilityChart, basin_of_attraction, stability_chart
from .escape import MAX_HORIZON, escape_radius
from .hunting import HuntingCycle, hunting_cycle
from .stepping import DIVERGED, STOPPED, UNDECIDED
from .stopping import (
    BoundarySearch,
    StoppingSet,
    critical_initial_position,
    critical_initial_position_many,
    critical_initial_position_over_f0,
    critical_over_f0_cached,
    stop_boundary,
    stopping_set,
)

__all__ = [
    "STOPPED", "DIVERGED", "UNDECIDED", "MAX_HORIZON",
    "StoppingSet", "BoundarySearch", "StabilityChart", "BasinOfAttraction",
    "stopping_set", "critical_initial_position", "critical_initial_position_over_f0",
    "critical_initial_position_many", "critical_over_f0_cached", "stability_chart", "basin_of_attraction", "escape_radius",
    "stop_boundary", "HuntingCycle", "hunting_cycle",
]
