"""Every public callable of fricsym rejects each kind of garbage, one argument at a time.

The public surface is discovered, not listed: the ``__all__`` (or the public ``dir()``) of
each user-facing subpackage in ``FUZZED``, every formula of the registry
(``fs.formulas.specs()``, public or not, and ``fs.formulas.names()``), and the public
classmethods and staticmethods of each discovered class (alternate constructors such as
``SampledOscillator.from_dimensionless``). Each discovered callable needs a cheap valid call
in ``EXAMPLES`` (or, for a generated formula, a valid call built from its spec's domains) or
an entry in ``NOT_INPUT`` saying why it takes no user input to check: a new public function
without either makes ``test_every_public_callable_has_a_valid_example`` fail, so its author
adds one. A new subpackage must be put in ``FUZZED`` or ``NOT_FUZZED``.

Each argument of the valid call is replaced, one at a time, by each value of ``BAD`` (NaN,
+inf, -inf, a string, None, a complex number, an empty array and three mixed arrays).
The rule every case must follow:

* a ``ValueError`` or ``TypeError`` whose message names the argument as a word; never another
  exception, never a warning (warnings are recorded; any one fails the case);
* **empty arrays**: an empty array either gives a ``ValueError``/``TypeError`` naming the
  argument or, where the argument is an array of values evaluated element by element (the
  formulas, a batch of initial states, a grid of a chart), an empty result of the broadcast
  shape (an empty array or list, or a result whose outcome array has size 0), without a warning;
* a value that is valid for the argument is not a bad value there: the argument's default
  (None meaning "not given", inf meaning "no limit"), a string where the argument is a file path.

The valid call itself must run without a warning, so a case cannot pass by rejecting
everything. Small ``n_samples`` and scan sizes keep the CPU time of the file to seconds.
"""

from __future__ import annotations

import inspect
import math
import re
import warnings

import numpy as np
import pytest

import fricsym as fs

# ---- what is fuzzed --------------------------------------------------------------------------

#: subpackages whose public callables take user input
FUZZED = ("results", "formulas", "simulation", "analysis", "design", "identification", "parameters", "friction")
#: subpackages left out, and why
NOT_FUZZED = {
    "core": "the scalar period kernels that the engines compile; their inputs are checked by the "
    "public simulators before they reach them (a check per call would cost the engines' speed)",
    "engines": "run the kernels over checked arrays; reached through simulate_batch(engine=...)",
    "derive": "sympy derivations: their arguments are sympy symbols, not numbers",
    "notebook": "helpers of the book's notebooks (figures, tables), not a numeric interface",
    "plotting": "the thesis' figures: they take results of the checked simulators",
    "peers": "the optional cross-check against other simulators (needs an optional dependency)",
}

#: the bad values, by label
BAD = {
    "nan": math.nan,
    "+inf": math.inf,
    "-inf": -math.inf,
    "string": "abc",
    "None": None,
    "complex": 1.0 + 2.0j,
    "empty array": np.array([]),
    "mixed [1.0, 'a']": [1.0, "a"],
    "mixed [1.0, None]": [1.0, None],
    "mixed [1.0, 1j]": [1.0, 1j],
}


def _sys(**kw):
    return fs.SampledOscillator(m=0.7, f_C=0.1, k_p=2.0, t_s=0.05, **kw)


def _oscillator():
    return fs.simulation.DryFrictionOscillator(m=0.7, k=3.0, f_C=0.1)


def _decay():
    """A short quantised decay of the thesis' disk loop (time [s], angle [rad])."""
    disk = fs.parameters.disk_model(tau_C=1.48e-3)
    run = fs.simulate(disk, 0.8, n_samples=400)
    return dict(
        t=run.t,
        x=fs.identification.quantise(run.x, 2 * np.pi / 2000),
        t_s=disk.t_s,
        k_p=disk.k_p,
        quantum=2 * np.pi / 2000,
        uncertainty="least-squares",
    )


