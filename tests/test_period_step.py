"""The core period step (fricsym.core.period) function by function, against the tests' oracle.

``tests/mutation.py`` runs this file first on every mutant of the core: each check compares a
core function with an independent quantity (the oracle's stepper, the model's equations, a
closed form), so that a flipped comparison, a changed constant or a dropped branch fails here.
"""

from __future__ import annotations

import math

import numpy as np
import oracle
import pytest

import fricsym as fs
from fricsym.core import period

# (m, f_C, b, k, t_s): parabola, damping only, soft spring, stiff spring (many zeros per period),
# overdamped, critically damped, lightly damped spring
PLANTS = [
    (1.0, 0.05, 0.0, 0.0, 1.0),
    (2.0, 0.1, 0.6, 0.0, 0.5),
    (1.0, 0.02, 0.0, 0.5, 1.0),
    (1.0, 0.01, 0.0, 900.0, 1.0),
    (1.0, 0.03, 80.0, 2.0, 1.0),
    (1.0, 0.04, 2.0, 1.0, 1.0),
    (0.5, 0.02, 0.05, 30.0, 0.2),
]
# measured: 4e-15 relative to the scale of the state; pinned at 25x
AGREEMENT = 1e-13


def _loop(m, f_C, b, k, t_s, f_S=None):
    return oracle.Loop(m=m, f_C=f_C, k_p=1.0, t_s=t_s, f_S=f_S, b=b, k=k)


def _interval(x, v, f, duration, plant, f_stick, record=True):
    m, f_C, b, k, t_s = plant
    pc = period.period_constants(m, f_C, b, k, t_s)
    g, gp, big_g = period.flow_coefficients(pc.alpha, pc.w2, pc.beta2, duration)
    rec = np.zeros((400, period.REC_WIDTH))
    x1, v1, n_rec, ok = period.step_interval(x, v, f, 0.0, duration, g, gp, big_g, f_stick, pc, record, rec, 0)
    return x1, v1, rec[:n_rec], ok


def _starts(rng, plant):
    """(x, v, f) starts: at rest sticking and breaking loose both ways, moving both ways."""
    m, f_C, b, k, t_s = plant
    scale = max(f_C, 1.0)
    starts = [
        (0.3, 0.0, 0.3 * k),
        (0.2, 0.0, 0.2 * k + 0.5 * f_C),
        (0.2, 0.0, 0.2 * k + 3 * f_C),
        (-0.1, 0.0, -0.1 * k - 4 * f_C),
        (0.0, 0.0, 0.0),
    ]
    for _ in range(8):
        x = rng.uniform(-1, 1) * scale
        v = rng.choice([0.0, rng.uniform(-1, 1) * scale / t_s])
        starts.append((x, v, k * x + rng.uniform(-6, 6) * f_C))
    return starts


@pytest.mark.parametrize("plant", PLANTS)
@pytest.mark.parametrize("stiction", [1.0, 1.6])
@pytest.mark.parametrize("fraction", [1.0, 0.37])
def test_step_interval_is_the_oracles_interval(plant, stiction, fraction, rng):
    m, f_C, b, k, t_s = plant
    f_S = stiction * f_C
    loop = _loop(*plant, f_S=f_S)
    duration = fraction * t_s
    for x, v, f in _starts(rng, plant):
        x1, v1, rec, ok = _interval(x, v, f, duration, plant, f_S)
        x_ref, v_ref, zeros = oracle.interval(loop, x, v, f, duration)
        scale = max(abs(x), abs(x_ref), abs(v) * t_s, f_C, 1e-3)
        assert ok
        assert abs(x1 - x_ref) <= AGREEMENT * scale
        assert abs(v1 - v_ref) <= AGREEMENT * scale / t_s * (1 + math.sqrt(k / m) * t_s)
        assert (v1 == 0.0) == (v_ref == 0.0)
        # the records: one piece per motion, an event per velocity zero at the oracle's times
        events = rec[rec[:, 0] != period.REC_PIECE]
        np.testing.assert_allclose(events[:, 1], zeros, rtol=1e-12, atol=1e-12 * t_s)
        assert np.all(events[:, 3] == 0.0)
        for kind, _, x_event, _, _ in events:
            stuck = abs(f - k * x_event) <= f_S * (1 + 1e-9)
            assert (kind == period.REC_EVENT_STUCK) == stuck
        pieces = rec[rec[:, 0] == period.REC_PIECE]
        assert pieces[0, 1] == 0.0 and pieces[0, 2] == x
        assert np.all(np.diff(rec[:, 1]) >= 0.0)
        for _, _t, x_piece, v_piece, c in pieces:
            if v_piece != 0.0 or c != 0.0:  # a moving piece: c = (f - s f_C)/m - k x/m, s the direction
                s = math.copysign(1.0, v_piece) if v_piece != 0.0 else math.copysign(1.0, f - k * x_piece)
                assert c == pytest.approx((f - s * f_C) / m - k * x_piece / m, rel=1e-12, abs=1e-15)
        # without recording the step is the same and writes nothing
        x2, v2, rec2, _ = _interval(x, v, f, duration, plant, f_S, record=False)
        assert (x2, v2) == (x1, v1) and rec2.shape[0] == 0


