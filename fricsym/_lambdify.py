"""The one lambdify layer: sympy derivations become the committed module of numeric code.

Every :class:`~fricsym.derive.spec.FormulaSpec` published by a module of ``fricsym.derive``
(its ``FORMULAS`` tuple) is derived here, handed to sympy's ``lambdify`` (numpy printer,
common-subexpression elimination) and written, verbatim, into
``fricsym/formulas/_generated.py`` together with

* the expression's ``srepr`` (``NumericFormula.expr`` rebuilds it without deriving again),
* its equation in LaTeX, the thesis' name on the left and the derived expression on the right,
  printed by sympy (:func:`latex`: ``log1p``/``expm1`` as the reader writes them),
* the spec's metadata (arguments, domains, equation, units) and the generated docstring,
* ``SOURCE_HASH``: sha256 of the derive modules, this file and the sympy version.

A run of leading cse assignments that several formulas share (the powers of δ of the series)
is written once, as a helper function that lambdify writes too, and the formulas call it.

The module holds the numeric code; everything else goes into its JSON sidecar
``_generated.json`` (data: fifty-odd records of the same shape are not code to maintain).

``python -m fricsym generate`` rewrites the module; ``tests/test_generated.py`` fails when
the committed one is stale. Numeric use imports only the generated module, never sympy.
This module is the only place that calls ``lambdify`` and it imports sympy freely.
"""

from __future__ import annotations

import builtins
import hashlib
import importlib
import inspect
import json
import math
import os
import pkgutil
import re
import types
from collections.abc import Callable, Collection, Sequence
from pathlib import Path
from typing import Any

import numpy as np
import sympy as sp
from numpy.typing import NDArray
from sympy.codegen.cfunctions import expm1
from sympy.printing.latex import LatexPrinter
from sympy.printing.precedence import PRECEDENCE

from ._numeric import NumericFormula, rebuild_expression
from .derive.spec import Accuracy, FormulaSpec, latex_names, symbol_info

# sympy ships no types (mypy reads its names as Any); the annotations below name what is meant
#: a cse assignment: (symbol, the subexpression it stands for)
_Assignment = tuple[sp.Symbol, sp.Expr]
#: a run of cse assignments
_Block = tuple[_Assignment, ...]
#: what the generated module stores of one formula (JSON-like values of several kinds, see ``_record``)
_Record = dict[str, Any]

__all__ = [
    "specs",
    "derived_expression",
    "numeric_formula",
    "reference_formula",
    "generate_source",
    "source_hash",
    "write",
    "latex",
    "GENERATED",
    "STALE_MESSAGE",
]

PACKAGE = Path(__file__).resolve().parent
GENERATED = PACKAGE / "formulas" / "_generated.py"
KERNELS_GENERATED = PACKAGE / "core" / "_generated_jump.py"

#: what a developer is told when the committed module does not match the derive sources
STALE_MESSAGE = (
    "fricsym/formulas/_generated.py (and .json) are out of date with fricsym/derive: run "
    "`python -m fricsym generate` (re-derives everything, under a minute) and commit both files"
)

_SPECS: dict[str, FormulaSpec] | None = None
_EXPRESSIONS: dict[str, sp.Basic] = {}


def specs() -> dict[str, FormulaSpec]:
    """Every published FormulaSpec, keyed by name, in module then publication order (derives nothing)."""
    global _SPECS
    if _SPECS is None:
        import fricsym.derive as derive

        found: dict[str, FormulaSpec] = {}
        for info in sorted(pkgutil.iter_modules(derive.__path__), key=lambda m: m.name):
            if not info.name.startswith(("ch", "beyond")):
                continue
            module = importlib.import_module(f"fricsym.derive.{info.name}")
            for spec in getattr(module, "FORMULAS", ()):
                if spec.name in found:
                    raise RuntimeError(f"formula name {spec.name!r} published twice")
                found[spec.name] = spec
        _SPECS = found
    return _SPECS


