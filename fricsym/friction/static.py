"""Static friction laws: the force depends on the velocity alone while sliding (Ch. 1, §1.1)."""

from __future__ import annotations

import dataclasses

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .._validation import as_float_array, as_result, check_nonnegative, check_positive
from .base import StaticFrictionLaw, stribeck_kernel

__all__ = ["Coulomb", "Stiction", "Viscous", "Stribeck", "Karnopp", "SmoothCoulomb"]


@dataclasses.dataclass(frozen=True)
class _DryFriction(StaticFrictionLaw):
    """The kinetic force f_C sgn(v) + b v shared by Coulomb, stiction and Karnopp."""

    f_C: float

    def kinetic_force(
        self, v: float | NDArray[np.float64], direction: float | NDArray[np.float64]
    ) -> NDArray[np.float64]:
        return self.f_C * direction + getattr(self, "b", 0.0) * np.asarray(v, dtype=float)


@dataclasses.dataclass(frozen=True)
class Coulomb(_DryFriction):
    """Coulomb (dry) friction, set-valued at rest.

    ``F = f_C sgn(v)`` for v ≠ 0; at v = 0, F is any value in [-f_C, f_C], chosen to
    balance the applied force: ``F = clip(f_a, -f_C, f_C)``. Thesis Eq. (2.12) and §1.1
    (Coulomb 1785, thesis ref. [5]); Olsson et al. (1998), Eq. (1).

    Parameters
    ----------
    f_C : float
        Coulomb (kinetic) friction force f_C [N], f_C >= 0 (τ_C [N m] for the motor).
    """

    f_C: float

    def __post_init__(self) -> None:
        self._assign_checked(f_C=check_nonnegative)


@dataclasses.dataclass(frozen=True)
class Stiction(_DryFriction):
    """Coulomb friction with a higher static (break-away) force.

    ``F = f_C sgn(v)`` for v ≠ 0; at rest ``F = clip(f_a, -f_S, f_S)`` with f_S >= f_C:
    the body stays at rest while |f_a| <= f_S, and slides against the kinetic force f_C
    once it breaks away. Thesis §1.1 ("stiction model", refs. [8, 9]); Olsson et al.
    (1998), Eq. (6).

    Parameters
    ----------
    f_C : float
        Kinetic (Coulomb) friction force f_C [N], f_C >= 0.
    f_S : float
        Static friction (break-away) force f_S [N], f_S >= f_C.
    """

    f_C: float
    f_S: float

    def __post_init__(self) -> None:
        self._assign_checked(check_nonnegative)


@dataclasses.dataclass(frozen=True)
class Viscous(StaticFrictionLaw):
    """Viscous friction (Newtonian lubricant film), ``F = b v``.

    Thesis §1.1 (ref. [19]); Olsson et al. (1998), Eq. (3). Linear in v and single-valued,
    so the applied force never matters.

    Parameters
    ----------
    b : float
        Viscous damping coefficient b [N s/m] (N m s/rad), b >= 0.
    """

    b: float
    is_smooth = True

    def __post_init__(self) -> None:
        self._assign_checked(b=check_nonnegative)

    def kinetic_force(
        self, v: float | NDArray[np.float64], direction: float | NDArray[np.float64]
    ) -> NDArray[np.float64]:
        return self.b * np.asarray(v, dtype=float)


