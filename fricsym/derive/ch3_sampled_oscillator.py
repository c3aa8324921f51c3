"""Ch. 3 The sampled-data sliding oscillator (derived here; the thesis pages are lost).

m ẍ + f_C sgn(ẋ) = f_u(t_j) on [t_j, t_j + t_s), f_u = −k_p x_j (or −k_p x_{j−1}).

Why does dry friction stabilise a sampled P-controlled mass only *locally*? The
frictionless sampled loop is unstable for every gain (§3.1: |λ|² = det W = 1 + p/2 > 1),
so it pumps energy in at a rate proportional to the amplitude squared (§3.2: the ZOH acts
as a negative damping k_p t_s/2), while Coulomb friction removes energy in proportion to
the amplitude (its equivalent viscous damping 4 f_C/(π ω A) falls with A). Small motions
therefore die out and large ones grow; the boundary is an unstable limit cycle whose
amplitude follows from the peak map of §3.3, A_{n+1} = q (A_n − f0) − f0.

Every result is derived from the map W, w of §2.3 (``ch2_piecewise_map``) with
solve / integrate / series / limit / rsolve. Pure sympy.
"""

from __future__ import annotations

from collections.abc import Sequence
from functools import cache
from typing import TypedDict

import sympy as sp
from sympy.codegen.cfunctions import expm1, log1p

from . import ch2_piecewise_map as ch2
from .spec import EXACT, Accuracy, Bound, Domain, formula_table, sym

__all__ = [
    "schur_cohn_conditions",
    "derive_characteristic_polynomial",
    "derive_eigenvalues",
    "derive_eigenvalue_modulus",
    "derive_dominant_angle",
    "derive_dominant_frequency",
    "derive_growth_rate",
    "derive_delayed_map",
    "derive_delayed_characteristic_polynomial",
    "derive_delayed_instability",
    "derive_delayed_fixed_point",
    "derive_delayed_reversal",
    "derive_pd_map",
    "derive_pd_characteristic_polynomial",
    "derive_pd_stability",
    "derive_energy_change",
    "derive_modified_energy",
    "derive_effective_viscous_damping",
    "derive_zoh_negative_damping",
    "derive_zoh_negative_damping_colgate",
    "derive_passivity_bound",
    "derive_critical_position_passivity",
    "derive_critical_position_dominant_frequency",
    "derive_samples_per_half_cycle",
    "derive_half_cycle_growth",
    "derive_peak_map",
    "derive_peak_sequence",
    "derive_limit_cycle_in_q",
    "derive_critical_position",
    "derive_critical_position_coth",
    "derive_envelope",
    "derive_envelope_continuous_limit",
    "derive_half_cycles_to_stop",
    "derive_special_subset_gain",
    "derive_special_subset_gain_accurate",
    "derive_sticking_orbit",
    "FORMULAS",
]

m, k_p, k_d, t_s, f_C, p, psi, d, omega, A, phi0 = (
    sym(n) for n in ("m", "k_p", "k_d", "t_s", "f_C", "p", "psi", "d", "omega", "A", "phi0")
)
f0 = psi / p  # = f_C/k_p, the half-width of the stick band
lam = sp.Symbol("lambda")  # eigenvalue (multiplier) of a map
x, v = sp.symbols("x v", real=True)  # sampled state
x_j, v_j, x_prev = sp.symbols("x_j v_j x_jm1", real=True)
s = ch2.s  # direction of motion ±1
t = sp.Symbol("t", nonnegative=True)  # time since the start of the motion
n = sp.Symbol("n", integer=True, nonnegative=True)  # half-cycle counter
N = sp.Symbol("N", positive=True)  # samples per half cycle (special subset)
q = sp.Symbol("q", positive=True)  # half-cycle growth, as an unknown

_GROUPS = {k_p: p * m / t_s**2, f_C: psi * m / t_s**2}
_TO_PHYSICAL = {p: k_p * t_s**2 / m, psi: f_C * t_s**2 / m}


def _monic_coefficients(poly_expr: sp.Expr) -> list[sp.Expr]:
    return sp.Poly(sp.expand(poly_expr), lam).monic().all_coeffs()


def schur_cohn_conditions(coefficients: Sequence[sp.Expr]) -> list[sp.Expr]:
    """Schur–Cohn (Jury) conditions for all roots of a real polynomial in |λ| < 1.

    ``coefficients`` from the highest power down. The reduction
    P → (a_n P(λ) − a_0 λⁿ P(1/λ))/λ lowers the degree by one and keeps the number of
    roots inside the unit disk as long as |a_0| < |a_n|; so the roots are all inside iff
    a_n² − a_0² > 0 at every step. Returns the list of these left-hand sides (each must
    be > 0), factored.
    """
    coeffs = [sp.expand(c) for c in coefficients]
    margins = []
    while len(coeffs) > 1:
        a_n, a_0 = coeffs[0], coeffs[-1]
        margins.append(sp.factor(a_n**2 - a_0**2))
        reversed_ = coeffs[::-1]
        reduced = [sp.expand(a_n * c - a_0 * r) for c, r in zip(coeffs, reversed_, strict=False)]
        coeffs = reduced[:-1]  # the constant term cancels: divide by λ
    return margins


# --------------------------------------------------------------------------- §3.1
@cache
def derive_characteristic_polynomial() -> sp.Expr:
    """det(λI − W) of the frictionless sampled loop: λ² − (2 − p/2) λ + 1 + p/2."""
    W, _ = ch2.derive_map()
    return sp.expand(W.charpoly(lam).as_expr())


