"""Gain design in physical units: which gains settle from which step, how fast, how accurately.

``fs.design(J=..., tau_C=..., t_s=..., k_p=gains)`` (or ``m=..., f_C=...`` for a slide)
answers, for every gain, the questions an engineer tuning a sampled position loop with
Coulomb friction asks (thesis Ch. 2-5, in kilograms, newtons, radians and seconds):

* the **largest step that settles** [m (rad)]: the true critical initial position, found
  by the exact boundary search ``fs.analysis.critical_initial_position`` (below it the
  motion stops in finite time, above it the ZOH's energy input wins and it grows), with
  the derived formula beside it (``fs.formulas.critical_initial_position`` — the peak map
  of §3.3, the two-sample sticking orbit for 4 <= p <= 10 —, ``..._delayed`` with the unit
  delay, ``..._damped`` with viscous damping);
* the **settling time** from a given step [s]: when the exact simulator ``fs.simulate``
  says the body rests for good, and the error it rests at;
* the **final error band** [m (rad)]: the body can rest wherever the held force cannot
  break friction away, |x| <= (f_S + k_p quantum/2)/(k_p + k) (f_S = f_C unless stiction
  is given; the encoder reading is within quantum/2 of x): f_C/k_p for the plain loop
  (thesis Eq. 2.12);
* the **gain limits** of the frictionless loop: without friction and damping *no*
  P gain is stable (|lambda| = sqrt(1 + p/2) > 1, §3.1); viscous damping allows
  p < min(p_NS, p_flip) (``fs.formulas.stability_limit_gain``, Neimark-Sacker
  ``fs.formulas.neimark_sacker_gain``); PD control with the unit delay cannot stabilise
  k_p above p_max(delta) m/t_s^2 (``fs.formulas.pd_delayed_gain_limit``). Per gain, the
  spectral radius of the one-period map is computed from the exact simulator itself
  (:func:`loop_eigenvalues`), with ``fs.formulas.pd_stable`` beside it.

* the **hunting** with integral action k_i > 0 [Hz, m (rad)]: with stiction f_S > f_C the
  loop sticks off target, the integral winds up, breaks it loose, and it overshoots to a
  stick on the other side, for ever; ``fs.analysis.hunting_cycle`` measures the cycle's
  frequency (1/period between stick phases on one side) and amplitude (mean half
  peak-to-peak per cycle) on the exact run's velocity zeros in its steady state (the second
  half of a run lengthened until it holds >= 10 cycles), with the derived quasi-static cycle
  (``fs.formulas.hunting_period_quasi_static``, ``hunting_amplitude_quasi_static``) beside
  it. No hunting (k_i = 0, f_S = f_C, a run that settles, stops or diverges): frequency 0.0,
  amplitude 0.0, period ``inf``, ``hunting`` False. The frictionless PID loop's eigenvalues
  come from the simulator too, with the derived Jury region beside them.

Stiction f_S, latency and the encoder quantum are passed to ``SampledOscillator`` only when
given (not default), integral action per gain; the error band's formula above covers f_S and
the quantum either way. The derived step formulas exist for the plain, delayed and damped P
loops only; elsewhere the ``formula`` columns are NaN.

``python -m fricsym design --J 431e-7 --tau-C 1.48e-3 --t-s 0.01 --out DIR`` prints the table
and writes the chart (:func:`main`).
"""
from __future__ import annotations

import argparse
import math
import sys as _sys
import types
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from . import _validation as V
from .core import loop as core_loop
from .simulation.system import check_system

__all__ = ["design", "DesignResult", "GainLimits", "error_band", "loop_eigenvalues", "main"]

#: settling runs: this many sampling periods at least, and at most
MIN_HORIZON, MAX_HORIZON = 1_000, 200_000
#: hunting runs (integral action) are doubled from the settling horizon up to this many periods
MAX_HUNTING_HORIZON = 1_600_000


# ---------------------------------------------------------------------------------------
# The frictionless loop, from the exact simulator
# ---------------------------------------------------------------------------------------
def loop_eigenvalues(sys):
    """Eigenvalues of the frictionless loop's one-period map (``fricsym.core.loop.loop_eigenvalues``).

    Without friction the sampled loop is linear, z_{j+1} = M z_j with z = (x, t_s v) (and
    the held sample (x_{j-1}, t_s v_{j-1}) with the unit delay); the columns of M are
    one-period steps of the exact simulator's core from unit states. So every variant the
    simulator knows (damping, stiffness, PD, delay, and later latency) is covered without
    a formula. |lambda| < 1 for all eigenvalues: the frictionless loop is stable.

    With integral action (k_i > 0, no delay, no latency) the state is z = (x, t_s v,
    I_{j-1}/t_s) (the integral before the new sample, as ``fricsym.derive.ch6_integral``).
    A run starts with I_{-1} = 0, so the integral's column is read off the second period:
    from x_0 = 1 the first period ends with I_0 = t_s x_0 != 0, and
    M e_3 = (z_2 - M_{:,1} z_1[0] - M_{:,2} z_1[1])/z_1[2].

    Parameters
    ----------
    sys : SampledOscillator

    Returns
    -------
    ndarray of complex, shape (2,), (3,) with integral action or (4,) with the unit delay
    """
    return core_loop.loop_eigenvalues(check_system(sys))


