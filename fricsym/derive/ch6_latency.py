"""Beyond the thesis (notebook 06): the sampled loop with a computation latency τ ∈ [0, t_s].

m ẍ + f_C sgn(ẋ) = f(t),   f = f_{j−1} on [t_j, t_j + τ),   f = f_j on [t_j + τ, t_{j+1}),
f_j = −k_p x_j − k_d v_j.

The controller samples at t_j but its new force only reaches the plant τ later; until then
the previous force is still held. τ = 0 is the thesis' model (2.22) (no delay), τ = t_s is
the model (2.21) (one whole sample of delay). A period is two pieces of the parabola of
Eq. (2.32) (``ch2_piecewise_map.derive_specific_solution``), of lengths ρ t_s and
(1 − ρ) t_s with ρ = τ/t_s; the held force f_{j−1} becomes a third state. Derived here:

* the map Z_{j+1} = M Z_j − m_f s, Z = (x_j, v_j, f_{j−1}) (and in the scaled state
  (x_j, t_s v_j, t_s² f_{j−1}/m), where it depends on p, d, ρ only);
* its characteristic polynomial, a cubic that is λ × (the quadratic of §3.1) at ρ = 0 and the
  unit-delay cubic of §3.1 at ρ = 1;
* the Jury conditions. With P control (d = 0) no latency stabilises the frictionless loop
  (the stable set is empty for every ρ); for small gains the dominant pair has
  |λ|² = 1 + (1/2 + ρ) p + O(p²), i.e. the ZOH and the latency together act as the
  negative damping k_p (t_s/2 + τ) (Colgate's k_p t_s/2 at τ = 0, tripled at τ = t_s);
* the passivity estimate of the critical initial position, 8 f0/(π √p (1 + 2ρ)).

The peak-map critical position with the dominant root of this cubic is computed numerically
in ``fricsym.formulas.ch6`` (roots of the generated coefficients). Pure sympy.
"""

from __future__ import annotations

from functools import cache

import sympy as sp

from . import ch2_piecewise_map as ch2
from . import ch3_sampled_oscillator as ch3
from .spec import EXACT, Accuracy, Bound, Domain, formula_table, sym

__all__ = [
    "period_piece",
    "derive_latency_period_map",
    "derive_latency_map",
    "derive_latency_map_scaled",
    "derive_latency_fixed_point",
    "affine_fixed_point",
    "derive_latency_characteristic_polynomial",
    "cubic_jury_margins",
    "derive_latency_jury_margins",
    "derive_latency_small_gain_modulus",
    "derive_latency_negative_damping",
    "derive_critical_position_latency_passivity",
    "derive_latency_p_control_unstable",
    "derive_pd_latency_gain_limit",
    "FORMULAS",
]

m, k_p, k_d, t_s, f_C, p, psi, d, rho = (sym(n) for n in ("m", "k_p", "k_d", "t_s", "f_C", "p", "psi", "d", "rho"))
lam = ch3.lam
x_j, v_j = sp.symbols("x_j v_j", real=True)
f_held = sp.Symbol("f_jm1", real=True)  # force held from the previous sample, f_{j-1}
s = ch2.s  # direction of motion ±1 (fixed over the period)
eps = sp.Symbol("epsilon", positive=True)  # sqrt(p), for the small-gain expansion

_GROUPS = {k_p: p * m / t_s**2, f_C: psi * m / t_s**2, k_d: d * m / t_s}
_TO_PHYSICAL = {p: k_p * t_s**2 / m, psi: f_C * t_s**2 / m, d: k_d * t_s / m}


def period_piece(x0: sp.Expr, v0: sp.Expr, force: sp.Expr, duration: sp.Expr) -> tuple[sp.Expr, sp.Expr]:
    """(x, v) after ``duration`` of the parabola (2.32) with held ``force`` and direction s."""
    # simultaneous: x0, v0 and the force are expressions in the same symbols x_j, v_j
    x_piece = ch2.derive_specific_solution().subs(
        {ch2.t_j: 0, ch2.x_j: x0, ch2.v_j: v0, ch2.f_u: force}, simultaneous=True
    )
    return (sp.expand(x_piece.subs(ch2.t, duration)), sp.expand(x_piece.diff(ch2.t).subs(ch2.t, duration)))


