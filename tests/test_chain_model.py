"""The n-link chain model against the two-link model, Pinocchio and physical identities.

References:

- ``n = 2``: :func:`ecd_opt.model.build_arm_model` (itself checked against the hand-written
  closed forms of ``tests/test_model.py``);
- ``n = 3, 4``: Pinocchio (Carpentier et al., "The Pinocchio C++ library", SII 2019), an
  independent rigid-body engine: RNEA for ``tau``, CRBA for ``M``, ``nonLinearEffects``
  for ``C dq + G``, a frame Jacobian for the tip force and the body velocities and
  placements for each link's energies. The chain is built programmatically: revolute
  joints about z, link ``i``'s frame at the end of link ``i - 1``, a body of mass ``m_i``
  at ``(lc_i, 0, 0)`` with ``I_zz = I_i``, gravity ``(0, -g, 0)``;
- the energy balance ``d/dt sum_i E_i = tau . dq + F . v_tip`` with the time derivative
  taken by CasADi's AD through a smooth trajectory ``q(t)`` (analytic rates, independent of
  the model's own chain rule), and per link with the interface powers;
- the interface-average identity ``avg phi_{i,i+1} = -avg sum_{k<=i} tau_k dq_k`` on a
  periodic Fourier motion (the trapezoid rule on many nodes averages a total derivative of
  a periodic function to zero to rounding).
"""

from __future__ import annotations

import casadi as ca
import numpy as np
import pytest

from ecd_opt.model import build_arm_model, build_chain_model, shared_chain_model
from ecd_opt.params import ArmParams, ChainParams, LinkParams

#: n = 2 through the chain path against the two-link model (relative)
RTOL_ARM = 1e-13
#: the chain against Pinocchio (relative)
RTOL_PIN = 1e-10
#: the energy balances along a trajectory (relative to the largest power in the balance)
RTOL_BALANCE = 1e-12
#: the interface-average identity (relative to the average absolute interface power)
RTOL_AVERAGE = 1e-12
N_STATES = 20


def random_arm(rng: np.random.Generator) -> ArmParams:
    """Random two-link parameters, drawn as in ``tests/test_model.py``."""
    l1, l2 = rng.uniform(0.3, 2.0, 2)
    return ArmParams(m1=rng.uniform(0.2, 5), m2=rng.uniform(0.2, 5), I1=rng.uniform(0.01, 2),
                     I2=rng.uniform(0.01, 2), l1=l1, l2=l2, lc1=rng.uniform(0.05, 1) * l1,
                     lc2=rng.uniform(0.05, 1) * l2, H=l1 + l2 + rng.uniform(0.01, 1),
                     g=rng.uniform(1, 20))


def random_chain(rng: np.random.Generator, n: int) -> ChainParams:
    """Random chain parameters of ``n`` links, in the ranges of :func:`random_arm`."""
    lengths = rng.uniform(0.3, 2.0, n)
    links = tuple(LinkParams(m=rng.uniform(0.2, 5), I=rng.uniform(0.01, 2), l=length,
                             lc=rng.uniform(0.05, 1) * length) for length in lengths)
    return ChainParams(links=links, H=float(lengths.sum()) + rng.uniform(0.01, 1),
                       g=rng.uniform(1, 20))


def random_state(rng: np.random.Generator, n: int) -> tuple[np.ndarray, ...]:
    """``(q, dq, ddq, F)`` as in ``tests/test_model.py``."""
    return (rng.uniform(-np.pi, np.pi, n), rng.normal(0, 3, n), rng.normal(0, 10, n),
            rng.normal(0, 10, 2))


def rel(a, b, scale=None) -> float:
    """Largest difference over the largest magnitude of ``b`` (or over ``scale``)."""
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    assert a.size == b.size
    a = a.reshape(b.shape)  # a CasADi column against a flat array
    s = float(np.max(np.abs(b))) if scale is None else float(scale)
    return float(np.max(np.abs(a - b))) / s


def col(x) -> np.ndarray:
    return np.asarray(x, dtype=float).ravel()


# --------------------------------------------------------------------------- n = 2


