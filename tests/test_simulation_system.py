"""SampledOscillator: validation, dimensionless groups, copies and repr."""

import dataclasses
import math

import numpy as np
import pytest

import fricsym as fs
from fricsym.simulation import SampledOscillator


def test_dimensionless_groups_match_their_definitions():
    sys = SampledOscillator(m=2.0, f_C=0.3, k_p=5.0, t_s=0.1, b=0.4, k=7.0, k_d=0.6, delay=1)
    assert sys.p == pytest.approx(5.0 * 0.01 / 2.0, rel=1e-15)
    assert sys.psi == pytest.approx(0.3 * 0.01 / 2.0, rel=1e-15)
    assert sys.f0 == pytest.approx(0.3 / 5.0, rel=1e-15)
    assert sys.psi / sys.p == pytest.approx(sys.f0, rel=1e-14)
    assert sys.delta == pytest.approx(0.4 * 0.1 / 2.0, rel=1e-15)
    assert sys.kappa == pytest.approx(7.0 * 0.01 / 2.0, rel=1e-15)
    assert sys.d == pytest.approx(0.6 * 0.1 / 2.0, rel=1e-15)
    assert sys.omega_n == pytest.approx(math.sqrt(2.5), rel=1e-15)
    assert sys.omega_n * sys.t_s == pytest.approx(math.sqrt(sys.p), rel=1e-14)
    assert sys.has_linear_terms


def test_from_dimensionless_round_trips():
    sys = SampledOscillator.from_dimensionless(0.7, 0.02, 0.005, m=3.0, delta=0.1, kappa=2.0, d=0.4, delay=1)
    for name, value in dict(p=0.7, psi=0.02, delta=0.1, kappa=2.0, d=0.4).items():
        assert getattr(sys, name) == pytest.approx(value, rel=1e-14)
    assert sys.delay == 1 and sys.m == 3.0 and sys.t_s == 0.005


def test_top_level_forwarding_and_immutability():
    assert fs.SampledOscillator is SampledOscillator
    sys = SampledOscillator(1.0, 0.1, 1.0, 0.1)
    with pytest.raises(dataclasses.FrozenInstanceError):
        sys.m = 2.0
    assert hash(sys) == hash(SampledOscillator(1.0, 0.1, 1.0, 0.1))
    assert sys == SampledOscillator(1.0, 0.1, 1.0, 0.1)


def test_with_returns_a_validated_copy():
    sys = SampledOscillator(1.0, 0.1, 1.0, 0.1)
    delayed = sys.with_(delay=1, b=0.2)
    assert (delayed.delay, delayed.b, sys.delay, sys.b) == (1, 0.2, 0, 0.0)
    with pytest.raises(ValueError, match="k_p"):
        sys.with_(k_p=-1.0)
    with pytest.raises(ValueError, match="unknown"):
        sys.with_(gain=1.0)


def test_repr_is_readable():
    text = repr(SampledOscillator(4.31e-5, 1.48e-3, 15.46e-3, 0.01, b=0.5))
    assert text.startswith("SampledOscillator(m=4.31e-05, f_C=0.00148, k_p=0.01546, t_s=0.01, b=0.5")
    assert "p=0.03587" in text and "f0=0.09573" in text and "delay=0" in text


@pytest.mark.parametrize(
    "kwargs, name",
    [
        (dict(m=0.0), "m"),
        (dict(m=-1.0), "m"),
        (dict(m=math.nan), "m"),
        (dict(f_C=-0.1), "f_C"),
        (dict(f_C=math.inf), "f_C"),
        (dict(k_p=0.0), "k_p"),
        (dict(k_p=-2.0), "k_p"),
        (dict(t_s=0.0), "t_s"),
        (dict(t_s=-0.01), "t_s"),
        (dict(b=-1e-9), "b"),
        (dict(k=-1.0), "k"),
        (dict(k_d=-0.5), "k_d"),
        (dict(delay=2), "delay"),
        (dict(delay=-1), "delay"),
        (dict(delay=0.5), "delay"),
        (dict(m=np.array([1.0, 2.0])), "m"),
    ],
)
def test_bad_parameters_raise_value_error_naming_them(kwargs, name):
    base = dict(m=1.0, f_C=0.1, k_p=1.0, t_s=0.1)
    base.update(kwargs)
    with pytest.raises(ValueError, match=name):
        SampledOscillator(**base)


