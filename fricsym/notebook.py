"""Support for the chapter notebooks: fast mode, recorded checks and saved figures.

The notebooks under ``notebooks/`` call :func:`check` for every assertion they make, so
that ``python -m fricsym reproduce`` can print a summary of every check (name, thesis
reference, pass/fail), and :func:`save_figure` for every thesis figure, so that the main
job leaves PNG files in its output folder.

Environment variables (set by ``python -m fricsym reproduce`` and by the test suite):

``FRICSYM_FAST``
    ``1`` selects coarser grids and shorter horizons; the assertions stay the same.
``FRICSYM_CHECKS_FILE``
    a JSON-lines file to which every check appends one record.
``FRICSYM_FIGURE_DIR``
    a folder where :func:`save_figure` writes PNG files.
"""

from __future__ import annotations

import json
import os
from collections.abc import Iterable, Sequence
from pathlib import Path
from typing import Any, TypeVar

__all__ = ["FAST", "resolution", "check", "save_figure", "png_bytes", "setup", "equation"]

FAST: bool = os.environ.get("FRICSYM_FAST", "").strip().lower() in {"1", "true", "yes"}

_T = TypeVar("_T")


def resolution(full: _T, fast: _T) -> _T:
    """Return ``fast`` in fast mode (tests), ``full`` otherwise (readers)."""
    return fast if FAST else full


class CheckFailed(AssertionError):
    """A notebook check did not hold."""


def check(name: str, reference: str, passed: bool, detail: str = "") -> None:
    """Assert ``passed`` and record the check.

    Parameters
    ----------
    name : str
        What is checked, e.g. ``"W equals expm of the double integrator"``.
    reference : str
        Where the thesis states it, e.g. ``"Eq. (2.35)"`` or ``"derived here for §3.3"``.
    passed : bool
        The outcome of the comparison (computed by the caller with a stated tolerance).
    detail : str
        Measured values, rounded so the printed line is deterministic.
    """
    ok = bool(passed)
    record = {"name": name, "reference": reference, "passed": ok, "detail": detail}
    path = os.environ.get("FRICSYM_CHECKS_FILE")
    if path:
        with open(path, "a", encoding="utf-8") as fh:
            fh.write(json.dumps(record) + "\n")
    line = f"{'PASS' if ok else 'FAIL'}  {name}  [{reference}]"
    print(line + (f"  {detail}" if detail else ""))
    if not ok:
        raise CheckFailed(f"check failed: {name} [{reference}] {detail}".rstrip())


def save_figure(fig: Any, name: str) -> None:
    """Write ``fig`` to ``$FRICSYM_FIGURE_DIR/<name>.png`` when that folder is set.

    Returns nothing: a cell that ends with this call shows the figure once (the inline
    backend draws it), not a second time as the cell's value.
    """
    folder = os.environ.get("FRICSYM_FIGURE_DIR")
    if folder:
        Path(folder).mkdir(parents=True, exist_ok=True)
        (Path(folder) / f"{name}.png").write_bytes(png_bytes(fig, dpi=120))


def png_bytes(fig: Any, dpi: float | None = None) -> bytes:
    """``fig`` as a small PNG: 256-colour palette, no dithering, optimised.

    A plot of lines needs few colours; the palette halves the size of a typical figure
    (what keeps the committed notebooks and the book small) and is deterministic.
    """
    import io

    from PIL import Image

    raw = io.BytesIO()
    fig.savefig(raw, format="png", dpi=dpi or fig.dpi, bbox_inches="tight", facecolor="white")
    image = (
        Image.open(raw).convert("RGB").quantize(colors=256, method=Image.Quantize.MEDIANCUT, dither=Image.Dither.NONE)
    )
    out = io.BytesIO()
    image.save(out, format="png", optimize=True)
    return out.getvalue()


def setup() -> None:
    """Deterministic notebook defaults: headless-safe matplotlib style, rounded numpy prints."""
    import matplotlib as mpl
    import numpy as np

    np.set_printoptions(precision=6, suppress=True)
    mpl.rcParams.update(
        {
            "figure.figsize": (7.0, 3.6),
            "figure.dpi": 90,
            "axes.grid": True,
            "grid.alpha": 0.3,
            "savefig.dpi": 120,
            "svg.hashsalt": "fricsym",
        }
    )
    try:  # inside IPython: show figures as palette PNGs (see png_bytes)
        from IPython import get_ipython
        from matplotlib.figure import Figure

        shell = get_ipython()
    except ImportError:
        shell = None
    if shell is not None:
        import matplotlib.pyplot as plt

        # load the inline backend now (it registers its own PNG formatter when it loads)
        plt.switch_backend(mpl.rcParams["backend"])
        shell.display_formatter.formatters["image/png"].for_type(Figure, png_bytes)