def derived_expression(spec: FormulaSpec) -> sp.Basic:
    """The derived sympy expression of ``spec`` (derived once per process)."""
    if spec.name not in _EXPRESSIONS:
        expr = spec.build()
        free = expr.free_symbols - set(spec.symbols())
        if free:
            raise RuntimeError(f"{spec.name}: derived expression has unbound symbols {sorted(map(str, free))}")
        _EXPRESSIONS[spec.name] = expr
    return _EXPRESSIONS[spec.name]


def source_hash() -> str:
    """sha256 of the derive modules, this generator and the sympy version (line endings normalised)."""
    digest = hashlib.sha256(f"sympy {sp.__version__}\n".encode())
    for path in sorted((PACKAGE / "derive").glob("*.py")) + [Path(__file__).resolve()]:
        digest.update(f"{path.relative_to(PACKAGE).as_posix()}\n".encode())
        digest.update(path.read_bytes().replace(b"\r\n", b"\n"))
    return digest.hexdigest()


# -- LaTeX ---------------------------------------------------------------------------
class _LatexPrinter(LatexPrinter):
    """sympy's LaTeX printer, with the accurate functions written as a reader writes them.

    The derivations use ``log1p`` and ``expm1`` for their numerics; sympy would print them as
    operator names ("log 1p"). Here log1p(x) is ``\\log(1 + x)`` and expm1(x) is ``e^{x} - 1``,
    bracketed wherever the sum needs it; atan2(y, x) is ``\\operatorname{atan2}(y, x)``, not sympy's
    subscripted "atan_2".
    """

    def _print_atan2(self, expr: sp.atan2, exp: str | None = None) -> str:
        tex = rf"\operatorname{{atan2}}{{\left({self._print(expr.args[0])}, {self._print(expr.args[1])} \right)}}"
        return tex if exp is None else rf"{tex}^{{{exp}}}"

    def _print_log1p(self, expr: sp.Function, exp: str | None = None) -> str:
        inner = self._print_Add(sp.Add(sp.S.One, *sp.Add.make_args(expr.args[0]), evaluate=False), order="none")
        tex = rf"\log{{\left({inner} \right)}}"
        return tex if exp is None else rf"{tex}^{{{exp}}}"

    def _print_expm1(self, expr: sp.Function, exp: str | None = None) -> str:
        tex = f"e^{{{self._print(expr.args[0])}}} - 1"
        return tex if exp is None else rf"\left({tex}\right)^{{{exp}}}"

    def _needs_mul_brackets(self, expr: sp.Basic, first: bool = False, last: bool = False) -> bool:
        return isinstance(expr, expm1) or super()._needs_mul_brackets(expr, first=first, last=last)

    def _needs_add_brackets(self, expr: sp.Basic) -> bool:
        return isinstance(expr, expm1) or super()._needs_add_brackets(expr)

    def parenthesize(self, item: sp.Basic, level: int, is_neg: bool = False, strict: bool = False) -> str:
        if isinstance(item, expm1) and level >= PRECEDENCE["Add"]:
            return rf"\left({self._print(item)}\right)"
        return super().parenthesize(item, level, is_neg=is_neg, strict=strict)


def latex(expr: sp.Basic, **settings: object) -> str:
    """``expr`` in LaTeX as the formulas print it (sympy's printer; log1p, expm1 written out)."""
    return _LatexPrinter(settings).doprint(expr)


# -- one formula ----------------------------------------------------------------------
def _numpy_names(function: types.FunctionType, helpers: Collection[str] = ()) -> list[str]:
    """Global names the lambdified code uses, each checked to be numpy's (or a builtin, or a
    shared helper of the generated module named in ``helpers``)."""
    codes, names = [function.__code__], set[str]()
    while codes:
        code = codes.pop()
        names |= set(code.co_names)
        codes += [c for c in code.co_consts if inspect.iscode(c)]
    used = []
    for name in sorted(names):
        if name in function.__globals__ and getattr(np, name, None) is function.__globals__[name]:
            used.append(name)
        elif name not in function.__globals__ and (hasattr(builtins, name) or name in helpers):
            continue
        else:  # e.g. lambdify's I = 1j: extend the generated module's imports before allowing it
            raise RuntimeError(f"lambdified code uses {name!r}, which is neither numpy's nor a builtin")
    return used