# ---------------------------------------------------------------------------------------
# Results
# ---------------------------------------------------------------------------------------
@dataclass(frozen=True, eq=False)
class GainLimits:
    """Gain limits of the frictionless loop from the derived formulas (§3.1, §5.1, §5.3).

    Attributes
    ----------
    p_control_k_p_max : float
        Largest stable P gain [N/m (N m/rad)] without friction: 0 without damping (no P
        gain is stable, with or without the delay), min(p_NS, p_flip)(delta) m/t_s^2 with
        damping and no delay (``fs.formulas.stability_limit_gain``); NaN where no formula
        applies (damping with the delay, stiffness, latency).
    neimark_sacker_k_p : float
        p_NS(delta) m/t_s^2 [N/m] (``fs.formulas.neimark_sacker_gain``): where the
        damped loop's complex pair leaves the unit circle.
    pd_delayed_k_p_max, pd_delayed_k_d : float
        The largest k_p [N/m] that PD control with the unit delay can stabilise, and the
        k_d [N s/m] at which it does (``fs.formulas.pd_delayed_gain_limit``).
    """

    p_control_k_p_max: float
    neimark_sacker_k_p: float
    pd_delayed_k_p_max: float
    pd_delayed_k_d: float


@dataclass(frozen=True, eq=False)
class DesignResult:
    """Per-gain answers of :func:`design` (one entry per (k_p, k_d) pair), physical units.

    Attributes
    ----------
    system : SampledOscillator
        The loop at the first gain (the fixed parameters: m, f_C, t_s, b, k, delay, ...).
    rotation : bool
        True when given as J, tau_C: positions in rad, gains in N m/rad.
    k_p, k_d, k_i : ndarray
        Gains [N/m, N s/m, N/(m s)] ([N m/rad, N m s/rad, N m/(rad s)]); k_i = 0: no integral.
    p, d, p_i : ndarray
        Dimensionless gains k_p t_s^2/m, k_d t_s/m and k_i t_s^3/m [1].
    largest_step : ndarray
        Critical initial position [m (rad)] from the exact boundary search: steps below
        it settle (v0 = 0); ``inf`` where every step settles (a stable frictionless loop).
        With integral action "settles" means "does not diverge" (the loop may hunt): ``inf``
        for a stable frictionless loop, else the first start of a scan that diverges.
    largest_step_formula : ndarray
        The derived formula's value [m (rad)]; NaN where none applies.
    formula : ndarray of str
        Which formula (``"peak_map"``, ``"sticking_orbit"``, ``"delayed"``, ``"damped"``,
        ``""``).
    step : ndarray
        The step the settling run started from [m (rad)].
    settling_time : ndarray
        Time [s] from which the body rests for good (exact simulator); ``inf`` if it
        diverged or did not rest within the horizon (``settled`` False).
    settled, diverged : ndarray of bool
    final_error : ndarray
        |x| at rest [m (rad)] (NaN if not settled).
    error_band : ndarray
        (f_S + k_p quantum/2)/(k_p + k) [m (rad)]: where the body can rest.
    linear_stable : ndarray of bool
        The frictionless loop is stable (spectral radius < 1, :func:`loop_eigenvalues`);
        not evaluated (False) with integral action and the unit delay or a latency.
    linear_stable_formula : ndarray
        ``fs.formulas.pd_stable`` (1.0/0.0; NaN where it does not apply: stiffness, latency);
        with integral action the Jury region p/2 < d < 2, p_i < ``pid_integral_gain_limit``
        (derived for b = k = 0 without delay and latency; NaN otherwise).
    hunting : ndarray of bool
        With integral action: the settling run ends in a sustained stick-slip cycle around
        the target (``fs.analysis.hunting_cycle``: stiction f_S > f_C). False for k_i = 0
        (no run is made) and where the run settles, stops or diverges.
    hunting_period : ndarray
        Mean period T [s] of the hunting cycle: between stick phases on the same side of
        the target, over the whole cycles in the second half of an exact run from ``step``
        (the run is doubled from the settling horizon up to ``MAX_HUNTING_HORIZON``
        samples until at least 10 cycles decide it; ``n_samples`` fixes it); ``inf``
        without hunting.
    hunting_frequency : ndarray
        1/T [Hz]; 0.0 without hunting.
    hunting_amplitude : ndarray
        Half the peak-to-peak of x(t) over the measured cycles [m (rad)] (the exact
        reversals, the largest excursion from the target); 0.0 without hunting. In
        dimensionless form the loop depends on p, d, p_i, delta, f_S/f_C only, so at fixed
        (p, d, p_i, delta, f_S/f_C) the amplitude scales with psi = f_C t_s^2/m and the
        frequency with 1/t_s (tested).
    hunting_cycles : ndarray of int64
        The number of whole cycles measured (0 without hunting).
    hunting_state : ndarray of str
        ``fs.analysis.hunting_cycle``'s verdict: ``"hunting"``, ``"settling"`` (the stick
        positions shrink: Coulomb friction), ``"stopped"``, ``"diverged"``, ``"too_short"``
        (fewer than 10 cycles even in the longest run: undecided, not "no hunting"); ``""``
        for k_i = 0.
    hunting_frequency_formula, hunting_amplitude_formula : ndarray
        The quasi-static continuous-time cycle derived in ``fricsym.derive.ch6_integral``
        (``fs.formulas.hunting_period_quasi_static``, ``hunting_amplitude_quasi_static``:
        a* = (f_S - f_C)(1 + q)/(2 k_p), q = exp(-pi zeta/sqrt(1 - zeta^2)),
        zeta = (k_d + b)/(2 sqrt(k_p m))) [Hz, m (rad)]; NaN where it does not apply
        (k_i = 0, f_S = f_C, k > 0, zeta >= 1). An approximation for p << 1 and slow
        wind-up: on the disk (p = 0.036, d = 0.1, f_S = 1.5 f_C, p_i = 0.05 p_i,max) the
        exact sampled cycle is 5.9 % larger in amplitude and its period 7.3 % shorter; the
        same loop sampled at t_s/4: 2.1 % and 2.6 % (tests/test_design_hunting.py).
    limits : GainLimits
    """

    system: object
    rotation: bool
    k_p: np.ndarray
    k_d: np.ndarray
    k_i: np.ndarray
    p: np.ndarray
    d: np.ndarray
    p_i: np.ndarray
    largest_step: np.ndarray
    largest_step_formula: np.ndarray
    formula: np.ndarray
    step: np.ndarray
    settling_time: np.ndarray
    settled: np.ndarray
    diverged: np.ndarray
    final_error: np.ndarray
    error_band: np.ndarray
    linear_stable: np.ndarray
    linear_stable_formula: np.ndarray
    hunting: np.ndarray
    hunting_period: np.ndarray
    hunting_frequency: np.ndarray
    hunting_amplitude: np.ndarray
    hunting_cycles: np.ndarray
    hunting_state: np.ndarray
    hunting_frequency_formula: np.ndarray
    hunting_amplitude_formula: np.ndarray
    limits: GainLimits

    @property
    def position_unit(self) -> str:
        return "rad" if self.rotation else "m"

    @property
    def gain_unit(self) -> str:
        return "N m/rad" if self.rotation else "N/m"

    def feasible(self, step, accuracy=None):
        """Gains whose largest safe step exceeds ``step`` and whose band is within ``accuracy``.

        Parameters
        ----------
        step : float
            Required step [m (rad)], > 0.
        accuracy : float, optional
            Required final accuracy [m (rad)], > 0: error_band <= accuracy.

        Returns
        -------
        ndarray of bool
        """
        step = V.check_positive("step", step)
        ok = self.largest_step > step
        if accuracy is not None:
            ok &= self.error_band <= V.check_positive("accuracy", accuracy)
        return ok

    def columns(self):
        """(header, unit, values) of the table's columns."""
        pos, gain = self.position_unit, self.gain_unit
        integral = [("k_i", gain.replace("/", "/(") + " s)", self.k_i)] if np.any(self.k_i > 0) else []
        hunting = [("hunting_frequency", "Hz", self.hunting_frequency),
                   ("formula_hunting_frequency", "Hz", self.hunting_frequency_formula),
                   ("hunting_amplitude", pos, self.hunting_amplitude),
                   ("formula_hunting_amplitude", pos, self.hunting_amplitude_formula),
                   ] if np.any(self.k_i > 0) else []
        return [
            ("k_p", gain, self.k_p), ("k_d", gain.replace("/", " s/"), self.k_d), *integral, ("p", "1", self.p),
            ("largest_step", pos, self.largest_step), ("formula_step", pos, self.largest_step_formula),
            ("formula", "", self.formula), ("step", pos, self.step), ("settling_time", "s", self.settling_time),
            ("final_error", pos, self.final_error), ("error_band", pos, self.error_band),
            ("linear_stable", "", self.linear_stable), *hunting,
        ]

    def to_table(self, fmt="text"):
        """The per-gain table as text: ``"text"`` (aligned), ``"markdown"`` or ``"csv"``."""
        V.check_choice("fmt", fmt, ("text", "markdown", "csv"))
        cols = self.columns()
        head = [f"{name} [{unit}]" if unit else name for name, unit, _ in cols]
        body = [[_cell(values[i]) for _, _, values in cols] for i in range(self.k_p.size)]
        if fmt == "csv":
            return "\n".join(",".join(row) for row in [head] + body) + "\n"
        if fmt == "markdown":
            lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
            return "\n".join(lines + ["| " + " | ".join(row) + " |" for row in body]) + "\n"
        widths = [max(len(h), *(len(r[c]) for r in body)) for c, h in enumerate(head)]
        fmt_row = lambda row: "  ".join(cell.rjust(w) for cell, w in zip(row, widths))  # noqa: E731
        return "\n".join([fmt_row(head)] + [fmt_row(r) for r in body]) + "\n"

    def plot(self, ax=None):
        """Chart in physical units: k_p (log) vs the largest safe step, colour = settling time.

        The exact boundary (line), the derived formula (dashed), the error band (shaded:
        where the body may rest) and, per gain, the settling run's step coloured by its
        settling time (crosses: did not settle; plus signs and triangles: the run hunts,
        with its hunting amplitude). Returns the figure.
        """
        import matplotlib.pyplot as plt

        if ax is None:
            fig, ax = plt.subplots(figsize=(7.0, 4.0))
        else:
            fig = ax.figure
        pos = self.position_unit
        finite = np.isfinite(self.largest_step)
        ax.plot(self.k_p[finite], self.largest_step[finite], "-", color="C0", lw=1.6,
                label="largest step that settles (exact boundary search)")
        has_formula = np.isfinite(self.largest_step_formula)
        if has_formula.any():
            ax.plot(self.k_p[has_formula], self.largest_step_formula[has_formula], "--", color="C1", lw=1.2,
                    label="derived formula")
        ax.fill_between(self.k_p, 1e-300, self.error_band, color="0.8", alpha=0.7,
                        label=r"final error band $(f_S + k_p q/2)/(k_p + k)$")
        ax.plot(self.k_p, self.error_band, color="0.5", lw=0.8)
        ok = self.settled
        if ok.any():
            sc = ax.scatter(self.k_p[ok], self.step[ok], c=self.settling_time[ok], cmap="viridis", s=28,
                            zorder=3, label="settling run (colour: settling time)")
            fig.colorbar(sc, ax=ax, label="settling time [s]")
        hunts = self.hunting
        if (~ok & ~hunts).any():
            ax.scatter(self.k_p[~ok & ~hunts], self.step[~ok & ~hunts], marker="x", color="C3", zorder=3,
                       label="did not settle")
        if hunts.any():  # integral action with stiction: the run hunts around the target instead
            ax.scatter(self.k_p[hunts], self.step[hunts], marker="+", color="C3", zorder=3, label="run from (hunts)")
            ax.plot(self.k_p[hunts], self.hunting_amplitude[hunts], "v-", color="C4", ms=5, lw=1.0, zorder=3,
                    label="hunting amplitude (integral action)")
            quasi = hunts & np.isfinite(self.hunting_amplitude_formula)
            if quasi.any():
                ax.plot(self.k_p[quasi], self.hunting_amplitude_formula[quasi], ":", color="C4", lw=1.2,
                        label="hunting amplitude, quasi-static formula")
        from matplotlib.ticker import FuncFormatter

        ax.set_xscale("log")
        ax.set_yscale("log")
        # plain numbers at 1, 2 and 5 per decade (the default labels every minor tick of a
        # narrow k_p range in scientific notation, overlapping)
        ax.xaxis.set_major_formatter(FuncFormatter(lambda v, _: f"{v:g}"))
        ax.xaxis.set_minor_formatter(FuncFormatter(
            lambda v, _: f"{v:g}" if v > 0 and round(v / 10 ** math.floor(math.log10(v))) in (2, 5) else ""))
        top = np.nanmax(np.concatenate([self.largest_step[finite], self.step, self.error_band]))
        bottom = np.nanmin(np.concatenate([self.error_band, self.step, self.hunting_amplitude[hunts]]))
        ax.set_ylim(bottom / 3.0, top * 3.0)
        ax.set(xlabel=f"$k_p$ [{self.gain_unit}]", ylabel=f"step, error [{pos}]")
        sysm = self.system
        mass = "$J$ = {:.4g} kg m$^2$" if self.rotation else "$m$ = {:.4g} kg"
        fric = r"$\tau_C$ = {:.4g} N m" if self.rotation else "$f_C$ = {:.4g} N"
        ax.set_title(f"{mass.format(sysm.m)}, {fric.format(sysm.f_C)}, $t_s$ = {sysm.t_s:g} s, "
                     f"delay = {sysm.delay}", fontsize="medium")
        ax.legend(fontsize="x-small", loc="best")
        return fig