@cache
def derive_eigenvalues() -> tuple[sp.Expr, sp.Expr]:
    """(Re λ, Im λ) of the complex pair for 0 < p < 16: 1 − p/4, √(p(16 − p))/4.

    From the roots of the characteristic polynomial: the real part is half their sum,
    and (λ₁ − λ₂)²/4 = p(p − 16)/16 < 0, so the imaginary part is its negated root.
    """
    roots = sp.solve(derive_characteristic_polynomial(), lam)
    real = sp.simplify((roots[0] + roots[1]) / 2)
    half_gap_squared = sp.factor(sp.expand(((roots[0] - roots[1]) / 2) ** 2))
    imag = sp.sqrt(sp.factor(-half_gap_squared))
    return real, imag


@cache
def derive_eigenvalue_modulus() -> sp.Expr:
    """|λ| = √(1 + p/2): > 1 for every p > 0 (the frictionless loop is unstable)."""
    real, imag = derive_eigenvalues()
    return sp.sqrt(sp.simplify(real**2 + imag**2))


@cache
def derive_dominant_angle() -> sp.Expr:
    """θ = arg λ = atan2(Im λ, Re λ) = arccos((1 − p/4)/√(1 + p/2)), in (0, π) for 0 < p < 16.

    Written with atan2 of the derived parts, not arccos of their ratio: arccos near 1
    (p → 0) loses half the digits, atan2 none.
    """
    real, imag = derive_eigenvalues()
    return sp.atan2(imag, real)


@cache
def derive_dominant_frequency() -> sp.Expr:
    """ω_d = θ/t_s: the angle advanced per sample over the sampling time."""
    return derive_dominant_angle() / t_s


@cache
def derive_growth_rate() -> sp.Expr:
    """σ = ln|λ|/t_s = ln(1 + p/2)/(2 t_s): |z_j| ∝ e^{σ t_j} (written with log1p: exact as p → 0)."""
    return log1p_form(sp.expand_log(sp.log(derive_eigenvalue_modulus()), force=True)) / t_s


def log1p_form(expr: sp.Expr) -> sp.Expr:
    """``expr`` with every ln(1 + u) written log1p(u) (no cancellation for small u)."""
    return expr.replace(lambda e: isinstance(e, sp.log), lambda e: log1p(sp.expand(e.args[0] - 1)))


@cache
def derive_delayed_map() -> tuple[sp.Matrix, sp.Matrix]:
    """(M, m_f) of Z_{j+1} = M Z_j − m_f s, Z = (x_j, v_j, x_{j−1}), held force −k_p x_{j−1}.

    Built from the one-period map (2.33): z_{j+1} = A z_j + B f_u − C s f_C.
    """
    A_, B_, C_ = ch2.derive_one_period_map()
    z = sp.Matrix([x_j, v_j])
    moved = A_ * z + B_ * (-k_p * x_prev) - C_ * s * f_C
    Z_next = sp.Matrix([moved[0], moved[1], x_j])
    Z = sp.Matrix([x_j, v_j, x_prev])
    M = Z_next.jacobian(Z).subs(_GROUPS).applyfunc(sp.simplify)
    friction = (-Z_next.diff(s)).subs(_GROUPS).applyfunc(sp.simplify)
    return M, friction


@cache
def derive_delayed_characteristic_polynomial() -> sp.Expr:
    """det(λI − M) = λ³ − 2λ² + (1 + p/2) λ + p/2 (unit delay)."""
    M, _ = derive_delayed_map()
    return sp.expand(M.charpoly(lam).as_expr())


@cache
def derive_delayed_fixed_point() -> sp.Matrix:
    """(−s f0, 0, −s f0): the fixed point of the delayed map for a fixed direction s.

    The same centre as without delay (``ch2.derive_fixed_point``), now also for the held
    sample x_{j−1}: between reversals the delayed loop is the frictionless one about it.
    """
    M, friction = derive_delayed_map()
    X = sp.Matrix(sp.symbols("X_1:4", real=True))
    solution = sp.solve(list(M * X - friction * s - X), list(X), dict=True)[0]
    return sp.Matrix([sp.simplify(solution[c]) for c in X])


#: the centred, scaled state of the delayed loop, y = ((x_j − c)/f0, t_s v_j/f0, (x_{j−1} − c)/f0)
y_x, y_v, y_prev = sp.symbols("y_x y_v y_prev", real=True)
sigma = sym("sigma")


