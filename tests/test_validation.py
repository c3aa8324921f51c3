"""Every public entry point rejects each kind of bad input with a ValueError naming the argument.

Table-driven: each entry is (label, callable taking keyword arguments, valid keyword
arguments, {argument: kind}); each kind expands to the bad values below (non-finite,
negative, zero, outside an open interval, not an integer, an unknown choice, and the same
hidden inside an array where arrays are accepted). Every generated formula of
``fs.formulas`` is checked from its own spec's domains, so a new formula is covered
automatically. The valid arguments are also called once, so that a table entry cannot
pass by rejecting everything.
"""

import math
import re

import numpy as np
import pytest

import fricsym as fs
from fricsym import friction as fr
from fricsym.formulas import specs
from fricsym.simulation import (
    SampledOscillator,
    simulate,
    simulate_batch,
    simulate_friction_loop,
    simulate_reference,
    simulate_rk4,
    simulate_smooth,
)
from fricsym.simulation.continuous import (
    DryFrictionOscillator,
    simulate_continuous,
    simulate_continuous_reference,
)

NAN, INF = math.nan, math.inf

# kind -> bad values; "array:" kinds put the bad value inside an otherwise valid array
BAD = {
    "finite": [NAN, INF, -INF, "abc"],
    "positive": [NAN, INF, -INF, -1.0, 0.0, -1e-300],
    "nonnegative": [NAN, INF, -1.0, -1e-300],
    "array:finite": [[0.5, NAN], [0.5, INF]],
    "array:positive": [[0.5, NAN], [0.5, -1.0], [0.5, 0.0]],
    "array:nonnegative": [[0.5, NAN], [0.5, -1.0]],
    "scalar": [np.array([1.0, 2.0])],
    "p<16": [16.0, 20.0, 0.0, -1.0, NAN, INF],
    "zeta<1": [1.0, 1.5, -0.1, NAN],
    "count>=0": [-1, 2.5, NAN, "3", True],
    "count>=1": [0, -1, 2.5, NAN, True],
    "delay": [2, -1, 0.5, True, NAN],
    "choice": ["bogus", 3],
    "positive_or_inf": [NAN, -INF, -1.0, 0.0, "abc"],
    "rtol": [0.0, -1e-9, 1.0, 2.0, NAN],
    "unit": [NAN, INF, -0.1, 1.1],
    "4<=p<=10.687": [3.99, 10.69, 0.0, -1.0, NAN, INF, [6.0, 12.0]],
    "eta*delta>-1": [-2.0, -3.0, [-0.5, -2.0]],
    "f_S>=f_C": [0.05, 0.0, -1.0, NAN, INF],  # with f_C = 0.1
    "latency<=t_s": [0.06, 1.0, -1e-3, NAN, INF],  # with t_s = 0.05
}


SYS = SampledOscillator(m=0.7, f_C=0.1, k_p=2.0, t_s=0.05)
SYS_DELAY = SYS.with_(delay=1)
OSC = DryFrictionOscillator(m=0.7, k=3.0, f_C=0.1, c=-0.05)
F = fs.formulas

