"""Boundaries and stability charts of the sampled oscillator, computed on the exact simulator.

The formulas of §3.3 (peak map), §3.2.2 (passivity) and Ch. 5 are approximations; the
functions here give the *true* answers of the exact discrete-state evolution (the
periods of ``fricsym.simulation.batch.advance_periods``, i.e. the same operations as
``fs.simulate`` and ``fs.simulate_batch``, on its numpy or compiled numba engine),
vectorised over initial conditions, over bisection candidates and over many gains at
once. numpy only: no sympy, no formulas.

How a run is decided
--------------------
Every run is advanced sample by sample until it is decided:

* **stopped** (``STOPPED``): v_j = 0 and the state is a fixed point of the loop (every
  force still to come passes the stick test; step 4 of the discrete-state evolution,
  exactly the test of ``fs.simulate``);
* **diverged** (``DIVERGED``): it has left the *escape region* |u^T z_j| > R, from which
  no motion can come back (below);
* **undecided** (``UNDECIDED``): neither within the horizon.

The escape region is a proof, not a threshold. Write the loop as z_{j+1} = M z_j − e_j,
where M is the frictionless sampled loop (W of Thesis Eq. 2.35 for b = k = 0 without
delay; the 4x4 companion form (x_j, v_j, x_{j-1}, v_{j-1}) with the unit delay; any b, k,
k_d) and e_j collects the friction force F(t) over the period. |F| <= f_C at all times
(sliding or stuck), so e_j lies in a box |e_x| <= (f_C/m) int_0^t_s |g|,
|e_v| <= (f_C/m) int_0^t_s |g'| (g the impulse response of m x'' + b x' + k x). For a left
eigenvector u of M with eigenvalue |lambda| > 1, y_j = u^T z_j obeys
|y_{j+1}| >= |lambda| |y_j| - |u^T e_j|, so once |y_j| > R = max|u^T e|/(|lambda| - 1) the
distance |y_j| - R grows at least like |lambda|^j: the motion never comes to rest. R is
small (about 1.6 x0_crit for small p without delay), so diverging runs are decided
within a few cycles of leaving the limit cycle, without an arbitrary growth factor.

Horizon. A run started at a relative distance eps from an unstable limit cycle departs
from it like eps |lambda|^j (the growth per sample; q = |lambda|^(pi/theta) per half
cycle), and is decided after about ln(1/eps)/ln|lambda| samples on either side. The
default horizon is 2 ln(1e12)/ln|lambda| + 64 samples (capped at ``MAX_HORIZON``), i.e.
twice what a run 1e-12 from the boundary needs; runs are stepped only until decided
(so the horizon costs nothing for runs that decide early), and a run still undecided at
the horizon lies within rounding of the boundary or on a bounded motion that does not
come to rest, and is counted as *not at rest* by the boundary search.
"""
from __future__ import annotations

import math
import warnings
from dataclasses import dataclass, field
from typing import NamedTuple

import numpy as np

from . import _validation as V
from .simulation.batch import AUTO_NUMBA_MIN_STEPS, ENGINES, advance_periods, numba_available
from .simulation.exact import STICK_RTOL, flow_coefficients, flow_coefficients_array
from .simulation.system import SampledOscillator

__all__ = [
    "STOPPED", "DIVERGED", "UNDECIDED", "MAX_HORIZON",
    "BoundarySearch", "StabilityChart", "BasinOfAttraction",
    "critical_initial_position", "critical_initial_position_many",
    "stability_chart", "basin_of_attraction", "escape_radius", "stop_boundary",
]

STOPPED = 1
"""Outcome code: the run rests for good (thesis §2.3.2, step 4)."""
DIVERGED = -1
"""Outcome code: the run has entered the escape region and grows without bound."""
UNDECIDED = 0
"""Outcome code: neither within the horizon."""

MAX_HORIZON = 400_000
"""Largest default horizon [samples]; p = 1e-3 needs about 2.2e5 (2 ln(1e12)/ln|lambda|)."""

_SCAN_POINTS = 64        # default number of x0 in the first scan
_SECTION_POINTS = 31     # candidates per k-section step: the bracket shrinks 32-fold per batch
_CHECK_EVERY = {"numpy": 16, "numba": 64}  # samples between the stop/escape tests (both are absorbing)
_RADIUS_MARGIN = 1.02    # on R: covers the quadrature of int |g| and the simulator's snap tolerance
_TOP_MARGIN = 1.05       # the top of the scan lies this far inside the escape region
_HORIZON_DECADES = 12.0  # the default horizon serves runs down to 1e-12 from the boundary
_QUADRATURE_POINTS = 4097


