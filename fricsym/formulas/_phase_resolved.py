"""The phase-resolved peak recursion of §5.2: a numeric formula that iterates over reversals.

It has no closed form, so it is not generated; it lives in the formula layer and imports
nothing above it. ``fs.formulas.critical_initial_position_damped(..., method="phase_resolved")``
(and ``fs.formulas.reversal_jump_factor``) call into this module; it combines the generated
formulas of ``fricsym.derive.ch5_viscous_friction`` (W_b, the reversal fraction, the
partial-period response g) in a loop over the reversals of the frictionless spiral.
``fs.formulas.critical_initial_position_delayed(..., method="phase_resolved")`` runs the
same loop on the unit-delay map (:class:`DelayedSpiral`, formulas of
``fricsym.derive.ch3_sampled_oscillator``), repeated until the orbit is self-consistent
(:func:`bounded_orbit_excess`).
numpy only; the generated formulas are fetched with ``fricsym.formulas.formula``.
"""

from __future__ import annotations

from typing import Protocol, Self, TypeVar, cast

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .._validation import FloatArray, FloatOrArray
from ._table import formula as _formula

__all__ = [
    "PHASE_RESOLVED_MAX_TERMS",
    "Spiral",
    "DelayedSpiral",
    "classify",
    "phase_resolved_critical_position",
    "bounded_orbit_excess",
    "delayed_phase_resolved_critical_position",
    "DELAYED_SMALL_GAIN",
]

#: terms of the discounted decrement sum before the tail is summed with the mean decrement
PHASE_RESOLVED_MAX_TERMS = 4000

#: the sum stops once the discount q_b^{-n} of every entry is below this
_DISCOUNT_TOLERANCE = 1e-12


ComplexArray = NDArray[np.complex128]
BoolArray = NDArray[np.bool_]
IntArray = NDArray[np.int_]

#: a spiral's state at a crossing beyond its phase, and the state a reversal leaves (see _SpiralModel)
_Crossing = TypeVar("_Crossing")
_After = TypeVar("_After")


class _SpiralModel(Protocol[_Crossing, _After]):
    """What the passes over the reversals use of a spiral (:class:`Spiral`: no state beyond the
    phase, None; :class:`DelayedSpiral`: the decaying mode ζ, and after a reversal also its sample)."""

    @property
    def theta(self) -> FloatArray: ...
    @property
    def log_modulus(self) -> FloatArray: ...
    def growth(self) -> tuple[FloatArray, FloatArray]: ...
    def start(self, excess: FloatArray) -> _Crossing: ...
    def reverse(
        self, phase: FloatArray, radius: FloatOrArray, state: _Crossing, active: BoolArray
    ) -> tuple[ComplexArray, _After]: ...
    def carry(self, state: _After, phase: FloatArray, advance: FloatArray) -> _Crossing: ...
    def repeated(self, count: int) -> Self: ...
    def take(self, mask: BoolArray) -> Self: ...


def _W_damped(p: ArrayLike, delta: ArrayLike, t_s: ArrayLike) -> FloatArray:
    from .ch5 import W_damped  # ch5 imports this module at its top

    return W_damped(p, delta, t_s)


def _small_delta() -> float:
    from .ch5 import SMALL_DELTA

    return SMALL_DELTA