@cache
def derive_delayed_reversal() -> tuple[sp.Expr, sp.Matrix, sp.Matrix, sp.Matrix]:
    """The period of the unit-delay loop in which the body reverses, as affine maps of y.

    Frame: the motion before the reversal is leftward (s = −1), about its centre c = +f0
    (``derive_delayed_fixed_point``, every half cycle is mapped onto this one by y → −y), in
    the state y = ((x_j − f0)/f0, t_s v_j/f0, (x_{j−1} − f0)/f0). The held force −k_p x_{j−1}
    minus friction is −k_p f0 y_prev, so the velocity vanishes at the fraction
    τ*/t_s = y_v/(p y_prev) of the period (``ch2.derive_reversal_time``; independent of the
    amplitude). With σ = 1 − τ*/t_s, two cases (model: the stick test uses the held force):

    * slide, |x_{j−1}| > f0: friction switches sign at τ* and the body moves on to the right;
    * stick, |x_{j−1}| <= f0: it rests at x* = x(τ*) for the rest of the period, so the
      next sample is (x*, 0, x_j);
    * stick for two periods, |x_{j−1}| <= f0 and |x_j| <= f0: the next held force cannot
      move it either, and the sample after is (x*, 0, x*) (then the held x* moves it on:
      on a growing or bounded orbit |x*| > f0).

    All are returned as 3×4 matrices [A | b] with y_next = A y + b, where y_next is the
    state after the period (two for the last case) about the new centre −f0, sign-flipped
    (y_next = −(x − (−f0))/f0, ...) so that the next half cycle is leftward again. Checked here: A_slide = −M
    (friction does not touch the linear part), b_slide(0) = −2 c/f0 (a reversal at the
    period's end only moves the centre) and b_slide(1) = M b_slide(0) (at its start: the
    centre moves first); with a left eigenvector ℓ of M (ℓ M = λ ℓ, ℓ·c = f0, i.e. ℓ·(1, 0, 1) = 1) the jump of
    the coordinate ℓ·y is thus 1 at σ = 0 and λ at σ = 1, as for ``derive_reversal_jump_factor``
    of §5.2. Slide and stick agree on the band edge x_{j−1} = −f0, where the held force
    equals friction, and one stick followed by a period of M agrees with the two-period stick
    on the edge x_j = −f0. Returns (fraction, slide, stick, stick_two) in p and σ (fraction
    in y_v, y_prev, p).
    """
    x_piece = ch2.derive_specific_solution()
    M, _ = derive_delayed_map()
    centre = derive_delayed_fixed_point()
    old = centre.subs(s, -1) / f0  # (1, 0, 1)
    new = centre.subs(s, 1) / f0  # (−1, 0, −1)
    f_zero = psi / p
    physical = {ch2.x_j: f_zero * (old[0] + y_x), ch2.v_j: f_zero * y_v / t_s, ch2.t_j: 0}
    held = -k_p * f_zero * (old[2] + y_prev)
    tau = sp.Symbol("tau", positive=True)
    fraction = sp.simplify((ch2.derive_reversal_time().subs({s: -1, ch2.f_u: held, **physical}) / t_s).subs(_GROUPS))
    first = x_piece.subs({s: -1, ch2.f_u: held, **physical})
    x_rev, v_rev = first.subs(ch2.t, tau), first.diff(ch2.t).subs(ch2.t, tau)
    second = x_piece.subs({s: 1, ch2.f_u: held, ch2.x_j: x_rev, ch2.v_j: v_rev, ch2.t_j: tau})
    slid = [second.subs(ch2.t, t_s), second.diff(ch2.t).subs(ch2.t, t_s) * t_s, f_zero * (old[0] + y_x)]
    stuck = [x_rev, 0, f_zero * (old[0] + y_x)]
    stuck_two = [x_rev, 0, x_rev]
    y = sp.Matrix([y_x, y_v, y_prev])

    def affine(after: Sequence[sp.Expr]) -> sp.Matrix:
        scaled = sp.Matrix([-(a / f_zero - c) for a, c in zip(after, new, strict=False)])
        scaled = scaled.subs(_GROUPS).subs(tau, (1 - sigma) * t_s).applyfunc(sp.expand)
        A_ = scaled.jacobian(y)
        b_ = scaled.subs({y_x: 0, y_v: 0, y_prev: 0})
        assert (scaled - A_ * y - b_).applyfunc(sp.simplify) == sp.zeros(3, 1), "not affine in y"
        return A_.row_join(b_).applyfunc(sp.simplify)

    slide, stick, stick_two = affine(slid), affine(stuck), affine(stuck_two)
    M_unit = M.subs(t_s, 1)
    assert (slide[:, :3] + M_unit).applyfunc(sp.simplify) == sp.zeros(3, 3)
    assert (slide[:, 3].subs(sigma, 0) + 2 * old).applyfunc(sp.simplify) == sp.zeros(3, 1)
    assert (slide[:, 3].subs(sigma, 1) - M_unit * slide[:, 3].subs(sigma, 0)).applyfunc(sp.simplify) == sp.zeros(3, 1)
    # on the band edge x_{j−1} = −f0 (y_prev = −2), at the true τ* (y_v = p y_prev τ*/t_s), slide = stick
    edge = {y_v: p * y_prev * (1 - sigma)}
    difference = ((slide - stick) * y.col_join(sp.Matrix([1]))).subs(edge).subs(y_prev, -2)
    assert difference.applyfunc(sp.simplify) == sp.zeros(3, 1)
    # on the edge x_j = −f0 (y_x = −2) the period after the stick is a period of M (in the new,
    # flipped frame the loop is linear about its centre) that leaves the body at rest
    one = y.col_join(sp.Matrix([1]))
    later = (M_unit * (stick * one) - stick_two * one).subs(edge).subs(y_x, -2)
    assert later.applyfunc(sp.simplify) == sp.zeros(3, 1)
    return sp.simplify(fraction), slide, stick, stick_two


@cache
def derive_delayed_instability() -> tuple[list[sp.Expr], sp.Set]:
    """The set of p > 0 for which the delayed loop is Schur stable: the empty set.

    Returns (margins, stable_set): the Schur–Cohn margins (each must be > 0) and the set
    of positive p where all hold. The product of the roots is −p/2, which only proves
    instability for p ≥ 2 (first margin 1 − p²/4); the second margin,
    p (p + 6)(p² − 6p − 8)/16, is negative on (0, 3 + √17) ⊃ (0, 2), which closes the gap.
    """
    margins = schur_cohn_conditions(_monic_coefficients(derive_delayed_characteristic_polynomial()))
    pr = sp.Symbol("p_real", real=True)
    stable = sp.Interval.open(0, sp.oo)
    for margin in margins:
        stable = stable.intersect(sp.solve_univariate_inequality(margin.subs(p, pr) > 0, pr, relational=False))
    return margins, stable


@cache
def derive_pd_map() -> sp.Matrix:
    """W_PD of the frictionless loop under f_u = −k_p x_j − k_d v_j (d = k_d t_s/m)."""
    A_, B_, _ = ch2.derive_one_period_map()
    W_phys = A_ + B_ * sp.Matrix([[-k_p, -k_d]])
    return W_phys.subs({**_GROUPS, k_d: d * m / t_s}).applyfunc(sp.simplify)


