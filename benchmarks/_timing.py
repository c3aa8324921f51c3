"""Helpers shared by the benchmarks: best-of-n wall times and the report they print and write."""
from __future__ import annotations

import math
import time

LINES: list[str] = []


def emit(text=""):
    """Print a report line and keep it for the results file."""
    print(text, flush=True)
    LINES.append(text)


def timed(function, repeat=1):
    """Best wall time of ``repeat`` calls [s] and the last result."""
    best, result = math.inf, None
    for _ in range(repeat):
        start = time.perf_counter()
        result = function()
        best = min(best, time.perf_counter() - start)
    return best, result
