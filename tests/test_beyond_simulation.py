"""The loop variants in the one simulator core (notebook 06): stiction f_S >= f_C, integral
action k_i, latency tau, mid-riser quantum Delta.

* every variant against the independent solve_ivp mode machine (``simulate_reference``,
  which writes the controller from the model) on random systems, to 1e-8;
* the numpy and numba engines against ``simulate`` run by run;
* latency = t_s is the unit delay; f_S = f_C, k_i = 0, Delta = 0, tau = 0 is the plain loop
  bit for bit;
* input checks.
"""

from __future__ import annotations

import numpy as np
import pytest

import fricsym as fs
from fricsym.simulation.reference import simulate_reference

ENGINES = [
    "numpy",
    pytest.param(
        "numba", marks=pytest.mark.skipif(not fs.simulation.batch.numba_available(), reason="numba not installed")
    ),
]


def random_system(variant, rng):
    """A random system (t_s = 0.01 s, m = 1) with the given variant switched on."""
    p = rng.uniform(0.05, 1.5)
    kwargs = dict(
        delta=rng.uniform(0.0, 0.4) if rng.uniform() < 0.5 else 0.0,
        kappa=rng.uniform(0.0, 0.3) if rng.uniform() < 0.3 else 0.0,
    )
    if variant in ("integral", "all"):
        kwargs["d"] = rng.uniform(p / 2 + 0.05, 1.5)  # a stable PID region needs p/2 < d < 2
    sys = fs.SampledOscillator.from_dimensionless(p, 0.03 * p, t_s=0.01, **kwargs)
    changes = {}
    if variant in ("stiction", "all"):
        changes["f_S"] = sys.f_C * rng.uniform(1.05, 2.0)
    if variant in ("integral", "all"):
        d = sys.d  # inside the PID region of notebook 06: p_i < 2p(2d - p)/(p + 4 - 2d)
        changes["k_i"] = sys.m / sys.t_s**3 * rng.uniform(0.05, 0.5) * 2 * p * (2 * d - p) / (p + 4 - 2 * d)
    if variant in ("latency", "all"):
        changes["latency"] = sys.t_s * rng.uniform(0.05, 0.95)
    if variant in ("quantum", "all"):
        changes["quantum"] = sys.f0 * rng.uniform(0.1, 0.7)
    return sys.with_(**changes)


VARIANTS = ["stiction", "integral", "latency", "quantum", "all"]


@pytest.mark.parametrize("variant", VARIANTS)
def test_simulate_matches_the_independent_reference(variant, rng):
    worst = 0.0
    for _ in range(4):
        sys = random_system(variant, rng)
        x0 = sys.f0 * rng.uniform(1.5, 4.0)
        exact = fs.simulate(sys, x0, n_samples=400)
        ref = simulate_reference(sys, x0, n_samples=400)
        scale = np.nanmax(np.abs(exact.x))
        worst = max(
            worst,
            np.nanmax(np.abs(exact.x - ref.x)) / scale,
            np.nanmax(np.abs(exact.v - ref.v)) / (scale * sys.omega_loop),
            np.nanmax(np.abs(exact.integral - ref.integral)) / (scale * sys.t_s * 401),
        )
        assert exact.stop_index == ref.stop_index
    assert worst < 1e-8, worst


@pytest.mark.parametrize("engine", ENGINES)
@pytest.mark.parametrize("variant", VARIANTS)
def test_engines_match_simulate(variant, engine, rng):
    for _ in range(3):
        sys = random_system(variant, rng)
        x0 = sys.f0 * rng.uniform(1.2, 5.0, 24)
        batch = fs.simulate_batch(sys, x0, n_samples=300, engine=engine)
        for i in range(x0.size):
            run = fs.simulate(sys, float(x0[i]), n_samples=300)
            assert batch.stop_index[i] == run.stop_index and batch.diverge_index[i] == run.diverge_index
            last = min(run.stop_index, run.diverge_index, 300)
            scale = max(abs(run.x[last]), sys.f0)
            assert abs(batch.x[i] - run.x[last]) <= 1e-12 * scale
            assert abs(batch.v[i] - run.v[last]) <= 1e-12 * scale * sys.omega_loop
            assert abs(batch.integral[i] - run.integral[last]) <= 1e-12 * max(abs(run.integral[last]), scale * sys.t_s)