@dataclasses.dataclass(frozen=True)
class Stribeck(StaticFrictionLaw):
    """Stribeck curve with viscous term, set-valued at rest.

    ``F = g(v) sgn(v) + b v`` for v ≠ 0, with the exponential Stribeck curve
    ``g(v) = f_C + (f_S - f_C) exp(-|v/v_S|**delta_S)``; at rest
    ``F = clip(f_a, -f_S, f_S)``. Stribeck (1902), thesis ref. [12]; exponential form of
    Armstrong-Hélouvry et al. (1994) and Olsson et al. (1998), Eq. (9). delta_S = 2 is the
    Gaussian form used in LuGre (Canudas de Wit et al. 1995), delta_S = 1 Tustin's.
    With f_S = f_C and b = 0 it reduces to ``Coulomb``.

    Parameters
    ----------
    f_C : float
        Kinetic (Coulomb) friction force f_C [N], f_C >= 0.
    f_S : float
        Static friction force f_S [N], f_S >= f_C.
    v_S : float
        Stribeck velocity v_S [m/s], v_S > 0.
    delta_S : float, optional
        Stribeck exponent δ_S [-], δ_S > 0 (default 2; keyword only).
    b : float, optional
        Viscous coefficient b [N s/m], b >= 0 (default 0; keyword only).
    """

    f_C: float
    f_S: float
    v_S: float
    _: dataclasses.KW_ONLY
    delta_S: float = 2.0
    b: float = 0.0

    def __post_init__(self) -> None:
        self._assign_checked(check_nonnegative, v_S=check_positive, delta_S=check_positive, b=check_nonnegative)

    def stribeck_curve(self, v: ArrayLike) -> float | NDArray[np.float64]:
        """g(v) [N], the sliding-force magnitude without the viscous term."""
        return as_result(stribeck_kernel(as_float_array("v", v), self.f_C, self.f_S, self.v_S, self.delta_S), float)

    def kinetic_force(
        self, v: float | NDArray[np.float64], direction: float | NDArray[np.float64]
    ) -> NDArray[np.float64]:
        velocity = np.asarray(v, dtype=float)
        return stribeck_kernel(velocity, self.f_C, self.f_S, self.v_S, self.delta_S) * direction + self.b * velocity


@dataclasses.dataclass(frozen=True)
class Karnopp(_DryFriction):
    """Karnopp's stick-band model: a velocity band |v| < D_v treated as rest.

    Inside the band the friction balances the applied force up to the static force:
    ``F = clip(f_a, -f_S, f_S)`` for |v| < D_v; outside it ``F = f_C sgn(v) + b v``.
    Karnopp, "Computer simulation of stick-slip friction in mechanical dynamic systems",
    ASME J. Dyn. Syst. Meas. Control 107(1), 100–103 (1985), thesis ref. [23]; Olsson
    et al. (1998), Eq. (10). The band exists to make zero-velocity detection robust in
    fixed-step simulation; D_v should be small against the velocities of interest.
    Under a holdable force the net force in the band is zero, so Karnopp's original
    keeps the small entry velocity (a drift); ``simulate_friction_loop`` instead treats
    a velocity entering the band under |f_a| <= f_S as rest (v set to 0).

    Parameters
    ----------
    f_C : float
        Kinetic friction force f_C [N], f_C >= 0.
    f_S : float
        Static friction force f_S [N], f_S >= f_C.
    D_v : float
        Half-width of the stick band D_v [m/s], D_v > 0.
    b : float, optional
        Viscous coefficient b [N s/m] outside the band, b >= 0 (default 0; keyword only).
    """

    f_C: float
    f_S: float
    D_v: float
    _: dataclasses.KW_ONLY
    b: float = 0.0

    def __post_init__(self) -> None:
        self._assign_checked(check_nonnegative, D_v=check_positive, b=check_nonnegative)

    def in_stick_band(self, v: ArrayLike) -> NDArray[np.bool_]:
        """True where |v| < D_v."""
        return self.at_rest(as_float_array("v", v))

    def at_rest(self, v: ArrayLike) -> NDArray[np.bool_]:
        return np.abs(np.asarray(v, dtype=float)) < self.D_v


@dataclasses.dataclass(frozen=True)
class SmoothCoulomb(StaticFrictionLaw):
    """Smooth (regularised) Coulomb friction, ``F = f_C tanh(v/epsilon)``.

    Thesis §1.1 (ref. [2]). Single-valued and smooth: it never holds a body at rest but
    lets it creep at ``v = epsilon artanh(f_a/f_C)`` under |f_a| < f_C. Tends to
    ``f_C sgn(v)`` pointwise for v ≠ 0 as epsilon → 0; the ODE becomes stiff there
    (slope f_C/epsilon at v = 0).

    Parameters
    ----------
    f_C : float
        Coulomb friction force f_C [N], f_C >= 0.
    epsilon : float
        Regularisation velocity ε [m/s] (rad/s for a rotating axis), ε > 0.
    """

    f_C: float
    epsilon: float
    is_smooth = True

    def __post_init__(self) -> None:
        self._assign_checked(f_C=check_nonnegative, epsilon=check_positive)

    def kinetic_force(
        self, v: float | NDArray[np.float64], direction: float | NDArray[np.float64]
    ) -> NDArray[np.float64]:
        return self.f_C * np.tanh(np.asarray(v, dtype=float) / self.epsilon)
