"""Beyond the thesis (notebook 10): tracking a ramp, stick-slip and friction compensation.

m ẍ + b ẋ + f_C sgn(ẋ) = u_j on [t_j, t_j + t_s),
u_j = k_p e_j + k_d (V − v_j) + f̂_C sgn(v_j),   e_j = r_j − x_j,   r_j = r_0 + V t_j,

the loop of ``fricsym.simulation.system`` with the measured velocity, no stiffness (k = 0) and
no quantiser; stiction f_S ≥ f_C holds the body at rest while |u_j| ≤ f_S. Derived here, from
the one-period map of §5.1 (``ch5_viscous_friction.derive_one_period_map``, with damping b):

* the sampled error map of smooth sliding (v > 0 over the period): in ε_j = (e_j, V − v_j) it is
  affine, ε_{j+1} = N ε_j + n, with N the frictionless PD loop matrix A + B K, K = (−k_p, −k_d),
  of §5.3 (asserted), so the sliding state is stable iff frictionless PD control is
  (``fricsym.formulas.pd_stable``): friction, constant while the motion keeps its direction,
  adds no damping to it;
* its fixed point, the steady tracking error e_ss = (f_C − f̂_C + b V)/k_p (PD; the same with
  the unit delay), and e_ss = 0 with integral action (the integral supplies f_C − f̂_C + b V);
  with k > 0 the spring force k x grows along the ramp and there is no constant error (left out);
* stick-slip of PD control started at rest: after the break-away the motion is the linear
  loop about the sliding state, and within a period the velocity is monotone (b ≥ 0), so the
  motion stays smooth iff every sampled velocity after the break-away is > 0. With the break
  at the sample j_b = ⌊q⌋ + 1, q = (f_S − k_d V)/(k_p V t_s), and the break phase
  θ = j_b − q ∈ (0, 1], the n-th velocity is linear in V: it is > 0 iff V > Vn(θ), a ratio of
  entries of the n-th power of the loop map (``derive_sampled_sliding_velocity``; exact). The
  sampled critical velocity follows from it in ``fricsym.formulas.ch7``;
* the classic continuous spring–block result (mass m, spring k_p and damper k_d pulled at V,
  static f_S, kinetic f_C, damping b): the motion after the break-away sticks again iff the next
  minimum of the velocity reaches 0; at the critical speed the phase χ = ω_d t of that minimum
  solves cos χ − c sin χ = e^{−c χ}, c = ζ/√(1 − ζ²), ζ = (k_d + b)/(2 √(k_p m)), and
  Vc = (f_S − f_C)/k_p · ω_d e^{−c χ}/(−sin χ); for small damping Vc ≈ (f_S − f_C)/√(4π ζ k_p m);
* friction compensation in regulation (P control): the sliding centre moves to
  −s (f_C − f̂_C)/k_p, and at rest the compensation is off (sgn 0 = 0), so the body still sticks
  while |k_p x| ≤ f_S: the final error band is |x| ≤ f_S/k_p whatever f̂_C;
* friction compensation in the hunting of PID control with stiction (the quasi-static cycle of
  ``ch6_integral.derive_hunting_cycle``): the compensation acts only while the body slips
  (sgn v̂ = 0 at rest), so the break-away still needs f_S but the slip runs against f_C − f̂_C.
  The amplitude a* = (f_S − f_C + f̂_C)(1 + q)/(2 k_p) grows with f̂_C: compensation makes the
  hunting wider and its wind-up shorter (valid while the body sticks at the turns,
  (1 + q)(f_S − f_C + f̂_C) ≤ 2 f_S).

Pure sympy.
"""

from __future__ import annotations

from functools import cache

import sympy as sp
from sympy.codegen.cfunctions import expm1

from . import ch5_viscous_friction as ch5
from . import ch6_integral as ch6
from .spec import EXACT, Accuracy, Domain, formula_table, sym

__all__ = [
    "derive_tracking_error_map",
    "derive_tracking_fixed_point",
    "derive_tracking_error",
    "derive_tracking_error_delayed",
    "derive_tracking_error_integral",
    "derive_sliding_stability",
    "derive_sampled_sliding_velocity",
    "derive_continuous_stick_slip",
    "derive_continuous_critical_velocity",
    "derive_continuous_critical_velocity_small_damping",
    "derive_compensated_centre",
    "derive_hunting_compensated",
    "FORMULAS",
]

