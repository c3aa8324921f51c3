"""§2.2 The continuous sliding oscillator, Thesis Eqs. (2.23)–(2.26).

φ̈ + ω_n² φ + f0 ω_n² sgn(φ̇) = 0,  φ(0) = φ0 > 0, φ̇(0) = 0                 (2.23)

Derived here, half cycle by half cycle: on the n-th half cycle the direction of motion
is s_n = −(−1)ⁿ, so the equation is linear with centre −s_n f0; ``dsolve`` gives the arc,
its end (the next peak) gives the peak recursion, ``rsolve`` solves it, and the pieces
combine into the closed form (2.24)

    φ(t) = (φ0 − f0 (2n + 1)) cos(ω_n t) + (−1)ⁿ f0,   n = ⌊ω_n t/π⌋,

valid while the peaks stay outside the stick band (φ0 − 2n f0 > f0). The peaks lie on
the linear envelope Φ(t) = φ0 − 2 f0 ω_n t/π (2.26); the staircase (2.25) is
φ0 − 2 f0 ⌊ω_n t/π⌋. Pure sympy.
"""

from __future__ import annotations

from functools import cache

import sympy as sp

from .spec import EXACT, Domain, FormulaSpec, sym

__all__ = [
    "derive_half_cycle_arc",
    "derive_peak_recursion",
    "derive_peaks",
    "derive_closed_form",
    "derive_envelopes",
    "verify_closed_form",
    "FORMULAS",
]

t = sym("t")
tau = sp.Symbol("tau", nonnegative=True)  # time since the start of the half cycle
n = sp.Symbol("n", integer=True, nonnegative=True)
A_n = sp.Symbol("A_n", positive=True)  # |peak| at the start of half cycle n
s = sp.Symbol("s", real=True)  # direction of motion on the half cycle, ±1
omega_n, f0, phi0 = sym("omega_n"), sym("f0"), sym("phi0")


def equation_of_motion(x: sp.Expr, direction: sp.Expr) -> sp.Expr:
    """Left-hand side of (2.23) with sgn(φ̇) replaced by the fixed ``direction``."""
    return x.diff(t, 2) + omega_n**2 * x + f0 * omega_n**2 * direction


@cache
def derive_half_cycle_arc() -> tuple[sp.Expr, sp.Symbol]:
    """Arc that starts at rest at x = X0 with direction s: x(τ) = −s f0 + (X0 + s f0) cos(ω_n τ).

    Returns ``(arc, X0)``.
    """
    x = sp.Function("x")
    X0 = sp.Symbol("X0", real=True)
    ode = sp.Eq(x(t).diff(t, 2) + omega_n**2 * x(t) + f0 * omega_n**2 * s, 0)
    sol = sp.dsolve(ode, x(t), ics={x(0): X0, x(t).diff(t).subs(t, 0): 0}).rhs
    return sp.simplify(sol.subs(t, tau)), X0


@cache
def derive_peak_recursion() -> sp.Expr:
    """|peak| after half cycle n: A_{n+1} = A_n − 2 f0 (from the arc at ω_n τ = π).

    A peak on the positive side (x = A_n > 0) starts a half cycle with s = −1; the arc
    ends at rest at ω_n τ = π on the other side; by symmetry the same holds for the
    negative side.
    """
    arc, X0 = derive_half_cycle_arc()
    end = arc.subs({tau: sp.pi / omega_n, s: -1, X0: A_n})
    return sp.simplify(-end)  # the next peak is negative: its magnitude


@cache
def derive_peaks() -> sp.Expr:
    """|peak n| = φ0 − 2 n f0 (rsolve of the peak recursion with A_0 = φ0)."""
    a = sp.Function("a")
    step = derive_peak_recursion().subs(A_n, a(n))
    return sp.simplify(sp.rsolve(a(n + 1) - step, a(n), {a(0): phi0}))


@cache
def derive_closed_form() -> sp.Expr:
    """Eq. (2.24) for half cycle n: φ(t) = (φ0 − f0 (2n + 1)) cos(ω_n t) + (−1)ⁿ f0.

    The n-th arc starts at t_n = nπ/ω_n from the peak (−1)ⁿ |A_n| with direction
    s_n = −(−1)ⁿ; substituting τ = t − t_n and simplifying with n integer gives one
    expression for all half cycles (n = ⌊ω_n t/π⌋).
    """
    arc, X0 = derive_half_cycle_arc()
    sign = (-1) ** n
    piece = arc.subs({s: -sign, X0: sign * derive_peaks(), tau: t - n * sp.pi / omega_n})
    piece = sp.expand_trig(sp.expand(piece))
    piece = sp.simplify(piece.subs({sp.sin(sp.pi * n): 0, sp.cos(sp.pi * n): sign}))
    return sp.collect(sp.expand(piece), sp.cos(omega_n * t))


