"""Symbolic two-link arm: energies, dynamics, kinematics and power flow.

Notation
--------
``q = (q1, q2)``: ``q1`` the angle of link 1 from the horizontal x axis
(counter-clockwise), ``q2`` the elbow angle of link 2 relative to link 1 [rad];
``q = (-pi/2, 0)`` hangs straight down. ``dq``, ``ddq`` are the joint velocity
[rad/s] and acceleration [rad/s^2]. ``p`` is the parameter vector of
:data:`ecd_opt.params.PARAM_NAMES`; ``F`` the constant force [N] applied at
the end effector (task-space ``(Fx, Fy)``, y up).

Link energies [J], the physical forms (``docs/conventions.md`` section 2; the
paper prints two typos):

- ``K1 = 1/2 (m1 lc1^2 + I1) dq1^2``, ``K2 = 1/2 dq^T D2(q) dq``,
- ``V1 = m1 g (H + lc1 sin q1)``, ``V2 = m2 g (H + l1 sin q1 + lc2 sin(q1+q2))``,
- ``E_i = K_i + V_i``.

The dynamics are *derived* from these by Euler-Lagrange with CasADi's
differentiation: ``M = d^2 K / d dq^2``, ``G = dV/dq``,
``C(q, dq) dq = d(M dq)/dq dq - dK/dq``, and the inverse dynamics
``tau = M ddq + C dq + G - J^T F`` [N m]. The power flow between the links
[W] follows the paper: ``dE1/dt = phi12 + tau1 dq1`` and
``dE2/dt = phi21 + tau2 dq2 + F . v_ee``; along the equations of motion
``phi21 = -phi12``.

Every Function takes ``p`` as an input, so NLPs can treat the arm as a
parameter, and accepts numeric or symbolic (SX/MX) arguments.
"""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca

from . import _validate as v
from ._cache import cached
from .params import MAX_LINKS, MIN_LINKS

__all__ = ["ArmModel", "ChainModel", "Model", "build_arm_model", "build_chain_model",
           "build_model", "shared_arm_model", "shared_chain_model", "shared_model"]


@dataclass(frozen=True)
class ArmModel:
    """CasADi Functions of the arm, built once by :func:`build_arm_model`.

    Attributes
    ----------
    energies : casadi.Function
        ``(q, dq, p) -> (K1, K2, V1, V2, E1, E2)`` [J].
    mass_matrix : casadi.Function
        ``(q, p) -> M`` (2x2) [kg m^2].
    coriolis_matrix : casadi.Function
        ``(q, dq, p) -> C`` (2x2, Christoffel form, ``dM/dt - 2C`` skew).
    coriolis : casadi.Function
        ``(q, dq, p) -> C dq`` [N m].
    gravity : casadi.Function
        ``(q, p) -> G = dV/dq`` [N m].
    inverse_dynamics : casadi.Function
        ``(q, dq, ddq, F, p) -> tau`` [N m].
    kinematics : casadi.Function
        ``(q, p) -> (elbow, ee, J, joints)``: positions [m], the end-effector
        Jacobian ``d ee / d q`` [m] and ``joints = [elbow, ee]`` (2 x 2, the
        chain model's layout).
    ee_velocity : casadi.Function
        ``(q, dq, p) -> v_ee`` [m/s].
    power_flow : casadi.Function
        ``(q, dq, ddq, F, p) -> (tau, joint_power, phi12, phi21, dE1, dE2,
        P_ext, E1, E2, phi, dE, E)``: torques [N m], joint powers ``tau_i
        dq_i`` [W], inter-link powers [W], energy rates [W], the force's power
        ``F . v_ee`` [W] and the link energies [J]; ``phi`` (1), ``dE`` and
        ``E`` (2) are the same numbers in the chain model's vector layout.
    n_links : int
        2.
    """

    energies: ca.Function
    mass_matrix: ca.Function
    coriolis_matrix: ca.Function
    coriolis: ca.Function
    gravity: ca.Function
    inverse_dynamics: ca.Function
    kinematics: ca.Function
    ee_velocity: ca.Function
    power_flow: ca.Function
    n_links: int = 2