def _cell(value):
    if isinstance(value, (bool, np.bool_)):
        return "yes" if value else "no"
    if isinstance(value, str):
        return value or "-"
    value = float(value)
    if math.isnan(value):
        return "-"
    if math.isinf(value):
        return "inf"
    return f"{value:.4g}"


# ---------------------------------------------------------------------------------------
# design()
# ---------------------------------------------------------------------------------------
def error_band(k_p, f_C, *, f_S=None, quantum=0.0, k=0.0):
    """Half-width of the set where the loop can rest, (f_S + k_p quantum/2)/(k_p + k) [m (rad)].

    At rest the held force -k_p y (y the encoder reading, |y - x| <= quantum/2) plus the
    spring -k x cannot break friction away while |k_p y + k x| <= f_S (thesis Eq. 2.12 with
    static friction f_S >= f_C; f_S = f_C by default); the widest such |x| is the band.
    Without stiction, encoder and spring it is f0 = f_C/k_p.

    Parameters
    ----------
    k_p : float or array_like
        Proportional gain [N/m (N m/rad)], > 0.
    f_C : float
        Coulomb friction [N (N m)], >= 0.
    f_S : float, optional
        Static friction [N], >= f_C.
    quantum : float, optional
        Encoder resolution [m (rad)], >= 0.
    k : float, optional
        Physical stiffness [N/m], >= 0.
    """
    k_p = V.check_positive("k_p", k_p)
    f_C = V.check_nonnegative("f_C", f_C)
    stick = f_C if f_S is None else V.check_nonnegative("f_S", f_S)
    quantum = V.check_nonnegative("quantum", quantum)
    k = V.check_nonnegative("k", k)
    return (stick + np.asarray(k_p) * quantum / 2.0) / (np.asarray(k_p) + k)


