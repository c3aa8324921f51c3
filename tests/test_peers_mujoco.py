"""MuJoCo against the exact model: the same loop run by an engine fricsym did not write.

Every test runs MuJoCo for real (short horizons); the module skips only where MuJoCo
cannot be imported. The disk of Table 2.3 (Eq. 2.22, tau_C = 1.48 mNm) is the system
of Fig. 2.10: p = 0.0359, x0_crit = 1.2951 rad.
"""

import dataclasses
import math
import pathlib
import subprocess
from sys import executable as PYTHON

import numpy as np
import pytest

mujoco = pytest.importorskip("mujoco")

import fricsym as fs  # noqa: E402
from fricsym.peers import mujoco as pm  # noqa: E402

DISK = fs.parameters.disk_model(tau_C=1.48e-3, delay=0)
DISK_DELAYED = fs.parameters.disk_model(tau_C=4.3e-3, delay=1)
DISK_DAMPED = DISK.with_(b=0.005 * DISK.m / DISK.t_s)  # delta = b t_s/m = 0.005
DISK_FRICTIONLESS = DISK.with_(f_C=0.0)


def _error(peer, exact):
    """max |x_j - x_j,exact| over the run, in units of the start x0 [-]."""
    return float(np.max(np.abs(peer.x - exact.x)) / abs(exact.x[0]))


# --------------------------------------------------------------------------- the model
def test_importing_the_peer_loads_neither_mujoco_nor_sympy():
    code = "import fricsym.peers, fricsym.peers.mujoco, sys; print(' '.join(sys.modules))"
    out = subprocess.run(
        [PYTHON, "-c", code],
        capture_output=True,
        text=True,
        check=True,
        cwd=pathlib.Path(__file__).resolve().parents[1],
    )
    modules = set(out.stdout.split())
    assert "mujoco" not in modules and "sympy" not in modules


def test_compiled_model_carries_the_system_and_settings():
    sys = DISK.with_(b=2e-5, k=3e-3)
    for joint in pm.JOINTS:
        settings = pm.MujocoSettings(
            20, joint=joint, integrator="RK4", solreffriction=(0.004, 0.7), solimpfriction=(0.95, 0.99, 0.001, 0.5, 2.0)
        )
        model = mujoco.MjModel.from_xml_string(pm.mjcf(sys, settings))
        assert model.nv == 1 and model.nu == 1
        assert model.opt.timestep == sys.t_s / 20
        assert model.opt.integrator == int(mujoco.mjtIntegrator.mjINT_RK4)
        assert model.jnt_type[0] == int(getattr(mujoco.mjtJoint, f"mjJNT_{joint.upper()}"))
        data = mujoco.MjData(model)
        mujoco.mj_forward(model, data)
        mass_matrix = np.zeros((1, 1))
        mujoco.mj_fullM(model, data, mass_matrix)
        assert mass_matrix[0, 0] == pytest.approx(sys.m, rel=1e-15)
        assert model.dof_frictionloss[0] == sys.f_C
        assert model.dof_damping[0] == sys.b
        assert model.jnt_stiffness[0] == sys.k
        assert tuple(model.dof_solref[0]) == (0.004, 0.7)
        assert tuple(model.dof_solimp[0]) == (0.95, 0.99, 0.001, 0.5, 2.0)


def test_defaults_are_mujocos_own():
    model = mujoco.MjModel.from_xml_string(pm.mjcf(DISK, substeps=5))
    assert tuple(model.dof_solref[0]) == pm.MUJOCO_DEFAULT_SOLREF
    assert tuple(model.dof_solimp[0]) == pytest.approx(pm.MUJOCO_DEFAULT_SOLIMP)
    assert model.opt.integrator == int(mujoco.mjtIntegrator.mjINT_EULER)
    assert model.opt.timestep == pytest.approx(0.002)  # MuJoCo's default physics step, at t_s = 10 ms
    settings = pm.MujocoSettings(5)
    assert settings.timeconst(DISK) == 0.02 and settings.impedance() == 0.9
    assert pm.stiff_friction(100).timeconst(DISK) == pytest.approx(2e-4)  # MuJoCo's floor, 2 h


