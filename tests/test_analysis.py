"""fricsym.analysis: the true boundary, the escape region and the stability charts.

The boundary is checked against an independent bisection that classifies each start with
the scalar exact simulator ``fs.simulate`` (stopped, or grown by a factor 100) and
against the formulas of §3.3; the escape region is checked as the theorem it is.
"""

from __future__ import annotations

import numpy as np
import oracle
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st

import fricsym as fs
from fricsym import analysis as an

F = fs.formulas


# --------------------------------------------------------------------------- independent reference
def growth_per_sample(sys):
    """|lambda| of the frictionless loop from the generated formulas (not from fricsym.analysis)."""
    if sys.delay:
        return abs(F.delayed_dominant_root(sys.p))
    if sys.b:
        return float(np.max(np.abs(np.linalg.eigvals(F.W_damped(sys.p, sys.delta, sys.t_s)))))
    return float(np.max(np.abs(np.linalg.eigvals(F.W(sys.p, sys.t_s)))))


def comes_to_rest(sys, x0, v0, n_samples):
    """True if the oracle stops, False if it grows past 100 x0; an undecided run fails the test."""
    scale = max(abs(x0), abs(v0) / sys.omega_n, sys.f0)
    result = oracle.outcome(sys, x0, v0, escape=100 * scale, max_samples=n_samples)
    assert result != "running", f"undecided run x0={x0!r}: raise n_samples"
    return result == "stop"


def reference_boundary(sys, guess, v0=0.0, *, spread=0.03, rtol=2e-6, n_scan=12):
    """The oracle's bisection in [guess(1 - spread), guess(1 + spread)].

    Also checks that a coarse scan from f0 up to the bracket comes to rest, so that the
    transition found is the smallest one at that resolution.
    """
    sigma = np.log(growth_per_sample(sys))
    n_samples = int(min(600 / sigma, 60 / sigma + 40 * np.pi / sigma**0.5))
    lo = guess * (1 - spread)
    for x0 in np.linspace(sys.f0 * 1.001, lo, n_scan):
        assert comes_to_rest(sys, x0, v0, n_samples), "a smaller x0 fails to come to rest"
    return oracle.critical_position(lambda x0: comes_to_rest(sys, x0, v0, n_samples), guess, spread=spread, rtol=rtol)


# --------------------------------------------------------------------------- boundary vs reference
@pytest.mark.parametrize(
    "kwargs, v0",
    [
        (dict(p=0.1, psi=0.1), 0.0),
        (dict(p=1.0, psi=1.0), 0.0),
        (dict(p=3.0, psi=3.0), 0.0),
        (dict(p=6.0, psi=6.0), 0.0),
        (dict(p=1.0, psi=1.0, delay=1), 0.0),
        (dict(p=3.0, psi=3.0, delay=1), 0.0),
        (dict(p=0.5, psi=0.5), 0.4),
        (dict(p=0.5, psi=0.5), -0.4),
        (dict(p=1.0, psi=1.0, delta=0.1), 0.0),
        (dict(p=1.0, psi=0.5, delta=0.3, delay=1), 0.2),
        (dict(p=3.0, psi=3.0, d=0.3), 0.0),
    ],
)
def test_boundary_matches_independent_bisection(kwargs, v0):
    sys = fs.SampledOscillator.from_dimensionless(**kwargs, t_s=0.01, m=2.0)
    v0 = v0 * sys.f0 / sys.t_s
    found = an.critical_initial_position(sys, v0, rtol=1e-6)
    reference = reference_boundary(sys, found, v0)
    # both are exact; the reference bisection stops at 2e-6, the search at 1e-6: target 1e-5
    assert abs(found / reference - 1) < 1e-5


def test_boundary_is_unit_free_and_linear_in_friction():
    """x0_crit/f0 depends on p (and delta, delay) only: scaling m, t_s, f_C changes nothing else."""
    a = an.critical_initial_position(fs.SampledOscillator.from_dimensionless(0.8, 0.8))
    b = an.critical_initial_position(fs.SampledOscillator.from_dimensionless(0.8, 0.3, t_s=1e-3, m=40.0))
    assert a / 1.0 == pytest.approx(b / (0.3 / 0.8), rel=2e-6)