# (label, function, valid kwargs, {arg: "kind[+kind]"})
TABLE = [
    # -- the system and the exact simulators ----------------------------------------
    (
        "SampledOscillator",
        SampledOscillator,
        dict(m=0.7, f_C=0.1, k_p=2.0, t_s=0.05),
        dict(
            m="positive+scalar",
            f_C="nonnegative+scalar",
            k_p="positive+scalar",
            t_s="positive+scalar",
            b="nonnegative+scalar",
            k="nonnegative+scalar",
            k_d="nonnegative+scalar",
            delay="delay",
            f_S="f_S>=f_C+scalar",
            k_i="nonnegative+scalar",
            latency="latency<=t_s+scalar",
            quantum="nonnegative+scalar",
        ),
    ),
    (
        "SampledOscillator.from_dimensionless",
        SampledOscillator.from_dimensionless,
        dict(p=0.3, psi=0.01),
        dict(
            p="positive+scalar",
            psi="nonnegative+scalar",
            t_s="positive",
            m="positive",
            delta="nonnegative",
            kappa="nonnegative",
            d="nonnegative",
            delay="delay",
        ),
    ),
    (
        "SampledOscillator.with_",
        SYS.with_,
        {},
        dict(m="positive", f_C="nonnegative", t_s="positive", b="nonnegative", delay="delay"),
    ),
    (
        "simulate",
        simulate,
        dict(sys=SYS, x0=1.0, n_samples=3),
        dict(x0="finite+scalar", v0="finite+scalar", n_samples="count>=0", divergence_factor="positive+scalar"),
    ),
    (
        "simulate (delay=1)",
        simulate,
        dict(sys=SYS_DELAY, x0=1.0, n_samples=3),
        dict(x_prev="finite+scalar", v_prev="finite+scalar"),
    ),
    (
        "simulate_batch",
        simulate_batch,
        dict(sys=SYS, x0=[1.0, 0.5], n_samples=3),
        dict(
            x0="finite+array:finite",
            v0="finite+array:finite",
            n_samples="count>=0",
            divergence_factor="positive+scalar",
        ),
    ),
    (
        "simulate_batch (delay=1)",
        simulate_batch,
        dict(sys=SYS_DELAY, x0=[1.0, 0.5], n_samples=3),
        dict(x_prev="finite+array:finite", v_prev="finite+array:finite"),
    ),
    (
        "simulate_reference",
        simulate_reference,
        dict(sys=SYS, x0=1.0, n_samples=2),
        dict(
            x0="finite+scalar",
            v0="finite",
            n_samples="count>=0",
            rtol="rtol",
            atol="positive",
            method="choice",
            stick_rtol="nonnegative",
            divergence_factor="positive",
        ),
    ),
    (
        "simulate_rk4",
        simulate_rk4,
        dict(sys=SYS, x0=1.0, n_samples=2),
        dict(
            x0="finite+scalar",
            v0="finite",
            n_samples="count>=0",
            steps_per_sample="count>=1",
            divergence_factor="positive",
        ),
    ),
    (
        "simulate_rk4 (delay=1)",
        simulate_rk4,
        dict(sys=SYS_DELAY, x0=1.0, n_samples=2),
        dict(x_prev="finite", v_prev="finite"),
    ),
    (
        "simulate_smooth",
        simulate_smooth,
        dict(sys=SYS, x0=1.0, n_samples=2, epsilon=1e-3),
        dict(
            x0="finite+scalar",
            n_samples="count>=0",
            epsilon="positive",
            rtol="rtol",
            atol="positive",
            method="choice",
            divergence_factor="positive",
        ),
    ),
    ("Trajectory.dense", simulate(SYS, 1.0, n_samples=4).dense, dict(t=[0.0, 0.1]), dict(t="finite+array:finite")),
    # -- the loop with any friction law -----------------------------------------------
    (
        "simulate_friction_loop",
        simulate_friction_loop,
        dict(sys=SYS, x0=1.0, law=fr.Coulomb(0.1), n_samples=2),
        dict(
            x0="finite+scalar",
            v0="finite+scalar",
            n_samples="count>=1",
            dense_per_sample="count>=1",
            rtol="rtol",
            method="choice",
        ),
    ),
    (
        "simulate_friction_loop (delay=1)",
        simulate_friction_loop,
        dict(sys=SYS_DELAY, x0=1.0, law=fr.Coulomb(0.1), n_samples=2),
        dict(x_prev="finite+scalar"),
    ),
    (
        "simulate_friction_loop (LuGre)",
        simulate_friction_loop,
        dict(sys=SYS, x0=1.0, law=fr.LuGre(1e4, 10.0, 0.0, 0.1, 0.15, 0.01), n_samples=1),
        dict(z0="finite"),
    ),
    # -- friction laws -----------------------------------------------------------------
    ("Coulomb", fr.Coulomb, dict(f_C=0.1), dict(f_C="nonnegative+scalar")),
    (
        "Coulomb.force",
        fr.Coulomb(0.1).force,
        dict(v=[0.1, 0.0]),
        dict(v="finite+array:finite", applied_force="finite+array:finite"),
    ),
    ("Stiction", fr.Stiction, dict(f_C=0.1, f_S=0.15), dict(f_C="nonnegative+scalar", f_S="nonnegative+scalar")),
    ("Viscous", fr.Viscous, dict(b=0.1), dict(b="nonnegative+scalar")),
    ("Viscous.force", fr.Viscous(0.1).force, dict(v=0.1), dict(v="finite+array:finite")),
    (
        "Stribeck",
        fr.Stribeck,
        dict(f_C=0.1, f_S=0.15, v_S=0.01),
        dict(f_C="nonnegative+scalar", f_S="nonnegative", v_S="positive+scalar", delta_S="positive", b="nonnegative"),
    ),
    ("Stribeck.force", fr.Stribeck(0.1, 0.15, 0.01).force, dict(v=0.1), dict(v="finite+array:finite")),
    (
        "stribeck_curve",
        fr.stribeck_curve,
        dict(v=0.1, f_C=0.1, f_S=0.15, v_S=0.01),
        dict(v="finite+array:finite", f_C="nonnegative+scalar", f_S="nonnegative", v_S="positive", delta_S="positive"),
    ),
    (
        "Karnopp",
        fr.Karnopp,
        dict(f_C=0.1, f_S=0.15, D_v=1e-3),
        dict(f_C="nonnegative", f_S="nonnegative", D_v="positive+scalar", b="nonnegative"),
    ),
    (
        "Karnopp.force",
        fr.Karnopp(0.1, 0.15, 1e-3).force,
        dict(v=0.1),
        dict(v="finite+array:finite", applied_force="finite"),
    ),
    (
        "SmoothCoulomb",
        fr.SmoothCoulomb,
        dict(f_C=0.1, epsilon=1e-3),
        dict(f_C="nonnegative", epsilon="positive+scalar"),
    ),
    ("SmoothCoulomb.force", fr.SmoothCoulomb(0.1, 1e-3).force, dict(v=0.1), dict(v="finite+array:finite")),
    ("Dahl", fr.Dahl, dict(f_C=0.1, sigma_0=1e4), dict(f_C="positive+scalar", sigma_0="positive", alpha="finite")),
    (
        "Dahl.state_derivative",
        fr.Dahl(0.1, 1e4).state_derivative,
        dict(v=0.1, z=0.0),
        dict(v="finite+array:finite", z="finite+array:finite"),
    ),
    (
        "LuGre",
        fr.LuGre,
        dict(sigma_0=1e4, sigma_1=10.0, sigma_2=0.0, f_C=0.1, f_S=0.15, v_S=0.01),
        dict(
            sigma_0="positive+scalar",
            sigma_1="nonnegative",
            sigma_2="nonnegative",
            f_C="positive",
            f_S="positive",
            v_S="positive",
            delta_S="positive",
        ),
    ),
    (
        "LuGre.force",
        fr.LuGre(1e4, 10.0, 0.0, 0.1, 0.15, 0.01).force,
        dict(v=0.1, z=0.0),
        dict(v="finite+array:finite", z="finite+array:finite"),
    ),
    (
        "LuGre.steady_state_force",
        fr.LuGre(1e4, 10.0, 0.0, 0.1, 0.15, 0.01).steady_state_force,
        dict(v=0.1),
        dict(v="finite+array:finite"),
    ),
    (
        "GeneralizedMaxwellSlip",
        fr.GeneralizedMaxwellSlip,
        dict(stiffness=[1e4, 2e4], weights=[0.6, 0.4], f_C=0.1, f_S=0.15, v_S=0.01, C=100.0),
        dict(
            f_C="positive+scalar",
            f_S="positive",
            v_S="positive+scalar",
            delta_S="positive",
            C="positive",
            sigma_2="nonnegative",
        ),
    ),
    (
        "GeneralizedMaxwellSlip.force",
        fr.GeneralizedMaxwellSlip([1e4, 2e4], [0.6, 0.4], 0.1, 0.15, 0.01, C=100.0).force,
        dict(v=0.1, z=[0.0, 0.0]),
        dict(v="finite+array:finite"),
    ),
    # -- the continuous oscillator (Ch. 4) ---------------------------------------------
    (
        "DryFrictionOscillator",
        DryFrictionOscillator,
        dict(m=0.7, k=3.0, f_C=0.1),
        dict(m="positive+scalar", k="positive+scalar", f_C="nonnegative+scalar", c="finite+scalar"),
    ),
    (
        "DryFrictionOscillator.from_ratios",
        DryFrictionOscillator.from_ratios,
        dict(omega_n=2.0, zeta=0.1, f0=0.05),
        dict(omega_n="positive", zeta="nonnegative", f0="nonnegative", m="positive"),
    ),
    (
        "simulate_continuous",
        simulate_continuous,
        dict(sys=OSC, x0=1.0, max_half_cycles=3),
        dict(
            x0="finite+scalar",
            v0="finite+scalar",
            t_end="positive_or_inf",
            max_half_cycles="count>=1",
            amplitude_limit="positive_or_inf",
        ),
    ),
    (
        "simulate_continuous_reference",
        simulate_continuous_reference,
        dict(sys=OSC, x0=1.0, max_half_cycles=2),
        dict(x0="finite", t_end="positive_or_inf", max_half_cycles="count>=1", amplitude_limit="positive_or_inf"),
    ),
    (
        "ContinuousTrajectory.dense",
        simulate_continuous(OSC, 1.0, max_half_cycles=3).dense,
        dict(t=[0.0, 0.5]),
        dict(t="nonnegative+array:nonnegative"),
    ),
    # -- the thesis' models --------------------------------------------------------------
    (
        "parameters.disk_model",
        fs.parameters.disk_model,
        dict(tau_C=1.48e-3),
        dict(tau_C="nonnegative", delay="delay", kappa="positive"),
    ),
    (
        "parameters.pendulum_model",
        fs.parameters.pendulum_model,
        dict(tau_C=1e-3, J=1e-4, k_t=0.01),
        dict(tau_C="nonnegative", J="positive", k_t="nonnegative", delay="delay", kappa="positive"),
    ),
    (
        "parameters.proportional_gain",
        fs.parameters.proportional_gain,
        dict(kappa=0.5),
        dict(kappa="positive+array:positive"),
    ),
    # -- composite formulas (fricsym/formulas/ch*.py) --------------------------------------
    (
        "critical_initial_position",
        F.critical_initial_position,
        dict(p=0.5, psi=0.01),
        dict(p="p<16+array:positive", psi="positive+array:positive", method="choice"),
    ),
    (
        "critical_initial_position (sticking orbit)",
        F.critical_initial_position,
        dict(p=6.0, psi=0.06, method="sticking_orbit"),
        dict(p="4<=p<=10.687", psi="positive"),
    ),
    (
        "critical_initial_position_delayed",
        F.critical_initial_position_delayed,
        dict(p=0.5, psi=0.01),
        dict(p="p<16+array:positive", psi="positive+array:positive"),
    ),
    ("delayed_dominant_root", F.delayed_dominant_root, dict(p=0.5), dict(p="p<16+array:positive")),
    (
        "number_of_half_cycles_to_stop",
        F.number_of_half_cycles_to_stop,
        dict(phi0=1.0, p=0.5, psi=0.01),
        dict(phi0="positive+array:positive", p="p<16", psi="positive"),
    ),
    ("special_subset_gain", F.special_subset_gain, dict(N=3), dict(N="count>=0")),
    (
        "continuous_peak_map",
        F.continuous_peak_map,
        dict(A=1.0, f0=0.05, zeta=0.1),
        dict(A="positive+array:positive", f0="nonnegative", zeta="zeta<1", damping="choice"),
    ),
    (
        "continuous_half_cycles_to_stop",
        F.continuous_half_cycles_to_stop,
        dict(A0=1.0, f0=0.05, zeta=0.1),
        dict(A0="positive", f0="positive+array:positive", zeta="zeta<1", damping="choice"),
    ),
    (
        "continuous_equivalent_peak",
        F.continuous_equivalent_peak,
        dict(x0=1.0, v0=0.2, f0=0.05, omega_n=2.0, zeta=0.1),
        dict(
            x0="finite+array:finite", v0="finite", f0="nonnegative", omega_n="positive", zeta="zeta<1", damping="choice"
        ),
    ),
    (
        "critical_initial_position_equivalent",
        F.critical_initial_position_equivalent,
        dict(p=0.5, psi=0.01),
        dict(p="p<16", psi="nonnegative", method="choice"),
    ),
    (
        "W_damped",
        F.W_damped,
        dict(p=0.5, delta=0.2, t_s=0.01),
        dict(p="positive+array:positive", delta="nonnegative+array:nonnegative", t_s="positive"),
    ),
    (
        "w_damped",
        F.w_damped,
        dict(psi=0.01, delta=0.2, t_s=0.01),
        dict(psi="nonnegative", delta="nonnegative", t_s="positive"),
    ),
    ("neimark_sacker_gain", F.neimark_sacker_gain, dict(delta=0.2), dict(delta="nonnegative+array:nonnegative")),
    ("flip_gain", F.flip_gain, dict(delta=0.2), dict(delta="positive+array:positive")),
    ("stability_limit_gain", F.stability_limit_gain, dict(delta=0.2), dict(delta="nonnegative")),
    (
        "critical_initial_position_damped",
        F.critical_initial_position_damped,
        dict(p=1.0, psi=0.01, delta=0.1),
        dict(p="positive", psi="nonnegative", delta="nonnegative+array:nonnegative", method="choice"),
    ),
    (
        "partial_period_response",
        F.partial_period_response,
        dict(sigma=0.5, delta=0.2),
        dict(sigma="unit+array:nonnegative", delta="nonnegative+array:nonnegative"),
    ),
    (
        "reversal_fraction",
        F.reversal_fraction,
        dict(delta=0.2, eta=-0.5),
        dict(delta="nonnegative+array:nonnegative", eta="finite+array:finite"),
    ),
    ("reversal_fraction (no velocity zero)", F.reversal_fraction, dict(delta=0.5, eta=-0.5), dict(eta="eta*delta>-1")),
    (
        "reversal_jump_factor",
        F.reversal_jump_factor,
        dict(p=2.0, delta=0.2, phase=0.3),
        dict(p="positive", delta="nonnegative", phase="unit+array:nonnegative"),
    ),
    ("pd_delayed_gain_limit", F.pd_delayed_gain_limit, dict(delta=0.2), dict(delta="nonnegative+array:nonnegative")),
    (
        "pd_stable",
        F.pd_stable,
        dict(p=0.5, d=1.0),
        dict(p="positive", d="nonnegative", delay="delay", delta="nonnegative"),
    ),
    (
        "latency_dominant_eigenvalue",
        F.latency_dominant_eigenvalue,
        dict(p=0.5, rho=0.3),
        dict(p="p<16+array:positive", rho="unit+array:nonnegative", d="nonnegative"),
    ),
    (
        "critical_initial_position_latency",
        F.critical_initial_position_latency,
        dict(p=0.5, psi=0.01, rho=0.3),
        dict(p="p<16", psi="positive+array:positive", rho="unit"),
    ),
    (
        "pd_latency_stable",
        F.pd_latency_stable,
        dict(p=0.5, d=1.0, rho=0.3),
        dict(p="positive", d="nonnegative", rho="unit+array:nonnegative"),
    ),
    # -- tracking (notebook 10) ------------------------------------------------------
    (
        "critical_velocity_sampled",
        F.critical_velocity_sampled,
        dict(p=0.3, psi=0.01, d=0.2, r_S=2.0, t_s=1.0),
        dict(p="positive", psi="positive", d="nonnegative", t_s="positive"),
    ),
    (
        "critical_velocity_continuous",
        F.critical_velocity_continuous,
        dict(p=0.3, psi=0.01, d=0.2, r_S=2.0, t_s=1.0),
        dict(p="positive", psi="positive", d="nonnegative", t_s="positive"),
    ),
    (
        "critical_initial_position_compensated",
        F.critical_initial_position_compensated,
        dict(p=0.3, psi=0.01, psi_hat=0.005),
        dict(p="positive", psi="positive", psi_hat="nonnegative"),
    ),
    (
        "largest_safe_compensation",
        F.largest_safe_compensation,
        dict(p=0.3, psi=0.01, x0=0.05),
        dict(p="positive", psi="positive"),
    ),
]

