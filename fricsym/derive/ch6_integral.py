"""Beyond the thesis (notebook 06): PI and PID control with the integral state.

m ẍ + f_C sgn(ẋ) = f_u(t) (held),   I_j = t_s Σ_{i<=j} x_i = I_{j−1} + t_s x_j,
f_u,j = −k_p x_j − k_d v_j − k_i I_j,   dimensionless p = k_p t_s²/m, d = k_d t_s/m,
p_i = k_i t_s³/m.

The state is Z_j = (x_j, v_j, I_{j−1}) (the integral *before* the new sample is added), so
the period map is Z_{j+1} = M Z_j − m_f s with a 3×3 M read off from the parabola (2.32).
Derived here:

* the characteristic polynomial λ³ + (d + p/2 + p_i/2 − 3) λ² + (3 − 2d + p_i/2) λ
  + d − p/2 − 1 (collected, not typed: see the tests);
* its Jury conditions, which close in the stability region
  p/2 < d < 2,   0 < p_i < 2p (2d − p)/(p + 4 − 2d)
  (so p < 4 and p_i < 2 (4 − p)); PI control (d = 0) is never stable, as without the
  integral;
* the fixed point for fixed s: x = 0 with k_i I = −s f_C — the integral, not the position,
  absorbs the friction, so there is no stick band to come to rest in, only x = 0;
* the same loop with latency ρ t_s (state (x_j, v_j, I_{j−1}, f_{j−1})), a quartic, which
  is λ × the cubic at ρ = 0 and the unit-delay PID loop at ρ = 1;
* the **hunting cycle with stiction** f_S = r_S f_C > f_C in a quasi-static, continuous-time
  approximation (``derive_hunting_quasi_static``): the body sticks at ±a while the
  integral winds up, breaks away when the force reaches f_S, and slips to the other side
  under the (continuous) PD force with the integral's force frozen. A symmetric cycle has
  a* = (f_S − f_C)(1 + q)/(2 k_p), q = exp(−π ζ/√(1 − ζ²)) the overshoot of the slip,
  ζ = (k_d + b)/(2√(k_p m)), and period 2(T_stick + π/ω_d). Valid for p ≪ 1 (the
  sampling neglected), slow wind-up (T_stick ≫ π/ω_d, small p_i), 0 < ζ < 1, k = 0;
  the exact sampled cycle is measured by ``fs.analysis.hunting_cycle`` (notebook 06, 07).
  Pure sympy.
"""

from __future__ import annotations

from functools import cache
from typing import TypedDict

import sympy as sp

from . import ch2_piecewise_map as ch2
from .ch6_latency import affine_fixed_point, cubic_jury_margins, period_piece
from .spec import EXACT, Accuracy, Domain, formula_table, sym

__all__ = [
    "derive_pid_map",
    "derive_pid_fixed_point",
    "derive_pid_characteristic_polynomial",
    "derive_pid_jury_margins",
    "derive_pid_stability_region",
    "derive_pid_latency_map",
    "derive_pid_latency_characteristic_polynomial",
    "derive_hunting_cycle",
    "derive_hunting_quasi_static",
    "FORMULAS",
]

m, k_p, k_d, k_i, t_s, f_C, p, psi, d, p_i, rho = (
    sym(n) for n in ("m", "k_p", "k_d", "k_i", "t_s", "f_C", "p", "psi", "d", "p_i", "rho")
)
f_S, b, delta, r_S = (sym(n) for n in ("f_S", "b", "delta", "r_S"))
lam = sp.Symbol("lambda")
x_j, v_j = sp.symbols("x_j v_j", real=True)
integral_prev = sp.Symbol("I_jm1", real=True)  # I_{j-1}
f_held = sp.Symbol("f_jm1", real=True)
s = ch2.s

_GROUPS = {k_p: p * m / t_s**2, f_C: psi * m / t_s**2, k_d: d * m / t_s, k_i: p_i * m / t_s**3}


