"""Whole sliding phases in closed form: the n-step map and the sample of the next reversal.

Derived here (beyond the thesis) for the simulators. While the body slides in one
direction s = ±1 the sampled loop is the affine map of thesis Eq. (2.34),
z_{j+1} = M z_j + c_s, z = (x, v); with damping and derivative gain M is W_b (Ch. 5) or
W_PD (§3.1). About its centre z* = (I − M)⁻¹ c_s the map is linear, so n periods are

    z_{j+n} = z* + M^n (z_j − z*),      M^n = α_n M + β_n I,

where α_n, β_n follow from Cayley–Hamilton (M² = T M − D I, T = tr M, D = det M) as the
solution of the recurrence α_{n+2} = T α_{n+1} − D α_n, α_0 = 0, α_1 = 1 (``rsolve``),
β_n = −D α_{n−1}. With the complex eigenvalues r e^{±iθ} this is

    α_n = r^{n−1} sin(nθ)/sin θ,      β_n = −r^n sin((n−1)θ)/sin θ

(the thesis' rotation by θ per sample with growth r = |λ| per sample). The velocity
samples are then v_{j+n} = r^n (A sin nθ + B cos nθ)/sin θ, so s v_{j+n} > 0 exactly while
nθ + φ < π with φ = atan2(sB, sA) ∈ (0, π): the first sample with the other sign (or zero)
is n* = ⌈(π − φ)/θ⌉. For a body without a physical spring (k = 0) the velocity within a
period under a constant force is monotone, so no velocity zero lies in the n* − 1 periods
before that one: they can be skipped in one step. The engines skip all but the last few of
them (``fricsym.core.jump``) and step the reversal period itself with the exact period
step.

The one-period map is written in the flow coefficients (g, G) at t_s of the piece
y'' + 2α y' = 0 (fricsym.core.flow; g' = 1 − 2α g there), so the same generated code
serves b = 0 (Eq. 2.35: g = t_s, G = t_s²/2) and b > 0 (Ch. 5), with or without k_d.
Pure sympy.
"""

from __future__ import annotations

from collections.abc import Callable
from functools import cache

import sympy as sp

from .spec import EXACT, Domain, FormulaSpec, sym

__all__ = [
    "derive_power_coefficients",
    "derive_sliding_map",
    "derive_jump",
    "derive_velocity_coefficients",
    "derive_samples_to_reversal",
    "derive_velocity_envelope",
    "derive_half_cycle_samples",
    "derive_position_sum",
    "derive_n_step_map",
    "KERNELS",
    "FORMULAS",
]

n = sp.Symbol("n", integer=True, nonnegative=True)
r, theta = sp.symbols("r theta", positive=True)
T, D = sp.symbols("T D", real=True)
# inputs of the generated kernels (per unit mass, at elapsed time t_s)
g, G, alpha = sp.symbols("g G alpha", nonnegative=True)
kp_m, kd_m, fc_m = sp.symbols("kp_m kd_m fc_m", nonnegative=True)
s, x, v = sp.symbols("s x v", real=True)
x_end, v_end = sp.symbols("x_n v_n", real=True)  # the state n periods later
n_real = sp.Symbol("n_steps", nonnegative=True)


@cache
def derive_power_coefficients() -> tuple[sp.Expr, sp.Expr]:
    """(α_n, β_n) of M^n = α_n M + β_n I for a 2x2 M with eigenvalues r e^{±iθ}.

    α_n solves α_{n+2} = T α_{n+1} − D α_n (Cayley–Hamilton), α_0 = 0, α_1 = 1; the
    discriminant sqrt(T² − 4D) is 2 i r sin θ for T = 2 r cos θ, D = r² (0 < θ < π).
    """
    a = sp.Function("a")
    alpha_n = sp.rsolve(a(n + 2) - T * a(n + 1) + D * a(n), a(n), {a(0): 0, a(1): 1})
    alpha_n = alpha_n.subs(sp.sqrt(T**2 - 4 * D), 2 * sp.I * r * sp.sin(theta))
    alpha_n = alpha_n.subs(T, 2 * r * sp.cos(theta))
    alpha_n = sp.powdenest(sp.simplify(alpha_n.rewrite(sp.exp)), force=True)
    alpha_n = sp.simplify(sp.expand_complex(alpha_n))
    beta_n = sp.simplify(-(r**2) * alpha_n.subs(n, n - 1))
    return alpha_n, beta_n