def test_many_equals_one_by_one():
    p = np.array([[0.05, 0.7], [2.5, 12.0]])
    many = an.critical_initial_position_over_f0(p, rtol=1e-7)
    assert many.shape == p.shape
    for pv, value in zip(p.ravel(), many.ravel(), strict=False):
        sys = fs.SampledOscillator.from_dimensionless(pv, 2.0 * pv)  # f0 = 2
        assert value == pytest.approx(an.critical_initial_position(sys, rtol=1e-7) / 2.0, rel=2e-7)
    delayed = an.critical_initial_position_over_f0([0.4], delay=1, delta=0.05, v0_over_f0=0.3)
    sys = fs.SampledOscillator.from_dimensionless(0.4, 0.4, delay=1, delta=0.05)
    assert delayed[0] == pytest.approx(an.critical_initial_position(sys, 0.3 / sys.t_s), rel=2e-6)


# --------------------------------------------------------------------------- formulas vs boundary
def test_peak_map_formula_accuracy():
    # p = 1e-3 grows slowest (about 2e5 samples to decide runs 1e-12 from the boundary):
    # "auto" runs this search on the compiled engine
    p_small = np.array([1e-3, 0.01, 0.1, 0.5, 1.0, 1.5, 2.0])
    p_mid = np.array([2.5, 3.0, 3.5, 4.0])
    true = an.critical_initial_position_over_f0(np.concatenate([p_small, p_mid]))
    true_small, true_mid = true[: p_small.size], true[p_small.size :]
    ratio_small = F.critical_initial_position(p_small, p_small) / true_small
    ratio_mid = F.critical_initial_position(p_mid, p_mid) / true_mid
    assert np.all(np.abs(ratio_small - 1) < 5e-3), ratio_small
    assert np.all(np.abs(ratio_mid - 1) < 1.5e-2), ratio_mid
    # and the formula really is an approximation there: not exact at p = 3
    assert abs(ratio_mid[1] - 1) > 1e-3


@pytest.mark.parametrize("N", [2, 3, 4, 6])
def test_special_subset_boundary_is_the_formula(N):
    p = F.special_subset_gain(N)
    true = an.critical_initial_position_over_f0([p], rtol=1e-8)[0]
    assert F.critical_initial_position(p, p) == pytest.approx(true, rel=1e-7)


def test_delayed_formula_is_slightly_high():
    p = np.array([0.1, 1.0])
    ratio = F.critical_initial_position_delayed(p, p) / an.critical_initial_position_over_f0(p, delay=1)
    assert np.all((ratio > 1.0) & (ratio < 1.015)), ratio


# --------------------------------------------------------------------------- the stopping set
def dense_scan(sys, lo, hi, n=200_001, n_samples=2000):
    """Independent reference: fs.simulate_batch on a dense grid (stopped or not within n_samples)."""
    x0 = np.linspace(lo, hi, n)
    return x0, fs.simulate_batch(sys, x0, 0.0, n_samples=n_samples).stopped


@pytest.mark.parametrize(
    "p, is_interval", [(10.1, False), (10.45, False), (10.6, False), (11.0, True), (12.0, True), (15.0, False)]
)
def test_stopping_set_matches_a_dense_scan(p, is_interval):
    """Every one of 200001 starts in [f0, 2 f0] agrees with the intervals (away from their ends)."""
    sys = fs.SampledOscillator.from_dimensionless(p, p)  # f0 = 1
    found = an.stopping_set(sys)
    x0, stopped = dense_scan(sys, 1.0, 2.0)
    inside = np.zeros(x0.size, dtype=bool)
    for a, b in found.intervals:
        inside |= (x0 >= a) & (x0 <= b)
    near_end = np.zeros(x0.size, dtype=bool)
    for end in found.intervals.ravel():
        near_end |= np.abs(x0 - end) <= 2e-6 * end
    assert np.array_equal(inside[~near_end], stopped[~near_end])
    # a finer scan around the infimum (spacing 5e-9 relative): its first failure is an upper
    # bound of the infimum, within the 1e-5 target of it
    x0, stopped = dense_scan(sys, found.critical * (1 - 1e-4), found.critical * (1 + 1e-3))
    assert np.all(stopped[x0 < found.critical * (1 - 1e-6)])
    first_failure = x0[np.argmax(~stopped)]
    assert -1e-6 <= first_failure / found.critical - 1 < 1e-5
    assert found.is_interval == is_interval
    # the stick band [0, f0] rests at once and is part of the first interval
    assert found.intervals[0, 0] == 0.0 and found.intervals[-1, 1] < found.escape_radius * 10