m, b, f_C, f_S, k_p, k_d, k_i, t_s = (sym(n) for n in ("m", "b", "f_C", "f_S", "k_p", "k_d", "k_i", "t_s"))
p, psi, psi_hat, d, delta, r_S, zeta, V = (sym(n) for n in ("p", "psi", "psi_hat", "d", "delta", "r_S", "zeta", "V"))
chi, p_i = sym("chi"), sym("p_i")
f_hat = sp.Symbol("fhat_C", nonnegative=True)  # the compensation f̂_C [N], psi_hat = f̂_C t_s²/m
e_j, de_j, u_held, integral = sp.symbols("e_j edot_j u_jm1 I_jm1", real=True)
r_j = sp.Symbol("r_j", real=True)
t = sp.Symbol("t", nonnegative=True)
theta = sp.Symbol("theta", positive=True)  # break phase j_b − q ∈ (0, 1]
a_n, c_n, g_n = sp.symbols("a_n c_n g_n", real=True)  # entries of the n-th power of the loop map

_GROUPS = {
    k_p: p * m / t_s**2,
    f_C: psi * m / t_s**2,
    b: delta * m / t_s,
    k_d: d * m / t_s,
    f_hat: psi_hat * m / t_s**2,
    f_S: r_S * psi * m / t_s**2,
}


def _plant_step(x: sp.Expr, v: sp.Expr, u: sp.Expr) -> sp.Matrix:
    """(x_{j+1}, v_{j+1}) of the §5.1 map for a held force u, sliding forwards (s = +1)."""
    A, B, C = ch5.derive_one_period_map()
    return A * sp.Matrix([x, v]) + B * u - C * f_C


def _error_step(e: sp.Expr, de: sp.Expr, u: sp.Expr) -> sp.Matrix:
    """(e_{j+1}, V − v_{j+1}) from the error state (e_j, V − v_j) of a ramp at r_j, force u held."""
    x_next, v_next = _plant_step(r_j - e, V - de, u)
    return sp.Matrix([sp.expand(r_j + V * t_s - x_next), sp.expand(V - v_next)])


@cache
def derive_tracking_error_map() -> tuple[sp.Matrix, sp.Matrix]:
    """(N, n) of ε_{j+1} = N ε_j + n while sliding forwards, ε = (e_j, V − v_j) (physical units).

    u_j = k_p e_j + k_d (V − v_j) + f̂_C (measured velocity, no delay); the ramp position r_j
    drops out (asserted): with k = 0 the loop is invariant under a shift along the ramp.
    """
    eps_next = _error_step(e_j, de_j, k_p * e_j + k_d * de_j + f_hat)
    assert all(sp.simplify(entry.diff(r_j)) == 0 for entry in eps_next)
    N = eps_next.jacobian(sp.Matrix([e_j, de_j])).applyfunc(sp.simplify)
    n = (eps_next - N * sp.Matrix([e_j, de_j])).applyfunc(sp.simplify)
    return N, n


@cache
def derive_tracking_fixed_point() -> sp.Matrix:
    """The steady sliding state (e_ss, 0): the fixed point of the error map (solved, not typed in)."""
    N, n = derive_tracking_error_map()
    fixed = (sp.eye(2) - N).LUsolve(n).applyfunc(sp.simplify)
    assert sp.simplify(fixed[1]) == 0  # the body moves at the ramp speed
    return fixed


@cache
def derive_tracking_error() -> sp.Expr:
    """e_ss = (f_C − f̂_C + b V)/k_p = (psi − psi_hat + delta V t_s)/p, PD without delay."""
    e_ss = derive_tracking_fixed_point()[0]
    expected = (f_C - f_hat + b * V) / k_p
    assert sp.simplify(e_ss - expected) == 0
    return sp.simplify(e_ss.subs(_GROUPS))


