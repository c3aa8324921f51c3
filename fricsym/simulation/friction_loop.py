"""Sampled-data positioning loop with any friction law of ``fricsym.friction``.

Model (thesis Eqs. 2.21/2.22 and 2.28 with a general friction law)::

    m x'' = -F_friction + f_u,j,   f_u,j = -k_p x(t_{j-d}),   t in [t_j, t_j + t_s),

with a zero-order hold and d ∈ {0, 1} sample delay: the loop of a ``SampledOscillator``
(m, k_p, t_s, delay) whose friction is ``law``. Called as every simulator,
``simulate_friction_loop(sys, x0, v0=0.0, *, law, n_samples, ...)``; the result has the
trajectory vocabulary of ``fricsym.results.TrajectoryProtocol``. The held force jumps at
every sampling instant, so each period is integrated on its own:

* smooth and dynamic laws (``Viscous``, ``SmoothCoulomb``, ``Dahl``, ``LuGre``):
  ``scipy.integrate.solve_ivp`` over one sampling period at a time (stiff-capable
  LSODA by default: stiff bristles and small tanh widths make the system stiff);
* discontinuous laws (``Coulomb``, ``Stiction``, ``Stribeck``, ``Karnopp``): a mode
  machine. One smooth piece (fixed direction of motion) is integrated until the next
  sampling instant or a terminal velocity event (v = 0, approached from the moving
  side; for Karnopp the band edge |v| = D_v); at rest the body sticks while the held
  force is within the break-away force, else it restarts in the direction of the force.
  Never a fixed-step integration across the discontinuity.

No sympy here.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import cast

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.integrate import solve_ivp

from .._validation import (
    check_choice,
    check_finite,
    check_initial,
    check_int,
    check_open_interval,
    check_positive,
    check_scalar,
)
from ..core.period import DIVERGENCE_FACTOR
from ..friction import DynamicFrictionLaw, FrictionLaw, Karnopp, StaticFrictionLaw
from ..results import NOT_REACHED, result_dataclass
from .system import SampledOscillator, check_system

__all__ = [
    "FrictionLoopResult",
    "simulate_friction_loop",
    "friction_loop_grows",
    "critical_initial_position_friction_loop",
    "critical_viscous_damping",
]


# More velocity events than this in one period means a chattering (ill-posed) setup.
_MAX_EVENTS_PER_PERIOD = 50


_SOLVE_IVP_METHODS = ("RK45", "RK23", "DOP853", "Radau", "BDF", "LSODA")


@result_dataclass
class FrictionLoopResult:
    """Result of ``simulate_friction_loop``, in the package's trajectory vocabulary.

    Attributes
    ----------
    system : SampledOscillator
        The simulated loop (its friction replaced by ``law``).
    t, x, v : ndarray, shape (n_samples + 1,)
        Sampling instants t_j = j t_s [s], sampled position x_j [m] and velocity v_j [m/s].
    control_force : ndarray, shape (n_samples,)
        Held control force f_u,j = -k_p x_{j-d} [N] applied on [t_j, t_{j+1}).
    x_prev : float
        The held pre-start sample x_{-1} [m] (used by the first period when delay = 1).
    z : ndarray or None, shape (n_samples + 1, n_states)
        Sampled internal friction state [m] for the dynamic laws, else None.
    t_dense, x_dense, v_dense : ndarray
        Dense time history for plots (``dense_per_sample`` points per period plus every
        velocity event), sorted in time; an integrator's output, not exact, so the result
        has no ``dense()``.
    stopped : bool
        True when the body came to rest for good (discontinuous laws only: v = 0 at a
        sampling instant with every force still to be applied within the break-away
        force). Smooth and dynamic laws never stop exactly.
    stop_index : int
        The sampling instant j at which the rest for good was established: x stays x_j and
        v stays 0 from there on (``NOT_REACHED`` unless ``stopped``).
    stop_time : float
        Time [s] at which the final rest began, at or before t[stop_index] (``inf``
        unless ``stopped``).
    law : FrictionLaw
        The friction law simulated.
    diverged, diverge_index : bool, int (properties)
        The first sample j with max(|x_j|, |v_j|/omega_loop) above ``DIVERGENCE_FACTOR``
        times the initial scale max(|x0|, |v0|/omega_loop, f_level/k_p) (|x_prev| included
        with delay = 1; f_level the law's static or Coulomb force, 0 for a law without
        one), the default bound of ``simulate``; ``NOT_REACHED`` if none. The run is
        followed past it.
    """

    system: SampledOscillator
    t: NDArray[np.float64]
    x: NDArray[np.float64]
    v: NDArray[np.float64]
    control_force: NDArray[np.float64]
    x_prev: float
    z: NDArray[np.float64] | None
    t_dense: NDArray[np.float64]
    x_dense: NDArray[np.float64]
    v_dense: NDArray[np.float64]
    stopped: bool
    stop_index: int
    stop_time: float
    law: FrictionLaw

    @property
    def n_samples(self) -> int:
        """Number of simulated sampling periods."""
        return len(self.t) - 1

    @property
    def diverge_index(self) -> int:
        """First sample index past the divergence bound (see the class), ``NOT_REACHED`` if none."""
        sys = self.system
        omega = sys.omega_loop
        scale = max(abs(self.x[0]), abs(self.v[0]) / omega, _friction_level(self.law) / sys.k_p)
        if sys.delay == 1:
            scale = max(scale, abs(self.x_prev))
        size = np.maximum(np.abs(self.x), np.abs(self.v) / omega)
        past = np.flatnonzero(~(size <= DIVERGENCE_FACTOR * scale))  # "not <=" also catches NaN
        return int(past[0]) if past.size else NOT_REACHED

    @property
    def diverged(self) -> bool:
        """True when the run passed the divergence bound (``diverge_index``)."""
        return self.diverge_index != NOT_REACHED


def _friction_level(law: FrictionLaw) -> float:
    """The law's static force f_S, else its Coulomb force f_C, else 0 [N]: its force scale."""
    return getattr(law, "f_S", getattr(law, "f_C", 0.0))


