"""fit_decay / fit_free_decay / read_decay_csv on synthetic measurements of the thesis' setups.

The "measurements" are exact simulations (fs.simulate, simulate_continuous) read through a
2000 counts/rev mid-riser encoder (with a random sub-count offset of the encoder's zero, so
that seeds differ even without noise), optionally with Gaussian noise before the rounding.
"""

import math
import warnings

import numpy as np
import pytest

import fricsym as fs
from fricsym.identification import (
    find_peaks_hysteresis,
    fit_decay,
    fit_free_decay,
    quantise,
    read_decay_csv,
)
from fricsym.simulation.continuous import DryFrictionOscillator, simulate_continuous

Q = 2 * math.pi / 2000  # 2000 counts/rev [rad]
TAU_C = 1.48e-3  # the disk's friction torque fixed by Fig. 2.10 (Ch. 2 notebook) [N m]


def measure(x, seed, sigma=0.0):
    rng = np.random.default_rng(seed)
    offset = rng.uniform(0.0, Q)
    return quantise(x + offset + sigma * rng.standard_normal(x.size), Q) - offset


def disk_record(delay, x0, n=400):
    disk = fs.parameters.disk_model(tau_C=TAU_C, delay=delay)
    return disk, fs.simulate(disk, x0, 0.0, n_samples=n)


@pytest.mark.parametrize("delay, x0", [(0, 1.0), (0, 1.25), (1, 0.4)])
def test_noise_free_recovers_J_and_tau_C(delay, x0):
    disk, tr = disk_record(delay, x0)
    for seed in range(3):
        fit = fit_decay(tr.t, measure(tr.x, seed), t_s=disk.t_s, k_p=disk.k_p, delay=delay, quantum=Q)
        # the issue asks for 2 %; measured over 30 seeds: |error| <= 0.031 % (J), 0.11 % (tau_C; delay 1)
        assert abs(fit.J / disk.m - 1) < 5e-4
        assert abs(fit.tau_C / disk.f_C - 1) < 2e-3
        assert fit.success
        # the residual is the encoder's rounding: RMS close to quantum/sqrt(12)
        assert fit.residual_rms == pytest.approx(fit.noise_floor, rel=0.15)
        # the reversal structure alone already lands within 1 % (the least-squares start)
        assert abs(fit.peak_estimate[0] / disk.m - 1) < 0.01
        assert abs(fit.peak_estimate[1] / disk.f_C - 1) < 0.01


def test_fitted_system_reproduces_the_record():
    disk, tr = disk_record(0, 1.1)
    fit = fit_decay(tr.t, measure(tr.x, 7), t_s=disk.t_s, k_p=disk.k_p, quantum=Q)
    again = fs.simulate(fit.system, fit.x0, 0.0, n_samples=400)
    assert again.stopped and tr.stopped
    assert abs(again.stop_index - tr.stop_index) <= 2
    assert np.max(np.abs(again.x - tr.x)) < 2 * Q
    assert fit.system.k_p == disk.k_p and fit.system.t_s == disk.t_s
    assert fit.n_fitted == pytest.approx(tr.stop_index + 4, abs=3)  # cut at the rest


