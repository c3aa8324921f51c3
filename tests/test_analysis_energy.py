"""The energy balance per sampling period (§3.2) and the path lengths it rests on.

The path of each period is checked against two independent measures: the total variation
of the exact dense motion, and the energy theorem applied to the samples of the tests'
oracle (path_j = ((k_p/2) Δx_j² - ΔE_j)/f_C, from a stepper that shares no code with the
package). The count of periods with a velocity zero inside comes from the oracle's zeros.
"""

import numpy as np
import oracle
import pytest

import fricsym as fs
from fricsym.analysis.energy import energy_balance, path_per_period

P = 0.3
SYSTEM = fs.SampledOscillator.from_dimensionless(P, P)  # m = t_s = 1, f0 = 1
X0 = 4.5  # below the boundary (4.90 f0 at p = 0.3): six velocity zeros before it rests, at sample 36
N = 120


@pytest.fixture(scope="module")
def run():
    return fs.simulate(SYSTEM, X0, n_samples=N)


def test_a_reversal_inside_a_period_adds_the_way_back():
    # 0 -> 2 (turn) -> 1 in period 0, then 1 -> 0 in period 1; a zero on a sample changes nothing
    path = path_per_period([0.0, 1.0, 2.0], [0.0, 1.0, 0.0], [0.5, 1.0], [2.0, 1.0])
    np.testing.assert_array_equal(path, [3.0, 1.0])
    # no zeros: the path is |dx|
    np.testing.assert_array_equal(path_per_period([0.0, 1.0, 2.0], [0.0, -1.0, 1.5], [], []), [1.0, 2.5])


def test_path_is_the_total_variation_of_the_dense_motion(run):
    path = path_per_period(run.t, run.x, run.reversal_times, run.reversal_positions)
    for j in range(30):  # the periods of the decay, with the reversals among them
        t = np.linspace(run.t[j], run.t[j + 1], 20_001)
        dense_path = np.abs(np.diff(run.dense(t)[0])).sum()
        # a fine grid misses O(v'' h^2) at each turning point: 1e-8 f0 here
        assert path[j] == pytest.approx(dense_path, abs=1e-8)
    assert np.all(path >= np.abs(np.diff(run.x)) - 1e-15)


def test_path_and_reversal_periods_agree_with_the_oracle_energy_theorem(run):
    reference = oracle.simulate(SYSTEM, X0, n_samples=N)
    n = reference.stop_index  # the oracle's arrays end at the stop
    assert n is not None and n == run.stop_index
    x, v = reference.x, reference.v
    energy = SYSTEM.m * v**2 / 2 + SYSTEM.k_p * x**2 / 2
    oracle_path = (SYSTEM.k_p / 2 * np.diff(x) ** 2 - np.diff(energy)) / SYSTEM.f_C
    balance = energy_balance(run)
    np.testing.assert_allclose(balance.dissipated[:n] / SYSTEM.f_C, oracle_path, rtol=0, atol=1e-9)
    inside = {int(np.floor(t / SYSTEM.t_s)) for t in reference.zero_times if t / SYSTEM.t_s % 1.0 != 0.0}
    assert balance.reversal_periods == len(inside) > 3


def test_the_balance_closes_to_round_off_and_fails_without_the_way_back(run):
    balance = energy_balance(run)
    assert balance.relative_error < 1e-13
    assert balance.energy.shape == (N + 1,) and balance.injected.shape == balance.dissipated.shape == (N,)
    # friction counted on |dx| only (ignoring the turn inside a period) leaves a visible residual
    wrong = balance._replace(dissipated=SYSTEM.f_C * np.abs(np.diff(run.x)))
    assert wrong.relative_error > 1e-3


def test_the_balance_needs_the_plain_p_loop():
    for changed in ({"k_d": 0.1}, {"delay": 1}, {"b": 0.01}, {"quantum": 0.01}):
        with pytest.raises(ValueError, match=f"run.system must be the P loop.*{next(iter(changed))} ="):
            energy_balance(fs.simulate(SYSTEM.with_(**changed), 2.0, n_samples=5))
    with pytest.raises(TypeError, match="sys must be a SampledOscillator"):
        energy_balance(type("Fake", (), {"system": "disk"})())


def test_path_per_period_rejects_bad_arrays():
    with pytest.raises(ValueError, match="t and x must be 1-D arrays of one length >= 2"):
        path_per_period([0.0], [0.0], [], [])
    with pytest.raises(ValueError, match="reversal_times and reversal_positions"):
        path_per_period([0.0, 1.0], [0.0, 1.0], [0.5], [])
    with pytest.raises(ValueError, match="t must increase strictly.*index 1"):
        path_per_period([0.0, 1.0, 1.0], [0.0, 1.0, 2.0], [], [])
