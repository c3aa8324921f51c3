"""Ch. 5 Sampled-data oscillator with viscous damping and dry friction (derived here for Ch. 5).

m ẍ + b ẋ + f_C sgn(ẋ) = f_u(t_j) on [t_j, t_j + t_s),   f_u = −k_p x(t_j)

With the direction of motion s fixed over a period the equation is linear with a constant
right-hand side. It is integrated here with ``dsolve`` (not ``Matrix.exp``), evaluated at
t_j + t_s, and the map z_{j+1} = W_b z_j − w_b s, z = (x, v), is read off as a Jacobian, in
the dimensionless groups δ = b t_s/m, p = k_p t_s²/m, psi = f_C t_s²/m. From it:

* the frictionless stability region (Jury/Schur conditions): the Neimark–Sacker boundary
  det W_b = 1, p_NS(δ), the flip boundary λ = −1, p_flip(δ), their crossing, and the
  leading-order (Colgate) condition b > k_p t_s/2;
* the combined effect of friction and damping: the peak-map critical initial position
  f0 (q_b + 1)/(q_b − 1), q_b = |λ_b|^{π/θ_b}, and its describing-function (passivity)
  variant;
* the phase-resolved peak map: the exact effect of a reversal that falls inside a sampling
  period (the partial-period friction response g(σ), the reversal fraction τ*/t_s, the
  complex coordinate Z = y_x + γ y_v in which W_b is the multiplication by λ_b, and the
  complex jump factor e(φ) with e(0) = e(1) = 1), from which the critical initial position
  becomes a discounted sum of phase-resolved friction decrements;
* PD control f_u = −k_p x_j − k_d v_j (d = k_d t_s/m) with viscous damping, with and without
  the unit delay: characteristic polynomials and their Schur (Jury) conditions.

The closed forms contain δ − 1 + e^{−δ} and e^δ − 1 − δ, which cancel for small δ; besides
the closed forms (rewritten with expm1 so that large δ does not overflow) this module
publishes their Taylor/Laurent polynomials in δ, and ``fricsym.formulas.ch5`` switches
between the two. Pure sympy.
"""

from __future__ import annotations

from collections.abc import Callable
from functools import cache
from typing import TypedDict

import sympy as sp
from sympy.codegen.cfunctions import expm1, log1p
from sympy.functions.elementary.hyperbolic import HyperbolicFunction

from .ch2_piecewise_map import read_off_period_map
from .spec import EXACT, Accuracy, Bound, Domain, FormulaSpec, sym

__all__ = [
    "derive_piece_solution",
    "derive_one_period_map",
    "derive_damped_map",
    "derive_fixed_point",
    "derive_reversal_time",
    "derive_undamped_limit",
    "derive_characteristic_polynomial",
    "derive_neimark_sacker_gain",
    "derive_neimark_sacker_series",
    "derive_flip_gain",
    "derive_flip_gain_series",
    "derive_schur_margins",
    "derive_colgate_condition",
    "derive_boundary_crossing",
    "derive_peak_map_fixed_point",
    "derive_critical_position_damped",
    "derive_effective_viscous_damping",
    "derive_critical_position_damped_passivity",
    "derive_partial_period_response",
    "derive_reversal_fraction",
    "derive_reversal_fraction_undamped",
    "derive_left_eigenvector",
    "derive_reversal_jump_factor",
    "derive_jump_factor_at_samples",
    "derive_discounted_decrement_sum",
    "derive_pd_characteristic_polynomial",
    "derive_pd_schur_margins",
    "derive_pd_delayed_gain_limit",
    "accurate_form",
    "closed_or_series",
    "SERIES_ORDER",
    "SERIES_BELOW",
    "FORMULAS",
]

t = sp.Symbol("t", real=True)
tau = sp.Symbol("tau", real=True)
x_j, v_j = sp.symbols("x_j v_j", real=True)
f_u = sp.Symbol("f_u", real=True)
s = sp.Symbol("s", real=True)  # direction of motion, ±1
lam = sp.Symbol("lambda")
q_b = sp.Symbol("q_b", positive=True)
amplitude = sp.Symbol("A_n", positive=True)
m, b, f_C, k_p, k_d, t_s = (sym(n) for n in ("m", "b", "f_C", "k_p", "k_d", "t_s"))
p, psi, delta, d, f0, omega, A = (sym(n) for n in ("p", "psi", "delta", "d", "f0", "omega", "A"))
sigma, eta = sp.Symbol("sigma", nonnegative=True), sp.Symbol("eta", real=True)
gamma, lam_b = sp.symbols("gamma lambda_b")  # complex: coordinate weight and eigenvalue of W_b
phase = sp.Symbol("phi", nonnegative=True)  # where in the period the crossing falls, 0 <= phi <= 1

#: order (exclusive, in δ) of the small-δ polynomials; enough for double precision below δ = 0.1
SERIES_ORDER = 12
#: below this δ the polynomials replace the closed forms (``SMALL_DELTA`` of ``fricsym.formulas.ch5``)
SERIES_BELOW = sp.Rational(1, 10)

