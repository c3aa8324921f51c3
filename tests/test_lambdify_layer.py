"""The generated formulas: broadcasting, validation, cse agreement, documentation, tool visibility."""

import pickle
import re
import subprocess
import sys
import zlib
from pathlib import Path

import numpy as np
import pytest

import fricsym as fs
from fricsym import _lambdify
from fricsym._lambdify import numeric_formula
from fricsym.derive.spec import latex_names
from fricsym.formulas import specs

ROOT = Path(__file__).resolve().parents[1]

#: the 12 branches behind W_damped, w_damped, neimark_sacker_gain, flip_gain,
#: partial_period_response and pd_delayed_gain_limit
INTERNAL = [
    f"{name}_{kind}"
    for name in (
        "W_damped",
        "w_damped",
        "neimark_sacker_gain",
        "flip_gain",
        "partial_period_response",
        "pd_delayed_gain_limit",
    )
    for kind in ("closed_form", "series")
] + [
    # the branches of a method= dispatcher, reached through its .methods
    "critical_initial_position_peak_map",
    "critical_initial_position_dominant_frequency",
    "critical_initial_position_passivity",
    "critical_initial_position_sticking_orbit",
    "critical_initial_position_eigenvalue_model",
    "critical_initial_position_colgate_model",
    "critical_initial_position_damped_passivity",
    "critical_initial_position_latency_passivity",
    # the delta = 0 and delta > 0 cases of partial_period_response and reversal_fraction
    "partial_period_response_undamped",
    "reversal_fraction_damped",
]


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
def test_generated_code_and_plain_lambdify_agree(name):
    """The committed code (lambdify with cse) against a fresh lambdify without cse."""
    spec = specs()[name]
    rng = np.random.default_rng(zlib.crc32(name.encode()))  # the same draw in every process
    args = []
    for a in spec.args:
        dom = spec.domain(a)
        if dom.kind in ("open", "closed") and np.isinf(dom.high):  # a half-line (low, inf)
            args.append(dom.low + rng.uniform(0.05, 2.0, size=5))
        elif dom.kind in ("open", "closed"):
            args.append(rng.uniform(dom.low, dom.high, size=5) * 0.98 + dom.low * 0.02 + 1e-9)
        elif a in ("d", "delta"):  # small, so that zeta = (d + delta)/(2 sqrt(p)) < 1 for p >= 0.05
            args.append(rng.uniform(0.0, 0.2, size=5))
        else:
            args.append(rng.uniform(0.05, 2.0, size=5))
    try:
        with_cse = fs.formulas.formula(name)(*args)
    except ValueError:
        pytest.fail(f"{name}: random arguments inside the declared domain were rejected")
    without = numeric_formula(spec, cse=False)(*args)
    np.testing.assert_allclose(with_cse, without, rtol=1e-10, atol=1e-300)


@pytest.mark.parametrize("name", sorted(specs()))
def test_generated_docstring_names_equation_and_units(name):
    f = fs.formulas.formula(name)
    doc = f.__doc__
    assert specs()[name].equation in doc
    for a in specs()[name].args:
        assert f"{a} : float or array_like" in doc
    assert "[" in doc and "Raises" in doc


def test_latex_is_the_equation_from_the_derived_expression():
    W = fs.formulas.W
    assert W.lhs == r"\mathbf{W}(p, t_s)"
    assert W.latex() == W.lhs + " = " + _lambdify.latex(W.expr, symbol_names=latex_names())
    assert r"\begin{matrix}" in W.latex() and r"\frac{p}{2}" in W.latex()
    assert W._repr_latex_() == f"$\\displaystyle {W.latex()}$"
    peak_map = fs.formulas.critical_initial_position.methods["peak_map"]
    assert peak_map.latex().startswith(r"x_{0,\mathrm{crit}}(p, \psi) = ")


def test_expression_is_rebuilt_from_the_stored_form_equal_to_the_derivation():
    from fricsym.derive import ch2_piecewise_map, ch5_viscous_friction

    assert fs.formulas.W.expr == ch2_piecewise_map.derive_map()[0]
    assert fs.formulas.W.expr.shape == (2, 2)
    # a class outside sympy's top-level namespace (log1p) survives the round trip
    assert fs.formulas.formula("reversal_fraction_damped").expr.has(ch5_viscous_friction.log1p)


def test_formulas_pickle_by_name():
    assert pickle.loads(pickle.dumps(fs.formulas.W)) is fs.formulas.W


def test_every_formula_name_is_listed():
    assert {"W", "w", "proportional_gain_from_kappa", "motor_characteristic_roots"} <= set(fs.formulas.names())
    public = {name for name, spec in specs().items() if spec.public}
    assert public <= set(fs.formulas.names())
    assert all(callable(getattr(fs.formulas, name)) for name in fs.formulas.names())


@pytest.mark.parametrize("name", INTERNAL)
def test_internal_branches_are_not_public(name):
    assert not specs()[name].public
    assert not hasattr(fs.formulas, name) and name not in fs.formulas.names()
    assert fs.formulas.formula(name).name == name  # the composites still reach them