#: the system's features this loop does not model: name -> its value in a plain loop
_NOT_MODELLED = {"b": 0.0, "k": 0.0, "k_d": 0.0, "k_i": 0.0, "latency": 0.0, "quantum": 0.0}


def _check_loop_system(sys: object) -> None:
    """``sys`` must be a ``SampledOscillator`` whose loop this module models (m, k_p, t_s, delay)."""
    check_system(sys)
    for name, plain in _NOT_MODELLED.items():
        if getattr(sys, name) != plain:
            raise ValueError(
                f"sys.{name} must be {plain:g}: simulate_friction_loop models m, k_p, t_s and delay "
                f"(the friction comes from law=); use simulate or simulate_reference for {sys!r}"
            )


def simulate_friction_loop(
    sys: SampledOscillator,
    x0: float,
    v0: float = 0.0,
    *,
    law: FrictionLaw,
    n_samples: int,
    x_prev: float | None = None,
    z0: ArrayLike | None = None,
    dense_per_sample: int = 16,
    method: str | None = None,
    rtol: float = 1e-10,
) -> FrictionLoopResult:
    """Simulate the sampled P-controlled positioning loop of ``sys`` with the friction law ``law``.

    Parameters
    ----------
    sys : SampledOscillator
        The loop: mass m [kg] (J [kg m²] for a rotating axis), gain k_p [N/m], sampling time
        t_s [s] and delay d in {0, 1} (thesis Eq. 2.22 for 0, Eq. 2.21 for 1). Its friction
        f_C, f_S is replaced by ``law``; a system with b, k, k_d, k_i, a latency or a quantum
        is refused (ValueError), as this loop does not model them.
    x0, v0 : float
        Initial position x(0) [m] and velocity v(0) [m/s].
    law : FrictionLaw
        Any law of ``fricsym.friction``.
    n_samples : int
        Number of sampling periods simulated, >= 1.
    x_prev : float, optional
        With delay = 1 the held sample x_{-1} [m] used by the first period (default x0: the
        body rested at x0 before the start), as in ``fricsym.simulate``.
    z0 : float or array_like, optional
        Initial internal state [m] of a dynamic law (default 0: relaxed bristles).
    dense_per_sample : int
        Dense-output points per sampling period, >= 1.
    method : str, optional
        ``solve_ivp`` method for the smooth/dynamic laws (default "LSODA"), one of RK45,
        RK23, DOP853, Radau, BDF, LSODA; the discontinuous laws always use "RK45" on their
        smooth pieces.
    rtol : float
        Relative tolerance of the integrator, 0 < rtol < 1; absolute tolerances are
        ``1e-3 rtol`` times the problem's position, velocity and bristle scales.

    Returns
    -------
    FrictionLoopResult
    """
    _check_loop_system(sys)
    if not isinstance(law, FrictionLaw):
        raise TypeError(f"law must be a friction law from fricsym.friction, got {type(law).__name__}")
    m, k_p, t_s, delay = sys.m, sys.k_p, sys.t_s, sys.delay
    x0, v0, x_prev, _ = check_initial(sys, x0, v0, x_prev, None)
    n_samples = check_int("n_samples", n_samples, low=1)
    dense_per_sample = check_int("dense_per_sample", dense_per_sample, low=1)
    if method is not None:
        check_choice("method", method, _SOLVE_IVP_METHODS)
    rtol = check_open_interval("rtol", check_scalar("rtol", rtol), 0.0, 1.0)

    force_scale = _friction_level(law)
    x_scale = max(
        abs(x0), abs(x_prev), abs(v0) * t_s, force_scale * t_s**2 / m, force_scale / k_p if k_p > 0 else 0.0, 1e-300
    )
    v_scale = max(abs(v0), x_scale * max(math.sqrt(k_p / m), 1.0 / t_s))
    setup = _Setup(sys, law, m, k_p, t_s, delay, dense_per_sample, rtol, x_scale, v_scale)

    if isinstance(law, DynamicFrictionLaw):
        z_start = np.zeros(law.n_states) if z0 is None else np.atleast_1d(np.asarray(check_finite("z0", z0), float))
        if z_start.shape != (law.n_states,):
            raise ValueError(f"z0 must hold {law.n_states} value(s), got shape {z_start.shape}")
        return _simulate_smooth(setup, x0, v0, x_prev, z_start, n_samples, method or "LSODA")
    if z0 is not None:
        raise ValueError(f"z0 is only meaningful for dynamic friction laws, not {type(law).__name__}")
    if not isinstance(law, StaticFrictionLaw):
        raise TypeError(f"unsupported friction law {type(law).__name__}")
    if law.is_smooth:
        return _simulate_smooth(setup, x0, v0, x_prev, None, n_samples, method or "LSODA")
    return _simulate_mode_machine(setup, x0, v0, x_prev, n_samples)


