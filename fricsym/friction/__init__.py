"""Friction laws of the thesis' Chapter 1 survey, as vectorised, validated frozen dataclasses.

Sign convention: ``F`` is the friction force *opposing* the motion, so a body of mass m
driven by an applied force f_a obeys ``m dv/dt = f_a - F``. Units: forces in N (or N m
for a rotating axis, then velocities in rad/s), velocities in m/s (rad/s), bristle
states z in m (rad).

Every law is a frozen dataclass on the common base :class:`FrictionLaw` (compared and
hashed by its parameters, ``parameters()`` lists them). Two families:

* **static laws** (:mod:`.static`: ``Coulomb``, ``Stiction``, ``Viscous``, ``Stribeck``,
  ``Karnopp``, ``SmoothCoulomb``): the force is a function of the velocity alone while
  sliding. ``force(v, applied_force)`` also resolves the set-valued force at rest (the
  friction balances the applied force up to the break-away force);
  ``steady_state_force(v)`` is the force–velocity curve; ``kinetic_force(v, direction)``
  is the sliding force of a motion of fixed direction, for the event-driven simulator.
* **dynamic laws** (:mod:`.dynamic`: ``Dahl``, ``LuGre``; :mod:`.gms`:
  ``GeneralizedMaxwellSlip``): an internal bristle state z (one per elasto-slide element
  for GMS) obeys ``dz/dt = state_derivative(v, z)`` and ``force(v, z)`` is the force given
  the state; ``steady_state_state(v)`` is the z reached in steady sliding;
  ``state_derivative_and_force(v, z)`` is both at once for an integrator's right-hand side;
  :mod:`.imposed` gives their force under an imposed motion (``imposed_sinusoid``,
  ``imposed_path``: hysteresis loops).

Main references: Olsson, Åström, Canudas de Wit, Gäfvert, Lischinsky, "Friction models
and friction compensation", European Journal of Control 4(3), 176–195 (1998) — cited as
*Olsson et al. (1998)*; Armstrong-Hélouvry, Dupont, Canudas de Wit, "A survey of models,
analysis tools and compensation methods for the control of machines with friction",
Automatica 30(7), 1083–1138 (1994). No sympy here.
"""

from .base import DynamicFrictionLaw, FrictionLaw, StaticFrictionLaw, stribeck_curve
from .dynamic import Dahl, LuGre
from .gms import GeneralizedMaxwellSlip
from .imposed import ImposedMotion, imposed_path, imposed_sinusoid
from .static import Coulomb, Karnopp, SmoothCoulomb, Stiction, Stribeck, Viscous

__all__ = [
    "FrictionLaw",
    "StaticFrictionLaw",
    "DynamicFrictionLaw",
    "Coulomb",
    "Stiction",
    "Viscous",
    "Stribeck",
    "Karnopp",
    "SmoothCoulomb",
    "Dahl",
    "LuGre",
    "GeneralizedMaxwellSlip",
    "stribeck_curve",
    "ImposedMotion",
    "imposed_sinusoid",
    "imposed_path",
]


def __dir__() -> list[str]:
    return __all__