def _sympy_names(expr: sp.Basic, text: str) -> dict[str, str]:
    """Classes in ``expr`` that ``from sympy import *`` does not provide, by module (e.g. log1p)."""
    nodes = [expr] if not isinstance(expr, sp.MatrixBase) else list(expr)
    found: dict[str, str] = {}
    for node in (n for top in nodes for n in sp.preorder_traversal(top)):
        cls = type(node)
        name = cls.__name__
        if getattr(sp, name, None) is not cls and re.search(rf"\b{re.escape(name)}\(", text):
            found[name] = cls.__module__
    return dict(sorted(found.items()))


def _doc(spec: FormulaSpec) -> str:
    lines = [f"{spec.description}", "", f"{spec.equation}.", "", "Parameters", "----------"]
    for a in spec.args:
        try:
            info = symbol_info(a)
            meaning, unit = info.description, info.unit
        except KeyError:
            meaning, unit = a, "?"
        lines += [f"{a} : float or array_like", f"    {meaning} [{unit}]; {spec.domain(a).describe(a)}."]
    lines += [
        "",
        "Returns",
        "-------",
        f"{spec.result} : float or ndarray",
        "    Broadcast to the common shape of the arguments (matrices: shape (..., rows, cols)).",
        "",
        "Raises",
        "------",
        "ValueError",
        "    If an argument is non-finite or outside its validity range.",
        "",
        "Notes",
        "-----",
        f"Generated from the sympy derivation ``{spec.build.__module__}.{spec.build.__name__}``;",
        "``.expr`` is the expression, ``.latex()`` prints the equation (``.lhs`` its left-hand side).",
    ]
    return "\n".join(lines)


def _same_value(a: sp.Basic, b: sp.Basic) -> bool:
    """Mathematically equal: srepr re-evaluates, so a factored product may come back distributed."""
    pairs = zip(a, b, strict=False) if isinstance(a, sp.MatrixBase) and isinstance(b, sp.MatrixBase) else [(a, b)]
    return all(sp.simplify(x - y) == 0 for x, y in pairs)


def _elements(expr: sp.Basic) -> tuple[tuple[int, ...] | None, list[sp.Expr]]:
    """The result shape and the list of expressions lambdify evaluates."""
    if isinstance(expr, sp.MatrixBase):
        # a column vector is returned as shape (..., rows), a matrix as (..., rows, cols)
        return ((expr.rows,) if expr.cols == 1 else tuple(expr.shape)), list(expr)
    return None, [expr]


def _cse(elements: list[sp.Expr]) -> tuple[list[_Assignment], list[sp.Expr]]:
    """The common subexpressions lambdify's ``cse=True`` takes out: (assignments, reduced)."""
    return sp.cse(elements, list=False)