@cache
def derive_sliding_map() -> tuple[sp.Matrix, sp.Matrix, sp.Matrix]:
    """(M, c_s, z*) of one sliding period z_{j+1} = M z_j + c_s under f_u = −k_p x_j − k_d v_j.

    From the closed-form piece x = x_j + v_j g + c G, v = v_j g' + c g with
    c = (f_u − s f_C)/m (k = 0) and g' = 1 − 2α g; z* = (I − M)⁻¹ c_s is the centre
    (−s f0, 0), f0 = f_C/k_p.
    """
    gp = 1 - 2 * alpha * g
    c = -kp_m * x - kd_m * v - s * fc_m
    z_next = sp.Matrix([x + v * g + c * G, v * gp + c * g])
    z = sp.Matrix([x, v])
    M = z_next.jacobian(z)
    c_s = (z_next - M * z).applyfunc(sp.expand)
    centre = ((sp.eye(2) - M).LUsolve(c_s)).applyfunc(sp.simplify)
    return M, c_s, centre


def _modulus_and_angle(M: sp.Matrix) -> tuple[sp.Expr, sp.Expr]:
    """r = sqrt(det M), θ = atan2(sqrt(4 det M − tr² M), tr M), the discriminant without cancellation."""
    trace = M[0, 0] + M[1, 1]
    # 4D − T² = −((m11 − m22)² + 4 m12 m21): no difference of two numbers near 4
    discriminant = sp.expand(-((M[0, 0] - M[1, 1]) ** 2 + 4 * M[0, 1] * M[1, 0]))
    return sp.sqrt(M.det()), sp.atan2(sp.sqrt(discriminant), trace)


@cache
def derive_jump() -> sp.Matrix:
    """(x_{j+n}, v_{j+n}) after n sliding periods, from (x_j, v_j) and the direction s."""
    M, _, centre = derive_sliding_map()
    alpha_n, beta_n = derive_power_coefficients()
    modulus, angle = _modulus_and_angle(M)
    power = (alpha_n * M + beta_n * sp.eye(2)).subs({r: modulus, theta: angle, n: n_real})
    deviation = sp.Matrix([x, v]) - centre
    return centre + power * deviation


@cache
def derive_velocity_coefficients() -> tuple[sp.Expr, sp.Expr]:
    """(A, B) of v_{j+n} = r^n (A sin nθ + B cos nθ)/sin θ, read off α_n, β_n (in r, θ)."""
    M, _, centre = derive_sliding_map()
    alpha_n, beta_n = derive_power_coefficients()
    y = sp.Matrix([x, v]) - centre
    v_n = sp.expand((alpha_n * (M * y)[1] + beta_n * y[1]) * sp.sin(theta) / r**n)
    v_n = sp.expand(sp.expand_trig(v_n))
    sin_n, cos_n = sp.sin(n * theta), sp.cos(n * theta)
    v_n = sp.expand(v_n.subs(sp.sin(theta * (n - 1)), sin_n * sp.cos(theta) - cos_n * sp.sin(theta)))
    A_coef = sp.simplify(v_n.coeff(sin_n))
    B_coef = sp.simplify(v_n.coeff(cos_n))
    remainder = sp.simplify(v_n - A_coef * sin_n - B_coef * cos_n)
    assert remainder == 0, "v_{j+n} is not of the form A sin(n theta) + B cos(n theta)"
    return A_coef, B_coef


@cache
def derive_samples_to_reversal() -> sp.Expr:
    """(π − φ)/θ, φ = atan2(sB, sA): the first sample after j whose velocity is not of sign s is its ceiling."""
    M, _, _ = derive_sliding_map()
    A_coef, B_coef = derive_velocity_coefficients()
    modulus, angle = _modulus_and_angle(M)
    phase = sp.atan2(s * B_coef, s * A_coef).subs({r: modulus, theta: angle})
    return (sp.pi - phase) / angle