# --------------------------------------------------------------------------- linear part
def _one_period_flow(ref: SampledOscillator):
    """(A, B, E_x, E_v): z_{j+1} = A z_j + B f_u - e, |e_x| <= E_x, |e_v| <= E_v (one period)."""
    m, b, k, t_s = ref.m, ref.b, ref.k, ref.t_s
    alpha, w2 = b / (2.0 * m), k / m
    omega0 = math.sqrt(w2)
    beta2 = (alpha - omega0) * (alpha + omega0)
    g, gp, big_g = flow_coefficients(alpha, w2, beta2, t_s)
    A = np.array([[1.0 - w2 * big_g, g], [-w2 * g, gp]])
    B = np.array([big_g / m, g / m])
    if b == 0.0 and k == 0.0:
        int_g, int_gp = 0.5 * t_s * t_s, t_s  # g(tau) = tau, g'(tau) = 1
    else:
        tau = np.linspace(0.0, t_s, _QUADRATURE_POINTS)
        g_tau, gp_tau, _ = flow_coefficients_array(alpha, w2, beta2, tau)
        int_g, int_gp = np.trapezoid(np.abs(g_tau), tau), np.trapezoid(np.abs(gp_tau), tau)
    return A, B, ref.f_C * int_g / m, ref.f_C * int_gp / m


def _loop_matrices(ref, delay, k_p, k_d):
    """Frictionless loop matrices M, shape (n, dim, dim), for gains k_p[i], k_d[i]."""
    A, B, e_x, e_v = _one_period_flow(ref)
    gains = np.stack([k_p, k_d], axis=-1)                # (n, 2)
    feedback = -B[None, :, None] * gains[:, None, :]     # B (-k_p, -k_d): (n, 2, 2)
    n = k_p.shape[0]
    if delay == 0:
        M = A[None] + feedback
    else:
        M = np.zeros((n, 4, 4))
        M[:, :2, :2] = A
        M[:, :2, 2:] = feedback
        M[:, 2, 0] = M[:, 3, 1] = 1.0
    return M, e_x, e_v


class _Escape(NamedTuple):
    u: np.ndarray        # (n, dim) complex left eigenvectors of the dominant eigenvalue
    radius: np.ndarray   # (n,) R; inf where |lambda| <= 1
    modulus: np.ndarray  # (n,) |lambda| of the dominant eigenvalue


def _escape(ref, delay, k_p, k_d) -> _Escape:
    M, e_x, e_v = _loop_matrices(ref, delay, k_p, k_d)
    eigenvalues, vectors = np.linalg.eig(np.swapaxes(M, -1, -2))  # u^T M = lambda u^T
    dominant = np.argmax(np.abs(eigenvalues), axis=-1)
    rows = np.arange(M.shape[0])
    modulus = np.abs(eigenvalues[rows, dominant])
    u = vectors[rows, :, dominant]
    with np.errstate(divide="ignore"):
        radius = np.where(modulus > 1.0,
                          _RADIUS_MARGIN * (np.abs(u[:, 0]) * e_x + np.abs(u[:, 1]) * e_v)
                          / np.maximum(modulus - 1.0, 1e-300), np.inf)
    return _Escape(u, radius, modulus)


def escape_radius(sys):
    """The escape region of a system: (u, R, |lambda|) with |u^T z| > R => no rest, ever.

    z = (x, v) without delay and (x_j, v_j, x_{j-1}, v_{j-1}) with the unit delay; u is the
    left eigenvector of the dominant eigenvalue lambda of the frictionless loop matrix and
    R = max|u^T e|/(|lambda| - 1) over the friction box e (module docstring; derived here
    for §3.3). R = inf when |lambda| <= 1 (no motion can grow without bound).

    Parameters
    ----------
    sys : SampledOscillator
        Any system with f_C > 0.

    Returns
    -------
    u : ndarray of complex, shape (2,) or (4,)
    R : float
        Escape radius, in the units of u^T z.
    modulus : float
        |lambda| [1] (sqrt(1 + p/2) for b = k = k_d = 0 without delay).
    """
    _check_sys(sys)
    esc = _escape(sys, sys.delay, np.array([sys.k_p]), np.array([sys.k_d]))
    return esc.u[0], float(esc.radius[0]), float(esc.modulus[0])


def _needed_horizon(modulus):
    """2 ln(1e12)/ln|lambda| + 64 samples: what runs 1e-12 from the boundary need (docstring)."""
    with np.errstate(divide="ignore"):
        log_growth = np.abs(np.log(np.asarray(modulus, dtype=float)))
        return np.where(log_growth > 0.0, 2.0 * _HORIZON_DECADES * math.log(10.0) / log_growth + 64.0, np.inf)


def _default_horizon(modulus):
    """The needed horizon, capped at MAX_HORIZON (module docstring)."""
    return np.minimum(np.ceil(_needed_horizon(modulus)), MAX_HORIZON).astype(np.int64)


def _warn_if_horizon_short(groups, n_undecided):
    """Warn where runs reached a horizon shorter than the growth |lambda| needs to decide them.

    Undecided runs count as *not at rest*, so there the boundary found may be too low (a
    lower bound): near the Neimark-Sacker boundary |lambda| -> 1 and the needed horizon
    exceeds MAX_HORIZON (or a caller's n_samples).
    """
    needed = _needed_horizon(groups.esc.modulus)
    short = (n_undecided > 0) & (groups.horizon < needed)
    if np.any(short):
        i = int(np.flatnonzero(short)[0])
        warnings.warn(
            f"critical_initial_position: {int(n_undecided[i])} runs reached the horizon of "
            f"{int(groups.horizon[i])} samples undecided (k_p={float(groups.k_p[i])!r}: growth |lambda| = "
            f"{float(groups.esc.modulus[i]):.8g} per sample needs about {float(needed[i]):.3g} samples "
            "to decide runs near the boundary); the result may be too low (a lower bound). Pass a "
            "larger n_samples to decide them.", RuntimeWarning, stacklevel=3)