def _law() -> tuple[sp.Expr, sp.Expr]:
    """(I_j, f_u,j) from the state: the integral including the new sample, then the force."""
    integral = integral_prev + t_s * x_j
    return integral, -k_p * x_j - k_d * v_j - k_i * integral


@cache
def derive_pid_map() -> tuple[sp.Matrix, sp.Matrix]:
    """(M, m_f) of Z_{j+1} = M Z_j − m_f s, Z = (x_j, v_j, I_{j−1}), in p, d, p_i, t_s, m."""
    integral, force = _law()
    x_end, v_end = period_piece(x_j, v_j, force, t_s)
    Z_next = sp.Matrix([x_end, v_end, integral])
    Z = sp.Matrix([x_j, v_j, integral_prev])
    M = Z_next.jacobian(Z)
    friction = -Z_next.diff(s)
    assert (Z_next - (M * Z - friction * s)).applyfunc(sp.simplify) == sp.zeros(3, 1)
    return M.subs(_GROUPS).applyfunc(sp.simplify), friction.subs(_GROUPS).applyfunc(sp.simplify)


@cache
def derive_pid_fixed_point() -> sp.Matrix:
    """Fixed point for fixed s: (0, 0, −s psi/p_i t_s) = (0, 0, −s f_C/k_i), x = 0."""
    return affine_fixed_point(*derive_pid_map(), "X V J")


@cache
def derive_pid_characteristic_polynomial() -> sp.Expr:
    """det(λI − M), monic cubic in λ with coefficients in p, d, p_i."""
    M, _ = derive_pid_map()
    return sp.collect(sp.expand(M.charpoly(lam).as_expr()), lam)


@cache
def derive_pid_jury_margins() -> sp.Matrix:
    """The six Jury margins of the PID cubic (stable iff all > 0)."""
    return cubic_jury_margins(derive_pid_characteristic_polynomial())


class PIDStabilityRegion(TypedDict):
    """``derive_pid_stability_region``'s result."""

    d_lower: sp.Expr
    d_upper: sp.Expr
    p_i_upper: sp.Expr
    p_i_supremum: sp.Expr
    fifth_margin_parts: tuple[sp.Expr, sp.Expr]


@cache
def derive_pid_stability_region() -> PIDStabilityRegion:
    """The PID stability region in closed form, from the Jury margins.

    P(1) = p_i > 0; −P(−1) = 4 (2 − d) > 0; 1 + a0 = d − p/2 > 0; 1 − a0 = (p + 4 − 2d)/2
    (implied by d < 2); the fifth margin is linear in p_i with both coefficients positive
    inside these bounds (implied); the sixth is linear in p_i and gives
    p_i < 2p (2d − p)/(p + 4 − 2d). Its supremum over d < 2 (it increases with d) is
    2 (4 − p). Returns a dict: ``"d_lower"`` (p/2), ``"d_upper"`` (2), ``"p_i_upper"``
    (a function of p, d), ``"p_i_supremum"`` (of p), and ``"fifth_margin_parts"`` (the
    coefficient of p_i and the rest, factored).
    """
    J = derive_pid_jury_margins()
    assert sp.simplify(J[0] - p_i) == 0
    (d_upper,) = sp.solve(J[1], d)
    (d_lower,) = sp.solve(J[3], d)
    (d_implied,) = sp.solve(J[2], d)
    assert sp.simplify(d_implied - d_upper - p / 2) == 0  # 2 + p/2 > 2: implied by d < 2
    fifth = sp.Poly(sp.expand(4 * J[4]), p_i)
    assert fifth.degree() == 1
    slope, rest = (sp.factor(c) for c in fifth.all_coeffs())
    sixth = sp.Poly(sp.expand(4 * J[5]), p_i)
    assert sixth.degree() == 1
    a, b = sixth.all_coeffs()  # a p_i + b > 0 with a < 0 where p + 4 − 2d > 0
    p_i_upper = sp.factor(-b / a)
    supremum = sp.factor(sp.limit(p_i_upper, d, d_upper))
    # increasing in d: its derivative is 16 p/(p + 4 − 2d)² > 0
    slope_in_d = sp.factor(sp.diff(p_i_upper, d))
    assert sp.simplify(slope_in_d * (p + 4 - 2 * d) ** 2 - 16 * p) == 0
    return {
        "d_lower": d_lower,
        "d_upper": d_upper,
        "p_i_upper": p_i_upper,
        "p_i_supremum": supremum,
        "fifth_margin_parts": (slope, rest),
    }