def _pick(name_a, a, name_b, b, required=True):
    if a is not None and b is not None:
        raise ValueError(f"give {name_a} or {name_b}, not both")
    if a is None and b is None:
        if required:
            raise ValueError(f"{name_a} (or {name_b}) is required")
        return None, False
    return (a, False) if a is not None else (b, True)


def _gains(name, value):
    if isinstance(value, (str, bytes)):
        raise ValueError(f"{name} must be a real number or an array of real numbers, got the string {value!r}")
    arr = np.atleast_1d(V.as_float_array(name, value)).astype(float)
    if arr.ndim != 1:
        raise ValueError(f"{name} must be a number or a 1-D array, got shape {arr.shape}")
    return arr


def _per_gain(name, value, gains):
    """A gain >= 0 given as one number for all k_p or one per k_p, as an array like ``gains``."""
    arr = _gains(name, value)
    V.check_nonnegative(name, arr)
    if arr.size == 1:
        return np.full(gains.shape, arr[0])
    if arr.shape != gains.shape:
        raise ValueError(f"{name} must be one number or one per k_p ({gains.size}), got {arr.size}")
    return arr


def _formula_step(sys):
    """(value [m], name) of the derived critical position where a formula applies."""
    from . import formulas
    from .formulas.ch3 import STICKING_ORBIT_RANGE

    plain = sys.k == 0.0 and sys.k_d == 0.0 and sys.f_C > 0.0 and not _extras_of(sys)
    if not plain:
        return math.nan, ""
    p, psi = sys.p, sys.psi
    try:
        if sys.delay == 1:
            if sys.b == 0.0 and p < 16.0:
                return float(formulas.critical_initial_position_delayed(p, psi)), "delayed"
            return math.nan, ""
        if sys.b > 0.0:
            return float(formulas.critical_initial_position_damped(p, psi, sys.delta)), "damped"
        if p < STICKING_ORBIT_RANGE[0]:
            return float(formulas.critical_initial_position(p, psi)), "peak_map"
        if p <= STICKING_ORBIT_RANGE[1]:
            return float(formulas.critical_initial_position(p, psi, method="sticking_orbit")), "sticking_orbit"
    except ValueError:  # outside a formula's validity (e.g. real eigenvalues of W_b)
        pass
    return math.nan, ""