@pytest.mark.parametrize("p", [9.96, 10.2, 10.5, 10.67])
def test_window_boundary_is_the_sticking_orbit(p):
    """9.95 < p < 10.69: slivers of diverging starts begin at x0 = f0 p^2/(p^2 - 4p + 8)."""
    sys = fs.SampledOscillator.from_dimensionless(p, p)
    found = an.stopping_set(sys)
    orbit = p * p / (p * p - 4 * p + 8)
    assert not found.is_interval
    assert abs(found.critical / orbit - 1) < 1e-6
    assert an.critical_initial_position(sys) == found.critical


def test_interval_again_above_the_window():
    for p, expected in ((11.0, 1.59078), (12.0, 1.52886)):
        found = an.stopping_set(fs.SampledOscillator.from_dimensionless(p, p))
        assert found.is_interval and found.intervals.shape == (1, 2)
        assert found.critical == pytest.approx(expected, abs=5e-6)
    at_2 = an.stopping_set(fs.SampledOscillator.from_dimensionless(2.0, 2.0))
    assert at_2.is_interval and at_2.n_undecided == 0
    assert np.all(at_2.outcome[at_2.x0 > at_2.critical] != an.STOPPED)
    assert np.all(at_2.outcome[at_2.x0 < at_2.critical] == an.STOPPED)


def test_bracket_search_finds_a_threshold():
    from fricsym.analysis.search import Bracket, first_failure, narrow_bracket

    edge = 0.7316
    calls = []

    def fails(starts):
        calls.append(starts.size)
        return starts >= edge

    for points in (1, 5, 62):
        found = narrow_bracket(fails, 0.1, 2.0, rtol=1e-9, points=points)
        assert found.low < edge <= found.high and found.high - found.low <= 1e-9 * found.high
        assert abs(found.midpoint - edge) <= 1e-9 * edge
    assert narrow_bracket(fails, 0.5, 0.5 + 1e-12, rtol=1e-6) == Bracket(0.5, 0.5 + 1e-12)  # already narrow
    starts = np.linspace(0.1, 2.0, 16)
    assert abs(first_failure(fails, starts, rtol=1e-9, points=3) - edge) <= 1e-9 * edge
    assert first_failure(fails, starts[starts < edge], rtol=1e-9) == np.inf  # nothing fails
    assert first_failure(fails, starts[starts >= edge], rtol=1e-9) == starts[starts >= edge][0]
    calls.clear()
    first_failure(fails, starts, rtol=1e-3, scan_fails=lambda x: x >= edge)  # the scan by another predicate
    assert calls and all(n == 1 for n in calls)  # bisection: one start per call


def test_stop_boundary_is_the_bracket_search_on_the_batch_simulator():
    disk = fs.parameters.disk_model(tau_C=1.48e-3)
    found = an.stop_boundary(disk, 1.0, 1.6, n_samples=4000, rtol=1e-6)
    below, above = fs.simulate_batch(disk, np.array([found * (1 - 2e-6), found * (1 + 2e-6)]), n_samples=4000).stopped
    assert below and not above


