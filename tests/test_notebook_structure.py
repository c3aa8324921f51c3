"""The notebooks read as narrative: their computations live in the package.

A notebook code cell defines no function or class (helpers belong in the package, where they
are tested), is at most 40 lines long, and switches nbval's output comparison off only with
the cell tag ``nbval-ignore-output``, not with the comment marker. Each notebook opens with a
Markdown cell that names what it shows and the thesis section; display math stands in its own
paragraph (a ``$$`` inside a paragraph pairs wrongly in the book); a figure cell is followed by
a Markdown caption.
"""

import ast
import pathlib
import re

import nbformat
import pytest

ROOT = pathlib.Path(__file__).resolve().parents[1]
NOTEBOOKS = ROOT / "notebooks"

CHECKED = [  # every notebook of notebooks/ (test_every_notebook_is_checked)
    "00_index",
    "01_friction_laws",
    "02_1_dc_motor_positioning",
    "02_2_simplest_model",
    "02_3_piecewise_map",
    "03_sampled_sliding_oscillator",
    "04_damped_oscillator_dry_friction",
    "05_viscous_and_dry_friction",
    "06_beyond_the_thesis",
    "07_design_guide",
    "08_mujoco_cross_check",
    "09_sweeps_at_scale",
    "10_tracking_and_compensation",
]
MAX_CODE_LINES = 40
_COMMENT_MARKER = re.compile(r"^\s*#\s*(NBVAL_IGNORE_OUTPUT|PYTEST_VALIDATE_IGNORE_OUTPUT)\b", re.M)
_SHOWS_FIGURE = re.compile(r"\bplt\.show\(\)")


def problems(nb) -> list[str]:
    """Every rule a notebook breaks, as readable lines (empty when it is fine)."""
    found = []
    cells = nb.cells
    if not cells or cells[0].cell_type != "markdown" or not cells[0].source.lstrip().startswith("# "):
        found.append("cell 0: the notebook must open with a Markdown title cell")
    elif not re.search(r"§\s*\d|Chapter \d|Ch\. \d", cells[0].source):
        found.append("cell 0: the opening cell must name the thesis section (§x.y or Chapter n)")
    for i, cell in enumerate(cells):
        if cell.cell_type == "markdown":
            found += [f"cell {i}: {p}" for p in math_problems(cell.source)]
            continue
        if cell.cell_type != "code":
            continue
        source = cell.source
        lines = source.count("\n") + 1 if source else 0
        if lines > MAX_CODE_LINES:
            found.append(
                f"cell {i}: {lines} code lines (at most {MAX_CODE_LINES}; move the computation into the package)"
            )
        if _COMMENT_MARKER.search(source):
            found.append(f"cell {i}: the comment marker NBVAL_IGNORE_OUTPUT (use the cell tag nbval-ignore-output)")
        try:
            tree = ast.parse(source)
        except SyntaxError as exc:  # IPython magics are not used in these notebooks
            found.append(f"cell {i}: not plain Python ({exc.msg})")
            continue
        for node in ast.walk(tree):
            if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef, ast.ClassDef)):
                kind = "class" if isinstance(node, ast.ClassDef) else "function"
                found.append(f"cell {i}: defines the {kind} {node.name!r} (move it into the package and test it)")
        if _SHOWS_FIGURE.search(source):
            following = cells[i + 1] if i + 1 < len(cells) else None
            if following is None or following.cell_type != "markdown":
                found.append(f"cell {i}: a figure without a Markdown caption cell right under it")
    return found


def math_problems(markdown: str) -> list[str]:
    """Display math ``$$ ... $$`` must form a paragraph of its own (blank lines around it)."""
    found = []
    paragraphs = re.split(r"\n\s*\n", markdown)
    for paragraph in paragraphs:
        text = paragraph.strip()
        if "$$" not in text:
            continue
        if text.count("$$") % 2:
            found.append(f"unpaired $$ in {text[:40]!r}")
        elif not (text.startswith("$$") and text.endswith("$$") and text.count("$$") == 2):
            found.append(
                f"display math inside a paragraph (put $$ ... $$ on its own, blank lines around): {text[:50]!r}"
            )
    return found


def test_every_notebook_is_checked():
    assert sorted(CHECKED) == sorted(path.stem for path in NOTEBOOKS.glob("*.ipynb"))


@pytest.mark.parametrize("name", CHECKED)
def test_notebook_is_narrative(name):
    nb = nbformat.read(NOTEBOOKS / f"{name}.ipynb", as_version=4)
    assert problems(nb) == []


@pytest.mark.parametrize("name", CHECKED)
def test_notebook_is_committed_with_a_kernelspec(name):
    nb = nbformat.read(NOTEBOOKS / f"{name}.ipynb", as_version=4)
    assert nb.metadata.get("kernelspec", {}).get("name") == "python3"


def _notebook(*cells):
    nb = nbformat.v4.new_notebook()
    nb.cells = [nbformat.v4.new_markdown_cell("# A title\n\n*Budai (2017), §2.3.*"), *cells]
    return nb


def test_a_clean_planted_notebook_passes():
    nb = _notebook(
        nbformat.v4.new_code_cell("x = 1\nprint(x)"),
        nbformat.v4.new_markdown_cell("Some text\n\n$$x = 1$$\n\nmore text"),
        nbformat.v4.new_code_cell("import matplotlib.pyplot as plt\nplt.show()"),
        nbformat.v4.new_markdown_cell("The figure shows a line."),
    )
    assert problems(nb) == []


@pytest.mark.parametrize(
    "source, message",
    [
        ("def helper(x):\n    return x", "defines the function 'helper'"),
        ("if True:\n    def nested():\n        pass", "defines the function 'nested'"),
        ("class Helper:\n    pass", "defines the class 'Helper'"),
        ("\n".join(f"x{i} = {i}" for i in range(41)), "41 code lines"),
        ("# NBVAL_IGNORE_OUTPUT\nprint(1)", "comment marker NBVAL_IGNORE_OUTPUT"),
        ("import matplotlib.pyplot as plt\nplt.show()", "a figure without a Markdown caption"),
    ],
)
def test_a_planted_bad_code_cell_fails(source, message):
    found = problems(_notebook(nbformat.v4.new_code_cell(source)))
    assert any(message in line for line in found), found


def test_forty_lines_pass_and_a_tag_is_not_a_comment_marker():
    cell = nbformat.v4.new_code_cell("\n".join(f"x{i} = {i}" for i in range(40)))
    cell.metadata["tags"] = ["nbval-ignore-output"]
    assert problems(_notebook(cell)) == []


@pytest.mark.parametrize(
    "markdown",
    [
        "The model (2.16)\n$$J\\ddot\\varphi = 0,$$\nis simulated below.",
        "text $$a$$ and $$b$$",
        "an unpaired $$ sign",
    ],
)
def test_display_math_inside_a_paragraph_fails(markdown):
    assert problems(_notebook(nbformat.v4.new_markdown_cell(markdown)))


def test_a_notebook_without_a_thesis_section_in_its_opening_fails():
    nb = _notebook()
    nb.cells[0] = nbformat.v4.new_markdown_cell("# A title\n\nNo reference here.")
    assert any("thesis section" in line for line in problems(nb))
    nb.cells[0] = nbformat.v4.new_code_cell("x = 1")
    assert any("open with a Markdown title" in line for line in problems(nb))