_GROUPS = {b: delta * m / t_s, k_p: p * m / t_s**2, f_C: psi * m / t_s**2, k_d: d * m / t_s}


@cache
def derive_piece_solution() -> sp.Expr:
    """x(τ) of m ẍ + b ẋ = f_u − s f_C with x(0) = x_j, ẋ(0) = v_j (``dsolve``), τ = t − t_j."""
    x = sp.Function("x")
    ode = sp.Eq(m * x(tau).diff(tau, 2) + b * x(tau).diff(tau), f_u - s * f_C)
    general = sp.dsolve(ode, x(tau), hint="nth_linear_constant_coeff_undetermined_coefficients").rhs
    C1, C2 = sp.symbols("C1 C2")
    constants = sp.solve([general.subs(tau, 0) - x_j, general.diff(tau).subs(tau, 0) - v_j], [C1, C2], dict=True)
    return sp.expand(general.subs(constants[0]))


@cache
def derive_one_period_map() -> tuple[sp.Matrix, sp.Matrix, sp.Matrix]:
    """(A, B, C) with z_{j+1} = A z_j + B f_u − C s f_C, z = (x, v) (physical units)."""
    return read_off_period_map(
        derive_piece_solution(), tau, t_s, state=(x_j, v_j), force=f_u, direction=s, friction=f_C
    )


@cache
def derive_damped_map() -> tuple[sp.Matrix, sp.Matrix]:
    """W_b, w_b of z_{j+1} = W_b z_j − w_b s under f_u = −k_p x_j, in p, psi, δ, t_s."""
    A_mat, B_vec, C_vec = derive_one_period_map()
    W_b = (A_mat + B_vec * sp.Matrix([[-k_p, 0]])).subs(_GROUPS).applyfunc(sp.simplify)
    w_b = (C_vec * f_C).subs(_GROUPS).applyfunc(sp.simplify)
    return W_b, w_b


@cache
def derive_fixed_point() -> sp.Matrix:
    """Fixed point of the affine map for fixed s: (−s f0, 0) with f0 = psi/p, as with b = 0."""
    W_b, w_b = derive_damped_map()
    # z = W_b z − w_b s  ⇔  (I − W_b) z = −w_b s, solved by elimination
    return (sp.eye(2) - W_b).LUsolve(-w_b * s).applyfunc(sp.simplify)


@cache
def derive_reversal_time() -> sp.Expr:
    """τ* > 0 at which the velocity of the piece with direction s vanishes (closed form).

    τ* = (m/b) ln(1 − b v_j/(f_u − s f_C)); a stop/reversal inside the period iff 0 < τ* < t_s.
    """
    v_piece = derive_piece_solution().diff(tau)
    roots = sp.solve(sp.Eq(v_piece, 0), tau)
    assert len(roots) == 1
    return sp.simplify(roots[0])


@cache
def derive_undamped_limit() -> tuple[sp.Matrix, sp.Matrix]:
    """lim_{δ→0} of (W_b, w_b): the map W, w of Thesis Eq. (2.35)."""
    W_b, w_b = derive_damped_map()
    return W_b.applyfunc(lambda e: sp.limit(e, delta, 0)), w_b.applyfunc(lambda e: sp.limit(e, delta, 0))


@cache
def derive_characteristic_polynomial() -> sp.Expr:
    """det(λ I − W_b) = λ² − tr(W_b) λ + det(W_b), frictionless."""
    W_b, _ = derive_damped_map()
    return sp.collect(sp.expand((lam * sp.eye(2) - W_b).det()), lam)


def _trace_det() -> tuple[sp.Expr, sp.Expr]:
    W_b, _ = derive_damped_map()
    return sp.simplify(W_b.trace()), sp.simplify(W_b.det())


@cache
def derive_schur_margins() -> sp.Matrix:
    """Jury conditions of the frictionless damped map: all three > 0 iff |λ1,2| < 1.

    (1 − det W_b, P(1), P(−1)) with P the characteristic polynomial; P(1) > 0 holds for every
    p, δ > 0, so stability is decided by det W_b < 1 (Neimark–Sacker) and P(−1) > 0 (flip).
    """
    P = derive_characteristic_polynomial()
    _, det = _trace_det()
    return sp.Matrix([sp.simplify(1 - det), sp.simplify(P.subs(lam, 1)), sp.simplify(P.subs(lam, -1))])


@cache
def derive_neimark_sacker_gain() -> sp.Expr:
    """p_NS(δ): det W_b = 1 solved for p (eigenvalues on the unit circle, complex pair)."""
    _, det = _trace_det()
    roots = sp.solve(sp.Eq(det, 1), p)
    assert len(roots) == 1
    return sp.simplify(roots[0])


@cache
def derive_flip_gain() -> sp.Expr:
    """p_flip(δ): P(−1) = 0 solved for p (an eigenvalue at λ = −1), in the tanh form."""
    P = derive_characteristic_polynomial()
    roots = sp.solve(sp.Eq(P.subs(lam, -1), 0), p)
    assert len(roots) == 1
    # e^{−δ} = (1 − tanh(δ/2))/(1 + tanh(δ/2)) turns the exponentials into tanh(δ/2)
    h = sp.Symbol("h")
    as_tanh = sp.simplify(
        roots[0].rewrite(sp.exp).subs(sp.exp(delta), (1 + h) / (1 - h)).subs(sp.exp(-delta), (1 - h) / (1 + h))
    )
    result = sp.factor(sp.simplify(as_tanh)).subs(h, sp.tanh(delta / 2))
    assert sp.simplify((result - roots[0]).rewrite(sp.exp)) == 0
    return result


