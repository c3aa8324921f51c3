"""The exact simulator vectorised over many initial conditions.

``simulate_batch`` runs the same discrete-state evolution as ``simulate`` (module
``exact``: closed-form pieces, closed-form velocity zeros, the same stick and snap
tolerances, the same order of floating-point operations), with a Python loop over
sampling periods and numpy over runs. Memory is O(number of runs): only the final
states and per-run flags are kept.

The per-period step is one function per model class, so that it can be replaced by a
compiled or closed-form-jump version later:

* ``step_period_dry_mass`` — b = k = 0 (thesis Eq. 2.28): parabolic pieces, at most
  one velocity zero per period (the thesis' t* = -m v/(f_u - s f_C));
* ``step_period_linear`` — b > 0 or k > 0: exponential/sinusoidal pieces, any number of
  velocity zeros per period, processed until every run reaches the sampling instant.

Engines
-------
``engine="numpy"`` is the loop above (pure numpy, always available). ``engine="numba"``
runs the compiled kernels of ``_kernels`` (scalar ports of ``exact``: one loop per run,
16 runs interleaved, a decided run's lane taken by the next run); numba is optional
(the ``fast`` extra) and imported only on first use. ``engine="auto"`` (default) takes
numba when it is importable and the job has at least ``AUTO_NUMBA_MIN_STEPS`` nominal
sample-steps (runs x n_samples) or numba has already run in this process, numpy
otherwise: a small batch does not pay numba's start-up. Both engines equal ``simulate`` run by run to rounding, hence each other.

No sympy here.
"""
from __future__ import annotations

import functools
import importlib
import math
from dataclasses import dataclass

import numpy as np

from .._validation import as_float_array, check_choice, check_int, check_nonnegative, check_positive
from .exact import (
    SNAP_RTOL,
    STICK_RTOL,
    _check_initial,
    _check_system,
    _PieceConstants,
    first_velocity_zero_array,
    flow_coefficients_array,
)
from .system import SampledOscillator

__all__ = [
    "AUTO_NUMBA_MIN_STEPS",
    "DIVERGENCE_FACTOR",
    "ENGINES",
    "NOT_REACHED",
    "BatchResult",
    "advance_periods",
    "numba_available",
    "simulate_batch",
    "step_period_dry_mass",
    "step_period_linear",
]

DIVERGENCE_FACTOR = 1e3
"""Default: a run has diverged once max(|x|, |v|/omega_loop) > DIVERGENCE_FACTOR * its initial scale."""

NOT_REACHED = -1
"""Sentinel of ``BatchResult.stop_index`` / ``diverge_index`` for runs that did not stop / diverge."""

ENGINES = ("auto", "numpy", "numba")
"""Values of the ``engine`` keyword of ``simulate_batch`` and ``advance_periods``."""

AUTO_NUMBA_MIN_STEPS = 10_000_000
"""``engine="auto"`` takes numba from this many nominal sample-steps (runs x n_samples) on,
or for any size once a numba kernel has run in this process. The first numba call of a
process costs about 2 s even with numba's on-disk cache (numba's import and target
initialisation, which imports scipy.linalg) and about 10 s without it (compilation);
the numpy engine does 10^6-10^7 active sample-steps per second."""

_NUMPY_CHUNK = 1 << 16  # runs per chunk of the numpy engine: its temporaries stay in cache

# a stiff spring gives about omega_0 t_s/pi velocity zeros per period; this many means a bug
_MAX_PIECES_PER_PERIOD = 100_000