class Spiral:
    """Eigen-structure of W_b (t_s = 1): λ_b = |λ_b| e^{iθ_b}, Z = y_x + γ y_v (derived γ)."""

    def __init__(self, p: ArrayLike, delta: ArrayLike):
        W = _W_damped(p, delta, 1.0)  # eigenvalues do not depend on t_s
        self.p, self.delta = np.asarray(p, float), np.asarray(delta, float)
        self.trace = W[..., 0, 0] + W[..., 1, 1]
        self.det = W[..., 0, 0] * W[..., 1, 1] - W[..., 0, 1] * W[..., 1, 0]
        self.complex_pair = self.trace**2 < 4 * self.det
        with np.errstate(invalid="ignore"):
            self.lam = self.trace / 2 + 1j * np.sqrt(self.det - self.trace**2 / 4)
            self.gamma = (self.lam - W[..., 0, 0]) / W[..., 1, 0]  # derive_left_eigenvector
            self.modulus = np.sqrt(self.det)
            self.theta = np.arccos(np.clip(self.trace / (2 * self.modulus), -1.0, 1.0))
        self._flatten()

    _FIELDS = ("p", "delta", "trace", "det", "complex_pair", "lam", "gamma", "modulus", "theta")

    @property
    def log_modulus(self) -> FloatArray:
        return np.log(self.modulus)

    def growth(self) -> tuple[FloatArray, FloatArray]:
        """(q_b, R*/f0): half-cycle growth |λ_b|^{π/θ_b} and the peak map's fixed radius 2 q_b/(q_b − 1)."""
        q = self.det ** (np.pi / (2 * self.theta))
        return q, 2 * q / (q - 1)

    def start(self, excess: FloatArray) -> None:
        """No state beyond the phase: Z is the whole state of the 2-D map."""
        return None

    def reverse(
        self, phase: FloatArray, radius: FloatOrArray, state: None, active: BoolArray
    ) -> tuple[ComplexArray, None]:
        """Z at the crossing after the exact jump, R − 2 f0 e(φ) (f0 = 1), and the (empty) state."""
        return radius - 2 * self.jump_factor(phase), None

    def carry(self, state: None, phase: FloatArray, advance: FloatArray) -> None:
        return None

    def repeated(self, count: int) -> Spiral:
        """The spiral with every entry repeated ``count`` times (1-D), for a vectorised pass."""
        part = object.__new__(Spiral)
        for name in self._FIELDS:
            setattr(part, name, np.repeat(np.ravel(getattr(self, name)), count))
        part._flatten()
        return part

    def take(self, mask: BoolArray) -> Spiral:
        """The spiral of the entries where ``mask`` holds (1-D), without recomputing W_b."""
        part = object.__new__(Spiral)
        for name in self._FIELDS:
            setattr(part, name, np.broadcast_to(getattr(self, name), np.shape(mask))[mask])
        part._flatten()
        return part

    def _flatten(self) -> None:
        """The constants of the jump-factor loop, flattened once."""
        flat = [np.ravel(a) for a in np.broadcast_arrays(self.p, self.delta, self.gamma, self.theta, self.modulus)]
        delta = flat[1].real
        self._flat = (flat[0].real, delta, flat[2], flat[3].real, flat[4].real, delta > 0, delta < _small_delta())

    def jump_factor(self, phase: ArrayLike) -> ComplexArray:
        """e(φ) = K(1 − τ*/t_s)/λ_b^{1−φ} for a crossing of the axis v = 0 at j + φ.

        Evaluated in a loop by the phase-resolved sum, so the generated formulas are called
        unchecked on the entries of each branch (δ = 0: τ*/t_s = η; δ < SMALL_DELTA: the
        series of g; else the closed forms); the inputs were validated by the caller.
        """
        p, delta, gamma, theta, modulus, damped, small = self._flat
        phase_ = np.ravel(np.broadcast_to(phase, np.shape(self.p)))
        # the sample before the crossing, on the unit circle of Z, turned back by θ φ
        angle = np.pi - theta * phase_
        y_v = np.sin(angle) / gamma.imag
        y_x = np.cos(angle) - gamma.real * y_v
        eta = y_v / (p * y_x)
        if not np.all((y_x != 0) & (1 + delta * eta > 0)):
            raise ValueError(
                "reversal_jump_factor: no velocity zero in the period of the crossing "
                "(outside the validity range of the phase-resolved peak map)"
            )
        fraction = eta.copy()  # δ = 0: derive_reversal_fraction_undamped
        if np.any(damped):
            fraction[damped] = _formula("reversal_fraction_damped").unchecked(delta[damped], eta[damped])
        sigma = 1.0 - np.clip(fraction, 0.0, 1.0)  # clip: rounding at the period ends (φ = 0 or 1)
        g = np.empty(sigma.shape + (2,))
        undamped, series, closed = ~damped, small & damped, ~small
        if np.any(undamped):
            g[undamped] = _formula("partial_period_response_undamped").unchecked(sigma[undamped])
        if np.any(series):
            g[series] = _formula("partial_period_response_series").unchecked(sigma[series], delta[series])
        if np.any(closed):
            g[closed] = _formula("partial_period_response_closed_form").unchecked(sigma[closed], delta[closed])
        K = 1 - p * (g[:, 0] + gamma * g[:, 1])
        out = K / (modulus ** (1 - phase_) * np.exp(1j * theta * (1 - phase_)))
        return out.reshape(np.shape(self.p))