# --------------------------------------------------------------------------- the sampled loop
@pytest.mark.parametrize(
    "sys",
    [DISK.with_(f_C=0.0), DISK.with_(f_C=0.0, delay=1), DISK.with_(f_C=0.0, k_d=1e-4, b=1e-5, k=3e-3)],
    ids=["P", "P-delay", "PD-b-k"],
)
@pytest.mark.parametrize("joint", pm.JOINTS)
def test_frictionless_loop_is_the_exact_zoh_map_under_rk4(sys, joint):
    # RK4 integrates a held force on a mass exactly (parabolas); with b, k to O(h^4):
    # so any error in the ZOH timing, the delay or the PD law would show here.
    exact = fs.simulate(sys, 1.2, 0.3, n_samples=200)
    peer = pm.simulate(sys, 1.2, 0.3, n_samples=200, substeps=10, integrator="RK4", joint=joint)
    scale = np.max(np.abs(exact.x))
    tol = 1e-13 if not sys.has_linear_terms else 1e-9  # measured 8e-15 and 3e-10
    assert np.max(np.abs(peer.x - exact.x)) <= tol * scale
    assert np.max(np.abs(peer.control_force - exact.control_force)) <= tol * np.max(np.abs(exact.control_force))
    assert peer.t.shape == (201,) and peer.control_force.shape == (200,)


def test_slide_and_hinge_are_the_same_loop_with_friction():
    runs = [pm.simulate(DISK_DELAYED, 1.2, 0.5, n_samples=200, substeps=10, joint=joint) for joint in pm.JOINTS]
    np.testing.assert_array_equal(runs[0].x, runs[1].x)
    np.testing.assert_array_equal(runs[0].friction_holds, runs[1].friction_holds)


def test_the_state_check_at_each_sample_leaves_mujocos_run_unchanged():
    # The runner calls mj_forward at every sample to read the friction force; a plain
    # MuJoCo loop over the same model must give the same floats.
    settings = pm.MujocoSettings(10)
    peer = pm.simulate(DISK, 1.2, n_samples=150, settings=settings)
    model = mujoco.MjModel.from_xml_string(pm.mjcf(DISK, settings))
    data = mujoco.MjData(model)
    data.qpos[0] = 1.2
    xs = [1.2]
    for _ in range(150):
        data.ctrl[0] = -DISK.k_p * data.qpos[0]
        mujoco.mj_step(model, data, nstep=10)
        xs.append(float(data.qpos[0]))
    np.testing.assert_array_equal(peer.x, np.array(xs))


# --------------------------------------------------------------------------- convergence
@pytest.mark.parametrize(
    ("integrator", "substeps", "bounds"),
    [
        ("RK4", (10, 30, 100), (0.0255, 0.0085, 0.0026)),  # measured 0.0241, 0.0081, 0.00248
        ("Euler", (10, 100), (0.55, 0.10)),  # measured 0.526, 0.0958
    ],
)
def test_stiff_constraint_converges_to_the_exact_sampled_states(integrator, substeps, bounds):
    exact = fs.simulate(DISK, 1.2, 0.0, n_samples=300)
    errors = [
        _error(pm.simulate(DISK, 1.2, n_samples=300, settings=pm.stiff_friction(n, integrator=integrator)), exact)
        for n in substeps
    ]
    assert all(e <= b for e, b in zip(errors, bounds, strict=False)), errors
    # first order in the physics step: the error falls at least like h^0.7 (measured ~h^1)
    for (n1, e1), (n2, e2) in zip(
        zip(substeps, errors, strict=False), zip(substeps[1:], errors[1:], strict=False), strict=False
    ):
        assert e2 < e1 * (n1 / n2) ** 0.7, errors


def test_stiff_constraint_converges_with_delay_and_damping():
    sys = DISK_DELAYED.with_(b=0.005 * DISK.m / DISK.t_s)
    exact = fs.simulate(sys, 1.2, 0.0, n_samples=300)
    errors = [
        _error(pm.simulate(sys, 1.2, n_samples=300, settings=pm.stiff_friction(n, integrator="RK4")), exact)
        for n in (10, 100)
    ]
    assert errors[1] < 0.12 * errors[0] and errors[1] <= 1.6e-3, errors  # measured 0.0146 -> 0.00152


def test_default_soft_constraint_does_not_converge_to_the_exact_states():
    # MuJoCo's default friction constraint (time constant 20 ms) is a different friction
    # law: refining the physics step converges to *its* motion, not to the exact one.
    exact = fs.simulate(DISK, 1.2, 0.0, n_samples=300)
    errors = [_error(pm.simulate(DISK, 1.2, n_samples=300, substeps=n, integrator="RK4"), exact) for n in (10, 30)]
    assert min(errors) > 0.2 and abs(errors[1] - errors[0]) < 1e-3 * errors[0], errors  # measured 0.2448 both