def _record(spec: FormulaSpec, cse: bool, shared: tuple[str, Sequence[sp.Symbol], _Block] | None = None) -> _Record:
    """Everything the generated module stores about ``spec``: lambdify's source and the metadata.

    ``shared`` = (helper name, its arguments, assignments): the leading cse assignments that the
    helper of the generated module computes (see :func:`_shared_blocks`); the code calls it instead.
    """
    expr = derived_expression(spec)
    shape, elements = _elements(expr)
    # lambdify's cse: True (its own), or a function (elements -> (assignments, reduced))
    take_out: bool | Callable[[list[sp.Expr]], tuple[list[_Assignment], list[sp.Expr]]] = cse
    if shared:
        helper, arguments, block = shared

        def shared_first(elements: list[sp.Expr]) -> tuple[list[_Assignment], list[sp.Expr]]:
            assignments, reduced = _cse(elements)
            assert tuple(assignments[: len(block)]) == block
            call = (sp.Tuple(*(symbol for symbol, _ in block)), sp.Function(helper)(*arguments))
            return [call, *assignments[len(block) :]], reduced

        take_out = shared_first

    function = sp.lambdify(spec.symbols(), elements, modules="numpy", cse=take_out)
    source = inspect.getsource(function)
    srepr = sp.srepr(expr)
    sympy_names = _sympy_names(expr, srepr)
    rebuilt = rebuild_expression(srepr, sympy_names)
    if rebuilt != expr and not _same_value(rebuilt, expr):
        raise RuntimeError(f"{spec.name}: srepr does not rebuild the derived expression")
    symbols = latex_names()
    lhs = spec.latex_name or sp.latex(sp.Symbol(spec.name))
    return {
        "name": spec.name,
        "source": source,
        "numpy_names": _numpy_names(function, [shared[0]] if shared else ()),
        "args": tuple(spec.args),
        "domains": {
            a: (spec.domain(a).kind, spec.domain(a).low, spec.domain(a).high, spec.domain(a).describe(a))
            for a in spec.args
        },
        "shape": shape,
        "complex_valued": spec.complex_valued,
        "equation": spec.equation,
        "description": spec.description,
        "result": spec.result,
        "doc": _doc(spec),
        "latex_lhs": f"{lhs}({', '.join(symbols[s] for s in spec.symbols())})",
        "latex_rhs": latex(expr, symbol_names=symbols),
        "srepr": srepr,
        "sympy_names": sympy_names,
        "public": spec.public,
        "accuracy": None if spec.accuracy is None else _accuracy_record(spec.accuracy),
    }


def _accuracy_record(accuracy: Accuracy) -> dict:
    """An Accuracy as JSON data (``NumericFormula`` rebuilds it)."""
    return {
        "reference": accuracy.reference,
        "bounds": [
            [b.argument, b.low, b.high, b.error_min, b.error_max, [list(a) for a in b.at]] for b in accuracy.bounds
        ],
        "checks": list(accuracy.checks),
        "note": accuracy.note,
    }


_KEYWORDS = (
    "args",
    "domains",
    "shape",
    "complex_valued",
    "equation",
    "description",
    "result",
    "doc",
    "latex_lhs",
    "latex_rhs",
    "srepr",
    "sympy_names",
    "public",
    "accuracy",
)


def numeric_formula(spec: FormulaSpec, *, cse: bool = True) -> NumericFormula:
    """A NumericFormula lambdified now, in memory (the generated module does the same operations;
    there, leading cse assignments several formulas share are a helper function).

    For tests and for developers trying a new derivation before ``python -m fricsym generate``;
    ``cse=False`` exists so the tests can check that both give the same numbers.
    """
    record = _record(spec, cse)
    namespace = {name: getattr(np, name) for name in record["numpy_names"]}
    exec(record["source"], namespace)  # noqa: S102 - the code lambdify just wrote
    return NumericFormula(spec.name, namespace["_lambdifygenerated"], **{k: record[k] for k in _KEYWORDS})


def reference_formula(spec: FormulaSpec, dps: int = 50) -> Callable[..., NDArray[np.inexact[Any]]]:
    """The derived expression of ``spec`` evaluated by mpmath at ``dps`` significant digits.

    The precision reference of the tests: the same expression the generated code evaluates,
    each argument taken exactly (the binary value of the float), lambdified with mpmath's
    functions (``expm1``, ``log1p`` included). Returns ``evaluate(*values) -> ndarray`` of
    the result's shape (complex where the spec is complex-valued), rounded to double.
    """
    import mpmath

    expr = derived_expression(spec)
    elements = list(expr) if isinstance(expr, sp.MatrixBase) else [expr]
    shape = () if not isinstance(expr, sp.MatrixBase) else ((expr.rows,) if expr.cols == 1 else tuple(expr.shape))
    function = sp.lambdify(spec.symbols(), elements, modules=[{"expm1": mpmath.expm1, "log1p": mpmath.log1p}, "mpmath"])

    def evaluate(*values: float) -> NDArray[np.inexact[Any]]:
        with mpmath.workdps(dps):
            out = [mpmath.mpmathify(e) for e in function(*(mpmath.mpf(float(v)) for v in values))]
            parts = (
                [complex(e) for e in out]
                if spec.complex_valued  # a real formula off its domain: NaN
                else [float(mpmath.re(e)) if mpmath.im(e) == 0 else math.nan for e in out]
            )
        return np.array(parts).reshape(shape)

    return evaluate


