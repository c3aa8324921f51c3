"""Gain design in physical units: which gains settle from which step, how fast, how accurately.

``fs.design(J=..., tau_C=..., t_s=..., k_p=gains)`` (or ``m=..., f_C=...`` for a slide)
answers, for every gain, the questions an engineer tuning a sampled position loop with
Coulomb friction asks (thesis Ch. 2-5, in kilograms, newtons, radians and seconds):

* the **largest step that settles** [m (rad)]: the true critical initial position, found
  by the exact boundary search ``fs.analysis.critical_initial_position`` (below it the
  motion stops in finite time, above it the ZOH's energy input wins and it grows), with
  the derived formula beside it (``fs.formulas.critical_initial_position`` — the peak map
  of §3.3, the two-sample sticking orbit for 4 <= p <= 10 —, ``..._delayed`` with the unit
  delay, ``..._damped`` with viscous damping);
* the **settling time** from a given step [s]: when the exact simulator ``fs.simulate``
  says the body rests for good, and the error it rests at;
* the **final error band** [m (rad)]: the body can rest wherever the held force cannot
  break friction away, |x| <= (f_S + k_p quantum/2)/(k_p + k) (f_S = f_C unless stiction
  is given; the encoder reading is within quantum/2 of x): f_C/k_p for the plain loop
  (thesis Eq. 2.12);
* the **gain limits** of the frictionless loop: without friction and damping *no*
  P gain is stable (|lambda| = sqrt(1 + p/2) > 1, §3.1); viscous damping allows
  p < min(p_NS, p_flip) (``fs.formulas.stability_limit_gain``, Neimark-Sacker
  ``fs.formulas.neimark_sacker_gain``); PD control with the unit delay cannot stabilise
  k_p above p_max(delta) m/t_s^2 (``fs.formulas.pd_delayed_gain_limit``). Per gain, the
  spectral radius of the one-period map is computed from the exact simulator itself
  (:func:`loop_eigenvalues`), with ``fs.formulas.pd_stable`` beside it.

* the **hunting** with integral action k_i > 0 [Hz, m (rad)]: with stiction f_S > f_C the
  loop sticks off target, the integral winds up, breaks it loose, and it overshoots to a
  stick on the other side, for ever; ``fs.analysis.hunting_cycle`` measures the cycle's
  frequency (1/period between stick phases on one side) and amplitude (mean half
  peak-to-peak per cycle) on the exact run's velocity zeros in its steady state (the second
  half of a run lengthened until it holds >= 10 cycles), with the derived quasi-static cycle
  (``fs.formulas.hunting_period_quasi_static``, ``hunting_amplitude_quasi_static``) beside
  it. No hunting (k_i = 0, f_S = f_C, a run that settles, stops or diverges): frequency 0.0,
  amplitude 0.0, period ``inf``, ``hunting`` False. The frictionless PID loop's eigenvalues
  come from the simulator too, with the derived Jury region beside them.

* **tracking a ramp** (``ramp=V`` [m/s (rad/s)]): per gain the tracking error r - x at the
  end of an exact ramp run from rest, whether the ramp is followed ``"smooth"``-ly or
  ``"stick-slip"``s (``fs.analysis.ramp_response``; a loop unstable without friction
  ``"growing"``/``"diverged"``), and the critical velocity V_c below which it stick-slips
  (``fs.analysis.critical_velocity``). ``compensation=`` [N (N m)] adds the friction
  compensation f_hat_C sgn(v) to the controller in every answer. Defaults (no ramp, no
  compensation): the tracking columns are NaN/"" and not shown; every other answer is unchanged.

Stiction f_S, latency and the encoder quantum are passed to ``SampledOscillator`` only when
given (not default), integral action per gain; the error band's formula above covers f_S and
the quantum either way. The derived step formulas exist for the plain, delayed and damped P
loops only; elsewhere the ``formula`` columns are NaN.

``python -m fricsym design --J 431e-7 --tau-C 1.48e-3 --t-s 0.01 --out DIR`` prints the table
and writes the chart (:mod:`.cli`).

Modules, one job each: :mod:`.sweep` (:func:`design`, one pure task per gain),
:mod:`.result` (:class:`DesignResult`: table and chart), :mod:`.limits`
(:func:`loop_eigenvalues`, :class:`GainLimits`, :func:`error_band`), :mod:`.cli`.

``fs.design`` is this package *and* the function :func:`design`: ``fs.design(J=..., ...)``
calls it, while ``fs.design.DesignResult``, ``fs.design.error_band`` ... are the package's
names. Python cannot give the name ``fricsym.design`` to a function while a package of that
name exists (importing the package rebinds the name to it), so the package is made callable:
its ``__call__`` is :func:`design`, and ``inspect.signature(fs.design)`` is that of
:func:`design`.
"""

from __future__ import annotations

import inspect as _inspect
import sys as _sys
import types as _types
from typing import Any

from .limits import GainLimits, error_band, loop_eigenvalues
from .result import DesignResult
from .sweep import design

__all__ = ["design", "DesignResult", "GainLimits", "error_band", "loop_eigenvalues"]

#: what ``inspect.signature(fs.design)`` (and so the notebook's call tip) shows
__signature__ = _inspect.signature(design)


class _CallablePackage(_types.ModuleType):
    """``fs.design(...)`` is :func:`design` (module docstring: why the package is callable)."""

    def __call__(self, *args: Any, **kwargs: Any) -> DesignResult:
        return design(*args, **kwargs)


_sys.modules[__name__].__class__ = _CallablePackage


def __dir__() -> list[str]:
    return sorted(__all__)
