"""The common base of the friction laws, the two families' interfaces, and the Stribeck curve."""

from __future__ import annotations

import dataclasses
from collections.abc import Callable

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .._validation import as_float_array, as_result, check_nonnegative, check_positive, check_scalar

__all__ = ["FrictionLaw", "StaticFrictionLaw", "DynamicFrictionLaw", "stribeck_curve"]


def at_least(name: str, value: float, bound_name: str, bound: float) -> float:
    """Reject ``value < bound``; ``bound_name`` is another parameter's name or a number."""
    if value < bound:
        shown = bound_name if bound_name == repr(bound) or bound_name == f"{bound:g}" else f"{bound_name} = {bound!r}"
        raise ValueError(f"{name} must be >= {bound_name} (valid range: {shown} <= {name} < inf), got {value!r}")
    return value


def kinetic_and_static(
    f_C: float, f_S: float, check: Callable[[str, ArrayLike], float | NDArray[np.float64]]
) -> tuple[float, float]:
    """The validated kinetic and static forces (f_C, f_S) [N], each passing ``check``, f_S >= f_C."""
    f_C = check_scalar("f_C", f_C, check)
    return f_C, at_least("f_S", check_scalar("f_S", f_S, check), "f_C", f_C)


def stribeck_kernel(v: ArrayLike, f_C: float, f_S: float, v_S: float, delta_S: float) -> NDArray[np.float64]:
    """Unvalidated ``stribeck_curve`` for the laws, whose parameters are already checked."""
    v = np.asarray(v, dtype=float)
    return f_C + (f_S - f_C) * np.exp(-(np.abs(v / v_S) ** delta_S))


def stribeck_curve(
    v: ArrayLike, f_C: float, f_S: float, v_S: float, *, delta_S: float = 2.0
) -> float | NDArray[np.float64]:
    """Magnitude of the exponential Stribeck curve, ``g(v)`` [N].

    ``g(v) = f_C + (f_S - f_C) exp(-|v/v_S|**delta_S)``: equal to the static force f_S
    at v = 0 and decaying to the kinetic (Coulomb) force f_C for |v| >> v_S.
    Olsson et al. (1998), Eq. (9); Armstrong-Hélouvry et al. (1994).

    Parameters
    ----------
    v : float or array_like
        Sliding velocity [m/s], finite.
    f_C : float
        Kinetic (Coulomb) force [N], f_C >= 0.
    f_S : float
        Static force [N], f_S >= f_C.
    v_S : float
        Stribeck velocity [m/s], v_S > 0.
    delta_S : float, optional
        Stribeck exponent [-], delta_S > 0 (keyword only).

    Returns
    -------
    g : float or ndarray
        [N], the shape of ``v``.
    """
    v = as_float_array("v", v)
    f_C, f_S = kinetic_and_static(f_C, f_S, check_nonnegative)
    v_S = check_scalar("v_S", v_S, check_positive)
    delta_S = check_scalar("delta_S", delta_S, check_positive)
    return as_result(stribeck_kernel(v, f_C, f_S, v_S, delta_S), float)


@dataclasses.dataclass(frozen=True)
class FrictionLaw:
    """Common base: a frozen dataclass whose fields are the law's parameters (SI units).

    Laws compare and hash by type and parameters; ``dataclasses.replace(law, f_C=...)``
    builds a validated variant.
    """

    def _assign(self, **values: object) -> None:
        """Store validated parameters (the dataclass is frozen)."""
        for name, value in values.items():
            object.__setattr__(self, name, value)

    def _assign_checked(
        self,
        forces: Callable[[str, ArrayLike], float | NDArray[np.float64]] | None = None,
        **checks: Callable[[str, ArrayLike], float | NDArray[np.float64]],
    ) -> None:
        """Validate and store the parameters, in this order: with ``forces`` (a check of
        ``_validation``) the kinetic and static forces (f_C, f_S), f_S >= f_C; then each
        scalar parameter named in ``checks`` with its check."""
        values = (
            # f_C and f_S are fields of the laws that pass ``forces``; a field on this base would
            # enter the __init__ of every law
            dict(
                zip(
                    ("f_C", "f_S"),
                    kinetic_and_static(self.f_C, self.f_S, forces),  # type: ignore[attr-defined]
                    strict=False,
                )
            )
            if forces
            else {}
        )
        values.update({name: check_scalar(name, getattr(self, name), check) for name, check in checks.items()})
        self._assign(**values)

    def parameters(self) -> dict[str, float]:
        """The law's parameters as a ``{name: value}`` dict (SI units)."""
        return {f.name: getattr(self, f.name) for f in dataclasses.fields(self) if f.init}

    def steady_state_force(self, v: ArrayLike) -> float | NDArray[np.float64]:
        """Steady-state friction force at constant sliding velocity ``v`` [N]."""
        raise NotImplementedError