@dataclass(frozen=True)
class _Setup:
    system: SampledOscillator
    law: FrictionLaw
    m: float
    k_p: float
    t_s: float
    delay: int
    dense_per_sample: int
    rtol: float
    x_scale: float
    v_scale: float

    def atol(self, z_scale: float | None = None) -> NDArray[np.float64]:
        scales = [self.x_scale, self.v_scale] + ([] if z_scale is None else [z_scale])
        return 1e-3 * self.rtol * np.array(scales)

    def held_force(self, x_samples: list[float], j: int, x_prev: float) -> float:
        """f_u,j = -k_p x_{j-d}."""
        index = j - self.delay
        return -self.k_p * (x_samples[index] if index >= 0 else x_prev)

    def dense_grid(self, t_j: float) -> NDArray[np.float64]:
        return t_j + self.t_s * np.arange(self.dense_per_sample) / self.dense_per_sample


class _Dense:
    """Collects dense (t, x, v) pieces."""

    def __init__(self) -> None:
        self.t: list[NDArray[np.float64]] = []
        self.x: list[NDArray[np.float64]] = []
        self.v: list[NDArray[np.float64]] = []

    def add(self, t: ArrayLike, x: ArrayLike, v: ArrayLike) -> None:
        self.t.append(np.atleast_1d(t))
        self.x.append(np.atleast_1d(x))
        self.v.append(np.atleast_1d(v))

    def arrays(self) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
        t, x, v = (np.concatenate(a) for a in (self.t, self.x, self.v))
        order = np.argsort(t, kind="stable")
        t, x, v = t[order], x[order], v[order]
        keep = np.concatenate([np.diff(t) > 0, [True]])  # keep the last value at a repeated time
        return t[keep], x[keep], v[keep]


