"""The sampled-data oscillator with Coulomb friction: one validated parameter object.

Model (thesis Eqs. 2.21, 2.22 and 2.28, extended by viscous damping b, a physical
stiffness k and a derivative gain k_d)::

    m x'' + b x' + k x + f_C sgn(x') = f_u,j   on [t_j, t_j + t_s),
    f_u,j = -k_p x(t_{j-d}) - k_d v(t_{j-d}),  d = delay in {0, 1},

with a zero-order hold (the force is held over each sampling period) and Coulomb
friction that is set-valued at rest (static = kinetic = f_C, thesis Eq. 2.12).

Beyond the thesis (notebook 06) the loop an engineer runs: stiction (the body sticks at
zero velocity while |f_u - k x| <= f_S, f_S >= f_C, and slides with f_C), integral action
(I_j = t_s sum_{i<=j} y_i, f_u,j = -k_p y_{j-d} - k_d v_{j-d} - k_i I_{j-d}), a
computation latency tau in [0, t_s] (f_u,j acts on [t_j + tau, t_{j+1} + tau)) and the
mid-riser quantiser y_j = q(x_j) = Delta (floor(x_j/Delta) + 1/2) of an encoder.

Tracking (notebook 10): a reference r_j = r_0 + V t_j (``Ramp``; a number is a constant
target, the default None the target 0), given to the simulators as ``reference=``, a
friction compensation f_hat_C sgn(v_hat) (``compensation``) and the velocity estimate v_hat
(``velocity``: the measured v_j, or the encoder difference (y_j - y_{j-1})/t_s):
e_j = r_j - y_j, I_j = t_s sum_{i<=j} e_i and
u_j = k_p e_{j-d} + k_d (V - v_hat_{j-d}) + k_i I_{j-d} + f_hat_C sgn(v_hat_{j-d}).
With r = 0, f_hat_C = 0 and the measured velocity this is f_u,j above, bit for bit.

No sympy here: the simulators are the independent check of the symbolic derivations.
"""

from __future__ import annotations

import math
from dataclasses import KW_ONLY, dataclass, fields, replace
from functools import cached_property
from typing import TYPE_CHECKING, Any, cast

import numpy as np
from numpy.typing import NDArray

from .._validation import check_choice, check_int, check_nonnegative, check_positive, check_scalar
from ..core.period import PeriodConstants, VariantConstants, period_constants, variant_constants

if TYPE_CHECKING:
    import control

__all__ = ["VELOCITY_ESTIMATES", "Ramp", "SampledOscillator", "check_reference", "check_system"]

VELOCITY_ESTIMATES = ("measured", "difference")
"""The velocity estimates v_hat_j of ``SampledOscillator(velocity=...)``: the measured v(t_j), or
the encoder difference (y_j - y_{j-1})/t_s."""


@dataclass(frozen=True)
class Ramp:
    """The reference r(t) = start + velocity t of a tracking loop: r_j = r(t_j), r'_j = velocity.

    Parameters
    ----------
    start : float
        r(0) [m] (rad for the disk), finite.
    velocity : float
        V [m/s] (rad/s), finite; 0 is the constant target ``start``.
    """

    start: float = 0.0
    velocity: float = 0.0

    def __post_init__(self) -> None:
        object.__setattr__(self, "start", check_scalar("start", self.start))
        object.__setattr__(self, "velocity", check_scalar("velocity", self.velocity))

    def __call__(self, t: float | NDArray[np.float64]) -> float | NDArray[np.float64]:
        """r(t) [m] at the time(s) t [s]."""
        return self.start + self.velocity * (np.asarray(t, dtype=float) if np.ndim(t) else t)


def check_reference(reference: float | Ramp | None, name: str = "reference") -> Ramp:
    """The reference of a simulator as a ``Ramp``: None is the target 0, a finite number a constant target."""
    if reference is None:
        return Ramp()
    if isinstance(reference, Ramp):
        return reference
    if isinstance(reference, (str, bytes)) or not np.ndim(reference) == 0:
        raise TypeError(
            f"{name} must be None, a number (a constant target) or fricsym.Ramp(start, velocity), got {reference!r}"
        )
    return Ramp(check_scalar(name, reference))


#: the thesis' dimensionless groups: name -> (the field, n) with group = field t_s^n/m
_GROUPS = {"p": ("k_p", 2), "psi": ("f_C", 2), "delta": ("b", 1), "kappa": ("k", 2), "d": ("k_d", 1), "p_i": ("k_i", 3)}


def _group(name: str, doc: str) -> property:
    """The read-only property of the dimensionless group ``name`` (see ``_GROUPS``)."""
    field, n = _GROUPS[name]
    return property(lambda system: getattr(system, field) * system.t_s**n / system.m, doc=doc)


