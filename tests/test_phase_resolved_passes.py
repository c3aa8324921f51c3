"""The vectorised pass of the phase-resolved recursions equals the reversal-by-reversal one.

``fricsym.formulas._phase_resolved._vector_pass`` solves for all reversal phases of a pass at
once (Newton's method on the circle map of the phases); ``_reversal_pass`` steps through the
reversals one after the other. Both must give the same sums, decrements and terms.
"""

from __future__ import annotations

import numpy as np
import pytest
from scipy.optimize import brentq

import fricsym as fs
from fricsym.formulas import _phase_resolved as PR

F = fs.formulas


def _delta_at_neimark_sacker(p_):
    return brentq(lambda x: F.neimark_sacker_gain(x) - p_, 1e-9, 50.0, xtol=1e-14)


def _damped(p_, fractions):
    p_ = np.asarray(p_, float)
    delta_ = np.array([f * _delta_at_neimark_sacker(x) for x, f in zip(p_, fractions, strict=False)])
    return PR.Spiral(p_, delta_)


CASES = {
    # many reversals: small p, and near the Neimark-Sacker damping (q -> 1: the 4000-term cap)
    "damped, first pass": lambda: _damped([1e-3, 0.01, 0.05, 0.1, 0.1], [0.0, 0.9, 0.5, 0.0, 0.99]),
    "delayed, first pass": lambda: PR.DelayedSpiral(np.array([1.01e-4, 1e-3, 0.01, 0.03])),
}


@pytest.mark.parametrize("case", list(CASES))
def test_first_pass_equals_the_sequential_pass(case):
    spiral = CASES[case]()
    q, r_star = spiral.growth()
    total, decrements, used = PR._reversal_pass(spiral, q, r_star, keep=True)
    vector, vector_decrements, vector_used, _ = PR._vector_pass(spiral, q, r_star, keep=True)
    assert np.array_equal(used, vector_used)
    np.testing.assert_allclose(1 + vector, 1 + total, rtol=2e-14, atol=0)
    np.testing.assert_allclose(vector_decrements[: len(decrements)], decrements, rtol=0, atol=1e-12)
    if case.startswith("damped"):  # the capped sum is among them
        assert np.any(used == PR.PHASE_RESOLVED_MAX_TERMS)


def test_radius_iteration_equals_the_sequential_one():
    """On the Ch. 5 grid's kind of entries (p <= 4, with damping), passes by radii included."""
    p_ = np.array([0.2, 1.0, 2.0, 2.5, 3.75, 4.0, 4.0])
    spiral = _damped(p_, [0.5, 0.3, 0.0, 0.9, 0.95, 0.32, 0.75])
    sequential, settled = PR.bounded_orbit_excess(spiral, max_passes=20)
    vector, vector_settled = PR.bounded_orbit_excess(spiral, max_passes=20, vectorised=True)
    assert settled.all() and vector_settled.all()
    np.testing.assert_allclose(1 + vector, 1 + sequential, rtol=2e-14, atol=0)


def test_unsettled_phases_fall_back_to_the_sequential_pass(monkeypatch):
    spiral = CASES["damped, first pass"]()
    q, r_star = spiral.growth()
    expected = PR._reversal_pass(spiral, q, r_star)[0]
    monkeypatch.setattr(PR, "_NEWTON_STEPS", 0)  # no step: every entry falls back
    np.testing.assert_array_equal(PR._vector_pass(spiral, q, r_star)[0], expected)
