"""The refinement engine behind the stopping set: which starts x0 come to rest, to rtol.

Along x0 (v0 fixed) the state after j periods is a continuous, piecewise smooth function
of x0: smooth between the breakpoints where the sequence of modes changes (sliding, a
reversal inside a period, sticking). The set S of starts that stop is open around every
start that stops with a strict stick margin (a nearby start comes to rest near it), and
the escape region is open, so both are unions of open intervals; what separates them is
the stable set of a bounded invariant set that never stops: the unstable limit cycle of
the peak map, or the two-sample sticking orbit x0 = f0 p^2/(p^2 - 4p + 8) (Ch. 3
notebook). A start at a distance d from such a set lingers near it for about
ln(1/d)/ln|lambda| samples before it is decided, so the decision time T(x0) grows
without bound towards every boundary point of S.

The search uses exactly that. Starting from a scan of x0 over [x_min, x_max], it
subdivides (15 interior points per cell, all cells of all groups in one batch) every
cell whose two ends are decided differently (stop / not stop) and every cell next to a
local maximum of T (among the starts that stop, or among those that do not), until each
such cell is narrower than rtol x0. On slowly growing loops, whose T is resolved to
several samples only, a peak is followed only while T keeps growing. On fast loops
(T resolved to the sample) every peak of T among stopping starts is then followed down to
1e-13 relative (the deep zoom). Where T keeps growing there, starts at log-spaced
distances of 1e-12 ... 1e-6 on both sides are run: that finds the slivers of diverging
starts that accumulate at the sticking orbit in the window 9.95 < p < 10.69. An isolated
start that never stops (the orbit itself for p > 10.69, whose neighbours all stop) is a
set of measure zero and is not counted. The ends of each stopping interval are the
midpoints of their final cells.

The common case is an interval, and a first pass does less: it follows only growing
peaks of T, deep-zooms only peaks that it followed down to rtol and that are not an end
of S already resolved (x0_crit itself), and drops a zoomed peak as soon as it can no
longer pass the accumulation test. A group in which that pass finds more than one
stopping interval or a sliver is searched again in full from its scan (every peak, every
zoom), so the window gets the search above. ``benchmarks/bench_stopping.py`` measures
the gain.

Measured against independent dense scans of 200001 starts with ``fs.simulate_batch``
and an independent bisection with ``fs.simulate`` in ``tests/test_analysis.py`` (the
window, p = 11, 12, 15, delay, damping, PD, v0 != 0): 1e-5 relative or better. The
method is not a proof: a sliver narrower than rtol between two starts whose decision
times show no peak is not seen. Close below the end of the window (p = 10.687) the
slivers are so thin that the search reports the first one it resolves, 1.6e-5 above
the orbit (``test_sticking_orbit_range``).

The public entry points are :mod:`.stopping` (one system) and :mod:`.sweeps` (many gains
at once); this module holds the search itself and its result, :class:`StoppingSet`.
This is the full search (``method="full"``); ``method="auto"`` (the default) takes the
interval path of :mod:`.interval` instead for p <= 4, from the same scan.

numpy only: no sympy, no formulas.
"""

from __future__ import annotations

import math
import warnings
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any, cast

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..simulation.batch import numba_available
from ..simulation.system import SampledOscillator
from .escape import Escape, default_horizon, escape_data, needed_horizon, scan_top
from .interval import guess_points, interval_groups, narrow_to_rtol
from .stepping import STOPPED, RunOutcome, Runs, choose_engine, evolve

__all__ = [
    "StoppingSet",
    "SearchGroups",
    "stopping_sets",
    "summarise",
    "HorizonView",
    "warn_if_horizon_short",
    "search_engine",
    "SCAN_POINTS",
    "NUMBA_SEARCH_HORIZON",
]

SCAN_POINTS = 128  # default number of x0 in the first scan
_ZOOM_POINTS = 15  # interior points per refined cell: a cell shrinks 16-fold per round
_MAX_ROUNDS = 64  # a safeguard; rtol >= 1e-12 needs at most about 12 rounds per feature
_DEEP_RTOL = 1e-13  # the deep zoom follows a peak of the decision time down to this (relative)
_LOG_SCAN_POINTS = 1500  # per side of an accumulation point, 1e-12 ... 1e-6 (relative)
_FINE_STEPS = 256  # aim: decision times resolved to 1/256 of the horizon (see _check_every)
NUMBA_SEARCH_HORIZON = 1000  # "auto" searches on numba from this horizon on (search_engine)

