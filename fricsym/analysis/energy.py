"""The energy balance of the sampled P loop with Coulomb friction, period by period (§3.2).

Over one sampling period the held force f_u,j = -k_p x_j is constant, so it does the work
-k_p x_j Δx_j, friction does -f_C times the path length, and with E = m v²/2 + k_p x²/2

    E_{j+1} - E_j = (k_p/2) Δx_j² - f_C path_j,      Δx_j = x_{j+1} - x_j,

for every period, also one with a reversal or a stick inside it (derived here for §3.2).
The ZOH injects ∝ A², friction removes ∝ A: that is why dry friction stabilises only
locally. These functions measure both sides from a simulated run. numpy only.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .._validation import as_float_array
from ..results import Trajectory
from ..simulation.system import check_system

__all__ = ["path_per_period", "EnergyBalance", "energy_balance"]


def path_per_period(
    t: ArrayLike, x: ArrayLike, reversal_times: ArrayLike, reversal_positions: ArrayLike
) -> NDArray[np.float64]:
    """The distance travelled in each sampling period, path_j [m], from a run's samples and velocity zeros.

    path_j = Σ |differences of (x_j, the positions of the velocity zeros strictly inside
    (t_j, t_{j+1}), x_{j+1})|: between two velocity zeros the motion is monotone, so this
    is the exact length of the path, not an estimate (§3.2). A zero that falls on a
    sampling instant changes nothing (the motion is monotone on each side of it).

    Parameters
    ----------
    t, x : array_like, 1-D, one length n + 1 >= 2
        Sampling instants t_j [s], increasing, and positions x_j [m] (a run's ``t``, ``x``).
    reversal_times, reversal_positions : array_like, 1-D, one length
        Every velocity zero of the run, t [s] and x [m] (a run's ``reversal_times`` and
        ``reversal_positions``), in time order.

    Returns
    -------
    ndarray, shape (n,)
        path_j >= |x_{j+1} - x_j| for j = 0 … n - 1.
    """
    t, x = as_float_array("t", t), as_float_array("x", x)
    times, positions = (
        as_float_array("reversal_times", reversal_times),
        as_float_array("reversal_positions", reversal_positions),
    )
    if t.ndim != 1 or t.shape != x.shape or t.size < 2:
        raise ValueError(f"t and x must be 1-D arrays of one length >= 2, got shapes {t.shape} and {x.shape}")
    if times.ndim != 1 or times.shape != positions.shape:
        raise ValueError(
            f"reversal_times and reversal_positions must be 1-D arrays of one length, got shapes "
            f"{times.shape} and {positions.shape}"
        )
    if np.any(np.diff(t) <= 0):
        raise ValueError(f"t must increase strictly, got a step <= 0 at index {int(np.argmax(np.diff(t) <= 0))}")
    path = np.abs(np.diff(x))
    period = _period_of_each_zero(t, times)
    for j in np.unique(period[period >= 0]):
        points = np.concatenate(([x[j]], positions[period == j], [x[j + 1]]))
        path[j] = np.abs(np.diff(points)).sum()
    return path


def _period_of_each_zero(t: NDArray[np.float64], times: NDArray[np.float64]) -> NDArray[np.intp]:
    """The period j with t_j < time < t_{j+1} of each velocity zero (-1 on a sampling instant or outside)."""
    after = np.searchsorted(t, times, side="right")  # the first sample later than the zero
    period = after - 1
    on_sample = (period >= 0) & (t[np.clip(period, 0, t.size - 1)] == times)
    return np.where(on_sample | (period < 0) | (after >= t.size), -1, period)


class EnergyBalance(NamedTuple):
    """Both sides of E_{j+1} - E_j = (k_p/2) Δx_j² - f_C path_j for each period of a run."""

    energy: NDArray[np.float64]
    """E_j = m v_j²/2 + k_p x_j²/2 [J] at each sample, shape (n + 1,)."""
    injected: NDArray[np.float64]
    """(k_p/2) Δx_j² [J], what the zero-order hold puts in over period j, shape (n,)."""
    dissipated: NDArray[np.float64]
    """f_C path_j [J], what Coulomb friction takes out over period j, shape (n,)."""
    reversal_periods: int
    """How many periods hold a velocity zero strictly inside (a reversal, or the start of a stick)."""

    @property
    def relative_error(self) -> float:
        """max_j |E_{j+1} - E_j - (injected_j - dissipated_j)| / max_j E_j [-]: round-off for an exact run."""
        residual = np.diff(self.energy) - (self.injected - self.dissipated)
        return float(np.max(np.abs(residual)) / np.max(self.energy))


def energy_balance(run: Trajectory) -> EnergyBalance:
    """The energy the ZOH injects and Coulomb friction removes in each period of a run (§3.2).

    Parameters
    ----------
    run : Trajectory
        A run of ``fs.simulate`` (or any result with ``system``, ``t``, ``x``, ``v``,
        ``reversal_times``, ``reversal_positions``) of the thesis' loop (2.22) for a
        generalised mass: P control, no delay, latency, quantiser, integral or derivative
        gain, no spring or damper (b = k = 0): the balance above holds only for
        f_u,j = -k_p x_j and friction alone. f_S >= f_C is allowed (a stick does no work).

    Returns
    -------
    EnergyBalance
        ``energy``, ``injected``, ``dissipated`` [J] and ``reversal_periods``; its
        ``relative_error`` is the largest residual of the balance in units of max E.
    """
    sys = check_system(run.system)
    others = {name: getattr(sys, name) for name in ("b", "k", "k_d", "k_i", "delay", "latency", "quantum")}
    if any(value != 0 for value in others.values()):
        given = ", ".join(f"{name} = {value!r}" for name, value in others.items() if value != 0)
        raise ValueError(
            f"run.system must be the P loop (2.22): b, k, k_d, k_i, delay, latency and quantum all 0 "
            f"(the balance holds for f_u = -k_p x_j only), got {given}"
        )
    x, v = as_float_array("run.x", run.x), as_float_array("run.v", run.v)
    path = path_per_period(run.t, x, run.reversal_times, run.reversal_positions)
    energy = sys.m * v**2 / 2 + sys.k_p * x**2 / 2
    period = _period_of_each_zero(
        as_float_array("run.t", run.t), as_float_array("run.reversal_times", run.reversal_times)
    )
    reversal_periods = int(np.unique(period[period >= 0]).size)
    return EnergyBalance(energy, sys.k_p / 2 * np.diff(x) ** 2, sys.f_C * path, reversal_periods)