@cache
def derive_tracking_error_delayed() -> sp.Expr:
    """With the unit delay (state (e_j, V − v_j, u_{j−1})) the steady error is the same e_ss."""
    step = _error_step(e_j, de_j, u_held)
    u_new = k_p * e_j + k_d * de_j + f_hat
    E, DE, U = sp.symbols("E DE U", real=True)
    equations = [(step[0] - e_j), (step[1] - de_j), (u_new - u_held)]
    solution = sp.solve([q.subs({e_j: E, de_j: DE, u_held: U}) for q in equations], [E, DE, U], dict=True)
    assert len(solution) == 1 and sp.simplify(solution[0][DE]) == 0
    return sp.simplify(solution[0][E].subs(_GROUPS))


@cache
def derive_tracking_error_integral() -> tuple[sp.Expr, sp.Expr]:
    """With integral action (u_j = k_p e_j + k_d (V − v_j) + k_i I_j + f̂_C, I_j = I_{j−1} + t_s e_j)
    the steady error is 0 and the integral holds k_i I = f_C − f̂_C + b V. Returns (e_ss, k_i I)."""
    current = integral + t_s * e_j
    step = _error_step(e_j, de_j, k_p * e_j + k_d * de_j + k_i * current + f_hat)
    E, DE, I_ = sp.symbols("E DE I", real=True)
    equations = [step[0] - e_j, step[1] - de_j, current - integral]
    solution = sp.solve([q.subs({e_j: E, de_j: DE, integral: I_}) for q in equations], [E, DE, I_], dict=True)
    assert len(solution) == 1
    e_ss = sp.simplify(solution[0][E])
    force = sp.simplify(k_i * solution[0][I_])
    assert e_ss == 0 and sp.simplify(solution[0][DE]) == 0
    return e_ss, force


@cache
def derive_sliding_stability() -> sp.Expr:
    """The sliding state is stable iff frictionless PD control is: N = A + B K and
    det(λ I − N) is §5.3's PD polynomial (both asserted). Returns that polynomial (in p, d, δ)."""
    N, _ = derive_tracking_error_map()
    A, B, _ = ch5.derive_one_period_map()
    assert (N - (A + B * sp.Matrix([[-k_p, -k_d]]))).applyfunc(sp.simplify) == sp.zeros(2, 2)
    poly = sp.expand(sp.simplify((ch5.lam * sp.eye(2) - N).det().subs(_GROUPS)))
    assert sp.simplify(poly - ch5.derive_pd_characteristic_polynomial(0)) == 0
    return poly


@cache
def derive_sampled_sliding_velocity() -> sp.Expr:
    """The ramp speed Vn(θ) at which the n-th sampled velocity after the break-away is 0.

    PD control (f̂_C included) started at rest at x = 0 on the ramp r_j = V t_j. At rest the
    force is u_j = k_p V t_j + k_d V (no compensation: sgn 0 = 0); it breaks the body loose at
    the first sample with u_j > f_S, j_b = ⌊q⌋ + 1, q = (f_S − k_d V)/(k_p V t_s), so
    k_p V t_{j_b} = f_S − k_d V + θ k_p V t_s with the break phase θ ∈ (0, 1]. The error
    about the sliding state there is ξ_0 = (x − x_ss, 0 − V), x_ss = r_{j_b} − e_ss; the first
    period lacks the compensation, so ε_1 = N ξ_0 − B f̂_C and ε_n = N^{n−1} ε_1. In the
    scaled state (x, t_s v) let a_n, c_n be the (2, 2), (2, 1) entries of the scaled N^n and g_n
    the second entry of N^{n−1} times the scaled response to a unit held force (all of §5.3's
    PD map): t_s v_n = t_s V (1 − a_n) + c_n ξ_0 − psi_hat g_n. v_n > 0 iff V > Vn where this
    is > 0 (solved here for V). Returns Vn t_s in p, psi, psi_hat, d, δ, r_S, θ, a_n, c_n, g_n.
    """
    e_ss = derive_tracking_error()  # in the groups
    # k_p r_{j_b} = f_S − k_d V + θ k_p V t_s, in the groups:
    rb = (r_S * psi - d * V * t_s + theta * p * V * t_s) / p  # r_{j_b} [m]
    xi0 = -(rb - e_ss)  # x − x_ss with x = 0
    w0 = -V * t_s  # scaled t_s (v − V)
    velocity = V * t_s + a_n * w0 + c_n * xi0 - psi_hat * g_n  # t_s v_n
    (speed,) = sp.solve(sp.Eq(velocity, 0), V)
    return sp.simplify(speed * t_s)


