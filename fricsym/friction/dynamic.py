"""Dynamic friction laws with one bristle state: Dahl and LuGre (Ch. 1, §1.1)."""

from __future__ import annotations

import dataclasses

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .._validation import as_float_array, as_result, check_finite, check_nonnegative, check_positive, check_scalar
from .base import DynamicFrictionLaw, at_least, stribeck_kernel

__all__ = ["Dahl", "LuGre"]


@dataclasses.dataclass(frozen=True)
class Dahl(DynamicFrictionLaw):
    """Dahl's solid-friction model: a rate-independent, hysteretic bristle.

    ``dz/dt = v |1 - sigma_0 z sgn(v)/f_C|**alpha sgn(1 - sigma_0 z sgn(v)/f_C)``,
    ``F = sigma_0 z``; i.e. dF/dx = σ0 (1 - F sgn(v)/f_C)^α in Dahl's own form. For
    alpha = 1: ``dz/dt = v - sigma_0 |v| z / f_C`` (LuGre with f_S = f_C, σ1 = σ2 = 0).
    Steady sliding gives z = f_C sgn(v)/σ0, F = f_C sgn(v). P. R. Dahl, "A solid friction
    model", Tech. Rep. TOR-0158(3107-18)-1, The Aerospace Corporation (1968), thesis
    ref. [25]; Olsson et al. (1998), Eqs. (12)–(13). |σ0 z| <= f_C is invariant.

    Parameters
    ----------
    f_C : float
        Coulomb friction force f_C [N], f_C > 0.
    sigma_0 : float
        Rest (bristle) stiffness σ0 [N/m], σ0 > 0.
    alpha : float, optional
        Shape exponent α [-], α >= 1 (default 1; keyword only; α < 1 makes the
        right-hand side non-Lipschitz at the steady state).
    """

    f_C: float
    sigma_0: float
    _: dataclasses.KW_ONLY
    alpha: float = 1.0

    def __post_init__(self) -> None:
        self._assign(
            f_C=check_scalar("f_C", self.f_C, check_positive),
            sigma_0=check_scalar("sigma_0", self.sigma_0, check_positive),
            alpha=at_least("alpha", check_scalar("alpha", self.alpha, check_finite), "1", 1.0),
        )

    @property
    def state_scale(self) -> float:
        return self.f_C / self.sigma_0

    def _state_derivative(self, v: float | NDArray[np.float64], z: NDArray[np.float64]) -> NDArray[np.float64]:
        u = 1.0 - self.sigma_0 * z * np.sign(v) / self.f_C
        return v * np.abs(u) ** self.alpha * np.sign(u)

    def _force(self, v: float | NDArray[np.float64], z: NDArray[np.float64]) -> NDArray[np.float64]:
        return self.sigma_0 * z + 0.0 * v

    def steady_state_state(self, v: ArrayLike) -> float | NDArray[np.float64]:
        velocity = as_float_array("v", v)
        return as_result(self.f_C * np.sign(velocity) / self.sigma_0, float)


@dataclasses.dataclass(frozen=True)
class LuGre(DynamicFrictionLaw):
    """LuGre dynamic friction model (Canudas de Wit, Olsson, Åström, Lischinsky 1995).

    ``dz/dt = v - sigma_0 |v| z / g(v)``,
    ``F = sigma_0 z + sigma_1 dz/dt + sigma_2 v``,
    ``g(v) = f_C + (f_S - f_C) exp(-|v/v_S|**delta_S)`` (the Stribeck curve, a force).
    This is the form of Olsson et al. (1998), Eqs. (14)–(16); the original paper,
    C. Canudas de Wit et al., "A new model for control of systems with friction",
    IEEE Trans. Autom. Control 40(3), 419–425 (1995), thesis ref. [26], writes
    dz/dt = v - |v| z/g̃(v) with σ0 g̃(v) = g(v) and delta_S = 2 (the default here).
    Steady sliding: z = g(v) sgn(v)/σ0 and ``F = g(v) sgn(v) + sigma_2 v``, exactly the
    Stribeck curve with viscous term; |z| <= f_S/σ0 is invariant when |z(0)| <= f_S/σ0.

    Parameters
    ----------
    sigma_0 : float
        Bristle stiffness σ0 [N/m], σ0 > 0.
    sigma_1 : float
        Bristle (micro-)damping σ1 [N s/m], σ1 >= 0.
    sigma_2 : float
        Viscous coefficient σ2 [N s/m], σ2 >= 0.
    f_C : float
        Coulomb friction force f_C [N], f_C > 0.
    f_S : float
        Static friction force f_S [N], f_S >= f_C.
    v_S : float
        Stribeck velocity v_S [m/s], v_S > 0.
    delta_S : float, optional
        Stribeck exponent δ_S [-], δ_S > 0 (default 2, as in the 1995 paper; keyword only).
    """

    sigma_0: float
    sigma_1: float
    sigma_2: float
    f_C: float
    f_S: float
    v_S: float
    _: dataclasses.KW_ONLY
    delta_S: float = 2.0

    def __post_init__(self) -> None:
        self._assign_checked(
            check_positive,
            sigma_0=check_positive,
            sigma_1=check_nonnegative,
            sigma_2=check_nonnegative,
            v_S=check_positive,
            delta_S=check_positive,
        )

    @property
    def state_scale(self) -> float:
        return self.f_S / self.sigma_0

    def stribeck_curve(self, v: ArrayLike) -> float | NDArray[np.float64]:
        """g(v) [N], the steady sliding force magnitude without the viscous term."""
        return as_result(stribeck_kernel(as_float_array("v", v), self.f_C, self.f_S, self.v_S, self.delta_S), float)

    def _state_derivative(self, v: float | NDArray[np.float64], z: NDArray[np.float64]) -> NDArray[np.float64]:
        g = stribeck_kernel(v, self.f_C, self.f_S, self.v_S, self.delta_S)
        return v - self.sigma_0 * np.abs(v) * z / g

    def _force(self, v: float | NDArray[np.float64], z: NDArray[np.float64]) -> NDArray[np.float64]:
        return self.sigma_0 * z + self.sigma_1 * self._state_derivative(v, z) + self.sigma_2 * v

    def steady_state_state(self, v: ArrayLike) -> float | NDArray[np.float64]:
        velocity = as_float_array("v", v)
        return as_result(
            stribeck_kernel(velocity, self.f_C, self.f_S, self.v_S, self.delta_S) * np.sign(velocity) / self.sigma_0,
            float,
        )

    def steady_state_force(self, v: ArrayLike) -> float | NDArray[np.float64]:
        # dz/dt = 0 exactly in steady state; evaluating it would let sigma_1 amplify rounding.
        velocity = as_float_array("v", v)
        return as_result(self.sigma_0 * np.asarray(self.steady_state_state(velocity)) + self.sigma_2 * velocity, float)
