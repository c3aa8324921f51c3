"""Named formulas and the thesis' symbols (pure sympy, no numpy).

A :class:`FormulaSpec` names a derived result the way the thesis prints it: its public
name, the symbols it takes (in order), the equation it reproduces, its validity range and
the unit of its value. The expression itself is produced lazily by ``build`` (a cached
derivation), so importing a derive module costs nothing.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

import sympy as sp

from .._accuracy import EXACT, Accuracy, Bound

__all__ = [
    "Accuracy",
    "Bound",
    "EXACT",
    "Domain",
    "FormulaSpec",
    "SymbolInfo",
    "SYMBOLS",
    "symbol_info",
    "sym",
    "latex_names",
    "formula_table",
]


@dataclass(frozen=True)
class SymbolInfo:
    """A thesis symbol: the sympy symbol, its meaning and its SI unit."""

    name: str
    symbol: sp.Symbol
    description: str
    unit: str


# name: (description, unit[, LaTeX]); every symbol is real and positive unless stated. The LaTeX
# is the name, a Greek letter's command for a Greek name (psi: \psi, omega_n: \omega_n).
_TABLE = {
    # generalised mechanical system (x in m or rad)
    "m": ("generalised mass (J for the rotating disk)", "kg (kg m^2)"),
    "k_p": ("proportional control gain", "N/m (N m/rad)"),
    "k_d": ("derivative control gain", "N s/m (N m s/rad)"),
    "t_s": ("sampling time", "s"),
    "f_C": ("Coulomb (kinetic = static) friction force", "N (N m)"),
    "b": ("viscous damping coefficient", "N s/m (N m s/rad)"),
    "k": ("physical stiffness (k_t for the pendulum)", "N/m (N m/rad)"),
    "p": ("dimensionless gain p = k_p t_s^2/m = (omega_n t_s)^2", "1"),
    "psi": ("dimensionless friction psi = f_C t_s^2/m", "m (rad)"),
    "f0": ("friction offset f0 = f_C/k_p (half-width of the stick band)", "m (rad)", "f_0"),
    "delta": ("dimensionless damping delta = b t_s/m", "1"),
    "d": ("dimensionless derivative gain d = k_d t_s/m", "1"),
    "omega_n": ("undamped natural angular frequency sqrt(k_p/m)", "rad/s"),
    "omega": ("angular frequency of a harmonic vibration", "rad/s"),
    "A": ("vibration amplitude", "m (rad)"),
    "zeta": ("damping ratio", "1"),
    "phi0": ("initial position (peak amplitude at rest)", "m (rad)", r"\varphi_0"),
    "t": ("time", "s"),
    "sigma": ("fraction of a sampling period (0 <= sigma <= 1)", "1"),
    "n": ("number of half cycles since the start (continuous along an envelope)", "1"),
    "N": ("samples per half cycle (an integer N >= 2 on the special subset)", "1"),
    "n_samples": ("number of sampling periods", "1", "n"),
    "x": ("position at a sampling instant", "m (rad)"),
    "v": ("velocity at a sampling instant", "m/s (rad/s)"),
    "q": ("growth of the distance to the shifted centre per half cycle", "1"),
    "eta": ("ratio v_j t_s/(p y_j) at the start of a period, y_j = x_j minus the current centre", "1"),
    # DC motor (§2.1)
    "R": ("armature resistance", "Ohm"),
    "L": ("armature inductance", "H"),
    "J_r": ("rotor second moment of inertia", "kg m^2"),
    "J_L": ("load second moment of inertia", "kg m^2"),
    "J": ("combined second moment of inertia J_r + J_L", "kg m^2"),
    "K_m": ("motor torque constant", "N m/A"),
    "K_e": ("back-EMF constant", "V s/rad"),
    "k_t": ("torsional stiffness of the load (gravity)", "N m/rad"),
    "k_L": ("effective torsional stiffness of the armature inductance K_m K_e/L", "N m/rad"),
    "b_R": ("effective viscous damping of the armature resistance K_m K_e/R", "N m s/rad"),
    "t_e": ("electrical time constant L/R", "s"),
    "t_m": ("mechanical time constant R J_r/(K_m K_e)", "s"),
    "u_n": ("nominal supply voltage of the H-bridge", "V"),
    "delta_max": ("maximum PWM duty-cycle count", "1", r"\delta_{\max}"),
    "kappa": ("controller gain on encoder counts (duty-cycle counts per count)", "1"),
    "counts_per_rev": ("encoder counts per revolution after quadrature", "1", "N_{enc}"),
    # beyond the thesis (notebook 06): latency, integral action, stiction, quantisation
    "rho": ("latency fraction rho = tau/t_s (0 <= rho <= 1; rho = 1 is the unit delay)", "1"),
    "p_i": ("dimensionless integral gain p_i = k_i t_s^3/m", "1"),
    "k_i": ("integral control gain (force per integrated position, I_j = t_s sum y_i)", "N/(m s) (N m/(rad s))"),
    "f_S": ("static (break-away) friction force, f_S >= f_C", "N (N m)"),
    "r_S": ("stiction ratio r_S = f_S/f_C (break-away over sliding friction)", "1"),
    "Delta": ("quantum of the mid-riser position quantiser", "m (rad)"),
    # beyond the thesis (notebook 10): tracking a ramp, stick-slip, friction compensation
    "V": ("ramp speed of the reference r = r_0 + V t (V > 0: moving forwards)", "m/s (rad/s)"),
    "psi_hat": ("dimensionless friction compensation psi_hat = f_hat_C t_s^2/m", "m (rad)", r"\hat{\psi}"),
    "chi": ("phase omega_d t of a damped oscillation (at the next velocity minimum)", "rad", r"\chi"),
}

SYMBOLS: dict[str, SymbolInfo] = {}
_LATEX: dict[str, str] = {}
_GREEK = set(
    "alpha beta gamma delta epsilon zeta eta theta iota kappa lambda mu nu xi pi rho sigma tau upsilon phi "
    "chi psi omega Gamma Delta Theta Lambda Xi Pi Sigma Upsilon Phi Psi Omega".split()
)
for _name, (_desc, _unit, *_latex) in _TABLE.items():
    SYMBOLS[_name] = SymbolInfo(_name, sp.Symbol(_name, positive=True), _desc, _unit)
    _LATEX[_name] = _latex[0] if _latex else (f"\\{_name}" if _name.split("_")[0] in _GREEK else _name)


def sym(name: str) -> sp.Symbol:
    """The positive real sympy symbol for the thesis symbol ``name``."""
    return SYMBOLS[name].symbol


def symbol_info(name: str) -> SymbolInfo:
    """Meaning and unit of a thesis symbol."""
    return SYMBOLS[name]


def latex_names() -> dict[sp.Symbol, str]:
    """``symbol_names`` mapping for :func:`sympy.latex` that prints thesis letters."""
    return {info.symbol: _LATEX[name] for name, info in SYMBOLS.items()}


@dataclass(frozen=True)
class Domain:
    """Validity range of one argument.

    ``kind`` is ``"positive"`` (0, inf), ``"nonnegative"`` [0, inf), ``"finite"`` (any real),
    ``"open"`` with bounds ``(low, high)`` or ``"closed"`` with bounds ``[low, high]``.
    """

    kind: str = "positive"
    low: float | None = None
    high: float | None = None

    def describe(self, name: str) -> str:
        if self.kind == "positive":
            return f"0 < {name} < inf"
        if self.kind == "nonnegative":
            return f"0 <= {name} < inf"
        if self.kind == "open":
            return f"{self.low:g} < {name} < {self.high:g}"
        if self.kind == "closed":
            return f"{self.low:g} <= {name} <= {self.high:g}"
        return f"{name} finite"


@dataclass(frozen=True)
class FormulaSpec:
    """A derived result to be turned into a numeric function.

    Parameters
    ----------
    name : str
        Public name in ``fricsym.formulas`` (self-explanatory, e.g. ``"dominant_angle"``).
    build : callable
        Returns the derived sympy expression (or Matrix); cached by the caller.
    args : tuple of str
        Argument names, in call order; each is a key of :data:`SYMBOLS` unless
        ``arg_symbols`` says otherwise.
    equation : str
        Where the thesis states it: ``"Thesis Eq. (2.35)"`` or ``"derived here for §3.3"``.
    description : str
        One line on what the value is.
    result : str
        Symbol and unit of the value, e.g. ``"theta [rad]"``.
    domains : dict
        Argument name -> :class:`Domain`; arguments not listed are ``positive``.
    latex_name : str
        Short LaTeX for the left-hand side, e.g. ``r"x_{0,\\mathrm{crit}}"``.
    complex_valued : bool
        Evaluate in complex arithmetic and return complex values (e.g. eigenvalues).
    public : bool
        ``False`` for a branch that a composite of ``fricsym.formulas`` combines (a closed
        form and its series): kept out of the ``fricsym.formulas`` namespace, reachable as
        ``fricsym.formulas.formula(name)``.
    accuracy : Accuracy
        How close the value is to what it describes, as measured (``EXACT`` for the derived
        result itself; bounds against a reference; notebook checks). Every published formula
        states one (``tests/test_formula_accuracy.py`` re-measures it); ``None`` fails there.
    """

    name: str
    build: Callable[[], sp.Basic]
    args: tuple[str, ...]
    equation: str
    description: str
    result: str
    domains: dict[str, Domain] = field(default_factory=dict)
    latex_name: str = ""
    complex_valued: bool = False
    public: bool = True
    accuracy: Accuracy | None = None

    def domain(self, arg: str) -> Domain:
        return self.domains.get(arg, Domain("positive"))

    def symbols(self) -> tuple[sp.Symbol, ...]:
        return tuple(sym(a) for a in self.args)


#: the columns of a row of :func:`formula_table`
TABLE_COLUMNS = ("name", "build", "args", "result", "latex_name", "description")


def formula_table(*rows: tuple, **shared: object) -> tuple[FormulaSpec, ...]:
    """The FormulaSpecs of a table: one row per formula, the fields they share given once.

    Each row is ``(name, build, args, result, latex_name, description)`` (see
    :data:`TABLE_COLUMNS`), optionally followed by a dict of further :class:`FormulaSpec`
    fields for that row alone.
    ``shared`` holds the fields common to every row (``equation``, ``domains``, ...); a row's
    own dict overrides them.
    """
    specs = []
    for row in rows:
        columns, extra = row[: len(TABLE_COLUMNS)], row[len(TABLE_COLUMNS) :]
        fields = {**shared, **dict(zip(TABLE_COLUMNS, columns, strict=False)), **(extra[0] if extra else {})}
        specs.append(FormulaSpec(**fields))
    return tuple(specs)