@cache
def derive_continuous_stick_slip() -> tuple[sp.Expr, sp.Symbol, sp.Symbol, sp.Symbol]:
    """The continuous spring–block after the break-away: w = ẋ − V and its initial values.

    m ẍ = k_p (V t − x) + k_d (V − ẋ) − b ẋ − f_C while sliding; stuck at x = 0 until the spring
    and damper force k_p V t + k_d V reaches f_S (at t_1). Differentiating, w obeys
    m ẅ + (k_d + b) ẇ + k_p w = 0 with w(t_1) = −V and ẇ(t_1) = (f_S − f_C)/m (from the equation
    of motion at t_1). Its underdamped general solution e^{−ατ} (C1 cos ω_d τ + C2 sin ω_d τ),
    checked to solve it for α = (k_d + b)/(2m), ω_d = √(k_p/m − α²), is fitted to these values.
    Returns (w(τ), V, α, ω_d), τ = t − t_1, with α and ω_d as symbols.
    """
    x = sp.Function("x")
    sliding = sp.Eq(m * x(t).diff(t, 2), k_p * (V * t - x(t)) + k_d * (V - x(t).diff(t)) - b * x(t).diff(t) - f_C)
    t_1 = sp.solve(sp.Eq(k_p * V * t + k_d * V, f_S), t)[0]
    acceleration = sp.solve(sliding, x(t).diff(t, 2))[0].subs({x(t).diff(t): 0, x(t): 0, t: t_1})
    assert sp.simplify(acceleration - (f_S - f_C) / m) == 0
    differentiated = sp.expand(sliding.lhs.diff(t) - sliding.rhs.diff(t))
    w = sp.Function("w")
    homogeneous = differentiated.subs(x(t).diff(t, 3), w(t).diff(t, 2)).subs(x(t).diff(t, 2), w(t).diff(t))
    homogeneous = homogeneous.subs(x(t).diff(t), w(t) + V)
    assert sp.simplify(homogeneous - (m * w(t).diff(t, 2) + (k_d + b) * w(t).diff(t) + k_p * w(t))) == 0
    alpha, omega_d = sp.symbols("alpha omega_d", positive=True)  # (k_d + b)/(2m), damped frequency
    general = sp.exp(-alpha * t) * (sp.Symbol("C1") * sp.cos(omega_d * t) + sp.Symbol("C2") * sp.sin(omega_d * t))
    check = m * general.diff(t, 2) + (k_d + b) * general.diff(t) + k_p * general
    on_roots = check.subs({alpha: (k_d + b) / (2 * m), omega_d: sp.sqrt(k_p / m - (k_d + b) ** 2 / (4 * m**2))})
    assert sp.simplify(on_roots) == 0
    constants = sp.solve(
        [general.subs(t, 0) + V, general.diff(t).subs(t, 0) - acceleration], sp.symbols("C1 C2"), dict=True
    )[0]
    return general.subs(constants), V, alpha, omega_d


