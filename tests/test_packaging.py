"""The package as users get it: the wheel, its metadata, its extras, its version and its citation.

The wheel is built from a copy of the source tree (so the checkout gets no build folders),
checked with twine and check-wheel-contents, and installed (not editable) into a fresh venv
outside the checkout with only its declared dependencies, through pip's own configuration.
In that venv, from a folder outside the checkout, the formulas, the simulator and the command
line must give what the source tree gives.
"""

from __future__ import annotations

import importlib
import importlib.metadata
import json
import os
import re
import shutil
import subprocess
import sys
import tomllib
import zipfile
from pathlib import Path

import pytest
import yaml
from packaging.requirements import Requirement
from packaging.utils import canonicalize_name
from packaging.version import Version

ROOT = Path(__file__).resolve().parents[1]
PYPROJECT = tomllib.loads((ROOT / "pyproject.toml").read_text(encoding="utf-8"))
VERSION = PYPROJECT["project"]["version"]

# run by the venv's interpreter and by the test's own (the source tree) on the same inputs
_USE = r"""
import importlib.util, json, sys
import fricsym as fs

W = fs.formulas.W(p=0.3, t_s=0.01)
latex, latex_lhs = fs.formulas.W.latex(), fs.formulas.W.lhs
sympy_after_numbers = "sympy" in sys.modules
disk = fs.parameters.disk_model(tau_C=1.48e-3)
traj = fs.simulate(disk, 1.0, n_samples=100)
batch = fs.simulate_batch(disk, [0.5, 1.0, 1.3], n_samples=100)
same = {
    "W": W.tolist(), "latex": latex, "latex_lhs": latex_lhs,
    "x_crit": float(fs.formulas.critical_initial_position(disk.p, disk.psi)),
    "traj_x": traj.x.tolist(), "traj_v": traj.v.tolist(), "stopped": bool(traj.stopped),
    "batch_x": batch.x.tolist(), "batch_stopped": batch.stopped.tolist(),
    "expr": str(fs.formulas.W.expr),  # imports sympy: a runtime dependency for the symbolic side
    "version": fs.__version__,
}
print(json.dumps({"same": same, "file": fs.__file__, "sympy_after_numbers": sympy_after_numbers,
                  "numba_found": importlib.util.find_spec("numba") is not None}))
"""


def _clean_env() -> dict:
    """The environment without the test's own path settings (the checkout must not leak in)."""
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "PYTHONHOME", "VIRTUAL_ENV")}
    env["MPLBACKEND"] = "Agg"  # the suite's inline backend is not a dependency of the wheel
    return env


def check_run(args, *, cwd, env=None, timeout=600) -> subprocess.CompletedProcess:
    result = subprocess.run(
        [str(a) for a in args], cwd=cwd, env=env or _clean_env(), capture_output=True, text=True, timeout=timeout
    )
    assert result.returncode == 0, f"{args} failed ({result.returncode}):\n{result.stdout}\n{result.stderr}"
    return result


@pytest.fixture(scope="module")
def dist(tmp_path_factory):
    """(sdist, wheel, build log) built by `python -m build` from a copy of the source tree."""
    work = tmp_path_factory.mktemp("build")
    source = work / "source"
    shutil.copytree(
        ROOT,
        source,
        ignore=shutil.ignore_patterns(
            ".git",
            ".venv",
            "build",
            "dist",
            "__pycache__",
            "*.egg-info",
            ".pytest_cache",
            ".hypothesis",
            ".ipynb_checkpoints",
            ".benchmarks",
            ".mypy_cache",
            ".ruff_cache",
        ),
    )
    env = _clean_env()
    env.pop("PYTHONDONTWRITEBYTECODE", None)  # else setuptools warns that it skips byte-compiling
    out = check_run([sys.executable, "-m", "build", "--outdir", work / "dist", source], cwd=work, env=env)
    sdists, wheels = sorted((work / "dist").glob("*.tar.gz")), sorted((work / "dist").glob("*.whl"))
    assert len(sdists) == 1 and len(wheels) == 1, (sdists, wheels)
    return sdists[0], wheels[0], out.stdout + out.stderr


