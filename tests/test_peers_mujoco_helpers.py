"""MuJoCo helpers appended to fricsym.peers.mujoco: the one-period map and the friction zone."""

import numpy as np
import pytest

mujoco = pytest.importorskip("mujoco")

import fricsym as fs  # noqa: E402
from fricsym.peers import mujoco as pm  # noqa: E402

DISK = fs.parameters.disk_model(tau_C=1.48e-3, delay=0)


def test_rk4_one_period_matrix_is_w_and_euler_is_not():
    frictionless = DISK.with_(f_C=0.0)
    p, t_s = DISK.p, DISK.t_s
    W = np.array([[1 - p / 2, t_s], [-p / t_s, 1.0]])  # Eq. (2.35), written out
    rk4 = pm.one_period_matrix(frictionless, pm.MujocoSettings(5, joint="hinge", integrator="RK4"))
    np.testing.assert_allclose(rk4, W, rtol=1e-12)
    euler = pm.one_period_matrix(frictionless, pm.MujocoSettings(5, joint="hinge"))
    assert max(abs(np.linalg.eigvals(euler))) < max(abs(np.linalg.eigvals(W)))


def test_one_period_matrix_refuses_friction_and_delay():
    with pytest.raises(ValueError, match="f_C = 0 and delay = 0"):
        pm.one_period_matrix(DISK, pm.MujocoSettings(5, joint="hinge"))
    with pytest.raises(ValueError, match="f_C = 0 and delay = 0"):
        pm.one_period_matrix(DISK.with_(f_C=0.0, delay=1), pm.MujocoSettings(5, joint="hinge"))


def test_friction_linear_zone_of_a_saturated_line():
    v = np.linspace(-6.0, 1.0, 1401)  # step 0.005
    f_C, slope, centre = 1.48e-3, 1e-3, -4.3
    force = np.clip(-slope * (v - centre), -f_C, f_C)
    low, high = pm.friction_linear_zone(v, force, f_C)
    assert low == pytest.approx(centre - f_C / slope, abs=0.005)
    assert high == pytest.approx(centre + f_C / slope, abs=0.005)
    with pytest.raises(ValueError, match="inside its bound"):
        pm.friction_linear_zone(v, np.full_like(v, f_C), f_C)
    with pytest.raises(ValueError, match="one shape"):
        pm.friction_linear_zone(v, force[:-1], f_C)
