"""Helpers that moved from the notebooks into the package, checked independently."""

from __future__ import annotations

import math

import numpy as np
import oracle
import pytest

import fricsym as fs
from fricsym.identification import encoder_reading


def test_encoder_reading_is_noise_then_the_mid_riser_rounding():
    x = np.linspace(-0.3, 0.7, 41)
    quantum, noise = 2 * math.pi / 2000, 1e-3
    draws = np.random.default_rng(5).standard_normal(x.shape)
    reading = encoder_reading(x, quantum, noise, np.random.default_rng(5))
    counts = np.floor((x + noise * draws) / quantum)
    np.testing.assert_array_equal(reading, quantum * (counts + 0.5))
    # within half a count of the noisy angle, on the count grid
    assert np.all(np.abs(reading - (x + noise * draws)) <= quantum / 2 * (1 + 1e-12))
    # without noise it is the rounding alone
    rng = np.random.default_rng(1)
    assert np.array_equal(encoder_reading(x, quantum, 0.0, rng), quantum * (np.floor(x / quantum) + 0.5))


@pytest.mark.parametrize(
    "kwargs, error, message",
    [
        (dict(noise=-1e-3), ValueError, "noise"),
        (dict(rng=np.random.RandomState(0)), TypeError, "rng"),
        (dict(quantum=0.0), ValueError, "quantum"),
    ],
)
def test_encoder_reading_bad_input(kwargs, error, message):
    args = dict(x=np.zeros(3), quantum=0.01, noise=1e-3, rng=np.random.default_rng(0)) | kwargs
    with pytest.raises(error, match=message):
        encoder_reading(**args)


def test_highest_gain_for_step_is_where_the_boundary_meets_the_step():
    """At the returned gain the oracle's stop boundary equals the step (to the search's tolerance)."""
    # the thesis' disk (J = 431 g cm^2): every gain of the bracket decides within the default
    # horizon (a much heavier mass puts p near 1e-5, whose runs need ~1e7 samples to decide)
    sys = fs.SampledOscillator(m=431e-7, f_C=1.5e-3, k_p=0.02, t_s=0.01)
    step = 0.5
    k_p = fs.analysis.highest_gain_for_step(sys, step, 4e-3, 8e-2, xtol=1e-7)
    assert 4e-3 < k_p < 8e-2
    boundary = oracle.critical_position(oracle.stops(sys.with_(k_p=k_p)), step, spread=0.05, rtol=1e-5)
    assert boundary == pytest.approx(step, rel=2e-4)
    # a gain 1 % higher cannot take the step any more, 1 % lower it can (x0_crit falls like k_p^(-3/2))
    assert fs.analysis.critical_initial_position(sys.with_(k_p=1.01 * k_p)) < step
    assert fs.analysis.critical_initial_position(sys.with_(k_p=0.99 * k_p)) > step


@pytest.mark.parametrize(
    "args, message",
    [
        ((0.0, 4e-3, 8e-2), "step"),
        ((0.5, 0.0, 8e-2), "k_p_min"),
        ((0.5, 8e-2, 4e-3), "k_p_min must be below"),
    ],
)
def test_highest_gain_for_step_bad_input(args, message):
    sys = fs.SampledOscillator(m=0.02, f_C=1.5e-3, k_p=0.02, t_s=0.01)
    with pytest.raises(ValueError, match=message):
        fs.analysis.highest_gain_for_step(sys, *args)
