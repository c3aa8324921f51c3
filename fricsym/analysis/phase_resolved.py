"""The phase-resolved peak recursion of §5.2: an iteration over reversals, not a formula.

``fs.formulas.critical_initial_position_damped(..., method="phase_resolved")`` (and
``fs.formulas.reversal_jump_factor``) call into this module; it combines the generated
formulas of ``fricsym.derive.ch5_viscous_friction`` (W_b, the reversal fraction, the
partial-period response g) in a loop over the reversals of the frictionless spiral.
numpy only; the generated formulas are fetched with ``fricsym.formulas.formula``.
"""
from __future__ import annotations

import numpy as np

__all__ = ["PHASE_RESOLVED_MAX_TERMS", "Spiral", "classify", "phase_resolved_critical_position"]

#: terms of the discounted decrement sum before the tail is summed with the mean decrement
PHASE_RESOLVED_MAX_TERMS = 4000

#: the sum stops once the discount q_b^{-n} of every entry is below this
_DISCOUNT_TOLERANCE = 1e-12


def _formula(name):
    from ..formulas import formula

    return formula(name)


def _W_damped(p, delta, t_s):
    from ..formulas.ch5 import W_damped

    return W_damped(p, delta, t_s)


def _small_delta():
    from ..formulas.ch5 import SMALL_DELTA

    return SMALL_DELTA


class Spiral:
    """Eigen-structure of W_b (t_s = 1): λ_b = |λ_b| e^{iθ_b}, Z = y_x + γ y_v (derived γ)."""

    def __init__(self, p, delta):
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

    def take(self, mask):
        """The spiral of the entries where ``mask`` holds (1-D), without recomputing W_b."""
        part = object.__new__(Spiral)
        for name in self._FIELDS:
            setattr(part, name, np.broadcast_to(getattr(self, name), np.shape(mask))[mask])
        part._flatten()
        return part

    def _flatten(self):
        """The constants of the jump-factor loop, flattened once."""
        flat = [np.ravel(a) for a in np.broadcast_arrays(self.p, self.delta, self.gamma, self.theta, self.modulus)]
        delta = flat[1].real
        self._flat = (flat[0].real, delta, flat[2], flat[3].real, flat[4].real, delta > 0, delta < _small_delta())

    def jump_factor(self, phase):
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
            raise ValueError("reversal_jump_factor: no velocity zero in the period of the crossing "
                             "(outside the validity range of the phase-resolved peak map)")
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


def classify(spiral, p, delta):
    """Which entries grow (det W_b > 1, complex pair); ValueError where the peak map does not apply."""
    schur_stable = (spiral.det < 1) & (1 + spiral.trace + spiral.det > 0)
    growing = spiral.complex_pair & (spiral.det > 1)
    bad = ~(schur_stable | growing | (spiral.complex_pair & (spiral.det <= 1)))
    if np.any(bad):
        i = np.flatnonzero(np.ravel(bad))[0]
        pv, dv = np.broadcast_to(p, bad.shape).ravel()[i], np.broadcast_to(delta, bad.shape).ravel()[i]
        raise ValueError("critical_initial_position_damped: W_b has real eigenvalues outside the unit "
                         f"circle for p={float(pv)!r}, delta={float(dv)!r} (no oscillation to which the peak "
                         "map applies; valid: W_b Schur stable, or a complex pair, tr(W_b)^2 < 4 det(W_b): "
                         "p < 16 for delta = 0, less with damping)")
    return growing


def phase_resolved_critical_position(p, psi, delta):
    """x0_crit = f0 (1 + 2 Σ_{n≥1} D_n q_b^{−n}) with the phase-resolved decrements D_n.

    ``derive_discounted_decrement_sum``: the radius before reversal n obeys
    R_{n+1} = q_b (R_n − 2 f0 D_n) and stays bounded iff x0 − f0 = 2 f0 Σ D_n q_b^{−n}. The
    exact jump R_n − 2 f0 e(φ_n) turns the spiral by α_n = arg(R_n − 2 f0 e) and so moves
    the next crossing by −α_n/θ_b samples; both effects are evaluated on the peak map's
    fixed radius R* = 2 q_b f0/(q_b − 1) (first order in the deviation of R_n from it):
    D_n = [R* − |R* − 2 f0 e(φ_n)| |λ_b|^{−α_n/θ_b}]/(2 f0),
    φ_{n+1} = frac(φ_n + (π − α_n)/θ_b), φ_1 = frac(π/θ_b) for a start at rest at a sample.
    """
    spiral = Spiral(p, delta)
    growing = classify(spiral, p, delta)
    out = np.full(np.shape(spiral.det), np.inf)
    if not np.any(growing):
        return out
    sub = spiral.take(growing)
    q = sub.det ** (np.pi / (2 * sub.theta))  # |λ_b|^{π/θ_b}
    r_star = 2 * q / (q - 1)  # in units of f0
    phase = np.mod(np.pi / sub.theta, 1.0)
    total = np.zeros_like(q)
    decrement_sum = np.zeros_like(q)
    discount = np.ones_like(q)
    log_modulus = np.log(sub.modulus)
    n_terms = 0
    for n_terms in range(1, PHASE_RESOLVED_MAX_TERMS + 1):
        discount = discount / q
        e = sub.jump_factor(phase)
        after = r_star - 2 * e
        alpha = np.angle(after)
        decrement = (r_star - np.abs(after) * np.exp(-alpha / sub.theta * log_modulus)) / 2
        total += 2 * decrement * discount
        decrement_sum += decrement
        phase = np.mod(phase + (np.pi - alpha) / sub.theta, 1.0)
        if np.all(discount < _DISCOUNT_TOLERANCE):
            break
    # tail Σ_{n > N} q^{-n} = q^{-N}/(q − 1), summed with the mean decrement (equidistributed phases)
    total += 2 * (decrement_sum / n_terms) * discount / (q - 1)
    f0 = np.asarray(psi, float)[growing] / p[growing]
    out[growing] = f0 * (1 + total)
    return out