def classify(spiral: Spiral, p: ArrayLike, delta: ArrayLike) -> BoolArray:
    """Which entries grow (det W_b > 1, complex pair); ValueError where the peak map does not apply."""
    schur_stable = (spiral.det < 1) & (1 + spiral.trace + spiral.det > 0)
    growing = spiral.complex_pair & (spiral.det > 1)
    bad = ~(schur_stable | growing | (spiral.complex_pair & (spiral.det <= 1)))
    if np.any(bad):
        i = np.flatnonzero(np.ravel(bad))[0]
        pv, dv = np.broadcast_to(p, bad.shape).ravel()[i], np.broadcast_to(delta, bad.shape).ravel()[i]
        raise ValueError(
            "critical_initial_position_damped: W_b has real eigenvalues outside the unit "
            f"circle for p={float(pv)!r}, delta={float(dv)!r} (no oscillation to which the peak "
            "map applies; valid: W_b Schur stable, or a complex pair, tr(W_b)^2 < 4 det(W_b): "
            "p < 16 for delta = 0, less with damping)"
        )
    return growing


def _reversal_pass(
    spiral: _SpiralModel[_Crossing, _After],
    q: FloatArray,
    r_star: FloatArray,
    radii: FloatArray | None = None,
    n_terms: IntArray | None = None,
    keep: bool = False,
) -> tuple[FloatArray, FloatArray | None, IntArray]:
    """One pass over the reversals: (x0/f0 − 1, the decrements D_n if ``keep``, the terms per entry).

    The spiral crosses the axis before reversal n with the radius ``radii[n − 1]`` (R* for
    every n if None). Each entry sums ``n_terms`` terms if given, else until its discount
    q^{−n} is below the tolerance (at most ``PHASE_RESOLVED_MAX_TERMS``). ``spiral.reverse``
    gives Z at the crossing after the exact jump; its modulus and argument α_n give the
    decrement D_n = [R_n − |Z| |λ|^{−α_n/θ}]/2 (in units of 2 f0) and move the next crossing
    by −α_n/θ samples. The sum Σ 2 D_n q^{−n} is x0/f0 − 1 (``derive_discounted_decrement_sum``),
    its tail beyond the last term summed with the mean decrement.
    """
    phase = np.mod(np.pi / spiral.theta, 1.0)
    state = spiral.start((r_star if radii is None else radii[0]) / q)
    total = np.zeros_like(q)
    decrement_sum = np.zeros_like(q)
    discount = np.ones_like(q)
    log_modulus = spiral.log_modulus
    used = np.zeros(np.shape(q), dtype=int)
    active = np.ones(np.shape(q), dtype=bool)
    kept: list[FloatArray] = []
    n_max = PHASE_RESOLVED_MAX_TERMS if n_terms is None else int(np.max(n_terms))
    for n in range(1, n_max + 1):
        if n_terms is not None:
            active = n <= n_terms
        discount = np.where(active, discount / q, discount)
        radius = r_star if radii is None else radii[n - 1]
        after, left_behind = spiral.reverse(phase, radius, state, active)
        alpha = np.angle(after)
        decrement = np.where(active, (radius - np.abs(after) * np.exp(-alpha / spiral.theta * log_modulus)) / 2, 0.0)
        total += 2 * decrement * discount
        decrement_sum += decrement
        used += active
        if keep:
            kept.append(decrement)
        advance = (np.pi - alpha) / spiral.theta
        state = spiral.carry(left_behind, phase, advance)
        phase = np.where(active, np.mod(phase + advance, 1.0), phase)
        if n_terms is None:
            active = active & (discount >= _DISCOUNT_TOLERANCE)
        if not np.any(active):
            break
    # tail Σ_{n > N} q^{-n} = q^{-N}/(q − 1), summed with the mean decrement (equidistributed phases)
    total += 2 * (decrement_sum / used) * discount / (q - 1)
    return total, (np.array(kept) if keep else None), used


#: Newton steps of :func:`_vector_pass` before an entry falls back to the sequential pass
_NEWTON_STEPS = 30


def _terms(q: FloatArray) -> IntArray:
    """Terms each entry of a pass sums: up to the first n with q^{−n} < the tolerance, capped."""
    return np.minimum(np.floor(np.log(1 / _DISCOUNT_TOLERANCE) / np.log(q)) + 1, PHASE_RESOLVED_MAX_TERMS).astype(int)


