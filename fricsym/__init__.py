"""fricsym — friction effects in digitally controlled machines.

The derivations of Cs. Budai, *Friction Effects in Mechanical System Dynamics and
Control* (PhD thesis, BME 2017), derived with sympy, turned into vectorised numeric
functions, and checked against an exact sampled-data simulator.

Layers, from the ground up (each imports only those below it; ``[tool.importlinter]`` in
``pyproject.toml`` is the contract and ``tests/test_layers.py`` checks it):

* ``fricsym._validation`` — the shared input checks (imports nothing of fricsym);
* ``fricsym.derive`` — pure sympy, one module per thesis section; ``fricsym._numeric`` — the
  numeric formula objects; ``fricsym._lambdify`` — the one lambdify layer (the generator);
* ``fricsym.formulas`` — the numeric functions generated from the derivations, the ``method=``
  dispatchers and the phase-resolved recursions;
* ``fricsym.core`` — the sampled loop written once (one period, the jumps, the frictionless loop);
* ``fricsym.engines`` — numpy and numba engines that run the core over many runs;
* ``fricsym.results``, ``fricsym.friction``, ``fricsym.interop`` — the result vocabulary, the
  friction laws of Ch. 1, python-control;
* ``fricsym.simulation`` — the system object, the exact simulators, the reference integrators;
* ``fricsym.parallel``, ``fricsym.parameters`` — sweeps on cores and Dask; the thesis' tables;
* ``fricsym.analysis`` — boundaries, stopping sets and charts computed on the simulators;
* ``fricsym.design``, ``fricsym.identification``, ``fricsym.peers`` — answers in physical units,
  fits from measured decays, the MuJoCo cross-check;
* ``fricsym.notebook``, ``fricsym.plotting``, ``fricsym.book``, ``fricsym.reproduce`` and the CLI.

The simulator entry points and every submodule load on first attribute access, so
``import fricsym`` stays cheap and loads no sympy, and ``import fricsym.formulas`` loads no
simulator. The names are written out below so that tools (jedi, IDEs) list them.
"""

import typing as _typing

if _typing.TYPE_CHECKING:  # static tools see the submodules; at run time they load on first access
    from . import (
        analysis,
        core,
        derive,
        design,
        engines,
        formulas,
        friction,
        identification,
        notebook,
        parameters,
        peers,
        plotting,
        results,
        simulation,
    )
    from .results import NOT_REACHED, BatchResult, Trajectory
    from .simulation import DIVERGENCE_FACTOR, Ramp, SampledOscillator, simulate, simulate_batch

from importlib import metadata as _metadata

try:  # pyproject.toml's `version` is the one source; an install (editable or wheel) records it
    __version__ = _metadata.version(__name__)
except _metadata.PackageNotFoundError:  # a source tree put on sys.path without ever being installed
    __version__ = "0+unknown"

_SUBMODULES = (
    "analysis",
    "core",
    "derive",
    "design",
    "engines",
    "formulas",
    "friction",
    "identification",
    "notebook",
    "parameters",
    "peers",
    "plotting",
    "results",
    "simulation",
)

#: name -> the submodule it comes from
_ENTRY_POINTS = {
    "NOT_REACHED": "results",
    "BatchResult": "results",
    "Trajectory": "results",
    "DIVERGENCE_FACTOR": "simulation",
    "SampledOscillator": "simulation",
    "simulate": "simulation",
    "simulate_batch": "simulation",
    "Ramp": "simulation",
}

__all__ = sorted({*_SUBMODULES, *_ENTRY_POINTS}) + ["__version__"]


def __getattr__(name: str) -> object:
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


def __dir__() -> list[str]:
    return __all__