def test_record_buffer_counts_rows_beyond_its_capacity():
    plant = (1.0, 0.01, 0.0, 900.0, 1.0)
    pc = period.period_constants(*plant[:4], plant[4])
    full = np.zeros((400, period.REC_WIDTH))
    short = np.zeros((3, period.REC_WIDTH))
    _, _, n_full, _ = period.step_interval(1.0, 0.0, 0.0, 0.0, 1.0, pc.g, pc.gp, pc.big_g, 0.01, pc, True, full, 0)
    _, _, n_short, _ = period.step_interval(1.0, 0.0, 0.0, 0.0, 1.0, pc.g, pc.gp, pc.big_g, 0.01, pc, True, short, 0)
    assert n_short == n_full > 3
    np.testing.assert_array_equal(short, full[:3])
    empty = np.zeros((0, period.REC_WIDTH))
    _, _, n_empty, _ = period.step_interval(1.0, 0.0, 0.0, 0.0, 1.0, pc.g, pc.gp, pc.big_g, 0.01, pc, True, empty, 0)
    assert n_empty == 0


def test_a_zero_on_the_period_end_is_placed_on_it():
    """b = k = 0, f_C = 0.5, f = -0.5: from v0 the speed falls at 1 m/s^2 and vanishes at t = v0."""
    plant = (1.0, 0.5, 0.0, 0.0, 1.0)
    # on the end, or within SNAP_RTOL t_s of it: at rest there (a tie |f| = f_C sticks), one event at t_s
    for v0 in (1.0, 1.0 + 1e-13, 1.0 - 1e-13):
        x1, v1, rec, ok = _interval(0.0, v0, -0.5, 1.0, plant, 0.5)
        assert ok and v1 == 0.0 and x1 == pytest.approx(0.5, rel=1e-12)
        assert len(rec) == 2 and rec[-1, 0] == period.REC_EVENT_STUCK and rec[-1, 1] == 1.0
    # a zero 1e-9 t_s after the end is not snapped: the body still moves at the end
    x1, v1, rec, ok = _interval(0.0, 1.0 + 1e-9, -0.5, 1.0, plant, 0.5)
    assert v1 == pytest.approx(1e-9, rel=1e-6) and len(rec) == 1
    # a zero 1e-9 t_s before the end is an event inside the period, then a rest piece
    x1, v1, rec, ok = _interval(0.0, 1.0 - 1e-9, -0.5, 1.0, plant, 0.5)
    assert v1 == 0.0 and len(rec) == 3 and rec[1, 1] == pytest.approx(1.0 - 1e-9, rel=1e-12)
    # breaking away at the end is an event that does not stick
    x1, v1, rec, ok = _interval(0.0, 1.0, -0.5, 1.0, plant, 0.4)
    assert v1 == 0.0 and rec[-1, 0] == period.REC_EVENT


def test_a_step_past_max_pieces_reports_failure(monkeypatch):
    """The piece budget is enforced: with room for 5 pieces a 20-zero period fails."""
    plant = (1.0, 1e-4, 0.0, 900.0, 1.0)
    pc = period.period_constants(*plant)
    rec = np.zeros((0, period.REC_WIDTH))
    *_, ok = period.step_interval(1.0, 0.0, 0.0, 0.0, 1.0, pc.g, pc.gp, pc.big_g, 1e-4, pc, False, rec, 0)
    assert ok
    monkeypatch.setattr(period, "MAX_PIECES", 5)
    x, v, _, ok = period.step_interval(1.0, 0.0, 0.0, 0.0, 1.0, pc.g, pc.gp, pc.big_g, 1e-4, pc, False, rec, 0)
    assert not ok


def test_sign_and_sticks():
    assert [period.sign(s) for s in (2.0, -3.0, 0.0, -0.0, 5e-324, -5e-324)] == [1.0, -1.0, 0.0, 0.0, 1.0, -1.0]
    # |f - k x| against f_C, with the spring term: exact ties stick, a relative 1e-9 beyond does not
    assert period.sticks(1.5, 1.0, 1.0, 0.5) and period.sticks(0.5, 1.0, 1.0, 0.5)
    assert not period.sticks(1.5 + 1e-9, 1.0, 1.0, 0.5) and not period.sticks(0.5 - 1e-9, 1.0, 1.0, 0.5)
    assert period.sticks(-0.5, 0.0, 3.0, 0.5) and not period.sticks(-0.5 - 1e-9, 0.0, 3.0, 0.5)
    assert period.sticks(0.0, 0.0, 0.0, 0.0) and not period.sticks(1e-300, 0.0, 0.0, 0.0)


def test_quantiser_control_law_and_controller_forces():
    assert period.quantise(0.37, 0.0) == 0.37
    assert period.quantise(0.37, 0.1) == pytest.approx(0.35, rel=1e-15)
    assert period.quantise(-0.37, 0.1) == pytest.approx(-0.35, rel=1e-15)
    assert period.quantise(0.0, 0.1) == pytest.approx(0.05, rel=1e-15)
    # control_law(y, v_hat, I_y, k_p, k_d, k_i, r, r', f_hat_C):
    # -k_p (y - r) - k_d (v_hat - r') - k_i I_y + f_hat_C sgn(v_hat)
    assert period.control_law(2.0, 3.0, 5.0, 7.0, 11.0, 13.0, 0.0, 0.0, 0.0) == -7.0 * 2.0 - 11.0 * 3.0 - 13.0 * 5.0
    assert period.control_law(2.0, 3.0, 5.0, 7.0, 11.0, 0.0, 0.0, 0.0, 0.0) == -7.0 * 2.0 - 11.0 * 3.0
    assert period.control_law(2.0, -3.0, 5.0, 7.0, 11.0, 13.0, 0.5, 0.25, 0.125) == pytest.approx(
        -7.0 * 1.5 - 11.0 * (-3.25) - 13.0 * 5.0 - 0.125, rel=1e-15
    )
    sys = fs.SampledOscillator(m=1.0, f_C=0.1, k_p=2.0, t_s=0.01, k_d=0.5, k_i=0.25, quantum=0.1)
    f_old, f_new, integral, v_hat = period.controller_forces(
        0.37, 0.2, -0.12, 0.4, 1.5, 2.0, 0.5, 0.0, 0.01, sys.variant_constants
    )
    y, y_held = 0.35, -0.15
    assert v_hat == 0.2  # the measured velocity
    assert integral == pytest.approx(1.5 + 0.01 * y, rel=1e-15)
    assert f_new == pytest.approx(-2.0 * y - 0.5 * 0.2 - 0.25 * (1.5 + 0.01 * y), rel=1e-14)
    assert f_old == pytest.approx(-2.0 * y_held - 0.5 * 0.4 - 0.25 * 1.5, rel=1e-14)