def _vector_pass(
    spiral: _SpiralModel[_Crossing, _After],
    q: FloatArray,
    r_star: FloatArray,
    radii: FloatArray | None = None,
    n_terms: IntArray | None = None,
    keep: bool = False,
    guess: FloatArray | None = None,
) -> tuple[FloatArray, FloatArray | None, IntArray, FloatArray]:
    """``_reversal_pass`` with all reversals at once: (x0/f0 − 1, the decrements if ``keep``, the terms, the phases).

    For a spiral whose state at a crossing is its phase alone (the 2-D spiral; the delayed
    one where its decaying mode has died out between reversals, |μ|^{π/θ − 2} negligible),
    the phases follow φ_{n+1} = frac(φ_n + a_n(φ_n)), a_n = (π − α_n(φ))/θ on the radius
    R_n of reversal n. The N phases solve r_n = φ_n + a_n(φ_n) − φ_{n+1} = 0 (mod 1), a
    bidiagonal system: Newton's method with a_n' by a difference quotient; each step is the
    linear recursion δ_{n+1} = (1 + a_n') δ_n + r_n, solved with cumulative products and
    sums, and evaluates every reversal in one vectorised call (3–4 steps from the rotation by
    the mean advance, measured; fewer from ``guess``, the phases of a previous pass). The
    slope a_n' is taken once, at the start (a chord method: the phases move by less than
    1e-3 after it). Entries whose phases do not settle to 1e-13 within ``_NEWTON_STEPS`` are
    summed reversal by reversal (``_reversal_pass``).
    """
    used = _terms(q) if n_terms is None else np.asarray(n_terms)
    count = int(np.max(used))
    entries = len(q)
    every = spiral.repeated(count)  # entry e, reversal n at e * count + n
    theta = np.repeat(spiral.theta, count)
    log_modulus = np.repeat(spiral.log_modulus, count)
    radius = np.repeat(r_star, count) if radii is None else np.ravel(np.asarray(radii)[:count].T)
    state = every.start(np.zeros(entries * count))
    active = np.ones(entries * count, dtype=bool)

    def reversal(phase: FloatArray) -> ComplexArray:
        return every.reverse(phase, radius, state, active)[0]

    def advance(phase: FloatArray) -> FloatArray:
        return (np.pi - np.angle(reversal(phase))) / theta

    if guess is None:
        grid = np.broadcast_to((np.arange(count) + 0.5) / count, (entries, count)).ravel()
        mean = advance(grid).reshape(entries, count).mean(axis=1)
        first = np.mod(np.pi / spiral.theta, 1.0)
        phase = np.mod(first[:, None] + np.arange(count) * mean[:, None], 1.0)
    else:
        phase = np.array(guess, dtype=float)
    step = 1e-7
    settled = np.zeros(entries, dtype=bool)
    counted = np.arange(count)[None, :] < used[:, None]
    slope, largest = None, np.inf
    for _ in range(_NEWTON_STEPS):
        flat = phase.ravel()
        moved = advance(flat)
        residual = np.mod(phase[:, :-1] + moved.reshape(entries, count)[:, :-1] - phase[:, 1:] + 0.5, 1.0) - 0.5
        residual = np.where(counted[:, 1:], residual, 0.0)  # an entry's phases beyond its terms: free
        settled = np.all(np.abs(residual) < 1e-13, axis=1)
        if np.all(settled):
            break
        if slope is None or np.max(np.abs(residual)) > 1e-3 * largest:  # the chord is not contracting fast: renew it
            slope = (advance(np.mod(flat + step, 1.0)) - moved).reshape(entries, count) / step
            products = np.cumprod(1 + slope[:, :-1], axis=1)
        largest = np.max(np.abs(residual))
        # δ_{n+1} = g_n δ_n + r_n, δ_0 = 0: δ_n = P_n Σ_{k<n} r_k/P_{k+1}, P_n = Π_{k<n} g_k
        correction = products * np.cumsum(residual / products, axis=1)
        if not np.all(np.isfinite(correction)):
            break
        phase[:, 1:] = np.mod(phase[:, 1:] + correction, 1.0)
    after = reversal(phase.ravel())
    alpha = np.angle(after)
    decrement = ((radius - np.abs(after) * np.exp(-alpha / theta * log_modulus)) / 2).reshape(entries, count)
    decrement = np.where(counted, decrement, 0.0)
    discount = np.exp(-np.arange(1, count + 1)[None, :] * np.log(q)[:, None])
    final = np.exp(-used * np.log(q))
    total = np.sum(2 * decrement * discount, axis=1) + 2 * (decrement.sum(axis=1) / used) * final / (q - 1)
    if not np.all(settled):
        rest = ~settled
        kept = None if radii is None else np.asarray(radii)[:, rest]
        value, sequential, _ = _reversal_pass(
            spiral.take(rest),
            q[rest],
            r_star[rest],
            radii=kept,
            n_terms=None if n_terms is None else used[rest],
            keep=True,
        )
        total[rest] = value
        decrement[rest] = 0.0
        sequential = cast(FloatArray, sequential)  # keep=True: the decrements are kept
        decrement[rest, : len(sequential)] = sequential.T
    return total, (decrement.T if keep else None), used, phase