def equation(lhs: Any, rhs: Any = None, *, tag: str | None = None) -> None:
    """Display ``lhs = rhs`` (sympy objects or LaTeX strings) with the thesis' equation number.

    ``tag="2.4"`` prints (2.4) at the right, as in the thesis; derived-here results use
    e.g. ``tag="§3.3"``.
    """
    from IPython.display import Math, display

    from ._lambdify import latex
    from .derive.spec import latex_names

    def tex(obj: Any) -> str:  # the formulas' printer: log1p, expm1 and atan2 as a reader writes them
        return obj if isinstance(obj, str) else latex(obj, symbol_names=latex_names())

    body = tex(lhs) if rhs is None else f"{tex(lhs)} = {tex(rhs)}"
    if tag:
        body += rf"\qquad \text{{({tag})}}"
    display(Math(body))


def _format_cell(value: object, floatfmt: str) -> str:
    """One table entry: booleans as yes/no, integers as they are, other numbers with ``floatfmt``."""
    import numbers

    import numpy as np

    if isinstance(value, (bool, np.bool_)):
        return "yes" if value else "no"
    if isinstance(value, numbers.Integral):
        return str(int(value))
    if isinstance(value, numbers.Real):
        return format(float(value), floatfmt)
    return str(value).replace("|", r"\|")  # a literal pipe would split the cell


def markdown_table(rows: Iterable[Sequence[Any]], headers: Sequence[Any], *, floatfmt: str = ".4g") -> str:
    """The rows as a GitHub-flavoured Markdown table (a header row, a rule, one line per row).

    Parameters
    ----------
    rows : iterable of sequences
        One sequence of entries per row, each as long as ``headers``.
    headers : sequence of str
        The column titles.
    floatfmt : str, optional
        ``format`` spec of the real numbers (default ``".4g"``); rounding here keeps the
        printed table, and so the committed notebook, deterministic.
    """
    headers = [str(h) for h in headers]
    if not headers:
        raise ValueError("headers must name at least one column, got none")
    lines = ["| " + " | ".join(h.replace("|", r"\|") for h in headers) + " |", "|" + "---|" * len(headers)]
    for i, row in enumerate(rows):
        row = list(row)
        if len(row) != len(headers):
            raise ValueError(f"rows[{i}] must have {len(headers)} entries (one per header), got {len(row)}")
        lines.append("| " + " | ".join(_format_cell(v, floatfmt) for v in row) + " |")
    return "\n".join(lines)


def _markdown_class() -> type:
    from IPython.display import Markdown

    class MarkdownTable(Markdown):
        """Markdown whose plain-text form is the Markdown itself (nbval compares it; a terminal shows it)."""

        def __repr__(self) -> str:
            return str(self.data)

    return MarkdownTable


def show_table(rows: Iterable[Sequence[Any]], headers: Sequence[Any], *, floatfmt: str = ".4g") -> None:
    """Display rows as a table: rendered (HTML) in JupyterLab and the book, Markdown as plain text.

    The displayed object carries ``text/markdown`` and a ``text/plain`` that is the same
    Markdown (:func:`markdown_table`), so nbval compares the rounded numbers and a console
    shows a readable table. Arguments as :func:`markdown_table`. Returns None (the table is
    displayed, not returned, so a last-line call does not show it twice).
    """
    from IPython.display import display

    display(_markdown_class()(markdown_table(rows, headers, floatfmt=floatfmt)))


__all__ += ["markdown_table", "show_table"]


def decade_above(value: object) -> float:
    """The power of ten at or above |value|, at least the one above the double epsilon (2.2e-16).

    For a notebook's printed round-off error: the error itself differs between CPUs and
    BLAS builds in its last digits, its decade (``1e-15`` for 4.4e-16) rarely does, so the
    printed line stays comparable under nbval. Returns 1e-15 for 0 and for anything below
    the epsilon; raises ValueError for NaN or inf (an error that is not a number is a bug).
    """
    import math
    import numbers

    import numpy as np

    if isinstance(value, (bool, np.bool_)) or not isinstance(value, numbers.Real):
        raise TypeError(f"value must be a real number, got {value!r}")
    value = abs(float(value))
    if not math.isfinite(value):
        raise ValueError(f"value must be finite, got {value!r}")
    return 10.0 ** math.ceil(math.log10(max(value, float(np.finfo(float).eps))))


__all__ += ["decade_above"]
