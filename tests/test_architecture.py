"""Stage separation: import stays light, simulators never touch sympy, lambdify lives in one place."""

import pathlib
import subprocess
import sys

ROOT = pathlib.Path(__file__).resolve().parents[1]


def _modules_after(code: str) -> set[str]:
    out = subprocess.run(
        [sys.executable, "-c", code + "\nimport sys; print(' '.join(sys.modules))"],
        capture_output=True,
        text=True,
        check=True,
        cwd=ROOT,
    )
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
    offenders = [
        path.name for path in (ROOT / "notebooks").glob("*.ipynb") if "lambdify(" in path.read_text(encoding="utf-8")
    ]
    assert offenders == []


def test_derive_layer_imports_no_numpy():
    for path in (ROOT / "fricsym" / "derive").glob("*.py"):
        text = path.read_text(encoding="utf-8")
        assert "import numpy" not in text and "from numpy" not in text, path.name


def test_import_fricsym_loads_neither_scipy_nor_numba():
    mods = _modules_after("import fricsym, fricsym.simulation")
    assert "scipy" not in mods and "numba" not in mods and "sympy" not in mods


def test_the_scalar_core_imports_only_math():
    """fricsym/core is plain Python over floats: numba compiles it unchanged, simulate runs it as is.

    ``typing`` gives the named tuples of the constants (numba compiles them as tuples). The one
    exception is ``core/loop.py``, the frictionless loop's matrices over many gains and their
    eigenvalues: it needs numpy, is never compiled, and no compiled module imports it."""
    import ast

    allowed = {"math", "typing", "__future__", ".", ".period", ".jump", "._generated_jump"}
    for path in (ROOT / "fricsym" / "core").glob("*.py"):
        tree = ast.parse(path.read_text(encoding="utf-8"))
        imported = set()
        for node in ast.walk(tree):
            if isinstance(node, ast.Import):
                imported |= {alias.name for alias in node.names}
            elif isinstance(node, ast.ImportFrom):
                imported.add("." * node.level + (node.module or ""))
        if path.name == "loop.py":
            assert imported <= allowed | {"numpy"}, (path.name, imported)
        else:
            assert imported <= allowed, (path.name, imported)


def test_the_numba_engine_compiles_the_core_function_objects_themselves():
    """One source: every compiled kernel runs the code object of the plain-Python core function."""
    import pytest

    pytest.importorskip("numba")
    from fricsym.core import _generated_jump, jump, period
    from fricsym.engines import lanes, numba_engine

    for name, dispatcher in numba_engine.kernels.items():
        source = next(m for m in (period, jump, _generated_jump) if hasattr(m, name))
        assert dispatcher.py_func.__code__ is getattr(source, name).__code__, name
    assert numba_engine.run_lanes_variant(0, True).py_func.__code__ is lanes.run_lanes.__code__


def test_jedi_completes_the_public_names():
    """fs.<TAB> in JupyterLab (jedi, static and on the live module) lists the entry points and submodules."""
    import jedi

    import fricsym

    wanted = {
        "simulate",
        "SampledOscillator",
        "simulate_batch",
        "Trajectory",
        "BatchResult",
        "NOT_REACHED",
        "analysis",
        "formulas",
        "simulation",
        "parameters",
        "friction",
        "plotting",
        "derive",
    }
    static = {
        c.name
        for c in jedi.Script(
            "import fricsym as fs\nfs.", path=str(ROOT / "scratch.py"), project=jedi.Project(str(ROOT))
        ).complete(2, 3)
    }
    live = {c.name for c in jedi.Interpreter("fs.", [{"fs": fricsym}]).complete()}
    assert wanted <= static, wanted - static
    assert wanted <= live, wanted - live
    simulation = {c.name for c in jedi.Interpreter("fs.simulation.", [{"fs": fricsym}]).complete()}
    assert {"simulate", "simulate_batch", "simulate_reference", "advance_periods"} <= simulation
