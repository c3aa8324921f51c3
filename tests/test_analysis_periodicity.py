"""The period in samples of a settled motion, on signals whose period is known."""

import numpy as np
import pytest

from fricsym.analysis.periodicity import period_in_samples


def _periodic(pattern, n):
    return np.resize(np.asarray(pattern, dtype=float), n)


def test_finds_the_smallest_period_of_a_known_signal():
    x = _periodic([0.1, 0.4, -0.3, 0.2, -0.5, 0.0, 0.3], 2000)
    v = _periodic([1.0, -2.0, 0.5, 0.0, 1.5, -1.0, 2.0], 2000)
    assert period_in_samples(x, v, atol_x=1e-12, atol_v=1e-12) == 7
    # a pattern that repeats itself inside: period 3, not 6
    x3 = _periodic([1.0, 2.0, 3.0, 1.0, 2.0, 3.0], 600)
    assert period_in_samples(x3, np.zeros(600), atol_x=0.0, atol_v=0.0) == 3
    assert period_in_samples(np.full(50, 2.0), np.zeros(50), atol_x=0.0, atol_v=0.0) == 1


def test_tolerances_decide_what_counts_as_the_same_state():
    rng = np.random.default_rng(28)
    x = _periodic([0.0, 1.0, -1.0, 0.5], 1000)
    noise = rng.uniform(-1, 1, x.size)
    v = np.zeros_like(x)
    assert period_in_samples(x + 1e-10 * noise, v, atol_x=1e-9, atol_v=0.0) == 4
    assert period_in_samples(x + 1e-6 * noise, v, atol_x=1e-9, atol_v=0.0) is None
    # the velocity counts too: x periodic with 4, v with 8
    v8 = _periodic([0, 1, 0, 1, 0, 1, 0, 2], 1000)
    assert period_in_samples(x, v8, atol_x=0.0, atol_v=0.5) == 8
    assert period_in_samples(x, v8, atol_x=0.0, atol_v=1.0) == 4


def test_no_period_up_to_max_period():
    x = _periodic(np.arange(12.0), 100)
    assert period_in_samples(x, np.zeros(100), atol_x=0.0, atol_v=0.0, max_period=11) is None
    assert period_in_samples(x, np.zeros(100), atol_x=0.0, atol_v=0.0, max_period=12) == 12
    assert period_in_samples(np.arange(100.0), np.zeros(100), atol_x=1e-9, atol_v=0.0) is None


def test_rejects_bad_input():
    with pytest.raises(ValueError, match="x and v must be 1-D arrays of one length"):
        period_in_samples(np.zeros(5), np.zeros(4), atol_x=0.0, atol_v=0.0)
    with pytest.raises(ValueError, match="atol_x"):
        period_in_samples(np.zeros(5), np.zeros(5), atol_x=-1.0, atol_v=0.0)
    with pytest.raises(ValueError, match=r"max_period must be an integer in \[1, 4\]"):
        period_in_samples(np.zeros(5), np.zeros(5), atol_x=0.0, atol_v=0.0, max_period=5)