# J_tol, tau_C_tol: the worst relative errors over the 24 seeds, measured 1.7e-4, 8.0e-4 (no delay)
# and 1.4e-3, 3.3e-3 (unit delay); tolerances about 2.5x those
@pytest.mark.parametrize(
    "delay, x0, sigma, J_tol, tau_C_tol", [(0, 1.0, 2e-3, 5e-4, 2e-3), (1, 0.4, 2e-3, 3.5e-3, 8e-3)]
)
def test_error_bars_are_honest_with_noise(delay, x0, sigma, J_tol, tau_C_tol):
    disk, tr = disk_record(delay, x0)
    z = []
    for seed in range(24):
        fit = fit_decay(tr.t, measure(tr.x, seed, sigma), t_s=disk.t_s, k_p=disk.k_p, delay=delay, quantum=Q)
        z.append(((fit.J - disk.m) / fit.J_std, (fit.tau_C - disk.f_C) / fit.tau_C_std))
        assert abs(fit.J / disk.m - 1) < J_tol and abs(fit.tau_C / disk.f_C - 1) < tau_C_tol
        # the residual is the noise and the rounding; the independent floor (the resting tail) says so
        assert fit.residual_rms == pytest.approx(math.hypot(sigma, Q / math.sqrt(12)), rel=0.2)
        assert fit.noise_floor == pytest.approx(math.hypot(sigma, Q / math.sqrt(12)), rel=0.3)
    z = np.abs(np.array(z))
    within_1 = np.mean(z < 1.0, axis=0)
    within_2 = np.mean(z < 2.0, axis=0)
    # nominal 68 % and 95 %: measured 0.67-0.87 and 0.87-1.0 over 30 seeds
    assert np.all(within_1 >= 0.5) and np.all(within_1 <= 0.95)
    assert np.all(within_2 >= 0.83)
    # the scatter of the normalised errors is about one: the bars are neither too wide nor too narrow
    assert np.all((np.sqrt(np.mean(z**2, axis=0)) > 0.6) & (np.sqrt(np.mean(z**2, axis=0)) < 1.5))


def test_larger_noise_widens_the_bars():
    disk, tr = disk_record(0, 1.0)
    small = fit_decay(tr.t, measure(tr.x, 3, 1e-3), t_s=disk.t_s, k_p=disk.k_p, quantum=Q)
    large = fit_decay(tr.t, measure(tr.x, 3, 1e-2), t_s=disk.t_s, k_p=disk.k_p, quantum=Q)
    assert large.tau_C_std > 4 * small.tau_C_std
    assert abs(large.tau_C / disk.f_C - 1) < 4 * large.tau_C_std / disk.f_C


# ---------------------------------------------------------------------------------------
# The uncontrolled decay with stiffness (Fig. 2.5), the pendulum of the Ch. 2 notebook
# ---------------------------------------------------------------------------------------
J_PEND, K_T, TAU_PEND = 1.0e-3, 0.1, 2.3e-3  # assumed in the Ch. 2 notebook (not the thesis')


def pendulum_record(dt=2e-3, phi0=0.35, t_start=0.01):
    run = simulate_continuous(DryFrictionOscillator(m=J_PEND, k=K_T, f_C=TAU_PEND), phi0, 0.0)
    t = np.arange(t_start, 1.2 * run.stop_time, dt)  # a scope record starting after the release
    return t, run.dense(t)[0]


def test_free_decay_noise_free():
    t, x = pendulum_record()
    for seed in range(3):
        fit = fit_free_decay(t, measure(x, seed), m=J_PEND, quantum=Q)
        # measured over 30 seeds: |error| <= 0.018 % (k_t) and 0.10 % (tau_C)
        assert abs(fit.k_t / K_T - 1) < 5e-4
        assert abs(fit.tau_C / TAU_PEND - 1) < 2e-3
        # the thesis' linear-envelope method is the start: up to 4.0 % off (sampled peaks, 8 half cycles)
        assert abs(fit.envelope_estimate[1] / TAU_PEND - 1) < 0.05
        assert fit.residual_rms == pytest.approx(fit.noise_floor, rel=0.15)


def test_free_decay_error_bars_with_noise():
    t, x = pendulum_record()
    z = []
    for seed in range(12):
        fit = fit_free_decay(t, measure(x, seed, 1e-3), m=J_PEND, quantum=Q)
        z.append(((fit.k_t - K_T) / fit.k_t_std, (fit.tau_C - TAU_PEND) / fit.tau_C_std))
    z = np.abs(np.array(z))
    assert np.all(np.mean(z < 2.0, axis=0) >= 0.8)
    assert np.all(np.mean(z < 1.0, axis=0) >= 0.4)


# ---------------------------------------------------------------------------------------
# CSV files (real files in tmp_path)
# ---------------------------------------------------------------------------------------
def write(path, lines):
    path.write_text("\n".join(lines) + "\n", encoding="utf-8")
    return path


