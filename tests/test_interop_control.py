"""SampledOscillator.to_control(): the frictionless loop as a python-control StateSpace.

Three independent sources agree: the sympy-derived maps (fs.formulas), python-control's own
ZOH discretisation (control.c2d) of the continuous plant closed with the sampled gain, and
the exact simulator run without friction.
"""

import control  # the optional extra fricsym[control], pinned in environment.txt
import numpy as np
import pytest

import fricsym as fs


def _zoh_closed_loop(system):
    """control.c2d of m x'' + b x' + k x = f, closed with f = -k_p x_j - k_d v_j + u (no delay)."""
    plant = control.ss(
        [[0.0, 1.0], [-system.k / system.m, -system.b / system.m]],
        [[0.0], [1.0 / system.m]],
        np.eye(2),
        np.zeros((2, 1)),
    )
    sampled = control.c2d(plant, system.t_s, method="zoh")
    gain = control.ss([], [], [], [[system.k_p, system.k_d]], dt=system.t_s)
    return control.feedback(sampled, gain)


@pytest.mark.parametrize("p", [1e-3, 0.3, 1.0, 3.9, 12.0])
def test_W_is_the_zoh_discretisation_closed_with_the_sampled_gain(p):
    system = fs.SampledOscillator.from_dimensionless(p, 0.01, t_s=0.01)
    W = fs.formulas.W(p, system.t_s)
    closed = _zoh_closed_loop(system)
    np.testing.assert_allclose(closed.A, W, rtol=1e-12, atol=1e-12 * np.abs(W).max())
    loop = system.to_control()
    assert control.isdtime(loop, strict=True) and loop.dt == system.t_s
    np.testing.assert_allclose(loop.A, W, rtol=1e-12, atol=1e-12 * np.abs(W).max())
    np.testing.assert_allclose(loop.B, closed.B, rtol=1e-12, atol=0.0)
    # friction of fixed direction enters as the held force -f_C s: B f_C = w (Eq. 2.35)
    np.testing.assert_allclose(loop.B[:, 0] * system.f_C, fs.formulas.w(system.psi, system.t_s), rtol=1e-12)


@pytest.mark.parametrize("delta, d", [(0.05, 0.0), (0.8, 0.0), (0.0, 0.4), (0.3, 1.1)])
def test_damping_and_pd_match_their_derived_maps_and_c2d(delta, d):
    p, t_s = 0.6, 0.02
    system = fs.SampledOscillator.from_dimensionless(p, 0.01, t_s=t_s, delta=delta, d=d)
    loop = system.to_control()
    closed = _zoh_closed_loop(system)
    np.testing.assert_allclose(loop.A, closed.A, rtol=1e-11, atol=1e-12 * np.abs(closed.A).max())
    if d == 0.0 or delta == 0.0:  # no single derived map for damping and PD together: c2d above checks those
        derived = fs.formulas.W_damped(p, delta, t_s) if d == 0.0 else fs.formulas.pd_map(p, d, t_s)
        np.testing.assert_allclose(loop.A, derived, rtol=1e-11, atol=1e-12 * np.abs(derived).max())


@pytest.mark.parametrize("p", [0.05, 0.5, 2.0])
def test_unit_delay_poles_are_the_roots_of_the_delayed_characteristic_polynomial(p):
    system = fs.SampledOscillator.from_dimensionless(p, 0.01, t_s=0.01, delay=1)
    loop = system.to_control()
    assert loop.nstates == 4 and loop.state_labels == ["x", "v", "x_prev", "v_prev"]
    coefficients = fs.formulas.delayed_characteristic_coefficients(p)  # (1, a2, a1, a0), derived for §3.1
    expected = np.sort_complex(np.append(np.roots(coefficients), 0.0))  # v_prev adds a pole at 0
    np.testing.assert_allclose(np.sort_complex(control.poles(loop)), expected, atol=1e-9)
    assert np.abs(control.poles(loop)).max() > 1.0  # unstable for every p (§3.1)


@pytest.mark.parametrize("delay, k_d", [(0, 0.0), (0, 3.0), (1, 0.0), (1, 3.0)])
def test_the_loop_reproduces_the_frictionless_exact_simulation(delay, k_d):
    system = fs.SampledOscillator(m=0.5, f_C=0.0, k_p=40.0, t_s=0.01, b=0.2, k=5.0, k_d=k_d, delay=delay)
    n, x0, v0 = 200, 0.3, -0.5
    traj = fs.simulate(system, x0, v0, n_samples=n)
    loop = system.to_control()
    z0 = [x0, v0] if delay == 0 else [x0, v0, x0, v0]  # the simulator holds the start as the previous sample
    response = control.forced_response(loop, T=np.arange(n + 1) * system.t_s, U=np.zeros(n + 1), X0=z0)
    scale = max(np.abs(traj.x).max(), 1e-300)
    np.testing.assert_allclose(response.outputs[0], traj.x, rtol=0, atol=1e-11 * scale)
    np.testing.assert_allclose(response.outputs[1], traj.v, rtol=0, atol=1e-11 * np.abs(traj.v).max())


def test_a_held_force_input_is_the_map_with_friction_of_fixed_direction():
    """Between reversals the friction loop is the affine map z -> W z - w s (Eq. 2.34)."""
    system = fs.SampledOscillator.from_dimensionless(0.3, 0.02, t_s=0.01)
    loop = system.to_control()
    z0, s = np.array([1.0, 5.0]), 1.0
    next_z = loop.A @ z0 + loop.B[:, 0] * (-system.f_C * s)
    expected = fs.formulas.W(system.p, system.t_s) @ z0 - fs.formulas.w(system.psi, system.t_s) * s
    np.testing.assert_allclose(next_z, expected, rtol=1e-12)