@cache
def derive_pd_characteristic_polynomial() -> sp.Expr:
    """λ² − (2 − p/2 − d) λ + (1 − d + p/2)."""
    return sp.expand(derive_pd_map().charpoly(lam).as_expr())


#: ``derive_pd_stability``'s result (keys are the conditions' names, so the functional form)
PDStability = TypedDict(
    "PDStability",
    {
        "P(1)": sp.Expr,
        "P(-1)": sp.Expr,
        "P(0)": sp.Expr,
        "margins": list[sp.Expr],
        "d_bounds": dict[str, list[sp.Expr]],
    },
)


@cache
def derive_pd_stability() -> PDStability:
    """Jury conditions of the PD loop and the boundaries they put on d.

    Returns a dict: ``"P(1)"``, ``"P(-1)"``, ``"P(0)"`` (stable iff P(1) > 0, P(−1) > 0,
    |P(0)| < 1), ``"margins"`` (the Schur–Cohn form of the same), and ``"d_bounds"``:
    the solutions in d of P(−1) = 0 and P(0) = ±1, i.e. d = 2, d = p/2, d = 2 + p/2.
    P(1) = p > 0 always; so the stable region is p/2 < d < 2 (which needs p < 4); the
    third bound d < 2 + p/2 (P(0) > −1) is implied by d < 2.
    """
    poly = derive_pd_characteristic_polynomial()
    at = {value: sp.factor(poly.subs(lam, value)) for value in (1, -1, 0)}
    bounds = {
        "P(-1)=0": sp.solve(at[-1], d),
        "P(0)=1": sp.solve(at[0] - 1, d),
        "P(0)=-1": sp.solve(at[0] + 1, d),
    }
    return {
        "P(1)": at[1],
        "P(-1)": at[-1],
        "P(0)": at[0],
        "margins": schur_cohn_conditions(_monic_coefficients(poly)),
        "d_bounds": bounds,
    }


# --------------------------------------------------------------------------- §3.2
def _energy(xx: sp.Expr, vv: sp.Expr) -> sp.Expr:
    return m * vv**2 / 2 + k_p * xx**2 / 2


@cache
def derive_energy_change() -> tuple[sp.Expr, sp.Symbol]:
    """ΔE_j over a period with fixed s, as a polynomial in Δx = x_{j+1} − x_j.

    E = m v²/2 + k_p x²/2 at the samples. v_j is eliminated in favour of x_{j+1}; the
    result is (k_p/2) Δx² − s f_C Δx, and s Δx = |Δx| is the path length when the
    period has no reversal. Returns (ΔE(Δx), Δx symbol).
    """
    A_, B_, C_ = ch2.derive_one_period_map()
    z_next = A_ * sp.Matrix([x_j, v_j]) + B_ * (-k_p * x_j) - C_ * s * f_C
    step = sp.Symbol("Delta_x", real=True)
    v_of_step = sp.solve(sp.Eq(z_next[0], x_j + step), v_j)[0]
    change = _energy(z_next[0], z_next[1]) - _energy(x_j, v_j)
    return sp.collect(sp.expand(change.subs(v_j, v_of_step)), step), step


@cache
def derive_modified_energy() -> tuple[sp.Expr, sp.Matrix]:
    """(H, P): H = zᵀ P z with Wᵀ P W = det(W) P, scaled so that H = k_p x²/2 + ….

    Solving the linear equations for a symmetric P gives
    H = m v²/2 + k_p x²/2 − (k_p t_s/4) x v, so H_{j+1} = (1 + p/2) H_j exactly
    without friction. H is positive definite iff p < 16.
    """
    W, _ = ch2.derive_map()
    W_phys = W.subs(_TO_PHYSICAL)
    a, b, c = sp.symbols("a b c")
    P = sp.Matrix([[a, b], [b, c]])
    equations = list((W_phys.T * P * W_phys - W_phys.det() * P).applyfunc(sp.expand))
    solution = sp.solve(equations, [b, c], dict=True)[0]
    P = P.subs(solution).subs(a, k_p / 2).applyfunc(sp.simplify)
    z = sp.Matrix([x, v])
    return sp.expand((z.T * P * z)[0]), P


@cache
def derive_effective_viscous_damping() -> sp.Expr:
    """b_eq = 4 f_C/(π ω A): Coulomb and viscous dissipation equal over x = A cos ωt.

    |v| = A ω sin ωt on the first half period; the cycle is twice that.
    """
    tt = sp.Symbol("tt", positive=True)
    b_eq = sp.Symbol("b_eq", positive=True)
    velocity = sp.diff(A * sp.cos(omega * tt), tt)
    half = (0, sp.pi / omega)
    coulomb = 2 * sp.integrate(f_C * (-velocity), (tt, *half))
    viscous = 2 * sp.integrate(b_eq * velocity**2, (tt, *half))
    return sp.solve(sp.Eq(coulomb, viscous), b_eq)[0]


@cache
def derive_zoh_negative_damping() -> sp.Expr:
    """b_ZOH = (m/t_s) ln(1 + p/2): the negative damping of the ZOH loop (magnitude).

    A continuous oscillator m ẍ + b ẋ + k_p x = 0 decays at Re r = (r₁ + r₂)/2 = −b/(2m);
    setting −b/(2m) = σ (the sampled growth rate) gives b = −2 m σ; the magnitude is
    returned, in physical variables.
    """
    r = sp.Symbol("r")
    b_ = sp.Symbol("b_c", real=True)
    roots = sp.solve(m * r**2 + b_ * r + k_p, r)
    decay = sp.simplify((roots[0] + roots[1]) / 2)
    b_matched = sp.solve(sp.Eq(decay, derive_growth_rate()), b_)[0]
    return sp.expand(-b_matched.subs(_TO_PHYSICAL))


