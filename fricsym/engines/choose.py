"""The one rule that picks the engine of a batch job ("auto"), shared by every caller.

``engine="auto"`` takes numba when it is importable and the job has at least
``AUTO_NUMBA_MIN_STEPS`` nominal sample-steps (runs x n_samples), or numba has already
run in this process and the job's kernel is loaded; numpy otherwise. A small job therefore
never imports numba, loads a kernel or compiles one.
"""

from __future__ import annotations

import functools
import importlib
from collections.abc import Callable
from typing import Any

from .._validation import check_choice

__all__ = [
    "AUTO_NUMBA_MIN_STEPS",
    "ENGINES",
    "choose_engine",
    "load_numba_engine",
    "mark_numba_used",
    "numba_available",
]

ENGINES = ("auto", "numpy", "numba")
"""Values of the ``engine`` keyword of ``simulate_batch``, ``advance_periods`` and ``fricsym.analysis``."""

AUTO_NUMBA_MIN_STEPS = 10_000_000
"""``engine="auto"`` takes numba from this many nominal sample-steps (runs x n_samples) on,
or for any size once numba has run in this process and the job's kernel is loaded. The
first numba call of a process costs the import of numba and the load of the kernel from
its on-disk cache (about 0.3 s of CPU, see ``benchmarks/bench_cold_start.py``) and much
more without the cache (the compile, about 9 s per kernel variant); the numpy engine does
10^6-10^7 active sample-steps per second."""

_numba_used = False  # set once a numba kernel has run: later calls cost nothing extra


@functools.cache
def load_numba_engine() -> Any:
    """The compiled engine module, or None when numba cannot be imported (first use only).

    Typed ``Any``: the module holds the numba kernels, which the type check excludes (pyproject.toml).
    """
    try:
        return importlib.import_module(f"{__package__}.numba_engine")
    except ImportError:
        return None


def numba_available() -> bool:
    """True when the ``numba`` engine can be used (numba importable); imports it on first call."""
    return load_numba_engine() is not None


def mark_numba_used() -> None:
    """Record that a numba kernel ran: from now on "auto" takes numba for any size."""
    global _numba_used
    _numba_used = True


def choose_engine(engine: str, nominal_steps: int, kernel_loaded: Callable[[], bool] | None = None) -> str:
    """Resolve ``engine`` ("auto", "numpy" or "numba") for a job of ``nominal_steps`` sample-steps.

    ``kernel_loaded``: a callable without arguments, True when the numba kernel of this job is
    in memory already (``numba_engine.kernel_loaded``); asked only for a small job once numba
    has run, which then takes numba only if it is (a small job never loads or compiles a kernel).
    None: any kernel counts as loaded.
    """
    engine = check_choice("engine", engine, ENGINES)
    if engine == "numba":
        if load_numba_engine() is None:
            raise ValueError(
                "engine='numba' needs numba (the optional 'fast' extra: pip install numba); "
                "engine='numpy' or 'auto' work without it"
            )
        return "numba"
    if engine == "auto" and nominal_steps >= AUTO_NUMBA_MIN_STEPS and numba_available():
        return "numba"
    if engine == "auto" and _numba_used and (kernel_loaded is None or kernel_loaded()):
        return "numba"
    return "numpy"