@cache
def derive_latency_period_map() -> sp.Matrix:
    """The exact period with latency, in physical units: Z_{j+1} as expressions in Z_j, s.

    [t_j, t_j + ρ t_s): the old force f_{j−1}; [t_j + ρ t_s, t_{j+1}): the new force
    f_j = −k_p x_j − k_d v_j (direction s fixed, no stop inside the period). Returns the
    column (x_{j+1}, v_{j+1}, f_j).
    """
    x_mid, v_mid = period_piece(x_j, v_j, f_held, rho * t_s)
    f_new = -k_p * x_j - k_d * v_j
    x_end, v_end = period_piece(x_mid, v_mid, f_new, (1 - rho) * t_s)
    return sp.Matrix([x_end, v_end, f_new])


@cache
def derive_latency_map() -> tuple[sp.Matrix, sp.Matrix]:
    """(M, m_f) of Z_{j+1} = M Z_j − m_f s, Z = (x_j, v_j, f_{j−1}); M in p, d, ρ, t_s, m.

    Read off as Jacobians of the period map, which is checked to be affine in (Z, s).
    """
    Z_next = derive_latency_period_map()
    Z = sp.Matrix([x_j, v_j, f_held])
    M_phys = Z_next.jacobian(Z)
    friction = -Z_next.diff(s)
    residual = (Z_next - (M_phys * Z - friction * s)).applyfunc(sp.simplify)
    assert residual == sp.zeros(3, 1), "the latency period map is not affine in (Z, s)"
    return M_phys.subs(_GROUPS).applyfunc(sp.simplify), friction.subs(_GROUPS).applyfunc(sp.simplify)


@cache
def derive_latency_map_scaled() -> tuple[sp.Matrix, sp.Matrix]:
    """(M̃, m̃_f) in the scaled state (x_j, t_s v_j, t_s² f_{j−1}/m): M̃ depends on p, d, ρ only.

    M̃ = T M T⁻¹ with T = diag(1, t_s, t_s²/m); m̃_f = T m_f is (psi (1/2), psi, 0).
    """
    M, friction = derive_latency_map()
    T = sp.diag(1, t_s, t_s**2 / m)
    scaled = (T * M * T.inv()).applyfunc(sp.simplify)
    assert not scaled.free_symbols & {m, t_s}
    return scaled, (T * friction).applyfunc(sp.simplify)


@cache
def derive_latency_fixed_point() -> sp.Matrix:
    """Fixed point of the affine map for fixed s: (−s f0, 0, s f_C), f0 = psi/p.

    The same centre as without latency (§2.3): at rest at x = −s f0 the held force
    −k_p x = s f_C balances the sliding friction, whichever part of the period it acts on.
    Returned with d = 0 (P control); with k_d it is the same since v = 0 there.
    """
    return affine_fixed_point(*derive_latency_map(), "X V F")


def affine_fixed_point(M: sp.Matrix, friction: sp.Matrix, names: str) -> sp.Matrix:
    """The one state Z with Z = M Z + friction s (the affine map for a fixed direction s).

    ``names`` names the unknowns (one per state, separated by spaces); each entry simplified.
    """
    Z = sp.symbols(names, real=True)
    solution = sp.solve(list(M * sp.Matrix(Z) - friction * s - sp.Matrix(Z)), list(Z), dict=True)
    assert len(solution) == 1
    return sp.Matrix([sp.simplify(solution[0][q]) for q in Z])


@cache
def derive_latency_characteristic_polynomial(derivative: bool = False) -> sp.Expr:
    """det(λI − M): a monic cubic in λ with coefficients in p, ρ (and d if ``derivative``).

    P control: λ³ + (p (1 − ρ)²/2 − 2) λ² + (1 + p/2 + p ρ (1 − ρ)) λ + p ρ²/2; at ρ = 0 it
    is λ (λ² − (2 − p/2) λ + 1 + p/2), at ρ = 1 the unit-delay cubic of §3.1.
    """
    M, _ = derive_latency_map()
    if not derivative:
        M = M.subs(d, 0)
    return sp.collect(sp.expand(M.charpoly(lam).as_expr()), lam)