def test_jedi_completes_the_formulas():
    """JupyterLab's completion (jedi, static and on the live object) lists the public names."""
    import jedi  # JupyterLab's completion engine (the test extra pins it)

    wanted = {"W", "w", "critical_initial_position", "critical_initial_position_damped", "pd_delayed_gain_limit"}
    code = "import fricsym as fs\nfs.formulas."
    script = jedi.Script(code, project=jedi.Project(ROOT, sys_path=[str(ROOT)], smart_sys_path=False))
    static = {c.name for c in script.complete(2, len("fs.formulas."))}
    live = {c.name for c in jedi.Interpreter("fs.formulas.", [{"fs": fs}]).complete()}
    for found in (static, live):
        assert wanted <= found
        assert not found & set(INTERNAL)


_NO_SYMPY = """
import sys
import fricsym as fs
F = fs.formulas
calls = [F.W(0.3, 0.01), F.w(1e-3, 0.01), F.dominant_angle(0.3), F.half_cycle_growth(0.3),
         F.effective_viscous_damping(1e-3, 10.0, 0.5), F.critical_initial_position(0.3, 1e-3),
         F.critical_initial_position_delayed(0.3, 1e-3), F.critical_initial_position_damped(0.3, 1e-3, 0.05),
         F.neimark_sacker_gain(0.1), F.pd_delayed_gain_limit(0.1), fs.parameters.disk_model(1e-3),
         F.special_subset_gain(3), F.W.latex(), F.critical_initial_position.latex(method="passivity"),
         F.critical_initial_position_damped.latex(), F.W_damped.latex()]
for name in sorted(F._GENERATED):
    f = F.formula(name)
    def inside(kind, low, high):
        if kind != "open":
            return 0.05
        return low + 1.0 if high == float("inf") else 0.5 * (low + high)
    f(*[inside(*f._domains[a][:3]) for a in f.args])
print(" ".join(m for m in sys.modules if m == "sympy" or m.startswith(("sympy.", "fricsym.derive", "mpmath"))))
"""


def test_numeric_use_imports_no_sympy():
    """The ten formulas of the benchmark, disk_model() and every generated formula, in a fresh process."""
    done = subprocess.run([sys.executable, "-c", _NO_SYMPY], capture_output=True, text=True, cwd=ROOT)
    assert done.returncode == 0, done.stderr
    assert done.stdout.split() == []


@pytest.mark.parametrize(
    "name, args",
    [
        ("reversal_fraction_damped", (np.array([0.2, 1.5]), np.array([-0.3, -0.1]))),  # scalar-valued
        ("partial_period_response_closed_form", (np.array([0.0, 0.4, 1.0]), np.array([0.2, 0.5, 3.0]))),  # vector
        ("W_damped_closed_form", (np.array([0.5, 2.0]), np.array([0.3, 1.0]), np.array([1.0, 0.1]))),  # matrix
        ("partial_period_response_undamped", (np.array([0.0, 0.5, 1.0]),)),  # constant-free
    ],
)
def test_unchecked_evaluation_equals_the_checked_call(name, args):
    formula = fs.formulas.formula(name)
    np.testing.assert_array_equal(formula.unchecked(*args), formula(*args))


def test_optional_arguments_are_keyword_only():
    import inspect

    for name in fs.formulas.names():
        for parameter in inspect.signature(getattr(fs.formulas, name)).parameters.values():
            if parameter.default is not inspect.Parameter.empty:
                assert parameter.kind is inspect.Parameter.KEYWORD_ONLY, f"{name}: {parameter.name}"
    with pytest.raises(TypeError):
        fs.formulas.critical_initial_position(0.3, 1e-3, "passivity")


def test_command_line_lists_signature_equation_and_latex():
    done = subprocess.run(
        [sys.executable, "-m", "fricsym", "formulas"], capture_output=True, text=True, cwd=ROOT, check=True
    )
    rows = {line.split("(")[0]: line for line in done.stdout.splitlines()[1:]}
    assert set(rows) == set(fs.formulas.names())
    assert rows["W"].split() == ["W(p,", "t_s)", "yes", "Thesis", "Eq.", "(2.35)"]
    assert "critical_initial_position(p, psi, *, method='peak_map')" in rows["critical_initial_position"]
    assert rows["critical_initial_position"].endswith("yes       derived here for §3.3")  # a dispatcher has one too


def test_shared_cse_runs_are_the_longest_common_leading_runs_from_the_minimum_on():
    """_shared_blocks: what several formulas would compute alike is written once."""
    import sympy as sp

    from fricsym._lambdify import SHARED_CSE_MIN, _shared_blocks

    delta, t_s = sp.symbols("delta t_s", positive=True)
    xs = sp.symbols(f"x0:{SHARED_CSE_MIN + 2}")
    powers = tuple((x, delta ** (k + 2)) for k, x in enumerate(xs))
    leading = {"a": powers, "b": powers[:SHARED_CSE_MIN] + ((xs[-1], t_s),), "c": powers[: SHARED_CSE_MIN - 1]}
    assert _shared_blocks(leading) == {"a": powers[:SHARED_CSE_MIN], "b": powers[:SHARED_CSE_MIN]}


def test_each_shared_cse_helper_serves_several_formulas():
    source = (ROOT / "fricsym" / "formulas" / "_generated.py").read_text(encoding="utf-8")
    for helper in re.findall(r"^def (_shared_cse_\d+)\(", source, flags=re.M):
        assert source.count(f") = {helper}(") >= 2, helper
