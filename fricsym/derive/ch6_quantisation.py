"""Beyond the thesis (notebook 06): the encoder's mid-riser quantiser and where the body rests.

The controller sees y_j = q(x_j) with the mid-riser quantiser of §2.1,
q(x) = Δ (floor(x/Δ) + 1/2), quantum Δ > 0 (2π/2000 rad for the thesis' 2000 counts/rev).

A body at rest (v = 0) at x stays there for good (P or PD control, no physical stiffness,
no integral action) iff the held force cannot break it loose at the next sample:
|k_p q(x)| <= f_S. With n = floor(x/Δ) this is |n + 1/2| <= c, c = f_S/(k_p Δ), a
condition on the cell only. Derived here:

* the rest set is the half-open interval [−N Δ, N Δ) with N = floor(c + 1/2): the stick
  band |x| <= f_S/k_p rounded to the nearest whole number of quanta (empty when
  f_S/k_p < Δ/2: the body can never stop and keeps moving);
* its half-width N Δ differs from f_S/k_p by at most Δ/2;
* |q(x)| >= Δ/2 for every x: with integral action the integral grows while the body sticks,
  so with Δ > 0 a PI(D) loop never comes to rest for good. Pure sympy.
"""

from __future__ import annotations

from functools import cache

import sympy as sp

from .spec import EXACT, FormulaSpec, sym

__all__ = [
    "derive_quantiser",
    "derive_rest_cells",
    "derive_rest_half_width",
    "derive_rest_width_error",
    "derive_quantiser_magnitude_bound",
    "FORMULAS",
]

Delta, k_p, f_S = (sym(n) for n in ("Delta", "k_p", "f_S"))
x = sp.Symbol("x", real=True)
cell = sp.Symbol("n", integer=True)  # floor(x/Δ)
c = sp.Symbol("c", positive=True)  # f_S/(k_p Δ): the stick band in quanta


@cache
def derive_quantiser() -> sp.Expr:
    """q(x) = Δ (floor(x/Δ) + 1/2), the mid-riser quantiser (Thesis §2.1, [58])."""
    return Delta * (sp.floor(x / Delta) + sp.Rational(1, 2))


@cache
def derive_rest_cells() -> tuple[sp.Expr, sp.Expr]:
    """(n_min, n_max): the cells n = floor(x/Δ) in which the body rests for good.

    |k_p q(x)| <= f_S with q = Δ (n + 1/2) is |n + 1/2| <= c; solved over the reals it is
    −c − 1/2 <= n <= c − 1/2, and for an integer n: ceiling(−c − 1/2) <= n <= floor(c − 1/2).
    """
    quantised = derive_quantiser().subs(sp.floor(x / Delta), cell)
    condition = sp.Abs(k_p * quantised) - f_S
    in_c = sp.simplify((condition / (k_p * Delta)).subs(f_S, c * k_p * Delta))
    nr = sp.Symbol("n_real", real=True)
    interval = sp.solve_univariate_inequality(in_c.subs(cell, nr) <= 0, nr, relational=False)
    assert isinstance(interval, sp.Interval) and not interval.left_open and not interval.right_open
    return sp.ceiling(interval.start), sp.floor(interval.end)


@cache
def derive_rest_half_width() -> sp.Expr:
    """N Δ with N = floor(f_S/(k_p Δ) + 1/2): the rest set is [−N Δ, N Δ).

    The union of the cells n_min..n_max is [n_min Δ, (n_max + 1) Δ); n_min = −N and
    n_max + 1 = N (asserted), so the set is symmetric up to its open right end (q(NΔ) =
    (N + 1/2) Δ is outside the band).
    """
    n_min, n_max = derive_rest_cells()
    N = sp.floor(c + sp.Rational(1, 2))
    assert sp.simplify(n_min.rewrite(sp.floor) + N) == 0  # ceiling(y) = −floor(−y)
    # n_max + 1 = floor(u) + 1 = floor(u + 1) = N with u = c − 1/2
    u = sp.Symbol("u", real=True)
    assert sp.floor(u + 1) - (sp.floor(u) + 1) == 0
    assert n_max == sp.floor(u).subs(u, c - sp.Rational(1, 2))
    assert sp.expand((u + 1).subs(u, c - sp.Rational(1, 2))) == N.args[0]
    return (N * Delta).subs(c, f_S / (k_p * Delta))


@cache
def derive_rest_width_error() -> tuple[sp.Expr, sp.Expr]:
    """(lower, upper) bounds of N Δ − f_S/k_p: (−Δ/2, Δ/2], from y − 1 < floor(y) <= y."""
    y = c + sp.Rational(1, 2)
    N = sp.floor(y)
    error = sp.expand((N - c) * Delta)
    lower = sp.expand(error.subs(N, y - 1))
    upper = sp.expand(error.subs(N, y))
    return lower, upper


@cache
def derive_quantiser_magnitude_bound() -> sp.Expr:
    """min |q(x)|/Δ = min_n |n + 1/2| = 1/2: the controller never sees zero."""
    nearest = [abs(sp.Integer(k) + sp.Rational(1, 2)) for k in (-1, 0)]  # the two cells around 0
    # |n + 1/2| grows away from these two cells (|n + 1/2| >= 1/2 for every integer n)
    assert sp.solve_univariate_inequality(
        sp.Abs(sp.Symbol("u", real=True) + sp.Rational(1, 2)) < sp.Rational(1, 2),
        sp.Symbol("u", real=True),
        relational=False,
    ) == sp.Interval.open(-1, 0)
    return min(nearest)


FORMULAS = (
    FormulaSpec(
        name="quantised_rest_half_width",
        build=derive_rest_half_width,
        args=("f_S", "k_p", "Delta"),
        equation="derived here (beyond the thesis: quantisation, cf. Thesis §2.1)",
        accuracy=EXACT,
        result="x_rest [m (rad)]",
        latex_name=r"N\Delta",
        description="Half-width N Delta, N = floor(f_S/(k_p Delta) + 1/2), of the set [-N Delta, N Delta) "
        "where a P/PD loop with a mid-riser quantiser rests for good",
    ),
)