def _series(expr: sp.Expr, order: int = SERIES_ORDER) -> sp.Expr:
    """Taylor/Laurent polynomial of ``expr`` in δ at 0, terms below δ**order.

    Each e^{kδ} is replaced by its Taylor polynomial (exact to beyond ``order``), and the
    quotient of the resulting polynomials is divided out as power series — the same result
    as ``sympy.series`` but several times faster for these rational-exponential forms.
    """
    extra = 6

    def truncated_exp(e: sp.exp) -> sp.Expr:
        k = sp.simplify(e.args[0] / delta)
        return sum((k * delta) ** n / sp.factorial(n) for n in range(order + extra))

    # only hyperbolic functions are rewritten: ``rewrite(exp)`` of the whole expression would
    # also turn a bare 1/δ into exp(−log δ)
    exponential_form = expr.replace(lambda e: isinstance(e, HyperbolicFunction), lambda e: e.rewrite(sp.exp))
    polynomial_form = exponential_form.replace(lambda e: isinstance(e, sp.exp), truncated_exp)
    numerator, denominator = (sp.Poly(sp.expand(part), delta) for part in sp.fraction(sp.together(polynomial_form)))
    low_num = min(mon[0] for mon in numerator.monoms())
    low_den = min(mon[0] for mon in denominator.monoms())
    shift = low_num - low_den
    n_terms = order - shift
    assert n_terms <= extra + order - 2, "truncated exponentials too short for this order"
    num = [numerator.coeff_monomial(delta ** (low_num + i)) for i in range(n_terms)]
    den = [denominator.coeff_monomial(delta ** (low_den + i)) for i in range(n_terms)]
    quotient: list[sp.Expr] = []
    for i in range(n_terms):
        quotient.append(sp.cancel((num[i] - sum(quotient[j] * den[i - j] for j in range(i))) / den[0]))
    return sp.expand(sum(c * delta ** (i + shift) for i, c in enumerate(quotient)))


@cache
def derive_neimark_sacker_series() -> sp.Expr:
    """Taylor polynomial of p_NS(δ) at δ = 0: 2δ + δ²/3 − δ³/18 + …"""
    return _series(derive_neimark_sacker_gain())


@cache
def derive_flip_gain_series() -> sp.Expr:
    """Laurent polynomial of p_flip(δ) at δ = 0: 24/δ + 12δ/5 − …"""
    return _series(derive_flip_gain())


@cache
def derive_colgate_condition() -> tuple[sp.Expr, sp.Expr]:
    """Leading order of p < p_NS(δ) solved for b: b > k_p t_s/2 (Colgate–Schenkel).

    Returns (p_leading, b_min): the first term of the series of p_NS and the damping at
    which p equals it, in physical units.
    """
    p_leading = sp.series(derive_neimark_sacker_gain(), delta, 0, 2).removeO()
    phys = {p: k_p * t_s**2 / m, delta: b * t_s / m}
    b_min = sp.solve(sp.Eq(p.subs(phys), p_leading.subs(phys)), b)[0]
    return p_leading, b_min


@cache
def derive_boundary_crossing(digits: int = 15) -> sp.Float:
    """δ at which p_NS(δ) = p_flip(δ) (``nsolve``); above it the flip boundary binds."""
    difference = derive_neimark_sacker_gain() - derive_flip_gain()
    return sp.nsolve(difference, delta, 3.7, prec=digits + 5)


@cache
def derive_peak_map_fixed_point() -> sp.Expr:
    """Fixed point A* of the peak map A_{n+1} = q_b (A_n − f0) − f0: f0 (q_b + 1)/(q_b − 1)."""
    A_next = q_b * (amplitude - f0) - f0
    return sp.simplify(sp.solve(sp.Eq(A_next, amplitude), amplitude)[0])


@cache
def derive_critical_position_damped() -> sp.Expr:
    """x0_crit(p, psi, δ) = f0 (q_b + 1)/(q_b − 1), q_b = |λ_b|^{π/θ_b}, f0 = psi/p.

    λ_b = |λ_b| e^{±iθ_b} are the complex eigenvalues of W_b (det W_b > tr²/4):
    |λ_b|² = det W_b, cos θ_b = tr W_b/(2 √det W_b). Between reversals the distance to the
    shifted centre (−s f0, 0) grows by |λ_b| per sample and a half cycle takes π/θ_b samples.
    Valid where det W_b > 1 (q_b > 1); the numeric layer handles the rest.
    """
    trace, det = _trace_det()
    theta_b = sp.acos(trace / (2 * sp.sqrt(det)))
    growth = sp.exp(sp.pi * sp.log(det) / (2 * theta_b))  # = |λ_b|^{π/θ_b}
    return derive_peak_map_fixed_point().subs({q_b: growth, f0: psi / p})


