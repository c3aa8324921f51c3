"""Every public formula shows its equation, left = right; a dispatcher each of its methods'."""

import json
import pathlib
import re

import numpy as np
import pytest

import fricsym as fs
from fricsym._numeric import Formula, NumericFormula, Relation
from fricsym.formulas import _generated

F = fs.formulas
PUBLIC = F.names()
DISPATCHERS = [name for name in PUBLIC if getattr(getattr(F, name), "methods", None)]


def _sides(latex):
    lhs, _, rhs = latex.partition(" = ")
    return lhs.strip(), rhs.strip()


@pytest.mark.parametrize("name", PUBLIC)
def test_every_public_formula_is_an_equation(name):
    formula = getattr(F, name)
    assert isinstance(formula, (NumericFormula, Formula)), name
    lhs, rhs = _sides(formula.latex())
    assert lhs and rhs, formula.latex()
    assert formula._repr_latex_() == f"$\\displaystyle {formula.latex()}$"


@pytest.mark.parametrize("name", DISPATCHERS)
def test_a_dispatcher_shows_each_method(name):
    dispatcher = getattr(F, name)
    assert dispatcher.default in dispatcher.methods
    assert dispatcher.latex() == dispatcher.latex(method=dispatcher.default)
    for method, equation in dispatcher.methods.items():
        assert dispatcher.latex(method=method) == equation.latex()
        assert all(_sides(equation.latex()))
    with pytest.raises(ValueError, match="method"):
        dispatcher.latex(method="bogus")


def test_the_branches_are_reached_through_the_dispatcher_and_evaluate_alike():
    methods = F.critical_initial_position.methods
    assert {"peak_map", "dominant_frequency", "passivity"} <= set(methods)
    for method in ("peak_map", "dominant_frequency", "passivity"):
        assert methods[method] is F.formula(f"critical_initial_position_{method}")
        assert F.critical_initial_position(0.3, 1e-3, method=method) == methods[method](0.3, 1e-3)
        assert not hasattr(F, f"critical_initial_position_{method}")
    assert F.critical_initial_position.expr == methods["peak_map"].expr
    assert F.critical_initial_position_equivalent.methods["colgate"] is F.formula(
        "critical_initial_position_colgate_model"
    )
    assert F.critical_initial_position_latency(0.3, 1e-3, 0.5, method="passivity") == F.formula(
        "critical_initial_position_latency_passivity"
    )(0.3, 1e-3, 0.5)


def test_a_closed_form_composite_shows_the_derived_expression():
    closed = F.formula("W_damped_closed_form")
    assert F.W_damped.latex() == closed.latex()
    assert F.W_damped.expr == closed.expr
    assert r"\begin{matrix}" in F.W_damped.latex()


def test_without_a_closed_form_the_defining_relation_says_so():
    text = F.critical_initial_position_damped.latex()  # default: phase_resolved, an iteration
    assert isinstance(F.critical_initial_position_damped.methods["phase_resolved"], Relation)
    assert r"\sum_{n \ge 1}" in text and "no closed form" in text
    assert F.critical_initial_position_damped.expr is None
    assert "no closed form" not in F.critical_initial_position_damped.latex(method="passivity")
    with pytest.raises(ValueError, match="plain text"):
        Relation("x", "y", "a note with D_n")


def test_W_shows_its_matrix():
    assert F.W.latex().startswith(r"\mathbf{W}(p, t_s) = \left[\begin{matrix}")


def test_log1p_and_expm1_print_as_a_reader_writes_them():
    sidecar = pathlib.Path(_generated.__file__).with_suffix(".json")
    records = json.loads(sidecar.read_text(encoding="utf-8"))["formulas"]
    printed = " ".join(r["latex_rhs"] for r in records.values())
    assert not re.search(r"log ?1p|operatorname\{log1p\}|operatorname\{expm1\}|expm1", printed)
    uses_log1p = [n for n, r in records.items() if "log1p" in r["srepr"]]
    assert uses_log1p and all(r"\log{\left(1 " in records[n]["latex_rhs"] for n in uses_log1p)
    uses_expm1 = [n for n, r in records.items() if "expm1" in r["srepr"]]
    assert all("e^{" in records[n]["latex_rhs"] for n in uses_expm1)
    # growth_rate = ln(1 + p/2)/(2 t_s), written with log1p for its numerics
    assert F.growth_rate.latex() == r"\sigma(p, t_s) = \frac{\log{\left(1 + \frac{p}{2} \right)}}{2 t_s}"