def _simulate_smooth(
    setup: _Setup,
    x0: float,
    v0: float,
    x_prev: float,
    z0: NDArray[np.float64] | None,
    n_samples: int,
    method: str,
) -> FrictionLoopResult:
    law, m, t_s = setup.law, setup.m, setup.t_s
    dynamic = z0 is not None
    rhs: Callable[[float, NDArray[np.float64], float], ArrayLike]
    y: NDArray[np.float64]
    if z0 is not None:
        dynamic_law = cast(DynamicFrictionLaw, law)  # z0 is given for the dynamic laws only
        n_z = dynamic_law.n_states

        def rhs(_t: float, y: NDArray[np.float64], f_u: float) -> NDArray[np.float64]:
            v, z = y[1], y[2:]
            rate, friction = dynamic_law.state_derivative_and_force(v, z)
            return np.concatenate(([v, (f_u - friction) / m], rate))

        y = np.concatenate(([x0, v0], z0))
        atol = np.concatenate((setup.atol()[:2], np.full(n_z, 1e-3 * setup.rtol * dynamic_law.state_scale)))
    else:
        smooth_law = cast(StaticFrictionLaw, law)  # a smooth static law without a state

        def rhs(_t: float, y: NDArray[np.float64], f_u: float) -> list[float]:
            return [y[1], (f_u - float(smooth_law.kinetic_force(y[1], 1.0))) / m]

        y = np.array([x0, v0])
        atol = setup.atol()

    times = t_s * np.arange(n_samples + 1, dtype=np.float64)
    samples = np.empty((n_samples + 1, y.size))
    samples[0] = y
    forces = np.empty(n_samples)
    dense = _Dense()
    for j in range(n_samples):
        f_u = setup.held_force(list(samples[: j + 1, 0]), j, x_prev)
        forces[j] = f_u
        sol = solve_ivp(
            rhs, (times[j], times[j + 1]), y, method=method, args=(f_u,), rtol=setup.rtol, atol=atol, dense_output=True
        )
        if not sol.success:
            raise RuntimeError(f"solve_ivp failed in sampling period {j}: {sol.message}")
        y = sol.y[:, -1]
        samples[j + 1] = y
        grid = setup.dense_grid(times[j])
        y_grid = sol.sol(grid)
        dense.add(grid, y_grid[0], y_grid[1])
    dense.add(times[-1], samples[-1, 0], samples[-1, 1])
    t_dense, x_dense, v_dense = dense.arrays()
    return FrictionLoopResult(
        system=setup.system,
        t=times,
        x=samples[:, 0].copy(),
        v=samples[:, 1].copy(),
        control_force=forces,
        x_prev=x_prev,
        z=samples[:, 2:].copy() if dynamic else None,
        t_dense=t_dense,
        x_dense=x_dense,
        v_dense=v_dense,
        stopped=False,
        stop_index=NOT_REACHED,
        stop_time=math.inf,
        law=law,
    )