def test_two_links_through_the_chain_path_equal_the_arm_model():
    rng = np.random.default_rng(2020)
    arm_model, chain = build_arm_model(), build_chain_model(2)
    worst: dict[str, float] = {}
    for _ in range(N_STATES):
        arm = random_arm(rng)
        p = ChainParams.from_arm(arm).to_vector()
        assert np.array_equal(p, arm.to_vector())
        q, dq, ddq, F = random_state(rng, 2)
        errs = {}
        for k, (x, y) in enumerate(zip(chain.energies(q, dq, p), arm_model.energies(q, dq, p))):
            errs[f"energy {k}"] = rel(x, y)  # K1, K2, V1, V2, E1, E2: each positive
        errs["M"] = rel(chain.mass_matrix(q, p), arm_model.mass_matrix(q, p))
        errs["C"] = rel(chain.coriolis_matrix(q, dq, p), arm_model.coriolis_matrix(q, dq, p))
        errs["C dq"] = rel(chain.coriolis(q, dq, p), arm_model.coriolis(q, dq, p))
        errs["G"] = rel(chain.gravity(q, p), arm_model.gravity(q, p))
        tau_ref = col(arm_model.inverse_dynamics(q, dq, ddq, F, p))
        errs["tau"] = rel(chain.inverse_dynamics(q, dq, ddq, F, p), tau_ref)
        pf = chain.power_flow(q, dq, ddq, F, p)
        ref = arm_model.power_flow(q, dq, ddq, F, p)  # tau, jp, phi12, phi21, dE1, dE2, ...
        # phi12 = dE1 - tau1 dq1: relative to the terms it is the difference of
        errs["phi12"] = rel(pf[2], ref[2], abs(float(ref[4])) + abs(float(ref[1][0])))
        errs["dE"] = rel(pf[3], np.r_[float(ref[4]), float(ref[5])])
        errs["P_ext"] = rel(pf[4], ref[6], np.linalg.norm(F) * np.linalg.norm(col(
            arm_model.ee_velocity(q, dq, p))))
        kin, kin_ref = chain.kinematics(q, p), arm_model.kinematics(q, p)
        errs["elbow"] = rel(kin[3], kin_ref[0])
        errs["joints"] = rel(np.asarray(kin[0])[:, 0], kin_ref[0])
        errs["ee"] = rel(kin[1], kin_ref[1])
        errs["J"] = rel(kin[2], kin_ref[2])
        for k, e in errs.items():
            worst[k] = max(worst.get(k, 0.0), e)
    assert max(worst.values()) < RTOL_ARM, sorted(worst.items(), key=lambda kv: -kv[1])


def test_chain_outputs_are_named_like_the_arm_model():
    chain, arm = build_chain_model(2), build_arm_model()
    assert chain.energies.name_out() == arm.energies.name_out()
    for f in ("mass_matrix", "coriolis_matrix", "coriolis", "gravity", "inverse_dynamics",
              "ee_velocity"):
        assert getattr(chain, f).name_out() == getattr(arm, f).name_out()
        assert getattr(chain, f).name_in() == getattr(arm, f).name_in()
    assert build_chain_model(3).energies.name_out() == [
        "K1", "K2", "K3", "V1", "V2", "V3", "E1", "E2", "E3"]
    assert build_chain_model(4).kinematics.name_out() == ["joints", "ee", "J"]
    assert shared_chain_model(3) is shared_chain_model(3)


# --------------------------------------------------------------------------- Pinocchio


def pinocchio_chain(chain: ChainParams):
    """The planar chain as a Pinocchio model with a frame ``tip`` at the end of link n."""
    pin = pytest.importorskip("pinocchio")
    model = pin.Model()
    model.gravity = pin.Motion(np.array([0.0, -chain.g, 0.0]), np.zeros(3))
    parent, placement = 0, pin.SE3.Identity()
    for i, link in enumerate(chain.links):
        jid = model.addJoint(parent, pin.JointModelRZ(), placement, f"joint{i + 1}")
        # I_xx, I_yy are irrelevant to planar motion about z: any positive values
        inertia = np.diag([0.3 + i, 0.7 + i, link.I])
        model.appendBodyToJoint(jid, pin.Inertia(link.m, np.array([link.lc, 0.0, 0.0]),
                                                 inertia), pin.SE3.Identity())
        parent, placement = jid, pin.SE3(np.eye(3), np.array([link.l, 0.0, 0.0]))
    tip = model.addFrame(pin.Frame("tip", parent, placement, pin.FrameType.OP_FRAME))
    return pin, model, tip


