"""The force of a dynamic friction law under an imposed motion (no mass, no loop).

A dynamic law (``Dahl``, ``LuGre``, ``GeneralizedMaxwellSlip``) carries an internal state z
with dz/dt = ``law.state_derivative(v, z)``; imposing the displacement x(t) fixes v(t), so z
and the force F(v, z) follow from one integration of that state equation alone. This is how
the laws' pre-sliding hysteresis and frictional lag are shown (thesis §1.1; Olsson et al.
(1998), §4). The state starts relaxed (z = 0). scipy is imported only when called.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .._validation import as_float_array, check_int, check_positive, check_scalar
from .base import DynamicFrictionLaw

__all__ = ["ImposedMotion", "imposed_sinusoid", "imposed_path"]


class ImposedMotion(NamedTuple):
    """Displacement x [m (rad)], velocity v [m/s (rad/s)] and friction force F [N (N m)] along a motion."""

    x: NDArray[np.float64]
    v: NDArray[np.float64]
    force: NDArray[np.float64]


def _check_law(law: object) -> DynamicFrictionLaw:
    if not isinstance(law, DynamicFrictionLaw):
        raise TypeError(
            f"law must be a dynamic friction law (Dahl, LuGre, GeneralizedMaxwellSlip), got {type(law).__name__}"
        )
    return law


def imposed_sinusoid(
    law: DynamicFrictionLaw,
    amplitude: float,
    omega: float,
    *,
    n_periods: int = 8,
    points: int = 4000,
    rtol: float = 1e-10,
) -> ImposedMotion:
    """The last period of the force of ``law`` under x(t) = A sin(ωt), from a relaxed state.

    The state equation dz/dt = g(v(t), z), v = Aω cos(ωt), is integrated with LSODA (stiff
    bristles make it stiff) over ``n_periods`` periods, at most 1/200 of a period per step,
    atol = 1e-9 ``law.state_scale``; the last period is returned, by when the loop has
    converged to its periodic shape (a bristle relaxes over a displacement of order
    ``state_scale``, so a few periods suffice unless A is far below it).

    Parameters
    ----------
    law : DynamicFrictionLaw
    amplitude : float
        Displacement amplitude A [m (rad)], > 0. A below the pre-sliding displacement
        (f_C/σ0) shows pre-sliding hysteresis, A ω well above v_S the sliding regime.
    omega : float
        Angular frequency ω [rad/s], > 0.
    n_periods : int, optional
        Periods integrated, >= 1.
    points : int, optional
        Samples of the returned period, >= 2.
    rtol : float, optional
        Relative tolerance of the integration, > 0.

    Returns
    -------
    ImposedMotion
        x = A sin(ωt), v = Aω cos(ωt) and F(v, z) at ``points`` instants of the last period.
    """
    from scipy.integrate import solve_ivp

    law = _check_law(law)
    amplitude = check_scalar("amplitude", amplitude, check_positive)
    omega = check_scalar("omega", omega, check_positive)
    n_periods = check_int("n_periods", n_periods, low=1)
    points = check_int("points", points, low=2)
    rtol = check_scalar("rtol", rtol, check_positive)
    period = 2 * math.pi / omega

    def velocity(t: NDArray[np.float64]) -> NDArray[np.float64]:
        return amplitude * omega * np.cos(omega * t)

    t_end = period * n_periods
    sol = solve_ivp(
        lambda t, z: np.atleast_1d(law.state_derivative(velocity(t), z)),
        (0.0, t_end),
        np.zeros(law.n_states),
        method="LSODA",
        rtol=rtol,
        atol=1e-9 * law.state_scale,
        dense_output=True,
        max_step=period / 200,
    )
    t = np.linspace(t_end - period, t_end, points)
    z = sol.sol(t)
    states = z.T if law.n_states > 1 else z[0]
    v = velocity(t)
    return ImposedMotion(amplitude * np.sin(omega * t), v, np.asarray(law.force(v, states)))


def imposed_path(
    law: DynamicFrictionLaw, waypoints: ArrayLike, *, speed: float = 1e-5, points: int = 241, rtol: float = 1e-11
) -> list[ImposedMotion]:
    """The force of ``law`` while x runs from 0 through ``waypoints`` at the constant speed |v|.

    One segment per waypoint, from a relaxed state at x = 0; each segment is integrated with
    LSODA (atol = 1e-14 ``law.state_scale``) and continues from the state where the previous
    one ended. Far below the Stribeck velocity (``speed`` << v_S) the force is a function of
    the displacement history alone: the loops of the pre-sliding regime, inner loops and
    return-point memory included (Al-Bender et al. 2005 for GMS).

    Parameters
    ----------
    law : DynamicFrictionLaw
    waypoints : sequence of float
        Turning points [m (rad)], finite, each different from the one before (the first
        from 0).
    speed : float, optional
        |v| [m/s (rad/s)], > 0.
    points : int, optional
        Samples per segment, >= 2.
    rtol : float, optional
        Relative tolerance of the integration, > 0.

    Returns
    -------
    list of ImposedMotion
        One per segment: x from its start to its waypoint, v = ±speed, F(v, z).
    """
    from scipy.integrate import solve_ivp

    law = _check_law(law)
    speed = check_scalar("speed", speed, check_positive)
    points = check_int("points", points, low=2)
    rtol = check_scalar("rtol", rtol, check_positive)
    points_x = as_float_array("waypoints", waypoints)
    if points_x.ndim != 1:
        raise ValueError(f"waypoints must be a 1-D sequence of positions, got shape {points_x.shape}")
    turning_points = [float(w) for w in points_x]
    z = np.zeros(law.n_states)
    x_start, segments = 0.0, []
    for i, x_end in enumerate(turning_points):
        if x_end == x_start:
            raise ValueError(f"waypoints[{i}] must differ from the point before it, got {x_end!r} twice")
        v = speed * math.copysign(1.0, x_end - x_start)
        duration = abs(x_end - x_start) / speed
        t = np.linspace(0.0, duration, points)
        sol = solve_ivp(
            lambda _t, state, v=v: np.atleast_1d(law.state_derivative(v, state)),  # this segment's v
            (0.0, duration),
            z,
            method="LSODA",
            t_eval=t,
            rtol=rtol,
            atol=1e-14 * law.state_scale,
        )
        states = sol.y.T if law.n_states > 1 else sol.y[0]
        segments.append(ImposedMotion(x_start + v * t, np.full(points, v), np.asarray(law.force(v, states))))
        z, x_start = sol.y[:, -1], x_end
    return segments