@cache
def derive_pid_latency_map() -> sp.Matrix:
    """M of the PID loop with latency ρ t_s, Z = (x_j, v_j, I_{j−1}, f_{j−1}), scaled state
    (x, t_s v, I/t_s, t_s² f/m) so that M depends on p, d, p_i, ρ only."""
    integral, force = _law()
    x_mid, v_mid = period_piece(x_j, v_j, f_held, rho * t_s)
    x_end, v_end = period_piece(x_mid, v_mid, force, (1 - rho) * t_s)
    Z_next = sp.Matrix([x_end, v_end, integral, force])
    Z = sp.Matrix([x_j, v_j, integral_prev, f_held])
    M = Z_next.jacobian(Z).subs(_GROUPS)
    T = sp.diag(1, t_s, 1 / t_s, t_s**2 / m)
    scaled = (T * M * T.inv()).applyfunc(sp.simplify)
    assert not scaled.free_symbols & {m, t_s}
    return scaled


@cache
def derive_pid_latency_characteristic_polynomial() -> sp.Expr:
    """det(λI − M) of the PID loop with latency: a monic quartic in λ (p, d, p_i, ρ)."""
    return sp.collect(sp.expand(derive_pid_latency_map().charpoly(lam).as_expr()), lam)


@cache
def derive_hunting_cycle(slip_friction: sp.Expr = f_C) -> dict[str, sp.Expr]:
    """The symmetric quasi-static hunting cycle in physical units, for a slip against the friction
    ``slip_friction`` (f_C; f_C − f̂_C with friction compensation, ``ch7_tracking``).

    The steps of :func:`derive_hunting_quasi_static` (its docstring) before the thesis' groups:
    the slip's ``"velocity"`` (f_S − slip_friction) e^{−αt} sin(ω_d t)/(m ω_d), the
    ``"amplitude_physical"`` a*, the ``"stick_time"``, the ``"slip_time"`` π/ω_d and the
    ``"period"`` T* = 2 (stick + slip), in (m, k_p, k_d, b, k_i, f_S and the friction), with
    α = (k_d + b)/(2m), ω_d = √(k_p/m − α²). The break-away and the stick test at the turns use
    f_S: at rest the velocity (and so any compensation sgn(v)) is 0.
    """
    a, t, alpha, omega = sp.symbols("a t alpha omega_d", positive=True)
    x = sp.Function("x")
    spring = m * (alpha**2 + omega**2)  # k_p
    force_integral = f_S - spring * a
    ode = sp.Eq(m * x(t).diff(t, 2) + 2 * m * alpha * x(t).diff(t) + spring * x(t), force_integral - slip_friction)
    slip = sp.dsolve(ode, x(t), ics={x(0): -a, x(t).diff(t).subs(t, 0): 0}).rhs
    velocity = sp.factor(sp.simplify(slip.diff(t)))
    assert sp.simplify(velocity - (f_S - slip_friction) * sp.exp(-alpha * t) * sp.sin(omega * t) / (m * omega)) == 0
    x_end = sp.simplify(slip.subs(t, sp.pi / omega))
    (amplitude,) = sp.solve(sp.Eq(x_end, a), a)
    # stuck at +a: -k_p a + F_I - k_i a T = -f_S
    T = sp.Symbol("T", positive=True)
    (stick,) = sp.solve(sp.Eq(-spring * a + force_integral - k_i * a * T, -f_S), T)
    period = 2 * (stick + sp.pi / omega)
    to_physical = {alpha: (k_d + b) / (2 * m), omega: sp.sqrt(k_p / m - (k_d + b) ** 2 / (4 * m**2))}
    return {
        "velocity": velocity,
        "amplitude_physical": sp.simplify(amplitude.subs(to_physical)),
        "stick_time": sp.simplify(stick.subs(a, amplitude).subs(to_physical)),
        "period": period.subs(a, amplitude).subs(to_physical),
        "slip_time": (sp.pi / omega).subs(to_physical),
    }


