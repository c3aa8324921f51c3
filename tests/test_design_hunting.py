"""fs.design with integral action: the hunting frequency and amplitude (fs.analysis.hunting_cycle),
checked against independent long runs of the exact simulator, the unit scaling of the
dimensionless loop, the derived PID stability region, and the no-hunting cases."""

import math

import numpy as np
import oracle
import pytest

import fricsym as fs
from fricsym.analysis.hunting import SETTLING, TOO_SHORT
from fricsym.design import loop_eigenvalues
from fricsym.design.cli import main

J, TAU_C, T_S = 431e-7, 1.48e-3, 0.01  # the disk (Table 2.3)
K_P = float(fs.parameters.proportional_gain(0.5))  # p = 0.0359
P = K_P * T_S**2 / J
K_D = 0.1 * J / T_S  # d = 0.1: the frictionless PID loop is stable for p_i < 0.0031
PI_MAX = float(fs.formulas.pid_integral_gain_limit(P, 0.1))
K_I = np.array([0.2, 0.8]) * PI_MAX * J / T_S**3
TAU_S = 1.5 * TAU_C


@pytest.fixture(scope="module")
def hunting():
    return fs.design(J=J, tau_C=TAU_C, t_s=T_S, k_p=[K_P, K_P], k_d=K_D, k_i=K_I, tau_S=TAU_S)