@cache
def derive_effective_viscous_damping() -> sp.Expr:
    """b_eq = 4 f_C/(π ω A): Coulomb work per cycle of x = A cos ωt equals viscous work."""
    phase = sp.Symbol("phase", real=True)
    b_eq = sp.Symbol("b_eq", positive=True)
    velocity = -A * omega * sp.sin(phase)  # x = A cos(phase), phase = ω t
    # over one period the speed is |v|; on (0, π) sin > 0, and the cycle is symmetric
    coulomb = 2 * sp.integrate(f_C * (-velocity), (phase, 0, sp.pi)) / omega
    viscous = sp.integrate(b_eq * velocity**2, (phase, 0, 2 * sp.pi)) / omega
    return sp.solve(sp.Eq(coulomb, viscous), b_eq)[0]


@cache
def derive_critical_position_damped_passivity() -> sp.Expr:
    """Describing-function bound: A with b_eq(ω_n, A) + b = k_p t_s/2, in p, psi, δ.

    x0_crit ≈ 8 f0/(π √p (1 − 2δ/p)); positive only for δ < p/2 (otherwise the viscous
    damping alone satisfies the passivity condition).
    """
    b_eq = derive_effective_viscous_damping()
    omega_n = sp.sqrt(k_p / m)
    condition = sp.Eq(b_eq.subs(omega, omega_n) + b, k_p * t_s / 2)
    A_crit = sp.solve(condition, A)[0]
    return sp.simplify(A_crit.subs(_GROUPS))


@cache
def derive_partial_period_response() -> sp.Matrix:
    """g(σ): the state after σ t_s of a constant force m a from rest, per a t_s² and a t_s.

    From the piece solution (``dsolve``) with x_j = v_j = 0: g = [(δσ − 1 + e^{−δσ})/δ²,
    (1 − e^{−δσ})/δ]. With the force applied over the *last* σ t_s of a period it is the
    response at the sampling instant t_{j+1}; σ = 1 gives w_b/psi (friction over a whole
    period). A reversal at t_j + τ* switches the friction force by 2 s f_C for the rest of
    the period: its effect on z_{j+1} is 2 s psi g(1 − τ*/t_s) (units (t_s², t_s)).
    """
    accel = sp.Symbol("a", positive=True)
    x_piece = derive_piece_solution().subs({x_j: 0, v_j: 0, s: 0, f_u: m * accel})
    x_end = x_piece.subs(tau, sigma * t_s)
    v_end = x_piece.diff(tau).subs(tau, sigma * t_s)
    g = sp.Matrix([x_end / (accel * t_s**2), v_end / (accel * t_s)])
    return g.subs(_GROUPS).applyfunc(lambda e: sp.simplify(sp.powsimp(sp.expand(e))))


@cache
def derive_reversal_fraction() -> sp.Expr:
    """τ*/t_s = ln(1 + δη)/δ, η = v_j t_s/(p y_j), from ``derive_reversal_time``.

    In coordinates about the current centre (y = x − c_s, c_s = (−s f0, 0)) the held force
    minus friction is f_u − s f_C = −k_p y_j (because f_C = k_p f0), so the reversal time
    depends on the direction of (y_j, v_j) only — not on the amplitude and not on s.
    """
    y = sp.Symbol("y", real=True, nonzero=True)
    centred = {f_u: s * f_C - k_p * y, v_j: eta * p * y / t_s}
    fraction = (derive_reversal_time().subs(centred) / t_s).subs(_GROUPS)
    fraction = sp.simplify(sp.expand_log(sp.simplify(fraction), force=True))
    return sp.simplify(fraction)


@cache
def derive_reversal_fraction_undamped() -> sp.Expr:
    """lim_{δ→0} τ*/t_s = η (the undamped reversal time −v_j/(f_u − s f_C) of §2.3)."""
    return sp.limit(derive_reversal_fraction(), delta, 0)


def _reversal_fraction_accurate() -> sp.Expr:
    """ln(1 + δη)/δ written with log1p: no loss of digits for small δη."""
    accurate = derive_reversal_fraction().replace(
        lambda e: isinstance(e, sp.log), lambda e: log1p(sp.simplify(e.args[0] - 1))
    )
    return accurate.subs(eta, sym("eta"))  # the spec's symbol, once the algebra (η real) is done


@cache
def derive_left_eigenvector() -> sp.Expr:
    """γ with (1, γ) W_b = λ_b (1, γ): the coordinate Z = y_x + γ y_v of the sampled spiral.

    Between reversals Z_{j+1} = λ_b Z_j exactly; |Z| is the invariant radius (|Z| = |x| on
    the axis v = 0, where Z is real). Solved from the first component for a generic 2×2
    matrix: γ = (λ_b − W_11)/W_21; the second component then holds because λ_b is an
    eigenvalue (checked here).
    """
    w11, w12, w21, w22 = sp.symbols("W_11 W_12 W_21 W_22")
    W = sp.Matrix([[w11, w12], [w21, w22]])
    row = sp.Matrix([[1, gamma]]) * W - lam_b * sp.Matrix([[1, gamma]])
    solution = sp.solve(row[0], gamma)
    assert len(solution) == 1
    residual = sp.numer(sp.together(row[1].subs(gamma, solution[0])))
    characteristic = sp.expand((lam_b * sp.eye(2) - W).det())
    assert sp.simplify(sp.rem(sp.expand(residual), characteristic, lam_b)) == 0
    return solution[0]