@pytest.fixture(scope="module")
def venv(dist, tmp_path_factory):
    """A fresh venv outside the checkout with the wheel and only its declared dependencies."""
    folder = tmp_path_factory.mktemp("venv")
    assert ROOT not in folder.parents
    check_run([sys.executable, "-m", "venv", "--without-pip", folder / "env"], cwd=folder)
    python = folder / "env" / "bin" / "python"
    # this environment's pip installs into the new venv (no pip of its own to set up); Python
    # compiles the modules on first import instead of pip byte-compiling all of scipy and sympy
    check_run([sys.executable, "-m", "pip", "--python", python, "install", "-q", "--no-compile", dist[1]], cwd=folder)
    return python


def test_build_makes_an_sdist_and_a_wheel_without_warnings(dist):
    sdist, wheel, log = dist
    assert sdist.name == f"fricsym-{VERSION}.tar.gz" and wheel.name == f"fricsym-{VERSION}-py3-none-any.whl"
    # e.g. setuptools' "WARNING `project.license` as a TOML table is deprecated"
    assert [line for line in log.splitlines() if re.search(r"warning|deprecat", line, re.I)] == []


def test_twine_and_check_wheel_contents_pass(dist):
    sdist, wheel, _ = dist
    check_run([sys.executable, "-m", "twine", "check", "--strict", sdist, wheel], cwd=wheel.parent)
    check_run([sys.executable, "-m", "check_wheel_contents", wheel], cwd=wheel.parent)


def test_the_wheel_ships_the_generated_code_its_json_the_marker_and_the_license(dist):
    names = set(zipfile.ZipFile(dist[1]).namelist())
    sources = {p.relative_to(ROOT).as_posix() for p in (ROOT / "fricsym").rglob("*.py")}
    assert sources <= names  # every module, the generated ones included
    assert {
        "fricsym/formulas/_generated.json",
        "fricsym/py.typed",
        f"fricsym-{VERSION}.dist-info/licenses/LICENSE",
    } <= names
    assert not any(n.startswith(("tests/", "notebooks/", "benchmarks/", "docs/")) for n in names)
    metadata = zipfile.ZipFile(dist[1]).read(f"fricsym-{VERSION}.dist-info/METADATA").decode()
    assert re.search(r"^License-Expression: MIT$", metadata, re.M)
    declared = {str(Requirement(r)) for r in PYPROJECT["project"]["dependencies"]}
    required = {
        str(Requirement(line.split(":", 1)[1]))
        for line in metadata.splitlines()
        if line.startswith("Requires-Dist:") and "extra ==" not in line
    }
    assert required == declared


def test_the_installed_wheel_computes_what_the_source_tree_computes(venv, tmp_path):
    installed = json.loads(check_run([venv, "-c", _USE], cwd=tmp_path).stdout)
    source = json.loads(check_run([sys.executable, "-c", _USE], cwd=ROOT, env=dict(os.environ)).stdout)
    site = Path(installed["file"]).resolve()
    assert "site-packages" in site.parts and ROOT not in site.parents
    assert installed["same"] == source["same"]  # bit for bit: the same generated code and JSON
    assert installed["same"]["version"] == VERSION
    assert installed["same"]["latex"].startswith(r"\mathbf{W}")
    assert not installed["sympy_after_numbers"]  # numbers and .latex() never import sympy
    assert not installed["numba_found"]  # only the declared dependencies: numba is the `fast` extra


def test_the_installed_command_line(venv, tmp_path):
    scripts = venv.parent
    for command in ([venv, "-m", "fricsym", "--version"], [scripts / "fricsym", "--version"]):
        assert check_run(command, cwd=tmp_path).stdout.strip() == f"fricsym {VERSION}"
    listed = check_run([venv, "-m", "fricsym", "formulas"], cwd=tmp_path).stdout
    assert listed == check_run([sys.executable, "-m", "fricsym", "formulas"], cwd=ROOT, env=dict(os.environ)).stdout
    assert re.search(r"^W\(p, t_s\)", listed, re.M)
    design_help = check_run([scripts / "fricsym", "design", "--help"], cwd=tmp_path).stdout
    assert "--kp-range" in design_help and "--tau-C" in design_help


# -- extras and pins -------------------------------------------------------------------------