@dataclass(frozen=True, repr=False)
class SampledOscillator:
    """Sampled-data (ZOH) position loop acting on a mass with Coulomb friction.

    ``SampledOscillator(m, f_C, k_p, t_s, *, f_S=None, b=0.0, k=0.0, k_d=0.0, k_i=0.0,
    delay=0, latency=0.0, quantum=0.0, compensation=0.0, velocity="measured")``: the optional
    parameters are keyword-only.

    Parameters
    ----------
    m : float
        Generalised mass m [kg] (the moment of inertia J [kg m^2] for the rotating
        disk of thesis Eq. 2.21), 0 < m < inf.
    f_C : float
        Coulomb friction force f_C [N] (torque tau_C [N m]), 0 <= f_C < inf. f_C = 0 is
        the frictionless sampled oscillator of thesis Eq. (2.27).
    k_p : float
        Proportional gain k_p [N/m], 0 < k_p < inf.
    t_s : float
        Sampling time t_s [s], 0 < t_s < inf.
    f_S : float, optional
        Static (break-away) friction force f_S [N], f_C <= f_S < inf; default f_C (Coulomb:
        static = kinetic). At zero velocity the body stays stuck while |f_u - k x| <= f_S;
        once moving it slides with f_C. ``with_(f_C=...)`` of a Coulomb system keeps
        f_S = f_C.
    b : float, optional
        Viscous damping b [N s/m], 0 <= b < inf (Ch. 5; thesis Eq. 2.11 calls it b_R).
    k : float, optional
        Physical stiffness k [N/m] (k_t of the pendulum, Eq. 2.16), 0 <= k < inf.
    k_d : float, optional
        Derivative gain k_d [N s/m] acting on the sampled velocity, 0 <= k_d < inf.
    k_i : float, optional
        Integral gain k_i [N/(m s)] on I_j = t_s sum_{i<=j} y_i [m s], 0 <= k_i < inf.
    delay : int, optional
        Number of samples d in {0, 1} between measuring and applying (Eq. 2.21: d = 1,
        Eq. 2.22: d = 0).
    latency : float, optional
        Computation latency tau [s], 0 <= tau <= t_s, only with delay = 0: f_u,j acts on
        [t_j + tau, t_{j+1} + tau), the previous force before. tau = t_s is the unit delay.
    quantum : float, optional
        Quantum Delta [m] of the mid-riser quantiser on the sampled position (the held
        pre-start sample included), 0 <= Delta < inf; 0 means an exact sample
        (2 pi/2000 rad for the thesis' 2000 counts/rev).
    compensation : float, optional
        Friction compensation f_hat_C [N] (torque [N m]), 0 <= f_hat_C < inf: the controller adds
        f_hat_C sgn(v_hat_{j-d}) (sgn(0) = 0).
    velocity : {"measured", "difference"}, optional
        The velocity estimate v_hat_j of the D term and the compensation: the measured v(t_j)
        (default), or (y_j - y_{j-1})/t_s with y_{-1} = q(x_prev) (x_prev default x0).

    Notes
    -----
    The dimensionless groups are properties: ``p``, ``psi``, ``f0``, ``delta``,
    ``kappa``, ``d``, ``p_i`` (k_i t_s^3/m), ``rho`` (tau/t_s) and ``omega_n``. Instances are
    immutable and hashable; use ``with_(**changes)`` for a modified copy. Every bad argument raises ``ValueError``
    (or ``TypeError`` for a non-number such as a string) naming it.
    """

    m: float
    f_C: float
    k_p: float
    t_s: float
    _: KW_ONLY
    f_S: float | None = None
    b: float = 0.0
    k: float = 0.0
    k_d: float = 0.0
    k_i: float = 0.0
    delay: int = 0
    latency: float = 0.0
    quantum: float = 0.0
    compensation: float = 0.0
    velocity: str = "measured"

    def __post_init__(self) -> None:
        if isinstance(self.delay, (bool, np.bool_)):
            raise TypeError(f"delay must be an integer in [0, 1], got {self.delay!r}")
        if not isinstance(self.velocity, str):
            raise TypeError(f"velocity must be one of {VELOCITY_ESTIMATES}, got {self.velocity!r}")
        check_choice("velocity", self.velocity, VELOCITY_ESTIMATES)
        checked = {
            "m": check_scalar("m", self.m, check_positive),
            "f_C": check_scalar("f_C", self.f_C, check_nonnegative),
            "k_p": check_scalar("k_p", self.k_p, check_positive),
            "t_s": check_scalar("t_s", self.t_s, check_positive),
            "b": check_scalar("b", self.b, check_nonnegative),
            "k": check_scalar("k", self.k, check_nonnegative),
            "k_d": check_scalar("k_d", self.k_d, check_nonnegative),
            "k_i": check_scalar("k_i", self.k_i, check_nonnegative),
            "delay": check_int("delay", self.delay, 0, 1),
            "latency": check_scalar("latency", self.latency, check_nonnegative),
            "quantum": check_scalar("quantum", self.quantum, check_nonnegative),
            "compensation": check_scalar("compensation", self.compensation, check_nonnegative),
        }
        f_C, t_s = checked["f_C"], checked["t_s"]
        f_S = f_C if self.f_S is None else check_scalar("f_S", self.f_S, check_nonnegative)
        if f_S < f_C:
            raise ValueError(f"f_S must be >= f_C (valid range: {f_C:g} <= f_S < inf), got {f_S!r}")
        checked["f_S"] = f_S
        if checked["latency"] > t_s:
            raise ValueError(f"latency must lie in [0, t_s] = [0, {t_s:g}] s, got {checked['latency']!r}")
        if checked["latency"] > 0.0 and checked["delay"] == 1:
            raise ValueError(
                "latency > 0 needs delay=0 (latency = t_s is the unit delay); got "
                f"latency={checked['latency']!r} with delay=1"
            )
        for name, value in checked.items():
            object.__setattr__(self, name, value)

    @classmethod
    def from_dimensionless(
        cls,
        p: float,
        psi: float,
        t_s: float = 1.0,
        *,
        m: float = 1.0,
        delta: float = 0.0,
        kappa: float = 0.0,
        d: float = 0.0,
        delay: int = 0,
    ) -> SampledOscillator:
        """Build a system from the thesis' dimensionless groups.

        Parameters
        ----------
        p : float
            Dimensionless gain p = k_p t_s^2/m (thesis Eq. 2.35), 0 < p < inf.
        psi : float
            Friction group psi = f_C t_s^2/m (Eq. 2.35): [m] for a translating mass, [rad] for a
            rotating disk; 0 <= psi < inf.
        t_s : float, optional
            Sampling time [s].
        m : float, optional
            Mass [kg].
        delta, kappa, d : float, optional
            delta = b t_s/m, kappa = k t_s^2/m and d = k_d t_s/m, all >= 0.
        delay : int, optional
            0 or 1.
        """
        p = check_scalar("p", p, check_positive)
        psi = check_scalar("psi", psi, check_nonnegative)
        t_s = check_scalar("t_s", t_s, check_positive)
        m = check_scalar("m", m, check_positive)
        delta = check_scalar("delta", delta, check_nonnegative)
        kappa = check_scalar("kappa", kappa, check_nonnegative)
        d = check_scalar("d", d, check_nonnegative)
        groups = {"p": p, "psi": psi, "delta": delta, "kappa": kappa, "d": d}
        # Any: mypy checks the values of a ** dict against every keyword of __init__ (velocity: str)
        dimensional: dict[str, Any] = {
            _GROUPS[name][0]: value * m / t_s ** _GROUPS[name][1] for name, value in groups.items()
        }
        return cls(m=m, t_s=t_s, delay=delay, **dimensional)

    # -- dimensionless groups (each = its field t_s^n/m, see _GROUPS) -----------------
    p = _group("p", "Dimensionless gain p = k_p t_s^2/m = (omega_n t_s)^2 [-] (thesis Eq. 2.35).")
    psi = _group(
        "psi",
        "Friction group psi = f_C t_s^2/m (thesis Eq. 2.35): a length [m] for a translating\n"
        "        mass (f_C [N], m [kg]), an angle [rad] for a rotating disk (tau_C [N m], J [kg m^2]).",
    )
    delta = _group("delta", "Dimensionless damping delta = b t_s/m [-] (Ch. 5).")
    kappa = _group("kappa", "Dimensionless physical stiffness kappa = k t_s^2/m [-].")
    d = _group("d", "Dimensionless derivative gain d = k_d t_s/m [-] (PD control, §3.1: stable iff p/2 < d < 2).")
    p_i = _group(
        "p_i",
        "Dimensionless integral gain p_i = k_i t_s^3/m [-] (PID region: p/2 < d < 2,\n"
        "        p_i < 2p(2d - p)/(p + 4 - 2d), notebook 06).",
    )

    @property
    def f0(self) -> float:
        """Friction-equivalent position f0 = f_C/k_p = psi/p [m]: half-width of the stick band."""
        return self.f_C / self.k_p

    @property
    def rho(self) -> float:
        """Latency fraction rho = tau/t_s [-], 0 <= rho <= 1."""
        return self.latency / self.t_s

    @property
    def f0_static(self) -> float:
        """Static stick band half-width f_S/k_p [m]."""
        return cast(float, self.f_S) / self.k_p  # __post_init__ resolves the default None to f_C

    @property
    def holds_previous_sample(self) -> bool:
        """True when the sample before t_0 (x_prev, v_prev) matters: delay = 1, latency > 0 or the
        differenced velocity estimate (y_{-1} = q(x_prev))."""
        return self.delay == 1 or self.latency > 0.0 or self.velocity == "difference"

    @property
    def has_variants(self) -> bool:
        """True for stiction (f_S > f_C), integral action, latency, a quantiser, friction compensation or
        the differenced velocity estimate."""
        return (
            cast(float, self.f_S) > self.f_C  # __post_init__ resolves the default None to f_C
            or self.k_i > 0.0
            or self.latency > 0.0
            or self.quantum > 0.0
            or self.compensation > 0.0
            or self.velocity != "measured"
        )

    @property
    def omega_n(self) -> float:
        """Natural frequency of the continuous loop omega_n = sqrt(k_p/m) [rad/s]."""
        return math.sqrt(self.k_p / self.m)

    @property
    def omega_loop(self) -> float:
        """Frequency of the continuous loop with the physical spring, sqrt((k_p + k)/m) [rad/s].

        It scales velocities in the divergence test of ``simulate`` / ``simulate_batch``
        (max(|x|, |v|/omega_loop)): with a stiff spring k >> k_p the motion oscillates near
        sqrt(k/m), and dividing by omega_n = sqrt(k_p/m) would flag a bounded motion.
        """
        return math.sqrt((self.k_p + self.k) / self.m)

    @property
    def has_linear_terms(self) -> bool:
        """True when b > 0 or k > 0, i.e. the pieces are exponentials/sinusoids, not parabolas."""
        return self.b > 0.0 or self.k > 0.0

    # -- the constants of the core's period step, computed once per system ------------
    @cached_property
    def period_constants(self) -> PeriodConstants:
        """``fricsym.core.period.period_constants`` of the system (m, f_C, k, t_s, alpha, omega_0^2,
        beta2 and the flow coefficients at t_s), computed on first use."""
        return period_constants(self.m, self.f_C, self.b, self.k, self.t_s)

    @cached_property
    def variant_constants(self) -> VariantConstants:
        """``fricsym.core.period.variant_constants`` of the system (f_S, k_i, quantum, latency, the
        flow coefficients of the latency's two sub-intervals, compensation and velocity estimate;
        the reference 0), computed on first use."""
        return variant_constants(
            self.period_constants,
            self.f_S,
            self.k_i,
            self.quantum,
            self.latency,
            self.compensation,
            self.velocity == "difference",
        )

    def tracking_constants(self, reference: float | Ramp | None = None) -> VariantConstants:
        """``variant_constants`` with the reference ``reference`` (None, a number or a ``Ramp``)."""
        ramp = check_reference(reference)
        if ramp.start == 0.0 and ramp.velocity == 0.0:
            return self.variant_constants
        return self.variant_constants._replace(r_start=ramp.start, r_velocity=ramp.velocity)

    def with_(self, **changes: Any) -> SampledOscillator:
        """Return a validated copy with some fields changed, e.g. ``sys.with_(delay=1)``."""
        unknown = set(changes) - {f.name for f in fields(self)}
        if unknown:
            raise ValueError(f"with_() got unknown field(s) {sorted(unknown)}; valid: {[f.name for f in fields(self)]}")
        if "f_C" in changes and "f_S" not in changes and self.f_S == self.f_C:
            changes["f_S"] = None  # a Coulomb system stays Coulomb
        return replace(self, **changes)

    def to_control(self) -> control.StateSpace:
        """The frictionless loop as a python-control ``StateSpace``, dt = t_s (:mod:`fricsym.interop.control`)."""
        from ..interop.control import to_control

        return to_control(self)

    def __repr__(self) -> str:
        extra = "".join(
            f", {name}={getattr(self, name):.6g}"
            for name in ("b", "k", "k_d", "k_i", "latency", "quantum", "compensation")
            if getattr(self, name)
        )
        if self.velocity != "measured":
            extra += f", velocity={self.velocity!r}"
        if self.f_S != self.f_C:
            extra = f", f_S={self.f_S:.6g}" + extra
        return (
            f"SampledOscillator(m={self.m:.6g}, f_C={self.f_C:.6g}, k_p={self.k_p:.6g}, "
            f"t_s={self.t_s:.6g}{extra}, delay={self.delay}; "
            f"p={self.p:.6g}, psi={self.psi:.6g}, f0={self.f0:.6g})"
        )


def check_system(sys: object, name: str = "sys") -> SampledOscillator:
    """Return ``sys`` if it is a ``SampledOscillator``; TypeError naming the argument otherwise.

    The one type check of a system argument (every simulator, analysis, design and peer entry
    point calls it); checks of what a system must be for a given job (e.g. f_C > 0) are
    ValueErrors of that job.
    """
    if not isinstance(sys, SampledOscillator):
        raise TypeError(f"{name} must be a SampledOscillator, got {type(sys).__name__}")
    return sys