def _simulate_mode_machine(setup: _Setup, x0: float, v0: float, x_prev: float, n_samples: int) -> FrictionLoopResult:
    m, t_s = setup.m, setup.t_s
    law = cast(StaticFrictionLaw, setup.law)  # the set-valued static laws come here
    karnopp = isinstance(law, Karnopp)
    f_break = law.breakaway_force
    atol = setup.atol()

    def integrate(
        t0: float,
        x: float,
        v: float,
        t_end: float,
        acceleration: Callable[[float], float | NDArray[np.float64]],
        event_velocity: float,
        event_direction: float,
    ) -> tuple[float, float, float, bool, Callable[[NDArray[np.float64]], NDArray[np.float64]]]:
        """One smooth piece; stops at t_end or when v reaches event_velocity."""

        def rhs(_t: float, y: NDArray[np.float64]) -> list[float | NDArray[np.float64]]:
            return [y[1], acceleration(y[1])]

        def event(_t: float, y: NDArray[np.float64]) -> float:
            return y[1] - event_velocity

        # solve_ivp reads these attributes off the event function; mypy allows no function attributes
        event.terminal = True  # type: ignore[attr-defined]
        event.direction = event_direction  # type: ignore[attr-defined]
        sol = solve_ivp(
            rhs, (t0, t_end), [x, v], method="RK45", events=event, rtol=setup.rtol, atol=atol, dense_output=True
        )
        if not sol.success:
            raise RuntimeError(f"solve_ivp failed on a sliding piece from t = {t0!r}: {sol.message}")
        hit = sol.status == 1
        if hit:
            t1, (x1, _v1) = sol.t_events[0][0], sol.y_events[0][0]
            v1 = event_velocity  # exact, so the next mode starts on the switching surface
        else:
            t1, x1, v1 = sol.t[-1], sol.y[0, -1], sol.y[1, -1]
        return t1, x1, v1, hit, sol.sol

    times = t_s * np.arange(n_samples + 1, dtype=np.float64)
    xs, vs = [x0], [v0]
    forces = np.empty(n_samples)
    dense = _Dense()
    # Modes: "rest" (v = 0), "slide" (v ≠ 0 outside any band), "band" (Karnopp, |v| < D_v).
    if v0 == 0:
        mode = "rest"
    elif isinstance(law, Karnopp) and abs(v0) < law.D_v:
        mode = "band"
    else:
        mode = "slide"
    rest_since = 0.0 if mode == "rest" else math.nan
    stopped, stop_index = False, NOT_REACHED
    x, v = x0, v0

    # the accelerations of the pieces, bound to the held force and the direction of each piece
    def sliding(f_u: float, direction: float) -> Callable[[float], NDArray[np.float64]]:
        return lambda vel: (f_u - law.kinetic_force(vel, direction)) / m

    def in_band(f_u: float, direction: float, f_S: float) -> Callable[[float], float]:
        return lambda _vel: (f_u - f_S * direction) / m

    def at_rest_for_good(j: int) -> bool:
        """At rest at t_j, and every force still to come (from x_{j-d} .. x_j) is holdable."""
        upcoming = [xs[i] if i >= 0 else x_prev for i in range(j - setup.delay, j + 1)]
        return mode == "rest" and all(abs(setup.k_p * xi) <= f_break for xi in upcoming)

    for j in range(n_samples):
        f_u = setup.held_force(xs, j, x_prev)
        forces[j] = f_u
        if at_rest_for_good(j):
            stopped, stop_index = True, j
            forces[j + 1 :] = -setup.k_p * x
            xs.extend([x] * (n_samples - j))
            vs.extend([0.0] * (n_samples - j))
            dense.add(times[j:], np.full(n_samples + 1 - j, x), np.zeros(n_samples + 1 - j))
            break
        t, t_end = times[j], times[j + 1]
        grid = setup.dense_grid(t)
        for _event in range(_MAX_EVENTS_PER_PERIOD):
            piece_start = t
            if mode == "rest":
                if abs(f_u) <= f_break:
                    inside = grid[grid >= t]
                    dense.add(np.concatenate(([t], inside)), np.full(inside.size + 1, x), np.zeros(inside.size + 1))
                    t = t_end
                    break
                mode = "band" if karnopp else "slide"
                direction = 1.0 if f_u > 0 else -1.0
                if mode == "slide":
                    rest_since = math.nan
                    t1, x1, v1, hit, piece = integrate(
                        t,
                        x,
                        0.0,
                        t_end,
                        sliding(f_u, direction),
                        0.0,
                        -direction,
                    )
                    mode = "rest" if hit else "slide"
                else:
                    continue
            elif mode == "band":
                if abs(f_u) <= f_break:
                    # Karnopp: a velocity inside the band under a holdable force is rest.
                    v = 0.0
                    mode = "rest"
                    if math.isnan(rest_since):
                        rest_since = t
                    continue
                rest_since = math.nan
                direction = 1.0 if f_u > 0 else -1.0
                band_law = cast(Karnopp, law)  # the band is Karnopp's only
                t1, x1, v1, hit, piece = integrate(
                    t, x, v, t_end, in_band(f_u, direction, band_law.f_S), direction * band_law.D_v, direction
                )
                mode = "slide" if hit else "band"
            else:
                direction = 1.0 if v > 0 else -1.0
                target = direction * law.D_v if isinstance(law, Karnopp) else 0.0
                t1, x1, v1, hit, piece = integrate(t, x, v, t_end, sliding(f_u, direction), target, -direction)
                if hit:
                    mode = "band" if karnopp else "rest"
            inside = grid[(grid > piece_start) & (grid < t1)]
            y_inside = piece(inside) if inside.size else np.empty((2, 0))
            dense.add(
                np.concatenate(([piece_start], inside)),
                np.concatenate(([x], y_inside[0])),
                np.concatenate(([v], y_inside[1])),
            )
            t, x, v = t1, x1, v1
            if mode == "rest":
                v = 0.0
                rest_since = t
            if not hit:
                break
        else:
            raise RuntimeError(
                f"more than {_MAX_EVENTS_PER_PERIOD} velocity events in sampling period {j}: the motion "
                "chatters on a switching surface (e.g. a Karnopp band edge with viscous friction)"
            )
        xs.append(x)
        vs.append(v)
    else:
        dense.add(times[-1], x, v)
        stopped = at_rest_for_good(n_samples)
        stop_index = n_samples if stopped else NOT_REACHED

    t_dense, x_dense, v_dense = dense.arrays()
    return FrictionLoopResult(
        system=setup.system,
        t=times,
        x=np.array(xs),
        v=np.array(vs),
        control_force=forces,
        x_prev=x_prev,
        z=None,
        t_dense=t_dense,
        x_dense=x_dense,
        v_dense=v_dense,
        stopped=stopped,
        stop_index=stop_index,
        stop_time=rest_since if stopped else math.inf,
        law=law,
    )


