"""§2.1 The DC motor, its load and the PWM/encoder gain conversion, Thesis Eqs. (2.1)–(2.20).

Derived here from the electrical and mechanical equations of the motor:

* (2.1) u0 = R i + L di/dt + e,  (2.2) J_r ω̇ = τ_m − τ_fr − τ_L,  (2.3) τ_m = K_m i, e = K_e ω;
* eliminating i gives the combined equation (2.4);
* its characteristic equation (2.5) in t_e = L/R, t_m = R J_r/(K_m K_e), roots (2.6) and
  the real-root condition (2.7);
* the load τ_L = J_L φ̈ + k_t φ gives (2.9), rewritten with k_L = K_m K_e/L and
  b_R = K_m K_e/R as (2.10), whose limit b_R/k_L → 0 is the mechanical model (2.11);
* the PWM duty cycle and the encoder counts give the gain conversion κ → k_p (2.17)–(2.20).

Pure sympy; nothing is derived at import.
"""

from __future__ import annotations

from functools import cache

import sympy as sp

from .spec import EXACT, FormulaSpec, sym

__all__ = [
    "derive_combined_motor_equation",
    "derive_characteristic_equation",
    "derive_characteristic_roots",
    "derive_real_root_condition",
    "derive_loaded_motor_equation",
    "derive_reduced_equation",
    "derive_gain_conversion",
    "FORMULAS",
]

t = sp.Symbol("t", real=True)
R, L, J_r, J_L, J, K_m, K_e, k_t, k_L, b_R, t_e, t_m = (
    sym(n) for n in ("R", "L", "J_r", "J_L", "J", "K_m", "K_e", "k_t", "k_L", "b_R", "t_e", "t_m")
)
u_n, delta_max, kappa, counts_per_rev, k_p = (sym(n) for n in ("u_n", "delta_max", "kappa", "counts_per_rev", "k_p"))
lam = sp.Symbol("lambda")
u0, i, omega, tau_fr, tau_L, phi = (sp.Function(n) for n in ("u_0", "i", "omega", "tau_fr", "tau_L", "varphi"))


@cache
def motor_equations() -> tuple[sp.Eq, sp.Eq]:
    """Eqs. (2.1)–(2.3) as sympy equations (electrical, mechanical, coupling substituted)."""
    electrical = sp.Eq(u0(t), R * i(t) + L * i(t).diff(t) + K_e * omega(t))
    mechanical = sp.Eq(J_r * omega(t).diff(t), K_m * i(t) - tau_fr(t) - tau_L(t))
    return electrical, mechanical


@cache
def derive_combined_motor_equation() -> sp.Expr:
    """Eq. (2.4): L J_r ω̈ + R J_r ω̇ + K_m K_e ω = K_m u0 − R τ_fr − L τ̇_fr − R τ_L − L τ̇_L.

    Returned as ``lhs - rhs`` = 0 with the current eliminated (from the mechanical
    equation, i = (J_r ω̇ + τ_fr + τ_L)/K_m, substituted into K_m × the electrical one).
    """
    electrical, mechanical = motor_equations()
    current = sp.solve(mechanical, i(t))[0]
    combined = (K_m * (electrical.rhs - electrical.lhs)).subs(i(t).diff(t), current.diff(t)).subs(i(t), current)
    return sp.expand(combined)


@cache
def derive_characteristic_equation() -> sp.Poly:
    """Eq. (2.5): t_e t_m λ² + t_m λ + 1 = 0 (no load), as a polynomial in λ.

    The homogeneous part of (2.4) with ω = e^{λt}, divided by K_m K_e and written in
    t_e = L/R and t_m = R J_r/(K_m K_e).
    """
    combined = derive_combined_motor_equation().subs({tau_fr(t): 0, tau_L(t): 0, u0(t): 0})
    poly = sp.simplify(combined.subs(omega(t), sp.exp(lam * t)).doit() / sp.exp(lam * t))
    poly = sp.expand(poly / (K_m * K_e))
    in_time_constants = poly.subs({L: t_e * R, J_r: t_m * K_m * K_e / R})
    return sp.Poly(sp.expand(in_time_constants), lam)


@cache
def derive_characteristic_roots() -> tuple[sp.Expr, sp.Expr]:
    """Eq. (2.6): λ_{1,2} = −(1 ± √(1 − 4 t_e/t_m))/(2 t_e)."""
    return tuple(sp.simplify(r) for r in sp.solve(derive_characteristic_equation().as_expr(), lam))


@cache
def derive_real_root_condition() -> tuple[sp.Expr, sp.Expr]:
    """Eq. (2.7): the roots are real iff t_m/t_e ≥ 4, i.e. R² J_r/(K_m K_e L) ≥ 4.

    Returns ``(ratio_in_time_constants, ratio_in_motor_parameters)``: the quantity that
    must be ≥ 4, from the discriminant of (2.5).
    """
    poly = derive_characteristic_equation()
    a, b, c = poly.all_coeffs()
    discriminant = sp.factor(b**2 - 4 * a * c)  # = t_m (t_m − 4 t_e)
    ratio = sp.simplify((discriminant / (t_e * t_m)) + 4)  # t_m/t_e: disc ≥ 0 ⟺ ratio ≥ 4
    ratio_motor = sp.simplify(ratio.subs({t_e: L / R, t_m: R * J_r / (K_m * K_e)}))
    return ratio, ratio_motor