@cache
def derive_reversal_jump_factor() -> tuple[sp.Expr, sp.Expr]:
    """(K(σ), e(φ)): the exact jump of Z at a reversal inside a period, f0 = 1.

    If the body reverses at t_j + τ* (friction switches from −s f_C to +s f_C), then
    relative to the *new* centre z_{j+1} − c_{−s} = W_b y_j − 2 s (f0 e1 − psi g(1 − τ*/t_s)),
    i.e. Z_{j+1} = λ_b Z_j − 2 s f0 K(1 − τ*/t_s), K(σ) = 1 − p (g_x(σ) + γ g_v(σ)) (t_s = 1).
    The continuous picture that the peak map assumes — the spiral λ_b^τ Z_j crosses the
    axis (Z real, v = 0) at j + φ and the centre jumps by 2 f0 there — gives instead
    2 s f0 λ_b^{1−φ}. Their ratio e(φ) = K(1 − τ*/t_s)/λ_b^{1−φ} is the complex jump factor:
    the exact jump at the crossing is 2 f0 e(φ); the peak map takes e ≡ 1.
    Returns expressions in p, δ, γ, λ_b, σ and, for e, φ and the reversal fraction symbol
    ``tau_frac``.
    """
    g = derive_partial_period_response()
    K = 1 - p * (g[0] + gamma * g[1])
    tau_frac = sp.Symbol("tau_frac", nonnegative=True)
    return K, K.subs(sigma, 1 - tau_frac) / lam_b ** (1 - phase)


@cache
def derive_jump_factor_at_samples() -> tuple[sp.Expr, sp.Expr]:
    """K(1) − λ_b = 0 and K(0) = 1: e(0) = e(1) = 1, the peak map is exact when the reversals
    fall on sampling instants (§3.3.2, here with damping).

    K(1) = 1 − p g_x(1) − p γ g_v(1) with γ = (λ_b − W_11)/W_21 and the derived entries
    W_11 = 1 − p g_x(1), W_21 = −p g_v(1) of W_b (t_s = 1): the identity holds for every λ_b.
    Returns the two simplified differences (both 0).
    """
    K, _ = derive_reversal_jump_factor()
    W_b, _ = derive_damped_map()
    W_unit = W_b.subs(t_s, 1)
    gamma_b = derive_left_eigenvector().subs({sp.Symbol("W_11"): W_unit[0, 0], sp.Symbol("W_21"): W_unit[1, 0]})
    at_one = sp.simplify((K.subs(sigma, 1).subs(gamma, gamma_b) - lam_b).rewrite(sp.exp))
    at_zero = sp.simplify(K.subs(sigma, 0) - 1)
    return at_one, at_zero


@cache
def derive_discounted_decrement_sum() -> tuple[sp.Expr, sp.Expr]:
    """x0_crit = f0 + 2 f0 Σ_{n≥1} D_n q_b^{−n}, and its value f0 (q_b + 1)/(q_b − 1) for D ≡ 1.

    The radius about the current centre just before reversal n, R_n, obeys
    R_{n+1} = q_b (R_n − 2 f0 D_n) (D_n the decrement at reversal n, in units of 2 f0) with
    R_1 = q_b (x0 − f0) for a start at rest; R_N q_b^{−N} = x0 − f0 − 2 f0 Σ_{n<N} D_n q_b^{−n}
    stays bounded iff x0 − f0 = 2 f0 Σ_{n≥1} D_n q_b^{−n}. With D ≡ 1 this is the peak map's
    fixed point (checked here with ``summation``). Returns (the sum for D ≡ 1, the peak-map
    fixed point).
    """
    n = sp.Symbol("n", integer=True, positive=True)
    excess = sp.Symbol("r", positive=True)  # q_b = 1 + r > 1
    total = f0 + sp.summation(2 * f0 * (1 + excess) ** (-n), (n, 1, sp.oo))
    total = sp.simplify(total.subs(excess, q_b - 1))
    fixed_point = derive_peak_map_fixed_point()
    assert sp.simplify(total - fixed_point) == 0
    return total, fixed_point


@cache
def derive_pd_characteristic_polynomial(delay: int = 0) -> sp.Expr:
    """Characteristic polynomial in λ of PD control f_u = −k_p x_{j−delay} − k_d v_{j−delay}.

    ``delay=0``: det(λ I − (A + B K)), a quadratic; ``delay=1``: state (x_j, v_j, f_u held),
    z_{j+1} = A z_j + B u_j, u_{j+1} = K z_j, a cubic. K = (−k_p, −k_d); viscous damping b.
    Monic, in p, d, δ.
    """
    A_mat, B_vec, _ = derive_one_period_map()
    K = sp.Matrix([[-k_p, -k_d]])
    if delay == 0:
        M = A_mat + B_vec * K
    elif delay == 1:
        M = sp.BlockMatrix([[A_mat, B_vec], [K, sp.zeros(1, 1)]]).as_explicit()
    else:
        raise ValueError(f"delay must be 0 or 1, got {delay!r}")
    P = (lam * sp.eye(M.rows) - M).det().subs(_GROUPS)
    return sp.collect(sp.expand(sp.simplify(P)), lam)


