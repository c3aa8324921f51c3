"""Vectorised numeric functions generated from the sympy derivations.

Two kinds of names, both plain module attributes (tab completion sees them):

* the generated formulas, one per :class:`~fricsym.derive.spec.FormulaSpec` published by a
  module of ``fricsym.derive``: :class:`~fricsym._numeric.NumericFormula` objects whose code
  sympy's ``lambdify`` wrote into the committed module ``fricsym.formulas._generated``
  (``python -m fricsym generate`` rewrites it);
* functions of the chapter modules ``fricsym.formulas.ch3``, ``ch4``, ``ch5``, ``ch6``, ``ch7`` that
  combine generated formulas (a ``method=`` dispatcher, a closed form with its series for
  small δ, an eigenvalue picked numerically) and the phase-resolved recursions (an iteration
  over the reversals): :class:`~fricsym._numeric.Formula` objects.

One public name per idea: a dispatcher's branches are not public names but its ``.methods``
(method -> formula), e.g. ``critical_initial_position.methods["passivity"]``;
:func:`formula` finds every generated formula by name, internal ones included.

Every formula shows its equation, left = right: ``.latex()`` (a dispatcher: its default
method's, ``.latex(method=...)`` another's; JupyterLab typesets it), the right-hand side
printed by sympy from the derived expression at generation time. Where there is no closed
form (an iteration, a numerically picked eigenvalue) it is the defining relation, and says so.

Every formula states its measured accuracy, ``.accuracy`` (a dispatcher: its default method's,
``.methods[m].accuracy`` another's): exact (symbolic identity), or the relative error against
a stated reference on stated ranges, or the notebook checks that measure it; the tests
re-measure each stated figure and the book's formula reference shows it.

>>> import fricsym as fs
>>> fs.formulas.W(p=0.3, t_s=0.01)          # Thesis Eq. (2.35)
array([[  0.85,   0.01],
       [-30.  ,   1.  ]])
>>> print(fs.formulas.W.latex())
\\mathbf{W}(p, t_s) = \\left[\\begin{matrix}1 - \\frac{p}{2} & t_s\\\\- \\frac{p}{t_s} & 1\\end{matrix}\\right]
>>> print(fs.formulas.critical_initial_position.latex(method="passivity"))
x_{0,\\mathrm{crit}}^{\\mathrm{pass}}(p, \\psi) = \\frac{8 \\psi}{\\pi p^{\\frac{3}{2}}}

Numeric use imports no sympy; ``.expr`` rebuilds the derived expression (imports sympy).
Optional arguments are keyword-only. δ (``delta``) comes after the system's other
dimensionless groups (p, psi, d) and before ``t_s`` and before a variable inside one sampling
period (``eta``, ``phase``): ``W_damped(p, delta, t_s)``, ``reversal_fraction(delta, eta)``,
``reversal_jump_factor(p, delta, phase)``. The exception is ``partial_period_response(sigma,
delta)``, kept in the order in which existing code calls it positionally.
"""

from typing import TYPE_CHECKING

from .._numeric import NumericFormula
from . import ch3, ch4, ch5, ch6, ch7
from ._generated import *  # noqa: F403 - the generated module's __all__: every public formula
from ._generated import FORMULAS as _GENERATED
from ._table import formula
from .ch3 import (
    critical_initial_position,
    critical_initial_position_delayed,
    delayed_dominant_root,
    number_of_half_cycles_to_stop,
    special_subset_gain,
)
from .ch4 import (
    continuous_equivalent_peak,
    continuous_half_cycles_to_stop,
    continuous_peak_map,
    critical_initial_position_equivalent,
)
from .ch5 import (
    W_damped,
    critical_initial_position_damped,
    flip_gain,
    neimark_sacker_gain,
    partial_period_response,
    pd_delayed_gain_limit,
    pd_stable,
    reversal_fraction,
    reversal_jump_factor,
    stability_limit_gain,
    w_damped,
)
from .ch6 import critical_initial_position_latency, latency_dominant_eigenvalue, pd_latency_stable
from .ch7 import (
    critical_initial_position_compensated,
    critical_velocity_continuous,
    critical_velocity_sampled,
    largest_safe_compensation,
)

_COMPOSITES = tuple(
    name for module in (ch3, ch4, ch5, ch6, ch7) for name in module.__all__ if callable(getattr(module, name))
)


def names() -> list[str]:
    """Every public name: the public generated formulas and the chapter modules' functions."""
    return sorted({n for n, f in _GENERATED.items() if f.public} | set(_COMPOSITES))


if TYPE_CHECKING:  # the derive layer imports sympy: never at run time here
    from ..derive.spec import FormulaSpec


def specs() -> dict[str, "FormulaSpec"]:
    """All published FormulaSpec objects, keyed by name (imports sympy and the derive layer)."""
    from .._lambdify import specs as _specs

    return _specs()


#: the public surface: every formula, the three lookups and the chapter modules (for ``.methods``)
__all__ = [*names(), "formula", "names", "specs", "NumericFormula", "ch3", "ch4", "ch5", "ch6", "ch7"]


def __dir__() -> list[str]:
    return __all__