# -- the module ---------------------------------------------------------------------------
_HEADER = '''"""Generated by ``python -m fricsym generate`` from ``fricsym.derive`` -- do not edit.

Every function below was written by sympy's ``lambdify`` (numpy printer, cse) from a derived
expression; ``_generated.json`` beside this file holds, per formula, that expression's
``srepr``, its LaTeX, the spec's metadata and the docstring. ``fricsym/_lambdify.py`` is the
generator. ``SOURCE_HASH`` is the sha256 of the derive modules, the generator and the sympy
version: ``tests/test_generated.py`` fails when the committed files no longer match them.
"""
# fmt: off
# ruff: noqa
'''


def _python_name(record: _Record) -> str:
    return record["name"] if record["public"] else f"_{record['name']}"


#: a run of at least this many leading cse assignments that formulas share is computed once
SHARED_CSE_MIN = 4


def _shared_blocks(leading: dict[str, _Block]) -> dict[str, _Block]:
    """Formula name -> the longest run of leading cse assignments it shares with another formula.

    ``leading`` maps each formula to its cse assignments ((symbol, expression) pairs); runs
    shorter than ``SHARED_CSE_MIN`` are not shared.
    """
    blocks = {}
    for name, own in leading.items():
        best: _Block = ()
        for other, theirs in leading.items():
            n = 0
            while other != name and n < min(len(own), len(theirs)) and own[n] == theirs[n]:
                n += 1
            best = own[:n] if n > len(best) else best
        if len(best) >= SHARED_CSE_MIN:
            blocks[name] = best
    return blocks


def _helper_source(helper: str, arguments: Sequence[sp.Symbol], block: _Block) -> tuple[str, list[str]]:
    """lambdify's code of the helper that computes ``block`` (returns its symbols) and its numpy names."""
    function = sp.lambdify(
        arguments, [symbol for symbol, _ in block], modules="numpy", cse=lambda elements: (list(block), elements)
    )
    return inspect.getsource(function).replace("def _lambdifygenerated(", f"def {helper}(", 1), _numpy_names(function)


def generate_source(cse: bool = True) -> tuple[str, str]:
    """The texts of ``fricsym/formulas/_generated.py`` and ``_generated.json`` (derives every formula).

    With ``cse``, a run of leading cse assignments that several formulas share (e.g. the powers
    of delta in the series) is written once, as a helper function lambdify writes too.
    """
    blocks: dict[str, _Block] = {}
    if cse:
        blocks = _shared_blocks(
            {spec.name: tuple(_cse(_elements(derived_expression(spec))[1])[0]) for spec in specs().values()}
        )
    helpers: dict[_Block, tuple[str, list[sp.Symbol]]] = {}  # block -> (helper name, its arguments), first use first
    for block in blocks.values():
        if block not in helpers:
            free = set().union(*(e.free_symbols for _, e in block)) - {symbol for symbol, _ in block}
            helpers[block] = (f"_shared_cse_{len(helpers) + 1}", sorted(free, key=str))
    records = [
        _record(spec, cse, (*helpers[blocks[spec.name]], blocks[spec.name]) if spec.name in blocks else None)
        for spec in specs().values()
    ]
    helper_sources = [_helper_source(name, arguments, block) for block, (name, arguments) in helpers.items()]
    used = sorted({n for r in records for n in r["numpy_names"]} | {n for _, names in helper_sources for n in names})
    public = [r["name"] for r in records if r["public"]]
    clash = (set(used) | {"FormulaTable", "FORMULAS", "SOURCE_HASH", "SYMPY_VERSION"}) & set(public)
    if clash:
        raise RuntimeError(f"formula names {sorted(clash)} clash with names the generated module uses")
    digest = source_hash()
    out = [_HEADER, f"SOURCE_HASH = {digest!r}", f"SYMPY_VERSION = {sp.__version__!r}", ""]
    out += [
        f"from numpy import {', '.join(used)}" if used else "",
        "",
        "from .._numeric import FormulaTable",
        "",
        f"__all__ = {public!r}",
        "",
        "_table = FormulaTable(__file__, SOURCE_HASH)",
        "",
    ]
    for source, _ in helper_sources:  # subexpressions several formulas share, computed once
        out += ["", source.rstrip(), ""]
    for r in records:
        # each function becomes the NumericFormula of the same name (internal ones start with _)
        body = r["source"].replace("def _lambdifygenerated(", f"def {_python_name(r)}(", 1).rstrip()
        out += ["", "@_table.formula", body, ""]
    out += ["", "FORMULAS = _table.formulas", ""]
    data = {"source_hash": digest, "formulas": {r["name"]: {k: r[k] for k in _KEYWORDS} for r in records}}
    return "\n".join(out), json.dumps(data, indent=1, ensure_ascii=False) + "\n"