def test_escaped_bounds_and_nan():
    assert not period.escaped(1.0, 2.0, 1.0, 2.0)  # on the bound: not yet
    assert period.escaped(1.0 + 1e-12, 0.0, 1.0, 2.0) and period.escaped(-1.5, 0.0, 1.0, 2.0)
    assert period.escaped(0.0, 2.0 + 1e-12, 1.0, 2.0) and period.escaped(0.0, -2.5, 1.0, 2.0)
    assert period.escaped(math.nan, 0.0, 1.0, 2.0) and period.escaped(0.0, math.inf, 1.0, 2.0)


def test_splits_period():
    assert period.splits_period(0, 0.3, 1.0)
    assert not period.splits_period(0, 0.0, 1.0) and not period.splits_period(0, 1.0, 1.0)
    assert not period.splits_period(1, 0.3, 1.0)


def test_first_velocity_zero_parabola_and_horizon():
    # b = k = 0: v = v0 + c t vanishes at -v0/c
    assert period.first_velocity_zero(1.0, -4.0, 0.0, 0.0) == 0.25
    assert period.first_velocity_zero(-1.0, 4.0, 0.0, 0.0) == 0.25
    assert period.first_velocity_zero(1.0, 4.0, 0.0, 0.0) == math.inf
    assert period.first_velocity_zero(0.0, 4.0, 0.0, 0.0) == math.inf
    assert period.first_velocity_zero(1.0, 0.0, 0.0, 0.0) == math.inf
    assert period.first_velocity_zero(1.0, -4.0, 0.0, 0.0, horizon=0.25) == 0.25
    assert period.first_velocity_zero(1.0, -4.0, 0.0, 0.0, horizon=0.2) == math.inf
    # underdamped from rest or with q = c - alpha v0 = 0: pi/omega and pi/(2 omega)
    alpha, omega = 0.1, 3.0
    beta2 = -omega * omega
    assert period.first_velocity_zero(0.0, 1.0, alpha, beta2) == pytest.approx(math.pi / omega, rel=1e-15)
    assert period.first_velocity_zero(0.0, 0.0, alpha, beta2) == math.inf
    assert period.first_velocity_zero(1.0, alpha, alpha, beta2) == pytest.approx(0.5 * math.pi / omega, rel=1e-15)
    # v e^{alpha t} = v0 cos(omega t) + q sin(omega t)/omega, both quarters
    for v0, q in [(1.0, 2.0), (1.0, -2.0), (-1.0, 2.0), (-1.0, -2.0)]:
        t = period.first_velocity_zero(v0, q + alpha * v0, alpha, beta2)
        assert 0.0 < t < math.pi / omega
        assert v0 * math.cos(omega * t) + q * math.sin(omega * t) / omega == pytest.approx(0.0, abs=1e-14)
        # no earlier zero: the sign of v is that of v0 just before t
        t_before = 0.999 * t
        assert (v0 * math.cos(omega * t_before) + q * math.sin(omega * t_before) / omega) * v0 > 0.0
    # overdamped: v = A e^{r1 t} + B e^{r2 t}, r1,2 = -alpha +- beta
    for alpha, w2, v0, c in [
        (3.0, 1.0, 1.0, -2.0),
        (3.0, 1.0, 1.0, -50.0),
        (3.0, 1.0, -1.0, 50.0),
        (1.0, 1.0, 1.0, -3.0),
        (5e8, 1.0, 1.0, -1e9 - 1e-6),
        (3.0, 1.0, 1e-3, -1e5),
    ]:
        omega0 = math.sqrt(w2)
        beta2 = (alpha - omega0) * (alpha + omega0)
        t = period.first_velocity_zero(v0, c, alpha, beta2)
        g, gp, _ = period.flow_coefficients(alpha, w2, beta2, t)
        assert 0.0 < t < math.inf
        assert abs(v0 * gp + c * g) <= 1e-12 * (abs(v0) * abs(gp) + abs(c) * abs(g))
    assert period.first_velocity_zero(1.0, 1.0, 3.0, 8.0) == math.inf  # never balances: no zero
    assert period.first_velocity_zero(0.0, -0.1, 3.0, 8.0) == math.inf
    assert period.first_velocity_zero(1.0, -0.1, 3.0, 8.0) < math.inf


def _drive(sys, x0, v0, n, x_prev=None, reference=None):
    """The loop of ``simulate`` written out with the core functions, sample by sample."""
    pc, vc = sys.period_constants, sys.tracking_constants(reference)
    split = period.splits_period(sys.delay, vc.latency, sys.t_s)
    rec = np.zeros((0, period.REC_WIDTH))
    x, v = x0, v0
    x_held = x0 if x_prev is None else x_prev
    v_held = v0
    integral = 0.0
    xs, vs, integrals, forces, rests = [], [], [], [], []
    for j in range(n):
        rests.append(period.rests_for_good(x, v, x_held, v_held, integral, sys.k_p, sys.k_d, sys.delay, sys.k, vc))
        xs.append(x), vs.append(v)
        x, v, x_held, v_held, integral, f_u, _, ok = period.advance_sample(
            x, v, x_held, v_held, integral, sys.k_p, sys.k_d, sys.delay, j * sys.t_s, pc, vc, split, False, rec, 0
        )
        assert ok
        integrals.append(integral), forces.append(f_u)
    return np.array(xs), np.array(vs), np.array(integrals), np.array(forces), rests


