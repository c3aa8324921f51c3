"""Stepping many runs of the sampled oscillator until each is decided.

Every run is advanced sample by sample (the periods of ``fs.simulate`` and
``fs.simulate_batch``, the same operations, on the numpy or the compiled numba engine)
until it is decided:

* **stopped** (``STOPPED``): v_j = 0 and the state is a fixed point of the loop (every
  force still to come passes the stick test; step 4 of the discrete-state evolution,
  exactly the test of ``fs.simulate``);
* **diverged** (``DIVERGED``): it has entered the escape region |u^T z_j| > R, from which
  no motion comes back (:mod:`fricsym.analysis.escape`);
* **undecided** (``UNDECIDED``): neither within the horizon.

Horizon. A run started at a relative distance eps from an unstable invariant set (a
limit cycle, a sticking orbit) departs from it like eps |lambda|^j and is decided after
about ln(1/eps)/ln|lambda| samples. The default horizon is 2 ln(1e12)/ln|lambda| + 64
samples (capped at ``MAX_HORIZON``), twice what a run 1e-12 from the boundary needs;
runs are stepped only until decided, so the horizon costs nothing for runs that decide
early.

Engines. numpy: ``advance_periods`` in slices of ``check_every`` samples, the tests in
between. numba: one compiled call runs every run until it rests for good, enters the
escape region (both tested at every sample) or passes its horizon
(``numba_engine.run_until_decided``), with half-cycle jumps (``fricsym.core.jump``, the
plain loop without delay; ``jumps=True``, the default of every analysis function) that
never skip a sample of entry into the escape region; the tests every ``check_every``
samples are then replayed from the samples of the events (both outcomes are absorbing), so
outcomes and decision times are those of the sliced loop. No sympy here.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import cast

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .. import _validation as V
from ..core.loop import loop_matrices
from ..core.period import sticks
from ..engines.choose import load_numba_engine, mark_numba_used
from ..simulation.batch import AUTO_NUMBA_MIN_STEPS, ENGINES, advance_periods, numba_available
from ..simulation.system import SampledOscillator

__all__ = ["STOPPED", "DIVERGED", "UNDECIDED"]

STOPPED = 1
"""Outcome code: the run rests for good (thesis §2.3.2, step 4)."""
DIVERGED = -1
"""Outcome code: the run has entered the escape region and grows without bound."""
UNDECIDED = 0
"""Outcome code: neither within the horizon."""

NEVER = np.iinfo(np.int64).max
"""decided_at of a run never decided (the project's NOT_REACHED value)."""

#: (outcome, decided_at, capped) of a batch of runs: outcome code, decision sample, horizon reached
RunOutcome = tuple[NDArray[np.int8], NDArray[np.int64], NDArray[np.bool_]]

_CHECK_EVERY = {"numpy": 16, "numba": 64}  # samples between the stop/escape tests (both are absorbing)

NUMBA_LOOPS = ("compiled", "slices")
"""Values of ``evolve``'s ``loop``: how it advances runs on the numba engine. "compiled" (the
default): one compiled call until decided, with or without half-cycle jumps (the ``jumps``
keyword of the analysis functions; with jumps, decisions equal stepping's except for starts
within rounding, ~1e-13 relative, of a boundary); "slices": ``advance_periods`` in slices of
check_every samples with the tests in numpy between them (the numpy engine's loop, and the
numba engine's before the compiled call; for tests and benchmarks/bench_jumps.py)."""


@dataclass
class Runs:
    """Per-run arrays for :func:`evolve` (all shape (n,); u has shape (n, dim))."""

    x: NDArray[np.float64]
    v: NDArray[np.float64]
    x_held: NDArray[np.float64]
    v_held: NDArray[np.float64]
    k_p: NDArray[np.float64]
    k_d: NDArray[np.float64]
    u: NDArray[np.complex128]
    radius: NDArray[np.float64]
    horizon: NDArray[np.int64]
    group: NDArray[np.intp] | None = None  # for pruning: runs of one bracket share a group ...
    rank: NDArray[np.int64] | None = None  # ... and are ordered by rank (increasing x0)


def choose_engine(engine: str, n_runs: int, horizon: ArrayLike) -> str:
    """The engine of ``advance_periods`` for a job of n_runs runs up to ``horizon`` samples.

    ``"auto"`` takes numba (when importable) for jobs of at least AUTO_NUMBA_MIN_STEPS
    nominal sample-steps, where its start-up (once per process: about 0.3 s of CPU with numba's
    disk cache, see ``benchmarks/bench_cold_start.py``) pays off.
    """
    engine = V.check_choice("engine", engine, ENGINES)
    if engine == "auto":
        nominal = n_runs * float(np.max(horizon, initial=0))
        engine = "numba" if nominal >= AUTO_NUMBA_MIN_STEPS and numba_available() else "numpy"
    return engine


def evolve(
    ref: SampledOscillator,
    delay: int,
    runs: Runs,
    n_groups: int = 0,
    engine: str = "auto",
    check_every: int | None = None,
    jumps: bool = True,
    loop: str = "compiled",
) -> RunOutcome:
    """Step every run until it stops, escapes or reaches its horizon.

    With ``runs.group`` given, a run is dropped as soon as a run of lower rank in its
    group has failed to come to rest (escaped or reached the horizon): a bracket search
    only needs the first failure in each group. Returns (outcome, decided_at, capped):
    outcome codes, the sample index at which each was decided (``NEVER`` if dropped or
    undecided; a multiple of ``check_every``, default 16 on numpy and 64 on numba), and
    whether the run reached its horizon. ``jumps`` (bool): on the numba engine's compiled
    call, skip sliding stretches in closed form (the same decisions); False steps every
    period. The numpy engine's slices step every period either way. ``loop``: one of
    ``NUMBA_LOOPS``, how the numba engine advances the runs (the numpy engine always slices).
    """
    engine = choose_engine(engine, runs.x.shape[0], runs.horizon)
    check_every = _CHECK_EVERY[engine] if check_every is None else int(check_every)
    jumps = V.check_bool("jumps", jumps)
    loop = V.check_choice("loop", loop, NUMBA_LOOPS)
    if engine == "numba" and loop == "compiled" and runs.group is None and delay == ref.delay:
        return _evolve_compiled(ref, runs, check_every, jumps=jumps)
    n = runs.x.shape[0]
    outcome = np.full(n, UNDECIDED, dtype=np.int8)
    decided_at = np.full(n, NEVER, dtype=np.int64)
    capped = np.zeros(n, dtype=bool)
    prune = runs.group is not None
    first_failure = np.full(max(n_groups, 1), NEVER, dtype=np.int64)
    ids = np.arange(n)
    x, v, xh, vh = (np.array(a, dtype=float) for a in (runs.x, runs.v, runs.x_held, runs.v_held))
    kp, kd, u, radius, horizon = runs.k_p, runs.k_d, runs.u, runs.radius, runs.horizon
    # arrays when pruning (runs.group given), read only then
    group, rank = cast(NDArray[np.intp], runs.group), cast(NDArray[np.int64], runs.rank)
    f_C, k = ref.f_C, ref.k
    j = 0
    while ids.size:
        rest = (v == 0.0) & sticks(-kp * x, x, k, f_C)
        if delay:
            rest &= sticks(-kp * xh - kd * vh, x, k, f_C)
            y = u[:, 0] * x + u[:, 1] * v + u[:, 2] * xh + u[:, 3] * vh
        else:
            y = u[:, 0] * x + u[:, 1] * v
        with np.errstate(invalid="ignore", over="ignore"):
            escaped = ~(np.abs(y) <= radius) & ~rest
        at_horizon = ~(rest | escaped) & (j >= horizon)
        outcome[ids[rest]] = STOPPED
        outcome[ids[escaped]] = DIVERGED
        decided_at[ids[rest | escaped]] = j
        capped[ids[at_horizon]] = True
        keep = ~(rest | escaped | at_horizon)
        if prune:
            failed = escaped | at_horizon
            if failed.any():
                np.minimum.at(first_failure, group[failed], rank[failed])
            keep &= rank < first_failure[group]
        if not keep.all():
            ids, x, v, xh, vh, kp, kd, u, radius, horizon = (
                a[keep] for a in (ids, x, v, xh, vh, kp, kd, u, radius, horizon)
            )
            if prune:
                group, rank = group[keep], rank[keep]
            if ids.size == 0:
                break
        # both outcomes are absorbing (a resting run stays put, |y| - R only grows), so
        # testing every few samples only delays the bookkeeping, never changes a verdict
        steps = int(min(check_every, max(1, horizon.max() - j)))
        if delay:
            x, v, xh, vh = advance_periods(ref, x, v, steps, x_held=xh, v_held=vh, k_p=kp, k_d=kd, engine=engine)
        else:
            x, v, _, _ = advance_periods(ref, x, v, steps, k_p=kp, k_d=kd, engine=engine)
        j += steps
    return outcome, decided_at, capped


def _evolve_compiled(ref: SampledOscillator, runs: Runs, check_every: int, jumps: bool) -> RunOutcome:
    """``evolve`` (unpruned) on the compiled engine: each run once until its event, then the tests replayed."""
    n = runs.x.shape[0]
    x, v, xh, vh = (np.array(a, dtype=float).reshape(-1) for a in (runs.x, runs.v, runs.x_held, runs.v_held))
    stop = np.full(n, NEVER, dtype=np.int64)
    enter = np.full(n, NEVER, dtype=np.int64)
    horizon = np.asarray(runs.horizon, dtype=np.int64)
    # the first test at or after a run's horizon comes at most check_every - 1 samples later
    limit = horizon + (check_every - 1)
    k_p, k_d = np.asarray(runs.k_p, dtype=float), np.asarray(runs.k_d, dtype=float)
    centre, growth = _sliding_centre(ref, k_p, k_d, runs.u) if jumps else (np.zeros(n), np.zeros(n))
    failures = load_numba_engine().run_until_decided(
        x,
        v,
        xh,
        vh,
        k_p,
        k_d,
        runs.u,
        np.asarray(runs.radius, dtype=float),
        centre,
        growth,
        limit,
        ref.delay,
        ref.period_constants,
        ref.variant_constants,
        stop,
        enter,
        jumps=jumps,
    )
    mark_numba_used()
    if failures:
        raise RuntimeError(f"more than the allowed velocity zeros in one period for {ref!r}")
    return _replay_tests(stop, enter, horizon, check_every)


def _replay_tests(
    stop: NDArray[np.int64], enter: NDArray[np.int64], horizon: NDArray[np.int64], check_every: int
) -> RunOutcome:
    """(outcome, decided_at, capped) of ``evolve``'s loop from the sample of each run's event.

    ``stop``/``enter``: the first sample at which a run rests for good / is in the escape
    region (``NEVER`` if not up to its horizon plus check_every - 1). ``evolve`` tests at
    j = 0 and then every ``min(check_every, max(1, H - j))`` samples, H the largest horizon
    of the runs still undecided; a run is decided at the first test at or after its event,
    or capped at the first test at or after its horizon (if its event comes later). Between
    two tests at which nothing happens H is constant, so the test grid is walked in strides.
    """
    n = stop.shape[0]
    outcome = np.full(n, UNDECIDED, dtype=np.int8)
    decided_at = np.full(n, NEVER, dtype=np.int64)
    capped = np.zeros(n, dtype=bool)
    ids = np.arange(n)
    event = np.minimum(stop, enter)
    rests = stop <= enter
    h = horizon.copy()
    j = 0
    while ids.size:
        decided = event <= j
        at_horizon = ~decided & (j >= h)
        done = ids[decided]
        outcome[done] = np.where(rests[decided], STOPPED, DIVERGED)
        decided_at[done] = j
        capped[ids[at_horizon]] = True
        keep = ~(decided | at_horizon)
        if not keep.all():
            ids, event, rests, h = ids[keep], event[keep], rests[keep], h[keep]
            if ids.size == 0:
                break
        h_max = int(h.max())
        target = int(min(event.min(), h.min()))  # the next sample at which a test can decide something
        full = (h_max - j) // check_every  # strides of check_every the loop takes from here
        needed = -(-(target - j) // check_every)
        if full >= 1:
            j += check_every * max(1, min(needed, full))
        else:
            j += max(1, h_max - j)
    return outcome, decided_at, capped


def _sliding_centre(
    ref: SampledOscillator, k_p: NDArray[np.float64], k_d: NDArray[np.float64], u: NDArray[np.complex128]
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Per run (Y, ln|lambda|) for the jumps' escape guard (``lanes.ESCAPE_JUMP_MARGIN``).

    While the body slides with sign s the sampled map is z_{j+1} = M z_j - s e with e in the
    friction box (|e_x| <= E_x, |e_v| <= E_v), so y = u^T z moves about the centre
    y* = -s u^T e/(1 - lambda): |y*| <= Y = (|u_x| E_x + |u_v| E_v)/|1 - lambda|. Zeros
    without jumps (delay or a spring: no jumps there).
    """
    n = k_p.shape[0]
    if ref.delay != 0 or ref.k != 0.0 or n == 0:
        return np.zeros(n), np.zeros(n)
    gains, which = np.unique(np.stack([k_p, k_d], axis=-1), axis=0, return_inverse=True)
    M, e_x, e_v = loop_matrices(ref, 0, gains[:, 0], gains[:, 1])
    eigenvalues = np.linalg.eigvals(M)
    dominant = eigenvalues[np.arange(gains.shape[0]), np.argmax(np.abs(eigenvalues), axis=-1)][np.ravel(which)]
    with np.errstate(divide="ignore"):
        centre = (np.abs(u[:, 0]) * e_x + np.abs(u[:, 1]) * e_v) / np.abs(1.0 - dominant)
    return centre, np.log(np.abs(dominant))
