"""The exact simulator over many initial conditions: ``simulate_batch`` and ``advance_periods``.

Both run the discrete-state evolution of ``simulate`` (the scalar core
``fricsym.core.period``: closed-form pieces, closed-form velocity zeros, the same stick
and snap tolerances, the same order of floating-point operations) on one of two engines,
picked by the one rule of ``fricsym.engines.choose``:

* ``engine="numpy"`` — ``fricsym.engines.numpy_engine``: a Python loop over sampling
  periods, numpy over runs (always available);
* ``engine="numba"`` — ``fricsym.engines.numba_engine``: the scalar core compiled with
  numba, one loop per run, a few runs interleaved (``lanes.LANES``, ``lanes.JUMP_LANES``;
  the optional ``fast`` extra; imported only on first use);
* ``engine="auto"`` (default) — numba when it is importable and the job has at least
  ``AUTO_NUMBA_MIN_STEPS`` nominal sample-steps (runs x n_samples), or numba has already
  run in this process; numpy otherwise: a small batch never loads numba.

Both engines equal ``simulate`` run by run to rounding, hence each other. Memory is
O(number of runs): only the final states and per-run flags are kept. No sympy here.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .._validation import check_bool, check_choice, check_initial, check_int, check_nonnegative, check_positive
from ..core.period import DIVERGENCE_FACTOR, MAX_PIECES, VariantConstants
from ..engines import numpy_engine
from ..engines.choose import (
    AUTO_NUMBA_MIN_STEPS,
    ENGINES,
    choose_engine,
    load_numba_engine,
    mark_numba_used,
    numba_available,
)
from ..engines.numpy_engine import step_period_array
from ..results import NOT_REACHED, BatchResult
from .exact import divergence_bound
from .system import Ramp, SampledOscillator, check_reference, check_system

__all__ = [
    "AUTO_NUMBA_MIN_STEPS",
    "DIVERGENCE_FACTOR",
    "ENGINES",
    "NOT_REACHED",
    "BatchResult",
    "advance_periods",
    "choose_engine",
    "numba_available",
    "simulate_batch",
    "step_period",
]

_NUMPY_CHUNK = 1 << 16  # runs per chunk of the numpy engine: its temporaries stay in cache


def step_period(
    x: ArrayLike, v: ArrayLike, f_u: ArrayLike, sys: SampledOscillator
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """One sampling period of ``sys`` under the held forces f_u [N], exactly, for arrays of states.

    The numpy engine's step (``numpy_engine.step_period_array``) for any b, k >= 0.

    Returns
    -------
    x_next, v_next : ndarray
        The states at the next sampling instant.
    """
    return step_period_array(x, v, f_u, sys.period_constants)


def _run(
    engine: str,
    sys: SampledOscillator,
    x: NDArray[np.float64],
    v: NDArray[np.float64],
    x_held: NDArray[np.float64],
    v_held: NDArray[np.float64],
    integral: NDArray[np.float64],
    k_p: NDArray[np.float64],
    k_d: NDArray[np.float64],
    bound: NDArray[np.float64],
    n_samples: int,
    decide: bool,
    stop_index: NDArray[np.int64],
    diverge_index: NDArray[np.int64],
    jumps: bool = True,
    vc: VariantConstants | None = None,
) -> None:
    """Run the chosen engine in place on flat float arrays (``k_p``, ``k_d``: per-run or 1-element;
    ``vc``: the variant constants with the reference, default the system's)."""
    pc = sys.period_constants
    vc = sys.variant_constants if vc is None else vc
    if engine == "numba":
        failures = load_numba_engine().run(
            x,
            v,
            x_held,
            v_held,
            integral,
            k_p,
            k_d,
            bound,
            n_samples,
            sys.delay,
            pc,
            vc,
            decide,
            stop_index,
            diverge_index,
            jumps=jumps,
        )
        mark_numba_used()
        if failures:
            raise RuntimeError(f"more than {MAX_PIECES} velocity zeros in one period for {sys!r}")
        return
    kp: float | NDArray[np.float64] = k_p if k_p.size > 1 else float(k_p[0])
    kd: float | NDArray[np.float64] = k_d if k_d.size > 1 else float(k_d[0])
    if not decide:
        out = numpy_engine.advance_arrays(x, v, x_held, v_held, integral, kp, kd, sys.delay, pc, vc, n_samples)
        # copies first: after one period with the delay the held sample *is* the input x
        for target, value in zip((x, v, x_held, v_held, integral), [np.array(o, copy=True) for o in out], strict=False):
            target[...] = value
        return
    omega_loop: float | NDArray[np.float64] = np.sqrt((k_p + sys.k) / sys.m) if k_p.size > 1 else sys.omega_loop
    for start in range(0, x.size, _NUMPY_CHUNK):
        chunk = slice(start, start + _NUMPY_CHUNK)  # basic slices are views: simulated in place
        numpy_engine.run_chunk(
            x[chunk],
            v[chunk],
            x_held[chunk],
            v_held[chunk],
            integral[chunk],
            kp if isinstance(kp, float) else kp[chunk],
            kd if isinstance(kd, float) else kd[chunk],
            sys.delay,
            pc,
            vc,
            bound[chunk],
            omega_loop if isinstance(omega_loop, float) else omega_loop[chunk],
            n_samples,
            stop_index[chunk],
            diverge_index[chunk],
            jumps=jumps,
        )


def _kernel_loaded(
    sys: SampledOscillator,
    k_p: NDArray[np.float64],
    k_d: NDArray[np.float64],
    decide: bool,
    jumps: bool,
    vc: VariantConstants | None = None,
) -> Callable[[], bool]:
    """For ``choose_engine``: whether the numba kernel of this job is loaded (asked only once numba has run)."""

    def loaded() -> bool:
        return load_numba_engine().kernel_loaded(
            sys.delay, sys.period_constants, sys.variant_constants if vc is None else vc, k_p, k_d, decide, jumps
        )

    return loaded


def _broadcast(names: Sequence[str], arrays: Sequence[ArrayLike]) -> tuple[tuple[int, ...], list[NDArray[np.float64]]]:
    try:
        broadcast = np.broadcast_arrays(*arrays)
    except ValueError:
        shapes = ", ".join(f"{n}: {np.shape(a)}" for n, a in zip(names, arrays, strict=False))
        raise ValueError(f"{', '.join(names)} must broadcast together, got shapes {shapes}") from None
    shape = broadcast[0].shape
    return shape, [np.array(a, dtype=float).ravel() for a in broadcast]


def simulate_batch(
    sys: SampledOscillator,
    x0: ArrayLike,
    v0: ArrayLike = 0.0,
    *,
    n_samples: int,
    reference: float | Ramp | None = None,
    x_prev: ArrayLike | None = None,
    v_prev: ArrayLike | None = None,
    divergence_factor: float = DIVERGENCE_FACTOR,
    engine: str = "auto",
    jumps: bool = True,
) -> BatchResult:
    """Exact simulation of many initial conditions at once (vectorised ``simulate``).

    Parameters
    ----------
    sys : SampledOscillator
        The system (any p, delay, b, k, k_d, and the variants f_S, k_i, latency, quantum;
        ``stopped`` as in ``simulate``).
    x0, v0 : array_like
        Initial positions [m] and velocities [m/s], broadcast against each other (and
        against x_prev, v_prev); all finite.
    n_samples : int
        Number of sampling periods, >= 0 (keyword-only, as everything after v0).
    reference : None, float or Ramp, optional
        The reference r_j of every run, as in ``simulate`` (default None: the target 0).
    x_prev, v_prev : array_like, optional
        With delay=1 (or a latency): the sample held on [0, t_s) (whose force acts on
        [0, tau)); default (x0, v0).
    divergence_factor : float, optional
        A run is frozen as diverged once max(|x_j|, |v_j|/omega_loop) exceeds
        divergence_factor * max(|x0|, |v0|/omega_loop, f0) (held sample included), > 0;
        default ``DIVERGENCE_FACTOR`` (1e3), as ``simulate``.
    engine : {"auto", "numpy", "numba"}, optional
        "numpy": vectorised over runs, Python loop over periods (always available);
        "numba": compiled loop per run (needs numba; ValueError otherwise); "auto": numba
        when importable and runs x n_samples >= ``AUTO_NUMBA_MIN_STEPS`` (or numba has
        already run in this process), else numpy. The engines agree with each other and
        with ``simulate`` to rounding.
    jumps : bool, optional
        Skip the sliding periods of each half cycle in closed form (``fricsym.core.jump``;
        both engines, the same generated kernels) where that is exact: no delay and no
        physical spring (k = 0), P or PD control to the target 0 without compensation and with
        the measured velocity, any damping, stiction f_S >= f_C (it acts
        only at rest, at a reversal sample, which a jump never skips), and enough samples
        per half cycle for a jump to pay (numba: ``MIN_HALF_CYCLE_SAMPLES`` = 20; numpy:
        ``NUMPY_MIN_HALF_CYCLE_SAMPLES`` = 8, its cost being per period for all runs). The
        cost of a run is then O(half cycles) instead of O(samples); stop and divergence
        indices are those of stepping, states agree to rounding (at most 2.6e-11 of
        max(|x|, f0) measured over 40 half cycles of random systems,
        ``tests/test_jumps.py``), and ``integral`` counts the skipped samples in closed form
        (2.0e-12 of t_s max(|x0|, f0) there). Other systems step every period.
        ``jumps=False`` always steps.

    Returns
    -------
    BatchResult
        Final states, stop/divergence flags and indices (``NOT_REACHED`` if none). Equal to
        ``simulate`` run by run (same operations; up to libm-vs-numpy ulps).

    Notes
    -----
    Memory is O(runs): 4 float states, the bound and 2 indices per run (about 56
    bytes), plus the numpy engine's temporaries for at most ``_NUMPY_CHUNK`` runs at a
    time.
    """
    check_system(sys)
    n_samples = check_int("n_samples", n_samples, 0)
    check_choice("engine", engine, ENGINES)
    x0, v0, x_held, v_held = check_initial(sys, x0, v0, x_prev, v_prev, scalar=False)
    shape, (x, v, x_held, v_held) = _broadcast(("x0", "v0", "x_prev", "v_prev"), (x0, v0, x_held, v_held))
    ramp = check_reference(reference)
    bound = np.asarray(divergence_bound(sys, divergence_factor, x, v, x_held, v_held, ramp), dtype=float)
    stop_index = np.full(x.shape, NOT_REACHED, dtype=np.int64)
    diverge_index = np.full(x.shape, NOT_REACHED, dtype=np.int64)
    jumps = check_bool("jumps", jumps)
    vc = sys.tracking_constants(ramp)
    engine = choose_engine(
        engine, x.size * n_samples, _kernel_loaded(sys, np.array([sys.k_p]), np.array([sys.k_d]), True, bool(jumps), vc)
    )
    integral = np.zeros_like(x)
    _run(
        engine,
        sys,
        x,
        v,
        x_held,
        v_held,
        integral,
        np.array([sys.k_p]),
        np.array([sys.k_d]),
        bound,
        n_samples,
        True,
        stop_index,
        diverge_index,
        jumps=bool(jumps),
        vc=vc,
    )
    stopped = stop_index != NOT_REACHED
    diverged = diverge_index != NOT_REACHED
    # the engines keep I_{j-1}, the integral before the sample they stopped at: add sample j
    y = x if sys.quantum == 0.0 else numpy_engine.quantise_array(x, sys.quantum)
    if ramp.velocity != 0.0:  # r_j at each run's last sample j
        last = np.where(stopped, stop_index, np.where(diverged, diverge_index, n_samples))
        y = y - (ramp.start + ramp.velocity * (last * sys.t_s))
    elif ramp.start != 0.0:
        y = y - ramp.start
    integral = integral + sys.t_s * y
    return BatchResult(
        system=sys,
        n_samples=n_samples,
        x=x.reshape(shape),
        v=v.reshape(shape),
        stopped=stopped.reshape(shape),
        stop_index=stop_index.reshape(shape),
        diverged=diverged.reshape(shape),
        diverge_index=diverge_index.reshape(shape),
        divergence_bound=bound.reshape(shape),
        integral=integral.reshape(shape),
    )


def advance_periods(
    sys: SampledOscillator,
    x: ArrayLike,
    v: ArrayLike,
    n_periods: int,
    *,
    x_held: ArrayLike | None = None,
    v_held: ArrayLike | None = None,
    k_p: ArrayLike | None = None,
    k_d: ArrayLike | None = None,
    engine: str = "auto",
    jumps: bool = True,
) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
    """Advance many states by n_periods sampling periods (no stop or divergence bookkeeping).

    The building block for searches that decide runs by their own tests (e.g. the
    escape region of ``fricsym.analysis``): the periods of ``simulate_batch``, with
    optional per-run gains so that many systems sharing (m, f_C, t_s, b, k) advance in
    one call. A run at rest inside its stick band stays put.

    Parameters
    ----------
    sys : SampledOscillator
        The reference system: m, f_C, t_s, b, k, delay, and the gains unless given.
    x, v : array_like
        Sampled states x_j [m], v_j [m/s], broadcast together (and with the rest).
    n_periods : int
        Number of periods, >= 0.
    x_held, v_held : array_like, optional
        With delay=1: the sample (x_{j-1}, v_{j-1}) held on the first period; default (x, v).
    k_p, k_d : array_like, optional
        Per-run proportional gain [N/m] (> 0) and derivative gain [N s/m] (>= 0); default
        the system's.
    engine : {"auto", "numpy", "numba"}, optional
        As in ``simulate_batch``.
    jumps : bool, optional
        As in ``simulate_batch``, on the numba engine (the numpy engine steps every period
        here); states agree with stepping to rounding.

    Returns
    -------
    x, v, x_held, v_held : ndarray
        New arrays of the broadcast shape: the states after n_periods periods (and the
        samples held over the next one, with delay=1).
    """
    check_system(sys)
    n_periods = check_int("n_periods", n_periods, 0)
    check_choice("engine", engine, ENGINES)
    jumps = check_bool("jumps", jumps)
    x, v, x_held, v_held = check_initial(sys, x, v, x_held, v_held, scalar=False, names=("x", "v", "x_held", "v_held"))
    k_p = np.array(sys.k_p) if k_p is None else np.asarray(check_positive("k_p", k_p), dtype=float)
    k_d = np.array(sys.k_d) if k_d is None else np.asarray(check_nonnegative("k_d", k_d), dtype=float)
    shape, (x, v, x_held, v_held, k_p, k_d) = _broadcast(
        ("x", "v", "x_held", "v_held", "k_p", "k_d"), (x, v, x_held, v_held, k_p, k_d)
    )
    if x.size == 0:  # no runs: the empty state of the broadcast shape (the engines index the first run)
        return x.reshape(shape), v.reshape(shape), x_held.reshape(shape), v_held.reshape(shape)
    engine = choose_engine(engine, x.size * n_periods, _kernel_loaded(sys, k_p, k_d, False, jumps))  # as _run
    if sys.k_i > 0.0:
        raise ValueError("advance_periods does not carry the integral state: use simulate_batch for k_i > 0")
    none = np.zeros(0, dtype=np.int64)
    _run(
        engine,
        sys,
        x,
        v,
        x_held,
        v_held,
        np.zeros_like(x),
        k_p,
        k_d,
        np.array([np.inf]),
        n_periods,
        False,
        none,
        none,
        jumps=jumps,
    )
    return x.reshape(shape), v.reshape(shape), x_held.reshape(shape), v_held.reshape(shape)