def _energy_expressions(q: ca.SX, dq: ca.SX, p: ca.SX) -> tuple[ca.SX, ...]:
    m1, m2, I1, I2, l1, l2, lc1, lc2, H, g = (p[i] for i in range(10))
    q1, q2 = q[0], q[1]
    K1 = 0.5 * (m1 * lc1**2 + I1) * dq[0] ** 2
    c2 = ca.cos(q2)
    d11 = m2 * (l1**2 + 2 * l1 * lc2 * c2 + lc2**2) + I2
    d12 = m2 * (lc2**2 + l1 * lc2 * c2) + I2
    d22 = m2 * lc2**2 + I2
    D2 = ca.blockcat([[d11, d12], [d12, d22]])
    K2 = 0.5 * ca.mtimes([dq.T, D2, dq])
    V1 = m1 * g * (H + lc1 * ca.sin(q1))
    V2 = m2 * g * (H + l1 * ca.sin(q1) + lc2 * ca.sin(q1 + q2))
    return K1, K2, V1, V2


def shared_arm_model() -> ArmModel:
    """The arm's Functions built once per process (:mod:`ecd_opt._cache`; for worker tasks)."""
    return cached(("model",), build_arm_model)


def build_arm_model() -> ArmModel:
    """Derive the arm's CasADi Functions symbolically.

    Returns
    -------
    ArmModel
        An immutable bundle of Functions; build it once and reuse it.
    """
    q = ca.SX.sym("q", 2)
    dq = ca.SX.sym("dq", 2)
    ddq = ca.SX.sym("ddq", 2)
    F = ca.SX.sym("F", 2)
    p = ca.SX.sym("p", 10)
    l1, l2 = p[4], p[5]

    K1, K2, V1, V2 = _energy_expressions(q, dq, p)
    E1, E2 = K1 + V1, K2 + V2
    K, V = K1 + K2, V1 + V2

    M = ca.simplify(ca.hessian(K, dq)[0])
    G = ca.gradient(V, q)
    Mdq = ca.mtimes(M, dq)
    Cdq = ca.mtimes(ca.jacobian(Mdq, q), dq) - ca.gradient(K, q)
    # Christoffel form: C_kj = sum_i 1/2 (dM_kj/dq_i + dM_ki/dq_j - dM_ij/dq_k) dq_i
    dM = [ca.jacobian(M[:, j], q) for j in range(2)]  # dM[j][k, i] = dM_kj / dq_i
    C = ca.SX(2, 2)
    for k in range(2):
        for j in range(2):
            C[k, j] = sum(
                0.5 * (dM[j][k, i] + dM[i][k, j] - dM[j][i, k]) * dq[i] for i in range(2)
            )

    elbow = l1 * ca.vertcat(ca.cos(q[0]), ca.sin(q[0]))
    ee = elbow + l2 * ca.vertcat(ca.cos(q[0] + q[1]), ca.sin(q[0] + q[1]))
    J = ca.jacobian(ee, q)
    v_ee = ca.mtimes(J, dq)

    tau = ca.mtimes(M, ddq) + Cdq + G - ca.mtimes(J.T, F)
    joint_power = tau * dq

    def rate(E: ca.SX) -> ca.SX:
        return ca.dot(ca.gradient(E, q), dq) + ca.dot(ca.gradient(E, dq), ddq)

    dE1, dE2 = rate(E1), rate(E2)
    P_ext = ca.dot(F, v_ee)
    phi12 = dE1 - joint_power[0]
    phi21 = dE2 - joint_power[1] - P_ext

    names_qdp = ["q", "dq", "p"]
    return ArmModel(
        energies=ca.Function(
            "energies", [q, dq, p], [K1, K2, V1, V2, E1, E2], names_qdp,
            ["K1", "K2", "V1", "V2", "E1", "E2"],
        ),
        mass_matrix=ca.Function("mass_matrix", [q, p], [M], ["q", "p"], ["M"]),
        coriolis_matrix=ca.Function("coriolis_matrix", [q, dq, p], [C], names_qdp, ["C"]),
        coriolis=ca.Function("coriolis", [q, dq, p], [Cdq], names_qdp, ["Cdq"]),
        gravity=ca.Function("gravity", [q, p], [G], ["q", "p"], ["G"]),
        inverse_dynamics=ca.Function(
            "inverse_dynamics", [q, dq, ddq, F, p], [tau],
            ["q", "dq", "ddq", "F", "p"], ["tau"],
        ),
        kinematics=ca.Function(
            "kinematics", [q, p], [elbow, ee, J, ca.horzcat(elbow, ee)], ["q", "p"],
            ["elbow", "ee", "J", "joints"]
        ),
        ee_velocity=ca.Function("ee_velocity", [q, dq, p], [v_ee], names_qdp, ["v_ee"]),
        power_flow=ca.Function(
            "power_flow",
            [q, dq, ddq, F, p],
            [tau, joint_power, phi12, phi21, dE1, dE2, P_ext, E1, E2, phi12,
             ca.vertcat(dE1, dE2), ca.vertcat(E1, E2)],
            ["q", "dq", "ddq", "F", "p"],
            ["tau", "joint_power", "phi12", "phi21", "dE1", "dE2", "P_ext", "E1", "E2", "phi",
             "dE", "E"],
        ),
    )


