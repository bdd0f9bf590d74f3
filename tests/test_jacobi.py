"""Tests of the Jacobi test (``docs/conventions.md`` section 6).

References: the scalar case ``-h'' - h = 0`` (``P = 1``, ``Q = -1``),
``h = sin t``, first conjugate point ``pi``; scalar ``P = p``, ``Q = -k``:
``pi sqrt(p / k)``; the closed form of constant ``P``, ``Q`` from the
eigenvalues of ``P^-1 Q`` (a second route against the integrator).
"""

from __future__ import annotations

import numpy as np
import pytest

from ecd_opt.errors import InputError
from ecd_opt.variation.jacobi import closed_form_jacobi, jacobi_test

CP_TOL = 1e-8      # conjugate point [s], integrator (rtol 1e-10) vs closed form
DET_TOL = 1e-7     # relative det h, integrated vs closed form


def random_PQ(rng, n=2, definite=True):
    A = rng.normal(size=(n, n))
    P = A @ A.T + 0.1 * np.eye(n) if definite else (A + A.T) / 2
    B = rng.normal(size=(n, n))
    return P, (B + B.T) / 2


def test_scalar_unit_case_has_conjugate_point_pi():
    r = jacobi_test([[1.0]], [[-1.0]], 10.0)
    assert abs(r.conjugate_point - np.pi) < CP_TOL
    assert r.verdict == "not a minimum" and r.P_definiteness == "positive definite"
    assert r.closed_form_agrees
    mask = r.t > 0
    np.testing.assert_allclose(r.det_h[mask], np.sin(r.t[mask]), atol=1e-9)


def test_scalar_conjugate_point_pi_sqrt_p_over_k():
    for p, k in ((2.0, 0.5), (0.3, 7.0)):
        r = jacobi_test(p, -k, 30.0)
        assert abs(r.conjugate_point - np.pi * np.sqrt(p / k)) < CP_TOL


def test_no_conjugate_point_when_Q_positive():
    r = jacobi_test([[1.0]], [[4.0]], 40.0)  # det h = sinh(2t)/2, grows like e^80
    assert r.conjugate_point is None and r.verdict == "weak minimum"
    t = r.t[-1]
    assert abs(r.log_abs_det[-1] - np.log(np.sinh(2 * t) / 2)) < 1e-8


def test_integrated_and_closed_form_agree_on_random_constant_PQ():
    rng = np.random.default_rng(0)
    found = 0
    for n in (2, 2, 2, 3, 3, 2, 2, 3):
        P, Q = random_PQ(rng, n)
        r = jacobi_test(P, Q, 15.0)
        cf = closed_form_jacobi(P, Q)
        assert r.closed_form_agrees
        if cf.conjugate_point is not None and cf.conjugate_point <= 15.0:
            found += 1
            assert abs(r.conjugate_point - cf.conjugate_point) < CP_TOL
        else:
            assert r.conjugate_point is None
        mask = (r.t > 0) & (r.t < min(r.t[-1], 3.0))
        ref = cf.det_h(r.t[mask])
        np.testing.assert_allclose(r.det_h[mask], ref, rtol=DET_TOL, atol=1e-12)
    assert found >= 3


@pytest.mark.parametrize("n, k, T", [(2, 1.0, 5.0), (4, 1.0, 5.0), (2, 0.01, 40.0)])
def test_an_even_multiplicity_conjugate_point_is_found(n, k, T):
    # P = I, Q = -k I: h = sin(sqrt(k) t) / sqrt(k) I, det h = (...)^n keeps its sign for
    # even n; the conjugate point pi / sqrt(k) has multiplicity n
    r = jacobi_test(np.eye(n), -k * np.eye(n), T)
    assert r.conjugate_point == pytest.approx(np.pi / np.sqrt(k), abs=CP_TOL * max(1, T))
    assert r.verdict == "not a minimum" and r.closed_form_agrees


def test_an_odd_multiplicity_zero_is_located_too():
    r = jacobi_test(np.eye(3), -np.eye(3), 5.0)  # det h = sin(t)^3: flat at pi
    assert abs(r.conjugate_point - np.pi) < CP_TOL and r.closed_form_agrees


@pytest.mark.parametrize("gap", [1e-3, 1e-5])
def test_two_close_zeros_give_the_first(gap):
    # two simple zeros, pi / sqrt(1 + gap) and pi, closer than one integrator step
    Q = -np.diag([1.0, 1.0 + gap])
    r = jacobi_test(np.eye(2), Q, 5.0)
    assert abs(r.conjugate_point - np.pi / np.sqrt(1.0 + gap)) < CP_TOL
    assert r.closed_form_agrees


def test_a_near_miss_is_no_conjugate_point():
    # zeros at pi and pi / sqrt(0.2) = 7.02, both beyond T = 3.1, where det h is already
    # small (sin(3.1) = 0.04): no zero may be reported inside
    r = jacobi_test(np.eye(2), -np.diag([1.0, 0.2]), 3.1)
    assert r.conjugate_point is None and r.verdict == "weak minimum"