@dataclasses.dataclass(frozen=True)
class StaticFrictionLaw(FrictionLaw):
    """A law whose sliding force depends on the velocity only.

    A subclass defines ``kinetic_force`` (and, if it can hold a body at rest, the
    ``breakaway_force`` and, for a stick band, ``at_rest``); ``force`` is written once here.

    Attributes
    ----------
    is_smooth : bool
        True when the force is a smooth single-valued function of v (no set at rest).
    breakaway_force : float
        The largest force friction can hold at rest [N] (``inf`` for the smooth laws,
        which never hold a body at rest exactly).
    """

    is_smooth = False

    @property
    def breakaway_force(self) -> float:
        """f_S for a law with a static force, else f_C; inf for the smooth laws."""
        if self.is_smooth:
            return np.inf
        # f_C is a field of every non-smooth law (a field on this base would enter every __init__)
        kinetic: float = self.f_C  # type: ignore[attr-defined]
        return getattr(self, "f_S", kinetic)

    def kinetic_force(
        self, v: float | NDArray[np.float64], direction: float | NDArray[np.float64]
    ) -> NDArray[np.float64]:
        """Sliding force [N] for a motion in ``direction`` (+1 or -1), smooth in v.

        Used by the event-driven simulator while the sign of v is fixed: it equals
        ``force(v)`` for ``sgn(v) == direction`` and extends it continuously to v = 0.
        Unvalidated (float or float-array v).
        """
        raise NotImplementedError

    def at_rest(self, v: ArrayLike) -> NDArray[np.bool_]:
        """Where the law treats the velocity ``v`` as rest (v = 0; a band for Karnopp)."""
        return np.asarray(v, dtype=float) == 0

    def force(self, v: ArrayLike, applied_force: ArrayLike = 0.0) -> float | NDArray[np.float64]:
        """Friction force [N] at velocity ``v`` under the applied force ``applied_force``.

        For the set-valued laws the applied force matters only at rest, where friction
        balances it up to the break-away force: ``clip(f_a, -f_break, f_break)``.
        Vectorised; arguments broadcast (for the smooth laws the result has the shape of v).
        """
        v = as_float_array("v", v)
        applied_force = as_float_array("applied_force", applied_force)
        sliding = self.kinetic_force(v, np.sign(v))
        if self.is_smooth:
            return as_result(sliding, float)
        limit = self.breakaway_force
        return as_result(np.where(self.at_rest(v), np.clip(applied_force, -limit, limit), sliding), float)

    def steady_state_force(self, v: ArrayLike) -> float | NDArray[np.float64]:
        """Force–velocity curve [N]; 0 at v = 0 for the set-valued laws."""
        return self.force(v, 0.0)


@dataclasses.dataclass(frozen=True)
class DynamicFrictionLaw(FrictionLaw):
    """A law with an internal (bristle) state z [m]; ``n_states`` entries per contact.

    A subclass defines the unvalidated kernels ``_state_derivative`` and ``_force`` (on
    float arrays), ``steady_state_state`` and ``state_scale``.
    """

    @property
    def n_states(self) -> int:
        """Entries of the state z per contact (1 here; a law with several elements overrides it)."""
        return 1

    def _states(self, z: ArrayLike) -> NDArray[np.float64]:
        return as_float_array("z", z)

    def state_derivative(self, v: ArrayLike, z: ArrayLike) -> float | NDArray[np.float64]:
        """dz/dt [m/s] at velocity v and state z (vectorised, broadcast)."""
        return as_result(self._state_derivative(as_float_array("v", v), self._states(z)), float)

    def force(self, v: ArrayLike, z: ArrayLike) -> float | NDArray[np.float64]:
        """Friction force [N] at velocity v and state z (vectorised, broadcast)."""
        return as_result(self._force(as_float_array("v", v), self._states(z)), float)

    def state_derivative_and_force(self, v: float, z: ArrayLike) -> tuple[NDArray[np.float64], float]:
        """(dz/dt [m/s], F [N]) for one velocity v and one state vector z of ``n_states`` entries.

        The right-hand side of an integrator (``simulate_friction_loop``): no input checks,
        since the integrator calls it thousands of times with floats it made itself.
        """
        states = np.asarray(z, dtype=float).reshape(self.n_states)
        return (
            np.asarray(self._state_derivative(v, states), dtype=float).reshape(self.n_states),
            float(np.sum(self._force(v, states))),
        )

    def _state_derivative(self, v: float | NDArray[np.float64], z: NDArray[np.float64]) -> NDArray[np.float64]:
        raise NotImplementedError

    def _force(self, v: float | NDArray[np.float64], z: NDArray[np.float64]) -> NDArray[np.float64]:
        raise NotImplementedError

    def steady_state_state(self, v: ArrayLike) -> float | NDArray[np.float64]:
        """The state z [m] reached in sliding at constant v (dz/dt = 0)."""
        raise NotImplementedError

    def steady_state_force(self, v: ArrayLike) -> float | NDArray[np.float64]:
        """Force–velocity curve [N]: the force at the steady-state z."""
        return self.force(v, self.steady_state_state(v))

    @property
    def state_scale(self) -> float:
        """A typical |z| [m], for solver tolerances."""
        raise NotImplementedError
