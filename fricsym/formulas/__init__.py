"""Vectorised numeric functions generated from the sympy derivations.

Every name here is a :class:`~fricsym._lambdify.NumericFormula` built from a
:class:`~fricsym.derive.spec.FormulaSpec` published by a module of ``fricsym.derive``
(``FORMULAS``), or a small function of this package's chapter modules
(``fricsym.formulas.chN``) that combines them (e.g. a ``method=`` dispatcher).

>>> import fricsym as fs
>>> fs.formulas.W(p=0.3, t_s=0.01)          # Thesis Eq. (2.35)
array([[  0.85,   0.01],
       [-30.  ,   1.  ]])
>>> fs.formulas.W.expr                       # the sympy matrix it comes from  # doctest: +SKIP

Nothing is derived until a formula is first called (or its ``.expr`` is asked for).
"""
from __future__ import annotations

import importlib
import pkgutil

from .._lambdify import NumericFormula

_FORMULAS: dict[str, NumericFormula] | None = None
_EXTRAS: dict[str, object] | None = None


def specs():
    """All published FormulaSpec objects, keyed by public name (imports, never derives)."""
    import fricsym.derive as derive

    found = {}
    for info in sorted(pkgutil.iter_modules(derive.__path__), key=lambda m: m.name):
        if not info.name.startswith(("ch", "beyond")):
            continue
        module = importlib.import_module(f"fricsym.derive.{info.name}")
        for spec in getattr(module, "FORMULAS", ()):
            if spec.name in found:
                raise RuntimeError(f"formula name {spec.name!r} published twice")
            found[spec.name] = spec
    return found


def _formulas() -> dict[str, NumericFormula]:
    global _FORMULAS
    if _FORMULAS is None:
        _FORMULAS = {name: NumericFormula(spec) for name, spec in specs().items()}
    return _FORMULAS


def _extras() -> dict[str, object]:
    global _EXTRAS
    if _EXTRAS is None:
        _EXTRAS = {}
        for info in sorted(pkgutil.iter_modules(__path__), key=lambda m: m.name):
            if info.name.startswith("ch"):
                module = importlib.import_module(f"{__name__}.{info.name}")
                for name in getattr(module, "__all__", ()):
                    value = getattr(module, name)
                    if callable(value):  # constants stay in their chapter module
                        _EXTRAS[name] = value
    return _EXTRAS


def formula(name: str) -> NumericFormula:
    """The generated formula ``name`` (for chapter modules combining formulas at call time)."""
    try:
        return _formulas()[name]
    except KeyError:
        raise AttributeError(f"fricsym.formulas has no generated formula {name!r}") from None


def names() -> list[str]:
    """Every public formula name."""
    return sorted(set(_formulas()) | set(_extras()))


def __getattr__(name: str):
    if name.startswith("__"):
        raise AttributeError(name)
    extras = _extras()
    if name in extras:
        value = extras[name]
    elif name in _formulas():
        value = _formulas()[name]
    elif name in {m.name for m in pkgutil.iter_modules(__path__)}:
        value = importlib.import_module(f"{__name__}.{name}")  # the chapter modules themselves
    else:
        raise AttributeError(f"fricsym.formulas has no formula {name!r}")
    globals()[name] = value
    return value


def __dir__():
    return names() + ["formula", "names", "specs"]
