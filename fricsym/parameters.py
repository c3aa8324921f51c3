"""The thesis' parameter sets (Tables 2.1–2.3, Figs. 2.10 and 2.12), with units and sources.

Every value is stored in SI units together with the unit the thesis prints it in and
where it comes from. The text extraction of the thesis lost many numbers; values that
are *reconstructed* from other printed values (see docs/model.md and the Ch. 2 notebooks) or *assumed* for an
illustration are marked as such (``Quantity.status``), so a notebook can show them
honestly instead of passing them off as the thesis' own.

Canned models (PyDy's ``models.py`` idea) build ready :class:`fricsym.SampledOscillator`
objects for the thesis' setups: :func:`disk_model` (Eqs. 2.21/2.22) and
:func:`pendulum_model` (Eq. 2.16).
"""

from __future__ import annotations

import math
from collections.abc import Iterable
from dataclasses import dataclass
from typing import TYPE_CHECKING

from numpy.typing import ArrayLike

from . import _validation as V

if TYPE_CHECKING:  # imported where used, at run time (the tables load no simulator)
    from .simulation import SampledOscillator

__all__ = [
    "Quantity",
    "ParameterSet",
    "MOTOR",
    "CONTROLLER",
    "PENDULUM",
    "DISK",
    "FIG_2_10",
    "FIG_2_12",
    "proportional_gain",
    "disk_model",
    "pendulum_model",
]

PRINTED = "printed"
RECONSTRUCTED = "reconstructed"
ASSUMED = "assumed"
LOST = "lost"


@dataclass(frozen=True)
class Quantity:
    """One parameter: ``value`` in SI, the thesis' display unit, and its provenance.

    Attributes
    ----------
    symbol : str
        The thesis' symbol (e.g. ``"J_r"``).
    value : float or None
        SI value (None if the extraction lost it and nothing was reconstructed).
    unit : str
        SI unit of ``value``.
    display_unit, display_factor : str, float
        The unit the thesis prints, and ``value * display_factor`` in that unit.
    source : str
        E.g. ``"Table 2.1"``.
    status : str
        ``"printed"`` (survived the extraction), ``"reconstructed"`` (computed from printed
        values; ``note`` says how), ``"assumed"`` (chosen for an illustration), ``"lost"``.
    note : str
        How a reconstructed or assumed value was obtained.
    """

    symbol: str
    value: float | None
    unit: str
    display_unit: str
    display_factor: float
    source: str
    status: str = PRINTED
    note: str = ""

    @property
    def display(self) -> str:
        if self.value is None:
            return f"— {self.display_unit}"
        return f"{self.value * self.display_factor:.4g} {self.display_unit}"

    @property
    def reconstructed(self) -> bool:
        return self.status != PRINTED


class ParameterSet(dict[str, Quantity]):
    """A named table of :class:`Quantity` objects (a dict keyed by symbol)."""

    def __init__(self, title: str, quantities: Iterable[Quantity]):
        super().__init__((q.symbol, q) for q in quantities)
        self.title = title

    def value(self, symbol: str) -> float:
        q = self[symbol]
        if q.value is None:
            raise ValueError(f"{self.title}: {symbol} was lost in the thesis extraction and has no value")
        return q.value

    def rows(self) -> list[tuple[str, str, str, str, str]]:
        """(symbol, display value, status, source, note) rows for a table."""
        return [(q.symbol, q.display, q.status, q.source, q.note) for q in self.values()]

    def __repr__(self) -> str:
        body = "\n".join(f"  {s:<16} {d:<18} {st:<13} {src}" for s, d, st, src, _ in self.rows())
        return f"{self.title}\n{body}"


_K_M = 46.1e-3
_R = 7.17
_K_L = 2.23
_K_E = _K_M  # in SI units the back-EMF constant equals the torque constant
_L = _K_M * _K_E / _K_L

MOTOR = ParameterSet(
    "Table 2.1 — DC motor (Maxon A-max 32)",
    [
        Quantity("u_n,motor", 30.0, "V", "V", 1.0, "Table 2.1", note="motor nominal voltage"),
        Quantity("J_r", 44.0e-7, "kg m^2", "g cm^2", 1e7, "Table 2.1"),
        Quantity("R", _R, "Ohm", "Ohm", 1.0, "Table 2.1"),
        Quantity("K_m", _K_M, "N m/A", "mNm/A", 1e3, "Table 2.1"),
        Quantity(
            "K_e",
            _K_E,
            "V s/rad",
            "mV/rpm",
            1e3 * 2 * math.pi / 60,
            "Table 2.1",
            RECONSTRUCTED,
            "K_e = K_m in SI units (energy balance of an ideal motor)",
        ),
        Quantity("L", _L, "H", "mH", 1e3, "Table 2.1", RECONSTRUCTED, "L = K_m K_e / k_L from the printed k_L"),
        Quantity("J_L", None, "kg m^2", "kg cm^2", 1e4, "Table 2.1", LOST),
        Quantity("k_t", None, "N m/rad", "mNm/rad", 1e3, "Table 2.1", LOST),
        Quantity("k_L", _K_L, "N m/rad", "Nm/rad", 1.0, "Table 2.1"),
        Quantity(
            "b_R", _K_M * _K_E / _R, "N m s/rad", "mNm s/rad", 1e3, "Table 2.1", RECONSTRUCTED, "b_R = K_m K_e / R"
        ),
        Quantity("t_e,printed", 3.91e-3, "s", "ms", 1e3, "§2.1 text", note="as printed; inconsistent with the table"),
        Quantity("t_m,printed", 0.51e-3, "s", "ms", 1e3, "§2.1 text", note="as printed; inconsistent with the table"),
    ],
)

