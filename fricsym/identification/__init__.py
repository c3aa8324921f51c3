"""Identify inertia and Coulomb friction from a measured decay (the thesis' Figs. 2.5, 2.9-2.11).

Two experiments, both in physical units (metres or radians, seconds):

* :func:`fit_decay` — the **P-controlled** sampled loop (thesis Eqs. 2.16, 2.21, 2.22):
  after a step the position decays with a concave envelope and stops in finite time.
  It estimates the mass m (the inertia J) and the friction f_C (the torque tau_C), with
  standard uncertainties and the residual.
* :func:`fit_free_decay` — the **uncontrolled** decay with a physical stiffness (thesis
  Fig. 2.5, Eqs. 2.23-2.26): J phi'' + k_t phi + tau_C sgn(phi') = 0, whose peaks lie on a
  straight line. Knowing J it estimates k_t and tau_C.
* :func:`read_decay_csv` reads a two-column (time, position) CSV file — the shape a Simulink
  or oscilloscope export gives — in one call.

Method (both fits)
------------------
1. *Reversal structure* (a starting point in closed form). The record's peaks are found with
   a hysteresis of a few quanta, their spacing gives the frequency and their decrement the
   friction: for the sampled loop the peak map A_{n+1} = q (A_n - f0) - f0 with the growth
   q = |lambda|^(pi/theta) of the frictionless loop's dominant eigenvalue lambda (derived
   for §3.3; here lambda is computed from the exact simulator's one-period map, so delay,
   damping, stiffness and a derivative gain are covered); for the free decay the linear
   envelope of slope -2 f0 omega_n/pi (Eq. 2.26).
2. *Exact simulation* (the estimate). ``scipy.optimize.least_squares`` adjusts (ln m,
   ln f_C, x0) — (ln k_t, ln tau_C, x0, v0) for the free decay — so that the exact
   simulator (``fs.simulate``, ``simulate_continuous``) reproduces every recorded sample.
   The standard uncertainties (``fit_free_decay``; ``fit_decay``: below) are those of the
   linearised least-squares problem, s^2 (J^T J)^-1 with s^2 = RSS/(n - n_par): honest when
   the residuals are independent,
   which is why the resting tail of the record is cut off (see below).

Why the fit is robust to the discontinuity at the stop
------------------------------------------------------
What jumps at the stop is the *stop time* (a whole number of samples) and the number of
reversals; the *positions* do not jump. With Coulomb friction, a parameter change that
turns "sticks at sample j" into "moves on" starts a motion whose size is proportional to
the excess of the held force over f_C, so every sampled position x_j is a continuous
(piecewise smooth) function of m, f_C and x0. The fit therefore compares positions, never
stop times or counts of reversals, and the cost is a continuous function with only kinks,
on which a trust-region least-squares step is well defined. The model is *not* quantised:
quantising the simulated positions would make the cost piecewise constant (zero gradient
almost everywhere); the encoder's rounding is instead treated as measurement noise of
variance quantum^2/12. Finally, the reversal-structure estimate starts the search in the
right basin (an oscillatory decay has many local minima one half cycle apart).

Quantisation in the loop
------------------------
The encoder also quantises what the *controller* sees. ``fit_decay(..., quantised_loop=True)``
passes ``quantum`` to ``SampledOscillator``. The default
models only the measurement's quantisation; a loop quantum moves the held force by at most
k_p quantum/2, small against f_C when quantum << f_C/k_p (the disk: 3.1 mrad against 96 mrad).

Uncertainty, rest and goodness of fit (``fit_decay``): the fitted window ends three samples
after the fitted model's own stop (from a robust first window); the bars are the fit's linear
response to error vectors drawn from the encoder's rounding with a random sub-count offset plus
the noise left in the residual ("linearised bootstrap"), widened along the profile likelihood
of tau_C where it is flatter than the Gaussian, a "parametric bootstrap" with fewer than four
reversals, and ``k_p_std``/``t_s_std`` propagated. The reduced chi^2 against the resting tail's
noise floor flags a misfit (> 3) and names the parameter that would fix it. Measured in
``tests/test_identification_calibration.py`` (an independent oracle generator, the thesis disk,
2000 counts/rev, noise 0-5 mrad, starts 0.8 and 1.2 rad, 128 fits): 1-sigma coverage 68 % (J),
65 % (tau_C), 2-sigma 98 % and 95 %, no error beyond 2.3 sigma.
The free decay (the Ch. 2 pendulum, J = 1e-3 kg m^2,
k_t = 0.1 N m/rad, tau_C = 2.3 mN m, 2 ms samples) gives k_t within 0.018 % and tau_C within
0.10 % without noise; the linear-envelope start alone is up to 4 % off. Without noise the
rounding errors of neighbouring slow samples are correlated, so the bars are then only
indicative (free decay: 1-sigma coverage 40-80 %).

Modules, one job each: :mod:`.io` (the CSV reader, :class:`DecayRecord`), :mod:`.signal`
(the record's checks, peaks, rest and the encoder's quantiser), :mod:`.results` (the fits'
result types) and :mod:`.fit` (:func:`fit_decay`, :func:`fit_free_decay`).
"""

from .fit import fit_decay, fit_free_decay
from .io import DecayRecord, read_decay_csv
from .results import DecayFit, FreeDecayFit
from .signal import encoder_reading, find_peaks_hysteresis, quantise

__all__ = [
    "DecayFit",
    "FreeDecayFit",
    "DecayRecord",
    "fit_decay",
    "fit_free_decay",
    "read_decay_csv",
    "encoder_reading",
    "find_peaks_hysteresis",
    "quantise",
]


def __dir__() -> list[str]:
    return sorted(__all__)