def friction_loop_grows(
    sys: SampledOscillator, x0: float, *, law: FrictionLaw, n_samples: int, rtol: float = 1e-10
) -> bool:
    """Does the loop started at rest at ``x0`` grow? (For bisecting the critical position.)

    A run of ``n_samples`` periods from (x0, 0) *grows* when the largest |x| of its dense
    output over the last half period π sqrt(m/k_p) of the frictionless oscillator exceeds
    |x0|; a run that stops does not grow. Near the critical initial position (the unstable
    limit cycle of thesis §3.3) a run decays or grows slowly, so the horizon must cover
    enough half cycles for the chosen resolution; this criterion is the notebooks' (Ch. 1),
    not a proof of divergence.

    Parameters
    ----------
    sys, law, n_samples, rtol
        As in :func:`simulate_friction_loop`.
    x0 : float
        Initial position x(0) [m], the body at rest (v0 = 0).

    Returns
    -------
    bool
    """
    run = simulate_friction_loop(sys, x0, law=law, n_samples=n_samples, rtol=rtol)
    if run.stopped:
        return False
    last = run.t_dense >= run.t_dense[-1] - math.pi * math.sqrt(sys.m / sys.k_p)
    return bool(np.max(np.abs(run.x_dense[last])) > abs(x0))


