"""The result containers of the simulators, in the package's one result vocabulary.

* ``Trajectory`` — one run sampled at every instant (``simulate`` and the reference
  integrators);
* ``BatchResult`` — final states and flags of many runs (``simulate_batch``);
* ``NOT_REACHED`` — the index of an event that did not happen within the horizon;
* ``TrajectoryProtocol`` — what every single-run result of every simulator has (``Trajectory``,
  ``ContinuousTrajectory``, ``FrictionLoopResult``, ``PeerTrajectory``): ``t``, ``x``, ``v``,
  ``stopped``, ``stop_index``, ``stop_time``, ``diverged``, ``diverge_index``; those whose
  motion between the samples is known exactly also have ``dense(t)``.

Field names shared by every result of the package: ``system``; ``t`` [s], ``x`` [m],
``v`` [m/s]; ``control_force`` [N] (the held control force f_u,j); ``x_prev``/``v_prev``
(the held pre-start sample); ``stopped``, ``stop_index``, ``diverged``,
``diverge_index``, ``n_samples``, ``reversal_times``, ``reversal_positions``,
``reversal_sticks``, ``stop_time`` [s].

"Never happened": an index not reached is ``NOT_REACHED`` (the largest int64), in scalar
results (a Python int) and batch results (int64 arrays) alike; a time not reached is
``math.inf``. Both compare greater than every reached value, and using NOT_REACHED as an
index raises IndexError. The bool flags (``stopped``, ``diverged``) say whether it
happened. No sympy here.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Protocol, TypeVar, dataclass_transform, runtime_checkable

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ._validation import FloatArray, as_float_array

if TYPE_CHECKING:  # the simulators build the results: a higher layer, named only in annotations
    from .simulation import SampledOscillator

__all__ = ["NOT_REACHED", "Trajectory", "BatchResult", "TrajectoryProtocol", "result_dataclass"]

NOT_REACHED = int(np.iinfo(np.int64).max)
"""Index of an event that did not happen (a stop or a divergence not reached): the largest int64."""

_T = TypeVar("_T")


@runtime_checkable
class TrajectoryProtocol(Protocol):
    """One run of a simulator, in the package's one trajectory vocabulary.

    ``isinstance(result, TrajectoryProtocol)`` checks that the attributes exist; their
    meaning, the same for every simulator:

    * ``t``, ``x``, ``v`` — arrays of one length: the recorded instants t_0 = 0 < t_1 < ...
      [s] (the sampling instants of a sampled loop; the start and the velocity zeros of the
      continuous oscillator) and the position [m] and velocity [m/s] there;
    * ``stopped`` — the run rests for good within the horizon; ``stop_index`` — the first
      index of ``t`` from which it rests, ``NOT_REACHED`` if and only if not ``stopped``;
      ``stop_time`` [s] — when the final rest began (at or before ``t[stop_index]``),
      ``math.inf`` if not ``stopped``;
    * ``diverged`` — the run passed its divergence bound; ``diverge_index`` — the first index
      of ``t`` past it (or from which the motion runs away), ``NOT_REACHED`` if and only if
      not ``diverged``.
    """

    # read-only members, so that the frozen result dataclasses (and properties such as
    # ``Trajectory.stop_time``) satisfy the protocol statically as well as at run time
    @property
    def t(self) -> FloatArray: ...
    @property
    def x(self) -> FloatArray: ...
    @property
    def v(self) -> FloatArray: ...
    @property
    def stopped(self) -> bool: ...
    @property
    def stop_index(self) -> int: ...
    @property
    def stop_time(self) -> float: ...
    @property
    def diverged(self) -> bool: ...
    @property
    def diverge_index(self) -> int: ...


@dataclass_transform(eq_default=False, frozen_default=True, field_specifiers=(field,))
def result_dataclass(cls: type[_T]) -> type[_T]:
    """``cls`` as a result dataclass: frozen, and ``eq=False`` (``==`` of two results holding
    arrays would raise; they compare by identity). Every result object of the package is one."""
    return dataclass(frozen=True, eq=False)(cls)


@result_dataclass
class Trajectory:
    """Sampled states of one run, its velocity zeros, and (for the exact simulator) its pieces.

    Attributes
    ----------
    system : SampledOscillator
        The simulated system.
    t : ndarray, shape (n_samples + 1,)
        Sampling instants t_j = j t_s [s].
    x, v : ndarray, shape (n_samples + 1,)
        Sampled position x_j [m] and velocity v_j [m/s] (z_j of thesis Eq. 2.29). NaN only
        from the first sample that would overflow on (a diverging run followed to 1e308).
    control_force : ndarray, shape (n_samples,)
        Held control force f_u,j = -k_p y_{j-d} - k_d v_{j-d} - k_i I_{j-d} [N] on
        [t_j, t_{j+1}) (y = x without a quantiser); with a latency tau it is the force
        computed at t_j, which acts on [t_j + tau, t_{j+1} + tau).
    stopped : bool
        True when the body rests for good within the simulated horizon.
    stop_index : int
        First sample index j from which x stays x_j and v stays 0 forever; ``NOT_REACHED``
        if not within the horizon.
    diverged : bool
        True when max(|x_j|, |v_j|/omega_loop) passed the divergence bound (see
        ``simulate``). The motion is followed past it: it is still exact.
    diverge_index : int
        The first sample index past the bound (``NOT_REACHED`` if none); equal to
        ``simulate_batch``'s ``diverge_index`` for the same run and factor.
    reversal_times, reversal_positions : ndarray
        Every instant [s] and position [m] where a sliding phase ended with v = 0: a
        reversal of the motion, or the start of a stick phase (see ``reversal_sticks``).
    reversal_sticks : ndarray of bool
        True where the held force could not move the body at that velocity zero (it
        sticks for the rest of the period). For a zero that falls on a sampling instant
        the flag is the test with the force of the period that ends there.
    method : str
        Which simulator produced it ("exact", "reference", "rk4", "smooth").
    integral : ndarray, shape (n_samples + 1,), or None
        The controller's integral I_j = t_s sum_{i<=j} y_i [m s] at each sample (y = q(x),
        the quantised sample), tracked whatever k_i (``simulate`` and the reference
        solver); None from simulators without a controller state (rk4, smooth).
    """

    system: SampledOscillator
    t: FloatArray
    x: FloatArray
    v: FloatArray
    control_force: FloatArray
    stopped: bool
    stop_index: int
    reversal_times: FloatArray
    reversal_positions: FloatArray
    reversal_sticks: NDArray[np.bool_]
    method: str = "exact"
    diverged: bool = False
    diverge_index: int = NOT_REACHED
    integral: FloatArray | None = None
    #: the dense output: times [s] -> (x(t) [m], v(t) [m/s]); None where the simulator has none
    _dense: Callable[[FloatArray], tuple[FloatArray, FloatArray]] | None = field(default=None, repr=False)

    @property
    def n_samples(self) -> int:
        """Number of simulated sampling periods (the arrays hold n_samples + 1 samples)."""
        return len(self.t) - 1

    @property
    def t_end(self) -> float:
        """Last sampling instant [s]."""
        return float(self.t[-1])

    @property
    def stop_time(self) -> float:
        """Time of the permanent stop t_{stop_index} [s]; ``math.inf`` if it did not stop."""
        return self.stop_index * float(self.system.t_s) if self.stopped else math.inf

    def dense(self, t: ArrayLike) -> tuple[FloatArray, FloatArray]:
        """Exact (x(t), v(t)) at arbitrary times t in [0, t_end] [s], for plots and checks.

        Returns arrays of the shape of ``t``. The exact simulator evaluates its stored
        closed-form pieces; reference integrators use their own dense output.
        """
        if self._dense is None:
            raise ValueError(f"dense output is not available for method={self.method!r}")
        t = as_float_array("t", t)
        if np.any((t < 0.0) | (t > self.t_end)):
            raise ValueError(f"t must lie in [0, t_end] = [0, {self.t_end:g}]")
        return self._dense(t)


@result_dataclass
class BatchResult:
    """Final states and flags of ``simulate_batch``; every array has the broadcast shape of the inputs.

    Attributes
    ----------
    system : SampledOscillator
    n_samples : int
        Number of simulated sampling periods.
    x, v : ndarray
        Final position [m] and velocity [m/s]: the state at sample n_samples, or the rest
        state of a stopped run, or the first state past the bound of a diverged run (runs
        are frozen once they stop or diverge).
    stopped : ndarray of bool
        The run rests for good (``Trajectory.stopped``).
    stop_index : ndarray of int64
        First sample index from which the run rests for good; ``NOT_REACHED`` if not.
    diverged : ndarray of bool
        max(|x_j|, |v_j|/omega_loop) exceeded ``divergence_factor`` times the run's initial
        scale max(|x0|, |v0|/omega_loop, f0) (and of the held sample with delay=1), or
        became non-finite.
    diverge_index : ndarray of int64
        Sample index at which the bound was first exceeded; ``NOT_REACHED`` if never.
    divergence_bound : ndarray
        The bound [m] used for each run.
    integral : ndarray
        The controller's integral I_j = t_s sum_{i<=j} y_i [m s] at the final sample (the
        stop sample of a stopped run), as ``Trajectory.integral[-1]``.
    """

    system: SampledOscillator
    n_samples: int
    x: FloatArray
    v: FloatArray
    stopped: NDArray[np.bool_]
    stop_index: NDArray[np.int64]
    diverged: NDArray[np.bool_]
    diverge_index: NDArray[np.int64]
    divergence_bound: FloatArray
    integral: FloatArray | None = None

    @property
    def shape(self) -> tuple[int, ...]:
        return self.x.shape

    @property
    def bounded(self) -> NDArray[np.bool_]:
        """Runs that neither stopped nor diverged within n_samples."""
        return ~(self.stopped | self.diverged)

    @property
    def stop_time(self) -> FloatArray:
        """Time of the permanent stop [s]; ``inf`` where the run did not stop."""
        return np.where(self.stopped, self.stop_index * float(self.system.t_s), math.inf)


def __dir__() -> list[str]:
    return __all__