@pytest.mark.parametrize("variant", ["plain", "stiction", "integral", "quantum"])
def test_latency_of_a_whole_period_is_the_unit_delay(variant, rng):
    for _ in range(3):
        base = random_system(variant, rng) if variant != "plain" else random_system("stiction", rng).with_(f_S=None)
        base = base.with_(latency=0.0)
        x0, x_prev = base.f0 * rng.uniform(1.2, 3.0), base.f0 * rng.uniform(-3.0, 3.0)
        delayed = fs.simulate(base.with_(delay=1), x0, n_samples=200, x_prev=x_prev)
        late = fs.simulate(base.with_(latency=base.t_s), x0, n_samples=200, x_prev=x_prev)
        np.testing.assert_array_equal(late.x, delayed.x)
        np.testing.assert_array_equal(late.v, delayed.v)
        np.testing.assert_array_equal(late.integral, delayed.integral)
        assert late.stop_index == delayed.stop_index and late.diverge_index == delayed.diverge_index
        # f_u,j of the latency acts from t_j + t_s = t_{j+1}: the delayed loop's f_u,{j+1}
        n = min(delayed.stop_index, 200) - 1
        np.testing.assert_array_equal(late.control_force[:n], delayed.control_force[1 : n + 1])
        for engine in ("numpy",) + (("numba",) if fs.simulation.batch.numba_available() else ()):
            a = fs.simulate_batch(base.with_(delay=1), x0, n_samples=200, x_prev=x_prev, engine=engine)
            b = fs.simulate_batch(base.with_(latency=base.t_s), x0, n_samples=200, x_prev=x_prev, engine=engine)
            assert a.x == b.x and a.v == b.v and a.stop_index == b.stop_index


def test_neutral_variants_are_the_plain_period_step_bit_for_bit(rng):
    """simulate (through the step with its variants) equals the thesis' loop written out: the held force
    -k_p x_{j-d} - k_d v_{j-d} and one ``step_interval`` over the period with the stick level f_C."""
    from fricsym.core import period

    for i in range(12):
        sys = random_system("stiction", rng).with_(f_S=None, delay=i % 2)
        assert not sys.has_variants
        x0 = sys.f0 * rng.uniform(1.2, 5.0)
        run = fs.simulate(sys, x0, n_samples=200)
        pc = period.period_constants(sys.m, sys.f_C, sys.b, sys.k, sys.t_s)
        x, v, xh, vh = x0, 0.0, x0, 0.0
        no_rec = np.zeros((0, period.REC_WIDTH))
        for j in range(min(run.stop_index, 200)):
            f_u = -sys.k_p * xh - sys.k_d * vh if sys.delay else -sys.k_p * x - sys.k_d * v
            if sys.delay:
                xh, vh = x, v
            x, v, _, _ = period.step_interval(
                x, v, f_u, 0.0, pc.t_s, pc.g, pc.gp, pc.big_g, pc.f_C, pc, False, no_rec, 0
            )
            assert x == run.x[j + 1] and v == run.v[j + 1] and f_u == run.control_force[j]