CONTROLLER = ParameterSet(
    "§2.1 — PWM H-bridge and encoder",
    [
        Quantity("u_n", 12.0, "V", "V", 1.0, "§2.1 text", note="supply voltage used in the experiments"),
        Quantity("delta_max", 794.0, "1", "counts", 1.0, "§2.1 text", note="maximum duty cycle (20 kHz PWM)"),
        Quantity("counts_per_rev", 2000.0, "1", "counts/rev", 1.0, "§2.1 text", note="500 cpr encoder, x4 quadrature"),
    ],
)

PENDULUM = ParameterSet(
    "Table 2.2 — pendulum experiment (Eq. 2.16, unit delay)",
    [
        Quantity("kappa", 2.8, "1", "Nm/rad (as printed)", 1.0, "Table 2.2"),
        Quantity("t_s", 5e-3, "s", "ms", 1e3, "Table 2.2"),
        Quantity("omega_0", 0.0, "rad/s", "rad/s", 1.0, "Table 2.2"),
        Quantity("phi_0", None, "rad", "rad", 1.0, "Table 2.2", LOST),
        Quantity("tau_C", None, "N m", "mNm", 1e3, "§2.1 text", LOST),
    ],
)

DISK = ParameterSet(
    "Table 2.3 — rotating disk experiment (Eqs. 2.21/2.22)",
    [
        Quantity("kappa", 0.5, "1", "Nm/rad (as printed)", 1.0, "Table 2.3"),
        Quantity("t_s", 10e-3, "s", "ms", 1e3, "Table 2.3"),
        Quantity("J", 431e-7, "kg m^2", "g cm^2", 1e7, "Table 2.3"),
        Quantity("omega_0", 0.0, "rad/s", "rad/s", 1.0, "Table 2.3"),
        Quantity("phi_0", None, "rad", "rad", 1.0, "Table 2.3", LOST),
        Quantity("tau_C", None, "N m", "mNm", 1e3, "Table 2.3", LOST),
    ],
)

#: Fig. 2.10: measured starting angles [rad] that came to rest, and those that diverged.
FIG_2_10 = {"stopped": (1.090, 1.150, 1.288), "diverged": (1.301, 1.382), "t_s": 0.01}

#: Fig. 2.12: the continuous sliding oscillator (2.23)–(2.26).
FIG_2_12 = {"phi0": 1.0, "f0": 0.05, "omega_n": 2 * math.pi, "t_end": 5.0}


def proportional_gain(kappa: ArrayLike) -> V.FloatOrArray:
    """k_p [N m/rad] realised by the controller gain κ on encoder counts, Thesis Eq. (2.20).

    Uses the derived formula ``fs.formulas.proportional_gain_from_kappa`` with the motor
    and controller values above (K_m, R, u_n = 12 V, δ_max = 794, 2000 counts/rev).
    κ = 0.5 gives 15.46 mNm/rad (the thesis prints 15.5).
    """
    from .formulas import formula

    return formula("proportional_gain_from_kappa")(
        MOTOR.value("K_m"),
        MOTOR.value("R"),
        CONTROLLER.value("u_n"),
        CONTROLLER.value("delta_max"),
        CONTROLLER.value("counts_per_rev"),
        kappa,
    )


def disk_model(tau_C: float, *, delay: int = 0, kappa: float | None = None) -> SampledOscillator:
    """The rotating-disk model, Thesis Eq. (2.22) (``delay=0``) or Eq. (2.21) (``delay=1``).

    J φ̈ + τ_C sgn(φ̇) = −k_p φ(t_{j−d}), J = 431 g cm², t_s = 10 ms, k_p from κ = 0.5
    (Table 2.3). The friction torque τ_C [N m] was lost in the extraction: pass it.
    """
    from .simulation import SampledOscillator

    tau_C = V.check_scalar("tau_C", tau_C, V.check_nonnegative)
    kappa = DISK.value("kappa") if kappa is None else V.check_scalar("kappa", kappa, V.check_positive)
    return SampledOscillator(
        m=DISK.value("J"), f_C=tau_C, k_p=float(proportional_gain(kappa)), t_s=DISK.value("t_s"), delay=delay
    )


def pendulum_model(
    tau_C: float, J: float, k_t: float, *, delay: int = 1, kappa: float | None = None
) -> SampledOscillator:
    """The pendulum model, Thesis Eq. (2.16): J φ̈ + k_t φ + τ_C sgn(φ̇) = −k_p φ(t_{j−1}).

    t_s = 5 ms and k_p from κ = 2.8 (Table 2.2). J, k_t and τ_C were lost in the
    extraction: pass them (the Chapter 2 notebook documents the values it assumes).
    """
    from .simulation import SampledOscillator

    tau_C = V.check_scalar("tau_C", tau_C, V.check_nonnegative)
    kappa = PENDULUM.value("kappa") if kappa is None else V.check_scalar("kappa", kappa, V.check_positive)
    return SampledOscillator(
        m=V.check_scalar("J", J, V.check_positive),
        f_C=tau_C,
        k_p=float(proportional_gain(kappa)),
        t_s=PENDULUM.value("t_s"),
        k=V.check_scalar("k_t", k_t, V.check_nonnegative),
        delay=delay,
    )


def __dir__() -> list[str]:
    return __all__
