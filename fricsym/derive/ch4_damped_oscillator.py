"""Ch. 4 Continuous damped oscillator with dry friction (derived here for Ch. 4).

m ẍ ∓ c ẋ + k x + f_C sgn(ẋ) = 0   (upper sign: negative damping),
ζ = c/(2 m ω_n), ω_n = √(k/m), f0 = f_C/k.

With s = sgn(ẋ) fixed the motion is a damped (or, for negative damping, growing) vibration
about the centre −s f0. With σ = ±ζ ω_n (+ for negative damping: the growth rate) and
ω_d = ω_n √(1 − ζ²), ``dsolve`` gives the arcs y = x + s f0 = e^{σt}(C1 sin ω_d t + C2 cos ω_d t),
from which this module derives

* the half-cycle map of the peak amplitudes A_{n+1} = q (A_n − f0) − f0, q = e^{σπ/ω_d}
  = exp(±πζ/√(1 − ζ²)), and the stick band |x| ≤ f0 at v = 0;
* the peak sequence (``rsolve``), its fixed point — for negative damping the unstable limit
  cycle A* = f0 coth(πζ/(2√(1 − ζ²))) — and the number of half cycles to the stop;
* the invariant |Z| e^{−σt}, Z = y + i(v − σy)/ω_d, and the equivalent peak of any (x0, v0);
* the application to the sampled system: the equivalent continuous models (eigenvalue
  matching σ = ln(1 + p/2)/(2 t_s), ω_d = θ/t_s; Colgate damping c = k_p t_s/2, ζ = √p/4)
  and the critical initial position each predicts.

Pure sympy.
"""

from __future__ import annotations

from functools import cache

import sympy as sp

from .spec import EXACT, Accuracy, Bound, Domain, formula_table, sym

__all__ = [
    "derive_arc",
    "derive_centre",
    "derive_stick_band",
    "derive_half_cycle_map",
    "derive_half_cycle_growth",
    "derive_peak_sequence",
    "derive_limit_cycle",
    "derive_half_cycles_to_stop",
    "derive_undamped_peak_sequence",
    "derive_invariant",
    "derive_equivalent_peak",
    "derive_eigenvalue_model",
    "derive_colgate_model",
    "derive_critical_position_eigenvalue_model",
    "derive_critical_position_colgate_model",
    "FORMULAS",
]

t = sp.Symbol("t", real=True)
tau = sp.Symbol("tau", nonnegative=True)
n = sp.Symbol("n", integer=True, nonnegative=True)
s = sp.Symbol("s", real=True)  # direction of motion, ±1
sigma = sp.Symbol("sigma", real=True)  # growth rate: +ζω_n negative damping, −ζω_n positive
omega_d = sp.Symbol("omega_d", positive=True)
x0, v0, y0 = sp.symbols("x_0 v_0 y_0", real=True)
q = sp.Symbol("q", positive=True)
A0 = sp.Symbol("A_0", positive=True)
A_star = sp.Symbol("A^*", real=True)
m, k, f_C, k_p, t_s = (sym(name) for name in ("m", "k", "f_C", "k_p", "t_s"))
zeta, omega_n, f0, A, p, psi = (sym(name) for name in ("zeta", "omega_n", "f0", "A", "p", "psi"))

#: σ and ω_d in terms of ζ and ω_n (upper sign: negative damping)
NEGATIVE_DAMPING = {sigma: zeta * omega_n, omega_d: omega_n * sp.sqrt(1 - zeta**2)}
POSITIVE_DAMPING = {sigma: -zeta * omega_n, omega_d: omega_n * sp.sqrt(1 - zeta**2)}


@cache
def derive_centre() -> sp.Expr:
    """Equilibrium of the arc with direction s: x = −s f0 (k x + s f_C = 0, f0 = f_C/k)."""
    x = sp.Symbol("x", real=True)
    return sp.solve(sp.Eq(k * x + s * f_C, 0), x)[0].subs(f_C, f0 * k)