def _extras_of(sys):
    """The parameters of a newer core that no derived formula covers, when set."""
    out = {}
    for name, default in (("latency", 0.0), ("quantum", 0.0), ("k_i", 0.0)):
        if getattr(sys, name, default) != default:
            out[name] = getattr(sys, name)
    if getattr(sys, "f_S", None) not in (None, getattr(sys, "f_C", None)):
        out["f_S"] = sys.f_S
    return out


def _horizon(sys, step):
    """Samples for a settling run: ~20 half cycles per f0 of step, clipped (a horizon only)."""
    theta = min(math.sqrt(sys.p), math.pi / 2)  # angle per sample, roughly; a horizon needs no more
    half = math.pi / theta
    f0 = sys.f_C / (sys.k_p + sys.k) if sys.f_C > 0 else step
    n = 20.0 * half * (step / f0 + 5.0)
    return int(min(MAX_HORIZON, max(MIN_HORIZON, math.ceil(n))))


def design(m=None, f_C=None, *, J=None, tau_C=None, t_s, k_p, k_d=0.0, f_S=None, tau_S=None, delay=0,
           latency=0.0, b=0.0, k=0.0, k_i=0.0, quantum=0.0, step=None, n_samples=None, rtol=1e-6, progress=False,
           workers=1, client=None):
    """Per-gain design answers in physical units (module docstring): safe step, settling, accuracy.

    Model: m x'' + b x' + k x + f_C sgn(x') = f_u,j on [t_j, t_j + t_s) (thesis Eqs. 2.16,
    2.21, 2.22, 2.28 with damping), f_u,j = -k_p x_{j-d} - k_d v_{j-d}.

    Parameters
    ----------
    m, f_C : float
        Mass [kg] and Coulomb friction [N] (a slide), m > 0, f_C > 0; or
    J, tau_C : float
        Inertia [kg m^2] and friction torque [N m] (a rotation: positions in rad).
    t_s : float
        Sampling time [s], > 0.
    k_p : float or array_like, 1-D
        Proportional gains [N/m (N m/rad)], each > 0.
    k_d : float or array_like, optional
        Derivative gains [N s/m], >= 0: a number for all k_p, or one per k_p.
    f_S (tau_S) : float, optional
        Static friction [N (N m)] >= f_C (needs the core's stiction; the band uses it anyway).
    delay : {0, 1}, optional
        Samples of delay (Eq. 2.21: 1).
    latency : float, optional
        Computation latency [s], 0 <= latency <= t_s (needs the core's latency).
    b, k : float, optional
        Viscous damping [N s/m] and physical stiffness [N/m] (k_t of the pendulum), >= 0.
    k_i : float or array_like, optional
        Integral gain [N/(m s) (N m/(rad s))] on I_j = t_s sum y_i, >= 0: a number for all
        k_p, or one per k_p. The PID loop is stable without friction for p/2 < d < 2 and
        p_i = k_i t_s^3/m < 2p(2d - p)/(p + 4 - 2d) (PI alone never); k_i > 0 adds the
        hunting columns.
    quantum : float, optional
        Encoder resolution [m (rad)], >= 0 (2 pi/2000 for 2000 counts/rev); widens the
        band by k_p quantum/2/(k_p + k) (loop quantisation needs the core's ``quantum``).
    step : float, optional
        Step [m (rad)] for the settling runs, > 0; default half of each gain's largest
        safe step (0.5 rad/m where every step settles).
    n_samples : int, optional
        Horizon of the settling runs [samples]; default ~20 half cycles per f0 of step,
        within [1000, 200000].
    rtol : float, optional
        Relative accuracy of the boundary search (``fs.analysis.critical_initial_position``),
        1e-12 <= rtol < 0.1; 1e-3 is three times faster where the loop grows slowly (a stiff
        pendulum, |lambda| close to 1).
    progress : bool, optional
        Show a tqdm progress bar over the gains (if tqdm is installed).
    workers, client : optional
        Spread the gains over worker processes (``workers``, -1 = every core) or a Dask cluster
        (``client``), see ``fricsym.parallel``; the result is the same whichever runs it.

    Returns
    -------
    DesignResult

    Raises
    ------
    ValueError
        Naming the argument (both or neither of m/J, non-positive gains, f_S < f_C, a
        k_d array of another length, ...); ``TypeError`` for a string given as a number.
    """
    from . import formulas
    from .analysis import critical_initial_position
    from .simulation import SampledOscillator, simulate

    mass, rotation = _pick("m", m, "J", J)
    fric, rot_f = _pick("f_C", f_C, "tau_C", tau_C)
    if rot_f != rotation:
        raise ValueError("give m with f_C (a slide) or J with tau_C (a rotation)")
    mass = V.check_scalar("J" if rotation else "m", mass, V.check_positive)
    fric = V.check_scalar("tau_C" if rotation else "f_C", fric, V.check_positive)
    static, _ = _pick("f_S", f_S, "tau_S", tau_S, required=False)
    if static is not None:
        static = V.check_scalar("f_S", static, V.check_positive)
        if static < fric:
            raise ValueError(f"f_S (static friction) must be >= f_C = {fric:g}, got {static:g}")
    t_s = V.check_scalar("t_s", t_s, V.check_positive)
    gains = _gains("k_p", k_p)
    V.check_positive("k_p", gains)
    kd = _per_gain("k_d", k_d, gains)
    delay = V.check_int("delay", delay, 0, 1)
    latency = V.check_scalar("latency", latency, V.check_nonnegative)
    if latency > t_s:
        raise ValueError(f"latency must satisfy 0 <= latency <= t_s = {t_s:g} s, got {latency:g}")
    b = V.check_scalar("b", b, V.check_nonnegative)
    k = V.check_scalar("k", k, V.check_nonnegative)
    ki = _per_gain("k_i", k_i, gains)
    quantum = V.check_scalar("quantum", quantum, V.check_nonnegative)
    if step is not None:
        step = V.check_scalar("step", step, V.check_positive)
    if n_samples is not None:
        n_samples = V.check_int("n_samples", n_samples, 1)
    rtol = V.check_scalar("rtol", rtol, V.check_positive)
    V.check_bool("progress", progress)
    # the newer core's parameters only when asked for: today's core works, a newer one is used
    extra = {name: value for name, value, default in
             (("f_S", static, None), ("latency", latency, 0.0), ("quantum", quantum, 0.0))
             if value != default}

    n = gains.size
    out = {name: np.full(n, np.nan) for name in
           ("largest_step", "largest_step_formula", "step", "settling_time", "final_error", "linear_stable_formula",
            "hunting_period", "hunting_frequency", "hunting_amplitude")}
    hunting = np.zeros(n, dtype=bool)
    hunting_cycles = np.zeros(n, dtype=np.int64)
    hunting_state = np.empty(n, dtype=object)
    formula_name = np.empty(n, dtype=object)
    settled = np.zeros(n, dtype=bool)
    diverged = np.zeros(n, dtype=bool)
    linear_stable = np.zeros(n, dtype=bool)
    systems = [SampledOscillator(mass, fric, float(kp), t_s, b=b, k=k, k_d=float(kdd), delay=delay, **extra,
                                 **({"k_i": float(kii)} if kii > 0.0 else {}))
               for kp, kdd, kii in zip(gains, kd, ki)]
    bar = None
    if progress:
        try:
            from tqdm import tqdm

            bar = tqdm(total=n, desc="gains", unit="gain")
        except ImportError:  # the bar is a convenience: the sweep runs without it
            pass

    def store(i, result):
        (out["largest_step"][i], out["largest_step_formula"][i], formula_name[i], linear_stable[i],
         out["linear_stable_formula"][i], out["step"][i], settled[i], diverged[i], out["settling_time"][i],
         out["final_error"][i], hunting[i], out["hunting_period"][i], out["hunting_frequency"][i],
         out["hunting_amplitude"][i], hunting_cycles[i], hunting_state[i]) = result
        if bar is not None:
            bar.update(1)

    from .parallel import run_chunks

    specs = ((sys, step, n_samples, rtol, sys.k_i, k, delay, "latency" in extra, t_s) for sys in systems)
    try:
        run_chunks(_one_gain, specs, store, workers=workers, client=client)
    finally:
        if bar is not None:
            bar.close()
    band = error_band(gains, fric, f_S=static, quantum=quantum, k=k)
    formula_hunt = np.array([_hunting_formula(sys) for sys in systems]).reshape(n, 2)
    return DesignResult(
        system=systems[0], rotation=rotation, k_p=gains, k_d=kd, k_i=ki, p=gains * t_s**2 / mass, d=kd * t_s / mass,
        p_i=ki * t_s**3 / mass,
        largest_step=out["largest_step"], largest_step_formula=out["largest_step_formula"],
        formula=formula_name.astype(str), step=out["step"], settling_time=out["settling_time"], settled=settled,
        diverged=diverged, final_error=out["final_error"], error_band=band, linear_stable=linear_stable,
        linear_stable_formula=out["linear_stable_formula"], hunting=hunting, hunting_period=out["hunting_period"],
        hunting_frequency=out["hunting_frequency"], hunting_amplitude=out["hunting_amplitude"],
        hunting_cycles=hunting_cycles, hunting_state=hunting_state.astype(str),
        hunting_frequency_formula=formula_hunt[:, 0], hunting_amplitude_formula=formula_hunt[:, 1],
        limits=_limits(mass, t_s, b, k, delay, extra),
    )