# --------------------------------------------------------------------------- the stepper
def _sticks(f_u, x, k, f_C):
    """``exact.sticks`` over arrays: |f_u - k x| <= f_C + STICK_RTOL (f_C + |f_u| + |k x|)."""
    kx = k * x
    return np.abs(f_u - kx) <= f_C + STICK_RTOL * (f_C + np.abs(f_u) + np.abs(kx))


@dataclass
class _Runs:
    """Per-run arrays for :func:`_evolve` (all shape (n,); u has shape (n, dim))."""

    x: np.ndarray
    v: np.ndarray
    x_held: np.ndarray
    v_held: np.ndarray
    k_p: np.ndarray
    k_d: np.ndarray
    u: np.ndarray
    radius: np.ndarray
    horizon: np.ndarray
    group: np.ndarray | None = None  # for pruning: runs of one bracket share a group ...
    rank: np.ndarray | None = None   # ... and are ordered by rank (increasing x0)


def _engine(engine, n_runs, horizon):
    """The engine of ``advance_periods`` for a job of n_runs runs up to ``horizon`` samples.

    ``"auto"`` takes numba (when importable) for jobs of at least AUTO_NUMBA_MIN_STEPS
    nominal sample-steps, where its start-up (about 2 s once per process) pays off.
    """
    engine = V.check_choice("engine", engine, ENGINES)
    if engine == "auto":
        nominal = n_runs * float(np.max(horizon, initial=0))
        engine = "numba" if nominal >= AUTO_NUMBA_MIN_STEPS and numba_available() else "numpy"
    return engine


def _evolve(ref: SampledOscillator, delay: int, runs: _Runs, n_groups: int = 0, engine: str = "auto"):
    """Step every run until it stops, escapes or reaches its horizon.

    The periods are ``fricsym.simulation.batch.advance_periods`` (the simulator's exact
    steps, per-run gains); the tests between them are the module docstring's. With
    ``runs.group`` given, a run is dropped as soon as a run of lower rank in its group
    has failed to come to rest (escaped or reached the horizon): a bracket search only
    needs the first failure in each group. Returns (outcome, decided_at, capped): outcome
    codes, the sample index at which each was decided (-1 if dropped/undecided; known to
    within the test interval), and whether the run reached its horizon.
    """
    n = runs.x.shape[0]
    outcome = np.full(n, UNDECIDED, dtype=np.int8)
    decided_at = np.full(n, -1, dtype=np.int64)
    capped = np.zeros(n, dtype=bool)
    prune = runs.group is not None
    first_failure = np.full(max(n_groups, 1), np.iinfo(np.int64).max, dtype=np.int64)
    ids = np.arange(n)
    x, v, xh, vh = (np.array(a, dtype=float) for a in (runs.x, runs.v, runs.x_held, runs.v_held))
    kp, kd, u, radius, horizon = runs.k_p, runs.k_d, runs.u, runs.radius, runs.horizon
    group, rank = runs.group, runs.rank
    engine = _engine(engine, n, horizon)
    check_every = _CHECK_EVERY[engine]
    f_C, k = ref.f_C, ref.k
    j = 0
    while ids.size:
        rest = (v == 0.0) & _sticks(-kp * x, x, k, f_C)
        if delay:
            rest &= _sticks(-kp * xh - kd * vh, x, k, f_C)
            y = u[:, 0] * x + u[:, 1] * v + u[:, 2] * xh + u[:, 3] * vh
        else:
            y = u[:, 0] * x + u[:, 1] * v
        with np.errstate(invalid="ignore", over="ignore"):
            escaped = ~(np.abs(y) <= radius) & ~rest
        at_horizon = ~(rest | escaped) & (j >= horizon)
        outcome[ids[rest]] = STOPPED
        outcome[ids[escaped]] = DIVERGED
        decided_at[ids[rest | escaped]] = j
        capped[ids[at_horizon]] = True
        keep = ~(rest | escaped | at_horizon)
        if prune:
            failed = escaped | at_horizon
            if failed.any():
                np.minimum.at(first_failure, group[failed], rank[failed])
            keep &= rank < first_failure[group]
        if not keep.all():
            ids, x, v, xh, vh, kp, kd, u, radius, horizon = (
                a[keep] for a in (ids, x, v, xh, vh, kp, kd, u, radius, horizon))
            if prune:
                group, rank = group[keep], rank[keep]
            if ids.size == 0:
                break
        # both outcomes are absorbing (a resting run stays put, |y| - R only grows), so
        # testing every few samples only delays the bookkeeping, never changes a verdict
        steps = int(min(check_every, max(1, horizon.max() - j)))
        if delay:
            x, v, xh, vh = advance_periods(ref, x, v, steps, x_held=xh, v_held=vh, k_p=kp, k_d=kd, engine=engine)
        else:
            x, v, _, _ = advance_periods(ref, x, v, steps, k_p=kp, k_d=kd, engine=engine)
        j += steps
    return outcome, decided_at, capped


