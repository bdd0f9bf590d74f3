"""Tests of the second variation of a chain's interface ratio in ``n`` joints
(:mod:`ecd_opt.variation.chain_variation`, :mod:`ecd_opt.variation.chain_point`) and
``ecd-opt variation`` on a chain.

References: the two-link second variation (:mod:`ecd_opt.variation.second_variation`,
through the chain model to 1e-12) and the paper's ``P``, ``Q``; hand-typed chain energies
(``tests/chain_hand.py``, numpy) and central finite differences of ``F = E_{i+1} / E_i``
(in the state, and in time along a trajectory); the closed-form static extremals
``theta_k = +-pi/2``; the bend direction ``h`` with link ``i + 1`` at rest, where
``h^T P h = -(V_{i+1} / V_i^2) K_i(h)``; the closed-form Jacobi solution for constant
``P``, ``Q`` (:func:`ecd_opt.variation.jacobi.closed_form_jacobi`) in three dimensions.
"""

from __future__ import annotations

import itertools
import json

import numpy as np
import pytest
from chain_hand import energies, fd_gradient, fd_hessian, ratio_F, static_ratio
from references import PAPER_P, PAPER_Q
from test_chain_model import random_chain

from ecd_opt.cli.main import main
from ecd_opt.config.core import load_config
from ecd_opt.errors import InputError
from ecd_opt.model import build_arm_model, build_chain_model
from ecd_opt.params import ArmParams
from ecd_opt.status import SolveStatus
from ecd_opt.variation.chain_point import analyse_chain_static_point
from ecd_opt.variation.chain_variation import (
    build_chain_second_variation,
    chain_static_extremals,
)
from ecd_opt.variation.second_variation import build_second_variation
from ecd_opt.variation.static_point import NOT_APPLICABLE, analyse_static_point

EXACT = 1e-12             # the two-link path, closed forms
FD_TOL = 1e-6             # second derivatives by central differences (step 1e-4)
GRAD_TOL = 1e-8           # first derivatives by central differences (step 1e-6)
PRINTED = 5e-4 + 1e-12    # half a unit of the paper's third decimal
EXAMPLE = "examples/three_link.toml"
HANG3 = np.array([-np.pi / 2, 0.0, 0.0])


@pytest.fixture(scope="module")
def sv3():
    m = build_chain_model(3)
    return {i: build_chain_second_variation(m, i) for i in (1, 2)}


def test_two_links_through_the_chain_path_equal_the_two_link_second_variation():
    two = build_second_variation(build_arm_model())
    rng = np.random.default_rng(0)
    for model in (build_arm_model(), build_chain_model(2)):
        cv = build_chain_second_variation(model, 1)
        for _ in range(3):
            q, dq, ddq = rng.uniform(-np.pi, np.pi, 2), rng.normal(0, 1, 2), rng.normal(0, 2, 2)
            a, b = cv.at(q, dq, ddq), two.at(q, dq, ddq)
            for k in ("P", "Q", "R", "Q0", "S", "el_residual"):
                np.testing.assert_allclose(a[k], b[k], rtol=EXACT, atol=EXACT)
    new, old = analyse_chain_static_point(), analyse_static_point()
    np.testing.assert_allclose(new.P, old.P, atol=EXACT)
    np.testing.assert_allclose(new.Q, old.Q, atol=EXACT)
    np.testing.assert_allclose(new.P, PAPER_P, atol=PRINTED * 2)  # the paper's P12 slip
    np.testing.assert_allclose(new.Q, PAPER_Q, atol=PRINTED)
    assert new.verdict == old.verdict == "weak minimum" and new.ratio == old.ratio


@pytest.mark.parametrize("interface", [1, 2])
def test_P_Q0_R_for_three_links_equal_finite_differences(sv3, interface):
    rng = np.random.default_rng(interface)
    for _ in range(3):
        arm = random_chain(rng, 3)
        q, dq, ddq = rng.uniform(-np.pi, np.pi, 3), rng.normal(0, 1, 3), rng.normal(0, 2, 3)
        d = sv3[interface].at(q, dq, ddq, arm)

        def f(x, arm=arm):
            return ratio_F(x[:3], x[3:], arm, interface)

        H = fd_hessian(f, np.concatenate([q, dq]))
        np.testing.assert_allclose(d["P"], 0.5 * H[3:, 3:], atol=FD_TOL)
        np.testing.assert_allclose(d["Q0"], 0.5 * H[:3, :3], atol=FD_TOL)
        np.testing.assert_allclose(d["R"], 0.5 * H[:3, 3:], atol=FD_TOL)
        np.testing.assert_allclose(d["S"], d["R"] - d["R"].T, atol=EXACT)