_GOOD_FOR_DOMAIN = {"positive": 0.7, "nonnegative": 0.3, "finite": -0.4}


def _generated_formula_entries():
    """One table entry per generated formula, from the domains of its FormulaSpec."""
    entries = []
    for name, spec in sorted(specs().items()):
        good, kinds = {}, {}
        for arg in spec.args:
            domain = spec.domain(arg)
            if domain.kind in ("open", "closed"):
                low, high = float(domain.low), float(domain.high)
                # the midpoint, or above a finite end of a half-infinite interval (r_S in (1, inf))
                good[arg] = 0.5 * (low + high) if np.isfinite(high) else low + 1.0
                kinds[arg] = (domain.kind, low, high)
            else:
                good[arg] = _GOOD_FOR_DOMAIN[domain.kind]
                kinds[arg] = f"{domain.kind}+array:{domain.kind}"
        entries.append((f"formulas.{name}", F.formula(name), good, kinds))
    return entries


def _bad_values(kind, good):
    if isinstance(kind, tuple) and kind[0] == "closed":  # [low, high]: outside, NaN, and in an array
        _, low, high = kind
        return [low - 1.0, high + 1.0, NAN, INF, [good, high + 1.0]]
    if isinstance(kind, tuple):  # an open interval (low, high): both ends, outside, NaN, and in an array
        _, low, high = kind
        return [low, high, low - 1.0, high + 1.0, NAN, INF, [good, high]]
    return [bad for part in kind.split("+") for bad in BAD[part]]


