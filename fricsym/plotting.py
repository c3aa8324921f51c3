"""The thesis' figures, drawn from computed data (no pixel baselines: tests check the data).

Each function takes the data it draws and an optional matplotlib ``Axes`` and returns the
``Axes``, so notebooks compose them and tests can inspect the plotted lines.
:func:`check_ticks` checks a finished figure for tick labels that overlap.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import ArrayLike

from ._validation import FloatArray

if TYPE_CHECKING:  # matplotlib and the friction laws load when a figure is drawn
    from matplotlib.axes import Axes
    from matplotlib.axis import Axis
    from matplotlib.figure import Figure
    from matplotlib.text import Text

    from .friction import StaticFrictionLaw

__all__ = [
    "sliding_oscillator_figure",
    "time_history",
    "envelope_lines",
    "check_ticks",
    "TickLabelsOverlap",
    "log_ticks",
    "friction_law_curve",
]


def _axes(ax: Axes | None) -> Axes:
    if ax is None:
        import matplotlib.pyplot as plt

        _, ax = plt.subplots()
    return ax


def sliding_oscillator_figure(
    t: ArrayLike,
    phi: ArrayLike,
    staircase: FloatArray,
    envelope: FloatArray,
    *,
    phi0: float,
    f0: float,
    omega_n: float,
    ax: Axes | None = None,
) -> Axes:
    """Fig. 2.12: φ(t) of the sliding oscillator with ±φ(t) (2.25) and ±Φ(t) (2.26)."""
    ax = _axes(ax)
    ax.plot(t, phi, color="C0", lw=1.6, label=r"$\varphi(t)$, Eq. (2.24)")
    ax.plot(t, staircase, color="C2", lw=1.0, label=r"$\pm\phi(t)$, Eq. (2.25)")
    ax.plot(t, -staircase, color="C2", lw=1.0)
    ax.plot(t, envelope, color="C3", lw=1.2, ls="--", label=r"$\pm\Phi(t)$, Eq. (2.26)")
    ax.plot(t, -envelope, color="C3", lw=1.2, ls="--")
    ax.set(
        xlabel="Time [s]",
        ylabel="Position [rad]",
        title=rf"Sliding oscillator: $\varphi_0$ = {phi0:g} rad, $f_0$ = {f0:g} rad, "
        rf"$\omega_n$ = {omega_n / np.pi:g}$\pi$ rad/s",
    )
    ax.legend(loc="upper right", fontsize="small")
    return ax


def time_history(
    t: ArrayLike,
    x: ArrayLike,
    *,
    ax: Axes | None = None,
    label: str | None = None,
    sampled: tuple[ArrayLike, ArrayLike] | None = None,
    **style: Any,
) -> Axes:
    """A position time history; ``sampled=(t_j, x_j)`` adds the sampled states as dots."""
    ax = _axes(ax)
    ax.plot(t, x, label=label, **style)
    if sampled is not None:
        ax.plot(*sampled, ".", ms=3, color=style.get("color", "k"))
    ax.set(xlabel="Time [s]", ylabel="Position")
    return ax


def envelope_lines(
    t: ArrayLike, envelope: ArrayLike, *, ax: Axes | None = None, label: str | None = None, **style: Any
) -> Axes:
    """±envelope(t) as two lines of one style."""
    ax = _axes(ax)
    style = {"ls": "--", "lw": 1.0, "color": "C3", **style}
    ax.plot(t, envelope, label=label, **style)
    ax.plot(t, -np.asarray(envelope), **style)
    return ax


def log_ticks(axis: Axis, subs: Sequence[float] = (1.0, 2.0, 5.0)) -> Axis:
    """Readable ticks on a log ``axis`` (``ax.xaxis``) spanning a decade or two: labels at
    ``subs`` times the powers of ten, printed as plain numbers (0.02, 0.05, 0.1), and
    unlabelled minor ticks (matplotlib labels the minor ticks of a narrow log range, and
    they overlap)."""
    from matplotlib.ticker import FuncFormatter, LogLocator, NullFormatter

    axis.set_major_locator(LogLocator(base=10.0, subs=subs))
    axis.set_major_formatter(FuncFormatter(lambda value, _: f"{value:g}"))
    axis.set_minor_locator(LogLocator(base=10.0, subs=np.arange(1.0, 10.0).tolist()))  # the stubs want a sequence
    axis.set_minor_formatter(NullFormatter())
    return axis


class TickLabelsOverlap(ValueError):
    """Two tick labels of one axis of a figure overlap (unreadable text)."""


def _drawn_tick_labels(axis: Axis, side: str) -> list[Text]:
    """The tick labels ``axis`` draws on one side (``label1``: bottom/left, ``label2``: top/right)."""
    lo, hi = sorted(axis.get_view_interval())
    span = (hi - lo) * 1e-9
    labels = []
    for tick in [*axis.get_major_ticks(), *axis.get_minor_ticks()]:
        label = getattr(tick, side)
        # ticks outside the view keep old labels that are not drawn
        if label.get_visible() and label.get_text().strip() and lo - span <= tick.get_loc() <= hi + span:
            labels.append(label)
    return labels


def check_ticks(fig: Figure, *, pad: float = 1.0) -> Figure:
    """Raise :class:`TickLabelsOverlap` if two tick labels of one axis of ``fig`` overlap.

    The figure is drawn with the Agg renderer (as saved and as shown inline), and the bounding
    boxes of the drawn labels, major and minor, are compared pairwise per axis and side.

    Parameters
    ----------
    fig : matplotlib.figure.Figure
        The finished figure (after ``tight_layout`` or with its final layout).
    pad : float
        Gap in pixels two labels need between them, >= 0.

    Returns
    -------
    matplotlib.figure.Figure
        ``fig``, unchanged.
    """
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    if not isinstance(fig, Figure):
        raise TypeError(f"fig: expected a matplotlib Figure, got {type(fig).__name__}")
    if not pad >= 0:
        raise ValueError(f"pad: the gap between two labels in pixels must be >= 0, got {pad!r}")
    canvas = fig.canvas if hasattr(fig.canvas, "get_renderer") else FigureCanvasAgg(fig)
    canvas.draw()
    renderer = canvas.get_renderer()
    for number, ax in enumerate(fig.axes, 1):
        for axis_name, axis in (("x", ax.xaxis), ("y", ax.yaxis)):
            for side in ("label1", "label2"):
                labels = _drawn_tick_labels(axis, side)
                boxes = [label.get_window_extent(renderer).padded(pad / 2) for label in labels]
                for i in range(len(labels)):
                    for j in range(i + 1, len(labels)):
                        if boxes[i].overlaps(boxes[j]):
                            title = ax.get_title() or f"axes {number} of {len(fig.axes)}"
                            raise TickLabelsOverlap(
                                f"fig: the {axis_name} tick labels {labels[i].get_text()!r} and "
                                f"{labels[j].get_text()!r} overlap in {title!r}; use fewer ticks "
                                f"(e.g. a LogLocator with a NullFormatter for the minor ticks)"
                            )
    return fig


def friction_law_curve(
    law: StaticFrictionLaw,
    v: ArrayLike,
    *,
    ax: Axes | None = None,
    label: str | None = None,
    style: str = "-",
    scale: float = 1e3,
    **line: Any,
) -> Axes:
    """The force–velocity curve of a static friction law (§1.1), in units of 1/``scale`` N (mN).

    Draws ``law.steady_state_force(v)`` and, for a law that can stick (finite
    ``breakaway_force``), the set-valued part at v = 0 as a vertical segment from
    -breakaway to +breakaway force: at rest the friction balances any applied force up to
    it. Karnopp's law sticks over a band |v| < D_v instead, which the caller shades.
    """
    from .friction import Karnopp

    ax = _axes(ax)
    line = {"lw": 1.5, **line}
    (curve,) = ax.plot(v, law.steady_state_force(v) * scale, style, label=label, **line)
    if np.isfinite(law.breakaway_force) and not isinstance(law, Karnopp):
        ax.plot([0, 0], [-law.breakaway_force * scale, law.breakaway_force * scale], color=curve.get_color(), lw=2.2)
    return ax
