"""Vectorised numeric functions generated from the sympy derivations.

Two kinds of names, both plain module attributes (tab completion sees them):

* the generated formulas, one per :class:`~fricsym.derive.spec.FormulaSpec` published by a
  module of ``fricsym.derive``: :class:`~fricsym._numeric.NumericFormula` objects whose code
  sympy's ``lambdify`` wrote into the committed module ``fricsym.formulas._generated``
  (``python -m fricsym generate`` rewrites it);
* functions of the chapter modules ``fricsym.formulas.ch3``, ``ch4``, ``ch5`` that combine
  generated formulas (a ``method=`` dispatcher, a closed form with its series for small δ).

>>> import fricsym as fs
>>> fs.formulas.W(p=0.3, t_s=0.01)          # Thesis Eq. (2.35)
array([[  0.85,   0.01],
       [-30.  ,   1.  ]])
>>> fs.formulas.W.latex()
'\\\\mathbf{W}(p, t_s)'

Numeric use imports no sympy; ``.expr`` and ``.latex(expanded=True)`` show the derived
result. Optional arguments are keyword-only. δ (``delta``) comes after the system's other
dimensionless groups (p, psi, d) and before ``t_s`` and before a variable inside one sampling
period (``eta``, ``phase``): ``W_damped(p, delta, t_s)``, ``reversal_fraction(delta, eta)``,
``reversal_jump_factor(p, delta, phase)``. The exception is ``partial_period_response(sigma,
delta)``, kept in the order in which existing code calls it positionally.
"""

from .._numeric import NumericFormula
from . import ch3, ch4, ch5, ch6
from ._generated import *  # noqa: F403 - the generated module's __all__: every public formula
from ._generated import FORMULAS as _GENERATED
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

_COMPOSITES = tuple(name for module in (ch3, ch4, ch5, ch6) for name in module.__all__
                    if callable(getattr(module, name)))


def formula(name: str) -> NumericFormula:
    """The generated formula ``name``, public or internal (e.g. ``"W_damped_series"``)."""
    try:
        return _GENERATED[name]
    except KeyError:
        raise AttributeError(f"fricsym.formulas has no generated formula {name!r}") from None


def names() -> list[str]:
    """Every public name: the public generated formulas and the chapter modules' functions."""
    return sorted({n for n, f in _GENERATED.items() if f.public} | set(_COMPOSITES))


def specs():
    """All published FormulaSpec objects, keyed by name (imports sympy and the derive layer)."""
    from .._lambdify import specs as _specs

    return _specs()
