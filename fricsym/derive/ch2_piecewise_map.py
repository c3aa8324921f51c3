"""§2.3 Piecewise analytical solution and the discrete map, Thesis Eqs. (2.28)–(2.35).

m ẍ + f_C sgn(ẋ) = f_u(t_j) on [t_j, t_j + t_s)                         (2.28)

Between two sampling instants, with the direction of motion s = sgn(ẋ) fixed, the
equation is a linear ODE with constant right-hand side. It is integrated here with
``dsolve`` (general solution 2.30, constants 2.31, specific solution 2.32), evaluated at
t_{j+1} (2.33), and with the proportional law f_u = −k_p x_j the map
z_{j+1} = W z_j − w s (2.34) is *read off* as a Jacobian (2.35). Pure sympy.
"""

from __future__ import annotations

from collections.abc import Sequence
from functools import cache

import sympy as sp

from .spec import EXACT, Domain, FormulaSpec, sym

__all__ = [
    "derive_general_solution",
    "derive_specific_solution",
    "derive_one_period_map",
    "derive_map",
    "derive_fixed_point",
    "derive_reversal_time",
    "read_off_period_map",
    "FORMULAS",
]

t, t_j = sp.symbols("t t_j", real=True)
x_j, v_j = sp.symbols("x_j v_j", real=True)
f_u = sp.Symbol("f_u", real=True)
s = sp.Symbol("s", real=True)  # direction of motion, ±1
C1, C2 = sp.symbols("C1 C2")
m, f_C, k_p, t_s, p, psi = (sym(n) for n in ("m", "f_C", "k_p", "t_s", "p", "psi"))


@cache
def derive_general_solution() -> sp.Expr:
    """Eq. (2.30): x_gen(t) for ẋ > 0 (s = +1), with integration constants C1, C2.

    Returns the expression for general s (s = +1 gives the thesis' form).
    """
    x = sp.Function("x")
    ode = sp.Eq(m * x(t).diff(t, 2) + f_C * s, f_u)
    return sp.dsolve(ode, x(t)).rhs


@cache
def derive_integration_constants() -> dict[sp.Symbol, sp.Expr]:
    """Eq. (2.31): C1, C2 from x(t_j) = x_j, ẋ(t_j) = v_j."""
    x_gen = derive_general_solution()
    eqs = [sp.Eq(x_gen.subs(t, t_j), x_j), sp.Eq(x_gen.diff(t).subs(t, t_j), v_j)]
    return sp.solve(eqs, [C1, C2], dict=True)[0]


@cache
def derive_specific_solution() -> sp.Expr:
    """Eq. (2.32): x_spec(t) = (f_u − s f_C)/(2m) (t − t_j)² + v_j (t − t_j) + x_j."""
    return sp.expand(derive_general_solution().subs(derive_integration_constants()))


@cache
def derive_one_period_map() -> tuple[sp.Matrix, sp.Matrix, sp.Matrix]:
    """Eq. (2.33): (A, B, C) with z_{j+1} = A z_j + B f_u − C s f_C, z = (x, v).

    Obtained by evaluating the specific solution and its derivative at t_j + t_s.
    """
    x_spec = derive_specific_solution()
    return read_off_period_map(x_spec, t, t_j + t_s, state=(x_j, v_j), force=f_u, direction=s, friction=f_C)


def read_off_period_map(
    x_piece: sp.Expr,
    time: sp.Symbol,
    end: sp.Expr,
    *,
    state: Sequence[sp.Symbol],
    force: sp.Symbol,
    direction: sp.Symbol,
    friction: sp.Symbol,
) -> tuple[sp.Matrix, sp.Matrix, sp.Matrix]:
    """(A, B, C) of z_{j+1} = A z_j + B f_u − C s f_C from one closed-form piece x(time).

    Evaluates the piece and its derivative at ``end``, reads the matrices off as
    Jacobians, and asserts that the map is affine in (z_j, f_u, s). Shared by §2.3 and §5.1.
    """
    z_next = sp.Matrix([x_piece.subs(time, end), x_piece.diff(time).subs(time, end)]).applyfunc(sp.expand)
    z = sp.Matrix(state)
    A = z_next.jacobian(z)
    B = z_next.diff(force)
    C = -z_next.diff(direction) / friction
    residual = (z_next - (A * z + B * force - C * direction * friction)).applyfunc(sp.simplify)
    assert residual == sp.zeros(2, 1), "the one-period map is not affine in (z, f_u, s)"
    return A, B, C


@cache
def derive_map() -> tuple[sp.Matrix, sp.Matrix]:
    """Eqs. (2.34)–(2.35): W and w of z_{j+1} = W z_j − w s under f_u = −k_p x_j.

    The entries are rewritten in the dimensionless groups p = k_p t_s²/m and
    psi = f_C t_s²/m.
    """
    A, B, C = derive_one_period_map()
    W_phys = A + B * sp.Matrix([[-k_p, 0]])
    w_phys = C * f_C
    groups = {k_p: p * m / t_s**2, f_C: psi * m / t_s**2}
    W = W_phys.subs(groups).applyfunc(sp.simplify)
    w = w_phys.subs(groups).applyfunc(sp.simplify)
    return W, w


@cache
def derive_fixed_point() -> sp.Matrix:
    """Fixed point of the affine map for fixed s: (−s f0, 0), f0 = psi/p = f_C/k_p."""
    W, w = derive_map()
    x, v = sp.symbols("x v", real=True)
    z = sp.Matrix([x, v])
    sol = sp.solve(list(W * z - w * s - z), [x, v], dict=True)[0]
    return sp.Matrix([sol[x], sol[v]])


@cache
def derive_reversal_time() -> sp.Expr:
    """Time after t_j at which the velocity of the piece with direction s vanishes.

    t* = −m v_j/(f_u − s f_C); a reversal (or a stop) happens inside the period iff
    0 < t* < t_s.
    """
    v_spec = derive_specific_solution().diff(t)
    tau = sp.Symbol("tau", real=True)
    root = sp.solve(sp.Eq(v_spec.subs(t, t_j + tau), 0), tau)
    return sp.simplify(root[0])


def _W() -> sp.Matrix:
    return derive_map()[0]


def _w() -> sp.Matrix:
    return derive_map()[1]


FORMULAS = (
    FormulaSpec(
        name="W",
        build=_W,
        args=("p", "t_s"),
        equation="Thesis Eq. (2.35)",
        accuracy=EXACT,
        description="Matrix W of the sampled sliding-oscillator map z_{j+1} = W z_j − w sgn(ẋ), z = (x, v)",
        result="W [[1, s], [1/s, 1]]",
        latex_name=r"\mathbf{W}",
    ),
    FormulaSpec(
        name="w",
        build=_w,
        args=("psi", "t_s"),
        equation="Thesis Eq. (2.35)",
        accuracy=EXACT,
        description="Friction vector w of the map z_{j+1} = W z_j − w sgn(ẋ)",
        result="w [m (rad), m/s (rad/s)]",
        latex_name=r"\mathbf{w}",
        domains={"psi": Domain("nonnegative")},
    ),
)
