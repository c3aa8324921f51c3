"""fs.design and the design CLI: per-gain answers in physical units, checked against the
exact simulator and the derived formulas (the thesis' disk, Table 2.3)."""

import math
import subprocess
import sys

import numpy as np
import oracle
import pytest

import fricsym as fs
from fricsym.design import DesignResult, error_band, loop_eigenvalues
from fricsym.design.cli import main

J, TAU_C, T_S = 431e-7, 1.48e-3, 0.01  # the disk (Table 2.3); tau_C from Fig. 2.10 (Ch. 2 notebook)
KP_UNIT = J / T_S**2  # k_p for p = 1 [N m/rad]
K_P_THESIS = float(fs.parameters.proportional_gain(0.5))  # 15.46 mNm/rad (Eq. 2.20)


@pytest.fixture(scope="module")
def plain():
    return fs.design(J=J, tau_C=TAU_C, t_s=T_S, k_p=[0.004, K_P_THESIS, 0.06])


def test_largest_step_is_the_boundary_of_the_exact_simulation(plain):
    assert plain.rotation and plain.position_unit == "rad" and plain.gain_unit == "N m/rad"
    # the thesis disk at kappa = 0.5: 1.2951 rad (README, the Ch. 2 notebook's split 1.288 / 1.301)
    assert plain.largest_step[1] == pytest.approx(1.29506, abs=2e-5)
    for i, crit in enumerate(plain.largest_step):
        sys_i = fs.parameters.disk_model(tau_C=TAU_C).with_(k_p=float(plain.k_p[i]))
        below = fs.simulate(sys_i, 0.999 * crit, 0.0, n_samples=40_000)
        above = fs.simulate(sys_i, 1.001 * crit, 0.0, n_samples=40_000, divergence_factor=1e3)
        assert below.stopped and not above.stopped and above.diverged


def test_formula_beside_the_search(plain):
    assert list(plain.formula) == ["peak_map"] * 3
    # the peak map is within 0.35 % of the true boundary for p <= 2 (fs.formulas docstring)
    np.testing.assert_allclose(plain.largest_step_formula, plain.largest_step, rtol=3.5e-3)
    # p from the dynamics: one frictionless period from (1, 0) under f = -k_p gives x_1 = 1 - p/2
    # (the oracle; measured 5.8e-15, the cancellation in 1 - x_1)
    for i, k_p in enumerate(plain.k_p):
        x_1, _, _ = oracle.interval(oracle.Loop(J, 0.0, k_p, T_S), 1.0, 0.0, -k_p, T_S)
        assert plain.p[i] == pytest.approx(2 * (1 - x_1), rel=2e-14)


def test_settling_time_and_final_error_from_the_exact_simulator(plain):
    np.testing.assert_allclose(plain.step, plain.largest_step / 2)  # the default step
    for i, k_p in enumerate(plain.k_p):  # the band of rest starts: at rest inside it, moving outside (oracle)
        disk = oracle.Loop(J, TAU_C, k_p, T_S)
        inside = oracle.simulate(disk, plain.error_band[i] * (1 - 1e-9), n_samples=1).stop_index
        outside = oracle.simulate(disk, plain.error_band[i] * (1 + 1e-9), n_samples=1).stop_index
        assert inside == 0 and outside is None
    assert plain.settled.all() and not plain.diverged.any()
    for i in range(plain.k_p.size):
        tr = fs.simulate(plain.system.with_(k_p=float(plain.k_p[i])), plain.step[i], 0.0, n_samples=5000)
        rest = tr.x[tr.stop_index]
        assert plain.settling_time[i] == pytest.approx(tr.stop_index * T_S, abs=1e-12)
        # just before the settling time the disk still moves; after it, it rests at the final error
        t_before = plain.settling_time[i] - 0.5 * T_S
        assert (
            np.any(np.abs(tr.dense(np.linspace(t_before, plain.settling_time[i], 5))[0] - rest) > 0)
            or tr.v[tr.stop_index - 1] != 0.0
        )
        assert plain.final_error[i] == pytest.approx(abs(rest), abs=0)
        assert plain.final_error[i] <= plain.error_band[i] * (1 + 1e-12)
    # a higher gain settles faster from its own (smaller) safe step, and more accurately
    assert np.all(np.diff(plain.settling_time) < 0) and np.all(np.diff(plain.error_band) < 0)