VARIANT_SYSTEMS = [
    dict(),
    dict(delay=1),
    dict(f_S=1.5),
    dict(k_i=0.05),
    dict(latency=0.3),
    dict(latency=1.0),
    dict(quantum=0.0137),
    dict(delta=0.3, kappa=0.2, d=0.4),
    dict(kappa=60.0, latency=0.6, f_S=1.3),
    dict(k_i=0.05, delay=1, quantum=0.0113),
    # tracking: a ramp r_j = r_0 + V t_j (the integral of y - r, r_{j-1} in the held force), a
    # standing target with integral action and a quantiser whose level it is (rests at y = r)
    dict(ramp=(0.02, 0.3)),
    dict(ramp=(0.02, 0.3), delay=1, d=0.4),
    dict(ramp=(-0.01, 0.2), latency=0.4, k_i=0.05, d=0.2),
    dict(ramp=(0.01 * 2.5, 0.0), k_i=0.05, quantum=0.01),
    # friction compensation (the force's sgn(v_hat)) and the differenced velocity estimate
    dict(compensation=0.8, d=0.3),
    dict(compensation=1.0, velocity="difference", d=0.3, quantum=0.0137),
    dict(velocity="difference", delay=1, d=0.4),
]


@pytest.mark.parametrize("variant", VARIANT_SYSTEMS, ids=lambda v: ",".join(v) or "plain")
def test_advance_sample_and_rests_for_good_follow_the_oracle(variant):
    import fricsym as fs

    variant = dict(variant)
    t_s = 0.1
    base = fs.SampledOscillator.from_dimensionless(
        0.6,
        0.6 * 0.05,
        t_s=t_s,
        m=2.0,
        delta=variant.pop("delta", 0.0),
        kappa=variant.pop("kappa", 0.0),
        d=variant.pop("d", 0.0),
        delay=variant.pop("delay", 0),
    )
    changes = {}
    if "f_S" in variant:
        changes["f_S"] = variant.pop("f_S") * base.f_C
    if "k_i" in variant:
        changes["k_i"] = variant.pop("k_i") * base.m / t_s**3
    if "latency" in variant:
        changes["latency"] = variant.pop("latency") * t_s
    if "quantum" in variant:
        changes["quantum"] = variant.pop("quantum")
    if "compensation" in variant:
        changes["compensation"] = variant.pop("compensation") * base.f_C
    if "velocity" in variant:
        changes["velocity"] = variant.pop("velocity")
    r_0, rate = variant.pop("ramp", (0.0, 0.0))
    reference = fs.Ramp(r_0, rate)
    assert not variant, variant
    sys = base.with_(**changes) if changes else base
    for x0, v0, x_prev in [(0.7, 0.0, None), (-0.4, 0.9, 0.1), (0.0637, 0.0, 0.05)]:
        if x_prev is not None and not sys.holds_previous_sample:
            x_prev = None
        n = 80
        run = oracle.simulate(sys, x0, v0, n_samples=n, x_prev=x_prev, reference=reference)
        xs, vs, integrals, forces, rests = _drive(sys, x0, v0, n + 1, x_prev, reference)
        k = len(run.x)
        scale = max(np.max(np.abs(run.x)), sys.f0)
        np.testing.assert_allclose(xs[:k], run.x, rtol=0, atol=1e-12 * scale)
        np.testing.assert_allclose(vs[:k], run.v, rtol=0, atol=1e-12 * scale / t_s)
        stop = run.stop_index if run.stop_index is not None else k
        np.testing.assert_allclose(integrals[:stop], run.integral[:stop], rtol=0, atol=1e-12 * scale * n * t_s)
        # the force applied over sample j: f_u,j, or f_u,{j-1} with the unit delay (latency: f_u,j is returned)
        if sys.delay == 1:
            held = x0 if x_prev is None else x_prev  # the controller sees q(x) of the held sample too
            y_held = oracle.quantise(held, sys.quantum)
            f_first = oracle._force(oracle.loop_of(sys), y_held, v0, 0.0, r_0 - rate * t_s, rate)
            expected = np.concatenate([[f_first], run.force[: stop - 1]])
        else:
            expected = run.force[:stop]
        np.testing.assert_allclose(forces[:stop], expected, rtol=0, atol=1e-12 * scale * sys.k_p)
        assert rests[:k].count(True) == (1 if run.stop_index is not None else 0)
        if run.stop_index is not None:
            assert rests[run.stop_index] and not any(rests[: run.stop_index])


def test_rests_for_good_needs_the_held_force_to_stick_as_well():
    import fricsym as fs

    sys = fs.SampledOscillator.from_dimensionless(0.6, 0.03, t_s=0.1, delay=1)
    vc = sys.variant_constants
    f0 = sys.f0
    # at rest inside the band, the held sample far outside: the old force breaks it loose
    assert period.rests_for_good(0.5 * f0, 0.0, 0.5 * f0, 0.0, 0.0, sys.k_p, sys.k_d, 1, 0.0, vc)
    assert not period.rests_for_good(0.5 * f0, 0.0, 3.0 * f0, 0.0, 0.0, sys.k_p, sys.k_d, 1, 0.0, vc)
    assert not period.rests_for_good(0.5 * f0, 1e-9, 0.5 * f0, 0.0, 0.0, sys.k_p, sys.k_d, 1, 0.0, vc)
    assert not period.rests_for_good(3.0 * f0, 0.0, 0.5 * f0, 0.0, 0.0, sys.k_p, sys.k_d, 1, 0.0, vc)
    plain = sys.with_(delay=0)
    assert period.rests_for_good(0.5 * f0, 0.0, 3.0 * f0, 0.0, 0.0, sys.k_p, sys.k_d, 0, 0.0, plain.variant_constants)
    # integral action: a rest needs y = 0, and then the integral's force must stick
    integral_sys = plain.with_(k_i=0.5)
    ivc = integral_sys.variant_constants
    assert period.rests_for_good(0.0, 0.0, 0.0, 0.0, 0.01 * f0 / 0.5 * sys.k_p, sys.k_p, 0.0, 0, 0.0, ivc)
    assert not period.rests_for_good(1e-6 * f0, 0.0, 0.0, 0.0, 0.0, sys.k_p, 0.0, 0, 0.0, ivc)
    assert not period.rests_for_good(0.0, 0.0, 0.0, 0.0, 3.0 * f0 * sys.k_p / 0.5, sys.k_p, 0.0, 0, 0.0, ivc)