# --------------------------------------------------------------------------- boundary search
@dataclass(frozen=True, eq=False)
class BoundarySearch:
    """Result of a boundary search with ``return_details=True`` (``float(result)`` is x0_crit).

    Attributes
    ----------
    x0_crit : float
        The boundary: midpoint of ``bracket`` [m] (in units of f0 for the ``_many``
        variant); ``inf`` when no scanned x0 fails to come to rest.
    bracket : tuple of float
        (lo, hi): lo comes to rest, hi does not, (hi - lo) <= rtol hi.
    scan_x0, scan_outcome : ndarray
        A fine scan (4 n_scan points from x_min to about twice the distance x0_crit - x_min
        above it, every point decided) and its outcome codes.
    is_interval : bool
        False when some scanned x0 above the boundary comes to rest again: the set of
        stopping x0 is not an interval (it happens for p > 4, e.g. p = 10).
    largest_stopping_x0 : float
        Largest scanned x0 that comes to rest.
    escape_radius : float
        R of :func:`escape_radius`.
    growth : float
        |lambda|, growth of the frictionless loop per sample.
    horizon : int
        Horizon used [samples].
    n_undecided : int
        Runs of the search that reached the horizon (counted as not at rest).
    iterations : int
        k-section batches after the first scan.
    """

    x0_crit: float
    bracket: tuple
    scan_x0: np.ndarray = field(repr=False)
    scan_outcome: np.ndarray = field(repr=False)
    is_interval: bool
    largest_stopping_x0: float
    escape_radius: float
    growth: float
    horizon: int
    n_undecided: int
    iterations: int

    def __float__(self) -> float:
        return float(self.x0_crit)


def _scan_top(esc: _Escape, delay, v0, x_min):
    """Smallest x0 >= x_min beyond which every start lies in the escape region (times a margin)."""
    u = esc.u
    a = u[:, 0] + (u[:, 2] if delay else 0.0)
    c = v0 * (u[:, 1] + (u[:, 3] if delay else 0.0))
    target = _TOP_MARGIN * esc.radius
    # |a x + c| = target: |a|^2 x^2 + 2 Re(a conj c) x + |c|^2 - target^2 = 0, the larger root
    aa, ac, cc = np.abs(a) ** 2, np.real(a * np.conj(c)), np.abs(c) ** 2
    with np.errstate(invalid="ignore", over="ignore"):
        disc = ac * ac - aa * (cc - target * target)
        root = (-ac + np.sqrt(np.maximum(disc, 0.0))) / aa
    root = np.where(disc < 0.0, x_min, root)  # every x0 already escapes
    return np.maximum(root, x_min)


class _Groups:
    """Many systems sharing one reference (m, f_C, t_s, b, k): gains and escape data per group."""

    def __init__(self, ref, k_p, k_d, v0, horizon, engine):
        self.ref, self.delay, self.k_p, self.k_d, self.engine = ref, ref.delay, k_p, k_d, engine
        self.v0 = np.broadcast_to(np.asarray(v0, dtype=float), k_p.shape)
        self.esc = _escape(ref, ref.delay, k_p, k_d)
        self.horizon = (_default_horizon(self.esc.modulus) if horizon is None
                        else np.full(k_p.shape, horizon, dtype=np.int64))
        # one engine for the whole search, chosen on its largest batch (the scan)
        self.engine = _engine(engine, k_p.shape[0] * _SCAN_POINTS, self.horizon)

    def run(self, group_ids, candidates, prune):
        """Outcomes (g, width) of starts candidates[i] (v0 of the group) for groups group_ids[i]."""
        g, width = candidates.shape
        local = np.repeat(np.arange(g), width)
        sel = group_ids[local]
        x0 = candidates.ravel().astype(float)
        v0 = self.v0[sel].astype(float)
        runs = _Runs(x=x0, v=v0, x_held=x0.copy(), v_held=v0.copy(), k_p=self.k_p[sel], k_d=self.k_d[sel],
                     u=self.esc.u[sel], radius=self.esc.radius[sel], horizon=self.horizon[sel],
                     group=local if prune else None, rank=np.tile(np.arange(width), g) if prune else None)
        outcome, _, capped = _evolve(self.ref, self.delay, runs, n_groups=g, engine=self.engine)
        return outcome.reshape(g, width), capped.reshape(g, width)


def _first_failure(outcome, capped):
    """Index of the first run per row that does not come to rest (-1 if none)."""
    failed = (outcome == DIVERGED) | capped
    return np.where(failed.any(axis=1), np.argmax(failed, axis=1), -1)


