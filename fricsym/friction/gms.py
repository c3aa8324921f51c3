"""The generalised Maxwell-slip (GMS) friction model: N elasto-slide elements (Ch. 1, §1.1)."""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable, Sequence

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .._validation import as_float_array, as_result, check_nonnegative, check_positive, check_scalar
from .base import DynamicFrictionLaw, kinetic_and_static, stribeck_kernel

__all__ = ["GeneralizedMaxwellSlip"]


def _element_parameter(
    name: str,
    value: float | Sequence[float],
    check: Callable[[str, ArrayLike], float | NDArray[np.float64]],
    n: int | None,
) -> NDArray[np.float64]:
    """A per-element parameter as a 1-D float array (a single number is one element, or
    broadcast to ``n`` elements when ``n`` is given)."""
    arr = np.asarray(check(name, value), dtype=float)
    if arr.ndim > 1:
        raise ValueError(
            f"{name} must be a number or a 1-D sequence (one value per element), got an array of shape {arr.shape}"
        )
    arr = np.atleast_1d(arr)
    if n is not None:
        if arr.size == 1:
            arr = np.full(n, arr[0])
        elif arr.size != n:
            raise ValueError(
                f"{name} must hold one value per element ({n} elements, as in stiffness), got {arr.size} values"
            )
    elif arr.size == 0:
        raise ValueError(f"{name} must hold at least one value (valid range: N >= 1 elements), got none")
    return arr