@cache
def derive_zoh_negative_damping_colgate() -> sp.Expr:
    """Colgate's k_p t_s/2: the leading term of the series of b_ZOH in t_s."""
    return sp.series(derive_zoh_negative_damping(), t_s, 0, 2).removeO()


@cache
def derive_passivity_bound() -> sp.Expr:
    """A < 8 f_C/(π ω k_p t_s): Colgate–Schenkel b > k_p t_s/2 with b = b_eq(A)."""
    return sp.solve(sp.Eq(derive_effective_viscous_damping(), derive_zoh_negative_damping_colgate()), A)[0]


def _in_groups(expr: sp.Expr) -> sp.Expr:
    return sp.simplify(expr.subs(_GROUPS))


@cache
def derive_critical_position_passivity() -> sp.Expr:
    """x0_crit = 8 f0/(π √p): the passivity bound at ω = ω_n = √(k_p/m)."""
    return _in_groups(derive_passivity_bound().subs(omega, sp.sqrt(k_p / m)))


@cache
def derive_critical_position_dominant_frequency() -> sp.Expr:
    """x0_crit = 8 f0/(π θ): the passivity bound at the dominant frequency ω = θ/t_s."""
    return _in_groups(derive_passivity_bound().subs(omega, derive_dominant_frequency()))


# --------------------------------------------------------------------------- §3.3
@cache
def derive_samples_per_half_cycle() -> sp.Expr:
    """N = π/θ: a half cycle turns the state by π, each sample by θ (not an integer)."""
    return sp.pi / derive_dominant_angle()


@cache
def derive_half_cycle_growth() -> sp.Expr:
    """q = |λ|^N = (1 + p/2)^{π/(2θ)}: growth of the distance to the centre per half cycle.

    Written exp(N log1p(p/2)/2): the power of a rounded 1 + p/2 loses digits of q − 1 as p → 0.
    """
    power = sp.powsimp(derive_eigenvalue_modulus() ** derive_samples_per_half_cycle(), force=True)
    return sp.exp(log1p_form(sp.expand_log(sp.log(power), force=True)))


@cache
def derive_peak_map() -> sp.Expr:
    """A_{n+1} = q (A_n − f0) − f0 as a function of the symbols (A, q).

    From a peak A_n > 0 (v = 0) the body moves with s = −1, about the centre of the
    fixed-s map, (−s f0, 0) = (f0, 0) (``ch2_piecewise_map.derive_fixed_point``). The
    distance A_n − f0 grows by q and ends on the other side: x = f0 − q (A_n − f0);
    by symmetry the next peak magnitude is −x.
    """
    centre = ch2.derive_fixed_point()[0].subs(s, -1)
    return sp.expand(-(centre - q * (A - centre)))


@cache
def derive_peak_sequence() -> sp.Expr:
    """A_n = A* + (φ0 − A*) qⁿ: ``rsolve`` of the peak map with A_0 = φ0."""
    peak = sp.Function("A_peak")
    step = derive_peak_map()
    recursion = peak(n + 1) - step.subs(A, peak(n))
    return sp.simplify(sp.rsolve(recursion, peak(n), {peak(0): phi0}))


@cache
def derive_limit_cycle_in_q() -> sp.Expr:
    """A* = f0 (q + 1)/(q − 1): fixed point of the peak map (symbol q)."""
    return sp.factor(sp.solve(sp.Eq(A, derive_peak_map()), A)[0])


@cache
def derive_critical_position() -> sp.Expr:
    """x0_crit = f0 (q + 1)/(q − 1) with q = (1 + p/2)^{π/(2θ)}: the unstable limit cycle.

    Written with q − 1 = expm1(π log1p(p/2)/(2θ)), the same value without the cancellation
    of q − 1 as p → 0.
    """
    q_minus_1 = expm1(log1p_form(sp.expand_log(sp.log(derive_half_cycle_growth()), force=True)))
    return sp.simplify(derive_limit_cycle_in_q().subs(q, 1 + q_minus_1))


@cache
def derive_critical_position_coth() -> sp.Expr:
    """x0_crit = f0 coth(ln(q)/2) = f0 coth(π ln(1 + p/2)/(4θ)).

    (q + 1)/(q − 1) with q = e^{2u} is coth u; u = ln(q)/2 is read off the derived q.
    """
    u = sp.expand_log(sp.log(derive_half_cycle_growth()), force=True) / 2
    return f0 * sp.coth(sp.simplify(u))


@cache
def derive_envelope() -> sp.Expr:
    """Φ(t) = A* − (A* − φ0) e^{σ t}: the peak sequence with n = t/T_half, T_half = π t_s/θ."""
    half_period = sp.pi * t_s / derive_dominant_angle()
    limit_cycle = derive_limit_cycle_in_q()
    # A_n − A* = (φ0 − A*) × ratio; ratio = qⁿ, which becomes (1 + p/2)^{t/(2 t_s)} = e^{σ t}
    ratio = sp.simplify((derive_peak_sequence() - limit_cycle) / (phi0 - limit_cycle))
    grown = sp.powdenest(ratio.subs(n, t / half_period).subs(q, derive_half_cycle_growth()), force=True)
    a_star = derive_critical_position()
    return a_star + (phi0 - a_star) * grown


@cache
def derive_envelope_continuous_limit() -> sp.Expr:
    """lim_{t_s → 0} Φ(t) with k_p, m, f_C fixed: φ0 − 2 f0 ω_n t/π (Thesis Eq. (2.26)).

    The coth form of A* is used (same function, far quicker for ``limit``); for the limit
    the precision forms are written back as plain functions (log1p(u) = ln(1 + u), and
    atan2(y, x) = atan(y/x), valid here since Re λ = 1 − p/4 > 0 as t_s → 0).
    """
    a_star = derive_critical_position_coth()
    envelope = a_star - (a_star - phi0) * sp.exp(derive_growth_rate() * t)
    plain = sp.expand_func(envelope).replace(sp.atan2, lambda y, x: sp.atan(y / x))
    return sp.simplify(sp.limit(plain.subs(_TO_PHYSICAL), t_s, 0, "+"))


