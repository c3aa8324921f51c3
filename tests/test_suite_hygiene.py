"""The suite checks itself: every test can fail, and its draws and example counts are reproducible.

Each file under tests/ is parsed with ``ast`` and these rules are enforced:

1. **A test asserts.** A test function (``test_*`` at module level or in a ``Test*`` class)
   contains, anywhere in its body, an ``assert`` statement or a call whose callee's last name
   (leading underscores dropped) starts with ``assert`` or ``check`` (``np.testing.assert_*``,
   a helper ``_assert_engines_equal`` or ``check_...``) or is one of ``raises``, ``warns``,
   ``approx``, ``fail``, ``deprecated_call`` (pytest's). A helper so named counts as the
   test's assertion: it is the helper's job to assert.
2. **No bare return in a hypothesis test.** A function decorated with ``given`` has no
   ``return`` without a value outside nested functions: a case that does not apply is
   rejected with ``assume`` (a skipped case must not count as a pass).
3. **max_examples only in the profiles.** No call in tests/ passes ``max_examples`` except in
   conftest.py, which registers the profiles.
4. **No module-level generator.** No assignment at module level (or in a module-level
   ``if``/``with``/``try``) of a call to ``default_rng``, ``RandomState``, ``Generator``,
   ``Random`` or ``SeedSequence``, and no module-level ``seed(...)`` call: each test takes
   the ``rng`` fixture or makes its own generator, so its draws do not depend on which tests
   ran before it.
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

TESTS = Path(__file__).resolve().parent
ASSERTING_CALLS = {"raises", "warns", "approx", "fail", "deprecated_call"}
GENERATORS = {"default_rng", "RandomState", "Generator", "Random", "SeedSequence"}


def _last_name(node) -> str:
    """The last name of a callee: ``np.testing.assert_allclose`` -> ``assert_allclose``."""
    if isinstance(node, ast.Attribute):
        return node.attr
    if isinstance(node, ast.Name):
        return node.id
    if isinstance(node, ast.Call):
        return _last_name(node.func)
    return ""


def _asserts(function: ast.AST) -> bool:
    for node in ast.walk(function):
        if isinstance(node, ast.Assert):
            return True
        if isinstance(node, ast.Call):
            name = _last_name(node.func).lstrip("_")
            if name.startswith(("assert", "check")) or name in ASSERTING_CALLS:
                return True
    return False


def _is_hypothesis_test(function) -> bool:
    return any(_last_name(decorator) == "given" for decorator in function.decorator_list)


def _own_returns(function):
    """``return`` statements of the function itself (not of nested functions or lambdas)."""
    stack = list(function.body)
    while stack:
        node = stack.pop()
        if isinstance(node, ast.Return):
            yield node
        if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef, ast.Lambda, ast.ClassDef)):
            continue
        stack.extend(ast.iter_child_nodes(node))


def _test_functions(tree):
    for node in tree.body:
        if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)) and node.name.startswith("test"):
            yield node
        elif isinstance(node, ast.ClassDef) and node.name.startswith("Test"):
            yield from (
                item
                for item in node.body
                if isinstance(item, (ast.FunctionDef, ast.AsyncFunctionDef)) and item.name.startswith("test")
            )


def _module_level_statements(tree):
    """The module's statements, descending into module-level if/with/try blocks (not functions)."""
    stack = list(tree.body)
    while stack:
        node = stack.pop()
        yield node
        if isinstance(node, (ast.If, ast.With, ast.Try, ast.For, ast.While)):
            for field in ("body", "orelse", "finalbody", "handlers"):
                stack.extend(getattr(node, field, []))
        elif isinstance(node, ast.ExceptHandler):
            stack.extend(node.body)


def problems(source: str, filename: str) -> list[str]:
    """Every breach of the rules above in one file's source, as 'file:line: rule' strings."""
    tree = ast.parse(source, filename=filename)
    found = []
    is_test_file = Path(filename).name.startswith("test_")
    if is_test_file:
        for function in _test_functions(tree):
            if not _asserts(function):
                found.append(f"{filename}:{function.lineno}: {function.name} asserts nothing")
            if _is_hypothesis_test(function):
                for node in _own_returns(function):
                    if node.value is None:
                        found.append(
                            f"{filename}:{node.lineno}: bare return in the hypothesis test {function.name} (use assume)"
                        )
    if Path(filename).name != "conftest.py":
        for node in ast.walk(tree):
            if isinstance(node, ast.Call) and any(k.arg == "max_examples" for k in node.keywords):
                found.append(f"{filename}:{node.lineno}: max_examples outside the conftest profiles")
    for node in _module_level_statements(tree):
        value = node.value if isinstance(node, (ast.Assign, ast.AnnAssign, ast.Expr)) else None
        if isinstance(value, ast.Call):
            name = _last_name(value.func)
            if (name in GENERATORS and not isinstance(node, ast.Expr)) or name == "seed":
                found.append(f"{filename}:{node.lineno}: module-level random generator ({name})")
    return sorted(found, key=lambda f: int(f.split(":")[1]))


SUITE = sorted(TESTS.rglob("*.py"))


@pytest.mark.parametrize("path", SUITE, ids=[str(p.relative_to(TESTS)) for p in SUITE])
def test_the_suite_follows_the_rules(path):
    assert problems(path.read_text(), str(path.relative_to(TESTS))) == []


# -- the checker itself, on planted breaches -----------------------------------------------
PLANTED = """
import numpy as np
from hypothesis import given, settings, assume
from hypothesis import strategies as st

RNG = np.random.default_rng(1)
np.random.seed(3)

@settings(max_examples=10)
@given(st.floats())
def test_skips_with_a_bare_return(x):
    if x > 1:
        return
    assert x <= 1

def test_without_an_assertion():
    value = 1 + 1
    print(value)

@given(st.floats())
def test_good_hypothesis(x):
    assume(x == x)
    def inner():
        return
    assert inner() is None

def test_good_helper():
    _assert_close(1, 1)

def test_good_raises():
    import pytest
    with pytest.raises(ValueError):
        int("x")

def test_good_numpy():
    np.testing.assert_allclose(1.0, 1.0)

def helper_without_assert():
    return 1
"""


def test_the_checker_finds_the_planted_breaches():
    found = problems(PLANTED, "test_planted.py")
    assert len(found) == 5, found
    assert any(":13: bare return in the hypothesis test test_skips_with_a_bare_return" in f for f in found)
    assert any(":16: test_without_an_assertion asserts nothing" in f for f in found)
    assert any(":9: max_examples outside" in f for f in found)
    assert any(":6: module-level random generator (default_rng)" in f for f in found)
    assert any(":7: module-level random generator (seed)" in f for f in found)


def test_the_checker_allows_max_examples_in_conftest_and_ignores_helpers_outside_test_files():
    assert problems(PLANTED, "conftest.py") == [
        "conftest.py:6: module-level random generator (default_rng)",
        "conftest.py:7: module-level random generator (seed)",
    ]
    assert problems("def test_x():\n    pass\n", "helpers.py") == []
    assert problems("class TestA:\n    def test_x(self):\n        pass\n", "test_a.py") == [
        "test_a.py:2: test_x asserts nothing"
    ]