@cache
def derive_velocity_envelope() -> sp.Expr:
    """max over 0 <= i <= n of the envelope r^i sqrt(A² + B²)/sin θ >= |v_{j+i}| (divergence guard)."""
    M, _, _ = derive_sliding_map()
    A_coef, B_coef = derive_velocity_coefficients()
    modulus, angle = _modulus_and_angle(M)
    envelope = sp.sqrt(A_coef**2 + B_coef**2) / sp.sin(theta) * sp.Max(sp.Float(1.0), r**n)
    return envelope.subs({r: modulus, theta: angle, n: n_real})


@cache
def derive_half_cycle_samples() -> sp.Expr:
    """π/θ, the samples per half cycle of the sliding map (0 where its eigenvalues are real: no jumps)."""
    M, _, _ = derive_sliding_map()
    trace = M[0, 0] + M[1, 1]
    discriminant = sp.expand(-((M[0, 0] - M[1, 1]) ** 2 + 4 * M[0, 1] * M[1, 0]))
    return sp.Piecewise((sp.pi / sp.atan2(sp.sqrt(discriminant), trace), discriminant > 0), (sp.Float(0.0), True))


@cache
def derive_position_sum() -> sp.Expr:
    """S_n = x_j + x_{j+1} + ... + x_{j+n-1}, the positions the jump skips, from both ends.

    The controller's integral I = t_s sum x_i (``BatchResult.integral``, beyond the thesis)
    must count the skipped samples. From z_{i+1} − z* = M (z_i − z*), the sum of the
    deviations is (I − M)⁻¹ (z_j − z_{j+n}) (I − M is regular: its eigenvalues 1 − λ ≠ 0),
    so S_n = n x* + e_x^T (I − M)⁻¹ (z_j − z_{j+n}), in terms of the two states at the ends
    of the jump, which the engines have: no powers and no cancellation beyond that of the
    difference of the two states (for b = k_d = 0 it is the momentum balance
    S_n = −n s f0 − (v_{j+n} − v_j)/(k_p t_s/m)).
    """
    M, _, centre = derive_sliding_map()
    deviation_sum = (sp.eye(2) - M).LUsolve(sp.Matrix([x - x_end, v - v_end]))
    return n_real * centre[0] + sp.factor(sp.simplify(deviation_sum[0]))


@cache
def derive_n_step_map() -> sp.Matrix:
    """W^n of thesis Eq. (2.35) in closed form, in p, t_s and the number of samples n."""
    from .ch2_piecewise_map import derive_map

    W, _ = derive_map()
    alpha_n, beta_n = derive_power_coefficients()
    modulus, angle = _modulus_and_angle(W)
    power = (alpha_n * W + beta_n * sp.eye(2)).subs({r: modulus, theta: angle})
    return power.subs(n, sym("n_samples")).applyfunc(sp.simplify)


#: a kernel's arguments, and the build of its expression (or tuple of expressions)
_Kernel = tuple[tuple[sp.Symbol, ...], Callable[[], sp.Basic | tuple[sp.Basic, ...]]]

KERNELS: dict[str, _Kernel] = {
    # name: (arguments, expressions) for the scalar engine kernels (fricsym.core._generated_jump)
    "jump_state": ((g, G, alpha, kp_m, kd_m, fc_m, s, x, v, n_real), lambda: tuple(derive_jump())),
    "samples_to_reversal": ((g, G, alpha, kp_m, kd_m, fc_m, s, x, v), derive_samples_to_reversal),
    "velocity_envelope": ((g, G, alpha, kp_m, kd_m, fc_m, s, x, v, n_real), derive_velocity_envelope),
    "half_cycle_samples": ((g, G, alpha, kp_m, kd_m), derive_half_cycle_samples),
    "position_sum": ((g, G, alpha, kp_m, kd_m, fc_m, s, x, v, x_end, v_end, n_real), derive_position_sum),
}
"""Generated into plain-Python scalar functions (math module) that numba compiles."""


FORMULAS = (
    FormulaSpec(
        name="n_step_map",
        build=derive_n_step_map,
        args=("p", "t_s", "n_samples"),
        equation="derived here (beyond the thesis), from Thesis Eq. (2.35)",
        accuracy=EXACT,
        description="W^n in closed form: n sampling periods of sliding in one direction, 0 < p < 16",
        result="W^n [[1, s], [1/s, 1]]",
        latex_name=r"\mathbf{W}^n",
        domains={"p": Domain("open", 0.0, 16.0), "n_samples": Domain("nonnegative")},
    ),
)
