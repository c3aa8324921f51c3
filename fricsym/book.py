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

import io
import json
import pkgutil
import re
import shutil
import sys
import tempfile
from pathlib import Path

__all__ = ["build_book", "formula_reference", "notebook_checks", "DOCS_DIR"]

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
                        records.append({"notebook": path.stem, "name": m[2], "reference": m[3],
                                        "passed": m[1] == "PASS", "detail": m[4] or ""})
    return records


def _equations(text: str) -> set[tuple[int, int]]:
    """The thesis equation numbers a text cites, ranges expanded: {(2, 33), (2, 34), (2, 35)}."""
    found = set()
    for m in _EQUATION.finditer(text):
        first = tuple(int(x) for x in m[1].split("."))
        last = tuple(int(x) for x in m[2].split(".")) if m[2] else first
        if first[0] == last[0]:
            found.update((first[0], k) for k in range(first[1], last[1] + 1))
        else:
            found.update({first, last})
    return found


def _checks_of(name: str, equation: str, checks: list[dict]) -> list[dict]:
    """Checks that name the formula, or that cite the thesis equation the formula reproduces."""
    word = re.compile(rf"(?<![A-Za-z0-9_]){re.escape(name)}(?![A-Za-z0-9_])")
    eqs = _equations(equation) if "Thesis" in equation else set()
    return [c for c in checks
            if word.search(c["name"]) or (eqs and eqs & _equations(c["reference"]))]


def _symbol_rows(spec) -> list[str]:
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


def formula_reference(checks: list[dict] | None = None) -> str:
    """The formula reference page (MyST Markdown), generated from the published specs.

    For each generated formula: name, description, the LaTeX of the derived expression,
    its symbols with units and validity ranges, the thesis equation, and the accuracy
    measured by the notebook checks that name it or cite its equation. Relies on
    ``fricsym.formulas.specs()``, ``fricsym.formulas.formula(name)`` and, on a formula,
    ``.spec`` (``name``, ``args``, ``equation``, ``description``, ``result``, ``domain()``)
    and ``.latex()``; an optional ``spec.accuracy`` string is shown as well.
    """
    from . import formulas

    checks = checks or []
    specs = formulas.specs()
    lines = ["# Formula reference", "",
             "Every formula of `fricsym.formulas` that is generated from a sympy derivation, "
             "in the order of the thesis. The LaTeX is printed from the derived expression "
             "itself (`fricsym.formulas.NAME.latex()`), not typed in. *Measured* lists the "
             "notebook checks that name the formula or cite its thesis equation, with the "
             "values they measured when the notebooks were executed.", ""]
    by_section: dict[str, list[str]] = {}
    for name, spec in specs.items():
        # grouped by the derivation module (fricsym.derive.chN_*) when the spec names one
        module = getattr(getattr(spec, "build", None), "__module__", None) or "fricsym.formulas"
        by_section.setdefault(module, []).append(name)
    for module, names in by_section.items():
        lines += [f"## `{module}`", ""]
        for name in names:
            formula = formulas.formula(name)
            spec = getattr(formula, "spec", specs[name])
            equation = getattr(spec, "equation", "")
            lines += [f"### `{name}`", "", f"{_md_escape(getattr(spec, 'description', ''))}", "",
                      f"**Source:** {_md_escape(equation)}. **Value:** {_md_escape(getattr(spec, 'result', ''))}.", ""]
            latex = formula.latex() if hasattr(formula, "latex") else None
            if latex:
                lines += ["```{math}", latex, "```", ""]
            lines += ["| symbol | meaning | unit | validity |", "|---|---|---|---|", *_symbol_rows(spec), ""]
            accuracy = getattr(spec, "accuracy", None)
            measured = _checks_of(name, equation, checks)
            if accuracy or measured:
                lines += ["**Measured:**", ""]
                if accuracy:
                    lines += [f"- {_md_escape(accuracy)}"]
                for c in measured:
                    mark = "PASS" if c["passed"] else "FAIL"
                    detail = f": {_md_escape(c['detail'])}" if c.get("detail") else ""
                    lines += [f"- {mark} — {_md_escape(c['name'])} [{_md_escape(c['reference'])}]"
                              f"{detail} ({c['notebook']})"]
                lines += [""]
    others = [n for n in formulas.names() if n not in specs]
    if others:
        lines += ["## Combined formulas", "",
                  "Functions of `fricsym.formulas` that combine the generated ones (a `method=` "
                  "dispatcher, a fixed point, a search); their docstrings are in the "
                  "[API reference](api.md).", ""]
        for name in others:
            doc = (getattr(formulas, name).__doc__ or "").strip().splitlines()
            lines += [f"- `{name}` — {_md_escape(doc[0]) if doc else ''}"]
        lines += [""]
    return "\n".join(lines)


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


def build_book(out: Path, *, notebooks: Path = Path("notebooks"), executed: Path | None = None,
               docs: Path = DOCS_DIR, quiet: bool = True) -> Path:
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
        app = Sphinx(str(src), str(Path(docs).resolve()), str(html), str(Path(tmp) / "doctrees"), "html",
                     status=None if quiet else sys.stdout, warning=warnings, freshenv=True, parallel=1)
        app.build()
        if app.statuscode:
            raise RuntimeError(f"the book did not build (Sphinx status {app.statuscode}):\n{warnings.getvalue()}")
        if not quiet and warnings.getvalue():
            print(warnings.getvalue(), file=sys.stderr)
        if out.exists():
            shutil.rmtree(out)
        shutil.move(str(html), str(out))
    return out / "index.html"



def add_command(subparsers) -> None:
    """Register ``python -m fricsym book`` on the command line's subparsers."""
    book = subparsers.add_parser("book", help="build the static HTML book (executed notebooks, formula and API reference)")
    book.add_argument("--out", type=Path, default=Path("build/book"), help="output folder (replaced as a whole)")
    book.add_argument("--notebooks", type=Path, default=Path("notebooks"), help="folder of the committed notebooks")
    book.add_argument("--from", dest="executed", type=Path, default=None,
                      help="the main job's output folder (reproduce --out): render its executed notebooks")
    book.set_defaults(run=_run)


def _run(parser, args) -> int:
    try:
        index = build_book(args.out, notebooks=args.notebooks, executed=args.executed)
    except FileNotFoundError as exc:
        parser.error(f"--notebooks/--from: {exc}")
    print(f"book written: {index}")
    return 0