def phase_resolved_critical_position(p: FloatArray, psi: ArrayLike, delta: ArrayLike) -> FloatArray:
    """x0_crit = f0 (1 + 2 Σ_{n≥1} D_n q_b^{−n}) with the phase-resolved decrements D_n.

    ``derive_discounted_decrement_sum``: the radius before reversal n obeys
    R_{n+1} = q_b (R_n − 2 f0 D_n) and stays bounded iff x0 − f0 = 2 f0 Σ D_n q_b^{−n}. The
    exact jump R_n − 2 f0 e(φ_n) turns the spiral by α_n = arg(R_n − 2 f0 e) and so moves
    the next crossing by −α_n/θ_b samples:
    D_n = [R_n − |R_n − 2 f0 e(φ_n)| |λ_b|^{−α_n/θ_b}]/(2 f0),
    φ_{n+1} = frac(φ_n + (π − α_n)/θ_b), φ_1 = frac(π/θ_b) for a start at rest at a sample.
    A first pass takes every R_n on the peak map's fixed radius R* = 2 q_b f0/(q_b − 1); the
    radii are then made self-consistent for ``_DAMPED_SELF_CONSISTENT_P`` < p <=
    ``_DAMPED_ITERATED_MAX_P`` (:func:`bounded_orbit_excess`, as for the delayed loop), per
    entry keeping the first pass where they do not settle within ``_DAMPED_MAX_PASSES``.
    """
    spiral = Spiral(p, delta)
    growing = classify(spiral, p, delta)
    out = np.full(np.shape(spiral.det), np.inf)
    if not np.any(growing):
        return out
    sub = spiral.take(growing)
    q, r_star = sub.growth()
    iterate = (sub.p > _DAMPED_SELF_CONSISTENT_P) & (sub.p <= _DAMPED_ITERATED_MAX_P)
    total = np.empty(np.shape(q))
    settled = np.zeros(np.shape(q), dtype=bool)
    if np.any(iterate):
        total[iterate], settled[iterate] = bounded_orbit_excess(
            sub.take(iterate), max_passes=_DAMPED_MAX_PASSES, vectorised=True
        )
    if not np.all(settled):  # the first pass on R*: small p, and per entry where the radii do not settle
        first = sub.take(~settled)
        total[~settled] = _vector_pass(first, *first.growth())[0]
    f0 = np.asarray(psi, float)[growing] / p[growing]
    out[growing] = f0 * (1 + total)
    return out


def _orbit_radii(decrements: FloatArray, used: IntArray, q: FloatArray) -> FloatArray:
    """R_n/f0 = 2 Σ_{k≥0} D_{n+k} q^{−k}: the recursion R_{n+1} = q (R_n − 2 f0 D_n) solved backwards.

    The tail beyond the last term an entry summed is taken with its mean decrement.
    """
    radii = np.empty_like(decrements)
    later = 2 * (decrements.sum(axis=0) / used) * q / (q - 1)  # R_{N+1}: the tail's mean decrement
    for n in range(len(decrements) - 1, -1, -1):
        later = np.where(n < used, 2 * decrements[n] + later / q, later)
        radii[n] = later
    return radii


#: passes of the radius iteration for the damped spiral before its entry falls back to the first
#: pass (at most 15 needed on the Ch. 5 notebook's grid of 13 gains 0.2 <= p <= 4 times 8 dampings)
_DAMPED_MAX_PASSES = 20

#: up to this p the damped first pass is already self-consistent (the radius iteration changes
#: x0_crit by at most 4e-12 for p <= 0.1, 0 <= δ <= 0.9 δ_NS, measured): it is skipped there,
#: where the reversals are many and a pass costs most
_DAMPED_SELF_CONSISTENT_P = 0.1

#: above this p (fewer than two samples per half cycle at δ = 0) reversals stick, which the 2-D
#: spiral does not model: the radii settle for few gains (at δ = 0 on the 11 gains 4 < p <= 10.68
#: of ``tests/test_ch3_formulas.py`` only at p = 4.6, and there −2.55 % against −2.07 % for the
#: first pass), so the first pass is the value
_DAMPED_ITERATED_MAX_P = 4.0