def test_stopped_with_integral_action_needs_a_zero_sample():
    """k_i > 0: a body stuck off zero is broken loose by the integral (stiction: it hunts);
    with a quantiser it never rests for good."""
    sys = fs.SampledOscillator.from_dimensionless(0.5, 0.02, t_s=0.01, d=0.6)
    pid = sys.with_(k_i=0.05 * sys.m / sys.t_s**3, f_S=1.5 * sys.f_C)
    run = fs.simulate(pid, 0.1, n_samples=3000)
    assert not run.stopped
    stuck = (run.v[:-1] == 0.0) & (run.v[1:] == 0.0)
    assert stuck.sum() > 100 and not stuck[-500:].all()  # stuck phases, and the integral breaks them
    assert np.all(np.diff(run.integral)[stuck] != 0.0)  # the integral winds up while stuck
    assert len(run.reversal_times) > 30
    # a quantised PID loop: never at rest for good either
    assert not fs.simulate(pid.with_(quantum=0.002), 0.1, n_samples=3000).stopped
    # from rest exactly at zero with zero integral it stays
    assert fs.simulate(pid, 0.0, n_samples=10).stop_index == 0


def test_stiction_widens_the_rest_band():
    sys = fs.SampledOscillator.from_dimensionless(0.5, 0.02, t_s=0.01)
    sticky = sys.with_(f_S=1.5 * sys.f_C)
    # at rest inside f_S/k_p but outside f_C/k_p: stuck for good only with stiction
    x0 = 1.2 * sys.f0
    assert fs.simulate(sticky, x0, n_samples=5).stop_index == 0
    assert fs.simulate(sys, x0, n_samples=5).stop_index != 0


def test_quantised_rest_positions_lie_in_the_derived_rest_set():
    sys = fs.SampledOscillator.from_dimensionless(0.5, 0.02, t_s=0.01).with_(quantum=0.013)
    half_width = float(fs.formulas.quantised_rest_half_width(sys.f_S, sys.k_p, sys.quantum))
    batch = fs.simulate_batch(sys, np.linspace(0.05, 0.12, 200), n_samples=2000, engine="numpy")
    assert batch.stopped.all()
    assert np.all((batch.x >= -half_width) & (batch.x < half_width))


@pytest.mark.parametrize(
    "kwargs, message",
    [
        (dict(f_S=0.05), "f_S"),
        (dict(latency=0.02), "latency"),
        (dict(latency=0.005, delay=1), "latency"),
        (dict(quantum=-1e-3), "quantum"),
        (dict(k_i=-1.0), "k_i"),
    ],
)
def test_bad_variant_parameters(kwargs, message):
    with pytest.raises(ValueError, match=message):
        fs.SampledOscillator(1.0, 0.1, 1.0, 0.01, **kwargs)


def test_x_prev_needs_a_held_sample():
    sys = fs.SampledOscillator(1.0, 0.1, 1.0, 0.01)
    with pytest.raises(ValueError, match="x_prev"):
        fs.simulate(sys, 0.1, n_samples=3, x_prev=0.2)
    fs.simulate(sys.with_(latency=0.004), 0.1, n_samples=3, x_prev=0.2)


def test_with_keeps_a_coulomb_system_coulomb():
    sys = fs.SampledOscillator(1.0, 0.1, 1.0, 0.01)
    assert sys.with_(f_C=0.3).f_S == 0.3
    sticky = sys.with_(f_S=0.2)
    assert sticky.with_(f_C=0.15).f_S == 0.2
    with pytest.raises(ValueError, match="f_S"):
        sticky.with_(f_C=0.3)


def test_stop_boundary_for_the_variants():
    """The scan/k-section boundary equals the exact search for the plain loop, and for a latency
    the peak map with the latency map's dominant eigenvalue (disk of Table 2.3, p = 0.036)."""
    disk = fs.parameters.disk_model(tau_C=1.48e-3)
    plain = fs.analysis.stop_boundary(disk, 0.2, 2.0, n_samples=4000)
    assert plain == pytest.approx(fs.analysis.critical_initial_position(disk), rel=2e-6)
    late = disk.with_(latency=0.2 * disk.t_s)
    boundary = fs.analysis.stop_boundary(late, 0.2, 2.0, n_samples=4000)
    assert boundary == pytest.approx(
        float(fs.formulas.critical_initial_position_latency(disk.p, disk.psi, 0.2)), rel=1e-5
    )  # measured 5.4e-6
    with pytest.raises(ValueError, match="plain loop"):
        fs.analysis.critical_initial_position(late)
