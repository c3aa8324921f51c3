"""Stability charts on the (p, x0/f0) plane and basins of attraction on the (x0, v0) plane.

Every cell is one run of the exact discrete-state evolution (:mod:`.stepping`), decided
as STOPPED, DIVERGED (entered the escape region: a proof, not a threshold) or UNDECIDED.
numpy only.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import TYPE_CHECKING, NamedTuple, TypeVar

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .. import _validation as V
from ..parallel import chunk_slices, row_chunk, run_chunks
from ..simulation.batch import ENGINES
from ..simulation.system import SampledOscillator
from .escape import check_system, default_horizon, escape_data
from .stepping import Runs, choose_engine, evolve

if TYPE_CHECKING:
    from distributed import Client

#: one chunk of a stability chart: (p, x0/f0, delay, delta, d, n_samples, engine, jumps)
ChartChunk = tuple[NDArray[np.float64], NDArray[np.float64], int, float, float, int | None, str, bool]
#: one chunk of a basin: (sys, x0, v0, n_samples, engine, jumps)
BasinChunk = tuple[SampledOscillator, NDArray[np.float64], NDArray[np.float64], int | None, str, bool]
_Spec = TypeVar("_Spec")

__all__ = ["StabilityChart", "BasinOfAttraction", "stability_chart", "basin_of_attraction"]


class StabilityChart(NamedTuple):
    """Outcome codes on the (p, x0/f0) plane: ``outcome[i, j]`` for ``p[i]``, ``x0_over_f0[j]``."""

    p: NDArray[np.float64]
    x0_over_f0: NDArray[np.float64]
    outcome: NDArray[np.int8]


class BasinOfAttraction(NamedTuple):
    """Outcome codes on the (x0, v0) plane of one system: ``outcome[i, j]`` for ``x0[i]``, ``v0[j]``."""

    x0: NDArray[np.float64]
    v0: NDArray[np.float64]
    outcome: NDArray[np.int8]


def _chart_runs(
    ref: SampledOscillator,
    delay: int,
    k_p: NDArray[np.float64],
    k_d: NDArray[np.float64],
    group: NDArray[np.intp],
    x0: NDArray[np.float64],
    v0: NDArray[np.float64],
    n_samples: int | None,
) -> Runs:
    """Runs for starts (x0[i], v0[i]) with the gains (k_p, k_d)[group[i]]."""
    esc = escape_data(ref, delay, k_p, k_d)
    horizon = default_horizon(esc.modulus) if n_samples is None else np.full(k_p.shape, n_samples, np.int64)
    return Runs(
        x=x0,
        v=v0,
        x_held=x0.copy(),
        v_held=v0.copy(),
        k_p=k_p[group],
        k_d=k_d[group],
        u=esc.u[group],
        radius=esc.radius[group],
        horizon=horizon[group],
    )


def _chart_rows(spec: ChartChunk) -> NDArray[np.int8]:
    """Pure task: the outcome rows of ``stability_chart`` for some of its gains."""
    p, x0, delay, delta, d, n_samples, engine, jumps = spec
    pp, xx = np.meshgrid(p, x0, indexing="ij")
    group = np.repeat(np.arange(p.size), x0.size)
    ref = SampledOscillator.from_dimensionless(1.0, 1.0, delta=delta, delay=delay)
    runs = _chart_runs(ref, delay, p, np.full_like(p, d), group, (xx / pp).ravel(), np.zeros(pp.size), n_samples)
    outcome, _, _ = evolve(ref, delay, runs, engine=engine, jumps=jumps)
    return outcome.reshape(pp.shape)


def _basin_rows(spec: BasinChunk) -> NDArray[np.int8]:
    """Pure task: the outcome rows of ``basin_of_attraction`` for some of its x0."""
    sys, x0, v0, n_samples, engine, jumps = spec
    xx, vv = np.meshgrid(x0, v0, indexing="ij")
    runs = _chart_runs(
        sys,
        sys.delay,
        np.array([sys.k_p]),
        np.array([sys.k_d]),
        np.zeros(xx.size, dtype=np.int64),
        xx.ravel(),
        vv.ravel(),
        n_samples,
    )
    outcome, _, _ = evolve(sys, sys.delay, runs, engine=engine, jumps=jumps)
    return outcome.reshape(xx.shape)


def _rows_in_chunks(
    task: Callable[[_Spec], NDArray[np.int8]],
    specs_of: Callable[[slice], _Spec],
    n_rows: int,
    n_cols: int,
    workers: int,
    client: Client | None,
) -> NDArray[np.int8]:
    """Outcome rows computed chunk by chunk (``fricsym.parallel``) into one int8 array."""
    outcome = np.empty((n_rows, n_cols), dtype=np.int8)
    rows = chunk_slices(n_rows, row_chunk(n_rows, n_cols))

    def store(index: int, result: NDArray[np.int8]) -> None:
        outcome[rows[index]] = result

    run_chunks(task, (specs_of(r) for r in rows), store, workers=workers, client=client)
    return outcome


def stability_chart(
    p_values: ArrayLike,
    x0_over_f0_values: ArrayLike,
    *,
    delay: int = 0,
    delta: float = 0.0,
    d: float = 0.0,
    n_samples: int | None = None,
    engine: str = "auto",
    workers: int = 1,
    client: Client | None = None,
    jumps: bool = True,
) -> StabilityChart:
    """Outcome of every start (x0, v0 = 0) on a (p, x0/f0) grid: STOPPED, DIVERGED or UNDECIDED.

    Exact discrete-state evolution of the dimensionless system (one batch over all
    pairs); DIVERGED means the run entered the escape region, so it is a proof, not a
    threshold. Derived here for §3.3 (stability chart).

    Parameters
    ----------
    p_values : array_like, 1-D
        Gains p [1], each > 0.
    x0_over_f0_values : array_like, 1-D
        Initial positions x0/f0 [1], finite.
    delay : {0, 1}; delta : float >= 0; d : float >= 0
        Unit delay, delta = b t_s/m, d = k_d t_s/m.
    n_samples : int, optional
        Horizon [samples]; default per p as in :func:`critical_initial_position`.
    engine : {"auto", "numpy", "numba"}, optional
        As in :func:`critical_initial_position`.
    jumps : bool, optional
        As in :func:`stopping_set` (default True: half-cycle jumps on numba; the same outcomes).
    workers : int, optional
        Threads of this process (scipy's convention: -1 = every core), see ``fricsym.parallel``.
    client : dask.distributed.Client, optional
        Run the chunks on a Dask cluster instead. The result is bit-identical in every case:
        the chart is split into the same chunks of gains whatever runs them.

    Returns
    -------
    StabilityChart
        (p, x0_over_f0, outcome) with outcome.shape == (len(p), len(x0_over_f0)), int8.
    """
    p = V.as_float_array("p_values", p_values)
    x0 = V.as_float_array("x0_over_f0_values", x0_over_f0_values)
    if p.ndim != 1 or x0.ndim != 1:
        raise ValueError("p_values and x0_over_f0_values must be 1-D arrays")
    V.check_positive("p_values", p)
    delay = V.check_int("delay", delay, 0, 1)
    delta = V.check_scalar("delta", delta, V.check_nonnegative)
    d = V.check_scalar("d", d, V.check_nonnegative)
    n_samples = None if n_samples is None else V.check_int("n_samples", n_samples, low=1)
    V.check_choice("engine", engine, ENGINES)
    jumps = V.check_bool("jumps", jumps)
    ref = SampledOscillator.from_dimensionless(1.0, 1.0, delta=delta, delay=delay)
    horizon = (
        np.full(p.shape, n_samples)
        if n_samples is not None
        else default_horizon(escape_data(ref, delay, p, np.full_like(p, d)).modulus)
    )
    engine = choose_engine(engine, p.size * x0.size, horizon)  # one engine for every chunk
    outcome = _rows_in_chunks(
        _chart_rows, lambda r: (p[r], x0, delay, delta, d, n_samples, engine, jumps), p.size, x0.size, workers, client
    )
    return StabilityChart(p, x0, outcome)


def basin_of_attraction(
    sys: SampledOscillator,
    x0_values: ArrayLike,
    v0_values: ArrayLike,
    *,
    n_samples: int | None = None,
    engine: str = "auto",
    workers: int = 1,
    client: Client | None = None,
    jumps: bool = True,
) -> BasinOfAttraction:
    """Outcome of every start (x0, v0) of one system: STOPPED, DIVERGED or UNDECIDED.

    Parameters
    ----------
    sys : SampledOscillator
        Any system with f_C > 0 (with delay=1 the held sample is (x0, v0)).
    x0_values, v0_values : array_like, 1-D
        Initial positions [m] and velocities [m/s], finite.
    n_samples : int, optional
        Horizon [samples]; default as in :func:`critical_initial_position`.
    engine : {"auto", "numpy", "numba"}, optional
        As in :func:`critical_initial_position`.
    jumps : bool, optional
        As in :func:`stopping_set`.
    workers, client : optional
        As in :func:`stability_chart` (chunks of x0 rows; bit-identical results).

    Returns
    -------
    BasinOfAttraction
        (x0, v0, outcome) with outcome.shape == (len(x0), len(v0)), int8.
    """
    check_system(sys)
    x0 = V.as_float_array("x0_values", x0_values)
    v0 = V.as_float_array("v0_values", v0_values)
    if x0.ndim != 1 or v0.ndim != 1:
        raise ValueError("x0_values and v0_values must be 1-D arrays")
    n_samples = None if n_samples is None else V.check_int("n_samples", n_samples, low=1)
    V.check_choice("engine", engine, ENGINES)
    jumps = V.check_bool("jumps", jumps)
    esc = escape_data(sys, sys.delay, np.array([sys.k_p]), np.array([sys.k_d]))
    horizon = default_horizon(esc.modulus) if n_samples is None else np.array([n_samples])
    engine = choose_engine(engine, x0.size * v0.size, horizon)  # one engine for every chunk
    outcome = _rows_in_chunks(
        _basin_rows, lambda r: (sys, x0[r], v0, n_samples, engine, jumps), x0.size, v0.size, workers, client
    )
    return BasinOfAttraction(x0, v0, outcome)