def _one_gain(spec):
    """Pure task: the answers of ``design`` for one gain (the boundary search and one exact run)."""
    from . import formulas
    from .analysis import critical_initial_position, hunting_cycle, stop_boundary
    from .analysis.hunting import TOO_SHORT
    from .simulation import SampledOscillator, simulate

    sys, step, n_samples, rtol, k_i, k, delay, has_latency, t_s = spec
    integral_action = k_i > 0.0
    stable = False
    if not integral_action or (delay == 0 and not has_latency):  # what loop_eigenvalues covers
        stable = bool(np.max(np.abs(loop_eigenvalues(sys))) < 1.0 - 1e-12)
    plain = SampledOscillator(sys.m, sys.f_C, sys.k_p, t_s, b=sys.b, k=sys.k, k_d=sys.k_d,
                              delay=1 if sys.latency > 0.5 * t_s else delay)
    if integral_action:
        # no run stops for good off y = 0 (the integral breaks it loose), so "settles" means
        # "does not diverge": every step with a stable frictionless loop (friction is a bounded
        # input), else the first diverging start of a scan (a lower bound, see _divergence_boundary)
        largest = math.inf
        if not stable:
            plain_crit = critical_initial_position(plain, rtol=1e-3)
            top = 4.0 * plain_crit if math.isfinite(plain_crit) else 1e3 * plain.f0
            horizon = n_samples if n_samples is not None else _horizon(plain, top)
            largest = _divergence_boundary(sys, 1.001 * plain.f0, top, horizon, max(rtol, 1e-6))
    elif sys.has_variants:
        # stiction, latency or a quantiser: no escape-region proof, so the boundary is the
        # first start in (f0, 4 x the plain loop's boundary] that does not stop within a
        # horizon long enough for the plain loop's growth (a lower bound, see stop_boundary)
        top = 4.0 * critical_initial_position(plain, rtol=1e-3)
        largest = math.inf
        if math.isfinite(top):
            horizon = n_samples if n_samples is not None else _horizon(plain, top)
            largest = stop_boundary(sys, 1.001 * plain.f0, top, n_samples=horizon, rtol=max(rtol, 1e-6))
    else:
        largest = critical_initial_position(sys, rtol=rtol)
    formula_value, formula_name = _formula_step(sys)
    stable_formula = math.nan
    if k == 0.0 and not has_latency and not integral_action:
        stable_formula = float(formulas.pd_stable(sys.p, sys.d, delay=delay, delta=sys.delta))
    elif integral_action and k == 0.0 and sys.b == 0.0 and delay == 0 and not has_latency:
        # the Jury region of the sampled PID loop (fricsym.derive.ch6_integral)
        stable_formula = float(sys.p / 2 < sys.d < 2.0 and
                               sys.p_i < float(formulas.pid_integral_gain_limit(sys.p, sys.d)))
    x0 = step if step is not None else (0.5 * largest if math.isfinite(largest) else 0.5)
    horizon = n_samples if n_samples is not None else _horizon(sys, x0)
    tr = simulate(sys, x0, 0.0, n_samples=horizon)
    cycle = None
    if integral_action:
        cycle = hunting_cycle(tr)
        # the steady state is the run's second half: lengthen the run until it is decided
        while n_samples is None and cycle.state == TOO_SHORT and horizon < MAX_HUNTING_HORIZON:
            horizon = min(2 * horizon, MAX_HUNTING_HORIZON)
            tr = simulate(sys, x0, 0.0, n_samples=horizon)
            cycle = hunting_cycle(tr)
    settling, final = math.inf, math.nan
    if tr.stopped:
        settling = float(tr.stop_index) * t_s
        final = abs(float(tr.x[-1]))
    hunt = (False, math.inf, 0.0, 0.0, 0, "") if cycle is None else (
        cycle.hunting, cycle.period, cycle.frequency, cycle.amplitude, cycle.n_cycles, cycle.state)
    return (largest, formula_value, formula_name, stable, stable_formula, x0, bool(tr.stopped), bool(tr.diverged),
            settling, final, *hunt)


