"""The sampled oscillator in MuJoCo: an outside check of the exact model.

MuJoCo (https://mujoco.org) is the physics engine most roboticists use to simulate
digitally controlled joints. There, Coulomb friction on a joint is its ``frictionloss``:
not a set-valued law but a *soft constraint*, solved at every physics step, whose force
is bounded by f_C and which, inside that bound, only drives the joint velocity towards
zero with a time constant and an impedance (``solreffriction``, ``solimpfriction``).
This module builds the MuJoCo model of a :class:`fricsym.SampledOscillator`, runs its
sampled controller from Python, and returns the run in fricsym's result vocabulary, so
that the exact simulator (``fs.simulate``) and MuJoCo can be compared sample by sample.

The model (thesis Eqs. 2.21/2.22/2.28 with damping, stiffness and the controller of the
API)::

    m x'' + b x' + k x + F_fric = f_u,j   on [t_j + latency, t_{j+1} + latency),
    f_u,j = -k_p y_{j-d} - k_d v_{j-d} - k_i I_{j-d},   y_j = q(x_j),   I_j = t_s sum_{i<=j} y_i,

* a ``slide`` joint (translation, m = mass [kg]) or a ``hinge`` (rotation, m = moment of
  inertia J [kg m^2]; x is then the angle [rad]);
* the joint's ``frictionloss`` = f_C, ``damping`` = b, ``stiffness`` = k (spring at 0);
* a ``motor`` actuator (gear 1): ``ctrl`` is the held force f_u,j [N] (torque [N m]);
* the controller runs in Python once per sampling period t_s; between samples MuJoCo
  takes ``substeps`` physics steps of t_s/substeps under the held ``ctrl`` (ZOH). The
  gains k_i, the latency and the quantum q are read from the system when it has them
  (``getattr(sys, "k_i", 0.0)`` ...), so this module runs P/PD/PI control, the unit
  delay d in {0, 1}, a latency (a multiple of the physics step) and a mid-riser
  quantiser q(x) = quantum (floor(x/quantum) + 1/2).

What "at rest" means in MuJoCo
------------------------------
The exact model sticks: v = 0 exactly once the held force is within the friction
bound. MuJoCo's soft constraint never holds the joint exactly; it *creeps* while the
constraint force is inside its bound. A run is taken to rest from sample j on when, at
every later sample up to the horizon, (i) MuJoCo's friction constraint force is inside
its bound f_C under the force applied right after that sample (the constraint holds the
joint; it is not sliding at f_C), and (ii) every force acting in the coming period
passes the exact model's stick test |f_u - k x_j| <= f_C. So a MuJoCo run "stops" when
it enters the stick band for good, while its position may still creep.

Agreement (measured in ``tests/test_peers_mujoco.py`` and notebook 08, on the disk of
Fig. 2.10): without friction, RK4 gives the exact ZOH map to rounding. With the stiffest
friction constraint (``stiff_friction``: time constant 2 h, impedance 0.9999) and RK4 the
sampled states converge to ``fs.simulate``'s like h (2.5e-3 x0 at h = t_s/100) and the
critical position is the exact one to 2e-4 (relative). MuJoCo's default constraint
(20 ms) puts it 1.4 % low at every h; its default semi-implicit Euler at h = 2 ms, 23 %
high.

Divergence: as ``fs.simulate``, a run ends as diverged at the first sample with
max(|x_j|, |v_j|/omega_loop) > divergence_factor * max(|x0|, |v0|/omega_loop, f0) (the held
sample included), or with a non-finite state; the arrays are then truncated there.

MuJoCo is imported on first use (the ``mujoco`` extra); importing this module does not
need it. No sympy here.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from types import ModuleType
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .._validation import (
    as_float_array,
    check_choice,
    check_int,
    check_positive,
    check_rtol,
    check_scalar,
)
from ..analysis.search import narrow_bracket
from ..core.period import quantise
from ..core.period import sticks as _core_sticks
from ..results import NOT_REACHED, result_dataclass
from ..simulation.system import SampledOscillator
from ..simulation.system import check_system as _check_system


def sticks(sys: SampledOscillator, f_u: float, x: float) -> bool:
    """The core's stick test |f_u - k x| <= f_C (within its tolerance) for the system ``sys``."""
    return _core_sticks(f_u, x, sys.k, sys.f_C)