def test_csv_round_trip_gives_the_same_fit(tmp_path):
    disk, tr = disk_record(0, 1.0)
    y = measure(tr.x, 11)
    lines = ['"Time (s)","Angle (rad)"'] + [f"{t:.6f},{v:.9f}" for t, v in zip(tr.t, y, strict=False)]
    record = read_decay_csv(write(tmp_path / "scope.csv", lines))
    assert record.time_name == "Time (s)" and record.position_name == "Angle (rad)"
    t, x = record
    np.testing.assert_allclose(t, tr.t, atol=5e-7)
    np.testing.assert_allclose(x, y, atol=5e-10)
    from_file = fit_decay(t, x, t_s=disk.t_s, k_p=disk.k_p, quantum=Q)
    from_arrays = fit_decay(tr.t, y, t_s=disk.t_s, k_p=disk.k_p, quantum=Q)
    assert from_file.tau_C == pytest.approx(from_arrays.tau_C, rel=1e-6)
    assert abs(from_file.tau_C / TAU_C - 1) < 2e-3


def test_csv_dialects(tmp_path):
    counts = np.array([2000, 1990, 1970, 1940, 1900, 1850, 1790, 1720, 1640])
    semi = write(
        tmp_path / "a.csv",
        ["% exported by a scope", "t;counts;current"] + [f"{0.01 * i:.2f};{c};0.1" for i, c in enumerate(counts)],
    )
    rec = read_decay_csv(semi, columns=(0, "counts"), position_unit="counts", counts_per_rev=2000)
    np.testing.assert_allclose(rec.x, counts * Q)
    blanks = write(tmp_path / "b.txt", ["# Simulink To File"] + [f"{0.01 * i:.2f}   {c}" for i, c in enumerate(counts)])
    t, x = read_decay_csv(blanks)
    np.testing.assert_allclose(x, counts)
    np.testing.assert_allclose(t, 0.01 * np.arange(counts.size))
    tabs = write(tmp_path / "c.tsv", ["time\tangle"] + [f"{0.01 * i}\t{c}" for i, c in enumerate(counts)])
    assert read_decay_csv(tabs, columns=("time", 1)).x.size == counts.size


@pytest.mark.parametrize(
    "time_unit, position_unit, to_file",
    [
        ("s", "rad", lambda t, x: (f"{t:.6f}", f"{x:.9f}")),
        ("ms", "deg", lambda t, x: (f"{1e3 * t:.3f}", f"{math.degrees(x):.7f}")),
        ("ms", "counts", lambda t, x: (f"{1e3 * t:.0f}", f"{round(x / Q - 0.5):d}")),
    ],
)
def test_csv_unit_systems_give_the_same_fit(tmp_path, time_unit, position_unit, to_file):
    # a real export in each unit system: seconds/radians, milliseconds/degrees, milliseconds/counts
    disk, tr = disk_record(0, 1.0)
    rng = np.random.default_rng(11)
    y = quantise(tr.x + 1e-3 * rng.standard_normal(tr.x.size), Q)  # encoder zero at the target
    lines = [f'"Time ({time_unit})","Angle ({position_unit})"'] + [
        ",".join(to_file(t, v)) for t, v in zip(tr.t, y, strict=False)
    ]
    counts = 2000 if position_unit == "counts" else None
    t, x = read_decay_csv(
        write(tmp_path / "export.csv", lines), time_unit=time_unit, position_unit=position_unit, counts_per_rev=counts
    )
    np.testing.assert_allclose(t, tr.t, atol=5e-7)
    # counts are the encoder's integers (the mid-riser reading is count + 1/2)
    np.testing.assert_allclose(x + (Q / 2 if counts else 0.0), y, atol=2e-9)
    fit = fit_decay(
        t, x, t_s=disk.t_s, k_p=disk.k_p, quantum=Q, fit=("J", "tau_C", "offset") if counts else ("J", "tau_C")
    )
    assert abs(fit.tau_C - TAU_C) < 4 * fit.tau_C_std and abs(fit.J - disk.m) < 4 * fit.J_std


