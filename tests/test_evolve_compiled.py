"""The analysis' runs until decided in one compiled call equal the sliced loop (numba engine).

``fricsym.analysis.stepping.evolve`` on numba runs every run in one call until it rests, enters
the escape region or passes its horizon, and replays the tests of the sliced loop from the
samples of the events; stepping every period it must give the sliced loop's outcomes, decision
times and capped flags bit for bit, and with half-cycle jumps the same decisions.
"""
import numpy as np
import pytest

import fricsym as fs
from fricsym.analysis import charts, stepping
from fricsym.analysis.stepping import DIVERGED, STOPPED, UNDECIDED
from fricsym.analysis.stopping import dimensionless_system

pytestmark = pytest.mark.requires_numba


def _chart_runs(p, x0_over_f0, delay, delta, d, v0_over_f0=0.0):
    ref = dimensionless_system(delta, delay)
    pp, xx = np.meshgrid(p, x0_over_f0, indexing="ij")
    group = np.repeat(np.arange(p.size), x0_over_f0.size)
    x0 = (xx / pp).ravel()  # f0 = f_C/k_p = 1/p in the dimensionless system
    v0 = np.linspace(-v0_over_f0, v0_over_f0, x0.size) * np.sqrt(p[group])
    return ref, charts._chart_runs(ref, delay, p, np.full_like(p, d), group, x0, v0, None)


def _evolve(monkeypatch, mode, ref, runs, check_every):
    monkeypatch.setattr(stepping, "NUMBA_MODE", mode)
    return stepping.evolve(ref, ref.delay, runs, engine="numba", check_every=check_every)


@pytest.mark.parametrize("delay, delta, d, v0", [(0, 0.0, 0.0, 0.0), (1, 0.0, 0.0, 0.0), (0, 0.05, 0.0, 3.0),
                                                 (0, 0.0, 0.3, 0.0), (1, 0.02, 0.1, 2.0)])
@pytest.mark.parametrize("check_every", [None, 1, 8])
def test_compiled_steps_give_the_outcomes_and_decision_times_of_the_sliced_loop(monkeypatch, delay, delta, d, v0,
                                                                                check_every):
    # per-gain horizons (default_horizon): the sliced loop's test grid shrinks as runs are decided
    p = np.geomspace(0.01, 3.5 if delay == 0 else 0.9, 12)
    ref, runs = _chart_runs(p, np.linspace(0.5, 30.0, 60), delay, delta, d, v0)
    sliced = _evolve(monkeypatch, "slices", ref, runs, check_every)
    stepped = _evolve(monkeypatch, "steps", ref, runs, check_every)
    for name, a, b in zip(("outcome", "decided_at", "capped"), sliced, stepped):
        assert np.array_equal(a, b), name
    assert {STOPPED, DIVERGED} <= set(np.unique(sliced[0]).tolist())


def test_short_horizons_cap_the_same_runs(monkeypatch):
    """A horizon shorter than the decisions: the capped runs and the test grid near the horizon."""
    p = np.array([0.02, 0.3, 2.0])
    ref, runs = _chart_runs(p, np.linspace(0.5, 30.0, 200), 0, 0.0, 0.0)
    runs.horizon = np.array([37, 300, 5])[np.repeat(np.arange(3), 200)]
    sliced = _evolve(monkeypatch, "slices", ref, runs, 16)
    stepped = _evolve(monkeypatch, "steps", ref, runs, 16)
    for name, a, b in zip(("outcome", "decided_at", "capped"), sliced, stepped):
        assert np.array_equal(a, b), name
    assert np.any(sliced[0] == UNDECIDED) and np.any(sliced[2])


def test_jumps_decide_the_disk_at_1_khz_as_steps(monkeypatch):
    """Where jumps pay (p = 3.59e-4, 166 samples per half cycle): the same basin and decision times."""
    sys = fs.SampledOscillator(1.0, 3.59e-4 * 1e-3, 3.59e-4, 1.0)  # m = t_s = 1: p = k_p, f0 = 1e-3
    top = 160.0 * sys.f0
    x0 = np.linspace(-top, top, 41)
    v0 = np.linspace(-top, top, 41) * sys.omega_loop
    monkeypatch.setattr(stepping, "NUMBA_MODE", "steps")
    stepped = fs.analysis.basin_of_attraction(sys, x0, v0, engine="numba").outcome
    monkeypatch.setattr(stepping, "NUMBA_MODE", "jumps")
    jumped = fs.analysis.basin_of_attraction(sys, x0, v0, engine="numba").outcome
    assert np.array_equal(stepped, jumped)
    assert {STOPPED, DIVERGED} <= set(np.unique(stepped).tolist())
    p = np.geomspace(3.59e-4, 0.02, 5)
    ref, runs = _chart_runs(p, np.linspace(0.5, 200.0, 80), 0, 0.0, 0.0)
    stepped = _evolve(monkeypatch, "steps", ref, runs, None)
    jumped = _evolve(monkeypatch, "jumps", ref, runs, None)
    for name, a, b in zip(("outcome", "decided_at", "capped"), stepped, jumped):
        assert np.array_equal(a, b), name


def test_boundary_search_is_the_same_on_every_path(monkeypatch):
    p = np.array([3.59e-4, 0.01, 0.3, 2.0])
    found = {}
    for mode in stepping.NUMBA_MODES:
        monkeypatch.setattr(stepping, "NUMBA_MODE", mode)
        found[mode] = fs.analysis.critical_initial_position_over_f0(p, engine="numba", rtol=1e-8)
    assert np.array_equal(found["slices"], found["steps"])
    assert np.allclose(found["jumps"], found["steps"], rtol=1e-8, atol=0.0)


def test_an_unknown_mode_is_refused(monkeypatch):
    monkeypatch.setattr(stepping, "NUMBA_MODE", "fast")
    ref, runs = _chart_runs(np.array([0.5]), np.array([2.0]), 0, 0.0, 0.0)
    with pytest.raises(ValueError, match="NUMBA_MODE"):
        stepping.evolve(ref, 0, runs, engine="numba")
