"""The book: a static HTML site of the executed notebooks, the model and the references.

``python -m fricsym book --out build/book`` lays out the Sphinx sources in a staging folder
beside the output and builds them with ``docs/conf.py`` (Sphinx + myst-nb):

* ``docs/*.md`` — the index page and the description of the model (``docs/model.md``);
* ``notebooks/*.ipynb`` — every executed notebook, rendered from its stored outputs (never
  re-executed), taken from the committed notebooks or from the main job's output
  (``--from build/reproduce``, whose ``notebooks/`` folder holds the executed copies);
* ``formulas.md`` — generated from the formula specs of :mod:`fricsym.formulas`;
* ``api.md`` — autodoc of the public modules.

The site is self-contained: MathJax is bundled, nothing is loaded from the network.
"""

from __future__ import annotations

import argparse
import inspect
import io
import json
import pkgutil
import re
import shutil
import sys
import tempfile
from pathlib import Path
from typing import Any

from ._accuracy import Accuracy

__all__ = [
    "build_book",
    "formula_reference",
    "notebook_checks",
    "thesis_equation",
    "thesis_place",
    "split_shared_attributes",
    "DOCS_DIR",
]

DOCS_DIR = Path(__file__).resolve().parent.parent / "docs"

# one recorded check as fricsym.notebook.check prints it: "PASS  name  [reference]  detail"
_CHECK_LINE = re.compile(r"^(PASS|FAIL)  (.+?)  \[(.+?)\](?:  (.*))?$")
# "Eq. (2.35)" in a spec's equation and "Eq. (2.35)" / "Eqs. (2.33)-(2.35)" in a check's reference
_EQUATION = re.compile(r"Eqs?\.\s*\((\d+\.\d+)\)(?:\s*[-–]\s*\((\d+\.\d+)\))?")


def _md_escape(text: str) -> str:
    return str(text).replace("\\", "\\\\").replace("|", "\\|").replace("*", "\\*").replace("_", "\\_")


def notebook_checks(folder: Path) -> list[dict]:
    """Every check recorded in the outputs of the notebooks in ``folder``.

    Returns dicts with ``notebook``, ``name``, ``reference``, ``passed``, ``detail``: read
    from ``summary.json`` beside the folder when the main job wrote one, else from the
    ``PASS``/``FAIL`` lines the notebooks printed.
    """
    folder = Path(folder)
    summary = folder.parent / "summary.json"
    if summary.exists():
        records = []
        for entry in json.loads(summary.read_text(encoding="utf-8")):
            for c in entry.get("checks", []):
                records.append({"notebook": entry["notebook"], **c})
        return records
    records = []
    for path in sorted(folder.glob("*.ipynb")):
        nb = json.loads(path.read_text(encoding="utf-8"))
        for cell in nb.get("cells", []):
            for out in cell.get("outputs", []):
                if out.get("output_type") != "stream":
                    continue
                text = out.get("text", "")
                for line in ("".join(text) if isinstance(text, list) else text).splitlines():
                    m = _CHECK_LINE.match(line)
                    if m:
                        records.append(
                            {
                                "notebook": path.stem,
                                "name": m[2],
                                "reference": m[3],
                                "passed": m[1] == "PASS",
                                "detail": m[4] or "",
                            }
                        )
    return records


def _equations(text: str) -> set[tuple[int, int]]:
    """The thesis equation numbers a text cites, ranges expanded: {(2, 33), (2, 34), (2, 35)}."""
    found: set[tuple[int, int]] = set()
    for m in _EQUATION.finditer(text):
        a, b = (int(x) for x in m[1].split("."))
        first = (a, b)
        last = (int(m[2].split(".")[0]), int(m[2].split(".")[1])) if m[2] else first
        if first[0] == last[0]:
            found.update((first[0], k) for k in range(first[1], last[1] + 1))
        else:
            found.update({first, last})
    return found


def _checks_of(name: str, equation: str, checks: list[dict]) -> list[dict]:
    """Checks that name the formula, or that cite the thesis equation the formula reproduces."""
    word = re.compile(rf"(?<![A-Za-z0-9_]){re.escape(name)}(?![A-Za-z0-9_])")
    eqs = _equations(equation) if "Thesis" in equation else set()
    return [c for c in checks if word.search(c["name"]) or (eqs and eqs & _equations(c["reference"]))]