@pytest.mark.parametrize(
    "bad_line, message",
    [
        ("0.05,abc", r"line 7, column 2 \(position\): 'abc' is not a number"),
        ("0.05,nan", r"line 7, column 2 \(position\): the sample is 'nan'"),
        ("0.05", r"line 7: has 1 column\(s\), the position column 2 is missing"),
        ("xyz,1.0", r"line 7, column 1 \(time\): 'xyz' is not a number"),
        ("0.01,1.0", r"line 7, column 1 \(time\): the time 0.01 does not increase"),
    ],
)
def test_malformed_csv_names_line_and_column(tmp_path, bad_line, message):
    lines = (
        ["time,angle"]
        + [f"{0.01 * i:.2f},{1.0 - 0.01 * i}" for i in range(5)]
        + [bad_line]
        + [f"{0.01 * i:.2f},0.9" for i in range(6, 12)]
    )
    with pytest.raises(ValueError, match=message):
        read_decay_csv(write(tmp_path / "bad.csv", lines))


def test_csv_other_errors(tmp_path):
    with pytest.raises(ValueError, match="line 1: no numeric data"):
        read_decay_csv(write(tmp_path / "header_only.csv", ["time,angle"]))
    (tmp_path / "empty.csv").write_bytes(b"")
    with pytest.raises(ValueError, match="empty.csv, line 1: the file is empty"):
        read_decay_csv(tmp_path / "empty.csv")
    (tmp_path / "scope.bin").write_bytes(b"time,angle\n0,1\n\x89PNG\x00\x01")
    with pytest.raises(ValueError, match="scope.bin, line 3: a NUL byte: a binary file"):
        read_decay_csv(tmp_path / "scope.bin")
    (tmp_path / "latin.csv").write_bytes(b"time,angle\n0,1\n0.01,\xb0\n")
    with pytest.raises(ValueError, match=r"latin.csv, line 3: byte 0xb0 is not text"):
        read_decay_csv(tmp_path / "latin.csv")
    with pytest.raises(ValueError, match="line 2: 2 data line"):
        read_decay_csv(write(tmp_path / "short.csv", ["0,1", "0.01,0.9"]))
    good = write(tmp_path / "good.csv", ["time,angle"] + [f"{0.01 * i},{i}" for i in range(10)])
    with pytest.raises(ValueError, match=r"columns\[1\]: good.csv has no column named 'phi'"):
        read_decay_csv(good, columns=(0, "phi"))
    with pytest.raises(ValueError, match="columns must be a pair"):
        read_decay_csv(good, columns=(0, 1, 2))
    with pytest.raises(ValueError, match="counts_per_rev: position_unit='counts' needs"):
        read_decay_csv(good, position_unit="counts")
    with pytest.raises(ValueError, match="counts_per_rev is only used with position_unit='counts'"):
        read_decay_csv(good, counts_per_rev=2000)
    with pytest.raises(ValueError, match=r"counts_per_rev must be an integer in \[1, inf\]"):
        read_decay_csv(good, position_unit="counts", counts_per_rev=0)
    with pytest.raises(ValueError, match="time_unit must be one of"):
        read_decay_csv(good, time_unit="min")
    with pytest.raises(ValueError, match="position_unit must be one of"):
        read_decay_csv(good, position_unit="grad")
    with pytest.raises(FileNotFoundError):
        read_decay_csv(tmp_path / "missing.csv")