__all__ = [
    "DIVERGENCE_FACTOR",
    "INTEGRATORS",
    "JOINTS",
    "NOT_REACHED",
    "STIFF_SOLIMP",
    "MujocoSettings",
    "PeerBoundary",
    "PeerTrajectory",
    "critical_initial_position",
    "friction_law",
    "mjcf",
    "simulate",
    "stiff_friction",
]

JOINTS = ("slide", "hinge")
"""Joint types: a translation (m is a mass) or a rotation about z (m is J)."""

INTEGRATORS = ("Euler", "RK4", "implicit", "implicitfast")
"""MuJoCo's integrators (``mjtIntegrator``); MuJoCo's default is the semi-implicit Euler."""

DIVERGENCE_FACTOR = 1e3
"""Default growth factor of the divergence test of :func:`simulate` (as ``fs.simulate_batch``)."""

BOUNDARY_DIVERGENCE_FACTOR = 10.0
"""Default growth factor in :func:`critical_initial_position`: a run that has grown
tenfold lies far outside the escape region of the exact loop (about 1.6 x0_crit for small
p, ``fs.analysis.escape_radius``) and is counted as not at rest without running on."""

MUJOCO_DEFAULT_SOLREF = (0.02, 1.0)
"""MuJoCo's default ``solreffriction``: time constant 20 ms, damping ratio 1."""

MUJOCO_DEFAULT_SOLIMP = (0.9, 0.95, 0.001, 0.5, 2.0)
"""MuJoCo's default ``solimpfriction`` (d0, d_width, width, midpoint, power)."""

STIFF_SOLIMP = (0.9999, 0.9999, 0.001, 0.5, 2.0)
"""The stiffest impedance MuJoCo accepts (d = mjMAXIMP = 0.9999 everywhere)."""

_IMPEDANCE_RANGE = (1e-4, 0.9999)  # mjMINIMP, mjMAXIMP: MuJoCo clamps d to this range
_SATURATION_RTOL = 1e-9  # a sliding joint's friction force equals f_C to rounding


def _mujoco() -> ModuleType:
    try:
        import mujoco
    except ImportError as exc:  # pragma: no cover - exercised only without the extra
        raise ImportError("fricsym.peers.mujoco needs MuJoCo: pip install fricsym[mujoco]") from exc
    return mujoco


# --------------------------------------------------------------------------- settings
def _float_tuple(name: str, value: ArrayLike, lengths: tuple[int, ...], description: str) -> tuple[float, ...]:
    if isinstance(value, (str, bytes)):
        raise TypeError(f"{name} must be {description}, got the string {value!r}")
    arr = as_float_array(name, value)
    if arr.ndim != 1 or arr.shape[0] not in lengths:
        raise ValueError(f"{name} must be {description}, got {value!r}")
    return tuple(float(a) for a in arr)