def derive_hunting_quasi_static() -> dict[str, sp.Expr]:
    """The symmetric hunting cycle of PID control with stiction, quasi-static and continuous.

    Slip from rest at x = −a (to the right): the held force k_p a + F_I has just reached
    f_S, so the integral's force is F_I = f_S − k_p a, frozen during the slip, and
    m x'' + (k_d + b) x' + k_p x = F_I − f_C, written with k_d + b = 2 m α,
    k_p = m (α² + ω_d²) (underdamped). dsolve gives x(t); the velocity is
    (f_S − f_C) e^{−αt} sin(ω_d t)/(m ω_d) > 0 up to t = π/ω_d, where the slip ends at x_1.
    Symmetry x_1 = a gives a*. Stuck at +a the force −k_p a + F_I (|.| <= f_S: it sticks)
    changes at the rate −k_i a (dI/dt = a) until it reaches −f_S: T_stick. One period is two
    slips and two sticks (:func:`derive_hunting_cycle`).

    Returns a dict of dimensionless results, ζ = (d + δ)/(2√p): ``"amplitude"`` a* [m]
    in (p, d, delta, psi, r_S), ``"period"`` T*/t_s [1] in (p, d, delta, p_i, r_S), and the
    steps ``"velocity"`` (the slip's v(t)), ``"amplitude_physical"``, ``"stick_time"``.
    """
    cycle = derive_hunting_cycle(f_C)
    amplitude_physical = cycle["amplitude_physical"]
    # to the thesis' groups p, d, delta, p_i
    groups = {k_p: p * m / t_s**2, k_d: d * m / t_s, b: delta * m / t_s, k_i: p_i * m / t_s**3, f_S: r_S * f_C}
    amp = _in_stiction_excess(sp.simplify(amplitude_physical.subs(groups).subs(f_C, psi * m / t_s**2)))
    assert not amp.free_symbols & {m, t_s, f_C}
    per = _in_stiction_excess(sp.simplify(cycle["period"].subs(groups) / t_s))
    assert not per.free_symbols & {m, t_s, f_C}
    return {
        "amplitude": amp,
        "period": per,
        "velocity": cycle["velocity"],
        "amplitude_physical": amplitude_physical,
        "stick_time": cycle["stick_time"],
    }


def _in_stiction_excess(expr: sp.Expr) -> sp.Expr:
    """``expr`` written in r_S - 1, formed once: the expanded sums cancel as r_S -> 1."""
    excess = sp.Dummy("excess")
    numerator, denominator = sp.fraction(sp.together(expr.subs(r_S, 1 + excess)))
    collected = (
        sp.factor_terms(sp.collect(sp.expand_mul(numerator), excess))
        / sp.factor_terms(sp.collect(sp.expand_mul(denominator), excess))
    ).subs(excess, r_S - 1)
    assert sp.simplify(collected - expr) == 0
    return collected


def _hunting(key: str) -> sp.Expr:
    return derive_hunting_quasi_static()[key]


def _coefficients() -> sp.Matrix:
    return sp.Matrix(sp.Poly(derive_pid_characteristic_polynomial(), lam).all_coeffs())


