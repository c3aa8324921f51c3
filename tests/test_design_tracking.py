"""fs.design(..., ramp=V, compensation=...) and the command line's --ramp/--compensation: the tracking
columns in physical units, checked against independent runs of tests/oracle.py; the defaults
leave every existing column as it was."""

from __future__ import annotations

import math
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import oracle
import pytest

import fricsym as fs
from fricsym.analysis import tracking

ROOT = Path(__file__).resolve().parent.parent
J, TAU_C, TAU_S, T_S = 431e-7, 1.48e-3, 3e-3, 0.01  # the disk (Table 2.3), with stiction 2 tau_C
K_P, K_D = [15e-3, 30e-3], 2e-4
RAMP = 2.0  # rad/s: between the two gains' critical velocities (about 1.4 and 2.1 rad/s)


@pytest.fixture(scope="module")
def tracked():
    return fs.design(J=J, tau_C=TAU_C, tau_S=TAU_S, t_s=T_S, k_p=K_P, k_d=K_D, step=0.2, ramp=RAMP)


def _system(result, i):
    return result.system.with_(k_p=float(result.k_p[i]), k_d=float(result.k_d[i]))


def test_defaults_leave_every_column_as_it_was():
    plain = fs.design(J=J, tau_C=TAU_C, t_s=T_S, k_p=K_P, k_d=K_D, step=0.2)
    explicit = fs.design(J=J, tau_C=TAU_C, t_s=T_S, k_p=K_P, k_d=K_D, step=0.2, ramp=None, compensation=0.0)
    for name in ("largest_step", "largest_step_formula", "settling_time", "final_error", "error_band", "step"):
        np.testing.assert_array_equal(getattr(plain, name), getattr(explicit, name))
    assert plain.system == explicit.system and plain.system.compensation == 0.0
    assert plain.ramp is None and np.all(np.isnan(plain.tracking_error)) and np.all(np.isnan(plain.critical_velocity))
    assert list(plain.tracking_state) == ["", ""]
    assert "tracking" not in plain.to_table() and "critical_velocity" not in plain.to_table("csv")


