"""The result of a design: :class:`DesignResult`, its table and its chart, in physical units."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING, cast

import numpy as np

from .. import _validation as V
from .limits import GainLimits

if TYPE_CHECKING:
    from matplotlib.axes import Axes
    from matplotlib.figure import Figure

    from ..simulation.system import SampledOscillator

__all__ = ["DesignResult", "format_cell"]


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
        (fewer than 10 cycles even in the longest run: undecided, not "no hunting"),
        ``"quasi_static"`` (a slow wind-up: a slip lasts at most 1e-3 of a wind-up, and the
        cycle is decided from one exact slip, ``fs.analysis.hunting.quasi_static_cycle``,
        within about 0.13 %; ``hunting_cycles`` 0; with Coulomb friction and no compensation
        the same slow wind-up is decided ``"settling"``: the body creeps to the target);
        ``""`` for k_i = 0.
    hunting_frequency_formula, hunting_amplitude_formula : ndarray
        The quasi-static continuous-time cycle derived in ``fricsym.derive.ch6_integral``
        (``fs.formulas.hunting_period_quasi_static``, ``hunting_amplitude_quasi_static``:
        a* = (f_S - f_C)(1 + q)/(2 k_p), q = exp(-pi zeta/sqrt(1 - zeta^2)),
        zeta = (k_d + b)/(2 sqrt(k_p m)); with friction compensation f_hat_C
        ``hunting_period_compensated``, ``hunting_amplitude_compensated`` of
        ``fricsym.derive.ch7_tracking``: f_S - f_C + f_hat_C in place of f_S - f_C, the slip
        running against f_C - f_hat_C) [Hz, m (rad)]; NaN where it does not apply
        (k_i = 0, f_S = f_C, k > 0, zeta >= 1). An approximation for p << 1 and slow
        wind-up: on the disk (p = 0.036, d = 0.1, f_S = 1.5 f_C, p_i = 0.05 p_i,max) the
        exact sampled cycle is 5.9 % larger in amplitude and its period 7.3 % shorter; the
        same loop sampled at t_s/4: 2.1 % and 2.6 % (tests/test_design_hunting.py).
    limits : GainLimits
    ramp : float or None
        The ramp's speed V [m/s (rad/s)] of the tracking answers (``design(ramp=...)``); None: none.
    tracking_error : ndarray
        r - x at the end of the exact ramp run from rest [m (rad)]
        (``fs.analysis.ramp_response``): the steady tracking error where the ramp is followed
        smoothly, (f_C - f_hat_C + b V)/k_p for PD control with k = 0; the last lag of the
        cycle where it stick-slips. NaN without a ramp.
    tracking_state : ndarray of str
        How the ramp is followed: ``"smooth"``, ``"stick-slip"``, or for a loop that is not
        stable without friction ``"growing"``/``"diverged"``/``"reversing"``
        (``fs.analysis.tracking``); ``""`` without a ramp.
    critical_velocity : ndarray
        V_c [m/s (rad/s)] (``fs.analysis.critical_velocity``): the loop stick-slips below it,
        not above; 0.0 where no speed from 1e-3 f0/t_s on stick-slips, ``inf`` where every
        speed up to 1e3 f0/t_s does; NaN without a ramp.
    """

    system: SampledOscillator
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
    ramp: float | None
    tracking_error: np.ndarray
    tracking_state: np.ndarray
    critical_velocity: np.ndarray

    @property
    def position_unit(self) -> str:
        return "rad" if self.rotation else "m"

    @property
    def gain_unit(self) -> str:
        return "N m/rad" if self.rotation else "N/m"

    def feasible(self, step: float, accuracy: float | None = None) -> np.ndarray:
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

    def columns(self) -> list[tuple[str, str, np.ndarray]]:
        """(header, unit, values) of the table's columns."""
        pos, gain = self.position_unit, self.gain_unit
        integral = [("k_i", gain.replace("/", "/(") + " s)", self.k_i)] if np.any(self.k_i > 0) else []
        hunting = (
            [
                ("hunting_frequency", "Hz", self.hunting_frequency),
                ("formula_hunting_frequency", "Hz", self.hunting_frequency_formula),
                ("hunting_amplitude", pos, self.hunting_amplitude),
                ("formula_hunting_amplitude", pos, self.hunting_amplitude_formula),
            ]
            if np.any(self.k_i > 0)
            else []
        )
        tracking = (
            [
                ("tracking_error", pos, self.tracking_error),
                ("tracking", "", self.tracking_state),
                ("critical_velocity", f"{pos}/s", self.critical_velocity),
            ]
            if self.ramp is not None
            else []
        )
        return [
            ("k_p", gain, self.k_p),
            ("k_d", gain.replace("/", " s/"), self.k_d),
            *integral,
            ("p", "1", self.p),
            ("largest_step", pos, self.largest_step),
            ("formula_step", pos, self.largest_step_formula),
            ("formula", "", self.formula),
            ("step", pos, self.step),
            ("settling_time", "s", self.settling_time),
            ("final_error", pos, self.final_error),
            ("error_band", pos, self.error_band),
            ("linear_stable", "", self.linear_stable),
            *hunting,
            *tracking,
        ]

    def to_table(self, fmt: str = "text") -> str:
        """The per-gain table as text: ``"text"`` (aligned), ``"markdown"`` or ``"csv"``."""
        V.check_choice("fmt", fmt, ("text", "markdown", "csv"))
        cols = self.columns()
        head = [f"{name} [{unit}]" if unit else name for name, unit, _ in cols]
        body = [[format_cell(values[i]) for _, _, values in cols] for i in range(self.k_p.size)]
        if fmt == "csv":
            return "\n".join(",".join(row) for row in [head] + body) + "\n"
        if fmt == "markdown":
            lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
            return "\n".join(lines + ["| " + " | ".join(row) + " |" for row in body]) + "\n"
        widths = [max(len(h), *(len(r[c]) for r in body)) for c, h in enumerate(head)]
        fmt_row = lambda row: "  ".join(cell.rjust(w) for cell, w in zip(row, widths, strict=False))  # noqa: E731
        return "\n".join([fmt_row(head)] + [fmt_row(r) for r in body]) + "\n"

    def plot(self, ax: Axes | None = None) -> Figure:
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
            fig = cast("Figure", ax.figure)  # the figure of a given Axes (a SubFigure's Axes are not drawn here)
        pos = self.position_unit
        finite = np.isfinite(self.largest_step)
        ax.plot(
            self.k_p[finite],
            self.largest_step[finite],
            "-",
            color="C0",
            lw=1.6,
            label="largest step that settles (exact boundary search)",
        )
        has_formula = np.isfinite(self.largest_step_formula)
        if has_formula.any():
            ax.plot(
                self.k_p[has_formula],
                self.largest_step_formula[has_formula],
                "--",
                color="C1",
                lw=1.2,
                label="derived formula",
            )
        ax.fill_between(
            self.k_p,
            1e-300,
            self.error_band,
            color="0.8",
            alpha=0.7,
            label=r"final error band $(f_S + k_p q/2)/(k_p + k)$",
        )
        ax.plot(self.k_p, self.error_band, color="0.5", lw=0.8)
        ok = self.settled
        if ok.any():
            sc = ax.scatter(
                self.k_p[ok],
                self.step[ok],
                c=self.settling_time[ok],
                cmap="viridis",
                s=28,
                zorder=3,
                label="settling run (colour: settling time)",
            )
            fig.colorbar(sc, ax=ax, label="settling time [s]")
        hunts = self.hunting
        if (~ok & ~hunts).any():
            ax.scatter(
                self.k_p[~ok & ~hunts],
                self.step[~ok & ~hunts],
                marker="x",
                color="C3",
                zorder=3,
                label="did not settle",
            )
        if hunts.any():  # integral action with stiction: the run hunts around the target instead
            ax.scatter(self.k_p[hunts], self.step[hunts], marker="+", color="C3", zorder=3, label="run from (hunts)")
            ax.plot(
                self.k_p[hunts],
                self.hunting_amplitude[hunts],
                "v-",
                color="C4",
                ms=5,
                lw=1.0,
                zorder=3,
                label="hunting amplitude (integral action)",
            )
            quasi = hunts & np.isfinite(self.hunting_amplitude_formula)
            if quasi.any():
                ax.plot(
                    self.k_p[quasi],
                    self.hunting_amplitude_formula[quasi],
                    ":",
                    color="C4",
                    lw=1.2,
                    label="hunting amplitude, quasi-static formula",
                )
        from matplotlib.ticker import FuncFormatter

        ax.set_xscale("log")
        ax.set_yscale("log")
        # plain numbers at 1, 2 and 5 per decade (the default labels every minor tick of a
        # narrow k_p range in scientific notation, overlapping)
        ax.xaxis.set_major_formatter(FuncFormatter(lambda v, _: f"{v:g}"))
        ax.xaxis.set_minor_formatter(
            FuncFormatter(
                lambda v, _: f"{v:g}" if v > 0 and round(v / 10 ** math.floor(math.log10(v))) in (2, 5) else ""
            )
        )
        top = np.nanmax(np.concatenate([self.largest_step[finite], self.step, self.error_band]))
        bottom = np.nanmin(np.concatenate([self.error_band, self.step, self.hunting_amplitude[hunts]]))
        ax.set_ylim(bottom / 3.0, top * 3.0)
        ax.set(xlabel=f"$k_p$ [{self.gain_unit}]", ylabel=f"step, error [{pos}]")
        sysm = self.system
        mass = "$J$ = {:.4g} kg m$^2$" if self.rotation else "$m$ = {:.4g} kg"
        fric = r"$\tau_C$ = {:.4g} N m" if self.rotation else "$f_C$ = {:.4g} N"
        ax.set_title(
            f"{mass.format(sysm.m)}, {fric.format(sysm.f_C)}, $t_s$ = {sysm.t_s:g} s, delay = {sysm.delay}",
            fontsize="medium",
        )
        ax.legend(fontsize="x-small", loc="best")
        return fig


def format_cell(value: float | str | np.generic) -> str:
    """One table cell: 4 significant digits, "yes"/"no", "-" for NaN and empty text, "inf"."""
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