def test_Q_and_euler_lagrange_along_a_three_link_trajectory_equal_time_differences(sv3):
    """Q = Q0 - d/dt sym(R) and EL = d/dt F_dq - F_q, d/dt by differences in time."""
    rng = np.random.default_rng(5)
    arm = random_chain(rng, 3)
    a = rng.normal(0, 0.6, (3, 3))
    w = 2 * np.pi / 3.0

    def traj(t):
        q = a[:, 0] + a[:, 1] * np.cos(w * t) + a[:, 2] * np.sin(2 * w * t)
        dq = -w * a[:, 1] * np.sin(w * t) + 2 * w * a[:, 2] * np.cos(2 * w * t)
        ddq = -w**2 * a[:, 1] * np.cos(w * t) - 4 * w**2 * a[:, 2] * np.sin(2 * w * t)
        return q, dq, ddq

    h = 1e-4
    for i, t in itertools.product((1, 2), (0.4, 1.7)):
        sv = sv3[i]
        q, dq, ddq = traj(t)
        d = sv.at(q, dq, ddq, arm)
        Rs = [sv.at(*traj(t + s)[:2], arm=arm)["R"] for s in (h, -h)]
        Rs = [0.5 * (R + R.T) for R in Rs]
        np.testing.assert_allclose(d["Q"], d["Q0"] - (Rs[0] - Rs[1]) / (2 * h), atol=FD_TOL)

        def F_dq(tt, i=i):
            qq, vv, _ = traj(tt)
            return fd_gradient(lambda x: ratio_F(qq, x, arm, i), vv, h=1e-5)

        F_q = fd_gradient(lambda x, dq=dq, i=i: ratio_F(x, dq, arm, i), q, h=1e-5)
        el = (F_dq(t + h) - F_dq(t - h)) / (2 * h) - F_q
        np.testing.assert_allclose(d["el_residual"], el, atol=FD_TOL)
        assert np.linalg.norm(d["el_residual"]) > 1e-3


@pytest.mark.parametrize("n", [3, 4])
def test_static_extremals_of_a_chain_satisfy_grad_zero(n):
    rng = np.random.default_rng(10 + n)
    arm = random_chain(rng, n)
    model = build_chain_model(n)
    for i in range(1, n):
        ex = chain_static_extremals(arm, build_chain_second_variation(model, i), starts=8)
        k = i + 1
        assert len(ex) == 2**k  # generic parameters: every theta_j = +-pi/2, no others
        thetas = set()
        for e in ex:
            grad = fd_gradient(lambda x, i=i: static_ratio(x, arm, i), e.q)
            assert np.max(np.abs(grad)) < GRAD_TOL and e.gradient_norm < 1e-10
            theta = np.cumsum(e.q)[:k]
            np.testing.assert_allclose(np.abs(np.cos(theta)), 0.0, atol=1e-9)
            thetas.add(tuple(np.sign(np.sin(theta)).astype(int)))
            _, V, _ = energies(e.q, np.zeros(n), arm)
            assert e.ratio == pytest.approx(V[i - 1] / V[i], rel=EXACT)
            np.testing.assert_allclose(e.q[k:], 0.0)
            Hs = fd_hessian(lambda x, r=e.q[k:], i=i: static_ratio(np.r_[x, r], arm, i), e.q[:k])
            np.testing.assert_allclose(e.hessian_eigenvalues, np.linalg.eigvalsh(Hs),
                                       atol=FD_TOL)
        assert len(thetas) == 2**k
        assert [e.ratio for e in ex] == sorted((e.ratio for e in ex), reverse=True)


def test_euler_lagrange_residual_at_rest_is_minus_the_static_gradient(sv3):
    rng = np.random.default_rng(6)
    arm = random_chain(rng, 3)
    for i in (1, 2):
        q = rng.uniform(-np.pi, np.pi, 3)
        grad = fd_gradient(lambda x, i=i: static_ratio(x, arm, i), q)
        np.testing.assert_allclose(sv3[i].at(q, arm=arm)["el_residual"], -grad, atol=GRAD_TOL)


def test_jacobi_on_three_links(sv3):
    arm = load_config(EXAMPLE).arm
    one = analyse_chain_static_point(HANG3, arm, interface=1, variation=sv3[1])
    assert one.verdict == "weak minimum" and one.jacobi.closed_form_agrees
    np.testing.assert_allclose(one.P[2], 0.0, atol=0.0)  # joint 3 does not enter E1, E2
    two = analyse_chain_static_point(HANG3, arm, interface=2, variation=sv3[2])
    assert two.is_extremal and two.active_joints == 3 and two.P.shape == (3, 3)
    # the bend direction (link 3 at rest to first order) has h^T P h = -(V3 / V2^2) K2(h)
    l1, l2 = arm.links[0].l, arm.links[1].l
    h = np.diff(np.array([l2, -l1, 0.0]) / (l1 + l2), prepend=0.0)
    K, V, _ = energies(HANG3, h, arm)
    assert K[2] < EXACT
    assert h @ two.P @ h == pytest.approx(-V[2] / V[1] ** 2 * K[1], rel=1e-10)
    assert two.P_eigenvalues[0] < 0 < two.P_eigenvalues[-1] and two.verdict == "neither"
    # the 3 x 3 Jacobi integration meets the closed form's conjugate point
    assert two.jacobi.closed_form_agrees and two.conjugate_point is not None
    assert two.conjugate_point == pytest.approx(
        np.pi / np.sqrt(-np.min(np.real(two.PinvQ_eigenvalues))), rel=1e-8)