def _free_decay():
    osc = fs.simulation.DryFrictionOscillator(m=1.0, k=40.0, f_C=0.05)
    run = fs.simulation.simulate_continuous(osc, 0.05, max_half_cycles=40)
    t = np.linspace(0.0, 0.9 * run.stop_time, 300)
    return dict(t=t, x=run.dense(t)[0], m=1.0)


def _csv(tmp_path):
    t = np.arange(20) * 0.01
    path = tmp_path / "decay.csv"
    path.write_text("t,x\n" + "".join(f"{a},{b}\n" for a, b in zip(t, 0.5 * np.cos(3 * t), strict=False)))
    return dict(path=path)


def _run():
    """A run that hunts (integral action and stiction), for hunting_cycle."""
    return dict(run=fs.simulate(_sys(k_i=2.0, f_S=0.15), 0.3, n_samples=400))


def _scanned():
    """A loop whose runs decide within a few hundred samples (p = 1), for the boundary searches."""
    return fs.SampledOscillator.from_dimensionless(p=1.0, psi=0.01)


def _law():
    return fs.friction.Coulomb(0.1)


_LUGRE = dict(sigma_0=1e4, sigma_1=10.0, sigma_2=0.0, f_C=0.1, f_S=0.15, v_S=0.01)
_CHEAP_SCAN = dict(rtol=0.01, n_scan=8, engine="numpy")