def test_given_step_and_feasible_choice():
    res = fs.design(J=J, tau_C=TAU_C, t_s=T_S, k_p=[0.004, K_P_THESIS, 0.06], step=0.5)
    np.testing.assert_array_equal(res.step, 0.5)
    # 0.5 rad is safe for the two lower gains only (largest steps 7.8, 1.30, 0.18 rad)
    np.testing.assert_array_equal(res.settled, [True, True, False])
    assert res.diverged[2] and res.settling_time[2] == np.inf
    np.testing.assert_array_equal(res.feasible(0.5), [True, True, False])
    np.testing.assert_array_equal(res.feasible(0.5, accuracy=0.2), [False, True, False])
    with pytest.raises(ValueError, match="accuracy must be > 0"):
        res.feasible(0.5, accuracy=0.0)


def test_delay_costs_step_size():
    gains = [0.005, K_P_THESIS]
    res0 = fs.design(J=J, tau_C=TAU_C, t_s=T_S, k_p=gains)
    res1 = fs.design(J=J, tau_C=TAU_C, t_s=T_S, k_p=gains, delay=1)
    assert list(res1.formula) == ["delayed", "delayed"]
    # the delayed peak map is about 2 % high at most (fs.formulas docstring); measured here
    np.testing.assert_allclose(res1.largest_step_formula, res1.largest_step, rtol=2.5e-3)
    # Ch. 2: the delay takes the thesis disk's safe step from 1.295 to 0.446 rad
    assert res1.largest_step[1] == pytest.approx(0.44634, abs=2e-5)
    assert np.all(res1.largest_step < 0.5 * res0.largest_step)


def test_damped_p_control_gain_limit_simulator_against_formula():
    delta = 0.05
    b = delta * J / T_S
    p_max = fs.formulas.stability_limit_gain(delta)
    factors = np.array([0.5, 0.9, 2.0, 3.0])
    res = fs.design(J=J, tau_C=TAU_C, t_s=T_S, k_p=factors * p_max * KP_UNIT, b=b)
    assert res.limits.p_control_k_p_max == pytest.approx(p_max * KP_UNIT, rel=1e-14)
    assert res.limits.neimark_sacker_k_p == pytest.approx(fs.formulas.neimark_sacker_gain(delta) * KP_UNIT)
    np.testing.assert_array_equal(res.linear_stable, factors < 1)
    np.testing.assert_array_equal(res.linear_stable_formula, (factors < 1).astype(float))
    # below the limit every step settles, above it the boundary is finite
    assert np.all(np.isinf(res.largest_step[:2])) and np.all(np.isfinite(res.largest_step[2:]))
    assert list(res.formula) == ["damped"] * 4
    # the phase-resolved damped formula is within 0.01 % for p <= 2 (fs.formulas docstring)
    np.testing.assert_allclose(res.largest_step_formula[2:], res.largest_step[2:], rtol=1e-4)


def test_without_friction_no_p_gain_is_stable_and_pd_delayed_limit():
    sys0 = fs.parameters.disk_model(tau_C=TAU_C)
    for kp in (1e-4, K_P_THESIS, 1.0):  # |lambda| = sqrt(1 + p/2) > 1 (§3.1)
        eig = loop_eigenvalues(sys0.with_(k_p=kp))
        assert np.max(np.abs(eig)) == pytest.approx(math.sqrt(1 + kp * T_S**2 / J / 2), rel=1e-12)
    p_max, d_star = fs.formulas.pd_delayed_gain_limit(0.0)  # (1/4, 5/8)
    res = fs.design(
        J=J, tau_C=TAU_C, t_s=T_S, k_p=np.array([0.5, 0.95, 1.05]) * p_max * KP_UNIT, k_d=d_star * J / T_S, delay=1
    )
    assert res.limits.pd_delayed_k_p_max == pytest.approx(0.25 * KP_UNIT, rel=1e-14)
    assert res.limits.pd_delayed_k_d == pytest.approx(0.625 * J / T_S, rel=1e-14)
    assert res.limits.p_control_k_p_max == 0.0  # undamped P control is unstable with the delay too
    for kp in (1e-4, K_P_THESIS, 1.0):  # ... as the simulator's one-period map confirms
        assert np.max(np.abs(loop_eigenvalues(sys0.with_(k_p=kp, delay=1)))) > 1.0
    damped_delayed = fs.design(J=J, tau_C=TAU_C, t_s=T_S, k_p=K_P_THESIS, b=0.05 * J / T_S, delay=1)
    assert math.isnan(damped_delayed.limits.p_control_k_p_max)  # no formula for damping with the delay
    np.testing.assert_array_equal(res.linear_stable, [True, True, False])
    np.testing.assert_array_equal(res.linear_stable_formula, [1.0, 1.0, 0.0])
    assert np.isinf(res.largest_step[:2]).all() and np.isfinite(res.largest_step[2])
    assert list(res.formula) == ["", "", ""] and np.isnan(res.largest_step_formula).all()
    res0 = fs.design(J=J, tau_C=TAU_C, t_s=T_S, k_p=K_P_THESIS)
    assert res0.limits.p_control_k_p_max == 0.0 and not res0.linear_stable[0]


