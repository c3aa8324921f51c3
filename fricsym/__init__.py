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
* ``fricsym.results``    — the result containers (``Trajectory``, ``BatchResult``, ``NOT_REACHED``,
  ``TrajectoryProtocol``: what every single-run result has);
* ``fricsym.analysis``   — boundaries and stability charts computed on the simulators;
* ``fricsym.plotting``   — the thesis' figures;
* ``fricsym.parameters`` — the thesis' parameter sets, with units.

The simulator entry points and every submodule load on first attribute access, so
``import fricsym`` stays cheap and loads no sympy, and ``import fricsym.formulas`` loads no
simulator. The names are written out below so that tools (jedi, IDEs) list them.
"""
import typing as _typing

if _typing.TYPE_CHECKING:  # static tools see the submodules; at run time they load on first access
    from . import (analysis, core, derive, design, engines, formulas, friction, identification, notebook,
                   parameters, peers, plotting, results, simulation)
    from .results import NOT_REACHED, BatchResult, Trajectory
    from .simulation import DIVERGENCE_FACTOR, Ramp, SampledOscillator, simulate, simulate_batch

from importlib import metadata as _metadata

try:  # pyproject.toml's `version` is the one source; an install (editable or wheel) records it
    __version__ = _metadata.version(__name__)
except _metadata.PackageNotFoundError:  # a source tree put on sys.path without ever being installed
    __version__ = "0+unknown"

_SUBMODULES = ("analysis", "core", "derive", "design", "engines", "formulas", "friction", "identification",
               "notebook", "parameters", "peers", "plotting", "results", "simulation")

#: name -> the submodule it comes from
_ENTRY_POINTS = {"NOT_REACHED": "results", "BatchResult": "results", "Trajectory": "results",
                 "DIVERGENCE_FACTOR": "simulation", "SampledOscillator": "simulation", "simulate": "simulation",
                 "simulate_batch": "simulation", "Ramp": "simulation"}

__all__ = sorted({*_SUBMODULES, *_ENTRY_POINTS}) + ["__version__"]


def __getattr__(name: str):
    from importlib import import_module

    if name in _SUBMODULES:
        module = import_module(f"{__name__}.{name}")
        globals()[name] = module
        return module
    if name in _ENTRY_POINTS:
        value = getattr(import_module(f"{__name__}.{_ENTRY_POINTS[name]}"), name)
        globals()[name] = value
        return value
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def __dir__():
    return __all__