@dataclass(frozen=True)
class MujocoSettings:
    """How MuJoCo simulates the sampled loop (validated; stored in every result).

    Parameters
    ----------
    substeps : int
        Physics steps per sampling period, 1 <= substeps; the physics step is
        h = t_s/substeps [s] (MuJoCo's ``timestep``).
    joint : {"slide", "hinge"}
        Translation (x [m], m a mass) or rotation (x [rad], m a moment of inertia).
    integrator : {"Euler", "RK4", "implicit", "implicitfast"}
        MuJoCo's integrator (its default is the semi-implicit "Euler").
    solreffriction : (float, float) or None
        The friction constraint's reference (time constant [s], damping ratio [-]) when
        both are > 0, or (-stiffness, -damping) when both are <= 0; None: MuJoCo's
        default (0.02, 1). MuJoCo raises a time constant below 2 h to 2 h (its
        ``refsafe`` flag); ``timeconst`` reports the value in effect.
    solimpfriction : tuple of 3 or 5 floats or None
        The impedance (d0, d_width, width[, midpoint, power]), 1e-4 <= d <= 0.9999;
        None: MuJoCo's default (0.9, 0.95, 0.001, 0.5, 2). For a joint's friction loss
        the constraint has no position error, so d = d0 applies.
    noslip_iterations : int
        Iterations of MuJoCo's noslip post-processor (0 = off, MuJoCo's default), >= 0;
        it removes the creep of the soft friction constraint.
    """

    substeps: int
    joint: str = "slide"
    integrator: str = "Euler"
    solreffriction: Sequence[float] | None = None
    solimpfriction: Sequence[float] | None = None
    noslip_iterations: int = 0

    def __post_init__(self) -> None:
        check: dict[str, object] = {
            "substeps": check_int("substeps", self.substeps, 1),
            "joint": check_choice("joint", self.joint, JOINTS),
            "integrator": check_choice("integrator", self.integrator, INTEGRATORS),
            "noslip_iterations": check_int("noslip_iterations", self.noslip_iterations, 0),
        }
        if self.solreffriction is not None:
            ref = _float_tuple("solreffriction", self.solreffriction, (2,), "two numbers (timeconst, dampratio)")
            if not (all(r > 0 for r in ref) or all(r <= 0 for r in ref)):
                raise ValueError(
                    "solreffriction must be (timeconst > 0, dampratio > 0) or "
                    f"(-stiffness <= 0, -damping <= 0), got {ref!r}"
                )
            check["solreffriction"] = ref
        if self.solimpfriction is not None:
            imp = _float_tuple(
                "solimpfriction", self.solimpfriction, (3, 5), "3 or 5 numbers (d0, d_width, width[, midpoint, power])"
            )
            low, high = _IMPEDANCE_RANGE
            if not all(low <= d <= high for d in imp[:2]):
                raise ValueError(f"solimpfriction[0:2] must lie in [{low:g}, {high:g}], got {imp!r}")
            if imp[2] < 0 or (len(imp) == 5 and not (0 < imp[3] < 1 and imp[4] >= 1)):
                raise ValueError(f"solimpfriction must have width >= 0, 0 < midpoint < 1 and power >= 1, got {imp!r}")
            check["solimpfriction"] = imp
        for name, value in check.items():
            object.__setattr__(self, name, value)

    def timestep(self, sys: SampledOscillator) -> float:
        """The physics step h = t_s/substeps [s]."""
        return sys.t_s / self.substeps

    def timeconst(self, sys: SampledOscillator) -> float:
        """The friction constraint's time constant in effect [s]: max(solref[0], 2 h) (nan for direct solref)."""
        ref = MUJOCO_DEFAULT_SOLREF if self.solreffriction is None else self.solreffriction
        return max(ref[0], 2.0 * self.timestep(sys)) if ref[0] > 0 else math.nan

    def impedance(self) -> float:
        """The impedance d in effect for a joint's friction loss (d0 of solimpfriction) [-]."""
        imp = MUJOCO_DEFAULT_SOLIMP if self.solimpfriction is None else self.solimpfriction
        return imp[0]


def stiff_friction(substeps: int, **settings: Any) -> MujocoSettings:
    """Settings for the stiffest friction constraint MuJoCo allows at h = t_s/substeps.

    ``solreffriction = (1e-12, 1)`` (raised by MuJoCo to its floor, a time constant of
    2 h) and ``solimpfriction = STIFF_SOLIMP`` (impedance 0.9999); other settings as
    keywords (``integrator="RK4"`` ...).
    """
    return MujocoSettings(substeps, solreffriction=(1e-12, 1.0), solimpfriction=STIFF_SOLIMP, **settings)


def _settings(settings: MujocoSettings | None, kwargs: dict[str, Any]) -> MujocoSettings:
    if settings is not None:
        if kwargs:
            raise ValueError(f"pass either settings= or the keywords {sorted(kwargs)}, not both")
        if not isinstance(settings, MujocoSettings):
            raise ValueError(f"settings must be a MujocoSettings, got {type(settings).__name__}")
        return settings
    if "substeps" not in kwargs:
        raise ValueError("substeps (physics steps per sampling period, >= 1) is required")
    return MujocoSettings(**kwargs)


# --------------------------------------------------------------------------- the model
def _controller_parameters(sys: SampledOscillator) -> tuple[float, float, float]:
    """(k_i, latency, quantum) of the system; 0 where the system has no such parameter."""
    k_i = float(getattr(sys, "k_i", 0.0) or 0.0)
    latency = float(getattr(sys, "latency", 0.0) or 0.0)
    quantum = float(getattr(sys, "quantum", 0.0) or 0.0)
    f_S = getattr(sys, "f_S", None)
    if f_S is not None and float(f_S) != sys.f_C:
        raise ValueError(
            f"MuJoCo's frictionloss has one friction level: the system's f_S = {float(f_S)!r} "
            f"must equal f_C = {sys.f_C!r} (or be None)"
        )
    return k_i, latency, quantum