def _symbol_rows(spec: Any) -> list[str]:
    from .derive.spec import latex_names, symbol_info

    latex = {str(k): v for k, v in latex_names().items()}
    rows = []
    for arg in getattr(spec, "args", ()):
        try:
            info = symbol_info(arg)
            meaning, unit = info.description, info.unit
        except KeyError:
            meaning, unit = arg, ""
        domain = spec.domain(arg).describe(arg) if hasattr(spec, "domain") else ""
        tex = latex.get(arg, arg)
        rows.append(f"| ${tex}$ (`{arg}`) | {_md_escape(meaning)} | {_md_escape(unit)} | `{domain}` |")
    return rows


# the thesis' chapters and sections as the formula reference groups them (titles as the chapter
# notebooks give them); a derive module that states no section is placed by its topic
BEYOND = 99  # the chapter number that sorts the results beyond the thesis last
_CHAPTERS = {
    1: "Chapter 1 — The friction laws",
    2: "Chapter 2 — The sampled positioning loop",
    3: "Chapter 3 — The sampled-data sliding oscillator",
    4: "Chapter 4 — The damped oscillator with dry friction",
    5: "Chapter 5 — Viscous damping and dry friction",
    BEYOND: "Beyond the thesis",
}
_SECTIONS = {
    (2, 1): "Modeling of the experimental setup",
    (2, 2): "The simplest representative model",
    (2, 3): "Piecewise analytical simulation",
}
_MODULE_SECTION = {"ch2_dc_motor": (2, 1), "ch2_sliding_oscillator": (2, 2), "ch2_piecewise_map": (2, 3)}
_BEYOND_TOPIC = {
    "ch6_latency": "latency",
    "ch6_integral": "integral action and stiction",
    "ch6_quantisation": "quantisation",
    "beyond_jump": "whole half cycles in one step",
    "ch6": "latency",
}
_PLACE_EQUATION = re.compile(r"Thesis\s+Eqs?\.\s+\([\d.]+\)(?:[–-]\([\d.]+\))?|derived\s+here\s+for\s+§[\d.]*\d", re.I)


def thesis_equation(obj: object) -> str:
    """Where the thesis has a formula: its spec's ``equation``, else the first ``Thesis Eq. (N.M)``
    or ``derived here for §N.M`` of its docstring ("" when it names none)."""
    spec = getattr(obj, "spec", None)
    equation = getattr(spec, "equation", None) or getattr(obj, "equation", None)
    if equation:
        return equation
    found = _PLACE_EQUATION.search(inspect.getdoc(obj) or "")
    return " ".join(found.group(0).split()).replace("Derived", "derived") if found else ""


def thesis_place(equation: str, module: str) -> tuple:
    """Sort key of a formula in the thesis' order: ``(chapter, section, equation number)``.

    The section (a tuple, ``(3, 2, 1)`` for §3.2.1; ``()`` for none) is the first ``§N.M`` of
    ``equation``, else the derivation module's section; the chapter is that of the section or of
    the first ``Eq. (N.M)``, else of the module (``fricsym.derive.chN_*``,
    ``fricsym.formulas.chN``). Results beyond the thesis come last, grouped by topic:
    ``(99, topic, 0)``.
    """
    leaf = module.rsplit(".", 1)[-1]
    if "beyond the thesis" in equation.lower() or leaf.startswith(("ch6", "beyond")):
        topic = re.search(r"beyond the thesis:\s*([^)]+)", equation, re.I)
        return (BEYOND, topic[1].split(",")[0].strip() if topic else _BEYOND_TOPIC.get(leaf, "other"), 0)
    eq = re.search(r"Eqs?\.\s*\((\d+)\.(\d+)\)", equation)
    number = int(eq[2]) if eq else 0
    found = re.search(r"§\s*(\d+(?:\.\d+)+)", equation)
    section = tuple(int(k) for k in found[1].split(".")) if found else _MODULE_SECTION.get(leaf, ())
    if section:
        return (section[0], section, number)
    chapter = int(eq[1]) if eq else int(m[1]) if (m := re.match(r"ch(\d+)", leaf)) else BEYOND
    return (chapter, (), number)