def test_closed_form_formula():
    P = np.diag([2.0, 1.0])
    Q = np.diag([-8.0, 3.0])  # P^-1 Q = diag(-4, 3): conjugate point pi / 2
    cf = closed_form_jacobi(P, Q, a=1.0)
    assert abs(cf.conjugate_point - (1.0 + np.pi / 2)) < 1e-14
    t = np.array([1.3, 2.0])
    ref = np.sin(2 * (t - 1)) / 2 * np.sinh(np.sqrt(3) * (t - 1)) / np.sqrt(3)
    np.testing.assert_allclose(cf.det_h(t), ref, rtol=1e-12)
    assert closed_form_jacobi(np.eye(2), np.eye(2)).conjugate_point is None


def test_callable_coefficients_and_shifted_interval():
    r = jacobi_test(lambda t: [[1.0]], lambda t: [[-1.0]], (2.0, 8.0))
    assert abs(r.conjugate_point - (2.0 + np.pi)) < CP_TOL
    assert r.closed_form is None  # time-varying input: no closed form claimed


def test_time_varying_P_Q():
    """P = e^t, Q = 0: h' = e^-t, h = 1 - e^-t, never zero again; Q = -e^t too:
    (e^t h')' + e^t h = 0 -> h'' + h' + h = 0, h = e^{-t/2} sin(s t)/s, s = sqrt(3)/2."""
    r = jacobi_test(lambda t: [[np.exp(t)]], [[0.0]], 10.0)
    assert r.conjugate_point is None
    r2 = jacobi_test(lambda t: [[np.exp(t)]], lambda t: [[-np.exp(t)]], 10.0)
    assert abs(r2.conjugate_point - np.pi / (np.sqrt(3) / 2)) < CP_TOL


def test_symmetric_constant_R_changes_nothing():
    rng = np.random.default_rng(3)
    P, Q = random_PQ(rng)
    Q = Q - 3 * np.eye(2)  # ensure a conjugate point
    Rs = np.array([[0.4, -0.2], [-0.2, 0.1]])
    r0 = jacobi_test(P, Q, 20.0)
    r1 = jacobi_test(P, Q, 20.0, R=Rs)
    assert r0.conjugate_point is not None
    assert abs(r0.conjugate_point - r1.conjugate_point) < CP_TOL


def test_verdicts_by_definiteness_of_P():
    assert jacobi_test(-1.0, 1.0, 10.0).verdict == "not a maximum"
    assert jacobi_test(-1.0, -1.0, 10.0).verdict == "weak maximum"
    assert jacobi_test(np.diag([1.0, -1.0]), np.eye(2), 1.0).verdict == "neither"
    r = jacobi_test(1.0, -1.0, 2.0)
    assert r.conjugate_point is None and r.verdict == "weak minimum"


def test_long_horizon_renormalisation_keeps_the_zero():
    P, Q = np.diag([1.0, 1.0]), np.diag([25.0, -1.0])  # e^{5t} growth and a sin t zero
    r = jacobi_test(P, Q, 60.0)
    assert abs(r.conjugate_point - np.pi) < CP_TOL
    r2 = jacobi_test(P, np.diag([25.0, 0.01]), 200.0)
    assert r2.conjugate_point is None and np.all(np.isfinite(r2.log_abs_det[1:]))


@pytest.mark.parametrize("args, words", [
    ((1.0, 1.0, 0.0), "horizon"),
    ((1.0, 1.0, -1.0), "horizon"),
    ((1.0, 1.0, (2.0, 1.0)), "b > a"),
    ((np.ones((2, 3)), np.ones((2, 3)), 1.0), "square"),
    ((np.eye(2), np.eye(3), 1.0), "2 x 2"),
])
def test_bad_input(args, words):
    with pytest.raises(InputError, match=words):
        jacobi_test(*args)


def test_closed_form_bad_input():
    with pytest.raises(InputError, match="invertible"):
        closed_form_jacobi(np.zeros((2, 2)), np.eye(2))
    with pytest.raises(InputError, match="same shape"):
        closed_form_jacobi(np.eye(2), np.eye(3))


def test_samples_end_at_the_conjugate_point_and_plot():
    import matplotlib

    matplotlib.use("Agg")
    r = jacobi_test(1.0, -1.0, 10.0)
    assert r.t[-1] == r.conjugate_point and r.det_h[-1] == 0.0 and r.det_h[0] == 0.0
    assert np.all(np.diff(r.t) > 0)
    ax = r.plot()
    y = ax.lines[0].get_ydata()
    np.testing.assert_allclose(y, np.sign(np.sin(r.t)) * np.log10(1 + np.abs(np.sin(r.t))),
                               atol=1e-9)
    big = jacobi_test(1.0, 100.0, 100.0).plot()  # det h ~ e^1000 / 20 overflows
    assert np.all(np.isfinite(big.lines[0].get_ydata()))
