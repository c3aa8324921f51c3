"""The interval path of the boundary search: x0_crit at the cost of a k-section, where S is one interval.

For the gains engineers use (p = k_p t_s^2/m <= ``INTERVAL_MAX_P`` = 4) the starts that
stop form one interval [x_min, x0_crit) on every system the full search of
:mod:`.refinement` has been run on (plain, damped, delayed, PD loops, v0 != 0;
``tests/test_analysis.py`` compares both on 200 random systems). The reason is the peak
map of §3.3: below the sticking-orbit range it is increasing in the amplitude, so a start
below one that stops has every later peak below that one's and stops too; the slivers of
diverging starts live where the sampled motion can reach the two-sample sticking orbit
(9.95 < p < 10.69) and near p = 15. There the decision time of the exact map must be
followed peak by peak (the full search); here it need not.

What this path does, for every group of a search at once (``method="auto"``, the default
of ``stopping_set``, ``critical_initial_position``, the sweeps and ``fs.design``):

1. the **scan** of the full search (``n_scan`` starts from x_min to the top of the range,
   by default inside the escape region of :mod:`.escape`, so that no start above it stops:
   that is a proof), plus, for the plain undamped loop from rest, 9 starts within
   +-5e-4 (relative) of the peak-map formula (``fs.formulas.critical_initial_position``,
   within 0.04 % of the true boundary for p <= 4), all in one batch;
2. **k-sections** of the first cell whose ends are decided differently (15 interior starts
   per round, all groups in one batch per round: the cell shrinks 16-fold per round) until
   it is narrower than rtol times its top; x0_crit is its midpoint, as in the full search;
3. the **certificate**, at every batch: the outcomes of all starts evaluated, in order of
   x0, must be "stops" up to the first failure and "does not stop" after it (one change of
   outcome). A group whose outcomes change more than once (a gap, a sliver, an island of
   stopping starts above x0_crit) is searched again by the full search from its scan.

Guarantee. Above the top of the default range every start escapes (a proof). Between the
scanned starts the path sees what the scan sees: an extra change of outcome on a piece
wider than the scan's spacing (x_top - x_min)/(n_scan - 1) — about 1 % of x0_crit with the
default 128 starts — is found, and sends the group to the full search; a gap of stopping
starts narrower than that, or a sliver of diverging ones, is not seen (the full search
sees slivers through the peaks of the decision time; it is not a proof either). Where S is
one interval the two methods resolve the same end: their x0_crit differ by at most rtol
x0_crit (each is within rtol/2 of it). ``method="full"`` runs the full search everywhere.

numpy only (the formula is a generated numeric function).
"""

from __future__ import annotations

from typing import TYPE_CHECKING, cast

import numpy as np
from numpy.typing import NDArray

from .stepping import STOPPED

if TYPE_CHECKING:  # refinement imports this module
    from .refinement import Scan, SearchGroups

__all__ = ["INTERVAL_MAX_P", "METHODS", "interval_groups", "guess_points", "monotone", "narrow_to_rtol"]

METHODS = ("auto", "full")
"""Values of ``method=``: "auto" takes the interval path for p <= INTERVAL_MAX_P, "full" the full search."""

INTERVAL_MAX_P = 4.0
"""Largest dimensionless gain p [1] on which the interval path is tried (below the sticking-orbit range)."""

_GUESS_SPREAD = 5e-4  # relative half-width of the starts around the formula (it is within 4e-4 for p <= 4)
_GUESS_POINTS = 9  # starts around the formula: a cell of 1.25e-4 (relative) to start the k-sections from
_SECTION_POINTS = 15  # interior starts per k-section: the cell shrinks 16-fold per round
_MAX_ROUNDS = 64  # a safeguard; rtol >= 1e-12 from a 1 % cell needs at most 9 rounds


def interval_groups(groups: SearchGroups, evaluate: NDArray[np.bool_]) -> NDArray[np.bool_]:
    """Bool mask of the groups on which the interval path is tried: evaluated, and p <= INTERVAL_MAX_P."""
    ref = groups.ref
    p = groups.k_p * ref.t_s**2 / ref.m
    return np.asarray(evaluate, dtype=bool) & (p <= INTERVAL_MAX_P)