@cache
def derive_pd_schur_margins(delay: int = 0) -> sp.Matrix:
    """Jury conditions of the PD characteristic polynomial: stable iff every entry is > 0.

    Quadratic λ² + a1 λ + a0: (1 − a0, 1 + a0, P(1), P(−1)).
    Cubic λ³ + a2 λ² + a1 λ + a0: (1 − a0, 1 + a0, P(1), −P(−1),
    1 − a0² − (a0 a2 − a1), 1 − a0² + (a0 a2 − a1)).
    """
    P = sp.Poly(derive_pd_characteristic_polynomial(delay), lam)
    coeffs = [sp.simplify(c) for c in reversed(P.all_coeffs())]  # a0, a1, ...
    assert sp.simplify(coeffs[-1] - 1) == 0
    expr = P.as_expr()
    if delay == 0:
        a0 = coeffs[0]
        margins = [1 - a0, 1 + a0, expr.subs(lam, 1), expr.subs(lam, -1)]
    else:
        a0, a1, a2 = coeffs[:3]
        margins = [
            1 - a0,
            1 + a0,
            expr.subs(lam, 1),
            -expr.subs(lam, -1),
            1 - a0**2 - (a0 * a2 - a1),
            1 - a0**2 + (a0 * a2 - a1),
        ]
    return sp.Matrix([sp.simplify(m_) for m_ in margins])


@cache
def derive_pd_delayed_gain_limit() -> tuple[sp.Expr, sp.Expr]:
    """(p_max(δ), d*(δ)): the largest gain that PD control with the unit delay can stabilise.

    The last Jury margin of the delayed cubic, 1 − a0² + (a0 a2 − a1), is a quadratic
    A d² + B d + C in d with A < 0: positive only between its roots, which exist iff the
    discriminant B² − 4AC > 0. That discriminant is linear in p and vanishes at
    p_max = δ (2e^δ − 1)² e^{−δ}/(4 (e^δ − 1)) (→ 1/4 as δ → 0), where the band of d closes
    at d* = −B/(2A) (→ 5/8). That no other margin binds there is checked numerically
    (tests, Ch. 5 notebook). Returns both, simplified.
    """
    margin = sp.expand(derive_pd_schur_margins(1)[5])
    A_d, B_d, C_d = sp.Poly(margin, d).all_coeffs()
    discriminant = sp.factor(sp.simplify(B_d**2 - 4 * A_d * C_d))
    roots = sp.solve(sp.Eq(discriminant, 0), p)
    assert len(roots) == 1
    p_max = sp.simplify(roots[0])
    d_star = sp.simplify((-B_d / (2 * A_d)).subs(p, p_max))
    return p_max, d_star


def accurate_form(expr: sp.Expr | sp.MatrixBase) -> sp.Expr | sp.MatrixBase:
    """``expr`` with e^{±δ} written through X = expm1(−δ): no overflow for large δ, and
    1 − e^{−δ} evaluated without cancellation (δ − 1 + e^{−δ} still cancels for small δ;
    the series polynomials cover that range). A factor 1 + X is written back as e^{−δ}:
    for large δ it is tiny and 1 + expm1(−δ) would keep none of its digits."""
    X = sp.Symbol("X")

    def through_X(e: sp.exp) -> sp.Expr:
        multiple = sp.simplify(e.args[0] / (-delta))
        assert multiple.is_Integer, f"cannot rewrite {e} through expm1(-delta)"
        return (1 + X) ** multiple

    replaced = expr.replace(lambda e: isinstance(e, sp.exp), through_X)
    if isinstance(replaced, sp.MatrixBase):
        simplified = replaced.applyfunc(lambda e: sp.factor(sp.simplify(e), X))
    else:
        simplified = sp.factor(sp.simplify(replaced), X)
    # xreplace: only a literal 1 + X (subs would also rewrite δ + X as δ − 1 + e^{−δ})
    return simplified.xreplace({X + 1: sp.exp(-delta)}).subs(X, expm1(-delta))


def _series_matrix(M: sp.MatrixBase) -> sp.Matrix:
    return M.applyfunc(_series)


def _W_closed() -> sp.Matrix:
    return accurate_form(derive_damped_map()[0])


def _w_closed() -> sp.Matrix:
    return accurate_form(derive_damped_map()[1])


def _W_series() -> sp.Matrix:
    return _series_matrix(derive_damped_map()[0])


def _w_series() -> sp.Matrix:
    return _series_matrix(derive_damped_map()[1])


def _ns_closed() -> sp.Expr:
    return accurate_form(derive_neimark_sacker_gain())


