"""Simulators of the sampled-data oscillator with Coulomb friction (no sympy here).

* ``SampledOscillator`` — the validated parameter object, and ``Ramp`` — the reference
  r(t) = start + velocity t of a tracking loop (``system``);
* ``simulate`` / ``Trajectory`` — the exact event-driven piecewise-analytical simulator,
  the project's ground truth (``exact``);
* ``simulate_batch`` / ``BatchResult`` — the same, vectorised over many initial
  conditions (``batch``);
* ``simulate_reference``, ``simulate_rk4``, ``simulate_smooth`` — independent reference
  integrators: a ``solve_ivp`` mode machine, the naive fixed-step RK4 of the thesis'
  Matlab runs, and the tanh-smoothed model (``reference``, loads scipy.integrate on
  first use);
* ``simulate_friction_loop`` / ``FrictionLoopResult`` — the same loop with any friction law
  of :mod:`fricsym.friction` (Stribeck, Karnopp, LuGre, …), event-driven (``friction_loop``);
* ``simulate_continuous`` / ``ContinuousTrajectory`` — the continuous oscillator with dry
  friction of Ch. 4 (``DryFrictionOscillator``), exact arc by arc (``continuous``).

Every simulator is called as ``simulate_*(sys, x0, v0=0.0, *, ...)``, and every single-run
result satisfies ``TrajectoryProtocol`` (``fricsym.results``).
"""

import typing as _typing

from ..core.period import DIVERGENCE_FACTOR, SNAP_RTOL, STICK_RTOL
from ..results import NOT_REACHED, BatchResult, Trajectory, TrajectoryProtocol
from .batch import advance_periods, simulate_batch
from .exact import simulate
from .system import Ramp, SampledOscillator

if _typing.TYPE_CHECKING:  # for static tools (completion); at run time these load on first access
    from .continuous import ContinuousTrajectory, DryFrictionOscillator, simulate_continuous
    from .friction_loop import FrictionLoopResult, simulate_friction_loop
    from .reference import simulate_reference, simulate_rk4, simulate_smooth

_LAZY = {
    "simulate_reference": "reference",
    "simulate_rk4": "reference",
    "simulate_smooth": "reference",
    "simulate_friction_loop": "friction_loop",
    "FrictionLoopResult": "friction_loop",
    "simulate_continuous": "continuous",
    "ContinuousTrajectory": "continuous",
    "DryFrictionOscillator": "continuous",
}

__all__ = [
    "SampledOscillator",
    "Ramp",
    "simulate",
    "simulate_batch",
    "advance_periods",
    "Trajectory",
    "BatchResult",
    "TrajectoryProtocol",
    "NOT_REACHED",
    "DIVERGENCE_FACTOR",
    "STICK_RTOL",
    "SNAP_RTOL",
    *_LAZY,
]


def __getattr__(name: str) -> object:
    if name in _LAZY:
        from importlib import import_module

        value = getattr(import_module(f"{__name__}.{_LAZY[name]}"), name)
        globals()[name] = value
        return value
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def __dir__() -> list[str]:
    return __all__