@dataclass(frozen=True)
class ChainModel:
    """CasADi Functions of a planar chain of ``n`` links, built once by :func:`build_chain_model`.

    ``q``, ``dq``, ``ddq`` have ``n`` entries (relative joint angles), ``F`` two
    (the force at the tip of link ``n``), ``p`` the ``4 n + 2`` numbers of
    :meth:`ecd_opt.params.ChainParams.to_vector`. For ``n = 2`` every output
    equals :func:`build_arm_model`'s of the same name (to rounding).

    Attributes
    ----------
    n_links : int
        Number of links ``n``.
    energies : casadi.Function
        ``(q, dq, p) -> (K1..Kn, V1..Vn, E1..En)`` [J].
    mass_matrix : casadi.Function
        ``(q, p) -> M`` (n x n) [kg m^2].
    coriolis_matrix : casadi.Function
        ``(q, dq, p) -> C`` (n x n, Christoffel form, ``dM/dt - 2C`` skew).
    coriolis : casadi.Function
        ``(q, dq, p) -> C dq`` [N m].
    gravity : casadi.Function
        ``(q, p) -> G = dV/dq`` [N m].
    inverse_dynamics : casadi.Function
        ``(q, dq, ddq, F, p) -> tau`` [N m].
    kinematics : casadi.Function
        ``(q, p) -> (joints, ee, J)``: ``joints`` (2 x n) the positions [m] of
        joints 2..n and then of the tip (column ``i - 1`` is the end of link
        ``i``), ``ee`` the tip, ``J = d ee / d q`` [m]; for ``n = 2`` a fourth
        output ``elbow`` (joint 2, the first column of ``joints``).
    ee_velocity : casadi.Function
        ``(q, dq, p) -> v_ee`` [m/s].
    power_flow : casadi.Function
        ``(q, dq, ddq, F, p) -> (tau, joint_power, phi, dE, P_ext, E)``:
        torques [N m], joint powers ``tau_i dq_i`` [W], the ``n - 1``
        interface powers ``phi_{i,i+1}`` [W] (from link ``i + 1`` into link
        ``i``), the link energy rates [W], the force's power ``F . v_ee`` [W]
        and the link energies [J].
    """

    n_links: int
    energies: ca.Function
    mass_matrix: ca.Function
    coriolis_matrix: ca.Function
    coriolis: ca.Function
    gravity: ca.Function
    inverse_dynamics: ca.Function
    kinematics: ca.Function
    ee_velocity: ca.Function
    power_flow: ca.Function


def shared_chain_model(n: int) -> ChainModel:
    """The chain's Functions for ``n`` links built once per process (:mod:`ecd_opt._cache`).

    Parameters
    ----------
    n : int
        Number of links, 2 to 6.

    Returns
    -------
    ChainModel
        The process's one model of ``n`` links.
    """
    n = v.integer("number of links", n, MIN_LINKS, MAX_LINKS)
    return cached(("chain_model", n), lambda: build_chain_model(n))


