"""The analysis' runs until decided in one compiled call equal the sliced loop (numba engine).

``fricsym.analysis.stepping.evolve`` on numba runs every run in one call until it rests, enters
the escape region or passes its horizon, and replays the tests of the sliced loop from the
samples of the events; stepping every period it must give the sliced loop's outcomes, decision
times and capped flags bit for bit, and with half-cycle jumps the same decisions.
"""

import contextlib
import functools
import sys

import numpy as np
import pytest

import fricsym as fs
from fricsym.analysis import charts, stepping
from fricsym.analysis.stepping import DIVERGED, STOPPED, UNDECIDED

pytestmark = pytest.mark.requires_numba


def _chart_runs(p, x0_over_f0, delay, delta, d, v0_over_f0=0.0):
    ref = fs.SampledOscillator.from_dimensionless(1.0, 1.0, delta=delta, delay=delay)  # f0 = 1/p
    pp, xx = np.meshgrid(p, x0_over_f0, indexing="ij")
    group = np.repeat(np.arange(p.size), x0_over_f0.size)
    x0 = (xx / pp).ravel()  # f0 = f_C/k_p = 1/p in the dimensionless system
    v0 = np.linspace(-v0_over_f0, v0_over_f0, x0.size) * np.sqrt(p[group])
    return ref, charts._chart_runs(ref, delay, p, np.full_like(p, d), group, x0, v0, None)


MODES = ("jumps", "steps", "slices")


@contextlib.contextmanager
def _advancing(mode):
    """The keyword arguments of the analysis functions for one way of advancing the runs: the
    compiled call with or without jumps, or the sliced loop of before (``evolve``'s ``loop``;
    inside the block the analysis modules' ``evolve`` is bound to it, as the analysis functions
    have no such keyword)."""
    with pytest.MonkeyPatch.context() as patch:
        if mode == "slices":
            sliced = functools.partial(stepping.evolve, loop="slices")
            for module in [m for name, m in sys.modules.items() if name.startswith("fricsym.analysis")]:
                if module is not stepping and getattr(module, "evolve", None) is stepping.evolve:
                    patch.setattr(module, "evolve", sliced)
        yield dict(engine="numba", jumps=mode == "jumps")


def _evolve(mode, ref, runs, check_every):
    return stepping.evolve(
        ref,
        ref.delay,
        runs,
        check_every=check_every,
        engine="numba",
        jumps=mode == "jumps",
        loop="slices" if mode == "slices" else "compiled",
    )


@pytest.mark.parametrize(
    "delay, delta, d, v0",
    [(0, 0.0, 0.0, 0.0), (1, 0.0, 0.0, 0.0), (0, 0.05, 0.0, 3.0), (0, 0.0, 0.3, 0.0), (1, 0.02, 0.1, 2.0)],
)
@pytest.mark.parametrize("check_every", [None, 1, 8])
def test_compiled_steps_give_the_outcomes_and_decision_times_of_the_sliced_loop(delay, delta, d, v0, check_every):
    # per-gain horizons (default_horizon): the sliced loop's test grid shrinks as runs are decided
    p = np.geomspace(0.01, 3.5 if delay == 0 else 0.9, 12)
    ref, runs = _chart_runs(p, np.linspace(0.5, 30.0, 60), delay, delta, d, v0)
    sliced = _evolve("slices", ref, runs, check_every)
    stepped = _evolve("steps", ref, runs, check_every)
    for name, a, b in zip(("outcome", "decided_at", "capped"), sliced, stepped, strict=False):
        assert np.array_equal(a, b), name
    assert {STOPPED, DIVERGED} <= set(np.unique(sliced[0]).tolist())