def test_one_name_per_idea_and_one_return_type():
    sys = fs.SampledOscillator.from_dimensionless(1.0, 1.0)
    for removed in ("critical_initial_position_many", "BoundarySearch"):
        assert not hasattr(an, removed)
    with pytest.raises(TypeError, match="return_details"):
        an.critical_initial_position(sys, return_details=True)
    crit = an.critical_initial_position(sys)
    assert type(crit) is float
    # the details have their own function, with v0 in the same place
    assert an.stopping_set(sys, 0.0).critical == an.stopping_set(sys, v0=0.0).critical == crit
    sets = an.stopping_sets_over_f0([1.0, 2.0])
    assert [s.critical for s in sets] == list(an.critical_initial_position_over_f0([1.0, 2.0]))
    assert sets[0].critical == crit  # f0 = psi/p = 1 for this system


def test_the_namespace_lists_its_public_names_only():
    listed = dir(an)
    for leaked in ("annotations", "TYPE_CHECKING", "importlib", "np", "V"):
        assert leaked not in listed
    assert set(an.__all__) <= set(listed)
    assert all(hasattr(an, name) for name in an.__all__)


def test_the_full_first_pass_is_an_argument_with_the_same_answer_on_an_interval():
    p = [0.3, 1.0]  # one stopping interval each: both searches resolve the same end
    fast = an.stopping_sets_over_f0(p)
    full = an.stopping_sets_over_f0(p, fast_first_pass=False)
    for a, b in zip(fast, full, strict=False):
        assert a.is_interval and b.is_interval
        assert abs(a.critical - b.critical) <= 1e-6 * a.critical
    with pytest.raises(TypeError, match="fast_first_pass"):
        an.stopping_sets_over_f0(p, fast_first_pass=1)


def test_stable_loops_give_inf():
    damped = fs.SampledOscillator.from_dimensionless(0.1, 0.1, delta=0.1)  # det W_b < 1
    assert F.critical_initial_position_damped(0.1, 0.1, 0.1) == np.inf
    assert an.critical_initial_position(damped) == np.inf
    pd = fs.SampledOscillator.from_dimensionless(0.25, 0.25, d=0.5)  # p/2 < d < 2
    assert an.critical_initial_position(pd) == np.inf
    assert an.stopping_set(pd).is_interval
    assert an.critical_initial_position_over_f0([0.1], delta=0.1)[0] == np.inf
    assert an.escape_radius(damped)[1] == np.inf


def test_x_min_fails_and_x_max_without_failure():
    sys = fs.SampledOscillator.from_dimensionless(1.0, 1.0)
    # a fast start at the band edge already diverges: the boundary is x_min itself
    assert an.critical_initial_position(sys, 50 * sys.f0 / sys.t_s) == sys.f0
    assert an.critical_initial_position(sys, x_max=2.0 * sys.f0) == np.inf


# --------------------------------------------------------------------------- escape region (a theorem)
@settings(settings.get_profile("costly"))
@given(
    p=st.floats(0.05, 15.0),
    delay=st.integers(0, 1),
    delta=st.sampled_from([0.0, 0.2]),
    angle=st.floats(0.0, 2 * np.pi),
    factor=st.floats(1.0001, 3.0),
)
def test_escape_region_is_never_left(p, delay, delta, angle, factor):
    sys = fs.SampledOscillator.from_dimensionless(p, p, delay=delay, delta=delta)
    u, radius, modulus = an.escape_radius(sys)
    assume(np.isfinite(radius))
    # a start (x0, v0) (held sample the same) with |u^T z| = factor R
    direction = np.array([np.cos(angle), np.sin(angle) * sys.omega_n])
    z_dir = np.concatenate([direction, direction]) if delay else direction
    x0, v0 = direction * factor * radius / abs(u @ z_dir)
    traj = fs.simulate(sys, x0, v0, n_samples=60)
    assert not traj.stopped
    held_x = np.concatenate([[x0], traj.x[:-1]])
    held_v = np.concatenate([[v0], traj.v[:-1]])
    states = np.stack([traj.x, traj.v, held_x, held_v] if delay else [traj.x, traj.v], axis=-1)
    y = np.abs(states @ u) - radius
    assert np.all(y > 0) and np.all(np.diff(y) >= (modulus - 1) * y[:-1] * (1 - 1e-9))