@cache
def derive_continuous_critical_velocity() -> tuple[sp.Expr, sp.Expr]:
    """(the phase condition, Vc): cos χ − c sin χ − e^{−cχ} = 0 and Vc in χ, ζ (scaled).

    At the critical speed the next minimum of w = ẋ − V after the break-away, at τ*, is w = −V:
    w(τ*) = −V and ẇ(τ*) = 0, two equations linear in (V, f_S − f_C). A non-zero solution needs
    their determinant to vanish (the condition on χ = ω_d τ*, with c = α/ω_d = ζ/√(1 − ζ²));
    V then follows from the second. In the groups: ω t_s = √p, ζ = (d + δ)/(2√p),
    (f_S − f_C)/k_p = (r_S − 1) psi/p. Returns (residual(χ, ζ), Vc(p, psi, r_S, ζ, χ, t_s)).
    """
    w, V, alpha, omega_d = derive_continuous_stick_slip()
    drop = sp.Symbol("Delta_f", positive=True)  # f_S − f_C
    w = sp.expand(w.subs(f_S, f_C + drop))
    W1, W2 = w.coeff(V), sp.expand(w - w.coeff(V) * V).coeff(drop)
    assert sp.simplify(w - V * W1 - drop * W2) == 0
    c = sp.Symbol("c", positive=True)
    to_phase = {t: chi / omega_d, alpha: c * omega_d}
    rows = [(W1 + 1, W2), (W1.diff(t), W2.diff(t))]
    det = sp.simplify(sp.expand((rows[0][0] * rows[1][1] - rows[0][1] * rows[1][0]).subs(to_phase)))
    residual = sp.cos(chi) - c * sp.sin(chi) - sp.exp(-c * chi)
    ratio = sp.simplify(det / residual)
    assert sp.simplify(ratio - sp.exp(-c * chi) / m) == 0  # det = e^{−cχ} residual/m: same zeros
    speed = sp.simplify((-drop * W2.diff(t) / W1.diff(t)).subs(to_phase))
    # on the condition e^{−cχ} = cos χ − c sin χ the speed is drop ω_d e^{−cχ}/(m ω² (−sin χ))
    omega2 = omega_d**2 * (1 + c**2)
    claimed = drop * omega_d * sp.exp(-c * chi) / (m * omega2 * -sp.sin(chi))
    on_condition = sp.simplify((speed - claimed).subs(sp.exp(-c * chi), sp.cos(chi) - c * sp.sin(chi)))
    on_condition = sp.simplify(on_condition.subs(sp.exp(c * chi), 1 / (sp.cos(chi) - c * sp.sin(chi))))
    assert on_condition == 0
    # m ω² = m ω_d² (1 + c²) = k_p, ω_d = √(k_p/m) √(1 − ζ²), c = ζ/√(1 − ζ²), f_S − f_C = (r_S − 1) f_C
    physical = (claimed * m * omega2 / k_p).subs(
        {omega_d: sp.sqrt(k_p / m) * sp.sqrt(1 - zeta**2), drop: (r_S - 1) * f_C}
    )
    c_of_zeta = zeta / sp.sqrt(1 - zeta**2)
    velocity = sp.simplify(sp.powsimp(physical.subs(c, c_of_zeta).subs(_GROUPS), force=True))
    return residual.subs(c, c_of_zeta), velocity


@cache
def derive_continuous_critical_velocity_small_damping() -> sp.Expr:
    """Vc ≈ (f_S − f_C)/√(4π ζ k_p m), the leading term as ζ → 0, in p, psi, r_S, ζ, t_s.

    With χ = 2π − ε and c = γ ε², the condition's leading order (ε²) fixes γ = 1/(4π), so
    ε = √(4π c); then Vc = (f_S − f_C)/k_p · ω/ε to leading order.
    """
    residual, scaled = derive_continuous_critical_velocity()
    eps, gamma = sp.symbols("epsilon gamma", positive=True)
    c = sp.Symbol("c", positive=True)
    in_c = sp.cos(chi) - c * sp.sin(chi) - sp.exp(-c * chi)
    expansion = sp.series(in_c.subs({chi: 2 * sp.pi - eps, c: gamma * eps**2}), eps, 0, 3).removeO()
    (gamma_value,) = sp.solve(sp.expand(expansion / eps**2), gamma)
    assert sp.simplify(gamma_value - 1 / (4 * sp.pi)) == 0
    # leading order: sin(ε) ≈ ε = √(c/γ), e^{−cχ} ≈ 1, √(1 − ζ²) ≈ 1, c ≈ ζ
    leading = ((r_S - 1) * psi / p) * sp.sqrt(p) / sp.sqrt(zeta / gamma_value) / t_s
    return sp.simplify(leading)


@cache
def derive_compensated_centre() -> sp.Expr:
    """The centre of P control with compensation moving in direction s: x = −s (f_C − f̂_C)/k_p.

    u_j = −k_p x_j + f̂_C s; the fixed point of the §5.1 map for a fixed s. Returned scaled,
    −s (psi − psi_hat)/p.
    """
    A, B, C = ch5.derive_one_period_map()
    X, Vx = sp.symbols("X Vx", real=True)
    z_next = A * sp.Matrix([X, Vx]) + B * (-k_p * X + f_hat * ch5.s) - C * ch5.s * f_C
    solution = sp.solve(list(z_next - sp.Matrix([X, Vx])), [X, Vx], dict=True)
    assert len(solution) == 1 and sp.simplify(solution[0][Vx]) == 0
    return sp.simplify(solution[0][X].subs(_GROUPS))


