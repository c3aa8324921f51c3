"""The closed-form n-step map of a sliding stretch: identity, limits, and against stepping."""

import math
import pathlib

import numpy as np
import pytest
import sympy as sp

from fricsym.core import _generated_jump as kernels
from fricsym.derive import beyond_jump as bj

ROOT = pathlib.Path(__file__).resolve().parents[1]


def test_power_coefficients_solve_the_cayley_hamilton_recurrence():
    alpha_n, beta_n = bj.derive_power_coefficients()
    n, r, theta = bj.n, bj.r, bj.theta
    trace, det = 2 * r * sp.cos(theta), r**2
    residual = alpha_n.subs(n, n + 2) - trace * alpha_n.subs(n, n + 1) + det * alpha_n
    assert sp.simplify(sp.expand_trig(sp.expand(residual))) == 0
    assert alpha_n.subs(n, 0) == 0 and sp.simplify(alpha_n.subs(n, 1)) == 1
    # M^n = alpha_n M + beta_n I for n = 0, 1, 2, 3 on a generic matrix with these invariants
    a, b, c = sp.symbols("a b c", real=True)
    M = sp.Matrix([[a, b], [c, trace - a]])
    M = M.subs(c, (a * (trace - a) - det) / b)  # det M = r^2
    for k in range(4):
        power = alpha_n.subs(n, k) * M + beta_n.subs(n, k) * sp.eye(2)
        assert (power - M**k).applyfunc(lambda e: sp.simplify(sp.expand_trig(e))) == sp.zeros(2, 2)


def test_sliding_map_centre_is_the_shifted_equilibrium():
    M, c_s, centre = bj.derive_sliding_map()
    assert list(centre) == [-bj.fc_m * bj.s / bj.kp_m, 0]
    assert (M * centre + c_s - centre).applyfunc(sp.simplify) == sp.zeros(2, 1)


@pytest.mark.parametrize("p", [1e-6, 3.59e-4, 0.0359, 0.3, 3.9, 15.0])
def test_n_step_map_equals_matrix_power_of_W(p):
    import fricsym as fs

    t_s = 0.01
    W = fs.formulas.W(p, t_s)
    scale = np.array([[1.0, t_s], [1.0 / t_s, 1.0]])  # entries' natural units
    for n in (0, 1, 2, 7, 40, 300):
        closed = fs.formulas.n_step_map(p, t_s, n)
        stepped = np.linalg.matrix_power(W, n)
        size = np.abs(stepped / scale).max()
        # measured <= 3e-13 relative over this grid (n = 300 at p = 15 grows by 1.4e176)
        assert np.abs((closed - stepped) / scale).max() <= 1e-12 * size, (p, n)


def _system_stretch(rng, damped, derivative):
    p = 10 ** rng.uniform(-6, 0.5)
    t_s = 10 ** rng.uniform(-4, -1)
    m = 10 ** rng.uniform(-2, 1)
    b = m / t_s * 10 ** rng.uniform(-5, -1) if damped else 0.0
    k_d = m / t_s * 10 ** rng.uniform(-5, -1) if derivative else 0.0
    k_p = p * m / t_s**2
    f_C = 1e-3 * k_p
    alpha = b / (2 * m)
    # flow coefficients of y'' + 2 alpha y' = 0 at t_s, from the core
    from fricsym.core.period import flow_coefficients

    g, gp, big_g = flow_coefficients(alpha, 0.0, alpha * alpha, t_s)
    return dict(
        g=g,
        gp=gp,
        G=big_g,
        alpha=alpha,
        kp_m=k_p / m,
        kd_m=k_d / m,
        fc_m=f_C / m,
        f0=f_C / k_p,
        omega=math.sqrt(k_p / m),
    )


def test_jump_and_reversal_sample_match_stepping_the_affine_map():
    rng = np.random.default_rng(20261215)
    worst, worst_sum, checked = 0.0, 0.0, 0
    for trial in range(240):
        c = _system_stretch(rng, damped=trial % 3 != 0, derivative=trial % 2 == 1)
        if kernels.half_cycle_samples(c["g"], c["G"], c["alpha"], c["kp_m"], c["kd_m"]) == 0.0:
            continue  # real eigenvalues: no rotation, no jumps
        x0 = 50 * c["f0"] * rng.uniform(-1, 1)
        v0 = abs(rng.normal()) * 30 * c["f0"] * c["omega"]
        args = (c["g"], c["G"], c["alpha"], c["kp_m"], c["kd_m"], c["fc_m"], 1.0)
        n_star = kernels.samples_to_reversal(*args, x0, v0)
        if n_star > 50_000:
            continue  # a stretch that creeps onto the centre (damping beyond the NS limit)
        x, v, states = x0, v0, [(x0, v0)]
        while v > 0.0:
            force = -c["kp_m"] * x - c["kd_m"] * v - c["fc_m"]
            x, v = x + v * c["g"] + force * c["G"], v * c["gp"] + force * c["g"]
            states.append((x, v))
        assert math.ceil(n_star) == len(states) - 1
        for n in {1, (len(states) - 1) // 2, len(states) - 2} - {0}:
            xj, vj = kernels.jump_state(*args, x0, v0, float(n))
            amplitude = max(
                math.hypot(x0 + c["f0"], v0 / c["omega"]), math.hypot(states[n][0] + c["f0"], states[n][1] / c["omega"])
            )
            err = max(abs(xj - states[n][0]), abs(vj - states[n][1]) / c["omega"]) / amplitude
            worst = max(worst, err)
            envelope = kernels.velocity_envelope(*args, x0, v0, float(n))
            assert max(abs(s[1]) for s in states[: n + 1]) <= envelope * (1 + 1e-12)
            # the skipped positions x_j + ... + x_{j+n-1} from the two ends (the integral's share)
            total = kernels.position_sum(*args, x0, v0, xj, vj, float(n))
            direct = math.fsum(s[0] for s in states[:n])
            worst_sum = max(worst_sum, abs(total - direct) / (n * amplitude))
        checked += 1
    assert checked > 150
    assert worst <= 1e-12  # measured 1.7e-13 (p down to 1e-6, jumps up to 2.5e4 samples)
    assert worst_sum <= 1e-12  # measured 2.1e-13 (relative to n times the amplitude)


def test_position_sum_adds_one_sample_per_period():
    """S_{n+1} - S_n = x_{j+n} for the states z_{j+n}, z_{j+n+1} = M z_{j+n} + c_s (symbolic),
    and S_1 = x_j, S_0 = 0."""
    M, c_s, _ = bj.derive_sliding_map()
    total = bj.derive_position_sum()
    x_n, v_n = bj.x_end, bj.v_end
    after = M * sp.Matrix([x_n, v_n]) + c_s
    step = total.subs({bj.n_real: bj.n_real + 1, x_n: after[0], v_n: after[1]}, simultaneous=True) - total
    assert sp.simplify(step - x_n) == 0
    first = M * sp.Matrix([bj.x, bj.v]) + c_s
    assert sp.simplify(total.subs({bj.n_real: 1, x_n: first[0], v_n: first[1]}, simultaneous=True) - bj.x) == 0
    assert sp.simplify(total.subs({bj.n_real: 0, x_n: bj.x, v_n: bj.v})) == 0


def test_generated_jump_kernels_are_fresh():
    from fricsym._lambdify import kernel_source

    source = kernel_source()
    committed = (ROOT / "fricsym" / "core" / "_generated_jump.py").read_text(encoding="utf-8")
    assert source == committed, "fricsym/core/_generated_jump.py is stale: run python -m fricsym generate"
