"""The code is linted, formatted and type-checked, with the configuration in ``pyproject.toml``.

Each check runs a tool of this environment (``environment.txt`` pins ruff, nbqa and mypy) as a
subprocess over the checkout, as a developer runs it, and fails with the tool's report:

* ``ruff check`` and ``ruff format --check`` over ``fricsym/``, ``tests/`` and ``benchmarks/``;
* ``nbqa ruff`` over the notebooks' code cells;
* ``mypy`` over the package (its ``[tool.mypy]`` section: ``files``, the excluded numba kernels).

The second test plants one finding of each kind in a scratch file and checks that the same
command then fails, so a check that silently looks at nothing cannot pass.
"""

import pathlib
import subprocess
import sys

import nbformat
import pytest

ROOT = pathlib.Path(__file__).resolve().parents[1]
CONFIG = ROOT / "pyproject.toml"

#: check -> the tool's command line (run as ``python -m <tool>`` in the checkout)
CHECKS = {
    "ruff check": ["ruff", "check", "--no-cache", "--output-format=concise", "fricsym", "tests", "benchmarks"],
    "ruff format": ["ruff", "format", "--no-cache", "--check", "fricsym", "tests", "benchmarks"],
    "nbqa ruff": ["nbqa", "ruff", "notebooks", "--no-cache", "--output-format=concise"],
    "mypy": ["mypy"],
}


def _run(command: list[str], cwd: pathlib.Path = ROOT) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", *command], capture_output=True, text=True, cwd=cwd, timeout=1200)


@pytest.mark.parametrize("check", CHECKS)
def test_the_code_passes(check):
    run = _run(CHECKS[check])
    assert run.returncode == 0, f"`{' '.join(CHECKS[check])}` found problems:\n{run.stdout}{run.stderr}"


def _unused_import(folder: pathlib.Path) -> list[str]:
    (folder / "planted.py").write_text("import os\n", encoding="utf-8")
    return ["ruff", "check", "--no-cache", "--config", str(CONFIG), str(folder / "planted.py")]


def _unformatted(folder: pathlib.Path) -> list[str]:
    (folder / "planted.py").write_text("x = {  'a':1 }\n", encoding="utf-8")
    return ["ruff", "format", "--no-cache", "--check", "--config", str(CONFIG), str(folder / "planted.py")]


def _notebook_unused_import(folder: pathlib.Path) -> list[str]:
    notebook = nbformat.v4.new_notebook()
    notebook.cells = [nbformat.v4.new_code_cell("import os")]
    nbformat.write(notebook, folder / "planted.ipynb")
    return ["nbqa", "ruff", str(folder / "planted.ipynb"), "--no-cache", "--config", str(CONFIG)]


def _untyped_function(folder: pathlib.Path) -> list[str]:
    (folder / "planted.py").write_text("def twice(x):\n    return 2 * x\n", encoding="utf-8")
    return ["mypy", "--config-file", str(CONFIG), "--no-incremental", str(folder / "planted.py")]


@pytest.mark.parametrize(
    "plant, finding",
    [
        (_unused_import, "F401"),
        (_unformatted, "would be reformatted"),
        (_notebook_unused_import, "F401"),
        (_untyped_function, "no-untyped-def"),
    ],
    ids=CHECKS,
)
def test_each_check_has_teeth(plant, finding, tmp_path):
    run = _run(plant(tmp_path), cwd=tmp_path)
    assert run.returncode != 0 and finding in run.stdout + run.stderr, run.stdout + run.stderr
