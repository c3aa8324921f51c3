"""The generated formulas by name: the one lookup the chapter modules and the recursions share."""
from __future__ import annotations

from .._numeric import NumericFormula
from ._generated import FORMULAS

__all__ = ["formula"]


def formula(name: str) -> NumericFormula:
    """The generated formula ``name``, public or internal (e.g. ``"W_damped_series"``)."""
    try:
        return FORMULAS[name]
    except KeyError:
        raise AttributeError(f"fricsym.formulas has no generated formula {name!r}") from None