def test_error_band_formula():
    assert error_band(2.0, 1.0) == 0.5
    assert error_band(2.0, 1.0, f_S=1.5) == 0.75
    assert error_band(2.0, 1.0, quantum=0.2) == pytest.approx(0.6)
    assert error_band(2.0, 1.0, k=2.0) == 0.25
    with pytest.raises(ValueError, match="f_S must be >= 0"):
        error_band(2.0, 1.0, f_S=-1.0)


def test_newer_core_parameters_are_passed_only_when_given():
    q = 2 * math.pi / 2000
    for extra in ({"quantum": q}, {"f_S": 1.2 * TAU_C}, {"latency": 0.5 * T_S}):
        name = next(iter(extra))
        try:
            res = fs.design(J=J, tau_C=TAU_C, t_s=T_S, k_p=K_P_THESIS, **extra)
        except TypeError as exc:  # today's SampledOscillator has no such parameter: it says so
            assert name in str(exc)
        else:  # a core that models it: the analytic band still applies
            band = error_band(K_P_THESIS, TAU_C, f_S=extra.get("f_S"), quantum=extra.get("quantum", 0.0))
            assert res.error_band[0] == pytest.approx(band)
            assert res.formula[0] == ""


def test_table_and_plot(plain, tmp_path):
    text = plain.to_table()
    assert text.splitlines()[0].split()[:2] == ["k_p", "[N"] and len(text.splitlines()) == 4
    md = plain.to_table("markdown")
    assert md.startswith("| k_p [N m/rad] |") and md.count("\n") == 5
    csv_text = plain.to_table("csv")
    (tmp_path / "t.csv").write_text(csv_text)
    data = np.genfromtxt(tmp_path / "t.csv", delimiter=",", names=True, dtype=None, encoding="utf-8")
    np.testing.assert_allclose(data["k_p_N_mrad"], plain.k_p, rtol=1e-3)
    np.testing.assert_allclose(data["largest_step_rad"], plain.largest_step, rtol=1e-3)
    with pytest.raises(ValueError, match="fmt must be one of"):
        plain.to_table("html")
    fig = plain.plot()
    ax = fig.axes[0]
    assert ax.get_xscale() == "log" and "k_p" in ax.get_xlabel() and "rad" in ax.get_ylabel()
    fig.savefig(tmp_path / "d.png", dpi=60)
    assert (tmp_path / "d.png").stat().st_size > 1000


def test_fs_design_is_callable_and_a_module():
    assert isinstance(fs.design(m=1.0, f_C=0.5, t_s=0.01, k_p=[2000.0]), DesignResult)
    assert fs.design.DesignResult is DesignResult
    import inspect

    import fricsym.design

    assert fricsym.design is fs.design  # the package, whichever way it was reached
    assert inspect.signature(fs.design) == inspect.signature(fs.design.design)
    assert "k_p" in inspect.signature(fs.design).parameters
    assert set(dir(fs.design)) == set(fs.design.__all__)
    res = fs.design(m=1.0, f_C=0.5, t_s=0.01, k_p=2000.0)
    assert not res.rotation and res.position_unit == "m" and res.gain_unit == "N/m"