def cubic_jury_margins(poly: sp.Expr) -> sp.Matrix:
    """Jury conditions of a monic real cubic λ³ + a2 λ² + a1 λ + a0: all roots in |λ| < 1 iff
    every entry is > 0.

    (P(1), −P(−1), 1 − a0, 1 + a0, 1 − a0² − (a0 a2 − a1), 1 − a0² + (a0 a2 − a1)); the last
    two say |1 − a0²| > |a0 a2 − a1| once |a0| < 1. Shared with ``ch6_integral``.
    """
    coefficients = sp.Poly(poly, lam).all_coeffs()
    assert len(coefficients) == 4 and sp.simplify(coefficients[0] - 1) == 0
    _, a2, a1, a0 = coefficients
    return sp.Matrix(
        [
            sp.factor(e)
            for e in (
                poly.subs(lam, 1),
                -poly.subs(lam, -1),
                1 - a0,
                1 + a0,
                1 - a0**2 - (a0 * a2 - a1),
                1 - a0**2 + (a0 * a2 - a1),
            )
        ]
    )


@cache
def derive_latency_jury_margins(derivative: bool = True) -> sp.Matrix:
    """Jury margins of the latency cubic (PD control if ``derivative``, else P control).

    See :func:`derive_latency_p_control_unstable` (P control is never stable) and
    :func:`derive_pd_latency_gain_limit` (the largest gain PD control stabilises).
    """
    return cubic_jury_margins(derive_latency_characteristic_polynomial(derivative))


@cache
def derive_latency_small_gain_modulus() -> sp.Expr:
    """|λ_d|² = 1 + (1/2 + ρ) p + O(p²) for the dominant pair of the P-control cubic.

    Perturbation of the double root λ = 1 at p = 0: with p = ε² and
    λ = 1 + c1 ε + c2 ε² + c3 ε³, the cubic vanishes order by order: c1 = i,
    c2 = (2ρ − 1)/4 real, c3 imaginary, so |λ|² = 1 + (1 + 2 c2) ε² + O(ε⁴).
    Returns the polynomial 1 + (1/2 + ρ) p (the O(p) part of |λ|²) in p, ρ.
    """
    c1, c2, c3 = sp.symbols("c1 c2 c3")
    poly = derive_latency_characteristic_polynomial().subs(p, eps**2)
    expansion = sp.expand(poly.subs(lam, 1 + c1 * eps + c2 * eps**2 + c3 * eps**3))
    orders = sp.Poly(expansion, eps).all_coeffs()[::-1]  # coefficient of eps^0, eps^1, ...
    assert sp.simplify(orders[0]) == 0 and sp.simplify(orders[1]) == 0  # double root at p = 0
    c1_value = sp.I  # order 2: c1^2 + 1 = 0; the root with Im > 0
    assert sp.simplify(orders[2].subs(c1, c1_value)) == 0
    (c2_value,) = sp.solve(orders[3].subs(c1, c1_value), c2)
    (c3_value,) = sp.solve(orders[4].subs({c1: c1_value, c2: c2_value}), c3)
    assert c2_value.is_real and sp.simplify(sp.re(c3_value)) == 0  # so no eps^3 term in |lambda|^2
    lam_approx = 1 + c1_value * eps + c2_value * eps**2 + c3_value * eps**3
    modulus2 = sp.expand(lam_approx * sp.conjugate(lam_approx))
    leading = sp.series(modulus2, eps, 0, 4).removeO()
    return sp.expand(leading.subs(eps, sp.sqrt(p)))


@cache
def derive_latency_negative_damping() -> sp.Expr:
    """b_ZOH,τ = k_p (t_s/2 + τ): the negative viscous damping of the ZOH with latency.

    Matches the small-gain growth rate σ = ln|λ_d|/t_s ≈ (1/2 + ρ) p/(2 t_s) with the decay
    −b/(2m) of m ẍ + b ẋ + k_p x = 0; returned in physical units with τ = ρ t_s.
    """
    sigma = (derive_latency_small_gain_modulus() - 1) / (2 * t_s)  # ln(1 + u)/2 ≈ u/2
    b_matched = sp.Symbol("b_c", real=True)
    value = sp.solve(sp.Eq(-b_matched / (2 * m), sigma), b_matched)[0]
    return sp.expand(-value.subs(_TO_PHYSICAL))


@cache
def derive_critical_position_latency_passivity() -> sp.Expr:
    """x0_crit ≈ 8 f0/(π √p (1 + 2ρ)): Coulomb's b_eq(ω_n, A) = k_p (t_s/2 + τ).

    ρ = 0 is §3.2's 8 f0/(π √p); ρ = 1 is the unit delay's 8 f0/(3π √p).
    """
    A = sym("A")
    b_eq = ch3.derive_effective_viscous_damping().subs(sym("omega"), sp.sqrt(k_p / m))
    amplitude = sp.solve(sp.Eq(b_eq, derive_latency_negative_damping()), A)
    assert len(amplitude) == 1
    return sp.simplify(amplitude[0].subs(_GROUPS))