def _search(groups: _Groups, x_min, x_max, *, rtol, n_scan):
    """Scan, then k-section of the first bracket, for every group at once.

    Returns (x0_crit, lo, hi, iterations, n_undecided), arrays over groups.
    """
    n_groups = groups.k_p.shape[0]
    lo = np.array(np.broadcast_to(x_min, (n_groups,)), dtype=float)
    hi = np.full(n_groups, np.inf)
    if x_max is None:
        top = _scan_top(groups.esc, groups.delay, groups.v0, lo)
        # a loop that cannot grow has no escape region: no motion diverges (result inf)
        ids = np.flatnonzero(groups.esc.modulus > 1.0)
    else:
        top = np.array(np.broadcast_to(x_max, (n_groups,)), dtype=float)
        ids = np.arange(n_groups)
    n_undecided = np.zeros(n_groups, dtype=np.int64)
    iterations = np.zeros(n_groups, dtype=np.int64)
    if ids.size:
        candidates = lo[ids, None] + (top[ids] - lo[ids])[:, None] * np.linspace(0.0, 1.0, n_scan)
        outcome, capped = groups.run(ids, candidates, prune=True)
        n_undecided[ids] += capped.sum(axis=1)
        first = _first_failure(outcome, capped)
        rows = np.flatnonzero(first >= 0)
        hi[ids[rows]] = candidates[rows, first[rows]]
        lo[ids[rows]] = candidates[rows, np.maximum(first[rows] - 1, 0)]
    interior = np.arange(1, _SECTION_POINTS + 1) / (_SECTION_POINTS + 1)
    while True:
        ids = np.flatnonzero(np.isfinite(hi) & (hi - lo > rtol * hi))
        if ids.size == 0:
            break
        candidates = lo[ids, None] + (hi[ids] - lo[ids])[:, None] * interior
        outcome, capped = groups.run(ids, candidates, prune=True)
        n_undecided[ids] += capped.sum(axis=1)
        first = _first_failure(outcome, capped)
        rows = np.arange(ids.size)
        new_hi = np.where(first < 0, hi[ids], candidates[rows, np.maximum(first, 0)])
        below = np.where(first < 0, _SECTION_POINTS - 1, first - 1)
        new_lo = np.where(below >= 0, candidates[rows, np.maximum(below, 0)], lo[ids])
        lo[ids], hi[ids] = new_lo, new_hi
        iterations[ids] += 1
    x0_crit = np.where(np.isfinite(hi), 0.5 * (lo + hi), np.inf)
    return x0_crit, lo, hi, iterations, n_undecided


def _detail_results(groups, x_min, x_max, result, n_scan, scale):
    """BoundarySearch per group: a fine unpruned scan around the boundary (non-interval check)."""
    x0_crit, lo, hi, iterations, n_undecided = result
    n_groups = groups.k_p.shape[0]
    x_min = np.array(np.broadcast_to(x_min, (n_groups,)), dtype=float)
    if x_max is None:
        top = _scan_top(groups.esc, groups.delay, groups.v0, x_min)
    else:
        top = np.array(np.broadcast_to(x_max, (n_groups,)), dtype=float)
    finite = np.isfinite(x0_crit)
    upper = np.where(finite, np.minimum(top, 2.0 * np.where(finite, x0_crit, 0.0) - x_min), top)
    upper = np.maximum(upper, x_min * (1.0 + 1e-9) + 1e-300)
    ids = np.arange(n_groups)
    candidates = x_min[:, None] + (upper - x_min)[:, None] * np.linspace(0.0, 1.0, 4 * n_scan)
    outcome, _ = groups.run(ids, candidates, prune=False)
    scale = np.broadcast_to(scale, (n_groups,))
    out = []
    for i in ids:
        stopping = candidates[i][outcome[i] == STOPPED]
        out.append(BoundarySearch(
            x0_crit=float(x0_crit[i] * scale[i]), bracket=(float(lo[i] * scale[i]), float(hi[i] * scale[i])),
            scan_x0=candidates[i] * scale[i], scan_outcome=outcome[i],
            is_interval=bool(not np.any(stopping > hi[i])),
            largest_stopping_x0=float(stopping.max() * scale[i]) if stopping.size else float("nan"),
            escape_radius=float(groups.esc.radius[i]), growth=float(groups.esc.modulus[i]),
            horizon=int(groups.horizon[i]), n_undecided=int(n_undecided[i]), iterations=int(iterations[i]),
        ))
    return out


# --------------------------------------------------------------------------- public API
def _check_sys(sys):
    if not isinstance(sys, SampledOscillator):
        raise ValueError(f"sys must be a SampledOscillator, got {type(sys).__name__}")
    if sys.f_C <= 0.0:
        raise ValueError("sys.f_C must be > 0 for a boundary between stopping and diverging motions "
                         f"(valid range: 0 < f_C < inf), got {sys.f_C!r}")
    if sys.has_variants:  # its escape region and stop test are those of the plain loop
        raise ValueError("the boundary search models the plain loop (f_S = f_C, k_i = 0, latency = 0, "
                         f"quantum = 0); for {sys!r} use stop_boundary")


