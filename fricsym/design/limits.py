"""Limits of a design: the frictionless loop's eigenvalues and gain limits, and the error band.

* :func:`loop_eigenvalues` — the eigenvalues of the frictionless loop's one-period map,
  computed with the exact simulator (every variant it knows, without a formula);
* :class:`GainLimits` — the derived gain limits (§3.1, §5.1, §5.3), :func:`gain_limits`;
* :func:`error_band` — where the loop can rest, (f_S + k_p quantum/2)/(k_p + k) (Eq. 2.12).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from .. import _validation as V
from ..core import loop as core_loop
from ..simulation.system import SampledOscillator, check_system

__all__ = ["loop_eigenvalues", "GainLimits", "gain_limits", "error_band"]


def loop_eigenvalues(sys: SampledOscillator) -> np.ndarray:
    """Eigenvalues of the frictionless loop's one-period map (``fricsym.core.loop.loop_eigenvalues``).

    Without friction the sampled loop is linear, z_{j+1} = M z_j with z = (x, t_s v) (and
    the held sample (x_{j-1}, t_s v_{j-1}) with the unit delay); the columns of M are
    one-period steps of the exact simulator's core from unit states. So every variant the
    simulator knows (damping, stiffness, PD, delay, and later latency) is covered without
    a formula. |lambda| < 1 for all eigenvalues: the frictionless loop is stable.

    With integral action (k_i > 0, no delay, no latency) the state is z = (x, t_s v,
    I_{j-1}/t_s) (the integral before the new sample, as ``fricsym.derive.ch6_integral``).
    A run starts with I_{-1} = 0, so the integral's column is read off the second period:
    from x_0 = 1 the first period ends with I_0 = t_s x_0 != 0, and
    M e_3 = (z_2 - M_{:,1} z_1[0] - M_{:,2} z_1[1])/z_1[2].

    Parameters
    ----------
    sys : SampledOscillator

    Returns
    -------
    ndarray of complex, shape (2,), (3,) with integral action or (4,) with the unit delay
    """
    return core_loop.loop_eigenvalues(check_system(sys))


@dataclass(frozen=True, eq=False)
class GainLimits:
    """Gain limits of the frictionless loop from the derived formulas (§3.1, §5.1, §5.3).

    Attributes
    ----------
    p_control_k_p_max : float
        Largest stable P gain [N/m (N m/rad)] without friction: 0 without damping (no P
        gain is stable, with or without the delay), min(p_NS, p_flip)(delta) m/t_s^2 with
        damping and no delay (``fs.formulas.stability_limit_gain``); NaN where no formula
        applies (damping with the delay, stiffness, latency).
    neimark_sacker_k_p : float
        p_NS(delta) m/t_s^2 [N/m] (``fs.formulas.neimark_sacker_gain``): where the
        damped loop's complex pair leaves the unit circle.
    pd_delayed_k_p_max, pd_delayed_k_d : float
        The largest k_p [N/m] that PD control with the unit delay can stabilise, and the
        k_d [N s/m] at which it does (``fs.formulas.pd_delayed_gain_limit``).
    """

    p_control_k_p_max: float
    neimark_sacker_k_p: float
    pd_delayed_k_p_max: float
    pd_delayed_k_d: float


def gain_limits(mass: float, t_s: float, b: float, k: float, delay: int, extra: dict[str, float]) -> GainLimits:
    """The :class:`GainLimits` of the loop (m [kg], t_s [s], b [N s/m], k [N/m], delay; ``extra``:
    the loop variants set, e.g. ``{"latency": ...}``, where no formula applies)."""
    from .. import formulas

    delta = b * t_s / mass
    to_k_p = mass / t_s**2
    plain = k == 0.0 and "latency" not in extra
    p_max = math.nan
    if plain and delta == 0.0:
        # undamped: |lambda| = sqrt(1 + p/2) > 1 (§3.1); with the delay the dominant root of the
        # cubic is outside the unit circle as well (fs.formulas.delayed_dominant_root)
        p_max = 0.0
    elif plain and delay == 0:
        p_max = float(formulas.stability_limit_gain(delta))
    ns = float(formulas.neimark_sacker_gain(delta)) * to_k_p if k == 0.0 else math.nan
    pd = np.asarray(formulas.pd_delayed_gain_limit(delta)) if k == 0.0 else np.array([math.nan, math.nan])
    return GainLimits(
        p_control_k_p_max=p_max * to_k_p,
        neimark_sacker_k_p=ns,
        pd_delayed_k_p_max=float(pd[0]) * to_k_p,
        pd_delayed_k_d=float(pd[1]) * mass / t_s,
    )


def error_band(
    k_p: ArrayLike, f_C: float, *, f_S: float | None = None, quantum: float = 0.0, k: float = 0.0
) -> np.ndarray | float:
    """Half-width of the set where the loop can rest, (f_S + k_p quantum/2)/(k_p + k) [m (rad)].

    At rest the held force -k_p y (y the encoder reading, |y - x| <= quantum/2) plus the
    spring -k x cannot break friction away while |k_p y + k x| <= f_S (thesis Eq. 2.12 with
    static friction f_S >= f_C; f_S = f_C by default); the widest such |x| is the band.
    Without stiction, encoder and spring it is f0 = f_C/k_p.

    Parameters
    ----------
    k_p : float or array_like
        Proportional gain [N/m (N m/rad)], > 0.
    f_C : float
        Coulomb friction [N (N m)], >= 0.
    f_S : float, optional
        Static friction [N], >= f_C.
    quantum : float, optional
        Encoder resolution [m (rad)], >= 0.
    k : float, optional
        Physical stiffness [N/m], >= 0.
    """
    k_p = V.check_positive("k_p", k_p)
    f_C = V.check_nonnegative("f_C", f_C)
    stick = f_C if f_S is None else V.check_nonnegative("f_S", f_S)
    quantum = V.check_nonnegative("quantum", quantum)
    k = V.check_nonnegative("k", k)
    return (stick + np.asarray(k_p) * quantum / 2.0) / (np.asarray(k_p) + k)