@cache
def derive_latency_p_control_unstable() -> tuple[sp.Expr, sp.Expr, sp.Expr]:
    """Proof that no latency ρ ∈ [0, 1] makes frictionless P control stable, for any p > 0.

    The third Jury margin is 1 − a0 = 1 − w/2 with w = p ρ² (a0 = p ρ²/2): stability needs
    w < 2. The sixth is −p E/4 with E = w (2ρ − 1) + 4ρ + 2, linear in w; on 0 <= w <= 2 its
    extremes are E(0) = 4ρ + 2 > 0 and E(2) = 8ρ >= 0, so E > 0 for w < 2 and the sixth
    margin is negative there. Either way one margin fails. Returns (E as a function of w, ρ;
    its values at w = 0 and w = 2); the identities are asserted here.
    """
    w = sp.Symbol("w", nonnegative=True)
    margins = derive_latency_jury_margins(False)
    assert sp.simplify(margins[2] - (1 - p * rho**2 / 2)) == 0
    E = sp.expand(-4 * margins[5] / p)
    in_w = sp.expand(E.subs(p, w / rho**2))
    assert sp.simplify(in_w.subs(w, p * rho**2) - E) == 0 and sp.degree(in_w, w) == 1
    return in_w, sp.factor(in_w.subs(w, 0)), sp.factor(in_w.subs(w, 2))


@cache
def derive_pd_latency_gain_limit() -> dict[str, sp.Expr]:
    """p_max(ρ): the largest gain that frictionless PD control with latency ρ t_s stabilises.

    The sixth Jury margin is −Q(d)/4 with Q a quadratic in d with leading coefficient 4ρ > 0,
    so it holds only between the roots of Q, which exist iff the discriminant of Q, a
    quadratic in p, is positive: p < p_t(ρ) = 4/(ρ (2ρ + 6 + 4√(2ρ + 2))) (the band of d
    closes at d_t). For small ρ that point violates the second margin −P(−1) > 0, i.e.
    d < (2 + p ρ (1 − ρ))/(1 − 2ρ); there the limit is the corner where that bound meets
    Q = 0: p_c(ρ) = 4 (1 − 4ρ)/(2ρ² − 2ρ + 1). The two branches touch at ρ_c = (w² − 2)/2,
    w the real root of w³ + 2w² − 2w − 5 (ρ_c = 0.1424). Endpoints: p_c(0) = 4 (p/2 < d < 2,
    §3.1) and p_t(1) = 1/4 (the unit delay, §5.3). That no other margin binds is checked
    numerically (tests). Returns a dict with ``"corner"``, ``"tangency"``, ``"d_tangency"``,
    ``"switch"`` (ρ_c, exact) and ``"switch_polynomial"``.
    """
    margins = derive_latency_jury_margins(True)
    Q = sp.expand(-4 * margins[5])
    a, b, c = sp.Poly(Q, d).all_coeffs()
    assert sp.simplify(a - 4 * rho) == 0
    discriminant = sp.expand(b**2 - 4 * a * c)
    roots = sp.solve(discriminant, p)
    # the smaller root, (2ρ + 6 − 4√(2ρ + 2))/(ρ (1 − ρ)²), rationalised (removes 0/0 at ρ = 1)
    smaller = [
        r
        for r in roots
        if sp.N(r.subs(rho, sp.Rational(1, 2)))
        < sp.N(max(roots, key=lambda e: sp.N(e.subs(rho, sp.Rational(1, 2)))).subs(rho, sp.Rational(1, 2)))
    ]
    assert len(smaller) == 1
    root_symbol = sp.Symbol("R", positive=True)  # R = sqrt(2ρ + 2)
    in_root = sp.together(smaller[0].subs(sp.sqrt(2 * rho + 2), root_symbol))
    numerator, denominator = sp.fraction(in_root)
    conjugate = numerator.subs(root_symbol, -root_symbol)
    product = sp.expand(numerator * conjugate).subs(root_symbol**2, 2 * rho + 2)
    assert root_symbol not in sp.expand(product).free_symbols
    tangency = sp.cancel(sp.factor(product) / (denominator * conjugate)).subs(root_symbol, sp.sqrt(2 * rho + 2))
    assert sp.simplify(tangency - smaller[0]) == 0
    d_tangency = sp.simplify((-b / (2 * a)).subs(p, tangency))
    d_upper = sp.solve(margins[1], d)
    assert len(d_upper) == 1
    corner_equation = sp.factor(sp.numer(sp.together(Q.subs(d, d_upper[0]))))
    corners = [r for r in sp.solve(corner_equation, p) if sp.simplify(r.subs(rho, 0) - 4) == 0]
    assert len(corners) == 1
    corner = sp.factor(corners[0])
    w = sp.Symbol("w", positive=True)  # w = sqrt(2ρ + 2)
    meeting = sp.factor(sp.numer(sp.together((corner - tangency).subs(rho, (w**2 - 2) / 2))))
    factors = [f for f, _ in sp.factor_list(meeting)[1] if sp.degree(f, w) > 1]
    assert len(factors) == 1
    w_c = [r for r in sp.Poly(factors[0], w).real_roots() if r > sp.sqrt(2)]
    assert len(w_c) == 1
    return {
        "corner": corner,
        "tangency": tangency,
        "d_tangency": d_tangency,
        "switch": (w_c[0] ** 2 - 2) / 2,
        "switch_polynomial": factors[0],
    }


