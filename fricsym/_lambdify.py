"""The one lambdify layer: every numeric formula of fricsym is generated here.

:class:`NumericFormula` wraps a :class:`~fricsym.derive.spec.FormulaSpec` and, on first
call, derives its expression (cached), lambdifies it once with common-subexpression
elimination, and then evaluates it on numpy arrays:

* arguments by position or keyword, validated against the spec's domains
  (``ValueError`` naming the argument and its valid range);
* outputs broadcast to the common shape of the inputs, also when the expression is a
  constant (sympy's lambdify returns a bare scalar then — a classic bug);
* matrix results get shape ``(..., rows, cols)``;
* the docstring is generated from the spec (symbols, units, thesis equation, validity)
  without deriving anything; ``.expr``, ``.latex()`` and ``_repr_latex_`` show the
  sympy result the numbers come from.

Only expressions are cached, never lambdified functions (they do not pickle).
"""
from __future__ import annotations

import functools
import inspect
import threading

import numpy as np
import sympy as sp

from . import _validation as V
from .derive.spec import Domain, FormulaSpec, latex_names, symbol_info

__all__ = ["NumericFormula", "derived_expression"]

_lock = threading.Lock()


@functools.lru_cache(maxsize=None)
def _cached_build(build):
    return build()


def derived_expression(spec: FormulaSpec):
    """The derived sympy expression of ``spec`` (derived once per process)."""
    with _lock:
        return _cached_build(spec.build)


def _validate(domain: Domain, name: str, value):
    if domain.kind == "positive":
        return V.check_positive(name, value)
    if domain.kind == "nonnegative":
        return V.check_nonnegative(name, value)
    if domain.kind == "open":
        return V.check_open_interval(name, value, domain.low, domain.high)
    if domain.kind == "closed":
        return V.check_closed_interval(name, value, domain.low, domain.high)
    return V.check_finite(name, value)


class NumericFormula:
    """A derived formula as a fast vectorised numpy function.

    Parameters
    ----------
    spec : FormulaSpec
        What to derive and how to present it.
    cse : bool
        Lambdify with common-subexpression elimination (default). ``cse=False`` exists
        so the tests can check that both give the same numbers.
    """

    def __init__(self, spec: FormulaSpec, *, cse: bool = True):
        self.spec = spec
        self.cse = cse
        self.__name__ = spec.name
        self.__qualname__ = spec.name
        self.__doc__ = self._make_doc()
        self.__signature__ = inspect.Signature(
            [inspect.Parameter(a, inspect.Parameter.POSITIONAL_OR_KEYWORD) for a in spec.args]
        )
        self._function = None
        self._shape = None

    # -- symbolic side -------------------------------------------------------------
    @property
    def expr(self):
        """The derived sympy expression (or Matrix) behind the numbers."""
        return derived_expression(self.spec)

    def latex(self) -> str:
        """``lhs = rhs`` in LaTeX, with the thesis' letters."""
        lhs = self.spec.latex_name or sp.latex(sp.Symbol(self.spec.name))
        rhs = sp.latex(self.expr, symbol_names=latex_names())
        return f"{lhs} = {rhs}"

    def _repr_latex_(self) -> str:
        return f"$\\displaystyle {self.latex()}$"

    def __repr__(self) -> str:
        return f"<formula {self.spec.name}({', '.join(self.spec.args)}): {self.spec.equation}>"

    # -- numeric side --------------------------------------------------------------
    def _compile(self):
        expr = self.expr
        if isinstance(expr, sp.MatrixBase):
            # a column vector is returned as shape (..., rows), a matrix as (..., rows, cols)
            self._shape = (expr.rows,) if expr.cols == 1 else expr.shape
            elements = list(expr)
        else:
            self._shape = None
            elements = [expr]
        free = expr.free_symbols - set(self.spec.symbols())
        if free:
            raise RuntimeError(f"{self.spec.name}: derived expression has unbound symbols {sorted(map(str, free))}")
        self._function = sp.lambdify(self.spec.symbols(), elements, modules="numpy", cse=self.cse)

    def unchecked(self, *arrays):
        """Evaluate on float arrays of one shape, positionally, without validation.

        For composites that have validated their inputs once and evaluate the formula in
        an inner loop (the phase-resolved peak map): no domain checks, no broadcasting,
        no finiteness check — the caller owns all of that. Returns the same layout as a
        call: shape (n,) or (n, rows[, cols]).
        """
        if self._function is None:
            self._compile()
        raw = self._function(*arrays)
        n = np.shape(arrays[0])
        out = np.stack([np.broadcast_to(np.asarray(r, dtype=float), n) for r in raw], axis=-1)
        if self._shape is None:
            return out[..., 0]
        return out.reshape(n + self._shape)

    def __call__(self, *args, **kwargs):
        bound = self.__signature__.bind(*args, **kwargs)
        values = [
            _validate(self.spec.domain(name), name, bound.arguments[name]) for name in self.spec.args
        ] if len(bound.arguments) == len(self.spec.args) else None
        if values is None:
            missing = [a for a in self.spec.args if a not in bound.arguments]
            raise TypeError(f"{self.spec.name}() missing argument(s): {', '.join(missing)}")
        if self._function is None:
            self._compile()
        dtype = complex if self.spec.complex_valued else float
        arrays = [np.asarray(v, dtype=dtype) for v in values]
        shape = np.broadcast_shapes(*(a.shape for a in arrays))
        try:
            with np.errstate(divide="raise", invalid="raise", over="raise"):
                raw = self._function(*arrays)
        except FloatingPointError as exc:
            raise ValueError(f"{self.spec.name}: cannot be evaluated for the given arguments ({exc}); "
                             f"valid: {self._validity()}") from None
        out = np.stack([np.broadcast_to(np.asarray(r, dtype=dtype), shape) for r in raw], axis=-1)
        if not np.all(np.isfinite(out)):
            raise ValueError(f"{self.spec.name}: result not finite for the given arguments "
                             f"(valid: {self._validity()})")
        if self._shape is None:
            out = out[..., 0]
            return out[()] if out.ndim == 0 else out
        return out.reshape(shape + self._shape)

    # -- documentation -------------------------------------------------------------
    def _validity(self) -> str:
        return "; ".join(self.spec.domain(a).describe(a) for a in self.spec.args)

    def _make_doc(self) -> str:
        s = self.spec
        lines = [f"{s.description}", "", f"{s.equation}.", "", "Parameters", "----------"]
        for a in s.args:
            try:
                info = symbol_info(a)
                meaning, unit = info.description, info.unit
            except KeyError:
                meaning, unit = a, "?"
            lines += [f"{a} : float or array_like", f"    {meaning} [{unit}]; {s.domain(a).describe(a)}."]
        lines += ["", "Returns", "-------", f"{s.result} : float or ndarray",
                  "    Broadcast to the common shape of the arguments (matrices: shape (..., rows, cols)).", "",
                  "Raises", "------", "ValueError",
                  "    If an argument is non-finite or outside its validity range.", "",
                  "Notes", "-----",
                  f"Generated from the sympy derivation ``{s.build.__module__}.{s.build.__name__}``;",
                  "``.expr`` is the expression, ``.latex()`` prints it."]
        return "\n".join(lines)