def _check_rtol(rtol):
    rtol = V.check_finite("rtol", rtol)
    if not isinstance(rtol, float) or not 1e-12 <= rtol < 0.1:
        raise ValueError(f"rtol must be a number in [1e-12, 0.1), got {rtol!r}")
    return rtol


def _check_horizon(n_samples):
    return None if n_samples is None else V.check_int("n_samples", n_samples, low=1)


def _scalar(name, value, check=V.check_finite):
    value = check(name, value)
    if not isinstance(value, float):
        raise ValueError(f"{name} must be a single number, got an array of shape {np.shape(value)}")
    return value


def critical_initial_position(sys, v0=0.0, *, rtol=1e-6, n_samples=None, x_max=None, x_min=None,
                              n_scan=_SCAN_POINTS, return_details=False, engine="auto"):
    """The true critical initial position: the smallest x0 whose motion does not come to rest.

    Computed on the exact discrete-state evolution (the simulator's step functions) for any
    gain, delay, damping b, stiffness k and derivative gain k_d: a vectorised scan of x0 over
    [x_min, x_top] followed by a vectorised k-section (31 candidates per batch) of the first
    bracket (stopping x0, non-stopping x0). Derived here for §3.3; compare
    ``fs.formulas.critical_initial_position`` (the peak map, v0 = 0, no delay, b = 0).

    Parameters
    ----------
    sys : SampledOscillator
        The system, f_C > 0.
    v0 : float, optional
        Initial velocity v(0) [m/s] (finite); with delay=1 the held sample is (x0, v0).
    rtol : float, optional
        Relative width of the final bracket (hi - lo <= rtol hi); the returned value is
        its midpoint, so it is within rtol/2 (relative) of the transition found;
        1e-12 <= rtol < 0.1.
    n_samples : int, optional
        Horizon [samples] after which an undecided run counts as not at rest; default
        2 ln(1e12)/ln|lambda| + 64 (module docstring); runs are stepped only until decided.
    x_max : float, optional
        Top of the scan [m]; default: where every start lies in the escape region
        (:func:`escape_radius`), so that the top of the scan surely diverges.
    x_min : float, optional
        Bottom of the scan [m]; default f_C/(k_p + k), the edge of the stick band at rest
        (f0 for k = 0): for v0 = 0 every smaller x0 stays at rest.
    n_scan : int, optional
        Number of x0 in the first scan (>= 4); the first failure is located at this
        resolution, so a set of non-stopping x0 narrower than the scan spacing below it
        can be missed.
    return_details : bool, optional
        Return a :class:`BoundarySearch` (bracket, fine scan, non-interval flag) instead
        of a float.
    engine : {"auto", "numpy", "numba"}, optional
        Engine of the simulator's ``advance_periods``; ``"auto"`` takes numba (if
        installed) for jobs of at least ``AUTO_NUMBA_MIN_STEPS`` nominal sample-steps.
        Both give the same outcomes.

    Returns
    -------
    x0_crit : float
        [m]. ``x_min`` if x_min itself does not come to rest; ``inf`` when no scanned x0
        fails to come to rest, in particular when the frictionless loop does not grow
        (|lambda| <= 1, e.g. damped systems with det W_b <= 1 or a stabilising PD gain).

    Raises
    ------
    ValueError
        Naming the argument: sys not a SampledOscillator or f_C = 0, non-finite v0, rtol
        outside [1e-12, 0.1), n_samples < 1, n_scan < 4, x_max <= x_min.

    Warns
    -----
    RuntimeWarning
        When runs reached a horizon shorter than the growth |lambda| needs to decide runs
        near the boundary (``n_samples`` too small, or |lambda| so close to 1 — near the
        Neimark-Sacker boundary of a damped loop — that ``MAX_HORIZON`` binds): those runs
        count as not at rest, so the result may be too low.
    """
    _check_sys(sys)
    V.check_choice("engine", engine, ENGINES)
    v0 = _scalar("v0", v0)
    rtol = _check_rtol(rtol)
    horizon = _check_horizon(n_samples)
    n_scan = V.check_int("n_scan", n_scan, low=4)
    x_min = sys.f_C / (sys.k_p + sys.k) if x_min is None else _scalar("x_min", x_min)
    if x_max is not None:
        x_max = _scalar("x_max", x_max)
        if not x_max > x_min:
            raise ValueError(f"x_max must be > x_min = {x_min!r}, got {x_max!r}")
    groups = _Groups(sys, np.array([sys.k_p]), np.array([sys.k_d]), v0, horizon, engine)
    result = _search(groups, x_min, x_max, rtol=rtol, n_scan=n_scan)
    _warn_if_horizon_short(groups, result[4])
    if return_details:
        return _detail_results(groups, x_min, x_max, result, n_scan, 1.0)[0]
    return float(result[0][0])


def _dimensionless_system(delta, delay):
    """m = t_s = f_C = 1 (psi = 1): x in units of psi, f0 = 1/p; one reference for every p."""
    return SampledOscillator(m=1.0, f_C=1.0, k_p=1.0, t_s=1.0, b=delta, delay=delay)


