"""Measured samples (issue 22): the periodic fit, its evaluation, the torque mismatch, the CSV.

References: a known 4-harmonic task motion (``Evaluator.trajectory``) sampled
exactly must come back to round-off (the least-squares fit of an exact
Fourier series is the series; Gauss-Newton on the period converges to the
true one); with 1 mrad of Gaussian noise the averages must come within the
tolerances that ``docs/measured_data.md`` states (seed fixed; the worst of
12 seeds was a third of each).
"""

from __future__ import annotations

import json

import numpy as np
import pytest

from ecd_opt import evaluate_samples, fit_samples
from ecd_opt.cli.main import main
from ecd_opt.errors import InputError
from ecd_opt.samples import parse_samples, read_samples

#: clean samples: coefficients and period recovered to this (absolute [rad], relative)
EXACT = 1e-10
#: noisy samples (1 mrad, 600 samples over 2.5 cycles): tolerances of docs/measured_data.md
NOISY_ENERGY = 2e-4   # E1_avg, E2_avg: of the energy scale E1_avg + E2_avg
NOISY_POWER = 2e-3    # phi12_avg: of the power scale (E1_avg + E2_avg) / T
NOISY_REL = 5e-3      # E_in, eta, W_out: relative
NOISY_T = 5e-4        # the period: relative

Z = np.array([0.05, -0.03, 0.02, 0.0, 0.01, 0.0, 0.0, 0.02, 0.0, 0.0])
T_TRUE = 1.8


@pytest.fixture(scope="module")
def motion(evaluator):
    traj = evaluator.trajectory(Z, T_TRUE)
    return traj, evaluator.evaluate(traj)


def samples_of(traj, cycles=2.5, K=600, start=0.0, noise=0.0, seed=0):
    t = start + np.arange(K) * (cycles * traj.T / K)
    q = traj.evaluate(t - start)[0]
    if noise:
        q = q + noise * np.random.default_rng(seed).standard_normal(q.shape)
    return t, q


def test_clean_samples_recover_the_motion_exactly(motion):
    traj, _ = motion
    t, q = samples_of(traj, start=3.25)  # the fit's time starts at the first sample
    fit = fit_samples(t, q)
    assert fit.period_estimated and fit.criterion == "bic" and fit.harmonics == 4
    assert abs(fit.T - T_TRUE) <= EXACT * T_TRUE
    assert np.max(np.abs(fit.trajectory.c - traj.c)) <= EXACT
    assert np.max(fit.residual_rms) < 1e-12 and fit.cycles == pytest.approx(2.5)
    assert fit.at_rest_A and fit.at_rest_B  # the task's A and B, reached at rest
    assert np.max(np.abs(fit.qA - traj.evaluate([0.0])[0][:, 0])) < 1e-12
    # the velocities and accelerations of the fit are the motion's
    tt = np.linspace(3.25, 5.0, 7)
    for got, ref in zip(fit.evaluate(tt), traj.evaluate(tt - 3.25)):
        assert np.max(np.abs(got - ref)) < 1e-9


def test_given_period_uneven_times_and_one_exact_cycle(motion):
    traj, _ = motion
    rng = np.random.default_rng(3)
    t = np.sort(rng.uniform(0.0, 2.0 * T_TRUE, 500))
    q = traj.evaluate(t)[0]
    fit = fit_samples(t, q, T=T_TRUE, t0=0.0)
    assert not fit.period_estimated and fit.T == T_TRUE
    assert np.max(np.abs(fit.trajectory.c - traj.c)) <= EXACT
    t1, q1 = samples_of(traj, cycles=1.0, K=400)  # one cycle exactly: the record closes up
    one = fit_samples(t1, q1)
    assert abs(one.T - T_TRUE) <= EXACT * T_TRUE and one.harmonics == 4