def bounded_orbit_excess(
    spiral: _SpiralModel[_Crossing, _After], *, rtol: float = 1e-12, max_passes: int = 200, vectorised: bool = False
) -> tuple[FloatArray, BoolArray]:
    """x0/f0 − 1 of the bounded orbit: the decrements and the radii made self-consistent.

    The first pass evaluates every reversal on the fixed radius R* (the first-order
    method of :func:`phase_resolved_critical_position`). On the bounded orbit the radius
    before reversal n is the discounted sum of the decrements still to come,
    R_n = 2 f0 Σ_{k≥0} D_{n+k} q^{−k} (:func:`_orbit_radii`); the next pass evaluates the
    reversals on these R_n, until x0/f0 changes by less than ``rtol``. Returns
    (x0/f0 − 1, settled): where an entry has not settled within ``max_passes`` its last
    value is returned with ``settled`` False (the caller decides). ``vectorised``: each pass
    by :func:`_vector_pass` (for a spiral whose state at a crossing is its phase). Anderson mixing of the
    passes was tried and settles less often (nine gains of 2.41 ... 2.43 with the delay
    instead of three): where the substitution stalls, the pass map is not smooth (the
    reversal phases nearly lock).
    """
    q, r_star = spiral.growth()
    phases = None  # a vectorised pass starts from the phases of the previous one

    def one_pass(
        radii: FloatArray | None = None, n_terms: IntArray | None = None
    ) -> tuple[FloatArray, FloatArray, IntArray]:
        nonlocal phases
        if not vectorised:
            excess, decrements, used = _reversal_pass(spiral, q, r_star, radii, n_terms, keep=True)
        else:
            excess, decrements, used, phases = _vector_pass(spiral, q, r_star, radii, n_terms, keep=True, guess=phases)
        return excess, cast(FloatArray, decrements), used  # keep=True: the decrements are kept

    excess, decrements, used = one_pass()
    settled = np.zeros(np.shape(excess), dtype=bool)
    for _ in range(max_passes):
        previous = excess
        excess, decrements, _ = one_pass(radii=_orbit_radii(decrements, used, q), n_terms=used)
        settled = np.abs(excess - previous) <= rtol * (1 + np.abs(excess))
        if np.all(settled):
            break
    return excess, settled


def _delayed_root_offset(p: FloatArray) -> ComplexArray:
    """u = λ_d − 1 of the dominant root of the unit-delay cubic, to full relative precision.

    With λ = 1 + u the cubic λ³ − 2λ² + (1 + p/2)λ + p/2 reads u³ + u² + (p/2)u + p = 0
    (``tests/test_ch3_formulas.py::test_delayed_shifted_cubic``), whose terms do not cancel
    as p → 0 (u ≈ i√p + p/4). Newton's method on it polishes the root of
    ``delayed_dominant_root`` (an eigenvalue, accurate to ~1e-16 absolute only, so to
    1e-16/√p relative in u) to a few ulp of u.
    """
    from .ch3 import delayed_dominant_root  # ch3 imports this module at its top

    u = np.atleast_1d(np.asarray(delayed_dominant_root(p), complex)) - 1
    for _ in range(3):  # quadratic convergence from 1e-16/√p relative
        u = u - (((u + 1) * u + p / 2) * u + p) / ((3 * u + 2) * u + p / 2)
    return u