def mjcf(sys: SampledOscillator, settings: MujocoSettings | None = None, **kwargs: Any) -> str:
    """The MJCF (MuJoCo XML) model of the plant of ``sys`` under ``settings``.

    One body of mass (inertia) m on a slide (hinge) joint with ``frictionloss`` f_C,
    ``damping`` b and ``stiffness`` k, no gravity, a ``motor`` actuator of gear 1, the
    physics step t_s/substeps and the friction-constraint settings. Numbers are written
    with ``repr`` so that MuJoCo reads exactly the floats of ``sys``.
    """
    _check_system(sys)
    settings = _settings(settings, kwargs)
    r = repr
    axis = "1 0 0" if settings.joint == "slide" else "0 0 1"
    friction = ""
    if settings.solreffriction is not None:
        friction += f' solreffriction="{" ".join(r(v) for v in settings.solreffriction)}"'
    if settings.solimpfriction is not None:
        friction += f' solimpfriction="{" ".join(r(v) for v in settings.solimpfriction)}"'
    m = sys.m
    return (
        '<mujoco model="fricsym sampled oscillator">\n'
        f'  <option timestep="{r(settings.timestep(sys))}" gravity="0 0 0" '
        f'integrator="{settings.integrator}" noslip_iterations="{settings.noslip_iterations}"/>\n'
        "  <worldbody>\n"
        '    <body name="mass">\n'
        # the joint's inertia is m for both joint types (hinge about z through the centre)
        f'      <inertial pos="0 0 0" mass="{r(m)}" diaginertia="{r(m)} {r(m)} {r(m)}"/>\n'
        f'      <joint name="x" type="{settings.joint}" axis="{axis}" limited="false" '
        f'frictionloss="{r(sys.f_C)}" damping="{r(sys.b)}" stiffness="{r(sys.k)}" springref="0"'
        f"{friction}/>\n"
        "    </body>\n"
        "  </worldbody>\n"
        "  <actuator>\n"
        '    <motor name="u" joint="x" gear="1" ctrllimited="false"/>\n'
        "  </actuator>\n"
        "</mujoco>\n"
    )


# --------------------------------------------------------------------------- results
@result_dataclass
class PeerTrajectory:
    """One run of the sampled loop in MuJoCo, in fricsym's result vocabulary.

    It satisfies ``fricsym.results.TrajectoryProtocol``; it has no ``dense()``, as MuJoCo's
    motion between the samples is a numerical integration, not an exact one.

    Attributes
    ----------
    system : SampledOscillator
    t : ndarray, shape (n_samples + 1,)
        Sampling instants t_j = j t_s [s].
    x, v : ndarray, shape (n_samples + 1,)
        MuJoCo's joint position [m] (angle [rad]) and velocity at t_j.
    control_force : ndarray, shape (n_samples,)
        The held control force f_u,j [N] (torque [N m]) applied from t_j + latency.
    integral : ndarray, shape (n_samples + 1,)
        The controller's integral I_j = t_s sum_{i<=j} y_i [m s] (zero without k_i).
    friction_holds : ndarray of bool, shape (n_samples + 1,)
        At t_j MuJoCo's friction constraint is unsaturated (it holds the joint in its
        stick band) under the force applied right after t_j, and every force of the
        coming period passes the stick test |f_u - k x_j| <= f_C.
    stopped : bool
        The run rests from ``stop_index`` on (``friction_holds`` at every later sample).
    stop_index : int
        The first such sample, or ``NOT_REACHED``.
    diverged : bool
        The run passed the divergence bound; the arrays end at that sample.
    diverge_index : int
        The sample at which the bound was first exceeded, or ``NOT_REACHED``.
    x_prev, v_prev : float
        The sample held before t_0 (delay or latency).
    settings : MujocoSettings
        How MuJoCo ran it (physics step, integrator, friction constraint).
    method : str
        ``"mujoco"``.
    """

    system: SampledOscillator
    t: NDArray[np.float64]
    x: NDArray[np.float64]
    v: NDArray[np.float64]
    control_force: NDArray[np.float64]
    integral: NDArray[np.float64]
    friction_holds: NDArray[np.bool_]
    stopped: bool
    stop_index: int
    diverged: bool
    diverge_index: int
    x_prev: float
    v_prev: float
    settings: MujocoSettings = field(repr=False)
    method: str = "mujoco"

    @property
    def n_samples(self) -> int:
        """Number of simulated periods (``diverge_index`` if the run diverged)."""
        return len(self.t) - 1

    @property
    def stop_time(self) -> float:
        """t at ``stop_index`` [s], ``math.inf`` if the run did not stop."""
        return float(self.t[self.stop_index]) if self.stopped else math.inf


