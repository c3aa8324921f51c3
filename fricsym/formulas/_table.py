"""The generated formulas by name: the one lookup the chapter modules and the recursions share."""

from __future__ import annotations

from .. import _validation as V
from .._numeric import NumericFormula
from ._generated import FORMULAS

__all__ = ["formula"]


def formula(name: str) -> NumericFormula:
    """The generated formula ``name``, public or internal (e.g. ``"W_damped_series"``)."""
    V.check_text("name", name)
    try:
        return FORMULAS[name]
    except KeyError:
        raise ValueError(
            f"name must be the name of a generated formula (fricsym.formulas.names() lists the "
            f"public ones), got {name!r}"
        ) from None