#: discovered name -> a function (of pytest's tmp_path) giving a cheap valid keyword call
EXAMPLES = {
    # -- the system and the simulators
    "simulation.SampledOscillator": lambda _: dict(m=0.7, f_C=0.1, k_p=2.0, t_s=0.05),
    "simulation.SampledOscillator.from_dimensionless": lambda _: dict(p=0.3, psi=0.01),
    "simulation.simulate": lambda _: dict(sys=_sys(), x0=1.0, n_samples=3),
    "simulation.simulate_batch": lambda _: dict(sys=_sys(), x0=[1.0, 0.5], n_samples=3, engine="numpy"),
    "simulation.advance_periods": lambda _: dict(
        sys=_sys(), x=np.array([1.0]), v=np.array([0.0]), n_periods=2, engine="numpy"
    ),
    "simulation.simulate_reference": lambda _: dict(sys=_sys(), x0=1.0, n_samples=2),
    "simulation.simulate_rk4": lambda _: dict(sys=_sys(), x0=1.0, n_samples=2, steps_per_sample=10),
    "simulation.simulate_smooth": lambda _: dict(sys=_sys(), x0=1.0, n_samples=2, epsilon=1e-3),
    "simulation.simulate_friction_loop": lambda _: dict(
        sys=_sys(), x0=1.0, law=_law(), n_samples=2, dense_per_sample=2
    ),
    "simulation.Ramp": lambda _: dict(start=0.1, velocity=0.5),
    "simulation.simulate_continuous": lambda _: dict(sys=_oscillator(), x0=1.0, max_half_cycles=3),
    "simulation.DryFrictionOscillator": lambda _: dict(m=0.7, k=3.0, f_C=0.1),
    "simulation.DryFrictionOscillator.from_ratios": lambda _: dict(omega_n=2.0, zeta=0.1, f0=0.05),
    # -- analysis
    "analysis.stopping_set": lambda _: dict(sys=_scanned(), **_CHEAP_SCAN),
    "analysis.critical_initial_position": lambda _: dict(sys=_scanned(), **_CHEAP_SCAN),
    "analysis.stopping_sets_over_f0": lambda _: dict(p_values=[1.0], **_CHEAP_SCAN),
    "analysis.critical_initial_position_over_f0": lambda _: dict(p_values=[1.0], **_CHEAP_SCAN),
    "analysis.critical_over_f0_cached": lambda _: dict(p=0.5, rtol=0.01),
    "analysis.stop_boundary": lambda _: dict(
        sys=_scanned(), x_min=0.01, x_max=0.1, n_samples=200, rtol=0.01, n_scan=8, engine="numpy"
    ),
    "analysis.stability_chart": lambda _: dict(p_values=[0.5], x0_over_f0_values=[2.0], n_samples=40, engine="numpy"),
    "analysis.basin_of_attraction": lambda _: dict(
        sys=_sys(), x0_values=[1.0], v0_values=[0.0], n_samples=40, engine="numpy"
    ),
    "analysis.escape_radius": lambda _: dict(sys=_sys()),
    "analysis.hunting_cycle": lambda _: _run(),
    "analysis.highest_gain_for_step": lambda _: dict(sys=_scanned(), step=0.05, k_p_min=0.5, k_p_max=2.0, xtol=0.1),
    # -- tracking analysis (issue 26: fs.analysis.tracking; stiction for the stick-slip, cheap horizons)
    "analysis.ramp_response": lambda _: dict(sys=_scanned().with_(f_S=0.02), velocity=0.005, n_samples=200),
    "analysis.critical_velocity": lambda _: dict(
        sys=_scanned(), rtol=0.01, v_low=0.01, v_high=0.1, n_scan=2, n_cycles=2, window=0.5
    ),
    "analysis.stick_slip_cycle": lambda _: dict(
        sys=_scanned().with_(f_S=0.02), velocity=0.005, n_samples=300, min_cycles=1
    ),
    "analysis.largest_safe_compensation": lambda _: dict(
        sys=_scanned(), step=0.02, c_max=0.01, rtol=0.05, n_scan=2, n_starts=4, n_samples=100, engine="numpy"
    ),
    # -- design
    "design.design": lambda _: dict(m=0.7, f_C=0.1, t_s=0.05, k_p=2.0, n_samples=40),
    "design.error_band": lambda _: dict(k_p=2.0, f_C=0.1),
    "design.loop_eigenvalues": lambda _: dict(sys=_sys()),
    # -- identification and the reader
    "identification.fit_decay": lambda _: _decay(),
    "identification.fit_free_decay": lambda _: _free_decay(),
    "identification.read_decay_csv": _csv,
    "identification.find_peaks_hysteresis": lambda _: dict(x=np.cos(np.linspace(0, 20, 200)), threshold=0.1),
    "identification.encoder_reading": lambda _: dict(
        x=np.array([0.1, 0.26]), quantum=0.05, noise=1e-3, rng=np.random.default_rng(1)
    ),
    "identification.quantise": lambda _: dict(x=np.array([0.1, 0.26]), quantum=0.05),
    # -- the thesis' models
    "parameters.proportional_gain": lambda _: dict(kappa=0.5),
    "parameters.disk_model": lambda _: dict(tau_C=1.48e-3),
    "parameters.pendulum_model": lambda _: dict(tau_C=1e-3, J=1e-4, k_t=0.01),
    # -- friction laws
    "friction.Coulomb": lambda _: dict(f_C=0.1),
    "friction.Stiction": lambda _: dict(f_C=0.1, f_S=0.15),
    "friction.Viscous": lambda _: dict(b=0.1),
    "friction.Stribeck": lambda _: dict(f_C=0.1, f_S=0.15, v_S=0.01),
    "friction.Karnopp": lambda _: dict(f_C=0.1, f_S=0.15, D_v=1e-3),
    "friction.SmoothCoulomb": lambda _: dict(f_C=0.1, epsilon=1e-3),
    "friction.Dahl": lambda _: dict(f_C=0.1, sigma_0=1e4),
    "friction.LuGre": lambda _: dict(_LUGRE),
    "friction.GeneralizedMaxwellSlip": lambda _: dict(
        stiffness=[1e4, 2e4], weights=[0.6, 0.4], f_C=0.1, f_S=0.15, v_S=0.01, C=100.0
    ),
    "friction.stribeck_curve": lambda _: dict(v=np.array([0.1, -0.2]), f_C=0.1, f_S=0.15, v_S=0.01),
    "friction.imposed_sinusoid": lambda _: dict(
        law=fs.friction.LuGre(**_LUGRE), amplitude=1e-3, omega=1.0, n_periods=1, points=40
    ),
    "friction.imposed_path": lambda _: dict(law=fs.friction.LuGre(**_LUGRE), waypoints=[1e-4, -1e-4], points=11),
    # -- the composite formulas (the generated ones get their valid call from their spec)
    "formulas.formula": lambda _: dict(name="W"),
    "formulas.W_damped": lambda _: dict(p=0.5, delta=0.2, t_s=0.01),
    "formulas.continuous_equivalent_peak": lambda _: dict(x0=1.0, v0=0.2, f0=0.05, omega_n=2.0, zeta=0.1),
    "formulas.continuous_half_cycles_to_stop": lambda _: dict(A0=1.0, f0=0.05, zeta=0.1),
    "formulas.continuous_peak_map": lambda _: dict(A=1.0, f0=0.05, zeta=0.1),
    "formulas.critical_initial_position": lambda _: dict(p=0.5, psi=0.01),
    "formulas.critical_initial_position_damped": lambda _: dict(p=1.0, psi=0.01, delta=0.1),
    "formulas.critical_initial_position_delayed": lambda _: dict(p=0.5, psi=0.01),
    "formulas.critical_initial_position_equivalent": lambda _: dict(p=0.5, psi=0.01),
    "formulas.critical_initial_position_latency": lambda _: dict(p=0.5, psi=0.01, rho=0.3),
    "formulas.delayed_dominant_root": lambda _: dict(p=0.5),
    "formulas.flip_gain": lambda _: dict(delta=0.2),
    "formulas.latency_dominant_eigenvalue": lambda _: dict(p=0.5, rho=0.3),
    "formulas.neimark_sacker_gain": lambda _: dict(delta=0.2),
    "formulas.number_of_half_cycles_to_stop": lambda _: dict(phi0=1.0, p=0.5, psi=0.01),
    "formulas.partial_period_response": lambda _: dict(sigma=0.5, delta=0.2),
    "formulas.pd_delayed_gain_limit": lambda _: dict(delta=0.2),
    "formulas.pd_latency_stable": lambda _: dict(p=0.5, d=1.0, rho=0.3),
    "formulas.pd_stable": lambda _: dict(p=0.5, d=1.0),
    "formulas.reversal_fraction": lambda _: dict(delta=0.2, eta=-0.5),
    "formulas.reversal_jump_factor": lambda _: dict(p=2.0, delta=0.2, phase=0.3),
    "formulas.special_subset_gain": lambda _: dict(N=3),
    "formulas.stability_limit_gain": lambda _: dict(delta=0.2),
    "formulas.w_damped": lambda _: dict(psi=0.01, delta=0.2, t_s=0.01),
    # -- tracking, stick-slip and friction compensation (fricsym.formulas.ch7)
    "formulas.critical_velocity_continuous": lambda _: dict(p=0.3, psi=0.3, d=0.2, r_S=2.0, t_s=1.0, delta=0.1),
    "formulas.critical_velocity_sampled": lambda _: dict(
        p=0.3, psi=0.3, d=0.5, r_S=2.0, t_s=1.0, delta=0.1, psi_hat=0.1
    ),
    "formulas.critical_initial_position_compensated": lambda _: dict(p=0.5, psi=0.01, psi_hat=0.005),
    "formulas.largest_safe_compensation": lambda _: dict(p=0.5, psi=0.01, x0=0.05),
}