def _pins() -> dict[str, Version]:
    pins = {}
    for line in (ROOT / "environment.txt").read_text(encoding="utf-8").splitlines():
        if line.strip() and not line.startswith("#"):
            name, version = line.split("==")
            pins[canonicalize_name(name)] = Version(version)
    return pins


def _unsatisfied(requirement: Requirement, pins: dict[str, Version]) -> list[str]:
    """Requirements (this one and those of its extras) that environment.txt's pins miss."""
    name = canonicalize_name(requirement.name)
    if name not in pins:
        return [f"{requirement}: not pinned"]
    missing = (
        [] if requirement.specifier.contains(pins[name], prereleases=True) else [f"{requirement}: pinned {pins[name]}"]
    )
    for extra in requirement.extras:  # e.g. dask[distributed]: what dask's own extra requires
        for text in importlib.metadata.requires(requirement.name) or []:
            inner = Requirement(text)
            if inner.marker is not None and inner.marker.evaluate({"extra": extra}):
                inner.marker = None
                missing += _unsatisfied(inner, pins)
    return missing


EXTRAS = PYPROJECT["project"]["optional-dependencies"]


@pytest.mark.parametrize("group", ["dependencies", *EXTRAS])
def test_environment_pins_satisfy_the_declared_requirements(group):
    pins = _pins()
    requirements = PYPROJECT["project"]["dependencies"] if group == "dependencies" else EXTRAS[group]
    missing = [m for text in requirements for m in _unsatisfied(Requirement(text), pins)]
    assert missing == []
    for text in requirements:  # and this environment has the pinned versions
        name = Requirement(text).name
        assert Version(importlib.metadata.version(name)) == pins[canonicalize_name(name)], name


def _disk():
    import fricsym as fs

    return fs.parameters.disk_model(tau_C=1.48e-3)