def test_rests_for_good_on_a_target_a_ramp_and_with_the_differenced_estimate():
    """A rest with integral action needs y = r (not y = 0) on a standing target r != 0; a ramp never
    rests; the differenced estimate needs the sample to repeat the held one; the held force of the
    unit delay is taken at the reference's rate 0 (a damped loop: -k_d v_held, no k_d r')."""
    sys = fs.SampledOscillator.from_dimensionless(0.6, 0.03, t_s=0.1, d=0.4)
    f0, k_p, k_d = sys.f0, sys.k_p, sys.k_d
    r = 0.4 * f0
    integral = sys.with_(k_i=0.5)
    on_target = integral.tracking_constants(r)
    assert period.rests_for_good(r, 0.0, r, 0.0, 0.0, k_p, k_d, 0, 0.0, on_target)
    assert not period.rests_for_good(r + 1e-9 * f0, 0.0, r, 0.0, 0.0, k_p, k_d, 0, 0.0, on_target)
    # the same rest position under a ramp of 1e-9 m/s: the reference moves on, so does the body
    assert period.rests_for_good(r, 0.0, r, 0.0, 0.0, k_p, k_d, 0, 0.0, sys.tracking_constants(r))
    ramp = sys.tracking_constants(fs.Ramp(r, 1e-9))
    assert not period.rests_for_good(r, 0.0, r, 0.0, 0.0, k_p, k_d, 0, 0.0, ramp)
    # differenced estimate: at rest only when q(x_j) = q(x_{j-1}); the measured one ignores the held sample
    differenced = sys.with_(velocity="difference").variant_constants
    assert period.rests_for_good(0.5 * f0, 0.0, 0.5 * f0, 0.0, 0.0, k_p, k_d, 0, 0.0, differenced)
    assert not period.rests_for_good(0.5 * f0, 0.0, 0.2 * f0, 0.0, 0.0, k_p, k_d, 0, 0.0, differenced)
    assert period.rests_for_good(0.5 * f0, 0.0, 0.2 * f0, 0.0, 0.0, k_p, k_d, 0, 0.0, sys.variant_constants)
    # unit delay, held sample at rest inside the band: its force is -k_p y_held, the rate term 0
    # (k_d x 1 m/s would be 4/3 of f_C, enough to break it loose)
    assert k_d > sys.f_C
    delayed = sys.with_(delay=1).variant_constants
    assert period.rests_for_good(0.5 * f0, 0.0, 0.5 * f0, 0.0, 0.0, k_p, k_d, 1, 0.0, delayed)


def test_controller_forces_and_advance_sample_on_a_ramp():
    """The controller's integral of y - r and its held force at r_{j-1} = r(t_j - t_s), against the
    oracle's force law; the unit delay's held force over a period on a ramp; compensation at 1 N."""
    sys = fs.SampledOscillator(m=1.0, f_C=0.1, k_p=2.0, t_s=0.01, k_d=0.5, k_i=0.25, compensation=0.05)
    loop = oracle.loop_of(sys)
    ramp = fs.Ramp(0.1, 0.5)
    vc = sys.tracking_constants(ramp)
    t, t_s = 0.3, 0.01
    x, v, x_held, v_held, integral = 0.37, 0.2, -0.12, -0.4, 1.5
    f_old, f_new, integral_new, v_hat = period.controller_forces(x, v, x_held, v_held, integral, 2.0, 0.5, t, t_s, vc)
    assert v_hat == 0.2
    assert integral_new == pytest.approx(1.5 + t_s * (x - ramp(t)), rel=1e-15)
    # the oracle's integral is t_s sum (r - y): the package's with the opposite sign
    assert f_new == pytest.approx(oracle._force(loop, x, v, -integral_new, ramp(t), 0.5), rel=1e-14)
    assert f_old == pytest.approx(oracle._force(loop, x_held, v_held, -integral, ramp(t - t_s), 0.5), rel=1e-14)
    # the unit delay applies f_old over the period; without delay f_new
    delayed = sys.with_(delay=1, k_i=0.0)
    rec = np.zeros((0, period.REC_WIDTH))
    pc_d, vc_d = delayed.period_constants, delayed.tracking_constants(ramp)
    *_, f_u, _, ok = period.advance_sample(x, v, x_held, v_held, 0.0, 2.0, 0.5, 1, t, pc_d, vc_d, False, False, rec, 0)
    assert ok and f_u == pytest.approx(oracle._force(oracle.loop_of(delayed), x_held, v_held, 0.0, ramp(t - t_s), 0.5))
    # compensation of exactly 1 N: +1 N sgn(v_hat)
    assert period.control_law(0.0, 2.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0) == 1.0
    assert period.control_law(0.0, -2.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0) == -1.0


