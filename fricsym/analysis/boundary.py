"""The stop boundary of any loop: the first start at rest that does not stop within a horizon.

:func:`stop_boundary` covers the loop variants that the escape-region proof of
:mod:`.refinement` does not (stiction, latency, a quantiser, integral action): a scan of
starts through ``simulate_batch`` and k-sections of the first bracket, the bracket search
of :mod:`.search`. numpy only.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from .. import _validation as V
from ..simulation.batch import ENGINES, simulate_batch
from ..simulation.system import SampledOscillator
from ..simulation.system import check_system as check_system_type
from .search import first_failure

__all__ = ["stop_boundary"]


def stop_boundary(
    sys: SampledOscillator,
    x_min: float,
    x_max: float,
    *,
    n_samples: int,
    rtol: float = 1e-6,
    n_scan: int = 64,
    engine: str = "auto",
    jumps: bool = True,
) -> float:
    """The smallest x0 in [x_min, x_max] (start at rest) whose run does not stop within n_samples.

    For any system, the loop variants included (stiction, latency, quantiser; with integral
    action no run stops for good, so the result is x_min): a scan of ``n_scan`` starts
    through ``simulate_batch`` and then k-sections of the first bracket (a stopping start,
    the first non-stopping one; ``fricsym.analysis.search``) until it is narrower than
    ``rtol`` times its top. Unlike :func:`critical_initial_position` there is no
    escape-region proof: a run that has neither stopped nor diverged at the horizon counts
    as not stopping, so choose ``n_samples`` long enough for the growth near the boundary
    (the result is then a lower bound that tightens with the horizon), and check that the
    set of stopping starts is an interval where it matters. With v0 = 0 and the held sample
    x_prev = x0.

    Parameters
    ----------
    sys : SampledOscillator
        Any system with f_C > 0.
    x_min, x_max : float
        The scanned range [m], x_min < x_max; x_min should stop (else it is returned).
    n_samples : int
        Horizon [samples], >= 1.
    rtol : float, optional
        Relative width of the final bracket, 1e-12 <= rtol < 0.1; its midpoint is returned.
    n_scan : int, optional
        Starts per scan and per k-section (the bracket's ends included), >= 4.
    engine : {"auto", "numpy", "numba"}, optional
        As in ``simulate_batch``.
    jumps : bool, optional
        As in ``simulate_batch`` (half-cycle jumps where exact; the same stop samples).

    Returns
    -------
    x0_crit : float
        [m]; ``inf`` if every scanned start stops.
    """
    check_system_type(sys)
    lo, hi = V.check_scalar("x_min", x_min), V.check_scalar("x_max", x_max)
    if not hi > lo:
        raise ValueError(f"x_max must be > x_min = {lo!r}, got {hi!r}")
    n_samples = V.check_int("n_samples", n_samples, low=1)
    rtol = V.check_rtol(rtol)
    n_scan = V.check_int("n_scan", n_scan, low=4)
    V.check_choice("engine", engine, ENGINES)
    jumps = V.check_bool("jumps", jumps)

    def fails(starts: NDArray[np.float64]) -> NDArray[np.bool_]:
        return ~simulate_batch(sys, starts, n_samples=n_samples, engine=engine, jumps=jumps).stopped

    # a k-section evaluates the n_scan - 2 starts between the bracket's ends (known already)
    return first_failure(fails, np.linspace(lo, hi, n_scan), rtol=rtol, points=n_scan - 2)