@dataclass(frozen=True, eq=False)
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
        The run rests for good (``simulate``'s ``Trajectory.stopped``).
    stop_index : ndarray of int
        First sample index from which the run rests for good; ``NOT_REACHED`` (-1) if not.
    diverged : ndarray of bool
        max(|x_j|, |v_j|/omega_loop) exceeded ``divergence_factor`` times the run's initial
        scale max(|x0|, |v0|/omega_loop, f0) (and of the held sample with delay=1), or
        became non-finite.
    diverge_index : ndarray of int
        Sample index at which the bound was first exceeded; ``NOT_REACHED`` (-1) if never.
    divergence_bound : ndarray
        The bound [m] used for each run.
    """

    system: SampledOscillator
    n_samples: int
    x: np.ndarray
    v: np.ndarray
    stopped: np.ndarray
    stop_index: np.ndarray
    diverged: np.ndarray
    diverge_index: np.ndarray
    divergence_bound: np.ndarray

    @property
    def shape(self) -> tuple:
        return self.x.shape

    @property
    def bounded(self) -> np.ndarray:
        """Runs that neither stopped nor diverged within n_samples."""
        return ~(self.stopped | self.diverged)


def _sticks(f_u, x, k, f_C):
    """Vectorised ``exact.sticks``: |f_u - k x| <= f_C + STICK_RTOL (f_C + |f_u| + |k x|)."""
    kx = k * x
    return np.abs(f_u - kx) <= f_C + STICK_RTOL * (f_C + np.abs(f_u) + np.abs(kx))


def step_period_dry_mass(x, v, f_u, m: float, f_C: float, t_s: float):
    """One sampling period of m x'' + f_C sgn(x') = f_u (b = k = 0), exactly, for arrays.

    Thesis Eqs. (2.30)-(2.33) with the discrete-state evolution of §2.3.2: at most one
    velocity zero, at t* = -m v/(f_u - s f_C) (when 0 < t* < t_s), followed by a stick
    (|f_u| <= f_C) or a reversal with s = sgn(f_u).

    Parameters
    ----------
    x, v : ndarray
        Sampled state (x_j [m], v_j [m/s]).
    f_u : ndarray
        Held force f_u,j [N].
    m, f_C, t_s : float
        Mass [kg], Coulomb force [N], sampling time [s].

    Returns
    -------
    x_next, v_next : ndarray
        The state at t_{j+1}; v_next is exactly 0 where the body is at rest.
    """
    snap = SNAP_RTOL * t_s
    at_rest = v == 0.0
    stays = at_rest & _sticks(f_u, x, 0.0, f_C)
    s = np.where(at_rest, np.sign(f_u), np.sign(v))
    c = (f_u - s * f_C) / m
    # t* = -v/c where the motion decelerates (v and c of opposite signs)
    decelerates = ~at_rest & (c != 0.0) & ((v > 0.0) != (c > 0.0))
    t_zero = np.full_like(x, np.inf)
    t_zero[decelerates] = -v[decelerates] / c[decelerates]
    whole = t_zero >= t_s - snap
    x_next = x + v * t_s + c * (0.5 * t_s * t_s)
    v_next = np.where(t_zero <= t_s + snap, 0.0, v + c * t_s)
    # a velocity zero inside the period: stick, or reverse and accelerate for the rest of it
    inner = ~whole & ~stays
    if inner.any():
        ti, xi, vi, ci, fi = t_zero[inner], x[inner], v[inner], c[inner], f_u[inner]
        x_zero = xi + vi * ti + ci * (0.5 * ti * ti)
        stuck = _sticks(fi, x_zero, 0.0, f_C)
        c_back = (fi - np.sign(fi) * f_C) / m
        remaining = t_s - ti
        x_next[inner] = np.where(stuck, x_zero, x_zero + c_back * (0.5 * remaining * remaining))
        v_next[inner] = np.where(stuck, 0.0, c_back * remaining)
    x_next[stays] = x[stays]
    v_next[stays] = 0.0
    return x_next, v_next


def step_period_linear(x, v, f_u, sys: SampledOscillator, consts: _PieceConstants | None = None):
    """One sampling period of m x'' + b x' + k x + f_C sgn(x') = f_u, exactly, for arrays.

    Every run is advanced piece by piece (closed-form exponential/sinusoidal pieces,
    closed-form first velocity zero, stick test with the held force) until it reaches
    the sampling instant; runs with more velocity zeros take more passes.

    Parameters
    ----------
    x, v, f_u : ndarray
        Sampled state (x_j [m], v_j [m/s]) and held force f_u,j [N].
    sys : SampledOscillator
        The system (any b, k >= 0).

    Returns
    -------
    x_next, v_next : ndarray
        The state at t_{j+1}.
    """
    consts = consts or _PieceConstants.of(sys)
    alpha, w2, beta2 = consts.alpha, consts.w2, consts.beta2
    t_s, m, k, f_C = sys.t_s, sys.m, sys.k, sys.f_C
    snap = SNAP_RTOL * t_s
    x = np.array(x, dtype=float)
    v = np.array(v, dtype=float)
    f_u = np.asarray(f_u, dtype=float)
    s = np.sign(v)
    elapsed = np.zeros_like(x)
    remaining = np.full_like(x, t_s)
    live = np.flatnonzero(np.ones(x.shape, dtype=bool))
    for _ in range(_MAX_PIECES_PER_PERIOD):
        if live.size == 0:
            return x, v
        xi, vi, si, fi = x[live], v[live], s[live], f_u[live]
        at_rest = si == 0.0
        vi[at_rest] = 0.0
        stays = at_rest & _sticks(fi, xi, k, f_C)
        v[live[stays]] = 0.0
        starts = at_rest & ~stays
        si[starts] = np.sign(fi[starts] - k * xi[starts])
        moving = ~stays
        live, xi, vi, si, fi = live[moving], xi[moving], vi[moving], si[moving], fi[moving]
        rem = remaining[live]
        c = (fi - si * f_C) / m - w2 * xi
        t_zero = first_velocity_zero_array(vi, c, alpha, beta2)
        # runs whose next velocity zero is beyond (or snaps onto) the sampling instant
        done = t_zero >= rem - snap
        tau = np.where(done, rem, t_zero)
        g, gp, big_g = flow_coefficients_array(alpha, w2, beta2, tau)
        x_new = xi + vi * g + c * big_g
        v_new = np.where(done & (t_zero > rem + snap), vi * gp + c * g, 0.0)
        x[live] = x_new
        v[live] = v_new
        cont = ~done
        live = live[cont]
        x_zero, f_zero = x_new[cont], fi[cont]
        elapsed[live] += t_zero[cont]
        remaining[live] = t_s - elapsed[live]
        stuck = _sticks(f_zero, x_zero, k, f_C)
        s[live] = np.where(stuck, 0.0, np.sign(f_zero - k * x_zero))
    raise RuntimeError(f"more than {_MAX_PIECES_PER_PERIOD} velocity zeros in one period for {sys!r}")


@functools.lru_cache(maxsize=None)
def _load_kernels():
    """The compiled kernels module, or None when numba cannot be imported (first use only)."""
    try:
        return importlib.import_module(f"{__package__}._kernels")
    except ImportError:
        return None


def numba_available() -> bool:
    """True when the ``numba`` engine can be used (numba importable); imports it on first call."""
    return _load_kernels() is not None


def _choose_engine(engine, nominal_steps: int) -> str:
    engine = check_choice("engine", engine, ENGINES)
    if engine == "numba":
        if _load_kernels() is None:
            raise ValueError("engine='numba' needs numba (the optional 'fast' extra: pip install numba); "
                             "engine='numpy' or 'auto' work without it")
        return "numba"
    if engine == "auto" and (_numba_warm or nominal_steps >= AUTO_NUMBA_MIN_STEPS) and _load_kernels() is not None:
        return "numba"
    return "numpy"


_numba_warm = False  # set once a numba kernel has run: later calls cost nothing extra


def _warmed(result):
    global _numba_warm
    _numba_warm = True
    return result


def _kernel_constants(sys: SampledOscillator):
    consts = _PieceConstants.of(sys)
    return (float(sys.m), float(sys.f_C), float(sys.k), float(sys.t_s),
            float(consts.alpha), float(consts.w2), float(consts.beta2))


def _run_numba(sys, x, v, x_held, v_held, bound, n_samples, stop_index, diverge_index):
    kernels = _load_kernels()
    k_p, k_d = np.array([sys.k_p]), np.array([sys.k_d])
    if sys.delay == 0 and not sys.has_linear_terms:  # the thesis' Eq. (2.28) loop: the lean kernel
        failures = _warmed(kernels.simulate_runs_dry(x, v, k_p, k_d, bound, n_samples, float(sys.m),
                                                     float(sys.f_C), float(sys.t_s), stop_index, diverge_index))
    else:
        failures = _warmed(kernels.simulate_runs(
            x, v, x_held, v_held, k_p, k_d, bound, n_samples, sys.delay,
            *_kernel_constants(sys), stop_index, diverge_index))
    if failures:
        raise RuntimeError(f"more than {kernels.MAX_PIECES_PER_PERIOD} velocity zeros in one period "
                           f"for {sys!r}")


def _run_numpy(sys, x, v, x_held, v_held, bound, n_samples, stop_index, diverge_index):
    """The numpy engine on one chunk of runs: every array is updated in place."""
    omega_loop = sys.omega_loop
    consts = _PieceConstants.of(sys)
    active = np.arange(x.shape[0])
    for j in range(n_samples + 1):
        xa, va = x[active], v[active]
        # step 4 of the discrete-state evolution: rest for good from sample j
        fixed = (va == 0.0) & _sticks(-sys.k_p * xa - sys.k_d * 0.0, xa, sys.k, sys.f_C)
        if sys.delay == 1:
            fixed &= _sticks(-sys.k_p * x_held[active] - sys.k_d * v_held[active], xa, sys.k, sys.f_C)
        stop_index[active[fixed]] = j
        active = active[~fixed]
        if j == n_samples or active.size == 0:
            break
        xa, va = x[active], v[active]
        if sys.delay == 0:
            f_u = -sys.k_p * xa - sys.k_d * va
        else:
            f_u = -sys.k_p * x_held[active] - sys.k_d * v_held[active]
            x_held[active], v_held[active] = xa, va
        if consts.trivial:
            x_next, v_next = step_period_dry_mass(xa, va, f_u, sys.m, sys.f_C, sys.t_s)
        else:
            x_next, v_next = step_period_linear(xa, va, f_u, sys, consts)
        x[active], v[active] = x_next, v_next
        with np.errstate(invalid="ignore"):
            escaped = ~(np.maximum(np.abs(x_next), np.abs(v_next) / omega_loop) <= bound[active])
        diverge_index[active[escaped]] = j + 1
        active = active[~escaped]


def simulate_batch(sys: SampledOscillator, x0, v0=0.0, *, n_samples, x_prev=None, v_prev=None,
                   divergence_factor=DIVERGENCE_FACTOR, engine="auto") -> BatchResult:
    """Exact simulation of many initial conditions at once (vectorised ``simulate``).

    Parameters
    ----------
    sys : SampledOscillator
        The system (any p, delay, b, k, k_d).
    x0, v0 : array_like
        Initial positions [m] and velocities [m/s], broadcast against each other (and
        against x_prev, v_prev); all finite.
    n_samples : int
        Number of sampling periods, >= 0.
    x_prev, v_prev : array_like, optional
        With delay=1: the sample held on [0, t_s); default (x0, v0).
    divergence_factor : float, optional
        A run is frozen as diverged once max(|x_j|, |v_j|/omega_loop) exceeds
        divergence_factor * max(|x0|, |v0|/omega_loop, f0) (held sample included), > 0.
    engine : {"auto", "numpy", "numba"}, optional
        "numpy": vectorised over runs, Python loop over periods (always available);
        "numba": compiled loop per run (needs numba; ValueError otherwise); "auto": numba
        when importable and runs x n_samples >= ``AUTO_NUMBA_MIN_STEPS`` (or numba has
        already run in this process), else numpy.
        The engines agree with each other and with ``simulate`` to rounding.

    Returns
    -------
    BatchResult
        Final states, stop/divergence flags and indices (``NOT_REACHED`` = -1 if none).
        Equal to ``simulate`` run by run (same operations; up to libm-vs-numpy ulps).

    Notes
    -----
    Memory is O(runs): 4 float states, the bound and 2 indices per run (about 56
    bytes), plus the numpy engine's temporaries for at most ``_NUMPY_CHUNK`` runs at a
    time.
    """
    _check_system(sys)
    n_samples = check_int("n_samples", n_samples, 0)
    divergence_factor = check_positive("divergence_factor", divergence_factor)
    if not isinstance(divergence_factor, float):
        raise ValueError("divergence_factor must be a single number")
    check_choice("engine", engine, ENGINES)
    x0, v0, x_held, v_held = _check_initial(sys, x0, v0, x_prev, v_prev, scalar=False)
    try:
        arrays = np.broadcast_arrays(x0, v0, x_held, v_held)
    except ValueError:
        shapes = ", ".join(f"{n}: {np.shape(a)}" for n, a in zip(("x0", "v0", "x_prev", "v_prev"),
                                                                 (x0, v0, x_held, v_held)))
        raise ValueError(f"x0, v0, x_prev and v_prev must broadcast together, got shapes {shapes}") from None
    x0, v0, x_held, v_held = (np.array(a, dtype=float) for a in arrays)
    shape = x0.shape
    x, v, x_held, v_held = (np.ascontiguousarray(a).ravel() for a in (x0, v0, x_held, v_held))
    omega_loop = sys.omega_loop
    scale = np.maximum(np.abs(x), np.abs(v) / omega_loop)
    np.maximum(scale, sys.f0, out=scale)
    if sys.delay == 1:
        np.maximum(scale, np.abs(x_held), out=scale)
        np.maximum(scale, np.abs(v_held) / omega_loop, out=scale)
    bound = divergence_factor * scale
    stop_index = np.full(x.shape, NOT_REACHED, dtype=np.int64)
    diverge_index = np.full(x.shape, NOT_REACHED, dtype=np.int64)
    if _choose_engine(engine, x.size * n_samples) == "numba":
        _run_numba(sys, x, v, x_held, v_held, bound, n_samples, stop_index, diverge_index)
    else:
        for start in range(0, x.size, _NUMPY_CHUNK):
            chunk = slice(start, start + _NUMPY_CHUNK)
            # basic slices are views: the chunk is simulated in place
            _run_numpy(sys, x[chunk], v[chunk], x_held[chunk], v_held[chunk], bound[chunk], n_samples,
                       stop_index[chunk], diverge_index[chunk])
    stopped = stop_index != NOT_REACHED
    diverged = diverge_index != NOT_REACHED
    return BatchResult(
        system=sys, n_samples=n_samples,
        x=x.reshape(shape), v=v.reshape(shape),
        stopped=stopped.reshape(shape), stop_index=stop_index.reshape(shape),
        diverged=diverged.reshape(shape), diverge_index=diverge_index.reshape(shape),
        divergence_bound=bound.reshape(shape),
    )


def advance_periods(sys: SampledOscillator, x, v, n_periods, *, x_held=None, v_held=None,
                    k_p=None, k_d=None, engine="auto"):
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

    Returns
    -------
    x, v, x_held, v_held : ndarray
        New arrays of the broadcast shape: the states after n_periods periods (and the
        samples held over the next one, with delay=1).
    """
    _check_system(sys)
    n_periods = check_int("n_periods", n_periods, 0)
    check_choice("engine", engine, ENGINES)
    x = as_float_array("x", x)
    v = as_float_array("v", v)
    if sys.delay == 0 and (x_held is not None or v_held is not None):
        raise ValueError("x_held and v_held are the held sample and need delay=1; "
                         f"this system has delay={sys.delay}")
    x_held = x if x_held is None else as_float_array("x_held", x_held)
    v_held = v if v_held is None else as_float_array("v_held", v_held)
    k_p = np.array(sys.k_p) if k_p is None else check_positive("k_p", k_p)
    k_d = np.array(sys.k_d) if k_d is None else check_nonnegative("k_d", k_d)
    try:
        arrays = np.broadcast_arrays(x, v, x_held, v_held, np.asarray(k_p, float), np.asarray(k_d, float))
    except ValueError:
        raise ValueError("x, v, x_held, v_held, k_p and k_d must broadcast together, got shapes "
                         f"{[np.shape(a) for a in (x, v, x_held, v_held, k_p, k_d)]}") from None
    shape = arrays[0].shape
    x, v, x_held, v_held, k_p, k_d = (np.array(a, dtype=float).ravel() for a in arrays)
    if _choose_engine(engine, x.size * n_periods) == "numba":
        kernels = _load_kernels()
        failures = _warmed(kernels.advance_runs(x, v, x_held, v_held, k_p, k_d, n_periods, sys.delay,
                                                *_kernel_constants(sys)))
        if failures:
            raise RuntimeError(f"more than {kernels.MAX_PIECES_PER_PERIOD} velocity zeros in one period "
                               f"for {sys!r}")
    else:
        consts = _PieceConstants.of(sys)
        for _ in range(n_periods):
            if sys.delay == 0:
                f_u = -k_p * x - k_d * v
            else:
                f_u = -k_p * x_held - k_d * v_held
                x_held, v_held = x, v
            if consts.trivial:
                x, v = step_period_dry_mass(x, v, f_u, sys.m, sys.f_C, sys.t_s)
            else:
                x, v = step_period_linear(x, v, f_u, sys, consts)
    return tuple(a.reshape(shape) for a in (x, v, x_held, v_held))
