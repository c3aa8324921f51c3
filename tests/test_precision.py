"""Every generated formula against the same sympy expression evaluated by mpmath at 50 digits.

Each formula has a stated range per argument (below; the spec's domain where that is a
bounded interval). Over the product of log-spaced grids that include both ends of every
range (and 0 where the range starts at 0, both signs for a finite argument), every entry of
the result must agree with the 50-digit value of the same expression to 1e-10 relative.
The Ch. 5 Taylor branches are also checked against the closed forms they were derived
from (at 50 digits, delta < 0.1): the truncation, not only the evaluation.
"""

import math

import numpy as np
import pytest
import sympy as sp

import fricsym as fs
from fricsym._lambdify import reference_formula, specs
from fricsym.derive import ch5_viscous_friction as ch5
from fricsym.derive.spec import FormulaSpec, sym

TOLERANCE = 1e-10
POINTS = 600  # grid points per formula: about POINTS ** (1/number of arguments) per argument
WIDE = (1e-6, 1e6)  # a dimensional argument (resistance, inductance, mass, time ...) that only scales
EDGE = 1e-9  # an open end is approached to this relative distance

#: stated ranges where the spec's domain is unbounded, or narrower where the formula says so:
#: name -> {argument: (low, high)}; a pair is log-spaced with both ends, a list is taken as is
RANGES = {
    # integer or small-count arguments
    "n_step_map": {"p": (1e-12, 16 * (1 - EDGE)), "n_samples": [0, 1, 2, 3, 7, 30, 100, 200]},
    "special_subset_gain_accurate": {"N": [2, 3, 4, 5, 8, 13, 30, 100, 1000, 10**4]},
    "sliding_oscillator_position": {"n": [0, 1, 2, 5, 10, 100], "t": (0.0, 1e3), "omega_n": (1e-3, 1e3)},
    "continuous_peak_sequence": {
        "n": [0, 1, 2, 5, 10, 100],
        "q": [1e-3, 0.01, 0.1, 0.5, 0.9, 0.99, 1.01, 1.1, 2.0, 10.0],
    },
    "continuous_peak_sequence_undamped": {"n": [0, 1, 2, 5, 10, 100]},
    # ζ → 1: q = exp(π ζ/√(1 − ζ²)) leaves double range at ζ ≈ 0.99998
    "continuous_half_cycle_growth": {"zeta": (1e-12, 0.9999)},
    "continuous_limit_cycle_amplitude": {"zeta": (1e-12, 0.9999)},
    # the Ch. 5 branches where their composites use them, and the Ch. 5 formulas
    **{
        f"{name}_closed_form": {"delta": (0.1, 1e3)}
        for name in (
            "W_damped",
            "w_damped",
            "neimark_sacker_gain",
            "flip_gain",
            "partial_period_response",
            "pd_delayed_gain_limit",
        )
    },
    **{
        f"{name}_series": {"delta": (1e-12, 0.1 * (1 - EDGE))}
        for name in (
            "W_damped",
            "w_damped",
            "neimark_sacker_gain",
            "flip_gain",
            "partial_period_response",
            "pd_delayed_gain_limit",
        )
    },
}
#: name -> floor: the error is taken relative to max(|value|, floor). The Jury margins cross zero
#: on the stability boundaries, where no evaluation in double keeps relative digits; there
#: they are held to 1e-10 x floor absolute
FLOORS = {
    "pd_schur_margins_delayed": 1e-5,
    # a residual meant to vanish (at the phase of the critical velocity): compared with its terms' scale, 1
    "stick_slip_phase_residual": 1.0,
}
#: name -> condition on the arguments: the part of the grid where the stated range applies
CONDITIONS = {
    # e_ss = (psi - psi_hat + delta V t_s)/p: near exact compensation psi - psi_hat cancels, and the result
    # is then good to an ulp of psi/p, not of itself: the stated precision holds away from it
    "ramp_tracking_error": lambda p, psi, psi_hat, delta, V, t_s: np.abs(psi - psi_hat) >= 1e-3 * psi,
    # c = zeta/sqrt(1 - zeta^2) inherits the rounding of 1 - zeta^2 as zeta -> 1 (as the hunting cycles do)
    "stick_slip_phase_residual": lambda chi, zeta: zeta <= 0.9999,
    "partial_period_response_closed_form": lambda sigma, delta: delta * sigma >= 0.1,  # the composite's split
    # real for 1 + δη > 0; nearer than 1e-6 to the singularity the rounding of δη dominates
    "reversal_fraction_damped": lambda delta, eta: 1 + delta * eta >= 1e-6,
    # the quasi-static hunting cycle: an underdamped slip, zeta = (d + delta)/(2 sqrt(p)) < 1
    **{
        f"hunting_{key}_quasi_static": (lambda p, d, delta, *rest: (d + delta) / (2 * np.sqrt(p)) <= 0.9999)
        for key in ("amplitude", "period")
    },
}
_DIMENSIONLESS = {
    "p": (1e-8, 1e3),
    "d": (0.0, 100.0),
    "delta": (1e-12, 1e3),
    "psi": (1e-6, 1.0),
    "p_i": (0.0, 10.0),
    "sigma": (0.0, 1.0),
    "f0": (1e-6, 1.0),
    "phi0": (1e-6, 1e3),
    "A": (1e-6, 1e3),
    "x": (1e-6, 1e3),
    "v": (1e-6, 1e3),
    "eta": (1e-6, 1e3),
    "omega": (1e-3, 1e6),
    "t": (0.0, 1e3),
    "n": (0.0, 1e3),
    "kappa": (1e-3, 1e3),
    "r_S": (1 + 1e-9, 1e3),
}


