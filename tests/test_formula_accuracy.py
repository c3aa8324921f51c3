"""Every formula states its accuracy once (``.accuracy``), and each stated figure is re-measured here.

* every generated formula (its FormulaSpec), every public composite and every method of a
  dispatcher states an :class:`~fricsym._accuracy.Accuracy`; one without fails with a message
  saying where to add it;
* each stated bound is measured against its reference (the true boundary of the exact sampled
  simulation, or the closed form a series truncates): it fails if the stated figure is better
  than measured, or far worse (its widest end not met to 10 %);
* each notebook check an accuracy names is recorded as passed in the executed notebook;
* an exact claim is made only where there is a derived expression, or says how it is exact.
"""

import functools
import pathlib

import mpmath
import numpy as np
import pytest
import sympy as sp

import fricsym as fs
from fricsym._accuracy import EXACT, REFERENCES, Accuracy, Bound
from fricsym._lambdify import derived_expression, specs
from fricsym._numeric import NumericFormula, Relation
from fricsym.book import notebook_checks
from fricsym.derive import ch5_viscous_friction as ch5
from fricsym.derive.spec import sym

F = fs.formulas
ROOT = pathlib.Path(__file__).resolve().parents[1]

WHERE = (
    "state it where the formula is defined: a FormulaSpec's accuracy= (fricsym.derive), a Relation's "
    "accuracy= (fricsym.formulas): EXACT for the derived result itself, else Accuracy(reference, bounds) "
    "or Accuracy(checks=('NN: notebook check',)) from fricsym._accuracy"
)


def _stated() -> list[tuple[str, object, Accuracy | None]]:
    """(label, callable, accuracy) of every formula: the generated ones, the composites, each method."""
    found = [(name, F.formula(name), spec.accuracy) for name, spec in specs().items()]
    for name in F.names():
        formula = getattr(F, name)
        if name in specs():
            continue
        if formula.methods:
            for method, equation in formula.methods.items():
                if isinstance(equation, Relation):  # a NumericFormula method is its spec's entry
                    found.append((f"{name}[{method}]", functools.partial(formula, method=method), equation.accuracy))
        elif isinstance(formula._equation, Relation):
            found.append((name, formula, formula._equation.accuracy))
    return found


STATED = _stated()


@pytest.mark.parametrize("label, accuracy", [(label, accuracy) for label, _, accuracy in STATED])
def test_every_formula_states_its_accuracy(label, accuracy):
    assert isinstance(accuracy, Accuracy), f"formula {label} states no accuracy: {WHERE}"


@pytest.mark.parametrize("name", sorted(specs()))
def test_the_generated_formula_carries_its_specs_accuracy(name):
    """The statement travels through the generated module: ``F.formula(name).accuracy`` is the spec's."""
    assert F.formula(name).accuracy == specs()[name].accuracy


def test_a_composite_shows_its_default_methods_accuracy():
    assert F.critical_initial_position.accuracy == specs()["critical_initial_position_peak_map"].accuracy
    assert (
        F.critical_initial_position_delayed.accuracy == F.critical_initial_position_delayed.methods["peak_map"].accuracy
    )
    assert F.W_damped.accuracy == specs()["W_damped_closed_form"].accuracy
    assert F.W_damped.accuracy.exact


@pytest.mark.parametrize("label, formula, accuracy", [s for s in STATED if s[2] is not None and s[2].exact])
def test_an_exact_claim_has_a_derived_expression_or_says_how(label, formula, accuracy):
    if isinstance(formula, NumericFormula):
        assert formula.expr is not None
        assert accuracy.describe() == "exact (symbolic identity)" or accuracy.note
    else:  # a relation has no expression: a numerical root, or a combination of exact closed forms
        assert accuracy.note, f"{label}: a relation is no symbolic identity; say how it is exact (note=) or give bounds"


