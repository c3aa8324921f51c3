"""fit_decay on decays from the tests' own exact generator: calibrated bars, more of the rig, k_p_std.

The generator is independent of the package: the oracle stepper of ``tests/oracle.py``
(written from J phi'' + b phi' + tau_C sgn(phi') = -k_p phi_{j-d}, ZOH, exact between the
samples) gives the true samples; the measurement adds Gaussian noise and reads them through a
2000 counts/rev mid-riser encoder whose zero has a random sub-count offset.
"""

import math
import warnings

import numpy as np
import pytest
from oracle import Loop
from oracle import simulate as oracle_simulate

import fricsym as fs
from fricsym.identification import fit_decay

Q = 2 * math.pi / 2000  # 2000 counts/rev [rad]
DISK = fs.parameters.disk_model(tau_C=1.48e-3)  # the disk's own k_p, J, t_s (thesis Table 2.3)
N_SAMPLES = 500


def true_samples(x0, *, b=0.0):
    """The exact samples of the disk's loop from x0 (at rest after the stop), by the oracle."""
    run = oracle_simulate(Loop(m=DISK.m, f_C=DISK.f_C, k_p=DISK.k_p, t_s=DISK.t_s, b=b), x0, n_samples=N_SAMPLES)
    x = np.concatenate([run.x, np.full(N_SAMPLES + 1 - run.x.size, run.x[-1])])
    return DISK.t_s * np.arange(N_SAMPLES + 1), x


def measure(x, rng, sigma):
    """Gaussian noise sigma, then the encoder with a random sub-count offset of its zero."""
    offset = rng.uniform(0.0, Q)
    return Q * (np.floor((x + offset + sigma * rng.standard_normal(x.size)) / Q) + 0.5) - offset


SIGMAS = (0.0, 1e-3, 2.5e-3, 5e-3)  # Gaussian noise [rad]
STARTS = (0.8, 1.2)  # [rad]: 6 and 17 confirmed reversals
FITS_PER_CELL = 16  # 8 cells: 128 fits, 256 normalised errors (about 25 s)


def coverage_table(fits_per_cell=FITS_PER_CELL):
    """{(x0, sigma): |z| array of shape (fits, 2)} with z = (estimate - truth)/std for (J, tau_C)."""
    table = {}
    for x0 in STARTS:
        t, x = true_samples(x0)
        for sigma in SIGMAS:
            rng = np.random.default_rng([int(10 * x0), int(1e4 * sigma)])
            z = []
            for _ in range(fits_per_cell):
                r = fit_decay(t, measure(x, rng, sigma), t_s=DISK.t_s, k_p=DISK.k_p, quantum=Q)
                assert not r.misfit, r.diagnosis  # the model is right: the goodness of fit says so
                z.append(((r.J - DISK.m) / r.J_std, (r.tau_C - DISK.f_C) / r.tau_C_std))
            table[x0, sigma] = np.abs(np.array(z))
    return table


def test_error_bars_are_calibrated_on_an_independent_generator():
    table = coverage_table()
    z = np.concatenate(list(table.values()))
    assert z.shape == (len(STARTS) * len(SIGMAS) * FITS_PER_CELL, 2)
    within_1, within_2 = np.mean(z < 1.0, axis=0), np.mean(z < 2.0, axis=0)
    # the goals: 1 sigma holds the truth 60-76 % of the time, 2 sigma >= 92 %, no fit beyond 4 sigma
    assert np.all((within_1 >= 0.60) & (within_1 <= 0.76)), within_1
    assert np.all(within_2 >= 0.92), within_2
    assert z.max() < 4.0
    # every cell on its own (16 fits: a binomial 68 % lands in 7..16 with probability 0.999)
    for cell, zc in table.items():
        assert np.all(np.mean(zc < 1.0, axis=0) >= 7 / 16), cell
        assert np.all(np.mean(zc < 2.0, axis=0) >= 12 / 16), cell


def test_the_rest_comes_from_the_model_not_from_a_threshold():
    # 5 mrad of noise and a long resting tail: the window ends 3 samples after the true stop
    t, x = true_samples(1.2)
    stop = int(np.nonzero(np.diff(x) != 0.0)[0][-1]) + 1
    rng = np.random.default_rng(29)
    for _ in range(3):
        r = fit_decay(t, measure(x, rng, 5e-3), t_s=DISK.t_s, k_p=DISK.k_p, quantum=Q)
        assert abs(r.n_fitted - (stop + 4)) <= 2
        assert r.noise_floor_source == "the resting tail"
        assert r.noise_floor == pytest.approx(math.hypot(5e-3, Q / math.sqrt(12)), rel=0.25)