# ---------------------------------------------------------------------------------------
# Bad input to the fits
# ---------------------------------------------------------------------------------------
def test_fit_decay_bad_input():
    disk, tr = disk_record(0, 1.0, n=200)
    y = measure(tr.x, 0)
    ok = dict(t_s=disk.t_s, k_p=disk.k_p, quantum=Q)
    with pytest.raises(ValueError, match=r"x\[5\] is nan"):
        fit_decay(tr.t, np.where(np.arange(y.size) == 5, np.nan, y), **ok)
    with pytest.raises(ValueError, match="equal length"):
        fit_decay(tr.t[:-1], y, **ok)
    with pytest.raises(ValueError, match="spaced by t_s"):
        fit_decay(tr.t * 1.01, y, **ok)
    with pytest.raises(ValueError, match="t must increase"):
        fit_decay(tr.t[::-1], y, **ok)
    with pytest.raises(ValueError, match="k_p must be > 0"):
        fit_decay(tr.t, y, t_s=disk.t_s, k_p=-1.0)
    with pytest.raises(TypeError, match="t_s must be a real number"):
        fit_decay(tr.t, y, t_s="0.01", k_p=disk.k_p)
    with pytest.raises(ValueError, match=r"delay must be an integer in \[0, 1\]"):
        fit_decay(tr.t, y, delay=2, **ok)
    with pytest.raises(ValueError, match="quantum must be >= 0"):
        fit_decay(tr.t, y, t_s=disk.t_s, k_p=disk.k_p, quantum=-Q)
    with pytest.raises(ValueError, match="window must be one of"):
        fit_decay(tr.t, y, window="tail", **ok)
    with pytest.raises(ValueError, match="at least 8 samples"):
        fit_decay(tr.t[:5], y[:5], **ok)
    with pytest.raises(ValueError, match="confirmed reversal"):
        fit_decay(tr.t, np.full(y.size, 0.5), **ok)
    with pytest.raises(ValueError, match="m must be > 0"):
        fit_free_decay(tr.t, y, m=0.0)


def test_peak_detector_ignores_steps_below_the_threshold():
    t = np.linspace(0, 4 * math.pi, 400)
    x = quantise(np.cos(t), 0.05)
    idx = find_peaks_hysteresis(x, 0.2)
    assert len(idx) == 4  # the start, and the extremes at pi, 2 pi, 3 pi (4 pi is unconfirmed)
    np.testing.assert_allclose(t[idx][1:], [math.pi, 2 * math.pi, 3 * math.pi], atol=0.4)


def test_controlled_pendulum_with_stiffness_and_delay():
    # Eq. (2.16): the stiffness is known (from the free decay), the unit delay is modelled
    pend = fs.parameters.pendulum_model(TAU_PEND, J_PEND, K_T, delay=1)
    tr = fs.simulate(pend, 0.3, 0.0, n_samples=1800)
    fit = fit_decay(tr.t, measure(tr.x, 5), t_s=pend.t_s, k_p=pend.k_p, delay=1, k=K_T, quantum=Q)
    # measured over seeds 0-4: |error| <= 0.0017 % (J) and 0.027 % (tau_C)
    assert abs(fit.J / J_PEND - 1) < 1e-4
    assert abs(fit.tau_C / TAU_PEND - 1) < 5e-4
    assert fit.system.k == K_T and fit.system.delay == 1


def test_loop_quantisation_is_passed_to_the_core_only_when_asked():
    disk, tr = disk_record(0, 1.0, n=200)
    y = measure(tr.x, 1)
    try:
        with warnings.catch_warnings():  # the record's loop saw the exact position: a misfit flag is right
            warnings.simplefilter("ignore", UserWarning)
            fit = fit_decay(tr.t, y, t_s=disk.t_s, k_p=disk.k_p, quantum=Q, quantised_loop=True)
    except TypeError as exc:  # today's SampledOscillator has no quantum: it names it
        assert "quantum" in str(exc)
    else:  # a core that quantises the controller's reading
        assert fit.system.quantum == Q
        assert abs(fit.tau_C / disk.f_C - 1) < 0.02
    with pytest.raises(TypeError, match="quantised_loop must be True or False"):
        fit_decay(tr.t, y, t_s=disk.t_s, k_p=disk.k_p, quantum=Q, quantised_loop="yes")


def test_the_package_lists_its_public_names_one_job_per_module():
    import fricsym.identification as ident

    assert set(dir(fs.identification)) == set(ident.__all__)
    assert all(hasattr(ident, name) for name in ident.__all__)
    # each public name has its home: the reader, the signal helpers, the fits
    homes = {
        "read_decay_csv": "io",
        "DecayRecord": "io",
        "quantise": "signal",
        "find_peaks_hysteresis": "signal",
        "fit_decay": "fit",
        "fit_free_decay": "fit",
        "DecayFit": "results",
        "FreeDecayFit": "results",
    }
    for name, module in homes.items():
        assert getattr(ident, name).__module__ == f"fricsym.identification.{module}"