def _pd_gain_limit() -> sp.Expr:
    limit = derive_pd_latency_gain_limit()
    switch = sp.Float(sp.N(limit["switch"], 30), 30)
    # numpy evaluates both branches: keep the tangency branch finite at ρ = 0 (where it is
    # not used) by evaluating it at max(ρ, ρ_c)
    at_least_switch = sp.Piecewise((switch, rho < switch), (rho, True))
    return sp.Piecewise((limit["corner"], rho <= switch), (limit["tangency"].subs(rho, at_least_switch), True))


def _scaled_map() -> sp.Matrix:
    return derive_latency_map_scaled()[0]


def _coefficients() -> sp.Matrix:
    return sp.Matrix(sp.Poly(derive_latency_characteristic_polynomial(True), lam).all_coeffs())


_RHO = {"rho": Domain("closed", 0.0, 1.0), "d": Domain("nonnegative")}

FORMULAS = formula_table(
    # name, build, args, result, latex_name, description[, fields of this row]
    (
        "latency_map",
        _scaled_map,
        ("p", "d", "rho"),
        "M [1]",
        r"\mathbf{M}_\rho",
        "Frictionless one-period map of PD control with latency rho t_s in the scaled state "
        "(x_j, t_s v_j, t_s^2 f_{j-1}/m)",
    ),
    (
        "latency_characteristic_coefficients",
        _coefficients,
        ("p", "d", "rho"),
        "(1, a2, a1, a0) [1]",
        r"\mathbf{a}_\rho",
        "Coefficients (highest power first) of det(lambda I - M) of PD control with latency",
    ),
    (
        "latency_jury_margins",
        derive_latency_jury_margins,
        ("p", "d", "rho"),
        "margins [1]",
        r"\mathbf{J}_\rho",
        "Jury margins of the latency cubic (PD control): Schur stable iff all six are > 0",
    ),
    (
        "pd_latency_gain_limit",
        _pd_gain_limit,
        ("rho",),
        "p_max [1]",
        r"p_{\max}(\rho)",
        "Largest gain p that frictionless PD control with latency rho t_s stabilises "
        "(4 at rho = 0, 1/4 at the unit delay)",
        {"domains": {"rho": _RHO["rho"]}},
    ),
    (
        "critical_initial_position_latency_passivity",
        derive_critical_position_latency_passivity,
        ("p", "psi", "rho"),
        "x0_crit [m (rad)]",
        r"x_{0,\mathrm{crit}}^{\mathrm{pass},\rho}",
        "Passivity estimate 8 f0/(pi sqrt(p) (1 + 2 rho)) of the critical initial position with latency rho t_s",
        {
            "domains": {"rho": _RHO["rho"]},
            "public": False,
            # at rho = 0 it is the passivity estimate of §3.2.2 (measured at rho = 0 only)
            "accuracy": Accuracy(
                "boundary",
                (Bound("p", 0, 0.1, -1.4e-2, 0.0, (("rho", 0.0),)), Bound("p", 0, 1, -0.14, 0.0, (("rho", 0.0),))),
            ),
        },
    ),
    equation="derived here (beyond the thesis: latency)",
    accuracy=EXACT,
    domains=_RHO,
)