@cache
def derive_half_cycles_to_stop() -> sp.Expr:
    """n_real with A_{n_real} = f0 (symbol q); the stop takes ⌈n_real⌉ half cycles.

    The motion stops at the first reversal inside the stick band |x| ≤ f0, i.e. at the
    first k ≥ 1 with A_k ≤ f0 (A_k signed: a value in (−f0, 0) is a reversal on the same
    side, still inside the band). A_n decreases monotonically for f0 < φ0 < A*, so
    k = ⌈n_real⌉ = ⌈ln((A* − f0)/(A* − φ0))/ln q⌉. In the sampled system this is
    approximate: the last stop inside a period is tested against the *held* force.
    """
    nn = sp.Symbol("n_real", positive=True)
    peak = derive_peak_sequence().subs(n, nn)
    a_star = sp.Symbol("A_star", positive=True)
    peak = peak.subs(derive_limit_cycle_in_q(), a_star)
    solution = sp.solve(sp.Eq(peak, f0), nn)[0]
    return sp.simplify(sp.expand_log(solution, force=True)).subs(a_star, derive_limit_cycle_in_q())


@cache
def derive_special_subset_gain() -> sp.Expr:
    """p_N = 4[(1 + c²) − √(c⁴ + 3c²)], c = cos(π/N): θ = π/N exactly.

    cos²θ (1 + p/2) = (1 − p/4)² is a quadratic in p; of its two roots the one with
    sgn(1 − p/4) = sgn(cos θ) (≥ 0 for N ≥ 2), i.e. p ≤ 4, solves cos θ = … unsquared.
    Returns the expression in the symbol N (samples per half cycle).
    """
    c = sp.Symbol("c", nonnegative=True)
    real, _ = derive_eigenvalues()
    modulus = derive_eigenvalue_modulus()
    roots = sp.solve(sp.Eq(c**2 * modulus**2, real**2), p)
    # keep the root that satisfies the unsquared equation at c = 1/2 (N = 3)
    chosen = [r for r in roots if sp.simplify((real / modulus - c).subs(p, r).subs(c, sp.Rational(1, 2))) == 0]
    return sp.simplify(chosen[0]).subs(c, sp.cos(sp.pi / N))


@cache
def derive_special_subset_gain_accurate() -> sp.Expr:
    """p_N = 4 sin²(π/N)/(2 − sin²(π/N) + cos(π/N) √(4 − sin²(π/N))), without cancellation.

    (1 + c²) − √(c⁴ + 3c²) cancels as N grows (c → 1); multiplying by its conjugate turns
    the difference into 1 − c² = sin²(π/N) over a sum of positive terms.
    """
    c = sp.Symbol("c", nonnegative=True)
    gain = derive_special_subset_gain().subs(sp.cos(sp.pi / N), c)
    radical = sp.Add(*[t for t in sp.Add.make_args(gain) if t.has(sp.sqrt(c**2 + 3))])
    rest = gain - radical
    accurate = sp.factor(sp.expand(rest**2 - radical**2)) / (rest - radical)
    return sp.trigsimp(accurate.subs(c, sp.cos(sp.pi / N)))


# --------------------------------------------------------------------------- numeric
@cache
def derive_sticking_orbit() -> tuple[sp.Expr, sp.Expr, sp.Expr, sp.Expr]:
    """Few samples per half cycle (p >= 4): the half cycle that ends at rest, and its orbit.

    Start at rest at x0 > f0 (moving left, s = −1, f_u = −k_p x0). Period 1 is one parabola
    (Eq. 2.32) to (x1, v1). In period 2 the held force −k_p x1 brakes the body: its velocity
    vanishes at τ* = 2 t_s/(p − 2) (``ch2.derive_reversal_time``; independent of x0), which
    lies inside the period iff p >= 4, at x* = x(τ*). If |x1| <= f0 the held force cannot move
    it on, so it *sticks* there for the rest of the period and sample 2 is at rest at x* —
    a half cycle of exactly two samples, ending with v = 0 on a sample, whose amplitude map
    x0 − f0 → −x* − f0 is affine with slope s_p = p/2 − 1 + p/(p − 2) > 1. Its fixed point
    x* = −x0, the symmetric two-sample orbit, is unstable:

        x0_crit = f0 p²/(p² − 4p + 8)   (= 2 f0 at p = 4, the special gain of §3.3.2).

    On it x1 ∈ [−f0, f0] holds for every p (checked here). It is the critical position only
    while motions that grow away from it diverge rather than fall back to rest, which the
    simulated boundary shows up to p = 10 (Ch. 3 notebook; above it the set of stopping x0
    is no longer an interval). Returns (x0_crit, τ*/t_s, x1 on the orbit, slope), in p, psi.
    """
    x_piece = ch2.derive_specific_solution()
    x_start = sp.Symbol("x_0", positive=True)
    moving_left = {s: -1, ch2.t_j: 0}
    period_1 = x_piece.subs({**moving_left, ch2.x_j: x_start, ch2.v_j: 0, ch2.f_u: -k_p * x_start})
    x1 = sp.expand(period_1.subs(ch2.t, t_s))
    v1 = sp.expand(period_1.diff(ch2.t).subs(ch2.t, t_s))
    held_2 = -k_p * x1
    tau_star = sp.simplify(ch2.derive_reversal_time().subs({**moving_left, ch2.v_j: v1, ch2.f_u: held_2}))
    period_2 = x_piece.subs({**moving_left, ch2.x_j: x1, ch2.v_j: v1, ch2.f_u: held_2})
    x_rest = sp.simplify(period_2.subs(ch2.t, tau_star))
    orbit = sp.solve(sp.Eq(x_rest, -x_start), x_start)
    assert len(orbit) == 1
    x0_crit = sp.factor(sp.simplify(orbit[0].subs(_GROUPS)))
    fraction = sp.simplify((tau_star / t_s).subs(_GROUPS))
    x1_on_orbit = sp.simplify(x1.subs(x_start, orbit[0]).subs(_GROUPS))
    slope = sp.simplify(sp.diff(-x_rest, x_start).subs(_GROUPS))
    # on the orbit the body sticks after the velocity zero: -f0 <= x1 <= f0 for every p
    # (both margins are ratios of squares shifted by p = 2 + u, u real)
    u = sp.Symbol("u", real=True)
    for margin in ((x1_on_orbit + f0) / f0, (f0 - x1_on_orbit) / f0):
        assert sp.factor(sp.simplify(margin.subs(p, 2 + u))).is_nonnegative
    return x0_crit, fraction, x1_on_orbit, slope