def check_fast_extra(tmp_path):
    import numba

    from fricsym.engines.choose import numba_available

    assert numba_available()
    assert numba.njit(lambda n: n * (n + 1) // 2)(100) == 5050


def check_dask_extra(tmp_path):
    import numpy as np
    from distributed import Client

    import fricsym as fs

    p_values, x0_values = [0.05, 0.5], [1.2, 3.0, 9.0]
    here = fs.analysis.stability_chart(p_values, x0_values, n_samples=300, engine="numpy")
    with Client(processes=False, n_workers=1, threads_per_worker=1, dashboard_address=None) as client:
        there = fs.analysis.stability_chart(p_values, x0_values, n_samples=300, engine="numpy", client=client)
    np.testing.assert_array_equal(np.asarray(there.outcome), np.asarray(here.outcome))


def check_control_extra(tmp_path):
    import control

    disk = _disk()
    loop = disk.to_control()
    assert isinstance(loop, control.StateSpace) and loop.dt == disk.t_s and loop.A.shape == (2, 2)


def check_mujoco_extra(tmp_path):
    import numpy as np

    from fricsym.peers import mujoco

    run = mujoco.simulate(_disk(), 1.0, n_samples=5, substeps=10)
    assert run.x.shape == (6,) and np.isfinite(run.x).all() and run.x[0] == 1.0


def check_book_extra(tmp_path):
    import myst_nb
    import selenium.webdriver
    import sphinx

    import fricsym.book

    assert sphinx.version_info >= (8,) and myst_nb.__version__ and selenium.webdriver.Chrome
    assert fricsym.book.add_command
    mathjax = importlib.import_module("sphinx-mathjax-offline")  # the extension docs/conf.py names
    assert (Path(mathjax.__file__).parent / "static" / "mathjax" / "tex-chtml.js").is_file()  # the offline MathJax


def check_notebooks_extra(tmp_path):
    import jupyterlab
    import nbformat
    from nbclient import NotebookClient

    notebook = nbformat.v4.new_notebook(cells=[nbformat.v4.new_code_cell("import fricsym; print(fricsym.__version__)")])
    client = NotebookClient(
        notebook, kernel_name="python3", timeout=120, resources={"metadata": {"path": str(tmp_path)}}
    )
    client.execute()
    assert notebook.cells[0].outputs[0]["text"].strip() == VERSION and jupyterlab.__version__


def check_test_extra(tmp_path):
    for module in (
        "pytest",
        "hypothesis",
        "jedi",
        "nbval",
        "xdist",
        "build",
        "twine",
        "check_wheel_contents",
        "packaging",
        "yaml",
        "jsonschema",
    ):
        importlib.import_module(module)


def check_lint_extra(tmp_path):
    for tool in ("ruff", "nbqa", "mypy"):
        assert check_run([sys.executable, "-m", tool, "--version"], cwd=tmp_path, env=dict(os.environ)).stdout


FEATURES = {
    "fast": check_fast_extra,
    "dask": check_dask_extra,
    "control": check_control_extra,
    "mujoco": check_mujoco_extra,
    "book": check_book_extra,
    "notebooks": check_notebooks_extra,
    "test": check_test_extra,
    "lint": check_lint_extra,
}


def test_every_extra_has_a_feature_check():
    assert set(FEATURES) == set(EXTRAS)


@pytest.mark.parametrize("extra", sorted(FEATURES))
def test_the_feature_of_each_extra_works(extra, tmp_path):
    check_feature = FEATURES[extra]  # each check asserts what its extra enables
    check_feature(tmp_path)


# -- version, changelog, citation ------------------------------------------------------------


def test_version_is_read_from_the_installed_metadata():
    import fricsym

    assert fricsym.__version__ == importlib.metadata.version("fricsym") == VERSION
    assert check_run([sys.executable, "-m", "fricsym", "--version"], cwd=ROOT, env=dict(os.environ)).stdout.strip() == (
        f"fricsym {VERSION}"
    )


def test_the_changelog_starts_at_the_current_version():
    import fricsym

    versions = re.findall(r"^## \[(\d+\.\d+\.\d+[^\]]*)\]", (ROOT / "CHANGELOG.md").read_text(encoding="utf-8"), re.M)
    assert versions and versions[0] == fricsym.__version__
    assert versions[-1] == "0.1.0"


class _CffLoader(yaml.SafeLoader):
    """YAML as the CFF schema reads it: dates stay strings (the schema's own note)."""


_CffLoader.yaml_implicit_resolvers = {
    first: [r for r in resolvers if r[0] != "tag:yaml.org,2002:timestamp"]
    for first, resolvers in _CffLoader.yaml_implicit_resolvers.items()
}


def _cff_errors(data) -> list[str]:
    """Violations of the CFF 1.2.0 JSON schema (tests/data: the schema file cffconvert 2.0.0 ships;
    cffconvert itself needs jsonschema < 4, which the notebook stack cannot use)."""
    from jsonschema import Draft7Validator

    schema = json.loads((ROOT / "tests" / "data" / "cff-1.2.0.schema.json").read_text(encoding="utf-8"))
    Draft7Validator.check_schema(schema)
    validator = Draft7Validator(schema, format_checker=Draft7Validator.FORMAT_CHECKER)
    return [f"{list(e.absolute_path)}: {e.message}" for e in validator.iter_errors(data)]


def _citation():
    return yaml.load((ROOT / "CITATION.cff").read_text(encoding="utf-8"), Loader=_CffLoader)


def test_citation_cff_is_valid_and_cites_the_software_and_the_thesis():
    citation = _citation()
    assert _cff_errors(citation) == []
    assert citation["cff-version"] == "1.2.0" and citation["type"] == "software"
    assert str(citation["version"]) == VERSION and citation["license"] == PYPROJECT["project"]["license"]
    thesis = [r for r in citation["references"] if r["type"] == "thesis"]
    assert len(thesis) == 1
    assert thesis[0]["title"] == "Friction Effects in Mechanical System Dynamics and Control"
    assert thesis[0]["authors"][0]["family-names"] == "Budai" and thesis[0]["year"] == 2017
    assert "Budapest University of Technology and Economics" in thesis[0]["institution"]["name"]


def test_the_schema_check_rejects_a_broken_citation():
    """The check can fail: a missing title, an unknown key and a bad date are each reported."""
    for key, value in (("title", None), ("colour", "red"), ("date-released", "2017-13-01")):
        citation = _citation()
        if value is None:
            del citation[key]
        else:
            citation[key] = value
        assert len(_cff_errors(citation)) >= 1, key