def _hunting_formula(sys):
    """(frequency [Hz], amplitude [m]) of the quasi-static hunting cycle; NaN where it does not apply."""
    from . import formulas

    if sys.k_i == 0.0 or sys.f_S <= sys.f_C or sys.k != 0.0:
        return math.nan, math.nan
    args = (sys.p, sys.d, sys.delta)
    ratio = sys.f_S / sys.f_C
    try:
        period = float(formulas.hunting_period_quasi_static(*args, sys.p_i, ratio)) * sys.t_s
        amplitude = float(formulas.hunting_amplitude_quasi_static(*args, sys.psi, ratio))
    except ValueError:  # overdamped slip (zeta >= 1): no overshoot, the formula has no real value
        return math.nan, math.nan
    return 1.0 / period, amplitude


def _divergence_boundary(sys, lo, hi, horizon, rtol):
    """The smallest start at rest in [lo, hi] [m] that diverges within ``horizon`` samples.

    A scan of 32 log-spaced starts with ``simulate_batch`` (its divergence flag: 1e3 times
    the start), then bisection of the first bracket to ``rtol``; ``inf`` if no scanned start
    diverges. Like ``stop_boundary``: a lower bound that tightens with the horizon.
    """
    from .simulation import simulate, simulate_batch

    starts = np.geomspace(lo, hi, 32)
    diverges = simulate_batch(sys, starts, n_samples=horizon).diverged
    if not diverges.any():
        return math.inf
    first = int(np.argmax(diverges))
    if first == 0:
        return float(lo)
    a, b = float(starts[first - 1]), float(starts[first])
    while b - a > rtol * b:
        mid = 0.5 * (a + b)
        if simulate(sys, mid, 0.0, n_samples=horizon).diverged:
            b = mid
        else:
            a = mid
    return 0.5 * (a + b)


def _limits(mass, t_s, b, k, delay, extra):
    from . import formulas

    delta = b * t_s / mass
    to_k_p = mass / t_s**2
    plain = k == 0.0 and "latency" not in extra
    p_max = math.nan
    if plain and delta == 0.0:
        # undamped: |lambda| = sqrt(1 + p/2) > 1 (§3.1); with the delay the dominant root of the
        # cubic is outside the unit circle as well (fs.formulas.delayed_dominant_root)
        p_max = 0.0
    elif plain and delay == 0:
        p_max = float(formulas.stability_limit_gain(delta))
    ns = float(formulas.neimark_sacker_gain(delta)) * to_k_p if k == 0.0 else math.nan
    pd = np.asarray(formulas.pd_delayed_gain_limit(delta)) if k == 0.0 else np.array([math.nan, math.nan])
    return GainLimits(p_control_k_p_max=p_max * to_k_p, neimark_sacker_k_p=ns,
                      pd_delayed_k_p_max=float(pd[0]) * to_k_p, pd_delayed_k_d=float(pd[1]) * mass / t_s)


