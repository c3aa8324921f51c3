"""Dynamic friction laws under an imposed motion (fricsym.friction.imposed), against closed forms.

Dahl's law (alpha = 1) under a monotone motion has a closed form: with dz/dx = 1 - sigma0 z
sgn(v)/f_C along the path, z relaxes exponentially towards sgn(v) f_C/sigma0 over the
pre-sliding displacement f_C/sigma0.
"""

import math

import numpy as np
import pytest

from fricsym.friction import Coulomb, Dahl, GeneralizedMaxwellSlip, LuGre, imposed_path, imposed_sinusoid

F_C = 1.48e-3
Z_PS = 1e-4
SIGMA_0 = F_C / Z_PS


def test_dahl_virgin_and_reversal_branches_follow_the_exponential_closed_form():
    dahl = Dahl(F_C, SIGMA_0)
    up, down = imposed_path(dahl, [3 * Z_PS, -2 * Z_PS])
    # virgin branch from z = 0: F = f_C (1 - exp(-x/z_ps))
    np.testing.assert_allclose(up.force, F_C * (1 - np.exp(-up.x / Z_PS)), rtol=1e-8, atol=1e-12 * F_C)
    # after the reversal at A: F + f_C = (F_A + f_C) exp((x - A)/z_ps)
    F_A = F_C * (1 - math.exp(-3.0))
    np.testing.assert_allclose(
        down.force, -F_C + (F_A + F_C) * np.exp((down.x - 3 * Z_PS) / Z_PS), rtol=1e-8, atol=1e-12 * F_C
    )
    assert up.x[0] == 0.0 and up.x[-1] == pytest.approx(3 * Z_PS) and down.x[-1] == pytest.approx(-2 * Z_PS)
    assert np.all(up.v > 0) and np.all(down.v < 0)


def test_gms_inner_loop_returns_to_the_outer_branch_and_lugre_does_not():
    weights = np.array([0.4, 0.3, 0.2, 0.1])
    f_S = 1.25 * F_C
    slip = np.array([0.25, 0.5, 1.0, 2.0]) * Z_PS
    gms = GeneralizedMaxwellSlip(weights * f_S / slip, weights, F_C, f_S, 0.1, C=f_S / 1e-3)
    lugre = LuGre(f_S / Z_PS, 0.0, 0.0, F_C, f_S, 0.1)
    A, b, c = 1.5e-4, 0.3e-4, -0.9e-4
    offsets = {}
    for name, law in (("gms", gms), ("lugre", lugre)):
        outer = imposed_path(law, [A, -A, c, A])[-1]
        inner = imposed_path(law, [A, -A, b, c, A])[-1]
        beyond_b = inner.x >= b - 1e-15
        offsets[name] = np.max(np.abs(inner.force[beyond_b] - outer.force[beyond_b]))
    assert offsets["gms"] < 1e-6 * F_C  # return-point memory of parallel elasto-slide elements
    assert offsets["lugre"] > 0.05 * F_C  # one bristle state has no such memory


def test_sinusoid_in_sliding_reaches_the_steady_force_and_is_periodic():
    dahl = Dahl(F_C, SIGMA_0)
    amplitude, omega = 200 * Z_PS, 19.0
    loop = imposed_sinusoid(dahl, amplitude, omega, points=2001)
    np.testing.assert_allclose((loop.x / amplitude) ** 2 + (loop.v / (amplitude * omega)) ** 2, 1.0, rtol=1e-12)
    assert np.max(loop.x) == pytest.approx(amplitude, rel=1e-5) and np.max(loop.v) == pytest.approx(
        amplitude * omega, rel=1e-5
    )
    peak = np.argmax(loop.v)  # 200 z_ps after the last reversal: F = f_C (1 - 2 e^{-200}) = f_C
    assert loop.force[peak] == pytest.approx(F_C, rel=1e-8)
    assert loop.force[0] == pytest.approx(loop.force[-1], rel=1e-6)  # the returned period closes


def test_presliding_sinusoid_stays_inside_the_coulomb_force_and_encloses_an_area():
    loop = imposed_sinusoid(Dahl(F_C, SIGMA_0), 0.5 * Z_PS, 19.0)
    assert np.max(np.abs(loop.force)) < F_C
    # a closed hysteresis loop: the force on the way up lies below the force on the way down
    assert abs(np.trapezoid(loop.force, loop.x)) > 1e-3 * F_C * Z_PS


def test_bad_input_names_the_argument():
    with pytest.raises(TypeError, match="law must be a dynamic friction law"):
        imposed_sinusoid(Coulomb(F_C), 1e-4, 1.0)
    with pytest.raises(ValueError, match="amplitude"):
        imposed_sinusoid(Dahl(F_C, SIGMA_0), -1e-4, 1.0)
    with pytest.raises(ValueError, match=r"waypoints\[1\]"):
        imposed_path(Dahl(F_C, SIGMA_0), [1e-4, 1e-4])
    with pytest.raises(ValueError, match="speed"):
        imposed_path(Dahl(F_C, SIGMA_0), [1e-4], speed=0.0)