def closed_or_series(expr: sp.Expr | sp.MatrixBase) -> sp.Piecewise | sp.MatrixBase:
    """Piecewise in δ: the Taylor polynomial below ``SERIES_BELOW``, the accurate closed form above.

    For a formula published without a composite of ``fricsym.formulas.ch5`` around it (the
    PD margins): the generated code then chooses the branch itself.
    """
    if isinstance(expr, sp.MatrixBase):
        return expr.applyfunc(closed_or_series)
    return sp.Piecewise((_series(expr), delta < SERIES_BELOW), (accurate_form(expr), True))


def _pd_margins() -> sp.Matrix:
    return closed_or_series(derive_pd_schur_margins(0))


def _pd_margins_delayed() -> sp.Matrix:
    return closed_or_series(derive_pd_schur_margins(1))


def _pd_gain_limit_closed() -> sp.Matrix:
    return sp.Matrix([accurate_form(e) for e in derive_pd_delayed_gain_limit()])


def _pd_gain_limit_series() -> sp.Matrix:
    return sp.Matrix([_series(e) for e in derive_pd_delayed_gain_limit()])


def _g_closed() -> sp.Matrix:
    """g(σ) through X = expm1(−δσ): 1 − e^{−δσ} without cancellation."""
    X = sp.Symbol("X")
    g = derive_partial_period_response().applyfunc(lambda e: e.subs(sp.exp(-delta * sigma), 1 + X))
    g = g.applyfunc(lambda e: sp.factor(sp.simplify(e), X)).subs(X, expm1(-delta * sigma))
    return g.subs(sigma, sym("sigma"))


def _g_undamped() -> sp.Matrix:
    """lim_{δ→0} g(σ) = (σ²/2, σ): the parabola of Eq. (2.32)."""
    g = derive_partial_period_response().applyfunc(lambda e: sp.limit(e, delta, 0))
    return g.subs(sigma, sym("sigma"))


def _g_series() -> sp.Matrix:
    return _series_matrix(derive_partial_period_response()).subs(sigma, sym("sigma"))


_SMALL = {"delta": Domain("nonnegative")}
_FRICTION = {"psi": Domain("nonnegative")}
#: the ranges of δ over which each branch is used and measured (tests/test_precision.py)
_CLOSED_RANGE = "accurate to 1e-10 relative for 0.1 <= {0} <= 1000, where the composite uses it"
_SERIES_RANGE = "accurate to 1e-10 relative for {0} < 0.1, where the composite uses it"


def _truncation(error: float) -> Accuracy:
    """A Taylor (Laurent) branch against the closed form it truncates, where it is used (delta < 0.1):
    the largest truncation error measured at 50 digits (tests/test_formula_accuracy.py), far below
    double rounding."""
    return Accuracy("closed form", (Bound("delta", 0.0, 0.1, -error, error),))


class _SharedFields(TypedDict):
    """The FormulaSpec fields the two branches of a composite share."""

    public: bool
    args: tuple[str, ...]
    equation: str
    result: str
    latex_name: str


def _branches(
    name: str,
    closed: Callable[[], sp.Basic],
    series: Callable[[], sp.Basic],
    args: tuple[str, ...],
    *,
    what: str,
    result: str,
    latex_name: str,
    equation: str,
    truncation: float,
    domains: dict[str, Domain] | None = None,
    laurent: bool = False,
    split: str = "delta",
) -> tuple[FormulaSpec, FormulaSpec]:
    """The two internal branches ``<name>_closed_form`` and ``<name>_series`` of a composite ``name``
    (which uses the series where ``split`` < 0.1)."""
    domains = domains or {}
    kind = "Laurent" if laurent else "Taylor"
    common: _SharedFields = dict(public=False, args=args, equation=equation, result=result, latex_name=latex_name)
    return (
        FormulaSpec(
            name=f"{name}_closed_form",
            build=closed,
            accuracy=EXACT,
            domains=domains,
            **common,
            description=f"{what} (closed form, {_CLOSED_RANGE.format(split)}; use {name})",
        ),
        FormulaSpec(
            name=f"{name}_series",
            build=series,
            accuracy=_truncation(truncation),
            domains=domains if laurent else {**domains, **_SMALL},
            **common,
            description=f"{kind} polynomial in delta to order {SERIES_ORDER - 1} of {what} "
            f"({_SERIES_RANGE.format(split)}; use {name})",
        ),
    )