_OUTPUT = "a result container the package fills from checked input; its fields are output, not user input"
#: discovered name -> why it is not fuzzed
NOT_INPUT = {
    **{
        name: _OUTPUT
        for name in (
            "results.Trajectory",
            "results.BatchResult",
            "simulation.FrictionLoopResult",
            "simulation.ContinuousTrajectory",
            "analysis.StoppingSet",
            "analysis.StabilityChart",
            "analysis.BasinOfAttraction",
            "analysis.HuntingCycle",
            "design.DesignResult",
            "design.GainLimits",
            "identification.DecayFit",
            "identification.FreeDecayFit",
            "identification.DecayRecord",
            "friction.ImposedMotion",
        )
    },
    # -- tracking analysis (issue 26): its result containers
    **{
        name: _OUTPUT
        for name in (
            "analysis.RampResponse",
            "analysis.CriticalVelocity",
            "analysis.StickSlipCycle",
            "analysis.SafeCompensation",
        )
    },
    "results.TrajectoryProtocol": "a typing protocol (what every single-run result has), never called",
    "results.result_dataclass": "the decorator that makes the result containers (a class in, a class out)",
    "friction.FrictionLaw": "abstract base class of the friction laws",
    "friction.StaticFrictionLaw": "abstract base class of the static friction laws",
    "friction.DynamicFrictionLaw": "abstract base class of the dynamic friction laws",
    "parameters.Quantity": "a record of the thesis' parameter tables (symbol, value, unit, source)",
    "parameters.ParameterSet": "a titled collection of the thesis' Quantity records",
    "formulas.NumericFormula": "the registry's wrapper type; each formula it wraps is fuzzed by name",
}