#: the first scan of a group: (x0, outcome, decided_at, capped)
ScanArrays = tuple[NDArray[np.float64], NDArray[np.int8], NDArray[np.int64], NDArray[np.bool_]]


@dataclass(frozen=True, eq=False)
class StoppingSet:
    """The starts x0 (v0 fixed) whose motion comes to rest, resolved to ``rtol``.

    Attributes
    ----------
    critical : float
        x0_crit [m]: the infimum of the starts in [x_min, x_max] that do not stop
        (within rtol/2 relative); ``x_min`` if x_min itself does not stop; ``inf`` if
        every start up to x_max stops (in particular |lambda| <= 1: nothing can diverge).
    intervals : ndarray, shape (n, 2)
        [m] The stopping intervals in [x_min, x_max], ends within rtol/2 relative;
        intervals and gaps narrower than rtol x0 are not resolved.
    is_interval : bool
        True when the starts that stop form one interval up to x_max (n == 1).
    x0, outcome, decided_at : ndarray
        Every start evaluated (sorted) [m], its outcome code (STOPPED, DIVERGED,
        UNDECIDED) and the sample at which it was decided.
    rtol : float
    escape_radius, growth : float
        R and |lambda| of :func:`escape_radius`.
    horizon : int
        Horizon [samples]; runs still undecided there count as not stopping.
    n_undecided : int
        Number of such runs.
    """

    critical: float
    intervals: NDArray[np.float64]
    is_interval: bool
    x0: NDArray[np.float64] = field(repr=False)
    outcome: NDArray[np.int8] = field(repr=False)
    decided_at: NDArray[np.int64] = field(repr=False)
    rtol: float = 1e-6
    escape_radius: float = math.inf
    growth: float = 1.0
    horizon: int = 0
    n_undecided: int = 0

    def __float__(self) -> float:
        return float(self.critical)


class SearchGroups:
    """Many systems sharing one reference (m, f_C, t_s, b, k): gains and escape data per group."""

    def __init__(
        self,
        ref: SampledOscillator,
        k_p: NDArray[np.float64],
        k_d: NDArray[np.float64],
        v0: ArrayLike,
        horizon: int | None,
        engine: str,
        jumps: bool = True,
    ) -> None:
        self.ref, self.delay, self.k_p, self.k_d = ref, ref.delay, k_p, k_d
        self.v0 = np.broadcast_to(np.asarray(v0, dtype=float), k_p.shape)
        self.esc: Escape = escape_data(ref, ref.delay, k_p, k_d)
        self.horizon = (
            default_horizon(self.esc.modulus) if horizon is None else np.full(k_p.shape, horizon, dtype=np.int64)
        )
        # one engine for the whole search
        self.engine = search_engine(engine, k_p.shape[0], self.horizon)
        self.jumps = jumps
        self.check_every = _check_every(self.horizon, self.engine)

    def run(self, group: NDArray[np.intp], x0: NDArray[np.float64]) -> RunOutcome:
        """(outcome, decided_at, capped) of the starts x0[i] of groups group[i], unpruned."""
        outcome = np.empty(x0.shape, dtype=np.int8)
        decided_at = np.empty(x0.shape, dtype=np.int64)
        capped = np.empty(x0.shape, dtype=bool)
        every = self.check_every[group]
        for step in np.unique(every):  # one batch per test interval
            sel = np.flatnonzero(every == step)
            g = group[sel]
            xs = x0[sel].astype(float)
            v0 = self.v0[g].astype(float)
            runs = Runs(
                x=xs,
                v=v0,
                x_held=xs.copy(),
                v_held=v0.copy(),
                k_p=self.k_p[g],
                k_d=self.k_d[g],
                u=self.esc.u[g],
                radius=self.esc.radius[g],
                horizon=self.horizon[g],
            )
            outcome[sel], decided_at[sel], capped[sel] = evolve(
                self.ref, self.delay, runs, engine=self.engine, check_every=int(step), jumps=self.jumps
            )
        return outcome, decided_at, capped