def test_damping_is_estimated_and_its_absence_is_flagged():
    b_true = 0.03 * DISK.m / DISK.t_s  # delta = b t_s/J = 0.03
    t, x = true_samples(1.2, b=b_true)
    y = measure(x, np.random.default_rng(3), 1e-3)
    r = fit_decay(t, y, t_s=DISK.t_s, k_p=DISK.k_p, quantum=Q, fit=("J", "tau_C", "b"))
    assert abs(r.b / b_true - 1) < 0.10 and abs(r.tau_C / DISK.f_C - 1) < 0.01  # the goals
    assert abs(r.b - b_true) < 3 * r.b_std and abs(r.tau_C - DISK.f_C) < 3 * r.tau_C_std
    assert r.parameters == ("J", "tau_C", "b", "x0") and r.correlation.shape == (4, 4)
    assert r.correlation[1, 2] < -0.5  # friction and damping both take energy: anti-correlated
    assert not r.misfit and "b" not in r.assumed_exact
    with pytest.warns(UserWarning, match=r"probably missing: viscous damping b"):
        coulomb_only = fit_decay(t, y, t_s=DISK.t_s, k_p=DISK.k_p, quantum=Q)
    assert coulomb_only.misfit and coulomb_only.chi2 > 100
    assert "fit=('J', 'tau_C', 'b')" in coulomb_only.diagnosis


def test_target_offset_and_a_subset_of_parameters():
    t, x = true_samples(1.0)
    shift = 0.01  # the loop regulates to 0.01 rad
    y = measure(x + shift, np.random.default_rng(5), 1e-3)
    r = fit_decay(t, y, t_s=DISK.t_s, k_p=DISK.k_p, quantum=Q, fit=("tau_C", "offset"), J=DISK.m)
    assert r.J == DISK.m and r.J_std == 0.0 and "J" in r.assumed_exact
    assert abs(r.offset - shift) < 3 * r.offset_std and r.offset_std < 1e-3
    assert abs(r.tau_C - DISK.f_C) < 3 * r.tau_C_std


def test_k_p_uncertainty_is_propagated():
    t, x = true_samples(1.2)
    y = measure(x, np.random.default_rng(28), 1e-3)
    k_p_rounded = DISK.k_p * (1 - 3e-4)  # k_p off by 0.03 % (15.46e-3 for 15.4655e-3)
    blind = fit_decay(t, y, t_s=DISK.t_s, k_p=k_p_rounded, quantum=Q)
    assert abs(blind.J - DISK.m) > 2 * blind.J_std  # the bars alone do not see the gain's error
    assert blind.assumed_exact[:2] == ("k_p", "t_s")
    told = fit_decay(t, y, t_s=DISK.t_s, k_p=k_p_rounded, quantum=Q, k_p_std=3e-4 * DISK.k_p)
    assert abs(told.J - DISK.m) < 2 * told.J_std
    assert "k_p" not in told.assumed_exact
    # J and tau_C scale with k_p at a fixed trajectory: the added variance is (J k_p_std/k_p)^2
    assert told.J_std**2 - blind.J_std**2 == pytest.approx((told.J * 3e-4) ** 2, rel=0.05)
    with_t_s = fit_decay(t, y, t_s=DISK.t_s, k_p=DISK.k_p, quantum=Q, t_s_std=1e-6)
    assert with_t_s.J_std > blind.J_std  # J ~ t_s^2: its bar grows
    assert "t_s" not in with_t_s.assumed_exact


def test_few_half_cycles_use_the_parametric_bootstrap():
    t, x = true_samples(0.45)  # two reversals past the start
    r = fit_decay(t, measure(x, np.random.default_rng(1), 1e-3), t_s=DISK.t_s, k_p=DISK.k_p, quantum=Q, n_bootstrap=12)
    assert r.half_cycles < 4 and r.uncertainty_method == "parametric bootstrap"
    assert abs(r.tau_C - DISK.f_C) < 4 * r.tau_C_std and r.tau_C_std > 0


@pytest.mark.parametrize(
    "kwargs, error, message",
    [
        (dict(fit=("J", "mass")), ValueError, r"fit: unknown parameter 'mass'"),
        (dict(fit=()), ValueError, "fit must name each parameter once"),
        (dict(fit=3), TypeError, "fit must be a tuple"),
        (dict(fit=("tau_C",)), ValueError, r"J: not in fit"),
        (dict(k_p_std=-1.0), ValueError, "k_p_std must be >= 0"),
        (dict(t_s_std="a"), TypeError, "t_s_std must be a real number"),
        (dict(uncertainty="exact"), ValueError, "uncertainty must be one of"),
        (dict(n_bootstrap=3), ValueError, r"n_bootstrap must be an integer in \[10, inf\]"),
        (dict(tau_S=1e-3, tau_C=1.48e-3, J=DISK.m, fit=("offset",)), ValueError, "tau_S must be >= tau_C"),
        (dict(offset=float("nan")), ValueError, "offset must be finite"),
    ],
)
def test_bad_arguments_are_named(kwargs, error, message):
    t, x = true_samples(1.0)
    with pytest.raises(error, match=message):
        fit_decay(t, measure(x, np.random.default_rng(0), 0.0), t_s=DISK.t_s, k_p=DISK.k_p, quantum=Q, **kwargs)


if __name__ == "__main__":  # the coverage table the README quotes
    warnings.simplefilter("error")
    for (x0, sigma), zc in coverage_table().items():
        print(
            f"| {x0} | {1e3 * sigma:g} | {np.mean(zc[:, 0] < 1):.0%} / {np.mean(zc[:, 1] < 1):.0%} | "
            f"{np.mean(zc[:, 0] < 2):.0%} / {np.mean(zc[:, 1] < 2):.0%} | {zc.max():.2f} |"
        )
