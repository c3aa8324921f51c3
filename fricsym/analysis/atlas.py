"""A stability atlas: one stability chart over (p, x0/f0) for every (delta, d) pair, and its boundary.

The thesis draws its stability charts in two dimensions (§3.3, Ch. 5). Varying the viscous
damping delta = b t_s/m and the derivative gain d = k_d t_s/m as well gives the atlas
p × delta × d × x0; :func:`stability_atlas` computes it chart by chart with
:func:`fricsym.analysis.stability_chart` (so with its ``workers=`` / ``client=`` and its
bit-identical chunks), and :func:`first_unstopped_start` reads the boundary off any chart
or atlas at the grid's resolution. numpy only.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, NamedTuple

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .. import _validation as V
from .charts import StabilityChart, stability_chart
from .stepping import STOPPED

if TYPE_CHECKING:
    from distributed import Client

__all__ = ["StabilityAtlas", "stability_atlas", "first_unstopped_start"]


class StabilityAtlas(NamedTuple):
    """Outcome codes ``outcome[a, b, i, j]`` for ``delta[a]``, ``d[b]``, ``p[i]``, ``x0_over_f0[j]`` (int8)."""

    p: NDArray[np.float64]
    x0_over_f0: NDArray[np.float64]
    delta: NDArray[np.float64]
    d: NDArray[np.float64]
    outcome: NDArray[np.int8]


def stability_atlas(
    p_values: ArrayLike,
    x0_over_f0_values: ArrayLike,
    delta_values: ArrayLike,
    d_values: ArrayLike,
    *,
    delay: int = 0,
    n_samples: int | None = None,
    engine: str = "auto",
    workers: int = 1,
    client: Client | None = None,
    jumps: bool = True,
) -> StabilityAtlas:
    """Outcome of every start (x0, v0 = 0) on a p × delta × d × x0/f0 grid: STOPPED, DIVERGED or UNDECIDED.

    One :func:`~fricsym.analysis.stability_chart` per (delta, d) pair (derived here for §3.3
    and Ch. 5, beyond the thesis' two-dimensional charts); every cell is a run of the exact
    sampled-data evolution, DIVERGED a proof (the run entered the escape region).

    Parameters
    ----------
    p_values : array_like, 1-D
        Gains p = k_p t_s²/m [1], each > 0.
    x0_over_f0_values : array_like, 1-D
        Initial positions x0/f0 [1], finite.
    delta_values, d_values : array_like, 1-D
        Viscous damping delta = b t_s/m [1] and derivative gain d = k_d t_s/m [1], each >= 0.
    delay, n_samples, engine, workers, client, jumps : optional
        As in :func:`~fricsym.analysis.stability_chart` (the result does not depend on
        ``workers`` or ``client``).

    Returns
    -------
    StabilityAtlas
        outcome.shape == (len(delta), len(d), len(p), len(x0_over_f0)).
    """
    delta = V.as_float_array("delta_values", delta_values)
    d = V.as_float_array("d_values", d_values)
    if delta.ndim != 1 or d.ndim != 1 or delta.size == 0 or d.size == 0:
        raise ValueError(
            f"delta_values and d_values must be non-empty 1-D arrays, got shapes {delta.shape} and {d.shape}"
        )
    V.check_nonnegative("delta_values", delta)
    V.check_nonnegative("d_values", d)
    charts = [
        [
            stability_chart(
                p_values,
                x0_over_f0_values,
                delay=delay,
                delta=float(dl),
                d=float(dd),
                n_samples=n_samples,
                engine=engine,
                workers=workers,
                client=client,
                jumps=jumps,
            )
            for dd in d
        ]
        for dl in delta
    ]
    first = charts[0][0]
    outcome = np.array([[chart.outcome for chart in row] for row in charts], dtype=np.int8)
    return StabilityAtlas(first.p, first.x0_over_f0, delta, d, outcome)


def first_unstopped_start(chart: StabilityChart | StabilityAtlas) -> NDArray[np.float64]:
    """The smallest x0/f0 of each gain that does not come to rest: the boundary at the grid's resolution [1].

    The true boundary (the infimum of the starts that do not stop, §3.3) lies in
    (x0_over_f0[j - 1], x0_over_f0[j]] of the returned grid point x0_over_f0[j] when the
    starts below it all stop; inf where every start of the row comes to rest (e.g. damping
    beyond the Neimark–Sacker limit of that gain, Ch. 5).

    Parameters
    ----------
    chart : StabilityChart or StabilityAtlas
        Anything with ``x0_over_f0`` (1-D, increasing) and ``outcome`` whose last axis runs
        over it.

    Returns
    -------
    ndarray
        ``outcome.shape[:-1]``: one x0/f0 per row of starts.
    """
    x0 = V.as_float_array("chart.x0_over_f0", chart.x0_over_f0)
    outcome = np.asarray(chart.outcome)
    if x0.ndim != 1 or outcome.ndim < 1 or outcome.shape[-1] != x0.size:
        raise ValueError(
            f"chart.outcome's last axis must run over chart.x0_over_f0, got shapes {outcome.shape} and {x0.shape}"
        )
    if x0.size > 1 and np.any(np.diff(x0) <= 0):
        raise ValueError("chart.x0_over_f0 must increase strictly (the first failure is the smallest start)")
    fails = outcome != STOPPED
    return np.where(fails.any(axis=-1), x0[np.argmax(fails, axis=-1)], np.inf)
