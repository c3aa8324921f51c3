"""The bracket search: the first start at which a yes/no property of a run fails.

Three questions of the package have the same shape: below some x0 every run has a property
(it stops; it does not diverge; it comes to rest in MuJoCo), above it the property fails,
and the boundary is wanted to a relative width rtol. :func:`first_failure` answers it for
them all, on a predicate that decides many starts at once:

* a **scan** of given starts finds the first bracket (the last start that passes, the
  first one that fails);
* :func:`narrow_bracket` then shrinks it by k-sections (``points`` interior starts per
  round, all decided in one call; ``points=1`` is the bisection at the midpoint) until
  high - low <= rtol |high|.

Used by ``fs.analysis.stop_boundary`` (64 starts per round through ``simulate_batch``),
``fs.design`` (the first start that diverges under integral action) and
``fricsym.peers.mujoco.critical_initial_position`` (bisection, one MuJoCo run per start).
Like every scan it assumes that the starts that pass form an interval below the boundary
where it matters: a gap narrower than the scan's spacing is not seen.

numpy only.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

__all__ = ["Bracket", "first_failure", "narrow_bracket"]

#: ``fails(starts) -> bool array``: True where the run from that start does not have the property
Predicate = Callable[[NDArray[np.float64]], NDArray[np.bool_]]


@dataclass(frozen=True)
class Bracket:
    """A start that passes (``low``) and one that fails (``high``) [m], low < high."""

    low: float
    high: float

    @property
    def midpoint(self) -> float:
        """0.5 (low + high) [m]: the boundary's estimate, within (high - low)/2."""
        return 0.5 * (self.low + self.high)


def narrow_bracket(fails: Predicate, low: float, high: float, *, rtol: float, points: int = 1) -> Bracket:
    """Shrink (low, high) around the boundary until high - low <= rtol |high|.

    Parameters
    ----------
    fails : callable
        ``fails(starts)`` -> bool array, one entry per start.
    low, high : float
        A start that passes and one that fails [m], low < high (not re-evaluated).
    rtol : float
        Relative width of the final bracket, > 0.
    points : int, optional
        Interior starts per round: 1 bisects at the midpoint; n > 1 evaluates the n interior
        points of ``linspace(low, high, n + 2)`` in one call (a k-section).
    """
    while high - low > rtol * abs(high):
        if points == 1:
            starts = np.array([0.5 * (low + high)])
        else:
            starts = np.linspace(low, high, points + 2)[1:-1]
        failing = np.flatnonzero(fails(starts))
        first = int(failing[0]) if failing.size else starts.size
        low = float(starts[first - 1]) if first > 0 else low
        high = float(starts[first]) if first < starts.size else high
    return Bracket(low, high)


def first_failure(
    fails: Predicate, starts: ArrayLike, *, rtol: float, points: int = 1, scan_fails: Predicate | None = None
) -> float:
    """The first start in ``starts`` (increasing) at which ``fails`` holds, refined to rtol [m].

    ``scan_fails`` (default ``fails``) decides the scan; ``fails`` the refinement (they must
    agree; e.g. one batch for the scan and single runs for the bisection). Returns
    ``inf`` if no scanned start fails, ``starts[0]`` if the first one does, else the
    midpoint of the bracket narrowed by :func:`narrow_bracket`.
    """
    starts = np.asarray(starts, dtype=float)
    failing = np.flatnonzero((scan_fails or fails)(starts))
    if failing.size == 0:
        return math.inf
    first = int(failing[0])
    if first == 0:
        return float(starts[0])
    return narrow_bracket(fails, float(starts[first - 1]), float(starts[first]), rtol=rtol, points=points).midpoint