FORMULAS = (
    *_branches(
        "W_damped",
        _W_closed,
        _W_series,
        ("p", "delta", "t_s"),
        equation="derived here for §5.1",
        truncation=2.1e-21,
        what="Matrix W_b of the damped sampled map z_{j+1} = W_b z_j − w_b sgn(ẋ)",
        result="W_b [[1, s], [1/s, 1]]",
        latex_name=r"\mathbf{W}_b",
    ),
    *_branches(
        "w_damped",
        _w_closed,
        _w_series,
        ("psi", "delta", "t_s"),
        equation="derived here for §5.1",
        truncation=1.7e-22,
        what="Friction vector w_b of the damped sampled map",
        result="w_b [m (rad), m/s (rad/s)]",
        latex_name=r"\mathbf{w}_b",
        domains=_FRICTION,
    ),
    *_branches(
        "neimark_sacker_gain",
        _ns_closed,
        derive_neimark_sacker_series,
        ("delta",),
        equation="derived here for §5.1",
        truncation=2.5e-22,
        what="p_NS(delta): det W_b = 1",
        result="p_NS [1]",
        latex_name=r"p_{\mathrm{NS}}",
    ),
    *_branches(
        "flip_gain",
        derive_flip_gain,
        derive_flip_gain_series,
        ("delta",),
        equation="derived here for §5.1",
        truncation=3e-28,
        what="p_flip(delta): an eigenvalue of W_b at -1",
        result="p_flip [1]",
        latex_name=r"p_{\mathrm{flip}}",
        laurent=True,
    ),
    FormulaSpec(
        name="critical_initial_position_damped_passivity",
        build=derive_critical_position_damped_passivity,
        args=("p", "psi", "delta"),
        equation="derived here for §5.2",
        # at delta = 0 it is the passivity estimate of §3.2.2; for delta > 0 it is measured in notebook 05
        accuracy=Accuracy(
            "boundary",
            (Bound("p", 0, 0.1, -1.4e-2, 0.0, (("delta", 0.0),)), Bound("p", 0, 1, -0.14, 0.0, (("delta", 0.0),))),
        ),
        description="Describing-function (passivity) estimate 8 f0/(pi sqrt(p) (1 - 2 delta/p)); "
        "use critical_initial_position_damped(..., method='passivity')",
        result="x0_crit [m (rad)]",
        latex_name=r"x_{0,\mathrm{crit}}^{\mathrm{DF}}",
        domains={**_FRICTION, "delta": Domain("nonnegative")},
        public=False,
    ),
    *_branches(
        "partial_period_response",
        _g_closed,
        _g_series,
        ("sigma", "delta"),
        equation="derived here for §5.2",
        truncation=1.7e-22,
        what="g(sigma): state after sigma t_s of a unit force per mass from rest, in (t_s^2, t_s)",
        result="g [1]",
        latex_name=r"\mathbf{g}",
        domains={"sigma": Domain("nonnegative")},
        split="delta sigma",
    ),
    FormulaSpec(
        name="partial_period_response_undamped",
        build=_g_undamped,
        args=("sigma",),
        equation="derived here for §5.2, Thesis Eq. (2.32)",
        accuracy=EXACT,
        description="g(sigma) at delta = 0: (sigma^2/2, sigma) (use partial_period_response)",
        result="g [1]",
        latex_name=r"\mathbf{g}",
        domains={"sigma": Domain("nonnegative")},
        public=False,
    ),
    FormulaSpec(
        name="reversal_fraction_damped",
        build=_reversal_fraction_accurate,
        args=("delta", "eta"),
        equation="derived here for §5.2",
        accuracy=EXACT,
        description="tau*/t_s = ln(1 + delta eta)/delta: where in the period the velocity vanishes, "
        "eta = v_j t_s/(p y_j) about the current centre, real for 1 + delta eta > 0 "
        "(use reversal_fraction, which covers delta = 0)",
        result="tau*/t_s [1]",
        latex_name=r"\tau^*/t_s",
        domains={"eta": Domain("finite")},
        public=False,
    ),
    *_branches(
        "pd_delayed_gain_limit",
        _pd_gain_limit_closed,
        _pd_gain_limit_series,
        ("delta",),
        equation="derived here for §5.3",
        truncation=9.7e-21,
        result="(p_max, d*) [1]",
        latex_name=r"(p_{\max}, d^*)",
        what="(p_max, d*): largest gain that PD control with the unit delay stabilises, and the derivative gain there",
    ),
    FormulaSpec(
        name="pd_schur_margins",
        build=_pd_margins,
        args=("p", "d", "delta"),
        equation="derived here for §5.3",
        accuracy=_truncation(2.1e-21),
        description="Jury margins (1 - a0, 1 + a0, P(1), P(-1)) of PD control with viscous damping, "
        "no delay: stable iff all > 0 (Taylor polynomial in delta below delta = 0.1; "
        "1e-10 relative for 1e-8 <= p <= 1e3, 0 <= d <= 100, 1e-12 <= delta <= 1e3)",
        result="margins [1]",
        latex_name=r"\mathbf{J}_{\mathrm{PD}}",
        domains={"d": Domain("nonnegative")},
    ),
    FormulaSpec(
        name="pd_schur_margins_delayed",
        build=_pd_margins_delayed,
        args=("p", "d", "delta"),
        equation="derived here for §5.3",
        accuracy=_truncation(7.7e-19),
        description="Jury margins of PD control with viscous damping and a unit delay: stable iff all > 0 "
        "(Taylor polynomial in delta below delta = 0.1; 1e-10 relative, 1e-15 absolute where a "
        "margin is below 1e-5 (near a stability boundary), for 1e-8 <= p <= 1e3, 0 <= d <= 100, "
        "1e-12 <= delta <= 1e3)",
        result="margins [1]",
        latex_name=r"\mathbf{J}_{\mathrm{PD},1}",
        domains={"d": Domain("nonnegative")},
    ),
)