def _dense_cycle(sys, x0, n_samples, per_sample=16):
    """Independent of hunting_cycle's reversal bookkeeping: x(t) from the run's dense output
    (the closed-form pieces) on a grid of ``per_sample`` points per period over the second
    half of a long run; cycles between upward zero crossings, per cycle (max - min)/2."""
    run = fs.simulate(sys, x0, n_samples=n_samples)
    t = np.linspace(run.t_end / 2, run.t_end, n_samples // 2 * per_sample + 1)
    x = run.dense(t)[0]
    up = np.flatnonzero((x[:-1] < 0.0) & (x[1:] >= 0.0)) + 1
    halves = [0.5 * np.ptp(x[a:b]) for a, b in zip(up[:-1], up[1:], strict=False)]
    return float(np.mean(np.diff(t[up]))), float(np.mean(halves)), up.size - 1


def test_hunting_against_an_independent_long_run(hunting):
    assert hunting.hunting.all() and not hunting.settled.any() and not hunting.diverged.any()
    assert np.all(hunting.hunting_cycles >= 10)
    for i in range(2):  # p_i from the dynamics: one period of the integral force alone from (1, 0)
        # gives x_1 = 1 - p_i/2 (the oracle: f_0 = -k_i I_0 = -k_i t_s)
        x_1, _, _ = oracle.interval(oracle.Loop(J, 0.0, 0.0, T_S), 1.0, 0.0, -float(K_I[i]) * T_S, T_S)
        assert hunting.p_i[i] == pytest.approx(2 * (1 - x_1), rel=1e-13)  # measured 3.3e-14 (cancellation in 1 - x_1)
    for i in range(2):
        sys = fs.parameters.disk_model(tau_C=TAU_C).with_(k_d=K_D, k_i=float(K_I[i]), f_S=TAU_S)
        period, amplitude, cycles = _dense_cycle(sys, hunting.step[i], 300_000)
        assert cycles > 200
        # the design's frequency against the independent dense run's period: measured 5.9e-4, 8.3e-4
        assert hunting.hunting_frequency[i] == pytest.approx(1.0 / period, rel=2e-3)
        # the same long run through hunting_cycle: measured 2e-5 / 5e-7 (period), 2e-5 / 0 (amplitude)
        long = fs.analysis.hunting_cycle(fs.simulate(sys, hunting.step[i], n_samples=300_000))
        assert long.period == pytest.approx(period, rel=1e-4) and long.amplitude == pytest.approx(amplitude, rel=1e-4)
        # the design's run (doubled until >= 10 cycles, ~20 here) against 200-900 cycles:
        # measured 0.06 % and 0.08 % (period), 0.09 % and 0.11 % (amplitude)
        assert hunting.hunting_period[i] == pytest.approx(period, rel=1.5e-3)
        assert hunting.hunting_amplitude[i] == pytest.approx(amplitude, rel=1.5e-3)
    # a stronger integral: faster hunting, and a larger excursion (notebook 06)
    assert hunting.hunting_frequency[1] > 3 * hunting.hunting_frequency[0]
    assert hunting.hunting_amplitude[1] > hunting.hunting_amplitude[0]
    # the cycle lies inside the stiction band f_S/k_p: the body sticks at its extremes
    assert np.all(hunting.hunting_amplitude < TAU_S / K_P)


def test_quasi_static_formula_beside_it_and_its_limit():
    """The derived quasi-static cycle: symbolic check, the design's formula columns, and the
    known limit: the exact sampled cycle approaches it as t_s -> 0 at slow wind-up."""
    import sympy as sp

    from fricsym.derive import ch6_integral as ch6i
    from fricsym.derive.spec import sym

    derived = ch6i.derive_hunting_quasi_static()
    f_S, f_C, k_p, k_d, b, m = (sym(n) for n in ("f_S", "f_C", "k_p", "k_d", "b", "m"))
    zeta = (k_d + b) / (2 * sp.sqrt(k_p * m))
    q = sp.exp(-sp.pi * zeta / sp.sqrt(1 - zeta**2))
    assert sp.simplify(derived["amplitude_physical"] - (f_S - f_C) * (1 + q) / (2 * k_p)) == 0
    # every gain's formula column is the generated formula at its dimensionless groups
    res = fs.design(J=J, tau_C=TAU_C, t_s=T_S, k_p=K_P, k_d=K_D, k_i=0.05 * PI_MAX * J / T_S**3, tau_S=TAU_S)
    sys = res.system
    amp = float(fs.formulas.hunting_amplitude_quasi_static(sys.p, sys.d, 0.0, sys.psi, 1.5))
    period = float(fs.formulas.hunting_period_quasi_static(sys.p, sys.d, 0.0, sys.p_i, 1.5)) * T_S
    assert res.hunting_amplitude_formula[0] == pytest.approx(amp, rel=1e-14)
    assert res.hunting_frequency_formula[0] == pytest.approx(1 / period, rel=1e-14)
    # the same physical loop sampled 4x faster: the gap closes (measured 5.9 % -> 2.1 % in the
    # amplitude, 7.3 % -> 2.6 % in the period)
    fine = fs.design(
        J=J, tau_C=TAU_C, t_s=T_S / 4, k_p=K_P, k_d=K_D, k_i=0.05 * PI_MAX * J / T_S**3, tau_S=TAU_S, step=0.1
    )
    coarse_err = abs(res.hunting_amplitude[0] / res.hunting_amplitude_formula[0] - 1)
    fine_err = abs(fine.hunting_amplitude[0] / fine.hunting_amplitude_formula[0] - 1)
    coarse_period = abs(res.hunting_frequency_formula[0] / res.hunting_frequency[0] - 1)
    fine_period = abs(fine.hunting_frequency_formula[0] / fine.hunting_frequency[0] - 1)
    assert fine_err < 0.4 * coarse_err and fine_err < 0.025
    assert fine_period < 0.4 * coarse_period and fine_period < 0.03
    # no formula where it does not apply: Coulomb friction, an overdamped slip
    none = fs.design(
        J=J, tau_C=TAU_C, t_s=T_S, k_p=[K_P, K_P], k_d=[K_D, 2.0 * J / T_S], k_i=K_I, tau_S=TAU_S, n_samples=2000
    )
    assert math.isfinite(none.hunting_amplitude_formula[0]) and math.isnan(none.hunting_amplitude_formula[1])
    coulomb = fs.design(J=J, tau_C=TAU_C, t_s=T_S, k_p=K_P, k_d=K_D, k_i=K_I[0], n_samples=2000)
    assert math.isnan(coulomb.hunting_frequency_formula[0]) and coulomb.hunting_state[0] != "hunting"


def test_hunting_scales_as_the_dimensionless_loop():
    """At fixed p, d, p_i, f_S/f_C the loop in x/psi and t/t_s is one: doubling m with the gains
    halves the amplitude (psi = f_C t_s^2/m) and keeps the frequency; doubling t_s with psi,
    p, d, p_i fixed halves the frequency and keeps the amplitude."""
    kw = dict(tau_C=TAU_C, t_s=T_S, k_p=[K_P, K_P], k_d=K_D, k_i=K_I, tau_S=TAU_S)
    base = fs.design(J=J, step=0.5, **kw)
    heavy = fs.design(J=2 * J, step=0.25, **{**kw, "k_p": [2 * K_P] * 2, "k_d": 2 * K_D, "k_i": 2 * K_I})
    slow = fs.design(
        J=J, tau_C=TAU_C / 4, t_s=2 * T_S, k_p=[K_P / 4] * 2, k_d=K_D / 2, k_i=K_I / 8, tau_S=TAU_S / 4, step=0.5
    )
    assert base.hunting.all() and heavy.hunting.all() and slow.hunting.all()
    np.testing.assert_allclose(heavy.hunting_amplitude, base.hunting_amplitude / 2, rtol=1e-9)
    np.testing.assert_allclose(heavy.hunting_frequency, base.hunting_frequency, rtol=1e-9)
    np.testing.assert_allclose(slow.hunting_amplitude, base.hunting_amplitude, rtol=1e-9)
    np.testing.assert_allclose(slow.hunting_frequency, base.hunting_frequency / 2, rtol=1e-9)


def test_no_hunting_without_integral_or_without_stiction():
    plain = fs.design(J=J, tau_C=TAU_C, t_s=T_S, k_p=K_P, k_d=K_D, tau_S=TAU_S)
    assert not plain.hunting[0] and plain.hunting_frequency[0] == 0.0 and plain.hunting_amplitude[0] == 0.0
    assert plain.hunting_period[0] == math.inf and plain.hunting_cycles[0] == 0 and plain.k_i[0] == 0.0
    assert plain.settled[0]  # k_i = 0 with stiction: it rests inside the band
    assert "hunting" not in plain.to_table() and "k_i" not in plain.to_table()
    # f_S = f_C: the stick positions shrink geometrically, no cycle (notebook 06)
    coulomb = fs.design(J=J, tau_C=TAU_C, t_s=T_S, k_p=[K_P, K_P], k_d=K_D, k_i=K_I)
    assert not coulomb.hunting.any() and np.all(coulomb.hunting_amplitude == 0.0)
    assert np.all(coulomb.hunting_frequency == 0.0) and np.all(np.isinf(coulomb.hunting_period))
    assert "hunting_frequency [Hz]" in coulomb.to_table()
    sys = fs.parameters.disk_model(tau_C=TAU_C).with_(k_d=K_D, k_i=float(K_I[1]))
    assert fs.analysis.hunting_cycle(fs.simulate(sys, 0.5, n_samples=40_000)).state == SETTLING


def test_hunting_cycle_states_and_definitions():
    sys = fs.parameters.disk_model(tau_C=TAU_C).with_(k_d=K_D, k_i=float(K_I[1]), f_S=TAU_S)
    short = fs.analysis.hunting_cycle(fs.simulate(sys, 0.5, n_samples=1000))  # 3 cycles in the 2nd half
    assert short.state == TOO_SHORT and not short.hunting and short.amplitude == 0.0
    run = fs.simulate(sys, 0.5, n_samples=20_000)
    cycle = fs.analysis.hunting_cycle(run)
    assert cycle.hunting and cycle.state == "hunting"
    # the cycle's extremes are stick positions of the run, within its second half
    sticks = run.reversal_positions[run.reversal_sticks & (run.reversal_times >= run.t_end / 2)]
    assert 0.5 * np.ptp(sticks) >= cycle.amplitude >= np.min(np.abs(sticks))
    assert 0.0 < cycle.period_spread < 0.05 * cycle.period  # not exactly periodic: it scatters
    assert fs.analysis.hunting_cycle(fs.simulate(sys, 0.0, n_samples=10)).state == "stopped"
    unstable = sys.with_(k_i=1.5 * PI_MAX * J / T_S**3)
    assert fs.analysis.hunting_cycle(fs.simulate(unstable, 0.5, n_samples=20_000)).state == "diverged"


def test_pid_eigenvalues_from_the_simulator_against_the_derived_map():
    rng = np.random.default_rng(17)
    for _ in range(25):
        p, d, p_i = rng.uniform(0.01, 3.0), rng.uniform(0.0, 2.2), rng.uniform(0.0, 5.0)
        sys = fs.SampledOscillator.from_dimensionless(p, 0.02, t_s=0.01, d=d)
        sys = sys.with_(k_i=p_i * sys.m / sys.t_s**3)
        simulated = np.sort(np.abs(loop_eigenvalues(sys)))
        derived = np.sort(np.abs(np.linalg.eigvals(fs.formulas.pid_map(p, d, p_i))))
        np.testing.assert_allclose(simulated, derived, rtol=0, atol=1e-12)  # measured 2.2e-15
    with pytest.raises(ValueError, match="delay=0, latency=0"):
        loop_eigenvalues(sys.with_(delay=1))


def test_linear_stability_and_largest_step_with_integral_action():
    k_i = np.array([0.5, 0.95, 1.05, 1.5]) * PI_MAX * J / T_S**3
    res = fs.design(J=J, tau_C=TAU_C, t_s=T_S, k_p=[K_P] * 4, k_d=K_D, k_i=k_i, tau_S=TAU_S, n_samples=20_000)
    assert list(res.linear_stable) == [True, True, False, False]
    np.testing.assert_array_equal(res.linear_stable_formula, [1.0, 1.0, 0.0, 0.0])  # the Jury region
    assert np.all(np.isinf(res.largest_step[:2]))  # stable: friction is a bounded input
    # unstable: the boundary between starts that stay bounded and starts that diverge
    for i in (2, 3):
        crit = res.largest_step[i]
        assert math.isfinite(crit)
        sys = fs.parameters.disk_model(tau_C=TAU_C).with_(k_d=K_D, k_i=float(k_i[i]), f_S=TAU_S)
        assert fs.simulate(sys, 1.001 * crit, n_samples=20_000).diverged
        assert not fs.simulate(sys, 0.999 * crit, n_samples=20_000).diverged
        # from half of it the unstable loop is held by friction: it hunts (measured)
        assert res.hunting[i] and not res.diverged[i]


def test_table_plot_and_cli(hunting, tmp_path, capsys):
    text = hunting.to_table()
    head = text.splitlines()[0]
    assert "k_i [N m/(rad s)]" in head and "hunting_frequency [Hz]" in head and "hunting_amplitude [rad]" in head
    fig = hunting.plot()
    labels = [t.get_text() for t in fig.axes[0].get_legend().get_texts()]
    assert "hunting amplitude (integral action)" in labels
    fig.savefig(tmp_path / "h.png", dpi=60)
    code = main(
        [
            "--J",
            "431e-7",
            "--tau-C",
            "1.48e-3",
            "--tau-S",
            "2.22e-3",
            "--t-s",
            "0.01",
            "--kd",
            str(K_D),
            "--ki",
            str(K_I[1]),
            "--kp-range",
            f"{K_P}:{1.5 * K_P}:2",
            "--out",
            str(tmp_path / "o"),
            "--no-progress",
        ]
    )
    assert code == 0
    out = capsys.readouterr().out
    assert "hunting_frequency [Hz]" in out
    csv = np.genfromtxt(tmp_path / "o" / "design.csv", delimiter=",", names=True, dtype=None, encoding="utf-8")
    assert csv["hunting_frequency_Hz"][0] == pytest.approx(hunting.hunting_frequency[1], rel=1e-3)


@pytest.mark.parametrize(
    "kwargs, message",
    [
        (dict(k_i=-1.0), "k_i must be >= 0"),
        (dict(k_i=[1.0, 2.0, 3.0]), "k_i must be one number or one per k_p"),
        (dict(k_i="1"), "k_i must be a real number or an array"),
        (dict(k_i=[[1.0, 2.0]]), "k_i must be a number or a 1-D array"),
    ],
)
def test_bad_integral_gain(kwargs, message):
    with pytest.raises(ValueError, match=message):
        fs.design(m=1.0, f_C=1.0, t_s=0.01, k_p=[100.0, 200.0], **kwargs)


@pytest.mark.parametrize(
    "kwargs, message",
    [
        (dict(window=0.0), "window must lie in"),
        (dict(window=1.5), "window must lie in"),
        (dict(min_cycles=0), r"min_cycles must be an integer in \[1, inf\]"),
        (dict(sustain=2.0), "sustain must lie in"),
    ],
)
def test_hunting_cycle_bad_input(kwargs, message):
    run = fs.simulate(fs.SampledOscillator(1.0, 0.1, 1.0, 0.01), 0.5, n_samples=5)
    with pytest.raises(ValueError, match=message):
        fs.analysis.hunting_cycle(run, **kwargs)
    with pytest.raises(ValueError, match="run must be a Trajectory"):
        fs.analysis.hunting_cycle(np.zeros(3))


def test_a_slow_wind_up_is_decided_from_one_slip():
    """Tiny k_i: the quasi-static cycle of one exact slip (state "quasi_static": no run of the
    lengthened horizons, capped at MAX_HUNTING_HORIZON, which took about 7 s per gain)."""
    from fricsym.analysis.hunting import QUASI_STATIC, quasi_static_cycle

    k_i = np.array([1e-3, 1e-6]) * PI_MAX * J / T_S**3
    slow = fs.design(J=J, tau_C=TAU_C, t_s=T_S, k_p=[K_P, K_P], k_d=K_D, k_i=k_i, tau_S=TAU_S)
    assert list(slow.hunting_state) == [QUASI_STATIC, QUASI_STATIC] and slow.hunting.all()
    # the wind-up scales like 1/k_i: the period almost exactly, the amplitude not at all
    assert slow.hunting_period[1] / slow.hunting_period[0] == pytest.approx(1e3, rel=2e-3)
    assert slow.hunting_amplitude[1] == slow.hunting_amplitude[0]
    # its error against the exact run shrinks with epsilon = n_slip/n_windup (about 1.3 epsilon)
    sys = fs.parameters.disk_model(tau_C=TAU_C).with_(k_d=K_D, k_i=0.05 * PI_MAX * J / T_S**3, f_S=TAU_S)
    quasi = quasi_static_cycle(sys)
    exact = fs.design(J=J, tau_C=TAU_C, t_s=T_S, k_p=[K_P], k_d=K_D, k_i=sys.k_i, tau_S=TAU_S)
    assert exact.hunting_state[0] == "hunting" and 5e-3 < quasi.ratio < 2e-2
    for measured, derived in (
        (exact.hunting_period[0], quasi.cycle.period),
        (exact.hunting_amplitude[0], quasi.cycle.amplitude),
    ):
        assert 0.2 * quasi.ratio < abs(derived / measured - 1) < 2.0 * quasi.ratio
    with pytest.raises(ValueError, match="k_i > 0"):
        quasi_static_cycle(fs.parameters.disk_model(tau_C=TAU_C))


def test_coulomb_friction_under_a_slow_wind_up_creeps_to_the_target():
    """f_S = f_C without compensation: nothing to swing on (a* = 0), the quasi-static verdict is
    "settling" (the body creeps to the target); the exact run agrees where it can decide (1e-3
    p_i,max: stuck at x = 0 after about 3500 s), and fs.design decides it even where a run of its
    longest horizon ended "too_short" (1e-7 p_i,max). With compensation the excess f_hat_C hunts."""
    from fricsym.analysis.hunting import SETTLING, quasi_static_cycle

    k_i = np.array([1e-3, 1e-7]) * PI_MAX * J / T_S**3
    coulomb = fs.SampledOscillator(J, TAU_C, K_P, T_S, k_d=K_D, k_i=k_i[0])
    quasi = quasi_static_cycle(coulomb)
    assert quasi.cycle.state == SETTLING and not quasi.cycle.hunting
    assert quasi.ratio == coulomb.k_i * T_S / K_P
    exact = fs.analysis.hunting_cycle(fs.simulate(coulomb, 0.02, n_samples=400_000))
    assert exact.state == SETTLING
    res = fs.design(J=J, tau_C=TAU_C, t_s=T_S, k_p=[K_P, K_P], k_d=K_D, k_i=k_i)
    assert list(res.hunting_state) == [SETTLING, SETTLING] and not res.hunting.any()
    assert quasi_static_cycle(coulomb.with_(compensation=0.5 * TAU_C)).cycle.hunting


def test_compensation_widens_the_hunting_as_derived():
    """Friction compensation f_hat_C in PID hunting (fricsym.derive.ch7_tracking): the slip runs
    against f_C - f_hat_C, the break-away still needs f_S, so a* = (f_S - f_C + f_hat_C)(1 + q)/(2 k_p).
    Known limit: at f_hat_C = 0 the formulas are ch6's. Simulation: the exact cycles on the disk
    (d = 0.1, p_i = 0.1 p_i,max, f_S = 1.5 f_C) grow in the derived ratio (f_S - f_C + f_hat_C)/(f_S - f_C)
    (measured: 0.16 % at f_hat_C = f_C/2, 0.25 % at f_C), and the quasi-static cycle of one exact slip
    follows them (measured 2.65 % in the amplitude, 10.8 % in the period at exact compensation; it
    ignored the compensation before: 67 % off there). fs.design reports the compensated formula."""
    from fricsym.analysis.hunting import quasi_static_cycle

    base = fs.SampledOscillator(J, TAU_C, K_P, T_S, k_d=K_D, k_i=0.1 * PI_MAX * J / T_S**3, f_S=TAU_S)
    psi = base.psi
    amplitude_plain = fs.formulas.hunting_amplitude_quasi_static(P, 0.1, 0.0, psi, 1.5)
    period_plain = fs.formulas.hunting_period_quasi_static(P, 0.1, 0.0, base.p_i, 1.5)
    assert fs.formulas.hunting_amplitude_compensated(P, 0.1, 0.0, psi, 0.0, 1.5) == pytest.approx(
        amplitude_plain, rel=1e-14
    )
    assert fs.formulas.hunting_period_compensated(P, 0.1, 0.0, base.p_i, psi, 0.0, 1.5) == pytest.approx(
        period_plain, rel=1e-13
    )
    exact, quasi = {}, {}
    for c in (0.0, 0.5, 1.0):
        sys = base.with_(compensation=c * TAU_C)
        exact[c] = fs.analysis.hunting_cycle(fs.simulate(sys, 1.0, n_samples=160_000))
        quasi[c] = quasi_static_cycle(sys).cycle
        assert exact[c].hunting
        assert quasi[c].amplitude == pytest.approx(exact[c].amplitude, rel=0.03)
        assert quasi[c].period == pytest.approx(exact[c].period, rel=0.11)
        derived = fs.formulas.hunting_amplitude_compensated(P, 0.1, 0.0, psi, c * psi, 1.5)
        assert derived / amplitude_plain == pytest.approx((0.5 + c) / 0.5, rel=1e-14)
        assert exact[c].amplitude / exact[0.0].amplitude == pytest.approx((0.5 + c) / 0.5, rel=3e-3)
    assert exact[0.0].period > exact[0.5].period > exact[1.0].period
    res = fs.design(J=J, tau_C=TAU_C, t_s=T_S, k_p=K_P, k_d=K_D, k_i=base.k_i, tau_S=TAU_S, compensation=0.5 * TAU_C)
    psi_hat = 0.5 * psi
    assert res.hunting_amplitude_formula[0] == pytest.approx(
        float(fs.formulas.hunting_amplitude_compensated(P, 0.1, 0.0, psi, psi_hat, 1.5)), rel=1e-14
    )
    period = float(fs.formulas.hunting_period_compensated(P, 0.1, 0.0, base.p_i, psi, psi_hat, 1.5)) * T_S
    assert res.hunting_frequency_formula[0] == pytest.approx(1 / period, rel=1e-14)
