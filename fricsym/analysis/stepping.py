"""Stepping many runs of the sampled oscillator until each is decided.

Every run is advanced sample by sample (the periods of
``fricsym.simulation.batch.advance_periods``, i.e. the same operations as ``fs.simulate``
and ``fs.simulate_batch``, on its numpy or compiled numba engine) until it is decided:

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
early. numpy only.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .. import _validation as V
from ..simulation.batch import AUTO_NUMBA_MIN_STEPS, ENGINES, advance_periods, numba_available
from ..simulation.exact import STICK_RTOL

__all__ = ["STOPPED", "DIVERGED", "UNDECIDED"]

STOPPED = 1
"""Outcome code: the run rests for good (thesis §2.3.2, step 4)."""
DIVERGED = -1
"""Outcome code: the run has entered the escape region and grows without bound."""
UNDECIDED = 0
"""Outcome code: neither within the horizon."""

NEVER = np.iinfo(np.int64).max
"""decided_at of a run never decided (the project's NOT_REACHED value)."""

_CHECK_EVERY = {"numpy": 16, "numba": 64}  # samples between the stop/escape tests (both are absorbing)


def _sticks(f_u, x, k, f_C):
    """``exact.sticks`` over arrays: |f_u - k x| <= f_C + STICK_RTOL (f_C + |f_u| + |k x|)."""
    kx = k * x
    return np.abs(f_u - kx) <= f_C + STICK_RTOL * (f_C + np.abs(f_u) + np.abs(kx))


@dataclass
class Runs:
    """Per-run arrays for :func:`evolve` (all shape (n,); u has shape (n, dim))."""

    x: np.ndarray
    v: np.ndarray
    x_held: np.ndarray
    v_held: np.ndarray
    k_p: np.ndarray
    k_d: np.ndarray
    u: np.ndarray
    radius: np.ndarray
    horizon: np.ndarray
    group: np.ndarray | None = None  # for pruning: runs of one bracket share a group ...
    rank: np.ndarray | None = None   # ... and are ordered by rank (increasing x0)


def choose_engine(engine, n_runs, horizon):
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


def evolve(ref, delay: int, runs: Runs, n_groups: int = 0, engine: str = "auto", check_every=None):
    """Step every run until it stops, escapes or reaches its horizon.

    With ``runs.group`` given, a run is dropped as soon as a run of lower rank in its
    group has failed to come to rest (escaped or reached the horizon): a bracket search
    only needs the first failure in each group. Returns (outcome, decided_at, capped):
    outcome codes, the sample index at which each was decided (``NEVER`` if dropped or
    undecided; a multiple of ``check_every``, default 16 on numpy and 64 on numba), and
    whether the run reached its horizon.
    """
    n = runs.x.shape[0]
    outcome = np.full(n, UNDECIDED, dtype=np.int8)
    decided_at = np.full(n, NEVER, dtype=np.int64)
    capped = np.zeros(n, dtype=bool)
    prune = runs.group is not None
    first_failure = np.full(max(n_groups, 1), NEVER, dtype=np.int64)
    ids = np.arange(n)
    x, v, xh, vh = (np.array(a, dtype=float) for a in (runs.x, runs.v, runs.x_held, runs.v_held))
    kp, kd, u, radius, horizon = runs.k_p, runs.k_d, runs.u, runs.radius, runs.horizon
    group, rank = runs.group, runs.rank
    engine = choose_engine(engine, n, horizon)
    check_every = _CHECK_EVERY[engine] if check_every is None else int(check_every)
    f_C, k = ref.f_C, ref.k
    j = 0
    while ids.size:
        rest = (v == 0.0) & _sticks(-kp * x, x, k, f_C)
        if delay:
            rest &= _sticks(-kp * xh - kd * vh, x, k, f_C)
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
                a[keep] for a in (ids, x, v, xh, vh, kp, kd, u, radius, horizon))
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