class DelayedSpiral:
    """The unit-delay loop (t_s = 1) in the modes of its map M, and its reversal period.

    M (``delayed_map``) has the growing complex pair λ = |λ| e^{iθ} and a real root μ,
    |μ| < 1. With left eigenvectors ℓ M = λ ℓ, ℓ_μ M = μ ℓ_μ, both normalised by
    ℓ·c = 1 on the centre direction c = (1, 0, 1) (the fixed point (−s f0, 0, −s f0) of
    ``derive_delayed_fixed_point`` over f0; read off the derived slide map, b(0) = −2c), the
    centred scaled state y = (x_j, t_s v_j, x_{j−1})/f0 − c splits into Z = ℓ·y, multiplied
    by λ per sample, and ζ = ℓ_μ·y, multiplied by μ. Unlike the 2-D spiral the state at a
    crossing is Z together with ζ (the decaying mode, which moves the velocity zero), and
    a reversal may end in a stick of one or two periods (``derive_delayed_reversal``).
    """

    def __init__(self, p: ArrayLike):
        self.p = np.ravel(np.asarray(p, float))
        u = _delayed_root_offset(self.p)  # λ − 1, to full relative precision
        self.lam = 1 + u
        # the product of the roots is −p/2: μ = −p/(2|λ|²), no cancellation as μ → 0
        self.mu = -self.p / (2 * np.abs(self.lam) ** 2)
        zeros = np.zeros_like(self.p)
        self.centre = -_formula("delayed_reversal_slide").unchecked(self.p, zeros)[:, :, 3] / 2
        # of M = [[1, 1, −p/2], [0, 1, −p], [1, 0, 0]] (t_s = 1) with the eigenvalue ν = 1 + w:
        # left ℓ ∝ (1, 1/w, w) (ℓ·c = ν for c = (1, 0, 1)), right r ∝ (ν, −p/w, 1); written
        # with w rather than computed, because the pair is ill-conditioned as p → 0 (it meets at 1)
        self.left, right_lam = self._eigenvectors(self.lam, u)
        left_mu, right_mu = self._eigenvectors(self.mu + 0j, self.mu - 1 + 0j)
        self.left_mu = left_mu.real
        # y = R (Z, conj Z, ζ): the right eigenvectors, dual to the three left ones
        self.right = np.stack([right_lam, right_lam.conj(), right_mu], axis=-1)
        self.modulus = np.abs(self.lam)
        self.theta = np.arctan2(u.imag, 1 + u.real)
        # ln|λ| = ln(1 + 2 Re w + |w|²)/2, both terms positive: no cancellation as p → 0
        self.log_modulus = 0.5 * np.log1p(2 * u.real + np.abs(u) ** 2)

    def _eigenvectors(self, nu: ComplexArray, w: ComplexArray) -> tuple[ComplexArray, ComplexArray]:
        """(ℓ, r) of M for its eigenvalue ν = 1 + w, ℓ·c = 1 and ℓ·r = 1."""
        one = np.ones_like(nu)
        left = np.stack([one, 1 / w, w], axis=-1) / nu[:, None]
        right = np.stack([nu, -self.p / w, one], axis=-1)
        return left, right / np.sum(left * right, axis=-1, keepdims=True)

    def growth(self) -> tuple[FloatArray, FloatArray]:
        """(q, R*/f0): q = |λ|^{π/θ} and 2q/(q − 1), with expm1 (no cancellation as p → 0)."""
        log_q = np.pi * self.log_modulus / self.theta
        return np.exp(log_q), 2 * np.exp(log_q) / np.expm1(log_q)

    def _state(self, Z: ComplexArray, zeta: FloatArray) -> FloatArray:
        return np.einsum("nij,nj->ni", self.right, np.stack([Z, Z.conj(), zeta + 0j], axis=-1)).real

    def _turn(self, Z: ComplexArray, zeta: FloatArray, step: IntArray) -> tuple[ComplexArray, FloatArray]:
        """Z and ζ ``step`` samples later (step may be −1)."""
        return Z * self.lam**step, zeta * self.mu ** step.astype(float)

    def start(self, excess: FloatArray) -> FloatArray:
        """ζ at the sample before the first crossing: y_0 = (x0/f0 − 1) c, held sample x0, at rest."""
        return excess * self.mu ** np.floor(np.pi / self.theta)

    def reverse(
        self, phase: FloatArray, radius: FloatOrArray, zeta: FloatArray, active: BoolArray
    ) -> tuple[ComplexArray, tuple[FloatArray, IntArray]]:
        """Z at the crossing after the reversal period, and (ζ after it, the index of that sample).

        The sample before the crossing at j + φ has Z = R |λ|^{−φ} e^{i(π − θφ)} and the
        carried ζ; the velocity vanishes at the fraction y_v/(p y_prev) of its period
        (``derive_delayed_reversal``); if that is outside [0, 1] the zero falls in the
        neighbouring period (the decaying mode moves it). The derived slide or stick maps
        give the state after the period (two periods if the held x_j is in the band too),
        whose Z is turned back to the crossing. Entries
        that are not ``active`` (their sum has ended) are carried along unchecked.
        """
        Z = radius * self.modulus ** (-phase) * np.exp(1j * (np.pi - self.theta * phase))
        shift = np.zeros(len(self.p), dtype=int)
        for _ in range(3):
            y = self._state(Z, zeta)
            fraction = y[:, 1] / (self.p * y[:, 2])  # derive_delayed_reversal: τ*/t_s = y_v/(p y_prev)
            step = np.where(active, (fraction > 1).astype(int) - (fraction < 0), 0)
            if not np.any(step):
                break
            Z, zeta = self._turn(Z, zeta, step)
            shift += step
        if np.any(active & ~((fraction >= 0) & (fraction <= 1))):
            raise ValueError(
                "no velocity zero near the crossing (outside the validity range of the phase-resolved delayed peak map)"
            )
        sigma = 1.0 - np.clip(np.nan_to_num(fraction), 0.0, 1.0)
        # the stick tests with the held forces (|x_{j-1}| <= f0, then |x_j| <= f0), x/f0 = y + c
        stick = np.abs(y[:, 2] + self.centre[:, 2]) <= 1
        twice = stick & (np.abs(y[:, 0] + self.centre[:, 0]) <= 1)
        maps = _formula("delayed_reversal_slide").unchecked(self.p, sigma)
        for name, mask in (("delayed_reversal_stick", stick & ~twice), ("delayed_reversal_stick_two", twice)):
            if np.any(mask):
                maps[mask] = _formula(name).unchecked(self.p[mask], sigma[mask])
        after = np.einsum("nij,nj->ni", maps[:, :, :3], y) + maps[:, :, 3]
        # the body must move on after it: the held x* outside the band (else it would stop for good)
        if np.any(active & twice & (np.abs(after[:, 0] + self.centre[:, 0]) <= 1)):
            raise ValueError(
                "the body would stop at a reversal (outside the validity range of the phase-resolved delayed peak map)"
            )
        end = shift + 1 + twice  # the sample after the reversal, counted from the one before the crossing
        lag = end - phase
        Z_after = np.sum(self.left * after, axis=-1) * self.modulus ** (-lag) * np.exp(-1j * self.theta * lag)
        return Z_after, (np.sum(self.left_mu * after, axis=-1), end)

    _FIELDS = ("p", "lam", "mu", "centre", "left", "left_mu", "right", "modulus", "theta", "log_modulus")

    def repeated(self, count: int) -> DelayedSpiral:
        """The spiral with every entry repeated ``count`` times, for a vectorised pass."""
        part = object.__new__(DelayedSpiral)
        for name in self._FIELDS:
            setattr(part, name, np.repeat(getattr(self, name), count, axis=0))
        return part

    def take(self, mask: BoolArray) -> DelayedSpiral:
        """The spiral of the entries where ``mask`` holds."""
        return DelayedSpiral(self.p[mask])

    def carry(self, state: tuple[FloatArray, IntArray], phase: FloatArray, advance: FloatArray) -> FloatArray:
        """ζ at the sample before the next crossing, at j + φ + advance."""
        zeta, end = state
        return zeta * self.mu ** (np.floor(phase + advance) - end)