def test_escape_radius_of_plain_loop():
    sys = fs.SampledOscillator.from_dimensionless(0.5, 0.5)
    u, radius, modulus = an.escape_radius(sys)
    assert modulus == pytest.approx(np.sqrt(1 + 0.5 / 2), rel=1e-14)
    assert u.shape == (2,) and np.isfinite(radius)
    # the top of the default scan lies beyond the peak-map boundary (about 2 x0_crit)
    x_top = radius / abs(u[0])
    assert 1.2 < x_top / F.critical_initial_position(0.5, 0.5) < 4.0


@pytest.mark.parametrize("alpha, w2", [(0.0, 0.0), (0.7, 0.0), (0.0, 40.0), (0.3, 40.0), (3.0, 2.0), (1.0, 1.0)])
def test_friction_box_is_exact(alpha, w2):
    """int |g| and int |g'| from the sign changes equal a fine quadrature (to its 1e-9)."""
    from fricsym.core.loop import friction_box
    from fricsym.engines.numpy_engine import flow_coefficients_array

    omega0 = np.sqrt(w2)
    beta2 = (alpha - omega0) * (alpha + omega0)
    t_s = 1.3
    tau = np.linspace(0.0, t_s, 2_000_001)
    g, gp, _ = flow_coefficients_array(alpha, w2, beta2, tau)
    int_g, int_gp = friction_box(alpha, w2, beta2, t_s)
    assert int_g == pytest.approx(np.trapezoid(np.abs(g), tau), rel=1e-9)
    assert int_gp == pytest.approx(np.trapezoid(np.abs(gp), tau), rel=1e-9)


# --------------------------------------------------------------------------- charts
def test_stability_chart_shape_and_known_cells():
    p = np.array([0.5, 1.0, 10.0])
    x0 = np.array([0.5, 1.0, 2.0, 2.9, 3.1, 20.0])
    chart = an.stability_chart(p, x0)
    assert chart.outcome.shape == (3, 6) and chart.outcome.dtype == np.int8
    assert np.all(chart.outcome[:, :2] == an.STOPPED)  # inside the stick band
    assert np.all(chart.outcome[:, -1] == an.DIVERGED)  # far above every boundary
    crit_1 = F.critical_initial_position(1.0, 1.0)  # 2.985: 2.9 stops, 3.1 diverges
    assert x0[3] < crit_1 < x0[4]
    assert chart.outcome[1, 3] == an.STOPPED and chart.outcome[1, 4] == an.DIVERGED
    # a one-sample horizon leaves the moving runs undecided
    short = an.stability_chart(p, x0, n_samples=1)
    assert np.all(short.outcome[:2, 2:5] == an.UNDECIDED)
    delayed = an.stability_chart([1.0], [1.3, 1.6], delay=1)
    assert delayed.outcome.tolist() == [[an.STOPPED, an.DIVERGED]]  # boundary 1.441


def test_charts_agree_with_simulate_batch():
    sys = fs.SampledOscillator.from_dimensionless(0.7, 0.7, delay=1, delta=0.05)
    x0 = np.linspace(0.5, 6.0, 60) * sys.f0
    v0 = np.array([-0.3, 0.0, 0.3]) * sys.f0 / sys.t_s
    basin = an.basin_of_attraction(sys, x0, v0, n_samples=800)
    assert basin.outcome.shape == (60, 3)
    batch = fs.simulate_batch(sys, x0[:, None], v0[None, :], n_samples=800)
    assert np.array_equal(batch.stopped, basin.outcome == an.STOPPED)
    assert np.all(basin.outcome != an.UNDECIDED)
    # what the escape test calls diverged grows past simulate_batch's own bound (1e3 x start)
    escaped = basin.outcome == an.DIVERGED
    longer = fs.simulate_batch(
        sys,
        np.broadcast_to(x0[:, None], escaped.shape)[escaped],
        np.broadcast_to(v0[None, :], escaped.shape)[escaped],
        n_samples=3000,
    )
    assert escaped.sum() > 20 and np.all(longer.diverged)


