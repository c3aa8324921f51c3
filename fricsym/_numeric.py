"""The numeric side of a generated formula: validation, broadcasting, documentation. No sympy.

A :class:`NumericFormula` wraps one function that sympy's ``lambdify`` wrote (with
common-subexpression elimination) and that ``python -m fricsym generate`` stored in
:mod:`fricsym.formulas._generated`, together with the metadata of its
:class:`~fricsym.derive.spec.FormulaSpec` (in ``_generated.json``, read by :class:`FormulaTable`).
Calling it

* takes the arguments by position or keyword and validates them against the spec's domains
  (``ValueError`` naming the argument and its valid range);
* broadcasts the output to the common shape of the inputs, also when the expression is a
  constant (lambdify returns a bare scalar then);
* gives matrix results the shape ``(..., rows, cols)`` and column vectors ``(..., rows)``.

The symbolic side costs nothing until asked for: :meth:`NumericFormula.latex` returns LaTeX
strings written at generation time, and :attr:`NumericFormula.expr` imports sympy and
rebuilds the derived expression from its stored ``srepr`` (milliseconds, no derivation).
"""
from __future__ import annotations

import importlib
import inspect
import json
from pathlib import Path

import numpy as np

from . import _validation as V

__all__ = ["NumericFormula", "FormulaTable"]

_CHECKS = {
    "positive": V.check_positive,
    "nonnegative": V.check_nonnegative,
    "finite": V.check_finite,
}


def _rebuild(srepr: str, sympy_names: dict[str, str]):
    """The sympy object whose ``srepr`` is ``srepr`` (``eval`` of committed, generated text)."""
    import sympy

    namespace = {name: getattr(sympy, name) for name in sympy.__all__}
    for name, module in sympy_names.items():  # classes outside sympy's top level (e.g. log1p)
        namespace[name] = getattr(importlib.import_module(module), name)
    return eval(srepr, namespace)  # noqa: S307 - our own generated srepr, not user input