def guess_points(
    groups: SearchGroups, tried: NDArray[np.bool_], lo: NDArray[np.float64], hi: NDArray[np.float64]
) -> tuple[NDArray[np.intp], NDArray[np.float64]]:
    """(group, x0) of the starts around the peak-map formula, for the plain undamped loop at rest.

    Only where the formula applies (b = k = k_d = 0, no delay, v0 = 0, p < 4) and its
    value lies inside (lo, hi); none elsewhere (the scan's cell is then the first bracket).
    """
    ref = groups.ref
    plain = ref.b == 0.0 and ref.k == 0.0 and groups.delay == 0
    chosen = np.flatnonzero(
        tried & plain & (groups.k_d == 0.0) & (groups.v0 == 0.0) & (groups.k_p * ref.t_s**2 / ref.m < INTERVAL_MAX_P)
    )
    if chosen.size == 0:
        return np.empty(0, dtype=np.int64), np.empty(0)
    from .. import formulas  # the derived boundary (§3.3): a start, never the answer

    psi = ref.f_C * ref.t_s**2 / ref.m
    guess = np.asarray(
        formulas.critical_initial_position(groups.k_p[chosen] * ref.t_s**2 / ref.m, psi), dtype=float
    ).reshape(-1)
    offsets = _GUESS_SPREAD * np.linspace(-1.0, 1.0, _GUESS_POINTS)
    pts = guess[:, None] * (1.0 + offsets)
    inside = np.isfinite(guess) & (pts[:, 0] > lo[chosen]) & (pts[:, -1] < hi[chosen])
    return np.repeat(chosen[inside], _GUESS_POINTS), pts[inside].ravel()


def monotone(scan: Scan) -> bool:
    """Whether the starts of a scan (sorted) stop up to the first that does not, and none after it."""
    stops = scan.outcome == STOPPED
    first = int(np.argmin(stops)) if not stops.all() else stops.size
    return not stops[first:].any()


def _first_cell(scan: Scan, rtol: float) -> tuple[float, float] | None:
    """(low, high) of the cell to k-section next, or None when resolved (or nothing fails, or x_min fails)."""
    stops = scan.outcome == STOPPED
    if stops.all() or not stops[0]:
        return None
    first = int(np.argmin(stops))
    low, high = scan.x[first - 1], scan.x[first]
    return None if high - low <= rtol * abs(high) else (low, high)


def narrow_to_rtol(groups: SearchGroups, state: list[Scan | None], tried: list[int], rtol: float) -> set[int]:
    """k-section the first change of outcome of every tried group to rtol; the groups that failed the certificate.

    ``state[i]`` is the group's scan (``refinement.Scan``), already holding its first batch;
    starts are inserted into it. Returns the set of groups whose outcomes are not one
    change from "stops" to "does not stop" (module docstring): those need the full search.
    """
    scanned = cast("list[Scan]", state)  # every tried group holds its scan
    failed = {i for i in tried if not monotone(scanned[i])}
    active = [i for i in tried if i not in failed]
    interior = np.arange(1, _SECTION_POINTS + 1) / (_SECTION_POINTS + 1)
    for _ in range(_MAX_ROUNDS):
        candidates = [(i, _first_cell(scanned[i], rtol)) for i in active]
        cells = [(i, c) for i, c in candidates if c is not None]
        if not cells:
            break
        low = np.array([c[0] for _, c in cells])
        high = np.array([c[1] for _, c in cells])
        pts = (low[:, None] + (high - low)[:, None] * interior).ravel()
        grp = np.repeat([i for i, _ in cells], _SECTION_POINTS)
        out, dec, cap = groups.run(grp, pts)
        active = []
        for n, (i, _) in enumerate(cells):
            sl = slice(n * _SECTION_POINTS, (n + 1) * _SECTION_POINTS)
            scanned[i].insert(pts[sl], out[sl], dec[sl], cap[sl])
            scanned[i].rounds += 1
            if monotone(scanned[i]):
                active.append(i)
            else:
                failed.add(i)
    return failed