@dataclass(frozen=True)
class PeerBoundary:
    """The critical initial position found in MuJoCo by bisection.

    Attributes
    ----------
    critical : float
        Midpoint of the final bracket [m] (x0_crit of MuJoCo's loop).
    low, high : float
        The largest start found that comes to rest and the smallest that does not [m];
        high - low <= rtol * high.
    n_runs : int
        MuJoCo runs made (the two bracket ends included).
    n_undecided : int
        Runs that neither came to rest nor diverged within the horizon (counted as not
        at rest, as ``fs.analysis.critical_initial_position`` does).
    settings : MujocoSettings
    """

    critical: float
    low: float
    high: float
    n_runs: int
    n_undecided: int
    settings: MujocoSettings = field(repr=False)

    def __float__(self) -> float:
        return self.critical


# --------------------------------------------------------------------------- the loop
class _Controller:
    """The sampled control law (API): f_u,j = -k_p y_{j-d} - k_d v_{j-d} - k_i I_{j-d}.

    y_j = q(x_j) is the (quantised) measurement and I_j = t_s sum_{i<=j} y_i the integral;
    before t_0 the integrator is empty and the held sample (x_prev, v_prev) gives F_{-1}.
    """

    def __init__(self, sys: SampledOscillator, k_i: float, quantum: float, x_prev: float, v_prev: float) -> None:
        self.sys, self.k_i, self.quantum = sys, k_i, quantum
        self.integral = 0.0
        held = self._law(self.measure(x_prev), v_prev, 0.0)
        self.history = [held, held]  # F_{j-2}, F_{j-1}: before t_0 both are the held sample's

    def measure(self, x: float) -> float:
        return quantise(x, self.quantum)  # the core's mid-riser quantiser (x itself for quantum = 0)

    def _law(self, y: float, v: float, integral: float) -> float:
        return -self.sys.k_p * y - self.sys.k_d * v - self.k_i * integral

    def sample(self, x: float, v: float) -> tuple[float, float]:
        """Take sample j: return (f_u,j-1, held until t_j + latency, and f_u,j = F_{j-d})."""
        y = self.measure(x)
        self.integral += self.sys.t_s * y
        self.history = self.history[-2:] + [self._law(y, v, self.integral)]  # F_{j-2}, F_{j-1}, F_j
        d = self.sys.delay
        return self.history[-2 - d], self.history[-1 - d]


class _Runner:
    """A compiled MuJoCo model of one system under one set of settings, run by run."""

    def __init__(self, sys: SampledOscillator, settings: MujocoSettings) -> None:
        mj = _mujoco()
        self.mj, self.sys, self.settings = mj, sys, settings
        self.k_i, latency, self.quantum = _controller_parameters(sys)
        self.model = mj.MjModel.from_xml_string(mjcf(sys, settings))
        self.data = mj.MjData(self.model)
        h = settings.timestep(sys)
        steps = latency / h
        self.latency_steps = int(round(steps))
        if abs(steps - self.latency_steps) > 1e-9 * max(1.0, steps) or self.latency_steps > settings.substeps:
            raise ValueError(
                f"the system's latency {latency!r} s must be a multiple of the physics step "
                f"t_s/substeps = {h!r} s, at most t_s"
            )
        self.friction_type = int(mj.mjtConstraint.mjCNSTR_FRICTION_DOF)

    def _friction_holds(self, force: float) -> bool:
        """MuJoCo's friction constraint force is inside its bound f_C at the current state under ``force``.

        (The force, not ``efc_state``: MuJoCo reports a linear state for some rows whose
        force is inside the bound, so the state does not say whether the joint slides.)
        """
        mj, data = self.mj, self.data
        data.ctrl[0] = force
        mj.mj_forward(self.model, data)  # qacc_warmstart is left alone: mj_step recomputes the same
        n = data.nefc
        rows = data.efc_type[:n] == self.friction_type
        if not rows.any():
            return False
        bound = data.efc_frictionloss[:n][rows]
        return bool(np.all(np.abs(data.efc_force[:n][rows]) < bound * (1.0 - _SATURATION_RTOL)))

    def run(
        self, x0: float, v0: float, x_prev: float, v_prev: float, n_samples: int, divergence_factor: float
    ) -> PeerTrajectory:
        mj, sys, data, model = self.mj, self.sys, self.data, self.model
        mj.mj_resetData(model, data)
        data.qpos[0], data.qvel[0] = x0, v0
        omega = sys.omega_loop
        bound = divergence_factor * max(abs(x0), abs(v0) / omega, sys.f0, abs(x_prev), abs(v_prev) / omega)
        xs, vs = np.empty(n_samples + 1), np.empty(n_samples + 1)
        integral = np.empty(n_samples + 1)
        holds = np.zeros(n_samples + 1, dtype=bool)
        forces = np.empty(n_samples)
        ctrl = _Controller(sys, self.k_i, self.quantum, x_prev, v_prev)
        first_part, rest = self.latency_steps, self.settings.substeps - self.latency_steps
        diverge_index = NOT_REACHED
        n_kept = n_samples
        for j in range(n_samples + 1):
            x, v = float(data.qpos[0]), float(data.qvel[0])
            xs[j], vs[j] = x, v
            before, f_u = ctrl.sample(x, v)
            integral[j] = ctrl.integral
            size = max(abs(x), abs(v) / omega)
            if not size <= bound:  # "not <=" also catches NaN
                diverge_index = n_kept = j
                break
            acting = (before, f_u) if first_part else (f_u,)
            holds[j] = self._friction_holds(acting[0]) and all(sticks(sys, f, x) for f in acting)
            if j == n_samples:
                break
            forces[j] = f_u
            if first_part:
                data.ctrl[0] = before
                mj.mj_step(model, data, nstep=first_part)
            if rest:
                data.ctrl[0] = f_u
                mj.mj_step(model, data, nstep=rest)
        holds = holds[: n_kept + 1]
        stop_index = NOT_REACHED
        if diverge_index == NOT_REACHED and holds[-1]:
            not_holding = np.flatnonzero(~holds)
            stop_index = int(not_holding[-1]) + 1 if not_holding.size else 0
        return PeerTrajectory(
            system=sys,
            t=np.arange(n_kept + 1, dtype=np.float64) * sys.t_s,
            x=xs[: n_kept + 1],
            v=vs[: n_kept + 1],
            control_force=forces[:n_kept],
            integral=integral[: n_kept + 1],
            friction_holds=holds,
            stopped=stop_index != NOT_REACHED,
            stop_index=stop_index,
            diverged=diverge_index != NOT_REACHED,
            diverge_index=diverge_index,
            x_prev=x_prev,
            v_prev=v_prev,
            settings=self.settings,
        )