def test_four_links_interface_3_has_a_singular_P_and_fails_legendre():
    arm = random_chain(np.random.default_rng(7), 4)
    hang = np.array([-np.pi / 2, 0.0, 0.0, 0.0])
    r = analyse_chain_static_point(hang, arm, interface=3)
    assert r.is_extremal and r.success and r.jacobi.P_definiteness == "indefinite"
    assert r.verdict == "neither" and "not integrated" in r.message
    # links 1, 2 moving with joint 3 still to first order, links 3, 4 at rest: P h = 0
    l1, l2 = arm.links[0].l, arm.links[1].l
    h = np.diff(np.array([l2, -l1, 0.0, 0.0]), prepend=0.0)
    np.testing.assert_allclose(r.P @ h, 0.0, atol=EXACT * np.abs(r.P).max())
    assert not r.integrated and np.all(np.isnan(r.PinvQ_eigenvalues))
    assert "not defined (P singular)" in r.summary()


def test_off_an_extremal_the_test_does_not_apply(sv3):
    arm = load_config(EXAMPLE).arm
    r = analyse_chain_static_point([-1.5, 0.0, 0.0], arm, interface=2, variation=sv3[2])
    assert not r.is_extremal and not r.success
    assert r.status is SolveStatus.NOT_APPLICABLE and r.verdict == NOT_APPLICABLE
    assert "does not apply" in r.message and "E3/E2" in r.message
    d = json.loads(json.dumps(r.to_dict()))
    assert d["verdict"] == NOT_APPLICABLE and len(d["P"]) == 3


def test_default_point_is_the_best_static_extremal_and_lists_them(sv3):
    arm = load_config(EXAMPLE).arm
    r = analyse_chain_static_point(None, arm, interface=2, variation=sv3[2])
    assert len(r.extremals) == 8 and r.ratio == max(e.ratio for e in r.extremals)
    np.testing.assert_allclose(r.q, HANG3, atol=1e-12)
    assert "static extremals of interface 2" in r.summary()


@pytest.mark.parametrize(("kwargs", "words"), [
    ({"interface": 3}, "interface"),
    ({"q": [0.0, 0.0]}, "q"),
    ({"horizon": -1.0}, "horizon"),
])
def test_bad_input_is_a_clear_error(sv3, kwargs, words):
    arm = load_config(EXAMPLE).arm
    with pytest.raises(InputError, match=words):
        analyse_chain_static_point(kwargs.pop("q", None), arm, **kwargs)
    with pytest.raises(InputError, match="variation"):
        analyse_chain_static_point(None, arm, interface=1, variation=sv3[2])
    with pytest.raises(InputError, match="arm"):
        sv3[1].at(np.zeros(3), arm=ArmParams())


def _toml(tmp_path):
    arm = load_config(EXAMPLE).arm
    rows = ", ".join("{ " + ", ".join(f"{k} = {x!r}" for k, x in link.to_dict().items()) + " }"
                     for link in arm.links)
    path = tmp_path / "three.toml"
    path.write_text(f"[arm]\nlinks = [{rows}]\n")
    return str(path)


def test_cli_variation_on_a_chain(tmp_path, capsys):
    cfg = _toml(tmp_path)
    assert main(["variation", "--config", cfg]) == 0
    text = capsys.readouterr().out
    assert "weak minimum" in text and "joints 3..3 do not enter E1, E2" in text
    assert main(["variation", "--config", cfg, "--at", "-1.5707963267948966,0,0", "--pair",
                 "2", "--json"]) == 0
    d = json.loads(capsys.readouterr().out)
    assert d["verdict"] == "neither" and np.asarray(d["P"]).shape == (3, 3)
    assert main(["variation", "--config", cfg, "--at", "-1.5", "0", "0", "--interface",
                 "2"]) == 1
    out = capsys.readouterr().out
    assert out.count("\n") == 1 and "does not apply" in out


@pytest.mark.parametrize("argv", [["--at", "-1.5", "0"], ["--interface", "3"],
                                  ["--at", "0,0,x"]])
def test_cli_variation_on_a_chain_bad_input_exits_2(tmp_path, capsys, argv):
    assert main(["variation", "--config", _toml(tmp_path), *argv]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "error" in err


def test_cli_variation_two_links_has_one_interface(capsys):
    assert main(["variation", "--interface", "2"]) == 2
    assert "--interface must be in 1..1" in capsys.readouterr().err