# -- bounds against the true boundary -----------------------------------------------------------
CLAIM_GRID = np.concatenate([np.geomspace(1e-3, 4, 24), np.linspace(4, 10.68, 12)[1:], [11, 12, 13, 14, 15, 15.9]])
BOUNDED = [
    (label, formula, k, bound)
    for label, formula, accuracy in STATED
    if accuracy is not None
    for k, bound in enumerate(accuracy.bounds)
]


@pytest.fixture(scope="module")
def boundaries():
    # the full search is the reference: the claims are about the formulas, measured at its
    # resolution (the fast interval path agrees with it to rtol, not to its last digits)
    return {
        "boundary": fs.analysis.critical_initial_position_over_f0(CLAIM_GRID, rtol=1e-7, method="full"),
        "delayed boundary": fs.analysis.critical_initial_position_over_f0(CLAIM_GRID, delay=1, rtol=1e-7),
    }


def _check_bound(error: np.ndarray, bound: Bound, resolution: float) -> None:
    """The measured relative errors lie within the stated ones (3 % slack), and the stated widest end is met
    to 10 % (not loose), unless the stated figure is the measurement's resolution."""
    scale = max(abs(bound.error_min), abs(bound.error_max))
    slack = 0.03 * scale
    assert bound.error_min - slack <= error.min() and error.max() <= bound.error_max + slack, (
        f"stated {bound.describe()}, measured {error.min():.3g} ... {error.max():.3g}"
    )
    if bound.error_min == -bound.error_max:  # stated as |error| <= error_max
        widest = np.max(np.abs(error))
    else:
        widest = error.min() if abs(bound.error_min) >= abs(bound.error_max) else error.max()
    assert abs(widest) >= 0.9 * scale or scale <= resolution, (
        f"stated {bound.describe()} is loose: the widest measured error is {widest:.3g}"
    )


def _reference_of(label: str) -> str:
    return next(accuracy.reference for name, _, accuracy in STATED if name == label)


@pytest.mark.parametrize(
    "label, formula, k, bound",
    [c for c in BOUNDED if _reference_of(c[0]) in ("boundary", "delayed boundary")],
    ids=[f"{c[0]}-{c[2]}" for c in BOUNDED if _reference_of(c[0]) in ("boundary", "delayed boundary")],
)
def test_stated_bound_against_the_true_boundary(boundaries, label, formula, k, bound):
    """formula(p, psi = p) / (x0_crit / f0) - 1 on the grid points of the bound's range (f0 = 1)."""
    assert bound.argument == "p"
    sel = (CLAIM_GRID > bound.low) & (CLAIM_GRID <= bound.high)
    assert sel.sum() >= 2, f"{label}: the grid has too few points in {bound.describe()}"
    p = CLAIM_GRID[sel]
    error = np.asarray(formula(p, p, **dict(bound.at))) / boundaries[_reference_of(label)][sel] - 1
    _check_bound(error, bound, resolution=1.2e-8)  # the search resolves ~1e-8 at rtol = 1e-7


# -- bounds against the closed form a series truncates (50 digits) ---------------------------------
#: the series branches and the Piecewise margins -> the closed form they were derived from
CLOSED_FORMS = {
    **{
        f"{name}_series": f"{name}_closed_form"
        for name in ("W_damped", "w_damped", "neimark_sacker_gain", "flip_gain", "partial_period_response")
    },
    "pd_delayed_gain_limit_series": "pd_delayed_gain_limit_closed_form",
    "pd_schur_margins": lambda: ch5.derive_pd_schur_margins(0),
    "pd_schur_margins_delayed": lambda: ch5.derive_pd_schur_margins(1),
}
#: the other arguments, where the series is used (delta < 0.1)
SERIES_ARGUMENTS = {"p": (1e-3, 0.5, 3.0), "d": (0.0, 1.0), "t_s": (1e-3,), "psi": (0.3,), "sigma": (1e-6, 0.5, 1.0)}


