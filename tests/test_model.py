"""The symbolic model against hand-written closed forms and physical identities.

References: the standard two-link arm equations (Spong, Hutchinson &
Vidyasagar, *Robot Modeling and Control*, sec. 7.4) written out by hand here,
and the energy balance ``d(E1 + E2)/dt = tau . dq + F . v_ee``.
"""

from __future__ import annotations

import casadi as ca
import numpy as np
import pytest

from ecd_opt.params import ArmParams

RTOL = 1e-12
N_STATES = 20


def random_params(rng: np.random.Generator) -> ArmParams:
    l1, l2 = rng.uniform(0.3, 2.0, 2)
    return ArmParams(m1=rng.uniform(0.2, 5), m2=rng.uniform(0.2, 5), I1=rng.uniform(0.01, 2),
                     I2=rng.uniform(0.01, 2), l1=l1, l2=l2, lc1=rng.uniform(0.05, 1) * l1,
                     lc2=rng.uniform(0.05, 1) * l2, H=l1 + l2 + rng.uniform(0.01, 1),
                     g=rng.uniform(1, 20))


def hand_forms(q, dq, ddq, F, a: ArmParams):
    """Closed-form M, C dq, G, J, tau of the two-link arm (written by hand)."""
    c1, s2, c2 = np.cos(q[0]), np.sin(q[1]), np.cos(q[1])
    c12, s1, s12 = np.cos(q[0] + q[1]), np.sin(q[0]), np.sin(q[0] + q[1])
    m1, m2, I1, I2, l1, l2, lc1, lc2, g = a.m1, a.m2, a.I1, a.I2, a.l1, a.l2, a.lc1, a.lc2, a.g
    M = np.array([
        [m1 * lc1**2 + I1 + m2 * (l1**2 + lc2**2 + 2 * l1 * lc2 * c2) + I2,
         m2 * (lc2**2 + l1 * lc2 * c2) + I2],
        [m2 * (lc2**2 + l1 * lc2 * c2) + I2, m2 * lc2**2 + I2],
    ])
    h = -m2 * l1 * lc2 * s2
    Cm = np.array([[h * dq[1], h * (dq[0] + dq[1])], [-h * dq[0], 0.0]])
    G = np.array([(m1 * lc1 + m2 * l1) * g * c1 + m2 * lc2 * g * c12, m2 * lc2 * g * c12])
    J = np.array([[-l1 * s1 - l2 * s12, -l2 * s12], [l1 * c1 + l2 * c12, l2 * c12]])
    tau = M @ ddq + Cm @ dq + G - J.T @ F
    return M, Cm, G, J, tau


@pytest.fixture(scope="module")
def states():
    rng = np.random.default_rng(12345)
    out = []
    for _ in range(N_STATES):
        out.append((rng.uniform(-np.pi, np.pi, 2), rng.normal(0, 3, 2), rng.normal(0, 10, 2),
                    rng.normal(0, 10, 2), random_params(rng)))
    return out


def test_dynamics_match_closed_forms(model, states):
    for q, dq, ddq, F, a in states:
        p = a.to_vector()
        M, Cm, G, J, tau = hand_forms(q, dq, ddq, F, a)
        np.testing.assert_allclose(np.array(model.mass_matrix(q, p)), M, rtol=RTOL, atol=1e-12)
        np.testing.assert_allclose(np.array(model.coriolis_matrix(q, dq, p)), Cm,
                                   rtol=RTOL, atol=1e-12)
        np.testing.assert_allclose(np.array(model.coriolis(q, dq, p)).ravel(), Cm @ dq,
                                   rtol=RTOL, atol=1e-11)
        np.testing.assert_allclose(np.array(model.gravity(q, p)).ravel(), G, rtol=RTOL, atol=1e-12)
        np.testing.assert_allclose(np.array(model.kinematics(q, p)[2]), J, rtol=RTOL, atol=1e-12)
        np.testing.assert_allclose(np.array(model.inverse_dynamics(q, dq, ddq, F, p)).ravel(), tau,
                                   rtol=RTOL, atol=1e-10)