def _headings(place: tuple) -> tuple[str, str]:
    """The chapter and the section heading of a place."""
    chapter, section, _ = place
    if chapter == BEYOND:
        return _CHAPTERS[BEYOND], f"Beyond the thesis: {section}"
    title = _CHAPTERS.get(chapter, f"Chapter {chapter}")
    if not section:  # a formula whose docstring names no section (a heading keeps the levels even)
        return title, f"Chapter {chapter}: the section is not stated"
    name = _SECTIONS.get(section[:2], "") if len(section) == 2 else ""
    return title, "§" + ".".join(map(str, section)) + (f" {name}" if name else "")


def _statement(accuracy: Accuracy | None, checks: list[dict]) -> str:
    """An accuracy as the reference shows it, each notebook check it names with what it measured."""
    if accuracy is None:
        return "not stated"
    text = _md_escape(accuracy.describe())
    for named in accuracy.checks:
        notebook, check = named.split(": ", 1)
        for c in checks:
            if c["notebook"].startswith(notebook) and c["name"].startswith(check):
                mark = "PASS" if c["passed"] else "FAIL"
                detail = f": {_md_escape(c['detail'])}" if c.get("detail") else ""
                text += f" ({mark}, {c['notebook']}{detail})"
    return text


def _accuracy_lines(obj: object, checks: list[dict]) -> list[str]:
    """The **Accuracy:** paragraph of a formula: its statement (a dispatcher: one per method)."""
    methods = getattr(obj, "methods", None)
    if not methods:
        return [f"**Accuracy:** {_statement(getattr(obj, 'accuracy', None), checks)}.", ""]
    default = getattr(obj, "default", None)
    lines = ["**Accuracy:**", ""]
    for method, equation in methods.items():
        mark = " (the default)" if method == default else ""
        lines.append(f'- `method="{method}"`{mark}: {_statement(getattr(equation, "accuracy", None), checks)}.')
    return [*lines, ""]


def formula_reference(checks: list[dict] | None = None) -> str:
    """The formula reference page (MyST Markdown), generated from the published formulas.

    Every formula of :mod:`fricsym.formulas`, the generated ones (``specs()``) and the composites
    of ``names()`` alike, grouped by thesis chapter and section in the thesis' order
    (:func:`thesis_place`): its name, description, the equation as ``.latex()`` returns it,
    its symbols with units and validity ranges, the thesis equation, its measured accuracy
    (``.accuracy``, a dispatcher's per method; re-measured by ``tests/test_formula_accuracy.py``)
    and the notebook checks that name it or cite its equation.
    """
    from . import formulas

    checks = checks or []
    specs = formulas.specs()
    entries = []
    for name in [*specs, *(n for n in formulas.names() if n not in specs)]:
        obj = formulas.formula(name) if name in specs else getattr(formulas, name)
        spec = getattr(obj, "spec", None) or specs.get(name)
        equation = thesis_equation(obj) if spec is None else spec.equation
        module = getattr(getattr(spec, "build", None), "__module__", None) or getattr(obj, "__module__", "")
        entries.append((thesis_place(equation, module), name, obj, spec, equation))
    entries.sort(key=lambda e: e[0])  # stable: within one place, the generated formulas first
    lines = [
        "# Formula reference",
        "",
        "Every formula of `fricsym.formulas`, grouped by the chapters and sections of the thesis "
        "in its order, the results derived beyond it last. Each equation is printed from the "
        "derived sympy expression itself (`fricsym.formulas.NAME.latex()`), not typed in. "
        "*Accuracy* is the formula's measured accuracy (`fricsym.formulas.NAME.accuracy`), re-measured "
        "by the tests: *exact (symbolic identity)* means the formula is the derived result itself, "
        "evaluated to within 1e-10 relative of the same expression at 50 digits over its stated range; "
        "otherwise the relative error against the stated reference on stated ranges, or the notebook "
        "checks that measure it. *Measured* lists the notebook checks that name the formula or cite "
        "its thesis equation, with the values they measured when the notebooks were executed.",
        "",
    ]
    shown_chapter = shown_section = None
    for place, name, obj, spec, equation in entries:
        chapter, section = _headings(place)
        if chapter != shown_chapter:
            lines += [f"## {chapter}", ""]
            shown_chapter, shown_section = chapter, None
        if section != shown_section:
            lines += [f"### {section}", ""]
            shown_section = section
        doc = (inspect.getdoc(obj) or "").strip().split("\n\n")[0].replace("\n", " ")
        description = getattr(spec, "description", "") or doc
        lines += [f"#### `{name}`", "", _md_escape(description), ""]
        source = f"**Source:** {_md_escape(equation)}." if equation else ""
        result = getattr(spec, "result", "")
        value = f" **Value:** {_md_escape(result)}." if result else ""
        if source or value:
            lines += [(source + value).strip(), ""]
        latex = obj.latex() if callable(getattr(obj, "latex", None)) else None
        if latex:
            lines += ["```{math}", latex, "```", ""]
        if spec is not None and spec.args:
            lines += ["| symbol | meaning | unit | validity |", "|---|---|---|---|", *_symbol_rows(spec), ""]
        else:
            lines += [
                f"Signature: `{name}{inspect.signature(obj)}`; its docstring is in the [API reference](api.md).",
                "",
            ]
        lines += _accuracy_lines(obj, checks)
        measured = _checks_of(name, equation, checks)
        if measured:
            lines += ["**Measured:**", ""]
            for c in measured:
                mark = "PASS" if c["passed"] else "FAIL"
                detail = f": {_md_escape(c['detail'])}" if c.get("detail") else ""
                lines += [
                    f"- {mark} — {_md_escape(c['name'])} [{_md_escape(c['reference'])}]{detail} ({c['notebook']})"
                ]
            lines += [""]
    return "\n".join(lines)