# --------------------------------------------------------------------------- outcomes
@pytest.mark.parametrize("sys", [DISK, DISK_DELAYED, DISK_DAMPED], ids=["disk", "delayed", "damped"])
@pytest.mark.parametrize(
    "settings",
    [pm.stiff_friction(10, integrator="RK4"), pm.MujocoSettings(10, integrator="RK4")],
    ids=["stiff", "default"],
)
def test_both_engines_agree_on_stop_or_diverge_away_from_the_boundary(sys, settings):
    x_crit = fs.analysis.critical_initial_position(sys)
    for factor, expect_stop in ((0.85, True), (1.15, False)):
        x0 = factor * x_crit
        exact = fs.simulate(sys, x0, 0.0, n_samples=1200, divergence_factor=10.0)
        peer = pm.simulate(sys, x0, n_samples=1200, settings=settings, divergence_factor=10.0)
        assert exact.stopped is expect_stop and exact.diverged is not expect_stop
        assert peer.stopped is expect_stop and peer.diverged is not expect_stop, (factor, peer.stop_index)


def test_not_reached_convention_and_stop_semantics():
    stopped = pm.simulate(DISK, 1.0, n_samples=600, settings=pm.stiff_friction(10, integrator="RK4"))
    assert stopped.stopped and not stopped.diverged
    assert stopped.diverge_index == pm.NOT_REACHED == np.iinfo(np.int64).max
    assert isinstance(stopped.stop_index, int) and stopped.friction_holds[stopped.stop_index :].all()
    assert not stopped.friction_holds[stopped.stop_index - 1]
    assert stopped.stop_time == stopped.t[stopped.stop_index]
    exact = fs.simulate(DISK, 1.0, 0.0, n_samples=600)
    assert abs(stopped.stop_index - exact.stop_index) <= 1
    # the stiff constraint holds the joint where the exact model sticks (measured 0.7 % of f0 off)
    assert abs(stopped.x[-1] - exact.x[-1]) < 1e-2 * DISK.f0
    diverged = pm.simulate(DISK, 1.5, n_samples=600, substeps=10, integrator="RK4", divergence_factor=10.0)
    assert diverged.diverged and not diverged.stopped and diverged.stop_index == pm.NOT_REACHED
    assert diverged.stop_time == math.inf
    assert diverged.n_samples == diverged.diverge_index == len(diverged.x) - 1
    assert abs(diverged.x[-1]) > 10 * 1.5 * 0.999 or abs(diverged.v[-1]) / DISK.omega_loop > 14.9
    with pytest.raises(IndexError):
        diverged.x[diverged.stop_index]


def test_bisection_finds_the_exact_boundary_with_a_stiff_constraint():
    x_crit = fs.analysis.critical_initial_position(DISK)
    found = pm.critical_initial_position(
        DISK,
        (0.95 * x_crit, 1.05 * x_crit),
        n_samples=1200,
        rtol=1e-3,
        settings=pm.stiff_friction(10, integrator="RK4"),
    )
    assert found.low < found.high and found.high - found.low <= 1e-3 * found.high
    assert abs(found.critical / x_crit - 1) < 1e-3  # measured -3.9e-4, within the bracket's width
    assert float(found) == found.critical and found.n_runs >= 7


def test_bisection_with_mujocos_default_constraint_lands_below_the_measured_split():
    # the soft friction flips before each reversal and dissipates less per half cycle
    # (notebook 08): the boundary drops by 1.4 %, below the measured stopping start 1.288 rad
    x_crit = fs.analysis.critical_initial_position(DISK)
    found = pm.critical_initial_position(
        DISK, (0.9 * x_crit, 1.05 * x_crit), n_samples=1200, rtol=1e-3, substeps=10, integrator="RK4"
    )
    assert -0.0155 < found.critical / x_crit - 1 < -0.0135 and found.high < 1.288  # measured -1.44 %


# --------------------------------------------------------------------------- PI, latency, quantum
@dataclasses.dataclass(frozen=True, repr=False)
class _LoopExtras(fs.SampledOscillator):
    """The controller parameters the API adds (k_i, latency, quantum), for systems without them."""

    k_i: float = 0.0
    latency: float = 0.0
    quantum: float = 0.0


def _system(base=DISK_FRICTIONLESS, **extras):
    """``base`` with the API's controller parameters (the real fields once SampledOscillator has them)."""
    fields = {f.name for f in dataclasses.fields(fs.SampledOscillator)}
    if set(extras) <= fields:
        return base.with_(**extras)
    return _LoopExtras(**{f: getattr(base, f) for f in fields}, **extras)