def _chain_geometry(q: ca.SX, p: ca.SX, n: int) -> tuple[list[ca.SX], list[ca.SX]]:
    """Per link its centre of mass ``c_i`` and its end (joint ``i + 1``, or the tip) [m]."""
    length, lc = p[2 * n:3 * n], p[3 * n:4 * n]
    theta = [ca.sum1(q[:i + 1]) for i in range(n)]
    start = ca.SX.zeros(2)
    centres, ends = [], []
    for i in range(n):
        axis = ca.vertcat(ca.cos(theta[i]), ca.sin(theta[i]))
        centres.append(start + lc[i] * axis)
        start = start + length[i] * axis
        ends.append(start)
    return centres, ends


def _chain_link_energies(q: ca.SX, dq: ca.SX, p: ca.SX, n: int
                         ) -> tuple[list[ca.SX], list[ca.SX]]:
    """``K_i = 1/2 dq^T D_i dq`` and ``V_i = m_i g (H + y_ci)`` of each link."""
    m, inertia, H, g = p[:n], p[n:2 * n], p[4 * n], p[4 * n + 1]
    centres, _ = _chain_geometry(q, p, n)
    K, V = [], []
    for i in range(n):
        Jc = ca.jacobian(centres[i], q)
        Jw = ca.horzcat(ca.SX.ones(1, i + 1), ca.SX.zeros(1, n - i - 1))
        D = m[i] * ca.mtimes(Jc.T, Jc) + inertia[i] * ca.mtimes(Jw.T, Jw)
        K.append(0.5 * ca.mtimes([dq.T, D, dq]))
        V.append(m[i] * g * (H + centres[i][1]))
    return K, V