def test_the_expm1_printer_brackets_the_difference():
    import sympy as sp
    from sympy.codegen.cfunctions import expm1

    from fricsym._lambdify import latex

    x, y = sp.symbols("x y")
    assert latex(2 * expm1(x)) == r"2 \left(e^{x} - 1\right)"
    assert latex(y - expm1(x)) == r"y - \left(e^{x} - 1\right)"
    assert latex(1 / expm1(x)) == r"\frac{1}{e^{x} - 1}"


# -- what is not a real number is a TypeError naming the argument -------------------------
SYS = fs.SampledOscillator(m=0.7, f_C=0.1, k_p=2.0, t_s=0.05)


@pytest.mark.parametrize(
    "call, name",
    [
        (lambda bad: F.W(bad, 0.01), "p"),
        (lambda bad: F.W(0.3, t_s=bad), "t_s"),
        (lambda bad: F.W_damped(0.3, bad, 0.01), "delta"),
        (lambda bad: F.critical_initial_position(bad, 1e-3), "p"),
        (lambda bad: F.critical_initial_position_damped(0.3, bad, 0.01), "psi"),
        (lambda bad: F.formula("critical_initial_position_peak_map")(0.3, bad), "psi"),
        (lambda bad: fs.simulate(SYS, bad, n_samples=3), "x0"),
        (lambda bad: fs.simulate(SYS, 1.0, bad, n_samples=3), "v0"),
        (lambda bad: fs.simulate_batch(SYS, [1.0, bad], n_samples=3), "x0"),
        (lambda bad: fs.SampledOscillator(m=bad, f_C=0.1, k_p=2.0, t_s=0.05), "m"),
    ],
)
@pytest.mark.parametrize("bad", [1 + 1j, np.complex128(0.3 + 0j), np.array([0.3, 0.2j]), True, np.True_, "0.3"])
def test_complex_bool_and_text_are_not_real_numbers(call, name, bad):
    with pytest.raises(TypeError, match=rf"\b{name}\b.*real number"):
        call(bad)


def test_a_bool_is_not_a_count():
    with pytest.raises(TypeError, match="n_samples"):
        fs.simulate(SYS, 1.0, n_samples=True)
    with pytest.raises(TypeError, match="N"):
        F.special_subset_gain(True)


def test_formulas_and_their_methods_pickle_by_name():
    import pickle

    for obj in (F.critical_initial_position, F.W_damped, F.critical_initial_position.methods["passivity"]):
        assert pickle.loads(pickle.dumps(obj)) is obj


def test_atan2_prints_as_one_operator_name():
    import sympy as sp

    from fricsym._lambdify import latex

    x, y = sp.symbols("x y")
    assert latex(sp.atan2(y, x)) == r"\operatorname{atan2}{\left(y, x \right)}"
    assert latex(sp.atan2(y, x) ** 2) == r"\operatorname{atan2}{\left(y, x \right)}^{2}"
    assert latex(1 / sp.atan2(y, x)) == r"\frac{1}{\operatorname{atan2}{\left(y, x \right)}}"
    sidecar = pathlib.Path(_generated.__file__).with_suffix(".json")
    records = json.loads(sidecar.read_text(encoding="utf-8"))["formulas"]
    uses_atan2 = [n for n, r in records.items() if "atan2(" in r["srepr"]]
    assert uses_atan2 and all(r"\operatorname{atan2}{\left(" in records[n]["latex_rhs"] for n in uses_atan2)
    assert not any("atan}_{2}" in r["latex_rhs"] for r in records.values())
    assert r"\operatorname{atan2}" in F.critical_initial_position.latex()