def critical_initial_position_many(p_values, *, delay=0, delta=0.0, d=0.0, v0_over_f0=0.0, rtol=1e-6,
                                   n_samples=None, n_scan=_SCAN_POINTS, return_details=False, engine="auto"):
    """True critical initial positions x0_crit/f0 for many gains p at once (vectorised).

    In the dimensionless form (x/f0, t/t_s) the sampled system depends only on p, delta,
    d and the delay, so every p is one group of runs of the same reference system and
    all scans and all k-section batches of all p advance together. Same algorithm and
    conventions as :func:`critical_initial_position` (x_min = f0).

    Parameters
    ----------
    p_values : array_like
        Dimensionless gains p = k_p t_s^2/m [1], each > 0 (the formulas need p < 16).
    delay : {0, 1}, optional
    delta : float, optional
        delta = b t_s/m [1], >= 0.
    d : float, optional
        d = k_d t_s/m [1], >= 0.
    v0_over_f0 : float, optional
        Initial velocity in units of f0/t_s.
    rtol, n_samples, n_scan, return_details, engine
        As in :func:`critical_initial_position`.

    Returns
    -------
    x0_crit_over_f0 : ndarray (shape of p_values), or a list of BoundarySearch (x in f0)

    Warns
    -----
    RuntimeWarning
        As :func:`critical_initial_position`, for the first p whose horizon was too short.
    """
    p = np.atleast_1d(V.check_positive("p_values", p_values)).astype(float)
    shape = np.shape(p_values)
    delay = V.check_int("delay", delay, 0, 1)
    delta = _scalar("delta", delta, V.check_nonnegative)
    d = _scalar("d", d, V.check_nonnegative)
    V.check_choice("engine", engine, ENGINES)
    v0_over_f0 = _scalar("v0_over_f0", v0_over_f0)
    rtol = _check_rtol(rtol)
    horizon = _check_horizon(n_samples)
    n_scan = V.check_int("n_scan", n_scan, low=4)
    flat = p.ravel()
    f0 = 1.0 / flat
    groups = _Groups(_dimensionless_system(delta, delay), flat, np.full_like(flat, d), v0_over_f0 * f0, horizon, engine)
    result = _search(groups, f0, None, rtol=rtol, n_scan=n_scan)
    _warn_if_horizon_short(groups, result[4])
    if return_details:
        return _detail_results(groups, f0, None, result, n_scan, flat)
    return (result[0] * flat).reshape(shape)


class StabilityChart(NamedTuple):
    """Outcome codes on the (p, x0/f0) plane: ``outcome[i, j]`` for ``p[i]``, ``x0_over_f0[j]``."""

    p: np.ndarray
    x0_over_f0: np.ndarray
    outcome: np.ndarray


class BasinOfAttraction(NamedTuple):
    """Outcome codes on the (x0, v0) plane of one system: ``outcome[i, j]`` for ``x0[i]``, ``v0[j]``."""

    x0: np.ndarray
    v0: np.ndarray
    outcome: np.ndarray


def _chart_runs(ref, delay, k_p, k_d, group, x0, v0, n_samples):
    """Runs for starts (x0[i], v0[i]) with the gains (k_p, k_d)[group[i]]."""
    esc = _escape(ref, delay, k_p, k_d)
    horizon = _default_horizon(esc.modulus) if n_samples is None else np.full(k_p.shape, n_samples, np.int64)
    return _Runs(x=x0, v=v0, x_held=x0.copy(), v_held=v0.copy(), k_p=k_p[group], k_d=k_d[group],
                 u=esc.u[group], radius=esc.radius[group], horizon=horizon[group])


def stability_chart(p_values, x0_over_f0_values, *, delay=0, delta=0.0, d=0.0, n_samples=None, engine="auto"):
    """Outcome of every start (x0, v0 = 0) on a (p, x0/f0) grid: STOPPED, DIVERGED or UNDECIDED.

    Exact discrete-state evolution of the dimensionless system (one batch over all
    pairs); DIVERGED means the run entered the escape region (module docstring), so it is
    a proof, not a threshold. Derived here for §3.3 (stability chart).

    Parameters
    ----------
    p_values : array_like, 1-D
        Gains p [1], each > 0.
    x0_over_f0_values : array_like, 1-D
        Initial positions x0/f0 [1], finite.
    delay : {0, 1}; delta : float >= 0; d : float >= 0
        Unit delay, delta = b t_s/m, d = k_d t_s/m.
    n_samples : int, optional
        Horizon [samples]; default per p as in :func:`critical_initial_position`.
    engine : {"auto", "numpy", "numba"}, optional
        As in :func:`critical_initial_position`.

    Returns
    -------
    StabilityChart
        (p, x0_over_f0, outcome) with outcome.shape == (len(p), len(x0_over_f0)), int8.
    """
    p = V.as_float_array("p_values", p_values)
    x0 = V.as_float_array("x0_over_f0_values", x0_over_f0_values)
    if p.ndim != 1 or x0.ndim != 1:
        raise ValueError("p_values and x0_over_f0_values must be 1-D arrays")
    V.check_positive("p_values", p)
    delay = V.check_int("delay", delay, 0, 1)
    delta = _scalar("delta", delta, V.check_nonnegative)
    d = _scalar("d", d, V.check_nonnegative)
    n_samples = _check_horizon(n_samples)
    V.check_choice("engine", engine, ENGINES)
    pp, xx = np.meshgrid(p, x0, indexing="ij")
    group = np.repeat(np.arange(p.size), x0.size)
    ref = _dimensionless_system(delta, delay)
    runs = _chart_runs(ref, delay, p, np.full_like(p, d), group, (xx / pp).ravel(), np.zeros(pp.size), n_samples)
    outcome, _, _ = _evolve(ref, delay, runs, engine=engine)
    return StabilityChart(p, x0, outcome.reshape(pp.shape))