def test_fit_of_n_joints():
    """The fit knows no arm: three joints, 3 harmonics, period estimated."""
    t = np.linspace(0.0, 7.0, 700, endpoint=False)
    w = 2 * np.pi / 2.0
    q = np.stack([0.3 * np.cos(w * t), 0.1 + 0.2 * np.sin(2 * w * t),
                  -0.4 + 0.05 * np.cos(3 * w * t) + 0.1 * np.sin(w * t)])
    fit = fit_samples(t, q.T)  # columns are accepted too
    assert fit.joints == 3 and fit.harmonics == 3 and abs(fit.T - 2.0) < 1e-10
    assert fit.c.size == 3 * 7 and np.max(fit.residual_max) < 1e-12
    traj = fit.trajectory  # a motion of three joints (a chain's)
    assert traj.joints == 3 and np.array_equal(traj.a, fit.a) and np.array_equal(traj.b, fit.b)
    with pytest.raises(InputError, match="the arm has 2 joints, the samples 3"):
        evaluate_samples(fit)  # the default arm has two


def test_noisy_samples_give_the_averages_within_the_stated_tolerance(motion):
    traj, exact = motion
    t, q = samples_of(traj, noise=1e-3, seed=0)
    res = evaluate_samples(fit_samples(t, q))
    fit, e = res.fit, res.evaluation
    assert abs(fit.T - T_TRUE) <= NOISY_T * T_TRUE and fit.harmonics == 4
    assert np.all(np.abs(fit.residual_rms - 1e-3) < 1e-4)  # the residual is the noise
    scale = exact.E1_avg + exact.E2_avg
    assert abs(e.E1_avg - exact.E1_avg) <= NOISY_ENERGY * scale
    assert abs(e.E2_avg - exact.E2_avg) <= NOISY_ENERGY * scale
    assert abs(e.phi12_avg - exact.phi12_avg) <= NOISY_POWER * scale / exact.T
    for key in ("E_in", "eta", "W_out"):
        assert getattr(e, key) == pytest.approx(getattr(exact, key), rel=NOISY_REL), key


def test_clean_evaluation_and_torque_mismatch(motion, evaluator):
    traj, exact = motion
    t, q = samples_of(traj)
    fit = fit_samples(t, q)
    tau = evaluator.motor_series(traj, t)["motor_torque"]
    res = evaluate_samples(fit, tau=tau)
    e = res.evaluation
    for key in ("E1_avg", "E2_avg", "E_in", "eta", "W_out"):
        assert getattr(e, key) == pytest.approx(getattr(exact, key), rel=1e-9), key
    assert e.boundary_residual < 1e-9 and e.config.task.A == pytest.approx((1.0, -0.8))
    assert np.max(res.torque.rms) < 1e-7
    biased = evaluate_samples(fit, tau=tau + np.array([[0.5], [0.0]]))
    assert biased.torque.mean[0] == pytest.approx(0.5, abs=1e-7)
    assert biased.torque.rms[0] == pytest.approx(0.5, abs=1e-7)
    assert biased.torque.peak[1] < 1e-7
    assert "joint 1: RMS 0.5 N m" in biased.summary()
    d = json.loads(json.dumps(biased.to_dict()))
    assert d["torque"]["mean"][0] == pytest.approx(0.5, abs=1e-7) and "tau" not in d


def test_a_posture_in_motion_is_reported_moving(motion):
    traj, _ = motion
    t, q = samples_of(traj, start=0.0)
    fit = fit_samples(t, q, t0=0.3 * T_TRUE, T=T_TRUE)
    assert not fit.at_rest_A and "moving" in fit.summary()
    assert np.all(fit.rest_tol > 0)


def test_fit_input_errors():
    t = np.linspace(0, 1, 50)
    with pytest.raises(InputError, match="less than one cycle"):
        fit_samples(t, np.sin(2 * np.pi * t)[None], T=2.0)
    with pytest.raises(InputError, match="increase strictly"):
        fit_samples(t[::-1], np.sin(t)[None])
    with pytest.raises(InputError, match="finite"):
        fit_samples(t, np.where(t > 0.5, np.nan, t)[None])
    with pytest.raises(InputError, match="shape"):
        fit_samples(t, np.zeros((2, 7)))
    with pytest.raises(InputError, match="harmonics"):
        fit_samples(t, np.sin(2 * np.pi * t)[None], T=1.0, harmonics=30)