def _scalar(name: str, value: float) -> float:
    return check_scalar(name, value)


def _initial(
    sys: SampledOscillator, x0: float, v0: float, x_prev: float | None, v_prev: float | None, latency: float
) -> tuple[float, float, float, float]:
    x0, v0 = _scalar("x0", x0), _scalar("v0", v0)
    if sys.delay == 0 and latency == 0.0 and (x_prev is not None or v_prev is not None):
        raise ValueError(
            "x_prev and v_prev are the sample held before t_0 and need delay=1 or a latency; "
            f"this system has delay={sys.delay} and no latency"
        )
    x_prev = x0 if x_prev is None else _scalar("x_prev", x_prev)
    v_prev = v0 if v_prev is None else _scalar("v_prev", v_prev)
    return x0, v0, x_prev, v_prev


def _factor(divergence_factor: float) -> float:
    factor = check_positive("divergence_factor", divergence_factor)
    if not isinstance(factor, float):
        raise ValueError("divergence_factor must be a single real number (0 < divergence_factor < inf)")
    return factor


def simulate(
    sys: SampledOscillator,
    x0: float,
    v0: float = 0.0,
    *,
    n_samples: int,
    x_prev: float | None = None,
    v_prev: float | None = None,
    divergence_factor: float = DIVERGENCE_FACTOR,
    settings: MujocoSettings | None = None,
    **engine: Any,
) -> PeerTrajectory:
    """Run the sampled loop of ``sys`` in MuJoCo (the counterpart of ``fs.simulate``).

    Parameters
    ----------
    sys : SampledOscillator
        The system (P/PD; PI, latency and quantum when the system has them), f_S = f_C.
    x0, v0 : float
        Initial position x(0) [m] and velocity v(0) [m/s], finite.
    n_samples : int
        Sampling periods to simulate, >= 0.
    x_prev, v_prev : float, optional
        With delay=1 or a latency: the sample held before t_0; default (x0, v0).
    divergence_factor : float, optional
        The run ends as diverged at the first sample with max(|x_j|, |v_j|/omega_loop) >
        divergence_factor * max(|x0|, |v0|/omega_loop, f0, |x_prev|, |v_prev|/omega_loop),
        0 < divergence_factor < inf (default 1e3, as ``fs.simulate_batch``).
    settings : MujocoSettings, optional
        How MuJoCo runs it; or pass its fields as keywords (``substeps=100,
        integrator="RK4", solreffriction=(0.002, 1)`` ...; ``substeps`` is required).

    Returns
    -------
    PeerTrajectory
        Arrays of shape (n_samples + 1,) (truncated at ``diverge_index`` if it diverged).
    """
    _check_system(sys)
    settings = _settings(settings, engine)
    n_samples = check_int("n_samples", n_samples, 0)
    runner = _Runner(sys, settings)
    x0, v0, x_prev, v_prev = _initial(sys, x0, v0, x_prev, v_prev, runner.latency_steps)
    return runner.run(x0, v0, x_prev, v_prev, n_samples, _factor(divergence_factor))