def _peak_map_in_p() -> sp.Expr:
    return derive_peak_map().subs(q, derive_half_cycle_growth())


def _delayed_coefficients() -> sp.Matrix:
    return sp.Matrix(_monic_coefficients(derive_delayed_characteristic_polynomial()))


_P = {"p": Domain("open", 0, 16)}
_P_PSI = {"p": Domain("open", 0, 16), "psi": Domain("positive")}


def _against_the_boundary(*bounds: tuple[float, float, float, float]) -> Accuracy:
    """Relative errors against the true boundary (v0 = 0), each (p_low, p_high, min, max)."""
    return Accuracy("boundary", tuple(Bound("p", *b) for b in bounds))


# measured on 24 log-spaced p in [1e-3, 4], 11 evenly spaced in (4, 10.68] and p = 11 ... 15.9
# (tests/test_formula_accuracy.py); the peak map is exact at the special gains p_N
PEAK_MAP_ACCURACY = _against_the_boundary(
    (0, 0.1, -2.0e-5, 0.0),
    (0, 1, -8.9e-4, 5e-5),
    (0, 2, -8.9e-4, 1.45e-3),
    (2, 4, 0.0, 8.0e-3),
    (4, 10.69, -9.2e-3, 0.244),
    (10.69, 16, 0.12, 0.444),
)
DOMINANT_FREQUENCY_ACCURACY = _against_the_boundary((0, 0.1, -5.4e-3, 0.0), (0, 1, -6.0e-2, 0.0))
PASSIVITY_ACCURACY = _against_the_boundary((0, 0.1, -1.4e-2, 0.0), (0, 1, -0.14, 0.0))
# the search's resolution at rtol = 1e-7
STICKING_ORBIT_ACCURACY = _against_the_boundary((3.99, 10.68, -1.1e-8, 1.1e-8))