def test_a_latency_sample_fails_when_its_first_part_does(monkeypatch):
    """With a latency the period is two intervals: when the first runs out of pieces the sample fails,
    even though the short second part alone would succeed."""
    plant = (1.0, 1e-4, 0.0, 900.0, 1.0)  # a zero every pi/30 s: ~8 in the first 0.9 s, at most 1 after
    sys = fs.SampledOscillator(m=1.0, f_C=1e-4, k_p=1.0, t_s=1.0, k=900.0, latency=0.9)
    assert (sys.m, sys.f_C, sys.b, sys.k, sys.t_s) == plant
    pc, vc = sys.period_constants, sys.variant_constants
    rec = np.zeros((0, period.REC_WIDTH))
    args = (1.0, 0.0, 1.0, 0.0, 0.0, 1.0, 0.0, 0, 0.0, pc, vc, True, False, rec, 0)
    assert period.advance_sample(*args)[-1]
    monkeypatch.setattr(period, "MAX_PIECES", 5)
    assert not period.advance_sample(*args)[-1]
    # the second part alone (0.1 s) fits in 5 pieces
    *_, ok = period.step_interval(0.3, 0.0, 0.0, 0.0, 0.1, vc.g_b, vc.gp_b, vc.big_g_b, 1e-4, pc, False, rec, 0)
    assert ok


@pytest.mark.parametrize("plant", PLANTS)
def test_period_and_variant_constants(plant):
    m, f_C, b, k, t_s = plant
    pc = period.period_constants(m, f_C, b, k, t_s)
    assert (pc.m, pc.f_C, pc.k, pc.t_s) == (m, f_C, k, t_s)
    assert pc.alpha == pytest.approx(b / (2 * m), rel=1e-15) and pc.w2 == pytest.approx(k / m, rel=1e-15)
    assert pc.beta2 == pytest.approx((b / (2 * m)) ** 2 - k / m, rel=1e-12, abs=1e-15)
    # (g, g', G) at t_s from the oracle's matrix exponential: x = x0 + v0 g + c G for x0 = 0
    flow = oracle._flow(m, b, k, t_s)
    assert pc.g == pytest.approx(flow[0, 1], rel=1e-12, abs=1e-14)
    assert pc.gp == pytest.approx(flow[1, 1], rel=1e-12, abs=1e-14)
    assert pc.big_g == pytest.approx(flow[0, 2], rel=1e-12, abs=1e-14)
    vc = period.variant_constants(pc, 1.2 * f_C, 0.3, 0.01, 0.25 * t_s)
    assert (vc.f_S, vc.k_i, vc.quantum, vc.latency) == (1.2 * f_C, 0.3, 0.01, 0.25 * t_s)
    for tau, coefficients in [(0.25 * t_s, vc[4:7]), (0.75 * t_s, vc[7:10])]:
        flow = oracle._flow(m, b, k, tau)
        np.testing.assert_allclose(coefficients, (flow[0, 1], flow[1, 1], flow[0, 2]), rtol=1e-12, atol=1e-14)


@pytest.mark.parametrize("tau", [0.6, 1.0, 3.0])
def test_flow_coefficients_at_exact_critical_damping(tau):
    """alpha = omega_0 (beta = 0) past the series' range: the critical closed form, against expm."""
    alpha, w2 = 2.0, 4.0
    beta2 = (alpha - 2.0) * (alpha + 2.0)
    assert beta2 == 0.0 and alpha * tau > 1.0
    g, gp, big_g = period.flow_coefficients(alpha, w2, beta2, tau)
    flow = oracle._flow(1.0, 2.0 * alpha, w2, tau)
    np.testing.assert_allclose((g, gp, big_g), (flow[0, 1], flow[1, 1], flow[0, 2]), rtol=1e-12)


def test_simulate_diverges_past_the_documented_default_bound():
    """simulate's default bound is 1e3 max(|x0|, |v0|/omega_loop, f0) (``DIVERGENCE_FACTOR``'s documented value)."""
    import fricsym as fs

    sys = fs.SampledOscillator.from_dimensionless(0.6, 0.03, t_s=0.1, m=2.0)  # undamped P loop: grows
    x0 = 0.7
    traj = fs.simulate(sys, x0, n_samples=2000)
    assert traj.diverged
    size = np.maximum(np.abs(traj.x), np.abs(traj.v) / sys.omega_loop)
    bound = 1e3 * max(x0, sys.f0)
    assert size[traj.diverge_index] > bound and np.all(size[: traj.diverge_index] <= bound)


@pytest.mark.parametrize("alpha, w2, tau", [(3e4, 2.0, 1.0), (300.0, 2.0, 1.0), (5.0, 1.0, 0.5)])
def test_integral_of_g_of_a_heavily_overdamped_plant(alpha, w2, tau):
    """G(tau) = [(e^{r1 tau} - 1)/r1 - (e^{r2 tau} - 1)/r2]/(r1 - r2) in 40 digits: no cancellation in 1 - h."""
    mpmath = pytest.importorskip("mpmath")
    with mpmath.workdps(40):
        a, w = mpmath.mpf(alpha), mpmath.mpf(w2)
        beta = mpmath.sqrt(a * a - w)
        r1, r2 = -a + beta, -a - beta
        exact = (mpmath.expm1(r1 * tau) / r1 - mpmath.expm1(r2 * tau) / r2) / (r1 - r2)
    omega0 = math.sqrt(w2)
    *_, big_g = period.flow_coefficients(alpha, w2, (alpha - omega0) * (alpha + omega0), tau)
    assert big_g == pytest.approx(float(exact), rel=1e-14)


