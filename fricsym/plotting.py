"""The thesis' figures, drawn from computed data (no pixel baselines: tests check the data).

Each function takes the data it draws and an optional matplotlib ``Axes`` and returns the
``Axes``, so notebooks compose them and tests can inspect the plotted lines.
"""
from __future__ import annotations

import numpy as np

__all__ = ["sliding_oscillator_figure", "time_history", "envelope_lines"]


def _axes(ax):
    if ax is None:
        import matplotlib.pyplot as plt

        _, ax = plt.subplots()
    return ax


def sliding_oscillator_figure(t, phi, staircase, envelope, *, phi0, f0, omega_n, ax=None):
    """Fig. 2.12: φ(t) of the sliding oscillator with ±φ(t) (2.25) and ±Φ(t) (2.26)."""
    ax = _axes(ax)
    ax.plot(t, phi, color="C0", lw=1.6, label=r"$\varphi(t)$, Eq. (2.24)")
    ax.plot(t, staircase, color="C2", lw=1.0, label=r"$\pm\phi(t)$, Eq. (2.25)")
    ax.plot(t, -staircase, color="C2", lw=1.0)
    ax.plot(t, envelope, color="C3", lw=1.2, ls="--", label=r"$\pm\Phi(t)$, Eq. (2.26)")
    ax.plot(t, -envelope, color="C3", lw=1.2, ls="--")
    ax.set(xlabel="Time [s]", ylabel="Position [rad]",
           title=rf"Sliding oscillator: $\varphi_0$ = {phi0:g} rad, $f_0$ = {f0:g} rad, "
                 rf"$\omega_n$ = {omega_n / np.pi:g}$\pi$ rad/s")
    ax.legend(loc="upper right", fontsize="small")
    return ax


def time_history(t, x, *, ax=None, label=None, sampled=None, **style):
    """A position time history; ``sampled=(t_j, x_j)`` adds the sampled states as dots."""
    ax = _axes(ax)
    ax.plot(t, x, label=label, **style)
    if sampled is not None:
        ax.plot(*sampled, ".", ms=3, color=style.get("color", "k"))
    ax.set(xlabel="Time [s]", ylabel="Position")
    return ax


def envelope_lines(t, envelope, *, ax=None, label=None, **style):
    """±envelope(t) as two lines of one style."""
    ax = _axes(ax)
    style = {"ls": "--", "lw": 1.0, "color": "C3", **style}
    ax.plot(t, envelope, label=label, **style)
    ax.plot(t, -np.asarray(envelope), **style)
    return ax


def friction_law_curve(law, v, *, ax=None, label=None, style="-", scale=1e3, **line):
    """The force–velocity curve of a static friction law (§1.1), in units of 1/``scale`` N (mN).

    Draws ``law.steady_state_force(v)`` and, for a law that can stick (finite
    ``breakaway_force``), the set-valued part at v = 0 as a vertical segment from
    -breakaway to +breakaway force: at rest the friction balances any applied force up to
    it. Karnopp's law sticks over a band |v| < D_v instead, which the caller shades.
    """
    from .friction import Karnopp

    ax = _axes(ax)
    line = {"lw": 1.5, **line}
    curve, = ax.plot(v, law.steady_state_force(v) * scale, style, label=label, **line)
    if np.isfinite(law.breakaway_force) and not isinstance(law, Karnopp):
        ax.plot([0, 0], [-law.breakaway_force * scale, law.breakaway_force * scale], color=curve.get_color(),
                lw=2.2)
    return ax


__all__ += ["friction_law_curve"]