def critical_initial_position(
    sys: SampledOscillator,
    bracket: tuple[float, float],
    *,
    n_samples: int,
    v0: float = 0.0,
    rtol: float = 1e-4,
    divergence_factor: float = BOUNDARY_DIVERGENCE_FACTOR,
    settings: MujocoSettings | None = None,
    **engine: Any,
) -> PeerBoundary:
    """The critical initial position of ``sys`` in MuJoCo, by bisection on the outcome.

    Each candidate x0 (with v0; with delay=1 the held sample is (x0, v0)) is run in MuJoCo
    for ``n_samples`` periods: "at rest" (module docstring) moves the lower end of the
    bracket up, anything else (diverged, or undecided at the horizon) moves the upper end
    down, until high - low <= rtol * high. The counterpart of
    ``fs.analysis.critical_initial_position`` (which bisects the exact model); it assumes
    the starts that come to rest form an interval below the boundary (true for the thesis'
    systems with p <= 10, see the README).

    Parameters
    ----------
    sys : SampledOscillator
    bracket : (float, float)
        (x_low, x_high) [m], 0 <= x_low < x_high: a start that comes to rest and one that
        does not in MuJoCo; both are run first and a ValueError says which one fails.
    n_samples : int
        Horizon per run [samples], >= 1; runs near the boundary need about
        ln(1/rtol)/ln|lambda| samples to decide (|lambda| = sqrt(1 + p/2) for P control).
    v0 : float, optional
        Initial velocity [m/s].
    rtol : float, optional
        Relative width of the final bracket, 1e-12 <= rtol < 0.1.
    divergence_factor : float, optional
        Growth factor past which a run is ended as diverged (default 10).
    settings, **engine
        As in :func:`simulate`.

    Returns
    -------
    PeerBoundary
    """
    _check_system(sys)
    settings = _settings(settings, engine)
    n_samples = check_int("n_samples", n_samples, 1)
    rtol = check_rtol(rtol)
    low, high = _float_tuple("bracket", bracket, (2,), "two starts (x_low, x_high) [m]")
    if not 0.0 <= low < high:
        raise ValueError(f"bracket must satisfy 0 <= x_low < x_high, got {(low, high)!r}")
    v0 = _scalar("v0", v0)
    factor = _factor(divergence_factor)
    runner = _Runner(sys, settings)
    runs = undecided = 0

    def at_rest(x0: float) -> bool:
        nonlocal runs, undecided
        traj = runner.run(x0, v0, x0, v0, n_samples, factor)
        runs += 1
        undecided += not (traj.stopped or traj.diverged)
        return traj.stopped

    if not at_rest(low):
        raise ValueError(
            f"bracket[0] = {low!r} does not come to rest in MuJoCo within {n_samples} samples; pass a smaller x_low"
        )
    if at_rest(high):
        raise ValueError(f"bracket[1] = {high!r} comes to rest in MuJoCo; pass a larger x_high")
    # one MuJoCo run per step: bisection at the midpoint (the package's one bracket search)
    found = narrow_bracket(lambda starts: np.array([not at_rest(float(x)) for x in starts]), low, high, rtol=rtol)
    return PeerBoundary(
        critical=found.midpoint, low=found.low, high=found.high, n_runs=runs, n_undecided=undecided, settings=settings
    )


