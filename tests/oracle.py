"""The tests' independent oracle: one exact stepper of the sampled loop and one reference bisection.

Written from the model's equations, not from the package (it imports nothing of fricsym)::

    m x'' + b x' + k x + friction = f   with f constant on each interval,
    u_j = k_p e_{j-d} + k_d (r'_{j-d} - w_{j-d}) + k_i I_{j-d} + c sgn(w_{j-d}),
    y_j = q(x_j),  e_j = r_j - y_j,  I_j = t_s sum_{i<=j} e_i,

with the reference r_j = r_0 + V t_j, r'_j = V (none: r = 0), the friction compensation c >= 0
(sgn(0) = 0) and the velocity estimate w_j: the measured v_j, or (y_j - y_{j-1})/t_s with
y_{-1} = q(x_prev) ("difference"). The target 0 without compensation is the thesis' loop
f_u,j = -k_p y_{j-d} - k_d v_{j-d} - k_i t_s sum y_i.

q the mid-riser quantiser q(x) = Delta (floor(x/Delta) + 1/2) (q(x) = x for Delta = 0). Delay
d = 1 holds f_u,{j-1} over [t_j, t_{j+1}); the pre-start sample is (x_prev, v_prev) (default
(x0, v0)) with I_{-1} = 0, r_{-1} = r_0 - V t_s and the velocity estimate v_prev. A latency
0 < tau < t_s (delay 0) applies f_u,{j-1} on [t_j, t_j + tau) and f_u,j on [t_j + tau, t_{j+1});
tau = t_s is the unit delay. Friction:
sliding, -s f_C with s = sgn(v); at zero velocity the body sticks while |f - k x| <= f_S
(f_S >= f_C, default f_C), else it starts in the direction of f - k x. The run rests for
good at sample j when v_j = 0, the reference stands still (V = 0), the estimate w_j is 0 and
every force still to come sticks at x_j: f_u,j (repeated by all later samples, which with
k_i > 0 needs e_j = 0) and, with the delay or a latency, f_u,{j-1}.

How it is exact: on a piece (fixed s and f) z = (x, v, c), c = (f - s f_C)/m, obeys z' = A z
with A = [[0, 1, 0], [-k/m, -b/m, 1], [0, 0, 0]], so z(t) = expm(A t) z(0) (scipy). The
velocity solves m v'' + b v' + k v = 0: its zeros are simple and, when it oscillates, pi/omega_d
apart (omega_d^2 = k/m - (b/2m)^2); otherwise it has at most one. So on a grid of cells no
longer than pi/(2 omega_d) every zero is a sign change of one cell, and brentq finds it to
rounding. Slow (a Python loop, a matrix exponential per reversal) and independent.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cache, lru_cache

import numpy as np
from scipy.linalg import expm
from scipy.optimize import brentq

#: relative rounding slack of the stick test |f - k x| <= f_S (forces are sums of a few products)
STICK_SLACK = 1e-12
#: brentq's step limit: bisection of a cell [0, 1] down to a zero at 1e-300 s takes ~1000 halvings
BRENTQ_MAX_STEPS = 2000


@dataclass(frozen=True)
class Loop:
    """The parameters of the loop (SI units); ``loop_of`` reads them off any system object."""

    m: float
    f_C: float
    k_p: float
    t_s: float
    f_S: float | None = None
    b: float = 0.0
    k: float = 0.0
    k_d: float = 0.0
    k_i: float = 0.0
    delay: int = 0
    latency: float = 0.0
    quantum: float = 0.0
    compensation: float = 0.0
    velocity: str = "measured"

    @property
    def static(self) -> float:
        return self.f_C if self.f_S is None else self.f_S


_FIELDS = (
    "m",
    "f_C",
    "k_p",
    "t_s",
    "f_S",
    "b",
    "k",
    "k_d",
    "k_i",
    "delay",
    "latency",
    "quantum",
    "compensation",
    "velocity",
)


def loop_of(system) -> Loop:
    """A ``Loop`` with the public parameters of ``system`` (a ``Loop`` or a ``SampledOscillator``)."""
    if isinstance(system, Loop):
        return system
    return Loop(**{name: getattr(system, name) for name in _FIELDS if hasattr(system, name)})


def dimensionless(p, psi, *, delta=0.0, kappa=0.0, d=0.0, p_i=0.0, delay=0, rho=0.0, f_S=None, quantum=0.0):
    """The loop with m = t_s = 1: k_p = p, f_C = psi, b = delta, k = kappa, k_d = d, k_i = p_i."""
    return Loop(1.0, psi, p, 1.0, f_S=f_S, b=delta, k=kappa, k_d=d, k_i=p_i, delay=delay, latency=rho, quantum=quantum)


# -- one piece: the flow of z = (x, v, c) -------------------------------------------------------
@cache
def _generator(m, b, k):
    return np.array([[0.0, 1.0, 0.0], [-k / m, -b / m, 1.0], [0.0, 0.0, 0.0]])


def _flow(m, b, k, t):
    """expm(A t) as a 3 x 3 array (rows x, v, c)."""
    return expm(_generator(m, b, k) * t)


def _cell_length(m, b, k):
    """Longest cell on which the velocity of a piece has at most one (simple) zero [s]."""
    omega_d2 = k / m - (b / (2 * m)) ** 2
    return math.inf if omega_d2 <= 0.0 else 0.5 * math.pi / math.sqrt(omega_d2)


def _cells(m, b, k, duration):
    """(times, flows) of the cell ends in (0, duration]."""
    n = max(1, math.ceil(duration / _cell_length(m, b, k)))
    times = duration * np.arange(1, n + 1) / n
    times[-1] = duration
    return times, np.array([_flow(m, b, k, t) for t in times])


_period_cells = lru_cache(maxsize=4096)(_cells)  # the cells of a whole interval of the period


def _first_zero(m, b, k, z, duration, grid=None):
    """First t in (0, duration] with v(t) = 0 along the piece from z, or None."""
    times, flows = grid if grid is not None else _cells(m, b, k, duration)
    v_ends = flows[:, 1, :] @ z
    t_prev, v_prev = 0.0, z[1]
    for t, v_t in zip(times, v_ends, strict=False):
        if v_t == 0.0:
            return t
        if v_prev * v_t < 0.0:
            # the zero does not depend on the state's scale: a unit state keeps brentq out of subnormal values
            unit = z / np.max(np.abs(z))
            # a zero at 1e-201 s (a state of 1e-201) took brentq 148 steps, above its default 100
            return brentq(
                lambda tau, unit=unit: _flow(m, b, k, tau)[1] @ unit,
                t_prev,
                t,
                xtol=1e-300,
                rtol=1e-15,
                maxiter=BRENTQ_MAX_STEPS,
            )
        t_prev, v_prev = t, v_t
    return None


def _sticks(loop, f, x):
    kx = loop.k * x
    return abs(f - kx) <= loop.static + STICK_SLACK * (loop.static + abs(f) + abs(kx))


def interval(system, x, v, f, duration):
    """Advance (x, v) exactly over ``duration`` [s] under the constant force f [N].

    Returns (x, v, zero_times): v is exactly 0 where the body ends at rest; zero_times are the
    velocity zeros (reversals and stops) in (0, duration], from the interval's start.
    """
    loop = loop_of(system)
    m, b, k = loop.m, loop.b, loop.k
    zeros = []
    elapsed = 0.0
    while True:
        remaining = duration - elapsed
        if v == 0.0:
            if _sticks(loop, f, x):
                return x, 0.0, zeros
            s = math.copysign(1.0, f - k * x)
        else:
            s = math.copysign(1.0, v)
        z = np.array([x, v, (f - s * loop.f_C) / m])
        whole = elapsed == 0.0
        grid = _period_cells(m, b, k, duration) if whole else None
        t_zero = _first_zero(m, b, k, z, remaining, grid)
        if t_zero is None:
            end = grid[1][-1] if whole else _flow(m, b, k, remaining)
            x_new, v_new = end[:2] @ z
            return float(x_new), float(v_new), zeros
        x = float(_flow(m, b, k, t_zero)[0] @ z)
        v = 0.0
        zeros.append(elapsed + t_zero)
        if t_zero == remaining:  # the zero falls on the end of the interval
            return x, 0.0, zeros
        elapsed += t_zero


# -- the loop, sample by sample -----------------------------------------------------------------
def quantise(x, quantum):
    """y = q(x): the mid-riser quantiser, the identity for quantum = 0."""
    return x if quantum == 0.0 else quantum * (math.floor(x / quantum) + 0.5)


def _force(loop, y, w, integral, r, rate):
    """u = k_p (r - y) + k_d (r' - w) + k_i I + c sgn(w), I = t_s sum e."""
    sgn = (w > 0.0) - (w < 0.0)
    return loop.k_p * (r - y) + loop.k_d * (rate - w) + loop.k_i * integral + loop.compensation * sgn


def _ramp(reference):
    """(r_0, V) of a reference: None (the target 0), a number, or anything with .start and .velocity."""
    if reference is None:
        return 0.0, 0.0
    if hasattr(reference, "velocity"):
        return float(reference.start), float(reference.velocity)
    return float(reference), 0.0


@dataclass
class Run:
    """A run of the oracle: samples 0..len(x)-1 (after a stop the rest is repeated)."""

    x: np.ndarray
    v: np.ndarray
    integral: np.ndarray  # -I_j = t_s sum_{i<=j} (y_i - r_i) (the sign of the package's integral)
    force: np.ndarray  # f_u,j computed at sample j (applied at once, after tau or a period later)
    stop_index: int | None  # rests for good from this sample on
    zero_times: list  # velocity zeros before the stop [s]
    outcome: str  # "stop", "diverge" (|x_j| > escape) or "running"

    @property
    def zeros(self) -> int:
        return len(self.zero_times)


def simulate(system, x0, v0=0.0, *, n_samples, reference=None, x_prev=None, v_prev=None, escape=math.inf) -> Run:
    """Run the loop from (x0, v0) for up to ``n_samples`` periods (or until |x_j - r_j| > escape)."""
    loop = loop_of(system)
    t_s, tau = loop.t_s, loop.latency
    r_0, rate = _ramp(reference)
    difference = loop.velocity == "difference"
    x_prev = x0 if x_prev is None else x_prev
    v_prev = v0 if v_prev is None else v_prev
    y_prev = quantise(x_prev, loop.quantum)
    f_old = _force(loop, y_prev, v_prev, 0.0, r_0 - rate * t_s, rate)  # u_{-1}: the pre-start sample, I_{-1} = 0
    split = loop.delay == 0 and 0.0 < tau < t_s
    old_over_period = loop.delay == 1 or tau == t_s
    xs, vs, integrals, forces, zero_times = [], [], [], [], []
    x, v, integral = float(x0), float(v0), 0.0
    stop_index, outcome = None, "running"
    for j in range(n_samples + 1):
        t_j = j * t_s
        r = r_0 + rate * t_j
        y = quantise(x, loop.quantum)
        w = (y - y_prev) / t_s if difference else v
        integral += t_s * (r - y)
        f_new = _force(loop, y, w, integral, r, rate)
        xs.append(x), vs.append(v), integrals.append(-integral), forces.append(f_new)
        if (
            v == 0.0
            and rate == 0.0
            and w == 0.0
            and (loop.k_i == 0.0 or y == r)
            and _sticks(loop, f_new, x)
            and (not (split or old_over_period) or _sticks(loop, f_old, x))
        ):
            stop_index, outcome = j, "stop"
            break
        if abs(x - r) > escape:
            outcome = "diverge"
            break
        if j == n_samples:
            break
        if split:
            x, v, zs = interval(loop, x, v, f_old, tau)
            zero_times += [t_j + t for t in zs]
            x, v, zs = interval(loop, x, v, f_new, t_s - tau)
            zero_times += [t_j + tau + t for t in zs]
        else:
            x, v, zs = interval(loop, x, v, f_old if old_over_period else f_new, t_s)
            zero_times += [t_j + t for t in zs]
        f_old, y_prev = f_new, y
    return Run(np.array(xs), np.array(vs), np.array(integrals), np.array(forces), stop_index, zero_times, outcome)


def outcome(system, x0, v0=0.0, *, escape, max_samples=400_000, x_prev=None, v_prev=None) -> str:
    """ "stop", "diverge" (|x_j| > escape) or "running" (undecided after ``max_samples``)."""
    return simulate(system, x0, v0, n_samples=max_samples, x_prev=x_prev, v_prev=v_prev, escape=escape).outcome


def stops(system, v0=0.0, *, escape_factor=4.0, max_samples=400_000):
    """The classifier x0 -> comes to rest (True) / escapes past escape_factor max(|x0|, f0) (False).

    An undecided run fails the test (raise ``max_samples``).
    """
    loop = loop_of(system)
    f0 = loop.f_C / loop.k_p

    def classify(x0):
        result = outcome(loop, x0, v0, escape=escape_factor * max(abs(x0), f0), max_samples=max_samples)
        assert result != "running", f"undecided run from x0={x0!r}: raise max_samples"
        return result == "stop"

    return classify


# -- the reference bisection ------------------------------------------------------------------
def critical_position(stops, guess, *, spread=0.1, rtol=2e-5, widen=False, points=1):
    """The start x0 where ``stops(x0)`` changes from True (comes to rest) to False.

    Parameters
    ----------
    stops : callable
        ``stops(x0) -> bool`` for one start (e.g. ``stops(system)`` on the oracle); an
        undecided run may raise.
    guess : float
        Expected boundary, > 0; the first bracket is guess (1 -+ spread).
    spread : float
        Relative half-width of the first bracket.
    rtol : float
        Stop once hi - lo <= rtol hi; the midpoint is returned.
    widen : bool
        Widen the bracket (by the factor 1 -+ spread per step) until its ends stop / do not
        stop, instead of asserting that they do.
    points : int
        Interior points per step: 1 is plain bisection; more shrink the bracket by
        points + 1 per step and assert that the stopping starts on each grid form an interval
        below the others.
    """
    lo, hi = (1 - spread) * guess, (1 + spread) * guess
    classify = lambda xs: np.array([bool(stops(float(x))) for x in xs])  # noqa: E731
    if widen:
        while not classify([lo])[0]:
            lo *= 1 - spread
        while classify([hi])[0]:
            hi *= 1 + spread
    else:
        ends = classify([lo, hi])
        assert ends[0] and not ends[1], f"boundary not bracketed by [{lo!r}, {hi!r}]"
    while hi - lo > rtol * hi:
        grid = np.linspace(lo, hi, points + 2)[1:-1]
        stopped = classify(grid)
        first = int(np.argmin(stopped)) if not stopped.all() else grid.size
        assert stopped[:first].all() and not stopped[first:].any(), "the stopping starts are not an interval"
        lo = grid[first - 1] if first > 0 else lo
        hi = grid[first] if first < grid.size else hi
    return 0.5 * (lo + hi)
