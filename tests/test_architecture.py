"""Stage separation: import stays light, simulators never touch sympy, lambdify lives in one place."""
import pathlib
import subprocess
import sys

ROOT = pathlib.Path(__file__).resolve().parents[1]


def _modules_after(code: str) -> set[str]:
    out = subprocess.run([sys.executable, "-c", code + "\nimport sys; print(' '.join(sys.modules))"],
                         capture_output=True, text=True, check=True, cwd=ROOT)
    return set(out.stdout.split())


def test_import_fricsym_derives_nothing_and_loads_no_sympy():
    mods = _modules_after("import fricsym")
    assert "sympy" not in mods
    assert not any(m.startswith("fricsym.derive") for m in mods)


def test_simulators_do_not_import_sympy():
    mods = _modules_after("import fricsym.simulation, fricsym.friction")
    assert "sympy" not in mods


def test_lambdify_is_called_in_one_module_only():
    offenders = []
    for path in (ROOT / "fricsym").rglob("*.py"):
        if path.name == "_lambdify.py":
            continue
        text = path.read_text(encoding="utf-8")
        if "lambdify(" in text:
            offenders.append(str(path.relative_to(ROOT)))
    assert offenders == []


def test_notebooks_use_the_generated_formulas_not_their_own_lambdify():
    offenders = [path.name for path in (ROOT / "notebooks").glob("*.ipynb")
                 if "lambdify(" in path.read_text(encoding="utf-8")]
    assert offenders == []


def test_derive_layer_imports_no_numpy():
    for path in (ROOT / "fricsym" / "derive").glob("*.py"):
        text = path.read_text(encoding="utf-8")
        assert "import numpy" not in text and "from numpy" not in text, path.name
