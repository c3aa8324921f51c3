"""The boundary search: the fast first pass of ``stopping_set`` against the full search, same process.

``python benchmarks/bench_stopping.py [--quick]`` writes ``benchmarks/RESULTS_stopping.md``. The
baseline is the same code with ``fast_first_pass=False`` (every group searched in full:
every peak of the decision time followed, every peak deep-zoomed), i.e. the search before
the first pass existed. Both must give the same x0_crit to well inside rtol. Both are the full
search (``method="full"``): the interval path of p <= 4 is measured by ``bench_analysis.py``.
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
from _timing import LINES, emit, timed

from fricsym.analysis import critical_initial_position_over_f0, stopping_sets_over_f0

HERE = Path(__file__).resolve().parent


def main(quick=False):
    repeat = 1 if quick else 2
    emit("## Boundary search: fast first pass vs full search (same process)")
    emit()
    emit("| p values | full search [s] | first pass [s] | ratio | max relative difference of x0_crit |")
    emit("|---|---:|---:|---:|---:|")
    cases = [
        ("100 p in [0.02, 2]", np.linspace(0.02, 2.0, 100)),
        ("100 p in [2, 9.9]", np.linspace(2.0, 9.9, 100)),
        ("8 p in the window [9.96, 10.67]", np.linspace(9.96, 10.67, 8)),
    ]
    for label, p in cases[:2] if quick else cases:
        critical_initial_position_over_f0(p[:2])  # compile / warm
        full_s, full = timed(
            lambda p=p: np.array([s.critical for s in stopping_sets_over_f0(p, fast_first_pass=False, method="full")]),
            repeat,
        )
        fast_s, fast = timed(lambda p=p: critical_initial_position_over_f0(p, method="full"), repeat)
        emit(
            f"| {label} | {full_s:.3g} | {fast_s:.3g} | {full_s / fast_s:.3g} | {np.max(np.abs(fast / full - 1)):.2g} |"
        )
    emit()
    if not quick:
        (HERE / "RESULTS_stopping.md").write_text("\n".join(LINES) + "\n", encoding="utf-8")


if __name__ == "__main__":
    main(quick="--quick" in sys.argv)