#: below this p the delayed phase-resolved value is its small-p closed form, the peak map
#: f0 (q_d + 1)/(q_d − 1) on the accurate root: the recursion differs from it by 0.0039 p²
#: (3.9e-11 at p = 1e-4, 1.5e-10 at 2e-4, measured; ``test_delayed_phase_resolved_small_gain``)
#: while its cost grows like 1/√p reversals (0.3 s per call at p = 1e-4)
DELAYED_SMALL_GAIN = 1e-4

#: up to this p no reversal sticks and the first pass on R* is already self-consistent (the
#: radius iteration changes x0_crit by 9e-15 at p = 0.01 and 9.2e-12 at 0.03, measured): it is skipped
_DELAYED_SELF_CONSISTENT_P = 0.03


def delayed_phase_resolved_critical_position(p: ArrayLike, psi: ArrayLike) -> FloatArray:
    """x0_crit [m] of the unit-delay loop: the bounded orbit of the phase-resolved recursion.

    The decrements come from the exact reversal period of the delayed loop (slide or stick)
    on the 3-D state of :class:`DelayedSpiral`; :func:`bounded_orbit_excess` makes them
    consistent with the radii of the orbit they belong to (for p > ``_DELAYED_SELF_CONSISTENT_P``;
    below, the first pass is consistent already). For p <= ``DELAYED_SMALL_GAIN``
    the small-p closed form f0 (q_d + 1)/(q_d − 1) (with the eigenvalues of
    :class:`DelayedSpiral`, to full precision). ValueError where the orbit does not settle.
    Inputs validated by the caller.
    """
    p_, psi_ = np.broadcast_arrays(np.asarray(p, float), np.asarray(psi, float))
    flat = np.ravel(p_)
    excess = np.empty(flat.shape)
    small = flat <= DELAYED_SMALL_GAIN
    if np.any(small):
        excess[small] = DelayedSpiral(flat[small]).growth()[1] - 2  # (q + 1)/(q − 1) − 1 = 2/(q − 1)
    first = ~small & (flat <= _DELAYED_SELF_CONSISTENT_P)
    if np.any(first):
        spiral = DelayedSpiral(flat[first])
        excess[first] = _vector_pass(spiral, *spiral.growth())[0]
    iterate = flat > _DELAYED_SELF_CONSISTENT_P
    if np.any(iterate):
        value, settled = bounded_orbit_excess(DelayedSpiral(flat[iterate]))
        if not np.all(settled):
            bad = flat[iterate][~settled][0]
            raise ValueError(
                f"p={float(bad)!r}: the phase-resolved delayed orbit does not settle here "
                "(its decrements and radii are not self-consistent: near p = 2.43 the reversal "
                "phases nearly lock); use method='peak_map' or the simulated boundary"
            )
        excess[iterate] = value
    return psi_ / p_ * (1 + excess.reshape(p_.shape))