def search_engine(engine: str, n_groups: int, horizon: NDArray[np.int64]) -> str:
    """The engine of a search of n_groups groups up to ``horizon`` samples (``choose_engine`` on its scan).

    ``"auto"`` also takes numba (when importable) where the horizon reaches
    ``NUMBA_SEARCH_HORIZON``: a search is a chain of batches, each as long as its slowest
    run, and the numpy engine pays about 0.1 ms per sample of each batch, which there
    exceeds numba's start-up (about 0.3 s once per process) within a few searches.
    """
    chosen = choose_engine(engine, n_groups * SCAN_POINTS, horizon)
    if (
        engine == "auto"
        and chosen == "numpy"
        and np.max(horizon, initial=0) >= NUMBA_SEARCH_HORIZON
        and numba_available()
    ):
        return "numba"
    return chosen


def _check_every(horizon: NDArray[np.int64], engine: str) -> NDArray[np.int64]:
    """Samples between the tests: a power of two, horizon/_FINE_STEPS, at most the engine's default.

    The search reads the decision times, so they are resolved to about 1/256 of the
    horizon (1 sample for p >~ 1, where the slivers live) at a bounded number of tests.
    """
    cap = 16 if engine == "numpy" else 64
    ratio = np.maximum(np.asarray(horizon, dtype=float) / _FINE_STEPS, 1.0)
    return np.minimum(2 ** np.floor(np.log2(ratio)), cap).astype(np.int64)