def basin_of_attraction(sys, x0_values, v0_values, *, n_samples=None, engine="auto"):
    """Outcome of every start (x0, v0) of one system: STOPPED, DIVERGED or UNDECIDED.

    Parameters
    ----------
    sys : SampledOscillator
        Any system with f_C > 0 (with delay=1 the held sample is (x0, v0)).
    x0_values, v0_values : array_like, 1-D
        Initial positions [m] and velocities [m/s], finite.
    n_samples : int, optional
        Horizon [samples]; default as in :func:`critical_initial_position`.
    engine : {"auto", "numpy", "numba"}, optional
        As in :func:`critical_initial_position`.

    Returns
    -------
    BasinOfAttraction
        (x0, v0, outcome) with outcome.shape == (len(x0), len(v0)), int8.
    """
    _check_sys(sys)
    x0 = V.as_float_array("x0_values", x0_values)
    v0 = V.as_float_array("v0_values", v0_values)
    if x0.ndim != 1 or v0.ndim != 1:
        raise ValueError("x0_values and v0_values must be 1-D arrays")
    n_samples = _check_horizon(n_samples)
    V.check_choice("engine", engine, ENGINES)
    xx, vv = np.meshgrid(x0, v0, indexing="ij")
    n = xx.size
    runs = _chart_runs(sys, sys.delay, np.array([sys.k_p]), np.array([sys.k_d]), np.zeros(n, dtype=np.int64),
                       xx.ravel(), vv.ravel(), n_samples)
    outcome, _, _ = _evolve(sys, sys.delay, runs, engine=engine)
    return BasinOfAttraction(x0, v0, outcome.reshape(xx.shape))


def stop_boundary(sys, x_min, x_max, *, n_samples, rtol=1e-6, n_scan=64, engine="auto"):
    """The smallest x0 in [x_min, x_max] (start at rest) whose run does not stop within n_samples.

    For any system, the loop variants included (stiction, latency, quantiser; with integral
    action no run stops for good, so the result is x_min): a scan of ``n_scan`` starts
    through ``simulate_batch`` and then k-sections of the first bracket (a stopping start,
    the first non-stopping one) until it is narrower than ``rtol`` times its top. Unlike
    :func:`critical_initial_position` there is no escape-region proof: a run that has
    neither stopped nor diverged at the horizon counts as not stopping, so choose
    ``n_samples`` long enough for the growth near the boundary (the result is then a lower
    bound that tightens with the horizon), and check that the set of stopping starts is an
    interval where it matters. With v0 = 0 and the held sample x_prev = x0.

    Parameters
    ----------
    sys : SampledOscillator
        Any system with f_C > 0.
    x_min, x_max : float
        The scanned range [m], x_min < x_max; x_min should stop (else it is returned).
    n_samples : int
        Horizon [samples], >= 1.
    rtol : float, optional
        Relative width of the final bracket, 1e-12 <= rtol < 0.1; its midpoint is returned.
    n_scan : int, optional
        Starts per scan and per k-section, >= 4.
    engine : {"auto", "numpy", "numba"}, optional
        As in ``simulate_batch``.

    Returns
    -------
    x0_crit : float
        [m]; ``inf`` if every scanned start stops.
    """
    if not isinstance(sys, SampledOscillator):
        raise ValueError(f"sys must be a SampledOscillator, got {type(sys).__name__}")
    lo, hi = _scalar("x_min", x_min), _scalar("x_max", x_max)
    if not hi > lo:
        raise ValueError(f"x_max must be > x_min = {lo!r}, got {hi!r}")
    n_samples = V.check_int("n_samples", n_samples, low=1)
    rtol = _check_rtol(rtol)
    n_scan = V.check_int("n_scan", n_scan, low=4)
    V.check_choice("engine", engine, ENGINES)
    from .simulation.batch import simulate_batch

    while True:
        starts = np.linspace(lo, hi, n_scan)
        stops = simulate_batch(sys, starts, n_samples=n_samples, engine=engine).stopped
        failing = np.flatnonzero(~stops)
        if failing.size == 0:
            return math.inf
        first = int(failing[0])
        if first == 0:
            return float(starts[0])
        lo, hi = float(starts[first - 1]), float(starts[first])
        if hi - lo <= rtol * abs(hi):
            return 0.5 * (lo + hi)
