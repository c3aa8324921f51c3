"""One vocabulary: every simulator's result, call convention and public namespace.

* Every single-run result of every simulator satisfies ``fricsym.results.TrajectoryProtocol``
  with the same meaning: ``t``, ``x``, ``v`` of one length from t = 0 on; ``stop_index`` is
  ``NOT_REACHED`` if and only if not ``stopped`` (likewise ``diverge_index``/``diverged``),
  and an index that was reached points into ``t``.
* Every simulator is called as ``(sys, x0, v0=0.0, *, ...)``; ``n_samples`` and the held
  sample are keyword-only, in the same order.
* The public namespaces list their public names and no helper (``annotations``,
  ``TYPE_CHECKING``, ``importlib``, ``np`` ...).
"""

import inspect
import math

import numpy as np
import pytest

import fricsym as fs
from fricsym.friction import Coulomb, LuGre, SmoothCoulomb, Stribeck, Viscous
from fricsym.results import NOT_REACHED, TrajectoryProtocol
from fricsym.simulation import (
    ContinuousTrajectory,
    DryFrictionOscillator,
    FrictionLoopResult,
    SampledOscillator,
    Trajectory,
    simulate,
    simulate_continuous,
    simulate_friction_loop,
    simulate_reference,
    simulate_rk4,
    simulate_smooth,
)
from fricsym.simulation.continuous import simulate_continuous_reference

SYS = SampledOscillator(m=1.0, f_C=0.2, k_p=30.0, t_s=0.01)  # p = 0.003: stops after some half cycles
UNSTABLE = SampledOscillator(m=1.0, f_C=0.2, k_p=450.0, t_s=0.1)  # p = 4.5 > 4: every large start grows
OSC = DryFrictionOscillator(m=1.0, k=4.0, f_C=0.2, c=0.3)
OSC_NEGATIVE = DryFrictionOscillator(m=1.0, k=4.0, f_C=0.2, c=-0.3)
OSC_RUNAWAY = DryFrictionOscillator.from_ratios(2.0, 1.5, 0.05, negative_damping=True)
OSC_CREEP = DryFrictionOscillator.from_ratios(2.0, 1.5, 0.05)


def _peer_cases():
    pytest.importorskip("mujoco")
    from fricsym.peers import mujoco as pm

    return {
        "mujoco stops": lambda: pm.simulate(SYS, 0.05, n_samples=300, substeps=10, integrator="RK4"),
        "mujoco diverges": lambda: pm.simulate(UNSTABLE, 0.5, n_samples=200, substeps=10, integrator="RK4"),
    }


#: name -> (a run, what it must show: "stopped", "diverged" or "neither")
CASES = {
    "simulate stops": (lambda: simulate(SYS, 0.05, n_samples=300), "stopped"),
    "simulate rests from the start": (lambda: simulate(SYS, 0.001, n_samples=10), "stopped"),
    "simulate diverges": (lambda: simulate(UNSTABLE, 0.5, n_samples=200), "diverged"),
    "simulate bounded": (lambda: simulate(SYS, 0.1, n_samples=5), "neither"),
    "reference stops": (lambda: simulate_reference(SYS, 0.05, n_samples=300), "stopped"),
    "reference diverges": (lambda: simulate_reference(UNSTABLE, 0.5, n_samples=60), "diverged"),
    "rk4 never stops": (lambda: simulate_rk4(SYS, 0.05, n_samples=50, steps_per_sample=10), "neither"),
    "rk4 diverges": (lambda: simulate_rk4(UNSTABLE, 0.5, n_samples=60, steps_per_sample=10), "diverged"),
    "smooth never stops": (lambda: simulate_smooth(SYS, 0.05, epsilon=1e-3, n_samples=20), "neither"),
    "continuous stops": (lambda: simulate_continuous(OSC, 2.0), "stopped"),
    "continuous rests from the start": (lambda: simulate_continuous(OSC, 0.01), "stopped"),
    "continuous grows past the limit": (
        lambda: simulate_continuous(OSC_NEGATIVE, 2.0, amplitude_limit=10.0),
        "diverged",
    ),
    "continuous runs away": (lambda: simulate_continuous(OSC_RUNAWAY, 1.0), "diverged"),
    "continuous creeps onto the band": (lambda: simulate_continuous(OSC_CREEP, 1.0), "neither"),
    "continuous reference stops": (lambda: simulate_continuous_reference(OSC, 2.0), "stopped"),
    "friction loop stops": (lambda: simulate_friction_loop(SYS, 0.05, law=Coulomb(0.2), n_samples=300), "stopped"),
    "friction loop (Stribeck) stops": (
        lambda: simulate_friction_loop(SYS, 0.05, law=Stribeck(0.2, 0.3, 0.05), n_samples=600),
        "stopped",
    ),
    "friction loop (tanh) never stops": (
        lambda: simulate_friction_loop(SYS, 0.1, law=SmoothCoulomb(0.2, 1e-2), n_samples=20),
        "neither",
    ),
    "friction loop diverges": (
        lambda: simulate_friction_loop(UNSTABLE, 0.5, law=Coulomb(0.2), n_samples=40),
        "diverged",
    ),
}