def pinocchio_reference(pin, model, tip, chain, q, dq, ddq, F):
    """tau, M, C dq + G and the link energies (K_i, V_i) by Pinocchio."""
    data = model.createData()
    tau = pin.rnea(model, data, q, dq, ddq).copy()
    J = pin.computeFrameJacobian(model, data, q, tip, pin.LOCAL_WORLD_ALIGNED)
    tau -= J[:2].T @ F  # the linear rows (x, y) of the tip's world-aligned Jacobian
    M = pin.crba(model, data, q).copy()
    M = np.triu(M) + np.triu(M, 1).T  # CRBA fills the upper triangle
    bias = pin.nonLinearEffects(model, data, q, dq).copy()
    pin.forwardKinematics(model, data, q, dq)
    K, V = [], []
    for i, link in enumerate(chain.links):
        body = model.inertias[i + 1]
        K.append(0.5 * float(body.vtiv(data.v[i + 1])))  # body velocity in the body frame
        com = data.oMi[i + 1].act(body.lever)
        V.append(link.m * chain.g * (chain.H + float(com[1])))
    return tau, M, bias, np.array(K), np.array(V)


@pytest.mark.parametrize("n", [3, 4])
def test_chain_matches_pinocchio(n):
    rng = np.random.default_rng(100 + n)
    chain_model = build_chain_model(n)
    worst: dict[str, float] = {}
    for _ in range(N_STATES):
        chain = random_chain(rng, n)
        p = chain.to_vector()
        pin, pmodel, tip = pinocchio_chain(chain)
        q, dq, ddq, F = random_state(rng, n)
        tau, M, bias, K, V = pinocchio_reference(pin, pmodel, tip, chain, q, dq, ddq, F)
        en = [float(x) for x in chain_model.energies(q, dq, p)]
        errs = {
            "tau": rel(chain_model.inverse_dynamics(q, dq, ddq, F, p), tau),
            "M": rel(chain_model.mass_matrix(q, p), M),
            "bias": rel(col(chain_model.coriolis(q, dq, p)) + col(chain_model.gravity(q, p)),
                        bias),
            "K": max(rel(en[i], K[i]) for i in range(n)),
            "V": max(rel(en[n + i], V[i]) for i in range(n)),
        }
        for k, e in errs.items():
            worst[k] = max(worst.get(k, 0.0), e)
    assert max(worst.values()) < RTOL_PIN, worst


@pytest.mark.parametrize("n", [3, 4])
def test_tip_force_matches_pinocchio_external_force(n):
    """The same torque by RNEA with the tip force as an external force on the last body."""
    rng = np.random.default_rng(200 + n)
    chain = random_chain(rng, n)
    pin, pmodel, tip = pinocchio_chain(chain)
    q, dq, ddq, F = random_state(rng, n)
    data = pmodel.createData()
    pin.framesForwardKinematics(pmodel, data, q)
    # the force F (world x, y) at the tip, as a spatial force in the last joint's frame
    oMj = data.oMi[n]
    f_world = pin.Force(np.array([F[0], F[1], 0.0]), np.zeros(3))
    at_tip = pin.SE3(np.eye(3), data.oMf[tip].translation)
    f_local = oMj.actInv(at_tip.act(f_world))
    fext = [pin.Force.Zero() for _ in range(pmodel.njoints)]
    fext[n] = f_local
    tau = pin.rnea(pmodel, data, q, dq, ddq, fext)
    got = build_chain_model(n).inverse_dynamics(q, dq, ddq, F, chain.to_vector())
    assert rel(got, tau) < RTOL_PIN


# --------------------------------------------------------------------------- identities


def trajectory(n: int, rng: np.random.Generator, harmonics: int = 3, period: float = 1.7):
    """A smooth periodic ``q(t)`` (symbolic in ``t``) and its AD rates."""
    t = ca.SX.sym("t")
    w = 2 * np.pi / period
    q = ca.SX(rng.uniform(-1.5, 1.5, n))
    for k in range(1, harmonics + 1):
        a, b = rng.normal(0, 0.6 / k, n), rng.normal(0, 0.6 / k, n)
        q = q + a * ca.cos(k * w * t) + b * ca.sin(k * w * t)
    dq = ca.jacobian(q, t)
    return t, q, dq, ca.jacobian(dq, t), period