_SHARED_FIELD = re.compile(r"^(\s*)([A-Za-z_]\w*(?:\s*,\s*[A-Za-z_]\w*)+)\s*:\s*(.*)$")


def split_shared_attributes(lines: list[str]) -> None:
    """In a numpy docstring's ``Attributes`` section, one entry per name (in place).

    napoleon writes each attribute as ``:ivar name:``, and Sphinx reads ``:ivar m, m_std:`` as
    the type "m," of an attribute "m_std". It splits a Parameters line ``b, b_std : float``
    itself; this does the same for the Attributes: each name gets the type and description.
    """
    out: list[str] = []
    section = ""
    i = 0
    while i < len(lines):
        line = lines[i]
        if i + 1 < len(lines) and lines[i + 1].strip() and set(lines[i + 1].strip()) == {"-"} and line.strip():
            section = line.strip()
            out += [line, lines[i + 1]]
            i += 2
            continue
        m = _SHARED_FIELD.match(line) if section == "Attributes" else None
        if m is None:
            out.append(line)
            i += 1
            continue
        indent, names, kind = m[1], [n.strip() for n in m[2].split(",")], m[3]
        body = []
        i += 1
        while i < len(lines) and (not lines[i].strip() or len(lines[i]) - len(lines[i].lstrip()) > len(indent)):
            body.append(lines[i])
            i += 1
        trailing = []
        while body and not body[-1].strip():  # blank lines after the entry stay after the last copy
            trailing.append(body.pop())
        for name in names:
            out += [f"{indent}{name} : {kind}" if kind else f"{indent}{name}", *body]
        out += trailing
    lines[:] = out


def _public_modules() -> list[str]:
    import fricsym

    names = ["fricsym"]
    for info in pkgutil.walk_packages(fricsym.__path__, "fricsym."):
        parts = info.name.split(".")
        if any(p.startswith("_") for p in parts) or parts[1] in {"book", "__main__"}:
            continue
        names.append(info.name)
    return sorted(names)


def api_reference() -> str:
    """The API reference page: autodoc of every public module."""
    lines = ["# API reference", "", "Generated from the docstrings of the public modules.", ""]
    for module in _public_modules():
        # the package re-exports the simulation's classes: document them once, where they live
        members = ["   :members:"] if module != "fricsym" else []
        lines += [f"## `{module}`", "", "```{eval-rst}", f".. automodule:: {module}", *members, "```", ""]
    return "\n".join(lines)


