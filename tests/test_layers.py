"""The layer contract of ``pyproject.toml`` ([tool.importlinter]) holds, and it has teeth.

import-linter (grimp) reads every import of the package, those inside functions included,
and checks that each layer imports only the layers below it. The second test plants a
forbidden import in a copy of the package and checks that the same contract then fails.
"""

import pathlib
import shutil
import subprocess
import sys

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[1]


def _lint(package_parent: pathlib.Path) -> subprocess.CompletedProcess:
    """Run lint-imports on the package found in ``package_parent`` with the project's contract."""
    code = (
        "import sys; from importlinter.cli import lint_imports; "
        f"sys.exit(lint_imports(config_filename={str(ROOT / 'pyproject.toml')!r}, no_cache=True))"
    )
    return subprocess.run(
        [sys.executable, "-c", code],
        capture_output=True,
        text=True,
        cwd=package_parent,
        env={"PYTHONPATH": str(package_parent), "PATH": ""},
    )


def test_the_layer_contract_holds():
    run = _lint(ROOT)
    assert run.returncode == 0, run.stdout + run.stderr
    assert "0 broken" in run.stdout


@pytest.mark.parametrize(
    "module, planted",
    [
        ("formulas/ch3.py", "from ..analysis import stopping_set"),  # a formula reaching up
        ("_validation.py", "from .simulation.system import SampledOscillator"),  # checks importing the system
        ("core/period.py", "def _f():\n    from ..engines import choose\n"),  # inside a function counts too
    ],
)
def test_a_forbidden_import_breaks_the_contract(tmp_path, module, planted):
    shutil.copytree(ROOT / "fricsym", tmp_path / "fricsym", ignore=shutil.ignore_patterns("__pycache__"))
    target = tmp_path / "fricsym" / module
    target.write_text(target.read_text(encoding="utf-8") + "\n\n" + planted + "\n", encoding="utf-8")
    run = _lint(tmp_path)
    assert run.returncode != 0, run.stdout
    assert "BROKEN" in run.stdout or "broken" in run.stdout


def _private_name_imports(root: pathlib.Path) -> list[str]:
    """Every ``from X import _name`` in the package, where ``_name`` is not a module of X.

    Private *modules* (``_validation``, ``_numeric``, the generated ``core._generated_jump``) are
    the package's shared infrastructure and are imported whole; a private *name* defined inside
    another module is that module's business only.
    """
    import ast

    found = []
    for path in sorted((root / "fricsym").rglob("*.py")):
        package = path.parent
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
            if not isinstance(node, ast.ImportFrom):
                continue
            base = package
            for _ in range(max(node.level - 1, 0)):
                base = base.parent
            target = base.joinpath(*(node.module or "").split(".")) if node.level else None
            for alias in node.names:
                if not alias.name.startswith("_") or alias.name.startswith("__"):
                    continue
                is_module = target is not None and (
                    (target / f"{alias.name}.py").exists() or (target / alias.name).is_dir()
                )
                if not is_module:
                    found.append(
                        f"{path.relative_to(root)}: from {'.' * node.level}{node.module or ''} import {alias.name}"
                    )
    return found


def test_no_module_imports_another_modules_private_names():
    assert _private_name_imports(ROOT) == []


def test_the_private_name_check_finds_a_planted_import(tmp_path):
    shutil.copytree(ROOT / "fricsym", tmp_path / "fricsym", ignore=shutil.ignore_patterns("__pycache__"))
    target = tmp_path / "fricsym" / "design" / "limits.py"
    target.write_text(target.read_text(encoding="utf-8") + "\nfrom ..core.period import _planted\n", encoding="utf-8")
    assert _private_name_imports(tmp_path) == ["fricsym/design/limits.py: from ..core.period import _planted"]