@cache
def derive_hunting_compensated() -> dict[str, sp.Expr]:
    """The quasi-static hunting cycle of PID control with stiction and compensation f̂_C.

    The cycle of ``ch6_integral.derive_hunting_cycle`` with the slip against f_C − f̂_C: during
    the slip sgn(v̂) = sgn(v) = +1 (the velocity e^{−αt} sin(ω_d t) > 0 on (0, π/ω_d)), at rest
    the compensation is 0. Returns ``"amplitude"`` a* = E (1 + q)/(2p) in (p, d, delta, psi,
    psi_hat, r_S), with the force excess E = psi (r_S − 1) + psi_hat = (f_S − f_C + f̂_C) t_s²/m,
    and ``"period"`` T*/t_s = 2 (T_stick + π/ω_d)/t_s in (p, d, delta, p_i, psi, psi_hat, r_S),
    T_stick/t_s = 2p (psi r_S (1 − q) + (psi − psi_hat)(1 + q))/(p_i E (1 + q)); each written
    in q and E and asserted equal to the derived cycle; at psi_hat = 0 both equal ch6's (asserted).
    """
    cycle = ch6.derive_hunting_cycle(f_C - f_hat)
    groups = {**_GROUPS, k_i: p_i * m / t_s**3}
    scaled = {key: sp.simplify((cycle[key] / t_s).subs(groups)) for key in ("stick_time", "slip_time", "period")}
    amplitude = sp.simplify((cycle["amplitude_physical"]).subs(groups))
    for expr in (*scaled.values(), amplitude):
        assert not expr.free_symbols & {m, t_s, f_C, f_hat}
    # written with the overshoot q = e^{-a} of the slip and the force excess E = psi (r_S - 1) + psi_hat;
    # the stick time's numerator f_S - k_p a* as psi r_S (1 - q) + (psi - psi_hat)(1 + q): two terms
    # >= 0 up to exact compensation (their difference cancelled at psi_hat -> psi as zeta -> 0), 1 - q by expm1
    zeta_d = (d + delta) / (2 * sp.sqrt(p))
    exponent = sp.pi * zeta_d / sp.sqrt(1 - zeta_d**2)
    overshoot = sp.exp(-exponent)
    excess = psi * (r_S - 1) + psi_hat
    results = {
        "amplitude": excess * (1 + overshoot) / (2 * p),
        "period": 2
        * (
            2
            * p
            * (-psi * r_S * expm1(-exponent) + (psi - psi_hat) * (1 + overshoot))
            / (p_i * excess * (1 + overshoot))
            + scaled["slip_time"]
        ),
    }
    assert sp.simplify(results["amplitude"] - amplitude) == 0
    assert sp.simplify(results["period"].replace(expm1, lambda x: sp.exp(x) - 1) - scaled["period"]) == 0
    plain = ch6.derive_hunting_quasi_static()
    for key in results:
        at_zero = results[key].subs(psi_hat, 0).replace(expm1, lambda x: sp.exp(x) - 1)
        assert sp.simplify(at_zero - plain[key]) == 0
    return results


def _hunting(key: str) -> sp.Expr:
    return derive_hunting_compensated()[key]


def _phase_residual() -> sp.Expr:
    return derive_continuous_critical_velocity()[0]


def _velocity_at_phase() -> sp.Expr:
    return derive_continuous_critical_velocity()[1].subs(zeta, (d + delta) / (2 * sp.sqrt(p)))


def _small_damping() -> sp.Expr:
    return derive_continuous_critical_velocity_small_damping().subs(zeta, (d + delta) / (2 * sp.sqrt(p)))


