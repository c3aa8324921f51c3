"""The numeric side of a formula: validation, broadcasting, its equation. No sympy.

A :class:`NumericFormula` wraps one function that sympy's ``lambdify`` wrote (with
common-subexpression elimination) and that ``python -m fricsym generate`` stored in
:mod:`fricsym.formulas._generated`, together with the metadata of its
:class:`~fricsym.derive.spec.FormulaSpec` (in ``_generated.json``, read by :class:`FormulaTable`).
Calling it

* takes the arguments by position or keyword and validates them against the spec's domains
  (``ValueError`` naming the argument and its valid range, ``TypeError`` for what is not a
  real number);
* broadcasts the output to the common shape of the inputs, also when the expression is a
  constant (lambdify returns a bare scalar then);
* gives matrix results the shape ``(..., rows, cols)`` and column vectors ``(..., rows)``.

A :class:`Formula` is a hand-written numeric function of the formula layer (a ``method=``
dispatcher, a closed form with its series for small δ, an eigenvalue picked numerically, an
iterative recursion) together with its equation: a generated formula whose derived
expression it evaluates, or, where there is no closed form, a :class:`Relation` that states
the defining relation and says so. A dispatcher's branches are in ``.methods``.

The symbolic side costs nothing until asked for: ``.latex()`` returns the equation
``lhs = rhs`` from LaTeX strings that sympy wrote at generation time, and ``.expr`` imports
sympy and rebuilds the derived expression from its stored ``srepr`` (milliseconds, no
derivation). ``.accuracy`` is the formula's measured :class:`~fricsym._accuracy.Accuracy` (a
dispatcher: its default method's). This module imports nothing of fricsym but ``_validation``
and ``_accuracy``.
"""

from __future__ import annotations

import functools
import importlib
import inspect
import json
from collections.abc import Callable, Sequence
from pathlib import Path
from types import MappingProxyType
from typing import Any

import numpy as np

from . import _validation as V
from ._accuracy import Accuracy, Bound

__all__ = [
    "NumericFormula",
    "FormulaTable",
    "Formula",
    "Relation",
    "formula_function",
    "accuracy_from_record",
    "Accuracy",
    "Bound",
]

_CHECKS = {
    "positive": V.check_positive,
    "nonnegative": V.check_nonnegative,
    "finite": V.check_finite,
}


def rebuild_expression(srepr: str, sympy_names: dict[str, str]) -> Any:
    """The sympy object whose ``srepr`` is ``srepr`` (``eval`` of committed, generated text)."""
    import sympy

    namespace = {name: getattr(sympy, name) for name in sympy.__all__}
    for name, module in sympy_names.items():  # classes outside sympy's top level (e.g. log1p)
        namespace[name] = getattr(importlib.import_module(module), name)
    return eval(srepr, namespace)  # noqa: S307 - our own generated srepr, not user input


def _from_table(module: str, name: str) -> NumericFormula:
    """The formula ``name`` of the generated module ``module`` (how a NumericFormula is unpickled)."""
    return importlib.import_module(module).FORMULAS[name]


def _attribute(module: str, name: str) -> Any:
    """``module.name``: how formulas are unpickled (by name, so a worker gets the same object)."""
    return getattr(importlib.import_module(module), name)


def accuracy_from_record(record: dict | None) -> Accuracy | None:
    """The Accuracy that the generator stored as JSON data (None: the spec states none)."""
    if record is None:
        return None
    bounds = tuple(
        Bound(argument, low, high, error_min, error_max, tuple((k, v) for k, v in at))
        for argument, low, high, error_min, error_max, at in record["bounds"]
    )
    return Accuracy(record["reference"], bounds, tuple(record["checks"]), record["note"])


class _Equation:
    """What every formula shows: ``latex()`` is the equation, ``_repr_latex_`` typesets it in Jupyter."""

    def latex(self) -> str:  # pragma: no cover - every subclass defines it
        raise NotImplementedError

    def _repr_latex_(self) -> str:
        return f"$\\displaystyle {self.latex()}$"


class Relation(_Equation):
    """The defining relation of a formula that has no closed form (``lhs = rhs`` in LaTeX).

    ``note`` says how it is evaluated instead (e.g. "no closed form: an iteration over the
    reversals"); ``latex()`` appends it, so the reader is told. ``expr`` is None: there is no
    derived sympy expression to rebuild.
    """

    expr = None

    def __init__(self, lhs: str, rhs: str, note: str, *, accuracy: Accuracy | None = None):
        if any(c in note for c in "_^\\{}$#%&"):  # set as \text{...}: plain words only
            raise ValueError(f"the note of a Relation must be plain text, got {note!r}")
        self.lhs, self.rhs, self.note = lhs, rhs, note
        #: how close its evaluation is to the relation, as measured (None: not stated)
        self.accuracy = accuracy

    def latex(self) -> str:
        return f"{self.lhs} = {self.rhs} \\quad \\text{{({self.note})}}"

    def __repr__(self) -> str:
        return f"<relation {self.lhs} = {self.rhs} ({self.note})>"


