"""fricsym — friction effects in digitally controlled machines.

The derivations of Cs. Budai, *Friction Effects in Mechanical System Dynamics and
Control* (PhD thesis, BME 2017), derived with sympy, turned into vectorised numeric
functions, and checked against an exact sampled-data simulator.

Stages, one place each:

* ``fricsym.derive``     — pure sympy, one module per thesis chapter/section;
* ``fricsym.formulas``   — the numeric functions generated from them (one lambdify layer);
* ``fricsym.simulation`` — exact event-driven simulators and reference integrators (no sympy);
* ``fricsym.analysis``   — boundaries and stability charts computed on the simulators;
* ``fricsym.plotting``   — the thesis' figures;
* ``fricsym.parameters`` — the thesis' parameter sets, with units.

Nothing is derived at import: every submodule loads on first attribute access, and each
derivation is cached on first use.
"""
from __future__ import annotations

import importlib

__version__ = "0.1.0"

_SUBMODULES = {
    "analysis", "derive", "design", "formulas", "friction", "identification", "notebook", "parameters",
    "plotting", "simulation",
}
_FROM_SIMULATE = {"SampledOscillator", "simulate", "simulate_batch", "Trajectory", "BatchResult"}

__all__ = sorted(_SUBMODULES | _FROM_SIMULATE) + ["__version__"]


def __getattr__(name: str):
    if name in _SUBMODULES:
        module = importlib.import_module(f"{__name__}.{name}")
        globals()[name] = module
        return module
    if name in _FROM_SIMULATE:
        value = getattr(importlib.import_module(f"{__name__}.simulation"), name)
        globals()[name] = value
        return value
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def __dir__():
    return __all__