@cache
def derive_loaded_motor_equation() -> sp.Expr:
    """Eq. (2.9): L J φ⃛ + R J φ̈ + (K_m K_e + L k_t) φ̇ + R k_t φ = K_m u0 − R τ_fr − L τ̇_fr.

    (2.4) with the linearised load τ_L = J_L φ̈ + k_t φ (2.8), ω = φ̇ and J = J_r + J_L.
    Returned as ``lhs − rhs`` = 0.
    """
    load = J_L * phi(t).diff(t, 2) + k_t * phi(t)
    combined = derive_combined_motor_equation()
    loaded = combined.subs(tau_L(t).diff(t), load.diff(t)).subs(tau_L(t), load)
    loaded = loaded.subs(omega(t).diff(t, 2), phi(t).diff(t, 3)).subs(omega(t).diff(t), phi(t).diff(t, 2))
    loaded = loaded.subs(omega(t), phi(t).diff(t))
    return sp.expand(sp.expand(loaded).subs(J_L, J - J_r))


@cache
def derive_reduced_equation() -> tuple[sp.Expr, sp.Expr]:
    """Eqs. (2.10)–(2.11) with k_L = K_m K_e/L and b_R = K_m K_e/R.

    Returns ``(eq_2_10, eq_2_11)``, each as ``lhs − rhs`` = 0: (2.9) divided by R and
    rewritten in k_L, b_R (L/R = b_R/k_L), and its limit b_R/k_L → 0:
    J φ̈ + b_R φ̇ + k_t φ − τ_u + τ_fr with τ_u = K_m u0/R.
    """
    eq = sp.expand(derive_loaded_motor_equation() / R)
    eq = sp.expand(eq.subs({L: K_m * K_e / k_L}).subs({R: K_m * K_e / b_R}))
    eps = sp.Symbol("epsilon", positive=True)  # eps = b_R/k_L
    eq_eps = sp.expand(eq.subs(k_L, b_R / eps))
    eq_2_11 = sp.expand(sp.limit(eq_eps, eps, 0))
    return eq, eq_2_11


@cache
def derive_gain_conversion() -> sp.Expr:
    """Eqs. (2.17)–(2.20): k_p from the controller gain κ acting on encoder counts.

    u0 = (δ_u/δ_max) u_n (2.17), τ_u = K_m u0/R (2.18), the controller sets
    δ_u = κ · (counts of the angle) (2.19) with counts = N_enc φ/(2π) (N_enc = 2000 after
    ×4 quadrature); τ_u = −k_p φ then gives k_p = K_m u_n N_enc κ/(2π R δ_max) (2.20).
    """
    phi_ = sp.Symbol("varphi", real=True)
    duty = kappa * counts_per_rev * phi_ / (2 * sp.pi)
    torque = K_m / R * (duty / delta_max) * u_n
    return sp.simplify(torque / phi_)


def _time_constant_electrical() -> sp.Expr:
    return L / R


def _time_constant_mechanical() -> sp.Expr:
    return R * J_r / (K_m * K_e)


def _characteristic_roots() -> sp.Matrix:
    """λ1 as solved (−√t_m − √(t_m − 4 t_e) keeps its digits) and λ2 = (c/a)/λ1 by Vieta: the
    solved λ2 is a difference of square roots that cancels as t_e/t_m → 0."""
    a, _, c = derive_characteristic_equation().all_coeffs()
    first, second = derive_characteristic_roots()
    assert first.has(-sp.sqrt(t_m)) and sp.simplify(first * second - c / a) == 0
    return sp.Matrix([first, c / (a * first)])


def _k_L() -> sp.Expr:
    return K_m * K_e / L


def _b_R() -> sp.Expr:
    return K_m * K_e / R


FORMULAS = (
    FormulaSpec(
        "electrical_time_constant",
        _time_constant_electrical,
        ("L", "R"),
        "Thesis §2.1, t_e = L/R",
        "Electrical time constant t_e of the armature",
        "t_e [s]",
        latex_name="t_e",
        accuracy=EXACT,
    ),
    FormulaSpec(
        "mechanical_time_constant",
        _time_constant_mechanical,
        ("R", "J_r", "K_m", "K_e"),
        "Thesis §2.1, t_m = R J_r/(K_m K_e)",
        "Mechanical time constant t_m of the unloaded motor",
        "t_m [s]",
        latex_name="t_m",
        accuracy=EXACT,
    ),
    FormulaSpec(
        "motor_characteristic_roots",
        _characteristic_roots,
        ("t_e", "t_m"),
        "Thesis Eq. (2.6)",
        "Characteristic roots (lambda_1, lambda_2) of the unloaded motor; complex when t_m/t_e < 4",
        "lambda [1/s], shape (..., 2), complex",
        latex_name=r"\lambda_{1,2}",
        accuracy=EXACT,
        complex_valued=True,
    ),
    FormulaSpec(
        "effective_inductance_stiffness",
        _k_L,
        ("K_m", "K_e", "L"),
        "Thesis Eq. (2.10), k_L = K_m K_e/L",
        "Effective torsional stiffness k_L due to the armature inductance",
        "k_L [N m/rad]",
        latex_name="k_L",
        accuracy=EXACT,
    ),
    FormulaSpec(
        "effective_resistance_damping",
        _b_R,
        ("K_m", "K_e", "R"),
        "Thesis Eq. (2.10), b_R = K_m K_e/R",
        "Effective viscous damping b_R due to the armature resistance",
        "b_R [N m s/rad]",
        latex_name="b_R",
        accuracy=EXACT,
    ),
    FormulaSpec(
        "proportional_gain_from_kappa",
        derive_gain_conversion,
        ("K_m", "R", "u_n", "delta_max", "counts_per_rev", "kappa"),
        "Thesis Eq. (2.20)",
        "Proportional position gain k_p realised by the controller gain kappa on encoder counts",
        "k_p [N m/rad]",
        latex_name="k_p",
        accuracy=EXACT,
    ),
)
