"""Shared test helpers (import as ``from helpers import ...``; pytest puts tests/ on the path)."""
from __future__ import annotations

import numpy as np


def reference_boundary(stops, guess, *, spread=0.1, rtol=2e-5, widen=False, points=1, vectorised=False):
    """The start x0 where ``stops(x0)`` changes from True (comes to rest) to False: a reference
    bisection, independent of ``fricsym.analysis``, for checking critical initial positions.

    Parameters
    ----------
    stops : callable
        ``stops(x0) -> bool`` for one start, or with ``vectorised=True``
        ``stops(x0_array) -> bool array``; it may raise (an undecided run fails the test).
    guess : float
        Expected boundary, > 0; the first bracket is guess (1 -+ spread).
    spread : float
        Relative half-width of the first bracket.
    rtol : float
        Stop once hi - lo <= rtol hi; the midpoint is returned.
    widen : bool
        Widen the bracket (by the factor 1 -+ spread per step) until its ends stop / do not
        stop, instead of asserting that they do.
    points : int
        Interior points per step: 1 is plain bisection; more (with a vectorised ``stops``)
        shrink the bracket by points + 1 per step and assert that the stopping starts on
        each grid form an interval below the others.

    Returns
    -------
    float
    """
    lo, hi = (1 - spread) * guess, (1 + spread) * guess

    def classify(x):
        x = np.asarray(x, dtype=float)
        if vectorised:
            return np.asarray(stops(x), dtype=bool)
        return np.array([bool(stops(float(xi))) for xi in x.ravel()]).reshape(x.shape)

    if widen:
        while not classify([lo])[0]:
            lo *= 1 - spread
        while classify([hi])[0]:
            hi *= 1 + spread
    else:
        ends = classify([lo, hi])
        assert ends[0] and not ends[1], f"boundary not bracketed by [{lo!r}, {hi!r}]"
    while hi - lo > rtol * hi:
        grid = np.linspace(lo, hi, points + 2)[1:-1]
        stopped = classify(grid)
        first = int(np.argmin(stopped)) if not stopped.all() else grid.size
        assert stopped[:first].all() and not stopped[first:].any(), "the stopping starts are not an interval"
        lo = grid[first - 1] if first > 0 else lo
        hi = grid[first] if first < grid.size else hi
    return 0.5 * (lo + hi)