@cache
def derive_envelopes() -> tuple[sp.Expr, sp.Expr]:
    """Eqs. (2.25)–(2.26): (staircase φ(t), linear envelope Φ(t)).

    The staircase is the peak magnitude of the current half cycle, φ0 − 2 f0 ⌊ω_n t/π⌋;
    removing the floor function joins its corners into the line Φ(t) = φ0 − 2 f0 ω_n t/π,
    which passes exactly through every peak (t = nπ/ω_n).
    """
    peaks = derive_peaks()
    staircase = peaks.subs(n, sp.floor(omega_n * t / sp.pi))
    linear = peaks.subs(n, omega_n * t / sp.pi)
    return staircase, sp.expand(linear)


@cache
def verify_closed_form() -> dict[str, sp.Expr]:
    """Symbolic checks of (2.24); each entry must be zero.

    ``ode_residual``: the piece of half cycle n satisfies (2.23) with sgn(φ̇) = −(−1)ⁿ;
    ``position_jump`` and ``velocity_jump``: consecutive pieces n − 1 and n meet at
    t_n = nπ/ω_n with equal position and velocity (both at rest there).
    ``peak_on_envelope``: the peak at t_n lies on the linear envelope Φ.
    """
    phi_n = derive_closed_form()
    direction = -((-1) ** n)
    ode_residual = sp.simplify(equation_of_motion(phi_n, direction))
    t_n = n * sp.pi / omega_n
    prev = phi_n.subs(n, n - 1)

    def at_tn(expr: sp.Expr) -> sp.Expr:
        e = sp.expand_trig(sp.expand(expr.subs(t, t_n)))
        return sp.simplify(e.subs({sp.sin(sp.pi * n): 0, sp.cos(sp.pi * n): (-1) ** n}))

    position_jump = at_tn(phi_n - prev)
    velocity_jump = at_tn(phi_n.diff(t) - prev.diff(t))
    velocity_at_tn = at_tn(phi_n.diff(t))
    _, linear = derive_envelopes()
    peak_on_envelope = sp.simplify(at_tn(phi_n * (-1) ** n) - linear.subs(t, t_n))
    return {
        "ode_residual": ode_residual,
        "position_jump": position_jump,
        "velocity_jump": velocity_jump,
        "velocity_at_peak": velocity_at_tn,
        "peak_on_envelope": peak_on_envelope,
    }


def _linear_envelope() -> sp.Expr:
    return derive_envelopes()[1]


def _number_of_half_cycles() -> sp.Expr:
    # the motion stops at the first peak inside the stick band: φ0 − 2 n f0 ≤ f0
    return sp.ceiling((phi0 - f0) / (2 * f0))


def _stop_time() -> sp.Expr:
    return _number_of_half_cycles() * sp.pi / omega_n


def _closed_form_in_spec_symbols() -> sp.Expr:
    # (-1)^n = cos(pi n) for the integer half-cycle index; the cosine keeps a real (non-NaN)
    # value if a non-integer n is passed
    n_any = sym("n")  # not declared integer, so cos(pi n) is not folded back into (-1)^n
    return derive_closed_form().subs(n, n_any).subs((-1) ** n_any, sp.cos(sp.pi * n_any))


def _staircase() -> sp.Expr:
    return derive_envelopes()[0]


FORMULAS = (
    FormulaSpec(
        "sliding_oscillator_position",
        _closed_form_in_spec_symbols,
        ("phi0", "f0", "omega_n", "t", "n"),
        "Thesis Eq. (2.24)",
        "Position of the continuous sliding oscillator on half cycle n "
        "(integer n = floor(omega_n t/pi) while it moves)",
        "phi [m (rad)]",
        domains={"t": Domain("nonnegative"), "n": Domain("nonnegative")},
        latex_name=r"\varphi(t)",
        accuracy=EXACT,
    ),
    FormulaSpec(
        "sliding_oscillator_staircase_envelope",
        _staircase,
        ("phi0", "f0", "omega_n", "t"),
        "Thesis Eq. (2.25)",
        "Peak magnitude of the current half cycle, phi0 - 2 f0 floor(omega_n t/pi)",
        "phi [m (rad)]",
        domains={"t": Domain("nonnegative")},
        latex_name=r"\phi(t)",
        accuracy=EXACT,
    ),
    FormulaSpec(
        "sliding_oscillator_envelope",
        _linear_envelope,
        ("phi0", "f0", "omega_n", "t"),
        "Thesis Eq. (2.26)",
        "Linear envelope Phi(t) of the continuous sliding oscillator",
        "Phi [m (rad)]",
        domains={"t": Domain("nonnegative")},
        latex_name=r"\Phi(t)",
        accuracy=EXACT,
    ),
    FormulaSpec(
        "sliding_oscillator_half_cycles_to_stop",
        _number_of_half_cycles,
        ("phi0", "f0"),
        "derived here for §2.2 from Eq. (2.24)",
        "Number of half cycles until the continuous sliding oscillator sticks (first peak with |x| <= f0)",
        "n_s [1]",
        latex_name="n_s",
        accuracy=EXACT,
    ),
    FormulaSpec(
        "sliding_oscillator_stop_time",
        _stop_time,
        ("phi0", "f0", "omega_n"),
        "derived here for §2.2 from Eq. (2.24)",
        "Time at which the continuous sliding oscillator comes to rest for good",
        "t_s,stop [s]",
        latex_name=r"t_{\mathrm{stop}}",
        accuracy=EXACT,
    ),
)