class NumericFormula:
    """A derived formula as a fast vectorised numpy function (see the module docstring).

    Instances are created by the generated module (or, for tests, by
    :func:`fricsym._lambdify.numeric_formula`); ``fricsym.formulas.formula(name)`` returns them.

    Attributes
    ----------
    args : tuple of str
        Argument names in call order (thesis symbols, see ``fricsym.derive.spec``).
    equation : str
        Where the thesis states the result, e.g. ``"Thesis Eq. (2.35)"``.
    description, result : str
        What the value is; its symbol and unit.
    """

    def __init__(self, name, function, *, args, domains, shape=None, complex_valued=False, equation="",
                 description="", result="", doc="", latex_short="", latex_expanded="", srepr="",
                 sympy_names=None, public=True):
        self.__name__ = self.__qualname__ = self.name = name
        self.__module__ = "fricsym.formulas"
        self._function = function
        self.args = tuple(args)
        self._domains = domains  # arg -> (kind, low, high, "0 < p < 16")
        self._shape = None if shape is None else tuple(shape)
        self.complex_valued = complex_valued
        self.equation, self.description, self.result = equation, description, result
        self.public = public
        self.__doc__ = doc
        self._latex = (latex_short, latex_expanded)
        self._srepr, self._sympy_names = srepr, dict(sympy_names or {})
        self._expr = None
        self.__signature__ = inspect.Signature(
            [inspect.Parameter(a, inspect.Parameter.POSITIONAL_OR_KEYWORD) for a in self.args])

    # -- symbolic side (sympy only on demand) ---------------------------------------
    @property
    def expr(self):
        """The derived sympy expression (or Matrix) behind the numbers (imports sympy)."""
        if self._expr is None:
            self._expr = _rebuild(self._srepr, self._sympy_names)
        return self._expr

    @property
    def spec(self):
        """The :class:`~fricsym.derive.spec.FormulaSpec` this formula was generated from (imports sympy)."""
        from ._lambdify import specs

        return specs()[self.name]

    def latex(self, expanded: bool = False) -> str:
        """The formula in LaTeX with the thesis' letters.

        ``expanded=False`` gives the short form the thesis prints, e.g.
        ``x_{0,\\mathrm{crit}}(p, \\psi)``; ``expanded=True`` adds ``= `` and the derived
        expression in full. Both strings were written by sympy at generation time.
        """
        short, full = self._latex
        return f"{short} = {full}" if expanded else short

    def _repr_latex_(self) -> str:
        return f"$\\displaystyle {self.latex(expanded=True)}$"

    def __repr__(self) -> str:
        return f"<formula {self.name}({', '.join(self.args)}): {self.equation}>"

    def __reduce__(self):
        from .formulas import formula

        return formula, (self.name,)

    # -- numeric side ------------------------------------------------------------------
    def _check(self, name, value):
        kind, low, high, _ = self._domains[name]
        if kind == "open":
            return V.check_open_interval(name, value, low, high)
        if kind == "closed":
            return V.check_closed_interval(name, value, low, high)
        return _CHECKS[kind](name, value)

    def _validity(self) -> str:
        return "; ".join(self._domains[a][3] for a in self.args)

    def _layout(self, raw, shape, dtype):
        out = np.stack([np.broadcast_to(np.asarray(r, dtype=dtype), shape) for r in raw], axis=-1)
        if self._shape is None:
            return out[..., 0]
        return out.reshape(shape + self._shape)

    def unchecked(self, *arrays):
        """Evaluate on float arrays of one shape, positionally, without validation.

        For composites that have validated their inputs once and evaluate the formula in
        an inner loop (the phase-resolved peak map): no domain checks, no broadcasting,
        no finiteness check — the caller owns all of that. Returns the same layout as a
        call: shape (n,) or (n, rows[, cols]).
        """
        return self._layout(self._function(*arrays), np.shape(arrays[0]), float)

    def __call__(self, *args, **kwargs):
        try:
            bound = self.__signature__.bind(*args, **kwargs)
        except TypeError as exc:
            raise TypeError(f"{self.name}({', '.join(self.args)}): {exc}") from None
        values = [self._check(name, bound.arguments[name]) for name in self.args]
        dtype = complex if self.complex_valued else float
        arrays = [np.asarray(v, dtype=dtype) for v in values]
        shape = np.broadcast_shapes(*(a.shape for a in arrays))
        try:
            with np.errstate(divide="raise", invalid="raise", over="raise"):
                raw = self._function(*arrays)
        except FloatingPointError as exc:
            raise ValueError(f"{self.name}: cannot be evaluated for the given arguments ({exc}); "
                             f"valid: {self._validity()}") from None
        out = self._layout(raw, shape, dtype)
        if not np.all(np.isfinite(out)):
            raise ValueError(f"{self.name}: result not finite for the given arguments "
                             f"(valid: {self._validity()})")
        return out[()] if out.ndim == 0 else out


class FormulaTable:
    """The formulas of a generated module: ``@table.formula`` turns lambdify's function into one.

    The metadata of each formula (everything but its code) is read from the JSON file beside
    the module, which must come from the same generation (``source_hash``).
    """

    def __init__(self, module_file: str, source_hash: str):
        path = Path(module_file).with_suffix(".json")
        data = json.loads(path.read_text(encoding="utf-8"))
        if data["source_hash"] != source_hash:
            raise ImportError(f"{path.name} and {Path(module_file).name} come from different generations: "
                              "run `python -m fricsym generate`")
        self._records = data["formulas"]
        self.formulas: dict[str, NumericFormula] = {}

    def formula(self, function) -> NumericFormula:
        """The NumericFormula named like ``function`` (a leading underscore marks an internal one)."""
        name = function.__name__.removeprefix("_")
        made = NumericFormula(name, function, **self._records[name])
        self.formulas[name] = made
        return made