# ---------------------------------------------------------------------------------------
# The command line: python -m fricsym design ...
# ---------------------------------------------------------------------------------------
def _range(text):
    """'lo:hi' or 'lo:hi:n' -> (lo, hi, n or None)."""
    parts = text.split(":")
    if len(parts) not in (2, 3):
        raise argparse.ArgumentTypeError(f"expected LO:HI or LO:HI:N, got {text!r}")
    try:
        lo, hi = float(parts[0]), float(parts[1])
        n = int(parts[2]) if len(parts) == 3 else None
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected numbers in LO:HI[:N], got {text!r}") from None
    if not (0 < lo < hi < math.inf):
        raise argparse.ArgumentTypeError(f"need 0 < LO < HI, got {text!r}")
    if n is not None and n < 1:
        raise argparse.ArgumentTypeError(f"need N >= 1, got {text!r}")
    return lo, hi, n


def _parser():
    parser = argparse.ArgumentParser(
        prog="python -m fricsym design",
        description="Gain design of a sampled position loop with Coulomb friction, in physical units: per "
                    "k_p the largest step that settles, the settling time, the final error band.")
    what = parser.add_argument_group("the plant (a rotation: --J/--tau-C; a slide: --m/--f-C)")
    what.add_argument("--J", type=float, help="inertia [kg m^2]")
    what.add_argument("--tau-C", type=float, help="Coulomb friction torque [N m]")
    what.add_argument("--m", type=float, help="mass [kg]")
    what.add_argument("--f-C", type=float, help="Coulomb friction force [N]")
    what.add_argument("--b", type=float, default=0.0, help="viscous damping [N s/m] (default 0)")
    what.add_argument("--k", type=float, default=0.0, help="physical stiffness [N/m] (default 0)")
    loop = parser.add_argument_group("the controller")
    loop.add_argument("--t-s", type=float, required=True, help="sampling time [s]")
    loop.add_argument("--delay", type=int, default=0, choices=(0, 1), help="samples of delay (default 0)")
    loop.add_argument("--kp-range", type=_range, default=None,
                      help="LO:HI[:N] gains k_p, N log-spaced (default N = 20; default range: p = 1e-3 .. 4)")
    loop.add_argument("--kd", type=float, default=0.0, help="derivative gain [N s/m] (default 0)")
    loop.add_argument("--ki", "--k-i", dest="ki", type=float, default=0.0,
                      help="integral gain [N/(m s)] (default 0); with --f-S > --f-C the table gives the hunting")
    what.add_argument("--f-S", "--tau-S", dest="f_S", type=float, default=None,
                      help="static friction [N or N m], >= f_C (default: = f_C)")
    loop.add_argument("--quantum", type=float, default=0.0, help="encoder resolution [m or rad] (default 0)")
    loop.add_argument("--step", type=float, default=None,
                      help="step for the settling runs [m or rad] (default: half the largest safe step)")
    parser.add_argument("--out", type=Path, required=True, help="output folder (table and figure)")
    parser.add_argument("--no-progress", action="store_true", help="no progress bar")
    return parser


def main(argv=None) -> int:
    """``python -m fricsym design``: print the per-gain table, write ``design.csv`` and ``design.png``."""
    parser = _parser()
    args = parser.parse_args(argv)
    rotation = args.J is not None or args.tau_C is not None
    slide = args.m is not None or args.f_C is not None
    if rotation == slide:
        parser.error("give --J and --tau-C (a rotation) or --m and --f-C (a slide)")
    mass = args.J if rotation else args.m
    if mass is None or mass <= 0:
        parser.error(f"--{'J' if rotation else 'm'} must be > 0")
    if args.kp_range is None:
        lo, hi, n = 1e-3 * mass / args.t_s**2, 4.0 * mass / args.t_s**2, 20
    else:
        lo, hi, n = args.kp_range
        n = 20 if n is None else n
    gains = np.geomspace(lo, hi, n)
    plant = dict(J=args.J, tau_C=args.tau_C) if rotation else dict(m=args.m, f_C=args.f_C)
    try:
        static = {} if args.f_S is None else ({"tau_S": args.f_S} if rotation else {"f_S": args.f_S})
        result = design(**plant, t_s=args.t_s, k_p=gains, k_d=args.kd, k_i=args.ki, delay=args.delay, b=args.b,
                        k=args.k, quantum=args.quantum, step=args.step, progress=not args.no_progress, **static)
    except (ValueError, TypeError) as exc:
        parser.error(str(exc))
    args.out.mkdir(parents=True, exist_ok=True)
    (args.out / "design.csv").write_text(result.to_table("csv"), encoding="utf-8")
    import matplotlib

    matplotlib.use("Agg")  # a command line writes files; no window
    fig = result.plot()
    fig.savefig(args.out / "design.png", dpi=110, bbox_inches="tight")
    print(result.to_table("text"), end="")
    lim = result.limits
    p_limit = ("no formula for this loop" if math.isnan(lim.p_control_k_p_max) else
               "no k_p > 0 is stable" if lim.p_control_k_p_max == 0.0 else
               f"stable up to k_p = {_cell(lim.p_control_k_p_max)} {result.gain_unit}")
    print(f"gain limits without friction: P control: {p_limit}; PD with the unit delay: up to "
          f"k_p = {_cell(lim.pd_delayed_k_p_max)} {result.gain_unit} (at k_d = {_cell(lim.pd_delayed_k_d)})")
    print(f"wrote {args.out / 'design.csv'} and {args.out / 'design.png'}")
    return 0


# ``fs.design(...)`` calls :func:`design`, while ``fs.design.DesignResult`` etc. stay reachable
class _CallableModule(types.ModuleType):
    def __call__(self, *args, **kwargs):
        return design(*args, **kwargs)


_sys.modules[__name__].__class__ = _CallableModule