def test_mass_matrix_spd_and_skew_property(model, states):
    """M is symmetric positive definite; dM/dt - 2C is skew-symmetric."""
    qs, dqs, ps = ca.SX.sym("q", 2), ca.SX.sym("dq", 2), ca.SX.sym("p", 10)
    Mdot = ca.Function("Mdot", [qs, dqs, ps], [ca.jtimes(model.mass_matrix(qs, ps), qs, dqs)])
    for q, dq, _, _, a in states:
        p = a.to_vector()
        M = np.array(model.mass_matrix(q, p))
        np.testing.assert_allclose(M, M.T, atol=1e-14)
        assert np.all(np.linalg.eigvalsh(M) > 0)
        S = np.array(Mdot(q, dq, p)) - 2 * np.array(model.coriolis_matrix(q, dq, p))
        np.testing.assert_allclose(S, -S.T, atol=1e-12)


def test_energy_definitions(model):
    """Paper values at the hanging point: E1 = m1 g (H - lc1), E2 = m2 g (H - l1 - lc2)."""
    a = ArmParams()
    K1, K2, V1, V2, E1, E2 = (float(x) for x in model.energies([-np.pi / 2, 0], [0, 0],
                                                              a.to_vector()))
    assert K1 == K2 == 0.0
    assert E1 == pytest.approx(9.81 * 1.64, rel=1e-14)
    assert E2 == pytest.approx(9.81 * 0.75, rel=1e-14)
    # kinetic energy equals 1/2 dq^T M dq
    rng = np.random.default_rng(3)
    for _ in range(5):
        q, dq = rng.normal(size=2), rng.normal(size=2)
        K1, K2, *_ = model.energies(q, dq, a.to_vector())
        M = np.array(model.mass_matrix(q, a.to_vector()))
        assert float(K1 + K2) == pytest.approx(0.5 * dq @ M @ dq, rel=1e-13)


def test_energy_balance_along_trajectory(model):
    """d(E1+E2)/dt by AD in t along a Fourier path equals tau.dq + F.v_ee; phi12 + phi21 = 0."""
    rng = np.random.default_rng(7)
    t = ca.SX.sym("t")
    for _ in range(5):
        a = random_params(rng)
        p = a.to_vector()
        T, m = rng.uniform(0.5, 4), 3
        A, B = rng.normal(0, 0.6, (2, m + 1)), rng.normal(0, 0.6, (2, m))
        w = 2 * np.pi / T
        j = np.arange(1, m + 1)
        q = ca.vertcat(*[A[i, 0] + ca.sum1(ca.DM(A[i, 1:]) * ca.cos(j * w * t)
                                           + ca.DM(B[i]) * ca.sin(j * w * t)) for i in range(2)])
        dq = ca.jacobian(q, t)
        ddq = ca.jacobian(dq, t)
        F = rng.normal(0, 5, 2)
        _, _, _, _, E1, E2 = model.energies(q, dq, p)
        tau, jp, phi12, phi21, *_ = model.power_flow(q, dq, ddq, F, p)
        v = model.ee_velocity(q, dq, p)
        f = ca.Function("f", [t], [ca.jacobian(E1 + E2, t), ca.sum1(jp) + ca.dot(F, v),
                                   phi12 + phi21, ca.jacobian(E1, t) - jp[0]])
        for tk in rng.uniform(0, T, 8):
            dE, power, phisum, phi_direct = (float(x) for x in f(tk))
            scale = 1 + abs(dE)
            assert abs(dE - power) < 1e-11 * scale
            assert abs(phisum) < 1e-11 * scale
            phi12_k = float(model.power_flow(*[np.array(ca.Function("g", [t], [e])(tk)).ravel()
                                               for e in (q, dq, ddq)], F, p)[2])
            assert abs(phi12_k - phi_direct) < 1e-11 * scale


def test_functions_accept_symbolic_parameters(model):
    """Every Function takes p symbolically (NLPs use it as a parameter)."""
    q, dq, p = ca.SX.sym("q", 2), ca.SX.sym("dq", 2), ca.SX.sym("p", 10)
    E = model.energies(q, dq, p)[4]
    g = ca.gradient(E, p)
    assert g.shape == (10, 1)
    mx = ca.MX.sym("p", 10)
    assert model.mass_matrix(ca.MX.zeros(2), mx).shape == (2, 2)
