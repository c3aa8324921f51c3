"""Engines that run many runs of the sampled-data loop at once (no sympy here).

* ``choose`` — the one rule that picks an engine (``ENGINES``, ``AUTO_NUMBA_MIN_STEPS``,
  ``numba_available``, ``choose_engine``), shared by ``simulate_batch``,
  ``advance_periods`` and ``fricsym.analysis``;
* ``numpy_engine`` — the period step vectorised over runs (always available);
* ``lanes`` — the compiled per-run loop (4 runs interleaved, 16 with the half-cycle jumps), plain
  Python written for numba;
* ``numba_engine`` — compiles ``fricsym.core.period`` and ``lanes`` with ``numba.njit``
  (imported only when the numba engine runs).
"""

from .choose import AUTO_NUMBA_MIN_STEPS, ENGINES, choose_engine, numba_available

__all__ = ["AUTO_NUMBA_MIN_STEPS", "ENGINES", "choose_engine", "numba_available"]