def _p_i_upper() -> sp.Expr:
    return derive_pid_stability_region()["p_i_upper"]


_GAINS = {"d": Domain("nonnegative"), "p_i": Domain("nonnegative")}
_HUNTING_DOMAINS = {
    "d": Domain("nonnegative"),
    "delta": Domain("nonnegative"),
    "r_S": Domain("open", 1.0, float("inf")),
}
_HUNTING_VALIDITY = (
    "; valid for p << 1, slow wind-up (small p_i), zeta = (d + delta)/(2 sqrt(p)) < 1 (no real value beyond), k = 0"
)

FORMULAS = formula_table(
    # name, build, args, result, latex_name, description[, fields of this row]
    (
        "pid_map",
        lambda: derive_pid_map()[0].subs(t_s, 1).subs(m, 1),
        ("p", "d", "p_i"),
        "M [1]",
        r"\mathbf{M}_{\mathrm{PID}}",
        "Frictionless one-period map of sampled PID control in the state (x_j, v_j, I_{j-1}) "
        "with m = t_s = 1 (scaled units)",
    ),
    (
        "pid_characteristic_coefficients",
        _coefficients,
        ("p", "d", "p_i"),
        "(1, a2, a1, a0) [1]",
        r"\mathbf{a}_{\mathrm{PID}}",
        "Coefficients (highest power first) of the characteristic cubic of sampled PID control",
    ),
    (
        "pid_jury_margins",
        derive_pid_jury_margins,
        ("p", "d", "p_i"),
        "margins [1]",
        r"\mathbf{J}_{\mathrm{PID}}",
        "Jury margins of sampled PID control: Schur stable iff all six are > 0",
    ),
    (
        "pid_integral_gain_limit",
        _p_i_upper,
        ("p", "d"),
        "p_i,max [1]",
        r"p_{i,\max}",
        "Largest stable integral gain 2p(2d - p)/(p + 4 - 2d) of sampled PID control (meaningful for p/2 < d < 2)",
        {"domains": {"d": Domain("nonnegative")}},
    ),
    (
        "pid_latency_map",
        derive_pid_latency_map,
        ("p", "d", "p_i", "rho"),
        "M [1]",
        r"\mathbf{M}_{\mathrm{PID},\rho}",
        "Frictionless one-period map of PID control with latency rho t_s in the scaled state "
        "(x_j, t_s v_j, I_{j-1}/t_s, t_s^2 f_{j-1}/m)",
        {
            "equation": "derived here (beyond the thesis: integral action with latency)",
            "domains": {**_GAINS, "rho": Domain("closed", 0.0, 1.0)},
        },
    ),
    *(
        (
            f"hunting_{key}_quasi_static",
            lambda key=key: _hunting(key),
            args,
            result,
            latex,
            text + _HUNTING_VALIDITY,
            {
                "equation": "derived here (beyond the thesis: quasi-static continuous-time hunting)",
                "domains": _HUNTING_DOMAINS,
                "accuracy": Accuracy(checks=("06: quasi-static cycle within 12 % of the exact one",)),
            },
        )
        for key, args, result, latex, text in (
            (
                "amplitude",
                ("p", "d", "delta", "psi", "r_S"),
                "a* [m (rad)]",
                r"a^*",
                "Hunting amplitude (f_S - f_C)(1 + q)/(2 k_p) of PID control with stiction, q the slip's "
                "overshoot exp(-pi zeta/sqrt(1 - zeta^2))",
            ),
            (
                "period",
                ("p", "d", "delta", "p_i", "r_S"),
                "T*/t_s [1]",
                r"T^*/t_s",
                "Hunting period over t_s of PID control with stiction: two wind-up sticks and two slips",
            ),
        )
    ),
    equation="derived here (beyond the thesis: integral action)",
    accuracy=EXACT,
    domains=_GAINS,
)