def assert_trajectory_protocol(traj, outcome, rests_exactly=True):
    """The protocol's attributes and their one meaning (see the module docstring)."""
    assert isinstance(traj, TrajectoryProtocol)
    t, x, v = (np.asarray(a) for a in (traj.t, traj.x, traj.v))
    assert t.ndim == 1 and t.shape == x.shape == v.shape and t.size >= 1
    assert t[0] == 0.0 and np.all(np.diff(t) > 0)
    assert type(traj.stopped) is bool and type(traj.diverged) is bool
    assert type(traj.stop_index) is int and type(traj.diverge_index) is int
    assert (traj.stop_index != NOT_REACHED) is traj.stopped
    assert (traj.diverge_index != NOT_REACHED) is traj.diverged
    assert {"stopped": traj.stopped, "diverged": traj.diverged, "neither": not (traj.stopped or traj.diverged)}[
        outcome
    ], (outcome, traj.stopped, traj.diverged)
    if traj.stopped:
        assert 0 <= traj.stop_index < t.size
        assert math.isfinite(traj.stop_time) and traj.stop_time <= t[traj.stop_index]
        if rests_exactly:  # the body stays where it stopped, at v = 0
            assert np.all(x[traj.stop_index :] == x[traj.stop_index]) and np.all(v[traj.stop_index :] == 0.0)
    else:
        assert traj.stop_time == math.inf
    if traj.diverged:
        assert 0 <= traj.diverge_index < t.size
    with pytest.raises(IndexError):  # NOT_REACHED is never a valid index
        t[NOT_REACHED]


@pytest.mark.parametrize("name", sorted(CASES))
def test_every_simulator_result_satisfies_the_trajectory_protocol(name):
    run, outcome = CASES[name]
    assert_trajectory_protocol(run(), outcome)


@pytest.mark.parametrize("name", ["mujoco stops", "mujoco diverges"])
def test_the_mujoco_peer_satisfies_the_trajectory_protocol(name):
    traj = _peer_cases()[name]()
    # MuJoCo's soft friction constraint creeps inside the stick band: it "stops" without resting exactly
    assert_trajectory_protocol(traj, {"stops": "stopped", "diverges": "diverged"}[name.split()[1]], rests_exactly=False)


def test_the_cases_cover_every_trajectory_type_and_outcome():
    covered = {}
    for run, outcome in CASES.values():
        covered.setdefault(type(run()), set()).add(outcome)
    assert covered == {
        Trajectory: {"stopped", "diverged", "neither"},
        ContinuousTrajectory: {"stopped", "diverged", "neither"},
        FrictionLoopResult: {"stopped", "diverged", "neither"},
    }


def test_continuous_trajectory_indexes_its_events():
    traj = simulate_continuous(OSC, 2.0)
    np.testing.assert_array_equal(traj.t, np.concatenate(([0.0], traj.peak_times)))
    np.testing.assert_array_equal(traj.x, np.concatenate(([2.0], traj.peak_positions)))
    assert traj.v[0] == 0.0 and np.all(traj.v[1:] == 0.0)
    assert traj.t[traj.stop_index] == traj.stop_time and traj.x[traj.stop_index] == traj.stop_position
    # the exact dense output passes through the recorded events
    x_dense, v_dense = traj.dense(traj.t)
    np.testing.assert_allclose(x_dense, traj.x, rtol=0, atol=1e-12)
    np.testing.assert_allclose(v_dense, traj.v, rtol=0, atol=1e-12)
    runaway = simulate_continuous(OSC_RUNAWAY, 1.0)
    assert runaway.diverge_index == len(runaway.t) - 1  # the start of the arc that runs away
    limited = simulate_continuous(OSC_NEGATIVE, 2.0, amplitude_limit=10.0)
    assert abs(limited.x[limited.diverge_index]) > 10.0 >= np.max(np.abs(limited.x[: limited.diverge_index]))


def test_friction_loop_flags_divergence_with_the_bound_of_simulate():
    exact = simulate(UNSTABLE, 0.5, n_samples=40)
    loop = simulate_friction_loop(UNSTABLE, 0.5, law=Coulomb(UNSTABLE.f_C), n_samples=40)
    assert exact.diverged and loop.diverge_index == exact.diverge_index
    np.testing.assert_allclose(loop.x[: exact.diverge_index + 1], exact.x[: exact.diverge_index + 1], rtol=1e-6)