# entry points that still parse some arguments with their own checks instead of _validation
# (string -> ValueError there); the module's owner moves them onto _validation
_OWN_CHECKS = {"simulate_continuous", "simulate_continuous_reference"}


def _cases():
    cases = []
    for label, function, good, kinds in TABLE + _generated_formula_entries():
        for arg, kind in kinds.items():
            for bad in _bad_values(kind, good.get(arg)):
                # a string is a wrong type (TypeError), except where the argument is a choice of strings;
                # so is a bool where a number is asked for (True is not 1)
                error = (
                    TypeError
                    if (isinstance(bad, str) and "choice" not in str(kind)) or isinstance(bad, bool)
                    else ValueError
                )
                if label in _OWN_CHECKS:
                    error = (TypeError, ValueError) if isinstance(bad, (str, bool)) else ValueError
                cases.append(pytest.param(function, good, arg, bad, error, id=f"{label}-{arg}={bad!r}"))
    return cases


@pytest.mark.parametrize("function, good, arg, bad, error", _cases())
def test_bad_input_raises_value_error_naming_the_argument(function, good, arg, bad, error):
    with pytest.raises(error) as info:
        function(**{**good, arg: bad})
    message = str(info.value)
    # the argument is named as a word (not merely inside another name) and the message says
    # what is valid ("must ...", with the range or the choices)
    assert re.search(rf"(?<![\w.]){re.escape(arg)}(?!\w)", message), message
    assert "must" in message, message


