"""simulate_batch equals simulate run by run; flags, sentinels, divergence, validation."""

import math

import numpy as np
import pytest
import strategies
from hypothesis import given, settings
from hypothesis import strategies as st

import fricsym as fs
from fricsym.core.period import REC_WIDTH, step_interval
from fricsym.simulation import SampledOscillator, simulate, simulate_batch
from fricsym.simulation.batch import NOT_REACHED, step_period


def _assert_batch_equals_scalar(sys, x0, v0, n_samples, x_prev=None, v_prev=None, rtol=1e-12):
    res = simulate_batch(sys, x0, v0, n_samples=n_samples, x_prev=x_prev, v_prev=v_prev, divergence_factor=1e300)
    x0b, v0b = np.broadcast_arrays(np.asarray(x0, float), np.asarray(v0, float))
    held = (None, None) if x_prev is None else np.broadcast_arrays(np.asarray(x_prev, float), np.asarray(v_prev, float))
    for i in np.ndindex(res.shape):
        kwargs = {} if x_prev is None else dict(x_prev=float(held[0][i]), v_prev=float(held[1][i]))
        traj = simulate(sys, float(x0b[i]), float(v0b[i]), n_samples=n_samples, **kwargs)
        x_scale = max(np.abs(traj.x).max(), sys.f0)
        v_scale = max(np.abs(traj.v).max(), sys.f0 * sys.omega_n)
        assert abs(res.x[i] - traj.x[-1]) <= rtol * x_scale, (i, res.x[i], traj.x[-1])
        assert abs(res.v[i] - traj.v[-1]) <= rtol * v_scale, (i, res.v[i], traj.v[-1])
        assert res.stopped[i] == traj.stopped
        assert res.stop_index[i] == traj.stop_index
    assert not res.diverged.any()


def test_dry_mass_batch_equals_scalar_on_the_thesis_disk():
    disk = SampledOscillator(m=4.31e-5, f_C=1.48e-3, k_p=15.46e-3, t_s=0.01)
    x0 = np.linspace(-1.4, 1.4, 29)
    _assert_batch_equals_scalar(disk, x0, 0.0, 700)


systems = strategies.systems(f0=st.one_of(st.just(0.0), strategies.FRICTION))


@settings(settings.get_profile("moderate"))
@given(sys=systems, seed=st.integers(0, 2**32 - 1))
def test_batch_equals_scalar_for_random_systems(sys, seed):
    rng = np.random.default_rng(seed)
    scale = sys.f0 if sys.f0 > 0 else 1.0
    x0 = scale * rng.uniform(-20.0, 20.0, size=6)
    v0 = scale * sys.omega_n * rng.uniform(-2.0, 2.0, size=6) * (rng.random(6) < 0.6)
    x0[0], v0[0] = sys.f0, 0.0  # on the stick boundary
    if sys.delay == 1:
        x_prev = scale * rng.uniform(-20.0, 20.0, size=6)
        _assert_batch_equals_scalar(sys, x0, v0, 40, x_prev=x_prev, v_prev=np.zeros(6))
    else:
        _assert_batch_equals_scalar(sys, x0, v0, 40)


def test_broadcasting_shapes_and_sentinels():
    sys = SampledOscillator(m=1.0, f_C=0.1, k_p=1.0, t_s=0.1)
    res = simulate_batch(
        sys, np.array([[0.05], [2.0], [50.0]]), np.array([0.0, 0.3]), n_samples=200, divergence_factor=3.0
    )
    assert res.shape == (3, 2) and res.stop_index.dtype.kind == "i"
    # inside the stick band and at rest: stops at sample 0
    assert res.stopped[0, 0] and res.stop_index[0, 0] == 0 and res.x[0, 0] == 0.05
    assert np.all(res.stop_index[~res.stopped] == NOT_REACHED)
    assert np.all(res.diverge_index[~res.diverged] == NOT_REACHED)
    assert np.all(~(res.stopped & res.diverged))
    assert np.array_equal(res.bounded, ~(res.stopped | res.diverged))


def test_divergence_freezes_the_run_at_the_first_sample_past_the_bound():
    sys = SampledOscillator.from_dimensionless(1.0, 0.01, 0.05)  # x_crit ~ 1.7 f0 far below 30 f0
    x0 = np.array([30.0 * sys.f0, 40.0 * sys.f0])
    res = simulate_batch(sys, x0, n_samples=400, divergence_factor=10.0)
    assert res.diverged.all() and not res.stopped.any()
    for i in range(2):
        traj = simulate(sys, x0[i], n_samples=400)
        amplitude = np.maximum(np.abs(traj.x), np.abs(traj.v) / sys.omega_n)
        first = int(np.argmax(amplitude > 10.0 * x0[i]))
        assert res.diverge_index[i] == first > 0
        assert res.x[i] == pytest.approx(traj.x[first], rel=1e-12)
        assert res.divergence_bound[i] == 10.0 * x0[i]


def test_frictionless_zero_state_rests_and_f_c_zero_is_valid():
    sys = SampledOscillator(m=1.0, f_C=0.0, k_p=1.0, t_s=0.1, b=0.1)
    res = simulate_batch(sys, [0.0, 1.0], n_samples=20)
    assert res.stopped[0] and res.stop_index[0] == 0 and not res.stopped[1]