def test_basin_is_symmetric_and_contains_the_band():
    sys = fs.SampledOscillator.from_dimensionless(0.5, 0.5)
    x0 = np.linspace(-6, 6, 25) * sys.f0
    v0 = np.linspace(-4, 4, 17) * sys.f0 / sys.t_s
    basin = an.basin_of_attraction(sys, x0, v0)
    assert np.array_equal(basin.outcome, basin.outcome[::-1, ::-1])  # odd dynamics
    band = np.abs(x0) <= sys.f0
    assert np.all(basin.outcome[band, 8] == an.STOPPED)  # v0 = 0 inside the band
    assert (basin.outcome == an.DIVERGED).any() and (basin.outcome == an.STOPPED).any()


def test_engines_agree():
    """The compiled engine gives the same verdicts (the same exact steps) as the numpy one."""
    if not fs.simulation.batch.numba_available():
        pytest.fail("numba is part of the pinned environment")
    p = np.array([0.05, 1.0, 12.0])
    for delay in (0, 1):
        a = an.critical_initial_position_over_f0(p, delay=delay, engine="numpy")
        b = an.critical_initial_position_over_f0(p, delay=delay, engine="numba")
        assert np.array_equal(a, b)
    sys = fs.SampledOscillator.from_dimensionless(0.5, 0.5, delta=0.05, delay=1)
    x0, v0 = np.linspace(-6, 6, 31) * sys.f0, np.linspace(-3, 3, 13) * sys.f0 / sys.t_s
    assert np.array_equal(
        an.basin_of_attraction(sys, x0, v0, engine="numpy").outcome,
        an.basin_of_attraction(sys, x0, v0, engine="numba").outcome,
    )


# --------------------------------------------------------------------------- validation
def test_validation_errors_name_the_argument():
    sys = fs.SampledOscillator.from_dimensionless(1.0, 1.0)
    cases = [
        (lambda: an.critical_initial_position(sys.with_(f_C=0.0)), "f_C"),
        (lambda: an.critical_initial_position(sys, float("nan")), "v0"),
        (lambda: an.critical_initial_position(sys, rtol=0.5), "rtol"),
        (lambda: an.critical_initial_position(sys, rtol=0.0), "rtol"),
        (lambda: an.critical_initial_position(sys, n_samples=0), "n_samples"),
        (lambda: an.critical_initial_position(sys, n_scan=2), "n_scan"),
        (lambda: an.critical_initial_position(sys, x_max=0.5), "x_max"),
        (lambda: an.critical_initial_position(sys, v0=[1.0, 2.0]), "v0"),
        (lambda: an.critical_initial_position_over_f0([1.0, -1.0]), "p_values"),
        (lambda: an.critical_initial_position_over_f0([1.0], delay=2), "delay"),
        (lambda: an.critical_initial_position_over_f0([1.0], delta=-0.1), "delta"),
        (lambda: an.stability_chart([[1.0]], [1.0]), "p_values"),
        (lambda: an.stability_chart([1.0], [np.inf]), "x0_over_f0_values"),
        (lambda: an.basin_of_attraction(sys, [1.0], [[0.0]]), "v0_values"),
        (lambda: an.basin_of_attraction(sys, [1.0], [0.0], n_samples=-3), "n_samples"),
        (lambda: an.critical_initial_position(sys, engine="gpu"), "engine"),
        (lambda: an.stability_chart([1.0], [1.0], engine="fortran"), "engine"),
    ]
    for call, name in cases:
        with pytest.raises(ValueError, match=name):
            call()
    with pytest.raises(TypeError, match="sys"):  # not a system at all: a type error
        an.critical_initial_position("sys")


