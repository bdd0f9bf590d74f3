"""Fourier trajectories and the exact elimination of the boundary constraints."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from ecd_opt import FourierTrajectory, InputError
from ecd_opt.fourier import BoundaryMap, FourierBasis

BC_TOL = 1e-12


def check_bcs(bmap: BoundaryMap, z, T, qA, qB):
    traj = FourierTrajectory.from_free(bmap, z, T, qA, qB)
    q, dq, _ = traj.evaluate([0.0, bmap.tb_fraction * T, T])
    scale = 1 + np.abs(z).max()
    assert np.max(np.abs(q[:, 0] - qA)) < BC_TOL * scale
    assert np.max(np.abs(q[:, 1] - qB)) < BC_TOL * scale
    assert np.max(np.abs(q[:, 2] - qA)) < BC_TOL * scale
    assert np.max(np.abs(dq)) < BC_TOL * scale * (2 * np.pi / T) * bmap.basis.harmonics**2


@pytest.mark.parametrize("m", [2, 3, 4, 6])
@pytest.mark.parametrize("frac", [0.5, 0.3, 0.25, 0.75, 0.9])
def test_boundary_conditions_hold_for_random_z(m, frac):
    bmap = BoundaryMap(FourierBasis(m), frac)
    assert bmap.n_free == 2 * (2 * m + 1) - 8
    rng = np.random.default_rng(m * 100 + int(frac * 100))
    for _ in range(20):
        z = rng.uniform(-1, 1, bmap.n_free)
        qA, qB = rng.uniform(-3, 3, 2), rng.uniform(-3, 3, 2)
        check_bcs(bmap, z, rng.uniform(0.3, 8), qA, qB)
        np.testing.assert_allclose(bmap.residual(bmap.coefficients(z, qA, qB), qA, qB), 0,
                                   atol=BC_TOL * 10)


@settings(max_examples=50, deadline=None)
@given(z=st.lists(st.floats(-2, 2), min_size=10, max_size=10),
       T=st.floats(0.1, 20), qa=st.floats(-3, 3), qb=st.floats(-3, 3))
def test_boundary_conditions_property(z, T, qa, qb):
    check_bcs(BoundaryMap(), np.array(z), T, np.array([qa, -qb]), np.array([qb, qa]))


def test_closed_form_at_half_period():
    """docs/conventions.md 5: with t_b = T/2 the map is the closed form, independent of T."""
    bmap = BoundaryMap()
    assert bmap.n_features == 11
    assert bmap.free_names() == ["a12", "a13", "a14", "b13", "b14",
                                 "a22", "a23", "a24", "b23", "b24"]
    rng = np.random.default_rng(1)
    z = rng.normal(size=10)
    qA, qB = rng.normal(size=2), rng.normal(size=2)
    c = bmap.coefficients(z, qA, qB).reshape(2, 9)
    for i in range(2):
        a2, a3, a4, b3, b4 = z[5 * i: 5 * i + 5]
        a = c[i, :5]
        b = c[i, 5:]
        assert a[0] == pytest.approx((qA[i] + qB[i]) / 2 - a2 - a4, abs=1e-14)
        assert a[1] == pytest.approx((qA[i] - qB[i]) / 2 - a3, abs=1e-14)
        assert b[0] == pytest.approx(-3 * b3, abs=1e-14)
        assert b[1] == pytest.approx(-2 * b4, abs=1e-14)
        np.testing.assert_array_equal([a[2], a[3], a[4], b[2], b[3]], [a2, a3, a4, b3, b4])


def test_conversions_round_trip():
    bmap = BoundaryMap(FourierBasis(4), 0.4)
    rng = np.random.default_rng(2)
    z, T = rng.normal(size=bmap.n_free), 1.7
    qA, qB = np.array([0.1, 0.2]), np.array([-0.3, 0.9])
    X = bmap.features(z, T)
    z2, T2 = bmap.split_features(X)
    np.testing.assert_array_equal(z2, z)
    assert T2 == T
    traj = FourierTrajectory.from_free(bmap, z, T, qA, qB)
    np.testing.assert_allclose(bmap.free(traj.c), z, atol=0)
    again = FourierTrajectory.from_coefficients(traj.c, T)
    np.testing.assert_array_equal(again.a, traj.a)
    d = traj.to_dict()
    assert np.asarray(d["a"]).shape == (2, 5) and np.asarray(d["b"]).shape == (2, 4)


def test_derivatives_match_finite_differences():
    rng = np.random.default_rng(5)
    traj = FourierTrajectory(a=rng.normal(size=(2, 4)), b=rng.normal(size=(2, 3)), T=1.3)
    t, h = np.array([0.1, 0.77]), 1e-5
    q, dq, ddq = traj.evaluate(t)
    qp, dqp, _ = traj.evaluate(t + h)
    qm, dqm, _ = traj.evaluate(t - h)
    np.testing.assert_allclose(dq, (qp - qm) / (2 * h), rtol=1e-7, atol=1e-7)
    np.testing.assert_allclose(ddq, (dqp - dqm) / (2 * h), rtol=1e-6, atol=1e-6)


def test_bad_trajectories():
    with pytest.raises(InputError, match="T must be > 0"):
        FourierTrajectory(a=np.zeros((2, 5)), b=np.zeros((2, 4)), T=0.0)
    with pytest.raises(InputError, match="b must have shape"):
        FourierTrajectory(a=np.zeros((2, 5)), b=np.zeros((2, 3)), T=1.0)
    with pytest.raises(InputError, match="finite"):
        FourierTrajectory(a=np.full((2, 5), np.nan), b=np.zeros((2, 4)), T=1.0)
    with pytest.raises(InputError, match="harmonics"):
        FourierBasis(1)
    with pytest.raises(InputError, match="z must have 10"):
        BoundaryMap().coefficients(np.zeros(9), [0, 0], [1, 1])
    with pytest.raises(InputError, match="tb_fraction"):
        BoundaryMap(tb_fraction=0.0)


@pytest.mark.parametrize("joints,m,f", [(3, 4, 0.5), (4, 3, 0.4), (6, 2, 0.5), (5, 5, 0.3)])
def test_chain_boundary_map_meets_every_constraint(joints, m, f):
    """n joints: the 4 n constraints hold to machine precision for any z and end postures,
    at rest at 0 and t_b (checked on the trajectory itself), and each joint's block is the
    two-link block."""
    rng = np.random.default_rng(joints)
    bm = BoundaryMap(FourierBasis(m, joints), f)
    assert bm.joints == joints and bm.n_free == joints * (2 * m + 1) - 4 * joints
    two = BoundaryMap(FourierBasis(m), f)
    nj, nf = 2 * m + 1, two.n_free // 2
    for i in range(joints):  # joint i's block equals joint 1's of the two-link map
        np.testing.assert_array_equal(bm.Ns[i * nj:(i + 1) * nj, i * nf:(i + 1) * nf],
                                      two.Ns[:nj, :nf])
    for _ in range(5):
        z = rng.normal(0, 0.3, bm.n_free)
        qA, qB = rng.uniform(-2, 2, joints), rng.uniform(-2, 2, joints)
        c = bm.coefficients(z, qA, qB)
        assert np.max(np.abs(bm.residual(c, qA, qB))) < 1e-12
        T = 1.7
        traj = FourierTrajectory.from_coefficients(c, T, joints)
        q, dq, _ = traj.evaluate([0.0, f * T])
        np.testing.assert_allclose(q[:, 0], qA, atol=1e-12)
        np.testing.assert_allclose(q[:, 1], qB, atol=1e-12)
        np.testing.assert_allclose(dq, 0.0, atol=1e-11)
        np.testing.assert_allclose(bm.free(c), z, atol=1e-15)
    assert len(bm.free_names()) == bm.n_free and bm.free_names()[-1][1] == str(joints)


def test_trajectory_rows_are_joints():
    c = np.arange(3 * 9, dtype=float) / 10
    traj = FourierTrajectory.from_coefficients(c, 2.0, joints=3)
    assert traj.joints == 3 and traj.harmonics == 4 and np.array_equal(traj.c, c)
    with pytest.raises(InputError, match="c must have 3"):
        FourierTrajectory.from_coefficients(c[:-1], 2.0, joints=3)
    with pytest.raises(InputError, match="joints"):
        FourierBasis(4, 7)