def test_read_samples_columns_any_order_with_comments(tmp_path):
    text = "# log of one arm\ntau2,t,q2,q1,tau1\n\n" + "\n".join(
        f"{2 * k},{k / 10},{k},{-k},{3 * k}" for k in range(6)) + "\n"
    s = parse_samples(text, source="log.csv", joints=2)
    assert s.q.shape == (2, 6) and s.t[1] == 0.1
    assert np.array_equal(s.q[0], -np.arange(6.0)) and np.array_equal(s.tau[1], 2 * np.arange(6.0))
    p = tmp_path / "log.csv"
    p.write_text(text)
    assert np.array_equal(read_samples(p).q, s.q)
    with pytest.raises(InputError, match="missing column q3"):
        parse_samples("t,q1,q2\n0,0,0\n", joints=3)


def _csv(tmp_path, name, header, rows):
    p = tmp_path / name
    p.write_text(header + "\n" + "\n".join(",".join(f"{x:.17g}" for x in r) for r in rows)
                 + "\n")
    return str(p)


def _rows(traj, cycles=2.5, K=300):
    t, q = samples_of(traj, cycles=cycles, K=K)
    return np.column_stack([t, q.T])


@pytest.mark.parametrize("case, needle", [
    ("missing", "missing column q2"),
    ("monotone", "t must increase strictly"),
    ("nan", "column q1: nan"),
    ("short", "less than one cycle"),
])
def test_bad_csv_exits_2_naming_it(tmp_path, capsys, motion, case, needle):
    traj, _ = motion
    rows = _rows(traj)
    header, extra = "t,q1,q2", []
    if case == "missing":
        header, rows = "t,q1", rows[:, :2]
    elif case == "monotone":
        rows[10, 0] = rows[9, 0]
    elif case == "nan":
        rows[20, 1] = np.nan
    elif case == "short":
        rows, extra = rows[:100], ["--period", str(T_TRUE)]  # 0.83 cycles
    path = _csv(tmp_path, "s.csv", header, rows)
    out = tmp_path / "out"
    assert main(["evaluate", "--samples", path, "--out", str(out), *extra]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and needle in err and "Traceback" not in err, err
    assert not out.exists()  # nothing written


def test_cli_samples_json_and_files(tmp_path, capsys, motion, evaluator):
    traj, exact = motion
    t, q = samples_of(traj, K=300)
    tau = evaluator.motor_series(traj, t)["motor_torque"]
    path = _csv(tmp_path, "log.csv", "t,q1,q2,tau1,tau2", np.column_stack([t, q.T, tau.T]))
    out = tmp_path / "ev"
    assert main(["evaluate", "--samples", path, "--out", str(out), "--no-plots",
                 "--json"]) == 0
    doc = json.loads(capsys.readouterr().out)
    assert doc == json.loads((out / "evaluation.json").read_text())
    assert doc["eta"] == pytest.approx(exact.eta, rel=1e-9)
    assert doc["fit"]["harmonics"] == 4 and doc["fit"]["at_rest_A"] is True
    assert doc["torque"]["rms"][0] < 1e-6 and doc["config"]["fourier"]["harmonics"] == 4
    with np.load(out / "trajectory.npz") as z:
        assert {"t", "q", "tau", "phi12", "samples_t", "samples_q", "samples_q_fit",
                "samples_tau", "samples_tau_model"} <= set(z.files)
        assert np.max(np.abs(z["samples_q_fit"] - q)) < 1e-10
    assert main(["evaluate", "--samples", path, "--harmonics", "3", "--period", "1.8"]) == 0
    text = capsys.readouterr().out
    assert "harmonics         3 (given)" in text and "1.8 s (given)" in text


def test_a_long_log_with_a_weak_fundamental():
    """60 cycles (the search reaches periods of 18 samples), the second harmonic ten times
    the first: the period is the fundamental's, not half of it."""
    t = np.arange(24_000) * 0.005
    w = 2 * np.pi / 2.0
    q = np.stack([0.04 * np.cos(w * t) + 0.4 * np.cos(2 * w * t + 0.3),
                  1.0 + 0.3 * np.sin(2 * w * t) + 0.03 * np.cos(5 * w * t)])
    q = q + 1e-3 * np.random.default_rng(2).standard_normal(q.shape)
    fit = fit_samples(t, q)
    assert abs(fit.T - 2.0) < 1e-5 and fit.harmonics == 5 and fit.cycles == pytest.approx(60)
    assert np.all(np.abs(fit.residual_rms - 1e-3) < 5e-5)