@cache
def derive_arc() -> tuple[sp.Expr, sp.Expr]:
    """x(t), v(t) on one arc from (x0, v0) at t = 0 with direction s (``dsolve``).

    The ODE is written with the characteristic roots σ ± iω_d, i.e. ẍ − 2σẋ + (σ² + ω_d²)
    (x + s f0) = 0; substitute :data:`NEGATIVE_DAMPING` or :data:`POSITIVE_DAMPING`.
    """
    y = sp.Function("y")
    ode = sp.Eq(y(t).diff(t, 2) - 2 * sigma * y(t).diff(t) + (sigma**2 + omega_d**2) * y(t), 0)
    general = sp.dsolve(ode, y(t), hint="nth_linear_constant_coeff_homogeneous").rhs
    centre = derive_centre()
    C1, C2 = sp.symbols("C1 C2")
    x_general = centre + general
    constants = sp.solve([x_general.subs(t, 0) - x0, x_general.diff(t).subs(t, 0) - v0], [C1, C2], dict=True)[0]
    x_arc = sp.collect(sp.expand(x_general.subs(constants)), sp.exp(sigma * t))
    return x_arc, sp.collect(sp.expand(x_arc.diff(t)), sp.exp(sigma * t))


@cache
def derive_stick_band() -> sp.Interval:
    """At v = 0 the body sticks iff the spring force is within the friction: |x| <= f0."""
    x = sp.Symbol("x", real=True)
    return sp.solve_univariate_inequality(k * sp.Abs(x) <= f0 * k, x, relational=False)


@cache
def derive_half_cycle_map() -> tuple[sp.Expr, sp.Expr]:
    """A_{n+1}(A_n) and the half period: from the peak x = A_n > f0 (v = 0, s = −1) to the next
    velocity zero at t = π/ω_d, where x = −A_{n+1}."""
    x_arc, v_arc = derive_arc()
    from_peak = {x0: A, v0: 0, s: -1}
    zeros = [r for r in sp.solve(sp.simplify(v_arc.subs(from_peak)), t) if r.is_positive]
    half_period = min(zeros, key=lambda r: r / (sp.pi / omega_d))
    A_next = sp.simplify(-x_arc.subs(from_peak).subs(t, half_period))
    return A_next, half_period


@cache
def derive_half_cycle_growth(negative_damping: bool = True) -> sp.Expr:
    """q: the distance to the centre grows (q > 1) or shrinks (q < 1) by q per half cycle.

    Read off from A_{n+1} = q (A_n − f0) − f0; q = exp(±πζ/√(1 − ζ²)).
    """
    A_next, _ = derive_half_cycle_map()
    growth = sp.simplify(sp.diff(A_next, A))
    assert sp.simplify(A_next - (growth * (A - f0) - f0)) == 0
    return sp.simplify(growth.subs(NEGATIVE_DAMPING if negative_damping else POSITIVE_DAMPING))


@cache
def derive_peak_sequence() -> sp.Expr:
    """A_n = A* + q^n (A_0 − A*) from ``rsolve`` of A_{n+1} = q (A_n − f0) − f0."""
    A_seq = sp.Function("A")
    solution = sp.rsolve(A_seq(n + 1) - q * (A_seq(n) - f0) + f0, A_seq(n), {A_seq(0): A0})
    return sp.simplify(solution)


@cache
def derive_limit_cycle(negative_damping: bool = True) -> tuple[sp.Expr, sp.Expr]:
    """Fixed point of the peak map, A* = f0 (q + 1)/(q − 1) = f0 coth(ln q/2).

    Negative damping: A* = f0 coth(πζ/(2√(1 − ζ²))) > f0, the unstable limit cycle. Positive
    damping: A* < 0 (no cycle, every motion stops). Returns (A* in q, A* in ζ).
    """
    fixed = sp.solve(sp.Eq(q * (A - f0) - f0, A), A)[0]
    log_q = sp.Symbol("log_q", real=True)
    as_coth = sp.simplify(fixed.subs(q, sp.exp(log_q))).rewrite(sp.coth)
    growth = derive_half_cycle_growth(negative_damping)
    in_zeta = as_coth.subs(log_q, sp.expand_log(sp.log(growth), force=True))
    return fixed, sp.simplify(in_zeta)