def balance_functions(n: int, seed: int):
    """``t -> (dE_i/dt by AD in t, power_flow outputs)`` along a random trajectory."""
    rng = np.random.default_rng(seed)
    model = build_chain_model(n)
    chain = random_chain(rng, n)
    t, q, dq, ddq, period = trajectory(n, rng)
    F = rng.normal(0, 10, 2)
    p = chain.to_vector()
    E = ca.vertcat(*model.energies(q, dq, p)[2 * n:])
    pf = model.power_flow(q, dq, ddq, F, p)
    f = ca.Function("balance", [t], [ca.jacobian(E, t), *pf])
    return f, period


@pytest.mark.parametrize("n", [2, 3, 4, 6])
def test_energy_balance_along_a_trajectory(n):
    """``d/dt sum E = tau . dq + F . v_tip``; per link ``dE_i/dt = tau_i dq_i + phi_{i,i+1}
    - phi_{i-1,i} (+ F . v_tip for i = n)``, with ``phi_{i+1,i} = -phi_{i,i+1}``."""
    f, period = balance_functions(n, 300 + n)
    for t in np.linspace(0.0, period, 13):
        dE_ad, _tau, jp, phi, dE, P_ext, _E = (col(x) for x in f(t))
        scale = np.sum(np.abs(jp)) + abs(float(P_ext[0])) + np.sum(np.abs(dE_ad))
        assert abs(dE_ad.sum() - jp.sum() - P_ext[0]) < RTOL_BALANCE * scale
        into = np.r_[phi, 0.0] - np.r_[0.0, phi]  # phi_{i,i+1} + phi_{i,i-1}
        ext = np.r_[np.zeros(n - 1), P_ext]
        np.testing.assert_array_less(np.abs(dE_ad - (jp + into + ext)), RTOL_BALANCE * scale)
        np.testing.assert_array_less(np.abs(dE - dE_ad), RTOL_BALANCE * scale)


@pytest.mark.parametrize("n", [3, 4, 6])
def test_interface_average_identity(n):
    """``avg phi_{i,i+1} = -avg sum_{k<=i} tau_k dq_k`` over a cycle (trapezoid rule)."""
    nodes = 512
    rng = np.random.default_rng(400 + n)
    model = build_chain_model(n)
    chain = random_chain(rng, n)
    t, q, dq, ddq, period = trajectory(n, rng)
    states = ca.Function("states", [t], [q, dq, ddq]).map(nodes)
    ts = np.arange(nodes) * period / nodes
    Q, dQ, ddQ = (np.asarray(x) for x in states(ts))
    F = rng.normal(0, 10, 2)
    flow = model.power_flow.map(nodes)
    _tau, jp, phi, _dE, _P, _E = (np.asarray(x) for x in flow(
        Q, dQ, ddQ, np.tile(F[:, None], nodes), np.tile(chain.to_vector()[:, None], nodes)))
    avg_phi = phi.mean(axis=1)
    avg_motor = np.cumsum(jp, axis=0)[:n - 1].mean(axis=1)
    scale = np.abs(phi).mean(axis=1)
    assert np.all(np.abs(avg_phi + avg_motor) < RTOL_AVERAGE * scale), (avg_phi, -avg_motor)
    assert np.all(np.abs(avg_phi) > 1e-3 * scale)  # a real check, not 0 = 0


def test_mass_matrix_spd_and_skew_property():
    """M symmetric positive definite, ``dM/dt - 2 C`` skew (n = 5)."""
    n = 5
    rng = np.random.default_rng(5)
    model = build_chain_model(n)
    qs, dqs, ps = ca.SX.sym("q", n), ca.SX.sym("dq", n), ca.SX.sym("p", 4 * n + 2)
    Mdot = ca.Function("Mdot", [qs, dqs, ps], [ca.jtimes(model.mass_matrix(qs, ps), qs, dqs)])
    for _ in range(10):
        p = random_chain(rng, n).to_vector()
        q, dq, _, _ = random_state(rng, n)
        M = np.asarray(model.mass_matrix(q, p))
        np.testing.assert_allclose(M, M.T, atol=1e-13 * np.abs(M).max())
        assert np.all(np.linalg.eigvalsh(M) > 0)
        S = np.asarray(Mdot(q, dq, p)) - 2 * np.asarray(model.coriolis_matrix(q, dq, p))
        np.testing.assert_allclose(S, -S.T, atol=1e-12 * np.abs(S).max())
        np.testing.assert_allclose(np.asarray(model.coriolis_matrix(q, dq, p)) @ dq,
                                   col(model.coriolis(q, dq, p)), rtol=1e-12,
                                   atol=1e-12 * np.abs(M).max() * np.abs(dq).max() ** 2)