def _flow_exact(alpha, w2, tau):
    """(g, g', G) of y'' + 2 alpha y' + w2 y = 0 in 40 digits, from the roots (w2 > 0, alpha^2 != w2)."""
    import mpmath

    with mpmath.workdps(40):
        a, w, t = mpmath.mpf(alpha), mpmath.mpf(w2), mpmath.mpf(tau)
        root = mpmath.sqrt(mpmath.mpc(a * a - w))  # real (overdamped) or imaginary (underdamped)
        r1, r2 = -a + root, -a - root
        g = (mpmath.exp(r1 * t) - mpmath.exp(r2 * t)) / (r1 - r2)
        gp = (r1 * mpmath.exp(r1 * t) - r2 * mpmath.exp(r2 * t)) / (r1 - r2)
        big_g = (mpmath.expm1(r1 * t) / r1 - mpmath.expm1(r2 * t) / r2) / (r1 - r2)
        return float(mpmath.re(g)), float(mpmath.re(gp)), float(mpmath.re(big_g))


#: measured worst error of flow_coefficients over the draws below, in ulps (2^-52) of the natural
#: scales (tau, 1, tau^2): the series 1.58, its edge (alpha tau and w2 tau^2 near 1) 1.00,
#: overdamped 0.84, underdamped 5.75 (sin and cos of omega tau up to 30); pinned just above
FLOW_ULPS = {"series": 1.6, "edge": 1.05, "overdamped": 0.9, "underdamped": 5.8}


@pytest.mark.parametrize("regime", list(FLOW_ULPS))
def test_flow_coefficients_to_a_few_ulps_of_the_natural_scales(regime, rng):
    """The docstring's claim, against the roots' closed forms in 40 digits: the Taylor series where
    alpha tau <= 1 and w2 tau^2 <= 1, the closed forms elsewhere."""
    worst = 0.0
    for _ in range(150):
        tau = 10 ** rng.uniform(-3, 1)
        if regime == "series":
            a_tau, w_tau2 = rng.uniform(0.0, 1.0), rng.uniform(1e-6, 1.0)
        elif regime == "edge":
            a_tau, w_tau2 = rng.uniform(0.8, 1.25), rng.uniform(0.8, 1.25)
        elif regime == "overdamped":
            a_tau = 10 ** rng.uniform(0.0, 2.0)
            w_tau2 = rng.uniform(0.01, 0.98) * a_tau**2
        else:
            w_tau2 = 10 ** rng.uniform(0.0, 3.0)
            a_tau = rng.uniform(0.0, 0.98) * math.sqrt(w_tau2)
        alpha, w2 = a_tau / tau, w_tau2 / tau**2
        omega0 = math.sqrt(w2)
        got = period.flow_coefficients(alpha, w2, (alpha - omega0) * (alpha + omega0), tau)
        exact = _flow_exact(alpha, w2, tau)
        errors = [abs(got[i] - exact[i]) / scale for i, scale in enumerate((tau, 1.0, tau * tau))]
        worst = max(worst, max(errors) / 2.0**-52)
    assert worst <= FLOW_ULPS[regime], worst


def _first_zero_exact(v0, c, alpha, w2):
    """The first tau > 0 with v(tau) = v0 g'(tau) + c g(tau) = 0, by bisection in 40 digits on the
    roots' closed forms (None where v keeps its sign up to 40 time constants)."""
    import mpmath

    with mpmath.workdps(40):
        a, w = mpmath.mpf(alpha), mpmath.mpf(w2)
        root = mpmath.sqrt(mpmath.mpc(a * a - w))
        r1, r2 = -a + root, -a - root

        def v(t):
            e1, e2 = mpmath.exp(r1 * t), mpmath.exp(r2 * t)
            return mpmath.re(v0 * (r1 * e1 - r2 * e2) / (r1 - r2) + c * (e1 - e2) / (r1 - r2))

        # bracket: the first sign change on a grid finer than the oscillation (a quarter period) and the fast
        # decay; without oscillation (at most one zero) the steps grow, to reach the slow decay's time scale
        rate = float(abs(r1.real) + abs(r2.real) + abs(root.imag)) or 1.0
        step = mpmath.mpf(0.25) / rate
        growth = 1.15 if root.imag == 0 else 1.0
        lo, v_lo = mpmath.mpf(0), mpmath.mpf(v0)
        for _ in range(160):
            hi = lo + step
            step *= growth
            v_hi = v(hi)
            if v_hi == 0 or (v_hi > 0) != (v_lo > 0):
                for _ in range(200):
                    mid = (lo + hi) / 2
                    if (v(mid) > 0) == (v_lo > 0):
                        lo = mid
                    else:
                        hi = mid
                return float(hi)
            lo, v_lo = hi, v_hi
        return None


#: measured worst relative error of first_velocity_zero over the draws below, in ulps (2^-52)
FIRST_ZERO_ULPS = {"overdamped": 2.0, "underdamped": 2.5}


@pytest.mark.parametrize("regime", list(FIRST_ZERO_ULPS))
def test_first_velocity_zero_to_a_few_ulps(regime, rng):
    """The docstring's claim: the first velocity zero in closed form, against a bisection in 40 digits
    of the roots' velocity; where there is none, inf (no zero missed)."""
    worst, zeros = 0.0, 0
    for _ in range(120):
        if regime == "overdamped":
            alpha = 10 ** rng.uniform(-2, 2)
            w2 = rng.uniform(0.0, 0.98) * alpha**2
        else:
            w2 = 10 ** rng.uniform(-2, 2)
            alpha = rng.uniform(0.0, 0.98) * math.sqrt(w2)
        omega0 = math.sqrt(w2)
        v0 = rng.choice([-1.0, 1.0]) * 10 ** rng.uniform(-3, 1)
        c = rng.uniform(-3.0, 3.0) * (alpha + omega0 + 1.0)
        got = period.first_velocity_zero(v0, c, alpha, (alpha - omega0) * (alpha + omega0))
        exact = _first_zero_exact(v0, c, alpha, w2)
        if exact is None:
            assert got == math.inf
            continue
        zeros += 1
        worst = max(worst, abs(got / exact - 1) / 2.0**-52)
    assert zeros >= 40 and worst <= FIRST_ZERO_ULPS[regime], (zeros, worst)