@cache
def derive_half_cycles_to_stop() -> sp.Expr:
    """n where the peak sequence reaches the stick band, A_n = f0, from A_0 > f0.

    n = ln((A* − f0)/(A* − A0))/ln q, for both signs of damping (A0 < A* if q > 1; A* < 0 if
    q < 1); the number of half cycles to the stop is its ceiling (the first A_n <= f0).
    """
    sequence = derive_peak_sequence()
    fixed, _ = derive_limit_cycle()
    n_real = sp.Symbol("n_real", positive=True)
    roots = sp.solve(sp.Eq(sequence.subs(n, n_real), f0), n_real)
    assert len(roots) == 1
    in_A_star = sp.log((A_star - f0) / (A_star - A0)) / sp.log(q)
    check = sp.simplify(sp.expand_log(roots[0] - in_A_star.subs(A_star, fixed), force=True))
    assert check == 0 or sp.simplify(sp.exp(check * sp.log(q))) == 1
    return in_A_star


@cache
def derive_undamped_peak_sequence() -> tuple[sp.Expr, sp.Expr]:
    """ζ = 0: the limit q → 1 of the peak sequence, A_n = A0 − 2 n f0 (the linear envelope),
    and the half cycles to the stop n = (A0 − f0)/(2 f0) (ceiling)."""
    linear = sp.simplify(sp.limit(derive_peak_sequence(), q, 1))
    n_real = sp.Symbol("n_real", positive=True)
    return linear, sp.solve(sp.Eq(linear.subs(n, n_real), f0), n_real)[0]


@cache
def derive_invariant() -> tuple[sp.Expr, sp.Expr]:
    """|Z|² e^{−2σt}, Z = y + i(v − σy)/ω_d, y = x + s f0, is constant on an arc.

    Returns (invariant along the arc as a function of the initial state, its value at a
    velocity zero in terms of y there): |Z|² = y² ω_n²/ω_d² at v = 0 (ω_n² = σ² + ω_d²).
    """
    x_arc, v_arc = derive_arc()
    y_arc = x_arc + s * f0
    re_Z, im_Z = y_arc, (v_arc - sigma * y_arc) / omega_d
    invariant = sp.expand(sp.trigsimp(sp.expand((re_Z**2 + im_Z**2) * sp.exp(-2 * sigma * t))))
    assert not invariant.has(t)
    y_at_zero = sp.Symbol("y", real=True)
    at_velocity_zero = sp.simplify(y_at_zero**2 + (0 - sigma * y_at_zero) ** 2 / omega_d**2)
    return invariant, at_velocity_zero


@cache
def derive_equivalent_peak() -> tuple[sp.Expr, sp.Expr, sp.Expr]:
    """Equivalent peak of a state (y0 = x0 + s f0, v0) on an arc with direction s.

    The arc through (y0, v0) left its previous (possibly virtual) velocity zero — a peak at
    x = −s A_eq, |y_p| = A_eq − f0 — a time τ ago: y = −s |y_p| e^{στ}(cos ω_dτ − (σ/ω_d) sin ω_dτ).
    Solving the two state equations for Y sin ω_dτ and Y cos ω_dτ (Y = |y_p| e^{στ}) gives
    Y = |Z0| ω_d/ω_n (the invariant) and ω_dτ = atan2(Y sin, Y cos) ∈ [0, π].
    Returns (A_eq, τ, Y) in y0, v0, s, σ, ω_d, f0.
    """
    Y_sin, Y_cos = sp.symbols("Y_sin Y_cos", real=True)
    y_from_peak = -s * (Y_cos - sigma / omega_d * Y_sin)
    # derivative of −s|y_p| e^{στ}(cos − (σ/ω_d) sin) is s|y_p| e^{στ} (ω_n²/ω_d) sin ω_dτ
    v_from_peak = s * (sigma**2 + omega_d**2) / omega_d * Y_sin
    solution = sp.solve([y_from_peak - y0, v_from_peak - v0], [Y_sin, Y_cos], dict=True)[0]
    # s² = 1
    Y_sin_value = sp.simplify(solution[Y_sin].subs(s**2, 1))
    Y_cos_value = sp.simplify(solution[Y_cos].subs(s**2, 1))
    Y = sp.sqrt(sp.factor(sp.expand((Y_sin_value**2 + Y_cos_value**2).subs(s**2, 1))))
    # 1/s = s for s = ±1
    elapsed = sp.atan2(Y_sin_value.xreplace({1 / s: s}), Y_cos_value.xreplace({1 / s: s})) / omega_d
    return f0 + Y * sp.exp(-sigma * elapsed), elapsed, Y


