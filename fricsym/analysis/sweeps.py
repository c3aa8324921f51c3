"""Stopping sets and critical initial positions of many gains at once, in units of f0.

In the dimensionless form (x/f0, t/t_s) the sampled system depends only on p, delta, d and
the delay, so every gain p is one group of runs of the same reference system (m = t_s =
f_C = 1) and the refinement engine of :mod:`.refinement` advances the runs of every gain
together, chunk by chunk through ``fricsym.parallel`` (the same chunks however they are run,
so the result is bit-identical with workers or a Dask client).

* :func:`stopping_sets_over_f0` — the stopping sets, one per gain;
* :func:`critical_initial_position_over_f0` — their infima x0_crit/f0 as an array;
* :func:`critical_over_f0_cached` — one infimum, memoised for the process (notebooks that ask
  for the same boundary from several cells).

numpy only: no sympy, no formulas.
"""

from __future__ import annotations

import functools
from typing import TYPE_CHECKING, cast

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .. import _validation as V
from ..parallel import chunk_slices, row_chunk, run_chunks
from ..simulation.batch import ENGINES
from ..simulation.system import SampledOscillator
from .escape import default_horizon, escape_data
from .interval import METHODS
from .refinement import (
    SCAN_POINTS,
    HorizonView,
    SearchGroups,
    StoppingSet,
    search_engine,
    stopping_sets,
    summarise,
    warn_if_horizon_short,
)

if TYPE_CHECKING:
    from distributed import Client

#: one chunk of a sweep: (p, delay, delta, d, v0_over_f0, rtol, horizon, n_scan, engine, jumps,
#: fast_first_pass, method), the arguments of ``_chunk_sets``
SweepChunk = tuple[NDArray[np.float64], int, float, float, float, float, int | None, int, str, bool, bool, str]

__all__ = ["stopping_sets_over_f0", "critical_initial_position_over_f0", "critical_over_f0_cached"]


def _chunk_sets(spec: SweepChunk) -> list[StoppingSet]:
    """Pure task: the stopping sets of some of the gains (``fricsym.parallel``)."""
    p, delay, delta, d, v0_over_f0, rtol, horizon, n_scan, engine, jumps, fast_first_pass, method = spec
    f0 = 1.0 / p
    # x in units of psi (m = t_s = f_C = 1): one reference system for every p, f0 = 1/p
    ref = SampledOscillator.from_dimensionless(1.0, 1.0, delta=delta, delay=delay)
    groups = SearchGroups(ref, p, np.full_like(p, d), v0_over_f0 * f0, horizon, engine, jumps)
    state, lo, hi = stopping_sets(
        groups, f0, None, rtol=rtol, n_scan=n_scan, fast_first_pass=fast_first_pass, method=method
    )
    return [summarise(groups, i, st, lo[i], hi[i], rtol, p[i]) for i, st in enumerate(state)]


def _sweep(
    p_values: ArrayLike,
    *,
    delay: int,
    delta: float,
    d: float,
    v0_over_f0: float,
    rtol: float,
    n_samples: int | None,
    n_scan: int,
    engine: str,
    workers: int,
    client: Client | None,
    jumps: bool,
    fast_first_pass: bool,
    method: str,
    name: str,
) -> list[StoppingSet]:
    p = np.atleast_1d(V.check_positive("p_values", p_values)).astype(float)
    delay = V.check_int("delay", delay, 0, 1)
    jumps = V.check_bool("jumps", jumps)
    fast_first_pass = V.check_bool("fast_first_pass", fast_first_pass)
    V.check_choice("method", method, METHODS)
    delta = V.check_scalar("delta", delta, V.check_nonnegative)
    d = V.check_scalar("d", d, V.check_nonnegative)
    V.check_choice("engine", engine, ENGINES)
    v0_over_f0 = V.check_scalar("v0_over_f0", v0_over_f0)
    rtol = V.check_rtol(rtol)
    horizon = None if n_samples is None else V.check_int("n_samples", n_samples, low=1)
    n_scan = V.check_int("n_scan", n_scan, low=4)
    flat = p.ravel()
    ref = SampledOscillator.from_dimensionless(1.0, 1.0, delta=delta, delay=delay)
    esc = escape_data(ref, delay, flat, np.full_like(flat, d))
    full_horizon = default_horizon(esc.modulus) if horizon is None else np.full(flat.shape, horizon, np.int64)
    engine = search_engine(engine, flat.size, full_horizon)  # one engine for every chunk
    # the gains are searched in chunks (fricsym.parallel): the same chunks however they are run
    chunks = chunk_slices(flat.size, row_chunk(flat.size, SCAN_POINTS))
    sets: list[StoppingSet | None] = [None] * flat.size

    def store(index: int, chunk_sets: list[StoppingSet]) -> None:
        sets[chunks[index]] = chunk_sets

    specs = (
        (flat[c], delay, delta, d, v0_over_f0, rtol, horizon, n_scan, engine, jumps, fast_first_pass, method)
        for c in chunks
    )
    run_chunks(_chunk_sets, specs, store, workers=workers, client=client)
    stored = cast(list[StoppingSet], sets)  # every chunk stored its sets
    warn_if_horizon_short(HorizonView(full_horizon, esc.modulus, flat), stored, name, stacklevel=4)
    return stored