class Scan:
    """The starts evaluated for one group, sorted by x0, with what the refinement needs."""

    def __init__(
        self,
        x: NDArray[np.float64],
        outcome: NDArray[np.int8],
        decided_at: NDArray[np.int64],
        capped: NDArray[np.bool_],
    ) -> None:
        self.x, self.outcome, self.decided_at, self.capped = x, outcome, decided_at, capped
        self.born = np.full(x.shape, -1.0)  # the larger decision time of the cell a start was put in
        self.rounds = 0

    def timing(self) -> NDArray[np.float64]:
        """Decision times as floats (runs never decided: a large number, not an overflow)."""
        return np.minimum(self.decided_at, np.iinfo(np.int64).max // 2).astype(float)

    def insert(
        self,
        x: NDArray[np.float64],
        outcome: NDArray[np.int8],
        decided_at: NDArray[np.int64],
        capped: NDArray[np.bool_],
        born: NDArray[np.float64] | None = None,
    ) -> None:
        xs = np.concatenate([self.x, x])
        order = np.argsort(xs, kind="stable")
        self.x = xs[order]
        self.outcome = np.concatenate([self.outcome, outcome])[order]
        self.decided_at = np.concatenate([self.decided_at, decided_at])[order]
        self.capped = np.concatenate([self.capped, capped])[order]
        born = np.full(x.shape, -1.0) if born is None else born
        self.born = np.concatenate([self.born, born])[order]


def _peaks(members: NDArray[np.bool_], t: NDArray[np.float64]) -> NDArray[np.intp]:
    """Indices of the members (a bool mask) at a strict local maximum of their decision time t."""
    t = np.where(members, t, -1.0)
    left = np.concatenate([[-1.0], t[:-1]])
    right = np.concatenate([t[1:], [-1.0]])
    return np.flatnonzero(members & (((t > left) & (t >= right)) | ((t >= left) & (t > right))))


def _cells_to_refine(scan: Scan, rtol: float, every_peak: bool, fast: bool = False) -> NDArray[np.intp]:
    """Cells (i, i+1) to subdivide: a change of outcome, or next to a peak of T.

    Where T is resolved to the sample (``every_peak``: check_every = 1, p >~ 0.5) every
    peak is followed. Where it is coarser (slowly growing loops, long horizons) a peak
    counts only if its T exceeds that of the ends of the cell it was put in (``born``):
    near a boundary of S, T keeps growing as the cells shrink; the jitter of T between
    pieces that all stop (the half cycle in which a run sticks) does not, and following
    it costs thousands of runs per peak. ``fast`` (the first pass of ``stopping_sets``)
    follows only growing peaks on every loop.
    """
    x, t = scan.x, scan.timing()
    stops = scan.outcome == STOPPED
    wide = np.diff(x) > rtol * np.abs(x[1:])
    change = stops[:-1] != stops[1:]
    peak = np.zeros(x.shape, dtype=bool)
    for members in (stops, ~stops):  # the decision time peaks next to a boundary on either side
        peak[_peaks(members, t)] = True
    if not every_peak or fast:
        peak &= t > scan.born
    return np.flatnonzero(wide & (change | peak[:-1] | peak[1:]))


def stopping_sets(
    groups: SearchGroups,
    x_min: float | NDArray[np.float64],
    x_max: float | NDArray[np.float64] | None,
    *,
    rtol: float,
    n_scan: int,
    fast_first_pass: bool = True,
    method: str = "auto",
) -> tuple[list[Scan | None], NDArray[np.float64], NDArray[np.float64]]:
    """Refined scans of every group: (list of Scan (None where nothing was evaluated), lo, hi).

    ``method="auto"`` takes the interval path of :mod:`.interval` on the groups with
    p <= 4 (a k-section of the scan's first change of outcome, certified by the outcomes
    being one change) and the full search on the others and on those that fail the
    certificate; ``"full"`` the full search on every group. ``fast_first_pass=False``
    searches every group of the full search in full from its scan (the module docstring;
    ``benchmarks/bench_stopping.py`` measures the fast pass against it).
    """
    n_groups = groups.k_p.shape[0]
    lo = np.array(np.broadcast_to(x_min, (n_groups,)), dtype=float)
    if x_max is None:
        hi = scan_top(groups.esc, groups.delay, groups.v0, lo)
    else:
        hi = np.array(np.broadcast_to(x_max, (n_groups,)), dtype=float)
    grown = groups.esc.modulus > 1.0
    hi = np.where(np.isfinite(hi), np.maximum(hi, lo * (1.0 + 4.0 * rtol) + 1e-300), 2.0 * lo)
    unit = np.linspace(0.0, 1.0, n_scan)
    x = lo[:, None] + (hi - lo)[:, None] * unit
    # a loop that cannot grow has no escape region: without x_max nothing is evaluated
    evaluate = grown | (x_max is not None)
    tried = interval_groups(groups, evaluate) if method == "auto" else np.zeros(n_groups, dtype=bool)
    guess_g, guess_x = guess_points(groups, tried, lo, hi)
    flat_g = np.repeat(np.flatnonzero(evaluate), n_scan)
    out, dec, cap = groups.run(np.concatenate([flat_g, guess_g]), np.concatenate([x[evaluate].ravel(), guess_x]))
    state: list[Scan | None] = [None] * n_groups
    scans: dict[int | np.integer[Any], ScanArrays] = {}
    for k, i in enumerate(np.flatnonzero(evaluate)):
        sl = slice(k * n_scan, (k + 1) * n_scan)
        scans[i] = (x[i], out[sl], dec[sl], cap[sl])
        state[i] = Scan(*scans[i])
    if guess_g.size:
        extra = slice(flat_g.size, None)
        for i in np.unique(guess_g):
            sel = guess_g == i
            state[i].insert(guess_x[sel], out[extra][sel], dec[extra][sel], cap[extra][sel])
    # the interval path where it is tried; the full search on the rest and where its certificate fails
    failed = narrow_to_rtol(groups, state, [int(i) for i in np.flatnonzero(tried)], rtol)
    full_groups = [i for i in scans if not tried[i] or i in failed]
    if full_groups:
        full = [Scan(*scans[i]) if i in full_groups else None for i in range(n_groups)]
        _full_search(groups, full, scans, rtol, fast_first_pass)
        for group in full_groups:
            state[group] = full[group]
    return state, lo, hi


def _full_search(
    groups: SearchGroups,
    state: list[Scan | None],
    scans: dict[int | np.integer[Any], ScanArrays],
    rtol: float,
    fast_first_pass: bool,
) -> None:
    """The full search of the groups whose ``state`` is a scan (the module docstring), in place."""
    # first pass, fast: only growing peaks of T, deep zoom only where T grew down to rtol and
    # no end of S is resolved there. Where it sees a sign of the window (more than one
    # interval, a sliver) the group is searched again in full from its scan: every peak,
    # every zoom
    flagged = _search(groups, state, rtol, fast=fast_first_pass)
    # (on slow loops both passes are the same search)
    suspect = [
        i
        for i, scan in enumerate(state)
        if scan is not None
        and fast_first_pass
        and groups.check_every[i] == 1
        and (i in flagged or _n_intervals(scan) > 1)
    ]
    if suspect:
        full = [Scan(*scans[i]) if i in suspect else None for i in range(len(state))]
        _search(groups, full, rtol, fast=False)
        for i in suspect:
            state[i] = full[i]


def _n_intervals(scan: Scan) -> int:
    stops = scan.outcome == STOPPED
    return int(stops[0]) + int(np.count_nonzero(~stops[:-1] & stops[1:]))


def _search(groups: SearchGroups, state: list[Scan | None], rtol: float, fast: bool) -> set[int]:
    """Refine, deep zoom, refine again where it found slivers; the groups it flagged (a set)."""
    _refine(groups, state, rtol, fast)
    flagged = _deep_zoom(groups, state, rtol, fast)
    if flagged:
        _refine(groups, state, rtol, fast)  # resolve the ends next to the slivers it found
    return flagged


def _refine(groups: SearchGroups, state: list[Scan | None], rtol: float, fast: bool = False) -> None:
    """Subdivide the cells of _cells_to_refine, all groups in one batch per round, until none is left."""
    interior = np.arange(1, _ZOOM_POINTS + 1) / (_ZOOM_POINTS + 1)
    for _ in range(_MAX_ROUNDS):
        new_x: list[NDArray[np.float64]] = []
        new_g: list[NDArray[np.intp]] = []
        new_born: list[NDArray[np.float64]] = []
        for i, scan in enumerate(state):
            if scan is None:
                continue
            cells = _cells_to_refine(scan, rtol, groups.check_every[i] == 1, fast)
            if cells.size:
                pts = scan.x[cells, None] + (scan.x[cells + 1] - scan.x[cells])[:, None] * interior
                t = scan.timing()
                new_x.append(pts.ravel())
                new_g.append(np.full(pts.size, i))
                new_born.append(np.repeat(np.maximum(t[cells], t[cells + 1]), _ZOOM_POINTS))
                scan.rounds += 1
        if not new_x:
            break
        nx, ng, nb = np.concatenate(new_x), np.concatenate(new_g), np.concatenate(new_born)
        out, dec, cap = groups.run(ng, nx)
        for i in np.unique(ng):
            sel = ng == i
            state[i].insert(nx[sel], out[sel], dec[sel], cap[sel], nb[sel])


def _failure_near(scan: Scan, x: float, rtol: float) -> bool:
    """Whether a start that does not stop is known within rtol |x| of x (then nothing to resolve)."""
    k = int(np.searchsorted(scan.x, x))
    near = slice(max(k - 2, 0), k + 2)
    return bool(np.any((scan.outcome[near] != STOPPED) & (np.abs(scan.x[near] - x) <= rtol * abs(x))))


def _may_accumulate(pk: list[Any]) -> bool:
    """Whether the peak pk can still pass the test of ``_deep_zoom`` (T grew in >= 2/3 of the rounds).

    Each round shrinks the cell 16-fold, so the rounds left until _DEEP_RTOL are known; a
    peak that has stopped growing so often that it fails even if it grows in all of them
    is a finite piece and is not followed further (most peaks outside the window: the
    common case costs a few rounds, not a dozen).
    """
    played, grew = len(pk) - 7, pk[6]
    width = max(pk[3] - pk[2], pk[2] - pk[1])
    left = math.ceil(math.log(max(width / (_DEEP_RTOL * abs(pk[2])), 1.0)) / math.log(_ZOOM_POINTS + 1)) + 1
    return grew + left >= 2 * (played + left) / 3


def _deep_zoom(groups: SearchGroups, state: list[Scan | None], rtol: float, fast: bool = False) -> set[int]:
    """Follow every peak of the decision time down to _DEEP_RTOL: is T unbounded there?

    A start whose neighbours' decision times grow without bound lies on the stable set of
    a bounded motion that never stops (module docstring): it does not stop, however thin
    the non-stopping slivers around it. Each round puts 15 starts on either side of the
    current peak (a 16-fold zoom). A peak of a finite piece stops growing once the piece
    is resolved; where the largest decision time grew in at least two thirds of the
    rounds, T is unbounded there. Such a point may still be an isolated start that never
    stops (the sticking orbit itself for p > 10.69, whose neighbours all stop: a set of
    measure zero, which is not counted), so the starts around it at log-spaced distances
    1e-12 ... 1e-6 (relative) are run, and every one that does not stop is inserted
    (unless a start that does not stop is already known within rtol). ``fast``: peaks
    within rtol of a start that does not stop (a resolved end of S) are not followed.
    Returns the groups in which it found starts that do not stop (a set).
    """
    peaks: list[list[Any]] = []  # [group, left, centre, right, t_start, t_peak, n_grew, one None per round]
    for i, scan in enumerate(state):
        # on slowly growing loops (T coarser than a sample) the refinement follows growing
        # peaks already (_cells_to_refine); the deep zoom serves the fast ones
        if scan is None or groups.check_every[i] != 1:
            continue
        xs, dc = scan.x, scan.decided_at
        for j in _peaks(scan.outcome == STOPPED, scan.timing()):
            left = xs[j - 1] if j > 0 else xs[j]
            right = xs[j + 1] if j + 1 < xs.size else xs[j]
            if fast and (_failure_near(scan, xs[j], rtol) or max(right - xs[j], xs[j] - left) > rtol * abs(xs[j])):
                # an end of S resolved to rtol already (x0_crit itself, outside the window), or a
                # peak the refinement left wide because its T stopped growing (a finite piece)
                continue
            peaks.append([i, left, xs[j], right, int(dc[j]), int(dc[j]), 0])
    if not peaks:
        return set()
    found: set[int] = set()  # the groups in which it found starts that do not stop (slivers)
    side = np.arange(1, _ZOOM_POINTS + 1) / (_ZOOM_POINTS + 1)
    rounds = 0
    while True:
        active = [
            pk for pk in peaks if max(pk[3] - pk[2], pk[2] - pk[1]) > _DEEP_RTOL * abs(pk[2]) and _may_accumulate(pk)
        ]
        if not active or rounds >= _MAX_ROUNDS:
            break
        rounds += 1
        pts = np.concatenate(
            [np.concatenate([pk[1] + (pk[2] - pk[1]) * side, pk[2] + (pk[3] - pk[2]) * side]) for pk in active]
        )
        grp = np.repeat([pk[0] for pk in active], 2 * _ZOOM_POINTS)
        out, dec, cap = groups.run(grp, pts)
        for n, pk in enumerate(active):
            sl = slice(2 * _ZOOM_POINTS * n, 2 * _ZOOM_POINTS * (n + 1))
            x = np.concatenate([[pk[1]], pts[sl][:_ZOOM_POINTS], [pk[2]], pts[sl][_ZOOM_POINTS:], [pk[3]]])
            t = np.concatenate(
                [
                    [-1],
                    np.where(out[sl][:_ZOOM_POINTS] == STOPPED, dec[sl][:_ZOOM_POINTS], -1),
                    [pk[5]],
                    np.where(out[sl][_ZOOM_POINTS:] == STOPPED, dec[sl][_ZOOM_POINTS:], -1),
                    [-1],
                ]
            )
            k = int(np.argmax(t[1:-1])) + 1
            if t[k] > pk[5]:
                pk[6] += 1
            pk[1], pk[2], pk[3], pk[5] = x[k - 1], x[k], x[k + 1], int(t[k])
            pk.append(None)  # one entry per round played
            if not np.all(out[sl] == STOPPED):
                keep = out[sl] != STOPPED  # the slivers found on the way are real runs
                state[pk[0]].insert(pts[sl][keep], out[sl][keep], dec[sl][keep], cap[sl][keep])
                found.add(pk[0])
    accumulations = [
        pk
        for pk in peaks
        if len(pk) - 7 >= 3 and pk[6] >= 2 * (len(pk) - 7) / 3 and not _failure_near(state[pk[0]], pk[2], rtol)
    ]
    if not accumulations:
        return found
    # slivers of positive width accumulate self-similarly in ln(distance) (one period per
    # orbit of the bounded motion): a log-spaced scan on either side finds them if they exist
    offsets = np.geomspace(_DEEP_RTOL * 10.0, 1e-6, _LOG_SCAN_POINTS)
    offsets = np.concatenate([-offsets[::-1], offsets])
    pts = np.concatenate([pk[2] * (1.0 + offsets) for pk in accumulations])
    grp = np.repeat([pk[0] for pk in accumulations], offsets.size)
    out, dec, cap = groups.run(grp, pts)
    failed = out != STOPPED
    for i in np.unique(grp[failed]):
        sel = failed & (grp == i)
        cast(Scan, state[i]).insert(pts[sel], out[sel], dec[sel], cap[sel])  # a group that ran has a scan
        found.add(int(i))
    return found


def summarise(
    groups: SearchGroups, i: int, st: Scan | None, lo: float, hi: float, rtol: float, scale: float
) -> StoppingSet:
    """StoppingSet of group i from its refined scan, positions times ``scale``."""
    esc = groups.esc
    if st is None:  # |lambda| <= 1 and no x_max: every start comes to rest
        return StoppingSet(
            critical=math.inf,
            intervals=np.array([[lo * scale, math.inf]]),
            is_interval=True,
            x0=np.empty(0),
            outcome=np.empty(0, np.int8),
            decided_at=np.empty(0, np.int64),
            rtol=rtol,
            escape_radius=float(esc.radius[i]),
            growth=float(esc.modulus[i]),
            horizon=int(groups.horizon[i]),
            n_undecided=0,
        )
    xs, oc, dc, cap = st.x, st.outcome, st.decided_at, st.capped
    stops = oc == STOPPED
    edges = np.flatnonzero(stops[:-1] != stops[1:])
    mids = 0.5 * (xs[edges] + xs[edges + 1])
    starts = ([xs[0]] if stops[0] else []) + [m for m, e in zip(mids, edges, strict=False) if stops[e + 1]]
    ends = [m for m, e in zip(mids, edges, strict=False) if stops[e]] + ([xs[-1]] if stops[-1] else [])
    intervals = np.column_stack([starts, ends]) if starts else np.empty((0, 2))
    if not stops[0]:
        critical = float(xs[0])
    elif edges.size:
        critical = float(mids[0])
    else:
        critical = math.inf
    return StoppingSet(
        critical=critical * scale,
        intervals=intervals * scale,
        is_interval=len(starts) == 1,
        x0=xs * scale,
        outcome=oc,
        decided_at=dc,
        rtol=rtol,
        escape_radius=float(esc.radius[i]),
        growth=float(esc.modulus[i]),
        horizon=int(groups.horizon[i]),
        n_undecided=int(np.count_nonzero(cap)),
    )


@dataclass(frozen=True, eq=False)
class HorizonView:
    """What ``warn_if_horizon_short`` reads of the groups of a search done in chunks."""

    horizon: NDArray[np.int64]
    modulus: NDArray[np.float64]
    k_p: NDArray[np.float64]

    @property
    def esc(self) -> HorizonView:
        return self


def warn_if_horizon_short(
    groups: SearchGroups | HorizonView, sets: Sequence[StoppingSet], name: str, stacklevel: int = 3
) -> None:
    """Warn where runs reached a horizon shorter than the growth |lambda| needs to decide them.

    Undecided runs count as *not at rest*, so there the boundary found may be too low (a
    lower bound): near the Neimark-Sacker boundary |lambda| -> 1 and the needed horizon
    exceeds MAX_HORIZON (or a caller's n_samples).
    """
    needed = needed_horizon(groups.esc.modulus)
    for i, s in enumerate(sets):
        if s.n_undecided and groups.horizon[i] < needed[i]:
            warnings.warn(
                f"{name}: {s.n_undecided} runs reached the horizon of {int(groups.horizon[i])} samples "
                f"undecided (k_p={float(groups.k_p[i])!r}: growth |lambda| = {float(groups.esc.modulus[i]):.8g} "
                f"per sample needs about {float(needed[i]):.3g} samples to decide runs near the boundary); "
                "the result may be too low (a lower bound). Pass a larger n_samples to decide them.",
                RuntimeWarning,
                stacklevel=stacklevel,
            )
            return