def write(path: Path = GENERATED) -> bool:
    """Regenerate ``path`` and its ``.json`` sidecar; True if either changed.

    Derivations can depend on the iteration order of sets, so the code is generated under
    ``PYTHONHASHSEED=0`` (in a subprocess when this process runs with another seed).
    """
    path = Path(path)
    if os.environ.get("PYTHONHASHSEED") != "0":
        import subprocess
        import sys

        env = {**os.environ, "PYTHONHASHSEED": "0"}
        code = f"import sys; from fricsym._lambdify import write; sys.exit(3 if write({str(path)!r}) else 0)"
        done = subprocess.run([sys.executable, "-c", code], env=env, cwd=PACKAGE.parent)
        if done.returncode not in (0, 3):
            raise RuntimeError("generating the formulas failed (see the traceback above)")
        return done.returncode == 3
    changed = False
    outputs = list(zip((path, path.with_suffix(".json")), generate_source(), strict=False))
    if path == GENERATED:  # the engines' scalar kernels are generated beside the formulas
        outputs.append((KERNELS_GENERATED, kernel_source()))
    for target, text in outputs:
        old = target.read_text(encoding="utf-8") if target.exists() else None
        if text != old:
            target.write_text(text, encoding="utf-8", newline="\n")
            changed = True
    return changed


# -- scalar engine kernels ---------------------------------------------------------------
def scalar_kernel_source(
    kernels: dict[str, tuple[tuple[sp.Symbol, ...], Callable[[], sp.Basic | tuple[sp.Basic, ...]]]],
    *,
    source_module: str,
) -> str:
    """Python source of scalar kernels (``math`` module) lambdified from sympy, for the engines.

    ``kernels`` maps a function name to ``(arguments, build)``; ``build()`` returns the
    expression or a tuple of expressions. The code is sympy's lambdify output with cse,
    renamed; it uses only float arithmetic and ``math`` functions, so numba compiles it
    unchanged. The simulator core imports the written module and never sympy.
    """
    parts = [
        f'"""Generated by ``python -m fricsym generate`` from ``{source_module}``: do not edit.',
        "",
        "Scalar kernels lambdified (sympy, modules='math', cse=True) for the simulator core;",
        'plain float arithmetic, compiled unchanged by numba where it is installed."""',
        "from math import atan2, ceil, cos, pi, sin, sqrt  # noqa: F401",
        "",
    ]
    for name, (arguments, build) in kernels.items():
        expressions = build()
        function = sp.lambdify(arguments, expressions, modules="math", cse=True)
        source = inspect.getsource(function).replace("def _lambdifygenerated(", f"def {name}(", 1)
        parts += ["", source.rstrip(), ""]
    return "\n".join(parts).rstrip() + "\n"


def kernel_source() -> str:
    """The source of ``fricsym/core/_generated_jump.py`` (the half-cycle jump kernels)."""
    from .derive import beyond_jump

    return scalar_kernel_source(beyond_jump.KERNELS, source_module="fricsym.derive.beyond_jump")