@pytest.mark.parametrize("label, function, good", [pytest.param(e[0], e[1], e[2], id=e[0]) for e in TABLE])
def test_the_valid_arguments_of_each_entry_are_accepted(label, function, good):
    result = function(**good)
    # accepted: a value comes back (an object, or numbers that are not NaN; inf is a valid answer,
    # e.g. no velocity zero or no stop)
    assert result is not None
    if isinstance(result, (int, float, complex, np.number, np.ndarray, tuple)):
        assert not np.any(np.isnan(np.asarray(result, dtype=complex))), result


@pytest.mark.parametrize(
    "call, name",
    [
        (lambda: simulate(SYS, "1.2", n_samples=5), "x0"),
        (lambda: simulate(SYS, 1.0, b"0.1", n_samples=5), "v0"),
        (lambda: simulate(SYS, 1.0, n_samples="5"), "n_samples"),
        (lambda: simulate(SYS, 1.0, n_samples=5, divergence_factor="1e3"), "divergence_factor"),
        (lambda: simulate(SYS, None, n_samples=5), "x0"),
        (lambda: simulate_batch(SYS, ["1.0", 2.0], n_samples=5), "x0"),
        (lambda: simulate_batch(SYS, np.array(["1.0", "2.0"]), n_samples=5), "x0"),
        (lambda: simulate_batch(SYS, [1.0, 2.0], [0.0, None], n_samples=5), "v0"),
        (lambda: SampledOscillator(m="1", f_C=0.1, k_p=2.0, t_s=0.05), "m"),
        (lambda: SampledOscillator.from_dimensionless("0.3", 0.01), "p"),
    ],
)
def test_strings_bytes_and_none_are_not_numbers(call, name):
    """ "1.2" is never taken as 1.2: TypeError naming the argument."""
    with pytest.raises(TypeError, match=rf"\b{name}\b"):
        call()