#: argument -> the bad-value labels that are valid there (a path is a string)
VALID_THERE = {("identification.read_decay_csv", "path"): {"string"}}

_GOOD_FOR_DOMAIN = {"positive": 0.7, "nonnegative": 0.3, "finite": -0.4}


def _is_public_callable(obj):
    return callable(obj) and not inspect.ismodule(obj)


def _public_names(module):
    names = getattr(module, "__all__", None)
    if names is None:
        names = [n for n in dir(module) if not n.startswith("_")]
    return names


def discover():
    """name -> callable over the fuzzed surface (each object once, under its first name)."""
    found, seen = {}, set()

    def add(name, obj):
        if id(obj) not in seen:
            seen.add(id(obj))
            found[name] = obj

    for sub in FUZZED:
        module = getattr(fs, sub)
        for name in _public_names(module):
            obj = getattr(module, name)
            if not _is_public_callable(obj):
                continue
            add(f"{sub}.{name}", obj)
            if inspect.isclass(obj):
                for attr, raw in vars(obj).items():
                    if isinstance(raw, (classmethod, staticmethod)) and not attr.startswith("_"):
                        add(f"{sub}.{name}.{attr}", getattr(obj, attr))
    for name in sorted(fs.formulas.specs()):  # every registry formula, also those kept out of the namespace
        add(f"formulas.{name}", fs.formulas.formula(name))
    for name in fs.formulas.names():
        add(f"formulas.{name}", getattr(fs.formulas, name))
    return found


SURFACE = discover()


def _spec_example(name):
    """A valid call of a generated formula, from its spec's domains (None if it has no spec)."""
    spec = fs.formulas.specs().get(name.removeprefix("formulas."))
    if spec is None:
        return None
    good = {}
    for arg in spec.args:
        domain = spec.domain(arg)
        if domain.kind in ("open", "closed"):
            low, high = float(domain.low), float(domain.high)
            good[arg] = 0.5 * (low + high) if math.isfinite(high) else low + 1.0
        else:
            good[arg] = _GOOD_FOR_DOMAIN[domain.kind]
    return good


def _example(name, tmp_path):
    if name in EXAMPLES:
        return EXAMPLES[name](tmp_path)
    if not inspect.signature(SURFACE[name]).parameters:
        return {}
    return _spec_example(name)


def _names_argument(arg, message):
    return re.search(rf"(?<![\w.]){re.escape(arg)}(?!\w)", message) is not None


def _empty(result):
    """True for an empty result: an empty array, list or tuple, a tuple of them, or a result
    container whose highest-dimensional arrays (the outcome over the grid or the runs) are empty."""
    fields = (
        vars(result).values()
        if hasattr(result, "__dataclass_fields__")
        else result
        if hasattr(result, "_fields")
        else None
    )  # a dataclass or a named tuple
    if fields is not None:
        arrays = [value for value in fields if isinstance(value, np.ndarray)]
        top = max((a.ndim for a in arrays), default=-1)
        return bool(arrays) and all(a.size == 0 for a in arrays if a.ndim == top)
    if isinstance(result, (list, tuple)):
        return all(_empty(r) for r in result)
    return isinstance(result, np.ndarray) and result.size == 0