@cache
def derive_eigenvalue_model() -> tuple[sp.Expr, sp.Expr, sp.Expr, sp.Expr]:
    """(σ, ω_d, ζ) of the continuous model matched to the eigenvalues λ = e^{(σ ± iω_d) t_s} of W.

    |λ|² = det W = 1 + p/2 and θ = arg λ (``fricsym.derive.ch2_piecewise_map.derive_map``).
    """
    from .ch2_piecewise_map import derive_map
    from .ch3_sampled_oscillator import derive_dominant_angle, log1p_form

    W, _ = derive_map()
    det, trace = sp.simplify(W.det()), sp.simplify(W.trace())
    growth = log1p_form(sp.log(det)) / (2 * t_s)  # |λ| = e^{σ t_s}; log1p: exact as p → 0
    theta = derive_dominant_angle()  # atan2 of the eigenvalue's parts: arccos near 1 loses digits
    assert sp.simplify(sp.cos(theta) - trace / (2 * sp.sqrt(det))) == 0
    frequency = theta / t_s
    damping_ratio = sp.simplify(growth / sp.sqrt(growth**2 + frequency**2))
    return growth, frequency, damping_ratio, theta


@cache
def derive_colgate_model() -> sp.Expr:
    """ζ of negative damping c = k_p t_s/2 with k = k_p: ζ = √p/4."""
    damping_ratio = (k_p * t_s / 2) / (2 * m * sp.sqrt(k_p / m))
    return sp.simplify(damping_ratio.subs(k_p, p * m / t_s**2))


def _limit_cycle_in(ratio_sigma_over_omega_d: sp.Expr) -> sp.Expr:
    """A* = f0 coth(π σ/(2 ω_d)) with f0 = psi/p (the centres of the sampled map)."""
    fixed, _ = derive_limit_cycle()
    return sp.simplify(fixed.subs(q, sp.exp(sp.pi * ratio_sigma_over_omega_d)).rewrite(sp.coth)).subs(f0, psi / p)


@cache
def derive_critical_position_eigenvalue_model() -> sp.Expr:
    """x0_crit = f0 coth(π ln(1 + p/2)/(4θ)) of the eigenvalue-matched model (f0 = psi/p)."""
    growth, frequency, _, _ = derive_eigenvalue_model()
    return sp.simplify(_limit_cycle_in(sp.simplify(growth / frequency)))


@cache
def derive_critical_position_colgate_model() -> sp.Expr:
    """x0_crit = f0 coth(π ζ/(2√(1 − ζ²))), ζ = √p/4, of the Colgate-damping model (p < 16)."""
    damping_ratio = derive_colgate_model()
    return sp.simplify(_limit_cycle_in(damping_ratio / sp.sqrt(1 - damping_ratio**2)))


def _growth_negative() -> sp.Expr:
    return derive_half_cycle_growth(True)


def _limit_cycle_amplitude() -> sp.Expr:
    """A* with coth(u) written 1/tanh(u): the numeric printer's (e^u + e^-u)/(e^u − e^-u) cancels as u → 0."""
    return derive_limit_cycle(True)[1].replace(sp.coth, lambda u: 1 / sp.tanh(u))


def _in_spec_symbols(expr: sp.Expr) -> sp.Expr:
    """The peak sequences in the spec's symbols (n, q, phi0 for A_0) for the numeric layer."""
    return expr.subs({n: sym("n"), q: sym("q"), A0: sym("phi0")})


def _peak_sequence() -> sp.Expr:
    """A_n = A_0 q^n − f0 (q + 1)(q^n − 1)/(q − 1), with q^n − 1 = expm1(n ln q): the solved form
    A* + q^n (A_0 − A*) cancels where f0 ≫ A_0 and where q → 1."""
    from sympy.codegen.cfunctions import expm1

    solved = derive_peak_sequence()
    accurate = A0 * q**n - f0 * (q + 1) * expm1(n * sp.log(q)) / (q - 1)
    assert sp.simplify(accurate.rewrite(sp.exp) - solved) == 0
    return _in_spec_symbols(accurate)