# ---------------------------------------------------------------- the call convention


def _simulators():
    sims = {
        "simulate": simulate,
        "simulate_batch": fs.simulate_batch,
        "simulate_reference": simulate_reference,
        "simulate_rk4": simulate_rk4,
        "simulate_smooth": simulate_smooth,
        "simulate_friction_loop": simulate_friction_loop,
        "simulate_continuous": simulate_continuous,
        "simulate_continuous_reference": simulate_continuous_reference,
    }
    from fricsym.peers import mujoco as pm

    sims["peers.mujoco.simulate"] = pm.simulate
    return sims


@pytest.mark.parametrize("name", sorted(_simulators()))
def test_every_simulator_is_called_as_sys_x0_v0_then_keywords(name):
    parameters = list(inspect.signature(_simulators()[name]).parameters.values())
    head = [(p.name, p.kind, p.default) for p in parameters[:3]]
    positional = inspect.Parameter.POSITIONAL_OR_KEYWORD
    assert head == [
        ("sys", positional, inspect.Parameter.empty),
        ("x0", positional, inspect.Parameter.empty),
        ("v0", positional, 0.0),
    ]
    rest = parameters[3:]
    assert all(p.kind in (inspect.Parameter.KEYWORD_ONLY, inspect.Parameter.VAR_KEYWORD) for p in rest)
    names = [p.name for p in rest]
    shared = [n for n in ("n_samples", "x_prev", "v_prev", "divergence_factor") if n in names]
    assert [n for n in names if n in shared] == shared  # the shared keywords in one order
    if "n_samples" in names:
        assert rest[names.index("n_samples")].default is inspect.Parameter.empty


def test_friction_loop_refuses_what_it_does_not_model():
    for change in ("b", "k", "k_d", "k_i", "quantum"):
        with pytest.raises(ValueError, match=rf"^sys\.{change} must be 0"):
            simulate_friction_loop(SYS.with_(**{change: 0.5}), 0.1, law=Coulomb(0.2), n_samples=2)
    with pytest.raises(ValueError, match=r"^sys\.latency must be 0"):
        simulate_friction_loop(SYS.with_(latency=0.005), 0.1, law=Coulomb(0.2), n_samples=2)
    with pytest.raises(TypeError, match="^sys must be a SampledOscillator"):
        simulate_friction_loop(OSC, 0.1, law=Coulomb(0.2), n_samples=2)
    with pytest.raises(TypeError, match="^sys must be a DryFrictionOscillator"):
        simulate_continuous(SYS, 0.1)
    with pytest.raises(ValueError, match="^x_prev and v_prev"):  # the held sample needs delay=1
        simulate_friction_loop(SYS, 0.1, law=Coulomb(0.2), n_samples=2, x_prev=0.2)
    with pytest.raises(TypeError, match="x_previous"):  # the removed alias of x_prev
        simulate_friction_loop(SYS.with_(delay=1), 0.1, law=Coulomb(0.2), n_samples=2, x_previous=0.2)


def test_friction_loop_takes_its_friction_from_the_law():
    # the system's own f_C is replaced by the law: a viscous law has no dry friction at all
    viscous = simulate_friction_loop(SYS, 0.1, law=Viscous(0.0), n_samples=30)
    frictionless = simulate(SYS.with_(f_C=0.0), 0.1, n_samples=30)
    np.testing.assert_allclose(viscous.x, frictionless.x, rtol=1e-8, atol=1e-12)
    lugre = simulate_friction_loop(SYS, 0.1, law=LuGre(1e4, 200.0, 0.0, 0.2, 0.2, 1.0), n_samples=3)
    assert lugre.system is SYS and lugre.z.shape == (4, 1)


# ---------------------------------------------------------------- the public namespaces

HELPERS = {"annotations", "TYPE_CHECKING", "importlib", "typing", "np", "math", "warnings", "dataclass", "field"}


@pytest.mark.parametrize(
    "name", ["fricsym", "fricsym.simulation", "fricsym.friction", "fricsym.results", "fricsym.parameters"]
)
def test_public_namespaces_list_their_public_names_and_no_helpers(name):
    import importlib

    module = importlib.import_module(name)
    listed = {n for n in dir(module) if not n.startswith("_")}
    assert not listed & HELPERS, listed & HELPERS
    assert listed == {n for n in module.__all__ if not n.startswith("_")}
    for public in module.__all__:  # every listed name resolves
        getattr(module, public)
    if name in ("fricsym", "fricsym.simulation"):  # not even as hidden attributes
        for helper in ("annotations", "TYPE_CHECKING", "importlib"):
            assert not hasattr(module, helper), helper