def stopping_sets_over_f0(
    p_values: ArrayLike,
    *,
    delay: int = 0,
    delta: float = 0.0,
    d: float = 0.0,
    v0_over_f0: float = 0.0,
    rtol: float = 1e-6,
    n_samples: int | None = None,
    n_scan: int = SCAN_POINTS,
    engine: str = "auto",
    workers: int = 1,
    client: Client | None = None,
    jumps: bool = True,
    fast_first_pass: bool = True,
    method: str = "auto",
) -> list[StoppingSet]:
    """The stopping sets of many gains p at once, positions in units of f0 (x0/f0 [1]).

    Same method and conventions as :func:`fricsym.analysis.stopping_set` (x_min = f0),
    for the dimensionless system of each p (module docstring).

    Parameters
    ----------
    p_values : array_like
        Dimensionless gains p = k_p t_s^2/m [1], each > 0.
    delay : {0, 1}, optional
    delta : float, optional
        delta = b t_s/m [1], >= 0.
    d : float, optional
        d = k_d t_s/m [1], >= 0.
    v0_over_f0 : float, optional
        Initial velocity in units of f0/t_s.
    rtol, n_samples, n_scan, engine, jumps, method
        As in :func:`fricsym.analysis.stopping_set` (``method="auto"``: the interval path
        for p <= 4, :mod:`fricsym.analysis.interval`; ``"full"``: the full search).
    workers : int, optional
        Worker processes (scipy's convention: -1 = every core), see ``fricsym.parallel``.
    client : dask.distributed.Client, optional
        Search the chunks of gains on a Dask cluster instead. Bit-identical in every case.
    fast_first_pass : bool, optional
        True (default): a first pass follows only the growing peaks of the decision time
        and searches a gain again in full where it sees more than one interval or a sliver
        (:mod:`fricsym.analysis.refinement`); False searches every gain in full at once
        (the baseline of ``benchmarks/bench_stopping.py``). Both are of the full search
        (the gains it runs on: all with ``method="full"``, p > 4 otherwise).

    Returns
    -------
    list of StoppingSet
        One per entry of ``p_values`` (flattened), ``.critical`` and ``.intervals`` in units of f0.
    """
    return _sweep(
        p_values,
        delay=delay,
        delta=delta,
        d=d,
        v0_over_f0=v0_over_f0,
        rtol=rtol,
        n_samples=n_samples,
        n_scan=n_scan,
        engine=engine,
        workers=workers,
        client=client,
        jumps=jumps,
        fast_first_pass=fast_first_pass,
        method=method,
        name="stopping_sets_over_f0",
    )


def critical_initial_position_over_f0(
    p_values: ArrayLike,
    *,
    delay: int = 0,
    delta: float = 0.0,
    d: float = 0.0,
    v0_over_f0: float = 0.0,
    rtol: float = 1e-6,
    n_samples: int | None = None,
    n_scan: int = SCAN_POINTS,
    engine: str = "auto",
    workers: int = 1,
    client: Client | None = None,
    jumps: bool = True,
    method: str = "auto",
) -> NDArray[np.float64]:
    """True critical initial positions x0_crit/f0 [1] for many gains p at once (vectorised).

    The infima of :func:`stopping_sets_over_f0` (same arguments), shaped like ``p_values``.

    Returns
    -------
    x0_crit_over_f0 : ndarray (shape of p_values) [1]
    """
    sets = _sweep(
        p_values,
        delay=delay,
        delta=delta,
        d=d,
        v0_over_f0=v0_over_f0,
        rtol=rtol,
        n_samples=n_samples,
        n_scan=n_scan,
        engine=engine,
        workers=workers,
        client=client,
        jumps=jumps,
        fast_first_pass=True,
        method=method,
        name="critical_initial_position_over_f0",
    )
    return np.array([s.critical for s in sets]).reshape(np.shape(p_values))


@functools.lru_cache(maxsize=4096)
def _cached(p: float, delta: float, delay: int, d: float, rtol: float) -> float:
    return float(critical_initial_position_over_f0([p], delay=delay, delta=delta, d=d, rtol=rtol)[0])


def critical_over_f0_cached(
    p: float, delta: float = 0.0, *, delay: int = 0, d: float = 0.0, rtol: float = 1e-6
) -> float:
    """x0_crit/f0 [1] of one (p, delta, delay, d), v0 = 0, memoised for the process.

    For notebooks and studies that ask for the same boundary from several cells: the
    value of :func:`critical_initial_position_over_f0` (same conventions), computed once
    per distinct argument tuple (an LRU cache of 4096 entries).

    Parameters
    ----------
    p : float
        Dimensionless gain k_p t_s^2/m [1], > 0.
    delta : float, optional
        delta = b t_s/m [1], >= 0.
    delay : {0, 1}, optional
    d : float, optional
        d = k_d t_s/m [1], >= 0.
    rtol : float, optional
        As in :func:`fricsym.analysis.stopping_set`.
    """
    p = V.check_scalar("p", p, V.check_positive)
    delta = V.check_scalar("delta", delta, V.check_nonnegative)
    d = V.check_scalar("d", d, V.check_nonnegative)
    delay = V.check_int("delay", delay, 0, 1)
    return _cached(p, delta, delay, d, V.check_rtol(rtol))
