"""Tests of the second variation (``docs/conventions.md`` section 6) and ``ecd-opt variation``.

References: the paper's printed ``P``, ``Q`` at ``q = (-pi/2, 0)`` and the
exact ``P12 = 1.2625 / (2 * 16.0884)`` of ``docs/conventions.md`` 6; hand-typed energies
(the ``docs/conventions.md`` 2 formulas, in numpy, independent of the CasADi graph) and
central finite differences of ``F = E2 / E1``; the closed-form static points
``q1 = +-pi/2``, ``q1 + q2 = +-pi/2`` of ``grad (V2/V1) = 0``.
"""

from __future__ import annotations

import json

import numpy as np
import pytest
from references import GAMMA_21, P12_EXACT, PAPER_P, PAPER_Q, STATIC_RATIOS

from ecd_opt import ArmParams, build_arm_model
from ecd_opt.cli.main import main
from ecd_opt.errors import InputError
from ecd_opt.variation.second_variation import build_second_variation, static_extremals
from ecd_opt.variation.static_point import analyse_static_point

PRINTED = 5e-4 + 1e-12    # half a unit of the paper's third decimal
EXACT_TOL = 1e-12         # CasADi vs hand-typed closed forms
FD_TOL = 1e-6             # second derivatives by central differences (step 1e-4)
TIME_FD_TOL = 1e-6        # d/dt by central differences in time (step 1e-4)
ROOT_TOL = 1e-9           # static extremal location [rad]
HANG = np.array([-np.pi / 2, 0.0])


@pytest.fixture(scope="module")
def sv():
    return build_second_variation(build_arm_model())


def hand_energies(q, dq, arm):
    """docs/conventions.md section 2, typed by hand (numpy)."""
    m1, m2, I1, I2, l1 = arm.m1, arm.m2, arm.I1, arm.I2, arm.l1
    lc1, lc2, H, g = arm.lc1, arm.lc2, arm.H, arm.g
    c2 = np.cos(q[1])
    d12 = m2 * (lc2**2 + l1 * lc2 * c2) + I2
    D2 = np.array([[m2 * (l1**2 + 2 * l1 * lc2 * c2 + lc2**2) + I2, d12],
                   [d12, m2 * lc2**2 + I2]])
    K1 = 0.5 * (m1 * lc1**2 + I1) * dq[0] ** 2
    K2 = 0.5 * dq @ D2 @ dq
    V1 = m1 * g * (H + lc1 * np.sin(q[0]))
    V2 = m2 * g * (H + l1 * np.sin(q[0]) + lc2 * np.sin(q[0] + q[1]))
    return K1 + V1, K2 + V2, D2, V1, V2


def F_hand(q, dq, arm):
    E1, E2, *_ = hand_energies(np.asarray(q), np.asarray(dq), arm)
    return E2 / E1


def fd_hessian(f, x, h=1e-4):
    n = x.size
    H = np.zeros((n, n))
    for i in range(n):
        for j in range(n):
            ei, ej = np.eye(n)[i] * h, np.eye(n)[j] * h
            H[i, j] = (f(x + ei + ej) - f(x + ei - ej) - f(x - ei + ej)
                       + f(x - ei - ej)) / (4 * h * h)
    return H


def random_arm(rng):
    l1, l2 = rng.uniform(0.5, 1.5, 2)
    return ArmParams(m1=rng.uniform(0.5, 2), m2=rng.uniform(0.5, 2), I1=rng.uniform(0.2, 2),
                     I2=rng.uniform(0.2, 2), l1=l1, l2=l2, lc1=rng.uniform(0.1, 0.9) * l1,
                     lc2=rng.uniform(0.1, 0.9) * l2, g=9.81)


