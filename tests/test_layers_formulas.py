"""The formula layer imports nothing above it: no simulator, engine, analysis or design module."""

import ast
import pathlib
import subprocess
import sys

ROOT = pathlib.Path(__file__).resolve().parents[1]

ABOVE = (
    "fricsym.simulation",
    "fricsym.analysis",
    "fricsym.engines",
    "fricsym.parallel",
    "fricsym.design",
    "fricsym.core",
    "fricsym.identification",
)


def _loaded_after(code: str) -> set[str]:
    done = subprocess.run(
        [sys.executable, "-c", code + "\nimport sys; print(' '.join(sys.modules))"],
        capture_output=True,
        text=True,
        check=True,
        cwd=ROOT,
    )
    return set(done.stdout.split())


def test_importing_the_formulas_loads_nothing_above_them():
    loaded = _loaded_after("import fricsym.formulas")
    above = sorted(m for m in loaded if m.startswith(ABOVE))
    assert above == []
    assert "sympy" not in loaded


def _is_type_checking(node: ast.AST) -> bool:
    """``if TYPE_CHECKING:`` (any alias ending in TYPE_CHECKING): a block that never runs (as import-linter sees it)."""
    test = node.test if isinstance(node, ast.If) else None
    name = test.id if isinstance(test, ast.Name) else test.attr if isinstance(test, ast.Attribute) else ""
    return name.endswith("TYPE_CHECKING")


def _runtime_nodes(tree: ast.AST):
    """Every node of ``tree`` except those inside ``if TYPE_CHECKING:`` blocks (their ``else`` runs)."""
    stack = [tree]
    while stack:
        node = stack.pop()
        yield node
        if _is_type_checking(node):
            stack.extend(node.orelse)
            continue
        stack.extend(ast.iter_child_nodes(node))


def _fricsym_imports(path: pathlib.Path, text: str | None = None) -> set[str]:
    """Every fricsym module ``path`` imports, at the top or inside a function, as a dotted name."""
    package = path.relative_to(ROOT).with_suffix("").parts[:-1]
    found = set()
    for node in _runtime_nodes(ast.parse(path.read_text(encoding="utf-8") if text is None else text)):
        if isinstance(node, ast.Import):
            found |= {alias.name for alias in node.names if alias.name.startswith("fricsym")}
        elif isinstance(node, ast.ImportFrom):
            base = list(package[: len(package) - node.level + 1]) if node.level else []
            module = ".".join(base + ([node.module] if node.module else []))
            if module.startswith("fricsym"):
                found |= {module} if node.module else {f"{module}.{alias.name}" for alias in node.names}
    return found


# check_system (its own developer moves it to the system) is the one import _validation still has
_CHECK_SYSTEM = {"fricsym.simulation.system"}


def test_validation_imports_nothing_of_fricsym():
    assert _fricsym_imports(ROOT / "fricsym" / "_validation.py") - _CHECK_SYSTEM == set()


def test_numeric_imports_only_validation_and_accuracy():
    assert _fricsym_imports(ROOT / "fricsym" / "_numeric.py") == {"fricsym._validation", "fricsym._accuracy"}


def test_accuracy_imports_nothing():
    assert _fricsym_imports(ROOT / "fricsym" / "_accuracy.py") == set()


_FORMULA_LAYER = ("fricsym._validation", "fricsym._numeric", "fricsym.formulas")


def _outside_the_layer(path, text=None):
    imported = _fricsym_imports(path, text)
    if path.name == "__init__.py":  # specs() hands over to the generator on request, never at import
        imported -= {"fricsym._lambdify"}
    return sorted(m for m in imported if not m.startswith(_FORMULA_LAYER))


def test_formula_modules_import_only_the_formula_layer():
    for path in (ROOT / "fricsym" / "formulas").glob("*.py"):
        assert _outside_the_layer(path) == [], path.name


def test_the_check_sees_a_forbidden_import_inside_a_function():
    path = ROOT / "fricsym" / "formulas" / "ch3.py"
    text = path.read_text(encoding="utf-8") + "\n\ndef _late():\n    from ..analysis import stopping\n"
    assert _outside_the_layer(path, text) == ["fricsym.analysis"]


def test_the_check_skips_only_what_never_runs():
    # an import for the type checker alone never runs (import-linter excludes it too); its else branch does
    path = ROOT / "fricsym" / "formulas" / "ch3.py"
    planted = "\n\nif TYPE_CHECKING:\n    from ..analysis import stopping\nelse:\n    from ..simulation import system\n"
    assert _outside_the_layer(path, path.read_text(encoding="utf-8") + planted) == ["fricsym.simulation"]
