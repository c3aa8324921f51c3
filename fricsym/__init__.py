"""fricsym — friction effects in digitally controlled machines.

The derivations of Cs. Budai, *Friction Effects in Mechanical System Dynamics and
Control* (PhD thesis, BME 2017), derived with sympy, turned into vectorised numeric
functions, and checked against an exact sampled-data simulator.

Stages, one place each:

* ``fricsym.derive``     — pure sympy, one module per thesis chapter/section;
* ``fricsym.formulas``   — the numeric functions generated from them (one lambdify layer);
* ``fricsym.core``       — the scalar period logic of the sampled loop, written once;
* ``fricsym.engines``    — numpy and numba engines that run it over many runs;
* ``fricsym.simulation`` — exact event-driven simulators and reference integrators (no sympy);
* ``fricsym.results``    — the result containers (``Trajectory``, ``BatchResult``, ``NOT_REACHED``);
* ``fricsym.analysis``   — boundaries and stability charts computed on the simulators;
* ``fricsym.plotting``   — the thesis' figures;
* ``fricsym.parameters`` — the thesis' parameter sets, with units.

The simulator entry points are imported here (numpy only); every other submodule loads
on first attribute access, so ``import fricsym`` stays cheap and loads no sympy. The
names are written out below so that tools (jedi, IDEs) list them.
"""
from __future__ import annotations

import importlib
from typing import TYPE_CHECKING

from .results import NOT_REACHED, BatchResult, Trajectory
from .simulation import DIVERGENCE_FACTOR, SampledOscillator, simulate, simulate_batch

if TYPE_CHECKING:  # static tools see the submodules; at run time they load on first access
    from . import (analysis, core, derive, design, engines, formulas, friction, identification, notebook,
                   parameters, peers, plotting, results, simulation)

from importlib import metadata as _metadata

try:  # pyproject.toml's `version` is the one source; an install (editable or wheel) records it
    __version__ = _metadata.version(__name__)
except _metadata.PackageNotFoundError:  # a source tree put on sys.path without ever being installed
    __version__ = "0+unknown"

_SUBMODULES = ("analysis", "core", "derive", "design", "engines", "formulas", "friction", "identification",
               "notebook", "parameters", "peers", "plotting", "results", "simulation")

__all__ = sorted({*_SUBMODULES, "BatchResult", "DIVERGENCE_FACTOR", "NOT_REACHED", "SampledOscillator",
                  "Trajectory", "simulate", "simulate_batch"}) + ["__version__"]


def __getattr__(name: str):
    if name in _SUBMODULES:
        module = importlib.import_module(f"{__name__}.{name}")
        globals()[name] = module
        return module
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def __dir__():
    return __all__