def test_short_horizons_cap_the_same_runs():
    """A horizon shorter than the decisions: the capped runs and the test grid near the horizon."""
    p = np.array([0.02, 0.3, 2.0])
    ref, runs = _chart_runs(p, np.linspace(0.5, 30.0, 200), 0, 0.0, 0.0)
    runs.horizon = np.array([37, 300, 5])[np.repeat(np.arange(3), 200)]
    sliced = _evolve("slices", ref, runs, 16)
    stepped = _evolve("steps", ref, runs, 16)
    for name, a, b in zip(("outcome", "decided_at", "capped"), sliced, stepped, strict=False):
        assert np.array_equal(a, b), name
    assert np.any(sliced[0] == UNDECIDED) and np.any(sliced[2])


def test_jumps_decide_the_disk_at_1_khz_as_steps():
    """Where jumps pay (p = 3.59e-4, 166 samples per half cycle): the same basin and decision times."""
    sys = fs.SampledOscillator(1.0, 3.59e-4 * 1e-3, 3.59e-4, 1.0)  # m = t_s = 1: p = k_p, f0 = 1e-3
    top = 160.0 * sys.f0
    x0 = np.linspace(-top, top, 41)
    v0 = np.linspace(-top, top, 41) * sys.omega_loop
    stepped = fs.analysis.basin_of_attraction(sys, x0, v0, engine="numba", jumps=False).outcome
    jumped = fs.analysis.basin_of_attraction(sys, x0, v0, engine="numba", jumps=True).outcome
    assert np.array_equal(stepped, jumped)
    assert {STOPPED, DIVERGED} <= set(np.unique(stepped).tolist())
    p = np.geomspace(3.59e-4, 0.02, 5)
    ref, runs = _chart_runs(p, np.linspace(0.5, 200.0, 80), 0, 0.0, 0.0)
    stepped = _evolve("steps", ref, runs, None)
    jumped = _evolve("jumps", ref, runs, None)
    for name, a, b in zip(("outcome", "decided_at", "capped"), stepped, jumped, strict=False):
        assert np.array_equal(a, b), name


def test_boundary_search_is_the_same_on_every_path():
    p = np.array([3.59e-4, 0.01, 0.3, 2.0])
    found = {}
    for mode in MODES:
        with _advancing(mode) as keywords:
            found[mode] = fs.analysis.critical_initial_position_over_f0(p, rtol=1e-8, **keywords)
    assert np.array_equal(found["slices"], found["steps"])
    assert np.allclose(found["jumps"], found["steps"], rtol=1e-8, atol=0.0)
    # the keyword reaches the worker threads (it is part of each chunk's task)
    with _advancing("steps") as keywords:
        threaded = fs.analysis.critical_initial_position_over_f0(p, rtol=1e-8, workers=2, **keywords)
    assert np.array_equal(threaded, found["steps"])


@pytest.mark.parametrize(
    "call",
    [
        lambda: fs.analysis.critical_initial_position(fs.SampledOscillator(1.0, 1.0, 0.3, 1.0), jumps="yes"),
        lambda: fs.analysis.stopping_set(fs.SampledOscillator(1.0, 1.0, 0.3, 1.0), jumps=1),
        lambda: fs.analysis.critical_initial_position_over_f0([0.3], jumps=None),
        lambda: fs.analysis.stability_chart([0.3], [2.0], jumps="no"),
        lambda: fs.analysis.basin_of_attraction(fs.SampledOscillator(1.0, 1.0, 0.3, 1.0), [2.0], [0.0], jumps=0),
        lambda: fs.analysis.stop_boundary(fs.SampledOscillator(1.0, 1.0, 0.3, 1.0), 1.0, 5.0, n_samples=10, jumps="1"),
    ],
)
def test_the_jumps_keyword_is_checked(call):
    with pytest.raises(TypeError, match="jumps must be True or False"):
        call()


def test_an_unknown_mode_is_refused():
    ref, runs = _chart_runs(np.array([0.5]), np.array([2.0]), 0, 0.0, 0.0)
    with pytest.raises(ValueError, match="loop must be one of"):
        stepping.evolve(ref, 0, runs, engine="numba", loop="fast")