def _lay_out(src: Path, docs: Path, notebooks: list[Path], checks: list[dict]) -> None:
    """The repository's layout, so that links between pages work in both: ``index.md`` at
    the top, the other pages in ``docs/``, the notebooks in ``notebooks/`` (a notebook links
    to ``../docs/model.md``), the generated references beside the index."""
    (src / "docs").mkdir()
    for page in docs.glob("*.md"):
        shutil.copy2(page, src / ("index.md" if page.name == "index.md" else f"docs/{page.name}"))
    (src / "notebooks").mkdir()
    for nb in notebooks:
        shutil.copy2(nb, src / "notebooks" / nb.name)
    (src / "formulas.md").write_text(formula_reference(checks), encoding="utf-8")
    (src / "api.md").write_text(api_reference(), encoding="utf-8")


def build_book(
    out: Path,
    *,
    notebooks: Path = Path("notebooks"),
    executed: Path | None = None,
    docs: Path = DOCS_DIR,
    quiet: bool = True,
) -> Path:
    """Build the book into ``out`` and return the path of its ``index.html``.

    Parameters
    ----------
    out : Path
        Output folder; replaced as a whole once the new site is complete.
    notebooks : Path
        Folder of the committed notebooks (``notebooks/*.ipynb``, every one is rendered).
    executed : Path, optional
        The main job's output folder (``python -m fricsym reproduce --out DIR``): its
        ``notebooks/`` replace the committed ones of the same name.
    docs : Path
        Folder with ``conf.py`` and the hand-written pages.
    """
    out = Path(out).resolve()
    found = {p.name: p for p in sorted(Path(notebooks).glob("*.ipynb")) if not p.name.startswith("_")}
    if executed is not None:
        run = Path(executed) / "notebooks"
        if not run.is_dir():
            raise FileNotFoundError(f"executed: {executed} holds no notebooks/ folder of the main job")
        found.update({p.name: p for p in sorted(run.glob("*.ipynb"))})
    if not found:
        raise FileNotFoundError(f"notebooks: no notebooks found in {notebooks}")
    checks = notebook_checks(Path(executed) / "notebooks") if executed is not None else notebook_checks(Path(notebooks))
    if executed is not None:
        # committed notebooks that the main job did not run still contribute their checks
        ran = {c["notebook"] for c in checks}
        checks += [c for c in notebook_checks(Path(notebooks)) if c["notebook"] not in ran]
    from sphinx.application import Sphinx

    out.parent.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory(prefix=f".{out.name}-", dir=out.parent) as tmp:
        src, html = Path(tmp) / "src", Path(tmp) / "html"
        src.mkdir()
        _lay_out(src, Path(docs), list(found.values()), checks)
        warnings = io.StringIO()
        app = Sphinx(
            str(src),
            str(Path(docs).resolve()),
            str(html),
            str(Path(tmp) / "doctrees"),
            "html",
            status=None if quiet else sys.stdout,
            warning=warnings,
            freshenv=True,
            parallel=1,
        )
        app.build()
        if app.statuscode:
            raise RuntimeError(f"the book did not build (Sphinx status {app.statuscode}):\n{warnings.getvalue()}")
        if not quiet and warnings.getvalue():
            print(warnings.getvalue(), file=sys.stderr)
        if out.exists():
            shutil.rmtree(out)
        shutil.move(str(html), str(out))
    return out / "index.html"


def add_command(subparsers: argparse._SubParsersAction) -> None:
    """Register ``python -m fricsym book`` on the command line's subparsers."""
    book = subparsers.add_parser(
        "book", help="build the static HTML book (executed notebooks, formula and API reference)"
    )
    book.add_argument("--out", type=Path, default=Path("build/book"), help="output folder (replaced as a whole)")
    book.add_argument("--notebooks", type=Path, default=Path("notebooks"), help="folder of the committed notebooks")
    book.add_argument(
        "--from",
        dest="executed",
        type=Path,
        default=None,
        help="the main job's output folder (reproduce --out): render its executed notebooks",
    )
    book.set_defaults(run=_run)


def _run(parser: argparse.ArgumentParser, args: argparse.Namespace) -> int:
    try:
        index = build_book(args.out, notebooks=args.notebooks, executed=args.executed)
    except FileNotFoundError as exc:
        parser.error(f"--notebooks/--from: {exc}")
    print(f"book written: {index}")
    return 0