@pytest.mark.parametrize(
    "kwargs, message",
    [
        (dict(m=1.0, J=1.0, f_C=1.0), "give m or J, not both"),
        (dict(f_C=1.0), r"m \(or J\) is required"),
        (dict(m=1.0, tau_C=1.0), "give m with f_C"),
        (dict(m=-1.0, f_C=1.0), "m must be > 0"),
        (dict(m=1.0, f_C=1.0, k_p=[1.0, -2.0]), "k_p must be > 0"),
        (dict(m=1.0, f_C=1.0, k_p=[]), "k_p must hold at least one gain"),
        (dict(m=1.0, f_C=1.0, k_p="3"), "k_p must be a real number or an array"),
        (dict(m=1.0, f_C=1.0, k_d=[0.1, 0.2, 0.3]), "k_d must be one number or one per k_p"),
        (dict(m=1.0, f_C=1.0, f_S=0.5), "f_S .* must be >= f_C"),
        (dict(m=1.0, f_C=1.0, latency=0.02), "latency must satisfy 0 <= latency <= t_s"),
        (dict(m=1.0, f_C=1.0, delay=2), r"delay must be an integer in \[0, 1\]"),
        (dict(m=1.0, f_C=1.0, step=0.0), "step must be > 0"),
        (dict(m=1.0, f_C="1.0"), "f_C must be a real number or an array of real numbers, got '1.0'"),
    ],
)
def test_bad_input(kwargs, message):
    args = dict(t_s=0.01, k_p=[100.0, 200.0])
    args.update(kwargs)
    with pytest.raises((TypeError, ValueError), match=message):  # TypeError for strings
        fs.design(**args)


def test_cli_writes_table_and_figure(tmp_path, capsys):
    code = main(
        [
            "--J",
            "431e-7",
            "--tau-C",
            "1.48e-3",
            "--t-s",
            "0.01",
            "--kp-range",
            "5e-3:5e-2:3",
            "--out",
            str(tmp_path / "out"),
            "--no-progress",
        ]
    )
    assert code == 0
    printed = capsys.readouterr().out
    assert "largest_step [rad]" in printed and "P control: no k_p > 0 is stable" in printed
    csv_rows = (tmp_path / "out" / "design.csv").read_text().splitlines()
    assert len(csv_rows) == 4 and csv_rows[0].startswith("k_p [N m/rad],")
    assert (tmp_path / "out" / "design.png").stat().st_size > 1000


def test_cli_through_python_m_fricsym(tmp_path):
    run = subprocess.run(
        [
            sys.executable,
            "-m",
            "fricsym",
            "design",
            "--m",
            "1.0",
            "--f-C",
            "0.5",
            "--t-s",
            "0.01",
            "--delay",
            "1",
            "--kp-range",
            "500:2000:2",
            "--out",
            str(tmp_path),
        ],
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert run.returncode == 0, run.stderr
    assert "largest_step [m]" in run.stdout and "delayed" in run.stdout
    assert "gains" in run.stderr  # the tqdm progress bar
    assert (tmp_path / "design.png").exists()


@pytest.mark.parametrize("value", [["--J=-1"], ["--J", "-1"], ["--J", "-431e-7"], ["--J=-431e-7"]])
def test_cli_negative_numbers_reach_the_range_check(value, tmp_path):
    # argparse alone takes "-431e-7" for an option; both spellings must reach the check
    run = subprocess.run(
        [
            sys.executable,
            "-m",
            "fricsym",
            "design",
            *value,
            "--tau-C",
            "1.48e-3",
            "--t-s",
            "0.01",
            "--out",
            str(tmp_path),
        ],
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert run.returncode == 2
    assert "--J must be > 0" in run.stderr, run.stderr
    assert not list(tmp_path.iterdir())  # nothing written


def test_cli_negative_option_values_are_passed_on(capsys):
    with pytest.raises(SystemExit):
        main(["--J", "1", "--tau-C", "1", "--t-s", "-0.01", "--out", "x"])
    assert "t_s must be > 0" in capsys.readouterr().err
    with pytest.raises(SystemExit):
        main(["--J", "1", "--tau-C", "1", "--t-s", "0.01", "--kp-range", "-1:2", "--out", "x"])
    assert "need 0 < LO < HI" in capsys.readouterr().err


@pytest.mark.parametrize(
    "argv, message",
    [
        (["--t-s", "0.01", "--out", "x"], "give --J and --tau-C"),
        (["--J", "1", "--tau-C", "1", "--t-s", "0.01", "--kp-range", "5:1", "--out", "x"], "need 0 < LO < HI"),
        (["--J", "1", "--tau-C", "1", "--t-s", "0.01", "--kp-range", "a:b", "--out", "x"], "expected numbers"),
        (["--J", "1", "--tau-C", "-1", "--t-s", "0.01", "--out", "x", "--kp-range", "1:2:2"], "tau_C must be > 0"),
    ],
)
def test_cli_bad_arguments(argv, message, capsys):
    with pytest.raises(SystemExit) as exc:
        main(argv)
    assert exc.value.code == 2
    assert message in capsys.readouterr().err