def test_tracking_columns_against_the_oracle(tracked):
    assert tracked.ramp == RAMP
    assert list(tracked.tracking_state) == [tracking.SMOOTH, tracking.STICK_SLIP]
    # smooth below/above V_c: the ramp is followed smoothly exactly where it is faster than V_c
    assert tracked.critical_velocity[0] < RAMP < tracked.critical_velocity[1]
    for i in range(2):
        sys_i = _system(tracked, i)
        response = tracking.ramp_response(sys_i, RAMP)
        run = oracle.simulate(sys_i, 0.0, 0.0, n_samples=response.n_samples, reference=fs.Ramp(0.0, RAMP))
        # the design's error is the lag at the end of the exact run: the oracle's, to rounding
        lag = RAMP * response.n_samples * T_S - run.x[-1]
        assert tracked.tracking_error[i] == pytest.approx(lag, rel=1e-9, abs=1e-12)
        rests = np.count_nonzero(run.v[len(run.v) // 2 :] == 0.0)  # samples at rest in the window
        assert (rests > 0) == (tracked.tracking_state[i] == tracking.STICK_SLIP)
    # the smooth gain's steady error is the sliding fixed point tau_C/k_p (k = b = 0, PD control)
    assert tracked.tracking_error[0] == pytest.approx(TAU_C / K_P[0], rel=1e-9)


def test_critical_velocity_column_in_physical_units(tracked):
    for i in range(2):
        sys_i = _system(tracked, i)
        found = tracking.critical_velocity(sys_i, rtol=1e-6)  # the design's rtol (default 1e-6), at most 1e-3
        assert tracked.critical_velocity[i] == found.value
        # the same loop in dimensionless form (m = t_s = 1): V_c scales with f0/t_s = tau_C/(k_p t_s)
        unit = fs.SampledOscillator(1.0, sys_i.psi, sys_i.p, 1.0, f_S=sys_i.psi * TAU_S / TAU_C, k_d=sys_i.d)
        scaled = tracking.critical_velocity(unit, rtol=1e-3).value * (sys_i.f0 / T_S) / (unit.f0 / unit.t_s)
        assert scaled == pytest.approx(found.value, rel=2e-3)
    header = tracked.to_table().splitlines()[0]
    assert "tracking_error [rad]" in header and "critical_velocity [rad/s]" in header and "tracking" in header


def test_compensation_in_every_answer():
    c = 0.5 * TAU_C
    result = fs.design(J=J, tau_C=TAU_C, t_s=T_S, k_p=K_P, k_d=K_D, step=0.2, ramp=5.0, compensation=c)
    assert result.system.compensation == c
    assert np.all(np.isnan(result.largest_step_formula))  # no derived formula covers compensation
    smooth = result.tracking_state == tracking.SMOOTH
    assert smooth.any()
    # the sliding fixed point with compensation: k_p e + f_hat_C = tau_C
    expected = (TAU_C - c) / np.asarray(K_P)
    np.testing.assert_allclose(result.tracking_error[smooth], expected[smooth], rtol=1e-9)
    # a compensated loop sticks without stiction: its break-away force tau_C exceeds the sliding tau_C - c
    assert np.all(result.critical_velocity > 0.0)


@pytest.mark.parametrize(
    ("kwargs", "kind", "message"),
    [
        (dict(ramp=0.0), ValueError, "ramp must be > 0"),
        (dict(ramp=-1.0), ValueError, "ramp must be > 0"),
        (dict(ramp=math.nan), ValueError, "ramp must be finite"),
        (dict(ramp="fast"), TypeError, "ramp"),
        (dict(compensation=-1e-3), ValueError, "compensation must be >= 0"),
        (dict(compensation=math.inf), ValueError, "compensation"),
    ],
)
def test_bad_tracking_arguments(kwargs, kind, message):
    with pytest.raises(kind, match=message):
        fs.design(J=J, tau_C=TAU_C, t_s=T_S, k_p=K_P, **kwargs)


def _cli(*args, out):
    return subprocess.run(
        [sys.executable, "-m", "fricsym", "design", "--J", str(J), "--tau-C", str(TAU_C), "--t-s", str(T_S)]
        + ["--kp-range", f"{K_P[0]}:{K_P[1]}:2", "--kd", str(K_D), "--step", "0.2", "--no-progress", "--out", str(out)]
        + list(args),
        cwd=ROOT,
        capture_output=True,
        text=True,
        env={**os.environ, "MPLBACKEND": "Agg"},
        timeout=600,
    )


def test_cli_ramp_and_compensation(tmp_path):
    res = _cli("--tau-S", str(TAU_S), "--ramp", str(RAMP), "--compensation", "0", out=tmp_path)
    assert res.returncode == 0, res.stderr
    header = res.stdout.splitlines()[0]
    assert "tracking_error [rad]" in header and "critical_velocity [rad/s]" in header
    csv = (tmp_path / "design.csv").read_text().splitlines()
    names = csv[0].split(",")
    rows = [dict(zip(names, line.split(","), strict=True)) for line in csv[1:]]
    assert [row["tracking"] for row in rows] == [tracking.SMOOTH, tracking.STICK_SLIP]
    direct = fs.design(J=J, tau_C=TAU_C, tau_S=TAU_S, t_s=T_S, k_p=K_P, k_d=K_D, step=0.2, ramp=RAMP)
    assert [float(row["critical_velocity [rad/s]"]) for row in rows] == pytest.approx(
        list(direct.critical_velocity), rel=1e-3
    )


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (("--ramp", "-1"), "ramp must be > 0"),
        (("--ramp=-1",), "ramp must be > 0"),
        (("--ramp", "0"), "ramp must be > 0"),
        (("--compensation", "-0.001"), "compensation must be >= 0"),
        (("--compensation", "nan"), "compensation must be finite"),
        (("--ramp", "fast"), "invalid float value"),
    ],
)
def test_cli_bad_tracking_values_reach_the_range_checks(tmp_path, args, message):
    res = _cli(*args, out=tmp_path)
    assert res.returncode == 2 and message in res.stderr
    assert not (tmp_path / "design.csv").exists()