def _zoh_frictionless(sys, x0, v0, n, k_i, latency, quantum):
    """The exact sampled map of m x'' = f with the API's law, written out independently."""
    q = (lambda x: quantum * (math.floor(x / quantum) + 0.5)) if quantum else (lambda x: x)
    m, t_s, first = sys.m, sys.t_s, latency
    rest = t_s - first
    x, v, integral = x0, v0, 0.0
    previous = -sys.k_p * q(x0) - sys.k_d * v0
    xs = [x]
    for _ in range(n):
        y = q(x)
        integral += t_s * y
        force = -sys.k_p * y - sys.k_d * v - k_i * integral
        x, v = x + v * first + previous * first**2 / (2 * m), v + previous * first / m
        x, v = x + v * rest + force * rest**2 / (2 * m), v + force * rest / m
        previous = force
        xs.append(x)
    return np.array(xs)


@pytest.mark.parametrize(
    "extras",
    [dict(k_i=5e-3), dict(latency=0.004), dict(quantum=1e-3), dict(k_i=2e-3, latency=0.002, quantum=5e-4)],
    ids=["PI", "latency", "quantum", "all"],
)
def test_pi_latency_and_quantum_follow_the_api_law(extras):
    sys = _system(**extras)
    peer = pm.simulate(sys, 0.9, 0.1, n_samples=150, substeps=10, integrator="RK4")
    expected = _zoh_frictionless(
        sys, 0.9, 0.1, 150, extras.get("k_i", 0.0), extras.get("latency", 0.0), extras.get("quantum", 0.0)
    )
    np.testing.assert_allclose(peer.x, expected, rtol=0, atol=1e-12 * np.max(np.abs(expected)))
    quantum = extras.get("quantum", 0.0)
    measured = quantum * (np.floor(peer.x / quantum) + 0.5) if quantum else peer.x
    np.testing.assert_allclose(peer.integral, sys.t_s * np.cumsum(measured), rtol=1e-12)


def test_a_latency_of_one_period_is_the_unit_delay():
    sys = DISK.with_(k_d=1e-4)
    delayed = pm.simulate(sys.with_(delay=1), 1.1, n_samples=300, x_prev=1.05, substeps=10)
    late = pm.simulate(_system(sys, latency=sys.t_s), 1.1, n_samples=300, x_prev=1.05, substeps=10)
    np.testing.assert_array_equal(delayed.x, late.x)
    np.testing.assert_array_equal(delayed.control_force[1:], late.control_force[:-1])


# --------------------------------------------------------------------------- bad input
@pytest.mark.parametrize(
    ("kwargs", "name"),
    [
        (dict(substeps=0), "substeps"),
        (dict(substeps=True), "substeps"),
        (dict(substeps=10, joint="ball"), "joint"),
        (dict(substeps=10, integrator="rk4"), "integrator"),
        (dict(substeps=10, solreffriction="0.02 1"), "solreffriction"),
        (dict(substeps=10, solreffriction=(0.02, -1.0)), "solreffriction"),
        (dict(substeps=10, solimpfriction=(0.9, 1.5, 0.001)), "solimpfriction"),
        (dict(substeps=10, solimpfriction=(0.9, 0.95)), "solimpfriction"),
        (dict(substeps=10, noslip_iterations=-1), "noslip_iterations"),
    ],
)
def test_bad_settings_name_the_argument(kwargs, name):
    with pytest.raises((TypeError, ValueError), match=name):  # TypeError for strings
        pm.simulate(DISK, 1.0, n_samples=1, **kwargs)


def test_bad_calls_name_the_argument():
    with pytest.raises(ValueError, match="substeps"):
        pm.simulate(DISK, 1.0, n_samples=1)
    with pytest.raises(ValueError, match="n_samples"):
        pm.simulate(DISK, 1.0, n_samples=-1, substeps=5)
    with pytest.raises(TypeError, match="x0"):  # a string is not a number
        pm.simulate(DISK, "1.0", n_samples=1, substeps=5)
    with pytest.raises(ValueError, match="x_prev"):
        pm.simulate(DISK, 1.0, n_samples=1, substeps=5, x_prev=0.5)
    with pytest.raises(ValueError, match="latency"):
        pm.simulate(_system(latency=0.0015), 1.0, n_samples=1, substeps=10)
    with pytest.raises(TypeError, match="sys"):
        pm.simulate("disk", 1.0, n_samples=1, substeps=5)
    with pytest.raises(ValueError, match="bracket"):
        pm.critical_initial_position(DISK, (1.3, 1.2), n_samples=10, substeps=5)
    with pytest.raises(ValueError, match=r"bracket\[1\]"):
        pm.critical_initial_position(DISK, (0.5, 0.6), n_samples=400, substeps=5)