def test_first_velocity_zero_past_overflow_and_underflow():
    """The closed form's guarded ends: rho = -v0/(c + r1 v0) overflowing (a zero 369 time constants
    away, in logs) or 2 beta rho underflowing to 0 (then tau = rho); exact values in 40 digits."""
    import mpmath

    # b > 0, k = 0 (r1 = 0): v = v0 e^{-2 alpha t} + c (1 - e^{-2 alpha t})/(2 alpha),
    # zero at log1p(-2 alpha v0/c)/(2 alpha)
    for v0, c in ((1e300, -1e-20), (1.0, -1e-16), (-1e300, 1e-20)):
        with mpmath.workdps(40):
            exact = mpmath.log1p(-2 * mpmath.mpf(v0) / mpmath.mpf(c)) / 2
        assert period.first_velocity_zero(v0, c, 1.0, 1.0) == pytest.approx(float(exact), rel=1e-15)
    # beta = 1e-150 and rho = 1e-200: y = 2 beta rho underflows to 0, and the zero is rho itself
    assert period.first_velocity_zero(1e-200, -1.0, 1.0, 1e-300) == pytest.approx(1e-200, rel=1e-15, abs=0.0)


def test_step_interval_edges_a_mutant_would_move():
    """A one-row record buffer still records; a zero just past the end of a short interval (a
    latency's first part) snaps onto it; a zero exactly 1 s into a 2 s interval continues with the
    coefficients of the remaining second, not of the whole interval."""
    plant = (1.0, 0.5, 0.0, 0.0, 1.0)  # b = k = 0: v falls at |c| and vanishes at t = v0/|c|
    pc = period.period_constants(*plant)
    one_row = np.zeros((1, period.REC_WIDTH))
    _, _, n_rec, _ = period.step_interval(0.0, 1.0, -0.5, 0.0, 1.0, pc.g, pc.gp, pc.big_g, 0.5, pc, True, one_row, 0)
    assert n_rec == 2 and one_row[0, 0] == period.REC_PIECE and one_row[0, 3] == 1.0
    # c = -1: a zero 5e-14 s after the end of a 0.1 s interval (within SNAP_RTOL t_s = 1e-12 s)
    x1, v1, rec, ok = _interval(0.0, 0.1 + 5e-14, -0.5, 0.1, plant, 0.5)
    assert ok and v1 == 0.0 and rec[-1, 0] == period.REC_EVENT_STUCK
    # t_s = 2: the zero at t = 1 exactly (c = -2.5 from v0 = 2.5), then c = -1.5 for the remaining 1 s
    long_plant = (1.0, 0.5, 0.0, 0.0, 2.0)
    x1, v1, rec, ok = _interval(0.0, 2.5, -2.0, 2.0, long_plant, 0.5)
    x_ref, v_ref, zeros = oracle.interval(_loop(*long_plant), 0.0, 2.5, -2.0, 2.0)
    assert zeros[0] == 1.0 and x1 == pytest.approx(x_ref, rel=1e-14) and v1 == pytest.approx(v_ref, rel=1e-14)


def test_variant_constants_defaults_flag_and_the_reference():
    """The variant constants' defaults are the plain loop (no compensation, measured velocity, target 0),
    the differenced estimate is the documented flag 1.0, and r(t) = r_0 + V t (r_0 alone for V = 0);
    a snapped zero without recording writes no row."""
    pc = period.period_constants(1.0, 0.5, 0.0, 0.0, 1.0)
    plain = period.variant_constants(pc, 0.5, 0.0, 0.0, 0.0)
    assert (plain.compensation, plain.difference, plain.r_start, plain.r_velocity) == (0.0, 0.0, 0.0, 0.0)
    assert period.variant_constants(pc, 0.5, 0.0, 0.0, 0.0, difference=True).difference == 1.0
    assert period.reference_at(2.0, 1.0, 0.5) == 2.0 and period.reference_at(2.0, 1.0, 0.0) == 1.0
    assert period.reference_at(2.0, 1.0, 1.0) == 3.0 and period.reference_at(2.0, 1.0, -1.0) == -1.0
    x1, v1, rec, ok = _interval(0.0, 0.1 + 5e-14, -0.5, 0.1, (1.0, 0.5, 0.0, 0.0, 1.0), 0.5, record=False)
    assert ok and v1 == 0.0 and rec.shape[0] == 0


def test_velocity_estimate_and_the_integral_term_at_unit_gain():
    """v_hat = (q(x_j) - q(x_{j-1}))/t_s with the differenced estimate (the measured v otherwise), and the
    integral term -k_i I at k_i = 1 exactly."""
    pc = period.period_constants(1.0, 0.5, 0.0, 0.0, 0.5)
    measured = period.variant_constants(pc, 0.5, 0.0, 0.0, 0.0)
    differenced = period.variant_constants(pc, 0.5, 0.0, 0.0, 0.0, difference=True)
    assert period.velocity_estimate(0.3, 7.0, 0.1, 0.5, measured) == 7.0
    assert period.velocity_estimate(0.3, 7.0, 0.1, 0.5, differenced) == pytest.approx(0.4, rel=1e-15)
    assert period.control_law(0.1, 0.0, 2.0, 1.0, 0.0, 1.0, 0.0, 0.0, 0.0) == pytest.approx(-2.1, rel=1e-15)