def build_chain_model(n: int) -> ChainModel:
    """Derive the Functions of a planar chain of ``n`` links by Euler-Lagrange.

    Parameters
    ----------
    n : int
        Number of links, 2 to 6.

    Returns
    -------
    ChainModel
        An immutable bundle of Functions; build it once and reuse it
        (:func:`shared_chain_model`).

    Raises
    ------
    InputError
        Unless ``n`` is an integer in ``[2, 6]``.

    Notes
    -----
    With ``theta_i = q_1 + ... + q_i``, the centre of mass of link ``i`` is
    ``c_i = sum_{k<i} l_k (cos theta_k, sin theta_k) + lc_i (cos theta_i, sin theta_i)``;
    ``J_ci = d c_i / d q``, ``J_wi = (1, ..., 1, 0, ..., 0)`` (``i`` ones),
    ``D_i = m_i J_ci^T J_ci + I_i J_wi^T J_wi``, ``K_i = 1/2 dq^T D_i dq``,
    ``V_i = m_i g (H + y_ci)``. Then ``M = d^2 K / d dq^2`` (``= sum_i D_i``),
    ``G = dV/dq``, ``C dq = d(M dq)/dq dq - dK/dq``, ``C`` in Christoffel form,
    ``tau = M ddq + C dq + G - J^T F`` with ``J`` the tip's Jacobian. Motor
    ``i``'s power ``tau_i dq_i`` is booked to link ``i``; the interface power
    ``phi_{i,i+1} = d/dt (E_1 + ... + E_i) - (tau_1 dq_1 + ... + tau_i dq_i)``
    flows from link ``i + 1`` into link ``i``, so that
    ``dE_i/dt = tau_i dq_i + phi_{i,i-1} + phi_{i,i+1}`` (``+ F . v_ee`` for
    ``i = n``) with ``phi_{i+1,i} = -phi_{i,i+1}`` along the inverse dynamics.
    """
    n = v.integer("number of links", n, MIN_LINKS, MAX_LINKS)
    q, dq, ddq = ca.SX.sym("q", n), ca.SX.sym("dq", n), ca.SX.sym("ddq", n)
    F = ca.SX.sym("F", 2)
    p = ca.SX.sym("p", 4 * n + 2)

    Ks, Vs = _chain_link_energies(q, dq, p, n)
    Es = [k + u for k, u in zip(Ks, Vs)]
    K, V = sum(Ks[1:], Ks[0]), sum(Vs[1:], Vs[0])

    M = ca.simplify(ca.hessian(K, dq)[0])
    G = ca.gradient(V, q)
    Cdq = ca.mtimes(ca.jacobian(ca.mtimes(M, dq), q), dq) - ca.gradient(K, q)
    dM = [ca.jacobian(M[:, j], q) for j in range(n)]  # dM[j][k, i] = dM_kj / dq_i
    C = ca.SX(n, n)
    for k in range(n):
        for j in range(n):
            C[k, j] = sum(
                0.5 * (dM[j][k, i] + dM[i][k, j] - dM[j][i, k]) * dq[i] for i in range(n)
            )

    _, ends = _chain_geometry(q, p, n)
    joints = ca.horzcat(*ends)
    ee = ends[-1]
    J = ca.jacobian(ee, q)
    v_ee = ca.mtimes(J, dq)

    tau = ca.mtimes(M, ddq) + Cdq + G - ca.mtimes(J.T, F)
    joint_power = tau * dq

    def rate(E: ca.SX) -> ca.SX:
        return ca.dot(ca.gradient(E, q), dq) + ca.dot(ca.gradient(E, dq), ddq)

    dE = ca.vertcat(*(rate(E) for E in Es))
    phi = ca.vertcat(*(ca.sum1(dE[:i + 1]) - ca.sum1(joint_power[:i + 1])
                       for i in range(n - 1)))
    P_ext = ca.dot(F, v_ee)

    names_qdp = ["q", "dq", "p"]
    suffix = [str(i + 1) for i in range(n)]
    kin_out, kin_names = [joints, ee, J], ["joints", "ee", "J"]
    if n == 2:
        kin_out, kin_names = kin_out + [ends[0]], kin_names + ["elbow"]
    return ChainModel(
        n_links=n,
        energies=ca.Function(
            "energies", [q, dq, p], [*Ks, *Vs, *Es], names_qdp,
            [f"{kind}{s}" for kind in "KVE" for s in suffix],
        ),
        mass_matrix=ca.Function("mass_matrix", [q, p], [M], ["q", "p"], ["M"]),
        coriolis_matrix=ca.Function("coriolis_matrix", [q, dq, p], [C], names_qdp, ["C"]),
        coriolis=ca.Function("coriolis", [q, dq, p], [Cdq], names_qdp, ["Cdq"]),
        gravity=ca.Function("gravity", [q, p], [G], ["q", "p"], ["G"]),
        inverse_dynamics=ca.Function(
            "inverse_dynamics", [q, dq, ddq, F, p], [tau],
            ["q", "dq", "ddq", "F", "p"], ["tau"],
        ),
        kinematics=ca.Function("kinematics", [q, p], kin_out, ["q", "p"], kin_names),
        ee_velocity=ca.Function("ee_velocity", [q, dq, p], [v_ee], names_qdp, ["v_ee"]),
        power_flow=ca.Function(
            "power_flow",
            [q, dq, ddq, F, p],
            [tau, joint_power, phi, dE, P_ext, ca.vertcat(*Es)],
            ["q", "dq", "ddq", "F", "p"],
            ["tau", "joint_power", "phi", "dE", "P_ext", "E"],
        ),
    )


#: the Functions of an arm: the two-link model or a chain's (the same names and layouts)
Model = ArmModel | ChainModel


def build_model(n_links: int = 2) -> Model:
    """The arm's Functions for ``n_links`` links: the two-link model for two (the paper's
    graph, whose numbers the package reproduces), the chain model otherwise."""
    return build_arm_model() if n_links == 2 else build_chain_model(n_links)


def shared_model(n_links: int = 2) -> Model:
    """:func:`build_model` once per process (:mod:`ecd_opt._cache`; for worker tasks)."""
    return shared_arm_model() if n_links == 2 else shared_chain_model(n_links)
