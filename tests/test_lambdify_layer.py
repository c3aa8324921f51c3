"""The one lambdify wrapper: broadcasting, validation, cse agreement, documentation."""
import numpy as np
import pytest

import fricsym as fs
from fricsym._lambdify import NumericFormula
from fricsym.formulas import specs


def test_W_reference_value():
    np.testing.assert_allclose(fs.formulas.W(p=0.3, t_s=0.01), [[0.85, 0.01], [-30.0, 1.0]], rtol=0, atol=1e-13)


def test_W_broadcasts_over_arrays_of_p():
    p = np.array([0.1, 0.3, 1.0])
    W = fs.formulas.W(p, 0.01)
    assert W.shape == (3, 2, 2)
    for k, pk in enumerate(p):
        np.testing.assert_allclose(W[k], fs.formulas.W(pk, 0.01))
    # constant entries (t_s, 1) are broadcast too, not left as bare scalars
    np.testing.assert_array_equal(W[:, 1, 1], 1.0)
    assert fs.formulas.W(np.ones((4, 1)), np.full(5, 0.01)).shape == (4, 5, 2, 2)


def test_vector_result_shape():
    assert fs.formulas.w(0.1, 0.01).shape == (2,)
    assert fs.formulas.w(np.linspace(0.1, 1, 7), 0.01).shape == (7, 2)


def test_positional_and_keyword_arguments_agree():
    np.testing.assert_array_equal(fs.formulas.W(0.2, 0.005), fs.formulas.W(t_s=0.005, p=0.2))


@pytest.mark.parametrize("bad", [0.0, -1.0, np.nan, np.inf])
def test_invalid_argument_names_argument(bad):
    with pytest.raises(ValueError, match=r"\bp\b"):
        fs.formulas.W(bad, 0.01)
    with pytest.raises(ValueError, match="t_s"):
        fs.formulas.W(0.3, np.array([0.01, bad]))


def test_missing_argument_is_type_error():
    with pytest.raises(TypeError, match="t_s"):
        fs.formulas.W(0.3)


@pytest.mark.parametrize("name", sorted(specs()))
def test_cse_and_plain_lambdify_agree(name):
    spec = specs()[name]
    rng = np.random.default_rng(abs(hash(name)) % 2**32)
    args = []
    for a in spec.args:
        dom = spec.domain(a)
        if dom.kind in ("open", "closed"):
            args.append(rng.uniform(dom.low, dom.high, size=5) * 0.98 + dom.low * 0.02 + 1e-9)
        else:
            args.append(rng.uniform(0.05, 2.0, size=5))
    try:
        with_cse = NumericFormula(spec, cse=True)(*args)
    except ValueError:
        pytest.fail(f"{name}: random arguments inside the declared domain were rejected")
    without = NumericFormula(spec, cse=False)(*args)
    np.testing.assert_allclose(with_cse, without, rtol=1e-10, atol=1e-300)


@pytest.mark.parametrize("name", sorted(specs()))
def test_generated_docstring_names_equation_and_units(name):
    f = getattr(fs.formulas, name)
    doc = f.__doc__
    assert specs()[name].equation in doc
    for a in specs()[name].args:
        assert f"{a} : float or array_like" in doc
    assert "[" in doc and "Raises" in doc


def test_latex_and_expression_available():
    assert r"\frac{p}{2}" in fs.formulas.W.latex()
    assert fs.formulas.W.expr.shape == (2, 2)
    assert fs.formulas.W._repr_latex_().startswith("$")


def test_every_formula_name_is_listed():
    assert {"W", "w", "proportional_gain_from_kappa", "motor_characteristic_roots"} <= set(fs.formulas.names())


@pytest.mark.parametrize("name, args", [
    ("reversal_fraction_damped", (np.array([0.2, 1.5]), np.array([-0.3, -0.1]))),          # scalar-valued
    ("partial_period_response_closed_form", (np.array([0.0, 0.4, 1.0]), np.array([0.2, 0.5, 3.0]))),  # vector
    ("W_damped_closed_form", (np.array([0.5, 2.0]), np.array([0.3, 1.0]), np.array([1.0, 0.1]))),     # matrix
    ("partial_period_response_undamped", (np.array([0.0, 0.5, 1.0]),)),                     # constant-free
])
def test_unchecked_evaluation_equals_the_checked_call(name, args):
    formula = fs.formulas.formula(name)
    np.testing.assert_array_equal(formula.unchecked(*args), formula(*args))