def test_P_Q_at_the_hanging_point_match_the_paper(sv):
    d = sv.at(HANG)
    P, Q = d["P"], d["Q"]
    assert abs(P[0, 0] - PAPER_P[0][0]) <= PRINTED
    assert abs(P[1, 1] - PAPER_P[1][1]) <= PRINTED
    assert abs(P[0, 1] - 1.2625 / (2 * 16.0884)) < EXACT_TOL
    assert abs(P[0, 1] - P12_EXACT) < 5e-5           # docs/conventions.md 6: exact value 0.0392
    assert abs(P[0, 1] - PAPER_P[0][1]) < 1e-3    # the paper's 0.040 is a rounding slip
    np.testing.assert_allclose(P, P.T, atol=EXACT_TOL)
    for i in range(2):
        for j in range(2):
            assert abs(Q[i, j] - PAPER_Q[i][j]) <= PRINTED
    np.testing.assert_allclose(Q, d["Q0"], atol=EXACT_TOL)  # static: Q = 1/2 F_qq
    np.testing.assert_allclose(d["R"], 0.0, atol=EXACT_TOL)
    np.testing.assert_allclose(d["el_residual"], 0.0, atol=1e-13)


def test_static_P_matches_the_closed_form(sv):
    """At dq = 0: P = 1/2 (D2 / V1 - V2 / V1^2 diag(m1 lc1^2 + I1, 0))."""
    rng = np.random.default_rng(0)
    for _ in range(5):
        arm = random_arm(rng)
        q = rng.uniform(-np.pi, np.pi, 2)
        _, _, D2, V1, V2 = hand_energies(q, np.zeros(2), arm)
        P_ref = 0.5 * (D2 / V1 - V2 / V1**2 * np.diag([arm.m1 * arm.lc1**2 + arm.I1, 0.0]))
        np.testing.assert_allclose(sv.at(q, arm=arm)["P"], P_ref, atol=EXACT_TOL)


def test_P_Q0_R_equal_finite_differences_at_random_states(sv):
    rng = np.random.default_rng(1)
    for _ in range(4):
        arm = random_arm(rng)
        q, dq, ddq = rng.uniform(-np.pi, np.pi, 2), rng.normal(0, 1.5, 2), rng.normal(0, 2, 2)
        d = sv.at(q, dq, ddq, arm)

        def f(x, arm=arm):
            return F_hand(x[:2], x[2:], arm)

        Hf = fd_hessian(f, np.concatenate([q, dq]))
        np.testing.assert_allclose(d["P"], 0.5 * Hf[2:, 2:], atol=FD_TOL)
        np.testing.assert_allclose(d["Q0"], 0.5 * Hf[:2, :2], atol=FD_TOL)
        np.testing.assert_allclose(d["R"], 0.5 * Hf[:2, 2:], atol=FD_TOL)
        np.testing.assert_allclose(d["S"], d["R"] - d["R"].T, atol=EXACT_TOL)


def test_Q_and_euler_lagrange_along_a_trajectory_equal_time_differences(sv):
    """Q = Q0 - d/dt sym(R) and EL = d/dt F_dq - F_q, d/dt by differences in time."""
    rng = np.random.default_rng(2)
    arm = random_arm(rng)
    a = rng.normal(0, 0.6, (2, 3))
    w = 2 * np.pi / 3.0

    def traj(t):
        q = a[:, 0] + a[:, 1] * np.cos(w * t) + a[:, 2] * np.sin(2 * w * t)
        dq = -w * a[:, 1] * np.sin(w * t) + 2 * w * a[:, 2] * np.cos(2 * w * t)
        ddq = -w**2 * a[:, 1] * np.cos(w * t) - 4 * w**2 * a[:, 2] * np.sin(2 * w * t)
        return q, dq, ddq

    def grad(f, x, h=1e-5):
        return np.array([(f(x + h * e) - f(x - h * e)) / (2 * h) for e in np.eye(x.size)])

    h = 1e-4
    for t in (0.3, 1.1, 2.4):
        q, dq, ddq = traj(t)
        d = sv.at(q, dq, ddq, arm)
        Rs = [sv.at(*traj(t + s)[:2], arm=arm)["R"] for s in (h, -h)]
        Rs = [0.5 * (R + R.T) for R in Rs]
        np.testing.assert_allclose(d["Q"], d["Q0"] - (Rs[0] - Rs[1]) / (2 * h), atol=TIME_FD_TOL)

        def F_dq(tt):
            qq, vv, _ = traj(tt)
            return grad(lambda x: F_hand(qq, x, arm), vv)

        F_q = grad(lambda x, dq=dq: F_hand(x, dq, arm), q)
        el_ref = (F_dq(t + h) - F_dq(t - h)) / (2 * h) - F_q
        np.testing.assert_allclose(d["el_residual"], el_ref, atol=TIME_FD_TOL)
        assert np.linalg.norm(d["el_residual"]) > 1e-3  # a moving trajectory is no extremal