def test_keyword_only_after_the_initial_state():
    with pytest.raises(TypeError):
        simulate(SYS, 1.0, 0.0, 5)
    with pytest.raises(TypeError):
        simulate_batch(SYS, [1.0], [0.0], 5)
    with pytest.raises(TypeError):
        SampledOscillator(0.7, 0.1, 2.0, 0.05, 0.3)


def test_unknown_field_of_with_is_named():
    with pytest.raises(ValueError, match="bogus"):
        SYS.with_(bogus=1.0)


def test_held_sample_without_delay_is_rejected_naming_it():
    for func in (simulate, simulate_reference, simulate_rk4):
        with pytest.raises(ValueError, match="x_prev"):
            func(SYS, 1.0, n_samples=2, x_prev=0.5)
    with pytest.raises(ValueError, match="x_prev"):
        simulate_batch(SYS, [1.0], n_samples=2, x_prev=[0.5])


def test_zero_friction_and_zero_damping_are_valid_and_give_the_frictionless_results():
    frictionless = SampledOscillator(m=0.7, f_C=0.0, k_p=2.0, t_s=0.05, b=0.0)
    traj = simulate(frictionless, 1.0, 0.0, n_samples=100)
    w = F.W(frictionless.p, frictionless.t_s)  # Thesis Eq. (2.35): z_{j+1} = W z_j without friction
    expected = np.linalg.matrix_power(w, 100) @ np.array([1.0, 0.0])
    assert np.allclose([traj.x[-1], traj.v[-1]], expected, rtol=1e-12)
    assert not traj.stopped and len(traj.reversal_times) > 0 and not traj.reversal_sticks.any()
    assert fr.Coulomb(0.0).force(0.3) == 0.0 and fr.Viscous(0.0).force(2.0) == 0.0
    assert fs.parameters.disk_model(0.0).f0 == 0.0
    assert F.w(0.0, 0.01).tolist() == [0.0, 0.0]
    assert F.w_damped(0.0, 0.0, 0.01).tolist() == [0.0, 0.0]
    assert np.allclose(F.W_damped(0.5, 0.0, 0.01), F.W(0.5, 0.01), rtol=1e-14)
    undamped = simulate_continuous(DryFrictionOscillator(m=1.0, k=4.0, f_C=0.2), 1.0)
    # zeta = 0: peaks fall by 2 f0 per half cycle (Thesis Eq. (2.24))
    assert np.allclose(-np.diff(np.abs(undamped.peak_positions[:-1])), 0.1, rtol=1e-12)


def test_every_generated_formula_has_a_table_entry():
    generated = {label.split(".", 1)[1] for label, *_ in _generated_formula_entries()}
    composites = {label for label, *_ in TABLE if hasattr(F, label)}
    missing = set(F.names()) - generated - composites - {"PHASE_RESOLVED_MAX_TERMS", "STICKING_ORBIT_RANGE"}
    assert not missing, f"public formulas without validation cases: {sorted(missing)}"