def test_build_chain_model_rejects_a_bad_n():
    from ecd_opt.errors import InputError

    for bad in (1, 7, 2.5, "3"):
        with pytest.raises(InputError, match="number of links"):
            build_chain_model(bad)  # type: ignore[arg-type]


def joint_force_powers(n: int, seed: int):
    """``t -> (phi, p, tau, omega)`` along a random trajectory: our interface powers and
    the joint-force powers ``p_{i,i+1} = -F_{i+1} . v_{J,i+1}`` of biomechanics, with
    ``F_{i+1} = sum_{k>i} m_k (a_ck + g y) - F`` the force of link i on link i+1 by
    Newton's law for links i+1..n (accelerations by AD in t)."""
    rng = np.random.default_rng(seed)
    model = build_chain_model(n)
    chain = random_chain(rng, n)
    t, q, dq, ddq, period = trajectory(n, rng)
    F = rng.normal(0, 10, 2)
    theta = ca.vertcat(*(ca.sum1(q[:i + 1]) for i in range(n)))
    joint, com = [ca.SX.zeros(2)], []
    for i, link in enumerate(chain.links):
        axis = ca.vertcat(ca.cos(theta[i]), ca.sin(theta[i]))
        com.append(joint[-1] + link.lc * axis)
        joint.append(joint[-1] + link.l * axis)
    gy = ca.vertcat(0.0, chain.g)
    acc = [ca.jacobian(ca.jacobian(c, t), t) for c in com]
    p_bio = []
    for i in range(n - 1):  # joint i+2 in 1-based numbers: between links i+1 and i+2
        force = sum((chain.links[k].m * (acc[k] + gy) for k in range(i + 1, n)),
                    ca.SX.zeros(2)) - F
        p_bio.append(-ca.dot(force, ca.jacobian(joint[i + 1], t)))
    tau, _jp, phi, *_ = model.power_flow(q, dq, ddq, F, chain.to_vector())
    f = ca.Function("bio", [t], [phi, ca.vertcat(*p_bio), tau, ca.jacobian(theta, t)])
    return f, period


@pytest.mark.parametrize("n", [2, 3, 4])
def test_joint_force_booking_relation(n):
    """``phi_{i,i+1} = p_{i,i+1} - tau_{i+1} omega_i`` (``docs/conventions.md``, chains):
    our interface power is the joint force's power plus the power of motor i+1's
    reaction torque on link i."""
    f, period = joint_force_powers(n, 500 + n)
    for t in np.linspace(0.0, period, 9):
        phi, p_bio, tau, omega = (col(x) for x in f(t))
        rhs = p_bio - tau[1:] * omega[:-1]
        scale = np.abs(p_bio).max() + np.abs(tau[1:] * omega[:-1]).max()
        np.testing.assert_array_less(np.abs(phi - rhs), RTOL_BALANCE * scale)


def test_the_two_bookings_average_signs_need_not_agree():
    """On a periodic two-link motion ``avg phi12 < 0 < avg p12``: the ECD class depends on
    the booking. The averages obey ``avg phi = avg p - avg(tau_{i+1} omega_i)``."""
    f, period = joint_force_powers(2, 0)
    nodes = 256
    phi, p_bio, tau, omega = (np.asarray(x) for x in f.map(nodes)(
        np.arange(nodes) * period / nodes))
    a_phi, a_p = float(phi.mean()), float(p_bio.mean())
    a_reaction = float((tau[1] * omega[0]).mean())
    assert abs(a_phi - (a_p - a_reaction)) < RTOL_AVERAGE * np.abs(phi).mean()
    assert a_phi < 0 < a_p, (a_phi, a_p)