def test_short_horizon_warns_that_the_boundary_may_be_low():
    import warnings

    sys = fs.SampledOscillator.from_dimensionless(1.0, 0.01)
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # the default horizon decides every run: no warning
        full = an.critical_initial_position(sys)
    with pytest.warns(RuntimeWarning, match="n_samples"):
        short = an.critical_initial_position(sys, n_samples=12)
    assert short <= full
    with pytest.warns(RuntimeWarning, match="horizon"):
        an.critical_initial_position_over_f0([1.0, 2.0], n_samples=12)


def test_cached_boundary_equals_the_search():
    first = an.critical_over_f0_cached(0.7, 0.05)
    assert first == an.critical_initial_position_over_f0([0.7], delta=0.05)[0]
    assert an.critical_over_f0_cached(0.7, 0.05) is first or an.critical_over_f0_cached(0.7, 0.05) == first
    with pytest.raises(ValueError, match="p"):
        an.critical_over_f0_cached(-1.0)


# --------------------------------------------------------------------------- the interval path
def test_interval_path_equals_the_full_search_on_200_random_systems():
    """method="auto" (the interval path for p <= 4) vs "full": x0_crit within rtol, and the same shape of S.

    Eight random families (delay, damping delta, PD gain d, v0) of 25 random gains p <= 4
    each: 200 systems, each family one sweep (the gains searched together).
    """
    rng = np.random.default_rng(20261224)
    rtol = 1e-6
    for _ in range(8):
        delay = int(rng.integers(0, 2))
        delta = float(rng.choice([0.0, rng.uniform(0.0, 0.3)]))
        d = float(rng.choice([0.0, rng.uniform(0.0, 0.4)]))
        v0 = float(rng.choice([0.0, rng.uniform(-0.5, 0.5)]))
        p = rng.uniform(0.01, 4.0, 25)
        kwargs = dict(delay=delay, delta=delta, d=d, v0_over_f0=v0, rtol=rtol)
        fast = an.stopping_sets_over_f0(p, **kwargs)
        full = an.stopping_sets_over_f0(p, method="full", **kwargs)
        for a, b in zip(fast, full, strict=False):
            assert a.is_interval == b.is_interval, (kwargs, a.critical, b.critical)
            if np.isfinite(b.critical):
                assert abs(a.critical - b.critical) <= rtol * b.critical, (kwargs, a.critical, b.critical)
            else:
                assert a.critical == b.critical
            # the interval path runs a fraction of the starts of the full search
            assert a.x0.size <= b.x0.size


def test_interval_path_sends_a_non_interval_to_the_full_search(monkeypatch):
    """A group whose outcomes change more than once fails the certificate and gets the full search."""
    from fricsym.analysis import interval

    # try the path in the window, where the scan sees a second interval (at p = 15 the gap is
    # 1.6e-5 wide, narrower than the scan's spacing: the path alone would miss it, hence p <= 4)
    monkeypatch.setattr(interval, "INTERVAL_MAX_P", 16.0)
    p = [10.2, 10.5]
    tried = an.stopping_sets_over_f0(p)
    full = an.stopping_sets_over_f0(p, method="full")
    for a, b in zip(tried, full, strict=False):
        assert not b.is_interval
        assert a.critical == b.critical and np.array_equal(a.intervals, b.intervals)
    with pytest.raises(ValueError, match="method"):
        an.critical_initial_position(fs.SampledOscillator.from_dimensionless(1.0, 1.0), method="fast")


def test_the_stick_band_is_part_of_the_first_stopping_interval():
    """From rest every start in [0, f0] stays put (Thesis §2.3.2, the stick test), so the reported
    set starts at 0; with v0 != 0 or an explicit x_min the searched range is reported as it is."""
    disk = fs.parameters.disk_model(tau_C=1.48e-3)
    found = an.stopping_set(disk)
    assert found.intervals[0, 0] == 0.0
    inside = np.linspace(0.0, disk.f0, 7)
    assert fs.simulate_batch(disk, inside, n_samples=3).stopped.all()
    assert np.all(fs.simulate_batch(disk, inside, n_samples=3).stop_index == 0)
    explicit = an.stopping_set(disk, x_min=disk.f0)
    assert explicit.intervals[0, 0] == disk.f0
    assert explicit.critical == found.critical