class NumericFormula(_Equation):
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
    lhs : str
        The left-hand side in LaTeX with the thesis' letters, e.g. ``x_{0,\\mathrm{crit}}(p, \\psi)``.
    accuracy : Accuracy or None
        How close the value is to what it describes, as measured (the spec's ``accuracy``).
    """

    def __init__(
        self,
        name: str,
        function: Callable[..., Any],
        *,
        args: Sequence[str],
        domains: dict[str, Sequence[Any]],
        shape: Sequence[int] | None = None,
        complex_valued: bool = False,
        equation: str = "",
        description: str = "",
        result: str = "",
        doc: str = "",
        latex_lhs: str = "",
        latex_rhs: str = "",
        srepr: str = "",
        sympy_names: dict[str, str] | None = None,
        public: bool = True,
        accuracy: dict | None = None,
        home: str | None = None,
    ) -> None:
        self.__name__ = self.__qualname__ = self.name = name
        self.__module__ = "fricsym.formulas"
        self._function = function
        self.args = tuple(args)
        self._domains = domains  # arg -> (kind, low, high, "0 < p < 16")
        self._shape = None if shape is None else tuple(shape)
        self.complex_valued = complex_valued
        self.equation, self.description, self.result = equation, description, result
        self.public = public
        self.accuracy = accuracy_from_record(accuracy)
        self.__doc__ = doc
        self.lhs, self._rhs = latex_lhs, latex_rhs
        self._home = home  # the module whose FORMULAS holds it (pickling by name)
        self._srepr, self._sympy_names = srepr, dict(sympy_names or {})
        self._expr = None
        self.__signature__ = inspect.Signature(
            [inspect.Parameter(a, inspect.Parameter.POSITIONAL_OR_KEYWORD) for a in self.args]
        )

    # -- symbolic side (sympy only on demand) ---------------------------------------
    @property
    def expr(self) -> Any:
        """The derived sympy expression (or Matrix) behind the numbers (imports sympy)."""
        if self._expr is None:
            self._expr = rebuild_expression(self._srepr, self._sympy_names)
        return self._expr

    def latex(self) -> str:
        """The equation ``lhs = rhs`` in LaTeX with the thesis' letters.

        The left-hand side is the name the thesis prints (:attr:`lhs`), the right-hand side the
        derived expression in full; sympy wrote both at generation time (no sympy here).
        """
        return f"{self.lhs} = {self._rhs}"

    def __repr__(self) -> str:
        return f"<formula {self.name}({', '.join(self.args)}): {self.equation}>"

    def __reduce__(self) -> tuple[Callable[..., Any], tuple[str, str]]:
        if self._home is None:
            raise TypeError(
                f"formula {self.name!r} was made in memory, not by a generated module: it cannot be pickled by name"
            )
        return _from_table, (self._home, self.name)

    # -- numeric side ------------------------------------------------------------------
    def _check(self, name: str, value: Any) -> Any:
        kind, low, high, _ = self._domains[name]
        if kind == "open":
            return V.check_open_interval(name, value, low, high)
        if kind == "closed":
            return V.check_closed_interval(name, value, low, high)
        return _CHECKS[kind](name, value)

    def _validity(self) -> str:
        return "; ".join(self._domains[a][3] for a in self.args)

    def _layout(self, raw: Sequence[Any], shape: tuple[int, ...], dtype: type) -> np.ndarray:
        # filled in place (assignment broadcasts): a broadcast view per element cost 7 us each in
        # the phase-resolved inner loops
        out: np.ndarray = np.empty(shape + (len(raw),), dtype=dtype)
        for i, r in enumerate(raw):
            out[..., i] = r
        if self._shape is None:
            return out[..., 0]
        return out.reshape(shape + self._shape)

    def unchecked(self, *arrays: np.ndarray) -> np.ndarray:
        """Evaluate on float arrays of one shape, positionally, without validation.

        For composites that have validated their inputs once and evaluate the formula in
        an inner loop (the phase-resolved peak map): no domain checks, no broadcasting,
        no finiteness check — the caller owns all of that. Returns the same layout as a
        call: shape (n,) or (n, rows[, cols]).
        """
        return self._layout(self._function(*arrays), np.shape(arrays[0]), float)

    def __call__(self, *args: Any, **kwargs: Any) -> Any:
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
            raise ValueError(
                f"{self.name}: cannot be evaluated for the given arguments ({exc}); valid: {self._validity()}"
            ) from None
        out = self._layout(raw, shape, dtype)
        if not np.all(np.isfinite(out)):
            raise ValueError(f"{self.name}: result not finite for the given arguments (valid: {self._validity()})")
        return V.as_result(out)


class FormulaTable:
    """The formulas of a generated module: ``@table.formula`` turns lambdify's function into one.

    The metadata of each formula (everything but its code) is read from the JSON file beside
    the module, which must come from the same generation (``source_hash``).
    """

    def __init__(self, module_file: str, source_hash: str):
        path = Path(module_file).with_suffix(".json")
        data = json.loads(path.read_text(encoding="utf-8"))
        if data["source_hash"] != source_hash:
            raise ImportError(
                f"{path.name} and {Path(module_file).name} come from different generations: "
                "run `python -m fricsym generate`"
            )
        self._records = data["formulas"]
        self.formulas: dict[str, NumericFormula] = {}

    def formula(self, function: Callable[..., Any]) -> NumericFormula:
        """The NumericFormula named like ``function`` (a leading underscore marks an internal one)."""
        name = function.__name__.removeprefix("_")
        made = NumericFormula(name, function, **self._records[name], home=function.__module__)
        self.formulas[name] = made
        return made


class Formula(_Equation):
    """A hand-written numeric function of the formula layer, with its equation.

    Calls go to the wrapped function unchanged (its signature, docstring and validation).
    ``equation`` is the generated :class:`NumericFormula` whose derived expression the function
    evaluates (a closed form: ``.expr`` and ``.latex()`` come from it), or a :class:`Relation`
    where there is no closed form. A ``method=`` dispatcher passes ``methods`` instead: method
    name -> its NumericFormula or Relation; ``.latex()`` and ``.expr`` are the default method's,
    ``.latex(method=...)`` another's. Made with :func:`formula_function`.
    """

    __name__: str

    def __init__(
        self,
        function: Callable[..., Any],
        equation: NumericFormula | Relation | None = None,
        *,
        methods: dict[str, NumericFormula | Relation] | None = None,
    ) -> None:
        if (equation is None) == (methods is None):
            raise TypeError("a Formula takes either its equation or its methods")
        functools.update_wrapper(self, function)
        self._function = function
        self._equation = equation
        self.methods = MappingProxyType(dict(methods or {}))
        #: the method used when none is given (None: not a dispatcher)
        self.default = inspect.signature(function).parameters["method"].default if methods else None

    def __call__(self, *args: Any, **kwargs: Any) -> Any:
        return self._function(*args, **kwargs)

    def _equation_of(self, method: str | None) -> NumericFormula | Relation:
        if not self.methods:
            if method is not None:
                raise TypeError(f"{self.__name__} has no methods: call latex() without method=")
            assert self._equation is not None  # the constructor takes an equation or methods
            return self._equation
        chosen = V.check_choice("method", self.default if method is None else method, tuple(self.methods))
        return self.methods[str(chosen)]

    def branch(self, method: str) -> NumericFormula:
        """The numeric formula of ``method`` in ``.methods`` (a dispatcher's branch that has a closed form).

        Raises TypeError when that method is a defining relation without a numeric form.
        """
        found = self.methods[method]
        if not isinstance(found, NumericFormula):
            raise TypeError(f"{self.__name__}: method {method!r} is a relation, not a numeric formula")
        return found

    def latex(self, method: str | None = None) -> str:
        """The equation ``lhs = rhs`` in LaTeX (a dispatcher: of ``method``, default its default).

        From the derived expression where there is one; otherwise the defining relation, which
        says that it has no closed form.
        """
        return self._equation_of(method).latex()

    @property
    def expr(self) -> Any:
        """The derived sympy expression (the default method's; None without a closed form; imports sympy)."""
        return self._equation_of(None).expr

    @property
    def accuracy(self) -> Accuracy | None:
        """The measured accuracy (a dispatcher: its default method's; ``.methods[m].accuracy`` another's)."""
        return self._equation_of(None).accuracy

    def __repr__(self) -> str:
        return f"<formula {self.__name__}{inspect.signature(self._function)}>"

    def __reduce__(self) -> tuple[Callable[..., Any], tuple[str, str]]:
        return _attribute, (self.__module__, self.__name__)


def formula_function(
    equation: NumericFormula | Relation | None = None, *, methods: dict[str, NumericFormula | Relation] | None = None
) -> Callable[[Callable[..., Any]], Formula]:
    """Decorator: the function as a :class:`Formula` with ``equation`` or ``methods``."""
    return lambda function: Formula(function, equation, methods=methods)