FORMULAS = (
    formula_table(
        # name, build, args, result, latex_name, description[, fields of this row]
        (
            "eigenvalue_modulus",
            derive_eigenvalue_modulus,
            ("p",),
            "|lambda| [1]",
            r"|\lambda|",
            "Modulus of the eigenvalues of W (frictionless sampled loop); > 1 for all p > 0",
        ),
        (
            "dominant_angle",
            derive_dominant_angle,
            ("p",),
            "theta [rad]",
            r"\theta",
            "Angle theta = arg(lambda) of the eigenvalues of W, turned per sample",
        ),
        (
            "dominant_frequency",
            derive_dominant_frequency,
            ("p", "t_s"),
            "omega_d [rad/s]",
            r"\omega_d",
            "Dominant angular frequency omega_d = theta/t_s of the sampled loop",
        ),
        (
            "growth_rate",
            derive_growth_rate,
            ("p", "t_s"),
            "sigma [1/s]",
            r"\sigma",
            "Exponential growth rate sigma = ln(1 + p/2)/(2 t_s) of the frictionless sampled loop",
        ),
        (
            "delayed_characteristic_coefficients",
            _delayed_coefficients,
            ("p",),
            "(1, a2, a1, a0) [1]",
            r"\mathbf{a}",
            "Coefficients (highest power first) of det(lambda I - M) of the unit-delay loop",
        ),
        (
            "delayed_map",
            lambda: derive_delayed_map()[0],
            ("p", "t_s"),
            "M [[1, s, 1], [1/s, 1, 1/s], [1, 0, 0]]",
            r"\mathbf{M}",
            "Frictionless one-period map of the unit-delay loop, state (x_j, v_j, x_{j-1})",
            {"equation": "derived here for §3.1 (cf. Thesis Eq. (2.21))"},
        ),
        *(
            (
                f"delayed_reversal_{case}",
                lambda i=i: derive_delayed_reversal()[i],
                ("p", "sigma"),
                "[A | b] [1]",
                rf"[\mathbf{{A}}\,|\,\mathbf{{b}}]_\mathrm{{{case.replace('_', ',')}}}",
                f"Unit delay: the reversal period as y_next = A y + b (scaled, centred, sign-flipped state) "
                f"when {when} (used by the phase-resolved delayed peak map)",
                {
                    "public": False,
                    "equation": "derived here for §3.3",
                    "domains": {"p": Domain("open", 0, 16), "sigma": Domain("closed", 0, 1)},
                },
            )
            for i, case, when in (
                (1, "slide", "the body slides through v = 0"),
                (
                    2,
                    "stick",
                    "the held force is inside the stick band: it rests from the velocity zero to the period's end",
                ),
                (
                    3,
                    "stick_two",
                    "both held forces are inside the stick band: it rests from the velocity zero for two periods",
                ),
            )
        ),
        (
            "pd_map",
            derive_pd_map,
            ("p", "d", "t_s"),
            "W_PD [[1, s], [1/s, 1]]",
            r"\mathbf{W}_{\mathrm{PD}}",
            "Frictionless one-period map of sampled PD control f_u = -k_p x_j - k_d v_j",
            {"domains": {"d": Domain("nonnegative")}},
        ),
        equation="derived here for §3.1",
        accuracy=EXACT,
        domains=_P,
    )
    + formula_table(
        (
            "modified_energy",
            lambda: derive_modified_energy()[0].subs({x: sym("x"), v: sym("v")}),
            ("x", "v", "m", "k_p", "t_s"),
            "H [J]",
            "H",
            "H = m v^2/2 + k_p x^2/2 - (k_p t_s/4) x v: grows by exactly 1 + p/2 per sample without friction",
            {"domains": {"x": Domain("finite"), "v": Domain("finite")}},
        ),
        equation="derived here for §3.2",
        accuracy=EXACT,
    )
    + formula_table(
        (
            "effective_viscous_damping",
            derive_effective_viscous_damping,
            ("f_C", "omega", "A"),
            "b_eq [N s/m (N m s/rad)]",
            r"b_\mathrm{eq}",
            "Viscous damping that dissipates as much as Coulomb friction over a cycle x = A cos(omega t)",
        ),
        (
            "zoh_negative_damping",
            derive_zoh_negative_damping,
            ("m", "k_p", "t_s"),
            "b_ZOH [N s/m (N m s/rad)]",
            r"b_\mathrm{ZOH}",
            "Magnitude of the negative viscous damping equivalent to the ZOH (matches the growth "
            "rate sigma; meaningful for p < 16, where the eigenvalues are complex)",
        ),
        (
            "zoh_negative_damping_colgate",
            derive_zoh_negative_damping_colgate,
            ("k_p", "t_s"),
            "b_ZOH [N s/m (N m s/rad)]",
            r"b_\mathrm{ZOH}^{(1)}",
            "Leading term k_p t_s/2 of the series of the ZOH negative damping in t_s",
            {"equation": "derived here for §3.2.1 (Colgate's leading-order value)"},
        ),
        equation="derived here for §3.2.1",
        accuracy=EXACT,
    )
    + formula_table(
        (
            "passivity_amplitude_bound",
            derive_passivity_bound,
            ("f_C", "omega", "k_p", "t_s"),
            "A_max [m (rad)]",
            r"A_\mathrm{max}",
            "Largest amplitude at which b_eq exceeds k_p t_s/2 (Colgate–Schenkel passivity)",
            {"domains": {}},
        ),
        (
            "critical_initial_position_passivity",
            derive_critical_position_passivity,
            ("p", "psi"),
            "x0_crit [m (rad)]",
            r"x_{0,\mathrm{crit}}^{\mathrm{pass}}",
            "Passivity estimate 8 f0/(pi sqrt(p)) of the critical initial position (omega = omega_n)",
            {"public": False, "accuracy": PASSIVITY_ACCURACY},
        ),
        (
            "critical_initial_position_dominant_frequency",
            derive_critical_position_dominant_frequency,
            ("p", "psi"),
            "x0_crit [m (rad)]",
            r"x_{0,\mathrm{crit}}^{\omega_d}",
            "Passivity estimate 8 f0/(pi theta) of the critical initial position (omega = theta/t_s)",
            {"public": False, "accuracy": DOMINANT_FREQUENCY_ACCURACY},
        ),
        equation="derived here for §3.2.2",
        accuracy=EXACT,
        domains=_P_PSI,
    )
    + formula_table(
        (
            "half_cycle_growth",
            derive_half_cycle_growth,
            ("p",),
            "q [1]",
            "q",
            "Growth q = (1 + p/2)^(pi/(2 theta)) of the distance to the shifted centre per half cycle",
            {"domains": _P},
        ),
        (
            "peak_map_next",
            _peak_map_in_p,
            ("A", "p", "psi"),
            "A_{n+1} [m (rad)]",
            r"A_{n+1}",
            "Next peak magnitude A_{n+1} = q (A_n - f0) - f0 (a value <= f0 means the motion stops)",
            {"domains": {"A": Domain("finite"), **_P_PSI}},
        ),
        (
            "critical_initial_position_sticking_orbit",
            lambda: derive_sticking_orbit()[0],
            ("p", "psi"),
            "x0_crit [m (rad)]",
            r"x_{0,\mathrm{crit}}^{(2)}",
            "Two-sample sticking orbit f0 p^2/(p^2 - 4p + 8): the critical initial position "
            "for 4 <= p <= 10.687 (use critical_initial_position(..., method='sticking_orbit'))",
            {
                "domains": {"p": Domain("open", 2, 16), "psi": Domain("positive")},
                "public": False,
                "accuracy": STICKING_ORBIT_ACCURACY,
            },
        ),
        (
            "special_subset_gain_accurate",
            derive_special_subset_gain_accurate,
            ("N",),
            "p_N [1]",
            "p_N",
            "Gain p_N with theta = pi/N, in a form without cancellation (meaningful for N >= 2; "
            "use special_subset_gain)",
            {"equation": "derived here for §3.3.2", "domains": {}, "public": False},
        ),
        (
            "critical_initial_position_peak_map",
            derive_critical_position,
            ("p", "psi"),
            "x0_crit [m (rad)]",
            r"x_{0,\mathrm{crit}}",
            "Unstable limit cycle f0 (q + 1)/(q - 1) = critical initial position for v0 = 0",
            {"public": False, "accuracy": PEAK_MAP_ACCURACY},
        ),
        equation="derived here for §3.3",
        accuracy=EXACT,
        domains=_P_PSI,
    )
)