@dataclasses.dataclass(frozen=True)
class GeneralizedMaxwellSlip(DynamicFrictionLaw):
    r"""Generalised Maxwell-slip (GMS) model: N elasto-slide elements in parallel.

    Thesis §1.1, p. 4 (ref. [28]): F. Al-Bender, V. Lampaert, J. Swevers, "The generalized
    Maxwell-slip model: a novel model for friction simulation and compensation", IEEE
    Trans. Autom. Control 50(11), 1883–1887 (2005), the successor of the Leuven model
    (thesis ref. [27]). The element micro-damping σ_i is the optional term of the later
    GMS literature (σ_i = 0 is the 2005 model).

    **Published model.** Element i (stiffness k_i, weight α_i, Σ α_i = 1) carries the
    spring deflection z_i [m]; its spring force is k_i z_i. With the Stribeck curve
    ``s(v) = f_C + (f_S - f_C) exp(-|v/v_S|**delta_S)`` (a force magnitude, > 0):

    * sticking: ``dz_i/dt = v``;
    * slipping: ``k_i dz_i/dt = sgn(v) C (alpha_i - k_i z_i sgn(v)/s(v))``, i.e. the
      spring force is attracted to its share ``alpha_i s(v) sgn(v)`` of the Stribeck
      force at the rate C/s(v). The paper states this for the element force
      F_i = k_i z_i, ``dF_i/dt = sgn(v) C (alpha_i - F_i/s(v))``, with the sign of v
      carried by its Stribeck function; here s(v) > 0 and the sign is written out, which
      makes ``alpha_i s(v) sgn(v)`` the stable equilibrium in both directions. C [N/s] is
      the paper's "attraction parameter", one value for all elements;
    * an element starts slipping when its spring force reaches ``alpha_i s(v)`` in the
      direction of motion, and sticks again when the velocity reverses;
    * ``F = sum_i (k_i z_i + sigma_i dz_i/dt) + sigma_2 v``.

    **Implemented state equation (memoryless, regularised switch).** The simulators
    integrate ``dz/dt = state_derivative(v, z)`` with ``solve_ivp``, so the mode of each
    element must be a function of (v, z), not a stored flag. With the loading ratio
    ``u_i = k_i z_i sgn(v) / (alpha_i s(v))`` (1 at the slip limit, negative while the
    element unloads after a reversal) and a smoothstep ``w`` rising from 0 at
    ``u_i = 1 - switch_width`` to 1 at ``u_i = 1`` (``w = t**2 (3 - 2 t)``,
    ``t = clip((u_i - 1 + switch_width)/switch_width, 0, 1)``)::

        dz_i/dt = (1 - w(u_i)) v + w(u_i) (C alpha_i / k_i) sgn(v) (1 - u_i).

    For ``u_i <= 1 - switch_width`` this is the stick law, for ``u_i >= 1`` the published
    slip law; in between the two are blended. The blend makes the right-hand side
    continuous in (v, z) — the stick rate v and the slip rate, which is 0 at the limit,
    meet at ``u_i = 1`` (and at v = 0 both vanish) — so the integrator never faces a
    jump and never chatters on the switching surface. Why memoryless: an element
    unloading after a reversal has ``u_i < 1`` and sticks, which is the published
    slip → stick rule. The one difference from the published (hybrid) model: when the
    Stribeck curve *rises* during a slip of fixed direction (|v| decreasing below about
    v_S with f_S > f_C), the published element keeps slipping and its force lags the
    rising limit at the rate C/s; here the element falls below the limit, sticks and its
    force follows ``alpha_i s(v)`` (a thin layer below it) at the stick rate — i.e. the
    frictional lag on deceleration is lost, that on acceleration is kept. With
    f_S = f_C (constant limit) the two coincide up to the rounding of the knee.

    Properties (all checked in the tests): steady sliding gives
    ``z_i = alpha_i s(v) sgn(v)/k_i`` and ``F = s(v) sgn(v) + sigma_2 v`` (the Stribeck
    curve with viscous term); pre-sliding stiffness ``sum_i k_i``; the pre-sliding
    force–displacement curve is hysteretic with non-local (return-point) memory
    (Masing rules for f_S = f_C); ``|k_i z_i| <= alpha_i f_S`` is invariant. One element
    with f_S = f_C is a Maxwell (elastic-perfectly-slipping) element.

    Parameters
    ----------
    stiffness : float or sequence of float
        Element stiffnesses k_i [N/m] (N m/rad), each > 0; N = len(stiffness) >= 1.
    weights : float or sequence of float
        Weights α_i [-], each > 0, summing to 1 (|sum - 1| <= 1e-9; then normalised).
    f_C : float
        Coulomb (kinetic) friction force f_C [N], f_C > 0.
    f_S, v_S : float
        Static friction force f_S [N], f_S >= f_C, and Stribeck velocity v_S [m/s], v_S > 0,
        of the Stribeck curve s(v) (as in :class:`~fricsym.friction.Stribeck`).
    delta_S : float, optional
        Stribeck exponent δ_S [-] of s(v), δ_S > 0 (default 2; keyword only).
    C : float
        Attraction parameter C [N/s], C > 0 (keyword only; the slipping spring force
        relaxes to its limit at the rate C/s(v)).
    sigma : float or sequence of float, optional
        Element micro-damping σ_i [N s/m], each >= 0 (default 0; one number applies to
        every element).
    sigma_2 : float, optional
        Viscous coefficient σ2 [N s/m], σ2 >= 0 (default 0).
    switch_width : float, optional
        Relative width of the regularised stick–slip switch, 0 < switch_width < 1
        (default 1e-3): the knee of each element's force–displacement curve is rounded
        over this fraction of its slip force.

    Notes
    -----
    States are arrays whose last axis holds the N elements: ``state_derivative(v, z)``
    and ``steady_state_state(v)`` return shape ``v.shape + (N,)`` (broadcast), ``force``
    returns the total force, shape ``v.shape`` broadcast with ``z.shape[:-1]``. For N = 1
    a scalar z is accepted.
    """

    stiffness: float | Sequence[float]
    weights: float | Sequence[float]
    f_C: float
    f_S: float
    v_S: float
    _: dataclasses.KW_ONLY
    delta_S: float = 2.0
    C: float
    sigma: float | Sequence[float] = 0.0
    sigma_2: float = 0.0
    switch_width: float = 1e-3
    # element arrays and precomputed rates, derived from the parameters above
    _k: NDArray[np.float64] = dataclasses.field(init=False, repr=False, compare=False)
    _alpha: NDArray[np.float64] = dataclasses.field(init=False, repr=False, compare=False)
    _sigma: NDArray[np.float64] = dataclasses.field(init=False, repr=False, compare=False)
    _slip_rate_scale: NDArray[np.float64] = dataclasses.field(init=False, repr=False, compare=False)
    _damped: bool = dataclasses.field(init=False, repr=False, compare=False)
    _k_per_alpha: list[float] = dataclasses.field(init=False, repr=False, compare=False)
    _slip_rate_list: list[float] = dataclasses.field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        k = _element_parameter("stiffness", self.stiffness, check_positive, None)
        alpha = _element_parameter("weights", self.weights, check_positive, k.size)
        total = float(alpha.sum())
        if abs(total - 1.0) > 1e-9:
            raise ValueError(
                f"weights must sum to 1 (valid range: each weight > 0, |sum - 1| <= 1e-9), got a sum of {total!r}"
            )
        f_C, f_S = kinetic_and_static(self.f_C, self.f_S, check_positive)
        damping = _element_parameter("sigma", self.sigma, check_nonnegative, k.size)
        width = check_scalar("switch_width", self.switch_width, check_positive)
        if width >= 1:
            raise ValueError(f"switch_width must lie in the open interval (0, 1), got {width!r}")
        alpha = alpha / total
        C = check_scalar("C", self.C, check_positive)
        # Tuples, so that the laws compare and hash by value.
        self._assign(
            stiffness=tuple(float(x) for x in k),
            weights=tuple(float(x) for x in alpha),
            f_C=f_C,
            f_S=f_S,
            v_S=check_scalar("v_S", self.v_S, check_positive),
            delta_S=check_scalar("delta_S", self.delta_S, check_positive),
            C=C,
            sigma=tuple(float(x) for x in damping),
            sigma_2=check_scalar("sigma_2", self.sigma_2, check_nonnegative),
            switch_width=width,
        )
        slip_rate_scale = C * alpha / k  # C alpha_i / k_i [m/s]
        self._assign(
            _k=k,
            _alpha=alpha,
            _sigma=damping,
            _slip_rate_scale=slip_rate_scale,
            _damped=bool(np.any(damping > 0)),
            _k_per_alpha=(k / alpha).tolist(),
            _slip_rate_list=slip_rate_scale.tolist(),
        )

    @property
    def n_states(self) -> int:
        return self._k.size

    @property
    def presliding_stiffness(self) -> float:
        """Σ k_i [N/m], the initial slope of the force–displacement curve."""
        return float(self._k.sum())

    @property
    def state_scale(self) -> float:
        # The smallest element slip displacement alpha_i f_S / k_i, so every element is resolved.
        return float(np.min(self._alpha * self.f_S / self._k))

    def slip_displacements(self, v: ArrayLike = 0.0) -> float | NDArray[np.float64]:
        """alpha_i s(v)/k_i [m]: the deflection at which each element slips, shape v.shape + (N,)."""
        velocity = as_float_array("v", v)
        return as_result(
            self._alpha * stribeck_kernel(velocity, self.f_C, self.f_S, self.v_S, self.delta_S)[..., None] / self._k,
            float,
        )

    def stribeck_curve(self, v: ArrayLike) -> float | NDArray[np.float64]:
        """s(v) [N], the steady sliding force magnitude without the viscous term."""
        velocity = as_float_array("v", v)
        return as_result(stribeck_kernel(velocity, self.f_C, self.f_S, self.v_S, self.delta_S), float)

    def _states(self, z: ArrayLike) -> NDArray[np.float64]:
        states = as_float_array("z", z)
        if states.ndim == 0 and self.n_states == 1:
            states = states[None]
        if states.ndim == 0 or states.shape[-1] != self.n_states:
            raise ValueError(
                f"z must have its last axis of length {self.n_states} (one state per element), got shape {states.shape}"
            )
        return states

    def _state_derivative(self, v: float | NDArray[np.float64], z: NDArray[np.float64]) -> NDArray[np.float64]:
        if np.ndim(v) == 0 and np.ndim(z) == 1:
            return self._state_derivative_single(float(v), z)
        velocity = np.asarray(v, dtype=float)[..., None]
        direction = np.sign(velocity)
        limit = self._alpha * stribeck_kernel(velocity, self.f_C, self.f_S, self.v_S, self.delta_S)
        loading = self._k * z * direction / limit
        t = np.clip((loading - 1.0 + self.switch_width) / self.switch_width, 0.0, 1.0)
        w = t * t * (3.0 - 2.0 * t)
        return (1.0 - w) * velocity + w * self._slip_rate_scale * direction * (1.0 - loading)

    def _state_derivative_single(self, v: float, z: NDArray[np.float64]) -> NDArray[np.float64]:
        """The same state equation for one velocity and one state vector, element by element
        in plain floats: the simulators' right-hand side calls it at every step, and for a
        handful of elements this is several times faster than the array kernel."""
        if v == 0.0:
            return np.zeros(self._k.size)
        direction = 1.0 if v > 0 else -1.0
        scale = direction / (self.f_C + (self.f_S - self.f_C) * math.exp(-(abs(v / self.v_S) ** self.delta_S)))
        stick_below = 1.0 - self.switch_width
        inverse_width = 1.0 / self.switch_width
        rates: list[float] = []
        for stiffness_per_weight, slip_rate_scale, state in zip(
            self._k_per_alpha, self._slip_rate_list, z.tolist(), strict=False
        ):
            loading = stiffness_per_weight * state * scale
            if loading <= stick_below:
                rates.append(v)
                continue
            slip_rate = slip_rate_scale * direction * (1.0 - loading)
            t = (loading - stick_below) * inverse_width
            if t >= 1.0:
                rates.append(slip_rate)
            else:
                rates.append(v + t * t * (3.0 - 2.0 * t) * (slip_rate - v))
        return np.array(rates)

    def _force(self, v: float | NDArray[np.float64], z: NDArray[np.float64]) -> NDArray[np.float64]:
        if not self._damped and np.ndim(v) == 0 and np.ndim(z) == 1:  # the simulators' call
            return self._k @ z + self.sigma_2 * v  # a numpy scalar, as the array path returns
        velocity = np.asarray(v, dtype=float)
        spring = (self._k * z).sum(axis=-1)
        if self._damped:
            spring = spring + (self._sigma * self._state_derivative(velocity, z)).sum(axis=-1)
        return spring + self.sigma_2 * velocity

    def steady_state_state(self, v: ArrayLike) -> float | NDArray[np.float64]:
        velocity = as_float_array("v", v)
        return as_result(
            self._alpha
            * (stribeck_kernel(velocity, self.f_C, self.f_S, self.v_S, self.delta_S) * np.sign(velocity))[..., None]
            / self._k,
            float,
        )

    def steady_state_force(self, v: ArrayLike) -> float | NDArray[np.float64]:
        # dz/dt = 0 exactly in steady state; evaluating it would let sigma_i amplify rounding.
        velocity = as_float_array("v", v)
        z = np.asarray(self.steady_state_state(velocity))
        return as_result((self._k * z).sum(axis=-1) + self.sigma_2 * velocity, float)