def test_along_matches_pointwise(sv):
    rng = np.random.default_rng(5)
    Qs, dQs, ddQs = rng.normal(size=(2, 6)), rng.normal(size=(2, 6)), rng.normal(size=(2, 6))
    many = sv.along(Qs, dQs, ddQs)
    for k in range(6):
        one = sv.at(Qs[:, k], dQs[:, k], ddQs[:, k])
        for name in ("P", "Q", "R", "Q0", "S"):
            np.testing.assert_allclose(many[name][k], one[name], atol=EXACT_TOL)
        np.testing.assert_allclose(many["el_residual"][k], one["el_residual"], atol=EXACT_TOL)


def test_static_extremals_of_the_paper_arm(sv):
    ext = static_extremals(variation=sv)
    arm = ArmParams()
    assert len(ext) == 4
    expected = {(-1, 0): "minimum", (-1, 1): "saddle", (1, 1): "saddle", (1, 0): "maximum"}
    for e in ext:
        s1 = int(np.sign(e.q[0]))
        assert abs(abs(e.q[0]) - np.pi / 2) < ROOT_TOL
        up = int(abs(abs(e.q[1]) - np.pi) < ROOT_TOL)
        assert up or abs(e.q[1]) < ROOT_TOL
        assert e.kind == expected[(s1, up)]
        _, _, _, V1, V2 = hand_energies(e.q, np.zeros(2), arm)
        assert abs(e.ratio - V1 / V2) < EXACT_TOL
        np.testing.assert_allclose(sv.at(e.q)["el_residual"], 0.0, atol=1e-9)
    assert abs(ext[0].ratio - GAMMA_21) < EXACT_TOL
    assert tuple(round(e.ratio, 6) for e in ext) == STATIC_RATIOS


def test_static_extremals_at_random_parameters(sv):
    rng = np.random.default_rng(4)
    for _ in range(3):
        arm = random_arm(rng)
        ext = static_extremals(arm, variation=sv, grid=8)
        assert len(ext) == 4
        for e in ext:
            assert abs(np.cos(e.q[0])) < ROOT_TOL and abs(np.cos(e.q[0] + e.q[1])) < ROOT_TOL
            assert e.gradient_norm < 1e-10


def test_analysis_at_the_hanging_point_has_no_conjugate_point(sv):
    res = analyse_static_point(HANG, horizon=50.0, variation=sv)
    assert res.conjugate_point is None and res.verdict == "weak minimum"
    assert res.jacobi.P_definiteness == "positive definite"
    assert np.all(np.real(res.PinvQ_eigenvalues) > 0)
    assert res.jacobi.closed_form_agrees
    assert abs(res.ratio - GAMMA_21) < EXACT_TOL


def test_analysis_default_point_lists_extremals(sv):
    res = analyse_static_point(variation=sv)
    np.testing.assert_allclose(res.q, HANG, atol=ROOT_TOL)
    assert len(res.extremals) == 4
    d = json.loads(json.dumps(res.to_dict()))
    assert d["conjugate_point"] is None and d["verdict"] == "weak minimum"


