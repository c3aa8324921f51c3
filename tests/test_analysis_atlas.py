"""The stability atlas and the boundary read off a chart at the grid's resolution.

The boundary of a chart is checked against the package's independent bracket search (a
different algorithm on the same evolution: scan, then k-sections to rtol 1e-6): on the
interval part of the (p, x0) plane, p <= 4, the first start that does not stop must be the
first grid point above the searched boundary.
"""

import numpy as np
import pytest

import fricsym as fs
from fricsym.analysis import DIVERGED, STOPPED, UNDECIDED, stability_chart
from fricsym.analysis.atlas import StabilityAtlas, first_unstopped_start, stability_atlas

P = np.array([0.05, 0.3, 1.0, 3.0])
X0 = np.geomspace(1.01, 30.0, 50)


def test_first_unstopped_start_of_known_outcomes():
    x0 = np.array([1.0, 2.0, 3.0, 4.0])
    outcome = np.array(
        [
            [STOPPED, STOPPED, DIVERGED, STOPPED],  # a sliver that stops above: still 3
            [STOPPED, STOPPED, STOPPED, STOPPED],  # every start rests
            [UNDECIDED, STOPPED, STOPPED, DIVERGED],
        ]
    )  # undecided counts as not stopping
    chart = fs.analysis.StabilityChart(np.array([1.0, 2.0, 3.0]), x0, outcome.astype(np.int8))
    np.testing.assert_array_equal(first_unstopped_start(chart), [3.0, np.inf, 1.0])


def test_the_chart_boundary_lies_one_grid_step_above_the_searched_boundary():
    chart = stability_chart(P, X0)
    searched = fs.analysis.critical_initial_position_over_f0(P, rtol=1e-6)
    first = first_unstopped_start(chart)
    index = np.searchsorted(X0, first)
    assert np.all(first >= searched) and np.all(X0[index - 1] < searched)


def test_the_atlas_holds_one_chart_per_delta_and_d_in_order():
    delta, d = np.array([0.0, 0.01]), np.array([0.0, 0.02, 0.05])
    atlas = stability_atlas(P, X0, delta, d)
    assert isinstance(atlas, StabilityAtlas) and atlas.outcome.shape == (2, 3, P.size, X0.size)
    assert atlas.outcome.dtype == np.int8
    for a, dl in enumerate(delta):
        for b, dd in enumerate(d):
            np.testing.assert_array_equal(atlas.outcome[a, b], stability_chart(P, X0, delta=dl, d=dd).outcome)
    boundary = first_unstopped_start(atlas)
    assert boundary.shape == (2, 3, P.size)
    # more damping or derivative gain never lowers the boundary (Ch. 5, §3.1 PD)
    assert np.all(boundary[1] >= boundary[0]) and np.all(boundary[:, 1:] >= boundary[:, :-1])
    assert np.any(boundary[0, 1] > boundary[0, 0])  # and d = 0.02 does raise it somewhere


def test_bad_input_is_named():
    with pytest.raises(ValueError, match="delta_values and d_values must be non-empty 1-D arrays"):
        stability_atlas(P, X0, [], [0.0])
    with pytest.raises(ValueError, match="d_values"):
        stability_atlas(P, X0, [0.0], [-0.1])
    chart = fs.analysis.StabilityChart(P, X0, np.zeros((P.size, X0.size - 1), dtype=np.int8))
    with pytest.raises(ValueError, match="last axis must run over chart.x0_over_f0"):
        first_unstopped_start(chart)
    with pytest.raises(ValueError, match="must increase strictly"):
        first_unstopped_start(fs.analysis.StabilityChart(P, X0[::-1], np.zeros((P.size, X0.size), dtype=np.int8)))