_TRACKING = {"psi_hat": Domain("nonnegative"), "delta": Domain("nonnegative"), "V": Domain("positive")}
_STICK = {"d": Domain("nonnegative"), "delta": Domain("nonnegative"), "r_S": Domain("open", 1.0, float("inf"))}
_HUNTING_VALIDITY = (
    "; valid for p << 1, slow wind-up (small p_i), zeta = (d + delta)/(2 sqrt(p)) < 1, k = 0, and while the "
    "body sticks at the turns, (1 + q)(f_S - f_C + f_hat_C) <= 2 f_S"
)
_HUNTING_CHECKS = {
    "amplitude": "10: the derived compensated hunting amplitude within 7 %",
    "period": "10: the derived compensated hunting period long by at most 27 %",
}

FORMULAS = formula_table(
    # name, build, args, result, latex_name, description[, fields of this row]
    (
        "ramp_tracking_error",
        derive_tracking_error,
        ("p", "psi", "psi_hat", "delta", "V", "t_s"),
        "e_ss [m (rad)]",
        r"e_{\mathrm{ss}}",
        "Steady error r - x of PD control sliding along the ramp r = V t (V > 0) with compensation "
        "psi_hat: (f_C - f_hat_C + b V)/k_p; measured velocity, k = 0, any delay; 0 with integral action",
        {"domains": _TRACKING, "accuracy": EXACT},
    ),
    (
        "stick_slip_phase_residual",
        _phase_residual,
        ("chi", "zeta"),
        "residual [1]",
        r"R(\chi, \zeta)",
        "cos chi - c sin chi - exp(-c chi), c = zeta/sqrt(1 - zeta^2): zero at the phase of the next "
        "velocity minimum at the continuous critical velocity (use critical_velocity_continuous)",
        {"domains": {"chi": Domain("positive"), "zeta": Domain("open", 0.0, 1.0)}, "public": False, "accuracy": EXACT},
    ),
    (
        "critical_velocity_continuous_at_phase",
        _velocity_at_phase,
        ("p", "psi", "d", "r_S", "delta", "t_s", "chi"),
        "Vc [m/s (rad/s)]",
        r"Vc",
        "Continuous spring-block critical velocity (f_S - f_C)/k_p omega_d exp(-c chi)/(-sin chi) at the "
        "root chi of stick_slip_phase_residual (use critical_velocity_continuous)",
        {"domains": {**_STICK, "chi": Domain("positive")}, "public": False, "accuracy": EXACT},
    ),
    (
        "critical_velocity_continuous_small_damping",
        _small_damping,
        ("p", "psi", "d", "r_S", "delta", "t_s"),
        "Vc [m/s (rad/s)]",
        r"Vc^{\zeta \to 0}",
        "Leading term (f_S - f_C)/sqrt(4 pi zeta k_p m) of the continuous critical velocity for small "
        "damping zeta = (k_d + b)/(2 sqrt(k_p m)) (use critical_velocity_continuous(method='small_damping'))",
        {
            "domains": _STICK,
            "public": False,
            "accuracy": Accuracy(checks=("10: the small-damping spring-block V_c is high by about 3 zeta",)),
        },
    ),
    *(
        (
            f"hunting_{key}_compensated",
            lambda key=key: _hunting(key),
            args,
            result,
            latex,
            text + _HUNTING_VALIDITY,
            {
                "equation": "derived here (beyond the thesis: compensation in quasi-static hunting)",
                "domains": {**_STICK, "psi_hat": Domain("nonnegative"), "p_i": Domain("positive")},
                "accuracy": Accuracy(checks=(_HUNTING_CHECKS[key],)),
            },
        )
        for key, args, result, latex, text in (
            (
                "amplitude",
                ("p", "d", "delta", "psi", "psi_hat", "r_S"),
                "a* [m (rad)]",
                r"a^*_{\hat{f}}",
                "Hunting amplitude (f_S - f_C + f_hat_C)(1 + q)/(2 k_p) of PID control with stiction and "
                "friction compensation f_hat_C (psi_hat), q the slip's overshoot exp(-pi zeta/sqrt(1 - zeta^2))",
            ),
            (
                "period",
                ("p", "d", "delta", "p_i", "psi", "psi_hat", "r_S"),
                "T*/t_s [1]",
                r"T^*_{\hat{f}}/t_s",
                "Hunting period over t_s of PID control with stiction and friction compensation psi_hat: two "
                "wind-up sticks and two slips",
            ),
        )
    ),
    equation="derived here (beyond the thesis: tracking)",
)