def _mp(expr, args):
    return sp.lambdify([sym(a) for a in args], list(expr) if isinstance(expr, sp.MatrixBase) else [expr], "mpmath")


@pytest.mark.parametrize(
    "label, formula, k, bound",
    [c for c in BOUNDED if _reference_of(c[0]) == "closed form"],
    ids=[c[0] for c in BOUNDED if _reference_of(c[0]) == "closed form"],
)
def test_stated_bound_against_the_closed_form(label, formula, k, bound):
    """The truncation at 50 digits, relative to the largest entry (an entry may vanish), at the range's top
    end and below it, where the series is used."""
    spec = specs()[label]
    closed = CLOSED_FORMS[label]
    exact = derived_expression(specs()[closed]) if isinstance(closed, str) else closed()
    series, truth = _mp(derived_expression(spec), spec.args), _mp(exact, spec.args)
    errors = []
    deltas = (bound.high * (1 - 1e-9), bound.high / 2, bound.high / 10)
    others = [a for a in spec.args if a != bound.argument]
    for values in (
        np.array(np.meshgrid(*(SERIES_ARGUMENTS[a] for a in others), deltas, indexing="ij"))
        .reshape(len(others) + 1, -1)
        .T
    ):
        point = dict(zip([*others, bound.argument], values, strict=True))
        with mpmath.workdps(50):
            args = [mpmath.mpf(float(point[a])) for a in spec.args]
            got, want = series(*args), truth(*args)
            scale = max(abs(w) for w in want)
            errors += [float((g - w) / scale) for g, w in zip(got, want, strict=True)]
    _check_bound(np.array(errors), bound, resolution=0.0)


# -- notebook checks -------------------------------------------------------------------------------
CHECKS = notebook_checks(ROOT / "notebooks")
NAMED = [(label, check) for label, _, accuracy in STATED if accuracy is not None for check in accuracy.checks]


@pytest.mark.parametrize("label, check", NAMED)
def test_named_notebook_check_is_recorded_as_passed(label, check):
    notebook, name = check.split(": ", 1)
    found = [c for c in CHECKS if c["notebook"].startswith(notebook) and c["name"].startswith(name)]
    assert len(found) == 1, f"{label}: the accuracy names the check {check!r}, found {len(found)} such checks"
    assert found[0]["passed"], found[0]


# -- the statement itself --------------------------------------------------------------------------
def test_the_statement_reads_as_a_measurement():
    assert EXACT.describe() == "exact (symbolic identity)"
    stated = Accuracy("boundary", (Bound("p", 0, 2, -8.1e-9, 8.1e-9), Bound("p", 2, 4, 0.0, 8e-3, (("delta", 0.0),))))
    assert stated.describe() == (
        f"relative error against {REFERENCES['boundary']}: |error| <= 8.1e-09 for 0 < p <= 2; "
        "0 ... +0.8 % for 2 < p <= 4, delta = 0"
    )
    assert not stated.exact
    assert Accuracy(note="a numerical root").describe() == "exact: a numerical root"
    assert Accuracy(checks=("05: a check",)).describe() == "measured by the notebook checks '05: a check'"


@pytest.mark.parametrize(
    "fields, message",
    [
        ({"reference": "boundary"}, "bounds"),
        ({"bounds": (Bound("p", 0, 1, -1e-3, 1e-3),)}, "bounds"),
        ({"reference": "elsewhere", "bounds": (Bound("p", 0, 1, -1e-3, 1e-3),)}, "reference must be one of"),
        ({"checks": ("a check without its notebook",)}, "NN: name"),
    ],
)
def test_a_malformed_statement_is_a_clear_error(fields, message):
    with pytest.raises(ValueError, match=message):
        Accuracy(**fields)


def test_a_missing_statement_fails_with_where_to_state_it():
    with pytest.raises(AssertionError, match="states no accuracy: state it where the formula is defined"):
        test_every_formula_states_its_accuracy("a_new_formula", None)