@pytest.mark.parametrize(
    "kwargs, name",
    [
        (dict(f_C="a"), "f_C"),
        (dict(m="1"), "m"),
        (dict(k_p=b"2"), "k_p"),
        (dict(t_s=None), "t_s"),
        (dict(b=object()), "b"),
        (dict(delay="1"), "delay"),
        (dict(delay=True), "delay"),
        (dict(k_d=1 + 1j), "k_d"),
    ],
)
def test_strings_and_objects_are_not_numbers(kwargs, name):
    base = dict(m=1.0, f_C=0.1, k_p=1.0, t_s=0.1)
    base.update(kwargs)
    with pytest.raises(TypeError, match=name):
        SampledOscillator(**base)


def test_optional_parameters_are_keyword_only():
    with pytest.raises(TypeError):
        SampledOscillator(1.0, 0.1, 1.0, 0.1, 0.2)  # would silently have set b
    assert SampledOscillator(1.0, 0.1, 1.0, 0.1, b=0.2).b == 0.2


def test_zero_friction_and_zero_damping_are_valid():
    sys = SampledOscillator(1.0, 0.0, 1.0, 0.1, b=0.0, k=0.0, k_d=0.0, delay=1.0)
    assert sys.f0 == 0.0 and sys.delay == 1 and isinstance(sys.delay, int)
    assert not sys.has_linear_terms


def test_the_system_computes_its_core_constants_once():
    """``period_constants``/``variant_constants`` are the core's tuples of the system's fields, cached."""
    from fricsym.core.period import period_constants, variant_constants

    sys = SampledOscillator(2.0, 0.3, 5.0, 0.1, f_S=0.4, b=0.4, k=7.0, k_i=0.5, latency=0.03, quantum=1e-3)
    pc = period_constants(2.0, 0.3, 0.4, 7.0, 0.1)
    assert sys.period_constants == pc and sys.period_constants is sys.period_constants
    assert sys.variant_constants == variant_constants(pc, 0.4, 0.5, 1e-3, 0.03)
    changed = sys.with_(b=0.0)
    assert changed.period_constants == period_constants(2.0, 0.3, 0.0, 7.0, 0.1) != pc
    assert hash(changed) == hash(
        SampledOscillator(2.0, 0.3, 5.0, 0.1, f_S=0.4, k=7.0, k_i=0.5, latency=0.03, quantum=1e-3)
    )


@pytest.mark.parametrize("not_a_system", [None, 1.0, "disk", (1.0, 0.1, 1.0, 0.1)])
def test_check_system_is_the_one_type_check(not_a_system):
    """Every entry point taking a system raises the same TypeError naming ``sys``."""
    from fricsym.simulation.system import check_system

    disk = fs.parameters.disk_model(1.48e-3)
    assert check_system(disk) is disk
    calls = [
        lambda: check_system(not_a_system),
        lambda: fs.simulate(not_a_system, 1.0, n_samples=3),
        lambda: fs.simulate_batch(not_a_system, [1.0], n_samples=3),
        lambda: fs.design.loop_eigenvalues(not_a_system),
        lambda: fs.analysis.escape_radius(not_a_system),
    ]
    for call in calls:
        with pytest.raises(TypeError, match="sys must be a SampledOscillator"):
            call()


@pytest.mark.parametrize(
    "kwargs",
    [
        dict(),
        dict(b=0.3),
        dict(k=40.0),
        dict(k_d=0.2),
        dict(delay=1),
        dict(b=0.2, k=3.0, k_d=0.1, delay=1),
        dict(b=30.0, k=5.0),
    ],
)
def test_the_two_loop_matrices_agree(kwargs):
    """The closed-form loop matrix (escape region, python-control) equals the one stepped by the core
    (loop eigenvalues), in the stepped form's state scaling z = (x, t_s v, ...), to rounding."""
    from fricsym.core.loop import loop_matrices, stepped_loop_matrix

    sys = SampledOscillator(1.0, 0.1, 30.0, 0.05, **kwargs)
    closed = loop_matrices(sys, sys.delay, np.array([sys.k_p]), np.array([sys.k_d]))[0][0]
    scale = np.tile([1.0, sys.t_s], closed.shape[0] // 2)  # z_stepped = S z, M_stepped = S M S^-1
    stepped = stepped_loop_matrix(sys)
    np.testing.assert_allclose(stepped, scale[:, None] * closed / scale[None, :], rtol=1e-12, atol=1e-14)
    assert not np.array_equal(stepped, np.zeros_like(stepped))