def friction_law(
    sys: SampledOscillator,
    velocities: ArrayLike,
    applied_force: float,
    *,
    x: float = 0.0,
    settings: MujocoSettings | None = None,
    **engine: Any,
) -> NDArray[np.float64]:
    """The friction force MuJoCo's constraint applies at each joint velocity [N] (torque [N m]).

    For every v in ``velocities`` the joint is put at (x, v) under the actuator force
    ``applied_force`` and MuJoCo's ``mj_forward`` solves the friction constraint; the
    result is its generalised force (``qfrc_constraint``), i.e. the friction law of one
    physics step. The exact model's law is -f_C sgn(v) for v != 0 and, at v = 0, whatever
    force in [-f_C, f_C] keeps the body at rest; MuJoCo's soft constraint replaces the
    jump at v = 0 by a steep linear zone whose width grows with the time constant.

    Parameters
    ----------
    sys : SampledOscillator
    velocities : array_like
        Joint velocities v [m/s] (rad/s), finite.
    applied_force : float
        Actuator force f_u [N] (torque [N m]), finite.
    x : float, optional
        Joint position [m] (matters only through the spring k x).
    settings, **engine
        As in :func:`simulate`.

    Returns
    -------
    ndarray
        Friction force, the shape of ``velocities``.
    """
    _check_system(sys)
    settings = _settings(settings, engine)
    velocities = as_float_array("velocities", velocities)
    applied_force, x = _scalar("applied_force", applied_force), _scalar("x", x)
    runner = _Runner(sys, settings)
    mj, model, data = runner.mj, runner.model, runner.data
    out = np.empty(velocities.size)
    for i, v in enumerate(velocities.ravel()):
        mj.mj_resetData(model, data)
        data.qpos[0], data.qvel[0], data.ctrl[0] = x, float(v), applied_force
        mj.mj_forward(model, data)
        out[i] = data.qfrc_constraint[0]
    return out.reshape(velocities.shape)


def one_period_matrix(
    sys: SampledOscillator, settings: MujocoSettings | None = None, **engine: Any
) -> NDArray[np.float64]:
    """MuJoCo's one-period map of the frictionless loop: the 2 x 2 matrix M with z_1 = M z_0.

    Without friction (and without delay) the sampled loop is linear, z_{j+1} = M z_j with
    z = (x, v); its columns are one period of :func:`simulate` from (1, 0) and from (0, 1).
    The exact loop's M is W of thesis Eq. (2.35) (with a damper and a spring, their
    one-period matrix): RK4 integrates a held force on a mass exactly, so it gives W to
    rounding; MuJoCo's semi-implicit Euler does not (it moves x with the new v).

    Parameters
    ----------
    sys : SampledOscillator
        f_C = 0 and delay = 0 (the state is (x, v)).
    settings, **engine
        As in :func:`simulate`.

    Returns
    -------
    ndarray, shape (2, 2)
        [[x_1(1, 0), x_1(0, 1)], [v_1(1, 0), v_1(0, 1)]].
    """
    _check_system(sys)
    if sys.f_C != 0 or sys.delay != 0:
        raise ValueError(
            f"sys must have f_C = 0 and delay = 0 (a linear loop of state (x, v)), "
            f"got f_C = {sys.f_C!r}, delay = {sys.delay!r}"
        )
    columns = [simulate(sys, x0, v0, n_samples=1, settings=settings, **engine) for x0, v0 in ((1.0, 0.0), (0.0, 1.0))]
    return np.array([[c.x[1] for c in columns], [c.v[1] for c in columns]])


def friction_linear_zone(velocities: ArrayLike, force: ArrayLike, f_C: float) -> tuple[float, float]:
    """(lowest, highest) velocity [m/s (rad/s)] at which |force| is inside its bound f_C.

    MuJoCo's soft friction constraint (:func:`friction_law`) replaces the jump of Coulomb's
    law at v = 0 by a linear zone in which |F| < f_C; outside it |F| = f_C to rounding. The
    zone is read off the sampled law to the grid's resolution (|F| < f_C (1 - 1e-9)).

    Parameters
    ----------
    velocities, force : array_like, one shape
        The velocity grid and the friction force on it (:func:`friction_law`).
    f_C : float
        The bound [N (N m)], > 0.

    Returns
    -------
    (float, float)

    Raises
    ------
    ValueError
        If no velocity of the grid lies inside the zone.
    """
    velocities, force = as_float_array("velocities", velocities), as_float_array("force", force)
    if velocities.shape != force.shape:
        raise ValueError(f"velocities and force must have one shape, got {velocities.shape} and {force.shape}")
    f_C = check_scalar("f_C", f_C, check_positive)
    inside = velocities[np.abs(force) < f_C * (1 - _SATURATION_RTOL)]
    if inside.size == 0:
        raise ValueError("force must lie inside its bound f_C somewhere on the grid (refine the velocities)")
    return float(inside.min()), float(inside.max())


__all__ += ["one_period_matrix", "friction_linear_zone"]