def stated_range(name, arg):
    """The stated range of ``arg`` for formula ``name``: RANGES, else the bounded domain, else a default."""
    if arg in RANGES.get(name, {}):
        return RANGES[name][arg]
    domain = specs()[name].domain(arg)
    if domain.kind == "open" and math.isinf(domain.high):  # a half-line: the table's range
        return _DIMENSIONLESS.get(arg, WIDE)
    if domain.kind == "open":
        return (domain.low * (1 + EDGE) if domain.low else 1e-12, domain.high * (1 - EDGE))
    if domain.kind == "closed":
        return (domain.low, domain.high)
    low, high = _DIMENSIONLESS.get(arg, WIDE)
    if domain.kind != "nonnegative" and low == 0.0:
        low = 1e-12
    return (low, high)


def axis(name, arg, n):
    stated = stated_range(name, arg)
    if isinstance(stated, list):
        return np.array(stated, dtype=float)
    low, high = stated
    values = np.geomspace(max(low, 1e-12), high, n)
    if low == 0.0:
        values = np.concatenate([[0.0], values])
    if specs()[name].domain(arg).kind == "finite":
        values = np.concatenate([-values[::-1], values])
    return values


def grid(name):
    args = specs()[name].args
    n = max(3, min(40, math.ceil(POINTS ** (1 / len(args)))))
    axes = [axis(name, a, n) for a in args]
    points = [m.ravel() for m in np.meshgrid(*axes, indexing="ij")]
    if name in CONDITIONS:
        inside = CONDITIONS[name](*points)
        points = [p[inside] for p in points]
    return points


def relative_error(got, reference, floor=0.0):
    """Per point: the largest relative error over the entries (|got| where the reference is 0)."""
    scale = np.where(reference != 0, np.maximum(np.abs(reference), floor), 1.0)
    error = np.abs(got - reference) / scale
    return error.reshape(error.shape[0], -1).max(axis=1)


def measure(name):
    """(worst relative error, the arguments there, number of points) of formula ``name`` on its grid."""
    spec = specs()[name]
    formula = fs.formulas.formula(name)
    points = grid(name)
    reference = reference_formula(spec)
    exact = np.array([reference(*values) for values in zip(*points, strict=False)])
    keep = np.all(np.isfinite(exact).reshape(len(exact), -1), axis=1)  # off the formula's real domain
    with np.errstate(all="ignore"):
        got = np.asarray(formula(*[p[keep] for p in points]))
    got = got.reshape(exact[keep].shape)
    error = relative_error(got, exact[keep], FLOORS.get(name, 0.0))
    worst = int(np.argmax(error))
    return (
        float(error[worst]),
        {a: float(p[keep][worst]) for a, p in zip(spec.args, points, strict=False)},
        int(keep.sum()),
    )


@pytest.mark.parametrize("name", sorted(specs()))
def test_formula_precision_over_its_stated_range(name):
    worst, where, n_points = measure(name)
    assert n_points >= min(50, len(grid(name)[0])), n_points
    assert worst < TOLERANCE, (worst, where)


# -- the series branches are the functions (truncation), not only precise polynomials ------------
def _exact(name, build, args):
    return reference_formula(FormulaSpec(name=name, build=build, args=args, equation="", description="", result=""))


SERIES_AXES = {
    "p": np.geomspace(1e-8, 1e3, 5),
    "d": np.array([0.0, 0.01, 1.0, 100.0]),
    "t_s": np.array([1e-3]),
    "psi": np.array([0.3]),
    "sigma": np.array([0.0, 1e-6, 0.5, 1.0]),
    "delta": np.geomspace(1e-8, 0.0999, 8),
}


#: the series branches (and the Piecewise margins) -> the closed form they were derived from
EXACT = {
    "W_damped_series": lambda: ch5.derive_damped_map()[0],
    "w_damped_series": lambda: ch5.derive_damped_map()[1],
    "neimark_sacker_gain_series": ch5.derive_neimark_sacker_gain,
    "flip_gain_series": ch5.derive_flip_gain,
    "partial_period_response_series": lambda: ch5.derive_partial_period_response().xreplace({ch5.sigma: sym("sigma")}),
    "pd_delayed_gain_limit_series": lambda: sp.Matrix(ch5.derive_pd_delayed_gain_limit()),
    "pd_schur_margins": lambda: ch5.derive_pd_schur_margins(0),
    "pd_schur_margins_delayed": lambda: ch5.derive_pd_schur_margins(1),
}


@pytest.mark.parametrize("name, exact_build", sorted(EXACT.items()))
def test_series_branch_equals_the_closed_form_below_the_split(name, exact_build):
    """At 50 digits, the Taylor branch against the closed form it was derived from, delta < 0.1."""
    spec = specs()[name]
    series = reference_formula(spec)
    exact = _exact(f"{name}_exact_reference", exact_build, spec.args)
    points = [m.ravel() for m in np.meshgrid(*(SERIES_AXES[a] for a in spec.args), indexing="ij")]
    worst = 0.0
    for values in zip(*points, strict=False):
        truth = exact(*values)
        scale = np.maximum(np.abs(truth), FLOORS.get(name, 0.0))
        error = np.abs(series(*values) - truth) / np.where(scale > 0, scale, 1.0)
        worst = max(worst, float(np.max(error)))
    assert worst < 1e-12, worst