def _is_default(bad, default):
    """The bad value is the argument's default (None meaning "not given", inf meaning "no limit")."""
    if default is inspect.Parameter.empty or isinstance(bad, (list, np.ndarray)):
        return False
    if bad is None or default is None:
        return bad is default
    return type(bad) is type(default) and bad == default


def _fuzzed_arguments():
    cases = []
    for name, function in SURFACE.items():
        if name in NOT_INPUT:
            continue
        try:
            parameters = list(inspect.signature(function).parameters.values())
        except (TypeError, ValueError):
            parameters = []
        for p in parameters:
            if p.kind in (p.VAR_POSITIONAL, p.VAR_KEYWORD):
                continue
            cases.append(pytest.param(name, p.name, p.default, id=f"{name}-{p.name}"))
    return cases


def test_every_subpackage_is_fuzzed_or_left_out_with_a_reason():
    assert set(fs._SUBMODULES) == set(FUZZED) | set(NOT_FUZZED), set(fs._SUBMODULES) ^ (set(FUZZED) | set(NOT_FUZZED))
    assert not set(FUZZED) & set(NOT_FUZZED)


def test_the_discovery_finds_the_surface():
    # a check that the walk works at all: the simulators, a formula, a class method, the reader
    for name in (
        "simulation.simulate",
        "formulas.W",
        "simulation.SampledOscillator.from_dimensionless",
        "identification.read_decay_csv",
        "analysis.stopping_set",
        "friction.LuGre",
    ):
        assert name in SURFACE, name
    assert len(SURFACE) > 150


def test_every_public_callable_has_a_valid_example(tmp_path):
    missing = [name for name in SURFACE if name not in NOT_INPUT and _example(name, tmp_path) is None]
    assert not missing, f"add a valid example call to EXAMPLES (or a reason to NOT_INPUT) for: {missing}"
    stale = sorted((set(EXAMPLES) | set(NOT_INPUT)) - set(SURFACE))
    assert not stale, f"EXAMPLES/NOT_INPUT name callables that are no longer public: {stale}"


@pytest.mark.parametrize("name", [n for n in SURFACE if n not in NOT_INPUT])
def test_the_valid_example_runs_without_a_warning(name, tmp_path):
    good = _example(name, tmp_path)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        result = SURFACE[name](**good)
    assert not caught, [str(w.message) for w in caught]
    values = np.asarray(result) if isinstance(result, (float, complex, np.ndarray)) else None
    if values is not None and values.dtype.kind in "fc":  # inf is a valid answer (no stop), NaN never
        assert not np.any(np.isnan(values)), result


@pytest.mark.parametrize("name, arg, default", _fuzzed_arguments())
def test_each_bad_value_is_rejected_naming_the_argument(name, arg, default, tmp_path):
    good = _example(name, tmp_path)
    assert good is not None, f"{name} has no valid example"
    failures = []
    for label, bad in BAD.items():
        if label in VALID_THERE.get((name, arg), ()) or _is_default(bad, default):
            continue
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            try:
                result = SURFACE[name](**{**good, arg: bad})
            except (ValueError, TypeError) as error:
                if not _names_argument(arg, str(error)):
                    failures.append(f"{label}: {type(error).__name__} not naming {arg}: {error}")
            except Exception as error:  # noqa: BLE001 -- any other exception is the failure reported
                failures.append(f"{label}: {type(error).__name__}: {error}")
            else:
                if not (label == "empty array" and _empty(result)):
                    failures.append(f"{label}: accepted, returned {result!r:.120}")
        if caught:
            failures.append(f"{label}: warned {[str(w.message) for w in caught]}")
    assert not failures, f"{name}({arg}=...):\n" + "\n".join(failures)