def test_analysis_bad_input(sv):
    with pytest.raises(InputError, match="horizon"):
        analyse_static_point(HANG, horizon=0.0, variation=sv)
    with pytest.raises(InputError, match="q"):
        analyse_static_point([1.0, 2.0, 3.0], variation=sv)


def test_cli_variation_json_default(capsys):
    assert main(["variation", "--json"]) == 0
    d = json.loads(capsys.readouterr().out)
    assert d["conjugate_point"] is None and d["verdict"] == "weak minimum"
    assert len(d["extremals"]) == 4
    assert abs(d["P"][0][1] - P12_EXACT) < 5e-5
    assert max(abs(x) for x in d["el_residual"]) < 1e-12


def test_cli_variation_at_top_point_text_and_plot(capsys, tmp_path):
    out = tmp_path / "deth.png"
    assert main(["variation", "--at", f"{np.pi / 2},0", "--horizon", "5",
                 "--plot", str(out)]) == 0
    text = capsys.readouterr().out
    assert "conjugate point 2.0796" in text and "verdict: neither" in text
    assert out.stat().st_size > 0


@pytest.mark.parametrize("argv", [
    ["variation", "--horizon", "0"],
    ["variation", "--horizon", "-2"],
    ["variation", "--at", "1.0"],
    ["variation", "--at", "a,b"],
    ["variation", "--at", "nan,0"],
])
def test_cli_variation_bad_input_exits_2(capsys, argv):
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "error" in err


def test_jacobi_along_a_constant_trajectory_equals_the_static_test(sv):
    """The time-varying route (P, Q0, R sampled along a trajectory) on a trajectory
    resting at a static point reproduces the constant-coefficient answer."""
    from ecd_opt.fourier import FourierTrajectory
    from ecd_opt.variation.jacobi import jacobi_test

    top = np.array([np.pi / 2, 0.0])
    traj = FourierTrajectory(a=np.array([[top[0], 0, 0], [top[1], 0, 0]]),
                             b=np.zeros((2, 2)), T=2.0)
    P, Q0, R = sv.jacobi_coefficients(traj)
    r = jacobi_test(P, Q0, 4.0, R=R)
    ref = analyse_static_point(top, horizon=4.0, variation=sv)
    assert ref.conjugate_point is not None
    assert abs(r.conjugate_point - ref.conjugate_point) < 1e-8
    assert r.P_definiteness == "indefinite"


def test_package_paper_values_are_the_references():
    from ecd_opt.variation import static_point

    assert np.array_equal(static_point.PAPER_P, PAPER_P)
    assert np.array_equal(static_point.PAPER_Q, PAPER_Q)


@pytest.mark.parametrize("as_json", [False, True])
def test_variation_off_an_extremal_does_not_apply(capsys, as_json):
    """(0.3, 0.5) has an Euler-Lagrange residual of 0.41: no verdict, exit 1, one line."""
    argv = ["variation", "--at", "0.3", "0.5"] + (["--json"] if as_json else [])
    assert main(argv) == 1
    out = capsys.readouterr().out
    if as_json:
        d = json.loads(out)
        assert d["is_extremal"] is False and d["status"] == "not_applicable"
        assert d["verdict"] == "not applicable (not an extremal)" and d["success"] is False
    else:
        assert out.strip().count("\n") == 0
        assert "does not apply" in out and "not a static extremal" in out
        assert "verdict: neither" not in out


def test_extremal_tolerance_separates_rounded_points_from_others():
    from ecd_opt.variation.static_point import EL_ATOL

    near = analyse_static_point((-1.5708, 0.0))  # rounded to 4 decimals: 3.7e-6 rad off
    far = analyse_static_point((-1.5708 + 1e-3, 0.0))
    assert near.is_extremal and near.verdict == "weak minimum" and near.success
    assert not far.is_extremal and not far.success
    assert np.max(np.abs(far.el_residual)) > EL_ATOL >= np.max(np.abs(near.el_residual))