@pytest.mark.parametrize("changes", [dict(), dict(b=0.4, k=7.0), dict(k=400.0), dict(b=30.0, k=2.0)])
def test_the_vectorised_step_is_the_scalar_core_step(changes):
    """numpy's step_period equals the core's step over a period run by run: bit for bit for b = k = 0."""
    sys = SampledOscillator(m=0.7, f_C=0.2, k_p=3.0, t_s=0.05).with_(**changes)
    rng = np.random.default_rng(4)
    x = rng.uniform(-2, 2, 500)
    v = rng.uniform(-3, 3, 500) * (rng.random(500) < 0.7)
    f_u = -sys.k_p * x
    x1, v1 = step_period(x, v, f_u, sys)
    pc = sys.period_constants
    none = np.zeros((0, REC_WIDTH))
    scalar = np.array(
        [
            step_interval(float(a), float(b), float(f), 0.0, pc.t_s, pc.g, pc.gp, pc.big_g, pc.f_C, pc, False, none, 0)[
                :2
            ]
            for a, b, f in zip(x, v, f_u, strict=False)
        ]
    )
    if not changes:
        np.testing.assert_array_equal(x1, scalar[:, 0])
        np.testing.assert_array_equal(v1, scalar[:, 1])
    else:  # numpy's exp/sin/log1p against libm's: ulps
        np.testing.assert_allclose(x1, scalar[:, 0], rtol=1e-13, atol=1e-15)
        np.testing.assert_allclose(v1, scalar[:, 1], rtol=1e-13, atol=1e-14)
    assert np.array_equal(v1 == 0.0, scalar[:, 1] == 0.0)


def test_top_level_names():
    assert fs.simulate_batch is simulate_batch and fs.BatchResult.__name__ == "BatchResult"


@pytest.mark.parametrize(
    "kwargs, name",
    [
        (dict(x0=[1.0, math.nan]), "x0"),
        (dict(v0=[0.0, math.inf]), "v0"),
        (dict(n_samples=-3), "n_samples"),
        (dict(divergence_factor=0.0), "divergence_factor"),
        (dict(divergence_factor=math.nan), "divergence_factor"),
        (dict(x_prev=[1.0, 2.0]), "x_prev"),
        (dict(x0=[1.0, 2.0], v0=[1.0, 2.0, 3.0]), "x0, v0.*broadcast"),
    ],
)
def test_batch_rejects_bad_arguments(kwargs, name):
    args = dict(x0=[1.0, 2.0], n_samples=3)
    args.update(kwargs)
    with pytest.raises(ValueError, match=name):
        simulate_batch(SampledOscillator(1.0, 0.1, 1.0, 0.1), **args)


def test_batch_rejects_non_finite_held_sample():
    sys = SampledOscillator(1.0, 0.1, 1.0, 0.1, delay=1)
    with pytest.raises(ValueError, match="x_prev"):
        simulate_batch(sys, [1.0, 2.0], n_samples=3, x_prev=[0.0, math.inf])


def test_advance_periods_with_the_delay_returns_the_held_sample_of_one_period():
    """After one period the held sample is the start: the numpy engine once wrote it through an alias."""
    sys = fs.SampledOscillator(1.0, 1.0, 1.0, 1.0, delay=1)
    x = np.linspace(1.2, 3.0, 5)
    for engine in ("numpy", "numba") if fs.simulation.batch.numba_available() else ("numpy",):
        out = fs.simulation.batch.advance_periods(
            sys, x, np.zeros(5), 1, x_held=x.copy(), v_held=np.zeros(5), k_p=np.ones(5), k_d=np.zeros(5), engine=engine
        )
        assert np.array_equal(out[2], x) and np.array_equal(out[3], np.zeros(5))


def test_the_numpy_engine_rests_on_a_standing_target_only_at_its_level():
    """PID with a quantiser and the target r = 3.5 Delta (a quantiser level): a run rests for good only
    where q(x) = r, at the samples ``simulate`` finds; the others keep hunting."""
    from fricsym.core.period import quantise

    base = fs.SampledOscillator.from_dimensionless(0.1, 0.01, 0.01, d=0.3)
    quantum = base.f0 / 2
    sys = base.with_(k_i=0.002 * base.m / base.t_s**3, quantum=quantum, f_S=1.5 * base.f_C)
    r = 3.5 * quantum
    x0 = r + np.linspace(-8.0, 8.0, 9) * base.f0
    batch = simulate_batch(sys, x0, n_samples=4000, reference=r, engine="numpy")
    runs = [fs.simulate(sys, float(x), n_samples=4000, reference=r) for x in x0]
    assert [int(s) for s in batch.stop_index] == [run.stop_index for run in runs]
    stopped = np.flatnonzero(batch.stopped)
    assert stopped.size >= 3 and (~batch.stopped).sum() >= 3  # some rest after moving, some hunt on
    assert all(quantise(float(batch.x[i]), quantum) == r for i in stopped)