def critical_initial_position_friction_loop(
    sys: SampledOscillator,
    *,
    law: FrictionLaw,
    low: float,
    high: float,
    n_samples: int,
    steps: int = 20,
    rtol: float = 1e-10,
) -> tuple[float, float]:
    """Bracket of the critical initial position of the loop ``sys`` under ``law``, by bisection.

    The start at rest x0 = ``low`` must decay and x0 = ``high`` must grow (the criterion of
    :func:`friction_loop_grows`); the bracket is halved ``steps`` times, so its width is
    (high - low)/2**steps. With a set-valued law and a long enough horizon the bracket holds
    the boundary between stopping and growing starts (thesis §3.3; for Coulomb friction
    ``fricsym.analysis.critical_initial_position`` gives it exactly). Only a boundary inside
    [low, high] is found: a set of growing starts need not be an interval.

    Parameters
    ----------
    sys, law, n_samples, rtol
        As in :func:`simulate_friction_loop`.
    low, high : float
        Initial bracket [m], 0 < low < high.
    steps : int, optional
        Number of halvings, >= 0.

    Returns
    -------
    (decays, grows) : tuple of float
        [m]: the start ``decays`` decays, ``grows`` grows, grows - decays = (high - low)/2**steps.

    Raises
    ------
    ValueError
        If ``low`` does not decay or ``high`` does not grow (naming it), or for bad input.
    """
    _check_loop_system(sys)
    low = check_scalar("low", low, check_positive)
    high = check_scalar("high", high, check_positive)
    if not high > low:
        raise ValueError(f"high must be > low = {low!r}, got {high!r}")
    steps = check_int("steps", steps, low=0)

    def grows(x0: float) -> bool:
        return friction_loop_grows(sys, x0, law=law, n_samples=n_samples, rtol=rtol)

    if grows(low):
        raise ValueError(f"low must be a start that decays (lower the bracket), got low = {low!r}, which grows")
    if not grows(high):
        raise ValueError(f"high must be a start that grows (raise the bracket or n_samples), got high = {high!r}")
    for _ in range(steps):
        middle = 0.5 * (low + high)
        low, high = (low, middle) if grows(middle) else (middle, high)
    return low, high


def critical_viscous_damping(sys: SampledOscillator) -> float:
    """b* [N s/m (N m s/rad)]: the least viscous damping that makes the frictionless loop stable.

    The loop m x'' + b x' = -k_p x(t_j) (P control, zero-order hold, no delay, no spring) is
    stable iff p = k_p t_s²/m lies below the Neimark–Sacker gain p_NS(δ), δ = b t_s/m (derived
    here for §5.1, ``fricsym.formulas.neimark_sacker_gain``), which increases with δ; b* solves
    p_NS(b* t_s/m) = p. Valid while p_NS binds, i.e. δ* < 3.7208 (beyond it the flip gain
    limits; see ``fricsym.formulas.flip_gain``). Friction plays no part: with a ``Viscous``
    law of b > b* the loop of :func:`simulate_friction_loop` decays from every start, below
    b* it grows from every start.

    Parameters
    ----------
    sys : SampledOscillator
        k = 0, b = 0 (the damping is the unknown), delay = 0.

    Returns
    -------
    float
        b* > 0, to a relative 1e-12.
    """
    from scipy.optimize import brentq

    from ..formulas import neimark_sacker_gain

    _check_loop_system(sys)  # also k = 0 and b = 0
    if sys.delay != 0:
        raise ValueError(f"sys.delay must be 0 (p_NS is the gain limit without delay), got {sys.delay!r}")
    scale = sys.m / sys.t_s  # b = scale * delta

    def excess(delta: float) -> float:
        return float(neimark_sacker_gain(delta)) - sys.p

    high = 1.0
    while excess(high) <= 0:  # p_NS(delta) ~ 2 delta: a few doublings at most
        if high == _NS_BINDS_BELOW:
            raise ValueError(
                f"sys.p must be below p_NS({_NS_BINDS_BELOW}) = {neimark_sacker_gain(high):.6g} "
                f"(beyond it the flip gain limits the damped loop), got {sys.p!r}"
            )
        high = min(2.0 * high, _NS_BINDS_BELOW)
    return scale * brentq(excess, 0.0, high, xtol=1e-14 * high, rtol=1e-12)


_NS_BINDS_BELOW = 3.7208  # delta at which the flip gain takes over from p_NS (fricsym.formulas.flip_gain)
