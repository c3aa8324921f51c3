"""How accurate a formula is, as measured: one statement per formula, shown in the book.

Every formula states its :class:`Accuracy` once, where it is defined (a
:class:`~fricsym.derive.spec.FormulaSpec`'s ``accuracy``, a :class:`~fricsym._numeric.Relation`'s
``accuracy``), and ``tests/test_formula_accuracy.py`` re-measures it:

* ``EXACT``: the formula is the derived result itself (a symbolic identity); its numerics are
  measured against the same expression at 50 digits (``tests/test_precision.py``);
* ``bounds``: the relative error ``formula / reference - 1`` on stated ranges of one argument,
  against a named ``reference`` that the test computes (e.g. the true boundary of the exact
  sampled simulation): the test fails if a stated bound is better than measured, or far worse;
* ``checks``: a notebook check that measures it (the name it prints, its first words suffice);
  the test fails if the executed notebook does not record it as passed.

No imports: the derive layer (sympy) and the numeric layer (numpy) both state accuracies.
"""

from __future__ import annotations

from dataclasses import dataclass

__all__ = ["Accuracy", "Bound", "EXACT", "REFERENCES"]

#: the references a bound is measured against (name -> what it is), computed by the accuracy test
REFERENCES = {
    "boundary": "the true critical initial position of the exact sampled simulation "
    "(fs.analysis.critical_initial_position_over_f0, method='full', rtol = 1e-7)",
    "delayed boundary": "the true critical initial position with the unit delay "
    "(fs.analysis.critical_initial_position_over_f0, delay=1, rtol = 1e-7)",
    "closed form": "the closed form it was derived from, both at 50 digits (relative to the largest entry)",
}


def _figure(value: float, scale: float) -> str:
    """A relative error as a reader reads it: a percentage when the bound's scale is 0.01 % or more."""
    if value == 0:
        return "0"
    if scale >= 1e-4:
        return f"{value * 100:+.3g} %"
    return f"{value:+.2g}"


@dataclass(frozen=True)
class Bound:
    """On ``low < argument <= high`` (the other arguments at ``at``), the relative error
    ``formula / reference - 1`` lies in ``[error_min, error_max]``."""

    argument: str
    low: float
    high: float
    error_min: float
    error_max: float
    at: tuple[tuple[str, float], ...] = ()

    def describe(self) -> str:
        scale = max(abs(self.error_min), abs(self.error_max))
        if self.error_min == -self.error_max:
            error = f"|error| <= {_figure(self.error_max, scale).lstrip('+')}"
        else:
            error = f"{_figure(self.error_min, scale)} ... {_figure(self.error_max, scale)}"
        where = f"{self.low:g} < {self.argument} <= {self.high:g}"
        fixed = "".join(f", {name} = {value:g}" for name, value in self.at)
        return f"{error} for {where}{fixed}"


@dataclass(frozen=True)
class Accuracy:
    """The measured accuracy of one formula (see the module docstring).

    Parameters
    ----------
    reference : str
        Key of :data:`REFERENCES` that ``bounds`` are measured against ("" without bounds).
    bounds : tuple of Bound
        The stated relative errors, re-measured by ``tests/test_formula_accuracy.py``.
    checks : tuple of str
        Notebook checks that measure it: ``"NN: first words of the check's name"``.
    note : str
        A plain remark shown after the statement (e.g. how an exact value is computed).
    """

    reference: str = ""
    bounds: tuple[Bound, ...] = ()
    checks: tuple[str, ...] = ()
    note: str = ""

    def __post_init__(self) -> None:
        if bool(self.bounds) != bool(self.reference):
            raise ValueError("Accuracy: bounds need their reference, and a reference needs bounds")
        if self.reference and self.reference not in REFERENCES:
            raise ValueError(f"Accuracy: reference must be one of {sorted(REFERENCES)}, got {self.reference!r}")
        for check in self.checks:
            if not check[:2].isdigit() or check[2:4] != ": ":
                raise ValueError(f"Accuracy: a check is 'NN: name of the notebook check', got {check!r}")

    @property
    def exact(self) -> bool:
        """True when the formula is the derived result itself (nothing measured against a reference)."""
        return not self.bounds and not self.checks

    def describe(self) -> str:
        """The statement, e.g. "relative error against ...: |error| <= 2e-08 for 0 < p <= 2"."""
        parts = []
        if self.exact:
            parts.append(f"exact: {self.note}" if self.note else "exact (symbolic identity)")
        if self.bounds:
            measured = "; ".join(b.describe() for b in self.bounds)
            parts.append(f"relative error against {REFERENCES[self.reference]}: {measured}")
        if self.checks:
            parts.append("measured by the notebook checks " + "; ".join(f"'{c}'" for c in self.checks))
        if self.note and not self.exact:
            parts.append(self.note)
        return "; ".join(parts)


#: a formula that is its derived expression (evaluated to 1e-10 of its 50-digit value)
EXACT = Accuracy()