def _undamped_peak_sequence() -> sp.Expr:
    return _in_spec_symbols(derive_undamped_peak_sequence()[0])


_ZETA = {"zeta": Domain("open", 0.0, 1.0)}
_GAIN = {"p": Domain("open", 0.0, 16.0), "psi": Domain("nonnegative")}

# as estimates of the sampled loop's boundary (v0 = 0), measured by tests/test_formula_accuracy.py;
# the eigenvalue model is the peak map's coth form, the Colgate model is low for every p
EIGENVALUE_MODEL_ACCURACY = Accuracy("boundary", (Bound("p", 0, 0.1, -2.0e-5, 0.0), Bound("p", 0, 2, -8.9e-4, 1.45e-3)))
COLGATE_MODEL_ACCURACY = Accuracy("boundary", (Bound("p", 0, 0.1, -1.24e-2, 0.0), Bound("p", 0, 4, -0.306, 0.0)))

FORMULAS = formula_table(
    # name, build, args, result, latex_name, description[, fields of this row]
    (
        "continuous_half_cycle_growth",
        _growth_negative,
        ("zeta",),
        "q [1]",
        "q",
        "q = exp(pi zeta/sqrt(1 - zeta^2)): growth of the distance to the centre per half "
        "cycle with negative damping (1/q with positive damping)",
        {"domains": _ZETA},
    ),
    (
        "continuous_limit_cycle_amplitude",
        _limit_cycle_amplitude,
        ("f0", "zeta"),
        "A* [m (rad)]",
        "A^*",
        "Unstable limit cycle A* = f0 coth(pi zeta/(2 sqrt(1 - zeta^2))) of the negatively "
        "damped oscillator with dry friction",
        {"domains": _ZETA},
    ),
    (
        "continuous_peak_sequence",
        _peak_sequence,
        ("n", "q", "phi0", "f0"),
        "A_n [m (rad)]",
        "A_n",
        "Peak magnitude A_n = A* + q^n (A_0 - A*) after n half cycles (rsolve of the peak map; "
        "q > 1 negative, q < 1 positive damping; n may be continuous: the envelope)",
        {"domains": {"n": Domain("nonnegative"), "q": Domain("positive"), "phi0": Domain("positive")}},
    ),
    (
        "continuous_peak_sequence_undamped",
        _undamped_peak_sequence,
        ("n", "phi0", "f0"),
        "A_n [m (rad)]",
        "A_n",
        "zeta = 0: A_n = A_0 - 2 n f0, the linear envelope (limit q -> 1 of the peak sequence)",
        {"equation": "§4.2, Thesis Eq. (2.26)", "domains": {"n": Domain("nonnegative"), "phi0": Domain("positive")}},
    ),
    equation="derived here for §4.2",
    accuracy=EXACT,
) + formula_table(
    (
        "critical_initial_position_eigenvalue_model",
        derive_critical_position_eigenvalue_model,
        ("p", "psi"),
        "x0_crit [m (rad)]",
        r"x_{0,\mathrm{crit}}^{\lambda}",
        "x0_crit of the continuous model matched to the eigenvalues of W "
        "(sigma = ln(1 + p/2)/(2 t_s), omega_d = theta/t_s)",
        {"public": False, "accuracy": EIGENVALUE_MODEL_ACCURACY},
    ),
    (
        "critical_initial_position_colgate_model",
        derive_critical_position_colgate_model,
        ("p", "psi"),
        "x0_crit [m (rad)]",
        r"x_{0,\mathrm{crit}}^{\mathrm{C}}",
        "x0_crit of the continuous model with the Colgate negative damping c = k_p t_s/2 (zeta = sqrt(p)/4)",
        {"public": False, "accuracy": COLGATE_MODEL_ACCURACY},
    ),
    equation="derived here for §4.3",
    accuracy=EXACT,
    domains=_GAIN,
)
